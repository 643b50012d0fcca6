"""One controller for every cable tension: multi-model fixed-order H-infinity for a guyed rod.

:func:`robust_controller` builds the full-order plant at each design tension (statics, FE,
modes, cable direction and sensor gain change with the tension), designs one fixed-order
controller over all of them (the automatic search is in ``casbeam.control._robust``) and
verifies it with the gate at every design tension and on a grid between them;
:func:`check_tensions` repeats the simulated measurements at any other tensions.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import _threads
from .. import _validate as _v
from .._display import SummaryMixin
from ..errors import CasbeamError

__all__ = ["ROBUST_TARGETS", "RangeCheck", "RobustDesign", "TensionMetrics", "check_tensions",
           "robust_controller", "robust_min_pretension"]

#: the issue's targets for the robust design (paper rod, "as reproduced", 0.98-5 N)
ROBUST_TARGETS = {"settling_time_closed_s_max": 1.0, "settling_time_open_s_min": 5.0,
                  "rms_ratio_max": 0.35}


@dataclass(frozen=True, repr=False)
class TensionMetrics(SummaryMixin):
    """One controller measured on the full-order plant at one cable tension.

    Attributes
    ----------
    tension : float
        Static cable tension [N].
    stable : bool
        Full-order closed loop stable.
    max_pole_real : float
        Largest real part of the full-order closed-loop poles [1/s].
    settling_time_open_s, settling_time_closed_s : float
        2 % settling of the tip-displacement norm after a 1 N s tip impulse along Y [s]
        (``inf`` closed loop when unstable; ``nan`` when only stability was checked).
    rms_ratio : float
        RMS tip displacement closed / open under 1 N RMS random tip forces along X and Y.
    gain_margin_db, phase_margin_deg, modulus_margin : float
        Margins of the full-order loop (:func:`casbeam.loop_margins`) [dB], [deg], [-].
    min_pretension_taut_N : float
        ``max(-f_a)`` in the random test: the static tension the cable needs to stay taut [N].
    taut : bool
        ``min_pretension_taut_N <= tension`` (the cable, which can only pull, never slackens).
    rms_ratio_clipped, slack_fraction_clipped : float
        The random test with the unilateral cable simulated (force clipped at ``-tension``);
        ``nan`` unless requested.

    Examples
    --------
    Get them from :func:`robust_controller` (``.per_tension``) or :func:`check_tensions`:

    >>> from casbeam.control.robust import TensionMetrics
    >>> m = TensionMetrics(2.0, True, -0.5, 6.0, 0.2, 0.25, 8.0, 60.0, 0.7, 0.1, True)
    >>> m.taut, m.rms_ratio
    (True, 0.25)
    """

    tension: float
    stable: bool
    max_pole_real: float
    settling_time_open_s: float
    settling_time_closed_s: float
    rms_ratio: float
    gain_margin_db: float
    phase_margin_deg: float
    modulus_margin: float
    min_pretension_taut_N: float
    taut: bool
    rms_ratio_clipped: float = float("nan")
    slack_fraction_clipped: float = float("nan")

    def _summary(self):
        return [("tension_N", self.tension), ("stable", self.stable),
                ("settling_closed_s", self.settling_time_closed_s), ("rms_ratio", self.rms_ratio),
                ("GM_dB", self.gain_margin_db), ("PM_deg", self.phase_margin_deg)]

    def as_dict(self) -> dict:
        return {k: (bool(v) if isinstance(v, (bool, np.bool_)) else float(v))
                for k, v in dataclasses.asdict(self).items()}


@dataclass(frozen=True, repr=False, eq=False)
class RangeCheck(SummaryMixin):
    """One controller screened on the full-order plant at tensions between the design ones.

    The numbers of the single-tension design search's screen (the gate's analytic numbers
    without the impulse peak; the modulus margin on a dense frequency grid), one entry per
    tension; ``ok[i]`` is every screened target met there.

    Attributes
    ----------
    tensions : ndarray
        Static cable tensions [N].
    ok, stable : ndarray of bool
    max_pole_real, rms_ratio, force_rms_N, slack_probability, compliance_ratio,
    modulus_margin : ndarray
        Largest closed-loop pole real part [1/s], tip RMS closed/open, cable force RMS [N],
        ``P(f_a < -P0)``, static compliance closed/open, ``1 / ||S||_inf``.
    failures : tuple of str
        One sentence per missed target, naming the tension.

    Examples
    --------
    Get one from :func:`robust_controller` (``.grid``):

    >>> import numpy as np
    >>> rc = RangeCheck(np.array([1.5]), np.array([True]), np.array([True]),
    ...                 np.array([-0.3]), np.array([0.7]), np.array([0.2]), np.array([1e-9]),
    ...                 np.array([1.0]), np.array([0.9]), ())
    >>> rc.passed, rc.worst("rms_ratio")
    (True, 0.7)
    """

    tensions: np.ndarray
    ok: np.ndarray
    stable: np.ndarray
    max_pole_real: np.ndarray
    rms_ratio: np.ndarray
    force_rms_N: np.ndarray
    slack_probability: np.ndarray
    compliance_ratio: np.ndarray
    modulus_margin: np.ndarray
    failures: tuple = ()

    @property
    def passed(self) -> bool:
        """Every screened target met at every tension (True for an empty check)."""
        return bool(np.all(self.ok))

    def worst(self, key: str) -> float:
        """Largest value of ``key`` (smallest for ``modulus_margin``); NaN if empty."""
        v = np.asarray(getattr(self, key), dtype=float)
        if not v.size:
            return float("nan")
        return float(v.min() if key == "modulus_margin" else v.max())

    def as_dict(self) -> dict:
        out = {k: [bool(x) if v.dtype == bool else float(x) for x in v]
               for k, v in self.__dict__.items() if isinstance(v, np.ndarray)}
        out["failures"] = list(self.failures)
        out["passed"] = self.passed
        return out

    def _summary(self):
        return [("tensions", self.tensions.size), ("passed", self.passed),
                ("worst RMS ratio", self.worst("rms_ratio")),
                ("worst modulus margin", self.worst("modulus_margin"))]

    @classmethod
    def from_rows(cls, rows, targets, dt):
        """From the screen's dicts (``_robust.check_grid``)."""
        from . import _robust

        def col(key, fill):
            return np.array([r.get(key, fill) for r in rows], dtype=float)

        fails = []
        for r in rows:
            fails += _robust.screen_failures(r, targets, dt)
        return cls(col("tension", np.nan), np.array([bool(r.get("passed")) for r in rows]),
                   np.array([bool(r.get("stable")) for r in rows]), col("max_pole_real", np.inf),
                   col("rms_ratio", np.inf), col("force_rms_N", np.inf),
                   col("slack_probability", 1.0), col("compliance_ratio", np.inf),
                   col("modulus_margin", 0.0), tuple(fails))


