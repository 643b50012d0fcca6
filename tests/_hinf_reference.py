"""An independent H-infinity norm for the tests (shares no code with casbeam; numpy only).

Method: a dense frequency grid (logarithmic over the poles' range plus a fine cluster at every
pole's damped and natural frequency, spaced by the pole's own real part, so that resonances
as sharp as zeta = 1e-9 are sampled across their width), the gain evaluated by a pivoted
solve ``(j w I - A) X = B`` on a state scaled by a Parlett-Reinsch balancing written here,
golden-section refinement of every grid maximum within 1 % of the best one, and a Hamiltonian
check (the Zhou-Doyle-Glover form, not casbeam's Boyd-Balakrishnan form) that no level
crossing exists just above the answer.

For closed loops whose double-precision gain is itself rounding noise at the 1e-6 level
(controller gains ~1e12): :class:`ExtendedReference` (the solve in ``np.clongdouble``) and
:func:`mp_gain` / :func:`mp_loop_gain` (mpmath, the loop never formed in double).
"""

from __future__ import annotations

import numpy as np

_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0


def _balance_states(A, B, C):
    """Diagonal powers-of-two scaling d (x = diag(d) x_new) equalising the row and column
    norms of [[A, |B|], [|C|, 0]] (Parlett & Reinsch 1969, 1-norm variant)."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = np.abs(A)
    M[:n, n] = np.abs(B).sum(axis=1)
    M[n, :n] = np.abs(C).sum(axis=0)
    d = np.ones(n + 1)
    for _sweep in range(200):
        changed = False
        for i in range(n):
            Md = M * (d[None, :] / d[:, None])          # entries of D^-1 M D
            c = Md[:, i].sum() - Md[i, i]
            r = Md[i, :].sum() - Md[i, i]
            if c == 0.0 or r == 0.0:
                continue
            f = 1.0
            while c < r / 2.0:
                c, r, f = c * 2.0, r / 2.0, f * 2.0
            while c >= r * 2.0:
                c, r, f = c / 2.0, r * 2.0, f / 2.0
            if f != 1.0:
                d[i] *= f
                changed = True
        if not changed:
            break
    t = d[:n] / d[n]
    return A * (t[None, :] / t[:, None]), B / t[:, None], C * t[None, :]


class Reference:
    """Independent norm of (A, B, C, D); ``lower`` is an evaluated gain."""

    def __init__(self, A, B, C, D):
        A, B, C, D = (np.array(x, dtype=float) for x in (A, B, C, D))
        self.D = D
        self.A, self.B, self.C = _balance_states(A, B, C)
        self.n = A.shape[0]
        self.poles = np.linalg.eigvals(A)

    def gain(self, w) -> np.ndarray:
        w = np.atleast_1d(np.asarray(w, dtype=float))
        out = np.empty(w.size)
        eye = np.eye(self.n)
        for i, wi in enumerate(w):
            G = self.C @ np.linalg.solve(1j * wi * eye - self.A, self.B) + self.D
            out[i] = np.linalg.svd(G, compute_uv=False)[0]
        return out

    def _grid(self) -> np.ndarray:
        mag = np.abs(self.poles)
        lo, hi = max(mag.min(), 1e-6) * 1e-3, max(mag.max(), 1e-6) * 1e3
        pts = [np.geomspace(lo, hi, 3000), [0.0]]
        for p in self.poles:
            width = max(abs(p.real), 1e-300)
            for c in (abs(p.imag), abs(p)):
                pts.append(c + width * np.linspace(-8.0, 8.0, 161))
        w = np.concatenate(pts)
        return np.unique(w[w >= 0.0])

    def _golden(self, a: float, b: float) -> tuple[float, float]:
        x1, x2 = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
        f1, f2 = self.gain(x1)[0], self.gain(x2)[0]
        for _ in range(200):
            if b - a <= 1e-15 * max(abs(b), 1e-300):
                break
            if f1 < f2:
                a, x1, f1 = x1, x2, f2
                x2 = a + _GOLDEN * (b - a)
                f2 = self.gain(x2)[0]
            else:
                b, x2, f2 = x2, x1, f1
                x1 = b - _GOLDEN * (b - a)
                f1 = self.gain(x1)[0]
        return (f1, x1) if f1 >= f2 else (f2, x2)

    def norm(self) -> tuple[float, float]:
        """(norm, peak frequency in rad/s); the norm is the largest gain evaluated."""
        dn = float(np.linalg.norm(self.D, 2)) if self.D.size else 0.0
        w = self._grid()
        v = self.gain(w)
        best, wbest = (dn, np.inf) if dn >= v.max() else (float(v.max()), float(w[np.argmax(v)]))
        peaks = np.flatnonzero((v[1:-1] >= v[:-2]) & (v[1:-1] >= v[2:])) + 1
        for i in peaks:
            if v[i] < 0.99 * v.max():
                continue
            f, x = self._golden(w[i - 1], w[i + 1])
            if f > best:
                best, wbest = f, x
        return best, wbest

    def crossings(self, gam: float) -> np.ndarray:
        """Frequencies (rad/s) where the ZDG Hamiltonian at level ``gam`` has an eigenvalue
        within 1e-7 (relative) of the axis *and* the gain there is within 1e-9 of ``gam``."""
        A, B, C, D = self.A, self.B, self.C, self.D
        m = D.shape[1]
        R = gam**2 * np.eye(m) - D.T @ D
        Ri = np.linalg.inv(R)
        E = A + B @ Ri @ D.T @ C
        H = np.block([[E, B @ Ri @ B.T],
                      [-C.T @ (np.eye(D.shape[0]) + D @ Ri @ D.T) @ C, -E.T]])
        lam = np.linalg.eigvals(H)
        near = np.abs(lam.real) <= 1e-7 * np.maximum(np.abs(lam), 1e-12 * np.abs(lam).max())
        w = np.unique(np.abs(lam[near].imag))
        if w.size == 0:
            return w
        return w[self.gain(w) >= gam * (1.0 - 1e-9)]


def reference_norm(A, B, C, D) -> tuple[float, float]:
    """Independent (norm, peak frequency) of a stable (A, B, C, D)."""
    return Reference(A, B, C, D).norm()


def golden_max(f, a: float, b: float, iters: int):
    """Golden-section search for the largest ``f`` on [a, b]; returns the best value seen.

    Each iteration shrinks the bracket by 0.618, so ``iters`` sets the resolution in the
    argument (70 iterations: 0.618^70 ~ 2e-15 of the bracket).
    """
    r = (np.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = b - r * (b - a), a + r * (b - a)
    f1, f2 = f(x1), f(x2)
    for _ in range(iters):
        if f1 < f2:
            a, x1, f1 = x1, x2, f2
            x2 = a + r * (b - a)
            f2 = f(x2)
        else:
            b, x2, f2 = x2, x1, f1
            x1 = b - r * (b - a)
            f1 = f(x1)
    return max(f1, f2)


# ------------------------------------------- extended-precision gains (ill-conditioned loops)
#
# A closed loop with controller gains of 1e9..1e12 (COMPleib JE2, LMI: |B_K| ~ 2e12) has
# cond(j w I - A) so large that every double-precision gain above is off by up to 2e-6
# (2.5e-5 with scipy's A-only balancing), and a grid or golden-section maximum of it is the
# maximum of that rounding noise, not of the gain.  The solve below is carried out in
# np.clongdouble (64-bit mantissa on x86: its errors are 4.9e-4 times the double ones) and
# the peak is confirmed in mpmath.


def _solve_ext(M: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``M[k] X[k] = B[k]`` for a stack, Gaussian elimination with partial pivoting in the
    dtype of ``M`` (written here: no LAPACK, which is double only)."""
    M, X = M.copy(), B.copy()
    nb, n, _ = M.shape
    ar = np.arange(nb)
    for k in range(n):
        piv = k + np.argmax(np.abs(M[:, k:, k]), axis=1)
        rk = M[ar, k].copy()
        M[ar, k] = M[ar, piv]
        M[ar, piv] = rk
        xk = X[ar, k].copy()
        X[ar, k] = X[ar, piv]
        X[ar, piv] = xk
        f = M[:, k + 1:, k] / M[:, k, k][:, None]
        M[:, k + 1:, k:] -= f[:, :, None] * M[:, k, None, k:]
        X[:, k + 1:] -= f[:, :, None] * X[:, k, None, :]
    for k in range(n - 1, -1, -1):
        X[:, k] -= np.einsum("bj,bjm->bm", M[:, k, k + 1:], X[:, k + 1:])
        X[:, k] /= M[:, k, k][:, None]
    return X


