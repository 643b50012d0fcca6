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

from .. import _threads
from .._validate import real_scalar
from ..errors import AssumptionError, SynthesisError
from ..lti import LTISystem
from ._common import (
    HinfResult,
    Plant,
    as_partitioned,
    balanced,
    pbh_check,
    restore_d22,
    result,
    verify,
    without_d22,
)

__all__ = ["hinfsyn_riccati"]

_RANK_RTOL = 1e-10
_REG_HINT = (" (regularize=eps designs for z += eps u, y += eps v and verifies the controller "
             "on the original plant)")
#: decades of regularize="auto": eps = 10^-k times the plant's scale (see _reg_scale)
_AUTO_K = tuple(range(1, 13))
#: the decade ladder stops this many rungs past the best one once the verified norm has
#: stayed 1e-3 above the best on all of them (rounding has taken over), or after two
#: failures in a row
_AUTO_PAST = 3
#: regularize="auto" also searches eps per channel when the channels' scales (norms of the
#: rows of [C2, D21], of the columns of [B2; D12]) spread by more than this factor
_AUTO_SPREAD = 10.0


def _normalise(pl: Plant):
    """Rotate z, w and scale u, y so that D12 = [0; I] and D21 = [0, I].

    Returns the normalised plant and (Tu, Ty) with ``u = Tu u~`` and ``y~ = Ty y``
    (z and w are rotated orthogonally, which leaves the closed-loop norm unchanged).
    """
    _n, m1, m2, p1, p2 = pl.dims
    if p1 < m2:
        raise AssumptionError(f"D12 ({p1}x{m2}) cannot have full column rank: there are fewer "
                              f"performance outputs ({p1}) than controls ({m2}); the problem is "
                              "singular. Hint: add a control-effort output, or pass "
                              f"regularize=eps (or 'auto'), or use method='lmi'{_REG_HINT}")
    if m1 < p2:
        raise AssumptionError(f"D21 ({p2}x{m1}) cannot have full row rank: there are fewer "
                              f"exogenous inputs ({m1}) than measurements ({p2}); the problem is "
                              "singular. Hint: add measurement noise inputs, or pass "
                              f"regularize=eps (or 'auto'), or use method='lmi'{_REG_HINT}")
    U, s, Vt = np.linalg.svd(pl.D12)            # D12 = U[:, :m2] diag(s) Vt
    scale = max(1.0, float(np.max(np.abs(pl.D12)))) if pl.D12.size else 1.0
    if s.size and s.min() <= _RANK_RTOL * scale:
        raise AssumptionError(f"D12 does not have full column rank (singular values {s}); the "
                              "problem is singular. Hint: add a control-effort weight, or pass "
                              f"regularize=eps (or 'auto'), or use method='lmi'{_REG_HINT}")
    Theta_z = np.vstack([U[:, m2:].T, U[:, :m2].T])        # Theta_z D12 = [0; diag(s) Vt]
    Tu = Vt.T / s[None, :]                                  # D12 Tu -> [0; I]
    U2, s2, V2t = np.linalg.svd(pl.D21)         # D21 = U2 diag(s2) V2t[:p2]
    scale2 = max(1.0, float(np.max(np.abs(pl.D21)))) if pl.D21.size else 1.0
    if s2.size and s2.min() <= _RANK_RTOL * scale2:
        raise AssumptionError(f"D21 does not have full row rank (singular values {s2}); the "
                              "problem is singular. Hint: add measurement noise, or pass "
                              f"regularize=eps (or 'auto'), or use method='lmi'{_REG_HINT}")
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


def _check_pbh(pl: Plant) -> None:
    """Stabilisability of (A, B2) and detectability of (C2, A) (the shared PBH test)."""
    pbh_check(pl)


def _check_assumptions(pl: Plant) -> None:
    """PBH tests and the two imaginary-axis rank conditions (normalised plant)."""
    _check_pbh(pl)
    _n, m1, m2, p1, p2 = pl.dims
    A = pl.A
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


def _no_sort(wr, wi):
    return 0


