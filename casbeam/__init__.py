"""casbeam: modelling and H-infinity vibration control of cable-guyed tapered beams.

The pipeline, one module per stage (lower stages never import higher ones; see
``docs/architecture.md``):

- ``beam``: geometry, material and loads (:class:`TaperedBeam`, :class:`Cable`)
- ``elastica``: large-deflection statics as a CasADi collocation BVP (:func:`solve_elastica`)
- ``fem``: 3D beam finite elements on the deformed shape (:func:`build_fe_model`)
- ``modal``: frequencies, mode shapes, plane classification, MAC tracking
- ``sensitivity``: exact frequency sensitivities, parameter studies, calibration
- ``lti``: a small state-space container, LTI verbs (``casbeam.lti.series``, ...),
  python-control conversion
- ``hinf``: H-infinity norm, Riccati and LMI synthesis, weights
- ``control``: the beam plant, design weights, verified controller design for any rod,
  simulation, metrics, robustness, controller export
- ``paper``: the reference paper's data (no computation)
- ``reproduction``: the paper's configurations through the generic stages, Table 2
- ``report``: ``casbeam reproduce`` and ``casbeam design`` (the top: nothing imports it)
- ``io``: ``casbeam.io.save`` / ``casbeam.io.load`` of results

The names below are the pipeline's entry points and result types; everything else lives in
its stage's module (``casbeam.lti.feedback``, ``casbeam.elastica.PARAMETERS``, ...).
"""

from ._version import __version__ as __version__

# BLAS threads
from ._threads import (
    get_threads as get_threads,
    set_threads as set_threads,
    blas_threads as blas_threads,
)

# errors and warnings
from .errors import (
    AccuracyWarning as AccuracyWarning,
    AssumptionError as AssumptionError,
    CasbeamError as CasbeamError,
    CasbeamWarning as CasbeamWarning,
    DesignError as DesignError,
    DesignWarning as DesignWarning,
    ConvergenceError as ConvergenceError,
    InaccurateSolutionWarning as InaccurateSolutionWarning,
    NoEquilibriumError as NoEquilibriumError,
    SynthesisError as SynthesisError,
    UnitsWarning as UnitsWarning,
    UnstableSystemWarning as UnstableSystemWarning,
    UnstableEquilibriumWarning as UnstableEquilibriumWarning,
)

# geometry, material, cable
from .beam import (
    TaperedBeam as TaperedBeam,
    Cable as Cable,
)

# statics
from .elastica import (
    ElasticaState as ElasticaState,
    ElasticaSolution as ElasticaSolution,
    ElasticaSensitivity as ElasticaSensitivity,
    ElasticaSweep as ElasticaSweep,
    ErrorEstimate as ErrorEstimate,
    solve_elastica as solve_elastica,
    solve_elastica_sweep as solve_elastica_sweep,
)

# finite elements
from .fem import (
    FEModel as FEModel,
    StaticNotConvergedError as StaticNotConvergedError,
    build_fe_model as build_fe_model,
    build_fe_model_from_geometry as build_fe_model_from_geometry,
    fe_matrix_derivatives as fe_matrix_derivatives,
)

# modes
from .modal import (
    ModalResult as ModalResult,
    ModeTracks as ModeTracks,
    modal_analysis as modal_analysis,
    track_modes as track_modes,
)

# sensitivities, studies, calibration
from .sensitivity import (
    SENSITIVITY_PARAMETERS as SENSITIVITY_PARAMETERS,
    FrequencySensitivity as FrequencySensitivity,
    ModeShapeSensitivity as ModeShapeSensitivity,
    frequency_sensitivities as frequency_sensitivities,
    frequency_sensitivity as frequency_sensitivity,
    mode_shape_sensitivity as mode_shape_sensitivity,
    StudyMap as StudyMap,
    StudyResult as StudyResult,
    parameter_map as parameter_map,
    parameter_study as parameter_study,
    tension_sweep as tension_sweep,
    plot_mode_shape_3d as plot_mode_shape_3d,
    plot_study_frequencies as plot_study_frequencies,
    plot_study_sensitivities as plot_study_sensitivities,
    plot_study_shapes as plot_study_shapes,
    CalibrationCase as CalibrationCase,
    CrossValidation as CrossValidation,
    PredictionIntervals as PredictionIntervals,
    cross_validate as cross_validate,
    prediction_intervals as prediction_intervals,
    CalibrationResult as CalibrationResult,
    PaperCalibration as PaperCalibration,
    Prediction as Prediction,
    calibrate as calibrate,
    calibrate_paper as calibrate_paper,
    predict as predict,
    TensionEstimate as TensionEstimate,
    TipPositioning as TipPositioning,
    identify_tension as identify_tension,
    tension_for_tip as tension_for_tip,
)

