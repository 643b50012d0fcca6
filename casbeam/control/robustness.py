"""One controller across operating points, the taut-cable pretension, and tension schedules."""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import _threads
from .. import _validate as _v
from .._display import SummaryMixin
from ..errors import CasbeamError
from .design import _design
from .metrics import _tests, loop_margins
from .paper_case import _PlantSource
from .simulation import closed_loop

__all__ = [
    "PretensionResult",
    "RobustnessResult",
    "ScheduleResult",
    "min_pretension_taut",
    "robustness_sweep",
    "tension_schedule",
]


@dataclass(frozen=True, eq=False, repr=False)
class RobustnessResult(SummaryMixin):
    """One controller evaluated on several operating points (configs, tensions).

    Arrays are indexed like ``labels``.  Margins are of the loop
    ``L = -K G_yu`` (negative-feedback convention of the ``u = K y`` loop) on
    the full-order plant: ``gain_margin_db`` the smallest |gain change| [dB]
    that reaches the -180 deg crossing, ``phase_margin_deg`` the smallest phase
    margin at a unit-gain crossing, ``modulus_margin = 1 / ||S||_inf`` (the
    distance of the Nyquist curve to -1, exact via the H-infinity norm); NaN at an
    unstable operating point (``stable`` False), where no margin exists.

    Examples
    --------
    Get one from :func:`robustness_sweep`:

    >>> from casbeam import paper_plant, design_controller, robustness_sweep
    >>> prob, res = design_controller(paper_plant())
    >>> rs = robustness_sweep(res.controller, configs=(2,), t_impulse=1.0, random_duration=1.0)
    >>> rs.labels, rs.stable.tolist()
    (('config 2',), [True])
    >>> bool(rs.gain_margin_db[0] > 0.0)                                   # [dB]
    True
    """

    labels: tuple
    tensions_N: np.ndarray
    stable: np.ndarray
    max_pole_real: np.ndarray
    settling_time_open_s: np.ndarray
    settling_time_closed_s: np.ndarray
    rms_ratio: np.ndarray
    gain_margin_db: np.ndarray
    phase_margin_deg: np.ndarray
    modulus_margin: np.ndarray
    min_pretension_taut_N: np.ndarray

    @property
    def all_stable(self) -> bool:
        """Stable on the full-order plant at every operating point."""
        return bool(np.all(self.stable))

    def _summary(self):
        ok = self.stable
        worst = float(np.max(self.settling_time_closed_s[ok])) if ok.any() else float("nan")
        return [("points", len(self.labels)), ("tensions [N]", self.tensions_N),
                ("unstable", [lab for lab, s in zip(self.labels, ok) if not s]),
                ("worst stable settling [s]", worst),
                ("worst stable RMS ratio", float(np.max(self.rms_ratio[ok])) if ok.any()
                 else float("nan"))]

    def table(self) -> str:
        """Plain-text table of the sweep."""
        head = (f"{'case':>14} {'P [N]':>7} {'stable':>6} {'ts_open':>8} {'ts_cl':>7} "
                f"{'rms':>6} {'GM dB':>7} {'PM deg':>7} {'mod.m':>6} {'P_taut':>7}")
        rows = [head]
        for i, lab in enumerate(self.labels):
            if self.stable[i]:
                marg = (f"{self.gain_margin_db[i]:7.2f} {self.phase_margin_deg[i]:7.1f} "
                        f"{self.modulus_margin[i]:6.3f}")
            else:
                marg = f"{'unstable':>7} {'-':>7} {'-':>6}"
            rows.append(f"{lab:>14} {self.tensions_N[i]:7.3f} {bool(self.stable[i])!s:>6} "
                        f"{self.settling_time_open_s[i]:8.3f} {self.settling_time_closed_s[i]:7.3f}"
                        f" {self.rms_ratio[i]:6.3f} {marg} "
                        f"{self.min_pretension_taut_N[i]:7.3f}")
        return "\n".join(rows)

    def as_dict(self) -> dict:
        """Plain lists by field; at an unstable point the margins are ``None`` (an unstable
        loop has no gain or phase margin) and ``stable`` is False."""
        out = {"labels": list(self.labels)}
        margins = ("gain_margin_db", "phase_margin_deg", "modulus_margin")
        for k, v in self.__dict__.items():
            if k == "labels":
                continue
            if v.dtype == bool:
                out[k] = [bool(x) for x in v]
            elif k in margins:
                out[k] = [float(x) if ok and not math.isnan(x) else None
                          for x, ok in zip(v, self.stable)]
            else:
                out[k] = [float(x) for x in v]
        return out