def _collision_margin(wr: np.ndarray, wi: np.ndarray, hnorm: float) -> float | None:
    """Signed margin of a Hamiltonian with imaginary-axis eigenvalues: ``-(gap / 2)^2``.

    Below the optimum an eigenvalue pair that meets on the axis at ``j w0`` (and leaves it
    as ``+-a + j w0`` above) sits at ``j (w0 +- d)``: locally ``(lambda - j w0)^2`` is linear
    in gamma through the collision, ``a^2`` above and ``-d^2`` below.  ``d`` is half the
    smallest gap between axis eigenvalues; None if fewer than two are on the axis.
    """
    im = np.sort(wi[np.abs(wr) <= 1e-10 * hnorm])
    if im.size < 2:
        return None
    return -float((0.5 * np.min(np.diff(im)) / hnorm) ** 2)


def _ric(H: np.ndarray, n: int, gees, trsen, lwork: int):
    """Stabilising solution of the Riccati equation with Hamiltonian H.

    Returns ``(X, reason, margin, collision)``.  ``X`` is None (``reason`` says why) when H
    has eigenvalues on the imaginary axis or its stable invariant subspace is not a graph;
    ``margin`` is the smallest |Re(lambda)| of H relative to ``max(1, ||H||_1)`` and
    ``collision`` the signed margin of :func:`_collision_margin` (None if not applicable).
    The real Schur form is computed unordered (LAPACK ``gees``) and reordered (``trsen``)
    only when H passes the eigenvalue test, which makes infeasible tests cheaper; the pair
    is what ``scipy.linalg.schur(sort="lhp")`` does internally.
    """
    hnorm = max(1.0, float(np.abs(H).sum(axis=0).max()))
    T, _sdim, wr, wi, Z, _work, info = gees(_no_sort, H, compute_v=1, sort_t=0, lwork=lwork,
                                            overwrite_a=1)
    if info != 0:
        return None, f"real Schur form not found (LAPACK gees info = {info})", 0.0, None
    margin = float(np.min(np.abs(wr))) / hnorm
    stable = wr < 0.0
    if int(np.count_nonzero(stable)) != n or margin < 1e-12:
        return (None, "Hamiltonian has imaginary-axis eigenvalues", margin,
                _collision_margin(wr, wi, hnorm))
    T, Z, wr2, _wi2, m, _s, _sep, info = trsen(stable.astype(np.int32), T, Z, job="N",
                                               overwrite_t=1, overwrite_q=1)
    if info != 0 or m != n or np.any(wr2[:n] >= 0.0):
        # reordering fails when eigenvalues sit (numerically) on the imaginary axis
        return None, "Schur reordering failed (eigenvalues on the imaginary axis)", 0.0, None
    Z11, Z21 = Z[:n, :n], Z[n:, :n]
    if np.linalg.cond(Z11) > 1e12:
        return None, "stable invariant subspace is not a graph (Z11 singular)", margin, None
    X = np.linalg.solve(Z11.T, Z21.T).T
    return 0.5 * (X + X.T), "", margin, None


