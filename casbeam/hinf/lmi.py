"""LMI H-infinity output-feedback synthesis: Gahinet-Apkarian projected LMIs.

Output feedback (Gahinet & Apkarian 1994, Thm 4.3; Iwasaki & Skelton 1994): with ``N_R`` a basis
of the null space of ``[B2', D12']`` and ``N_S`` one of ``[C2, D21]``, a controller of order n with
``||T_zw||_inf < gamma`` exists iff symmetric R, S satisfy

    diag(N_R, I)' [[A R + R A', R C1', B1], [C1 R, -g I, D11], [B1', D11', -g I]] diag(N_R, I) < 0
    diag(N_S, I)' [[A'S + S A, S B1, C1'], [B1' S, -g I, D11'], [C1, D11, -g I]] diag(N_S, I) < 0
    [[R, I], [I, S]] >= 0,

which are affine in (R, S, g): gamma is minimised directly (one SDP).  No rank assumption on
D12 or D21 (singular problems are fine), but (A, B2) stabilisable and (C2, A) detectable are
checked first (PBH), with the Riccati path's message.

Conditioning.  The plant is balanced (diagonal state similarity) and its control and
measurement channels are scaled to unit norm (the controller absorbs the scalings).  A small
optimum (< 1e-2) is re-solved with z magnified, so that the solver's absolute tolerances do
not decide it; a large one is not rescaled (shrinking z shrinks D12 against B2).  On singular
plants the optimum is an infimum approached as R or S diverge; the SDP is therefore solved with
R, S bounded (a large, stated cap relative to the scaled data) so that the interior-point
solver converges.  If it fails, the disturbance channel is normalised too, then the bound is
tightened, then frequency is scaled by ~||A|| (:mod:`casbeam.hinf._lmi_bounds`), then SCS is
tried; if all fail, a SynthesisError says why and what to try.

Reconstruction.  For a relative back-off ``bo`` the level is ``gamma_opt (1 + bo)`` (never an
absolute term).  The closed-loop Lyapunov matrix X_cl is built from an (R, S) at that level -
the stage-1 point scaled by ``1 + bo`` (free) or a maximal-margin, bounded interior point (one
SDP) - and for fixed X_cl the bounded-real LMI ``Psi + U' Om V + V' Om' U < 0`` has the
closed-form matrix minimiser of :func:`_explicit_controller`.  Every controller is verified on
the original plant by :func:`hinfnorm`; the best verified loop is returned with ``gamma`` equal
to its verified closed-loop norm.  State feedback and multi-model designs are in
:mod:`casbeam.hinf.lmi_multimodel`.

Solver.  With Clarabel the cone program is assembled directly (:mod:`casbeam.hinf._sdp`: no
CVXPY canonicalisation, settings chosen there); SCS goes through CVXPY.  On a regular plant of
order >= 10 the two-Riccati design is tried first and certified by the *decoupled* bound (the
projected LMIs with ``R, S >= 0`` instead of the coupling, a relaxation: a lower bound on the
optimum): within 1e-4 of it, that loop is the result, with no 2n x 2n cone - whose dense KKT
block dominated the coupled SDP - and one verification.  The Riccati margins say which side
binds, so usually one n-sized SDP is solved; where the coupling binds, the coupled SDP runs as
above and the Riccati loop competes with its reconstructions.  CPU-s on the flexible benchmark
plants (benchmarks/bench_hinf.py, one loaded 2-core machine), n = 10 / 20 / 30 / 40: before
0.94 / 1.30 / 15.6 / 29.9; now 0.19 / 0.25 / 1.21 / 4.72 (through CVXPY, coupled SDP:
0.43 / 1.34 / 9.47 / 27.6).  Random regular plants: 0.14 / 0.96 / 7.07 / 46.6 (CVXPY 0.17 /
2.26 / 13.1 / 41.3); at n = 40 the coupling binds there and the coupled SDP (18 iterations of
~2.4 CPU-s, the 2n x 2n cone's dense KKT block) is what remains.  On a singular plant of
order >= 10 the same certificate is tried with the bound of the side whose channel is regular
and the regularised Riccati loops (:func:`_singular_certificate`; COMPleib DLR3, n = 40:
113 -> 27 CPU-s, same loop).  Once a verified loop exists, the reconstruction SDPs stop at a
CPU budget (_SDP_BUDGET, stated in diagnostics["stopped"]; IH, n = 21: 108 -> 57 CPU-s).
A loop still far above gamma_opt continues the regularisation to eps 1e-7 ... 1e-12
(IH: loop 1.7155e-4 -> 2.2362e-9, gamma_opt 1.06e-8; 57 -> 47 CPU-s, no stage-3 SDP).
On a singular plant the regular side's bound is a Hamiltonian bisection (the same number as
its SDP, without the cone; the SDP only as a fallback): COMPleib CSE2 (n = 60) no answer in
200 -> 15 CPU-s (its R-side SDP ended in NumericalError after 52 CPU-s), CM1 / CM1_IS 13.5 /
14.8 -> 0.50 / 0.41 CPU-s without SCS; JE2's coupled SDP is solved by Clarabel at the
frequency-scaled retry (it was SCS's).
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import scipy.linalg as sla

from .. import _threads
from .._validate import real_scalar
from ..errors import InaccurateSolutionWarning, SynthesisError
from ..lti import LTISystem
from . import _lmi_bounds, _sdp
from ._common import (HinfResult, Plant, as_partitioned, balanced, pbh_check,
                      precisely_verified, restore_d22, result, verify)
from ._sdp import SolverFailed as _SolverFailed
from ._sdp import null as _null
from .riccati import hinfsyn_riccati

__all__ = ["hinfsyn_lmi"]

_SOLVERS = ("CLARABEL", "SCS")
_BACKOFFS = (1e-4, 1e-3, 1e-2, 0.1, 0.3, 1.0)
#: back-offs of the free reconstruction from the stage-1 point (one hinfnorm each)
_EXPLICIT_BACKOFFS = (1e-6, 1e-5, 1e-4, 1e-3, 1e-2)
#: back-offs of the SDP reconstruction (one SDP + one hinfnorm each), tried in turn until the
#: verified loop is within _GOOD of gamma_opt
_SDP_BACKOFFS = (1e-5, 1e-4, 1e-3, 1e-2, 0.1, 0.3, 1.0)
#: a verified loop this close (relative) to the SDP optimum ends the search
_GOOD = 1e-4
#: bound on eig(R), eig(S) of the scaled problem (see the module docstring); divergence beyond
#: it is what makes interior-point solvers stall on singular plants
_CAP = 1e8
#: relative regularisations of the regularised reconstruction (channels scaled to unit norm)
_REG_EPS = (1e-3, 1e-4, 1e-5, 1e-6, 1e-2)
#: continued, smaller ones when the best loop is still far above gamma_opt (step 2b)
_REG_EPS_FINE = (1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12)
#: state-term regularisations, only when every plain one has an imaginary-axis zero
_REG_EPS_X = (1e-2, 1e-4, 1e-6)
#: Clarabel is called on the cone program assembled by casbeam.hinf._sdp (no CVXPY
#: canonicalisation); False routes it through CVXPY as before (the tests compare the two)
_DIRECT_CLARABEL = True
#: from this order on, a regular plant is first tried with the decoupled SDP bound and one
#: Riccati design (see _bound_certificate); below it the coupled SDP costs < 0.1 CPU-s and
#: its closed-form reconstruction is kept as the design
_FAST_MIN_ORDER = 10
#: CPU-s: once a verified loop exists, a reconstruction SDP (stage 3) is started only if the
#: synthesis' CPU time so far plus one more SDP (costed as the last stage-1 solve) stays within
#: this.  Each is one interior-point solve of stage 1's size (~10 CPU-s at n = 21 on IH, where
#: seven of them, with their failing fixed-Lyapunov fallbacks, took 60 of 108 CPU-s and none
#: improved the loop); skipping them is stated in diagnostics["stopped"] and by an
#: InaccurateSolutionWarning when the returned loop is not within _GOOD of gamma_opt
_SDP_BUDGET = 60.0


def _level(gamma_opt: float, bo: float) -> float:
    """LMI level for a relative back-off (a 1e-12 floor only where gamma_opt rounds to 0)."""
    return max(gamma_opt, 1e-12) * (1.0 + bo)


def _cvxpy():
    try:
        import cvxpy as cp
    except ImportError as exc:  # pragma: no cover
        raise ImportError("the LMI method needs cvxpy: pip install cvxpy clarabel") from exc
    return cp


_DIRECT = None


def _direct_method() -> str:
    """Clarabel's faer LDL^T if this build has it, else its default (QDLDL)."""
    global _DIRECT
    if _DIRECT is None:
        try:
            import clarabel
            import scipy.sparse as sp
            st = clarabel.DefaultSettings()
            st.direct_solve_method, st.verbose = "faer", False
            clarabel.DefaultSolver(sp.csc_matrix((1, 1)), np.ones(1), sp.csc_matrix(-np.ones((1, 1))),
                                   np.zeros(1), [clarabel.NonnegativeConeT(1)], st)
            _DIRECT = "faer"
        except Exception:  # noqa: BLE001 - any failure: the build has no faer
            _DIRECT = "qdldl"
    return _DIRECT


