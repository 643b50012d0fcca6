"""hinfnorm's fast path (private; :func:`casbeam.hinfnorm` calls :func:`fast_norm` first).

Per system: the state is balanced (exact power-of-two diagonal similarity), then a start
``(gain, peak frequency)`` is found, and the Bruinsma-Steinbuch level test at ``(1 + 2 tol)``
times the gain, on casbeam's own Hamiltonian, decides whether it stands: crossings (a missed
or unrefined peak) move the level up, and the returned value is always casbeam's accurate
(pivoted, mixed-precision refined) gain at a frequency where the level test found no
crossing above it.  Two starts:

* SLICOT AB13DD (slycot's f2py routine under its public ``ab13dd``) when slycot is
  installed and n <= 15 (disable with ``CASBEAM_AB13DD=0``): its peak frequency only seeds
  the search, so an inaccurate or wrong AB13DD answer costs more levels, never a wrong norm;
* otherwise one eigendecomposition ``A = V diag(p) V^-1``, reused for every search-grade
  frequency response (``G(jw) = (C V) diag(1/(jw - p)) (V^-1 B) + D``, all frequencies in one
  stacked product), a dense grid over the poles' range and across every resonance band, and
  a vectorised two-round zoom + parabola (in 1 / gain^2) on the best local maxima.  The
  modal gain must agree with the accurate one at the chosen peak (else: a nearly defective
  A, classic path).

The Hamiltonian eigenvalues come from SLICOT's structure-preserving MB03XD when enabled (see
``_hameig``), from LAPACK dgeev otherwise; when the dgeev spectrum breaks the Hamiltonian
symmetry by more than 1e-7 relative the classic path of :mod:`.norm` (with its frequency
sweep) takes over, as it does for unstable and marginally stable systems.

Speed (issue 21): at n <= 20 the cost is call overhead, not flops (SLICOT needs ~35 us for a
4-state system; one numpy operation on a small array costs ~1 us), so LAPACK is called
directly (dgebal, dgeev, zgesv, zgetrs), the Hamiltonian is filled into one preallocated
array with its gamma-independent blocks formed once, the complex and extended-precision
copies the accurate gain reads are formed once per system, sigma_max is evaluated in
closed form for min(p, m) <= 2 (from the 1x1 or 2x2 Gram matrix: on the modal responses
stored one row per entry of G, with one-axis reductions, 200 frequencies in ~20 us instead
of ~60 us), and a level test whose candidate only improves the gain by rounding (~1e-14)
is not repeated at the same level.  Measured with ``benchmarks/bench_hinfnorm.py
--ab13dd-only``: the median per-system CPU ratio to ``control.linfnorm`` (AB13DD) at
n <= 20 went from 2.16 to 1.83 with slycot, and from 3.2 to 2.6 without (own start).
"""

from __future__ import annotations

import os

import numpy as np
import scipy.linalg as sla

from ..lti import as_lti
from . import _hameig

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



_DGEBAL, _DGEEV, _ZGESV, _ZGETRS, _DGESV = (
    sla.lapack.dgebal, sla.lapack.dgeev, sla.lapack.zgesv, sla.lapack.zgetrs, sla.lapack.dgesv)
# the ufuncs' own reductions: ndarray.any/max go through Python wrappers (~2 us each)
_ADD, _ANY, _MAX = np.add.reduce, np.logical_or.reduce, np.maximum.reduce
#: points per zoom round (two rounds: the second across the first's best two steps), local
#: maxima refined
_ZOOM_PTS, _N_CAND = 33, 4
_ZOOM_FRAC_K = np.arange(_ZOOM_PTS, dtype=float)
#: the modal evaluator must agree with the accurate one to this (else: classic path)
_MODAL_RTOL = 1e-7
_BAND = np.array([-2.0, -1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0, 2.0])
#: exponents of the 60-point log sweep over the poles' range
_LOG_T = np.linspace(0.0, 1.0, 60)
#: refinement precision of the accurate gain (as casbeam.lti._Response)
_EXT = np.clongdouble


def _smax_one(G: np.ndarray) -> float:
    """Largest singular value of one complex matrix; in Python scalars from the 1x1 or 2x2
    Gram matrix of its smaller side when that side has at most 2 columns (~3 us, against
    ~15 us for an SVD call at this size)."""
    if G.shape[0] < G.shape[1]:
        G = G.T
    if G.shape[1] > 2 or G.shape[0] > 16:
        return float(np.linalg.svd(G, compute_uv=False)[0])
    rows = G.tolist()
    if G.shape[1] == 1:
        return sum(z.real * z.real + z.imag * z.imag for (z,) in rows) ** 0.5
    a = d = br = bi = 0.0
    for x, y in rows:
        a += x.real * x.real + x.imag * x.imag
        d += y.real * y.real + y.imag * y.imag
        br += x.real * y.real + x.imag * y.imag          # conj(x) y
        bi += x.real * y.imag - x.imag * y.real
    h = 0.5 * (a - d)
    return (0.5 * (a + d) + (h * h + br * br + bi * bi) ** 0.5) ** 0.5