class _GammaTest:
    """DGKF/Glover-Doyle existence test at gamma for one (normalised) plant.

    The Hamiltonians depend on gamma only through the small matrices ``R(gamma)`` and
    ``Rt(gamma)``: ``H_X = H0_X - U_X R^-1 V_X`` (and dually for ``H_Y``), so the
    gamma-independent pieces are formed once here and each test costs two real Schur
    decompositions plus O(n^2 (m + p)) work.  The Riccati whose Hamiltonian failed last is
    tried first (below the optimum the same one usually fails again), which saves a Schur
    decomposition on most infeasible tests.
    """

    def __init__(self, pl: Plant):
        n, m1, _m2, p1, _p2 = pl.dims
        self.n, self.m1, self.p1 = n, m1, p1
        A, B1, C1 = pl.A, pl.B1, pl.C1
        B = np.hstack([B1, pl.B2])
        C = np.vstack([C1, pl.C2])
        D1d = np.hstack([pl.D11, pl.D12])
        Dd1 = np.vstack([pl.D11, pl.D21])
        Z0 = np.zeros((n, n))
        self.Hx0 = np.block([[A, Z0], [-C1.T @ C1, -A.T]])
        self.Ux, self.Vx = np.vstack([B, -C1.T @ D1d]), np.hstack([D1d.T @ C1, B.T])
        self.Hy0 = np.block([[A.T, Z0], [-B1 @ B1.T, -A]])
        self.Uy, self.Vy = np.vstack([C.T, -B1 @ Dd1.T]), np.hstack([Dd1 @ B1.T, C])
        self.R0, self.Rt0 = D1d.T @ D1d, Dd1 @ Dd1.T
        self.gees, self.trsen = sla.get_lapack_funcs(("gees", "trsen"), (self.Hx0,))
        if n:
            work = self.gees(_no_sort, self.Hx0, lwork=-1)[-2]
            self.lwork = max(3 * 2 * n, int(work[0].real))
        else:
            self.lwork = 1
        self.y_first = False

    def _solve(self, name: str, gam: float, d: dict):
        if name == "X":
            R, k, H0, U, V = self.R0.copy(), self.m1, self.Hx0, self.Ux, self.Vx
        else:
            R, k, H0, U, V = self.Rt0.copy(), self.p1, self.Hy0, self.Uy, self.Vy
        R[np.arange(k), np.arange(k)] -= gam**2
        d["R" if name == "X" else "Rt"] = R
        if self.n == 0:
            d[f"{name.lower()}_hamiltonian_margin"] = np.inf
            return np.zeros((0, 0)), ""
        S, why, m, col = _ric(H0 - U @ np.linalg.solve(R, V), self.n, self.gees, self.trsen,
                              self.lwork)
        d[f"{name.lower()}_hamiltonian_margin"] = m
        if col is not None:
            d[f"{name.lower()}_collision_margin"] = col
        return S, why

    def __call__(self, gam: float):
        """Return ``(ok, data)``; ``data`` holds X, Y, R, Rt and the margins, or a reason."""
        n = self.n
        d: dict = {}
        sol = {}
        for name in (("Y", "X") if self.y_first else ("X", "Y")):
            S, why = self._solve(name, gam, d)
            if S is None:
                self.y_first = name == "Y"
                return False, {**d, "reason": f"{name}: {why}"}
            sol[name] = S
        X, Y = sol["X"], sol["Y"]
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


def _margins(ok: bool, gam: float, d: dict) -> dict:
    """Signed feasibility margins of one test, each ~ linear in gamma near where it vanishes.

    ``"rho"``: ``1 - rho(XY) / gamma^2`` (whenever X and Y exist); ``"hx"``, ``"hy"``: the
    squared Hamiltonian margins when the Riccati has a stabilising solution (an eigenvalue
    pair leaving the imaginary axis has real parts ~ sqrt(gamma - gamma_c)), or the negative
    collision margin of :func:`_collision_margin` when it has axis eigenvalues.
    """
    out = {}
    if "rho_XY" in d:
        out["rho"] = 1.0 - d["rho_XY"] / gam**2
    for key, name in (("hx", "x"), ("hy", "y")):
        if f"{name}_collision_margin" in d:
            out[key] = d[f"{name}_collision_margin"]
        elif ok:
            out[key] = d[f"{name}_hamiltonian_margin"] ** 2
    return out


def _secant_root(p1, p2, key: str) -> float | None:
    """Zero of the secant of margin ``key`` through two tests ``(gamma, ok, margins)``, if the
    margin grows with gamma there."""
    (g1, _o1, m1), (g2, _o2, m2) = p1, p2
    if g1 == g2 or key not in m1 or key not in m2:
        return None
    f1, f2 = m1[key], m2[key]
    slope = (f2 - f1) / (g2 - g1)
    if not slope > 0.0:
        return None
    r = g1 - f1 / slope
    return float(r) if np.isfinite(r) else None


