"""Data of the reference paper, verbatim, and its reproduction.

"Modelling and control of a long flexible guyed structure" (fiberglass rod
bent by a pulling cable, FE modal analysis, H-infinity control).  Everything
here is in SI units.  Values the paper does not state are marked ``None``
(tensions of configurations 4 and 5) until inferred by the modal work.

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


# =====================================================================================
# Reproduction of Table 2 (FE natural frequencies) and comparison with Table 3.
# The found assumption set and the remaining error are documented in docs/paper.md.
# =====================================================================================
from dataclasses import dataclass as _dataclass  # noqa: E402
from dataclasses import field as _field  # noqa: E402

__all__ += [
    "INFERRED_TENSIONS",
    "REPRODUCED_CABLE_GROUND",
    "REPRODUCED_TIP_MASS",
    "VARIANTS",
    "PaperCase",
    "TableComparison",
    "compare_tables",
    "config_tension",
    "fit_reproduction",
    "model_modes",
    "paper_case",
    "reproduce_table2",
]

#: Names of the two assumption sets of :func:`paper_case`.
VARIANTS = ("as_stated", "as_reproduced")

#: Cable tensions of configs 4 and 5 [N], inferred by least squares against Table 2 with the
#: "as_reproduced" assumptions (recomputed by :func:`fit_reproduction`; between configs 3 and 6).
INFERRED_TENSIONS: dict[int, float] = {4: 3.0710, 5: 4.1374}

#: Dynamic tip mass [kg] that reproduces Table 2 (fitted together with INFERRED_TENSIONS): about
#: a third of the 15 g accelerometer, whose full weight still loads the statics.
REPRODUCED_TIP_MASS = 0.005142

#: Where the "as_reproduced" cable spring is grounded: the clamp (base) at the origin, i.e. the
#: spring acts along the tip-to-base line ("a cable attached to its tip and base", Conclusions).
REPRODUCED_CABLE_GROUND = (0.0, 0.0)


@_dataclass(frozen=True)
class PaperCase:
    """Inputs of the static and FE stages for one configuration of the paper.

    Attributes
    ----------
    config : int
        Configuration 1-6.
    variant : str
        "as_stated" or "as_reproduced".
    beam : TaperedBeam
    cable : Cable or None
        None for config 1 (0 N: no cable, as the degenerate pairs of Table 2 show).
    static_tip_mass : float
        Tip mass loading the statics [kg].
    fe_options : dict
        Keywords for :func:`casbeam.build_fe_model` (tip_mass, cable_ground, prestress, n_elements).
    """

    config: int
    variant: str
    beam: TaperedBeam
    cable: Cable | None
    static_tip_mass: float
    fe_options: dict = _field(default_factory=dict)

    def solve(self, **options):
        """Static solution (:func:`casbeam.solve_elastica`) of this case."""
        from .elastica import solve_elastica
        return solve_elastica(self.beam, cable=self.cable, tip_mass=self.static_tip_mass,
                              **options)

    def fe_model(self, static=None, **overrides):
        """FE model on the static solution (computed if not given)."""
        from .fem import build_fe_model
        static = self.solve() if static is None else static
        return build_fe_model(static, **{**self.fe_options, **overrides})


def config_tension(config: int, tensions: dict | None = None) -> float:
    """Cable tension of ``config`` [N]: stated, or inferred (configs 4, 5)."""
    if config not in CONFIG_TENSIONS:
        raise ValueError(f"config must be one of 1..6, got {config!r}")
    if tensions and config in tensions:
        return float(tensions[config])
    t = CONFIG_TENSIONS[config]
    return float(INFERRED_TENSIONS[config] if t is None else t)


def paper_case(config: int, variant: str = "as_reproduced", *, n_elements: int = 10,
               tip_mass: float | None = None, tensions: dict | None = None) -> PaperCase:
    """Inputs of configuration ``config`` under an assumption set.

    Parameters
    ----------
    config : int
        1-6 (tensions 0, 0.980, 2.015, inferred, inferred, 5.000 N).
    variant : {"as_stated", "as_reproduced"}
        "as_stated": Table 1 rod, 15 g tip mass in statics and dynamics, cable spring
        (1 kN/m) grounded at the cable anchor.  "as_reproduced": the same statics, but a
        dynamic tip mass of :data:`REPRODUCED_TIP_MASS` and the spring grounded at the base
        (:data:`REPRODUCED_CABLE_GROUND`); reproduces Table 2 to 1.7 % RMS.
    n_elements : int
        FE mesh (paper: 10).
    tip_mass : float, optional
        Override of the dynamic tip mass [kg].
    tensions : dict, optional
        Override tensions {config: N}.

    Returns
    -------
    PaperCase

    Examples
    --------
    >>> from casbeam import paper
    >>> paper.paper_case(2, "as_stated").cable.tension
    0.98
    """
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
    T = config_tension(config, tensions)
    cab = None if T == 0.0 else Cable(anchor=CABLE_ANCHOR, tension=T, stiffness=CABLE_STIFFNESS)
    if variant == "as_stated":
        opts = {"tip_mass": TIP_MASS, "cable_ground": "anchor"}
    else:
        opts = {"tip_mass": REPRODUCED_TIP_MASS, "cable_ground": REPRODUCED_CABLE_GROUND}
    if tip_mass is not None:
        opts["tip_mass"] = tip_mass
    opts.update(prestress=False, n_elements=n_elements)
    return PaperCase(config=config, variant=variant, beam=TABLE1_BEAM, cable=cab,
                     static_tip_mass=TIP_MASS, fe_options=opts)


def model_modes(config: int, variant: str = "as_reproduced", n_modes: int = 16, **case_kw):
    """ModalResult of one configuration (statics + FE + modes)."""
    from .modal import modal_analysis
    case = paper_case(config, variant, **case_kw)
    return modal_analysis(case.fe_model(), n_modes)


def _plane_matched(result, config: int) -> np.ndarray:
    out = np.full(10, np.nan)
    c = config - 1
    for plane in ("in-plane", "out-of-plane"):
        rows = np.flatnonzero(TABLE2_PLANES[:, c] == plane)
        f = np.asarray(result.frequencies_hz)[np.asarray(result.planes) == plane]
        if f.size < rows.size:
            raise ValueError(f"config {config}: only {f.size} {plane} modes among the computed "
                             f"ones, need {rows.size}; raise n_modes")
        out[rows] = f[:rows.size]
    return out


def reproduce_table2(variant: str = "as_reproduced", *, n_elements: int = 10,
                     tip_mass: float | None = None, tensions: dict | None = None) -> np.ndarray:
    """Model counterpart of Table 2, shape (10, 6) [Hz], rows matched to the paper's rows by plane.

    The i-th in-plane model mode of a configuration goes to the i-th row marked "*" (XY)
    of that column of Table 2, the i-th out-of-plane mode to the i-th unmarked row.

    Parameters
    ----------
    variant : {"as_stated", "as_reproduced"}
        See :func:`paper_case`.
    n_elements, tip_mass, tensions
        Passed to :func:`paper_case`.

    Examples
    --------
    >>> from casbeam import paper
    >>> t = paper.reproduce_table2("as_reproduced")      # doctest: +SKIP
    >>> paper.compare_tables(t).rms_percent < 2.0        # doctest: +SKIP
    True
    """
    cols = [_plane_matched(model_modes(c, variant, 16, n_elements=n_elements, tip_mass=tip_mass,
                                       tensions=tensions), c) for c in range(1, 7)]
    return np.stack(cols, axis=1)


@_dataclass(frozen=True)
class TableComparison:
    """Percent errors of a (10, 6) model table against a paper table (NaN entries skipped).

    Attributes
    ----------
    model, reference : ndarray (10, 6)
        Model and paper frequencies [Hz].
    percent_error : ndarray (10, 6)
        ``100 (model / reference - 1)``, NaN where the reference has no value.
    rms_percent : float
        RMS over all available entries.
    rms_per_config : ndarray (6,)
    rms_per_mode : ndarray (10,)
        NaN for a row without any reference value.
    max_abs_percent : float
    n_entries : int
    """

    model: np.ndarray
    reference: np.ndarray
    percent_error: np.ndarray
    rms_percent: float
    rms_per_config: np.ndarray
    rms_per_mode: np.ndarray
    max_abs_percent: float
    n_entries: int

    def table(self) -> str:
        """Plain-text table: model [Hz] (percent error) per mode and config."""
        lines = ["mode " + "".join(f"{'config ' + str(c):>20}" for c in range(1, 7))]
        for i in range(10):
            cells = []
            for j in range(6):
                e = self.percent_error[i, j]
                txt = "   n/a" if np.isnan(e) else f"{e:+6.2f}"
                cells.append(f"{self.model[i, j]:9.2f} ({txt}%)")
            lines.append(f"{i + 1:4d} " + " ".join(f"{c:>19}" for c in cells))
        lines.append(f"RMS {self.rms_percent:.2f} % over {self.n_entries} entries, max |e| "
                     f"{self.max_abs_percent:.2f} %")
        return "\n".join(lines)


def _rms(a, axis=None):
    with np.errstate(invalid="ignore"):
        n = np.sum(~np.isnan(a), axis=axis)
        s = np.nansum(a**2, axis=axis)
        return np.where(n > 0, np.sqrt(s / np.maximum(n, 1)), np.nan)


def compare_tables(model, reference=None) -> TableComparison:
    """Compare a (10, 6) plane-matched model table with Table 2 (default) or Table 3.

    Table 3 (measured) has no plane marks; its rows are taken to be in the planes of the
    same rows of Table 2 (the paper's text describes the modes in that order).
    """
    m = np.asarray(model, dtype=float)
    ref = TABLE2 if reference is None else np.asarray(reference, dtype=float)
    if m.shape != (10, 6) or ref.shape != (10, 6):
        raise ValueError(f"model and reference must have shape (10, 6), got {m.shape}, "
                         f"{ref.shape}")
    err = 100.0 * (m / ref - 1.0)
    return TableComparison(model=m, reference=ref, percent_error=err,
                           rms_percent=float(_rms(err)), rms_per_config=_rms(err, axis=0),
                           rms_per_mode=_rms(err, axis=1),
                           max_abs_percent=float(np.nanmax(np.abs(err))),
                           n_entries=int(np.sum(~np.isnan(err))))


def fit_reproduction(n_elements: int = 10) -> dict:
    """Re-run the least-squares fit of the dynamic tip mass and the tensions of configs 4, 5.

    Minimises the percent errors of all 60 Table 2 entries under the "as_reproduced"
    assumptions (spring grounded at the base, stated E, diameters, cable stiffness,
    15 g in the statics) over (tip mass, T4, T5).

    Returns
    -------
    dict with "tip_mass" [kg], "tensions" {4: N, 5: N}, "rms_percent", "max_abs_percent".
    """
    from scipy.optimize import least_squares

    def resid(q):
        t = reproduce_table2("as_reproduced", n_elements=n_elements, tip_mass=q[0],
                             tensions={4: q[1], 5: q[2]})
        return (t / TABLE2 - 1.0).ravel()

    sol = least_squares(resid, [REPRODUCED_TIP_MASS, INFERRED_TENSIONS[4], INFERRED_TENSIONS[5]],
                        bounds=([0.0, 0.5, 0.5], [0.03, 6.0, 6.0]), x_scale=[2e-3, 0.5, 0.5],
                        diff_step=1e-4)
    return {"tip_mass": float(sol.x[0]),
            "tensions": {4: float(sol.x[1]), 5: float(sol.x[2])},
            "rms_percent": float(100 * np.sqrt(np.mean(sol.fun**2))),
            "max_abs_percent": float(100 * np.max(np.abs(sol.fun)))}
