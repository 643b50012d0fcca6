"""hinfnorm's fast path (private; :func:`casbeam.hinfnorm` calls :func:`fast_norm` first).

Per system: the state is balanced (exact power-of-two diagonal similarity), then a start
``(gain, peak frequency)`` is found, and the Bruinsma-Steinbuch level test at ``(1 + 2 tol)``
times the gain, on casbeam's own Hamiltonian, decides whether it stands: crossings (a missed
or unrefined peak) move the level up, and the returned value is always casbeam's accurate
(pivoted, mixed-precision refined) gain at a frequency where the level test found no
crossing above it.  Two starts:

* SLICOT AB13DD through slycot's public ``ab13dd`` when slycot is installed and n <= 15
  (disable with ``CASBEAM_AB13DD=0``): its peak frequency only seeds the search, so an
  inaccurate or wrong AB13DD answer costs more levels, never a wrong norm;
* otherwise one eigendecomposition ``A = V diag(p) V^-1``, reused for every search-grade
  frequency response (``G(jw) = (C V) diag(1/(jw - p)) (V^-1 B) + D``, all frequencies in one
  stacked product), a dense grid over the poles' range and across every resonance band, and
  a vectorised zoom + parabola on the best local maxima.  The modal gain must agree with the
  accurate one at the chosen peak (else: a nearly defective A, classic path).

The Hamiltonian eigenvalues come from SLICOT's structure-preserving MB03XD when enabled (see
``_hameig``), from LAPACK dgeev otherwise; when the dgeev spectrum breaks the Hamiltonian
symmetry by more than 1e-7 relative the classic path of :mod:`.norm` (with its frequency
sweep) takes over, as it does for unstable and marginally stable systems.

Speed (issue 21): at n <= 20 the cost is call overhead, not flops (SLICOT needs ~35 us for a
4-state system), so LAPACK is called directly (dgebal, dgeev, zgesv, zgetrs: 3-7 us each
against 13-35 us through numpy.linalg on this machine), the Hamiltonian is filled into one
preallocated array with its gamma-independent blocks formed once, and sigma_max is evaluated
in closed form for min(p, m) <= 2 on the float view of the responses (a stacked SVD of 100
2x2 matrices costs ~0.2 ms).
"""

from __future__ import annotations

import os

import numpy as np
import scipy.linalg as sla

from ..lti import as_lti

__all__ = ["fast_norm"]

# see casbeam.hinf.norm: candidate imaginary-axis eigenvalues and the iteration cap
_IMAG_RTOL = 1e-6
_MAX_ITER = 100


def _pairing_defect(lam: np.ndarray) -> np.ndarray:
    """Distance of each eigenvalue to the nearest mirror image ``-conj(lam_j)``.

    The spectrum of a Hamiltonian matrix is symmetric about the imaginary axis; the
    unstructured eigensolver breaks the symmetry only by its rounding errors, so the defect
    estimates the error of each computed eigenvalue (about 1e-12 relative on healthy
    problems, 1e-3 on the closed loops of near-singular designs, whose Hamiltonian has
    ||H|| ~ 1e8 and ill-conditioned eigenvalues)."""
    return np.minimum.reduce(np.abs(lam[:, None] + lam.conj()[None, :]), axis=1)


def _trial_frequencies(w: np.ndarray) -> np.ndarray:
    """The crossings ``w`` and the (geometric) midpoints of consecutive ones."""
    w = np.unique(w)
    if w.size == 1:
        return w
    lo, hi = w[:-1], w[1:]
    mids = np.where(lo > 0, np.sqrt(lo * hi), 0.5 * (lo + hi))
    return np.concatenate([mids, w])



_DGEBAL, _DGEEV, _ZGEEV, _ZGESV, _ZGETRS, _DGESV = (
    sla.lapack.dgebal, sla.lapack.dgeev, sla.lapack.zgeev, sla.lapack.zgesv,
    sla.lapack.zgetrs, sla.lapack.dgesv)
