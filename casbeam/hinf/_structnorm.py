"""The optimiser's own closed-loop norms for :func:`casbeam.hinf.hinfstruct` (private).

Two evaluators of ``||F_l(P_i, K)||_inf`` and its gradient with respect to the controller
matrices ``Om = [[Ak, Bk], [Ck, Dk]]``:

* :class:`_Loop` / :func:`_fast_norm`: one plant at a time, the level-set (Hamiltonian)
  iteration of Bruinsma & Steinbuch (1990) without the certification of
  :func:`casbeam.hinfnorm`.  It finds the global peak (no frequency grid to miss it), but
  costs ~3 ms per 15-state loop, almost all of it NumPy call overhead on small matrices.
* :class:`_Batch`: every plant of the same state dimension at once.  One batched
  eigendecomposition ``Acl_i = V_i diag(lam_i) V_i^-1`` per evaluation gives
  ``T_i(j w) = Ccl_i V_i diag(1 / (j w - lam_i)) V_i^-1 Bcl_i + Dcl_i`` at all frequencies
  of all plants as one stacked matrix product; the gain is sampled on a grid made of a log
  sweep over the poles' range, five points across every pole's resonance band
  (``|Im lam| + |Re lam| * [-1, -1/2, 0, 1/4, 1/2, 1]``, where a resonance stays above 0.45 of
  its peak, so none is missed) and the peaks of the previous evaluations; the five largest
  local maxima per plant are refined together on 33 points across the grid bracket of each
  and a parabolic step through the best three.  ~0.1 ms per loop.

A sampled norm is a lower bound: :func:`casbeam.hinf.hinfstruct` checks every batched
optimum with :func:`_fast_norm` (and, in the end, every returned controller with the
certified :func:`casbeam.hinfnorm`) and feeds any peak the grid missed back as a hint.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..lti import LTISystem, partition

#: relative tolerance of the Hamiltonian norm inside the optimisation (the returned gamma is
#: recomputed at hinfnorm's default 1e-10)
_NORM_TOL = 1e-9
#: points of the log sweep over the poles' range (one decade beyond each end)
_N_LOG = 30
_N_LOG_DENSE = 1500
_T_LOG = np.linspace(0.0, 1.0, _N_LOG)
#: offsets across each pole's resonance band, in units of |Re lam|: upper and lower member of
#: a conjugate pair, real pole
_BAND_UP, _BAND_LO = np.array([-1.0, -0.5, 0.0]), np.array([0.25, 0.5, 1.0])
_BAND_REAL = np.array([0.5, 1.0, 2.0])
#: local maxima refined per plant, remembered peak frequencies
_N_PEAKS, _N_HINTS = 5, 5
_FRAC = np.linspace(0.0, 1.0, 33)
#: only loops whose screened peak is within this factor of the largest are refined
_NEAR = 0.8
#: eigenvector matrices more ill-conditioned than this use pivoted solves instead
_COND_MAX = 1e8


# ---------------------------------------------------------------------------- one plant
class _Resp:
    """``sigma_max(G(j w))`` through one eigendecomposition of ``A`` (cheap for many w)."""

    def __init__(self, A, B, C, D, lam, V):
        self.A, self.B, self.C, self.D = A, B, C, D
        self.lam = lam
        if V is not None and np.linalg.cond(V) > _COND_MAX:
            V = None              # nearly defective: fall back to solves
        if V is not None:
            self.CV = C @ V
            self.VB = np.linalg.solve(V, B)
        self.V = V

    def __call__(self, w):
        w = np.asarray(w, dtype=float)
        fin = np.isfinite(w)
        G = np.empty((w.size,) + self.D.shape, dtype=complex)
        G[~fin] = self.D
        wf = w[fin]
        if self.V is not None:
            G[fin] = (self.CV[None] / (1j * wf[:, None] - self.lam)[:, None, :]) @ self.VB \
                + self.D
        else:
            n = self.A.shape[0]
            for i, wi in zip(np.flatnonzero(fin), wf):
                G[i] = self.C @ np.linalg.solve(1j * wi * np.eye(n) - self.A, self.B) + self.D
        return np.linalg.svd(G, compute_uv=False)[:, 0]


def _polish(sig, gl, wpk):
    """Refine a peak by parabolic steps in log frequency (the level-set crossings are
    accurate only to ~sqrt(eps), the gain near its maximum is quadratic)."""
    x0, h = np.log(wpk), 1e-4
    for _ in range(6):
        x = x0 + np.array([-h, 0.0, h])
        f = sig(np.exp(x))
        j = int(np.argmax(f))
        if f[j] > gl:
            gl, wpk = float(f[j]), float(np.exp(x[j]))
        den = f[0] - 2.0 * f[1] + f[2]
        if not den < 0:
            if j == 1:
                break             # flat to rounding at this scale
            x0 = x[j]             # not concave here: move uphill
            continue
        step = float(np.clip(0.5 * h * (f[0] - f[2]) / den, -h, h))
        x0 = x0 + step
        if abs(step) < 1e-10:
            break
        h = max(abs(step), 1e-9)
    fx = float(sig(np.array([np.exp(x0)]))[0])
    if fx > gl:
        gl, wpk = fx, float(np.exp(x0))
    return float(gl), float(wpk)


def _fast_norm(A, B, C, D, tol: float = _NORM_TOL, max_iter: int = 30, hint=()):
    """``(||G||_inf, peak frequency [rad/s])`` by the plain level-set iteration;
    ``(inf, nan)`` if ``A`` has an eigenvalue with ``Re >= 0``.

    The optimiser's exact norm (Bruinsma & Steinbuch 1990 without the certification of
    :func:`casbeam.hinfnorm`, which is several times slower): it only steers the search, and
    every returned controller is verified by :func:`casbeam.hinfnorm`.
    """
    try:
        p, V = np.linalg.eig(A)
    except np.linalg.LinAlgError:
        p, V = np.linalg.eigvals(A), None
    if p.size and np.max(p.real) >= -1e-12 * max(1.0, np.max(np.abs(p))):
        return float("inf"), float("nan")
    dn = float(np.linalg.norm(D, 2)) if D.size else 0.0
    sig = _Resp(A, B, C, D, p, V)
    # hint: the peak frequencies of nearby points (the optimiser's last iterates)
    cand = np.unique(np.concatenate([[0.0], np.abs(p.imag), np.abs(p), np.asarray(hint, float)]))
    vals = sig(cand)
    k = int(np.argmax(vals))
    gl, wpk = float(vals[k]), float(cand[k])
    if dn >= gl:
        gl, wpk = dn, float("inf")
    if gl == 0.0:
        return 0.0, 0.0
    m, q = D.shape[1], D.shape[0]
    for _ in range(max_iter):
        gam = (1.0 + 2.0 * tol) * gl
        R = D.T @ D - gam**2 * np.eye(m)
        S = D @ D.T - gam**2 * np.eye(q)
        H11 = A - B @ np.linalg.solve(R, D.T @ C)
        H = np.block([[H11, -gam * B @ np.linalg.solve(R, B.T)],
                      [gam * C.T @ np.linalg.solve(S, C), -H11.T]])
        lam = np.linalg.eigvals(H)
        # loose on purpose: at a sharp peak the crossing pair is nearly defective and its
        # computed real parts are ~sqrt(eps); a false positive only costs evaluations
        on = np.abs(lam.real) <= 1e-4 * np.maximum(np.abs(lam), 1e-8 * np.max(np.abs(lam)))
        w = np.unique(np.abs(lam[on].imag))
        if w.size == 0:
            break
        if w.size > 1:
            lo, hi = w[:-1], w[1:]
            w = np.concatenate([w, np.where(lo > 0, np.sqrt(lo * hi), 0.5 * (lo + hi))])
        vals = sig(w)
        k = int(np.argmax(vals))
        if vals[k] <= gl:
            break
        gl, wpk = float(vals[k]), float(w[k])
    if np.isfinite(wpk) and wpk > 0:
        gl, wpk = _polish(sig, gl, wpk)
    return gl, wpk


class _Loop:
    """Closed loop of one plant as an affine map of ``Om`` (D22 = 0), with norm gradients.

    With ``Om = [[Ak, Bk], [Ck, Dk]]``: ``Acl = A0 + Bb Om Cb``, ``Bcl = B0 + Bb Om D21b``,
    ``Ccl = C0 + D12b Om Cb``, ``Dcl = D11 + D12b Om D21b``.
    """

    def __init__(self, P: LTISystem, nmeas: int, ncon: int, order: int):
        A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, nmeas, ncon)
        n, k = A.shape[0], order
        m1, p1 = B1.shape[1], C1.shape[0]
        Z = np.zeros
        self.A0 = sla.block_diag(A, Z((k, k)))
        self.B0 = np.vstack([B1, Z((k, m1))])
        self.C0 = np.hstack([C1, Z((p1, k))])
        self.D11 = D11
        self.Bb = np.block([[Z((n, k)), B2], [np.eye(k), Z((k, ncon))]])
        self.Cb = np.block([[Z((k, n)), np.eye(k)], [C2, Z((nmeas, k))]])
        self.D12b = np.hstack([Z((p1, k)), D12])
        self.D21b = np.vstack([Z((k, m1)), D21])
        self.N = n + k
        self.peaks = []      # recent peak frequencies, candidates for the next evaluation

    def matrices(self, Om):
        Acl = self.A0 + self.Bb @ Om @ self.Cb
        Bcl = self.B0 + self.Bb @ Om @ self.D21b
        Ccl = self.C0 + self.D12b @ Om @ self.Cb
        Dcl = self.D11 + self.D12b @ Om @ self.D21b
        return Acl, Bcl, Ccl, Dcl

    def abscissa(self, Om):
        """Spectral abscissa of the closed loop and its gradient with respect to ``Om``."""
        Acl = self.A0 + self.Bb @ Om @ self.Cb
        lam, wl, vr = sla.eig(Acl, left=True, right=True)
        i = int(np.argmax(lam.real + 1e-12 * np.abs(lam.imag) * (lam.imag >= 0)))
        v, w = vr[:, i], wl[:, i]
        a, b = self.Bb.T @ w, self.Cb @ v
        den = np.vdot(w, v)
        if abs(den) < 1e-14 * np.linalg.norm(w) * np.linalg.norm(v):
            den = 1e-14 * np.linalg.norm(w) * np.linalg.norm(v)   # defective: a large step
        return float(lam[i].real), np.real(np.outer(a.conj(), b) / den)

    def norm(self, Om, need_grad: bool = True, hint=()):
        """``(||T||_inf, gradient, peak frequency)``; ``(inf, None, nan)`` if unstable."""
        Acl, Bcl, Ccl, Dcl = self.matrices(Om)
        nrm, w = _fast_norm(Acl, Bcl, Ccl, Dcl, hint=list(self.peaks) + list(hint))
        if not np.isfinite(nrm):
            return float("inf"), None, float("nan")
        if np.isfinite(w) and w > 0:
            self.peaks = ([w] + [x for x in self.peaks if abs(x / w - 1) > 1e-3])[:4]
        if not need_grad:
            return float(nrm), None, float(w)
        if np.isfinite(w):
            X = np.linalg.solve(1j * w * np.eye(self.N) - Acl, np.hstack([Bcl, self.Bb]))
            XB, XBb = X[:, :Bcl.shape[1]], X[:, Bcl.shape[1]:]
            T = Ccl @ XB + Dcl
            L = Ccl @ XBb + self.D12b
            R = self.Cb @ XB + self.D21b
        else:  # peak attained as w -> inf: T(j inf) = Dcl
            T, L, R = Dcl.astype(complex), self.D12b, self.D21b
        U, s, Vh = np.linalg.svd(T)
        u, v = U[:, 0], Vh[0].conj()
        g = np.real(np.outer((L.conj().T @ u).conj(), R @ v))
        return float(nrm), g, float(w)


# ---------------------------------------------------------------------------- batched
def _lambda_max(G):
    """Largest eigenvalue of ``G^H G`` (or ``G G^H``, the smaller) for a stack ``(..., p, m)``:
    ``sigma_max(G)^2``; closed forms up to 3 x 3, else ``eigvalsh``."""
    if G.shape[-1] > G.shape[-2]:
        M = G @ np.conj(np.swapaxes(G, -1, -2))
    else:
        M = np.conj(np.swapaxes(G, -1, -2)) @ G
    k = M.shape[-1]
    if k == 1:
        return M[..., 0, 0].real
    if k == 2:
        a, d, b = M[..., 0, 0].real, M[..., 1, 1].real, M[..., 0, 1]
        h = 0.5 * (a - d)
        return 0.5 * (a + d) + np.sqrt(h * h + (b.real**2 + b.imag**2))
    if k == 3:
        # trigonometric solution of the characteristic cubic (Smith 1961)
        q = (M[..., 0, 0].real + M[..., 1, 1].real + M[..., 2, 2].real) / 3.0
        a, b, c = M[..., 0, 0].real - q, M[..., 1, 1].real - q, M[..., 2, 2].real - q
        x, y, z = M[..., 0, 1], M[..., 0, 2], M[..., 1, 2]
        ax, ay, az = x.real**2 + x.imag**2, y.real**2 + y.imag**2, z.real**2 + z.imag**2
        p2 = (a * a + b * b + c * c + 2.0 * (ax + ay + az)) / 6.0
        det = a * b * c + 2.0 * (x * z * np.conj(y)).real - a * az - b * ay - c * ax
        p = np.sqrt(p2)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(p > 0, det / (2.0 * p2 * p), 0.0)
        phi = np.arccos(np.clip(r, -1.0, 1.0)) / 3.0
        return q + 2.0 * p * np.cos(phi)
    return np.linalg.eigvalsh(M)[..., -1]


class _Batch:
    """Closed loops of every plant with the same state dimension, evaluated together.

    ``evaluate(Om)`` returns the norms of all these loops (a sampled-and-refined lower bound
    of each, see the module docstring), their peak frequencies, and the data needed for the
    gradient of any one of them (:meth:`gradient`).
    """

    def __init__(self, loops: list, index: list):
        self.index = list(index)
        self.loops = loops
        st = lambda name: np.stack([getattr(lp, name) for lp in loops])  # noqa: E731
        self.A0, self.B0, self.C0, self.D11 = st("A0"), st("B0"), st("C0"), st("D11")
        self.Bb, self.Cb, self.D12b, self.D21b = st("Bb"), st("Cb"), st("D12b"), st("D21b")
        self.P, self.N = self.A0.shape[0], self.A0.shape[1]
        self.hints = np.full((self.P, _N_HINTS), np.nan)   # recent peak frequencies [rad/s]
        self.fixed = [[] for _ in range(self.P)]            # peaks the grid once missed
        self._last = None

    # -- response on a stack of frequencies ----------------------------------------
    def _gain2(self, sel, w):
        """``sigma_max^2`` of the loops ``sel`` at frequencies ``w`` (shape (len(sel), F))."""
        lam, M, D = self._lam[sel], self._M[sel], self._Dflat[sel]
        R = 1.0 / (1j * w[:, :, None] - lam[:, None, :])
        return _lambda_max((R @ M + D[:, None, :]).reshape(w.shape + self._pm))

    def evaluate(self, Om, n_log: int = _N_LOG, dense: bool = False):
        """Norms ``(P,)`` (inf where unstable), peak frequencies ``(P,)`` [rad/s] and which
        loops have a nearly defective closed loop (their norms are not reliable here);
        ``n_log`` log-spaced points in the sweep.

        Unless ``dense``, only the loops whose sampled maximum is within :data:`_NEAR` of
        the largest are refined: the others cannot be the worst (a resonance is sampled
        within 0.9 of its peak by its band), and their entries are their largest sample (a
        lower bound)."""
        BO = self.Bb @ Om
        DO = self.D12b @ Om
        Acl = self.A0 + BO @ self.Cb
        Bcl = self.B0 + BO @ self.D21b
        Ccl = self.C0 + DO @ self.Cb
        Dcl = self.D11 + DO @ self.D21b
        P = self.P
        norms, peaks = np.full(P, np.inf), np.full(P, np.nan)
        self._last = None
        try:
            lam, V = np.linalg.eig(Acl)
        except np.linalg.LinAlgError:
            return norms, peaks, np.zeros(P, bool)
        mag = np.abs(lam)
        stable = np.max(lam.real, axis=1) < -1e-12 * np.maximum(1.0, np.max(mag, axis=1))
        if not np.all(stable):
            return norms, peaks, np.zeros(P, bool)
        try:
            Vi = np.linalg.inv(V)
        except np.linalg.LinAlgError:
            return norms, peaks, np.ones(P, bool)
        cond = np.max(np.sum(np.abs(V), axis=1), axis=1) * np.max(np.sum(np.abs(Vi), axis=1),
                                                                   axis=1)
        sick = ~(cond <= _COND_MAX)
        VB, CV = Vi @ Bcl, Ccl @ V
        p1, m1 = Dcl.shape[1], Dcl.shape[2]
        self._pm = (p1, m1)
        self._lam = lam
        # T(jw) = sum_n CV[:, n] VB[n, :] / (jw - lam_n): one (F, N) @ (N, p m) product
        self._M = (CV.transpose(0, 2, 1)[:, :, :, None] * VB[:, :, None, :]).reshape(P, self.N,
                                                                                    p1 * m1)
        self._Dflat = Dcl.reshape(P, p1 * m1)
        # ---- the grid: 0, a log sweep, every pole's resonance band, recent peaks
        lo = np.log(np.maximum(np.min(mag, axis=1), 1e-300) * 0.1)
        hi = np.log(np.maximum(np.max(mag, axis=1), 1e-300) * 10.0)
        t = _T_LOG if n_log == _N_LOG else np.linspace(0.0, 1.0, n_log)
        logw = np.exp(lo[:, None] + (hi - lo)[:, None] * t[None, :])
        # a conjugate pair covers its band with the offsets of both members; a real pole
        # (corner |lam|) gets 0.5 |lam|, |lam|, 2 |lam|
        off = np.where((lam.imag > 0)[:, :, None], _BAND_UP,
                       np.where((lam.imag < 0)[:, :, None], _BAND_LO, _BAND_REAL))
        band = (np.abs(lam.imag)[:, :, None] + np.abs(lam.real)[:, :, None] * off).reshape(P, -1)
        hints = np.where(np.isfinite(self.hints), self.hints, 0.0)
        parts = [np.zeros((P, 1)), logw, np.maximum(band, 0.0), hints]
        nfix = max(len(f) for f in self.fixed)
        if nfix:
            fx = np.zeros((P, nfix))
            for i, f in enumerate(self.fixed):
                fx[i, :len(f)] = f
            parts.append(fx)
        w = np.sort(np.concatenate(parts, axis=1), axis=1)
        v = self._gain2(slice(None), w)
        # ---- the largest local maxima of every plant, refined together
        F = w.shape[1]
        ninf = np.full((P, 1), -np.inf)
        left, right = np.concatenate([ninf, v[:, :-1]], 1), np.concatenate([v[:, 1:], ninf], 1)
        score = np.where((v >= left) & (v >= right), v, -np.inf)
        K = min(_N_PEAKS, F)
        top = np.argsort(-score, axis=1)[:, :K]                          # (P, K)
        rows = np.arange(P)[:, None]
        best_w = w[rows, top]
        valid = np.isfinite(score[rows, top])
        best_v = v[rows, top]           # kept for the loops not refined (far from the worst)
        vmax = np.max(score, axis=1)
        near = vmax >= _NEAR**2 * np.max(vmax) if not dense else np.ones(P, bool)
        nn = int(np.count_nonzero(near))
        a = w[rows, np.maximum(top - 1, 0)][near]
        b = np.where(top + 1 < F, w[rows, np.minimum(top + 1, F - 1)], 2.0 * best_w)[near]
        flat = np.arange(nn * K)
        # zoom: 33 equally spaced points on the bracket (its ends included), then one
        # parabolic step through the best point and its two neighbours there
        pts = a[:, :, None] + (b - a)[:, :, None] * _FRAC                  # (nn, K, 33)
        vals = self._gain2(near, pts.reshape(nn, -1)).reshape(nn * K, -1)
        j = np.clip(np.argmax(vals, axis=1), 1, _FRAC.size - 2)
        fl, fc, fr = vals[flat, j - 1], vals[flat, j], vals[flat, j + 1]
        xc = pts.reshape(nn * K, -1)[flat, j]
        h = ((b - a) * (_FRAC[1] - _FRAC[0])).ravel()
        den = fl - 2.0 * fc + fr
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(den < 0, 0.5 * h * (fl - fr) / den, 0.0)
        xp = np.maximum(xc + np.clip(step, -h, h), 0.0).reshape(nn, K)
        fp = self._gain2(near, xp)
        bv, bw = best_v[near], best_w[near]
        for cand_v, cand_w in ((fc.reshape(nn, K), xc.reshape(nn, K)), (fp, xp)):
            better = cand_v > bv
            bv, bw = np.where(better, cand_v, bv), np.where(better, cand_w, bw)
        best_v[near], best_w[near] = bv, bw
        best_v = np.where(valid, best_v, -np.inf)
        k = np.argmax(best_v, axis=1)
        gain = np.sqrt(np.maximum(best_v[np.arange(P), k], 0.0))
        wpk = best_w[np.arange(P), k]
        # the gain at w -> inf is ||Dcl||_2 <= ||Dcl||_F: computed only where it may matter
        dn = np.sqrt(np.sum(Dcl * Dcl, axis=(1, 2)))
        if np.any(dn >= gain):
            dn = np.sqrt(np.maximum(_lambda_max(Dcl), 0.0))
        at_inf = dn >= gain
        gain = np.where(at_inf, dn, gain)
        wpk = np.where(at_inf, np.inf, wpk)
        # remember the refined maxima (the peak moves little between iterates)
        keep = np.where(valid, best_w, np.nan)
        self.hints = np.concatenate([keep, self.hints], axis=1)[:, :_N_HINTS]
        self._last = (Acl, Bcl, Ccl, Dcl, V, Vi)
        return gain, wpk, sick

    def gradient(self, i: int, w: float):
        """``(||T_i(j w)||, gradient of sigma_max with respect to Om)`` for loop ``i`` of the
        last evaluation, at its peak frequency ``w`` (``inf``: the peak is ``Dcl``)."""
        Acl, Bcl, Ccl, Dcl, V, Vi = (x[i] for x in self._last)
        if np.isfinite(w):
            r = 1.0 / (1j * w - self._lam[i])
            CV, VB = Ccl @ V, Vi @ Bcl
            VBb, CbV = Vi @ self.Bb[i], self.Cb[i] @ V
            T = (CV * r) @ VB + Dcl
            L = (CV * r) @ VBb + self.D12b[i]
            R = (CbV * r) @ VB + self.D21b[i]
        else:
            T, L, R = Dcl.astype(complex), self.D12b[i], self.D21b[i]
        U, s, Vh = np.linalg.svd(T)
        u, v = U[:, 0], Vh[0].conj()
        return float(s[0]), np.real(np.outer((L.conj().T @ u).conj(), R @ v))


class _Norms:
    """Worst closed-loop norm over all plants and its gradient, batched by state dimension.

    ``worst(Om)`` uses :class:`_Batch` (plants whose eigenvector matrix is too
    ill-conditioned for the modal form use :meth:`_Loop.norm`); ``exact(Om)`` measures every
    loop with the Hamiltonian iteration; ``missed(i, w)`` adds a peak frequency the grid
    missed to plant ``i``'s grid for good.
    """

    def __init__(self, loops: list):
        self.loops = loops
        groups: dict = {}
        for i, lp in enumerate(loops):
            groups.setdefault(lp.N, []).append(i)
        self.batches = [_Batch([loops[i] for i in idx], idx) for idx in groups.values()]
        self._where = {i: (b, j) for b in self.batches for j, i in enumerate(b.index)}

    def all(self, Om):
        """Norms and peak frequencies [rad/s] of every plant (inf: unstable), and the
        plants the modal form could not serve (their entries are exact)."""
        n = len(self.loops)
        norms, peaks, sick = np.full(n, np.inf), np.full(n, np.nan), np.zeros(n, bool)
        for b in self.batches:
            g, w, s = b.evaluate(Om)
            if not np.all(np.isfinite(g)) and not np.any(s):
                return norms, peaks, sick          # a plant is unstable: the worst is inf
            idx = np.asarray(b.index)
            norms[idx], peaks[idx], sick[idx] = g, w, s
        for i in np.flatnonzero(sick):
            norms[i], _g, peaks[i] = self.loops[i].norm(Om, need_grad=False)
        return norms, peaks, sick

    def worst(self, Om, need_grad: bool = True):
        """``(max_i ||T_i||_inf, its gradient or None)``; ``(inf, None)`` if unstable."""
        norms, peaks, sick = self.all(Om)
        if not np.all(np.isfinite(norms)):
            return float("inf"), None
        i = int(np.argmax(norms))
        if not need_grad:
            return float(norms[i]), None
        if sick[i]:
            f, g, _w = self.loops[i].norm(Om, need_grad=True)
            return float(f), g
        b, j = self._where[i]
        f, g = b.gradient(j, float(peaks[i]))
        return max(float(norms[i]), f), g

    def dense(self, Om):
        """Norms and peak frequencies [rad/s] of every loop on a dense sweep (1500 log-spaced
        points instead of 40, the check of an optimum), the nearly defective loops by the
        Hamiltonian iteration."""
        n = len(self.loops)
        norms, peaks, sick = np.full(n, np.inf), np.full(n, np.nan), np.zeros(n, bool)
        for b in self.batches:
            idx = np.asarray(b.index)
            hints = b.hints.copy()
            norms[idx], peaks[idx], sick[idx] = b.evaluate(Om, n_log=_N_LOG_DENSE, dense=True)
            b.hints = hints                 # keep tracking the optimiser's own peaks
        for i in np.flatnonzero(sick):
            norms[i], _g, peaks[i] = self.loops[i].norm(Om, need_grad=False)
        return norms, peaks

    def missed(self, i: int, w: float):
        """Sample plant ``i`` at ``w`` [rad/s] in every later evaluation (a peak the grid
        missed)."""
        b, j = self._where[i]
        if np.isfinite(w) and w >= 0 and len(b.fixed[j]) < 8:
            b.fixed[j].append(float(w))
