"""Figures of a design (the paper's Figures 9-12) and of a robustness sweep.

Each function takes ``ax=None`` (new figure) and returns the axes.  Every figure has a
title that says which transfer or test it shows and for which configuration, every axis a
label with its unit, and legends, notes and zoom insets are placed where they cover no
plotted line (the free space is searched on the axes; when there is none, the y range is
extended upwards to make some).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .. import _threads
from .._plot import axes as _axes
from ._linalg import _freq_eig
from .plant import BeamPlant
from .simulation import _TIP, closed_loop

if TYPE_CHECKING:  # annotations only
    from .paper_case import DesignCaseResult
    from .robustness import RobustnessResult

__all__ = [
    "plot_impulse",
    "plot_random",
    "plot_robustness",
    "plot_singular_values",
    "plot_weights",
]


# ------------------------------------------------------------------ placement in free space
#: cells per axes side of the occupancy grid used to find free space for legends and notes
_GRID = 120


def _renderer(fig):
    get = getattr(fig.canvas, "get_renderer", None)
    return get() if get is not None else fig._get_renderer()


def _box_in_axes(ax, bbox):
    """A display-space Bbox as (x0, y0, x1, y1) in ``ax``'s axes fraction."""
    (x0, y0), (x1, y1) = ax.transAxes.inverted().transform([[bbox.x0, bbox.y0],
                                                            [bbox.x1, bbox.y1]])
    return x0, y0, x1, y1


def _mark_path(occ, p):
    """Mark the grid cells a polyline (axes fraction, NaN breaks it) passes through."""
    n = occ.shape[0]
    ok = np.isfinite(p).all(axis=1)
    seg = ok[:-1] & ok[1:]
    a, b = p[:-1][seg], p[1:][seg]
    pts = [p[ok]]
    if len(a):  # sample the segments densely enough that no cell they cross is missed
        k = np.clip(np.ceil(np.max(np.abs(b - a), axis=1) * n * 2).astype(int), 1, 4 * n)
        i = np.repeat(np.arange(len(a)), k)
        t = (np.arange(k.sum()) - np.repeat(np.cumsum(k) - k, k)) / np.repeat(k, k)
        pts.append(a[i] + t[:, None] * (b[i] - a[i]))
    q = np.concatenate(pts)
    q = q[(q >= 0.0).all(axis=1) & (q < 1.0).all(axis=1)]
    ij = (q * n).astype(int)
    occ[ij[:, 1], ij[:, 0]] = True


def _occupancy(ax, axes, pad: int = 2):
    """Boolean grid [row = y, col = x] of the cells of ``ax`` covered by lines of ``axes``."""
    occ = np.zeros((_GRID, _GRID), bool)
    inv = ax.transAxes.inverted()
    for a in axes:
        a.autoscale_view()
        for ln in a.get_lines():
            if ln.get_visible():
                _mark_path(occ, inv.transform(a.transData.transform(ln.get_xydata())))
    for _ in range(pad):  # a margin of ``pad`` cells around every line (line width, markers)
        grown = occ.copy()
        grown[1:] |= occ[:-1]
        grown[:-1] |= occ[1:]
        grown[:, 1:] |= occ[:, :-1]
        grown[:, :-1] |= occ[:, 1:]
        occ = grown
    return occ


def _free_spot(occ, w, h, prefer, margin: float = 0.015, least: bool = False):
    """Lower-left corner (axes fraction) of a free w x h box nearest to ``prefer``, or None.

    ``least=True``: the box covering the fewest occupied cells when none is free.
    """
    n = occ.shape[0]
    wc, hc, m = int(np.ceil(w * n)), int(np.ceil(h * n)), int(np.ceil(margin * n))
    if least:
        wc, hc, m = min(wc, n), min(hc, n), 0
    if wc + 2 * m > n or hc + 2 * m > n:
        return None
    S = np.zeros((n + 1, n + 1))
    S[1:, 1:] = occ.cumsum(0).cumsum(1)
    X, Y = np.meshgrid(np.arange(m, n - m - wc + 1), np.arange(m, n - m - hc + 1))
    count = S[Y + hc, X + wc] - S[Y, X + wc] - S[Y + hc, X] + S[Y, X]
    d = ((X + wc / 2) / n - prefer[0]) ** 2 + ((Y + hc / 2) / n - prefer[1]) ** 2
    if least:
        d = d + 10.0 * count  # a covered cell weighs more than any distance (at most 2)
    else:
        d[count > 0] = np.inf
    k = np.unravel_index(np.argmin(d), d.shape)
    return None if not np.isfinite(d[k]) else (X[k] / n, Y[k] / n)