@_threads.limited
def robustness_sweep(controller, *, variant: str = "as_reproduced", rod="table1",
                     configs: Sequence[int] | None = None, tensions: Sequence[float] = (),
                     cable=None, tip_mass: float = 0.0, plant_factory=None,
                     plant_options: dict | None = None,
                     n_elements: int = 10, t_impulse: float = 6.0, random_duration: float = 6.0,
                     dt: float = 1e-3, random_seed: int = 0) -> RobustnessResult:
    """Evaluate one controller across configurations and/or cable tensions, for any rod.

    Each operating point rebuilds the static shape and the FE model (the
    geometry changes with tension) and runs the impulse and random tests on
    the full-order closed loop (see :func:`casbeam.evaluate_design`).  Paper configs 4
    and 5 use the tensions inferred by ``casbeam.paper`` (``INFERRED_TENSIONS``).
    Operating points where the loop is unstable are kept (``stable`` False, settling and
    RMS ratio ``inf``).

    Parameters
    ----------
    controller : LTISystem, StateSpace, (A, B, C, D), HinfResult or (DesignProblem, HinfResult)
        ``u = K y`` (e.g. ``design_controller(...)``).
    variant : str
        Paper rods only: as in :func:`casbeam.paper_plant`.
    rod : {"table1", "control"} or TaperedBeam
        A paper rod by name, or a user's rod (then ``cable`` is required and the operating
        points are ``tensions``).
    configs : sequence of int, optional
        Paper configurations 1-6 (their cable tensions); default ``(1, 2, 3, 6)`` for a
        paper rod, none otherwise.
    tensions : sequence of float
        Extra operating points [N] (paper rods: config 2's geometry at these tensions).
    cable : Cable, optional
        The user's cable (anchor, stiffness; its tension is replaced by each point's).
    tip_mass : float
        The user's tip mass [kg].
    plant_factory : callable, optional
        ``plant_factory(tension) -> BeamPlant`` instead of ``rod``/``cable``.
    plant_options : dict, optional
        Extra keywords of :func:`casbeam.rod_plant` (damping, actuator, sensor, ...).
    n_elements : int
        FE elements.
    t_impulse, random_duration, dt : float
        Impulse and random test durations and time step [s].
    random_seed : int

    Returns
    -------
    RobustnessResult

    Examples
    --------
    >>> from casbeam import paper_plant, design_controller
    >>> G = paper_plant()                          # config 2 (0.98 N), full order
    >>> prob, res = design_controller(G)           # 2 in-plane modes, Riccati
    >>> rs = robustness_sweep(res.controller, configs=(2,), tensions=(2.0,),
    ...                       t_impulse=1.0, random_duration=1.0)
    >>> rs.labels, rs.tensions_N.tolist()          # [N]
    (('config 2', 'P=2 N'), [0.98, 2.0])
    """
    from .. import paper as _paper

    src = _PlantSource(rod, variant=variant, cable=cable, tip_mass=tip_mass,
                       n_elements=n_elements, plant_factory=plant_factory,
                       plant_options=plant_options)
    controller = _controller_of(controller)
    if configs is None:
        configs = (1, 2, 3, 6) if src.is_paper else ()
    if configs and not src.is_paper:
        raise ValueError(f"configs apply to the paper's rods only, got configs={configs!r} with "
                         "a user's rod; give tensions")
    points = []
    for c in configs:
        if c not in _paper.CONFIG_TENSIONS:
            raise ValueError(f"configs must be among 1..6, got {c!r}")
        points.append((f"config {c}", c, None))
    for p in tensions:
        p = _v.nonnegative("tension", p)
        points.append((f"P={p:.3g} N", 2, p))
    if not points:
        raise ValueError("robustness_sweep needs at least one config with a stated tension or "
                         "one tension")
    cols = {k: [] for k in ("P", "stable", "pole", "tso", "tsc", "rms", "gm", "pm", "mm", "taut")}
    for _lab, c, p in points:
        G = src.plant(tension=p, config=c)
        m, _ = _tests(G, controller, t_impulse=t_impulse, dt_impulse=dt,
                      random_duration=random_duration, random_dt=dt, random_seed=random_seed,
                      norms=False)
        cl = closed_loop(G, controller)
        if m.stable:
            gm, pm, mm = loop_margins(G, controller)
        else:       # margins of an unstable loop are not margins: NaN (None in as_dict)
            gm = pm = mm = float("nan")
        for key, val in (("P", np.nan if G.pretension is None else G.pretension),
                         ("stable", m.stable),
                         ("pole", np.max(np.linalg.eigvals(cl.A).real)),
                         ("tso", m.settling_time_open_s), ("tsc", m.settling_time_closed_s),
                         ("rms", m.rms_ratio), ("gm", gm), ("pm", pm), ("mm", mm),
                         ("taut", m.min_pretension_taut_N)):
            cols[key].append(val)
    arr = {k: np.asarray(v, dtype=bool if k == "stable" else float) for k, v in cols.items()}
    return RobustnessResult(tuple(p[0] for p in points), arr["P"], arr["stable"], arr["pole"],
                            arr["tso"], arr["tsc"], arr["rms"], arr["gm"], arr["pm"], arr["mm"],
                            arr["taut"])