# the ufuncs' own reductions: ndarray.any/max go through Python wrappers (~2 us each)
_ADD, _ANY, _MAX = np.add.reduce, np.logical_or.reduce, np.maximum.reduce
#: points across a zoom bracket, zoom rounds, local maxima refined
_ZOOM_PTS, _N_CAND = 257, 4
_ZOOM_FRAC_K = np.arange(_ZOOM_PTS, dtype=float)
#: the modal evaluator must agree with the accurate one to this (else: classic path)
_MODAL_RTOL = 1e-7
_BAND = np.array([-2.0, -1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0, 2.0])
#: exponents of the 60-point log sweep over the poles' range
_LOG_T = np.linspace(0.0, 1.0, 60)
#: refinement precision of the accurate gain (as casbeam.lti._Response)
_EXT = np.clongdouble


def _smax(G: np.ndarray, squared: bool = False) -> np.ndarray:
    """Largest singular value (``squared``: its square) of each matrix of the stack ``G``
    (shape (k, r, c)); in closed form for ``min(r, c) <= 2`` (largest eigenvalue of the 1x1
    or 2x2 Gram matrix)."""
    if G.shape[1] < G.shape[2]:
        G = G.transpose(0, 2, 1)              # the Gram matrix of the smaller side
    if G.shape[0] <= 2 and G.shape[2] <= 2:
        # one or two matrices (the accurate gains): the Gram matrix by one product each and
        # its largest eigenvalue in Python scalars (~5 us against ~20 us of array passes)
        out = []
        for M in G:
            Gm = (M.conj().T @ M).tolist()
            a = Gm[0][0].real
            if len(Gm) == 1:
                out.append(a)
                continue
            d, b = Gm[1][1].real, Gm[0][1]
            h = 0.5 * (a - d)
            out.append(0.5 * (a + d) + (h * h + b.real * b.real + b.imag * b.imag) ** 0.5)
        s2 = np.array(out)
        return s2 if squared else np.sqrt(s2)
    if G.shape[2] > 2:
        s = np.linalg.svd(G, compute_uv=False)[:, 0]
        return s * s if squared else s
    return _smax_flat(np.ascontiguousarray(G, dtype=complex).reshape(G.shape[0], -1),
                      G.shape[2], squared)


def _smax_flat(G: np.ndarray, c: int, squared: bool) -> np.ndarray:
    """:func:`_smax` of matrices with ``c <= 2`` columns stored row by row in the rows of the
    contiguous complex array ``G``.  Works on its float view (re, im interleaved), so that
    every step is one pass over contiguous memory: at n <= 20 the cost of the norm is such
    passes, not flops."""
    k = G.shape[0]
    F = G.view(float)
    Q = F * F
    if c == 1:
        s2 = _ADD(Q, axis=1)
    else:
        # Gram [[a0, b], [conj b, a1]] of the two columns; F rows: re0, im0, re1, im1, ...
        a = _ADD(Q.reshape(k, -1, 2, 2), axis=(1, 3))
        re = _ADD(F[:, 0::4] * F[:, 2::4] + F[:, 1::4] * F[:, 3::4], axis=1)
        im = _ADD(F[:, 0::4] * F[:, 3::4] - F[:, 1::4] * F[:, 2::4], axis=1)
        h = 0.5 * (a[:, 0] - a[:, 1])
        s2 = 0.5 * (a[:, 0] + a[:, 1]) + np.sqrt(h * h + re * re + im * im)
    return s2 if squared else np.sqrt(s2)


class _Modal:
    """Search-grade ``sigma_max(G(j w))`` through one eigendecomposition of A."""

    __slots__ = ("p", "W", "D", "shape", "c")

    def __init__(self, p, V, VB, C, D):
        self.p = p
        CV = C @ V
        if D.shape[0] < D.shape[1]:            # Gram matrix of the smaller side
            CV, VB, D = VB.T, CV.T, D.T
        # G(jw)[i, j] = sum_k CV[i, k] VB[k, j] / (jw - p_k): one (nw x n) @ (n x p m) product
        self.W = (CV.T[:, :, None] * VB[:, None, :]).reshape(p.size, -1)
        self.D = D.reshape(1, -1) if D.any() else None
        self.shape = (-1,) + D.shape
        self.c = D.shape[1] if D.shape[1] <= 2 else 0

    def __call__(self, w: np.ndarray, squared: bool = False) -> np.ndarray:
        # Re p < 0 for every pole here, so j w - p never vanishes
        G = np.reciprocal(1j * w[:, None] - self.p) @ self.W
        if self.D is not None:
            G += self.D
        if self.c:
            return _smax_flat(G, self.c, squared)
        return _smax(G.reshape(self.shape), squared)