class ExtendedReference(Reference):
    """:class:`Reference` with the gain's solve in extended precision (``np.clongdouble``)
    and a log grid instead of the per-pole clusters (the extended solve costs ~1 ms per
    frequency at n = 42): ``per_decade`` points per decade plus 9 points across the band of
    every pole (``Im p + Re p * [-2 .. 2]``), so any resonance is sampled across its width."""

    def __init__(self, A, B, C, D, per_decade: int = 120):
        super().__init__(A, B, C, D)
        self.per_decade = int(per_decade)

    def gain(self, w) -> np.ndarray:
        w = np.atleast_1d(np.asarray(w, dtype=float))
        ext = np.clongdouble
        out = np.empty(w.size)
        for i in range(0, w.size, 256):
            wi = w[i:i + 256]
            M = ((1j * wi.astype(np.longdouble)).astype(ext)[:, None, None]
                 * np.eye(self.n, dtype=ext) - self.A.astype(ext))
            X = _solve_ext(M, np.broadcast_to(self.B.astype(ext), (wi.size,) + self.B.shape))
            # sigma_max of T is perfectly conditioned (error <= eps ||T||): double SVD
            T = (self.C.astype(ext) @ X + self.D).astype(complex)
            out[i:i + 256] = np.linalg.svd(T, compute_uv=False)[:, 0]
        return out

    def _grid(self) -> np.ndarray:
        mag = np.abs(self.poles)
        lo, hi = max(mag.min(), 1e-6) * 1e-3, max(mag.max(), 1e-6) * 1e3
        pts = [np.geomspace(lo, hi, int(np.ceil(np.log10(hi / lo) * self.per_decade))), [0.0]]
        for p in self.poles:
            pts.append(abs(p.imag) + abs(p.real) * np.linspace(-2.0, 2.0, 9))
        w = np.concatenate(pts)
        return np.unique(w[w >= 0.0])