class _Modal:
    """Search-grade ``sigma_max(G(j w))`` through one eigendecomposition of A.

    The responses are formed transposed, one row per entry of ``G`` and one column per
    frequency (``G(jw)[i, j] = sum_k CV[i, k] VB[k, j] / (jw - p_k)``: one
    ``(p m x n) @ (n x nw)`` product), so that the 1x1 or 2x2 Gram matrix of the smaller
    side is a handful of passes over contiguous rows of length nw: at n <= 20 the cost is
    such passes, not flops (200 frequencies: 15 us against 60 us for the same sums over
    the frequency-major layout)."""

    __slots__ = ("p", "Wt", "D", "r", "c")

    def __init__(self, p, V, VB, C, D):
        self.p = p[:, None]
        CV = C @ V
        if D.shape[0] < D.shape[1]:            # Gram matrix of the smaller side
            CV, VB, D = VB.T, CV.T, D.T
        self.r, self.c = D.shape
        self.Wt = np.ascontiguousarray(
            (CV[:, None, :] * VB.T[None, :, :]).reshape(-1, p.size))
        self.D = D.reshape(-1, 1) if _ANY(D.ravel()) else None

    def __call__(self, w: np.ndarray, squared: bool = False) -> np.ndarray:
        # Re p < 0 for every pole here, so j w - p never vanishes
        G = self.Wt @ np.reciprocal(1j * w - self.p)          # (r c) x nw
        if self.D is not None:
            G += self.D
        c, k = self.c, w.size
        # (one-axis reductions: a reduction over two axes at once costs 5x more here)
        if c == 1:
            q = _ADD(_sq(G), axis=0)
            s2 = q[0::2] + q[1::2]
        elif c == 2:
            # the Gram matrix [[a, b], [conj b, d]] of the two columns (rows 0::2, 1::2)
            q = _ADD(_sq(G).reshape(-1, 2, 2 * k), axis=0)
            a, d = q[:, 0::2] + q[:, 1::2]
            b = np.abs(_ADD(G[0::2].conj() * G[1::2], axis=0))
            s2 = 0.5 * (a + d) + np.hypot(0.5 * (a - d), b)
        else:
            Gs = G.T.reshape(-1, self.r, c)
            s = np.linalg.svd(Gs, compute_uv=False)[:, 0]
            s2 = s * s
        return s2 if squared else np.sqrt(s2)


def _sq(Z: np.ndarray) -> np.ndarray:
    """Squares of the real and imaginary parts of complex ``Z`` (its float view squared:
    re^2, im^2 interleaved along the last axis)."""
    F = Z.view(float)
    return F * F


def _accurate(g, w: np.ndarray) -> np.ndarray:
    """``sigma_max(G(j w))`` by a pivoted solve and one step of mixed-precision refinement
    per frequency: the arithmetic of :meth:`casbeam.lti._Response.sigma_max` (see there for
    why), with LAPACK zgesv/zgetrs called directly for the one or two frequencies the fast
    path needs, on the complex and extended copies :class:`_Bal` holds.  ``inf`` where
    ``j w I - A`` is singular."""
    negA, Bc, Cl, Dl, d = g.negA, g.Bc, g.Cl, g.Dl, g.diag
    out = []
    for wi in w.tolist():
        M = negA.copy()
        M.ravel()[d] += 1j * wi               # j w I - A (a view: M is C-contiguous)
        Ml = M.astype(_EXT)
        lu, piv, X, info = _ZGESV(M, Bc, overwrite_a=1)
        if info != 0:
            out.append(np.inf)
            continue
        Xl = X.astype(_EXT)
        R = Bc - Ml @ Xl                      # the residual in extended precision
        Xl += _ZGETRS(lu, piv, R.astype(complex))[0]
        out.append(_smax_one((Cl @ Xl + Dl).astype(complex)))
    return np.array(out)


