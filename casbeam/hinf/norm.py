"""H-infinity norm by the Boyd-Balakrishnan / Bruinsma-Steinbuch Hamiltonian iteration."""

from __future__ import annotations

import numpy as np

from .._validate import real_scalar
from ..lti import LTISystem, as_lti, sigma

__all__ = ["hinfnorm"]

# An eigenvalue lam of the Hamiltonian counts as "on the imaginary axis" when
# |Re lam| <= _IMAG_RTOL * max(|lam|, tiny).  It is deliberately loose: a false positive only
# costs one extra frequency evaluation (the iteration stops when the evaluations do not raise
# the lower bound), whereas a false negative could stop the iteration early.
_IMAG_RTOL = 1e-6


def _sigma_max(g: LTISystem, w: np.ndarray) -> np.ndarray:
    return sigma(g, w)[:, 0]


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


def hinfnorm(sys, tol: float = 1e-10) -> tuple[float, float]:
    """H-infinity norm of a continuous-time system and the frequency where it is attained.

    Level-set (Hamiltonian) iteration of Boyd & Balakrishnan (1990) with the midpoint rule of
    Bruinsma & Steinbuch (1990): from a lower bound ``gl`` (the largest singular value at
    s = 0, s = inf and at the poles' damped frequencies) test ``g = (1 + 2 tol) gl``; the
    imaginary-axis eigenvalues ``j w_i`` of the Hamiltonian ``H(g)`` are the frequencies where
    a singular value of ``G(jw)`` equals ``g``; the largest singular value at the midpoints of
    consecutive ``w_i`` becomes the new ``gl``.  Convergence is quadratic; on exit the true
    norm lies in ``[gl, (1 + 2 tol) gl]`` and ``gl`` (an actually evaluated gain) is returned.

    Parameters
    ----------
    sys : LTISystem, python-control StateSpace or (A, B, C, D)
        Continuous-time system.  ``D != 0`` and static gains (no states) are handled.
    tol : float
        Relative accuracy, in (0, 1e-2].

    Returns
    -------
    norm : float
        ``sup_w sigma_max(G(jw))``.  ``inf`` if the system is not stable (see Notes).
    peak_frequency : float
        Frequency of the peak in rad/s (``0.0`` for a static gain, ``inf`` if the supremum is
        approached as w -> inf, i.e. attained by D); ``nan`` for an unstable system; the
        frequency of the imaginary-axis pole for a marginally stable system.

    Notes
    -----
    The H-infinity norm is defined for stable systems.  Any pole with ``Re(p) >= 0`` (up to a
    relative 1e-12 of ``|p|``) makes the result ``(inf, nan)`` (open right half plane) or
    ``(inf, |Im p|)`` (pole on the imaginary axis), *even if the mode is uncontrollable or
    unobservable*: remove such modes first if you want the L-infinity norm of the transfer
    function.  A finite number is never returned for an unstable realisation.

    Examples
    --------
    >>> from casbeam.lti import LTISystem
    >>> wn, z = 10.0, 0.05                      # peak 1/(2 z sqrt(1 - z^2))
    >>> g = LTISystem([[0, 1], [-wn**2, -2*z*wn]], [[0], [wn**2]], [[1, 0]], [[0]])
    >>> n, w = hinfnorm(g)
    >>> round(n, 6), round(w, 4)
    (10.012523, 9.975)
    """
    g = as_lti(sys)
    tol = real_scalar("tol", tol, low=0.0, high=1e-2, low_open=True)
    dnorm = float(np.linalg.norm(g.D, 2)) if g.D.size else 0.0
    if g.nstates == 0:
        return dnorm, 0.0
    if g.ninputs == 0 or g.noutputs == 0:
        return 0.0, 0.0
    p = np.linalg.eigvals(g.A)
    onaxis_tol = 1e-12 * np.maximum(np.abs(p), 1e-300)
    if np.any(p.real > onaxis_tol):
        return float("inf"), float("nan")
    marginal = np.abs(p.real) <= onaxis_tol
    if np.any(marginal):
        return float("inf"), float(np.min(np.abs(p[marginal].imag)))

    # Initial lower bound: s = 0, s = inf, and the damped frequencies of the poles (where the
    # lightly damped resonances are, which is what makes the iteration start near the peak).
    cand = [0.0]
    cand += [abs(x.imag) for x in p if x.imag > 0]
    if not any(x.imag > 0 for x in p):
        cand.append(float(np.max(np.abs(p))))
    cand = np.unique(np.asarray(cand, dtype=float))
    vals = _sigma_max(g, cand)
    k = int(np.argmax(vals))
    gl, wpk = float(vals[k]), float(cand[k])
    if dnorm > gl:
        gl, wpk = dnorm, float("inf")
    if gl == 0.0:
        return 0.0, 0.0

    for _ in range(100):
        gam = (1.0 + 2.0 * tol) * gl
        H = _hamiltonian(g, gam)
        lam = np.linalg.eigvals(H)
        scale = 1e-8 * np.linalg.norm(H, 1)
        on_axis = np.abs(lam.real) <= _IMAG_RTOL * np.maximum(np.abs(lam), scale)
        w = np.sort(np.unique(np.abs(lam[on_axis].imag)))
        if w.size == 0:
            break
        if w.size == 1:
            mids = w
        else:
            lo, hi = w[:-1], w[1:]
            mids = np.where(lo > 0, np.sqrt(lo * np.maximum(hi, lo)), 0.5 * (lo + hi))
            mids = np.concatenate([mids, w])
        vals = _sigma_max(g, mids)
        k = int(np.argmax(vals))
        if vals[k] <= gl:
            # no evaluation beats the bound: the on-axis eigenvalues were rounding artefacts
            break
        gl, wpk = float(vals[k]), float(mids[k])
    return gl, wpk
