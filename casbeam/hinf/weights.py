"""Frequency weights for H-infinity loop shaping (first- and higher-order, MATLAB-makeweight-like)."""

from __future__ import annotations

import math

from .._validate import positive
from ..lti import LTISystem, series

__all__ = ["highpass_weight", "lowpass_weight", "makeweight", "performance_weight"]


def _order(order) -> int:
    if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order <= 10:
        raise ValueError(f"order must be an int in [1, 10], got {order!r}")
    return order


def _crossover(crossover) -> tuple[float, float]:
    """``(w_c, mag)`` from a frequency [rad/s] or a ``(frequency, magnitude)`` pair."""
    if isinstance(crossover, (tuple, list)):
        if len(crossover) != 2:
            raise ValueError(f"crossover must be a frequency or (frequency, magnitude), got {crossover!r}")
        return (positive("crossover frequency", crossover[0]),
                positive("crossover magnitude", crossover[1]))
    return positive("crossover", crossover), 1.0


def _chain(section: LTISystem, order: int) -> LTISystem:
    out = section
    for _ in range(order - 1):
        out = series(out, section)
    return out


def makeweight(dc_gain: float, crossover, hf_gain: float, order: int = 1) -> LTISystem:
    """Weight ``W(s)`` with given DC gain, crossover and high-frequency gain.

    ``W(s) = ((h s + d a) / (s + a))^N`` with ``d = dc_gain^(1/N)``, ``h = hf_gain^(1/N)``
    and ``a = w_c sqrt((m^2 - h^2) / (d^2 - m^2))``, ``m = mag^(1/N)``, so that
    ``W(0) = dc_gain``, ``W(inf) = hf_gain`` and ``|W(j w_c)| = mag`` exactly (N identical
    first-order sections; monotone magnitude).

    Parameters
    ----------
    dc_gain, hf_gain : float
        Positive gains at s = 0 and s -> inf (absolute, not dB).
    crossover : float or (float, float)
        ``w_c`` in rad/s where ``|W| = 1``, or ``(w_c, mag)``.
    order : int
        Number of sections N (1..10).

    Raises
    ------
    ValueError
        Non-positive values, or ``mag`` not strictly between ``dc_gain`` and ``hf_gain``
        (as in MATLAB, the weight must pass through the crossover magnitude monotonically).

    Examples
    --------
    >>> W = makeweight(100.0, 10.0, 0.1)          # low-pass, |W(j 10)| = 1
    >>> from casbeam.lti import freqresp
    >>> round(float(abs(freqresp(W, [10.0])[0, 0, 0])), 12)
    1.0
    """
    d = positive("dc_gain", dc_gain)
    h = positive("hf_gain", hf_gain)
    wc, mag = _crossover(crossover)
    N = _order(order)
    if not (d > mag > h or d < mag < h):
        raise ValueError(f"crossover magnitude {mag!r} must lie strictly between dc_gain = {d!r} "
                         f"and hf_gain = {h!r}")
    dn, hn, mn = d ** (1.0 / N), h ** (1.0 / N), mag ** (1.0 / N)
    a = wc * math.sqrt((mn**2 - hn**2) / (dn**2 - mn**2))
    # (h s + d a)/(s + a) = h + a (d - h)/(s + a)
    section = LTISystem([[-a]], [[1.0]], [[a * (dn - hn)]], [[hn]])
    return _chain(section, N)


def lowpass_weight(dc_gain: float, crossover, hf_gain: float, order: int = 1) -> LTISystem:
    """Low-pass weight (``dc_gain > hf_gain``), e.g. a performance weight Wp or disturbance Wd.

    See :func:`makeweight` for the formula; raises ValueError if ``dc_gain <= hf_gain``.

    Examples
    --------
    >>> from casbeam import lowpass_weight
    >>> from casbeam.lti import dcgain
    >>> W = lowpass_weight(100.0, 10.0, 0.1)    # |W(j 10 rad/s)| = 1
    >>> float(dcgain(W)[0, 0]), float(W.D[0, 0])
    (100.0, 0.1)
    """
    # every argument is checked on its own first, so the error names the bad one
    _crossover(crossover)
    _order(order)
    if positive("dc_gain", dc_gain) <= positive("hf_gain", hf_gain):
        raise ValueError(f"a low-pass weight needs dc_gain > hf_gain, got {dc_gain!r} <= {hf_gain!r}")
    return makeweight(dc_gain, crossover, hf_gain, order)


def highpass_weight(dc_gain: float, crossover, hf_gain: float, order: int = 1) -> LTISystem:
    """High-pass weight (``dc_gain < hf_gain``), e.g. a control-effort weight Wu.

    See :func:`makeweight`; raises ValueError if ``dc_gain >= hf_gain``.

    Examples
    --------
    >>> from casbeam import highpass_weight
    >>> from casbeam.lti import dcgain
    >>> W = highpass_weight(0.1, 100.0, 10.0)    # |W(j 100 rad/s)| = 1
    >>> round(float(dcgain(W)[0, 0]), 12), float(W.D[0, 0])
    (0.1, 10.0)
    """
    # every argument is checked on its own first, so the error names the bad one
    _crossover(crossover)
    _order(order)
    if positive("dc_gain", dc_gain) >= positive("hf_gain", hf_gain):
        raise ValueError(f"a high-pass weight needs dc_gain < hf_gain, got {dc_gain!r} >= {hf_gain!r}")
    return makeweight(dc_gain, crossover, hf_gain, order)


def performance_weight(M: float, wb: float, A: float, order: int = 1) -> LTISystem:
    """Skogestad-Postlethwaite sensitivity weight ``((s / M^(1/n) + wb) / (s + wb A^(1/n)))^n``.

    Parameters
    ----------
    M : float
        High-frequency bound on |S| (peak sensitivity), ``|Wp(inf)| = 1 / M``.
    wb : float
        Bandwidth in rad/s (``|Wp(j wb)| ~ 1``).
    A : float
        Low-frequency bound on |S| (``|Wp(0)| = 1 / A``); ``A < 1 < M`` for a low-pass weight.
    order : int
        n (S&P eq. 2.105 for n = 1; eq. 2.106 for higher orders).

    Examples
    --------
    >>> W = performance_weight(1.5, 10.0, 1e-4)   # S&P Example 2.11
    >>> round(float(W.D[0, 0]), 6)
    0.666667
    """
    M = positive("M", M)
    wb = positive("wb", wb)
    A = positive("A", A)
    N = _order(order)
    Mn, An = M ** (1.0 / N), A ** (1.0 / N)
    c = wb * An
    # (s / Mn + wb) / (s + c) = 1/Mn + (wb - c/Mn) / (s + c)
    section = LTISystem([[-c]], [[1.0]], [[wb - c / Mn]], [[1.0 / Mn]])
    return _chain(section, N)
