"""Extended-precision verification of ill-conditioned closed loops (private).

A near-optimal H-infinity controller can have gains of 1e9..1e15 (singular plants: the
optimum is approached only as the controller grows without bound).  Its closed loop
``F_l(P, K)`` formed in double precision then carries rounding errors of
``eps |K| ~ 1e-7..1e-1`` in its state-space matrices, and a gain evaluated from that model is
off by as much, whatever norm algorithm is run on it (COMPleib NN17, LMI: the double
precision loop's peak is 1.7e-5 above the exact one; riccati with regularize="auto" on a plant
with D12 = D21 = 0: 3.6e-5 below).

Here the loop is never formed.  At a frequency ``w`` the plant's and the controller's own
(balanced) realisations give ``P(jw)`` and ``K(jw)`` by Gaussian elimination with partial
pivoting carried out in ``np.clongdouble`` (64-bit mantissa on x86: eps 5.4e-20), and the
lower LFT ``T = P11 + P12 K (I - P22 K)^-1 P21`` is formed in the same precision.  The peak
is then located by batched zooming in log frequency around the double-precision peak and the
highest maxima of a long-double grid spanning the loop's poles.

Accuracy is estimated a posteriori, not assumed: the same evaluation in double precision
differs from the long-double one by about the double rounding error ``e_d``; the
long-double error is ``e_d eps_ld / eps_d`` (the same algorithm, the same condition numbers).
When that estimate exceeds ``_MP_RTOL`` (or long double is only double), the peak value is
re-evaluated in mpmath at 34 digits where mpmath is installed (a few evaluations: the peak
location is already known).  The achievable accuracy is reported either way.
"""

from __future__ import annotations

import numpy as np

from ..lti import LTISystem, balance

_EXT = np.clongdouble
_EPS_D = float(np.finfo(float).eps)
_EPS_LD = float(np.finfo(np.longdouble).eps)
#: the loop is verified in extended precision when the double-precision evaluation of its
#: gain may be off by more than this (relative)
TRIGGER_RTOL = 1e-8
#: controller entries (balanced) above this multiple of the plant's always trigger it
TRIGGER_GAIN = 1e7
#: long-double accuracy estimates above this switch the final value to mpmath
_MP_RTOL = 1e-9


