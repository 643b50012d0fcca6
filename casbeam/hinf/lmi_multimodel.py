"""LMI H-infinity state feedback (one or several plants) and multi-model output feedback.

State feedback: with ``Q = X^-1 > 0`` and ``Y = F Q`` the bounded-real lemma of the loop
``u = F x`` is one LMI in (Q, Y, gamma), minimised directly; a common (Q, Y) over several plants
gives one gain for all of them (common Lyapunov function, conservative).  Multi-model output
feedback reuses the projected LMIs of :mod:`casbeam.hinf.lmi` with common (R, S).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .. import _threads
from .._display import SummaryMixin
from .._validate import real_scalar
from ..errors import SynthesisError
from ._common import HinfResult
from ..lti import LTISystem, as_lti, balance, is_stable, static_gain
from ._common import NORM_RTOL, Plant, as_partitioned, result, verify
from . import _sdp
from . import lmi as _lmi
from .lmi import (
    _BACKOFFS,
    _check_solver,
    _cvxpy,
    _direct_method,
    _fixed_lyapunov_controller,
    _level,
    _of_lmis,
    _projected_interior,
    _solve,
    _sym,
    _xcl_from_rs,
)
from .norm import hinfnorm

__all__ = ["MultiModelResult", "hinfsyn_multimodel", "hinfsyn_multimodel_output",
           "hinfsyn_state_feedback"]


def _sf_parts(P, ncon: int, nmeas: int):
    Pl = as_lti(P)
    if isinstance(nmeas, bool) or not isinstance(nmeas, (int, np.integer)) or not 0 <= nmeas < Pl.noutputs:
        raise ValueError(f"nmeas = {nmeas!r} must be an int in [0, {Pl.noutputs - 1}] (outputs "
                         "to ignore: the state-feedback controller measures x)")
    if isinstance(ncon, bool) or not isinstance(ncon, (int, np.integer)) or not 1 <= ncon < Pl.ninputs:
        raise ValueError(f"ncon = {ncon!r} is out of range: the plant has {Pl.ninputs} inputs, so "
                         f"ncon must be in [1, {Pl.ninputs - 1}]")
    p1 = Pl.noutputs - nmeas
    m1 = Pl.ninputs - ncon
    A, B, C, D = Pl.matrices()
    return Pl, A, B[:, :m1], B[:, m1:], C[:p1], D[:p1, :m1], D[:p1, m1:]


def _sf_lmi(cp, A, B1, B2, C1, D11, D12, Q, Y, g):
    m1, p1 = B1.shape[1], C1.shape[0]
    M = cp.bmat([[A @ Q + Q @ A.T + B2 @ Y + Y.T @ B2.T, B1, Q @ C1.T + Y.T @ D12.T],
                 [B1.T, -g * np.eye(m1), D11.T],
                 [C1 @ Q + D12 @ Y, D11, -g * np.eye(p1)]])
    return _sym(M)


def _sf_closed_loop(A, B1, B2, C1, D11, D12, F) -> LTISystem:
    return LTISystem(A + B2 @ F, B1, C1 + D12 @ F, D11)


def _sf_design(parts, ncon, solver, backoff, opts, what):
    """Common-Lyapunov state-feedback design over one or more plants (already balanced)."""
    cp = _cvxpy()
    n = parts[0][0].shape[0]
    timing: dict = {}
    Q, Y, g = cp.Variable((n, n), symmetric=True), cp.Variable((ncon, n)), cp.Variable()
    eps = 1e-9 * max(1.0, max(np.linalg.norm(p[0], 2) for p in parts))
    lm = [_sf_lmi(cp, *p, Q, Y, g) for p in parts]
    cons = [L << -eps * np.eye(L.shape[0]) for L in lm] + [Q >> eps * np.eye(n)]
    status = _solve(cp.Problem(cp.Minimize(g), cons), solver, what, timing, opts)
    gamma_opt = float(g.value)
    capQ = 10.0 * max(1.0, np.linalg.norm(Q.value, 2))
    capY = 10.0 * max(1.0, np.linalg.norm(Y.value, 2))
    out = []
    for bo in ((backoff,) if backoff is not None else _BACKOFFS):
        gb = _level(gamma_opt, bo)
        s = cp.Variable()
        lm2 = [_sf_lmi(cp, *p, Q, Y, gb) for p in parts]
        cons2 = [L << -s * np.eye(L.shape[0]) for L in lm2]
        cons2 += [Q >> s * np.eye(n), Q << capQ * np.eye(n),
                  cp.bmat([[capY * np.eye(ncon), Y], [Y.T, capY * np.eye(n)]]) >> 0]
        _solve(cp.Problem(cp.Maximize(s), cons2), solver, what + " back-off", timing, opts)
        F = np.linalg.solve(np.asarray(Q.value).T, np.asarray(Y.value).T).T   # F = Y Q^-1
        out.append((gb, bo, F))
        cls = [_sf_closed_loop(*p, F) for p in parts]
        norms = [hinfnorm(c)[0] if is_stable(c) else np.inf for c in cls]
        if max(norms) <= gb * (1.0 + NORM_RTOL):
            return gamma_opt, gb, bo, F, status, timing
    raise SynthesisError(f"LMI {what}: the state-feedback gain failed verification for every "
                         f"back-off (gamma_opt = {gamma_opt:.6g}). Hint: rescale the plant or try "
                         "the other solver")


@_threads.limited
def hinfsyn_state_feedback(P, ncon: int, *, nmeas: int = 0, solver: str = "CLARABEL",
                           backoff: float | None = None, solver_options: dict | None = None
                           ) -> HinfResult:
    """State-feedback H-infinity synthesis ``u = F x`` by LMI.

    With ``Q = X^-1 > 0`` and ``Y = F Q`` the bounded-real lemma for
    ``(A + B2 F, B1, C1 + D12 F, D11)`` becomes the LMI

        [[A Q + Q A' + B2 Y + Y' B2', B1, Q C1' + Y' D12'],
         [B1', -g I, D11'], [C1 Q + D12 Y, D11, -g I]] < 0,

    minimised over (Q, Y, g).  ``P`` maps ``[w; u] -> z`` (the last ``nmeas`` outputs, if any,
    are ignored: the controller measures the full state x of P's realisation).

    Returns
    -------
    HinfResult
        ``controller`` is the static gain ``F`` (``controller.D``, shape (ncon, n));
        ``closed_loop`` is ``(A + B2 F, B1, C1 + D12 F, D11)``.

    Examples
    --------
    >>> a = -1.0   # x' = a x + w + u, z = [x; u]: optimum 1/sqrt(1 + a^2)
    >>> r = hinfsyn_state_feedback(([[a]], [[1.0, 1.0]], [[1.0], [0.0]], [[0, 0], [0, 1.0]]), 1)
    >>> abs(r.gamma - 1 / 2**0.5) < 1e-3
    True
    """
    t0 = time.perf_counter()
    solver = _check_solver(solver)
    _Pl, A, B1, B2, C1, D11, D12 = _sf_parts(P, ncon, nmeas)
    bo = None if backoff is None else real_scalar("backoff", backoff, low=0.0, high=1.0)
    Gb, t = balance(LTISystem(A, np.hstack([B1, B2]), C1, np.hstack([D11, D12])))
    m1 = B1.shape[1]
    part = (Gb.A, Gb.B[:, :m1], Gb.B[:, m1:], Gb.C, D11, D12)
    gopt, gb, bo_used, Fb, status, timing = _sf_design([part], ncon, solver, bo,
                                                       dict(solver_options or {}), "state feedback")
    F = Fb / t[None, :]                           # x_b = x / t  ->  u = Fb x_b = (Fb / t) x
    t_syn = time.perf_counter() - t0
    cl = _sf_closed_loop(A, B1, B2, C1, D11, D12, F)
    if not is_stable(cl):
        raise SynthesisError("state feedback: closed loop unstable after un-scaling. Hint: try "
                             "the other solver")
    nrm, _ = hinfnorm(cl)
    if not nrm <= gb * (1.0 + NORM_RTOL):
        raise SynthesisError(f"state feedback: closed-loop norm {nrm:.9g} exceeds gamma {gb:.9g}")
    diag = {"gamma_opt": gopt, "backoff": bo_used, "solver": solver, **timing}
    return result(gb, static_gain(F), cl, nrm, "lmi-state-feedback", t_syn, status, diag)


@dataclass(frozen=True, eq=False, repr=False)
class MultiModelResult(SummaryMixin):
    """Result of a multi-model (common Lyapunov) state-feedback design.

    Attributes
    ----------
    gamma : float
        Certified level: every closed loop is stable with norm ``<= gamma (1 + 1e-6)``.
    controller : LTISystem
        Static gain ``u = F x`` (``controller.D``), common to all plants.
    closed_loops : tuple of LTISystem
        ``(A_i + B2_i F, B1_i, C1_i + D12_i F, D11_i)`` per plant.
    closed_loop_norms : tuple of float
        Their H-infinity norms, computed by :func:`hinfnorm`.
    method, solve_time, status, diagnostics
        As in :class:`HinfResult`.

    Examples
    --------
    Get one from :func:`hinfsyn_multimodel` (state feedback) or
    :func:`hinfsyn_multimodel_output`:

    >>> from casbeam.hinf import hinfsyn_multimodel
    >>> pl = [([[a]], [[1.0, 1.0]], [[1.0], [0.0]], [[0, 0], [0, 1.0]]) for a in (-1.0, -2.0)]
    >>> r = hinfsyn_multimodel(pl, 1)
    >>> len(r.closed_loops), r.controller.D.shape          # one static gain u = F x
    (2, (1, 1))
    """

    gamma: float
    controller: LTISystem
    closed_loops: tuple
    closed_loop_norms: tuple
    method: str
    solve_time: float
    status: str
    diagnostics: dict = field(default_factory=dict)

    def _summary(self) -> list:
        return [("method", self.method), ("gamma", self.gamma),
                ("nplants", len(self.closed_loops)),
                ("max closed-loop norm", max(self.closed_loop_norms)),
                ("controller order", self.controller.nstates), ("solve time [s]", self.solve_time),
                ("status", self.status)]


@_threads.limited
def hinfsyn_multimodel(plants: Sequence, ncon: int, *, nmeas: int = 0, solver: str = "CLARABEL",
                       backoff: float | None = None, solver_options: dict | None = None
                       ) -> MultiModelResult:
    """One state-feedback gain for several plants: common-Lyapunov H-infinity LMI (convex).

    The LMI of :func:`hinfsyn_state_feedback` is imposed for every plant with the *same*
    ``Q`` and ``Y`` (hence the same ``F = Y Q^-1``) and a common gamma is minimised.  This
    certifies ``||T_zw,i||_inf <= gamma`` for each plant (and quadratic stability over their
    convex hull when the plants are vertices of a polytope); it is conservative (sufficient,
    not necessary) for a single plant list.  All plants must share the same state coordinates
    and sizes (e.g. the same modal basis at several cable tensions).

    Examples
    --------
    >>> pl = [([[a]], [[1.0, 1.0]], [[1.0], [0.0]], [[0, 0], [0, 1.0]]) for a in (-1.0, -2.0)]
    >>> r = hinfsyn_multimodel(pl, 1)
    >>> r.gamma >= max(r.closed_loop_norms)
    True
    """
    t0 = time.perf_counter()
    solver = _check_solver(solver)
    if isinstance(plants, (str, bytes)) or not hasattr(plants, "__len__") or len(plants) < 1:
        raise ValueError(f"plants must be a non-empty sequence of plants, got {plants!r}")
    raw = [_sf_parts(P, ncon, nmeas) for P in plants]
    shapes = {(r[1].shape, r[2].shape, r[3].shape, r[4].shape) for r in raw}
    if len(shapes) != 1:
        raise ValueError(f"all plants must have the same sizes (A, B1, B2, C1), got {sorted(shapes)}")
    bo = None if backoff is None else real_scalar("backoff", backoff, low=0.0, high=1.0)
    # one common diagonal scaling (from the first plant) keeps the state coordinates shared
    _, t = balance(LTISystem(raw[0][1], np.hstack([raw[0][2], raw[0][3]]), raw[0][4],
                             np.hstack([raw[0][5], raw[0][6]])))
    parts = [(A / t[:, None] * t[None, :], B1 / t[:, None], B2 / t[:, None], C1 * t[None, :], D11, D12)
             for (_, A, B1, B2, C1, D11, D12) in raw]
    gopt, gb, bo_used, Fb, status, timing = _sf_design(parts, ncon, solver, bo,
                                                       dict(solver_options or {}), "multi-model")
    F = Fb / t[None, :]
    t_syn = time.perf_counter() - t0
    cls, norms = [], []
    for i, (_, A, B1, B2, C1, D11, D12) in enumerate(raw):
        cl = _sf_closed_loop(A, B1, B2, C1, D11, D12, F)
        if not is_stable(cl):
            raise SynthesisError(f"multi-model: closed loop of plant {i} is unstable")
        nrm, _ = hinfnorm(cl)
        if not nrm <= gb * (1.0 + NORM_RTOL):
            raise SynthesisError(f"multi-model: plant {i} closed-loop norm {nrm:.9g} > gamma {gb:.9g}")
        cls.append(cl)
        norms.append(nrm)
    diag = {"gamma_opt": gopt, "backoff": bo_used, "solver": solver, "nplants": len(raw), **timing}
    return MultiModelResult(float(gb), static_gain(F), tuple(cls), tuple(norms), "lmi-multimodel",
                            float(t_syn), status, diag)


@_threads.limited
def hinfsyn_multimodel_output(plants: Sequence, nmeas: int, ncon: int, *,
                              solver: str = "CLARABEL", backoff: float = 1e-2,
                              solver_options: dict | None = None) -> MultiModelResult:
    """One full-order output-feedback controller for several plants (common Lyapunov; heuristic).

    Step 1 minimises gamma over *common* (R, S) satisfying every plant's projected LMIs and the
    coupling; step 2 fixes the closed-loop Lyapunov matrix built from (R, S) at the level
    ``(1 + backoff) gamma_1`` and solves one bounded-real LMI per plant for a *common*
    controller ``[[AK, BK], [CK, DK]]`` (affine once the Lyapunov matrix is fixed), minimising
    gamma again.  This is only a **sufficient, conservative heuristic** (a common K with a
    common Lyapunov matrix; step 2 may be infeasible even when a robust controller exists) -
    every closed loop is verified independently.  Plants must share sizes and state
    coordinates; D22 must be zero.

    Parameters
    ----------
    plants : sequence of LTISystem, StateSpace or (A, B, C, D)
        Generalized plants, inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Number of measurements (last outputs) and controls (last inputs).
    solver : str
        cvxpy SDP solver ("CLARABEL" or "SCS").
    backoff : float
        Relative gamma back-off of step 2 (dimensionless, in [0, 1]).
    solver_options : dict, optional
        Passed to the cvxpy solver.

    Returns
    -------
    MultiModelResult

    Raises
    ------
    SynthesisError
        If step 2 is infeasible or a closed loop fails verification.

    Examples
    --------
    One controller for ``x' = a x + w1 + u`` with ``a = 0`` and ``a = -1``
    (the optimum for ``a = 0`` alone is ``sqrt(2)``):

    >>> from casbeam.hinf import hinfsyn_multimodel_output
    >>> mk = lambda a: ([[a]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                 [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    >>> r = hinfsyn_multimodel_output([mk(0.0), mk(-1.0)], 1, 1)
    >>> bool(r.gamma >= max(r.closed_loop_norms) >= 2**0.5 - 1e-6)
    True
    """
    t0 = time.perf_counter()
    solver = _check_solver(solver)
    bo = real_scalar("backoff", backoff, low=0.0, high=1.0)
    opts = dict(solver_options or {})
    if isinstance(plants, (str, bytes)) or not hasattr(plants, "__len__") or len(plants) < 1:
        raise ValueError(f"plants must be a non-empty sequence of plants, got {plants!r}")
    parts = [as_partitioned(P, nmeas, ncon) for P in plants]
    if len({pl.dims for _, pl in parts}) != 1:
        raise ValueError(f"all plants must have the same sizes, got {[pl.dims for _, pl in parts]}")
    if any(np.any(pl.D22) for _, pl in parts):
        raise ValueError("hinfsyn_multimodel_output needs D22 = 0 in every plant")
    # common diagonal scaling from the first plant keeps the state coordinates shared
    _, t = balance(parts[0][0])
    pls = [Plant(pl.A / t[:, None] * t[None, :], pl.B1 / t[:, None], pl.B2 / t[:, None],
                 pl.C1 * t[None, :], pl.C2 * t[None, :], pl.D11, pl.D12, pl.D21, pl.D22)
           for _, pl in parts]
    n, _m1, _m2, _p1, _p2 = pls[0].dims
    timing: dict = {}
    eps = 1e-9 * max(1.0, max(np.linalg.norm(pl.A, 2) for pl in pls))
    if solver == "CLARABEL" and _lmi._DIRECT_CLARABEL:
        # Clarabel on the assembled cone program (casbeam.hinf._sdp), as hinfsyn_lmi
        g1, Rv, Sv, status = _sdp.min_gamma_common(pls, eps, timing,
                                                   _sdp.settings(opts, _direct_method()))
    else:
        cp = _cvxpy()
        R, S, g = (cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True),
                   cp.Variable())
        cons = []
        for pl in pls:
            exprs, cpl = _of_lmis(cp, pl, R, S, g)
            cons += [E << -eps * np.eye(E.shape[0]) for E in exprs]
        cons.append(cpl >> 0)
        status = _solve(cp.Problem(cp.Minimize(g), cons), solver, "multi-model gamma", timing,
                        opts)
        g1, Rv, Sv = float(g.value), R.value, S.value
    gb = _level(g1, bo)
    cap = 1e3 * max(1.0, np.linalg.norm(Rv, 2), np.linalg.norm(Sv, 2))
    cp = None
    Rb, Sb = _projected_interior(cp, pls, gb, cap, solver, timing, opts)
    try:
        Ks, g2 = _fixed_lyapunov_controller(cp, pls, _xcl_from_rs(Rb, Sb), eps, solver, timing,
                                            opts)
    except SynthesisError as exc:
        raise SynthesisError(f"multi-model output feedback: no common controller for the fixed "
                             f"common Lyapunov matrix ({exc}). The method is only a sufficient "
                             "heuristic; try a larger backoff or a state-feedback / scheduled "
                             "design") from None
    t_syn = time.perf_counter() - t0
    cls, norms = [], []
    for i, (Porig, _) in enumerate(parts):
        ok, cl, nrm, why = verify(Porig, Ks, nmeas, ncon, np.inf)
        if not ok:
            raise SynthesisError(f"multi-model output feedback: plant {i}: {why}")
        cls.append(cl)
        norms.append(nrm)
    gam = max(g2, max(norms))
    diag = {"gamma_common_rs": g1, "gamma_lmi": g2, "backoff": bo, "solver": solver,
            "nplants": len(pls), **timing}
    return MultiModelResult(gam, Ks, tuple(cls), tuple(norms), "lmi-multimodel-output",
                            float(t_syn), status, diag)