# state-space container
from .lti import (
    LTISystem as LTISystem,
)

# H-infinity
from .hinf import (
    HinfResult as HinfResult,
    LMIDesign as LMIDesign,
    MultiModelResult as MultiModelResult,
    StructuredResult as StructuredResult,
    balanced_truncation as balanced_truncation,
    disturbance_rejection_plant as disturbance_rejection_plant,
    h2hinfsyn as h2hinfsyn,
    highpass_weight as highpass_weight,
    hinfnorm as hinfnorm,
    hinfnorm_bracket as hinfnorm_bracket,
    NormBracket as NormBracket,
    hinfsyn as hinfsyn,
    hinfsyn_lmi as hinfsyn_lmi,
    hinfsyn_multimodel as hinfsyn_multimodel,
    hinfsyn_multimodel_output as hinfsyn_multimodel_output,
    hinfsyn_regional as hinfsyn_regional,
    hinfsyn_riccati as hinfsyn_riccati,
    hinfsyn_state_feedback as hinfsyn_state_feedback,
    hinfstruct as hinfstruct,
    lowpass_weight as lowpass_weight,
    makeweight as makeweight,
    mixed_sensitivity_plant as mixed_sensitivity_plant,
    multimodel_state_feedback as multimodel_state_feedback,
    performance_weight as performance_weight,
)

# control
from .control import (
    Actuator as Actuator,
    ModalDamping as ModalDamping,
    RayleighDamping as RayleighDamping,
    Sensor as Sensor,
    rod_plant as rod_plant,
    BeamPlant as BeamPlant,
    SecondOrderModel as SecondOrderModel,
    append_actuator as append_actuator,
    beam_plant as beam_plant,
    modal_reduce as modal_reduce,
    plant_from_arrays as plant_from_arrays,
    plant_from_control as plant_from_control,
    plant_to_control as plant_to_control,
    structural_model as structural_model,
    derive_weights as derive_weights,
    DesignProblem as DesignProblem,
    DesignWeights as DesignWeights,
    design_plant as design_plant,
    Disturbance as Disturbance,
    band_limited_noise as band_limited_noise,
    impulse_disturbance as impulse_disturbance,
    random_disturbance as random_disturbance,
    series_disturbance as series_disturbance,
    ClosedLoop as ClosedLoop,
    SimulationResult as SimulationResult,
    TimeResponse as TimeResponse,
    closed_loop as closed_loop,
    simulate_closed_loop as simulate_closed_loop,
    simulate_linear as simulate_linear,
    ResponseMetrics as ResponseMetrics,
    h2_norm as h2_norm,
    loop_margins as loop_margins,
    response_metrics as response_metrics,
    settling_time as settling_time,
    ControllerDesign as ControllerDesign,
    DesignEvaluation as DesignEvaluation,
    design_controller as design_controller,
    evaluate_design as evaluate_design,
    DesignCaseResult as DesignCaseResult,
    PAPER_TARGETS as PAPER_TARGETS,
    paper_design_case as paper_design_case,
    paper_fe_model as paper_fe_model,
    paper_plant as paper_plant,
    paper_weights as paper_weights,
    PretensionResult as PretensionResult,
    RobustnessResult as RobustnessResult,
    ScheduleResult as ScheduleResult,
    min_pretension_taut as min_pretension_taut,
    robustness_sweep as robustness_sweep,
    tension_schedule as tension_schedule,
    ROBUST_TARGETS as ROBUST_TARGETS,
    RangeCheck as RangeCheck,
    RobustDesign as RobustDesign,
    TensionMetrics as TensionMetrics,
    check_tensions as check_tensions,
    robust_controller as robust_controller,
    robust_min_pretension as robust_min_pretension,
    DESIGN_TARGETS as DESIGN_TARGETS,
    ControllerVerification as ControllerVerification,
    verify_controller as verify_controller,
    LQGController as LQGController,
    LQGYardstick as LQGYardstick,
    lqg_controller as lqg_controller,
    lqg_efficiency as lqg_efficiency,
    lqg_yardstick as lqg_yardstick,
    DiscreteController as DiscreteController,
    StoredController as StoredController,
    discretize_controller as discretize_controller,
    load_controller as load_controller,
    load_hinf_result as load_hinf_result,
    save_controller as save_controller,
    plot_impulse as plot_impulse,
    plot_random as plot_random,
    plot_robustness as plot_robustness,
    plot_singular_values as plot_singular_values,
    plot_weights as plot_weights,
)

# plots
from .plotting import (
    plot_frequency_branches as plot_frequency_branches,
    plot_shape as plot_shape,
    plot_shapes as plot_shapes,
    plot_tip_path as plot_tip_path,
)