def _predict(points: list, lo: float, hi: float) -> float | None:
    """Predicted optimum from the margins of the tests so far (``(gamma, ok, margins)``).

    Near the optimum the margin of the binding condition is about linear through it, so the
    secant through the bracket ends (opposite signs) is used once ``hi / lo <= 1.2``.  Farther
    away the infeasible-side values saturate, and the secant through the two lowest feasible
    tests is used instead: the feasible-side margins are convex in gamma, so that secant
    predicts from above, like Newton's method on a convex function.  The largest prediction
    over the margins is returned (the binding condition is the one that fails first as gamma
    decreases); None if there is none below ``hi``.
    """
    feas = sorted((p for p in points if p[1]), key=lambda p: p[0])[:2]
    ends = [p for p in points if (p[0] == lo and not p[1])][-1:] + feas[:1]
    best = None
    for key in ("rho", "hx", "hy"):
        r = None
        if lo > 0 and hi / lo <= 1.2 and len(ends) == 2:
            r = _secant_root(ends[0], ends[1], key)
        if r is None and len(feas) == 2:
            r = _secant_root(feas[0], feas[1], key)
        if r is not None and r < hi and (best is None or r > best):
            best = r
    return best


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


def _search(test, points: list, lo: float, hi: float, dhi: dict, tol: float, max_iter: int,
            floor: float, count):
    """Shrink the bracket [lo, hi] (lo infeasible or a proven bound, hi feasible) until
    ``hi / lo - 1 <= tol``; ``lo = 0`` means no lower bound is known yet.

    Each step tests one gamma near the prediction ``r`` of :func:`_predict`, offset by
    ``s = max(0.45 tol, 0.1 |r - r_prev| / r)`` towards the bracket end farther from ``r``:
    a prediction good to ``s`` moves that end to within ``s`` of the optimum, so two such
    steps close the bracket.  Without a usable prediction, or when two model steps in a row
    did not halve the bracket (log scale), the step is a geometric bisection (``hi / 10``
    while no lower bound is known), so the search never does much worse than bisection.
    Returns ``(lo, hi, data of the test at hi)``.
    """
    r_prev = None
    run, w0 = 0, np.inf

    def width():
        # log-width of the bracket; while no lower bound is known, the distance to the floor
        return np.log(hi / lo) if lo > 0 else np.log(hi / floor) + 1.0

    while count() < max_iter:
        if (lo > 0 and hi / lo - 1.0 <= tol) or hi <= floor:
            break
        force_bisection = False
        if run == 2:
            # two model steps in a row: go on with the model only if they halved the bracket
            force_bisection, run = width() > 0.5 * w0, 0
        c = None
        r = None if force_bisection else _predict(points, lo, hi)
        if r is not None and r > 0.0:
            if r <= lo:
                c = None        # the model undershoots: bisect
            else:
                e = abs(r - r_prev) / r if r_prev is not None else 0.1
                s = max(0.45 * tol, 0.1 * e)
                above = lo > 0 and hi / r > r / lo
                c = r * (1.0 + s) if above else r / (1.0 + s)
            r_prev = r
            if c is not None and not lo < c < hi:
                c = None
        if c is None:
            c = np.sqrt(lo * hi) if lo > 0 else hi / 10.0
            run, w0 = 0, np.inf
        else:
            if run == 0:
                w0 = width()
            run += 1
        okc, dc = test(c)
        if okc:
            hi, dhi = c, dc
        else:
            lo = c
    return lo, hi, dhi