@dataclass(frozen=True, repr=False, eq=False)
class RobustDesign(SummaryMixin):
    """A single controller designed for a set of cable tensions, verified over the range.

    Attributes
    ----------
    controller : LTISystem
        ``u = K y`` (sensor signal [m] -> cable force command [N]); ``.A .B .C .D``.
    gamma : float
        Verified worst weighted closed-loop H-infinity norm over the design plants.
    tensions : ndarray
        Design tensions [N] (sorted).
    weighted_norms : ndarray
        Weighted closed-loop norm at every design tension.
    per_tension : tuple of ControllerVerification
        The gate (:func:`casbeam.control.verification.verify_controller`) on the full-order
        plant at every design tension.
    grid : RangeCheck
        The screened gate at tensions between the design tensions (``grid`` per interval).
    order, n_modes : int
        Controller order; modes of each design model.
    weights : DesignWeights
    synthesis : StructuredResult
        The optimiser's record (starts, their norms, iterations).
    single_model_gammas : ndarray
        Optimal full-order single-model (Riccati) norm at each design tension: a lower bound
        of what any controller achieves there, so ``gamma`` cannot be below their maximum.
    design_time_s : float
        Wall time of the design, gate and grid included [s].
    metrics : tuple of TensionMetrics
        Simulated impulse and random tests at the design tensions (``simulate=True``), else
        empty.
    targets : dict
        The targets applied (keys of :data:`casbeam.control.verification.DESIGN_TARGETS`).
    settings : dict
        Design model, static correction, control-weight scale, shape, bandwidth.
    search : tuple of dict
        Every level and synthesis the automatic search tried, with its worst screened
        numbers (the trade-off between force, margin and RMS ratio).
    starts : tuple of (str, float)
        The evaluated starts of the synthesis and their worst weighted norm.

    Examples
    --------
    Get one from :func:`robust_controller` (see there); ``trade_off`` lists the worst numbers
    over the design tensions and the grid, ``table()`` all of them.

    >>> from casbeam.control.robust import ROBUST_TARGETS   # the paper's (simulated) targets
    >>> ROBUST_TARGETS["rms_ratio_max"]
    0.35
    """

    controller: object
    gamma: float
    tensions: np.ndarray
    weighted_norms: np.ndarray
    per_tension: tuple
    grid: object
    order: int
    n_modes: int
    weights: object
    synthesis: object
    single_model_gammas: np.ndarray
    design_time_s: float
    metrics: tuple = ()
    targets: dict = dataclasses.field(default_factory=dict)
    settings: dict = dataclasses.field(default_factory=dict)
    search: tuple = ()
    starts: tuple = ()

    @property
    def all_stable(self) -> bool:
        """Full-order closed loop stable at every design tension and grid tension."""
        return all(v.stable for v in self.per_tension) and bool(np.all(self.grid.stable))

    @property
    def passed(self) -> bool:
        """The gate passed at every design tension and the screen at every grid tension."""
        return all(v.passed for v in self.per_tension) and self.grid.passed

    @property
    def failures(self) -> tuple:
        """Every missed target, naming the tension."""
        out = []
        for P, v in zip(self.tensions, self.per_tension):
            out += [f"{P:.4g} N: {f}" for f in v.failures]
        return tuple(out) + tuple(self.grid.failures)

    @property
    def meets_targets(self) -> dict:
        """Each target -> met at every design tension (and grid tension where screened)."""
        T = self.targets
        per, g = self.per_tension, self.grid
        out = {"stable": self.all_stable}
        if T.get("modulus_margin_min") is not None:
            vals = [v.modulus_margin for v in per] + list(g.modulus_margin)
            out["modulus_margin"] = bool(min(vals) >= T["modulus_margin_min"])
        for key, name in (("rms_ratio_max", "rms_ratio"), ("compliance_ratio_max",
                                                         "compliance_ratio"),
                          ("slack_probability_max", "slack_probability")):
            if T.get(key) is None:
                continue
            vals = [getattr(v, name) for v in per] + list(getattr(g, name))
            strict = key == "rms_ratio_max"
            out[name] = bool(all((x < T[key]) if strict else (x <= T[key]) for x in vals))
        if T.get("impulse_peak_ratio_max") is not None:
            out["impulse_peak_ratio"] = all(v.impulse_peak_ratio <= T["impulse_peak_ratio_max"]
                                            for v in per)
        return out

    @property
    def trade_off(self) -> dict:
        """The worst numbers across the range (design tensions and grid)."""
        per, g = self.per_tension, self.grid

        def worst(name, fn=max):
            vals = [getattr(v, name) for v in per] + list(getattr(g, name, []))
            return float(fn(vals)) if vals else float("nan")

        return {"gamma": float(self.gamma),
                "worst_rms_ratio": worst("rms_ratio"),
                "worst_modulus_margin": worst("modulus_margin", min),
                "worst_force_rms_N": worst("force_rms_N"),
                "worst_slack_probability": worst("slack_probability"),
                "worst_compliance_ratio": worst("compliance_ratio"),
                "worst_impulse_peak_ratio": float(max(v.impulse_peak_ratio for v in per)),
                "worst_gain_margin_db": float(min(v.gain_margin_db for v in per)),
                "worst_phase_margin_deg": float(min(v.phase_margin_deg for v in per)),
                "best_rms_ratio": worst("rms_ratio", min)}

    def table(self) -> str:
        """Plain-text table of the gate at the design tensions and the grid."""
        head = (f"{'P [N]':>7} {'where':>6} {'pass':>5} {'RMS':>6} {'mod.m':>6} {'GM dB':>6} "
                f"{'PM deg':>6} {'F RMS':>6} {'slack':>8} {'compl':>6} {'impulse':>7}")
        rows = [head]
        for P, v in zip(self.tensions, self.per_tension):
            rows.append(f"{P:7.3f} {'design':>6} {v.passed!s:>5} {v.rms_ratio:6.3f} "
                        f"{v.modulus_margin:6.3f} {v.gain_margin_db:6.1f} "
                        f"{v.phase_margin_deg:6.1f} {v.force_rms_N:6.3f} "
                        f"{v.slack_probability:8.2e} {v.compliance_ratio:6.3f} "
                        f"{v.impulse_peak_ratio:7.3f}")
        g = self.grid
        for i, P in enumerate(g.tensions):
            rows.append(f"{P:7.3f} {'grid':>6} {bool(g.ok[i])!s:>5} {g.rms_ratio[i]:6.3f} "
                        f"{g.modulus_margin[i]:6.3f} {'':>6} {'':>6} {g.force_rms_N[i]:6.3f} "
                        f"{g.slack_probability[i]:8.2e} {g.compliance_ratio[i]:6.3f} {'':>7}")
        return "\n".join(rows)

    def _summary(self):
        t = self.trade_off
        return [("passed", self.passed), ("gamma", self.gamma), ("order", self.order),
                ("tensions_N", [float(self.tensions.min()), float(self.tensions.max())]),
                ("worst_rms_ratio", t["worst_rms_ratio"]),
                ("worst_modulus_margin", t["worst_modulus_margin"])]

    def as_dict(self) -> dict:
        K = self.controller
        return {"gamma": float(self.gamma), "order": int(self.order), "n_modes": int(self.n_modes),
                "passed": self.passed, "all_stable": self.all_stable,
                "tensions_N": [float(x) for x in self.tensions],
                "weighted_norms": [float(x) for x in self.weighted_norms],
                "single_model_gammas": [float(x) for x in self.single_model_gammas],
                "design_time_s": float(self.design_time_s),
                "per_tension": [v.as_dict() for v in self.per_tension],
                "grid": self.grid.as_dict(), "trade_off": self.trade_off,
                "meets_targets": self.meets_targets, "failures": list(self.failures),
                "metrics": [m.as_dict() for m in self.metrics],
                "settings": {k: v for k, v in self.settings.items()},
                "search": [dict(r) for r in self.search],
                "starts": [[lab, float(g)] for lab, g in self.starts],
                "controller": {k: np.asarray(getattr(K, k)).tolist() for k in "ABCD"}}


