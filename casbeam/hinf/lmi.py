"""LMI H-infinity synthesis in CVXPY: Gahinet-Apkarian projected LMIs, state feedback, multi-model.

Output feedback (Gahinet & Apkarian 1994, Thm 4.3; Iwasaki & Skelton 1994): with ``N_R`` a basis
of the null space of ``[B2', D12']`` and ``N_S`` one of ``[C2, D21]``, a controller of order n with
``||T_zw||_inf < gamma`` exists iff symmetric R, S satisfy

    diag(N_R, I)' [[A R + R A', R C1', B1], [C1 R, -g I, D11], [B1', D11', -g I]] diag(N_R, I) < 0
    diag(N_S, I)' [[A'S + S A, S B1, C1'], [B1' S, -g I, D11'], [C1, D11, -g I]] diag(N_S, I) < 0
    [[R, I], [I, S]] >= 0,

which are affine in (R, S, g): gamma is minimised directly (one SDP).  No rank assumption on
D12 or D21 (singular problems are fine).  The controller is rebuilt without a further SDP:
(c R, c S) with c = 1 + backoff is a point of the projected LMIs at c gamma_opt with a strict
coupling, it defines the closed-loop Lyapunov matrix X_cl, and for fixed X_cl the bounded-real
LMI ``Psi + U' Om V + V' Om' U < 0`` has the closed-form matrix minimiser used by
:func:`_explicit_controller`.  Several back-offs are tried (each costs one :func:`hinfnorm`) and
the best verified closed loop is kept.  Only if none verifies, the older SDP reconstructions
run at backed-off levels: a maximal-margin interior point of the linearised full LMI of
Scherer, Gahinet & Chilali (1997), else a maximal-margin (R, S) of the projected LMIs and one
more LMI in the controller for the fixed X_cl.  Every closed loop is verified by
:func:`hinfnorm`.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from .._validate import real_scalar
from ..errors import InaccurateSolutionWarning, SynthesisError
from ..lti import LTISystem, as_lti, balance, is_stable, static_gain
from ._common import (
    NORM_RTOL,
    HinfResult,
    Plant,
    as_partitioned,
    balanced,
    restore_d22,
    result,
    verify,
    without_d22,
)
from .norm import hinfnorm

__all__ = ["MultiModelResult", "hinfsyn_lmi", "hinfsyn_multimodel", "hinfsyn_state_feedback"]

_SOLVERS = ("CLARABEL", "SCS")
_BACKOFFS = (1e-4, 1e-3, 1e-2, 0.1, 0.3, 1.0)
#: back-offs tried by the closed-form reconstruction (cheap: one hinfnorm each)
_EXPLICIT_BACKOFFS = (1e-6, 1e-5, 1e-4, 1e-3, 1e-2)


def _cvxpy():
    try:
        import cvxpy as cp
    except ImportError as exc:  # pragma: no cover
        raise ImportError("the LMI method needs cvxpy: pip install cvxpy clarabel") from exc
    return cp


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
        # the LMIs are dense (every entry depends on every R, S entry), so chordal
        # decomposition only adds overlap variables; off, it was as fast (n = 40: 29.6 s) and
        # more accurate on the beam design plant (gamma_opt 3.6e-5 vs 8.7e-4 off Riccati)
        opts.setdefault("chordal_decomposition_enable", False)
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
        raise SynthesisError(f"LMI {what}: solver {solver} failed ({exc}). Hint: try "
                             "solver='SCS' / 'CLARABEL' or rescale the plant") from None
    timing["compile_time"] = timing.get("compile_time", 0.0) + float(prob.compilation_time or 0.0)
    st = prob.solver_stats
    timing["solver_time"] = timing.get("solver_time", 0.0) + float(st.solve_time or 0.0)
    timing.setdefault("solver", st.solver_name)
    status = prob.status
    if status == cp.OPTIMAL_INACCURATE:
        warnings.warn(f"LMI {what}: {solver} reports 'optimal_inaccurate'; the closed loop is "
                      "verified independently anyway", InaccurateSolutionWarning, stacklevel=3)
    elif status != cp.OPTIMAL:
        raise SynthesisError(f"LMI {what}: solver {solver} returned status '{status}'. Hint: "
                             "check stabilisability/detectability, or try the other solver")
    return status


def _null(M: np.ndarray) -> np.ndarray:
    return sla.null_space(M, rcond=1e-10) if M.size else np.eye(M.shape[1])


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


def _reconstruct(cp, pl: Plant, g: float, cap: float, solver: str, timing: dict,
                 options: dict, hat_cap: float | None = None) -> tuple[LTISystem, float]:
    """Full-order controller at level ``g`` (plant with D22 = 0).

    Uses the linearising change of variables of Scherer, Gahinet & Chilali (1997): with
    ``M = I`` and ``N = I - S R`` the closed-loop bounded-real LMI is affine in
    (R, S, Ah, Bh, Ch, Dh); a maximal-margin interior point (R, S bounded by ``cap``) at the
    backed-off ``g`` keeps ``N`` well conditioned.  Returns the controller and the margin.
    """
    n, m1, m2, p1, p2 = pl.dims
    A, B1, B2, C1, C2, D11, D12, D21 = pl.A, pl.B1, pl.B2, pl.C1, pl.C2, pl.D11, pl.D12, pl.D21
    R, S = cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True)
    Ah, Bh = cp.Variable((n, n)), cp.Variable((n, p2))
    Ch, Dh = cp.Variable((m2, n)), cp.Variable((m2, p2))
    s = cp.Variable()
    M11 = A @ R + R @ A.T + B2 @ Ch + Ch.T @ B2.T
    M21 = Ah + (A + B2 @ Dh @ C2).T
    M22 = A.T @ S + S @ A + Bh @ C2 + C2.T @ Bh.T
    M31 = (B1 + B2 @ Dh @ D21).T
    M32 = (S @ B1 + Bh @ D21).T
    M41 = C1 @ R + D12 @ Ch
    M42 = C1 + D12 @ Dh @ C2
    M43 = D11 + D12 @ Dh @ D21
    big = cp.bmat([[M11, M21.T, M31.T, M41.T],
                   [M21, M22, M32.T, M42.T],
                   [M31, M32, -g * np.eye(m1), M43.T],
                   [M41, M42, M43, -g * np.eye(p1)]])
    k = 2 * n + m1 + p1
    cpl = _sym(cp.bmat([[R, np.eye(n)], [np.eye(n), S]]))
    capk = (hat_cap or 1.0) * max(1.0, np.linalg.norm(A, 2))
    cons = [_sym(big) << -s * np.eye(k), cpl >> s * np.eye(2 * n),
            cp.trace(R) <= cap * n, cp.trace(S) <= cap * n,   # linear: cheaper than PSD caps
            cp.bmat([[capk * np.eye(n + m2), cp.bmat([[Ah, Bh], [Ch, Dh]])],
                     [cp.bmat([[Ah, Bh], [Ch, Dh]]).T, capk * np.eye(n + p2)]]) >> 0]
    if hat_cap is None:
        cons = cons[:-1]
    prob = cp.Problem(cp.Maximize(s), cons)
    opts = dict(options)
    if solver == "CLARABEL":
        # an interior point is all we need (the loop is verified afterwards): moderate gaps
        opts.setdefault("tol_gap_abs", 1e-7)
        opts.setdefault("tol_gap_rel", 1e-7)
    _solve(prob, solver, "controller reconstruction", timing, opts)
    if not s.value > 0:
        raise SynthesisError(f"LMI controller reconstruction: no interior point at gamma = {g:.6g}")
    Rv, Sv = np.asarray(R.value), np.asarray(S.value)
    DK = np.asarray(Dh.value)
    N = np.eye(n) - Sv @ Rv                       # M = I
    CK = np.asarray(Ch.value) - DK @ C2 @ Rv      # Ch = DK C2 R + CK M'
    BK = np.linalg.solve(N, np.asarray(Bh.value) - Sv @ B2 @ DK)
    AK = np.linalg.solve(N, np.asarray(Ah.value) - N @ BK @ C2 @ Rv - Sv @ B2 @ CK
                         - Sv @ (A + B2 @ DK @ C2) @ Rv)
    return LTISystem(AK, BK, CK, DK), float(s.value)


def _augmented(pl: Plant):
    """Closed loop with a full-order controller as an affine map of ``Om = [[AK, BK], [CK, DK]]``.

    Returns ``(A0, B0, C0, Bb, Cb, D12b, D21b)`` with ``Acl = A0 + Bb Om Cb``,
    ``Bcl = B0 + Bb Om D21b``, ``Ccl = C0 + D12b Om Cb``, ``Dcl = D11 + D12b Om D21b`` (D22 = 0).
    """
    n, m1, m2, p1, p2 = pl.dims
    Z = np.zeros
    A0 = sla.block_diag(pl.A, Z((n, n)))
    B0 = np.vstack([pl.B1, Z((n, m1))])
    C0 = np.hstack([pl.C1, Z((p1, n))])
    Bb = np.block([[Z((n, n)), pl.B2], [np.eye(n), Z((n, m2))]])
    Cb = np.block([[Z((n, n)), np.eye(n)], [pl.C2, Z((p2, n))]])
    D12b = np.hstack([Z((p1, n)), pl.D12])
    D21b = np.vstack([Z((n, m1)), pl.D21])
    return A0, B0, C0, Bb, Cb, D12b, D21b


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
    A0, B0, C0, Bb, Cb, D12b, D21b = _augmented(pl)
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


def hinfsyn_lmi(P, nmeas: int, ncon: int, *, solver: str = "CLARABEL", backoff: float | None = None,
                solver_options: dict | None = None) -> HinfResult:
    """H-infinity output-feedback synthesis by the Gahinet-Apkarian projected LMIs.

    Use through :func:`casbeam.hinfsyn` (``method="lmi"``).  ``backoff`` is the relative gamma
    back-off of the controller reconstruction (default: the closed-form reconstruction tries
    1e-6, 1e-5, 1e-4, 1e-3, 1e-2 and keeps the best verified loop; if none verifies, the SDP
    reconstructions try 1e-4, 1e-3, 1e-2, 0.1, 0.3, 1 in turn).  The returned ``gamma`` is the
    independently computed closed-loop norm of the closed-form design (it is <= the LMI level
    it was built for); for an SDP-reconstructed design it is the larger of the LMI level and
    that norm (a norm slightly above the level, from solver inaccuracy, is certified at its
    true value).  ``diagnostics`` holds ``gamma_opt`` (the SDP optimum), the compile and solver
    times, the solver name, the back-off and LMI level used and ``reconstruction``
    (``"explicit"``, ``"linearised full LMI"`` or ``"fixed Lyapunov matrix"``).

    Examples
    --------
    >>> import numpy as np
    >>> P = ([[0.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...      [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    >>> r = hinfsyn_lmi(P, 1, 1)
    >>> bool(abs(r.gamma - np.sqrt(2)) < 1e-4)
    True
    """
    cp = _cvxpy()
    t0 = time.perf_counter()
    solver = _check_solver(solver)
    opts = dict(solver_options or {})
    backoffs = _BACKOFFS if backoff is None else (real_scalar("backoff", backoff, low=0.0, high=1.0),)
    Porig, pl0 = as_partitioned(P, nmeas, ncon)
    D22 = pl0.D22.copy()
    pl = balanced(without_d22(pl0))
    n = pl.dims[0]
    timing: dict = {}
    eps = 1e-9 * max(1.0, np.linalg.norm(pl.A, 2))
    # stage 1: gamma_opt
    R, S, g = cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True), cp.Variable()
    exprs, cpl = _of_lmis(cp, pl, R, S, g)
    cons = [E << -eps * np.eye(E.shape[0]) for E in exprs]
    prob = cp.Problem(cp.Minimize(g), cons + [cpl >> 0])
    status = _solve(prob, solver, "gamma minimisation", timing, opts)
    gamma_opt = float(g.value)
    R1, S1 = np.asarray(R.value), np.asarray(S.value)
    # R, S grow as gamma -> gamma_opt; the bound only keeps the interior point finite
    cap = 1e3 * max(1.0, np.linalg.norm(R1, 2), np.linalg.norm(S1, 2))
    last, best = "", None
    # 1) closed-form controllers from the stage-1 point itself (no further SDP): (c R1, c S1)
    # with c = 1 + bo satisfies the projected LMIs at c * gamma_opt and the coupling strictly
    # (S - R^-1 >= (c - 1/c) R^-1), so X_cl is well defined; each candidate is verified and the
    # best verified closed loop is kept (each costs one hinfnorm, not an SDP)
    for bo in (_EXPLICIT_BACKOFFS if backoff is None else backoffs):
        gb = gamma_opt * (1.0 + bo) + 1e-2 * bo  # absolute part: gamma_opt may be 0
        c = 1.0 + max(bo, 1e-9)
        try:
            K = restore_d22(_explicit_controller(pl, _xcl_from_rs(c * R1, c * S1), gb), D22)
        except (SynthesisError, np.linalg.LinAlgError) as exc:
            last = str(exc)
            continue
        ok, cl, nrm, last = verify(Porig, K, nmeas, ncon, gb)
        if ok and (best is None or nrm < best[0]):
            # certified at its own, independently computed norm (<= the LMI level gb)
            best = (nrm, K, cl, nrm, bo, gb, "explicit", time.perf_counter() - t0)
    # 2) fallback: maximal-margin interior points at backed-off levels (more SDPs)
    for bo in (() if best is not None else backoffs):
        gb = gamma_opt * (1.0 + bo) + 1e-2 * bo
        try:
            try:
                Kn, _margin = _reconstruct(cp, pl, gb, cap, solver, timing, opts)
                how = "linearised full LMI"
            except SynthesisError:
                # interior (R, S) of the projected LMIs, then the controller for the fixed
                # closed-loop Lyapunov matrix (another affine LMI)
                Rb, Sb = _projected_interior(cp, [pl], gb, cap, solver, timing, opts)
                Kn, _ = _fixed_lyapunov_controller(cp, [pl], _xcl_from_rs(Rb, Sb), eps, solver,
                                                   timing, opts)
                how = "fixed Lyapunov matrix"
            K = restore_d22(Kn, D22)
        except (SynthesisError, np.linalg.LinAlgError) as exc:
            last = str(exc)
            continue
        t_syn = time.perf_counter() - t0
        ok, cl, nrm, last = verify(Porig, K, nmeas, ncon, gb)
        if cl is None or not np.isfinite(nrm):
            continue
        # a stable loop whose norm slightly exceeds the LMI level (solver accuracy) is still a
        # valid design: it is certified at its own, independently computed norm
        achieved = max(gb, nrm)
        if best is None or achieved < best[0]:
            best = (achieved, K, cl, nrm, bo, gb, how, t_syn)
        if ok:
            break
    if best is None:
        raise SynthesisError(f"LMI synthesis: the controller reconstruction failed for every "
                             f"back-off (last: {last}). gamma_opt = {gamma_opt:.6g}. Hint: try "
                             "solver='CLARABEL', a larger backoff or method='riccati'")
    achieved, K, cl, nrm, bo, gb, how, t_syn = best
    diag = {"gamma_opt": gamma_opt, "backoff": bo, "lmi_level": gb, "solver": solver, **timing,
            "reconstruction": how}
    return result(achieved, K, cl, nrm, "lmi", t_syn, status, diag)


# --------------------------------------------------------------------------- state feedback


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
        gb = gamma_opt * (1.0 + bo) + 1e-2 * bo  # absolute part: gamma_opt may be 0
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


@dataclass(frozen=True, eq=False)
class MultiModelResult:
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


# ------------------------------------------------------------ multi-model output feedback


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


def _projected_interior(cp, pls, gb, cap, solver, timing, opts):
    """Maximal-margin (R, S) of the projected LMIs of every plant at level gb (bounded)."""
    n = pls[0].dims[0]
    R, S, s = cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True), cp.Variable()
    cons = []
    for pl in pls:
        exprs, cpl = _of_lmis(cp, pl, R, S, gb)
        cons += [E << -s * np.eye(E.shape[0]) for E in exprs]
    cons += [cpl >> s * np.eye(2 * n), cp.trace(R) <= cap * n, cp.trace(S) <= cap * n]
    _solve(cp.Problem(cp.Maximize(s), cons), solver, "projected back-off", timing, opts)
    if not s.value > 0:
        raise SynthesisError(f"LMI back-off: no interior point at gamma = {gb:.6g}")
    return np.asarray(R.value), np.asarray(S.value)


def _fixed_lyapunov_controller(cp, pls, X, eps, solver, timing, opts):
    """Common controller [[AK, BK], [CK, DK]] minimising gamma with the closed-loop Lyapunov
    matrix X fixed (the bounded-real LMI is then affine in the controller), D22 = 0."""
    n, m1, m2, p1, p2 = pls[0].dims
    Om, g2 = cp.Variable((n + m2, n + p2)), cp.Variable()
    cons = []
    for pl in pls:
        A0 = sla.block_diag(pl.A, np.zeros((n, n)))
        Bb = np.block([[np.zeros((n, n)), pl.B2], [np.eye(n), np.zeros((n, m2))]])
        Cb = np.block([[np.zeros((n, n)), np.eye(n)], [pl.C2, np.zeros((p2, n))]])
        D21b = np.vstack([np.zeros((n, m1)), pl.D21])
        D12b = np.hstack([np.zeros((p1, n)), pl.D12])
        Acl = A0 + Bb @ Om @ Cb
        Bcl = np.vstack([pl.B1, np.zeros((n, m1))]) + Bb @ Om @ D21b
        Ccl = np.hstack([pl.C1, np.zeros((p1, n))]) + D12b @ Om @ Cb
        Dcl = pl.D11 + D12b @ Om @ D21b
        brl = cp.bmat([[Acl.T @ X + X @ Acl, X @ Bcl, Ccl.T],
                       [Bcl.T @ X, -g2 * np.eye(m1), Dcl.T],
                       [Ccl, Dcl, -g2 * np.eye(p1)]])
        cons.append(_sym(brl) << -eps * np.eye(2 * n + m1 + p1))
    _solve(cp.Problem(cp.Minimize(g2), cons), solver, "fixed-Lyapunov controller", timing, opts)
    O = np.asarray(Om.value)
    return LTISystem(O[:n, :n], O[:n, n:], O[n:, :n], O[n:, n:]), float(g2.value)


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
    cp = _cvxpy()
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
    R, S, g = cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True), cp.Variable()
    eps = 1e-9 * max(1.0, max(np.linalg.norm(pl.A, 2) for pl in pls))
    cons = []
    for pl in pls:
        exprs, cpl = _of_lmis(cp, pl, R, S, g)
        cons += [E << -eps * np.eye(E.shape[0]) for E in exprs]
    cons.append(cpl >> 0)
    status = _solve(cp.Problem(cp.Minimize(g), cons), solver, "multi-model gamma", timing, opts)
    g1 = float(g.value)
    gb = g1 * (1.0 + bo) + 1e-2 * bo
    cap = 1e3 * max(1.0, np.linalg.norm(R.value, 2), np.linalg.norm(S.value, 2))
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