def _accurate(g, w: np.ndarray) -> np.ndarray:
    """``sigma_max(G(j w))`` by a pivoted solve and one step of mixed-precision refinement
    per frequency: the arithmetic of :meth:`casbeam.lti._Response.sigma_max` (see there for
    why), with LAPACK zgesv/zgetrs called directly for the one or two frequencies the fast
    path needs.  ``inf`` where ``j w I - A`` is singular."""
    A, B, C, D = g.A, g.B, g.C, g.D
    eye = g.eye
    G = np.empty((w.size,) + D.shape, dtype=complex)
    for i, wi in enumerate(w.tolist()):
        M = (1j * wi) * eye - A
        lu, piv, X, info = _ZGESV(M, B)
        if info != 0:
            G[i] = np.inf
            continue
        Xl = X.astype(_EXT)
        R = B - M.astype(_EXT) @ Xl
        Xl += _ZGETRS(lu, piv, R.astype(complex))[0]
        G[i] = (C @ Xl + D).astype(complex)
    return _smax(G)


def _zoom(modal: _Modal, lo: np.ndarray, hi: np.ndarray):
    """Maxima of the modal gain on the intervals [lo_i, hi_i]: ``(w, gain)``.

    One vectorised round of ``_ZOOM_PTS`` points per interval and a parabola (in the gain
    squared) through the best point and its neighbours; its vertex and vertex value are
    returned.  On a smooth peak the vertex error is third order in the spacing h, so the gain
    error is ~(h / width)^4: ~1e-11 relative for 1/256 of a bracket as wide as the peak
    (the grid's brackets are half a resonance band), and the Hamiltonian level decides
    anyway (a missed digit costs one more level, never a wrong answer)."""
    k = lo.size
    h = (hi - lo) * (1.0 / (_ZOOM_PTS - 1))
    W = lo[:, None] + h[:, None] * _ZOOM_FRAC_K
    v2 = modal(W.ravel(), squared=True).reshape(k, _ZOOM_PTS)
    j = v2.argmax(axis=1)
    rows = np.arange(k)
    jl, jh = np.maximum(j - 1, 0), np.minimum(j + 1, _ZOOM_PTS - 1)
    f0, fl, fh = v2[rows, j], v2[rows, jl], v2[rows, jh]
    den = fl - 2.0 * f0 + fh
    ok = (jl < j) & (j < jh) & (den < 0.0)
    step = np.where(ok, (0.5 * h) * (fl - fh) / np.where(ok, den, -1.0), 0.0)
    step = np.clip(step, -h, h)
    # the parabola's value at its vertex, f0 + a s / 2 with slope a = (fh - fl) / (2 h)
    top = f0 + np.where(ok, 0.25 * (fh - fl) * step / np.where(h > 0.0, h, 1.0), 0.0)
    return W[rows, j] + step, np.sqrt(np.maximum(top, f0))


class _Bal:
    """The balanced matrices (what :class:`casbeam.lti._Response` reads), without building
    and validating another :class:`LTISystem`."""

    __slots__ = ("A", "B", "C", "D", "nstates", "eye")

    def __init__(self, A, B, C, D):
        self.A, self.B, self.C, self.D, self.nstates = A, B, C, D, A.shape[0]
        self.eye = np.eye(A.shape[0])


def _balanced(g) -> _Bal:
    """:func:`casbeam.lti.balance` (the same exact power-of-two diagonal similarity)."""
    A, B, C = g.A, g.B, g.C
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = np.sqrt(_ADD(B * B, axis=1))
    M[n, :n] = np.sqrt(_ADD(C * C, axis=0))
    s = _DGEBAL(M, scale=1, permute=0, overwrite_a=1)[3]   # matrix_balance's call
    t = s[:n] / s[n]
    ti = 1.0 / t
    return _Bal(A * ti[:, None] * t, B * ti[:, None], C * t, g.D)