def _arrange(ax, items, axes=None, headroom=(1.0, 1.3, 1.7, 2.2, 3.0)):
    """Place ``items`` where ``ax`` (and its twins ``axes``) draw no line.

    Each item is ``(measure, place, prefer[, drop])``: ``measure()`` returns the box it needs
    as (left pad, bottom pad, width, height) in axes fraction (pads: decorations left of
    and below the anchor point), ``place(x0, y0)`` puts it there and ``prefer`` is the
    (x, y) the item should be nearest to.  When the items do not all fit, the y range is
    extended upwards (linear or log) and the placement retried, so no item ever covers
    data; the last resort (axes too small) puts each item where it covers the fewest
    lines (and calls ``drop()`` of those that have one instead: they are left out).
    """
    axes = tuple(axes or (ax,))
    fig = ax.figure
    renderer = _renderer(fig)
    lims = [a.get_ylim() for a in axes]
    # the items' sizes (in axes fraction) do not depend on the data limits: measured once
    sizes = [item[0](renderer) for item in items]
    for grow in headroom:
        for a, (lo, hi) in zip(axes, lims):
            if grow != 1.0:
                if a.get_yscale() == "log":
                    a.set_ylim(lo, lo * (hi / lo) ** grow)
                else:
                    a.set_ylim(lo, lo + (hi - lo) * grow)
        occ = _occupancy(ax, axes)
        spots = []
        for (_measure, _place, prefer, *_), (left, bottom, w, h) in zip(items, sizes):
            spot = _free_spot(occ, w + left, h + bottom, prefer)
            if spot is None:
                break
            spots.append((spot[0] + left, spot[1] + bottom))
            n = _GRID
            i0, j0 = int(spot[0] * n), int(spot[1] * n)
            occ[max(j0 - 1, 0):j0 + int(np.ceil((h + bottom) * n)) + 2,
                max(i0 - 1, 0):i0 + int(np.ceil((w + left) * n)) + 2] = True
        if len(spots) == len(items):
            for (_m, place, *_), (x0, y0) in zip(items, spots):
                place(x0, y0)
            return True
    for a, (lo, hi) in zip(axes, lims):
        a.set_ylim(lo, hi)
    occ = _occupancy(ax, axes)
    for (_measure, place, prefer, *drop), (left, bottom, w, h) in zip(items, sizes):
        if drop:  # an optional item (the zoom inset): left out rather than put on data
            drop[0]()
            continue
        x0, y0 = _free_spot(occ, w + left, h + bottom, prefer, least=True) or (0.0, 0.0)
        place(x0 + left, y0 + bottom)
    return False


def _below(ax, renderer):
    """Axes-fraction y just below everything drawn under ``ax`` (tick labels, x label)."""
    fig_boxes = [a.get_tightbbox(renderer) for a in ax.figure.axes
                 if a is ax or a.bbox.bounds == ax.bbox.bounds]
    return min(_box_in_axes(ax, b)[1] for b in fig_boxes if b is not None) - 0.03


def _padded(box):
    """(0, 0, w, h) of a text box with 8 % spare: text measured at the screen's dpi is
    narrower than the same text rendered at a higher dpi (font hinting)."""
    x0, y0, x1, y1 = box
    return 0.0, 0.0, 1.08 * (x1 - x0), 1.08 * (y1 - y0)


