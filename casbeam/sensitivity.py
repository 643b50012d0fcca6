"""Exact frequency sensitivities, parameter studies and calibration (issue 4).

The whole chain ``parameter -> elastica -> deformed mesh -> K, M -> eigenvalues`` is
differentiated exactly:

1. the static solution's derivative ``d(x, y, F, m)/dp`` comes from the implicit
   function theorem on the CasADi collocation residual
   (:meth:`casbeam.ElasticaSolution.sensitivity`), evaluated at the FE node arc
   lengths (node coordinates) and at the element Gauss points (internal forces for
   the prestress term);
2. these are chained into ``dK/dp, dM/dp`` by :func:`casbeam.fe_matrix_derivatives`
   (complex step through the assembly, exact to rounding), together with the
   direct dependence of the element matrices on ``E, rho, nu, D``, tip mass, cable
   stiffness/tension/anchor;
3. for a simple eigenvalue with mass-normalised ``phi``
   ``d lambda = phi^T (dK - lambda dM) phi`` and, with ``f = sqrt(lambda) / (2 pi)``,
   ``df = d lambda / (8 pi^2 f)``.

Repeated eigenvalues (the XY/XZ pairs of a straight rod) are not differentiable in
the ordinary sense; for a cluster of relative width below ``gap_rtol`` the
directional derivatives are the eigenvalues of the projected matrix
``Phi_g^T (dK - lambda dM) Phi_g`` (sorted ascending and assigned to the cluster's
modes in ascending order: the one-sided derivative for an increasing parameter).
Such clusters are listed in :attr:`FrequencySensitivity.degenerate_groups`.

Parameter studies (:func:`parameter_study`, :func:`tension_sweep`,
:func:`parameter_map`) and inverse problems (:func:`calibrate`,
:func:`calibrate_paper`, :func:`identify_tension`, :func:`tension_for_tip`) build on
this; their implementation lives in ``casbeam._studies`` (+ ``_study_plots``) and
``casbeam._calibration`` (+ ``_tension``), and the sensitivities themselves in
``casbeam._sensitivity_core`` (which they build on, so this public module imports them all
without an import cycle).
"""

from . import _calibration, _sensitivity_core, _studies, _study_plots, _tension
from ._sensitivity_core import (  # noqa: F401  (private helpers kept importable here)
    GAP_RTOL,
    SENSITIVITY_PARAMETERS,
    FrequencySensitivity,
    ModeShapeSensitivity,
    _check_fe_options,
    _get_parameter,
    _set_parameter,
    _static_inputs,
    _static_options,
    frequency_sensitivities,
    frequency_sensitivity,
    mode_shape_sensitivity,
)

__all__ = list(_sensitivity_core.__all__)

for _mod in (_studies, _study_plots, _calibration, _tension):
    for _name in _mod.__all__:
        globals()[_name] = getattr(_mod, _name)
    __all__ += list(_mod.__all__)
del _mod, _name
