"""Exact frequency sensitivities, parameter studies and calibration.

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
this.  One module per concern, each building only on the ones above it:

``core``         :func:`frequency_sensitivity`, mode-shape derivatives, degenerate pairs
``studies``      :func:`parameter_study`, :func:`tension_sweep`, :func:`parameter_map`
``plots``        plots of studies and of 3D mode shapes
``calibration``  :func:`calibrate`, :func:`predict`, the paper's calibration
``crossval``     model selection by cross-validation, error bars, prediction intervals
``tension``      :func:`identify_tension` and :func:`tension_for_tip` (built on calibration)
"""

from .calibration import (
    CalibrationCase,
    CalibrationResult,
    PaperCalibration,
    Prediction,
    calibrate,
    calibrate_paper,
    predict,
)
from .core import (
    GAP_RTOL,
    SENSITIVITY_PARAMETERS,
    TUBE_SENSITIVITY_PARAMETERS,
    FrequencySensitivity,
    ModeShapeSensitivity,
    frequency_sensitivities,
    frequency_sensitivity,
    mode_shape_sensitivity,
)
from .plots import (
    plot_mode_shape_3d,
    plot_study_frequencies,
    plot_study_sensitivities,
    plot_study_shapes,
)
from .crossval import (
    BASE_PARAMETERS,
    CANDIDATES,
    CHOSEN,
    PLAUSIBLE,
    RESOLUTION_HZ,
    CrossValidation,
    PredictionIntervals,
    all_splits,
    chosen_options,
    cross_validate,
    prediction_intervals,
    profile_likelihood,
    relative_noise,
    residual_patterns,
    split_study,
)
from .studies import StudyMap, StudyResult, parameter_map, parameter_study, tension_sweep
from .tension import TensionEstimate, TipPositioning, identify_tension, tension_for_tip

__all__ = [
    # core
    "GAP_RTOL", "SENSITIVITY_PARAMETERS", "TUBE_SENSITIVITY_PARAMETERS",
    "FrequencySensitivity", "ModeShapeSensitivity",
    "frequency_sensitivities", "frequency_sensitivity", "mode_shape_sensitivity",
    # studies
    "StudyMap", "StudyResult", "parameter_map", "parameter_study", "tension_sweep",
    # plots
    "plot_mode_shape_3d", "plot_study_frequencies", "plot_study_sensitivities",
    "plot_study_shapes",
    # calibration
    "CalibrationCase", "CalibrationResult", "PaperCalibration", "Prediction", "calibrate",
    "calibrate_paper", "predict",
    # crossval
    "BASE_PARAMETERS", "CANDIDATES", "CHOSEN", "PLAUSIBLE", "RESOLUTION_HZ", "CrossValidation",
    "PredictionIntervals", "all_splits", "chosen_options", "cross_validate",
    "prediction_intervals", "profile_likelihood", "relative_noise", "residual_patterns",
    "split_study",
    # tension
    "TensionEstimate", "TipPositioning", "identify_tension", "tension_for_tip",
]