def _check_solver(solver: str) -> str:
    if not isinstance(solver, str) or solver.upper() not in _SOLVERS:
        raise ValueError(f"solver must be one of {_SOLVERS}, got {solver!r}")
    return solver.upper()


def _sym(M):
    return 0.5 * (M + M.T)


def _solve(prob, solver: str, what: str, timing: dict, options: dict) -> str:
    """Solve a CVXPY problem, accumulate compile/solve times, map bad statuses to errors."""
    cp = _cvxpy()
    opts = dict(options)
    if solver == "CLARABEL":
        opts = _sdp.settings(opts, _direct_method())     # the settings' reasons are there
    if solver == "SCS":
        opts.setdefault("eps_abs", 1e-7)
        opts.setdefault("eps_rel", 1e-7)
        opts.setdefault("max_iters", 50000)
    try:
        with warnings.catch_warnings():
            # CVXPY's generic "may be inaccurate" warning is replaced by ours below
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            prob.solve(solver=solver, **opts)
    except cp.error.SolverError as exc:
        raise _SolverFailed(f"LMI {what}: solver {solver} failed ({exc})") from None
    timing["compile_time"] = timing.get("compile_time", 0.0) + float(prob.compilation_time or 0.0)
    st = prob.solver_stats
    timing["solver_time"] = timing.get("solver_time", 0.0) + float(st.solve_time or 0.0)
    timing.setdefault("solver", st.solver_name)
    timing["sdp_iterations"] = timing.get("sdp_iterations", 0) + int(st.num_iters or 0)
    status = prob.status
    if status == cp.OPTIMAL_INACCURATE:
        warnings.warn(f"LMI {what}: {solver} reports 'optimal_inaccurate'; the closed loop is "
                      "verified independently anyway", InaccurateSolutionWarning, stacklevel=3)
    elif status != cp.OPTIMAL:
        raise _SolverFailed(f"LMI {what}: solver {solver} returned status '{status}'")
    return status


def _of_lmis(cp, pl: Plant, R, S, g):
    """Projected LMI expressions (each must be negative definite) and the coupling matrix."""
    n, m1, _m2, p1, _p2 = pl.dims
    A, B1, B2, C1, C2, D11, D12, D21 = pl.A, pl.B1, pl.B2, pl.C1, pl.C2, pl.D11, pl.D12, pl.D21
    NR = _null(np.hstack([B2.T, D12.T]))          # (n + p1) x kR
    NS = _null(np.hstack([C2, D21]))              # (n + m1) x kS
    exprs = []
    if NR.shape[1]:
        TR = sla.block_diag(NR, np.eye(m1))
        MR = cp.bmat([[A @ R + R @ A.T, R @ C1.T, B1],
                      [C1 @ R, -g * np.eye(p1), D11],
                      [B1.T, D11.T, -g * np.eye(m1)]])
        exprs.append(_sym(TR.T @ MR @ TR))
    else:  # pragma: no cover - only when [B2' D12'] has full column rank n + p1
        exprs.append(-g * np.eye(m1))
    if NS.shape[1]:
        TS = sla.block_diag(NS, np.eye(p1))
        MS = cp.bmat([[A.T @ S + S @ A, S @ B1, C1.T],
                      [B1.T @ S, -g * np.eye(m1), D11.T],
                      [C1, D11, -g * np.eye(p1)]])
        exprs.append(_sym(TS.T @ MS @ TS))
    cpl = cp.bmat([[R, np.eye(n)], [np.eye(n), S]])
    return exprs, _sym(cpl)


