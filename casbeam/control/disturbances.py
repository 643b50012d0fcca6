"""Tip disturbances: impulses, sampled force series and reproducible band-limited noise."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from .._display import SummaryMixin
from ._linalg import _count, _uniform_time

__all__ = [
    "Disturbance",
    "band_limited_noise",
    "impulse_disturbance",
    "random_disturbance",
    "series_disturbance",
]


@dataclass(frozen=True, eq=False, repr=False)
class Disturbance(SummaryMixin):
    """A tip disturbance: an impulse, or a sampled force time series.

    Attributes
    ----------
    kind : {"impulse", "series"}
    direction : str or None
        For an impulse: ``"x"``, ``"y"`` or ``"z"`` (global axis of the tip force).
    magnitude : float
        Impulse [N s] (the tip receives a velocity jump of magnitude / mass).
    t, values : ndarray or None
        For a series: uniform sample times [s] (N,) and forces [N] (N, k),
        held constant over each sample (zero-order hold).
    directions : tuple of str
        Which plant disturbance inputs the series columns drive (``"x"``...).

    Examples
    --------
    Build one with :func:`impulse_disturbance`, :func:`random_disturbance` or
    :func:`series_disturbance`:

    >>> from casbeam import impulse_disturbance
    >>> d = impulse_disturbance("y", magnitude=0.5)       # 0.5 N s along global Y
    >>> d.kind, d.direction, d.magnitude
    ('impulse', 'y', 0.5)
    """

    kind: str
    direction: str | None = None
    magnitude: float = 1.0
    t: np.ndarray | None = None
    values: np.ndarray | None = None
    directions: tuple = ()

    def _summary(self):
        if self.kind == "impulse":
            return [("kind", "impulse"), ("direction", self.direction),
                    ("magnitude [N s]", self.magnitude)]
        return [("kind", "series"), ("directions", self.directions),
                ("t_end [s]", float(self.t[-1])),
                ("RMS [N]", np.sqrt(np.mean(self.values**2, axis=0)))]


def impulse_disturbance(direction: str = "y", magnitude: float = 1.0) -> Disturbance:
    """Impulsive tip force along a global axis, magnitude [N s].

    Examples
    --------
    >>> impulse_disturbance("y").direction
    'y'
    """
    if direction not in ("x", "y", "z"):
        raise ValueError(f"direction must be 'x', 'y' or 'z', got {direction!r}")
    mag = _v.real_scalar("magnitude", magnitude)
    return Disturbance("impulse", direction=direction, magnitude=mag)


def series_disturbance(t, values, directions: Sequence[str] = ("x", "y")) -> Disturbance:
    """User-supplied tip force time series (zero-order hold between samples).

    Parameters
    ----------
    t : array_like (N,)
        Uniform sample times [s], strictly increasing.
    values : array_like (N,) or (N, k)
        Forces [N]; column ``i`` acts along ``directions[i]``.

    Examples
    --------
    >>> import numpy as np
    >>> from casbeam import series_disturbance
    >>> d = series_disturbance(np.linspace(0.0, 1.0, 11), np.zeros((11, 2)))    # forces [N]
    >>> d.kind, d.directions
    ('series', ('x', 'y'))
    """
    t = _uniform_time("t", t)
    vals = _v.finite_array("values", values)
    vals = vals.reshape(-1, 1) if vals.ndim == 1 else vals
    dirs = tuple(directions)
    if vals.shape != (t.size, len(dirs)):
        raise ValueError(f"values must have shape ({t.size}, {len(dirs)}) for t of length "
                         f"{t.size} and directions {dirs}, got {vals.shape}")
    for d in dirs:
        if d not in ("x", "y", "z"):
            raise ValueError(f"directions must be among 'x', 'y', 'z', got {d!r}")
    return Disturbance("series", t=t, values=vals, directions=dirs)


def band_limited_noise(n_samples: int, dt: float, *, n_channels: int = 1, rms: float = 1.0,
                       bandwidth: float = 50.0, seed: int | None = 0, order: int = 4
                       ) -> np.ndarray:
    """Reproducible band-limited Gaussian noise with an exact RMS per channel.

    White Gaussian samples (``numpy.random.default_rng(seed)``) are filtered by
    a Butterworth low-pass of the given order and cut-off, run forwards and
    backwards (zero phase, no start-up transient in the kept window), and each
    channel is rescaled so that its RMS over the window equals ``rms``.

    Parameters
    ----------
    n_samples : int
        Number of samples, >= 16.
    dt : float
        Sample time [s], > 0.
    n_channels : int
        Independent channels (e.g. 2 for simultaneous X and Y forces).
    rms : float
        RMS of each channel [N], >= 0.
    bandwidth : float
        Cut-off frequency [Hz], in (0, Nyquist = 1 / (2 dt)).
    seed : int or None
        Same seed -> same signal.

    Returns
    -------
    ndarray (n_samples, n_channels)

    Examples
    --------
    >>> w = band_limited_noise(2000, 1e-3, n_channels=2, rms=1.0, seed=3)
    >>> np.allclose(np.sqrt(np.mean(w**2, axis=0)), 1.0)
    True
    """
    n = _count("n_samples", n_samples, 16)
    dt = _v.positive("dt", dt)
    k = _count("n_channels", n_channels, 1)
    order = _count("order", order, 1)
    rms = _v.nonnegative("rms", rms)
    nyq = 0.5 / dt
    bw = _v.real_scalar("bandwidth", bandwidth, low=0.0, high=nyq, low_open=True, high_open=True)
    rng = np.random.default_rng(seed)
    white = rng.standard_normal((n, k))
    from scipy import signal as _sig  # lazily: scipy.signal costs ~0.6 s to import

    sos = _sig.butter(int(order), bw / nyq, output="sos")
    col = _sig.sosfiltfilt(sos, white, axis=0)
    now = np.sqrt(np.mean(col**2, axis=0))
    return col * (rms / now)


def random_disturbance(duration: float, dt: float, *, rms: float = 1.0,
                       directions: Sequence[str] = ("x", "y"), bandwidth: float = 50.0,
                       seed: int | None = 0) -> Disturbance:
    """Simultaneous band-limited random tip forces (paper, Figure 12: 1 N RMS in X and Y).

    Each direction gets an independent channel of :func:`band_limited_noise`
    with the given RMS [N] over ``[0, duration]``; same seed, same forces.

    Examples
    --------
    >>> from casbeam import random_disturbance
    >>> d = random_disturbance(1.0, 1e-3, rms=0.5, seed=1)    # 1 s at 1 kHz, 0.5 N RMS
    >>> d.values.shape
    (1001, 2)
    """
    duration = _v.positive("duration", duration)
    dt = _v.positive("dt", dt)
    n = round(duration / dt) + 1
    t = np.arange(n) * dt
    vals = band_limited_noise(n, dt, n_channels=len(tuple(directions)), rms=rms,
                              bandwidth=bandwidth, seed=seed)
    return series_disturbance(t, vals, directions)

