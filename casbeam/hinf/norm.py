"""H-infinity norm with a certified bracket (Boyd-Balakrishnan / Bruinsma-Steinbuch iteration).

Numerical safeguards, each against a failure seen on real plants:

* the state is balanced by an exact diagonal similarity (:func:`casbeam.lti.balance`) before
  anything else, so a realisation scaled by 10^+-6 gives the same digits as a well-scaled one;
* the frequency response is evaluated by pivoted solves on the balanced realisation with
  one step of mixed-precision iterative refinement (:class:`casbeam.lti._Response`), so
  closed loops whose time scales are spread by 1e7 (cond(j w I - A) up to ~1e11) still give
  the gain to ~1e-9 instead of the 1e-8..1e-5 rounding noise that hides a flat peak;
* each crossing peak is refined by bounded Brent maximisation inside its crossing interval,
  so the iteration usually ends after two Hamiltonian eigenvalue problems;
* the imaginary-axis test is widened by each eigenvalue's own rounding error, estimated by
  how far the computed spectrum breaks the Hamiltonian's symmetry about the axis; when that
  error is large (the closed loops of near-singular designs: ||H|| ~ 1e8, eigenvalues off
  by 1e-3), a frequency sweep (O(n^2) per frequency) guards against a missed peak;
* :func:`hinfnorm_bracket` *certifies* the upper bound: the Hamiltonian at the upper level
  is shown to have no eigenvalue on the imaginary axis by first-order perturbation bounds
  (condition number of each eigenvalue times the backward error of the eigensolver), with a
  local gain maximisation where a nearly defective pair sits at a sharp peak.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .. import _threads
from .._display import SummaryMixin
from .._validate import real_scalar
from ..errors import InaccurateSolutionWarning, UnstableSystemWarning
from ..lti import LTISystem, _Response, as_lti, balance
from ._normfast import _pairing_defect, _trial_frequencies, fast_norm

__all__ = ["NormBracket", "hinfnorm", "hinfnorm_bracket"]


# An eigenvalue lam of the Hamiltonian is a *candidate* imaginary-axis eigenvalue in the
# iteration when |Re lam| <= _IMAG_RTOL * max(|lam|, tiny).  It is deliberately loose: a false
# positive only costs one extra frequency evaluation; a false negative (which would stop the
# iteration early) is caught by the certificate at the end.
_IMAG_RTOL = 1e-6
# Backward error of LAPACK's nonsymmetric eigensolver on the balanced Hamiltonian, as a
# multiple of n eps ||H||_F (Anderson et al., LAPACK Users' Guide, sec. 4.8: p(n) eps ||H||
# with p(n) a modest function of n; 10 n is a safe upper estimate).
_BACKWARD = 10.0
_EPS = np.finfo(float).eps
_MAX_ITER = 100


@dataclass(frozen=True, repr=False)
class NormBracket(SummaryMixin):
    """H-infinity norm as a certified bracket ``lower <= ||G||_inf <= upper``.

    Attributes
    ----------
    lower : float
        ``sigma_max(G(j w))`` evaluated at ``w = peak_frequency`` (an attained gain; ``inf``
        for an unstable or marginally stable system).
    upper : float
        The level ``gamma = (1 + 2 tol) lower`` at which the iteration stopped.  If
        ``certified``, the Hamiltonian was shown to have no imaginary-axis eigenvalue there,
        hence ``||G||_inf < gamma`` (up to second-order rounding terms); otherwise the level
        passed the Hamiltonian test and a dense gain sampling but is not proven.
    peak_frequency : float
        Frequency of the peak in rad/s (``inf``: the supremum is approached as w -> inf;
        ``nan``: unstable).
    certified : bool
        True if the bracket is proven by eigenvalue perturbation bounds (plus local gain
        maximisation where a nearly defective pair sits at a sharp peak).  It is False when
        the Hamiltonian is too ill-conditioned to decide, typically for a gain that is flat
        to ~1e-8 over decades, as H-infinity optimal closed loops are.
    iterations : int
        Hamiltonian eigenvalue problems solved.

    Examples
    --------
    >>> from casbeam.lti import LTISystem
    >>> b = hinfnorm_bracket(LTISystem([[-2.0]], [[1.0]], [[3.0]], [[0.0]]))   # 3 / (s + 2)
    >>> b.certified, round(b.lower, 12), bool(1.5 <= b.upper)
    (True, 1.5, True)
    """

    lower: float
    upper: float
    peak_frequency: float
    certified: bool
    iterations: int

    @property
    def relative_width(self) -> float:
        """``upper / lower - 1`` (0 for an exact answer, ``inf`` if not certified)."""
        if self.lower == 0.0:
            return 0.0 if self.upper == 0.0 else float("inf")
        return self.upper / self.lower - 1.0

    def _summary(self) -> list:
        return [("lower", self.lower), ("upper", self.upper),
                ("peak frequency [rad/s]", self.peak_frequency),
                ("certified", self.certified)]


def _hamiltonian(g: LTISystem, gam: float) -> np.ndarray:
    """Hamiltonian whose imaginary eigenvalues j w are the frequencies with sigma_i(G(jw)) = gam.

    Boyd, Balakrishnan & Kabamba (1989): with R = D'D - gam^2 I and S = DD' - gam^2 I,
    H = [[A - B R^-1 D'C, -gam B R^-1 B'], [gam C' S^-1 C, -A' + C'D R^-1 B']].
    """
    A, B, C, D = g.A, g.B, g.C, g.D
    m, p = g.ninputs, g.noutputs
    R = D.T @ D - gam**2 * np.eye(m)
    S = D @ D.T - gam**2 * np.eye(p)
    RiDtC = np.linalg.solve(R, D.T @ C)
    RiBt = np.linalg.solve(R, B.T)
    H11 = A - B @ RiDtC
    return np.block([
        [H11, -gam * B @ RiBt],
        [gam * C.T @ np.linalg.solve(S, C), -H11.T],
    ])


def _eig_radii(H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of a Hamiltonian with first-order perturbation radii.

    An eigenvalue lam_i of the (balanced) Hamiltonian with left/right eigenvectors y_i, x_i
    moves by at most r_i = kappa_i ||E|| + O(||E||^2) under a perturbation E, with
    kappa_i = ||x_i|| ||y_i|| / |y_i^H x_i| (Wilkinson).  The computed eigenvalues are exact
    for some E with ||E|| <= _BACKWARD n eps ||H||_F, so |Re lam_i| > r_i proves that lam_i is
    off the axis.  A nearly defective pair (as at a sharp peak just below the level) has a
    large kappa and a radius that overestimates its true sqrt(||E||)-sized motion.
    """
    Hb, _T = sla.matrix_balance(H, permute=True, scale=True)
    lam, yl, xr = sla.eig(Hb, left=True, right=True, check_finite=False)
    dots = np.abs(np.sum(yl.conj() * xr, axis=0))         # unit-norm vectors (LAPACK)
    err = _BACKWARD * Hb.shape[0] * _EPS * np.linalg.norm(Hb, "fro")
    with np.errstate(divide="ignore"):
        radius = np.where(dots > 0.0, err / dots, np.inf)
    return lam, radius