def _explicit_controller(pl: Plant, X: np.ndarray, g: float) -> LTISystem:
    """Full-order controller for a fixed closed-loop Lyapunov matrix ``X`` in closed form.

    The bounded-real LMI of the closed loop is ``Psi + U' Om V + V' Om' U < 0`` with
    ``Om = [[AK, BK], [CK, DK]]`` (Gahinet & Apkarian 1994, eq. 3.4).  With ``U' = Q1 Ru``
    (QR) and ``Q2`` spanning ``ker U``, the Schur complement on the ``Q2'Psi Q2 < 0`` block
    turns it into ``L(T) = L0 + T H + H'T' + T G T' < 0`` in ``T = Ru Om`` (``G >= 0``), whose
    matrix minimiser is ``T = -H' G^+``: no SDP is needed (the projection conditions on
    ``(R, S)`` are what make ``L(T) < 0`` attainable).  The result is verified by the caller.
    """
    n, m1, m2, p1, p2 = pl.dims
    A0, B0, C0, Bb, Cb, D12b, D21b = _sdp.augmented(pl)
    psi = np.block([[A0.T @ X + X @ A0, X @ B0, C0.T],
                    [B0.T @ X, -g * np.eye(m1), pl.D11.T],
                    [C0, pl.D11, -g * np.eye(p1)]])
    U = np.hstack([Bb.T @ X, np.zeros((n + m2, m1)), D12b.T])
    V = np.hstack([Cb, D21b, np.zeros((n + p2, p1))])
    r = U.shape[0]
    Q, Ru = np.linalg.qr(U.T, mode="complete")
    Ru = Ru[:r]
    pt = Q.T @ psi @ Q
    p12, p22 = pt[:r, r:], _sym(pt[r:, r:])
    try:
        c22 = np.linalg.cholesky(-p22)            # the ker-U projection must be negative definite
    except np.linalg.LinAlgError:
        raise SynthesisError("explicit controller: the projected LMI is not negative definite at "
                             f"gamma = {g:.6g}") from None
    V1, V2 = V @ Q[:, :r], V @ Q[:, r:]
    W = sla.cho_solve((c22, True), np.hstack([p12.T, V2.T]))    # (-p22)^-1 [p21, V2']
    H = V1 + V2 @ W[:, :r]
    G = _sym(V2 @ W[:, r:])
    T = -np.linalg.lstsq(G, H, rcond=1e-14)[0].T
    Om = sla.solve_triangular(Ru, T)
    if not np.all(np.isfinite(Om)):
        raise SynthesisError(f"explicit controller: non-finite controller at gamma = {g:.6g}")
    return LTISystem(Om[:n, :n], Om[:n, n:], Om[n:, :n], Om[n:, n:])


def _xcl_from_rs(R: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Closed-loop Lyapunov matrix with 11 blocks S (of X) and R (of X^-1), N M' = I - S R."""
    n = R.shape[0]
    U, sv, Vt = np.linalg.svd(np.eye(n) - S @ R)
    N = U * np.sqrt(sv)[None, :]
    M = Vt.T * np.sqrt(sv)[None, :]
    Pi1 = np.block([[R, np.eye(n)], [M.T, np.zeros((n, n))]])
    Pi2 = np.block([[np.eye(n), S], [np.zeros((n, n)), N.T]])
    X = np.linalg.solve(Pi1.T, Pi2.T).T          # X Pi1 = Pi2
    return 0.5 * (X + X.T)


def _caps(cp, R, S, cap: float) -> list:
    """``trace(R), trace(S) <= cap n`` written with unit right-hand sides.

    Written as ``trace(R) <= 1e8 n`` the bound puts a 1e9 entry into the cone program's
    right-hand side, beyond what Clarabel's equilibration (row scalings within 1e+-4) can
    even out: its starting point and barrier parameter are then set by the cap (mu_0 ~ 3e8)
    instead of the LMIs, and the iteration count went from 19-21 to 45-51 (n = 20; one random
    plant ended 'optimal_inaccurate').  Dividing the row by ``cap n`` is the same constraint.
    """
    n = R.shape[0]
    return [cp.trace(R) * (1.0 / (cap * n)) <= 1.0, cp.trace(S) * (1.0 / (cap * n)) <= 1.0]


def _projected_interior(cp, pls, gb, cap, solver, timing, opts):
    """Maximal-margin (R, S) of the projected LMIs of every plant at level gb (bounded)."""
    if solver == "CLARABEL" and _DIRECT_CLARABEL:
        return _sdp.projected_interior(pls, gb, cap, timing, _sdp.settings(opts, _direct_method()))
    cp = cp or _cvxpy()
    n = pls[0].dims[0]
    R, S, s = cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True), cp.Variable()
    cons = []
    for pl in pls:
        exprs, cpl = _of_lmis(cp, pl, R, S, gb)
        cons += [E << -s * np.eye(E.shape[0]) for E in exprs]
    cons += [cpl >> s * np.eye(2 * n)] + _caps(cp, R, S, cap)
    _solve(cp.Problem(cp.Maximize(s), cons), solver, "projected back-off", timing, opts)
    if not s.value > 0:
        raise SynthesisError(f"LMI back-off: no interior point at gamma = {gb:.6g}")
    return np.asarray(R.value), np.asarray(S.value)