# ---------------------------------------------------------------------------- plants
def _check_inputs(beam, cable):
    from ..beam import Cable, TaperedBeam

    if not isinstance(beam, TaperedBeam):
        raise TypeError(f"beam must be a casbeam.TaperedBeam, got {type(beam).__name__}")
    if not isinstance(cable, Cable):
        raise TypeError(f"cable must be a casbeam.Cable, got {type(cable).__name__}")


def _plant(beam, cable, tension: float, opts: dict):
    """Full-order plant at one tension (:func:`casbeam.rod_plant`: statics, FE, plant)."""
    from .plant import rod_plant

    return rod_plant(beam, cable, tension=float(tension), **opts)


def _measure(G, K, *, full: bool, t_impulse, random_duration, dt, random_seed,
             clipped: bool) -> TensionMetrics:
    from .disturbances import random_disturbance
    from .metrics import loop_margins, response_metrics
    from .simulation import closed_loop, simulate_closed_loop

    cl = closed_loop(G, K)
    pole = float(np.max(np.linalg.eigvals(cl.A).real))
    stable = bool(cl.is_stable())
    nan, inf = float("nan"), float("inf")
    T = float(G.pretension if G.pretension is not None else nan)
    if not full:
        return TensionMetrics(T, stable, pole, nan, nan if stable else inf,
                              nan if stable else inf, nan, nan, nan, nan, False)
    m = response_metrics(G, K, t_impulse=t_impulse, dt_impulse=dt,
                         random_duration=random_duration, random_dt=dt, random_seed=random_seed)
    gm, pm, mm = loop_margins(G, K) if stable else (0.0, 0.0, 0.0)
    rc = sf = nan
    if clipped and stable:
        rnd = random_disturbance(random_duration, dt, rms=1.0, directions=("x", "y"),
                                 seed=random_seed)
        sim = simulate_closed_loop(G, K, t=rnd.t, disturbance=rnd, nonlinear=True,
                                   saturate=True)
        sim_o = simulate_closed_loop(G, None, t=rnd.t, disturbance=rnd)
        rc = float(np.sqrt(np.mean(sim.tip_norm**2)) / np.sqrt(np.mean(sim_o.tip_norm**2)))
        sf = float(sim.slack_fraction)
    taut = bool(stable and m.min_pretension_taut_N <= T)
    return TensionMetrics(T, stable, pole, float(m.settling_time_open_s),
                          float(m.settling_time_closed_s), float(m.rms_ratio), float(gm),
                          float(pm), float(mm), float(m.min_pretension_taut_N), taut, rc, sf)


