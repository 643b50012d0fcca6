"""Plots of parameter studies and of 3D mode shapes.

Public names are re-exported by :mod:`casbeam.sensitivity`; split from
:mod:`casbeam.sensitivity.studies` (the study engine and its results) to keep modules small.
"""

from __future__ import annotations

import math

import numpy as np

from .._plot import UNITS
from .._plot import axes as _axes
from .studies import StudyResult
from ..modal import ModalResult

__all__ = [
    "plot_mode_shape_3d",
    "plot_study_frequencies",
    "plot_study_sensitivities",
    "plot_study_shapes",
]


_PLANE_COLOURS = {"in-plane": "tab:blue", "out-of-plane": "tab:orange"}


def _xvalues(study: StudyResult):
    if not isinstance(study, StudyResult):
        raise TypeError(f"study must be a StudyResult, got {type(study).__name__}")
    if study.values.ndim != 1:
        raise ValueError("this plot needs a 1D study (use StudyMap arrays for 2D maps)")
    return study.values


def _label(name):
    return f"{name} [{UNITS.get(name, '-')}]"


def plot_study_frequencies(study: StudyResult, ax=None, *, branches=None):
    """Frequency branches versus the swept parameter, coloured by plane (majority per branch).

    Parameters
    ----------
    study : StudyResult
        A 1D study (:func:`parameter_study`, :func:`tension_sweep`).
    ax : matplotlib Axes, optional
        Created when missing.
    branches : sequence of int, optional
        Branches to draw (default all).

    Returns
    -------
    matplotlib Axes
        x: the swept parameter [SI unit], y: frequency [Hz].

    Examples
    --------
    >>> import numpy as np, casbeam
    >>> st = casbeam.tension_sweep(casbeam.paper.TABLE1_BEAM, np.linspace(0.0, 2.0, 3),
    ...                            cable=casbeam.paper.cable(2), tip_mass=0.015, n_modes=4)
    >>> ax = casbeam.plot_study_frequencies(st)
    >>> ax.get_ylabel()
    'frequency [Hz]'
    """
    x = _xvalues(study)
    ax = _axes(ax)
    bp = study.branch_planes
    seen = set()
    for b in range(study.n_branches) if branches is None else branches:
        lab = bp[b] if bp[b] not in seen else None
        seen.add(bp[b])
        ax.plot(x, study.frequencies_hz[:, b], color=_PLANE_COLOURS[bp[b]], label=lab)
    ax.set_xlabel(_label(study.parameter))
    ax.set_ylabel("frequency [Hz]")
    ax.legend()
    return ax


def plot_study_sensitivities(study: StudyResult, ax=None, *, parameter=None, branches=None):
    """``d f / d p`` of each branch versus the swept parameter, coloured by plane.

    Parameters
    ----------
    study : StudyResult
        A 1D study computed with ``with_sensitivity=True``.
    ax : matplotlib Axes, optional
        Created when missing.
    parameter : str, optional
        Which ``dfdp`` entry (default the first).
    branches : sequence of int, optional
        Branches to draw (default all).

    Returns
    -------
    matplotlib Axes
        y: ``d f / d p`` [Hz per SI unit of ``p``].

    Examples
    --------
    >>> import numpy as np, casbeam
    >>> st = casbeam.tension_sweep(casbeam.paper.TABLE1_BEAM, np.linspace(0.0, 2.0, 3),
    ...                            cable=casbeam.paper.cable(2), tip_mass=0.015, n_modes=4)
    >>> ax = casbeam.plot_study_sensitivities(st)
    >>> ax.get_ylabel()
    'df/dtension [Hz per N]'
    """
    x = _xvalues(study)
    if not study.dfdp:
        raise ValueError("the study has no sensitivities (with_sensitivity=False)")
    p = parameter or next(iter(study.dfdp))
    if p not in study.dfdp:
        raise ValueError(f"parameter must be one of {list(study.dfdp)}, got {p!r}")
    ax = _axes(ax)
    bp = study.branch_planes
    for b in range(study.n_branches) if branches is None else branches:
        ax.plot(x, study.dfdp[p][:, b], color=_PLANE_COLOURS[bp[b]])
    ax.set_xlabel(_label(study.parameter))
    ax.set_ylabel(f"df/d{p} [Hz per {_label(p).split('[')[1].rstrip(']')}]")
    return ax