@dataclass(frozen=True, repr=False)
class PretensionResult(SummaryMixin):
    """Self-consistent minimum pretension that keeps the cable taut.

    Attributes
    ----------
    tension_N : float
        Smallest static tension ``P`` found (to ``rtol``) with
        ``P >= max(-f_a)`` for the design made at ``P`` (the cable never goes
        slack in the random test); NaN if none below ``p_max``.
    rms_ratio : float
        RMS ratio of that design at that tension (compare with the target).
    meets_rms_target : bool
    converged : bool
    history : tuple of (tension, required_tension, rms_ratio, stable)
        Every tension tried, in order.

    Examples
    --------
    Get one from :func:`min_pretension_taut` (about ten designs, ~2 s):

    >>> from casbeam import min_pretension_taut
    >>> pr = min_pretension_taut(random_duration=1.0)          # doctest: +SKIP
    >>> pr.converged, len(pr.history) > 1                      # doctest: +SKIP
    (True, True)
    """

    tension_N: float
    rms_ratio: float
    meets_rms_target: bool
    converged: bool
    history: tuple

    def _summary(self):
        return [("tension [N]", self.tension_N), ("RMS ratio", self.rms_ratio),
                ("meets RMS target", self.meets_rms_target), ("converged", self.converged),
                ("designs tried", len(self.history))]


@_threads.limited
def _smallest_taut(taut, start, p_max, rtol):
    """Smallest tension for which ``taut(p)`` holds, to relative accuracy ``rtol`` [N].

    Doubles from ``start`` until ``taut`` holds, then bisects between the last tension that
    failed and the first that held (``taut`` is assumed monotone). Returns None when the
    doubling passes ``p_max`` first; ``start`` itself taut returns ``start``.
    """
    lo, P = 0.0, start
    while not taut(P):
        lo, P = P, 2.0 * P
        if P > p_max:
            return None
    hi = P
    while lo > 0 and hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if taut(mid):
            hi = mid
        else:
            lo = mid
    return hi