# stage modules, for the names that stay in them (casbeam.lti.series, casbeam.io.save, ...)
from . import (  # noqa: E402
    beam as beam,
    control as control,
    elastica as elastica,
    errors as errors,
    fem as fem,
    hinf as hinf,
    io as io,
    lti as lti,
    modal as modal,
    paper as paper,
    plotting as plotting,
    reproduction as reproduction,
    sensitivity as sensitivity,
)

__all__ = [
    "__version__",
    # _threads
    "get_threads", "set_threads", "blas_threads",
    # errors
    "AccuracyWarning", "AssumptionError", "CasbeamError", "CasbeamWarning", "DesignError", "DesignWarning", "ConvergenceError",
    "InaccurateSolutionWarning", "NoEquilibriumError", "SynthesisError", "UnitsWarning", "UnstableSystemWarning",
    "UnstableEquilibriumWarning",
    # beam
    "TaperedBeam", "Cable",
    # elastica
    "ElasticaState", "ElasticaSolution", "ElasticaSensitivity", "ElasticaSweep", "ErrorEstimate",
    "solve_elastica", "solve_elastica_sweep",
    # fem
    "FEModel", "StaticNotConvergedError", "build_fe_model", "build_fe_model_from_geometry",
    "fe_matrix_derivatives",
    # modal
    "ModalResult", "ModeTracks", "modal_analysis", "track_modes",
    # sensitivity
    "SENSITIVITY_PARAMETERS", "FrequencySensitivity", "ModeShapeSensitivity",
    "frequency_sensitivities", "frequency_sensitivity", "mode_shape_sensitivity", "StudyMap",
    "StudyResult", "parameter_map", "parameter_study", "tension_sweep", "plot_mode_shape_3d",
    "plot_study_frequencies", "plot_study_sensitivities", "plot_study_shapes",
    "CalibrationCase", "CrossValidation", "PredictionIntervals", "cross_validate",
    "prediction_intervals",
    "CalibrationResult", "PaperCalibration", "Prediction", "calibrate", "calibrate_paper",
    "predict", "TensionEstimate", "TipPositioning", "identify_tension", "tension_for_tip",
    # lti
    "LTISystem",
    # hinf
    "HinfResult", "LMIDesign", "MultiModelResult", "StructuredResult", "balanced_truncation",
    "disturbance_rejection_plant", "h2hinfsyn", "highpass_weight", "hinfnorm", "hinfnorm_bracket",
    "NormBracket", "hinfsyn", "hinfsyn_lmi", "hinfsyn_multimodel", "hinfsyn_multimodel_output",
    "hinfsyn_regional", "hinfsyn_riccati", "hinfsyn_state_feedback", "hinfstruct",
    "lowpass_weight", "makeweight", "mixed_sensitivity_plant", "multimodel_state_feedback",
    "performance_weight",
    # control
    "Actuator", "ModalDamping", "RayleighDamping", "Sensor", "rod_plant", "BeamPlant",
    "SecondOrderModel", "append_actuator", "beam_plant", "modal_reduce", "plant_from_arrays",
    "plant_from_control", "plant_to_control", "structural_model", "derive_weights",
    "DesignProblem", "DesignWeights", "design_plant", "Disturbance", "band_limited_noise",
    "impulse_disturbance", "random_disturbance", "series_disturbance", "ClosedLoop",
    "SimulationResult", "TimeResponse", "closed_loop", "simulate_closed_loop", "simulate_linear",
    "ResponseMetrics", "h2_norm", "loop_margins", "response_metrics", "settling_time",
    "ControllerDesign", "DesignEvaluation", "design_controller", "evaluate_design", "DesignCaseResult",
    "PAPER_TARGETS", "paper_design_case", "paper_fe_model", "paper_plant", "paper_weights",
    "PretensionResult", "RobustnessResult", "ScheduleResult", "min_pretension_taut",
    "robustness_sweep", "tension_schedule", "ROBUST_TARGETS", "RangeCheck", "RobustDesign", "TensionMetrics",
    "check_tensions", "robust_controller", "robust_min_pretension", "DESIGN_TARGETS", "ControllerVerification", "verify_controller",
    "LQGController", "LQGYardstick", "lqg_controller", "lqg_efficiency", "lqg_yardstick",
    "DiscreteController",
    "StoredController", "discretize_controller", "load_controller",
    "load_hinf_result", "save_controller",
    "plot_impulse", "plot_random", "plot_robustness", "plot_singular_values", "plot_weights",
    # plotting
    "plot_frequency_branches", "plot_shape", "plot_shapes", "plot_tip_path",
    # modules
    "beam", "control", "elastica", "errors", "fem", "hinf", "io", "lti", "modal", "paper",
    "plotting", "reproduction", "sensitivity",
]