def _legend_item(ax, handles, prefer=(1.0, 1.0), **kw):
    kw = {"fontsize": 8, "framealpha": 0.9, "borderaxespad": 0.0, **kw}
    leg = ax.legend(handles=handles, labels=[h.get_label() for h in handles], loc="lower left",
                    bbox_to_anchor=(0.0, 0.0), bbox_transform=ax.transAxes, **kw)

    def measure(renderer):
        return _padded(_box_in_axes(ax, leg.get_window_extent(renderer)))

    def place(x, y):
        leg.set_bbox_to_anchor((x, y), transform=ax.transAxes)

    return measure, place, prefer


def _text_item(ax, text, prefer=(1.0, 1.0), **kw):
    t = ax.text(0.0, 0.0, text, transform=ax.transAxes, ha="left", va="bottom", **kw)

    def measure(renderer):
        return _padded(_box_in_axes(ax, t.get_window_extent(renderer)))

    return measure, lambda x, y: t.set_position((x, y)), prefer


def _sensor_unit(plant) -> str:
    sensor = getattr(plant, "sensor", None)
    out = getattr(sensor, "output", "cable")
    if getattr(sensor, "gain", 1.0) != 1.0:
        return "sensor units/N"
    return "(m/s)/N" if "vel" in str(out) else "m/N"


def _case_label(case) -> str:
    """'config 2 (0.98 N), riccati' (or the case's name for a user's rod)."""
    cfg = int(getattr(case, "config", 0) or 0)
    name = f"config {cfg}" if cfg else str(getattr(case, "name", "case"))
    P = getattr(case, "pretension_N", None)
    tension = f" ({float(P):.3g} N)" if P is not None and np.isfinite(P) else ""
    method = getattr(case, "method", None)
    return f"{name}{tension}" + (f", {method}" if method else "")


def _directions(names) -> str:
    """('w_x', 'w_y') -> 'X and Y'."""
    d = [str(n).rsplit("_", 1)[-1].upper() for n in names]
    return " and ".join(d) if len(d) <= 2 else ", ".join(d[:-1]) + " and " + d[-1]


# ------------------------------------------------------------------ frequency responses
@_threads.limited
def plot_weights(weights, ax=None, *, plant: BeamPlant | None = None, omega=None):
    """Figure 9: |Wp| [1/m], |Wu| [1/N] and optionally the plant's |G_yu| on its own axis.

    The weights are drawn on the left axis; the plant's ``u -> sensor`` magnitude, in other
    units [m/N], on a twin axis on the right (dashed black).

    Parameters
    ----------
    weights : DesignWeights
    ax : matplotlib Axes, optional
        Created when missing.
    plant : BeamPlant, optional
        Also draw its ``|u -> sensor|`` [sensor units per N] on a right-hand axis.
    omega : array_like, optional
        Frequency grid [rad/s] (default 1 .. 1e4).

    Returns
    -------
    matplotlib Axes
        The weights' axes (the plant's twin axis is ``ax.figure.axes[-1]``).

    Examples
    --------
    >>> from casbeam import paper_weights, plot_weights
    >>> ax = plot_weights(paper_weights())
    >>> ax.get_xlabel(), ax.get_ylabel()
    ('frequency [rad/s]', 'weight |Wp| [1/m], |Wu| [1/N]')
    """
    ax = _axes(ax, figsize=(6.4, 4.0))
    w = np.logspace(0, 4, 800) if omega is None else np.asarray(omega, float)
    h = ax.loglog(w, np.abs(weights.frequency_response("perf", w)), color="tab:blue",
                  label="|Wp| (performance, on tip x, y) [1/m]")
    h += ax.loglog(w, np.abs(weights.frequency_response("control", w)), color="tab:orange",
                   label="|Wu| (control, on u) [1/N]")
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("weight |Wp| [1/m], |Wu| [1/N]")
    ax.grid(True, which="both", alpha=0.3)
    axes = [ax]
    title = "H-infinity design weights"
    if plant is not None:
        A, B, C, D = plant.abcd
        g = _freq_eig(A, B[:, -1:], C[-1:], D[-1:, -1:], w)[:, 0, 0]
        unit = _sensor_unit(plant)
        ax2 = ax.twinx()
        h += ax2.loglog(w, np.abs(g), "k--", lw=0.8, label=f"|G| plant u -> sensor [{unit}]")
        ax2.set_ylabel(f"plant |G(u -> sensor)| [{unit}]")
        axes.append(ax2)
        P = getattr(plant, "pretension", None)
        title += " and plant u -> sensor" + (f" ({float(P):.3g} N pretension)" if P else "")
    ax.set_title(title, fontsize="medium")
    _arrange(ax, [_legend_item(ax, h, prefer=(0.0, 0.0))], axes)
    return ax


