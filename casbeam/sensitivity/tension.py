"""Tension from measured frequencies and tension for a target tip position.

Public names are re-exported by :mod:`casbeam.sensitivity`; built on
:mod:`casbeam.sensitivity.calibration` (split from it to keep modules small).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import _threads
from .. import _validate as _v
from .calibration import CalibrationCase, CalibrationResult, _Model, calibrate
from .._display import SummaryMixin
from ..beam import Cable, TaperedBeam
from ..elastica import solve_elastica

__all__ = ["TensionEstimate", "TipPositioning", "identify_tension", "tension_for_tip"]


# ---------------------------------------------------------------------------------- tension
@dataclass(frozen=True, eq=False, repr=False)
class TensionEstimate(SummaryMixin):
    """Cable tension identified from measured frequencies.

    Attributes
    ----------
    tension : float
        Estimate [N].
    std : float
        1-sigma uncertainty [N] from the Jacobian (``sigma_hz`` if given, else the
        residual variance).
    residuals_hz : ndarray
        Model minus measured [Hz] at the estimate (measured entries).
    dfdP : ndarray
        Sensitivities of the paired modes [Hz/N] at the estimate.
    result : CalibrationResult

    Examples
    --------
    Get one from :func:`identify_tension`:

    >>> import casbeam
    >>> est = casbeam.identify_tension(casbeam.paper.TABLE1_BEAM, casbeam.paper.cable(2, 1.5),
    ...                                [6.04], planes=["in-plane"], sigma_hz=0.05, tip_mass=0.015)
    >>> bool(abs(est.residuals_hz[0]) < 1e-6), bool(est.dfdP[0] < 0)   # fit; f falls with P
    (True, True)
    """

    tension: float
    std: float
    residuals_hz: np.ndarray
    dfdP: np.ndarray
    result: CalibrationResult

    def _summary(self):
        return [("tension_N", self.tension), ("std_N", self.std),
                ("max_residual_hz", float(np.max(np.abs(self.residuals_hz))))]


@_threads.limited
def identify_tension(beam: TaperedBeam, cable: Cable, measured_hz, *, planes=None,
                     sigma_hz=None, tip_mass: float = 0.0, gravity: float = 9.81,
                     n_elements: int = 10, n_modes: int = 12, bounds=(0.0, np.inf),
                     **fe_options) -> TensionEstimate:
    """Estimate the cable tension from one or more measured frequencies.

    Gauss-Newton / trust-region least squares on the tension alone with the exact
    ``d f / d P``; the cable's own tension is the starting point.  Uncertainty:
    ``std = sqrt(s^2 / (J^T J))`` with ``J = d r / d P``; ``s^2 = 1`` when ``sigma_hz`` is
    given (residuals in sigmas), otherwise the residual variance (needs >= 2 frequencies).

    Parameters
    ----------
    beam, cable, tip_mass, gravity
        Static inputs (the cable's tension is the initial guess).
    measured_hz : array_like
        Measured frequencies [Hz] (NaN = not measured).
    planes : array_like of str, optional
        Plane of each entry (pairing as in :class:`CalibrationCase`); None = mode order.
    sigma_hz : float or array_like, optional
        1-sigma frequency errors [Hz].

    Returns
    -------
    TensionEstimate

    Examples
    --------
    >>> import casbeam
    >>> est = casbeam.identify_tension(casbeam.paper.TABLE1_BEAM, casbeam.paper.cable(2, 1.5),
    ...                                [6.04], planes=["in-plane"], sigma_hz=0.05, tip_mass=0.015)
    >>> round(est.tension, 2), round(est.std, 2)                               # [N]
    (2.06, 0.06)
    """
    f = np.array(measured_hz, dtype=float).ravel()
    if sigma_hz is not None and np.ndim(sigma_hz) == 0:
        sigma_hz = np.full(f.size, float(sigma_hz))
    case = CalibrationCase("case", beam, f, planes, cable=cable, tip_mass=tip_mass,
                           gravity=gravity, sigma_hz=sigma_hz)
    m = int(np.sum(~np.isnan(f)))
    if sigma_hz is None and m < 2:
        raise ValueError("with a single measured frequency the uncertainty needs sigma_hz "
                         "(the residual variance is undefined); pass sigma_hz=")
    res = calibrate([case], ["tension"], bounds={"tension": bounds}, n_elements=n_elements,
                    n_modes=n_modes, **fe_options)
    P = res.parameters["tension"]
    mdl = _Model([case], ("tension",), None, n_elements, n_modes, fe_options, None)
    fm, J = mdl.evaluate(np.array([P]))
    ok = ~np.isnan(f)
    return TensionEstimate(P, res.std["tension"], (fm["case"] - f)[ok], J["case"][ok, 0], res)


# ---------------------------------------------------------------------------------- tip
@dataclass(frozen=True, eq=False, repr=False)
class TipPositioning(SummaryMixin):
    """Cable setting that puts the tip at (or nearest to) a target.

    Attributes
    ----------
    tension : float
        Cable tension [N].
    anchor : (float, float)
        Anchor used [m] (optimised if requested).
    tip : ndarray (2,)
        Achieved tip position [m].
    target : ndarray (2,) or float
        Requested point (or tip height).
    distance : float
        Remaining distance to the target [m].
    reached : bool
        ``distance <= tol``; False means ``tip`` is the nearest reachable point within the bounds.
    static : ElasticaSolution

    Examples
    --------
    Get one from :func:`tension_for_tip`:

    >>> import casbeam
    >>> out = casbeam.tension_for_tip(casbeam.paper.TABLE1_BEAM, casbeam.paper.cable(2),
    ...                               target_y=-0.3, tip_mass=0.015)
    >>> round(out.tension, 2), bool(out.distance < 1e-9)                # [N], [m]
    (2.64, True)
    """

    tension: float
    anchor: tuple
    tip: np.ndarray
    target: Any
    distance: float
    reached: bool
    static: Any = field(repr=False)

    def _summary(self):
        return [("tension_N", self.tension), ("tip_m", self.tip), ("distance_m", self.distance),
                ("reached", self.reached)]


@_threads.limited
def tension_for_tip(beam: TaperedBeam, cable: Cable, *, target_xy=None, target_y=None,
                    tip_mass: float = 0.0, gravity: float = 9.81, optimise_anchor: bool = False,
                    tension_bounds=(0.0, 20.0), tol: float = 1e-6,
                    static_options: dict | None = None) -> TipPositioning:
    """Find the tension (optionally the anchor) that puts the tip at a requested point.

    Least squares (trust-region reflective, bounds on the tension) on the tip position
    error with the exact static Jacobian ``d tip / d (P, anchor)`` from
    :meth:`ElasticaSolution.sensitivity`; each static solve warm-starts from the
    previous iterate (continuation along the iterates).  If the target cannot be reached
    within ``tension_bounds`` the nearest reachable point is returned with
    ``reached=False``.

    Parameters
    ----------
    beam, cable, tip_mass, gravity
        Static inputs; the cable's tension (and anchor) is the starting point.
    target_xy : (float, float), optional
        Requested tip point [m].
    target_y : float, optional
        Requested tip height only [m] (give exactly one of the two).
    optimise_anchor : bool
        Also move the anchor (x, y) (3 unknowns; with a 2D target the solution is then not
        unique and the least-norm change from the initial anchor is preferred by the solver).
    tension_bounds : (float, float)
        Allowed tensions [N]; the default upper bound 20 N keeps the paper's rod below the
        tension where the elastica has several equilibria.
    tol : float
        Distance [m] under which the target counts as reached.

    Returns
    -------
    TipPositioning

    Examples
    --------
    >>> import casbeam
    >>> out = casbeam.tension_for_tip(casbeam.paper.TABLE1_BEAM, casbeam.paper.cable(2),
    ...                               target_y=-0.3, tip_mass=0.015)
    >>> out.reached, round(float(out.tip[1]), 3)                               # [m]
    (True, -0.3)
    """
    if not isinstance(cable, Cable):
        raise TypeError(f"cable must be a Cable, got {type(cable).__name__}")
    if (target_xy is None) == (target_y is None):
        raise ValueError("give exactly one of target_xy=(x, y) or target_y=")
    if target_xy is not None:
        target = _v.finite_array("target_xy", target_xy, shape=(2,))
        comp = np.array([0, 1])
    else:
        target = np.array([_v.real_scalar("target_y", target_y)])
        comp = np.array([1])
    lo, hi = (float(x) for x in tension_bounds)
    if not (0.0 <= lo < hi):
        raise ValueError(f"tension_bounds must satisfy 0 <= low < high, got {tension_bounds!r}")
    tol = _v.positive("tol", tol)
    so = dict(static_options or {})
    state = {"prev": None}

    def solve(z):
        P = float(z[0])
        anchor = (float(z[1]), float(z[2])) if optimise_anchor else cable.anchor
        c = cable.replace(tension=P, anchor=anchor)
        key = z.tobytes()
        if state.get("key") != key:
            st = solve_elastica(beam, cable=c, tip_mass=tip_mass, gravity=gravity,
                                initial=state["prev"], **so)
            state.update(prev=st, key=key)
        return state["prev"]

    names = ("tension", "anchor_x", "anchor_y") if optimise_anchor else ("tension",)
    z0 = np.array([min(max(cable.tension, lo), hi)] + (list(cable.anchor) if optimise_anchor
                                                       else []))
    lb = np.array([lo] + [-np.inf] * (len(names) - 1))
    ub = np.array([hi] + [np.inf] * (len(names) - 1))
    sc = np.array([max(hi - lo, 1e-3) if np.isfinite(hi) else 1.0] + [beam.length] * (len(names) - 1))

    # with a free anchor the solution set is a curve: a weak pull (weight 1e-4, second-order
    # effect on the tip error) towards the initial anchor picks its nearest point
    wreg = 1e-4 if optimise_anchor else 0.0
    u0 = z0 / sc

    def fun(u):
        r = solve(u * sc).tip[comp] - target
        return np.concatenate([r, wreg * (u[1:] - u0[1:])]) if optimise_anchor else r

    def jac(u):
        st = solve(u * sc)
        J = np.column_stack([st.sensitivity(n).tip[comp] for n in names]) * sc[None, :]
        if optimise_anchor:
            J = np.vstack([J, np.c_[np.zeros((2, 1)), wreg * np.eye(2)]])
        return J

    from scipy.optimize import least_squares  # lazily: slow to import

    sol = least_squares(fun, z0 / sc, jac=jac, bounds=(lb / sc, ub / sc), method="trf",
                        xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=100)
    z = sol.x * sc
    st = solve(z)
    dist = float(np.linalg.norm(st.tip[comp] - target))
    anchor = (float(z[1]), float(z[2])) if optimise_anchor else tuple(cable.anchor)
    return TipPositioning(float(z[0]), anchor, np.array(st.tip), target if comp.size == 2
                          else float(target[0]), dist, dist <= tol, st)