def _eig(A: np.ndarray):
    """``(p, V)``: eigenvalues and complex eigenvectors of real ``A`` (LAPACK zgeev up to
    n = 12, where the call costs less than dgeev's real-to-complex unpacking; dgeev above),
    or ``(None, None)`` if LAPACK fails."""
    if A.shape[0] <= 12:
        p, _vl, V, info = _ZGEEV(A.astype(complex), compute_vl=0)
        return (p, V) if info == 0 else (None, None)
    wr, wi, _vl, vr, info = _DGEEV(A, compute_vl=0)
    if info != 0:
        return None, None
    V = vr.astype(complex)
    j = np.flatnonzero(wi > 0.0)            # pairs: columns j, j + 1 are re, im parts
    if j.size:
        V[:, j] += 1j * vr[:, j + 1]
        V[:, j + 1] = V[:, j].conj()
    return wr + 1j * wi, V


_AB13DD = None          # slycot.ab13dd, False when unavailable or disabled
#: above this order the own start is cheaper than AB13DD's (measured by
#: benchmarks/bench_hinfnorm.py: n = 20 1.18 vs 1.31 ms, n = 40 3.9 vs 6.5 ms per system;
#: n = 10 0.87 vs 0.69 ms): AB13DD's own level iteration then costs as much as the whole
#: modal search, and casbeam's level test comes on top of it
_AB13DD_MAX_N = 15


def _ab13dd():
    """slycot's public ``ab13dd`` (SLICOT AB13DD), or False (not installed, or
    ``CASBEAM_AB13DD=0``); imported on first use (slycot is optional)."""
    global _AB13DD
    if _AB13DD is None:
        _AB13DD = False
        if os.environ.get("CASBEAM_AB13DD", "1").strip().lower() not in ("0", "no", "off"):
            try:
                from slycot import ab13dd
                _AB13DD = ab13dd
            except ImportError:
                pass
    return _AB13DD


def _slicot_start(g, tol: float):
    """``(gain, w)``: casbeam's accurate gain at AB13DD's peak frequency, or None (no
    slycot, AB13DD failed, or its gain and casbeam's disagree by more than 1e-6: the own
    start is used then)."""
    fn = _ab13dd()
    if not fn:
        return None
    A, B, C, D = g.A, g.B, g.C, g.D
    n = A.shape[0]
    try:
        gpk, fpk = fn("C", "I", "N", "D" if _ANY(D.ravel()) else "Z", n, B.shape[1], C.shape[0],
                      A, A, B, C, D, 1e-2 * tol)       # E is not read when jobe = "I"
    except Exception:       # noqa: BLE001 - SlycotError / ValueError: no usable start
        return None
    gpk, w = float(gpk), float(fpk)
    if not (np.isfinite(gpk) and w >= 0.0):
        return None
    if not np.isfinite(w):
        return gpk, w           # the peak is D's (checked against dnorm by the caller)
    acc = float(_accurate(g, np.array([w]))[0])
    if not abs(acc - gpk) <= 1e-6 * max(acc, 1e-300):
        return None
    return acc, w


def _modal_of(g, D):
    """``(poles, _Modal)`` of the balanced system ``g``, or None (dgeev failed, an
    eigenvalue with Re >= -1e-12 |p|, or eigenvectors too degenerate to invert)."""
    p, V = _eig(g.A)
    if p is None:
        return None
    mag = np.abs(p)
    if (p.real >= -1e-12 * mag).any() or not np.isfinite(V).all():
        return None                           # unstable / marginal: the classic path says so
    _lu, _piv, VB, info = _ZGESV(V, g.B)
    if info != 0:
        return None
    return p, _Modal(p, V, VB, g.C, D)


