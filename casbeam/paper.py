"""Data of the reference paper, verbatim, and the assumptions that reproduce it.

"Modelling and control of a long flexible guyed structure" (fiberglass rod
bent by a pulling cable, FE modal analysis, H-infinity control).  Everything
here is in SI units.  Values the paper does not state are marked ``None``
(tensions of configurations 4 and 5) until inferred by the modal work.
This module is data only (no solver calls): the computations that reproduce the paper
live in :mod:`casbeam.reproduction` and the control case in :mod:`casbeam.control.paper_case`.

Departures from the printed text (typos) are documented in ``docs/paper.md``:
Table 1's "Cross section diameter 3" is the tip diameter D2; eq. 8's ``D_a``
is ``D_1``; eq. 4's ``beta_3`` is ``beta``.
"""

from __future__ import annotations

import numpy as np

from .beam import Cable, TaperedBeam

__all__ = [
    "TABLE1_BEAM", "CONTROL_BEAM", "CABLE_ANCHOR", "CABLE_STIFFNESS", "TIP_MASS",
    "CONFIG_TENSIONS", "TABLE2", "TABLE2_PLANES", "TABLE3", "RAYLEIGH_SIGMA", "RAYLEIGH_TAU",
    "DESIGN_MODES_RAD_S", "HINF_NORM_OPEN", "HINF_NORM_CLOSED", "table1_beam", "cable",
    "INFERRED_TENSIONS", "REPRODUCED_CABLE_GROUND", "REPRODUCED_TIP_MASS", "VARIANTS",
    "config_tension",
]

#: Table 1 rod: L = 0.965 m, D 8.1 -> 1.5 mm, E = 35 GPa, rho = 2150 kg/m^3.
TABLE1_BEAM = TaperedBeam(length=0.965, d_root=0.0081, d_tip=0.0015, E=35e9, rho=2150.0)

#: Rod of the control experiment: L = 1.185 m, D 8.8 -> 2.0 mm, E = 4.4 GPa, rho = 2000 kg/m^3.
CONTROL_BEAM = TaperedBeam(length=1.185, d_root=0.0088, d_tip=0.0020, E=4.4e9, rho=2000.0)

#: Cable origin (anchor) coordinates (x, y) [m].
CABLE_ANCHOR = (0.040, -0.233)
#: Cable (and in-line sensor) axial stiffness [N/m].
CABLE_STIFFNESS = 1.0e3
#: Accelerometer hanging at the tip [kg].
TIP_MASS = 0.015

#: Cable tension of configurations 1-6 [N]; configs 4 and 5 are not stated in the paper.
CONFIG_TENSIONS: dict[int, float | None] = {1: 0.0, 2: 0.980, 3: 2.015, 4: None, 5: None, 6: 5.000}

_NAN = np.nan
#: Table 2, FE natural frequencies [Hz], rows = modes 1-10, columns = configs 1-6.
TABLE2 = np.array([
    [4.40, 4.42, 4.52, 4.74, 4.97, 5.14],
    [4.40, 5.76, 6.52, 6.87, 7.19, 7.44],
    [16.18, 16.08, 15.41, 14.48, 13.85, 13.49],
    [16.21, 23.99, 28.80, 28.67, 27.83, 26.91],
    [42.14, 41.90, 40.08, 37.71, 36.06, 35.01],
    [42.22, 46.38, 58.91, 63.75, 64.38, 63.28],
    [82.17, 81.87, 79.35, 75.07, 70.84, 68.56],
    [82.29, 81.87, 79.41, 75.69, 72.82, 71.04],
    [136.42, 134.78, 128.15, 122.02, 118.25, 116.60],
    [136.53, 136.07, 133.17, 128.71, 125.24, 123.26],
])
TABLE2.setflags(write=False)

# asterisks of Table 2 ("vibration modes in the XY plane")
_XY = np.array([
    [0, 1, 1, 0, 1, 0, 1, 0, 1, 0],  # config 1
    [0, 1, 0, 1, 0, 1, 1, 0, 1, 0],  # config 2
    [0, 1, 0, 1, 0, 1, 0, 1, 1, 0],  # config 3
    [0, 1, 0, 1, 0, 1, 1, 0, 1, 0],  # config 4
    [0, 1, 0, 1, 0, 1, 1, 0, 1, 0],  # config 5
    [0, 1, 0, 1, 0, 1, 1, 0, 1, 0],  # config 6
], dtype=bool).T
#: Plane of each Table 2 entry: "in-plane" (XY, marked * in the paper) or "out-of-plane".
TABLE2_PLANES = np.where(_XY, "in-plane", "out-of-plane")
TABLE2_PLANES.setflags(write=False)