def _local_max(resp, lo: float, hi: float, w0: float) -> tuple[float, float]:
    """Largest gain found on [lo, hi] (rad/s) by bounded Brent maximisation from w0."""
    # near a smooth maximum the gain error is quadratic in the frequency error, so a
    # frequency resolution of 1e-6 of the interval gives the gain to ~1e-12 relative
    from scipy.optimize import minimize_scalar   # lazy: a start-up cost

    res = minimize_scalar(lambda x: -resp.sigma_max(x)[0], bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-6 * (hi - lo) + 1e-15 * hi, "maxiter": 200})
    w = np.array([lo, w0, hi, float(res.x)])
    v = resp.sigma_max(w)
    k = int(np.argmax(v))
    return float(v[k]), float(w[k])


def _sweep(resp, poles: np.ndarray, gl: float, wpk: float) -> tuple[float, float]:
    """Largest gain found by a frequency sweep, a guard for when the Hamiltonian is unreliable.

    Frequencies: 0, 100 log-spaced over the poles' range (one decade beyond each end), and
    7 points within +-2 |Re p| of the damped frequency of each resonant pole (damping ratio
    below 0.3; the 60 sharpest), where a resonance's gain stays above 0.44 of its peak, so no
    resonance between samples is missed.  Evaluated in
    O(n^2) each (:meth:`casbeam.lti._Response.sigma_max_many`); every sampled local maximum
    above 0.9 ``gl`` (away from the known peak ``wpk``) is refined by bounded Brent with
    pivoted solves."""
    mag = np.abs(poles)
    lo, hi = max(float(mag.min()), 1e-300) * 1e-1, max(float(mag.max()), 1e-300) * 1e1
    up = poles[poles.imag > 0]
    # resonances only (damping ratio < 0.3; the log grid covers the rest), the 60 sharpest
    ratio = np.abs(up.real) / np.abs(up)
    up = up[ratio < 0.3][np.argsort(ratio[ratio < 0.3])[:60]]
    cl = (np.abs(up.imag)[:, None] + np.abs(up.real)[:, None]
          * np.array([-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0])[None, :]).ravel()
    w = np.unique(np.concatenate([[0.0], np.geomspace(lo, hi, 100), cl[cl > 0.0]]))
    v = resp.sigma_max_many(w)
    best, wbest = gl, wpk
    if w.size < 3:
        return best, wbest
    vp = np.concatenate([[-np.inf], v, [-np.inf]])
    peaks = np.flatnonzero((vp[1:-1] >= vp[:-2]) & (vp[1:-1] >= vp[2:]))
    peaks = peaks[v[peaks] >= 0.9 * gl]
    for i in peaks[np.argsort(v[peaks])[::-1][:4]]:
        a, b = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
        if a <= wpk <= b:
            continue                    # the peak the iteration already found and refined
        val, wv = _local_max(resp, float(a), float(b), float(w[i]))
        if val > best:
            best, wbest = val, wv
    return best, wbest