class _Levels:
    """The Hamiltonian of :func:`_hamiltonian` at any level, its gamma-independent parts
    formed once (``[[A, -B B'/g], [C'C/g, -A']]`` when D = 0)."""

    def __init__(self, g):
        A, B, C, D = g.A, g.B, g.C, g.D
        n = A.shape[0]
        self.n, self.g = n, g
        self.H = np.empty((2 * n, 2 * n))
        self.zero_d = not _ANY(D.ravel())
        if self.zero_d:
            self.H[:n, :n] = A
            self.H[n:, n:] = -A.T
            # symmetric up to rounding; dgeev does not need more, MB03XD reads one triangle
            self.BBt, self.CtC = B @ B.T, C.T @ C
        else:
            self.DtC, self.DtD, self.DDt = D.T @ C, D.T @ D, D @ D.T
            self.Im, self.Ip = np.eye(D.shape[1]), np.eye(D.shape[0])

    def parts(self, gam: float):
        """``(F, G, Q)`` of the Hamiltonian ``[[F, G], [Q, -F']]`` at level ``gam``."""
        g = self.g
        if self.zero_d:
            return g.A, (-1.0 / gam) * self.BBt, (1.0 / gam) * self.CtC
        g2 = gam * gam
        Ri = _DGESV(self.DtD - g2 * self.Im, self.Im)[2]
        Si = _DGESV(self.DDt - g2 * self.Ip, self.Ip)[2]
        BRi = g.B @ Ri
        Gm = (-gam) * (BRi @ g.B.T)
        Qm = gam * (g.C.T @ Si @ g.C)
        return g.A - BRi @ self.DtC, 0.5 * (Gm + Gm.T), 0.5 * (Qm + Qm.T)

    def eigvals(self, gam: float):
        """``(lam, structured)``: the Hamiltonian's eigenvalues (n of them, one per mirror
        pair, from SLICOT MB03XD when enabled; else all 2n from dgeev), or ``(None, _)``."""
        from ._hameig import hamiltonian_eigvals

        F, Gm, Qm = self.parts(gam)
        lam = hamiltonian_eigvals(F, Gm, Qm)
        if lam is not None:
            return lam, True
        n, H = self.n, self.H
        if not self.zero_d:
            H[:n, :n] = F
            H[n:, n:] = -F.T
        H[:n, n:] = Gm
        H[n:, :n] = Qm
        wr, wi, _vl, _vr, info = _DGEEV(H, compute_vl=0, compute_vr=0)
        return (wr + 1j * wi if info == 0 else None), False


def _own_start(g, p, modal):
    """``(gain, w)`` from the modal grid + zoom, the gain accurate; ``(None, None)`` when the
    modal gain is not trustworthy (nearly defective A)."""
    mag = np.abs(p)
    # grid: 0, a log sweep one decade beyond the poles' range, and every pole's band
    lo = float(mag.min()) * 0.1
    up = p[p.imag > 0.0]
    band = (up.imag[:, None] - up.real[:, None] * _BAND).ravel()
    w = np.concatenate(([0.0], lo * (10.0 * float(mag.max()) / lo) ** _LOG_T, mag,
                        band[band > 0.0]))
    w.sort()
    v = modal(w)
    if not np.isfinite(v).all():
        return None, None
    vp = np.concatenate(([-np.inf], v, [-np.inf]))
    peaks = np.flatnonzero((v >= vp[:-2]) & (v >= vp[2:]))
    top = peaks[np.argsort(v[peaks])[::-1][:_N_CAND]]
    top = top[v[top] >= 0.9 * v[top[0]]]
    wz, mz = _zoom(modal, w[np.maximum(top - 1, 0)], w[np.minimum(top + 1, w.size - 1)])
    # the accurate (pivoted, refined) gain only where the modal one is within 1e-6 of the top
    order = mz.argsort()[::-1][:2]
    order = order[mz[order] >= (1.0 - 1e-6) * mz[order[0]]]
    cand, mod = wz[order], mz[order]
    acc = _accurate(g, cand)
    if not (np.abs(mod - acc) <= _MODAL_RTOL * np.maximum(acc, 1e-300) + 1e-300).all():
        return None, None                     # nearly defective A: modal gains unreliable
    k = int(acc.argmax())
    return float(acc[k]), float(cand[k])


