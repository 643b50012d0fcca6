"""The paper's modal reproduction: its configurations as inputs of the generic stages,
Table 2 recomputed, and model tables compared with Tables 2 and 3.

This module is one caller of the generic API (statics, FE, modes), like any user script;
the paper's numbers come from :mod:`casbeam.paper` (data only).  The assumption sets
("as_stated", "as_reproduced") and the remaining error are documented in ``docs/paper.md``;
the paper's control case is :mod:`casbeam.control.paper_case` and the whole report is
:func:`casbeam.report.reproduce`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .beam import Cable, TaperedBeam
from .elastica import solve_elastica
from .fem import build_fe_model
from .modal import modal_analysis
from .paper import (
    CABLE_ANCHOR,
    CABLE_STIFFNESS,
    INFERRED_TENSIONS,
    REPRODUCED_CABLE_GROUND,
    REPRODUCED_TIP_MASS,
    TABLE1_BEAM,
    TABLE2,
    TABLE2_PLANES,
    TIP_MASS,
    VARIANTS,
    config_tension,
)

__all__ = ["PaperCase", "TableComparison", "compare_tables", "fit_reproduction", "model_modes",
           "paper_case", "reproduce_table2"]


@dataclass(frozen=True)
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
    fe_options: dict = field(default_factory=dict)

    def solve(self, **options):
        """Static solution (:func:`casbeam.solve_elastica`) of this case."""
        return solve_elastica(self.beam, cable=self.cable, tip_mass=self.static_tip_mass,
                              **options)

    def fe_model(self, static=None, **overrides):
        """FE model on the static solution (computed if not given)."""
        static = self.solve() if static is None else static
        return build_fe_model(static, **{**self.fe_options, **overrides})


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
    >>> from casbeam import reproduction
    >>> reproduction.paper_case(2, "as_stated").cable.tension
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
    >>> from casbeam import reproduction
    >>> t = reproduction.reproduce_table2("as_reproduced")      # doctest: +SKIP
    >>> reproduction.compare_tables(t).rms_percent < 2.0        # doctest: +SKIP
    True
    """
    cols = [_plane_matched(model_modes(c, variant, 16, n_elements=n_elements, tip_mass=tip_mass,
                                       tensions=tensions), c) for c in range(1, 7)]
    return np.stack(cols, axis=1)


@dataclass(frozen=True)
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
    from scipy.optimize import least_squares  # lazily: scipy.optimize is slow to import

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