def _bracket(sys, tol: float, certify: bool) -> NormBracket:
    g = as_lti(sys)
    dnorm = float(np.linalg.norm(g.D, 2)) if g.D.size else 0.0
    if g.nstates == 0:
        return NormBracket(dnorm, dnorm, 0.0, True, 0)
    if g.ninputs == 0 or g.noutputs == 0:
        return NormBracket(0.0, 0.0, 0.0, True, 0)
    g = balance(g)[0]
    p = np.linalg.eigvals(g.A)
    onaxis_tol = 1e-12 * np.maximum(np.abs(p), 1e-300)
    if np.any(p.real > onaxis_tol):
        return NormBracket(float("inf"), float("inf"), float("nan"), True, 0)
    marginal = np.abs(p.real) <= onaxis_tol
    if np.any(marginal):
        return NormBracket(float("inf"), float("inf"), float(np.min(np.abs(p[marginal].imag))),
                           True, 0)
    resp = _Response(g, balanced=True)
    dmin = float(np.min(np.abs(p.real)))

    # Initial lower bound: s = 0, s = inf, and the damped frequencies of the complex poles
    # (where the lightly damped resonances are, which makes the iteration start near the
    # peak), or the largest pole magnitude when all poles are real.
    cand = [0.0] + [abs(x.imag) for x in p if x.imag > 0]
    if len(cand) == 1:
        cand.append(float(np.max(np.abs(p))))
    cand = np.unique(np.asarray(cand, dtype=float))
    vals = resp.sigma_max(cand)
    k = int(np.argmax(vals))
    gl, wpk = float(vals[k]), float(cand[k])
    if dnorm >= gl:
        gl, wpk = dnorm, float("inf")
    if gl == 0.0:
        return NormBracket(0.0, 0.0, 0.0, True, 0)

    rel = 2.0 * tol          # the level tested is (1 + rel) gl
    iters = 0
    upper, certified = float("inf"), False
    refined = False          # gl was just maximised locally: the next level is likely final
    swept = False            # the frequency sweep guard has run
    while iters < _MAX_ITER:
        gam = (1.0 + rel) * gl
        iters += 1
        H = _hamiltonian(g, gam)
        if refined and certify:
            lam, rad = _eig_radii(H)
        else:
            lam, rad = np.linalg.eigvals(H), None
        scale = 1e-8 * max(float(np.max(np.abs(lam))), 1e-300)
        # candidates: near the axis relative to |lam|, or within 10x the eigenvalue's own
        # rounding error, estimated by the broken Hamiltonian symmetry
        defect = _pairing_defect(lam)
        on_axis = np.abs(lam.real) <= np.maximum(_IMAG_RTOL * np.maximum(np.abs(lam), scale),
                                                 10.0 * defect)
        sick = bool(np.any(defect > 1e-7 * np.maximum(np.abs(lam), scale)))
        if np.any(on_axis):
            ws = np.unique(np.abs(lam[on_axis].imag))
            w = _trial_frequencies(ws)
            vals = resp.sigma_max(w)
            k = int(np.argmax(vals))
            if vals[k] > gl:
                gl, wpk = float(vals[k]), float(w[k])
                # refine the peak inside the crossing interval that holds it (the gain
                # exceeds the old level there), so that the next level is the last one
                j = int(np.searchsorted(ws, wpk))
                if 0 < j < ws.size and ws[j - 1] < wpk < ws[j]:
                    v, wv = _local_max(resp, float(ws[j - 1]), float(ws[j]), wpk)
                    if v > gl:
                        gl, wpk = v, wv
                refined = True
                continue
        # no progress at this level: try to certify it as an upper bound
        if not certify:
            upper = gam
            if sick and not swept:
                # the Hamiltonian is too inaccurate to trust "no crossing": sweep the gain
                swept = True
                v, wv = _sweep(resp, p, gl, wpk)
                if v > gl:
                    gl, wpk = v, wv
                if v > gam:
                    upper = float("inf")
                    continue
            break
        if rad is None:
            iters += 1
            lam, rad = _eig_radii(H)
        bad = np.abs(lam.real) <= rad
        # eigenvalues too close to the axis for the Hamiltonian to decide (typically the
        # nearly defective pair at a sharp peak): any crossing they hide lies within their
        # radius of j Im(lam), so the gain is maximised directly on those frequency intervals
        best, wbest, decided = -1.0, wpk, True
        done: list = []
        for lam_i, r_i in zip(lam[bad], rad[bad]):
            wi = abs(lam_i.imag)
            # a local search is meaningful on an interval narrower than the features of the
            # gain: its distance to 0 or the smallest damping |Re p| (the sharpest peak)
            if not r_i < 0.5 * max(wi, dmin):
                decided = False
                continue
            if any(abs(wi - w0) <= r0 and r_i <= r0 for w0, r0 in done):
                continue                # the mirror image (Hamiltonian symmetry) of a done one
            done.append((wi, r_i))
            v, wv = _local_max(resp, max(0.0, wi - r_i), wi + r_i, wi)
            if v > best:
                best, wbest = v, wv
        if best > gl:
            gl, wpk = best, wbest       # a refined peak: iterate again from it
            refined = True
            continue
        upper = gam
        if decided and best < gam:
            certified = True
            break
        # Not decidable from the Hamiltonian: its eigenvalues are all ill-conditioned when the
        # gain is nearly flat over decades (H-infinity optimal closed loops are).  Fall back to
        # the frequency sweep: a gain above the bound means the loose test missed a peak
        # (iterate again from it), otherwise the level stands, unproven (certified = False).
        if swept:
            break
        swept = True
        v, wv = _sweep(resp, p, gl, wpk)
        if v > gl:
            gl, wpk = v, wv
            upper = float("inf")
            continue
        break
    return NormBracket(gl, upper, wpk, certified, iters)


