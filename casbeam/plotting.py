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
                color=line.get_color())
        ax.plot(*a, marker="s", ms=4, color="k")
    ax.plot(0, 0, marker="|", ms=14, mew=3, color="k")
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
        Shapes in metres, equal axes.

    Examples
    --------
    >>> from casbeam import paper, solve_elastica, plot_shapes
    >>> sols = [solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(k), tip_mass=0.015)
    ...         for k in (1, 2)]
    >>> ax = plot_shapes(sols, ["config 1", "config 2"])
    >>> ax.get_xlabel()
    'x [m]'
    """
    ax = _axes(ax)
    labels = labels or [None] * len(solutions)
    for sol, lab in zip(solutions, labels):
        plot_shape(sol, ax, label=lab, **kw)
    if any(labels):
        ax.legend(fontsize="small")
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


def plot_frequency_branches(study, ax=None, *, values=None, branches=None, log: bool = False,
                            legend: bool = True, label_ends: bool = True):
    """Frequency branches of a 1D study with a legend by mode and plane, and mode labels.

    Branch ``b`` is drawn as "mode b+1" (its number at the first point of the path): solid
    blue shades for in-plane branches, dashed orange shades for out-of-plane ones (the
    majority plane along the path), each labelled at its right end ("1 op", "2 ip", ...).
    The legend sits outside the axes so it never hides a branch.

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
    >>> [t.get_text() for t in ax.get_legend().get_texts()][:2]
    ['mode 1 (out-of-plane)', 'mode 2 (in-plane)']
    >>> ax.get_ylabel()
    'frequency [Hz]'
    """
    import matplotlib as mpl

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
    n_ip = max(1, int(np.sum(planes[idx] == "in-plane")))
    n_op = max(1, len(idx) - n_ip)
    cmaps = {"in-plane": mpl.colormaps["Blues"], "out-of-plane": mpl.colormaps["Oranges"]}
    count = {"in-plane": 0, "out-of-plane": 0}
    ends = []
    for b in idx:
        pl = planes[b]
        k, n = count[pl], (n_ip if pl == "in-plane" else n_op)
        count[pl] += 1
        colour = cmaps[pl](0.45 + 0.5 * (k / max(1, n - 1)))  # light to dark, never white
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
    if label_ends and ends:
        _end_labels(ax, vals[-1], [(f"{b + 1} {'ip' if pl == 'in-plane' else 'op'}", y[-1, b], c)
                                    for b, pl, c in ends])
    if legend:
        ax.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.09, 1.0),
                  title="solid: in-plane, dashed: out-of-plane", title_fontsize="x-small")
    return ax


def _end_labels(ax, x_end, labels, gap: float = 0.045):
    """Labels just right of the axes at the curves' ends, pushed apart to ``gap`` (axes units).

    Labels of nearly equal end values (degenerate in- and out-of-plane pairs) would print on
    top of each other; they are spread vertically and joined to their curve by a thin line.
    """
    ax.autoscale_view()  # matplotlib updates limits lazily; the transform needs the final ones
    to_axes = ax.transAxes.inverted()
    pts = []
    for text, y_end, colour in labels:
        if not np.isfinite(y_end):
            continue
        fy = to_axes.transform(ax.transData.transform((x_end, y_end)))[1]
        pts.append([fy, fy, text, colour, y_end])
    pts.sort(key=lambda p: p[0])
    for k in range(1, len(pts)):  # push up from the bottom ...
        pts[k][1] = max(pts[k][1], pts[k - 1][1] + gap)
    top = 1.0 if not pts else max(1.0, pts[-1][1])
    shift = top - 1.0 if pts and pts[-1][1] > 1.0 else 0.0
    for p in pts:  # ... and back down if the stack ran over the top
        p[1] -= shift
    for k in range(len(pts) - 2, -1, -1):
        pts[k][1] = min(pts[k][1], pts[k + 1][1] - gap)
    for _fy, ly, text, colour, y_end in pts:
        ax.annotate(text, xy=(x_end, y_end), xycoords="data", xytext=(1.015, ly),
                    textcoords="axes fraction", va="center", fontsize="x-small", color=colour,
                    annotation_clip=False,
                    arrowprops=dict(arrowstyle="-", lw=0.4, color=colour, shrinkA=0, shrinkB=0))
