"""The control layer: beam plant, design weights, H-infinity design, simulation, metrics.

Modules (lower ones never import higher ones):

``components``     damping models, the cable actuator, the sensor
``plant``          :class:`BeamPlant` from an FE model or plain arrays, modal reduction
``weights``        :class:`DesignWeights`, weights derived from a rod's modes, the generalized plant
``disturbances``   impulses, force series, band-limited noise
``simulation``     closed loop, exact linear and nonlinear (dead zone, slack cable) simulation
``metrics``        settling time, RMS, H2/H-infinity norms, loop margins
``design``         :func:`design_controller` and :func:`evaluate_design` for any rod
``paper_case``     the paper's design case, one caller of the generic API
``robustness``     one controller over tensions, the taut-cable pretension, tension schedules
``robust``         one fixed-order multi-model H-infinity controller over a tension range
``verification``   the gate every controller passes: margins, RMS, compliance, slack, sampling
``lqg``            the LQG (H2-optimal) yardstick at equal actuator force
``discretize``     sampled controllers (ZOH, Tustin, prewarp), checked on the sampled loop
``export``         save/load a controller (.npz, .mat, .json)
``plots``          the paper's Figures 9-12 and the robustness figure
"""

from .components import (
    Actuator as Actuator,
    ModalDamping as ModalDamping,
    RayleighDamping as RayleighDamping,
    Sensor as Sensor,
)
from .plant import (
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
)
from .weights import (
    derive_weights as derive_weights,
    DesignProblem as DesignProblem,
    DesignWeights as DesignWeights,
    design_plant as design_plant,
)
from .disturbances import (
    Disturbance as Disturbance,
    band_limited_noise as band_limited_noise,
    impulse_disturbance as impulse_disturbance,
    random_disturbance as random_disturbance,
    series_disturbance as series_disturbance,
)
from .simulation import (
    ClosedLoop as ClosedLoop,
    SimulationResult as SimulationResult,
    TimeResponse as TimeResponse,
    closed_loop as closed_loop,
    simulate_closed_loop as simulate_closed_loop,
    simulate_linear as simulate_linear,
)
from .metrics import (
    ResponseMetrics as ResponseMetrics,
    h2_norm as h2_norm,
    loop_margins as loop_margins,
    response_metrics as response_metrics,
    settling_time as settling_time,
)
from .design import (
    ControllerDesign as ControllerDesign,
    DesignEvaluation as DesignEvaluation,
    design_controller as design_controller,
    evaluate_design as evaluate_design,
)
from .paper_case import (
    DesignCaseResult as DesignCaseResult,
    PAPER_TARGETS as PAPER_TARGETS,
    paper_design_case as paper_design_case,
    paper_fe_model as paper_fe_model,
    paper_plant as paper_plant,
    paper_weights as paper_weights,
)
from .robustness import (
    PretensionResult as PretensionResult,
    RobustnessResult as RobustnessResult,
    ScheduleResult as ScheduleResult,
    min_pretension_taut as min_pretension_taut,
    robustness_sweep as robustness_sweep,
    tension_schedule as tension_schedule,
)
from .robust import (
    ROBUST_TARGETS as ROBUST_TARGETS,
    RangeCheck as RangeCheck,
    RobustDesign as RobustDesign,
    TensionMetrics as TensionMetrics,
    check_tensions as check_tensions,
    robust_controller as robust_controller,
    robust_min_pretension as robust_min_pretension,
)
from .verification import (
    DESIGN_TARGETS as DESIGN_TARGETS,
    ControllerVerification as ControllerVerification,
    verify_controller as verify_controller,
)
from .lqg import (
    SENSOR_NOISE as SENSOR_NOISE,
    SENSOR_NOISE_RATIO as SENSOR_NOISE_RATIO,
    LQGController as LQGController,
    LQGYardstick as LQGYardstick,
    lqg_controller as lqg_controller,
    lqg_efficiency as lqg_efficiency,
    lqg_yardstick as lqg_yardstick,
)
from .discretize import (
    DiscreteController as DiscreteController,
    discretize_controller as discretize_controller,
)
from .export import (
    StoredController as StoredController,
    load_controller as load_controller,
    load_hinf_result as load_hinf_result,
    save_controller as save_controller,
)
from .plots import (
    plot_impulse as plot_impulse,
    plot_random as plot_random,
    plot_robustness as plot_robustness,
    plot_singular_values as plot_singular_values,
    plot_weights as plot_weights,
)

__all__ = [
    # components
    "Actuator", "ModalDamping", "RayleighDamping", "Sensor",
    # plant
    "rod_plant", "BeamPlant", "SecondOrderModel", "append_actuator", "beam_plant", "modal_reduce",
    "plant_from_arrays", "plant_from_control", "plant_to_control", "structural_model",
    # weights
    "derive_weights", "DesignProblem", "DesignWeights", "design_plant",
    # disturbances
    "Disturbance", "band_limited_noise", "impulse_disturbance", "random_disturbance",
    "series_disturbance",
    # simulation
    "ClosedLoop", "SimulationResult", "TimeResponse", "closed_loop", "simulate_closed_loop",
    "simulate_linear",
    # metrics
    "ResponseMetrics", "h2_norm", "loop_margins", "response_metrics", "settling_time",
    # design
    "ControllerDesign", "DesignEvaluation", "design_controller", "evaluate_design",
    # paper_case
    "DesignCaseResult", "PAPER_TARGETS", "paper_design_case", "paper_fe_model", "paper_plant",
    "paper_weights",
    # robustness
    "PretensionResult", "RobustnessResult", "ScheduleResult", "min_pretension_taut",
    "robustness_sweep", "tension_schedule",
    # robust
    "ROBUST_TARGETS", "RangeCheck", "RobustDesign", "TensionMetrics", "check_tensions", "robust_controller",
    "robust_min_pretension",
    # verification, lqg
    "DESIGN_TARGETS", "ControllerVerification", "verify_controller", "SENSOR_NOISE", "SENSOR_NOISE_RATIO",
    "LQGController", "LQGYardstick", "lqg_controller", "lqg_efficiency", "lqg_yardstick",
    # discretize, export
    "DiscreteController", "StoredController", "discretize_controller", "load_controller",
    "save_controller",
    # plots
    "plot_impulse", "plot_random", "plot_robustness", "plot_singular_values", "plot_weights",
]