def min_pretension_taut(variant: str = "as_reproduced", method: str = "riccati", *,
                        rod="table1", cable=None, tip_mass: float = 0.0, plant_factory=None,
                        plant_options: dict | None = None, weights=None, n_modes: int = 2,
                        rms_target: float = 0.22, require_rms_target: bool = False,
                        effort_scales: Sequence[float] = (1.0,),
                        start: float | None = None, p_max: float = 64.0, rtol: float = 0.01,
                        random_duration: float = 6.0, dt: float = 1e-3, random_seed: int = 0,
                        n_elements: int = 10) -> PretensionResult:
    """Minimum pretension [N] that keeps the cable taut under the paper's random test.

    The design is redone at each tension ``P`` (the static shape, the FE model
    and the plant change with it).  ``P`` is *taut* when its design is stable
    on the full-order plant and the random test needs at most ``P`` of
    negative cable force (``max(-f_a) <= P``; with ``require_rms_target``
    also ``rms_ratio <= rms_target``).  From ``start`` (config 2's 0.98 N) the
    tension is doubled until taut (up to ``p_max``), then bisected between the
    last non-taut and the first taut tension to ``rtol``.

    ``effort_scales`` multiplies the control weight ``Wu`` (DC and HF gains):
    at each tension the designs are tried from the largest scale (least cable
    force) down, and the first one meeting ``rms_target`` is used, so the
    answer is the pretension of the *least forceful* design meeting the
    target.  The required force is not monotonic in the tension (each
    tension gets a new design), so the result is the smallest taut tension
    on the search path, not a certified global minimum; ``history`` lists
    every evaluation.

    Parameters
    ----------
    variant, method, rod, n_modes
        As in :func:`paper_design_case`; ``rod`` may be a user's ``TaperedBeam`` (with
        ``cable``, ``tip_mass`` [kg], ``plant_options``) and ``plant_factory(tension)`` any
        plant source (see :func:`robustness_sweep`).
    weights : DesignWeights, optional
        Default: the paper's tuned set for a paper rod, else derived from the plant at each
        tension (:func:`casbeam.derive_weights`).
    rms_target : float
        Target RMS ratio closed/open [-].
    require_rms_target : bool
        Also require ``rms_ratio <= rms_target`` for "taut".
    effort_scales : sequence of float
        Multipliers of the control weight ``Wu`` [-] tried at each tension.
    start : float, optional
        First tension tried [N] (default config 2's 0.98 N, or the user's ``cable.tension``).
    p_max : float
        Largest tension tried [N].
    rtol : float
        Relative tolerance of the bisection [-].
    random_duration, dt : float
        Random test duration and time step [s].
    random_seed, n_elements : int

    Returns
    -------
    PretensionResult
        ``converged`` is False if no taut tension was found below ``p_max``.

    Examples
    --------
    One design per tried tension (about ten designs and random tests, ~2 s):

    >>> from casbeam import min_pretension_taut
    >>> pr = min_pretension_taut(random_duration=1.0)          # doctest: +SKIP
    >>> pr.converged, pr.tension_N >= pr.history[-1][1]        # doctest: +SKIP
    (True, True)
    """
    src = _PlantSource(rod, variant=variant, cable=cable, tip_mass=tip_mass,
                       n_elements=n_elements, plant_factory=plant_factory,
                       plant_options=plant_options)
    if start is None and src.default_tension is None:
        raise ValueError("start is required with a plant_factory (the first tension to try [N])")
    P = _v.positive("start", src.default_tension if start is None else start)
    p_max = _v.positive("p_max", p_max)
    rtol = _v.positive("rtol", rtol)
    hist = []
    cache = {}

    scales = sorted((_v.positive("effort_scales", x) for x in effort_scales), reverse=True)
    if not scales:
        raise ValueError("effort_scales must not be empty")

    def design_at(p):
        G = src.plant(tension=p)
        W0 = src.weights(G, weights, n_modes)
        m = None
        for lam in scales:
            W = W0 if lam == 1.0 else dataclasses.replace(
                W0, control_dc=W0.control_dc * lam, control_hf=W0.control_hf * lam,
                source=f"{W0.source}, Wu x {lam:g}")
            try:
                _, syn = _design(G, W, n_modes, "in-plane", False, method, check=False)
            except CasbeamError:
                continue
            m, _ = _tests(G, syn.controller, t_impulse=1.0, random_duration=random_duration,
                          random_dt=dt, random_seed=random_seed, norms=False)
            if m.stable and m.rms_ratio <= rms_target:
                break
        if m is None:
            raise CasbeamError("no synthesis succeeded")
        return m

    def taut(p):
        try:  # no static equilibrium (tip pulled onto the anchor) counts as not taut
            m = design_at(p)
        except CasbeamError:
            hist.append((float(p), float("inf"), float("inf"), False))
            return False
        hist.append((float(p), float(m.min_pretension_taut_N), float(m.rms_ratio),
                     bool(m.stable)))
        cache[p] = m
        ok = m.stable and m.min_pretension_taut_N <= p
        return bool(ok and (m.rms_ratio <= rms_target or not require_rms_target))

    hi = _smallest_taut(taut, P, p_max, rtol)
    if hi is None:
        return PretensionResult(float("nan"), float("nan"), False, False, tuple(hist))
    m = cache[hi]
    return PretensionResult(float(hi), float(m.rms_ratio), bool(m.rms_ratio <= rms_target), True,
                            tuple(hist))


