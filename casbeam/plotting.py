"""Plots of the static stage (shapes, sweeps) and helpers shared by the other stages.

Every function takes an optional matplotlib ``ax`` (created when missing) and
returns it.  Plots of later stages live next to their computations
(``casbeam.sensitivity``, ``casbeam.simulate``) and follow the same convention.
matplotlib is imported lazily, so ``import casbeam`` stays light.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ._plot import axes as _axes

__all__ = ["plot_shape", "plot_shapes", "plot_tip_path"]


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