@_threads.limited
def hinfsyn_riccati(P, nmeas: int, ncon: int, *, gamma_tol: float = 1e-6,
                    gamma_min: float | None = None, gamma_max: float | None = None,
                    max_iter: int = 200, regularize=None) -> HinfResult:
    """H-infinity synthesis by the two-Riccati formulas with a safeguarded gamma search.

    Use through :func:`casbeam.hinfsyn` (``method="riccati"``); see its docstring for the
    plant partition.  The search brackets the optimal gamma, steps by a secant prediction on
    the feasibility margins (falling back to geometric bisection) and stops when
    ``gamma_upper / gamma_lower - 1 <= gamma_tol``; the central controller is built at the
    smallest feasible gamma found and independently verified (if the verification fails from
    rounding near the optimum, gamma is backed off by factors ``1 + 10^(k/2) gamma_tol``,
    k = 1..10).

    Parameters
    ----------
    P : LTISystem, StateSpace or (A, B, C, D)
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]`` (any consistent units).
    nmeas, ncon : int
        Number of measurements ``y`` (last outputs) and controls ``u`` (last inputs).
    gamma_tol : float
        Relative tolerance of the gamma search, in [1e-14, 0.5].
    gamma_min, gamma_max : float, optional
        Bracket of the search (default: a lower bound from the plant partition and 1e8
        times the plant's scale).
    max_iter : int
        Maximum gamma iterations.
    regularize : None, float > 0 or "auto"
        For singular problems (D12 without full column rank, D21 without full row rank):
        design for the augmented plant ``z_aug = [z; eps u]``, ``y_aug = y + eps v`` (``v``
        extra disturbance inputs), which makes D12 and D21 full rank (and, if an
        imaginary-axis condition still fails, also ``z_aug += [eps x]``, ``x' += eps w_x``),
        then verify the controller on the *original* plant: ``gamma`` is its verified closed-loop norm
        there (never above the augmented design's level, since the original loop is a
        sub-block of the augmented one).  ``eps`` is absolute (same units as the plant's
        signals).  ``"auto"`` designs directly when the plant is regular (and satisfies the
        imaginary-axis conditions), and otherwise searches
        ``eps = 10^-k s`` (``s`` the norm of the plant's ``[C1, D12]`` and ``[B1; D21]``
        blocks) for the smallest *verified* norm: the decades k = 1..12 (until the norm has
        stayed 1e-3 above the best for three decades past it, or two designs fail in a
        row), then a golden-section search on log10(eps) around the best decade: at most 18
        designs.  When the channels' sizes (norms of the columns of ``[B2; D12]``, of the rows
        of ``[C2, D21]``) spread by more than 10x, the same search is repeated with
        ``eps_i = 10^-k`` times each channel's own norm (``z_aug = [z; eps diag(wu) u]``,
        ``y_aug = y + eps diag(wv) v``) and the better verified loop is kept (at most 36
        designs).  ``diagnostics`` records ``regularize``, ``regularize_channels`` (the
        per-channel eps, or None), ``regularize_families`` and the augmented design's
        ``gamma_regularized``.

    Returns
    -------
    HinfResult

    Examples
    --------
    The optimum of this first-order problem is ``sqrt(2)``:

    >>> import numpy as np
    >>> from casbeam.hinf import hinfsyn_riccati
    >>> P = ([[0.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],    # x' = w1 + u
    ...      [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])  # z = [x; u], y = x + w2
    >>> r = hinfsyn_riccati(P, 1, 1)
    >>> bool(abs(r.gamma - np.sqrt(2)) < 1e-5), r.controller.nstates
    (True, 1)

    A singular problem (noise-free measurement, D21 = 0) with ``regularize``:

    >>> Ps = ([[0.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    >>> rs = hinfsyn_riccati(Ps, 1, 1, regularize="auto")
    >>> bool(rs.closed_loop_norm <= rs.gamma * (1 + 1e-6)), rs.diagnostics["regularize"] > 0
    (True, True)

    Raises
    ------
    AssumptionError
        Rank of D12 / D21 (the message suggests ``regularize=`` and ``method="lmi"``),
        stabilisability of (A, B2) and detectability of (C2, A) ("not stabilisable: mode
        s = ..."), the two imaginary-axis rank conditions (each named in the message).
    SynthesisError
        No feasible gamma up to ``gamma_max`` (default 1e8 times the plant's scale), or a
        controller that fails verification.
    """
    t0 = time.perf_counter()
    gamma_tol = real_scalar("gamma_tol", gamma_tol, low=1e-14, high=0.5)
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise ValueError(f"max_iter must be an integer >= 1, got {max_iter!r}")
    auto = isinstance(regularize, str) and regularize.lower() == "auto"
    if regularize is not None and not auto:
        if isinstance(regularize, str) or isinstance(regularize, bool):
            raise ValueError(f"regularize must be None, a positive float or 'auto', got "
                             f"{regularize!r}")
        regularize = real_scalar("regularize", regularize, low=0.0, low_open=True)
    Porig, pl0 = as_partitioned(P, nmeas, ncon)
    # stabilisability/detectability first: no regularisation can repair them, and the
    # message must name the mode rather than a rank condition
    _check_pbh(balanced(pl0))
    args = (gamma_tol, gamma_min, gamma_max, max_iter)
    if regularize is None:
        return _design(Porig, pl0, nmeas, ncon, t0, *args)
    if auto and _singularity(pl0) is None:
        try:
            return _design(Porig, pl0, nmeas, ncon, t0, *args)
        except AssumptionError as exc:
            if "imaginary-axis" not in str(exc):
                raise
            # a regular plant with a zero on the axis (an integrator in a weight, say): the
            # regularised design below adds eps x to z and eps w_x to x', which removes it
    if not auto:
        return _regularized(Porig, pl0, nmeas, ncon, float(regularize), t0, args)
    best, tried, last = _auto_search(
        lambda eps: _regularized(Porig, pl0, nmeas, ncon, eps, t0, args), _reg_scale(pl0))
    weights = _channel_weights(pl0)
    if weights is not None:
        # channels of very different sizes: a common eps drowns the small measurements in
        # noise (or makes the small controls expensive) long before it is negligible on the
        # large ones, whose Riccati equations are then ill-conditioned (AC18: rows of C2
        # 7e-3 and 1e3); eps_i = 10^-k times each channel's own norm is a second family
        bw, tw, lw = _auto_search(
            lambda eps: _regularized(Porig, pl0, nmeas, ncon, eps, t0, args, weights),
            _reg_scale(pl0))
        tried = tried + tw
        if bw is not None and (best is None or _rank(bw) < _rank(best)):
            best = bw
        last = last or lw
    if best is None:
        raise SynthesisError(f"Riccati synthesis with regularize='auto': no eps in "
                             f"{_reg_scale(pl0) * 10.0 ** -_AUTO_K[0]:.3g} ... "
                             f"{_reg_scale(pl0) * 10.0 ** -_AUTO_K[-1]:.3g} gave a verified "
                             f"controller (last failure: {last}). Hint: use method='lmi'")
    diag = dict(best.diagnostics)
    diag["regularize_ladder"] = tried
    diag["regularize_families"] = 1 if weights is None else 2
    return result(best.gamma, best.controller, best.closed_loop, best.closed_loop_norm,
                  "riccati", time.perf_counter() - t0, best.status, diag)