def _mp_response(mp, A, B, C, D, s):
    """``C (s I - A)^-1 B + D`` as an mpmath matrix at the working precision: Gaussian
    elimination with partial pivoting on Python lists, all right-hand sides at once."""
    n, m = B.shape
    if n == 0:
        return mp.matrix(D.tolist()) if D.size else mp.matrix(*D.shape)
    M = [[(s if i == j else 0) - mp.mpf(float(A[i, j])) for j in range(n)]
         + [mp.mpf(float(x)) for x in B[i]] for i in range(n)]
    for k in range(n):
        piv = max(range(k, n), key=lambda r: abs(M[r][k]))
        M[k], M[piv] = M[piv], M[k]
        rk, inv = M[k], 1 / M[k][k]
        for r in range(k + 1, n):
            f = M[r][k] * inv
            if f:
                row = M[r]
                for j in range(k + 1, n + m):
                    row[j] -= f * rk[j]
    X = [[mp.mpc(0)] * m for _ in range(n)]
    for k in range(n - 1, -1, -1):
        inv = 1 / M[k][k]
        for j in range(m):
            acc = M[k][n + j]
            for q in range(k + 1, n):
                acc -= M[k][q] * X[q][j]
            X[k][j] = acc * inv
    T = mp.matrix(D.shape[0], m)
    for i in range(D.shape[0]):
        for j in range(m):
            acc = mp.mpf(float(D[i, j]))
            for q in range(n):
                if C[i, q]:
                    acc += mp.mpf(float(C[i, q])) * X[q][j]
            T[i, j] = acc
    return T


def _smax_rounded(T) -> float:
    """sigma_max of an mpmath matrix rounded to double (perfectly conditioned: the error is
    at most eps ||T||)."""
    Td = np.array([[complex(T[i, j]) for j in range(T.cols)] for i in range(T.rows)])
    return float(np.linalg.svd(Td, compute_uv=False)[0]) if Td.size else 0.0


def mp_gain(A, B, C, D, w: float, dps: int = 30) -> float:
    """``sigma_max(C (j w I - A)^-1 B + D)`` with the solve in mpmath at ``dps`` digits."""
    import mpmath as mp
    A, B, C, D = (np.atleast_2d(np.array(x, dtype=float)) for x in (A, B, C, D))
    with mp.workdps(dps):
        return _smax_rounded(_mp_response(mp, A, B, C, D, mp.mpc(0, float(w))))


def mp_loop_gain(P, K, nmeas: int, ncon: int, w: float, dps: int = 30) -> float:
    """sigma_max of the lower LFT ``P11 + P12 K (I - P22 K)^-1 P21`` at ``j w``, every step
    in mpmath at ``dps`` digits from the plant's and the controller's own (A, B, C, D): no
    closed-loop model is formed in double."""
    import mpmath as mp
    P = [np.atleast_2d(np.array(x, dtype=float)) for x in P]
    K = [np.atleast_2d(np.array(x, dtype=float)) for x in K]
    p1, m1 = P[2].shape[0] - nmeas, P[1].shape[1] - ncon
    with mp.workdps(dps):
        s = mp.mpc(0, float(w))
        G, Kw = _mp_response(mp, *P, s), _mp_response(mp, *K, s)
        G11, G12 = G[0:p1, 0:m1], G[0:p1, m1:m1 + ncon]
        G21, G22 = G[p1:p1 + nmeas, 0:m1], G[p1:p1 + nmeas, m1:m1 + ncon]
        Mk = mp.eye(nmeas) - G22 * Kw
        Z = mp.matrix(nmeas, m1)
        for j in range(m1):                 # (lu_solve takes one right-hand side)
            col = mp.lu_solve(Mk, G21[:, j])
            for i in range(nmeas):
                Z[i, j] = col[i]
        return _smax_rounded(G11 + G12 * (Kw * Z))