def _fixed_lyapunov_controller(cp, pls, X, eps, solver, timing, opts):
    """Common controller [[AK, BK], [CK, DK]] minimising gamma with the closed-loop Lyapunov
    matrix X fixed (the bounded-real LMI is then affine in the controller), D22 = 0."""
    n, m1, m2, p1, p2 = pls[0].dims
    if solver == "CLARABEL" and _DIRECT_CLARABEL:
        O, g = _sdp.fixed_lyapunov(pls, X, eps, timing, _sdp.settings(opts, _direct_method()))
        return LTISystem(O[:n, :n], O[:n, n:], O[n:, :n], O[n:, n:]), float(g)
    cp = cp or _cvxpy()
    Om, g2 = cp.Variable((n + m2, n + p2)), cp.Variable()
    cons = []
    for pl in pls:
        A0, B0, C0, Bb, Cb, D12b, D21b = _sdp.augmented(pl)
        Acl = A0 + Bb @ Om @ Cb
        Bcl = B0 + Bb @ Om @ D21b
        Ccl = C0 + D12b @ Om @ Cb
        Dcl = pl.D11 + D12b @ Om @ D21b
        brl = cp.bmat([[Acl.T @ X + X @ Acl, X @ Bcl, Ccl.T],
                       [Bcl.T @ X, -g2 * np.eye(m1), Dcl.T],
                       [Ccl, Dcl, -g2 * np.eye(p1)]])
        cons.append(_sym(brl) << -eps * np.eye(2 * n + m1 + p1))
    _solve(cp.Problem(cp.Minimize(g2), cons), solver, "fixed-Lyapunov controller", timing, opts)
    O = np.asarray(Om.value)
    return LTISystem(O[:n, :n], O[:n, n:], O[n:, :n], O[n:, n:]), float(g2.value)


# ------------------------------------------------------------------ output-feedback synthesis


def _pbh_check(pl: Plant) -> None:
    """Stabilisability of (A, B2) and detectability of (C2, A): the PBH test shared with the
    Riccati path (:func:`casbeam.hinf._common.pbh_check`), same tolerance and wording."""
    pbh_check(pl)


def _pow2(x: np.ndarray) -> np.ndarray:
    """Scalings 1 / x rounded to powers of two (exact in floating point), 1 where x = 0."""
    x = np.asarray(x, float)
    return np.where(x > 0, 2.0 ** -np.round(np.log2(np.where(x > 0, x, 1.0))), 1.0)


def _scaled(pl: Plant, cz: float, wnorm: bool = False, alpha: float = 1.0
            ) -> tuple[Plant, np.ndarray, np.ndarray, float]:
    """Balanced plant with unit-norm control/measurement channels and z divided by ``cz``.

    Returns ``(plant, su, sy, c)``: a controller K' of the scaled plant gives ``K = diag(su) K'
    diag(sy)`` for the original one (:func:`_unscale`), and gamma = c gamma'.  With ``wnorm`` w
    is divided by one power of two ``cw`` too (a scalar: the problem is the same up to
    ``c = cz cw``; not by default, as it can make a small D21 relatively smaller and the SDP
    less accurate).  ``alpha`` != 1 scales frequency first (:func:`_lmi_bounds.freq_scaled`).
    """
    p = balanced(_lmi_bounds.freq_scaled(pl, alpha))
    cw = 1.0
    if wnorm:
        cw = 1.0 / _pow2(np.max(np.linalg.norm(np.vstack([p.B1, p.D21]), axis=0), initial=0.0))
        p = balanced(Plant(p.A, p.B1 / cw, p.B2, p.C1, p.C2, p.D11 / cw, p.D12, p.D21 / cw,
                           p.D22))
    C1, D11, D12 = p.C1 / cz, p.D11 / cz, p.D12 / cz
    su = _pow2(np.linalg.norm(np.vstack([p.B2, D12]), axis=0))
    sy = _pow2(np.linalg.norm(np.hstack([p.C2, p.D21]), axis=1))
    return (Plant(p.A, p.B1, p.B2 * su, C1, sy[:, None] * p.C2, D11, D12 * su,
                  sy[:, None] * p.D21, p.D22), su, sy, float(cz * cw))


def _min_gamma(cp, pl: Plant, solver: str, timing: dict, opts: dict, cap: float):
    """Stage 1: minimal gamma over the projected LMIs with R, S bounded; (g, R, S, status)."""
    if solver == "CLARABEL" and _DIRECT_CLARABEL:
        return _sdp.min_gamma(pl, cap, timing, _sdp.settings(opts, _direct_method()))
    cp = cp or _cvxpy()
    n = pl.dims[0]
    R, S, g = cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True), cp.Variable()
    exprs, cpl = _of_lmis(cp, pl, R, S, g)
    # non-strict: the optimum is an infimum anyway; strictness comes from the back-off
    cons = [E << 0 for E in exprs] + [cpl >> 0] + _caps(cp, R, S, cap)
    status = _solve(cp.Problem(cp.Minimize(g), cons), solver, "gamma minimisation", timing, opts)
    return float(g.value), np.asarray(R.value), np.asarray(S.value), status


def _gain_floor(cl: LTISystem, npts: int = 200) -> float:
    """Largest ``sigma_max(G(jw))`` on a grid spanning the poles (an attained gain)."""
    A, B, C, D = cl.matrices()
    n = A.shape[0]
    if n == 0:
        return float(np.linalg.norm(D, 2)) if D.size else 0.0
    _, (s, _p) = sla.matrix_balance(A, permute=False, separate=True)
    A, B, C = A * (1 / s)[:, None] * s[None, :], B / s[:, None], C * s[None, :]
    lam = np.abs(np.linalg.eigvals(A))
    w = np.concatenate([[0.0], np.abs(np.linalg.eigvals(A).imag),
                        np.geomspace(max(lam.min(), 1e-12) / 10, max(lam.max(), 1e-12) * 10, npts)])
    I = np.eye(n)
    g = [np.linalg.norm(C @ np.linalg.solve(1j * x * I - A, B) + D, 2) for x in w]
    return float(max(max(g), np.linalg.norm(D, 2) if D.size else 0.0))


def _unscale(K: LTISystem, scale, D22) -> LTISystem:
    """A controller of :func:`_scaled`'s plant (``scale = (su, sy[, alpha])``) as one of the
    original plant: channel scalings and frequency scaling undone, D22 restored."""
    su, sy = scale[0], scale[1]
    Ak, Bk, Ck, Dk = K.matrices()
    K = LTISystem(Ak, Bk * sy[None, :], su[:, None] * Ck, su[:, None] * Dk * sy[None, :])
    return restore_d22(_lmi_bounds.freq_unscaled(K, scale[2] if len(scale) > 2 else 1.0), D22)


