"""Plots of the static stage (shapes, sweeps) and helpers shared by the other stages.

Every function takes an optional matplotlib ``ax`` (created when missing) and
returns it.  Plots of later stages live next to their computations
(``casbeam.sensitivity``, ``casbeam.simulate``) and follow the same convention.
matplotlib is imported lazily, so ``import casbeam`` stays light.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ._plot import UNITS
from ._plot import axes as _axes

__all__ = ["plot_frequency_branches", "plot_shape", "plot_shapes", "plot_tip_path"]


def plot_shape(solution, ax=None, *, n_points: int = 200, show_cable: bool = True,
               label: str | None = None, **line_kw):
    """Deformed centre line of an :class:`~casbeam.ElasticaSolution` (metres, equal axes).

    The clamp (a vertical bar at the origin), the cable (dashed, the rod's colour) and its
    anchor (a black square) carry legend labels, so ``ax.legend()`` explains them.

    Parameters
    ----------
    solution : ElasticaSolution
    ax : matplotlib Axes, optional
    n_points : int
        Points along the arc length for the curve (the collocation polynomials).
    show_cable : bool
        Draw the cable from the tip to its anchor (dashed) when there is one.
    label : str, optional
    **line_kw
        Passed to ``ax.plot`` for the rod.

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> from casbeam import paper, solve_elastica, plot_shape
    >>> ax = plot_shape(solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=0.015))
    """
    ax = _axes(ax)
    st = solution.evaluate(np.linspace(0.0, solution.beam.length, n_points))
    (line,) = ax.plot(st.x, st.y, label=label, **line_kw)
    if show_cable and solution.cable is not None:
        a = solution.cable.anchor
        ax.plot([solution.tip[0], a[0]], [solution.tip[1], a[1]], ls="--", lw=0.8,
                color=line.get_color(), label="cable (dashed)")
        ax.plot(*a, ls="none", marker="s", ms=5, color="k", label="cable anchor")
    ax.plot(0, 0, ls="none", marker="|", ms=14, mew=3, color="k", label="clamp (origin)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def plot_shapes(solutions: Sequence, labels: Sequence[str] | None = None, ax=None, **kw):
    """Several static shapes on one axes (e.g. the paper's configurations 1-6).

    Parameters
    ----------
    solutions : sequence of ElasticaSolution
    labels : sequence of str, optional
        Legend entries (one per solution).
    ax : matplotlib Axes, optional
        Created when missing.
    **kw
        Passed to :func:`plot_shape`.

    Returns
    -------
    matplotlib Axes
        Shapes in metres, equal scales on x and y, the legend (shapes, clamp, anchor,
        cable) outside the axes on the right.

    Examples
    --------
    >>> from casbeam import paper, solve_elastica, plot_shapes
    >>> sols = [solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(k), tip_mass=0.015)
    ...         for k in (1, 2)]
    >>> ax = plot_shapes(sols, ["config 1", "config 2"])
    >>> ax.get_xlabel(), ax.get_aspect()
    ('x [m]', 1.0)
    >>> [t.get_text() for t in ax.get_legend().get_texts()]
    ['config 1', 'config 2', 'clamp (origin)', 'cable anchor', "cable (dashed, rod's colour)"]
    """
    from matplotlib.lines import Line2D

    ax = _axes(ax)
    labels = labels or [None] * len(solutions)
    for sol, lab in zip(solutions, labels):
        plot_shape(sol, ax, label=lab, **kw)
    # equal scales on both axes (the shapes undistorted); the box, not the limits, adapts
    ax.set_aspect("equal", adjustable="box")
    ax.grid(alpha=0.3)
    # one entry per shape, then the clamp, the anchor and the cable once each
    seen = {}
    for h, lab in zip(*ax.get_legend_handles_labels()):
        seen.setdefault(lab, h)
    if "cable (dashed)" in seen:
        seen["cable (dashed)"] = Line2D([], [], ls="--", lw=0.8, color="0.4",
                                        label="cable (dashed, rod's colour)")
    shapes = [lab for lab in labels if lab]
    order = shapes + [k for k in ("clamp (origin)", "cable anchor", "cable (dashed)")
                      if k in seen]
    if shapes:
        # outside the axes, right of them: inside it would hide a shape
        ax.legend([seen[k] for k in order], [seen[k].get_label() for k in order],
                  fontsize="small", loc="upper left", bbox_to_anchor=(1.02, 1.0),
                  borderaxespad=0.0)
    return ax


def plot_tip_path(sweep, ax=None, *, which: str = "xy", **line_kw):
    """Tip trajectory of an :class:`~casbeam.ElasticaSweep`.

    ``which="xy"`` draws the tip path in the plane; ``"tension"`` draws tip x and y
    [m] and the tip angle [rad] against the swept tension [N].

    Parameters
    ----------
    sweep : ElasticaSweep
    ax : matplotlib Axes, optional
        Created when missing.
    which : {"xy", "tension"}
    **line_kw
        Passed to ``ax.plot``.

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> import numpy as np
    >>> from casbeam import paper, solve_elastica_sweep, plot_tip_path
    >>> sw = solve_elastica_sweep(paper.TABLE1_BEAM, np.linspace(0.0, 2.0, 3),
    ...                           cable=paper.cable(1), tip_mass=0.015)
    >>> ax = plot_tip_path(sw, which="tension")
    >>> ax.get_xlabel()
    'tension [N]'
    """
    ax = _axes(ax)
    if which == "xy":
        ax.plot(sweep.tip[:, 0], sweep.tip[:, 1], marker=".", **line_kw)
        ax.set_xlabel("tip x [m]")
        ax.set_ylabel("tip y [m]")
        ax.set_aspect("equal", adjustable="datalim")
    elif which == "tension":
        ax.plot(sweep.values, sweep.tip[:, 0], label="tip x [m]", **line_kw)
        ax.plot(sweep.values, sweep.tip[:, 1], label="tip y [m]", **line_kw)
        ax.plot(sweep.values, sweep.tip_angle, label="tip angle [rad]", **line_kw)
        ax.set_xlabel(f"{sweep.parameter} [N]")
        ax.legend(fontsize="small")
    else:
        raise ValueError(f"which must be 'xy' or 'tension', got {which!r}")
    ax.grid(alpha=0.3)
    return ax


#: line colours of the branches, by plane: distinct hues within a plane (the line style,
#: solid or dashed, tells the plane), so neighbouring branches are told apart
_PLANE_COLOURS = {
    "in-plane": ("tab:blue", "tab:green", "tab:purple", "tab:cyan", "navy", "tab:olive",
                 "darkslategray", "black"),
    "out-of-plane": ("tab:orange", "tab:red", "tab:brown", "tab:pink", "darkgoldenrod",
                     "darkred", "deeppink", "magenta"),
}


def plot_frequency_branches(study, ax=None, *, values=None, branches=None, log: bool = False,
                            legend: bool = True, label_ends: bool = True):
    """Frequency branches of a 1D study, each labelled at its right end by mode and plane.

    Branch ``b`` is drawn as "mode b+1" (its number at the first point of the path): solid
    for in-plane branches, dashed for out-of-plane ones (the majority plane along the
    path), each branch in its own colour (cool hues in plane, warm hues out of plane) and
    labelled at its right end ("1 op", "2 ip", ...).  The labels sit at the height of
    their branch's end; labels of nearly equal ends are spread just enough not to overlap
    and joined to their branch by a thin line.  With the end labels, the legend only
    explains the two line styles (it would repeat the labels); without them it lists the
    modes.  It sits outside the axes so it never hides a branch.

    Parameters
    ----------
    study : StudyResult
        A 1D study (:func:`casbeam.parameter_study`, :func:`casbeam.tension_sweep`).
    ax : matplotlib Axes, optional
        Created when missing.
    values : ndarray (n, n_branches), optional
        What to draw instead of ``study.frequencies_hz`` (e.g. ``study.dfdp["tension"]``);
        the y label is then left to the caller.
    branches : sequence of int, optional
        Branches to draw (default all).
    log : bool
        Logarithmic frequency axis.
    legend, label_ends : bool
        Draw the legend / the labels at the right ends of the branches.

    Returns
    -------
    matplotlib Axes
        x: the swept parameter [its SI unit], y: frequency [Hz].

    Examples
    --------
    >>> import numpy as np, casbeam
    >>> st = casbeam.tension_sweep(casbeam.paper.TABLE1_BEAM, np.linspace(0.0, 2.0, 3),
    ...                            cable=casbeam.paper.cable(2), tip_mass=0.015, n_modes=4)
    >>> ax = casbeam.plot_frequency_branches(st)
    >>> [t.get_text() for t in ax.get_legend().get_texts()]
    ['in-plane (ip)', 'out-of-plane (op)']
    >>> [t.get_text() for t in ax.texts]                   # at the branches' right ends
    ['1 op', '2 ip', '3 op', '4 ip']
    >>> ax.get_ylabel()
    'frequency [Hz]'
    """
    from matplotlib.lines import Line2D

    vals = np.asarray(study.values)
    if vals.ndim != 1:
        raise ValueError("plot_frequency_branches needs a 1D study (for a StudyMap plot "
                         "its arrays or its path)")
    y = np.asarray(study.frequencies_hz if values is None else values, dtype=float)
    if y.shape != np.shape(study.frequencies_hz):
        raise ValueError(f"values must have shape {np.shape(study.frequencies_hz)}, "
                         f"got {y.shape}")
    nb = y.shape[1]
    idx = list(range(nb)) if branches is None else [int(b) for b in branches]
    for b in idx:
        if not 0 <= b < nb:
            raise ValueError(f"branches must lie in [0, {nb - 1}], got {b}")
    ax = _axes(ax)
    planes = np.asarray(study.branch_planes)
    count = {"in-plane": 0, "out-of-plane": 0}
    ends = []
    for b in idx:
        pl = str(planes[b])
        pl = pl if pl in count else "in-plane"
        colours = _PLANE_COLOURS[pl]
        colour = colours[count[pl] % len(colours)]
        count[pl] += 1
        ls = "-" if pl == "in-plane" else "--"
        ax.plot(vals, y[:, b], color=colour, ls=ls, lw=1.6, label=f"mode {b + 1} ({pl})")
        ends.append((b, pl, colour))
    name = study.parameter if isinstance(study.parameter, str) else "parameter"
    ax.set_xlabel(f"{name} [{UNITS.get(name, '-')}]")
    if values is None:
        ax.set_ylabel("frequency [Hz]")
    if log:
        ax.set_yscale("log")
    ax.grid(alpha=0.3)
    right = 1.0
    if label_ends and ends:
        right = _end_labels(ax, vals[-1], [(f"{b + 1} {'ip' if pl == 'in-plane' else 'op'}",
                                            y[-1, b], c) for b, pl, c in ends])
    if legend:
        if label_ends:
            handles = [Line2D([], [], color="0.3", ls=ls, lw=1.6, label=lab)
                       for ls, lab in (("-", "in-plane (ip)"), ("--", "out-of-plane (op)"))
                       if any(pl == ("in-plane" if ls == "-" else "out-of-plane")
                              for _b, pl, _c in ends)]
            ax.legend(handles=handles, fontsize="x-small", loc="upper left",
                      bbox_to_anchor=(right + 0.02, 1.0), borderaxespad=0.0,
                      title="line style: plane", title_fontsize="x-small")
        else:
            ax.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.02, 1.0),
                      borderaxespad=0.0, title="solid: in-plane, dashed: out-of-plane",
                      title_fontsize="x-small")
    return ax


def _end_labels(ax, x_end, labels, fontsize="x-small") -> float:
    """Labels just right of the axes at the curves' ends; returns their right edge.

    Each label is placed at the height of its curve's end, in data coordinates, so it
    stays aligned when the axes are resized or laid out again.  Labels of nearly equal end
    values (degenerate in- and out-of-plane pairs) would print on top of each other; they
    are spread vertically by one text height (measured from the font) and joined to their
    curve by a thin line.
    """
    from matplotlib.font_manager import FontProperties
    from matplotlib.transforms import blended_transform_factory

    ax.autoscale_view()  # matplotlib updates limits lazily; the transform needs the final ones
    to_axes = ax.transAxes.inverted()
    size_px = FontProperties(size=fontsize).get_size_in_points() * ax.figure.dpi / 72.0
    gap = 1.3 * size_px / max(ax.bbox.height, 1.0)  # one label height, in axes fraction
    pts = []
    for text, y_end, colour in labels:
        if not np.isfinite(y_end):
            continue
        fy = to_axes.transform(ax.transData.transform((x_end, y_end)))[1]
        pts.append([fy, fy, text, colour, y_end])
    pts.sort(key=lambda p: p[0])
    for k in range(1, len(pts)):  # push up from the bottom ...
        pts[k][1] = max(pts[k][1], pts[k - 1][1] + gap)
    shift = pts[-1][1] - 1.0 if pts and pts[-1][1] > 1.0 else 0.0
    for p in pts:  # ... and back down if the stack ran over the top
        p[1] -= shift
    for k in range(len(pts) - 2, -1, -1):
        pts[k][1] = min(pts[k][1], pts[k + 1][1] - gap)
    label_tf = blended_transform_factory(ax.transAxes, ax.transData)
    to_data = ax.transData.inverted()
    right = 1.0
    renderer = ax.figure.canvas.get_renderer() if hasattr(ax.figure.canvas, "get_renderer") \
        else None
    for fy, ly, text, colour, y_end in pts:
        # the label's height as a data value (its own curve's end when it was not moved)
        y_text = y_end if ly == fy else to_data.transform(ax.transAxes.transform((0.0, ly)))[1]
        ann = ax.annotate(text, xy=(x_end, y_end), xycoords="data", xytext=(1.015, y_text),
                          textcoords=label_tf, va="center", fontsize=fontsize, color=colour,
                          annotation_clip=False,
                          arrowprops=dict(arrowstyle="-", lw=0.4, color=colour, shrinkA=0,
                                          shrinkB=0))
        if renderer is not None:
            bb = ann.get_window_extent(renderer)
            right = max(right, to_axes.transform((bb.x1, bb.y1))[0])
    return right