def _zoom(modal: _Modal, lo: np.ndarray, hi: np.ndarray):
    """Maxima of the modal gain on the intervals [lo_i, hi_i]: ``(w, gain)``.

    Two vectorised rounds of ``_ZOOM_PTS`` points per interval (the second across the
    first's best point and its two neighbours, 1/512 of the interval apart), then a parabola
    in ``1 / gain^2`` through the best point and its neighbours; its vertex and vertex value
    are returned.  ``1 / |G|^2`` is exactly quadratic near a peak dominated by one resonant
    pole, and on any smooth peak the vertex error is third order in the spacing h, so the
    gain error is at most ~(h / width)^4: ~1e-11 relative for 1/512 of a bracket as wide as
    the peak (the grid's brackets are half a resonance band).  The Hamiltonian level decides
    anyway (a missed digit costs one more level, never a wrong answer).  66 points where one
    round of 257 gave half the resolution: at n = 20 the flops of the modal sums count."""
    k = lo.size
    h = (hi - lo) * (1.0 / (_ZOOM_PTS - 1))
    W = lo[:, None] + h[:, None] * _ZOOM_FRAC_K
    # the second round spans the best point's two neighbours (kept inside the bracket); the
    # per-interval bookkeeping in Python scalars (k <= 4: ~0.1 us each against ~1 us for a
    # numpy operation on a 4-vector)
    best = modal(W.ravel(), True).reshape(k, _ZOOM_PTS).argmax(axis=1).tolist()
    lo2 = [row[min(max(j, 1), _ZOOM_PTS - 2) - 1] for row, j in zip(W.tolist(), best)]
    h2 = h * (2.0 / (_ZOOM_PTS - 1))
    W = np.array(lo2)[:, None] + h2[:, None] * _ZOOM_FRAC_K
    v2 = modal(W.ravel(), True).reshape(k, _ZOOM_PTS)
    jbest = v2.argmax(axis=1).tolist()
    ws, gs = [], []
    for row, x0, hi_, jb in zip(v2.tolist(), lo2, h2.tolist(), jbest):
        # the parabola through the reciprocals 1 / gain^2 (exact for one resonant pole,
        # |G|^2 = |r|^2 / ((w - Im p)^2 + Re p^2), and as smooth as the gain elsewhere) at
        # the best point and its neighbours, or at the three points nearest the end when
        # the best is an end point (the peak may lie between it and the next point)
        j = min(max(jb, 1), _ZOOM_PTS - 2)
        f0, fl, fh, fb = row[j], row[j - 1], row[j + 1], row[jb]
        wb = x0 + jb * hi_
        if f0 > 0.0 and fl > 0.0 and fh > 0.0 and hi_ > 0.0:   # (a zero gain: no parabola)
            u0, ul, uh = 1.0 / f0, 1.0 / fl, 1.0 / fh
            den = ul - 2.0 * u0 + uh
            if den > 0.0:                     # convex: the parabola has a minimum
                t = min(max(0.5 * (ul - uh) / den, -1.0), 1.0)    # the step in units of h
                bottom = u0 + 0.5 * t * (uh - ul) + 0.5 * t * t * den
                if bottom > 0.0 and bottom * fb < 1.0:    # above the best point (else it)
                    fb, wb = 1.0 / bottom, x0 + (j + t) * hi_
        ws.append(wb)
        gs.append(fb ** 0.5)
    return np.array(ws), np.array(gs)


class _Bal:
    """The balanced matrices (what :class:`casbeam.lti._Response` reads), without building
    and validating another :class:`LTISystem`, and the complex / extended copies that
    :func:`_accurate` reads at every frequency."""

    __slots__ = ("A", "B", "C", "D", "nstates", "negA", "Bc", "Cl", "Dl", "diag")

    def __init__(self, A, B, C, D):
        self.A, self.B, self.C, self.D, self.nstates = A, B, C, D, A.shape[0]
        self.negA = (-A).astype(complex)
        self.Bc = B.astype(complex)
        self.Cl, self.Dl = C.astype(_EXT), D.astype(_EXT)
        self.diag = slice(None, None, A.shape[0] + 1)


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


def _eig(A: np.ndarray, vectors: bool):
    """``(p, V)``: eigenvalues and (``vectors``) complex eigenvectors of real ``A`` by
    LAPACK dgeev (cheaper than zgeev on the complex copy at every n measured: n = 5 9.7 vs
    15.7 us, n = 20 99 vs 262 us), ``V`` None without vectors; ``(None, None)`` if LAPACK
    fails."""
    wr, wi, _vl, vr, info = _DGEEV(A, compute_vl=0, compute_vr=int(vectors))
    if info != 0:
        return None, None
    p = wr + 1j * wi
    if not vectors:
        return p, None
    V = vr.astype(complex)
    j = np.flatnonzero(wi > 0.0)            # pairs: columns j, j + 1 are re, im parts
    if j.size:
        V[:, j] += 1j * vr[:, j + 1]
        V[:, j + 1] = V[:, j].conj()
    return p, V


