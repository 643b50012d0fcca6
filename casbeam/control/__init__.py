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
``export``         save/load a controller (.npz, .mat, .json), discretisation (ZOH, Tustin)
``plots``          the paper's Figures 9-12 and the robustness figure
"""

from importlib import import_module as _imp

_MODULES = ("components", "plant", "weights", "disturbances", "simulation", "metrics",
            "design", "paper_case", "robustness", "robust", "export", "plots")

__all__ = []
for _name in _MODULES:
    _mod = _imp(f".{_name}", __name__)
    for _sym in getattr(_mod, "__all__", ()):
        globals()[_sym] = getattr(_mod, _sym)
        __all__.append(_sym)

del _imp, _name, _mod, _sym