def _fast_bracket(sys, tol: float, ab13dd: bool = False):
    """``NormBracket`` of :func:`hinfnorm`'s fast path (:mod:`._normfast`; ``certified``
    False), or None: use the classic path.  Default: the modal start (what runs without
    slycot, and what hands a nearly defective A over); ``ab13dd=True`` is hinfnorm's own
    call, with SLICOT AB13DD's start where slycot is installed."""
    r = fast_norm(sys, tol, ab13dd)
    return None if r is None else NormBracket(r[0], r[1], r[2], False, r[3])


_UNSTABLE = ("warn", "ignore", "raise")


def _unstable_poles(sys) -> np.ndarray:
    """Poles with ``Re(p) >= -1e-12 |p|`` (the test of :func:`_bracket`), rightmost first."""
    g = as_lti(sys)
    if g.nstates == 0:
        return np.zeros(0, complex)
    p = np.linalg.eigvals(balance(g)[0].A)
    bad = p[p.real >= -1e-12 * np.maximum(np.abs(p), 1e-300)]
    return bad[np.argsort(-bad.real)]


def _report_unstable(sys, b: NormBracket, unstable: str, who: str) -> None:
    """Say that the norm is infinite because of the poles (warn or raise, by ``unstable``)."""
    if unstable == "ignore" or math.isfinite(b.lower):
        return
    bad = _unstable_poles(sys)
    if not bad.size:
        return
    shown = ", ".join(f"{complex(x):.6g}" for x in bad[:4]) + (" ..." if bad.size > 4 else "")
    kind = ("on the imaginary axis (marginally stable)" if np.all(np.abs(bad.real) <= 1e-12 *
            np.maximum(np.abs(bad), 1e-300)) else "with Re >= 0 (unstable)")
    msg = (f"{who}: the system has {bad.size} pole(s) {kind}: {shown} [rad/s]; its "
           f"H-infinity norm is infinite, returned as inf (peak frequency "
           f"{b.peak_frequency!r}). Hint: stabilise it first (for a closed loop: the "
           "controller does not stabilise the plant), or remove uncontrollable/unobservable "
           "unstable modes for the L-infinity norm of the transfer function; "
           "unstable='ignore' silences this")
    if unstable == "raise":
        raise ValueError(msg)
    warnings.warn(msg, UnstableSystemWarning, stacklevel=4)