def _unstable(p: np.ndarray) -> bool:
    """An eigenvalue with ``Re >= -1e-12 |p|`` (the classic path's test)."""
    return bool(_ANY(p.real >= -1e-12 * np.abs(p)))


_AB13DD = None          # SLICOT AB13DD (slycot), False when unavailable or disabled
#: above this order the own start is cheaper than AB13DD's (measured by
#: benchmarks/bench_hinfnorm.py): AB13DD's own level iteration then costs as much as the
#: whole modal search, and casbeam's level test comes on top of it
_AB13DD_MAX_N = 15
#: AB13DD's tolerance as a multiple of hinfnorm's: its peak must be accurate enough that
#: casbeam's level ``(1 + 2 tol)`` times the gain there usually has no crossing at all (1e-2
#: and 1 measured equal: AB13DD's quadratic convergence makes the last digits cheap)
_AB13DD_TOL = 1e-2


def _ab13dd():
    """SLICOT AB13DD (the f2py routine under slycot's public ``ab13dd``, whose argument
    checks cost ~8 us of a 40 us call at n = 5; the public function if slycot's layout
    differs), or False (not installed, or ``CASBEAM_AB13DD=0``); imported on first use
    (slycot is optional)."""
    global _AB13DD
    if _AB13DD is None:
        _AB13DD = False
        if os.environ.get("CASBEAM_AB13DD", "1").strip().lower() not in ("0", "no", "off"):
            try:
                from slycot import ab13dd
                _AB13DD = ab13dd
                from slycot import _wrapper
                raw = _wrapper.ab13dd

                def _raw(dico, jobe, equil, jobd, n, m, p, A, E, B, C, D, tol):
                    fpeak, gpeak, info = raw(dico, jobe, equil, jobd, n, m, p, [0.0, 1.0],
                                             A, E, B, C, D, tol)
                    if info != 0:
                        raise ValueError(f"AB13DD info = {info}")
                    return (gpeak[0] if gpeak[1] > 0 else np.inf,
                            fpeak[0] if fpeak[1] > 0 else np.inf)
                _AB13DD = _raw
            except (ImportError, AttributeError):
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
                      A, A, B, C, D, _AB13DD_TOL * tol)   # E is not read when jobe = "I"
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


def _modal_of(g, p, V):
    """The :class:`_Modal` evaluator of the balanced system ``g`` with eigenvalues ``p``,
    eigenvectors ``V``, or None (eigenvectors too degenerate to invert)."""
    if not np.isfinite(V).all():
        return None
    _lu, _piv, VB, info = _ZGESV(V, g.Bc)
    if info != 0:
        return None
    return _Modal(p, V, VB, g.C, g.D)


