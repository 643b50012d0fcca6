"""casbeam: modelling and H-infinity vibration control of cable-guyed tapered beams.

The pipeline, one module per stage (lower stages never import higher ones):

``beam``        geometry, material and loads (:class:`TaperedBeam`, :class:`Cable`)
``elastica``    large-deflection statics as a CasADi collocation BVP (:func:`solve_elastica`)
``fem``         3D beam finite elements on the deformed shape (:func:`build_fe_model`)
``modal``       frequencies, mode shapes, plane classification, MAC tracking
``sensitivity`` exact frequency sensitivities, parameter studies, calibration
``lti``         a small state-space container, python-control conversion
``hinf``        H-infinity norm, Riccati and LMI synthesis, weights
``control``     the beam plant, design weights, controller design for any rod, simulation,
                metrics, robustness, controller export (``statespace`` and ``simulate``
                are its compatibility aliases)
``paper``       the reference paper's data and its reproduction
"""

from importlib import import_module as _imp

__version__ = "0.1.0"

_STAGES = (
    "_threads", "errors", "beam", "elastica", "fem", "modal", "sensitivity", "lti", "hinf",
    "control", "plotting", "io",
)

__all__ = ["__version__", "paper"]
for _name in _STAGES:
    _mod = _imp(f".{_name}", __name__)
    for _sym in getattr(_mod, "__all__", ()):
        globals()[_sym] = getattr(_mod, _sym)
        __all__.append(_sym)

from . import paper  # noqa: E402  (data module, imported after the stages it uses)
from . import simulate, statespace  # noqa: E402,F401  (compatibility aliases of control)

del _imp, _name, _mod, _sym
