"""Two-Riccati (Glover-Doyle / DGKF) H-infinity synthesis with gamma bisection.

General D11 (Glover & Doyle 1988; Zhou, Doyle & Glover 1996, Thm 17.1 in the normalised form
D12 = [0; I], D21 = [0, I]), D12/D21 scaling by SVDs (Safonov, Limebeer & Chiang 1989) and D22
loop shifting.  Stabilising Riccati solutions from the ordered real Schur form of the
Hamiltonians (the "Schur method", Laub 1979).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla

from .._validate import real_scalar
from ..errors import AssumptionError, SynthesisError
from ..lti import LTISystem
from ._common import (
    HinfResult,
    Plant,
    as_partitioned,
    balanced,
    restore_d22,
    result,
    verify,
    without_d22,
)

__all__ = ["hinfsyn_riccati"]

_RANK_RTOL = 1e-10


def _normalise(pl: Plant):
    """Rotate z, w and scale u, y so that D12 = [0; I] and D21 = [0, I].

    Returns the normalised plant and (Tu, Ty) with ``u = Tu u~`` and ``y~ = Ty y``
    (z and w are rotated orthogonally, which leaves the closed-loop norm unchanged).
    """
    _n, m1, m2, p1, p2 = pl.dims
    if p1 < m2:
        raise AssumptionError(f"D12 ({p1}x{m2}) cannot have full column rank: there are fewer "
                              f"performance outputs ({p1}) than controls ({m2}). Hint: add a "
                              "control-effort output or use method='lmi'")
    if m1 < p2:
        raise AssumptionError(f"D21 ({p2}x{m1}) cannot have full row rank: there are fewer "
                              f"exogenous inputs ({m1}) than measurements ({p2}). Hint: add "
                              "measurement noise inputs or use method='lmi'")
    U, s, Vt = np.linalg.svd(pl.D12)            # D12 = U[:, :m2] diag(s) Vt
    scale = max(1.0, float(np.max(np.abs(pl.D12)))) if pl.D12.size else 1.0
    if s.size and s.min() <= _RANK_RTOL * scale:
        raise AssumptionError(f"D12 does not have full column rank (singular values {s}); the "
                              "problem is singular. Hint: add a control-effort weight or use "
                              "method='lmi'")
    Theta_z = np.vstack([U[:, m2:].T, U[:, :m2].T])        # Theta_z D12 = [0; diag(s) Vt]
    Tu = Vt.T / s[None, :]                                  # D12 Tu -> [0; I]
    U2, s2, V2t = np.linalg.svd(pl.D21)         # D21 = U2 diag(s2) V2t[:p2]
    scale2 = max(1.0, float(np.max(np.abs(pl.D21)))) if pl.D21.size else 1.0
    if s2.size and s2.min() <= _RANK_RTOL * scale2:
        raise AssumptionError(f"D21 does not have full row rank (singular values {s2}); the "
                              "problem is singular. Hint: add measurement noise or use "
                              "method='lmi'")
    Theta_w = np.hstack([V2t[p2:].T, V2t[:p2].T])           # orthogonal; D21 Theta_w = [0, U2 S]
    Ty = (U2 / s2[None, :]).T                               # Ty D21 Theta_w = [0, I]
    npl = Plant(pl.A, pl.B1 @ Theta_w, pl.B2 @ Tu, Theta_z @ pl.C1, Ty @ pl.C2,
                Theta_z @ pl.D11 @ Theta_w, Theta_z @ pl.D12 @ Tu, Ty @ pl.D21 @ Theta_w,
                np.zeros((p2, m2)))
    # clean the rounding in the structured blocks
    npl = Plant(npl.A, npl.B1, npl.B2, npl.C1, npl.C2, npl.D11,
                np.vstack([np.zeros((p1 - m2, m2)), np.eye(m2)]),
                np.hstack([np.zeros((p2, m1 - p2)), np.eye(p2)]), npl.D22)
    return npl, Tu, Ty


def _pbh_fail(A: np.ndarray, M: np.ndarray, lam: complex, rows: bool) -> bool:
    n = A.shape[0]
    blk = np.hstack([A - lam * np.eye(n), M]) if rows else np.vstack([A - lam * np.eye(n), M])
    sv = np.linalg.svd(blk, compute_uv=False)
    return sv[n - 1] <= 1e-9 * max(1.0, np.linalg.norm(blk, 2)) if sv.size >= n else True


def _check_assumptions(pl: Plant) -> None:
    _n, m1, m2, p1, p2 = pl.dims
    A = pl.A
    lam = np.linalg.eigvals(A)
    tol = 1e-9 * max(1.0, np.linalg.norm(A, 1))
    for l in lam[lam.real >= -tol]:
        if _pbh_fail(A, pl.B2, l, rows=True):
            raise AssumptionError(f"(A, B2) is not stabilisable: the mode s = {l:.6g} is "
                                  "unstable and uncontrollable from the control input u")
        if _pbh_fail(A.T, pl.C2.T, l.conjugate(), rows=True):
            raise AssumptionError(f"(C2, A) is not detectable: the mode s = {l:.6g} is unstable "
                                  "and unobservable from the measurement y")
    # imaginary-axis conditions, in normalised form (D12 = [0; I], D21 = [0, I])
    C11, C12 = pl.C1[: p1 - m2], pl.C1[p1 - m2:]
    At = A - pl.B2 @ C12
    for l in np.linalg.eigvals(At):
        if abs(l.real) <= 1e-9 * max(1.0, abs(l)) and (C11.shape[0] == 0 or _pbh_fail(At, C11, l, rows=False)):
            raise AssumptionError(
                "imaginary-axis condition violated: [[A - jwI, B2], [C1, D12]] loses column rank "
                f"at w = {abs(l.imag):.6g} rad/s (a zero of the control-to-performance channel "
                "on the imaginary axis). Hint: shift the weight's pole/zero off the axis (e.g. "
                "replace an integrator by s + eps) or use method='lmi'")
    B11, B12 = pl.B1[:, : m1 - p2], pl.B1[:, m1 - p2:]
    At = A - B12 @ pl.C2
    for l in np.linalg.eigvals(At):
        if abs(l.real) <= 1e-9 * max(1.0, abs(l)) and (B11.shape[1] == 0 or _pbh_fail(At, B11, l, rows=True)):
            raise AssumptionError(
                "imaginary-axis condition violated: [[A - jwI, B1], [C2, D21]] loses row rank "
                f"at w = {abs(l.imag):.6g} rad/s (a zero of the disturbance-to-measurement "
                "channel on the imaginary axis). Hint: move the weight's pole/zero off the axis "
                "or use method='lmi'")


def _partition_bound(pl: Plant) -> float:
    _n, m1, m2, p1, p2 = pl.dims
    D = pl.D11
    a = D[: p1 - m2, :]                 # [D1111, D1112]
    b = D[:, : m1 - p2]                 # [D1111; D1121]
    na = np.linalg.norm(a, 2) if a.size else 0.0
    nb = np.linalg.norm(b, 2) if b.size else 0.0
    return float(max(na, nb))


def _ric(H: np.ndarray, n: int):
    """Stabilising solution of the Riccati equation with Hamiltonian H, or (None, reason)."""
    try:
        T, Z, sdim = sla.schur(H, output="real", sort="lhp", overwrite_a=False,
                               check_finite=False)
    except (np.linalg.LinAlgError, ValueError):
        # reordering fails when eigenvalues sit (numerically) on the imaginary axis
        return None, "Schur reordering failed (eigenvalues on the imaginary axis)", 0.0
    # LAPACK's standardised real Schur form has equal diagonal entries in each 2x2 block, so
    # diag(T) holds the real parts of all eigenvalues: no second eigenvalue computation
    margin = float(np.min(np.abs(np.diag(T)))) / max(1.0, np.linalg.norm(H, 1))
    if sdim != n or margin < 1e-12:
        return None, "Hamiltonian has imaginary-axis eigenvalues", margin
    Z11, Z21 = Z[:n, :n], Z[n:, :n]
    if np.linalg.cond(Z11) > 1e12:
        return None, "stable invariant subspace is not a graph (Z11 singular)", margin
    X = np.linalg.solve(Z11.T, Z21.T).T
    return 0.5 * (X + X.T), "", margin


def _gamma_test(pl: Plant, gam: float):
    """DGKF/Glover-Doyle existence test at gamma; returns (ok, data dict)."""
    n, m1, m2, p1, p2 = pl.dims
    A, B1, B2, C1, C2, D11 = pl.A, pl.B1, pl.B2, pl.C1, pl.C2, pl.D11
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D1d = np.hstack([D11, pl.D12])
    Dd1 = np.vstack([D11, pl.D21])
    R = D1d.T @ D1d - sla.block_diag(gam**2 * np.eye(m1), np.zeros((m2, m2)))
    Rt = Dd1 @ Dd1.T - sla.block_diag(gam**2 * np.eye(p1), np.zeros((p2, p2)))
    Z0 = np.zeros((n, n))
    Hx = np.block([[A, Z0], [-C1.T @ C1, -A.T]]) - np.vstack([B, -C1.T @ D1d]) @ np.linalg.solve(
        R, np.hstack([D1d.T @ C1, B.T]))
    Hy = np.block([[A.T, Z0], [-B1 @ B1.T, -A]]) - np.vstack([C.T, -B1 @ Dd1.T]) @ np.linalg.solve(
        Rt, np.hstack([Dd1 @ B1.T, C]))
    d = {"R": R, "Rt": Rt}
    X, why, mx = _ric(Hx, n)
    d["x_hamiltonian_margin"] = mx
    if X is None:
        return False, {**d, "reason": "X: " + why}
    Y, why, my = _ric(Hy, n)
    d["y_hamiltonian_margin"] = my
    if Y is None:
        return False, {**d, "reason": "Y: " + why}
    ex, ey = np.linalg.eigvalsh(X), np.linalg.eigvalsh(Y)
    d.update(X=X, Y=Y, x_min_eig=float(ex[0]) if n else 0.0, y_min_eig=float(ey[0]) if n else 0.0)
    if n and ex[0] < -1e-9 * max(1.0, abs(ex[-1])):
        return False, {**d, "reason": f"X is not positive semidefinite (min eig {ex[0]:.3g})"}
    if n and ey[0] < -1e-9 * max(1.0, abs(ey[-1])):
        return False, {**d, "reason": f"Y is not positive semidefinite (min eig {ey[0]:.3g})"}
    rho = float(np.max(np.abs(np.linalg.eigvals(X @ Y)))) if n else 0.0
    d["rho_XY"] = rho
    if not rho < gam**2 * (1.0 - 1e-12):
        return False, {**d, "reason": f"rho(XY) = {rho:.6g} >= gamma^2 = {gam**2:.6g}"}
    return True, d


def _central_controller(pl: Plant, gam: float, d: dict) -> LTISystem:
    """Central controller of ZDG Thm 17.1 (normalised D12 = [0; I], D21 = [0, I], D22 = 0)."""
    n, m1, m2, p1, p2 = pl.dims
    A, B1, B2, C1, C2, D11 = pl.A, pl.B1, pl.B2, pl.C1, pl.C2, pl.D11
    X, Y, R, Rt = d["X"], d["Y"], d["R"], d["Rt"]
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D1d = np.hstack([D11, pl.D12])
    Dd1 = np.vstack([D11, pl.D21])
    F = -np.linalg.solve(R, D1d.T @ C1 + B.T @ X)
    L = -np.linalg.solve(Rt.T, (B1 @ Dd1.T + Y @ C.T).T).T
    F12, F2 = F[m1 - p2: m1], F[m1:]
    L12, L2 = L[:, p1 - m2: p1], L[:, p1:]
    D1111 = D11[: p1 - m2, : m1 - p2]
    D1112 = D11[: p1 - m2, m1 - p2:]
    D1121 = D11[p1 - m2:, : m1 - p2]
    D1122 = D11[p1 - m2:, m1 - p2:]
    g2 = gam**2
    W1 = np.linalg.inv(g2 * np.eye(p1 - m2) - D1111 @ D1111.T)
    W2 = np.linalg.inv(g2 * np.eye(m1 - p2) - D1111.T @ D1111)
    Dh11 = -D1121 @ D1111.T @ W1 @ D1112 - D1122
    Dh12 = np.linalg.cholesky(np.eye(m2) - D1121 @ W2 @ D1121.T)          # Dh12 Dh12' = ...
    Dh21 = np.linalg.cholesky(np.eye(p2) - D1112.T @ W1 @ D1112).T        # Dh21' Dh21 = ...
    Zinv = np.eye(n) - Y @ X / g2
    B2h = np.linalg.solve(Zinv, (B2 + L12) @ Dh12)
    C2h = -Dh21 @ (C2 + F12)
    B1h = -np.linalg.solve(Zinv, L2) + B2h @ np.linalg.solve(Dh12, Dh11)
    C1h = F2 + Dh11 @ np.linalg.solve(Dh21, C2h)
    Ah = A + B @ F + B1h @ np.linalg.solve(Dh21, C2h)
    return LTISystem(Ah, B1h, C1h, Dh11)


def hinfsyn_riccati(P, nmeas: int, ncon: int, *, gamma_tol: float = 1e-6,
                    gamma_min: float | None = None, gamma_max: float | None = None,
                    max_iter: int = 200) -> HinfResult:
    """H-infinity synthesis by the two-Riccati formulas with gamma bisection.

    Use through :func:`casbeam.hinfsyn` (``method="riccati"``); see its docstring for the
    plant partition.  The bisection is geometric on gamma and stops when
    ``gamma_upper / gamma_lower - 1 <= gamma_tol``; the central controller is built at the
    smallest feasible gamma found and independently verified (if the verification fails from
    rounding near the optimum, gamma is backed off by factors ``1 + 10^(k/2) gamma_tol``,
    k = 1..10).

    Raises
    ------
    AssumptionError
        Rank of D12 / D21, stabilisability of (A, B2), detectability of (C2, A), the two
        imaginary-axis rank conditions (each named in the message).
    SynthesisError
        No feasible gamma up to ``gamma_max`` (default 1e8 times the plant's scale), or a
        controller that fails verification.
    """
    t0 = time.perf_counter()
    gamma_tol = real_scalar("gamma_tol", gamma_tol, low=1e-14, high=0.5)
    Porig, pl0 = as_partitioned(P, nmeas, ncon)
    D22 = pl0.D22.copy()
    npl, Tu, Ty = _normalise(without_d22(pl0))
    npl = balanced(npl)
    _check_assumptions(npl)
    lo = _partition_bound(npl)
    if gamma_min is not None:
        lo = max(lo, real_scalar("gamma_min", gamma_min, low=0.0))
    scale = max(1.0, float(np.linalg.norm(Porig.D, 2)), lo)
    if gamma_max is None:
        gmax, user_max = 1e8 * scale, False
    else:
        gmax, user_max = real_scalar("gamma_max", gamma_max, low=0.0, low_open=True), True
        if gmax <= lo:
            raise ValueError(f"gamma_max = {gmax!r} must exceed the lower bound {lo:.6g} "
                             "(gamma_min or the D11 partition bound)")
    iters = []

    def test(g):
        ok, d = _gamma_test(npl, g)
        iters.append((g, ok, d.get("reason", "")))
        return ok, d

    # bracket: find a feasible upper bound
    hi = min(gmax, max(2.0 * lo, 1.0) if lo > 0 else 1.0)
    ok, dhi = test(hi)
    while not ok and hi < gmax:
        hi = min(gmax, hi * 10.0)
        ok, dhi = test(hi)
    if not ok:
        what = "the given gamma range" if user_max else f"gamma up to {gmax:.3g}"
        raise SynthesisError(f"Riccati synthesis: no stabilising controller achieves {what} "
                             f"(last test: {dhi.get('reason', '')}). Hint: check the plant "
                             "(stabilisability/detectability) or increase gamma_max")
    # lower end: if no positive bound is known, walk down until infeasible (or tiny)
    if lo <= 0.0:
        floor = 1e-10 * hi
        lo_t = hi
        while lo_t > floor:
            lo_t = lo_t / 10.0
            okl, dl = test(lo_t)
            if not okl:
                break
            hi, dhi = lo_t, dl
        lo = max(lo_t, 0.0) if lo_t > floor else 0.0
    while hi / max(lo, 1e-300) - 1.0 > gamma_tol and len(iters) < max_iter and hi > 1e-10 * scale:
        mid = np.sqrt(lo * hi) if lo > 0 else 0.5 * hi
        okm, dm = test(mid)
        if okm:
            hi, dhi = mid, dm
        else:
            lo = mid
    gamma_opt = hi
    # central controller at hi, verified against the original plant
    last = ""
    # back-off in half decades: near the optimum the central controller is ill-conditioned
    # and may fail verification; the smallest back-off that verifies is kept
    for k in range(11):
        g = hi if k == 0 else gamma_opt * (1.0 + gamma_tol * 10.0 ** (k / 2))
        if k > 0:
            okk, dhi = test(g)
            if not okk:
                continue
        Kn = _central_controller(npl, g, dhi)
        K0 = LTISystem(Kn.A, Kn.B @ Ty, Tu @ Kn.C, Tu @ Kn.D @ Ty)
        try:
            K = restore_d22(K0, D22)
        except SynthesisError as exc:
            last = str(exc)
            continue
        t_syn = time.perf_counter() - t0
        okv, cl, nrm, last = verify(Porig, K, nmeas, ncon, g)
        if okv:
            diag = {
                "gamma_lower": float(lo), "gamma_upper": float(gamma_opt),
                "gamma_iterations": len(iters), "backoff_steps": k,
                "x_min_eig": dhi["x_min_eig"], "y_min_eig": dhi["y_min_eig"],
                "rho_XY": dhi["rho_XY"], "rho_margin": 1.0 - dhi["rho_XY"] / g**2,
                "x_hamiltonian_margin": dhi["x_hamiltonian_margin"],
                "y_hamiltonian_margin": dhi["y_hamiltonian_margin"],
                "partition_bound": _partition_bound(npl),
            }
            return result(g, K, cl, nrm, "riccati", t_syn, "optimal", diag)
    raise SynthesisError(f"Riccati synthesis: the central controller failed verification near "
                         f"gamma = {gamma_opt:.6g} ({last}). Hint: loosen gamma_tol or use "
                         "method='lmi'")
