"""Shared pieces of the H-infinity synthesis methods: the result type, plant preprocessing,
D22 loop shifting and the independent closed-loop verification."""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._display import SummaryMixin
from ..errors import SynthesisError
from ..lti import LTISystem, as_lti, is_stable, lft, partition
from .norm import hinfnorm

__all__ = ["HinfResult"]

#: closed-loop norm may exceed the certified gamma by this relative amount (hinfnorm rounding)
NORM_RTOL = 1e-6

# How each verified closed loop's norm was evaluated (see :func:`verify`): loop -> dict with
# "norm_accuracy" (estimated relative error of closed_loop_norm), "norm_evaluation"
# ("double", "long double" or "mpmath") and, for the extended ones, "norm_double" (the
# double-precision value it replaced).  Weak keys: nothing outlives its loop.
_NORM_INFO: "weakref.WeakKeyDictionary[LTISystem, dict]" = weakref.WeakKeyDictionary()


@dataclass(frozen=True, eq=False, repr=False)
class HinfResult(SummaryMixin):
    """Result of an H-infinity synthesis.

    Attributes
    ----------
    gamma : float
        Certified performance level: the closed loop is stable and
        ``closed_loop_norm <= gamma * (1 + 1e-6)`` (checked, not assumed).
    controller : LTISystem
        Controller ``K`` with ``u = K y`` (``.A .B .C .D``; ``.to_control()`` for python-control).
        For state-feedback designs a static gain ``u = F x`` (``D = F``, no states).
    closed_loop : LTISystem
        ``T_zw = F_l(P, K)`` built from the *original* plant.
    closed_loop_norm : float
        ``||T_zw||_inf`` computed independently by :func:`hinfnorm`.
    method : str
        ``"riccati"``, ``"lmi"``, ``"lmi-state-feedback"``, ``"lmi-multimodel"`` or
        ``"lmi-multimodel-output"``.
    solve_time : float
        Wall time of the synthesis in s (excluding the final verification).
    status : str
        Solver status (``"optimal"``, ``"optimal_inaccurate"``, ...).
    diagnostics : dict
        Method-specific numbers (gamma iterations and bounds, Riccati margins, SDP solver name,
        compile/solve times, ...), and how ``closed_loop_norm`` was evaluated:
        ``norm_accuracy`` (its estimated relative error), ``norm_evaluation`` (``"double"``;
        ``"long double"`` or ``"mpmath"`` for loops whose double-precision model is too
        ill-conditioned, e.g. controller gains of 1e9 and more: the norm is then evaluated
        from the plant's and controller's own frequency responses, and ``norm_double`` is
        the double-precision value it replaced).

    Examples
    --------
    Get one from :func:`casbeam.hinfsyn`:

    >>> from casbeam import hinfsyn
    >>> P = ([[0.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...      [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    >>> r = hinfsyn(P, 1, 1)
    >>> r.method, r.status
    ('riccati', 'optimal')
    >>> bool(r.closed_loop_norm <= r.gamma * (1 + 1e-6))       # independently verified
    True
    """

    gamma: float
    controller: LTISystem
    closed_loop: LTISystem
    closed_loop_norm: float
    method: str
    solve_time: float
    status: str
    diagnostics: dict = field(default_factory=dict)

    def _summary(self) -> list:
        return [("method", self.method), ("gamma", self.gamma),
                ("closed_loop_norm", self.closed_loop_norm),
                ("controller_order", self.controller.nstates), ("status", self.status),
                ("solve_time [s]", self.solve_time)]