# ---------------------------------------------------------------------------- entry points
def _tensions(name, tensions) -> np.ndarray:
    arr = _v.finite_array(name, tensions, ndim=1)
    if arr.size == 0:
        raise ValueError(f"{name} must contain at least one tension")
    if np.any(arr < 0):
        raise ValueError(f"{name} must be >= 0 N, got {arr.tolist()}")
    return arr


_STRUCT_OPTIONS = ("starts", "riccati_starts", "n_random", "static_starts", "n_finish", "seed",
                   "max_iter", "ftol", "strictly_proper")


@_threads.limited
def robust_controller(beam, cable, tensions: Sequence[float], *, tip_mass: float = 0.0,
                      order: int = 4, weights=None, n_elements: int = 10,
                      fe_options: dict | None = None, statics_options: dict | None = None,
                      n_modes: int | None = None, static_correction: bool | None = None,
                      targets: dict | None = None, grid: int = 3, dt: float | None = None,
                      progress: bool | None = None, simulate: bool = False,
                      t_impulse: float = 8.0, random_duration: float = 6.0,
                      random_seed: int = 0, clipped: bool = False,
                      **options) -> RobustDesign:
    """One fixed-order H-infinity controller for a guyed rod over a range of cable tensions.

    At each design tension the full-order plant is built (:func:`casbeam.rod_plant`: static
    shape, FE model, modes, cable direction and sensor gain all change with the tension).

    **Automatic** (``weights`` not given): the design model and the weights are chosen as the
    single-tension search of :func:`casbeam.design_controller` chooses them, for the whole
    range (see ``casbeam.control._robust``): the largest mode count that search picks at any
    design tension, with static correction; the weights of :func:`casbeam.derive_weights`
    with the force budget of the **lowest** design tension (``P_min / 3``: the cable must stay
    taut everywhere); the control-penalty level bisected to the smallest value that meets the
    safety targets at every design tension; then one controller of ``order`` states by
    :func:`casbeam.hinf.hinfstruct`, started from every design tension's Riccati design
    reduced to the order (the best ones) plus hinfstruct's own starts.

    **Given weights**: the old design (``n_modes`` in-plane modes, default 4, no static
    correction unless asked), the same starts; the result is gated, a missed target warns.

    Every result goes through the gate on the **full-order** plant
    (:func:`casbeam.control.verification.verify_controller`) at every design tension, and
    through the gate's screen (everything but the impulse peak, margins on a dense grid) at
    ``grid`` tensions inside each interval between design tensions.  The targets are those of
    :func:`casbeam.design_controller`: the gate's, with an RMS reduction of at least 10 %.

    Parameters
    ----------
    beam : TaperedBeam
    cable : Cable
        Anchor and stiffness (its tension is replaced by each design tension).
    tensions : sequence of float
        Design tensions [N], > 0 (e.g. 5-8 points over the operating range).
    tip_mass : float
        Tip mass [kg] (statics and dynamics; ``fe_options={"tip_mass": m}`` sets another
        dynamic one).
    order : int
        Controller order (0: static gain).
    weights : DesignWeights, optional
        Fixed weights for every tension (the paper's tuned set is
        :func:`casbeam.paper_weights`); default: the automatic design.
    n_elements, fe_options, statics_options
        As in :func:`casbeam.rod_plant`.
    n_modes : int, optional
        Modes of each design model (default: automatic / 4 with given weights).
    static_correction : bool, optional
        Keep the truncated modes' static response (default: True automatic, False given).
    targets : dict, optional
        Overrides of the targets (keys of ``DESIGN_TARGETS``; None skips one).
    grid : int
        Tensions checked inside each interval between design tensions (0: none).
    dt : float, optional
        Sample time of the real-time controller [s]: the controller bandwidth is limited to
        ``0.45 pi / dt`` and the sampled loop is verified.
    progress : bool, optional
        Show a progress bar (default: when stderr is a terminal).
    simulate : bool
        Also run the simulated impulse and random tests at the design tensions
        (``metrics``: settling times, the pretension the random test needs).
    t_impulse, random_duration : float
        Impulse and random test durations with ``simulate`` [s] (1 ms steps).
    random_seed : int
        Seed of the random test.
    clipped : bool
        With ``simulate``: also the random test with the unilateral cable (slack clip).
    **options
        Passed to :func:`casbeam.hinf.hinfstruct`: ``starts`` (added to the evaluated
        Riccati starts), ``riccati_starts`` (0), ``n_random`` (1), ``static_starts`` (12 at
        order 0, else 0), ``n_finish`` (1), ``seed``, ``max_iter`` (100), ``ftol`` (1e-4),
        ``strictly_proper``.

    Returns
    -------
    RobustDesign
        ``controller``, ``gamma`` (verified worst weighted norm), ``per_tension`` (the
        gate), ``grid`` (the screen between), ``trade_off``, ``passed``.

    Raises
    ------
    ValueError, TypeError
        Bad rod, cable, tensions or options.
    DesignError
        Automatic design only: no controller found meets the targets over the range.  The
        message names the tensions and the limit: with the full-order LQG at each failing
        tension's own force budget (pretension / 3) it says whether any linear controller
        could (the pretension is the limit) or not (then the range is: split it, use
        :func:`casbeam.tension_schedule`, or relax the targets).  ``err.design`` is the best
        RobustDesign found, ``err.limits`` the LQG's ``(tension, RMS ratio)`` pairs.
    SynthesisError
        No controller of this order stabilises every design plant.

    Warns
    -----
    DesignWarning
        Given weights, when the gate or the grid misses a target (the numbers and what to
        try).

    Examples
    --------
    The paper's rod ("as reproduced": 5.1 g dynamic tip mass, cable spring grounded at the
    base) over 0.98-5 N with the automatic design (a few s):

    >>> from casbeam import paper
    >>> fe = {"tip_mass": paper.REPRODUCED_TIP_MASS, "cable_ground": paper.REPRODUCED_CABLE_GROUND}
    >>> r = robust_controller(paper.TABLE1_BEAM, paper.cable(2), [0.98, 2.0, 3.0, 4.0, 5.0],
    ...                       tip_mass=paper.TIP_MASS, fe_options=fe)
    >>> r.passed, r.controller.A.shape, len(r.per_tension), r.grid.tensions.size
    (True, (4, 4), 5, 12)
    >>> bool(r.trade_off["worst_rms_ratio"] < 0.9), bool(r.gamma > 0.999 * max(r.single_model_gammas))
    (True, True)
    """
    from ..errors import DesignWarning, SynthesisError
    from . import _robust, _search
    from .verification import verify_controller
    from .weights import DesignWeights

    t0 = time.perf_counter()
    _check_inputs(beam, cable)
    Ts = np.unique(_tensions("tensions", tensions))
    bad = set(options) - set(_STRUCT_OPTIONS)
    if bad:
        raise TypeError(f"robust_controller got unexpected options {sorted(bad)}; allowed: "
                        f"{_STRUCT_OPTIONS}")
    if weights is not None and not isinstance(weights, DesignWeights):
        raise TypeError(f"weights must be a casbeam.DesignWeights, got {type(weights).__name__}")
    if n_modes is not None and (isinstance(n_modes, bool) or not isinstance(
            n_modes, (int, np.integer)) or n_modes < 1):
        raise ValueError(f"n_modes must be an integer >= 1, got {n_modes!r}")
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
        raise ValueError(f"order must be an integer >= 0, got {order!r}")
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 0:
        raise ValueError(f"grid must be an integer >= 0, got {grid!r}")
    dt = None if dt is None else _v.positive("dt", dt)
    bw = None if dt is None else 0.45 * np.pi / dt
    T = _search.default_targets(targets)
    opts = dict(tip_mass=tip_mass, n_elements=n_elements, fe_options=fe_options,
                statics_options=statics_options)
    Tg = _robust.grid_between(Ts, int(grid))
    auto = weights is None
    bar = _robust.progress_bar(progress, Ts.size * 2 + Tg.size + (_search._LAM_STEPS + 2 if auto else 1),
                    "robust_controller")
    try:
        fulls = []
        for P0 in Ts:
            fulls.append(_plant(beam, cable, P0, opts))
            bar.update()
        sc = True if static_correction is None and auto else bool(static_correction)
        rng = _robust.Range(fulls, T, dt, n_modes=(4 if n_modes is None and not auto
                                                   else n_modes),
                            planes="auto" if auto else "in-plane", static_correction=sc)
        grid_screens, log = None, []

        def grid_rows(K):
            nonlocal grid_screens
            if grid_screens is None:
                grid_screens = []
                for P0 in Tg:
                    try:
                        G = _plant(beam, cable, P0, opts)
                        grid_screens.append((P0, _search.Screen(G, T, dt)))
                    except CasbeamError as exc:
                        grid_screens.append((P0, str(exc)[:200]))
                    bar.update()
            rows = []
            for P0, s in grid_screens:
                if isinstance(s, str):
                    rows.append({"tension": float(P0), "stable": False, "error": s,
                                 "passed": False})
                    continue
                m = s.measure(K)
                m.update(tension=float(P0), passed=bool(s.passes(m)),
                         safe=_search.meets(m, {**T, "rms_ratio_max": None}, s.pre, dt))
                rows.append(m)
            return rows

        best = None                 # (key, K, syn, W, singles, record, settings)
        if auto:
            safe = {**T, "rms_ratio_max": None}
            for shape in ({}, {"static_penalty": 10.0}):
                lam = _robust.level_search(rng, order=order, shape=shape, bandwidth=bw,
                                           log=log, tick=bar.update)
                if lam is None:
                    continue
                prev = []
                for attempt in range(_robust.N_RAISES + 1):
                    W = _search._weights(fulls[0], rng.n, rng.planes, lam, shape, bw)
                    try:
                        syn, singles, record, _g, cands = _robust.synthesise(
                            rng, W, order=order, starts=prev, options=options, bandwidth=bw)
                    except SynthesisError:
                        log.append({"stage": "synthesis failed", "control_scale": lam})
                        lam *= 10**0.25
                        continue
                    # the weighted norm is a proxy (its peak may be one the cable cannot
                    # move): the synthesis and the reduced single-tension designs compete on
                    # the full-order screen
                    Ks = [syn.controller] + [K for _lab, K in cands]
                    j, rows, _ok = _robust.pick(rng, Ks, safe)
                    K = Ks[j]
                    grows = grid_rows(K)
                    is_safe = _ok and all(r.get("safe", False) for r in grows)
                    log.append(_robust.row(f"synthesis {attempt}", lam, shape, is_safe,
                                           rows + [r for r in grows if "error" not in r]))
                    log[-1]["chosen"] = "hinfstruct" if j == 0 else cands[j - 1][0]
                    score = (not is_safe, max(r["rms_ratio"] for r in rows + [
                        g for g in grows if "rms_ratio" in g]))
                    if j:
                        syn = _robust.with_controller(syn, K, _g)
                    settings = {"n_modes": rng.n, "planes": rng.planes,
                                "static_correction": rng.static_correction,
                                "control_scale": float(lam), "shape": dict(shape),
                                "bandwidth": bw, "attempt": attempt, "automatic": True,
                                "force_budget_N": float(fulls[0].pretension) / _search.TAUT}
                    cand = (score, K, syn, W, singles, record, settings)
                    if best is None or cand[0] < best[0]:
                        best = cand
                    if is_safe:
                        break
                    prev = [K]
                    lam *= 10**0.25
                if best is not None and not best[0][0] and best[0][1] < (T["rms_ratio_max"] or 9):
                    break
            if best is None:
                bar.close()
                raise _robust.no_range_design(rng, log, T, None)
        else:
            W = weights
            syn, singles, record, _g, _c = _robust.synthesise(
                rng, W, order=order, options={"max_iter": 200, "ftol": 1e-5, **options},
                bandwidth=bw)
            best = (None, syn.controller, syn, W, singles, record,
                    {"n_modes": rng.n, "planes": rng.planes,
                     "static_correction": rng.static_correction, "bandwidth": bw,
                     "automatic": False})
            bar.update()
        _s, K, syn, W, singles, record, settings = best
        per = []
        for G in fulls:
            per.append(verify_controller(G, K, targets=T, dt=dt, warn=False))
            bar.update()
        grid_check = RangeCheck.from_rows(grid_rows(K), T, dt)
    finally:
        bar.close()
    metrics = ()
    if simulate:
        metrics = tuple(_measure(G, K, full=True, t_impulse=t_impulse,
                                 random_duration=random_duration, dt=1e-3,
                                 random_seed=random_seed, clipped=clipped) for G in fulls)
    res = RobustDesign(K, float(syn.gamma), Ts.copy(), syn.norms.copy(), tuple(per), grid_check,
                       int(order), int(rng.n), W, syn, singles, time.perf_counter() - t0,
                       metrics, dict(T), settings, tuple(log), tuple(record))
    if not res.passed:
        if auto:
            raise _robust.no_range_design(rng, log, T, res)
        warnings.warn(f"robust_controller (given weights, {rng.n} {rng.planes} modes, order "
                      f"{order}): {len(res.failures)} target(s) missed on the full-order "
                      f"plant over {Ts.min():.4g}-{Ts.max():.4g} N: "
                      + " | ".join(res.failures) + " -- call robust_controller without "
                      "weights for the automatic design", DesignWarning, stacklevel=3)
    return res