def _auto_search(design, scale: float):
    """``regularize="auto"``: the eps whose design has the smallest *verified* norm.

    ``design(eps)`` returns a verified result (its ``gamma`` is the original loop's norm) or
    raises SynthesisError.  The verified norm is not monotone in eps: it falls towards the
    singular infimum as eps -> 0, can sit on a plateau for a few decades before falling again,
    and rises once the central controller's gains (~1/eps) make the loop ill-conditioned.  A
    stop at the first decade that improves by less than 1e-4 therefore ended on plateaus
    (ROC4 14.5 vs 9.53 for the LMI) or before the fall (PAS 2.57 vs 1.03e-6).  Here every
    decade 10^-1 ... 10^-12 is tried until the norm has been more than 1e-3 above the
    best for ``_AUTO_PAST`` decades past it (a plateau within 1e-3 goes on), or two designs in a row fail after a success; then the
    best decade is refined by a golden-section search on log10(eps) over its two neighbouring
    decades (five steps: its two interior points, then one new design per step, six designs).
    So at most 12 + 6 = 18 Riccati designs, each verified on the original plant (and ranked
    by :func:`_rank`).  Returns
    ``(best, tried, last_failure)``.
    """
    tried, cache, last = [], {}, ""

    def at(k: float):
        nonlocal last
        key = round(float(k), 6)
        if key not in cache:
            eps = scale * 10.0 ** -key
            try:
                cache[key] = design(eps)
                tried.append((eps, cache[key].gamma))
            except SynthesisError as exc:        # AssumptionError included
                cache[key], last = None, str(exc)
                tried.append((eps, None))
        return _rank(cache[key])

    best_k, fails = None, 0
    for k in _AUTO_K:
        g = at(k)
        if not np.isfinite(g):
            fails += 1
            if best_k is not None and fails >= 2:
                break
            continue
        fails = 0
        if best_k is None or g < at(best_k):
            best_k = k
        elif k - best_k >= _AUTO_PAST and all(at(j) > (1.0 + 1e-3) * at(best_k)
                                                for j in range(best_k + 1, k + 1)):
            break
    if best_k is None:
        return None, tried, last
    # golden section on [best_k - 1, best_k + 1] (log10 eps), the rungs as the ends
    lo, hi = best_k - 1.0, best_k + 1.0
    phi = 0.5 * (np.sqrt(5.0) - 1.0)
    x1, x2 = hi - phi * (hi - lo), lo + phi * (hi - lo)
    for _ in range(5):
        if at(x1) <= at(x2):
            lo, hi, x1, x2 = lo, x2, x2 - phi * (x2 - lo), x1
        else:
            lo, hi, x1, x2 = x1, hi, x2, x1 + phi * (hi - x1)
    kbest = min((k for k in cache if cache[k] is not None), key=lambda k: _rank(cache[k]))
    return cache[kbest], tried, last


