"""Measurement error of a frequency table: the peak-picking resolution from repeated values.

Private helper of :mod:`casbeam.sensitivity.crossval`.  Table 3 of the paper repeats
values exactly across configurations (2.81 twice and 3.28 twice in row 1, 41.38 in row 5,
61.34 in row 6): with two decimals and spreads of 1-20 Hz per row, exact ties are unlikely
unless the peaks were read on a grid (a spectral line spacing, or a cursor step).  If the
true frequencies of one row spread over a range ``R`` and are rounded to a grid of step
``D``, two of them land on the same grid value with probability ``~ D / R`` (``R`` from the
sample range of the ``n`` values, ``ptp (n + 1) / (n - 1)``: unbiased for uniform spreads).  The ties of
all rows then give a (composite) likelihood for ``D``: ``sum_r t_r ln p_r + (P_r - t_r)
ln (1 - p_r)`` with ``P_r`` pairs and ``t_r`` ties in row ``r``.  Its maximum and the 95 %
profile interval (likelihood ratio 3.84) estimate the resolution; the rounding error is then
uniform, of standard deviation ``D / sqrt(12)``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["tie_resolution"]


def _row_stats(table, tie_hz):
    rows = []
    for row in np.asarray(table, float):
        v = row[np.isfinite(row)]
        if v.size < 2 or np.ptp(v) <= 0:
            continue
        d = np.abs(v[:, None] - v[None, :])[np.triu_indices(v.size, 1)]
        # the sample range of n uniform values is (n - 1) / (n + 1) of the true one on average
        rows.append((d.size, int(np.sum(d < tie_hz)), float(np.ptp(v)) * (v.size + 1) / (v.size - 1)))
    return rows


def _loglik(steps, rows):
    """Composite log-likelihood of the ties for every candidate step (vectorised)."""
    P, t, R = (np.array(c, float) for c in zip(*rows))
    p = np.minimum(np.asarray(steps, float)[:, None] / R[None, :], 1.0 - 1e-12)
    return np.sum(t * np.log(p) + (P - t) * np.log1p(-p), axis=1)


def tie_resolution(table, *, tie_hz: float = 0.005, grid=None) -> dict:
    """Peak-picking resolution [Hz] estimated from the exact repeats within each table row.

    Parameters
    ----------
    table : array_like (modes, configurations)
        Measured frequencies [Hz], NaN = not measured (rows = the same mode family).
    tie_hz : float
        Two values closer than this are a tie [Hz] (half the last printed digit).
    grid : array_like, optional
        Candidate steps [Hz] (default 1e-3 .. 5 Hz, log-spaced, 4000 points).

    Returns
    -------
    dict
        ``resolution_hz`` (maximum likelihood), ``interval_95`` (profile), ``ties``,
        ``pairs``, ``sigma_hz`` (``D / sqrt(12)``).

    Examples
    --------
    >>> from casbeam import paper
    >>> from casbeam.sensitivity._noise import tie_resolution
    >>> r = tie_resolution(paper.TABLE3)
    >>> r["ties"], r["pairs"], round(r["resolution_hz"], 3)       # 4 ties in 106 pairs, [Hz]
    (4, 106, 0.163)
    """
    if not tie_hz > 0:
        raise ValueError(f"tie_hz must be > 0 [Hz], got {tie_hz!r}")
    rows = _row_stats(table, tie_hz)
    if not rows:
        raise ValueError("table has no row with two or more distinct measured values")
    g = np.geomspace(1e-3, 5.0, 4000) if grid is None else np.asarray(grid, float)
    ll = _loglik(g, rows)
    best = int(np.argmax(ll))
    inside = g[2.0 * (ll[best] - ll) <= 3.84]
    step = float(g[best])
    return {"resolution_hz": step, "interval_95": (float(inside.min()), float(inside.max())),
            "ties": int(sum(t for _, t, _ in rows)), "pairs": int(sum(p for p, _, _ in rows)),
            "sigma_hz": step / np.sqrt(12.0)}