def _solve_many(M: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``M[k] X[k] = B[k]`` for a stack of small systems, Gaussian elimination with partial
    pivoting in the dtype of ``M`` (vectorised over the stack)."""
    M = M.copy()
    X = B.copy()
    nb, n, _ = M.shape
    ar = np.arange(nb)
    for k in range(n):
        piv = k + np.argmax(np.abs(M[:, k:, k]), axis=1)
        if np.any(piv != k):
            rk, rp = M[ar, k].copy(), M[ar, piv].copy()
            M[ar, k], M[ar, piv] = rp, rk
            xk, xp = X[ar, k].copy(), X[ar, piv].copy()
            X[ar, k], X[ar, piv] = xp, xk
        d = M[:, k, k]
        d = np.where(d == 0, np.asarray(1e-300, dtype=M.dtype), d)
        if k + 1 < n:
            f = M[:, k + 1:, k] / d[:, None]
            M[:, k + 1:, k:] -= f[:, :, None] * M[:, k, None, k:]
            X[:, k + 1:] -= f[:, :, None] * X[:, k, None, :]
    for k in range(n - 1, -1, -1):
        if k + 1 < n:
            X[:, k] -= np.einsum("bj,bjm->bm", M[:, k, k + 1:], X[:, k + 1:])
        X[:, k] /= M[:, k, k][:, None]
    return X


class _Resp:
    """``G(jw)`` of one (balanced) realisation in a chosen precision."""

    def __init__(self, g: LTISystem):
        gb = balance(g)[0] if g.nstates else g
        self.A, self.B, self.C, self.D = gb.A, gb.B, gb.C, gb.D
        self.inf = False

    def __call__(self, w: np.ndarray, dtype) -> np.ndarray:
        n = self.A.shape[0]
        p, m = self.D.shape
        out = np.empty((w.size, p, m), dtype=dtype)
        out[:] = self.D
        if n == 0 or self.inf:
            return out
        M = (1j * w.astype(np.longdouble if dtype == _EXT else float)).astype(dtype)
        M = M[:, None, None] * np.eye(n, dtype=dtype) - self.A.astype(dtype)
        X = _solve_many(M, np.broadcast_to(self.B.astype(dtype), (w.size, n, m)))
        return out + self.C.astype(dtype) @ X


class LoopGain:
    """``sigma_max(F_l(P, K)(jw))`` from the frequency responses of P and K."""

    def __init__(self, P: LTISystem, K: LTISystem, nmeas: int, ncon: int):
        self.P, self.K = _Resp(P), _Resp(K)
        self.ny, self.nu = nmeas, ncon
        self.p1, self.m1 = P.noutputs - nmeas, P.ninputs - ncon
        self._P, self._K = P, K

    def matrix(self, w, dtype=_EXT) -> np.ndarray:
        w = np.atleast_1d(np.asarray(w, dtype=float))
        G = self.P(w, dtype)
        Kw = self.K(w, dtype)
        p1, m1 = self.p1, self.m1
        G11, G12, G21, G22 = G[:, :p1, :m1], G[:, :p1, m1:], G[:, p1:, :m1], G[:, p1:, m1:]
        Iy = np.eye(self.ny, dtype=dtype)
        Z = _solve_many(Iy - G22 @ Kw, G21)
        return G11 + G12 @ (Kw @ Z)

    def at_infinity(self) -> float:
        """``sigma_max`` of the loop's feedthrough ``D11 + D12 Dk (I - D22 Dk)^-1 D21``."""
        self.P.inf = self.K.inf = True
        try:
            return float(self(np.zeros(1))[0])
        finally:
            self.P.inf = self.K.inf = False

    def __call__(self, w, dtype=_EXT) -> np.ndarray:
        T = self.matrix(w, dtype)
        if T.shape[1] == 0 or T.shape[2] == 0:
            return np.zeros(T.shape[0])
        Td = T.astype(complex)
        bad = ~np.isfinite(Td).all(axis=(1, 2))
        Td[bad] = 0.0
        out = np.linalg.svd(Td, compute_uv=False)[:, 0]
        out[bad] = -np.inf              # a pole of P or K on the axis (cancelled in the loop)
        return out

    def error_estimate(self, w) -> np.ndarray:
        """Estimated relative error of the long-double gain at ``w`` (see the module doc)."""
        gl = self(w)
        gd = self(w, complex)
        with np.errstate(all="ignore"):
            rel = np.abs(gd - gl) / np.maximum(gl, 1e-300)
        rel = np.where(np.isfinite(rel), rel, 1.0)
        return np.maximum(rel * (_EPS_LD / _EPS_D), 4.0 * _EPS_D)

    def mp_gain(self, w: float, dps: int = 34) -> float | None:
        """The gain at ``w`` in mpmath (None without mpmath)."""
        try:
            import mpmath as mp
        except ImportError:                         # pragma: no cover - optional dependency
            return None
        with mp.workdps(dps):
            s = mp.mpc(0, float(w))

            def resp(r):
                n = r.A.shape[0]
                D = mp.matrix(r.D.tolist()) if r.D.size else mp.matrix(*r.D.shape)
                if n == 0:
                    return D
                M = mp.matrix(n, n)
                for i in range(n):
                    for j in range(n):
                        M[i, j] = (s if i == j else 0) - mp.mpf(float(r.A[i, j]))
                return mp.matrix(r.C.tolist()) * _mp_solve(mp, M, mp.matrix(r.B.tolist())) + D

            G, Kw = resp(self.P), resp(self.K)
            p1, m1, ny, nu = self.p1, self.m1, self.ny, self.nu
            G11, G12 = G[0:p1, 0:m1], G[0:p1, m1:m1 + nu]
            G21, G22 = G[p1:p1 + ny, 0:m1], G[p1:p1 + ny, m1:m1 + nu]
            T = G11 + G12 * (Kw * _mp_solve(mp, mp.eye(ny) - G22 * Kw, G21))
            if T.rows == 0 or T.cols == 0:
                return 0.0
            H = T.H * T if T.cols <= T.rows else T * T.H
            if H.rows == 1:
                return float(mp.sqrt(mp.re(H[0, 0])))
            ev = mp.eighe(H, eigvals_only=True)
            return float(mp.sqrt(max(mp.re(e) for e in ev)))


def _mp_solve(mp, M, B):
    X = mp.matrix(B.rows, B.cols)
    for j in range(B.cols):
        col = mp.lu_solve(M, B[:, j])
        for i in range(B.rows):
            X[i, j] = col[i]
    return X


def _ctrl_scale(K: LTISystem) -> float:
    if K.nstates:
        Kb = balance(K)[0]
        mats = (Kb.A, Kb.B, Kb.C, K.D)
    else:
        mats = (K.D,)
    return max((float(np.abs(M).max()) for M in mats if M.size), default=0.0)


def _plant_scale(P: LTISystem) -> float:
    Pb = balance(P)[0] if P.nstates else P
    s = max((float(np.abs(M).max()) for M in Pb.matrices() if M.size), default=0.0)
    return s if s > 0.0 else 1.0


def needs_precision(P: LTISystem, K: LTISystem, nmeas: int, ncon: int, nrm: float,
                    w: float) -> bool:
    """Cheap test (one frequency): may the double-precision norm ``nrm`` (peak at ``w``) of
    the loop formed in double be off by more than ``TRIGGER_RTOL``?

    True when the controller's (balanced) entries exceed ``TRIGGER_GAIN`` times the plant's,
    or when the gain at the peak recomputed in double from P's and K's own frequency
    responses (no closed-loop model) disagrees with ``nrm``: two independent double
    evaluations differ by about their rounding error.
    """
    if _ctrl_scale(K) > TRIGGER_GAIN * _plant_scale(P):
        return True
    if not np.isfinite(nrm):
        return False
    lg = LoopGain(P, K, nmeas, ncon)
    with np.errstate(all="ignore"):
        if np.isfinite(w):
            g = float(lg(np.array([float(w)]), complex)[0])
        else:
            g = lg.at_infinity()
    return bool(not np.isfinite(g) or abs(g - nrm) > TRIGGER_RTOL * max(nrm, 1e-300))


def _zoom(lg: "LoopGain", a: float, b: float, npts: int = 41, rounds: int = 4
          ) -> tuple[float, float]:
    """Maximise the gain over [a, b] (log frequency) by repeated batched sampling: each round
    evaluates ``npts`` points and shrinks the bracket to the two cells around the best one
    (``npts / 2`` fold)."""
    best_v, best_t = -np.inf, 0.5 * (a + b)
    for _ in range(rounds):
        t = np.linspace(a, b, npts)
        with np.errstate(all="ignore"):
            v = lg(np.exp(t))
        i = int(np.argmax(v))
        if v[i] > best_v:
            best_v, best_t = float(v[i]), float(t[i])
        h = (b - a) / (npts - 1)
        a, b = t[i] - h, t[i] + h
    return best_v, best_t


def precise_norm(P: LTISystem, K: LTISystem, nmeas: int, ncon: int, cl: LTISystem,
                 w0: float) -> tuple[float, float, float, str]:
    """(norm, peak frequency, relative accuracy, how) of the stable loop ``F_l(P, K)``,
    evaluated from P's and K's realisations in extended precision around the double peak
    ``w0`` and on a grid spanning the loop's poles."""
    lg = LoopGain(P, K, nmeas, ncon)
    ginf = lg.at_infinity()
    lam = np.linalg.eigvals(cl.A) if cl.nstates else np.zeros(0)
    mag = np.abs(lam[np.isfinite(lam)])
    mag = mag[mag > 0]
    lo = max(float(mag.min()) if mag.size else 1.0, 1e-12) / 100.0
    hi = max(float(mag.max()) if mag.size else 1.0, 1e-12) * 100.0
    grid = np.concatenate([np.geomspace(lo * 1e-4, hi, 200), np.abs(lam.imag[lam.imag > 0]),
                           [w0] if 0.0 < w0 < np.inf else []])
    grid = np.unique(grid[grid > 0])
    with np.errstate(all="ignore"):
        g = lg(grid)
    best_val, best_w = ginf, np.inf
    # w = 0, or (a pole of P or K at s = 0, cancelled in the loop) its limit
    wdc = 0.0
    with np.errstate(all="ignore"):
        g0 = float(lg(np.array([0.0]))[0])
        if not np.isfinite(g0):
            wdc = lo * 1e-8
            g0 = float(lg(np.array([wdc]))[0])
    if g0 > best_val:
        best_val, best_w = g0, wdc
    top = max(g.max(), g0) if g.size else g0
    # candidate maxima: the double peak and the (at most 2) highest grid maxima within 1e-3
    # of the best value
    loc = [i for i in range(g.size) if g[i] >= top * (1 - 1e-3)
           and (i == 0 or g[i] > g[i - 1]) and (i == g.size - 1 or g[i] >= g[i + 1])]
    cand = sorted(loc, key=lambda i: -g[i])[:2]
    if 0.0 < w0 < np.inf:
        cand.append(int(np.clip(np.searchsorted(grid, w0), 0, g.size - 1)))
    for i in sorted(set(cand)):
        a = np.log(grid[i - 1]) if i > 0 else np.log(grid[0]) - 1.0
        b = np.log(grid[i + 1]) if i + 1 < g.size else np.log(grid[-1]) + 1.0
        val, t = _zoom(lg, a, b)
        if val > best_val:
            best_val, best_w = val, float(np.exp(t))
    ww = np.array([best_w if np.isfinite(best_w) else 0.0])
    acc = float(lg.error_estimate(ww)[0]) if np.isfinite(best_w) else 4.0 * _EPS_D
    how = "long double"
    if (acc > _MP_RTOL or _EPS_LD > 1e-18) and np.isfinite(best_w):
        v = lg.mp_gain(best_w)
        if v is not None:
            best_val, acc, how = max(v, 0.0), 1e-15, "mpmath"
    return float(best_val), float(best_w), float(acc), how