def _rank(r) -> float:
    """What regularize="auto" minimises: the verified norm, or, for a loop whose norm needed
    extended precision (controller gains ~1e16 at tiny eps: NN12's double-precision loop is
    6.39, its exact one 6.21), the larger of that and the double-precision loop's norm, so
    that the chosen loop is one that can be formed and checked in double precision."""
    if r is None:
        return np.inf
    return max(r.gamma, float(r.diagnostics.get("norm_double", r.gamma)))


def _singularity(pl: Plant) -> str | None:
    """Why the plant is singular for the Riccati formulas (None if D12, D21 are full rank)."""
    _n, m1, m2, p1, p2 = pl.dims
    if p1 < m2 or m1 < p2:
        return "dimensions"
    s12 = np.linalg.svd(pl.D12, compute_uv=False)
    s21 = np.linalg.svd(pl.D21, compute_uv=False)
    sc12 = max(1.0, float(np.max(np.abs(pl.D12)))) if pl.D12.size else 1.0
    sc21 = max(1.0, float(np.max(np.abs(pl.D21)))) if pl.D21.size else 1.0
    if s12.size < m2 or (s12.size and s12.min() <= _RANK_RTOL * sc12):
        return "D12"
    if s21.size < p2 or (s21.size and s21.min() <= _RANK_RTOL * sc21):
        return "D21"
    return None


def _reg_scale(pl: Plant) -> float:
    """Scale of the regularisation: the norms of [C1, D12] and [B1; D21] (balanced plant)."""
    b = balanced(pl)
    s = max(np.linalg.norm(np.hstack([b.C1, b.D12]), 2) if b.C1.size else 0.0,
            np.linalg.norm(np.vstack([b.B1, b.D21]), 2) if b.B1.size else 0.0)
    return float(s) if s > 0.0 else 1.0


def _channel_weights(pl: Plant):
    """Per-channel weights of regularize="auto" (None if the channels are alike).

    ``(wu, wv)``: the norms of the columns of ``[B2; D12]`` and of the rows of ``[C2, D21]``
    of the balanced plant over :func:`_reg_scale`, so that ``eps_j = eps wu_j``,
    ``eps_i = eps wv_i``; None when neither set spreads by more than ``_AUTO_SPREAD`` (the
    family would repeat the common eps) or a channel is zero (its eps would be 0)."""
    b = balanced(pl)
    wu = np.linalg.norm(np.vstack([b.B2, b.D12]), axis=0)
    wv = np.linalg.norm(np.hstack([b.C2, b.D21]), axis=1)
    if not (wu.size and wv.size and wu.min() > 0.0 and wv.min() > 0.0):
        return None
    if max(wu.max() / wu.min(), wv.max() / wv.min()) <= _AUTO_SPREAD:
        return None
    s = _reg_scale(pl)
    return wu / s, wv / s


def _augmented(pl: Plant, eps: float, states: bool, weights=None) -> Plant:
    """``z_aug = [z; eps u (; eps x)]``, ``y_aug = y + eps v``, ``(x' += eps w_x)``; with
    ``weights = (wu, wv)`` the u and v terms are ``eps diag(wu) u`` and ``eps diag(wv) v``."""
    n, m1, m2, p1, p2 = pl.dims
    I, Z = np.eye, np.zeros
    kx = n if states else 0
    wu, wv = (np.ones(m2), np.ones(p2)) if weights is None else weights
    B1 = np.hstack([pl.B1, Z((n, p2)), eps * I(n)[:, :kx]])
    C1 = np.vstack([pl.C1, Z((m2, n)), eps * I(n)[:kx]])
    D11 = np.zeros((p1 + m2 + kx, m1 + p2 + kx))
    D11[:p1, :m1] = pl.D11
    D12 = np.vstack([pl.D12, eps * np.diag(wu), Z((kx, m2))])
    D21 = np.hstack([pl.D21, eps * np.diag(wv), Z((p2, kx))])
    return Plant(pl.A, B1, pl.B2, C1, pl.C2, D11, D12, D21, pl.D22)