@_threads.limited
def plot_singular_values(case: DesignCaseResult, ax=None, *, omega=None):
    """Figure 10: largest singular value, disturbance -> tip, open and closed loop (full order).

    The title names the transfer (tip forces -> tip displacements), the configuration, its
    pretension and the synthesis method.

    Parameters
    ----------
    case : DesignCaseResult
        From :func:`paper_design_case`.
    ax : matplotlib Axes, optional
        Created when missing.
    omega : array_like, optional
        Frequency grid [rad/s] (default 1 .. 1e4).

    Returns
    -------
    matplotlib Axes
        Singular values in m/N.

    Examples
    --------
    >>> from casbeam import paper_design_case
    >>> case = paper_design_case(method="riccati", t_impulse=1.0, random_duration=1.0)
    >>> ax = plot_singular_values(case)
    >>> ax.get_ylabel()
    'max singular value [m/N]'
    >>> print(ax.get_title())
    tip forces X and Y -> tip displacement x, y, z, full-order plant
    config 2 (0.98 N), riccati
    """
    ax = _axes(ax, figsize=(6.4, 4.0))
    w = np.logspace(0, 4, 1500) if omega is None else np.asarray(omega, float)
    plant = case.problem.plant
    handles, dist, tips = [], (), ()
    for K, lab, col in ((None, "open loop", "0.55"), (case.controller, "closed loop", "k")):
        cl = closed_loop(plant, K)
        dist = list(cl.input_names[:plant.n_disturbances])
        tips = [o for o in _TIP if o in cl.output_names]
        H = _freq_eig(*cl.subsystem(dist, tips), w)
        sv = np.linalg.svd(H, compute_uv=False)[:, 0]
        handles += ax.loglog(w, sv, color=col, lw=1.4 if K is None else 1.2, label=lab)
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("max singular value [m/N]")
    ax.set_title(f"tip forces {_directions(dist)} -> tip displacement "
                 f"{', '.join(t.rsplit('_', 1)[-1] for t in tips)}, full-order plant\n"
                 f"{_case_label(case)}", fontsize="medium")
    ax.grid(True, which="both", alpha=0.3)
    _arrange(ax, [_legend_item(ax, handles, prefer=(0.0, 0.0))])
    return ax


# ------------------------------------------------------------------ time responses
#: tip motion beyond this fraction of the rod length is outside the linear model's range
#: (small rotations: at 10 % of L the tip slope is about 0.15 rad, the rotation of the
#: deformed shape no longer negligible against the static one)
_LINEAR_RANGE = 0.1


def _component(r, component, scale):
    return (r.tip_norm if component == "norm" else r.tip[:, "xyz".index(component)]) * scale


