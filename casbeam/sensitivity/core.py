"""Exact frequency sensitivities: results, parameter plumbing and the public functions.

The other modules of :mod:`casbeam.sensitivity` (studies, calibration) build on this one;
the method is described in :mod:`casbeam.sensitivity`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from .. import _threads
from .. import _validate as _v
from .._display import SummaryMixin
from ..elastica import PARAMETERS as _STATIC_PARAMETERS
from ..elastica import TUBE_PARAMETERS as _TUBE_PARAMETERS
from ..elastica._results import check_tube_parameter
from ..errors import CasbeamError
from ..fem import FEModel, build_fe_model
from ..fem._model import _dense_derivatives
from ..modal import ModalResult, modal_analysis

__all__ = [
    "SENSITIVITY_PARAMETERS",
    "FrequencySensitivity",
    "ModeShapeSensitivity",
    "frequency_sensitivities",
    "frequency_sensitivity",
    "mode_shape_sensitivity",
]

#: Parameters accepted by :func:`frequency_sensitivity` (SI units): those of the elastica
#: plus the FE-only ``"cable_stiffness"`` [N/m] and ``"nu"`` [-].
SENSITIVITY_PARAMETERS = tuple(_STATIC_PARAMETERS) + ("cable_stiffness", "nu")
#: Further parameters accepted for hollow tubes only: the wall thickness ``"wall"`` [m] of a
#: constant-wall tube, the inner diameters ``"d_inner_root", "d_inner_tip"`` [m] of a
#: linearly tapered bore.
TUBE_SENSITIVITY_PARAMETERS = tuple(_TUBE_PARAMETERS)
_ALL = SENSITIVITY_PARAMETERS + TUBE_SENSITIVITY_PARAMETERS

#: Default relative eigenvalue gap below which modes are treated as one degenerate cluster.
GAP_RTOL = 1e-6

_FE_OPTION_NAMES = ("tip_mass", "prestress", "cable_ground", "cable_stiffness",
                    "tip_rotary_inertia", "s_nodes", "orientation", "n_gauss")


# ---------------------------------------------------------------------------------- results
@dataclass(frozen=True, eq=False, repr=False)
class FrequencySensitivity(SummaryMixin):
    """Derivatives ``d f_i / d p`` of the natural frequencies with respect to one parameter.

    Behaves as the array :attr:`dfdp` for numeric use (``np.asarray(result)``,
    ``len(result)``, ``result[i]``).

    Attributes
    ----------
    parameter : str
        Name of the parameter ``p``.
    dfdp : ndarray (n_modes,)
        ``d f_i / d p`` [Hz per SI unit of ``p``], mode order of ``frequencies_hz``.
    dlambda : ndarray (n_modes,)
        ``d omega_i^2 / d p`` [rad^2/s^2 per unit].
    frequencies_hz : ndarray (n_modes,)
        Natural frequencies [Hz] at the base point.
    planes : ndarray of str (n_modes,)
        "in-plane" / "out-of-plane" label of each mode.
    degenerate_groups : tuple of tuple of int
        Clusters of (near-)repeated eigenvalues (relative width <= ``gap_rtol``)
        that received the degenerate-subspace treatment.  For them ``dfdp`` holds
        the sorted eigenvalues of the projected derivative (one-sided derivative
        for increasing ``p``); the frequencies are not differentiable there.
    relative_gap : ndarray (n_modes,)
        Relative distance of each eigenvalue to its nearest computed neighbour.
    gap_rtol : float
        Threshold used for the clusters.
    modal : ModalResult
        The modal analysis the derivatives refer to.

    Examples
    --------
    Get one from :func:`frequency_sensitivity`; it behaves as the array ``dfdp``:

    >>> import numpy as np, casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> d = casbeam.frequency_sensitivity(sol, "tip_mass", n_modes=4)    # [Hz/kg]
    >>> len(d), bool(np.all(np.asarray(d) < 0))                          # heavier tip, lower f
    (4, True)
    >>> d.frequencies_hz.shape, d.degenerate_groups
    ((4,), ())
    """

    parameter: str
    dfdp: np.ndarray
    dlambda: np.ndarray
    frequencies_hz: np.ndarray
    planes: np.ndarray
    degenerate_groups: tuple
    relative_gap: np.ndarray
    gap_rtol: float
    modal: Any = field(default=None, repr=False)

    def _summary(self):
        return [("parameter", self.parameter), ("n_modes", int(self.dfdp.size)),
                ("dfdp_hz_per_unit", self.dfdp), ("degenerate_groups", len(self.degenerate_groups))]

    def __array__(self, dtype=None, copy=None):
        out = self.dfdp if dtype is None else self.dfdp.astype(dtype)
        return out.copy() if copy else out

    def __len__(self) -> int:
        return int(self.dfdp.size)

    def __getitem__(self, index):
        return self.dfdp[index]

    def __iter__(self):
        return iter(self.dfdp)

    @property
    def relative(self) -> np.ndarray:
        """Logarithmic sensitivity ``(p / f) df/dp`` needs ``p``; this is ``df/dp / f`` [1/unit]."""
        return self.dfdp / self.frequencies_hz


@dataclass(frozen=True, eq=False, repr=False)
class ModeShapeSensitivity(SummaryMixin):
    """Derivatives of mass-normalised mode shapes (Nelson's method).

    Attributes
    ----------
    parameter : str
    modes : ndarray of int (k,)
        Indices of the differentiated modes.
    dphi : ndarray (n_dof, k)
        ``d phi_i / d p`` over the free DOFs [shape units per SI unit of ``p``],
        consistent with ``phi^T M phi = 1`` and a continuously varying sign.
    dfdp : ndarray (k,)
        ``d f_i / d p`` of the same modes [Hz per unit].
    modal : ModalResult

    Examples
    --------
    Get one from :func:`mode_shape_sensitivity`:

    >>> import casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> ds = casbeam.mode_shape_sensitivity(sol, "tension", [0, 1], n_modes=4)    # per N
    >>> ds.dphi.shape, ds.modes.tolist()
    ((60, 2), [0, 1])
    """

    parameter: str
    modes: np.ndarray
    dphi: np.ndarray
    dfdp: np.ndarray
    modal: Any = field(default=None, repr=False)

    def _summary(self):
        return [("parameter", self.parameter), ("modes", self.modes),
                ("dfdp_hz_per_unit", self.dfdp)]


# ---------------------------------------------------------------------------------- helpers
def _check_parameter(parameter, static, fe_options):
    if not isinstance(parameter, str) or parameter not in _ALL:
        raise ValueError(f"parameter must be one of {SENSITIVITY_PARAMETERS} (tubes also "
                         f"{TUBE_SENSITIVITY_PARAMETERS}), got {parameter!r}")
    check_tube_parameter(parameter, static.beam, "parameter")
    if parameter in ("tension", "anchor_x", "anchor_y", "cable_stiffness") and static.cable is None:
        raise ValueError(f"parameter {parameter!r} needs a static solution with a cable")
    if parameter in ("d_root", "d_tip") and not static.beam.is_linear_taper:
        raise ValueError(f"parameter {parameter!r} is defined for the linear taper only; this "
                         "beam has a general diameter profile")
    if parameter == "cable_stiffness" and fe_options.get("cable_ground", "anchor") is None:
        raise ValueError("parameter 'cable_stiffness' needs a cable spring (cable_ground is None)")


def _check_fe_options(fe_options):
    unknown = set(fe_options) - set(_FE_OPTION_NAMES)
    if unknown:
        raise TypeError(f"unknown FE option(s) {sorted(unknown)}; allowed: {list(_FE_OPTION_NAMES)}")


def _check_modal(static, n_elements, n_modes, fe_options, modal):
    """Build (or validate) the FE model and modal analysis the derivatives refer to."""
    if not (hasattr(static, "sensitivity") and hasattr(static, "evaluate")):
        raise TypeError(f"static must be an ElasticaSolution, got {type(static).__name__}")
    if modal is not None:
        if not isinstance(modal, ModalResult) or not isinstance(modal.model, FEModel):
            raise TypeError("modal must be a ModalResult of an FEModel")
        if modal.model.static is not static:
            raise ValueError("modal was not computed on this static solution (modal.model.static "
                             "is not static)")
        return modal.model, modal
    model = build_fe_model(static, n_elements=n_elements, **fe_options)
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)):
        raise TypeError(f"n_modes must be an integer, got {type(n_modes).__name__}")
    return model, modal_analysis(model, n_modes=int(n_modes))


class _DerivativeField:
    """``evaluate(s)`` -> the static field's derivative to one parameter (picklable)."""

    def __init__(self, static, parameter):
        self.static, self.parameter = static, parameter

    def evaluate(self, s):
        return self.static.derivative_at(self.parameter, s)


def _fe_directions(static, model: FEModel, parameter: str, fe_options: Mapping, dense=False):
    """Directional derivative (dK, dM) of the FE matrices for a unit change of ``parameter``.

    ``dense=True`` returns dense arrays for small models (the eigenvalue derivatives need
    only ``dK @ phi``), CSR matrices otherwise.
    """
    d_params: dict = {}
    dX = None
    if parameter in _STATIC_PARAMETERS or parameter in _TUBE_PARAMETERS:
        # one parameter, at the nodes only: a back-substitution with the cached LU
        ev = static.derivative_at(parameter, model.s_nodes)
        dX = np.zeros((model.n_nodes, 3))
        dX[:, 0], dX[:, 1] = ev.x, ev.y
        if model.prestress:
            d_params["internal_forces"] = _DerivativeField(static, parameter)
    direct = {"E": "E", "rho": "rho", "d_root": "d_root", "d_tip": "d_tip", "nu": "nu",
              "wall": "wall", "d_inner_root": "d_inner_root", "d_inner_tip": "d_inner_tip",
              "tension": "cable_tension", "anchor_x": "anchor_x", "anchor_y": "anchor_y",
              "cable_stiffness": "cable_stiffness"}
    if parameter in direct:
        d_params[direct[parameter]] = 1.0
    if parameter == "tip_mass" and fe_options.get("tip_mass") is None:
        # the accelerometer's weight bends the rod *and* its mass vibrates with the tip
        d_params["tip_mass"] = 1.0
    dK, dM = _dense_derivatives(model, dX, d_params)
    if not dense and isinstance(dK, np.ndarray):
        dK, dM = sp.csr_matrix(dK), sp.csr_matrix(dM)
    return dK, dM


def _clusters(lam: np.ndarray, gap_rtol: float):
    """Groups of consecutive eigenvalues within ``gap_rtol`` (relative) of each other."""
    groups, i, n = [], 0, lam.size
    while i < n:
        j = i + 1
        while j < n and (lam[j] - lam[j - 1]) <= gap_rtol * max(abs(lam[j - 1]), 1e-300):
            j += 1
        groups.append(tuple(range(i, j)))
        i = j
    return groups


def _relative_gaps(lam):
    n = lam.size
    gap = np.full(n, np.inf)
    if n > 1:
        d = np.diff(lam) / np.maximum(np.abs(lam[:-1]), 1e-300)
        gap[:-1] = d
        gap[1:] = np.minimum(gap[1:], d)
    return gap


def _eigen_derivatives(modal: ModalResult, dK, dM, gap_rtol: float):
    """d lambda for every mode; projected-derivative treatment of clusters."""
    lam = np.asarray(modal.eigenvalues, float)
    phi = np.asarray(modal.mode_shapes)
    dKphi = dK @ phi
    dMphi = dM @ phi
    # simple modes: the diagonal of the projected derivative, all at once
    dlam = np.einsum("ij,ij->j", phi, dKphi) - lam * np.einsum("ij,ij->j", phi, dMphi)
    degenerate = []
    for g in _clusters(lam, gap_rtol):
        if len(g) == 1:
            continue
        idx = np.array(g)
        P = phi[:, idx]
        Gk = P.T @ dKphi[:, idx]
        Gm = P.T @ dMphi[:, idx]
        lam_g = lam[idx]
        # (dK - lambda dM) projected on the cluster; symmetrised against rounding
        G = Gk - 0.5 * (lam_g[:, None] + lam_g[None, :]) * Gm
        G = 0.5 * (G + G.T)
        dlam[idx] = np.linalg.eigvalsh(G)
        degenerate.append(g)
    return dlam, tuple(degenerate)


def _df_from_dlambda(freq, dlam):
    if np.any(freq <= 0):
        bad = np.flatnonzero(freq <= 0).tolist()
        raise CasbeamError(f"mode(s) {bad} have zero frequency (unrestrained or buckled model); "
                           "d f / d p = d lambda / (8 pi^2 f) is undefined there. Check the "
                           "boundary conditions or stay below the buckling tension")
    return dlam / (8.0 * np.pi**2 * freq)


# ---------------------------------------------------------------------------------- public API
@_threads.limited
def frequency_sensitivities(static, parameters: Sequence[str], *, n_elements: int = 10,
                            n_modes: int = 10, gap_rtol: float = GAP_RTOL,
                            modal: ModalResult | None = None, **fe_options
                            ) -> dict[str, FrequencySensitivity]:
    """:func:`frequency_sensitivity` for several parameters sharing one FE model and modal analysis.

    Parameters
    ----------
    static : ElasticaSolution
        Converged collocation solution.
    parameters : sequence of str
        Names from :data:`SENSITIVITY_PARAMETERS` (units as in
        :func:`frequency_sensitivity`: "tension" [N], "tip_mass" [kg], "E" [Pa], ...).
    n_elements, n_modes : int
        FE mesh size and number of modes.
    gap_rtol : float
        Relative width of a degenerate eigenvalue cluster (see :func:`frequency_sensitivity`).
    modal : ModalResult, optional
        A modal analysis of an FE model built on ``static`` (reused, not recomputed).
    **fe_options
        Passed to :func:`casbeam.build_fe_model`.

    Returns
    -------
    dict
        ``{parameter: FrequencySensitivity}``.

    Examples
    --------
    The exact derivative against a central finite difference in the tension
    (step 1e-4 N; the FD error is O(h^2), far below the 1e-6 check):

    >>> import numpy as np
    >>> from casbeam import (paper, solve_elastica, build_fe_model, modal_analysis,
    ...                      frequency_sensitivities)
    >>> def freqs(P):
    ...     s = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2, P), tip_mass=0.015)
    ...     return modal_analysis(build_fe_model(s), n_modes=4).frequencies_hz
    >>> sol = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=0.015)
    >>> d = frequency_sensitivities(sol, ["tension", "tip_mass"], n_modes=4)
    >>> sorted(d)
    ['tension', 'tip_mass']
    >>> fd = (freqs(0.98 + 1e-4) - freqs(0.98 - 1e-4)) / 2e-4       # [Hz/N]
    >>> bool(np.allclose(d["tension"].dfdp, fd, rtol=1e-6))
    True
    """
    _check_fe_options(fe_options)
    if isinstance(parameters, str):
        parameters = (parameters,)
    gap_rtol = _v.real_scalar("gap_rtol", gap_rtol, low=0.0, high=1.0)
    for p in parameters:
        _check_parameter(p, static, fe_options)
    model, modal = _check_modal(static, n_elements, n_modes, fe_options, modal)
    freq = np.asarray(modal.frequencies_hz, float)
    gaps = _relative_gaps(np.asarray(modal.eigenvalues, float))
    out = {}
    for p in parameters:
        dK, dM = _fe_directions(static, model, p, fe_options, dense=True)
        dlam, groups = _eigen_derivatives(modal, dK, dM, gap_rtol)
        df = _df_from_dlambda(freq, dlam)
        for a in (df, dlam):
            a.setflags(write=False)
        out[p] = FrequencySensitivity(p, df, dlam, freq, modal.planes, groups, gaps, gap_rtol,
                                      modal)
    return out


@_threads.limited
def frequency_sensitivity(static, parameter: str, *, n_elements: int = 10, n_modes: int = 10,
                          gap_rtol: float = GAP_RTOL, modal: ModalResult | None = None,
                          **fe_options) -> FrequencySensitivity:
    """Exact derivatives ``d f_i / d p`` of the natural frequencies [Hz per SI unit of ``p``].

    The modes are those of ``modal_analysis(build_fe_model(static, n_elements=n_elements,
    **fe_options), n_modes=n_modes)``.  The static shape's dependence on ``p`` (CasADi
    implicit-function-theorem sensitivities of the collocation elastica, paper eq. 1-15)
    is chained through the FE assembly (eq. 16-25) into ``dK, dM`` and the eigenvalue
    derivative ``d lambda = phi^T (dK - lambda dM) phi``; ``df = d lambda / (8 pi^2 f)``.

    Parameters
    ----------
    static : ElasticaSolution
        Converged collocation solution.
    parameter : str
        One of :data:`SENSITIVITY_PARAMETERS`: "tension" [N], "tip_mass" [kg], "E" [Pa],
        "rho" [kg/m^3], "anchor_x", "anchor_y" [m], "d_root", "d_tip" [m] (linear taper),
        "gravity" [m/s^2], "tip_force_x", "tip_force_y" [N], "tip_moment" [N m],
        "cable_stiffness" [N/m], "nu" [-].  "tip_mass" moves both the static shape and the
        FE tip mass, unless ``tip_mass=`` overrides the FE tip mass (then only the shape).
        "tension" changes the static shape and, with ``prestress=True``, the geometric
        stiffness.
    n_elements, n_modes : int
        FE mesh size and number of modes.
    gap_rtol : float
        Eigenvalues closer than ``gap_rtol * lambda`` are one degenerate cluster
        (default 1e-6): below this the eigenvectors of a pair are ill-determined at the
        rounding level of ``K`` (its axial terms are ~1e8 times its bending terms), so
        the ordinary formula would return a meaningless number.
    modal : ModalResult, optional
        A modal analysis of an FE model built on ``static`` (reused, not recomputed).
    **fe_options
        Passed to :func:`casbeam.build_fe_model` (``prestress``, ``tip_mass``,
        ``cable_ground``, ``cable_stiffness``, ``tip_rotary_inertia``, ``s_nodes``,
        ``orientation``, ``n_gauss``).

    Returns
    -------
    FrequencySensitivity
        Array-like (``np.asarray`` gives ``d f / d p``), with the frequencies, planes and
        the degenerate clusters.

    Examples
    --------
    >>> import numpy as np, casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> d = casbeam.frequency_sensitivity(sol, "tension")
    >>> np.asarray(d).shape
    (10,)
    """
    return frequency_sensitivities(static, (parameter,), n_elements=n_elements, n_modes=n_modes,
                                   gap_rtol=gap_rtol, modal=modal, **fe_options)[parameter]


@_threads.limited
def mode_shape_sensitivity(static, parameter: str, modes: Sequence[int] | int, *,
                           n_elements: int = 10, n_modes: int = 10, gap_rtol: float = GAP_RTOL,
                           modal: ModalResult | None = None, **fe_options) -> ModeShapeSensitivity:
    """Derivatives of mass-normalised mode shapes by Nelson's method.

    For a simple eigenpair ``(lambda, phi)`` with ``phi^T M phi = 1``::

        (K - lambda M) v = -(dK - lambda dM) phi + d lambda M phi,   v_k = 0
        d phi = v + c phi,   c = -phi^T M v - phi^T dM phi / 2

    where ``k`` is the DOF of largest ``|phi|`` (removing it makes the singular system
    regular).  One sparse LU per mode.

    Parameters
    ----------
    static, parameter, n_elements, n_modes, gap_rtol, modal, **fe_options
        As in :func:`frequency_sensitivity`.
    modes : int or sequence of int
        Mode indices (0-based) to differentiate, e.g. the controller's design modes.

    Raises
    ------
    ValueError
        If a requested mode belongs to a degenerate cluster (its shape derivative is
        not unique there) or an index is out of range.

    Examples
    --------
    >>> import casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> d = casbeam.mode_shape_sensitivity(sol, "tension", [1, 3])
    >>> d.dphi.shape[1]
    2
    """
    _check_fe_options(fe_options)
    _check_parameter(parameter, static, fe_options)
    gap_rtol = _v.real_scalar("gap_rtol", gap_rtol, low=0.0, high=1.0)
    model, modal = _check_modal(static, n_elements, n_modes, fe_options, modal)
    idx = np.atleast_1d(np.asarray(modes))
    if idx.ndim != 1 or idx.size == 0 or not np.issubdtype(idx.dtype, np.integer):
        raise TypeError(f"modes must be an integer or a sequence of integers, got {modes!r}")
    if np.any(idx < 0) or np.any(idx >= modal.n_modes):
        raise ValueError(f"modes = {idx.tolist()} out of range (allowed: 0..{modal.n_modes - 1})")
    lam = np.asarray(modal.eigenvalues, float)
    clusters = [g for g in _clusters(lam, gap_rtol) if len(g) > 1]
    for i in idx:
        for g in clusters:
            if i in g:
                raise ValueError(f"mode {int(i)} belongs to the degenerate cluster {g}: its shape "
                                 "derivative is not unique; break the symmetry or pick another mode")
    dK, dM = _fe_directions(static, model, parameter, fe_options, dense=True)
    K, M = model.K.tocsr(), model.M.tocsr()
    phi_all = np.asarray(modal.mode_shapes)
    # the eigenvalue derivatives by the very same arithmetic as frequency_sensitivity
    dlam_all, _ = _eigen_derivatives(modal, dK, dM, gap_rtol)
    n = K.shape[0]
    dphi = np.empty((n, idx.size))
    dlam = np.empty(idx.size)
    for col, i in enumerate(idx):
        phi = phi_all[:, i]
        li = lam[i]
        dl = float(dlam_all[i])
        rhs = -(dK @ phi - li * (dM @ phi)) + dl * (M @ phi)
        k = int(np.argmax(np.abs(phi)))
        A = (K - li * M).tolil()
        A[k, :] = 0.0
        A[:, k] = 0.0
        A[k, k] = 1.0
        rhs[k] = 0.0
        import scipy.sparse.linalg as spla   # lazy: 25 ms at import, for degenerate pairs only

        v = spla.splu(sp.csc_matrix(A)).solve(rhs)
        c = -float(phi @ (M @ v)) - 0.5 * float(phi @ (dM @ phi))
        dphi[:, col] = v + c * phi
        dlam[col] = dl
    freq = np.asarray(modal.frequencies_hz, float)[idx]
    df = _df_from_dlambda(freq, dlam)
    return ModeShapeSensitivity(parameter, idx.copy(), dphi, df, modal)


# ---------------------------------------------------------------------------------- inputs
def _static_inputs(static) -> dict:
    """The inputs that made ``static`` (keyword arguments of :func:`solve_elastica`)."""
    return {"beam": static.beam, "cable": static.cable, "tip_mass": static.tip_mass,
                "tip_force": tuple(static.tip_force), "tip_moment": static.tip_moment,
                "gravity": static.gravity}


def _static_options(static) -> dict:
    """Collocation options of ``static`` so a re-solve uses the same discretisation."""
    st = getattr(static, "stats", {}) or {}
    return {k: st[k] for k in ("n_intervals", "degree", "scheme", "solver") if k in st}


def _get_parameter(inputs: Mapping, fe_options: Mapping, parameter: str) -> float:
    beam, cable = inputs["beam"], inputs["cable"]
    if parameter in ("E", "rho", "d_root", "d_tip", "nu") + _TUBE_PARAMETERS:
        value = getattr(beam, parameter)
        if value is None:   # a bore parameter this beam does not have
            check_tube_parameter(parameter, beam, "parameter")
        return float(value)
    if parameter == "tension":
        return float(cable.tension)
    if parameter in ("anchor_x", "anchor_y"):
        return float(cable.anchor[0 if parameter == "anchor_x" else 1])
    if parameter == "cable_stiffness":
        k = fe_options.get("cable_stiffness")
        return float(cable.stiffness if k is None else k)
    if parameter in ("tip_force_x", "tip_force_y"):
        return float(inputs["tip_force"][0 if parameter == "tip_force_x" else 1])
    if parameter in ("tip_mass", "tip_moment", "gravity"):
        return float(inputs[parameter])
    raise ValueError(f"parameter must be one of {SENSITIVITY_PARAMETERS}, got {parameter!r}")


def _set_parameter(inputs: Mapping, fe_options: Mapping, parameter: str, value: float):
    """Copies of (static inputs, FE options) with ``parameter`` set to ``value`` (validated)."""
    inputs, fe_options = dict(inputs), dict(fe_options)
    beam, cable = inputs["beam"], inputs["cable"]
    value = float(value)
    if parameter in ("E", "rho", "d_root", "d_tip", "nu") + _TUBE_PARAMETERS:
        check_tube_parameter(parameter, beam, "parameter")
        inputs["beam"] = beam.replace(**{parameter: value})
    elif parameter in ("tension", "anchor_x", "anchor_y", "cable_stiffness"):
        if cable is None:
            raise ValueError(f"parameter {parameter!r} needs a cable")
        if parameter == "tension":
            inputs["cable"] = cable.replace(tension=value)
        elif parameter == "cable_stiffness":
            if fe_options.get("cable_stiffness") is not None:
                fe_options["cable_stiffness"] = value
            else:
                inputs["cable"] = cable.replace(stiffness=value)
        else:
            a = list(cable.anchor)
            a[0 if parameter == "anchor_x" else 1] = value
            inputs["cable"] = cable.replace(anchor=tuple(a))
    elif parameter in ("tip_force_x", "tip_force_y"):
        tf = list(inputs["tip_force"])
        tf[0 if parameter == "tip_force_x" else 1] = value
        inputs["tip_force"] = tuple(tf)
    elif parameter in ("tip_mass", "tip_moment", "gravity"):
        inputs[parameter] = value
    else:
        raise ValueError(f"parameter must be one of {SENSITIVITY_PARAMETERS}, got {parameter!r}")
    return inputs, fe_options