def _regularised_riccati(base: Plant, eps: float, scale, D22, eps_x: float = 0.0):
    """The central Riccati controller of the regularised ``base`` (:func:`casbeam.hinf._lmi_bounds.regularised`),
    in the original plant's channels (``scale`` undone by :func:`_unscale`): (result,
    controller)."""
    r = hinfsyn_riccati(_lmi_bounds.regularised(base, eps, eps_x).to_lti(), base.dims[4],
                        base.dims[2], gamma_tol=1e-7)
    return r, _unscale(r.controller, scale, D22)


def _controller_of(pl: Plant, X: np.ndarray, g: float, scale, D22) -> LTISystem:
    return _unscale(_explicit_controller(pl, X, g), scale, D22)


def _is_regular(pl: Plant) -> bool:
    """D12 of full column rank and D21 of full row rank (sigma_min > 1e-6 of the unit-norm
    channels): the plain two-Riccati formulas apply."""
    _n, _m1, m2, p1, p2 = pl.dims
    d12 = np.linalg.svd(pl.D12, compute_uv=False) if m2 else np.ones(1)
    d21 = np.linalg.svd(pl.D21, compute_uv=False) if p2 else np.ones(1)
    return (p1 >= m2 and pl.D21.shape[1] >= p2 and d12.size == m2 and d21.size == p2
            and d12.min() > 1e-6 and d21.min() > 1e-6)


def _bound_certificate(Porig, pl_nod: Plant, nmeas: int, ncon: int, timing: dict, opts: dict,
                       t0: float) -> tuple[HinfResult | None, tuple | None]:
    """One Riccati design certified by the decoupled SDP bound: ``(result, None)``; else
    ``(None, (norm, K, closed loop))`` with the verified Riccati loop, or ``(None, None)``.

    The two projected LMIs with ``R, S >= 0`` in place of the coupling are a relaxation of
    stage 1, so their optimum ``lb`` bounds gamma_opt from below; the two-Riccati design of a
    regular plant is a verified loop, an upper bound.  When the loop is within _GOOD (1e-4) of
    ``lb``, it is within 1e-4 of the LMI optimum and is returned, with one verification and
    without the 2n x 2n coupling cone, whose dense KKT block costs most of the coupled SDP
    (n = 30 flexible plant: 13.1 CPU-s coupled, 2.5 s the two decoupled SDPs; measured).
    Singular plants go to :func:`_singular_certificate`; a bound below 1e-6 is not used (the
    coupled path rescales those); any failure falls through to the coupled SDP.
    """
    pl, _su, _sy, c_g = _scaled(pl_nod, 1.0)
    if not _is_regular(pl):
        return _singular_certificate(Porig, pl, pl_nod, _su, _sy, c_g, nmeas, ncon, timing,
                                     opts, t0)
    try:
        r = hinfsyn_riccati(Porig, nmeas, ncon, gamma_tol=1e-7)
    except (SynthesisError, ValueError, np.linalg.LinAlgError):
        return None, None
    nrm, cl = r.closed_loop_norm, r.closed_loop      # verified by the Riccati path itself
    if not precisely_verified(cl):
        nrm = max(nrm, _gain_floor(cl))
    seed = (nrm, r.controller, cl)
    # the Riccati condition closest to failing at the design says which LMI binds: X (its
    # Hamiltonian) <-> the R-LMI (projection on ker [B2' D12']), Y <-> the S-LMI, rho(XY) <->
    # the coupling, when no decoupled bound can certify (measured on the flexible n = 10..40
    # and random regular n = 10..30 plants: the argmin named the binding side every time).
    # The order only saves SDPs; the certificate below is checked whatever it is.
    d = r.diagnostics
    mx, my, mr = (d.get(k, 0.0) for k in ("x_hamiltonian_margin", "y_hamiltonian_margin",
                                          "rho_margin"))
    if mr < min(mx, my):
        return None, seed
    try:
        lb = _sdp.decoupled_bound(pl, _CAP, timing, _sdp.settings(opts, _direct_method()),
                                  sides="RS" if mx <= my else "SR",
                                  stop=nrm / (c_g * (1.0 + _GOOD)))
    except (SynthesisError, ValueError, np.linalg.LinAlgError):
        return None, seed
    # a bound down to 1e-6 is accepted (was 1e-2): the loop is the two-Riccati optimum (gamma_tol
    # 1e-7), which on a regular plant is the LMI optimum, and the bound confirms it to the
    # solver's absolute gap tolerance (1e-8).  LAH (n = 48, loop 5.37272e-5): R-side bound
    # 5.37284e-5 in 10 CPU-s, where the coupled path (bound skipped, z magnified: the SDP fails
    # with NumericalError at z x 1.6e4) ran over 200 CPU-s; magnifying z for the bound fails too
    if not (lb >= 1e-6 and nrm <= lb * c_g * (1.0 + _GOOD)):
        return None, seed
    diag = {"gamma_opt": lb * c_g, "gamma_upper": nrm, "backoff": nrm / (lb * c_g) - 1.0,
            "lmi_level": nrm, "reconstruction": "Riccati, certified by the decoupled SDP bound",
            "performance_scaling": c_g, "solver": "CLARABEL", "sdp_retries": [], **timing}
    return result(nrm, r.controller, cl, nrm, "lmi", time.perf_counter() - t0, "optimal",
                  diag), None