@_threads.limited
def check_tensions(controller, beam, cable, tensions: Sequence[float], *, tip_mass: float = 0.0,
                   n_elements: int = 10, fe_options: dict | None = None,
                   statics_options: dict | None = None, full: bool = False, t_impulse: float = 8.0,
                   random_duration: float = 6.0, dt: float = 1e-3, random_seed: int = 0,
                   clipped: bool = False) -> tuple:
    """Measure one controller on the full-order plant at other tensions (grids, random points).

    Parameters
    ----------
    controller : LTISystem, StateSpace or (A, B, C, D)
        ``u = K y`` (e.g. ``robust_controller(...).controller``).
    beam, cable, tip_mass, n_elements, fe_options, statics_options
        As in :func:`robust_controller`.
    tensions : sequence of float
        Tensions [N].
    full : bool
        False: stability and the largest closed-loop pole only (fast, for many tensions);
        True: also the impulse, random and margin measurements.
    t_impulse, random_duration, dt, random_seed, clipped
        As in :func:`robust_controller`.

    Returns
    -------
    tuple of TensionMetrics

    Examples
    --------
    >>> from casbeam import paper, paper_plant, paper_weights, design_controller
    >>> K = design_controller(paper_plant(), weights=paper_weights())[1].controller  # at 0.98 N
    >>> fe = {"tip_mass": paper.REPRODUCED_TIP_MASS, "cable_ground": paper.REPRODUCED_CABLE_GROUND}
    >>> ms = check_tensions(K, paper.TABLE1_BEAM, paper.cable(2), [0.98, 5.0],
    ...                     tip_mass=paper.TIP_MASS, fe_options=fe)
    >>> [m.stable for m in ms]                  # the single design loses 5 N
    [True, False]
    """
    from ..lti import as_lti

    _check_inputs(beam, cable)
    Ts = _tensions("tensions", tensions)
    try:
        K = as_lti(controller)
    except TypeError as exc:
        raise TypeError(f"controller: {exc}") from None
    opts = dict(tip_mass=tip_mass, n_elements=n_elements, fe_options=fe_options,
                statics_options=statics_options)
    return tuple(_measure(_plant(beam, cable, T, opts), K, full=full,
                          t_impulse=t_impulse, random_duration=random_duration, dt=dt,
                          random_seed=random_seed, clipped=clipped) for T in Ts)


