"""Compatibility module: the beam plant, damping, actuator, sensor, modal reduction, design weights and the paper's plant.

The code lives in the subpackage :mod:`casbeam.control` (one module per concern); this module
re-exports the names it used to define, so ``from casbeam.statespace import ...`` keeps working.
"""

from .control import (  # noqa: F401
    Actuator,
    BeamPlant,
    DesignProblem,
    DesignWeights,
    ModalDamping,
    RayleighDamping,
    SecondOrderModel,
    Sensor,
    append_actuator,
    beam_plant,
    design_plant,
    modal_reduce,
    paper_fe_model,
    paper_plant,
    plant_from_arrays,
    plant_from_control,
    plant_to_control,
    structural_model,
)
from .control._linalg import _abcd  # noqa: F401  (used by older callers)

__all__ = [
    "Actuator",
    "BeamPlant",
    "DesignProblem",
    "DesignWeights",
    "ModalDamping",
    "RayleighDamping",
    "SecondOrderModel",
    "Sensor",
    "append_actuator",
    "beam_plant",
    "design_plant",
    "modal_reduce",
    "paper_fe_model",
    "paper_plant",
    "plant_from_arrays",
    "plant_from_control",
    "plant_to_control",
    "structural_model",
]