@dataclass(frozen=True, eq=False, repr=False)
class ScheduleResult(SummaryMixin):
    """Controllers designed at several cable tensions (gain scheduling over tension).

    ``controllers[i]`` is designed and evaluated at ``tensions_N[i]``;
    ``metrics[i]`` is its :class:`ResponseMetrics` on the full-order plant there, and
    ``verifications[i]`` its gate (:func:`casbeam.control.verification.verify_controller`).
    Between grid points, pick the nearest design (or interpolate the measured tension);
    ``between`` gates both neighbouring designs at the midpoint of every interval (where the
    schedule switches), so it shows how far each design holds.

    Attributes
    ----------
    tensions_N : ndarray
    controllers : tuple of LTISystem
    metrics : tuple of ResponseMetrics
    verifications : tuple of ControllerVerification
    between : tuple of (tension [N], design index, ControllerVerification)

    Examples
    --------
    Get one from :func:`tension_schedule`:

    >>> import warnings
    >>> from casbeam import tension_schedule
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")       # the paper's tuned weights slacken the cable
    ...     sc = tension_schedule([0.98, 2.0], random_duration=1.0)            # [N]
    >>> len(sc.controllers), sc.metrics[1].stable, sc.verifications[1].stable
    (2, True, True)
    >>> [round(t, 2) for t, _i, _v in sc.between]       # both designs at the midpoint
    [1.49, 1.49]
    """

    tensions_N: np.ndarray
    controllers: tuple
    metrics: tuple
    verifications: tuple = ()
    between: tuple = ()

    @property
    def all_stable(self) -> bool:
        """Every design stable on the full-order plant at its own tension."""
        return all(m.stable for m in self.metrics)

    @property
    def passed(self) -> bool:
        """Every design passes the gate at its tension and at the neighbouring midpoints."""
        return all(v.passed for v in self.verifications) and all(
            v.passed for _t, _i, v in self.between)

    @property
    def failures(self) -> tuple:
        """Every missed target: ``"<design tension> N design at <tension> N: ..."``."""
        out = []
        for P, v in zip(self.tensions_N, self.verifications):
            out += [f"{P:.4g} N design at {P:.4g} N: {f}" for f in v.failures]
        for t, i, v in self.between:
            out += [f"{self.tensions_N[i]:.4g} N design at {t:.4g} N: {f}" for f in v.failures]
        return tuple(out)

    def _summary(self):
        return [("tensions [N]", self.tensions_N), ("all stable", self.all_stable),
                ("passed", self.passed),
                ("RMS ratio", [m.rms_ratio for m in self.metrics]),
                ("settling closed [s]", [m.settling_time_closed_s for m in self.metrics])]

    def nearest(self, tension: float):
        """Controller designed at the tension closest to ``tension`` [N]."""
        i = int(np.argmin(np.abs(self.tensions_N - _v.nonnegative("tension", tension))))
        return self.controllers[i]