def _unstable_option(unstable) -> str:
    if unstable not in _UNSTABLE:
        raise ValueError(f"unstable must be one of {_UNSTABLE}, got {unstable!r}")
    return unstable


@_threads.limited
def hinfnorm_bracket(sys, tol: float = 1e-10, *, unstable: str = "warn") -> NormBracket:
    """H-infinity norm of a continuous-time system as a certified bracket.

    Same algorithm as :func:`hinfnorm` (see there); returns the evaluated lower bound, the
    upper level (``2 tol`` above it, relative) and whether that level is proven to be an
    upper bound (see :class:`NormBracket`).

    Parameters
    ----------
    sys : LTISystem, python-control StateSpace or (A, B, C, D)
        Continuous-time system (any realisation, minimal or not).
    tol : float
        Requested relative width of the bracket, in (0, 1e-2].
    unstable : {"warn", "ignore", "raise"}
        What to do when the system has a pole with ``Re >= 0`` (the bracket is then
        ``lower = upper = inf``): warn (:class:`UnstableSystemWarning`, default), nothing,
        or raise ``ValueError``.

    Returns
    -------
    NormBracket

    Examples
    --------
    >>> from casbeam.lti import LTISystem
    >>> wn, z = 10.0, 0.05                      # peak 1/(2 z sqrt(1 - z^2)) = 10.0125...
    >>> g = LTISystem([[0, 1], [-wn**2, -2*z*wn]], [[0], [wn**2]], [[1, 0]], [[0]])
    >>> b = hinfnorm_bracket(g)
    >>> exact = 1 / (2*z*(1 - z*z)**0.5)
    >>> b.certified, abs(b.lower / exact - 1) < 1e-12, bool(exact <= b.upper)
    (True, True, True)
    """
    tol = real_scalar("tol", tol, low=0.0, high=1e-2, low_open=True)
    unstable = _unstable_option(unstable)
    b = _bracket(sys, tol, certify=True)
    _report_unstable(sys, b, unstable, "hinfnorm_bracket")
    return b