def _zoom_item(ax, case, keys, component, scale):
    """A zoom inset on the closed loop's decay."""
    closed = case.responses.get(keys[1])
    if closed is None:
        return None
    y = _component(closed, component, scale) * 1e3
    t = closed.t
    peak = float(np.max(np.abs(y)))
    if not peak > 0.0:
        return None
    # the zoom ends when the closed loop has stayed below 2 % of its peak for good
    above = np.nonzero(np.abs(y) > 0.02 * peak)[0]
    t_end = float(t[min(above[-1] + 1, t.size - 1)]) if above.size else float(t[-1])
    t_zoom = float(min(t[-1], max(1.5 * t_end, 20 * (t[1] - t[0]))))
    box = [0.0, 0.0, 0.4, 0.42]
    state = {}

    def build(x0, y0):
        if "inset" in state:
            state["inset"].remove()
        ins = ax.inset_axes([x0, y0, box[2], box[3]])
        ins.plot(t, y, color="k", lw=1.0)
        ins.set_xlim(0.0, t_zoom)
        lo = min(0.0, float(np.min(y[t <= t_zoom])))
        ins.set_ylim(lo * 1.15, 1.15 * float(np.max(y[t <= t_zoom])))
        ins.tick_params(labelsize=6.5)
        ins.set_xlabel("time [s]", fontsize=7, labelpad=1)
        ins.set_ylabel("[mm]", fontsize=7, labelpad=1)
        ins.set_title(f"zoom on the closed loop, first {t_zoom:.2g} s", fontsize=7, pad=2)
        ins.grid(alpha=0.3)
        state["inset"] = ins
        return ins

    def measure(renderer):
        ins = build(0.5, 0.5)
        tight = _box_in_axes(ax, ins.get_tightbbox(renderer))
        x0, y0, x1, y1 = _box_in_axes(ax, ins.get_window_extent(renderer))
        return x0 - tight[0], y0 - tight[1], tight[2] - x0, tight[3] - y0

    def drop():
        if "inset" in state:
            state.pop("inset").remove()

    return measure, build, (1.0, 0.55), drop


def _plot_responses(case, ax, keys, component, scale=1.0, zoom=False, **line_kw):
    ax = _axes(ax, figsize=(6.4, 4.0))
    peak = 0.0
    handles = []
    for key, lab, col in ((keys[0], "open loop", "0.6"), (keys[1], "closed loop", "k")):
        r = case.responses.get(key)
        if r is None:
            continue
        y = _component(r, component, scale)
        peak = max(peak, float(np.max(np.abs(y))))
        handles += ax.plot(r.t, y * 1e3, color=col, label=lab, **line_kw)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"tip displacement {component} [mm]")
    L = getattr(getattr(case, "problem", None), "plant", None)
    L = getattr(L, "rod_length", None)
    items = []
    if L is not None and peak > _LINEAR_RANGE * L:
        lim = _LINEAR_RANGE * L * 1e3
        top = 1.05 * peak * 1e3
        # shade (patches, not lines) the band where the linear model does not hold
        ax.axhspan(lim, top, color="tab:red", alpha=0.12, lw=0)
        if component != "norm":
            ax.axhspan(-top, -lim, color="tab:red", alpha=0.12, lw=0)
        items.append(_text_item(ax, f"shaded: |tip| > {_LINEAR_RANGE:.0%} of L = {lim:.0f} mm,\n"
                                    "outside the linear model's range "
                                    f"(peak {peak * 1e3:.0f} mm = {peak / L:.0%} of L)",
                                fontsize=7.5, color="tab:red", prefer=(1.0, 1.0)))
    if zoom:
        z = _zoom_item(ax, case, keys, component, scale)
        if z is not None:
            items.append(z)
    items.append(_legend_item(ax, handles, prefer=(1.0, 1.0)))
    _arrange(ax, items)
    return ax


def _impulse_of(case) -> float:
    r = case.responses.get("impulse_open") or case.responses.get("impulse_closed")
    return float(r.stats.get("impulse_N_s", 1.0)) if r is not None else 1.0


