"""Figures of a design (the paper's Figures 9-12) and of a robustness sweep.

Each function takes ``ax=None`` (new figure) and returns the axes.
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


@_threads.limited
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


@_threads.limited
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


#: tip motion beyond this fraction of the rod length is outside the linear model's range
#: (small rotations: at 10 % of L the tip slope is about 0.15 rad, the rotation of the
#: deformed shape no longer negligible against the static one)
_LINEAR_RANGE = 0.1


def _plot_responses(case, ax, keys, component, scale=1.0, **line_kw):
    ax = _axes(ax, figsize=(6.4, 4.0))
    peak = 0.0
    for key, lab, col in ((keys[0], "open loop", "0.6"), (keys[1], "closed loop", "k")):
        r = case.responses.get(key)
        if r is None:
            continue
        y = (r.tip_norm if component == "norm" else r.tip[:, "xyz".index(component)]) * scale
        peak = max(peak, float(np.max(np.abs(y))))
        ax.plot(r.t, y * 1e3, color=col, label=lab, **line_kw)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"tip displacement {component} [mm]")
    L = getattr(getattr(case, "problem", None), "plant", None)
    L = getattr(L, "rod_length", None)
    if L is not None and peak > _LINEAR_RANGE * L:
        lim = _LINEAR_RANGE * L * 1e3
        top = 1.05 * peak * 1e3
        # shade (patches, not lines) the band where the linear model does not hold
        ax.axhspan(lim, top, color="tab:red", alpha=0.12, lw=0)
        if component != "norm":
            ax.axhspan(-top, -lim, color="tab:red", alpha=0.12, lw=0)
        ax.text(0.98, 0.97, f"shaded: |tip| > {_LINEAR_RANGE:.0%} of L = {L:.3g} m,\n"
                f"outside the linear model's range (peak {peak / L:.0%} of L)",
                transform=ax.transAxes, ha="right", va="top", fontsize=8, color="tab:red")
    ax.legend(loc="lower right")
    return ax


def _impulse_of(case) -> float:
    r = case.responses.get("impulse_open") or case.responses.get("impulse_closed")
    return float(r.stats.get("impulse_N_s", 1.0)) if r is not None else 1.0


def plot_impulse(case: DesignCaseResult, ax=None, *, component: str = "norm",
                 impulse: float | None = None):
    """Figure 11: tip impulse response, open vs closed loop (``component`` x, y, z or norm).

    The title states the impulse.  Where the tip moves more than 10 % of the rod length
    the band is shaded and labelled: the linear model (small motion about the static
    shape) does not describe that motion (the paper's 1 N s on its 0.965 m rod gives
    metres in open loop).  ``impulse`` rescales the (linear) responses to a smaller,
    physical impulse.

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
    ax = _plot_responses(case, ax, ("impulse_open", "impulse_closed"), component, scale)
    ax.set_title(title)
    return ax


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
    """Settling time [s] (left axis) and RMS ratio [-] (right axis) across a sweep.

    Unstable operating points are kept: marked with a red cross at the top of the plot and
    a red tick label (their settling time and RMS ratio are infinite).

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
    ['config 2', 'config 3']
    >>> ax.get_ylabel()
    'settling time (2 %) [s]'
    """
    ax = _axes(ax, figsize=(6.4, 4.0))
    x = np.arange(len(result.labels))
    ok = np.asarray(result.stable, bool)
    ts = np.where(ok, result.settling_time_closed_s, np.nan)
    rms = np.where(ok, result.rms_ratio, np.nan)
    c1, c2 = "tab:blue", "tab:orange"
    ax.plot(x, result.settling_time_open_s, "o--", color=c1, alpha=0.5, mfc="none",
            label="settling, open loop [s]")
    ax.plot(x, ts, "o-", color=c1, label="settling, closed loop [s]")
    ax.set_ylabel("settling time (2 %) [s]", color=c1)
    ax.set_ylim(bottom=0.0)
    ax2 = ax.twinx()
    ax2.plot(x, rms, "s-", color=c2, label="RMS ratio closed/open [-]")
    ax2.set_ylabel("RMS ratio closed/open [-]", color=c2)
    ax2.set_ylim(0.0, max(1.0, float(np.nanmax(rms)) * 1.1) if ok.any() else 1.0)
    handles = ax.get_lines() + ax2.get_lines()
    if (~ok).any():
        top = ax.get_ylim()[1]
        h = ax.plot(x[~ok], np.full((~ok).sum(), 0.95 * top), "x", color="tab:red", ms=10,
                    mew=2, label="unstable (closed loop)")
        handles = handles + h
    ax.set_xticks(x, result.labels, rotation=30)
    for lab, s in zip(ax.get_xticklabels(), ok):
        if not s:
            lab.set_color("tab:red")
    # below the axes: inside, it would hide the markers of the first points
    ax.legend(handles=handles, labels=[h.get_label() for h in handles], fontsize=8,
              loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=2, frameon=False)
    ax.grid(True, alpha=0.3)
    return ax