@_threads.limited
def robust_min_pretension(controller, beam, cable, *, tip_mass: float = 0.0,
                          n_elements: int = 10, fe_options: dict | None = None,
                          statics_options: dict | None = None, start: float | None = None,
                          p_max: float = 64.0, rtol: float = 0.01, random_duration: float = 6.0,
                          dt: float = 1e-3, random_seed: int = 0):
    """Smallest static tension [N] at which one fixed controller keeps the cable taut.

    The cable can only pull: it stays taut in the random test (1 N RMS tip forces along X
    and Y) when the controller's negative force never exceeds the pretension,
    ``max(-f_a) <= P``.  Unlike :func:`casbeam.min_pretension_taut` (which redesigns at each
    tension) the controller is fixed; the plant is rebuilt at each tension.  From ``start``
    (default ``cable.tension``) the tension is doubled until taut and stable (up to
    ``p_max``), then bisected to ``rtol``.  Neither the required force nor stability need be
    monotonic in the tension, so the answer is the smallest taut tension on the search path;
    ``history`` lists every evaluation.

    Parameters
    ----------
    controller : LTISystem, StateSpace or (A, B, C, D)
    beam, cable, tip_mass, n_elements, fe_options, statics_options
        As in :func:`robust_controller`.
    start, p_max : float, optional
        First and largest tension tried [N].
    rtol : float
        Relative tolerance of the bisection [-].
    random_duration, dt : float
        Random test duration and step [s].
    random_seed : int

    Returns
    -------
    PretensionResult
        ``tension_N`` (NaN if none below ``p_max``), ``rms_ratio`` there, ``converged``,
        ``history`` of ``(tension, required tension, rms_ratio, stable)``;
        ``meets_rms_target`` uses :data:`ROBUST_TARGETS`.

    Examples
    --------
    >>> from casbeam import paper, paper_plant, paper_weights, design_controller
    >>> K = design_controller(paper_plant(), weights=paper_weights())[1].controller
    >>> fe = {"tip_mass": paper.REPRODUCED_TIP_MASS, "cable_ground": paper.REPRODUCED_CABLE_GROUND}
    >>> pr = robust_min_pretension(K, paper.TABLE1_BEAM, paper.cable(2), tip_mass=paper.TIP_MASS,
    ...                            fe_options=fe, random_duration=1.0)   # doctest: +SKIP
    >>> pr.converged                                                     # doctest: +SKIP
    True
    """
    from ..lti import as_lti
    from .robustness import PretensionResult, _smallest_taut

    _check_inputs(beam, cable)
    try:
        K = as_lti(controller)
    except TypeError as exc:
        raise TypeError(f"controller: {exc}") from None
    P = float(cable.tension) if start is None else _v.positive("start", start)
    if P <= 0:
        raise ValueError(f"start must be > 0 N (cable.tension is {cable.tension!r}); pass start=")
    p_max = _v.positive("p_max", p_max)
    rtol = _v.real_scalar("rtol", rtol, low=0.0, high=1.0, low_open=True)
    opts = dict(tip_mass=tip_mass, n_elements=n_elements, fe_options=fe_options,
                statics_options=statics_options)
    hist, cache = [], {}

    def taut(p):
        from ..errors import CasbeamError

        try:   # no static equilibrium at this tension counts as not taut
            m = _measure(_plant(beam, cable, p, opts), K, full=True, t_impulse=1.0,
                         random_duration=random_duration, dt=dt, random_seed=random_seed,
                         clipped=False)
        except CasbeamError:
            hist.append((float(p), float("inf"), float("inf"), False))
            return False
        hist.append((float(p), m.min_pretension_taut_N, m.rms_ratio, m.stable))
        cache[p] = m
        return m.taut

    hi = _smallest_taut(taut, P, p_max, rtol)
    if hi is None:
        return PretensionResult(float("nan"), float("nan"), False, False, tuple(hist))
    m = cache[hi]
    return PretensionResult(float(hi), float(m.rms_ratio),
                            bool(m.rms_ratio <= ROBUST_TARGETS["rms_ratio_max"]), True,
                            tuple(hist))