def plot_impulse(case: DesignCaseResult, ax=None, *, component: str = "norm",
                 impulse: float | None = None, zoom: bool = True):
    """Figure 11: tip impulse response, open vs closed loop (``component`` x, y, z or norm).

    The title states the impulse.  Where the tip moves more than 10 % of the rod length
    the band is shaded and labelled: the linear model (small motion about the static
    shape) does not describe that motion (the paper's 1 N s on its 0.965 m rod gives
    metres in open loop).  ``impulse`` rescales the (linear) responses to a smaller,
    physical impulse.  The closed loop decays far faster than the open loop, so a zoom
    inset shows its first fraction of a second (in the free space of the plot).

    Parameters
    ----------
    case : DesignCaseResult
        From :func:`paper_design_case`.
    ax : matplotlib Axes, optional
        Created when missing.
    component : {"norm", "x", "y", "z"}
    impulse : float, optional
        Impulse [N s] to show the responses for (they scale linearly); default the one
        simulated (1 N s in :func:`paper_design_case`).
    zoom : bool
        Draw the zoom inset on the closed loop (``ax.child_axes[0]``).

    Returns
    -------
    matplotlib Axes
        Time [s] against tip displacement [mm].

    Examples
    --------
    >>> from casbeam import paper_design_case
    >>> case = paper_design_case(method="riccati", t_impulse=1.0, random_duration=1.0)
    >>> ax = plot_impulse(case, component="y")
    >>> ax.get_ylabel(), ax.get_title()
    ('tip displacement y [mm]', 'tip impulse 1 N s')
    >>> plot_impulse(case, impulse=0.01).get_title()       # 10 mN s: small motion
    'tip impulse 0.01 N s (responses scaled from 1 N s)'
    >>> ax.child_axes[0].get_ylabel()                      # the zoom inset
    '[mm]'
    """
    if component not in ("norm", "x", "y", "z"):
        raise ValueError(f"component must be 'norm', 'x', 'y' or 'z', got {component!r}")
    sim = _impulse_of(case)
    if impulse is None:
        scale, title = 1.0, f"tip impulse {sim:g} N s"
    else:
        imp = float(impulse)
        if not np.isfinite(imp) or imp <= 0:
            raise ValueError(f"impulse must be a positive impulse [N s], got {impulse!r}")
        scale, title = imp / sim, f"tip impulse {imp:g} N s (responses scaled from {sim:g} N s)"
    ax = _plot_responses(case, ax, ("impulse_open", "impulse_closed"), component, scale,
                         zoom=zoom)
    ax.set_title(title)
    return ax


def plot_random(case: DesignCaseResult, ax=None, *, component: str = "norm"):
    """Figure 12: tip response to the random X/Y forces, open (grey) vs closed loop (black).

    The title states the input: the directions of the random tip forces and their RMS.

    Parameters
    ----------
    case : DesignCaseResult
        From :func:`paper_design_case`.
    ax : matplotlib Axes, optional
        Created when missing.
    component : {"norm", "x", "y", "z"}

    Returns
    -------
    matplotlib Axes
        Time [s] against tip displacement [mm].

    Examples
    --------
    >>> from casbeam import paper_design_case
    >>> case = paper_design_case(method="riccati", t_impulse=1.0, random_duration=1.0)
    >>> ax = plot_random(case)
    >>> len(ax.lines)                              # open and closed loop
    2
    >>> ax.get_title()
    'random tip forces along X and Y, 1 N RMS each'
    """
    if component not in ("norm", "x", "y", "z"):
        raise ValueError(f"component must be 'norm', 'x', 'y' or 'z', got {component!r}")
    ax = _plot_responses(case, ax, ("random_open", "random_closed"), component, lw=0.8)
    r = case.responses.get("random_open") or case.responses.get("random_closed")
    title = "random tip forces"
    if r is not None and np.ndim(r.disturbance) == 2:
        names = case.problem.plant.input_names[:case.problem.plant.n_disturbances]
        rms = np.sqrt(np.mean(np.asarray(r.disturbance, float) ** 2, axis=0))
        live = [(n, v) for n, v in zip(names, rms) if v > 0]
        if live:
            title += f" along {_directions([n for n, _ in live])}"
            vals = [v for _, v in live]
            title += (f", {vals[0]:.3g} N RMS each" if np.ptp(vals) <= 1e-3 * max(vals)
                      else ", RMS " + " / ".join(f"{v:.3g}" for v in vals) + " N")
    ax.set_title(title)
    return ax


