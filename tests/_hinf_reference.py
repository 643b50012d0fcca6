"""An independent H-infinity norm for the tests (shares no code with casbeam; numpy only).

Method: a dense frequency grid (logarithmic over the poles' range plus a fine cluster at every
pole's damped and natural frequency, spaced by the pole's own real part, so that resonances
as sharp as zeta = 1e-9 are sampled across their width), the gain evaluated by a pivoted
solve ``(j w I - A) X = B`` on a state scaled by a Parlett-Reinsch balancing written here,
golden-section refinement of every grid maximum within 1 % of the best one, and a Hamiltonian
check (the Zhou-Doyle-Glover form, not casbeam's Boyd-Balakrishnan form) that no level
crossing exists just above the answer.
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