class _Levels:
    """The Hamiltonian of :func:`_hamiltonian` at any level, its gamma-independent parts
    formed once (``[[A, -B B'/g], [C'C/g, -A']]`` when D = 0) and filled into one
    preallocated array."""

    def __init__(self, g):
        A, B, C, D = g.A, g.B, g.C, g.D
        n = A.shape[0]
        self.n, self.g = n, g
        self.H = np.empty((2 * n, 2 * n))
        self.zero_d = not _ANY(D.ravel())
        self.CtC = C.T @ C
        if self.zero_d:
            self.H[:n, :n] = A
            self.H[n:, n:] = -A.T
            # symmetric up to rounding; dgeev does not need more, MB03XD reads one triangle
            self.BBt = B @ B.T
        else:
            self.DtC, self.DtD = D.T @ C, D.T @ D
            self.Im = np.eye(D.shape[1])

    def parts(self, gam: float):
        """``(F, G, Q)`` of the Hamiltonian ``[[F, G], [Q, -F']]`` at level ``gam``.

        With ``R = D'D - gam^2 I`` the Boyd-Balakrishnan blocks are ``F = A - B R^-1 D'C``,
        ``G = -gam B R^-1 B'`` and ``Q = gam C' (D D' - gam^2 I)^-1 C``; the push-through
        identity ``(D D' - gam^2 I)^-1 = (D R^-1 D' - I) / gam^2`` gives
        ``Q = ((D'C)' R^-1 (D'C) - C'C) / gam``: one m x m solve per level."""
        g = self.g
        if self.zero_d:
            return g.A, (-1.0 / gam) * self.BBt, (1.0 / gam) * self.CtC
        Ri = _DGESV(self.DtD - (gam * gam) * self.Im, self.Im)[2]
        BRi = g.B @ Ri
        Gm = (-gam) * (BRi @ g.B.T)
        Qm = (self.DtC.T @ (Ri @ self.DtC) - self.CtC) * (1.0 / gam)
        return g.A - BRi @ self.DtC, Gm, Qm

    def eigvals(self, gam: float):
        """``(lam, structured)``: the Hamiltonian's eigenvalues (n of them, one per mirror
        pair, from SLICOT MB03XD when enabled; else all 2n from dgeev), or ``(None, _)``."""
        n, H = self.n, self.H
        if n >= _hameig._MIN_N and _hameig.available():
            F, Gm, Qm = self.parts(gam)
            lam = _hameig.hamiltonian_eigvals(F, 0.5 * (Gm + Gm.T), 0.5 * (Qm + Qm.T))
            if lam is not None:
                return lam, True
        if self.zero_d:
            # the gamma-dependent blocks straight into H (no temporaries)
            np.multiply(self.BBt, -1.0 / gam, out=H[:n, n:])
            np.multiply(self.CtC, 1.0 / gam, out=H[n:, :n])
        else:
            F, H[:n, n:], H[n:, :n] = self.parts(gam)
            H[:n, :n] = F
            H[n:, n:] = -F.T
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
    v = modal(w, squared=True)
    if not np.isfinite(v).all():
        return None, None
    vp = np.concatenate(([-np.inf], v, [-np.inf]))
    peaks = np.flatnonzero((v >= vp[:-2]) & (v >= vp[2:]))
    # the (at most _N_CAND) best grid maxima within 0.9 of the best gain (0.81 squared), in
    # Python scalars: a handful of values
    ranked = sorted(zip(v[peaks].tolist(), peaks.tolist()), reverse=True)[:_N_CAND]
    top = [i for val, i in ranked if val >= 0.81 * ranked[0][0]]
    wl = w.tolist()
    last = len(wl) - 1
    wz, mz = _zoom(modal, np.array([wl[max(i - 1, 0)] for i in top]),
                   np.array([wl[min(i + 1, last)] for i in top]))
    # the accurate (pivoted, refined) gain only where the modal one is within 1e-6 of the
    # top, and once per peak (two grid maxima may zoom onto the same one)
    zs = sorted(zip(mz.tolist(), wz.tolist()), reverse=True)[:2]
    if len(zs) == 2 and (zs[1][0] < (1.0 - 1e-6) * zs[0][0]
                         or abs(zs[0][1] - zs[1][1]) <= 1e-9 * zs[0][1]):
        zs = zs[:1]
    mod = np.array([m for m, _w in zs])
    cand = np.array([x for _m, x in zs])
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
    dnorm = _smax_one(D) if _ANY(D.ravel()) else 0.0
    g = _balanced(g)
    modal, start = None, None
    use_ab = ab13dd and g.nstates <= _AB13DD_MAX_N and _ab13dd()
    # stability first (AB13DD would return the L-infinity norm of an unstable system); the
    # eigenvectors only where the modal start needs them
    p, V = _eig(g.A, vectors=not use_ab)
    if p is None or _unstable(p):
        return None                           # unstable / marginal: the classic path says so
    if use_ab:
        start = _slicot_start(g, tol)
        if start is None:
            p, V = _eig(g.A, vectors=True)
            if p is None:
                return None
    if start is not None:
        # no modal evaluator on this path (nor its eigenvectors): every gain below is the
        # accurate one, so a nearly defective A needs no hand-over
        gl, wpk = start
    else:
        modal = _modal_of(g, p, V)
        if modal is None:
            return None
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
        floor = np.maximum(alam, scale)
        tolre = _IMAG_RTOL * floor
        if not structured:
            defect = _pairing_defect(lam)
            if _ANY(defect > 1e-7 * floor):
                return None                   # unreliable eigenvalues: classic path (sweep)
            tolre = np.maximum(tolre, 10.0 * defect)
        on_axis = np.abs(lam.real) <= tolre
        if not _ANY(on_axis):
            break
        # (a set in Python: a handful of values, where np.unique costs ~10 us)
        ws = np.array(sorted(set(np.abs(lam[on_axis].imag).tolist())))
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
        top = float(acc[k])
        if top <= gl * (1.0 + 1e-3 * rel):
            # progress by rounding only (~1e-14: the same peak, evaluated at the pair's
            # frequency): the level (1 + 2 tol) top differs from the tested one by 2e-13
            # relative, its Hamiltonian would give the same pair, and [top, gam] is still
            # a bracket 2 tol wide, so the tested level stands
            return top, gam, float(wt[k]), iters
        gl, wpk = top, float(wt[k])
    else:
        return gl, float("inf"), wpk, iters
    return gl, gam, wpk, iters