def _singular_certificate(Porig, pl: Plant, pl_nod: Plant, su, sy, c_g: float, nmeas: int,
                          ncon: int, timing: dict, opts: dict, t0: float):
    """The decoupled-bound certificate on a singular plant, with regularised Riccati loops.

    Only the side whose channel is regular is bounded (the R-LMI if D12 has full column rank,
    else the S-LMI if D21 has full row rank; neither: no certificate): the singular side's
    relaxation goes to ~0 (DLR3, D21 = 0: S-side 0.0018 in 83 CPU-s, R-side 82.68197325 in
    24 CPU-s against the coupled SDP's 82.68197325 in 112 CPU-s).  That side's optimum is
    the Hamiltonian bisection of :func:`casbeam.hinf._lmi_bounds.regular_side_bound` (DLR3:
    82.6819732 in 0.13 CPU-s), the SDP only where it gives no bound.  Then the regularised
    reconstructions of the coupled path (``z += eps u, y += eps v``, scaled and user units)
    are verified until one is within _GOOD of the bound.  ``(result, None)`` or
    ``(None, None)``: an uncertified loop is not handed on, as below an inaccurate SDP
    optimum it would end the coupled path's search (AC18: 5.490 at eps = 1e-3 against SCS's
    gamma_opt 5.65, where the search goes on to 5.384 at eps = 1e-6).
    """
    _n, _m1, m2, p1, p2 = pl.dims
    d12 = np.linalg.svd(pl.D12, compute_uv=False) if m2 else np.ones(1)
    d21 = np.linalg.svd(pl.D21, compute_uv=False) if p2 else np.ones(1)
    side = ("R" if p1 >= m2 and d12.size == m2 and d12.min() > 1e-6 else
            "S" if pl.D21.shape[1] >= p2 and d21.size == p2 and d21.min() > 1e-6 else None)
    if side is None:
        return None, None
    try:
        lb, how_lb = _lmi_bounds.regular_side_bound(pl, side), "Riccati"
    except (ValueError, np.linalg.LinAlgError):
        lb = None
    if lb is None:
        try:
            lb, how_lb = _sdp.decoupled_bound(pl, _CAP, timing,
                                              _sdp.settings(opts, _direct_method()),
                                              sides=side), "SDP"
        except (SynthesisError, ValueError, np.linalg.LinAlgError):
            return None, None
    if not lb >= 1e-2:
        return None, None
    D22 = np.asarray(Porig.D, float)[-nmeas:, -ncon:] if nmeas and ncon else np.zeros((p2, m2))
    ones = (np.ones(m2), np.ones(p2))
    for eps in _REG_EPS:
        for base, scale, c_b, tag in ((pl, (su, sy), c_g, ""),
                                      (pl_nod, ones, 1.0, ", user units")):
            try:
                r, K = _regularised_riccati(base, eps, scale, D22)
                ok, cl, nrm, _why = verify(Porig, K, nmeas, ncon, np.inf)
            except (SynthesisError, ValueError, np.linalg.LinAlgError):
                continue
            if not ok:
                continue
            if not precisely_verified(cl):
                nrm = max(nrm, _gain_floor(cl))
            how = f"regularised Riccati (eps = {eps:g}{tag})"
            if nrm <= lb * c_g * (1.0 + _GOOD):
                how += f", certified by the decoupled {how_lb} bound ({side} side)"
                diag = {"gamma_opt": lb * c_g, "gamma_upper": nrm,
                        "backoff": nrm / (lb * c_g) - 1.0, "lmi_level": nrm,
                        "reconstruction": how, "performance_scaling": c_g,
                        "solver": "CLARABEL" if how_lb == "SDP" else "none (Riccati bound)",
                        "sdp_retries": [], **timing}
                return result(nrm, K, cl, nrm, "lmi", time.perf_counter() - t0, "optimal",
                              diag), None
            if eps == _REG_EPS[0] and not tag and nrm > 1.01 * lb * c_g:
                # the regularisation moves the loop by ~eps (CSE2, CM1, CM1_IS, DLR3: the
                # first loop 1e-8 .. 4e-6 above the bound); 1e-2 above it, the coupling
                # separates them (JE2: 42.35 against the R-side 37.38), and the smaller eps
                # are the coupled path's stage 2 anyway
                return None, None
    return None, None


