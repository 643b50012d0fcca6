"""Inverse problems: model updating, tension identification, tip positioning.

Public names are re-exported by :mod:`casbeam.sensitivity`; this module builds on
:mod:`casbeam.sensitivity.core` only (no import cycle).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import _threads
from .. import _validate as _v
from .._display import SummaryMixin
from ..beam import Cable, TaperedBeam
from ..elastica import solve_elastica
from ..elastica._results import check_tube_parameter
from ..errors import ConvergenceError
from ..fem._physics import PHYSICS_OPTIONS as _PHYSICS
from . import _matching, _optimality, _reuse
from .core import (
    SENSITIVITY_PARAMETERS,
    TUBE_SENSITIVITY_PARAMETERS,
    _check_fe_options,
    _get_parameter,
    _set_parameter,
)

__all__ = [
    "CalibrationCase",
    "CalibrationResult",
    "PaperCalibration",
    "Prediction",
    "calibrate",
    "calibrate_paper",
    "predict",
]

_PLANES = ("in-plane", "out-of-plane")
#: Calibration-only parameters that act on the FE model alone (not on the statics):
#: "dynamic_tip_mass" is the FE tip mass [kg] (``build_fe_model(tip_mass=)``) while the
#: case's ``tip_mass`` keeps loading the statics with its full weight.
#: The physics options of the FE model (``build_fe_model(physics=)``, docs/sensitivity.md) are
#: FE-only parameters as well: clamp stiffnesses [N m/rad, N/m], tip-body drop [m], inertia.
_FE_ONLY = ("dynamic_tip_mass",) + _PHYSICS
_NONNEG = {"tension", "tip_mass", "cable_stiffness", "gravity", "dynamic_tip_mass", *_PHYSICS}
#: Parameters that only exist with a cable; shared ones skip the cases without a cable.
_CABLE_PARAMETERS = {"tension", "anchor_x", "anchor_y", "cable_stiffness"}
_POSITIVE = {"E", "rho", "d_root", "d_tip", *TUBE_SENSITIVITY_PARAMETERS}
#: Every calibratable name: the sensitivities' parameters, the tube's (hollow beams only:
#: wall [m], bore diameters [m]) and the FE-only ones.
_NAMES = SENSITIVITY_PARAMETERS + TUBE_SENSITIVITY_PARAMETERS + _FE_ONLY


@dataclass(frozen=True, repr=False)
class CalibrationCase(SummaryMixin):
    """One measured configuration: static inputs and measured natural frequencies.

    Parameters
    ----------
    name : str
        Label used in parameter names (``"tension@<name>"``) and reports.
    beam : TaperedBeam
    measured_hz : array_like (k,)
        Measured frequencies [Hz]; NaN = not measured.  Entry ``i`` is the
        ``rank``-th mode of plane ``planes[i]`` where ``rank`` counts the entries of
        that plane before ``i`` (measured or not), so unmeasured modes keep their slot.
    planes : array_like of str (k,), optional
        "in-plane" / "out-of-plane" of each entry; None pairs entry ``i`` with mode ``i``.
    cable : Cable, optional
    tip_mass, gravity : float
        Static inputs [kg, m/s^2].
    sigma_hz : array_like (k,), optional
        1-sigma measurement errors [Hz]; residuals are then ``(f - f_meas) / sigma``
        (default: relative residuals ``(f - f_meas) / f_meas``).

    Examples
    --------
    >>> import casbeam
    >>> case = casbeam.CalibrationCase("2", casbeam.paper.TABLE1_BEAM, [2.8, 6.0],   # [Hz]
    ...                                ["out-of-plane", "in-plane"], cable=casbeam.paper.cable(2),
    ...                                tip_mass=0.015)
    >>> case.name, case.measured_hz.tolist()
    ('2', [2.8, 6.0])
    """

    name: str
    beam: TaperedBeam
    measured_hz: Any
    planes: Any = None
    cable: Cable | None = None
    tip_mass: float = 0.0
    gravity: float = 9.81
    sigma_hz: Any = None

    def _summary(self):
        return [("name", self.name), ("measured_hz", self.measured_hz),
                ("tension_N", None if self.cable is None else self.cable.tension),
                ("tip_mass_kg", self.tip_mass)]

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name or "@" in self.name:
            raise ValueError(f"name must be a non-empty string without '@', got {self.name!r}")
        if not isinstance(self.beam, TaperedBeam):
            raise TypeError(f"beam must be a TaperedBeam, got {type(self.beam).__name__}")
        if self.cable is not None and not isinstance(self.cable, Cable):
            raise TypeError(f"cable must be a Cable or None, got {type(self.cable).__name__}")
        f = np.array(self.measured_hz, dtype=float).ravel()
        if f.size == 0 or np.any(np.isinf(f)) or np.any(f[~np.isnan(f)] <= 0):
            raise ValueError(f"measured_hz must be finite positive frequencies or NaN, got {f}")
        if np.all(np.isnan(f)):
            raise ValueError("measured_hz has no measured (non-NaN) entry")
        f.setflags(write=False)
        object.__setattr__(self, "measured_hz", f)
        if self.planes is not None:
            pl = np.array(self.planes, dtype=str).ravel()
            if pl.shape != f.shape or not np.all(np.isin(pl, _PLANES)):
                raise ValueError(f"planes must have {f.size} entries among {_PLANES}, got {pl}")
            pl.setflags(write=False)
            object.__setattr__(self, "planes", pl)
        if self.sigma_hz is not None:
            s = _v.finite_array("sigma_hz", self.sigma_hz).ravel()
            if s.shape != f.shape or np.any(s <= 0):
                raise ValueError(f"sigma_hz must hold {f.size} positive values, got {s}")
            s.setflags(write=False)
            object.__setattr__(self, "sigma_hz", s)
        object.__setattr__(self, "tip_mass", _v.nonnegative("tip_mass", self.tip_mass))
        object.__setattr__(self, "gravity", _v.nonnegative("gravity", self.gravity))

    def pairing(self) -> np.ndarray:
        """For each entry, (plane or None, rank within plane) as an object array."""
        if self.planes is None:
            return np.array([(None, i) for i in range(self.measured_hz.size)], dtype=object)
        out = []
        count = {p: 0 for p in _PLANES}
        for p in self.planes:
            out.append((p, count[p]))
            count[p] += 1
        return np.array(out, dtype=object)


@dataclass(frozen=True, eq=False, repr=False)
class Prediction(SummaryMixin):
    """Model frequencies paired with measurements.

    Attributes
    ----------
    table : tuple of dict
        One row per measured entry: ``case``, ``entry`` (row index), ``plane``,
        ``measured_hz``, ``model_hz``, ``error`` (relative, model/measured - 1).
    rms_percent : float
        RMS of the relative errors [%].
    model_hz : dict of str -> ndarray
        Paired model frequency of every entry (also unmeasured ones) per case.

    Examples
    --------
    Get one from :func:`predict` (or ``CalibrationResult.fit``):

    >>> import casbeam
    >>> case = casbeam.CalibrationCase("2", casbeam.paper.TABLE1_BEAM, [2.8, 6.0],
    ...                                ["out-of-plane", "in-plane"], cable=casbeam.paper.cable(2),
    ...                                tip_mass=0.015)
    >>> pr = casbeam.predict([case], {"tip_mass": 0.015})
    >>> len(pr.table), str(pr.table[0]["plane"])
    (2, 'out-of-plane')
    >>> round(pr.table[0]["model_hz"], 2), round(pr.rms_percent, 1)      # [Hz], [%]
    (2.69, 21.3)
    """

    table: tuple
    rms_percent: float
    model_hz: dict

    def _summary(self):
        return [("rms_percent", self.rms_percent), ("cases", len(self.table))]

    @property
    def errors(self) -> np.ndarray:
        return np.array([r["error"] for r in self.table])


@dataclass(frozen=True, eq=False, repr=False)
class CalibrationResult(SummaryMixin):
    """Outcome of :func:`calibrate`.

    Attributes
    ----------
    parameters : dict
        Calibrated values [SI] by parameter name.
    std : dict
        1-sigma standard errors from the covariance.
    covariance : ndarray (n, n)
        ``s^2 (J^T J)^-1`` in SI units, ``s^2 = |r|^2 / (m - n)`` (or 1 with ``sigma_hz``).
    correlation : ndarray (n, n)
    singular_values : ndarray (n,)
        Of the Jacobian in relative parameters ``d r / d ln p`` (identifiability).
    condition_number : float
    fit : Prediction
        Residuals per entry on the fitted cases.
    names : tuple of str
    cost, nfev, success, message
        From :func:`scipy.optimize.least_squares` (success is re-checked by a
        scale-invariant first-order test, ``sensitivity/_optimality.py``).
    fixed : dict
        Parameters that were held at given values (``fixed=``).
    settings : dict
        Model settings (n_elements, n_modes, FE options) used.

    Examples
    --------
    Get one from :func:`calibrate`:

    >>> import casbeam
    >>> case = casbeam.CalibrationCase("2", casbeam.paper.TABLE1_BEAM, [2.8, 6.0],
    ...                                ["out-of-plane", "in-plane"], cable=casbeam.paper.cable(2),
    ...                                tip_mass=0.015)
    >>> res = casbeam.calibrate([case], ["tip_mass", "tension@2"])     # 2 unknowns, 2 data
    >>> bool(res.fit.rms_percent < 1e-6)                                # exact fit
    True
    >>> round(res.parameters["tip_mass"], 4), round(res.parameters["tension@2"], 2)  # [kg], [N]
    (0.015, 2.11)
    """

    parameters: dict
    std: dict
    covariance: np.ndarray
    correlation: np.ndarray
    singular_values: np.ndarray
    condition_number: float
    fit: Prediction
    names: tuple
    cost: float
    nfev: int
    success: bool
    message: str
    fixed: dict
    settings: dict = field(repr=False)
    #: d f / d theta [Hz per SI unit] of the measured fitted entries at the optimum (m, n)
    jacobian_hz: np.ndarray | None = field(default=None, repr=False)

    def _summary(self):
        return [("parameters", self.parameters), ("cost", self.cost),
                ("condition_number", self.condition_number), ("success", self.success)]

    def report(self) -> str:
        """Human-readable summary (parameters, residuals, identifiability)."""
        lines = ["parameter            value          1-sigma"]
        for n in self.names:
            lines.append(f"{n:18s} {self.parameters[n]:14.6g} {self.std[n]:12.3g}")
        lines.append(f"fit RMS {self.fit.rms_percent:.2f} % over {len(self.fit.table)} entries; "
                     f"Jacobian singular values {np.array2string(self.singular_values, precision=3)}"
                     f", condition {self.condition_number:.3g}")
        for r in self.fit.table:
            lines.append(f"  {r['case']:>8s} #{r['entry'] + 1:<2d} {r['plane'] or '':13s} "
                         f"meas {r['measured_hz']:8.3f}  model {r['model_hz']:8.3f}  "
                         f"{100 * r['error']:+6.2f} %")
        return "\n".join(lines)


# ---------------------------------------------------------------------------------- model
def _parse(name: str, cases):
    m = re.fullmatch(r"([A-Za-z_]+)(?:@(.+))?", name) if isinstance(name, str) else None
    if m is None or m.group(1) not in _NAMES:
        raise ValueError(f"parameter names must be '<p>' or '<p>@<case name>' with p in "
                         f"{_NAMES}, got {name!r}")
    p, case = m.group(1), m.group(2)
    if case is not None and case not in {c.name for c in cases}:
        raise ValueError(f"parameter {name!r} names an unknown case; cases: "
                         f"{[c.name for c in cases]}")
    for c in cases:     # a tube parameter needs a tube of that kind in every case it acts on
        if case is None or c.name == case:
            check_tube_parameter(p, c.beam, f"calibration parameter {name!r} of case "
                                 f"{c.name!r}:")
    return p, case


def _case_inputs(case: CalibrationCase):
    return {"beam": case.beam, "cable": case.cable, "tip_mass": case.tip_mass, "tip_force": (0.0, 0.0),
                "tip_moment": 0.0, "gravity": case.gravity}


class _Model:
    """Evaluates paired frequencies and their exact Jacobian for a set of cases."""

    def __init__(self, cases, names, fixed, n_elements, n_modes, fe_options, static_options,
                 matching="rank"):
        self.cases = list(cases)
        self.matching = _matching._check(matching)
        self.names = tuple(names)
        self.parsed = [_parse(n, self.cases) for n in self.names]
        self.fixed = {k: float(v) for k, v in dict(fixed or {}).items()}
        self.fixed_parsed = [(_parse(k, self.cases), v) for k, v in self.fixed.items()]
        self.n_elements, self.n_modes = int(n_elements), int(n_modes)
        self.fe_options = dict(fe_options)
        self.static_options = dict(static_options or {})
        self.warm: dict = {}
        if "tip_body_drop" in {p for p, _ in self.parsed} | set(self.fe_options.get("physics") or {}) \
                and {"tip_mass", "gravity"} & {p for p, _ in self.parsed}:
            raise ValueError("'tip_mass'/'gravity' cannot be calibrated with a tip_body_drop "
                             "(use 'dynamic_tip_mass')")
        for (p, c) in self.parsed:
            if p in _CABLE_PARAMETERS and not any(cs.cable is not None for cs in self.cases
                                                  if c is None or cs.name == c):
                raise ValueError(f"parameter {p!r} needs a cable, but no case it applies to "
                                 "has one")

    @staticmethod
    def applies(case, p, c):
        """Whether parameter ``p`` (shared if ``c`` is None) acts on ``case``."""
        if c is not None:
            return c == case.name
        return not (p in _CABLE_PARAMETERS and case.cable is None)

    def setup(self, case, theta):
        inp, fo = _case_inputs(case), dict(self.fe_options)
        for (p, c), v in self.fixed_parsed + list(zip(self.parsed, theta)):
            if self.applies(case, p, c):
                if p == "dynamic_tip_mass":
                    fo["tip_mass"] = _v.nonnegative("dynamic_tip_mass", v)
                elif p in _PHYSICS:
                    old = (fo.get("physics") or {}).get(p)     # rigid (inf) axes stay rigid
                    v = _v.nonnegative(p, v) if old is None or np.ndim(old) == 0 else \
                        np.where(np.isinf(np.asarray(old, float)), np.inf, v)
                    fo["physics"] = {**(fo.get("physics") or {}), p: v}
                else:
                    inp, fo = _set_parameter(inp, fo, p, v)
        return inp, fo

    def initial(self):
        vals = []
        for p, c in self.parsed:
            case = next(cs for cs in self.cases if self.applies(cs, p, c))
            inp, fo = self.setup(case, [])
            if p == "dynamic_tip_mass":
                m = fo.get("tip_mass")
                vals.append(float(inp["tip_mass"] if m is None else m))
            elif p in _PHYSICS:
                v = np.ravel((fo.get("physics") or {}).get(p, np.nan)).astype(float)
                v = v[np.isfinite(v)][0] if np.any(np.isfinite(v)) else np.nan
                if not np.isfinite(v):
                    raise ValueError(f"parameter {p!r} needs a finite initial value "
                                     f"(initial= or physics={{{p!r}: ...}})")
                vals.append(float(v))
            else:
                vals.append(_get_parameter(inp, fo, p))
        return np.array(vals)

    def _static(self, case, inp):
        """Static solution on the principal equilibrium branch, continuous between iterates.

        A cold start uses load continuation from the unloaded rod (``continuation="always"``):
        a direct Newton solve from the straight rod can converge to another equilibrium
        (for config 6 at 5 N and E = 31 GPa it finds the rod axially compressed with its tip
        at y = +0.05 m instead of bent down to y = -0.37 m), and the frequencies of the two
        branches differ by up to 50 %.  Later iterates warm-start from the previous one,
        which follows the same branch; if that fails, the cold path is used again.
        """
        warm = self.warm.get(case.name)
        cold = {"continuation": "always", **self.static_options}
        if warm is None:
            return solve_elastica(**inp, **cold)
        try:
            return solve_elastica(**inp, initial=warm, **self.static_options)
        except ConvergenceError:
            return solve_elastica(**inp, **cold)

    def evaluate(self, theta, jacobian=True):
        """Paired model frequencies (per case, all entries) and d f / d theta (entries x n).

        The body is ``_reuse.evaluate`` (shared between calibrations inside
        ``_reuse.shared()``)."""
        return _reuse.evaluate(self, theta, jacobian)


def _prediction(cases, model_hz) -> Prediction:
    rows = []
    for case in cases:
        f = model_hz[case.name]
        pl = case.planes if case.planes is not None else [None] * f.size
        for i, (fm, fmod) in enumerate(zip(case.measured_hz, f)):
            if not np.isnan(fm):
                rows.append({"case": case.name, "entry": i, "plane": pl[i], "measured_hz": float(fm),
                                 "model_hz": float(fmod), "error": float(fmod / fm - 1.0)})
    err = np.array([r["error"] for r in rows])
    return Prediction(tuple(rows), float(100 * np.sqrt(np.mean(err**2))), dict(model_hz))


def _check_cases(cases):
    cases = list(cases) if not isinstance(cases, CalibrationCase) else [cases]
    if not cases or not all(isinstance(c, CalibrationCase) for c in cases):
        raise TypeError("cases must be a non-empty sequence of CalibrationCase")
    if len({c.name for c in cases}) != len(cases):
        raise ValueError("case names must be unique")
    return cases


@_threads.limited
def calibrate(cases: Sequence[CalibrationCase], parameters: Sequence[str], *,
              initial: Mapping | None = None, bounds: Mapping | None = None,
              fixed: Mapping | None = None, n_elements: int = 10, n_modes: int = 12,
              static_options: dict | None = None, max_nfev: int = 50, ftol: float = 1e-10,
              loss: str = "linear", f_scale: float = 1.0, matching: str = "rank",
              **fe_options) -> CalibrationResult:
    """Least-squares model updating of parameters to measured frequencies (exact Jacobian).

    Minimises ``sum r_j^2`` with ``r_j = f_model / f_meas - 1`` (or ``(f_model - f_meas) /
    sigma`` when the cases give ``sigma_hz``) over the measured entries of all cases, with
    :func:`scipy.optimize.least_squares` (``method="trf"``, bounds) and ``jac=`` from
    :func:`casbeam.frequency_sensitivities` (exact chain through statics and FE).  Model
    modes are paired with the entries by plane and rank within the plane
    (:meth:`CalibrationCase.pairing`), so an out-of-plane measurement is never matched
    with an in-plane mode.  Parameters are scaled by their initial values.

    Parameters
    ----------
    cases : sequence of CalibrationCase
    parameters : sequence of str
        ``"<p>"`` shared by all cases (e.g. "E", "tip_mass", "cable_stiffness") or
        ``"<p>@<case>"`` for one case only (e.g. "tension@4" for an unknown tension).
        ``p`` is one of :data:`casbeam.SENSITIVITY_PARAMETERS` or ``"dynamic_tip_mass"``
        (the FE tip mass alone [kg]; the case's ``tip_mass`` keeps loading the statics),
        a physics option, or for hollow tubes one of
        :data:`casbeam.sensitivity.TUBE_SENSITIVITY_PARAMETERS` (``"wall"`` [m] of a
        constant-wall tube, ``"d_inner_root"``, ``"d_inner_tip"`` [m] of a tapered bore; a
        ValueError for a beam without that parameter).  Shared cable parameters (tension, anchor, cable_stiffness) skip cases without a cable.
    initial : mapping, optional
        Starting values (default: the cases' own values).
    bounds : mapping name -> (low, high), optional
        Default ``[0, inf)`` for tension, tip mass, cable stiffness, gravity; ``(0, inf)``
        for E, rho, diameters; unbounded otherwise.
    fixed : mapping, optional
        Parameters held at given values (same naming), e.g. a known tension.
    n_elements, n_modes : int
        FE model size; ``n_modes`` must cover the highest paired mode of each plane.
    max_nfev, ftol, loss, f_scale
        Passed to least_squares (``loss="soft_l1"``, ``f_scale=0.05``: a robust fit that
        down-weights relative residuals beyond 5 %; the covariance stays Gauss-Newton).
    matching : {"rank", "assign", "assign_any"}
        Pairing of entries with model modes: by plane and rank, or by the minimum-cost
        assignment within each plane (order-preserving; skips model modes the data lack,
        e.g. the hanging weight's bounce) or over both planes (``_matching.py``).
    **fe_options
        Options of :func:`casbeam.build_fe_model` (e.g. ``prestress=True``).

    Returns
    -------
    CalibrationResult

    Notes
    -----
    The problem is non-convex (e.g. tip mass and E trade off on the cable-spring mode);
    least_squares finds a local minimum near ``initial``.  Every case's statics stay on
    the principal equilibrium branch: the first solve follows load continuation from the
    unloaded rod and later ones warm-start from the previous iterate (a direct Newton
    solve can land on another equilibrium with very different frequencies).  Check ``fit.rms_percent`` and,
    if in doubt, restart from several initial values.

    Examples
    --------
    >>> import casbeam
    >>> case = casbeam.CalibrationCase("2", casbeam.paper.TABLE1_BEAM, [2.8, 6.0],
    ...                                ["out-of-plane", "in-plane"], cable=casbeam.paper.cable(2),
    ...                                tip_mass=0.015)
    >>> res = casbeam.calibrate([case], ["tip_mass"])
    >>> res.names, res.success
    (('tip_mass',), True)
    >>> round(res.parameters["tip_mass"], 3)                                 # [kg]
    0.021
    """
    cases = _check_cases(cases)
    _check_fe_options({k: v for k, v in fe_options.items() if k != "physics"})
    names = tuple(parameters)
    if not names or len(set(names)) != len(names):
        raise ValueError(f"parameters must be a non-empty list of distinct names, got {names}")
    model = _Model(cases, names, fixed, n_elements, n_modes, fe_options, static_options,
                   matching)
    theta0 = model.initial()
    for k, n in enumerate(names):
        if initial and n in initial:
            theta0[k] = _v.real_scalar(f"initial[{n!r}]", initial[n])
    lo, hi = np.full(len(names), -np.inf), np.full(len(names), np.inf)
    for k, (p, _) in enumerate(model.parsed):
        if p in _NONNEG or p in _POSITIVE:
            lo[k] = 0.0
        if bounds and names[k] in bounds:
            b = bounds[names[k]]
            lo[k], hi[k] = (_v.real_scalar(f"bounds[{names[k]!r}]", x) if np.isfinite(x) else x
                            for x in (float(b[0]), float(b[1])))
        if not lo[k] <= theta0[k] <= hi[k]:
            raise ValueError(f"initial value {theta0[k]} of {names[k]!r} is outside its bounds "
                             f"[{lo[k]}, {hi[k]}]")
    scale = np.where(np.abs(theta0) > 0, np.abs(theta0), 1.0)
    meas = np.concatenate([c.measured_hz for c in cases])
    sig = np.concatenate([c.sigma_hz if c.sigma_hz is not None else c.measured_hz
                          for c in cases])
    have_sigma = all(c.sigma_hz is not None for c in cases)
    ok = ~np.isnan(meas)
    cache = {}

    def both(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            f, J = model.evaluate(x * scale)
            fv = np.concatenate([f[c.name] for c in cases])
            Jv = np.vstack([J[c.name] for c in cases])
            cache[key] = ((fv - meas)[ok] / sig[ok], (Jv[ok] / sig[ok, None]) * scale[None, :])
        return cache[key]

    from scipy.optimize import least_squares  # lazily: slow to import

    sol = least_squares(lambda x: both(x)[0], theta0 / scale, jac=lambda x: both(x)[1],
                        bounds=(lo / scale, hi / scale), method="trf", x_scale=1.0,
                        max_nfev=max_nfev, ftol=ftol, xtol=1e-12, gtol=1e-12, loss=loss,
                        f_scale=f_scale)
    theta = sol.x * scale
    r, Jn = both(sol.x)
    f, _ = model.evaluate(theta, jacobian=False)
    m, n = r.size, len(names)
    # covariance in SI: J_si = Jn / scale; cov = s^2 (J_si^T J_si)^-1
    s2 = 1.0 if have_sigma else (float(r @ r) / (m - n) if m > n else np.nan)
    _U, sv, Vt = np.linalg.svd(Jn, full_matrices=False)
    if sv.size and sv[-1] > 1e-14 * sv[0]:
        cov_n = (Vt.T / sv**2) @ Vt
        cov = cov_n * np.outer(scale, scale) * s2
    else:
        cov = np.full((n, n), np.inf)
    sd = np.sqrt(np.abs(np.diag(cov)))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    # identifiability in log-parameters (scale-free): d r / d ln p
    Jlog = Jn * (np.abs(theta) / scale)[None, :]
    svl = np.linalg.svd(Jlog, compute_uv=False)
    cond = float(svl[0] / svl[-1]) if svl[-1] > 0 else np.inf
    # stationarity check (not only the solver's flag): projected gradient small
    # (scale-invariant: the cosine of each free column with the residual, _optimality.py)
    grad_ok = _optimality.first_order_optimal(Jn, r, sol.x, lo / scale, hi / scale, ftol=ftol,
                                              g=None if loss == "linear" else sol.grad)
    return CalibrationResult(
        parameters=dict(zip(names, map(float, theta))), std=dict(zip(names, map(float, sd))),
        covariance=cov, correlation=corr, singular_values=svl, condition_number=cond,
        fit=_prediction(cases, f), names=names, cost=float(sol.cost), nfev=int(sol.nfev),
        success=bool(sol.success) and grad_ok, message=str(sol.message),
        fixed=dict(model.fixed),
        settings={"n_elements": n_elements, "n_modes": n_modes, "fe_options": dict(fe_options),
                      "static_options": dict(static_options or {}), "matching": matching},
        jacobian_hz=Jn / scale[None, :] * sig[ok, None])


@_threads.limited
def predict(cases: Sequence[CalibrationCase], parameters: Mapping | CalibrationResult | None = None,
            *, n_elements: int | None = None, n_modes: int | None = None,
            **fe_options) -> Prediction:
    """Model frequencies of ``cases`` with ``parameters`` (e.g. a calibration's, for held-out cases).

    Parameters given for a case name not in ``cases`` are ignored; shared parameters apply
    to all.  With a :class:`CalibrationResult`, its values, fixed values and settings are used.

    Parameters
    ----------
    cases : sequence of CalibrationCase
    parameters : mapping or CalibrationResult, optional
        Parameter values [SI] by name (as in :func:`calibrate`: ``"E"`` [Pa],
        ``"tip_mass"`` [kg], ``"tension@<case>"`` [N], ...); None: the cases' own inputs.
    n_elements, n_modes : int, optional
        FE mesh size and number of modes (default: the result's settings, else 10 and 12).
    **fe_options
        Passed to :func:`casbeam.build_fe_model`.

    Returns
    -------
    Prediction

    Examples
    --------
    >>> import casbeam
    >>> case = casbeam.CalibrationCase("2", casbeam.paper.TABLE1_BEAM, [2.8, 6.0],
    ...                                ["out-of-plane", "in-plane"], cable=casbeam.paper.cable(2),
    ...                                tip_mass=0.015)
    >>> pr = casbeam.predict([case], {"tip_mass": 0.02})                # heavier tip [kg]
    >>> pr.model_hz["2"].shape
    (2,)
    """
    cases = _check_cases(cases)
    settings = {"n_elements": 10, "n_modes": 12, "fe_options": {}, "static_options": {}}
    params: dict = {}
    if isinstance(parameters, CalibrationResult):
        settings.update(parameters.settings)
        params = {**parameters.fixed, **parameters.parameters}
    elif parameters is not None:
        params = {k: float(v) for k, v in dict(parameters).items()}
    fe = {**settings["fe_options"], **fe_options}
    _check_fe_options({k: v for k, v in fe.items() if k != "physics"})
    names = {c.name for c in cases}
    keep = {k: v for k, v in params.items() if "@" not in k or k.split("@", 1)[1] in names}
    model = _Model(cases, (), keep, n_elements or settings["n_elements"],
                   n_modes or settings["n_modes"], fe, settings["static_options"],
                   settings.get("matching", "rank"))
    f, _ = model.evaluate(np.zeros(0), jacobian=False)
    return _prediction(cases, f)


# ---------------------------------------------------------------------------------- paper
@dataclass(frozen=True, eq=False, repr=False)
class PaperCalibration(SummaryMixin):
    """Calibration on some of the paper's configurations, prediction of the others.

    Attributes
    ----------
    target : str
        "table3" (experiments) or "table2" (the paper's model).
    fit_configs, test_configs : tuple of int
    result : CalibrationResult
        Fit on ``fit_configs``.
    held_out : Prediction
        Prediction of ``test_configs`` with the calibrated parameters.
    tensions : dict
        Tensions [N] used for every configuration (configs 4-5: see ``tension_source``).
    tension_source : str
    paper_rms_percent : float
        RMS of the paper's own Table 2 against the same held-out Table 3 entries (for
        comparison; only for target "table3").

    Examples
    --------
    Get one from :func:`calibrate_paper`:

    >>> import casbeam
    >>> pc = casbeam.calibrate_paper()
    >>> pc.fit_configs, pc.test_configs
    ((2, 3, 6), (1, 4, 5))
    >>> round(pc.result.parameters["E"] / 1e9, 1)                       # [GPa]
    34.1
    """

    target: str
    fit_configs: tuple
    test_configs: tuple
    result: CalibrationResult
    held_out: Prediction
    tensions: dict
    tension_source: str
    paper_rms_percent: float

    def _summary(self):
        return [("target", self.target), ("fit_configs", list(self.fit_configs)),
                ("held_out_rms_percent", self.held_out.rms_percent),
                ("paper_rms_percent", self.paper_rms_percent)]


def _paper_cases(configs, target, tensions, tip_mass, beam=None, noise=None):
    from .. import paper
    data = paper.TABLE3 if target == "table3" else paper.TABLE2
    out = []
    for c in configs:
        # per-entry 1-sigma [Hz]: relative model error and the peak-picking resolution
        sig = None if noise is None else np.sqrt((float(noise["rel"]) * data[:, c - 1]) ** 2
                                                  + float(noise["resolution_hz"]) ** 2 / 12.0)
        # 0 N (config 1): no cable at all, as in reproduction.paper_case - the degenerate XY/XZ
        # pairs of Table 2 and the unresolved pairs of Table 3 show no spring acted
        cab = None if tensions[c] == 0.0 else paper.cable(c, tension=tensions[c])
        out.append(CalibrationCase(str(c), beam or paper.TABLE1_BEAM, data[:, c - 1],
                                   paper.TABLE2_PLANES[:, c - 1], cable=cab, tip_mass=tip_mass,
                                   sigma_hz=None if sig is None else np.nan_to_num(sig, nan=1.0)))
    return out


@_threads.limited
def calibrate_paper(*, target: str = "table3", fit_configs: Sequence[int] = (2, 3, 6),
                    parameters: Sequence[str] = ("dynamic_tip_mass", "E", "cable_stiffness"),
                    tensions: Mapping | None = None, prestress: bool = True,
                    cable_ground="base", n_elements: int = 10, n_modes: int = 12,
                    initial: Mapping | None = None, noise: Mapping | None = None,
                    **fe_options) -> PaperCalibration:
    """Calibrate on some of the paper's configurations and predict the held-out ones.

    Default model (chosen by a systematic comparison, docs/sensitivity.md): the stated
    statics (Table 1 rod, 15 g accelerometer weight, stated anchor and tensions), stress
    stiffening on, the cable spring grounded at the clamp (the paper's own modelling
    assumption, :data:`casbeam.paper.REPRODUCED_CABLE_GROUND`, without which its Table 2 cannot
    be reproduced), and three calibrated parameters: the effective *dynamic* tip mass (the
    hanging accelerometer's weight loads the statics in full, but its inertia is only partly
    coupled to the rod), E and the cable/sensor spring stiffness.  Config 1 (0 N) has no
    cable.  Measured: fit on 2, 3, 6 at 9.1 % RMS, held-out 1, 4, 5 at 6.9 % RMS (the
    paper's own Table 2: 19.0 % on the same entries).

    Parameters
    ----------
    target : {"table3", "table2"}
        Fit the experiments (Table 3; NaN entries skipped) or the paper's FE model (Table 2).
    fit_configs : sequence of int
        Configurations (1-6) to fit on; the default 2, 3, 6 are those with a stated
        non-zero tension, so the held-out ones are the cable-free config 1 and the two
        configs whose tension had to be inferred.
    parameters : sequence of str
        Calibrated parameters (shared names, see :func:`calibrate`).
    tensions : mapping config -> N, optional
        Override tensions.  Default: stated ones, and for configs 4-5 (not stated)
        :data:`casbeam.paper.INFERRED_TENSIONS`, inferred from the paper's Table 2 alone
        (its model was run at the true tensions), so the held-out experiments stay unseen.
    prestress : bool
        Stress stiffening (geometric stiffness of the static forces and of the cable):
        the tangent stiffness about the bent equilibrium.  Default on.
    cable_ground : "base", "anchor", None or point (x, y)
        Grounding point of the cable spring: "base" = the clamp at (0, 0) (default),
        "anchor" = the cable origin, None = no spring (constant-tension cable only).
    n_elements, n_modes, **fe_options
        FE settings (see :func:`casbeam.build_fe_model`), e.g. ``tip_rotary_inertia`` or
        ``physics=`` (clamp springs, tip body; their names are calibratable parameters);
        also ``loss``, ``f_scale``, ``ftol``, ``max_nfev``, ``matching`` of :func:`calibrate`
        (an assignment starts from the plane-rank optimum).
    initial : mapping, optional
        Starting values by parameter name (see :func:`calibrate`).
    noise : mapping, optional
        ``{"rel": s, "resolution_hz": D}``: weigh each fitted entry by its 1-sigma
        ``sqrt((s f)^2 + D^2 / 12)`` [Hz] (relative model error ``s``, peak-picking grid ``D``,
        ``crossval.noise_weighted``); default: relative residuals, equal weights.

    Returns
    -------
    PaperCalibration

    Examples
    --------
    >>> import casbeam
    >>> pc = casbeam.calibrate_paper()
    >>> round(pc.held_out.rms_percent, 1), round(pc.paper_rms_percent, 1)
    (6.9, 19.0)
    """
    from .. import paper
    if target not in ("table3", "table2"):
        raise ValueError(f"target must be 'table3' or 'table2', got {target!r}")
    fit = tuple(int(c) for c in fit_configs)
    if not fit or any(c not in range(1, 7) for c in fit) or len(set(fit)) != len(fit):
        raise ValueError(f"fit_configs must be distinct configurations in 1..6, got {fit_configs!r}")
    if isinstance(cable_ground, str) and cable_ground not in ("base", "anchor"):
        raise ValueError(f"cable_ground must be 'base', 'anchor', None or a point (x, y), got "
                         f"{cable_ground!r}")
    test = tuple(c for c in range(1, 7) if c not in fit)
    ground = paper.REPRODUCED_CABLE_GROUND if cable_ground == "base" else cable_ground
    fe = dict(prestress=prestress, cable_ground=ground, **fe_options)
    given = {int(k): float(v) for k, v in dict(tensions or {}).items()}
    T = {c: paper.config_tension(c, given) for c in range(1, 7)}
    source = ("configs 4-5 from paper.INFERRED_TENSIONS (least squares against Table 2, the "
              "paper's model), others stated")
    if given:
        source = f"given for configs {sorted(given)}; " + source
    cases_fit = _paper_cases(fit, target, T, paper.TIP_MASS, noise=noise)
    if fe.get("matching", "rank") != "rank":
        # the assignment is piecewise constant in the parameters: start it from the rank
        # pairing's optimum (a cold start stalls on its jumps, 13 % instead of 5.4 %)
        initial = calibrate(cases_fit, parameters, n_elements=n_elements, n_modes=n_modes,
                            initial=initial, **{**fe, "matching": "rank"}).parameters
    res = calibrate(cases_fit, parameters, n_elements=n_elements, n_modes=n_modes,
                    initial=initial, **fe)
    held = predict(_paper_cases(test, target, T, paper.TIP_MASS), res) if test else \
        Prediction((), float("nan"), {})
    prms = float("nan")
    if target == "table3" and test:
        errs = []
        for c in test:
            m = paper.TABLE3[:, c - 1]
            ok = ~np.isnan(m)
            errs.append(paper.TABLE2[ok, c - 1] / m[ok] - 1.0)
        prms = float(100 * np.sqrt(np.mean(np.concatenate(errs) ** 2)))
    return PaperCalibration(target, fit, test, res, held, T, source, prms)
