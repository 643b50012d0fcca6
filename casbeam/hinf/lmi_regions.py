"""What only the LMI formulation adds: pole regions and mixed H2/H-infinity (convex, in CVXPY).

Multi-objective synthesis with one closed-loop Lyapunov matrix for all objectives (Scherer,
Gahinet & Chilali 1997, "Multiobjective output-feedback control via LMI optimization", IEEE
TAC 42(7); Chilali & Gahinet 1996, "H-infinity design with pole placement constraints: an
LMI approach", IEEE TAC 41(3)).  With the linearising change of variables
``(X, Y, Ah, Bh, Ch, Dh)`` of a full-order controller (``X, Y`` the 11 blocks of the
closed-loop Lyapunov matrix and its inverse) the closed loop reads

    calA = [[A X + B2 Ch, A + B2 Dh C2], [Ah, Y A + Bh C2]],  calX = [[X, I], [I, Y]] > 0,
    calB = [[B1 + B2 Dh D21], [Y B1 + Bh D21]],  calC = [C1 X + D12 Ch, C1 + D12 Dh C2],

and every constraint below is an LMI in these variables:

* H-infinity ``||T_zw||_inf < gamma`` (bounded real lemma);
* H2 ``||T_zw||_2^2 < trace(Z)`` (``[[calA + calA', calB], [calB', -I]] < 0``,
  ``[[calX, calC'], [calC, Z]] > 0``; the channel must have no feedthrough);
* the LMI region ``Re(s) < -alpha`` (``calA + calA' + 2 alpha calX < 0``) and the conic sector
  of damping ratio ``>= zeta_min`` (``[[sin t (calA + calA'), cos t (calA - calA')],
  [cos t (calA' - calA), sin t (calA + calA')]] < 0`` with ``cos t = zeta_min``).

The common Lyapunov matrix makes the combination *conservative* (each bound is certified,
the joint optimum is an upper bound of the true one), which is the price of convexity.  The
state-feedback versions use ``(Q, Y)`` with ``F = Y Q^-1``.  Riccati formulas cannot impose
any of these; :func:`casbeam.hinf.hinfstruct` can only through penalties.  Every controller is
verified: closed-loop poles by ``numpy.linalg.eigvals``, the H-infinity norm by
:func:`casbeam.hinfnorm`, the H2 norm by a Lyapunov solve (:func:`casbeam.lti.h2norm`).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import _threads
from .._display import SummaryMixin
from .._validate import real_scalar
from ..errors import InaccurateSolutionWarning, SynthesisError
from ..lti import LTISystem, as_lti, h2norm, lft, partition, static_gain
from .norm import hinfnorm

__all__ = ["LMIDesign", "h2hinfsyn", "hinfsyn_regional", "multimodel_state_feedback"]

_SOLVERS = ("CLARABEL", "SCS")


@dataclass(frozen=True, repr=False, eq=False)
class LMIDesign(SummaryMixin):
    """Result of :func:`hinfsyn_regional` or :func:`h2hinfsyn`.

    Attributes
    ----------
    controller : LTISystem
        ``u = K y`` (full order), or the static gain ``u = F x`` (``D = F``) for state feedback.
    method : str
        ``"regional"``, ``"mixed-h2-hinf"``, with ``"-state-feedback"`` appended for SF.
    gamma_bound : float
        LMI bound on the H-infinity channel (``nan`` if not constrained).
    h2_bound : float
        LMI bound on the H2 channel (``nan`` if none).
    hinf_norm, h2_norm : float
        Verified norms of the H-infinity and H2 channels of the closed loop.
    poles : ndarray
        Closed-loop poles [rad/s] (``numpy.linalg.eigvals``).
    min_damping, max_real : float
        Smallest damping ratio and largest real part [1/s] of ``poles``.
    zeta_min, alpha : float
        The region asked for (damping ratio >= zeta_min, Re(s) <= -alpha).
    solve_time : float
        Wall time [s].
    status : str
        SDP solver status.

    Examples
    --------
    >>> from casbeam.hinf import hinfsyn_regional
    >>> P = ([[0.0, 1.0], [-1.0, -0.02]], [[0.0, 0.0], [1.0, 1.0]],    # x'' = -x + w + u
    ...      [[1.0, 0.0], [0.0, 0.0], [1.0, 0.0]], [[0, 0], [0, 1.0], [0, 0]])
    >>> r = hinfsyn_regional(P, 1, 1, zeta_min=0.5, state_feedback=True)   # u = F x
    >>> bool(r.min_damping >= 0.5 - 1e-6), r.method
    (True, 'regional-state-feedback')
    """

    controller: LTISystem
    method: str
    gamma_bound: float
    h2_bound: float
    hinf_norm: float
    h2_norm: float
    poles: np.ndarray
    min_damping: float
    max_real: float
    zeta_min: float
    alpha: float
    solve_time: float
    status: str

    def _summary(self):
        return [("method", self.method), ("gamma_bound", self.gamma_bound),
                ("hinf_norm", self.hinf_norm), ("h2_bound", self.h2_bound),
                ("h2_norm", self.h2_norm), ("min_damping", self.min_damping),
                ("max_real_1/s", self.max_real)]


def _cvxpy():
    try:
        import cvxpy as cp
    except ImportError as exc:  # pragma: no cover
        raise ImportError("LMI regions need cvxpy: pip install cvxpy clarabel") from exc
    return cp


def _sym(M):
    return 0.5 * (M + M.T)


def _damping(p: np.ndarray) -> np.ndarray:
    mag = np.abs(p)
    return np.where(mag > 0, -p.real / np.maximum(mag, 1e-300), 1.0)


def _region_lmis(cp, calA, calX, zeta_min: float, alpha: float, eps: float):
    """Chilali-Gahinet LMIs of the region {Re s <= -alpha} and the sector {zeta >= zeta_min}."""
    k = calA.shape[0]
    cons = []
    if alpha > 0:
        cons.append(_sym(calA + calA.T + 2.0 * alpha * calX) << -eps * np.eye(k))
    if zeta_min > 0:
        c = zeta_min                      # cos(theta), theta = half-angle of the sector
        s = np.sqrt(1.0 - c * c)
        big = cp.bmat([[s * (calA + calA.T), c * (calA - calA.T)],
                       [c * (calA.T - calA), s * (calA + calA.T)]])
        cons.append(_sym(big) << -eps * np.eye(2 * k))
    return cons


def _channel(name, idx, size):
    if idx is None:
        return np.arange(size)
    arr = np.atleast_1d(np.asarray(idx))
    if arr.dtype.kind not in "iu" or arr.size == 0 or arr.min() < 0 or arr.max() >= size \
            or np.unique(arr).size != arr.size:
        raise ValueError(f"{name} must be distinct integer indices in [0, {size - 1}], got {idx!r}")
    return arr


def _solve(prob, solver: str, what: str, stacklevel: int = 5) -> str:
    cp = _cvxpy()
    opts = {}
    if solver == "SCS":
        opts = {"eps_abs": 1e-7, "eps_rel": 1e-7, "max_iters": 50000}
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            prob.solve(solver=solver, **opts)
    except cp.error.SolverError as exc:
        raise SynthesisError(f"{what}: solver {solver} failed ({exc}). Hint: try the other "
                             "solver ('CLARABEL'/'SCS') or rescale the plant") from None
    if prob.status == cp.OPTIMAL_INACCURATE:
        warnings.warn(f"{what}: {solver} reports 'optimal_inaccurate'; the closed loop is "
                      "verified independently anyway", InaccurateSolutionWarning,
                      stacklevel=stacklevel)
    elif prob.status != cp.OPTIMAL:
        raise SynthesisError(f"{what}: the LMIs are {prob.status} (solver {solver}). Hint: "
                             "relax the region (smaller zeta_min / alpha) or the H-infinity "
                             "level gamma")
    return prob.status


def _region_options(solver, zeta_min, alpha):
    """Validated ``(solver, zeta_min, alpha)`` of the regional designs (solver upper-cased)."""
    if not isinstance(solver, str) or solver.upper() not in _SOLVERS:
        raise ValueError(f"solver must be one of {_SOLVERS}, got {solver!r}")
    solver = solver.upper()
    zeta_min = real_scalar("zeta_min", zeta_min, low=0.0, high=1.0, high_open=True)
    alpha = real_scalar("alpha", alpha, low=0.0)
    return solver, zeta_min, alpha


def _design(P, nmeas, ncon, *, hinf, h2, gamma, zeta_min, alpha, state_feedback, solver,
            method):
    cp = _cvxpy()
    t0 = time.perf_counter()
    solver, zeta_min, alpha = _region_options(solver, zeta_min, alpha)
    try:
        Pl = as_lti(P)
    except TypeError as exc:
        raise TypeError(f"P: {exc}") from None
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(Pl, nmeas, ncon)
    if np.any(D22):
        raise ValueError("P must have D22 = 0 (a strictly proper measurement of u)")
    n = A.shape[0]
    # a diagonal state scaling keeps the SDP well conditioned; undone on the controller
    from ..lti import balance

    _, t = balance(Pl)
    Ti = 1.0 / t
    A_, B1_, B2_ = A * Ti[:, None] * t[None, :], B1 * Ti[:, None], B2 * Ti[:, None]
    C1_, C2_ = C1 * t[None, :], C2 * t[None, :]
    # unit-norm control and measurement channels (u = su u', y' = sy y): the beam's sensor
    # noise weight 1e-4 beside O(1) weights otherwise leaves CLARABEL "inaccurate"
    su = 1.0 / np.maximum(np.linalg.norm(np.vstack([B2_, D12]), axis=0), 1e-300)
    sy = 1.0 / np.maximum(np.linalg.norm(np.hstack([C2_, D21]), axis=1), 1e-300)
    B2_, D12 = B2_ * su[None, :], D12 * su[None, :]
    C2_, D21 = C2_ * sy[:, None], D21 * sy[:, None]
    eps = 1e-7 * max(1.0, np.linalg.norm(A_, 2))
    cons = []
    I = np.eye(n)
    if state_feedback:
        Q = cp.Variable((n, n), symmetric=True)
        Yv = cp.Variable((ncon, n))
        calA = A_ @ Q + B2_ @ Yv
        calX = Q
        calB = B1_
        calC = C1_ @ Q + D12 @ Yv
        calD = D11
        cons.append(Q >> eps * I)
    else:
        X = cp.Variable((n, n), symmetric=True)
        Y = cp.Variable((n, n), symmetric=True)
        Ah, Bh = cp.Variable((n, n)), cp.Variable((n, nmeas))
        Ch, Dh = cp.Variable((ncon, n)), cp.Variable((ncon, nmeas))
        calA = cp.bmat([[A_ @ X + B2_ @ Ch, A_ + B2_ @ Dh @ C2_], [Ah, Y @ A_ + Bh @ C2_]])
        calX = _sym(cp.bmat([[X, I], [I, Y]]))
        calB = cp.vstack([B1_ + B2_ @ Dh @ D21, Y @ B1_ + Bh @ D21])
        calC = cp.hstack([C1_ @ X + D12 @ Ch, C1_ + D12 @ Dh @ C2_])
        calD = D11 + D12 @ Dh @ D21
        cons.append(calX >> eps * np.eye(2 * n))
        # a bound on the controller variables keeps the reconstruction finite (the optimum
        # is approached with ill-conditioned X, Y otherwise)
        cap = 1e6 * max(1.0, np.linalg.norm(A_, 2))
        cons += [cp.trace(X) <= cap, cp.trace(Y) <= cap]
    k = calA.shape[0]
    g = None
    if hinf is not None:
        zi, wi = hinf
        Bc = calB[:, wi] if not state_feedback else calB[:, wi]
        Cc, Dc = calC[zi, :], calD[zi][:, wi] if state_feedback else calD[zi, :][:, wi]
        # the (-I, -gamma^2 I) form: it implies A X + X A' + B B' < 0, so an H2 constraint
        # on a sub-channel with the same Lyapunov matrix stays feasible at any feasible gamma
        # (the (-gamma I, -gamma I) form would make mixed problems infeasible near gamma_opt)
        g = cp.Variable() if gamma is None else float(gamma) ** 2
        M = cp.bmat([[calA + calA.T, Bc, Cc.T],
                     [Bc.T, -np.eye(wi.size), Dc.T],
                     [Cc, Dc, -g * np.eye(zi.size)]])
        cons.append(_sym(M) << -eps * np.eye(k + wi.size + zi.size))
    Zv = None
    if h2 is not None:
        zi, wi = h2
        Dh2 = calD[zi, :][:, wi] if not state_feedback else D11[np.ix_(zi, wi)]
        if state_feedback and np.any(Dh2):
            raise ValueError("the H2 channel has a feedthrough D11 != 0: its H2 norm is "
                             "infinite")
        if not state_feedback:
            if np.any(D12[zi]) and np.any(D21[:, wi]):
                # finite H2 norm needs no feedthrough: D11 + D12 Dk D21 = 0 on the channel
                # (a linear equality in Dh = Dk, Scherer et al. 1997)
                cons.append(D12[zi] @ Dh @ D21[:, wi] == -D11[np.ix_(zi, wi)])
            elif np.any(D11[np.ix_(zi, wi)]):
                raise ValueError("the H2 channel has a feedthrough D11 != 0 that the "
                                 "controller cannot cancel: its H2 norm is infinite")
        Bc, Cc = calB[:, wi], calC[zi, :]
        Zv = cp.Variable((zi.size, zi.size), symmetric=True)
        cons.append(_sym(cp.bmat([[calA + calA.T, Bc], [Bc.T, -np.eye(wi.size)]]))
                    << -eps * np.eye(k + wi.size))
        cons.append(_sym(cp.bmat([[calX, Cc.T], [Cc, Zv]])) >> eps * np.eye(k + zi.size))
    if hinf is None and h2 is None:  # pragma: no cover - the public functions set one
        raise ValueError("nothing to optimise")
    cons += _region_lmis(cp, calA, calX, zeta_min, alpha, eps)
    if not (zeta_min > 0 or alpha > 0):
        cons.append(_sym(calA + calA.T) << -eps * np.eye(k))    # plain stability
    obj = cp.trace(Zv) if Zv is not None else g
    prob = cp.Problem(cp.Minimize(obj), cons)
    status = _solve(prob, solver, method)
    gb = float("nan") if hinf is None else float(np.sqrt(g.value) if gamma is None else gamma)
    h2b = float("nan") if Zv is None else float(np.sqrt(max(np.trace(Zv.value), 0.0)))
    if state_feedback:
        Fs = np.asarray(Yv.value) @ np.linalg.inv(np.asarray(Q.value))
        # back to the plant's state coordinates and control units
        K = static_gain(su[:, None] * Fs * Ti[None, :])
        Acl = A + B2 @ K.D
        cl = LTISystem(Acl, B1, C1 + (D12 / su[None, :]) @ K.D, D11)
    else:
        Xv, Yvv = np.asarray(X.value), np.asarray(Y.value)
        DK = np.asarray(Dh.value)
        if h2 is not None and np.any(D12[h2[0]]) and np.any(D21[:, h2[1]]):
            # make the no-feedthrough equality exact (the solver meets it to ~1e-9 only)
            Dz, Dw = D12[h2[0]], D21[:, h2[1]]
            DK = DK - np.linalg.pinv(Dz) @ (Dz @ DK @ Dw + D11[np.ix_(*h2)]) @ np.linalg.pinv(Dw)
        N = I - Yvv @ Xv                                       # M = I
        CK = np.asarray(Ch.value) - DK @ C2_ @ Xv
        BK = np.linalg.solve(N, np.asarray(Bh.value) - Yvv @ B2_ @ DK)
        AK = np.linalg.solve(N, np.asarray(Ah.value) - N @ BK @ C2_ @ Xv - Yvv @ B2_ @ CK
                             - Yvv @ (A_ + B2_ @ DK @ C2_) @ Xv)
        # back to the plant's units (the state scaling leaves y and u alone)
        K = LTISystem(AK, BK * sy[None, :], su[:, None] * CK, su[:, None] * DK * sy[None, :])
        cl = lft(Pl, K, nmeas, ncon)
    poles = np.linalg.eigvals(cl.A)
    if poles.size and not np.max(poles.real) < 0:
        raise SynthesisError(f"{method}: the reconstructed closed loop is unstable (max Re "
                             f"{np.max(poles.real):.3g}). Hint: relax the constraints")
    hn = float("nan")
    if hinf is not None:
        zi, wi = hinf
        hn = float(hinfnorm(LTISystem(cl.A, cl.B[:, wi], cl.C[zi], cl.D[np.ix_(zi, wi)]))[0])
    h2n = float("nan")
    if h2 is not None:
        zi, wi = h2
        Dc = cl.D[np.ix_(zi, wi)]
        # a feedthrough at rounding level (after the exact projection above) is zero
        if np.abs(Dc).max(initial=0.0) <= 1e-12 * max(1.0, np.abs(cl.D).max(initial=0.0)):
            Dc = np.zeros_like(Dc)
        h2n = float(h2norm(LTISystem(cl.A, cl.B[:, wi], cl.C[zi], Dc)))
    zeta = _damping(poles)
    return LMIDesign(K, method + ("-state-feedback" if state_feedback else ""), gb, h2b, hn, h2n,
                     poles, float(zeta.min()) if zeta.size else 1.0,
                     float(poles.real.max()) if poles.size else -np.inf, zeta_min, alpha,
                     time.perf_counter() - t0, str(status))


def _sf_sizes(P, nmeas, ncon, state_feedback):
    Pl = as_lti(P)
    if state_feedback and nmeas == 0:
        # plant without a measurement block: append y = x (ignored by the SF design)
        n = Pl.nstates
        Pl = LTISystem(Pl.A, Pl.B, np.vstack([Pl.C, np.eye(n)]),
                       np.vstack([Pl.D, np.zeros((n, Pl.ninputs))]))
        nmeas = n
    return Pl, nmeas


@_threads.limited
def hinfsyn_regional(P, nmeas: int, ncon: int, *, zeta_min: float = 0.0, alpha: float = 0.0,
                     state_feedback: bool = False, solver: str = "CLARABEL") -> LMIDesign:
    """H-infinity synthesis with the closed-loop poles in an LMI region (Chilali-Gahinet).

    Minimises the LMI bound ``gamma`` of ``||T_zw||_inf`` subject to every closed-loop pole
    having damping ratio ``>= zeta_min`` and real part ``<= -alpha`` (one common Lyapunov
    matrix, see the module docstring).

    Parameters
    ----------
    P : LTISystem, StateSpace or (A, B, C, D)
        Generalized plant ``[w; u] -> [z; y]`` with ``D22 = 0``.
    nmeas, ncon : int
        Numbers of measurements and controls (``nmeas = 0`` with ``state_feedback``: the plant
        has no measurement block).
    zeta_min : float
        Minimum damping ratio of the closed-loop poles, in [0, 1).
    alpha : float
        Minimum decay rate [1/s]: every pole has ``Re(s) <= -alpha``.
    state_feedback : bool
        Design a static state feedback ``u = F x`` instead of a full-order controller.
    solver : {"CLARABEL", "SCS"}

    Returns
    -------
    LMIDesign

    Raises
    ------
    SynthesisError
        The region is infeasible (too demanding) or the solver failed.

    Examples
    --------
    A lightly damped mode (zeta = 0.01) moved into the sector zeta >= 0.3 and Re s <= -0.2:

    >>> P = ([[0.0, 1.0], [-1.0, -0.02]], [[0.0, 0.0, 0.0], [1.0, 0.0, 1.0]],
    ...      [[1.0, 0.0], [0.0, 0.0], [1.0, 0.0]],              # z = [x1; u], y = x1 + 0.1 n
    ...      [[0, 0, 0], [0, 0, 1.0], [0, 0.1, 0]])
    >>> r = hinfsyn_regional(P, 1, 1, zeta_min=0.3, alpha=0.2)
    >>> bool(r.min_damping >= 0.3 - 1e-6 and r.max_real <= -0.2 + 1e-6)
    True
    >>> bool(r.hinf_norm <= r.gamma_bound * (1 + 1e-6))
    True
    """
    Pl, nm = _sf_sizes(P, nmeas, ncon, state_feedback)
    p1, m1 = Pl.noutputs - nm, Pl.ninputs - ncon
    return _design(Pl, nm, ncon, hinf=(np.arange(p1), np.arange(m1)), h2=None, gamma=None,
                   zeta_min=zeta_min, alpha=alpha, state_feedback=state_feedback, solver=solver,
                   method="regional")


@_threads.limited
def h2hinfsyn(P, nmeas: int, ncon: int, *, h2_outputs: Sequence[int], h2_inputs: Sequence[int],
              gamma: float | None = None, hinf_outputs: Sequence[int] | None = None,
              hinf_inputs: Sequence[int] | None = None, zeta_min: float = 0.0,
              alpha: float = 0.0, state_feedback: bool = False, solver: str = "CLARABEL"
              ) -> LMIDesign:
    """Mixed H2/H-infinity synthesis: minimum H2 norm subject to an H-infinity bound.

    Minimises the LMI bound of ``||T_{z2 w2}||_2`` (e.g. the RMS tip response to white
    random forces) subject to ``||T_{z inf, w inf}||_inf <= gamma`` (e.g. the weighted
    robustness channel) and, optionally, a pole region, all with one Lyapunov matrix
    (Scherer, Gahinet & Chilali 1997).

    Parameters
    ----------
    P : LTISystem, StateSpace or (A, B, C, D)
        Generalized plant ``[w; u] -> [z; y]`` with ``D22 = 0``.
    nmeas, ncon : int
        Numbers of measurements and controls.
    h2_outputs, h2_inputs : sequence of int
        Rows of ``z`` and columns of ``w`` of the H2 channel (no feedthrough allowed).
    gamma : float, optional
        H-infinity bound (``None``: no H-infinity constraint, a pure H2 design).
    hinf_outputs, hinf_inputs : sequence of int, optional
        The H-infinity channel (default: all of ``z`` and ``w``).
    zeta_min, alpha, state_feedback, solver
        As in :func:`hinfsyn_regional`.

    Returns
    -------
    LMIDesign
        ``h2_bound >= h2_norm`` (verified by a Lyapunov solve), ``hinf_norm <= gamma``.

    Examples
    --------
    >>> P = ([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...      [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    >>> r = h2hinfsyn(P, 1, 1, h2_outputs=[0], h2_inputs=[0], gamma=2.0)
    >>> bool(r.h2_norm <= r.h2_bound * (1 + 1e-6) and r.hinf_norm <= 2.0 * (1 + 1e-6))
    True
    """
    Pl, nm = _sf_sizes(P, nmeas, ncon, state_feedback)
    p1, m1 = Pl.noutputs - nm, Pl.ninputs - ncon
    h2 = (_channel("h2_outputs", h2_outputs, p1), _channel("h2_inputs", h2_inputs, m1))
    hinf = None
    if gamma is not None:
        gamma = real_scalar("gamma", gamma, low=0.0, low_open=True)
        hinf = (_channel("hinf_outputs", hinf_outputs, p1),
                _channel("hinf_inputs", hinf_inputs, m1))
    return _design(Pl, nm, ncon, hinf=hinf, h2=h2, gamma=gamma, zeta_min=zeta_min, alpha=alpha,
                   state_feedback=state_feedback, solver=solver, method="mixed-h2-hinf")


@_threads.limited
def multimodel_state_feedback(plants, ncon: int, *, nmeas: int = 0, zeta_min: float = 0.0,
                              alpha: float = 0.0, solver: str = "CLARABEL") -> LMIDesign:
    """One state-feedback gain for several plants (common Lyapunov matrix), with a pole region.

    Minimises ``gamma`` subject to ``||T_zw,i||_inf < gamma`` for every plant with the same
    ``Q`` and ``Y`` (hence one ``F = Y Q^-1``), and optionally every closed-loop pole of every
    plant in the region (damping ratio >= ``zeta_min``, ``Re s <= -alpha``).  Convex; the
    common ``Q`` makes it conservative.  With the whole state measured (no noise, no
    estimation) it shows what full information buys over one output-feedback controller of
    :func:`casbeam.hinf.hinfstruct`; it is *not* a rigorous lower bound of that problem (the
    rigorous one is the largest single-plant output-feedback optimum).  The plants must share
    their state coordinates (e.g. the same modal basis at several tensions).  The common
    state scaling is the geometric mean of the plants' balancing scalings.

    Parameters
    ----------
    plants : sequence of LTISystem, StateSpace or (A, B, C, D)
        Generalized plants ``[w; u] -> [z; y]`` of equal sizes (``y``, the last ``nmeas``
        outputs, is ignored).
    ncon : int
        Number of controls.
    nmeas : int
        Number of measurement outputs to drop.
    zeta_min, alpha, solver
        As in :func:`hinfsyn_regional`.

    Returns
    -------
    LMIDesign
        ``controller.D = F``; ``hinf_norm`` the worst verified norm; ``poles`` of all loops.

    Examples
    --------
    >>> pl = [([[0.0, 1.0], [-k, -0.02]], [[0.0, 0.0], [1.0, 1.0]],
    ...        [[1.0, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]]) for k in (1.0, 4.0)]
    >>> r = multimodel_state_feedback(pl, 1, zeta_min=0.2)
    >>> bool(r.min_damping >= 0.2 - 1e-6 and r.hinf_norm <= r.gamma_bound * (1 + 1e-6))
    True
    """
    cp = _cvxpy()
    t0 = time.perf_counter()
    solver, zeta_min, alpha = _region_options(solver, zeta_min, alpha)
    if isinstance(plants, (str, bytes)) or not hasattr(plants, "__len__") or len(plants) < 1:
        raise ValueError(f"plants must be a non-empty sequence of plants, got {plants!r}")
    from ..lti import balance

    parts, ts = [], []
    for i, P in enumerate(plants):
        try:
            Pl = as_lti(P)
        except TypeError as exc:
            raise TypeError(f"plants[{i}]: {exc}") from None
        if nmeas == 0:
            Pl = LTISystem(Pl.A, Pl.B, np.vstack([Pl.C, np.zeros((1, Pl.nstates))]),
                           np.vstack([Pl.D, np.zeros((1, Pl.ninputs))]))
            A, B1, B2, C1, _C2, D11, D12, _D21, _D22 = partition(Pl, 1, ncon)
        else:
            A, B1, B2, C1, _C2, D11, D12, _D21, _D22 = partition(Pl, nmeas, ncon)
        parts.append((A, B1, B2, C1, D11, D12))
        ts.append(np.log(balance(Pl)[1]))
    sizes = {tuple(x.shape for x in p) for p in parts}
    if len(sizes) != 1:
        raise ValueError(f"plants must all have the same sizes, got {sorted(sizes)}")
    t = np.exp(np.mean(ts, axis=0))
    n = parts[0][0].shape[0]
    Q = cp.Variable((n, n), symmetric=True)
    Yv = cp.Variable((ncon, n))
    g = cp.Variable()
    cons = [Q >> 1e-9 * np.eye(n)]
    for A, B1, B2, C1, D11, D12 in parts:
        A_, B1_, B2_, C1_ = A / t[:, None] * t[None, :], B1 / t[:, None], B2 / t[:, None], \
            C1 * t[None, :]
        eps = 1e-7 * max(1.0, np.linalg.norm(A_, 2))
        calA = A_ @ Q + B2_ @ Yv
        calC = C1_ @ Q + D12 @ Yv
        m1, p1 = B1.shape[1], C1.shape[0]
        M = cp.bmat([[calA + calA.T, B1_, calC.T], [B1_.T, -np.eye(m1), D11.T],
                     [calC, D11, -g * np.eye(p1)]])
        cons.append(_sym(M) << -eps * np.eye(n + m1 + p1))
        cons += _region_lmis(cp, calA, Q, zeta_min, alpha, eps)
    prob = cp.Problem(cp.Minimize(g), cons)
    status = _solve(prob, solver, "multi-model state feedback", stacklevel=4)
    F = np.asarray(Yv.value) @ np.linalg.inv(np.asarray(Q.value)) / t[None, :]
    norms, poles = [], []
    for i, (A, B1, B2, C1, D11, D12) in enumerate(parts):
        Acl = A + B2 @ F
        p = np.linalg.eigvals(Acl)
        if not np.max(p.real) < 0:
            raise SynthesisError(f"multi-model state feedback: plant {i} closed loop unstable "
                                 f"(max Re {np.max(p.real):.3g}). Hint: try solver='SCS'")
        norms.append(hinfnorm(LTISystem(Acl, B1, C1 + D12 @ F, D11))[0])
        poles.append(p)
    poles = np.concatenate(poles)
    zeta = _damping(poles)
    return LMIDesign(static_gain(F), "multimodel-state-feedback", float(np.sqrt(g.value)),
                     float("nan"), float(max(norms)), float("nan"), poles, float(zeta.min()),
                     float(poles.real.max()), zeta_min, alpha, time.perf_counter() - t0,
                     str(status))