@_threads.limited
def hinfsyn_lmi(P, nmeas: int, ncon: int, *, solver: str = "CLARABEL", backoff: float | None = None,
                solver_options: dict | None = None) -> HinfResult:
    """H-infinity output-feedback synthesis by the Gahinet-Apkarian projected LMIs.

    Use through :func:`casbeam.hinfsyn` (``method="lmi"``); see the module docstring for the
    formulation, the scalings and the reconstruction.

    Parameters
    ----------
    P : LTISystem, python-control StateSpace or (A, B, C, D)
        Generalized plant ``[w; u] -> [z; y]`` (continuous time; any D22).
    nmeas, ncon : int
        Numbers of measurements (last outputs) and controls (last inputs).
    solver : {"CLARABEL", "SCS"}
        SDP solver: Clarabel on the directly assembled cone program, or SCS through CVXPY.
    backoff : float, optional
        One relative gamma back-off (dimensionless, in [0, 1]) instead of the default search
        (the free reconstruction at 1e-6 ... 1e-2, then SDP reconstructions at 1e-5 ... 1, in
        turn, until a verified loop is within 1e-4 of the SDP optimum or meets its level).
    solver_options : dict, optional
        Passed to the solver.

    Returns
    -------
    HinfResult
        ``gamma`` is the independently computed norm of the returned (stable) closed loop.
        ``diagnostics``: ``gamma_opt`` (SDP optimum, original units: a lower bound up to the
        solver accuracy), ``backoff``, ``lmi_level``, ``reconstruction`` (``"explicit"`` from the
        stage-1 point, ``"regularised Riccati (eps = ...)"``, ``"interior point"``,
        ``"fixed Lyapunov matrix"``, ``"Riccati, certified by the decoupled SDP bound"`` or
        ``"regularised Riccati (...), certified by the decoupled Riccati bound (R side)"`` -
        then ``gamma_opt`` is that bound and ``gamma_upper`` the loop - or ``"Riccati (regular
        plant)"``), ``performance_scaling``, the solver name (``"none (Riccati bound)"`` when
        no SDP was solved), its setup/solve times (s) and iterations.

    Raises
    ------
    AssumptionError
        (A, B2) not stabilisable or (C2, A) not detectable (the unstable mode is named).
    SynthesisError
        The SDP could not be solved accurately, or no reconstructed controller stabilises.

    Examples
    --------
    >>> import numpy as np
    >>> P = ([[0.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...      [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    >>> r = hinfsyn_lmi(P, 1, 1)
    >>> bool(abs(r.gamma - np.sqrt(2)) < 1e-4)
    True
    """
    cp = None                      # CVXPY is imported only where it is used (SCS, tests)
    t0, c0 = time.perf_counter(), time.process_time()
    solver0 = solver = _check_solver(solver)
    opts = dict(solver_options or {})
    if solver == "CLARABEL":
        _sdp.settings(opts, "qdldl")          # a misspelt option is the user's error, not a retry
    opts0 = dict(opts)
    bos = None if backoff is None else (real_scalar("backoff", backoff, low=0.0, high=1.0),)
    Porig, pl0 = as_partitioned(P, nmeas, ncon)
    _pbh_check(pl0)
    D22 = pl0.D22.copy()
    pl_nod = Plant(pl0.A, pl0.B1, pl0.B2, pl0.C1, pl0.C2, pl0.D11, pl0.D12, pl0.D21,
                   np.zeros_like(D22))
    timing: dict = {}
    if (solver == "CLARABEL" and _DIRECT_CLARABEL and bos is None
            and pl_nod.dims[0] >= _FAST_MIN_ORDER):
        fast, seed = _bound_certificate(Porig, pl_nod, nmeas, ncon, timing, opts, t0)
        if fast is not None:
            return fast
    else:
        seed = None
    # fallbacks when the SDP solver fails, in turn: normalise the disturbance channel too
    # (AC18: |B1| ~ 360), tighten the bound on R, S (divergence), scale frequency by ~||A||
    # (JE2, CM1: ||A|| ~ 5e2, 3e2 against unit-norm channels; NumericalError at iteration 1
    # on JE2, solved in 36 iterations at alpha = 512), then SCS (first order)
    alphas = _lmi_bounds.freq_factors(pl_nod, balanced(pl_nod).A)
    ladder = ([(False, _CAP, solver, 1.0), (True, _CAP, solver, 1.0), (True, 1e4, solver, 1.0)]
              + [(False, _CAP, solver, a) for a in alphas] + [(True, 1e4, "SCS", 1.0)]
              if solver == "CLARABEL" else [(False, _CAP, solver, 1.0)])
    cz, tried, rescales, step = 1.0, [], 0, 0
    while True:
        wnorm, cap, solver, alpha = ladder[step]
        if solver == "SCS":
            # the first-order fallback gets a budget proportional to what Clarabel used
            # (3x, 5 ... 60 s), and says so: it must not silently eat a minute
            budget = float(min(60.0, max(5.0, 3.0 * (time.perf_counter() - t0))))
            opts.setdefault("time_limit_secs", budget)
            warnings.warn(f"LMI synthesis: Clarabel failed ({'; '.join(tried)}); trying SCS "
                          f"with a {budget:.0f} s limit", InaccurateSolutionWarning,
                          stacklevel=3)
        pl, su, sy, c_g = _scaled(pl_nod, cz, wnorm, alpha)
        sc = (su, sy, alpha)
        c_sdp = time.process_time()
        try:
            g1, R1, S1, status = _min_gamma(cp, pl, solver, timing, opts, cap)
            c_sdp = time.process_time() - c_sdp        # the cost of one SDP of this size
        except _SolverFailed as exc:
            tried.append(str(exc))
            step += 1
            if step < len(ladder):
                continue
            raise SynthesisError(
                "LMI synthesis: the SDP could not be solved accurately (" + "; ".join(tried) +
                "). The plant data may be degenerate at this scale (near-uncontrollable or "
                "near-unobservable modes, entries spanning many decades). Hint: remove the "
                "nearly uncontrollable/unobservable modes (minimal realisation), rescale the "
                "physical units, or try method='riccati' with regularize=...") from None
        # a small optimum is re-solved with z magnified (1e3-fold per attempt at most, 1e4 in
        # all: an optimum that really is 0 must not blow z up), so that the solver's absolute
        # tolerances do not decide it (AC1: 9.5e-7 -> 2.6e-10).  A large one is left alone:
        # shrinking z shrinks D12 against B2 and makes the problem nearly singular (HF2D13,
        # gamma 1e5: the SDP optimum was 4x off with z / 1e5)
        new = max(cz * max(g1, 1e-3), 1e-4)
        if rescales < 3 and g1 < 1e-2 and not tried and new != cz:
            cz, rescales = new, rescales + 1
            continue
        break
    gamma_opt = g1 * c_g
    best, last = None, "no candidate"
    if seed is not None:
        # the uncertified Riccati loop of _bound_certificate competes with the SDP's own
        # (f10: the coupled optimum is 2e-4 above the Riccati one, its loops are too)
        best = (seed[0], seed[1], seed[2], seed[0] / gamma_opt - 1.0 if gamma_opt > 0 else np.inf,
                seed[0], "Riccati (regular plant)")

    def consider(K, bo, gb, how):
        nonlocal best, last
        ok, cl, nrm, why = verify(Porig, K, nmeas, ncon, np.inf)
        if not ok:
            last = why
            return
        # a second, cheap look at the gain (balanced, LU solves on a grid): a level-set norm
        # misled by a stiff loop must not certify a gamma below an attained gain
        if not precisely_verified(cl):        # (extended precision: its own sampling)
            nrm = max(nrm, _gain_floor(cl))
        if best is None or nrm < best[0]:
            best = (nrm, K, cl, bo, gb * c_g, how)

    def done(bo):
        return best is not None and (best[0] <= gamma_opt * (1 + _GOOD)
                                     or best[0] <= _level(gamma_opt, bo) * (1 + 1e-6))

    # 1) free: the stage-1 point scaled by c = 1 + bo satisfies the projected LMIs at
    # c * g1 and the coupling strictly (S - R^-1 >= (c - 1/c) R^-1)
    for bo in (_EXPLICIT_BACKOFFS if bos is None else bos):
        if done(0.0):
            break          # the Riccati seed is already within _GOOD: nothing more to verify
        gb, c = _level(g1, bo), 1.0 + max(bo, 1e-9)
        try:
            consider(_controller_of(pl, _xcl_from_rs(c * R1, c * S1), gb, sc, D22), bo, gb,
                     "explicit")
        except (SynthesisError, np.linalg.LinAlgError) as exc:
            last = str(exc)
        if done(bo):
            # smallest back-off first: a verified loop within _GOOD of gamma_opt (or at its
            # level) is as good as a larger back-off can give; on regular plants this is the
            # first candidate, so one controller is verified instead of five
            break
    # 2) regularised reconstruction: z += eps u, y += eps v makes the scaled plant regular
    # (the central Riccati controller is then well defined and cheap); its loop on the
    # original plant is a sub-block of the regularised one, and is verified there
    # (in the scaled coordinates and in the user's: which regularisation is the smaller
    # perturbation depends on the units - NN11: 0.0253 scaled, 0.0161 in the user's)
    regs = [(e, 0.0) for e in _REG_EPS] + [(e, ex) for ex in _REG_EPS_X for e in _REG_EPS[:4]]
    ones = (np.ones(pl.dims[2]), np.ones(pl.dims[4]))
    plain = False
    for eps, eps_x in (() if bos is not None or done(_EXPLICIT_BACKOFFS[0]) else regs):
        if (eps_x and plain) or (best is not None
                                 and abs(best[0] - gamma_opt) <= _GOOD * gamma_opt):
            # the state term is only for imaginary-axis zeros; and a verified loop within
            # _GOOD of gamma_opt ends the search (was: all 10 plain designs verified).  Not a
            # loop far below it: gamma_opt is then an inaccurate SDP optimum, not a bound
            # (NN3: gamma_opt 8.42, loops 8.097 at eps = 1e-4 and 8.042 at a smaller eps)
            break
        for base, scale, c_b, tag in ((pl, sc, c_g, ""),
                                      (pl_nod, ones, 1.0, ", user units")):
            try:
                r, K = _regularised_riccati(base, eps, scale, D22, eps_x)
                consider(K, r.gamma * c_b / gamma_opt - 1.0 if gamma_opt > 0 else np.inf,
                         r.gamma * c_b / c_g, f"regularised Riccati (eps = {eps:g}"
                         + (f", eps_x = {eps_x:g}" if eps_x else "") + tag + ")")
                plain = plain or not eps_x
            except (SynthesisError, ValueError, np.linalg.LinAlgError) as exc:
                last = str(exc)
    # 2b) a best loop still far above gamma_opt (> 10x, or > _GOOD off a tiny one): smaller
    # eps, within the CPU budget, until within _GOOD or two decades in a row do not improve
    # the verified norm (not monotone: IH, gamma_opt 1.06e-8, eps 1e-5 ... 1e-9: 1.7e-4,
    # 2.7e-4, 1.0e-2, 3.4e-5, 2.2e-9; 1e-10 fails the rank test)
    prev = best[0] if best is not None and bos is None and gamma_opt > 0 else None
    stale = 0
    for eps in _REG_EPS_FINE if prev is not None and (
            prev > 10 * gamma_opt or (gamma_opt < 1e-6 and prev > gamma_opt * (1 + _GOOD))) else ():
        if time.process_time() - c0 > _SDP_BUDGET:
            break
        for base, scale, c_b, tag in ((pl, sc, c_g, ""),
                                      (pl_nod, ones, 1.0, ", user units")):
            try:
                r, K = _regularised_riccati(base, eps, scale, D22)
                consider(K, r.gamma * c_b / gamma_opt - 1.0, r.gamma * c_b / c_g,
                         f"regularised Riccati (eps = {eps:g}{tag})")
            except (SynthesisError, ValueError, np.linalg.LinAlgError) as exc:
                last = str(exc)
        stale = 0 if best[0] < prev else stale + 1
        if stale >= 2 or done(0.0):
            break
        prev = best[0]
    # 3) a maximal-margin bounded interior point at each level (one SDP each)
    cap = 10.0 * max(1.0, np.trace(R1) / R1.shape[0], np.trace(S1) / S1.shape[0])
    # (skipped when stage 1 needed retries and a loop exists: its gamma_opt is then too
    # unreliable a target to spend SDPs on; the requested solver is used, not the fallback)
    stopped = None
    for bo in (_SDP_BACKOFFS if bos is None else bos):
        if done(bo) or (tried and best is not None):
            break
        if best is not None and time.process_time() - c0 + c_sdp > _SDP_BUDGET:
            stopped = (f"reconstruction SDPs from back-off {bo:g} on skipped: CPU budget "
                       f"{_SDP_BUDGET:g} s (one SDP ~{c_sdp:.1f} s)")
            break
        gb = _level(g1, bo)
        try:
            Rb, Sb = _projected_interior(cp, [pl], gb, cap, solver0, timing, opts0)
            X = _xcl_from_rs(Rb, Sb)
            try:
                consider(_controller_of(pl, X, gb, sc, D22), bo, gb, "interior point")
            except (SynthesisError, np.linalg.LinAlgError) as exc:
                last = str(exc)
                Kn, _ = _fixed_lyapunov_controller(cp, [pl], X, 0.0, solver0, timing, opts0)
                consider(_unscale(Kn, sc, D22), bo, gb, "fixed Lyapunov matrix")
        except (SynthesisError, np.linalg.LinAlgError) as exc:
            last = str(exc)
    if best is None:
        raise SynthesisError(f"LMI synthesis: no reconstructed controller stabilises the plant "
                             f"(last: {last}); gamma_opt = {gamma_opt:.6g}. Hint: try "
                             "solver='SCS', a larger backoff or method='riccati'")
    nrm, K, cl, bo, gb, how = best
    t_syn = time.perf_counter() - t0
    diag = {"gamma_opt": gamma_opt, "backoff": bo, "lmi_level": gb, "reconstruction": how,
            "performance_scaling": c_g, "solver": solver, "sdp_retries": tried, **timing}
    if stopped is not None:
        diag["stopped"] = stopped
        if gamma_opt > 0 and not nrm <= gamma_opt * (1.0 + _GOOD):
            warnings.warn(f"LMI synthesis: the verified loop {nrm:.6g} is {nrm / gamma_opt - 1:.2g} "
                          f"(relative) above the SDP optimum {gamma_opt:.6g}; {stopped}",
                          InaccurateSolutionWarning, stacklevel=3)
    return result(nrm, K, cl, nrm, "lmi", t_syn, status, diag)