#: Table 3, measured natural frequencies [Hz]; NaN where the paper notes (i)-(v) "very close" modes.
TABLE3 = np.array([
    [3.30, 2.81, 2.81, 3.28, 3.28, 4.06],
    [_NAN, 6.04, 5.68, 5.49, 6.23, 6.41],
    [16.11, 12.97, 14.28, 13.92, 15.20, 14.80],
    [_NAN, 19.59, 23.80, 25.82, 28.02, 28.21],
    [44.68, 41.38, 40.01, 37.35, 41.56, 41.38],
    [_NAN, 47.61, 53.10, 54.11, 61.34, 61.34],
    [76.17, 91.19, 86.43, 71.50, 74.16, 71.41],
    [_NAN, _NAN, _NAN, _NAN, _NAN, _NAN],
    [112.80, 120.80, 119.92, 119.81, 115.50, 111.30],
    [_NAN, _NAN, _NAN, _NAN, _NAN, 124.40],
])
TABLE3[9, 4] = 125.80
TABLE3.setflags(write=False)

#: Rayleigh damping D = sigma M + tau K (eq. 28).
RAYLEIGH_SIGMA = 1e-5
RAYLEIGH_TAU = 1e-3
#: The two lowest (in-plane) frequencies of config 2 used for the control design [rad/s].
DESIGN_MODES_RAD_S = (36.2, 152.0)
#: Weighted H-infinity norms reported by the paper, open and closed loop.
HINF_NORM_OPEN = 3.8326
HINF_NORM_CLOSED = 0.0613


def table1_beam() -> TaperedBeam:
    """The Table 1 rod (a new reference to the immutable module constant)."""
    return TABLE1_BEAM


def cable(config: int, tension: float | None = None) -> Cable:
    """The cable of configuration ``config`` (1-6), optionally with another tension [N].

    Raises
    ------
    ValueError
        If ``config`` is not 1-6, or its tension is unknown (configs 4, 5) and none is given.
    """
    if config not in CONFIG_TENSIONS:
        raise ValueError(f"config must be one of 1..6, got {config!r}")
    p = CONFIG_TENSIONS[config] if tension is None else tension
    if p is None:
        raise ValueError(f"the paper does not state the tension of config {config}; pass tension=")
    return Cable(anchor=CABLE_ANCHOR, tension=p, stiffness=CABLE_STIFFNESS)


# The "as reproduced" assumption set: the values that reproduce Table 2 (fitted by
# casbeam.reproduction.fit_reproduction, documented in docs/paper.md).

#: Names of the two assumption sets of :func:`casbeam.reproduction.paper_case`.
VARIANTS = ("as_stated", "as_reproduced")

#: Cable tensions of configs 4 and 5 [N], inferred by least squares against Table 2 with the
#: "as_reproduced" assumptions (recomputed by :func:`casbeam.reproduction.fit_reproduction`; between configs 3 and 6).
INFERRED_TENSIONS: dict[int, float] = {4: 3.0710, 5: 4.1374}

#: Dynamic tip mass [kg] that reproduces Table 2 (fitted together with INFERRED_TENSIONS): about
#: a third of the 15 g accelerometer, whose full weight still loads the statics.
REPRODUCED_TIP_MASS = 0.005142

#: Where the "as_reproduced" cable spring is grounded: the clamp (base) at the origin, i.e. the
#: spring acts along the tip-to-base line ("a cable attached to its tip and base", Conclusions).
REPRODUCED_CABLE_GROUND = (0.0, 0.0)


def config_tension(config: int, tensions: dict | None = None) -> float:
    """Cable tension of ``config`` [N]: stated, or inferred (configs 4, 5)."""
    if config not in CONFIG_TENSIONS:
        raise ValueError(f"config must be one of 1..6, got {config!r}")
    if tensions and config in tensions:
        return float(tensions[config])
    t = CONFIG_TENSIONS[config]
    return float(INFERRED_TENSIONS[config] if t is None else t)