def fast_norm(sys, tol: float, ab13dd: bool = True):
    """``(lower, upper, peak_frequency, iterations)`` of :func:`casbeam.hinfnorm` (never
    certified), or None: use the classic path of :mod:`.norm`.

    Parameters
    ----------
    sys : LTISystem, StateSpace or (A, B, C, D)
        Continuous-time system.
    tol : float
        Relative tolerance: the level ``(1 + 2 tol) lower`` has no crossing.
    ab13dd : bool
        Use SLICOT AB13DD's peak as the start when slycot is installed and n <= 15; False:
        always the modal start (whose evaluator must agree with the accurate gain, so a
        nearly defective A returns None).

    Returns
    -------
    tuple or None
        ``lower`` (an attained gain), ``upper`` (the level tested last, ``inf`` if the
        iteration did not converge), the peak frequency [rad/s] and the number of levels;
        None for unstable, marginal and static systems, unreliable Hamiltonian eigenvalues
        and (modal start) nearly defective A.

    Examples
    --------
    >>> from casbeam.lti import LTISystem
    >>> lo, up, w, it = fast_norm(LTISystem([[-2.0]], [[1.0]], [[3.0]], [[0.0]]), 1e-10)
    >>> round(lo, 12), w                        # 3 / (s + 2): peak 1.5 at w = 0
    (1.5, 0.0)
    """
    g = as_lti(sys)
    if g.nstates == 0 or g.ninputs == 0 or g.noutputs == 0:
        return None
    D = g.D
    zero_d = not _ANY(D.ravel())
    dnorm = 0.0 if zero_d else float(_smax(D[None])[0])
    g = _balanced(g)
    modal, start = None, None
    if ab13dd and g.nstates <= _AB13DD_MAX_N and _ab13dd():
        # stability first (AB13DD would return the L-infinity norm of an unstable system)
        wr, wi, _vl, _vr, info = _DGEEV(g.A, compute_vl=0, compute_vr=0)
        if info != 0 or _ANY(wr >= -1e-12 * np.hypot(wr, wi)):
            return None                       # unstable / marginal: the classic path says so
        start = _slicot_start(g, tol)
    if start is not None:
        # no modal evaluator on this path (nor its eigenvectors): every gain below is the
        # accurate one, so a nearly defective A needs no hand-over
        gl, wpk = start
    else:
        pm = _modal_of(g, D)
        if pm is None:
            return None
        p, modal = pm
        gl, wpk = _own_start(g, p, modal)
        if gl is None:
            return None
    if dnorm >= gl:
        gl, wpk = dnorm, float("inf")
    if gl == 0.0:
        return 0.0, 0.0, 0.0, 0

    levels = _Levels(g)
    rel = 2.0 * tol
    iters = 0
    while iters < _MAX_ITER:
        gam = (1.0 + rel) * gl
        iters += 1
        lam, structured = levels.eigvals(gam)
        if lam is None:
            return None
        alam = np.abs(lam)
        scale = 1e-8 * max(float(_MAX(alam)), 1e-300)
        tolre = _IMAG_RTOL * np.maximum(alam, scale)
        if not structured:
            defect = _pairing_defect(lam)
            if _ANY(defect > 1e-7 * np.maximum(alam, scale)):
                return None                   # unreliable eigenvalues: classic path (sweep)
            tolre = np.maximum(tolre, 10.0 * defect)
        on_axis = np.abs(lam.real) <= tolre
        if not _ANY(on_axis):
            break
        ws = np.unique(np.abs(lam[on_axis].imag))
        if ws.size > 1:
            # the mirror pair +-a + j w0 of a refined peak: dgeev's two imaginary parts differ
            # by rounding only; one frequency (an interval 1e-8 wide holds no other peak)
            ws = ws[np.concatenate(([True], ws[1:] - ws[:-1] > 1e-8 * ws[1:]))]
        wt = ws
        if ws.size > 1 and modal is None:
            wt = _trial_frequencies(ws)       # Bruinsma-Steinbuch: midpoints, accurate gains
        elif ws.size > 1:
            wt = _trial_frequencies(ws)
            vals = modal(wt)
            # refine inside every crossing interval whose midpoint is above the level
            mids = wt[:ws.size - 1]
            sel = np.flatnonzero(vals[:ws.size - 1] > gl)
            if sel.size:
                sel = sel[np.argsort(vals[sel])[::-1][:_N_CAND]]
                wt = np.concatenate([_zoom(modal, ws[sel], ws[sel + 1])[0], mids[sel]])
            else:
                wt = wt[np.argsort(vals)[::-1][:_N_CAND]]
        # one candidate (typically the loose test's false positive at the refined peak: a
        # pair +-a + j w0 with a ~ sqrt(tol) times the peak's width): its accurate gain decides
        acc = _accurate(g, wt)
        k = int(acc.argmax())
        if not acc[k] > gl:
            break                             # crossings only by rounding: the level stands
        gl, wpk = float(acc[k]), float(wt[k])
    else:
        return gl, float("inf"), wpk, iters
    return gl, (1.0 + rel) * gl, wpk, iters


