"""One controller for every cable tension: multi-model fixed-order H-infinity for a guyed rod.

:func:`robust_controller` builds the beam plant at each design tension (static shape, FE
model, modes, cable direction and sensor gain all change with the tension), weights each
reduced plant like :func:`casbeam.design_controller`, and finds one fixed-order controller
minimising the worst weighted closed-loop norm over all of them with
:func:`casbeam.hinf.hinfstruct`.  The controller is then measured on the **full-order**
plant at every design tension (impulse settling, RMS ratio under the random load, gain and
phase margins, the pretension the random test needs), and :func:`check_tensions` repeats
the measurement at any other tensions (a grid, random points, the slack-clipped cable).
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

__all__ = ["ROBUST_TARGETS", "RobustDesign", "TensionMetrics", "check_tensions",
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
class RobustDesign(SummaryMixin):
    """A single controller designed for a set of cable tensions, and its measured performance.

    Attributes
    ----------
    controller : LTISystem
        ``u = K y`` (sensor signal [m] -> cable force command [N]); ``.A .B .C .D``.
    gamma : float
        Verified worst weighted closed-loop H-infinity norm over the design plants.
    tensions : ndarray
        Design tensions [N].
    weighted_norms : ndarray
        Weighted closed-loop norm at every design tension.
    per_tension : tuple of TensionMetrics
        Full-order measurements at every design tension.
    order, n_modes : int
        Controller order; in-plane modes of each design model.
    weights : DesignWeights
    synthesis : StructuredResult
        The optimiser's record (starts, their norms, iterations).
    single_model_gammas : ndarray
        Optimal full-order single-model (Riccati) norm at each design tension: a lower bound
        of what any controller achieves there, so ``gamma`` cannot be below their maximum.
    design_time_s : float
        Wall time of plant building and synthesis [s].

    Examples
    --------
    Get one from :func:`robust_controller`; its short ``repr`` shows the key numbers.
    ``meets_targets`` checks :data:`ROBUST_TARGETS` at every design tension:

    >>> from casbeam.control.robust import ROBUST_TARGETS
    >>> ROBUST_TARGETS["rms_ratio_max"], ROBUST_TARGETS["settling_time_closed_s_max"]
    (0.35, 1.0)
    """

    controller: object
    gamma: float
    tensions: np.ndarray
    weighted_norms: np.ndarray
    per_tension: tuple
    order: int
    n_modes: int
    weights: object
    synthesis: object
    single_model_gammas: np.ndarray
    design_time_s: float

    @property
    def all_stable(self) -> bool:
        """Full-order closed loop stable at every design tension."""
        return all(m.stable for m in self.per_tension)

    @property
    def meets_targets(self) -> dict:
        """Each target of :data:`ROBUST_TARGETS` -> True/False (worst design tension)."""
        m = self.per_tension
        return {
            "stable_full_order": self.all_stable,
            "settling_closed": all(x.stable and x.settling_time_closed_s
                                   <= ROBUST_TARGETS["settling_time_closed_s_max"] for x in m),
            "settling_open": all(x.settling_time_open_s
                                 > ROBUST_TARGETS["settling_time_open_s_min"] for x in m),
            "rms_ratio": all(x.stable and x.rms_ratio <= ROBUST_TARGETS["rms_ratio_max"]
                             for x in m),
        }

    def _summary(self):
        m = self.per_tension
        return [("gamma", self.gamma), ("order", self.order),
                ("tensions_N", [float(self.tensions.min()), float(self.tensions.max())]),
                ("all_stable", self.all_stable),
                ("worst_settling_s", max(x.settling_time_closed_s for x in m)),
                ("worst_rms_ratio", max(x.rms_ratio for x in m))]

    def as_dict(self) -> dict:
        K = self.controller
        return {"gamma": float(self.gamma), "order": int(self.order), "n_modes": int(self.n_modes),
                "tensions_N": [float(x) for x in self.tensions],
                "weighted_norms": [float(x) for x in self.weighted_norms],
                "single_model_gammas": [float(x) for x in self.single_model_gammas],
                "design_time_s": float(self.design_time_s),
                "per_tension": [m.as_dict() for m in self.per_tension],
                "meets_targets": self.meets_targets,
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


_STRUCT_OPTIONS = ("starts", "riccati_starts", "n_random", "seed", "max_iter", "ftol",
                   "strictly_proper")


@_threads.limited
def robust_controller(beam, cable, tensions: Sequence[float], *, tip_mass: float = 0.0,
                      order: int = 4, weights=None, n_elements: int = 10,
                      fe_options: dict | None = None, statics_options: dict | None = None,
                      n_modes: int = 4,
                      t_impulse: float = 8.0, random_duration: float = 6.0, dt: float = 1e-3,
                      random_seed: int = 0, clipped: bool = False, **options) -> RobustDesign:
    """One fixed-order H-infinity controller for a guyed rod over a set of cable tensions.

    At each tension the full-order plant is built (:func:`casbeam.rod_plant`), reduced to its
    lowest ``n_modes`` in-plane modes (the cable sensor sees only those) and weighted with
    :class:`casbeam.DesignWeights` as in :func:`casbeam.design_plant`; one controller of
    ``order`` states minimising the worst weighted norm over all tensions is found by
    :func:`casbeam.hinf.hinfstruct` (nonsmooth multi-model optimisation, verified on every
    design plant); it is then measured on the full-order plant at every tension.

    Parameters
    ----------
    beam : TaperedBeam
    cable : Cable
        Anchor and stiffness (its tension is replaced by each design tension).
    tensions : sequence of float
        Design tensions [N], >= 0 (e.g. 5-8 points over the operating range).
    tip_mass : float
        Tip mass [kg] (statics and dynamics; ``fe_options={"tip_mass": m}`` sets another
        dynamic one).
    order : int
        Controller order (0: static gain).
    weights : DesignWeights, optional
        Default :func:`casbeam.derive_weights` of the plant at the middle design tension
        (scaled to the rod's own modes and compliance); the paper's tuned set is
        :func:`casbeam.paper_weights`.
    n_elements, fe_options, statics_options
        As in :func:`casbeam.rod_plant`.
    n_modes : int
        In-plane modes of each design model (4 keeps the static response of the cable
        channel to ~99 % on the paper's rod; 2 misses the residual of the third mode, whose
        share grows with tension, and the design then destabilises the full plant).
    t_impulse, random_duration, dt : float
        Impulse and random test durations and step [s].
    random_seed : int
        Seed of the random test.
    clipped : bool
        Also run the random test with the unilateral cable (slack clip) at each tension.
    **options
        Passed to :func:`casbeam.hinf.hinfstruct`: ``starts``, ``riccati_starts`` (default
        2), ``n_random`` (2), ``seed``, ``max_iter`` (200), ``ftol`` (1e-5),
        ``strictly_proper``.

    Returns
    -------
    RobustDesign
        ``controller``, ``gamma`` (verified worst weighted norm), ``per_tension``.

    Raises
    ------
    ValueError, TypeError
        Bad rod, cable, tensions or options.
    SynthesisError
        No controller of this order stabilises every design plant (the message says what
        to try: a higher order, fewer or closer tensions).

    Warns
    -----
    CasbeamWarning
        If the controller destabilises the full-order plant at a design tension (it is
        still returned, with ``per_tension[i].stable`` False there).

    Examples
    --------
    The paper's rod ("as reproduced": 5.1 g dynamic tip mass, cable spring grounded at the
    base) at two tensions, an order-2 controller, one start and short tests (a few s):

    >>> from casbeam import paper, paper_weights
    >>> fe = {"tip_mass": paper.REPRODUCED_TIP_MASS, "cable_ground": paper.REPRODUCED_CABLE_GROUND}
    >>> r = robust_controller(paper.TABLE1_BEAM, paper.cable(2), [1.0, 3.0], order=2,
    ...                       tip_mass=paper.TIP_MASS, fe_options=fe, weights=paper_weights(),
    ...                       n_random=0, riccati_starts=1, max_iter=60, t_impulse=2.0,
    ...                       random_duration=2.0)
    >>> r.controller.A.shape, [m.tension for m in r.per_tension]          # [N]
    ((2, 2), [1.0, 3.0])
    >>> r.all_stable, bool(r.gamma >= max(r.single_model_gammas))
    (True, True)
    """
    from ..hinf import hinfsyn_riccati, hinfstruct
    from ..errors import CasbeamWarning, InaccurateSolutionWarning
    from .weights import DesignWeights, derive_weights, design_plant

    t0 = time.perf_counter()
    _check_inputs(beam, cable)
    Ts = _tensions("tensions", tensions)
    bad = set(options) - set(_STRUCT_OPTIONS)
    if bad:
        raise TypeError(f"robust_controller got unexpected options {sorted(bad)}; allowed: "
                        f"{_STRUCT_OPTIONS}")
    if weights is not None and not isinstance(weights, DesignWeights):
        raise TypeError(f"weights must be a casbeam.DesignWeights, got {type(weights).__name__}")
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise ValueError(f"n_modes must be an integer >= 1, got {n_modes!r}")
    opts = dict(tip_mass=tip_mass, n_elements=n_elements, fe_options=fe_options,
                statics_options=statics_options)
    fulls = [_plant(beam, cable, T, opts) for T in Ts]
    W = derive_weights(fulls[len(fulls) // 2]) if weights is None else weights
    gens = [design_plant(G.reduced(planes="in-plane", n_modes=n_modes), W, plant=G).generalized
            for G in fulls]
    singles = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InaccurateSolutionWarning)
        for P in gens:
            singles.append(hinfsyn_riccati(P, 1, 1, gamma_tol=1e-4).gamma)
    # defaults tuned on the paper's rod: two Riccati and two random starts reach within 1 % of
    # the best of seven; the search stops at 1e-5 relative progress per 10 iterations
    opt = {"riccati_starts": 2, "n_random": 2, "max_iter": 200, "ftol": 1e-5, **options}
    syn = hinfstruct(gens, 1, 1, order, **opt)
    t_design = time.perf_counter() - t0
    per = tuple(_measure(G, syn.controller, full=True, t_impulse=t_impulse,
                         random_duration=random_duration, dt=dt, random_seed=random_seed,
                         clipped=clipped) for G in fulls)
    bad = [m.tension for m in per if not m.stable]
    if bad:
        # verified on the design models, but the full-order plant is what the rod is
        warnings.warn(f"robust_controller: the controller is stable on every design model but "
                      f"destabilises the full-order plant at {bad} N (spillover into modes the "
                      f"{n_modes}-mode design models omit). Hint: raise n_modes or lower the "
                      "control weight's crossover", CasbeamWarning, stacklevel=3)
    return RobustDesign(syn.controller, float(syn.gamma), Ts.copy(), syn.norms.copy(), per,
                        int(order), int(n_modes), W, syn, np.asarray(singles, dtype=float),
                        t_design)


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