@_threads.limited
def tension_schedule(tensions: Sequence[float], *, variant: str = "as_reproduced",
                     method: str = "riccati", rod="table1", cable=None, tip_mass: float = 0.0,
                     plant_factory=None, plant_options: dict | None = None, weights=None,
                     n_modes: int = 2, random_duration: float = 6.0, dt: float = 1e-3,
                     random_seed: int = 0, n_elements: int = 10, targets: dict | None = None,
                     between: bool = True, warn: bool = True) -> ScheduleResult:
    """Gain-scheduling remedy: one H-infinity design per cable tension [N], each gated.

    The multi-model LMI of :mod:`casbeam.hinf` is a state-feedback design and
    does not apply to the single in-line sensor, so when one controller
    cannot hold the tension range (see :func:`robustness_sweep`) the natural
    output-feedback remedy is a schedule of designs over the measured static
    tension (the servo's torque gives it).  Every design goes through the gate
    (:func:`casbeam.control.verification.verify_controller`) on the full-order plant at its
    tension and, with ``between``, both neighbouring designs at the midpoint of each interval;
    the targets are :func:`casbeam.design_controller`'s (the gate's, with a 10 % RMS
    reduction).

    Parameters
    ----------
    tensions : sequence of float
        Static cable tensions [N], >= 0 (paper rods: config 2's geometry).
    variant, method, rod, n_modes, n_elements
        As in :func:`paper_design_case`; ``rod`` may be a user's ``TaperedBeam`` (with
        ``cable``, ``tip_mass`` [kg], ``plant_options``), or give ``plant_factory``.
    weights : DesignWeights, optional
        Default: the paper's tuned set for a paper rod, else derived from the plant at each
        tension.
    random_duration, dt : float
        Random test duration and time step [s].
    random_seed : int
    targets : dict, optional
        Overrides of the gate's targets (keys of ``DESIGN_TARGETS``; None skips one).
    between : bool
        Also gate the neighbouring designs at the midpoints.
    warn : bool
        Issue a :class:`casbeam.errors.DesignWarning` listing every missed target.

    Returns
    -------
    ScheduleResult

    Warns
    -----
    DesignWarning
        When a design misses a target at its tension or at a midpoint.

    Examples
    --------
    >>> from casbeam import tension_schedule
    >>> sc = tension_schedule([0.98, 2.0], random_duration=1.0, warn=False)
    >>> sc.tensions_N.tolist(), len(sc.controllers)            # [N]
    ([0.98, 2.0], 2)
    >>> all(m.stable for m in sc.metrics), sc.passed           # the paper's weights: slack
    (True, False)
    """
    from . import _search
    from .verification import verify_controller

    Ps = np.array([_v.nonnegative("tension", p) for p in tensions], dtype=float)
    if Ps.size == 0:
        raise ValueError("tensions must not be empty")
    T = _search.default_targets(targets)
    ctrls, mets, vers, plants = [], [], [], []
    src = _PlantSource(rod, variant=variant, cable=cable, tip_mass=tip_mass,
                       n_elements=n_elements, plant_factory=plant_factory,
                       plant_options=plant_options)
    for p in Ps:
        G = src.plant(tension=float(p))
        W = src.weights(G, weights, n_modes)
        _, syn = _design(G, W, n_modes, "in-plane", False, method, check=False)
        m, _ = _tests(G, syn.controller, random_duration=random_duration, random_dt=dt,
                      random_seed=random_seed, dt_impulse=dt)
        ctrls.append(syn.controller)
        mets.append(m)
        vers.append(verify_controller(G, syn.controller, targets=T, warn=False))
        plants.append(G)
    mids = []
    if between and Ps.size > 1:
        order = np.argsort(Ps)
        for a, b in zip(order[:-1], order[1:]):
            t = 0.5 * (Ps[a] + Ps[b])
            try:
                G = src.plant(tension=float(t))
            except CasbeamError:
                continue
            for i in (a, b):
                mids.append((float(t), int(i),
                             verify_controller(G, ctrls[i], targets=T, warn=False)))
    res = ScheduleResult(Ps, tuple(ctrls), tuple(mets), tuple(vers), tuple(mids))
    if warn and not res.passed:
        from ..errors import DesignWarning

        fails = res.failures
        warnings.warn(f"tension_schedule: {len(fails)} target(s) missed on the full-order "
                      "plant: " + " | ".join(fails[:8]) + (" ..." if len(fails) > 8 else "")
                      + " -- casbeam.design_controller(plant) designs each tension "
                      "automatically, casbeam.robust_controller one controller for the range",
                      DesignWarning, stacklevel=3)
    return res


def _controller_of(obj):
    """The controller of a design result / (DesignProblem, HinfResult) / a plain controller."""
    if isinstance(obj, tuple) and len(obj) == 2 and hasattr(obj[1], "controller"):
        return obj[1].controller
    if hasattr(obj, "controller") and not all(hasattr(obj, k) for k in "ABCD"):
        return obj.controller
    return obj

