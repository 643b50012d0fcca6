"""Figures of a design (the paper's Figures 9-12) and of a robustness sweep.

Each function takes ``ax=None`` (new figure) and returns the axes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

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


def plot_weights(weights, ax=None, *, plant: BeamPlant | None = None, omega=None):
    """Figure 9: |Wp|, |Wu| (and optionally the plant's |G_yu|) versus frequency.

    Parameters
    ----------
    weights : DesignWeights
    ax : matplotlib Axes, optional
        Created when missing.
    plant : BeamPlant, optional
        Also draw its ``|u -> sensor|`` [sensor units per N].
    omega : array_like, optional
        Frequency grid [rad/s] (default 1 .. 1e4).

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> from casbeam import paper_weights, plot_weights
    >>> ax = plot_weights(paper_weights())
    >>> ax.get_xlabel()
    'frequency [rad/s]'
    """
    ax = _axes(ax, figsize=(6.4, 4.0))
    w = np.logspace(0, 4, 800) if omega is None else np.asarray(omega, float)
    ax.loglog(w, np.abs(weights.frequency_response("perf", w)), label="Wp (performance)")
    ax.loglog(w, np.abs(weights.frequency_response("control", w)), label="Wu (control)")
    if plant is not None:
        A, B, C, D = plant.abcd
        g = _freq_eig(A, B[:, -1:], C[-1:], D[-1:, -1:], w)[:, 0, 0]
        ax.loglog(w, np.abs(g), "k--", lw=0.8, label="plant u -> sensor")
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("magnitude")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_singular_values(case: DesignCaseResult, ax=None, *, omega=None):
    """Figure 10: largest singular value, disturbance -> tip, open and closed loop (full order).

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
    """
    ax = _axes(ax, figsize=(6.4, 4.0))
    w = np.logspace(0, 4, 1500) if omega is None else np.asarray(omega, float)
    plant = case.problem.plant
    for K, lab, sty in ((None, "open loop", "-"), (case.controller, "closed loop", "-")):
        cl = closed_loop(plant, K)
        dist = list(cl.input_names[:plant.n_disturbances])
        tips = [o for o in _TIP if o in cl.output_names]
        H = _freq_eig(*cl.subsystem(dist, tips), w)
        sv = np.linalg.svd(H, compute_uv=False)[:, 0]
        ax.loglog(w, sv, sty, label=lab)
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("max singular value [m/N]")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return ax


def _plot_responses(case, ax, keys, component, **line_kw):
    ax = _axes(ax, figsize=(6.4, 4.0))
    for key, lab, col in ((keys[0], "open loop", "0.6"), (keys[1], "closed loop", "k")):
        r = case.responses.get(key)
        if r is None:
            continue
        y = r.tip_norm if component == "norm" else r.tip[:, "xyz".index(component)]
        ax.plot(r.t, y * 1e3, color=col, label=lab, **line_kw)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"tip displacement {component} [mm]")
    ax.legend()
    return ax


def plot_impulse(case: DesignCaseResult, ax=None, *, component: str = "norm"):
    """Figure 11: tip impulse response, open vs closed loop (``component`` x, y, z or norm).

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
    >>> ax = plot_impulse(case, component="y")
    >>> ax.get_ylabel()
    'tip displacement y [mm]'
    """
    return _plot_responses(case, ax, ("impulse_open", "impulse_closed"), component)


def plot_random(case: DesignCaseResult, ax=None, *, component: str = "norm"):
    """Figure 12: tip response to the random X/Y forces, open (grey) vs closed loop (black).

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
    """
    return _plot_responses(case, ax, ("random_open", "random_closed"), component, lw=0.8)


def plot_robustness(result: RobustnessResult, ax=None):
    """Settling time and RMS ratio across the sweep (one controller).

    Parameters
    ----------
    result : RobustnessResult
    ax : matplotlib Axes, optional
        Created when missing.

    Returns
    -------
    matplotlib Axes
        Closed-loop settling time [s] and RMS ratio [-] per operating point.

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
    ['config 2', 'config 3']
    """
    ax = _axes(ax, figsize=(6.4, 4.0))
    x = np.arange(len(result.labels))
    ax.plot(x, result.settling_time_closed_s, "o-", label="settling closed [s]")
    ax.plot(x, result.rms_ratio, "s-", label="RMS ratio")
    ax.set_xticks(x, result.labels, rotation=30)
    ax.legend()
    ax.grid(True, alpha=0.3)
    return ax