# ------------------------------------------------------------------ robustness sweep
def plot_robustness(result: RobustnessResult, ax=None):
    """Settling time [s] (left axis) and RMS ratio [-] (right axis) across a sweep.

    Each operating point is labelled with its static cable tension [N].  The settling
    times (circles) and RMS ratios (squares) are drawn side by side at each point, so no
    marker hides another.  Unstable operating points are kept: marked with a red cross
    in a band above the data and a red tick label (their settling time and RMS ratio are
    infinite).

    Parameters
    ----------
    result : RobustnessResult
    ax : matplotlib Axes, optional
        Created when missing; the RMS ratio goes on a twin axis sharing its x axis.

    Returns
    -------
    matplotlib Axes
        The settling-time axes (the tick labels are the operating points).

    Examples
    --------
    >>> from casbeam import paper_plant, design_controller
    >>> G = paper_plant()                          # config 2 (0.98 N), full order
    >>> prob, res = design_controller(G)           # 2 in-plane modes, Riccati
    >>> from casbeam import robustness_sweep
    >>> rs = robustness_sweep(res.controller, configs=(2, 3), t_impulse=1.0,
    ...                       random_duration=1.0)
    >>> ax = plot_robustness(rs)
    >>> [t.get_text() for t in ax.get_xticklabels()]
    ['config 2\\n0.98 N', 'config 3\\n2.02 N']
    >>> ax.get_ylabel()
    'settling time (2 %) [s]'
    """
    ax = _axes(ax, figsize=(6.4, 4.0))
    x = np.arange(len(result.labels))
    ok = np.asarray(result.stable, bool)
    ts = np.where(ok, result.settling_time_closed_s, np.nan)
    rms = np.where(ok, result.rms_ratio, np.nan)
    t_open = np.asarray(result.settling_time_open_s, float)
    c1, c2 = "tab:blue", "tab:orange"
    dx = 0.12  # settling times left of the point, RMS ratios right of it
    h = ax.plot(x - dx, t_open, "o--", color=c1, alpha=0.6, mfc="white", ms=7,
                label="settling, open loop [s]")
    h += ax.plot(x - dx, ts, "o-", color=c1, ms=5, label="settling, closed loop [s]")
    ax.set_ylabel("settling time (2 %) [s]", color=c1)
    finite = np.concatenate([t_open[np.isfinite(t_open)], ts[np.isfinite(ts)], [1e-3]])
    top = float(np.max(finite))
    ax.set_ylim(0.0, 1.3 * top)
    ax2 = ax.twinx()
    h += ax2.plot(x + dx, rms, "s-", color=c2, ms=5, label="RMS ratio closed/open [-]")
    ax2.set_ylabel("RMS ratio closed/open [-]", color=c2)
    ax2.set_ylim(0.0, max(1.0, float(np.nanmax(rms)) * 1.1) if ok.any() else 1.0)
    if (~ok).any():
        # in the band above every settling time: a cross never sits on another marker
        h += ax.plot(x[~ok], np.full((~ok).sum(), 1.15 * top), "x", color="tab:red", ms=9,
                     mew=2, label="unstable (closed loop)")
    tension = np.asarray(result.tensions_N, float)
    tick_kw = {"rotation": 30, "fontsize": 8} if len(x) > 8 else {}
    ax.set_xticks(x, [f"{lab}\n{P:.3g} N" if np.isfinite(P) else str(lab)
                      for lab, P in zip(result.labels, tension)], **tick_kw)
    ax.set_xlim(-0.5, len(x) - 0.5)
    ax.set_xlabel("operating point and static cable tension [N]")
    for lab, s in zip(ax.get_xticklabels(), ok):
        if not s:
            lab.set_color("tab:red")
    ax.set_title("one controller across operating points (full-order plant)",
                 fontsize="medium")
    ax.grid(True, alpha=0.3)
    # below the axes and their labels: inside, it would hide markers
    renderer = _renderer(ax.figure)
    ax.legend(handles=h, labels=[k.get_label() for k in h], fontsize=8,
                    loc="upper center", bbox_to_anchor=(0.5, _below(ax, renderer)), ncol=2,
                    frameon=False, borderaxespad=0.0)
    return ax