@dataclass(frozen=True)
class Plant:
    """A partitioned generalized plant (private working form)."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    D22: np.ndarray

    @property
    def dims(self) -> tuple[int, int, int, int, int]:
        """n, m1, m2, p1, p2."""
        return (self.A.shape[0], self.B1.shape[1], self.B2.shape[1], self.C1.shape[0],
                self.C2.shape[0])

    def to_lti(self) -> LTISystem:
        return LTISystem(self.A, np.hstack([self.B1, self.B2]), np.vstack([self.C1, self.C2]),
                         np.block([[self.D11, self.D12], [self.D21, self.D22]]))


def as_partitioned(P, nmeas: int, ncon: int) -> tuple[LTISystem, Plant]:
    """Validate and partition a generalized plant."""
    try:
        Pl = as_lti(P)
    except TypeError as exc:
        raise TypeError(f"P: {exc}") from None
    return Pl, Plant(*partition(Pl, nmeas, ncon))


def balanced(pl: Plant) -> Plant:
    """Diagonal state scaling (powers of two) of the plant; the input-output map is unchanged."""
    from ..lti import balance
    G, _t = balance(pl.to_lti())
    _n, m1, _m2, p1, _p2 = pl.dims
    return Plant(G.A, G.B[:, :m1], G.B[:, m1:], G.C[:p1], G.C[p1:], pl.D11, pl.D12, pl.D21,
                 pl.D22)


def without_d22(pl: Plant) -> Plant:
    """The plant with D22 = 0 (loop shifting: design for y0 = y - D22 u)."""
    return Plant(pl.A, pl.B1, pl.B2, pl.C1, pl.C2, pl.D11, pl.D12, pl.D21, np.zeros_like(pl.D22))


def restore_d22(K0: LTISystem, D22: np.ndarray) -> LTISystem:
    """Controller for the real plant from ``K0`` designed for D22 = 0.

    ``K0`` acts on ``y0 = y - D22 u``; closing that inner loop gives
    ``K = K0 (I + D22 K0)^-1`` in state space.
    """
    if not np.any(D22):
        return K0
    Ak, Bk, Ck, Dk = K0.matrices()
    M = np.eye(Dk.shape[0]) + Dk @ D22
    if np.linalg.cond(M) > 1e12:
        raise SynthesisError("the loop shift for D22 is ill-posed: I + DK*D22 is singular. "
                             "Hint: perturb D22 or use a strictly proper controller")
    E = np.linalg.inv(M)
    return LTISystem(Ak - Bk @ D22 @ E @ Ck, Bk @ (np.eye(D22.shape[0]) - D22 @ E @ Dk), E @ Ck, E @ Dk)


def verify(P: LTISystem, K: LTISystem, nmeas: int, ncon: int, gamma: float
           ) -> tuple[bool, LTISystem, float, str]:
    """Independent check of a controller: (ok, closed loop, its norm, reason if not ok)."""
    try:
        cl = lft(P, K, nmeas, ncon)
    except ValueError as exc:
        return False, None, float("inf"), str(exc)
    if not is_stable(cl):
        return False, cl, float("inf"), "closed loop is unstable"
    # hinfnorm tests stability again, on the balanced realisation; with |K| >> |P| the two
    # eigenvalue computations can disagree (NN12, riccati regularize="auto": unbalanced
    # stable, balanced Re = +0.07).  The loop is rejected either way (an infinite norm),
    # here with that reason instead of an UnstableSystemWarning from inside the synthesis
    nrm, wpk = hinfnorm(cl, unstable="ignore")
    if not np.isfinite(nrm):
        return False, cl, float("inf"), "closed loop is unstable (balanced realisation)"
    nrm = _checked_norm(P, K, nmeas, ncon, cl, nrm, wpk)
    if not nrm <= gamma * (1.0 + NORM_RTOL):
        return False, cl, nrm, f"closed-loop norm {nrm:.9g} exceeds gamma {gamma:.9g}"
    return True, cl, nrm, ""


def _checked_norm(P: LTISystem, K: LTISystem, nmeas: int, ncon: int, cl: LTISystem,
                  nrm: float, wpk: float) -> float:
    """The loop's norm to ~1e-9 relative even where the double-precision loop is not.

    ``cl`` is formed in double precision; with controller gains of 1e9..1e15 its matrices
    (and any norm computed from them) are off by ~eps |K| (1e-7..1e-1).  A cheap test at the
    peak (:func:`._precise.needs_precision`: one frequency) decides; only the loops it flags
    are re-evaluated from P's and K's own realisations in extended precision
    (:func:`._precise.precise_norm`), whose value then replaces ``nrm``.
    """
    from . import _precise
    info = {"norm_accuracy": _precise.TRIGGER_RTOL, "norm_evaluation": "double"}
    if np.isfinite(nrm) and _precise.needs_precision(P, K, nmeas, ncon, nrm, wpk):
        pn, _pw, acc, how = _precise.precise_norm(P, K, nmeas, ncon, cl, wpk)
        if np.isfinite(pn):
            info = {"norm_accuracy": float(acc), "norm_evaluation": how,
                    "norm_double": float(nrm)}
            nrm = pn
    _NORM_INFO[cl] = info
    return float(nrm)


def precisely_verified(cl: LTISystem) -> bool:
    """True if :func:`verify` evaluated this loop's norm in extended precision."""
    info = _NORM_INFO.get(cl) if cl is not None else None
    return bool(info) and info["norm_evaluation"] != "double"


