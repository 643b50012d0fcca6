"""COMPleib loader shared by tests/test_compleib.py and benchmarks/bench_hinf.py.

Plants are in ``tests/data/compleib/<NAME>.mat`` (see its README): keys A, B1, B, C1, C, D11,
D12, D21 (D22 = 0); nmeas = ny, ncon = nu.  Reference best verified gammas (from the
benchmark) are in ``tests/data/compleib_reference.json``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parent / "data"
COMPLEIB = DATA / "compleib"
REFERENCE = DATA / "compleib_reference.json"


def names() -> list[str]:
    """Names of the stored plants, sorted."""
    return sorted(p.stem for p in COMPLEIB.glob("*.mat"))


def load(name: str):
    """``(A, B, C, D), nmeas, ncon`` of a COMPleib plant as a generalized plant [w; u] -> [z; y]."""
    import scipy.io as sio
    d = sio.loadmat(COMPLEIB / f"{name}.mat")
    A, B1, B2 = (np.atleast_2d(np.asarray(d[k], float)) for k in ("A", "B1", "B"))
    C1, C2 = (np.atleast_2d(np.asarray(d[k], float)) for k in ("C1", "C"))
    nx, nw, nu, nz, ny = (int(np.squeeze(d[k])) for k in ("nx", "nw", "nu", "nz", "ny"))

    def blk(key, r, c):
        M = np.asarray(d[key], float) if key in d else np.zeros((r, c))
        return np.zeros((r, c)) if M.size == 0 else M.reshape(r, c)

    B1, B2 = B1.reshape(nx, nw), B2.reshape(nx, nu)
    C1, C2 = C1.reshape(nz, nx), C2.reshape(ny, nx)
    D = np.block([[blk("D11", nz, nw), blk("D12", nz, nu)],
                  [blk("D21", ny, nw), np.zeros((ny, nu))]])
    return (A.reshape(nx, nx), np.hstack([B1, B2]), np.vstack([C1, C2]), D), ny, nu


def reference() -> dict:
    """``{name: {"gamma": best verified closed-loop norm or None, "how": ..., ...}}``."""
    return json.loads(REFERENCE.read_text())["plants"] if REFERENCE.exists() else {}


# ------------------------------------------------ independent checks (numpy/scipy only)


def closed_loop(P, K, nmeas: int, ncon: int):
    """``(A, B, C, D)`` of F_l(P, K), ``u = K y``, written out here (no casbeam code)."""
    A, B, C, D = (np.asarray(M, float) for M in P)
    AK, BK, CK, DK = (np.atleast_2d(np.asarray(M, float)) for M in K)
    nk = AK.shape[0]
    m1, p1 = B.shape[1] - ncon, C.shape[0] - nmeas
    B1, B2, C1, C2 = B[:, :m1], B[:, m1:], C[:p1], C[p1:]
    D11, D12, D21, D22 = D[:p1, :m1], D[:p1, m1:], D[p1:, :m1], D[p1:, m1:]
    BK, CK, DK = BK.reshape(nk, nmeas), CK.reshape(ncon, nk), DK.reshape(ncon, nmeas)
    # u = E (CK xk + DK C2 x + DK D21 w), E = (I - DK D22)^-1;  y = C2 x + D21 w + D22 u
    E = np.linalg.inv(np.eye(ncon) - DK @ D22)
    Ux, Uk, Uw = E @ DK @ C2, E @ CK, E @ DK @ D21
    Yx, Yk, Yw = C2 + D22 @ Ux, D22 @ Uk, D21 + D22 @ Uw
    Acl = np.block([[A + B2 @ Ux, B2 @ Uk], [BK @ Yx, AK + BK @ Yk]])
    Bcl = np.vstack([B1 + B2 @ Uw, BK @ Yw])
    Ccl = np.hstack([C1 + D12 @ Ux, D12 @ Uk])
    return Acl, Bcl, Ccl, D11 + D12 @ Uw


def spectral_abscissa(A) -> float:
    A = np.asarray(A, float)
    return float(np.max(np.linalg.eigvals(A).real)) if A.size else -np.inf


def _gain(A, B, C, D, w: float) -> float:
    n = A.shape[0]
    if not np.isfinite(w):
        return float(np.linalg.norm(D, 2)) if D.size else 0.0
    M = 1j * w * np.eye(n) - A                          # exact: A real, w on the diagonal
    X = np.linalg.solve(M, B)                           # LU with partial pivoting
    # one step of refinement with the residual and C X in extended precision: on loops with
    # huge controller gains (JE2's LMI loop, |BK| ~ 2e12) a plain double solve is off by up
    # to 2.5e-5 at low frequency, and the search below would converge on that noise
    # (tests/test_hinf_precision.py holds that loop with its mpmath norm)
    ext = np.clongdouble
    Xe = X.astype(ext)
    Xe += np.linalg.solve(M, (B - M.astype(ext) @ Xe).astype(complex)).astype(ext)
    return float(np.linalg.norm((C.astype(ext) @ Xe + D).astype(complex), 2))


def hinf_bracket(sys, rtol: float = 1e-6):
    """``(lower, upper)`` of the H-infinity norm of a stable (A, B, C, D), independently.

    The realisation is balanced (scipy matrix_balance, a similarity: same transfer function);
    the lower bound is the largest gain on a dense grid plus the poles' damped frequencies,
    refined by golden-section search; ``upper = lower (1 + rtol)`` is certified when the
    Hamiltonian at that level has no eigenvalue on the imaginary axis, else ``upper = inf``.
    """
    import scipy.linalg as sla
    from scipy.optimize import minimize_scalar
    A, B, C, D = (np.atleast_2d(np.asarray(M, float)) for M in sys)
    n = A.shape[0]
    if n == 0:
        v = float(np.linalg.norm(D, 2))
        return v, v
    _, (s, perm) = sla.matrix_balance(A, permute=False, separate=True)
    A, B, C = A * (1 / s)[:, None] * s[None, :], B / s[:, None], C * s[None, :]
    lam = np.linalg.eigvals(A)
    lo, hi = max(np.min(np.abs(lam)), 1e-8) * 1e-3, max(np.max(np.abs(lam)), 1e-8) * 1e3
    grid = np.concatenate([[0.0, np.inf], np.geomspace(lo, hi, 1500), np.abs(lam.imag)])
    vals = np.array([_gain(A, B, C, D, w) for w in grid])
    best = float(np.max(vals))
    fin = np.isfinite(grid)
    order = np.argsort(-np.where(fin, vals, -1))[:6]
    lg = np.log(np.geomspace(lo, hi, 1500))
    for k in order:
        w0 = grid[k]
        if w0 <= 0:
            continue
        a, b = np.log(w0) - 0.02, np.log(w0) + 0.02
        r = minimize_scalar(lambda t: -_gain(A, B, C, D, np.exp(t)), bounds=(a, b),
                            method="bounded", options={"xatol": 1e-12})
        best = max(best, -float(r.fun))
    del lg
    if best == 0.0:
        return 0.0, 0.0
    g = best * (1 + rtol)
    m, p = B.shape[1], C.shape[0]
    R = D.T @ D - g**2 * np.eye(m)
    S = D @ D.T - g**2 * np.eye(p)
    H11 = A - B @ np.linalg.solve(R, D.T @ C)
    H = np.block([[H11, -g * B @ np.linalg.solve(R, B.T)],
                  [g * C.T @ np.linalg.solve(S, C), -H11.T]])
    ev = np.linalg.eigvals(H)
    on = np.abs(ev.real) <= 1e-8 * np.maximum(np.abs(ev), 1e-12 * np.linalg.norm(H, 1))
    return best, (g if not np.any(on) else np.inf)


# ------------------------------------------------------------ seeded random plants

RANDOM_KINDS = ("scaled", "lightly damped", "singular", "d22", "unstable")


def random_plant(seed: int, kind: str):
    """A seeded generalized plant ``((A, B, C, D), nmeas, ncon)`` off the happy path.

    ``kind``: ``"scaled"`` (state similarity and channel units spanning 10^+-4),
    ``"lightly damped"`` (modal chain, damping ratios 1e-4..1e-3), ``"singular"`` (D21 = 0
    and D12 rank deficient), ``"d22"`` (D22 != 0), ``"unstable"`` (right-half-plane poles).
    Every plant is stabilisable and detectable (B2, C2 dense).
    """
    if kind not in RANDOM_KINDS:
        raise ValueError(f"kind must be one of {RANDOM_KINDS}, got {kind!r}")
    rng = np.random.default_rng([seed, RANDOM_KINDS.index(kind)])
    n, m1, m2, p1, p2 = int(rng.integers(3, 7)), 2, int(rng.integers(1, 3)), 2, int(rng.integers(1, 3))
    if kind == "lightly damped":
        k = (n + 1) // 2
        n = 2 * k
        wn = np.sort(rng.uniform(1.0, 50.0, k))
        z = 10 ** rng.uniform(-4, -3, k)
        A = sla_block([[[0.0, w], [-w, -2 * zz * w]] for w, zz in zip(wn, z)])
    else:
        A = rng.standard_normal((n, n))
        shift = -np.max(np.linalg.eigvals(A).real) - rng.uniform(0.1, 1.0)
        if kind == "unstable":
            shift += rng.uniform(0.5, 1.5)          # some poles in the right half plane
        A = A + shift * np.eye(n)
    B1, B2 = rng.standard_normal((n, m1)), rng.standard_normal((n, m2))
    C1, C2 = rng.standard_normal((p1, n)), rng.standard_normal((p2, n))
    D11 = 0.1 * rng.standard_normal((p1, m1))
    D12 = np.vstack([np.zeros((p1 - m2, m2)), np.eye(m2)]) if p1 >= m2 else rng.standard_normal((p1, m2))
    D21 = np.hstack([np.zeros((p2, m1 - p2)), np.eye(p2)]) if m1 >= p2 else rng.standard_normal((p2, m1))
    D22 = np.zeros((p2, m2))
    if kind == "singular":
        D21 = np.zeros((p2, m1))
        D12 = np.zeros((p1, m2))
        D12[0, 0] = 1.0                              # rank 1 < m2 when m2 = 2
    if kind == "d22":
        D22 = rng.standard_normal((p2, m2))
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D = np.block([[D11, D12], [D21, D22]])
    if kind == "scaled":
        t = 10 ** rng.uniform(-4, 4, n)              # x = T x': same transfer function
        A, B, C = A * (1 / t)[:, None] * t[None, :], B / t[:, None], C * t[None, :]
        su, sy = 10 ** rng.uniform(-3, 3, m2), 10 ** rng.uniform(-3, 3, p2)
        B[:, m1:] *= su[None, :]
        D[:, m1:] *= su[None, :]
        C[p1:] *= sy[:, None]
        D[p1:] *= sy[:, None]
    return (A, B, C, D), p2, m2


def sla_block(blocks):
    import scipy.linalg as sla
    return sla.block_diag(*[np.asarray(b, float) for b in blocks])