def plot_study_shapes(study: StudyResult, ax=None, *, every: int | None = None):
    """Static deformed shapes (x, y) along the study (every ``every``-th point).

    Parameters
    ----------
    study : StudyResult
    ax : matplotlib Axes, optional
        Created when missing.
    every : int, optional
        Draw every ``every``-th point (default: about 10 shapes).

    Returns
    -------
    matplotlib Axes
        Shapes in metres, equal axes.

    Examples
    --------
    >>> import numpy as np, casbeam
    >>> st = casbeam.tension_sweep(casbeam.paper.TABLE1_BEAM, np.linspace(0.0, 2.0, 3),
    ...                            cable=casbeam.paper.cable(2), tip_mass=0.015, n_modes=4)
    >>> ax = casbeam.plot_study_shapes(st)
    >>> len(ax.lines)
    3
    """
    if not isinstance(study, StudyResult):
        raise TypeError(f"study must be a StudyResult, got {type(study).__name__}")
    ax = _axes(ax)
    n = len(study)
    step = every or max(1, math.ceil(n / 10))
    for k in range(0, n, step):
        ax.plot(study.shape_x[k], study.shape_y[k], color="0.3", lw=1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def plot_mode_shape_3d(modal: ModalResult, mode: int, ax=None, *, scale: float | None = None):
    """A mode shape in 3D over the static shape (nodes displaced by ``scale * phi``).

    Parameters
    ----------
    modal : ModalResult
        With its FE model (as returned by :func:`casbeam.modal_analysis`).
    mode : int
        0-based mode index.
    ax : matplotlib 3D Axes, optional
        Created when missing.
    scale : float, optional
        Displacement scale [m per unit of the mass-normalised shape]; default: the
        largest displacement drawn is 20 % of the model's span.

    Returns
    -------
    matplotlib Axes (3D)

    Examples
    --------
    >>> import casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> res = casbeam.modal_analysis(casbeam.build_fe_model(sol), n_modes=2)
    >>> ax = casbeam.plot_mode_shape_3d(res, 1)
    >>> ax.get_zlabel()
    'z [m]'
    """
    if not isinstance(modal, ModalResult) or modal.model is None:
        raise TypeError("modal must be a ModalResult with its model")
    if isinstance(mode, bool) or not isinstance(mode, (int, np.integer)) or not (
            0 <= mode < modal.n_modes):
        raise ValueError(f"mode = {mode!r} out of range (allowed: 0..{modal.n_modes - 1})")
    ax = _axes(ax, projection="3d")
    X = np.asarray(modal.model.node_coords)
    dm = modal.model.dof_map
    U = np.zeros_like(X)
    for c in range(3):
        idx = dm[:, c]
        U[idx >= 0, c] = modal.mode_shapes[idx[idx >= 0], mode]
    span = float(np.ptp(X, axis=0).max()) or 1.0
    k = 0.2 * span / max(float(np.abs(U).max()), 1e-300) if scale is None else float(scale)
    ax.plot(X[:, 0], X[:, 1], X[:, 2], color="0.6", lw=1, label="static")
    Y = X + k * U
    ax.plot(Y[:, 0], Y[:, 1], Y[:, 2], color=_PLANE_COLOURS.get(modal.planes[mode], "k"),
            marker="o", ms=3, label=f"mode {mode + 1}: {modal.frequencies_hz[mode]:.2f} Hz")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend()
    return ax