def _regularized(Porig: LTISystem, pl: Plant, nmeas: int, ncon: int, eps: float, t0: float,
                 args, weights=None) -> HinfResult:
    """Design for z_aug = [z; eps u], y_aug = y + eps v; verify on the original plant.

    If the augmented plant violates an imaginary-axis condition (a mode on the axis that z
    does not see or w does not reach, e.g. an integrator in COMPleib's AC1), the state is
    regularised too: ``z_aug`` also gets ``eps x`` and ``x'`` an extra disturbance
    ``eps w_x``, which satisfies both conditions at every frequency.  ``weights``: per-channel
    factors of eps (see :func:`_channel_weights`)."""
    states = False
    try:
        aug = _augmented(pl, eps, False, weights)
        ra = _design(aug.to_lti(), aug, nmeas, ncon, t0, *args)
    except AssumptionError as exc:
        if "imaginary-axis" not in str(exc):
            raise
        states = True
        aug = _augmented(pl, eps, True, weights)
        ra = _design(aug.to_lti(), aug, nmeas, ncon, t0, *args)
    # the original loop w -> z is a sub-block of the augmented w_aug -> z_aug: same poles,
    # norm <= the augmented design's gamma; its independently computed norm is the answer
    okv, cl, nrm, why = verify(Porig, ra.controller, nmeas, ncon, ra.gamma)
    if not okv:
        raise SynthesisError(f"Riccati synthesis with regularize={eps:.3g}: the controller "
                             f"failed verification on the original plant ({why}). Hint: try "
                             "another eps or method='lmi'")
    # the norm-evaluation keys of the augmented loop are replaced by the original loop's
    diag = {k: v for k, v in ra.diagnostics.items()
            if k not in ("norm_accuracy", "norm_evaluation", "norm_double")}
    diag.update(regularize=float(eps), gamma_regularized=float(ra.gamma),
                regularized_states=states,
                regularize_channels=None if weights is None else
                [float(eps) * w for w in np.concatenate(weights)])
    return result(nrm, ra.controller, cl, nrm, "riccati", time.perf_counter() - t0, ra.status,
                  diag)


def _design(Porig: LTISystem, pl0: Plant, nmeas: int, ncon: int, t0: float, gamma_tol: float,
            gamma_min, gamma_max, max_iter: int) -> HinfResult:
    """Riccati design for the partitioned plant ``pl0`` (verified against ``Porig``)."""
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
    points = []                      # (gamma, ok, margins) for the predictions
    gtest = _GammaTest(npl)

    def test(g):
        ok, d = gtest(g)
        iters.append((g, ok, d.get("reason", "")))
        points.append((g, ok, _margins(ok, g, d)))
        return ok, d

    # bracket: find a feasible upper bound (failures on the way raise the lower bound)
    hi = min(gmax, max(2.0 * lo, 1.0) if lo > 0 else 1.0)
    ok, dhi = test(hi)
    while not ok and hi < gmax:
        lo = max(lo, hi)
        hi = min(gmax, hi * 10.0)
        ok, dhi = test(hi)
    if not ok:
        what = "the given gamma range" if user_max else f"gamma up to {gmax:.3g}"
        raise SynthesisError(f"Riccati synthesis: no stabilising controller achieves {what} "
                             f"(last test: {dhi.get('reason', '')}). Hint: check the plant "
                             "(stabilisability/detectability) or increase gamma_max")
    lo, hi, dhi = _search(test, points, lo, hi, dhi, gamma_tol, max_iter,
                          floor=1e-10 * min(hi, scale), count=lambda: len(iters))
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
