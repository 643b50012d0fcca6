"""Model selection by cross-validation, error bars and prediction intervals (paper, Table 3).

Builds on :mod:`casbeam.sensitivity.calibration` only.  A *candidate* is a named set of
physics options of the FE model (``build_fe_model(physics=)``, docs/sensitivity.md), each with its
own calibrated physical parameter, on top of the default calibration (dynamic tip mass, E,
cable spring).  :func:`cross_validate` calibrates every candidate on every split of the six
configurations and predicts the held-out ones; :func:`prediction_intervals` gives the
Gauss-Newton covariance, the 95 % intervals on held-out frequencies and their coverage;
:func:`profile_likelihood` checks the Wald interval of one parameter.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .._display import SummaryMixin
from ..fem._string import NYLON_MU as _NYLON_MU
from ..fem._string import OPTION as _MU
from ..fem._string import PLAUSIBLE_MU as _PLAUSIBLE_MU
from . import _reuse
from .calibration import PaperCalibration, _Model, _paper_cases, calibrate_paper

__all__ = ["BASE_PARAMETERS", "CANDIDATES", "CHOSEN", "CHOSEN_MATCHING", "PLAUSIBLE", "RESOLUTION_HZ",
           "CrossValidation", "PredictionIntervals", "all_splits", "chosen_options",
           "cross_validate", "held_out_with", "noise_level", "noise_weighted", "prediction_intervals",
           "profile_likelihood", "relative_noise", "residual_patterns", "split_intervals",
           "split_study"]

#: The default calibration's parameters (dynamic tip mass, E, cable spring stiffness).
BASE_PARAMETERS = ("dynamic_tip_mass", "E", "cable_stiffness")
_R = ("root_rotational_stiffness", "root_translational_stiffness")
_KAPPA = 6.0 * 1.3 / (7.0 + 6.0 * 0.3)      # Timoshenko coefficient of a solid circle, nu = 0.3
#: Candidate physics: name -> (extra calibrated parameters, physics options with the start
#: values).  Clamp springs act on the root's lateral directions (global Y, Z; the rod leaves
#: the clamp along X): bending rotations about Y, Z [N m/rad] and lateral translations [N/m];
#: the axial and torsion directions stay rigid.
CANDIDATES: dict = {
    "baseline": ((), {}),
    "clamp_rotation": ((_R[0],), {_R[0]: (np.inf, 200.0, 200.0)}),
    "clamp_translation": ((_R[1],), {_R[1]: (np.inf, 2e4, 2e4)}),
    "clamp_both": (_R, {_R[0]: (np.inf, 200.0, 200.0), _R[1]: (np.inf, 2e4, 2e4)}),
    "tip_inertia": (("tip_body_inertia",), {"tip_body_inertia": 1e-7}),
    "tip_drop": (("tip_body_drop",), {"tip_body_drop": 0.01}),
    "clamp_translation+tip_inertia": ((_R[1], "tip_body_inertia"),
                                      {_R[1]: (np.inf, 2e4, 2e4), "tip_body_inertia": 1e-7}),
    # Timoshenko shear and rotary inertia of the rod: no free parameter (kappa of a solid
    # circle at nu = 0.3, 0.886); the sensor's signal cable as an isotropic tip spring [N/m]
    "timoshenko": ((), {"rod_shear_coefficient": _KAPPA}),
    "sensor_cable": (("sensor_cable_stiffness",), {"sensor_cable_stiffness": 2.0}),
    "clamp_both+timoshenko": (_R, {_R[0]: (np.inf, 200.0, 200.0), _R[1]: (np.inf, 2e4, 2e4),
                                   "rod_shear_coefficient": _KAPPA}),
    "clamp_both+sensor_cable": (_R + ("sensor_cable_stiffness",),
                                {_R[0]: (np.inf, 200.0, 200.0), _R[1]: (np.inf, 2e4, 2e4),
                                 "sensor_cable_stiffness": 2.0}),
    # the hanging weight (mass T / g, an extra DOF on the cable spring); with its mass ratio
    # free (a pulley's inertia J / r^2 on top of the weight) from 10 x, the grounded side
    "hanging_weight": ((), {"hanging_weight_ratio": 1.0}),
    "clamp_both+hanging_weight": (_R, {_R[0]: (np.inf, 200.0, 200.0), _R[1]: (np.inf, 2e4, 2e4),
                                       "hanging_weight_ratio": 1.0}),
    "clamp_both+hanging_weight_ratio": (_R + ("hanging_weight_ratio",),
                                        {_R[0]: (np.inf, 200.0, 200.0),
                                         _R[1]: (np.inf, 2e4, 2e4), "hanging_weight_ratio": 10.0}),
    # the cable's mass and string modes (fem/_string.py): mu from the cable's data (nylon,
    # 0.65 mm: 3.8e-4 kg/m), or calibrated (measured with bounds={_MU: PLAUSIBLE[_MU]})
    "cable_string": ((), {_MU: _NYLON_MU}),
    "clamp_translation+cable_string": ((_R[1],), {_R[1]: (np.inf, 2e4, 2e4),
                                                  _MU: _NYLON_MU}),
    "clamp_translation+cable_mass": ((_R[1], _MU), {_R[1]: (np.inf, 2e4, 2e4),
                                                    _MU: _NYLON_MU}),
}


#: The model chosen by cross-validation (notebooks/06_model_vs_experiment.ipynb): the rule,
#: fixed before looking at the ranking, keeps a candidate that (a) beats the baseline's
#: held-out RMS on more than half of the 20 splits, (b) does not raise the split median,
#: (c) has no physics parameter at a bound on most splits; the lowest BIC among those wins.
#: With the plane-rank pairing (docs/sensitivity.md): clamp_both 16/20, median 8.10 %,
#: BIC -225.0; clamp_translation 14/20 but 8.46 % (> the baseline's 8.42 %).  With the
#: cross-plane assignment (:data:`CHOSEN_MATCHING`, the rule applied again, baseline 7.89 %):
#: clamp_translation 14/20, 7.57 %, BIC -232.8; clamp_both 15/20, 7.56 %, BIC -229.2;
#: clamp_rotation 8.00 %, BIC -227.1; hanging_weight 11.43 %, BIC -200.8.  The cable's mass
#: and string modes (fourth pass): clamp_translation+cable_string 13/20 against the chosen
#: model but 5.43 % / 7.58 % (raises both), same BIC; with mu calibrated it sits at the lower
#: end of its plausible range on 9/20 splits: not kept.
CHOSEN = "clamp_translation"
#: Pairing of the chosen model's modes with Table 3 (``calibrate(matching=)``): the
#: minimum-cost assignment over both planes, started from the plane-rank optimum.  Against
#: the plane-rank pairing of the same model (clamp_both, ``ftol=1e-6``): better on 18/20
#: splits, split median 8.10 -> 7.56 %, BIC -225.0 -> -229.2.  On the default split it
#: re-labels row 7 of configs 2, 4, 5, 6 (Table 2's "in-plane") as the out-of-plane mode
#: near 77 Hz, and the degenerate in-/out-of-plane pairs of config 1 (no cable).
CHOSEN_MATCHING = "assign_any"
#: Physically plausible ranges [SI] of the calibrated parameters (docs/sensitivity.md).
PLAUSIBLE = {"dynamic_tip_mass": (0.003, 0.015), "E": (25e9, 45e9),
             "cable_stiffness": (300.0, 3000.0), "root_rotational_stiffness": (20.0, 2e4),
             "root_translational_stiffness": (2e3, 1e6), "tip_body_inertia": (0.0, 1e-6),
             "tip_body_drop": (0.0, 0.03), "sensor_cable_stiffness": (0.0, 20.0),
             "hanging_weight_ratio": (1.0, 1.5), _MU: _PLAUSIBLE_MU}
#: Peak-picking resolution of Table 3 [Hz]: 2.81, 3.28 and 4.06 Hz (repeated entries) are 18,
#: 21 and 26 lines of 0.15625 Hz (800 Hz / 5120).  Independently, the maximum likelihood of
#: the step from the exact repeats (2.81, 3.28 twice each in row 1, 41.38 in row 5, 61.34 in
#: row 6: 4 ties in 106 same-row pairs), ``_noise.tie_resolution(paper.TABLE3)``, is 0.163 Hz
#: with a 95 % profile interval 0.052 .. 0.36 Hz, which holds the line spacing.
RESOLUTION_HZ = 0.15625


def chosen_options(name: str = CHOSEN, matching: str = CHOSEN_MATCHING) -> dict:
    """Keyword arguments of :func:`calibrate_paper` for a candidate (parameters, physics,
    mode matching).

    Examples
    --------
    >>> from casbeam.sensitivity.crossval import chosen_options
    >>> sorted(chosen_options())
    ['matching', 'parameters', 'physics']
    """
    extra, phys = CANDIDATES[name]
    return {"parameters": BASE_PARAMETERS + tuple(extra), "physics": dict(phys),
            "matching": matching}


def split_study(name: str = CHOSEN, *, splits=None, initial=None, ftol: float = 1e-6,
                **options) -> np.ndarray:
    """Held-out RMS [%] of one candidate on each split (light: warm start, ``ftol``).

    ``matching=`` overrides :data:`CHOSEN_MATCHING`; other options go to :func:`calibrate_paper`.

    Examples
    --------
    >>> from casbeam.sensitivity.crossval import split_study
    >>> split_study("clamp_both", splits=[(2, 3, 6)], matching="rank").round(2)   # [%]
    array([5.85])
    """
    kw = chosen_options(name, options.pop("matching", CHOSEN_MATCHING))
    out = []
    with _reuse.shared():      # the configurations' evaluations at shared points, once
        for sp_ in splits or all_splits():
            pc = calibrate_paper(fit_configs=sp_, initial=initial, ftol=ftol, **kw, **options)
            out.append(pc.held_out.rms_percent)
    return np.array(out)


def split_intervals(name: str = CHOSEN, *, splits=None, initial=None, ftol: float = 1e-6,
                    resolution_hz: float = RESOLUTION_HZ, **options) -> dict:
    """Held-out RMS [%] and 95 % prediction-interval coverage of one candidate on each split.

    The coverage of one split (a few held-out configurations) depends on whether they are the
    ones the model fits worst; the pooled coverage over all splits is the honest check of
    the interval width.  Returns ``rms`` (n_splits,), ``coverage`` (n_splits,),
    ``coverage_pooled``, ``half_width_percent`` (median relative half-width [%]).  The
    configurations' evaluations are shared between the splits (``_reuse.shared``).

    Examples
    --------
    >>> from casbeam.sensitivity.crossval import split_intervals
    >>> out = split_intervals(splits=[(2, 3, 6)])
    >>> round(float(out["rms"][0]), 2), float(out["coverage"][0])        # [%], [-]
    (5.4, 1.0)
    """
    kw = chosen_options(name, options.pop("matching", CHOSEN_MATCHING))
    rms, cov, inside, hw = [], [], [], []
    with _reuse.shared():      # the start point, each fit's optimum and held-out entries once
        for sp_ in splits or all_splits():
            pc = calibrate_paper(fit_configs=sp_, initial=initial, ftol=ftol, **kw, **options)
            pi = prediction_intervals(pc, resolution_hz=resolution_hz)
            rms.append(pc.held_out.rms_percent)
            cov.append(pi.coverage_95)
            inside += [r["inside"] for r in pi.rows]
            hw += [100.0 * r["half_width_hz"] / r["model_hz"] for r in pi.rows]
    return {"rms": np.array(rms), "coverage": np.array(cov),
            "coverage_pooled": float(np.mean(inside)), "half_width_percent": float(np.median(hw))}


def noise_level(errors, measured_hz, n_parameters: int, resolution_hz: float = 0.0) -> float:
    """Relative model error ``s`` [-] of the noise model ``sigma_i^2 = (s f_i)^2 + D^2 / 12``.

    The moment equation ``sum e_i^2 / (s^2 + D^2 / (12 f_i^2)) = m - n`` (weighted residuals
    with unit variance per degree of freedom); ``D = 0`` gives ``sqrt(sum e^2 / (m - n))``.
    0 when the resolution alone explains the residuals.

    Parameters
    ----------
    errors : array_like (m,)
        Relative residuals ``f_model / f_meas - 1`` of the fit.
    measured_hz : array_like (m,)
        Their measured frequencies [Hz].
    n_parameters : int
        Calibrated parameters (n < m).
    resolution_hz : float
        Peak-picking grid ``D`` [Hz].

    Returns
    -------
    float

    Examples
    --------
    >>> from casbeam.sensitivity.crossval import noise_level
    >>> round(noise_level([0.1, -0.1, 0.1], [10.0, 20.0, 30.0], 1), 4)    # sqrt(0.03 / 2)
    0.1225
    """
    e, f = np.asarray(errors, float), np.asarray(measured_hz, float)
    dof = e.size - int(n_parameters)
    if dof <= 0:
        raise ValueError(f"noise_level needs more entries ({e.size}) than parameters "
                         f"({n_parameters})")
    c2 = float(resolution_hz) ** 2 / (12.0 * f**2)

    def excess(s):
        return float(np.sum(e**2 / (s**2 + c2))) - dof
    if resolution_hz == 0.0:
        return float(np.sqrt(e @ e / dof))
    if excess(0.0) <= 0:
        return 0.0
    from scipy.optimize import brentq   # lazy: scipy.optimize is slow to import
    return float(brentq(excess, 0.0, 10.0 * np.sqrt(e @ e / dof) + 1e-12, xtol=1e-14))


def noise_weighted(name: str = CHOSEN, *, fit_configs=(2, 3, 6),
                   resolution_hz: float = RESOLUTION_HZ, **options) -> PaperCalibration:
    """Calibration weighting each entry by its noise ``sqrt((s f)^2 + D^2 / 12)`` [Hz].

    One reweighting: an unweighted fit gives ``s`` (:func:`noise_level`), the weighted fit
    starts from its parameters.

    Examples
    --------
    >>> from casbeam.sensitivity.crossval import noise_weighted
    >>> pc = noise_weighted()
    >>> round(pc.held_out.rms_percent, 2)                  # [%]; unweighted: 5.40
    5.41
    """
    kw = chosen_options(name, options.pop("matching", CHOSEN_MATCHING))
    pc0 = calibrate_paper(fit_configs=fit_configs, **kw, **options)
    fit = pc0.result.fit
    s = noise_level(fit.errors, [r["measured_hz"] for r in fit.table], len(pc0.result.names),
                    resolution_hz)
    opts = {k: v for k, v in options.items() if k != "initial"}
    return calibrate_paper(fit_configs=fit_configs, initial=pc0.result.parameters,
                           noise={"rel": s, "resolution_hz": resolution_hz}, **kw, **opts)


def held_out_with(pc: PaperCalibration, matching: str = "rank") -> float:
    """Held-out RMS [%] of ``pc``'s calibrated parameters with another mode pairing.

    Separates what a calibration gains from its parameters from what a flexible pairing
    gains on the held-out entries themselves (the assignment sees the measured values).

    Examples
    --------
    >>> from casbeam import calibrate_paper
    >>> from casbeam.sensitivity.crossval import chosen_options, held_out_with
    >>> pc = calibrate_paper(**chosen_options())
    >>> round(held_out_with(pc, "rank"), 2), round(pc.held_out.rms_percent, 2)     # [%]
    (6.68, 5.4)
    """
    from .calibration import _prediction
    res = pc.result
    cases = _paper_cases(pc.test_configs, pc.target, pc.tensions, _tip_mass())
    model = _Model(cases, (), {**res.fixed, **res.parameters}, res.settings["n_elements"],
                   res.settings["n_modes"], dict(res.settings["fe_options"]),
                   res.settings["static_options"], matching)
    f, _ = model.evaluate(np.zeros(0), jacobian=False)
    return _prediction(cases, f).rms_percent


def all_splits(k: int = 3) -> list[tuple[int, ...]]:
    """Every choice of ``k`` fit configurations out of the six (20 for k = 3)."""
    return list(itertools.combinations(range(1, 7), k))


def relative_noise(measured_hz, *, rel: float, resolution_hz: float = 0.0) -> np.ndarray:
    """Per-entry 1-sigma [Hz]: ``sqrt((rel f)^2 + resolution^2 / 12)`` (a uniform rounding
    error of the spectral line spacing plus a relative model/measurement error)."""
    f = np.asarray(measured_hz, float)
    return np.sqrt((rel * f) ** 2 + resolution_hz**2 / 12.0)


@dataclass(frozen=True, eq=False, repr=False)
class CrossValidation(SummaryMixin):
    """Held-out RMS of every candidate on every split.

    Attributes
    ----------
    splits : tuple of tuple of int
        Fit configurations of each split.
    held_out : dict name -> ndarray (n_splits,)
        Held-out RMS [%] per split.
    fit : dict name -> ndarray (n_splits,)
        Fit RMS [%] per split.
    at_bound : dict name -> ndarray of bool (n_splits,)
        Whether a physics parameter ended at its bound (0 or the rigid limit).
    parameters : dict name -> list of dict
        Calibrated parameters per split.
    residuals : dict name -> dict (config, entry) -> list of held-out errors [%]
    wins : dict name -> int
        Splits on which the candidate beats the baseline's held-out RMS.
    aic, bic : dict name -> float
        From a fit on all six configurations: ``n ln(RSS / n) + 2 k`` and ``+ k ln n``.

    Examples
    --------
    Get one from :func:`cross_validate` (here one split and the baseline model only):

    >>> from casbeam import cross_validate
    >>> cv = cross_validate(["baseline"], splits=[(2, 3, 6)], criteria=False)
    >>> cv.splits, round(float(cv.held_out["baseline"][0]), 1)      # held-out RMS [%]
    (((2, 3, 6),), 6.9)
    """

    splits: tuple
    held_out: dict
    fit: dict
    at_bound: dict
    parameters: dict
    residuals: dict
    wins: dict
    aic: dict
    bic: dict

    def _summary(self):
        return [(n, f"median {np.median(v):.2f} %, wins {self.wins[n]}/{v.size}")
                for n, v in self.held_out.items()]

    def median(self, name: str) -> float:
        return float(np.median(self.held_out[name]))

    def table(self) -> list[tuple]:
        """Rows (name, k extra, median, max, wins, at-bound count, AIC, BIC)."""
        return [(n, len(CANDIDATES.get(n, ((),))[0]), float(np.median(v)), float(np.max(v)),
                 self.wins[n], int(np.sum(self.at_bound[n])), self.aic.get(n, np.nan),
                 self.bic.get(n, np.nan)) for n, v in self.held_out.items()]


def residual_patterns(cv: CrossValidation, name: str) -> dict:
    """Held-out residual pattern of a candidate: RMS [%] in-plane / out-of-plane, and the
    mean error [%] of each (config, Table 3 row) over the splits that held it out."""
    from .. import paper
    mean = {k: float(np.mean(v)) for k, v in cv.residuals[name].items()}
    by_plane = {}
    for pl in ("in-plane", "out-of-plane"):
        e = np.concatenate([np.asarray(v) for (c, i), v in cv.residuals[name].items()
                            if paper.TABLE2_PLANES[i, c - 1] == pl])
        by_plane[pl] = float(np.sqrt(np.mean(e**2)))
    return {"rms_by_plane": by_plane, "mean_error": mean}


def _at_bound(result, extra) -> bool:
    for p in extra:
        v = result.parameters[p]
        if v <= 1e-9 * max(1.0, abs(v) + 1e-300) or not np.isfinite(v) or v > 1e12:
            return True
    return False


def cross_validate(candidates: Sequence[str] | Mapping | None = None, *,
                   splits: Sequence[Sequence[int]] | None = None, criteria: bool = True,
                   **options) -> CrossValidation:
    """Calibrate each candidate on each split (default all 20), predict the held-out configs.

    Parameters
    ----------
    candidates : names of :data:`CANDIDATES` or a mapping name -> (extra, physics)
    splits : fit-configuration tuples (default :func:`all_splits`)
    criteria : bool
        Also fit every candidate on all six configurations for AIC/BIC.
    **options
        Passed to :func:`calibrate_paper` (e.g. ``n_elements``).

    Returns
    -------
    CrossValidation

    Examples
    --------
    The paper's split (fit on configurations 2, 3, 6; predict 1, 4, 5), baseline and the
    compliant clamp:

    >>> from casbeam import cross_validate
    >>> cv = cross_validate(["baseline", "clamp_both"], splits=[(2, 3, 6)], criteria=False)
    >>> bool(cv.held_out["clamp_both"][0] < cv.held_out["baseline"][0])
    True
    """
    if candidates is None:
        cands = dict(CANDIDATES)
    elif isinstance(candidates, Mapping):
        cands = dict(candidates)
    else:
        cands = {n: CANDIDATES[n] for n in candidates}
    splits = tuple(tuple(s) for s in (splits or all_splits()))
    held, fit, bound, pars, resid, aic, bic = {}, {}, {}, {}, {}, {}, {}
    for name, (extra, phys) in cands.items():
        h, f, b, ps, rs = [], [], [], [], {}
        for sp_ in splits:
            pc = calibrate_paper(fit_configs=sp_, parameters=BASE_PARAMETERS + tuple(extra),
                                 physics=dict(phys), **options)
            h.append(pc.held_out.rms_percent)
            f.append(pc.result.fit.rms_percent)
            b.append(_at_bound(pc.result, extra))
            ps.append(dict(pc.result.parameters))
            for r in pc.held_out.table:
                rs.setdefault((int(r["case"]), r["entry"]), []).append(100 * r["error"])
        held[name], fit[name], bound[name] = np.array(h), np.array(f), np.array(b)
        pars[name], resid[name] = ps, rs
        if criteria:
            pc = calibrate_paper(fit_configs=range(1, 7), parameters=BASE_PARAMETERS + tuple(extra),
                                 physics=dict(phys), **options)
            e = pc.result.fit.errors
            k, n = len(BASE_PARAMETERS) + len(extra), e.size
            rss = float(e @ e)
            aic[name] = n * np.log(rss / n) + 2 * k
            bic[name] = n * np.log(rss / n) + k * np.log(n)
    base = held.get("baseline")
    wins = {n: int(np.sum(v < base)) if base is not None else 0 for n, v in held.items()}
    return CrossValidation(splits, held, fit, bound, pars, resid, wins, aic, bic)


@dataclass(frozen=True, eq=False, repr=False)
class PredictionIntervals(SummaryMixin):
    """Gauss-Newton error bars of a :class:`PaperCalibration` and its held-out intervals.

    Attributes
    ----------
    sigma_rel : float
        Noise level (relative) estimated from the fit residuals, ``sqrt(RSS / (m - n))``.
    std : dict
        1-sigma of each parameter [SI] (covariance ``s^2 (J^T J)^-1``).
    interval : dict name -> (low, high)
        95 % Wald intervals of the parameters, in ln p for positive ones.
    rows : tuple of dict
        Per held-out entry: case, entry, plane, measured, model, ``half_width_hz`` (95 %),
        ``inside``.
    coverage_95 : float
        Fraction of held-out measurements inside their 95 % prediction interval.

    Examples
    --------
    Get one from :func:`prediction_intervals`:

    >>> from casbeam import calibrate_paper, prediction_intervals
    >>> pi = prediction_intervals(calibrate_paper())
    >>> bool(pi.coverage_95 >= 0.9), bool(0.0 < pi.sigma_rel < 0.2)
    (True, True)
    """

    sigma_rel: float
    std: dict
    interval: dict
    rows: tuple
    coverage_95: float

    def _summary(self):
        return [("sigma_rel", self.sigma_rel), ("coverage_95", self.coverage_95)]


def prediction_intervals(pc: PaperCalibration, *, resolution_hz: float = 0.0,
                         level: float = 0.95) -> PredictionIntervals:
    """Covariance at the calibrated point and prediction intervals on the held-out entries.

    The noise is ``sigma_i = sqrt((s f_i)^2 + resolution^2 / 12)`` [Hz] with ``s`` from
    :func:`noise_level` (the relative RMS of the fit residuals corrected for the degrees of
    freedom when ``resolution_hz = 0``); the parameter covariance is ``(J^T W J)^-1`` with the
    exact Jacobian of the fitted entries and ``W = diag(sigma_i^-2)`` (``s^2 (J_rel^T J_rel)^-1``
    without resolution, whatever weights the calibration used), and the prediction variance
    of a held-out frequency ``g^T C g + sigma_i^2`` with ``g`` its exact gradient.  Quantiles
    from Student's t with ``m - n`` degrees of freedom.

    Examples
    --------
    >>> from casbeam import calibrate_paper, prediction_intervals
    >>> pi = prediction_intervals(calibrate_paper())     # fit on configs 2, 3, 6
    >>> r = pi.rows[0]                                   # config 1, first entry
    >>> r["case"], r["measured_hz"], bool(r["half_width_hz"] > 0), r["inside"]   # [Hz]
    ('1', 3.3, True, True)
    """
    # Student's t quantile: scipy.special.stdtrit is what scipy.stats.t.ppf evaluates, without
    # importing scipy.stats (0.5 CPU-s, the only user in casbeam)
    from scipy.special import stdtrit

    res = pc.result
    names = res.names
    m, n = len(res.fit.table), len(names)
    e = res.fit.errors
    f_meas = np.array([r["measured_hz"] for r in res.fit.table])
    s = noise_level(e, f_meas, n, resolution_hz)
    fe = dict(res.settings["fe_options"])
    theta = np.array([res.parameters[k] for k in names])
    Jfit = res.jacobian_hz
    if Jfit is None:        # a result without its Jacobian: evaluate it on the fitted entries
        fit_cases = _paper_cases(pc.fit_configs, pc.target, pc.tensions, _tip_mass())
        _, Jf = _Model(fit_cases, names, res.fixed, res.settings["n_elements"],
                       res.settings["n_modes"], fe, res.settings["static_options"],
                       res.settings.get("matching", "rank")).evaluate(theta)
        Jfit = np.vstack([Jf[c.name][np.isfinite(c.measured_hz)] for c in fit_cases])
    sig = np.sqrt((s * f_meas) ** 2 + resolution_hz**2 / 12.0)
    C = _inverse_normal(Jfit / sig[:, None])
    q = float(stdtrit(m - n, 0.5 + level / 2))
    std = {k: float(np.sqrt(C[i, i])) for i, k in enumerate(names)}
    # positive parameters: the interval in ln p (a stiffness cannot change sign; a Wald
    # interval in p reaches below 0 once sigma > value / q)
    with np.errstate(over="ignore"):     # an undetermined stiffness: the upper end is inf
        interval = {k: _interval(res.parameters[k], std[k], q) for k in names}
    cases = _paper_cases(pc.test_configs, pc.target, pc.tensions, _tip_mass())
    model = _Model(cases, names, res.fixed, res.settings["n_elements"], res.settings["n_modes"],
                   fe, res.settings["static_options"], res.settings.get("matching", "rank"))
    f, J = model.evaluate(theta)
    rows, inside = [], []
    for case in cases:
        for i, fm in enumerate(case.measured_hz):
            if np.isnan(fm):
                continue
            fi, g = f[case.name][i], J[case.name][i]
            var = float(g @ C @ g) + (s * fi) ** 2 + resolution_hz**2 / 12.0
            hw = q * np.sqrt(var)
            ok = bool(abs(fm - fi) <= hw)
            inside.append(ok)
            rows.append({"case": case.name, "entry": i, "plane": str(case.planes[i]),
                         "measured_hz": float(fm), "model_hz": float(fi),
                         "half_width_hz": float(hw), "inside": ok})
    return PredictionIntervals(s, std, interval, tuple(rows), float(np.mean(inside)))


def _interval(v, sd, q):
    """95 % Wald interval, in ln p for a positive parameter."""
    if v > 0:
        return (v * np.exp(-q * sd / v), v * np.exp(q * sd / v))
    return (v - q * sd, v + q * sd)


def _inverse_normal(Jw):
    """``(Jw^T Jw)^-1`` through the SVD (inf where a direction is not determined)."""
    _u, sv, Vt = np.linalg.svd(Jw, full_matrices=False)
    if not (sv.size and sv[-1] > 1e-14 * sv[0]):
        return np.full((Jw.shape[1],) * 2, np.inf)
    return (Vt.T / sv**2) @ Vt


def profile_likelihood(pc: PaperCalibration, name: str, *, n_points: int = 7, span: float = 3.0,
                       **options) -> dict:
    """Profile of the fit's RSS over ``name`` (others re-calibrated) vs its Wald interval.

    Grid ``ln value +- span sigma(ln p)`` for positive parameters; returns the grid, RSS, the likelihood
    ratio ``m ln(RSS / RSS_min)`` and the 95 % profile interval (where it crosses 3.84).
    """
    res = pc.result
    v0, sd = res.parameters[name], res.std[name]
    # a grid in ln p for positive parameters (+- span sigma of ln p = sd / value)
    grid = v0 * np.exp(np.linspace(-span, span, n_points) * sd / v0) if v0 > 0 else \
        np.linspace(v0 - span * sd, v0 + span * sd, n_points)
    others = tuple(k for k in res.names if k != name)
    fe = dict(res.settings["fe_options"])
    rss = []
    for v in grid:
        phys = dict(fe.get("physics") or {})
        fo = {k: w for k, w in fe.items() if k != "physics"}
        init = {k: res.parameters[k] for k in others}
        r = _recalibrate(pc, others, {name: float(v)}, init, phys, fo, **options)
        e = r.fit.errors
        rss.append(float(e @ e))
    rss = np.array(rss)
    m = len(res.fit.table)
    e0 = res.fit.errors
    lr = m * np.log(rss / float(e0 @ e0))
    inside = grid[lr <= 3.84]
    # open ends: the profile stays below the 95 % threshold at the end of the grid
    return {"parameter": name, "grid": grid, "rss": rss, "lr": lr,
            "profile_95": (float(inside.min()), float(inside.max())) if inside.size else None,
            "open_low": bool(lr[0] <= 3.84), "open_high": bool(lr[-1] <= 3.84),
            "wald_95": (v0 - 1.96 * sd, v0 + 1.96 * sd)}


def _recalibrate(pc, names, fixed, initial, physics, fe, **options):
    from .calibration import calibrate
    cases = _paper_cases(pc.fit_configs, pc.target, pc.tensions, _tip_mass())
    return calibrate(cases, names, fixed=fixed, initial=initial, physics=physics,
                     n_elements=pc.result.settings["n_elements"],
                     n_modes=pc.result.settings["n_modes"],
                     matching=pc.result.settings.get("matching", "rank"), **fe, **options)


def _tip_mass():
    from .. import paper
    return paper.TIP_MASS