def result(gamma: float, K: LTISystem, cl: LTISystem, nrm: float, method: str, t: float,
           status: str, diag: dict[str, Any]) -> HinfResult:
    diag = dict(diag)
    info = _NORM_INFO.get(cl) if cl is not None else None
    if info is not None and "norm_accuracy" not in diag:
        diag.update(info)
    return HinfResult(gamma=float(gamma), controller=K, closed_loop=cl, closed_loop_norm=float(nrm),
                      method=method, solve_time=float(t), status=status, diagnostics=dict(diag))


# PBH rank tests (Popov-Belevitch-Hautus), shared by the Riccati and LMI paths so that both
# give the same verdict and the same message.  A mode s counts as uncontrollable when
# sigma_min([A - s I, B2]) <= _PBH_RTOL ||[A, B2]||_2 on the scaled data below.  sigma_min is
# the 2-norm distance to the nearest pair (A + dA, B2 + dB2) for which s is an uncontrollable
# eigenvalue (Paige 1981; Eising 1984), so the test says "uncontrollable unless a relative
# change above 1e-9 of the data is needed to make it so": far above the rounding of the
# computation (n eps ~ 1e-14 on the balanced data, where the eigenvalue s of a simple mode is
# accurate to the same order), and below the ~1e-8 a defective (Jordan) eigenvalue can be
# off by, which would otherwise hide a truly uncontrollable double mode.  A controllable mode
# below 1e-9 would need controller gains ~1e9 times the plant's to move: not stabilisable in
# any practical sense either.
_PBH_RTOL = 1e-9


def _pbh_scaled(A: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(A, M)`` after exact (powers of two) scalings that leave the PBH verdict unchanged:
    unit-norm columns of M (input units are arbitrary), then a state similarity balancing
    ``[[A, M], [0, 0]]`` with M's column norms (as :func:`casbeam.lti.balance`), so that a
    realisation scaled by 1e+-4 is tested like a well-scaled one."""
    from ..lti import balance
    n = A.shape[0]
    cn = np.linalg.norm(M, axis=0)
    cs = np.where(cn > 0.0, 2.0 ** -np.round(np.log2(np.where(cn > 0.0, cn, 1.0))), 1.0)
    Ms = M * cs[None, :]
    G, _t = balance(LTISystem(A, Ms, np.zeros((0, n)), np.zeros((0, Ms.shape[1]))))
    return G.A, G.B


def pbh_check(pl: "Plant") -> None:
    """Raise AssumptionError unless (A, B2) is stabilisable and (C2, A) detectable.

    Both synthesis paths call this before any Riccati equation or SDP; see ``_PBH_RTOL`` for
    the tolerance.
    """
    from ..errors import AssumptionError
    n = pl.A.shape[0]
    if n == 0:
        return
    for M, rows, msg in ((pl.B2, True, "(A, B2) is not stabilisable: mode s = {} is unstable "
                          "(Re s >= 0) and uncontrollable from the control input u"),
                         (pl.C2.T, False, "(C2, A) is not detectable: mode s = {} is unstable "
                          "(Re s >= 0) and unobservable from the measurement y")):
        # detectability of (C2, A) is stabilisability of (A', C2')
        As, Ms = _pbh_scaled(pl.A if rows else pl.A.T, M)
        lam = np.linalg.eigvals(As)
        big = float(np.linalg.norm(np.hstack([As, Ms]), 2))
        # unstable or (to rounding) marginal modes only: the stable ones need no control
        for s in lam[lam.real >= -_PBH_RTOL * max(float(np.linalg.norm(As, 2)), 1e-300)]:
            sv = np.linalg.svd(np.hstack([As - s * np.eye(n), Ms]), compute_uv=False)
            if sv.size < n or sv[n - 1] <= _PBH_RTOL * big:
                sc = s if rows else s.conjugate()
                txt = f"{sc.real:.6g}" if sc.imag == 0 else f"{sc:.6g}"
                raise AssumptionError(msg.format(txt) + "; no controller can stabilise it "
                                      "(by any method)")