@_threads.limited
def hinfnorm(sys, tol: float = 1e-10, *, unstable: str = "warn") -> tuple[float, float]:
    """H-infinity norm of a continuous-time system and the frequency where it is attained.

    Level-set (Hamiltonian) iteration of Boyd & Balakrishnan (1990) with the midpoint rule of
    Bruinsma & Steinbuch (1990): from a lower bound ``gl`` (the largest singular value at
    s = 0, s = inf and at the poles' natural and damped frequencies) test
    ``g = (1 + 2 tol) gl``; the imaginary-axis eigenvalues ``j w_i`` of the Hamiltonian
    ``H(g)`` are the frequencies where a singular value of ``G(jw)`` equals ``g``; the largest
    singular value at the midpoints of consecutive ``w_i`` becomes the new ``gl``.
    Convergence is quadratic, and each new peak is refined by a bounded Brent maximisation
    inside its crossing interval.  The realisation is first balanced by an exact diagonal
    state similarity; the imaginary-axis test allows for each eigenvalue's rounding error
    (estimated from the broken Hamiltonian symmetry), and when those errors are large a
    frequency sweep guards against a missed peak (see the module docstring).  On exit no
    crossing is found at ``(1 + 2 tol) gl``; ``gl`` (an actually evaluated gain) is
    returned.  :func:`hinfnorm_bracket` also proves the upper bound (about 1.5x the time).
    The first lower bound comes from a modal frequency search, or (n <= 15, when slycot is
    installed; ``CASBEAM_AB13DD=0`` switches it off) from SLICOT AB13DD's peak frequency;
    either only seeds the level test above, which decides the value (see
    :mod:`casbeam.hinf._normfast`).

    Parameters
    ----------
    sys : LTISystem, python-control StateSpace or (A, B, C, D)
        Continuous-time system.  ``D != 0``, non-minimal realisations and static gains (no
        states) are handled.
    tol : float
        Relative accuracy, in (0, 1e-2].
    unstable : {"warn", "ignore", "raise"}
        What to do when the system is not stable (a pole with ``Re >= 0``, see Notes): warn
        with :class:`UnstableSystemWarning` naming the poles (default) and return
        ``(inf, nan)`` / ``(inf, |Im p|)``; ``"ignore"``: return them silently (callers
        that test stability themselves); ``"raise"``: raise ``ValueError`` with the same
        message.
    -------
    norm : float
        ``sup_w sigma_max(G(jw))``.  ``inf`` if the system is not stable (see Notes).
    peak_frequency : float
        Frequency of the peak in rad/s (``0.0`` for a static gain, ``inf`` if the supremum is
        approached as w -> inf, i.e. attained by D); ``nan`` for an unstable system; the
        frequency of the imaginary-axis pole for a marginally stable system.

    Warns
    -----
    InaccurateSolutionWarning
        If the iteration did not converge in 100 Hamiltonian eigenvalue problems (the value
        returned is then an attained gain, a lower bound of unknown accuracy).
    UnstableSystemWarning
        If the system is not stable (``unstable="warn"``): the message lists the poles with
        ``Re >= 0`` (rightmost first) [rad/s].

    Raises
    ------
    ValueError
        Bad ``tol`` or ``unstable``, non-finite matrices, or (``unstable="raise"``) an
        unstable system.

    Notes
    -----
    The H-infinity norm is defined for stable systems.  Any pole with ``Re(p) >= 0`` (up to a
    relative 1e-12 of ``|p|``) makes the result ``(inf, nan)`` (open right half plane) or
    ``(inf, |Im p|)`` (pole on the imaginary axis), *even if the mode is uncontrollable or
    unobservable*: remove such modes first if you want the L-infinity norm of the transfer
    function.  A finite number is never returned for an unstable realisation, and (by
    default) an :class:`UnstableSystemWarning` says so and names the poles.

    Examples
    --------
    >>> from casbeam.lti import LTISystem
    >>> wn, z = 10.0, 0.05                      # peak 1/(2 z sqrt(1 - z^2))
    >>> g = LTISystem([[0, 1], [-wn**2, -2*z*wn]], [[0], [wn**2]], [[1, 0]], [[0]])
    >>> n, w = hinfnorm(g)
    >>> round(n, 6), round(w, 4)
    (10.012523, 9.975)
    """
    tol = real_scalar("tol", tol, low=0.0, high=1e-2, low_open=True)
    unstable = _unstable_option(unstable)
    b = _fast_bracket(sys, tol, ab13dd=True)
    if b is None:
        b = _bracket(sys, tol, certify=False)
    _report_unstable(sys, b, unstable, "hinfnorm")
    if not math.isfinite(b.upper) and math.isfinite(b.lower):
        warnings.warn(
            f"hinfnorm: the level-set iteration did not converge in {_MAX_ITER} steps; "
            f"{b.lower:.10g} is an attained gain (a lower bound of unknown accuracy). Hint: "
            "check the system for poles on or very near the imaginary axis, or use a larger "
            "tol", InaccurateSolutionWarning, stacklevel=3)
    return b.lower, b.peak_frequency
