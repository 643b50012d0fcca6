"""Controller design for any rod: reduce, weight (given or derived from the rod), synthesise,
and evaluate on the full-order plant.

The workflow for a user's rod::

    G = casbeam.rod_plant(beam, cable, tip_mass=0.02)      # full-order plant
    prob, res = casbeam.design_controller(G)               # weights derived from G's modes
    ev = casbeam.evaluate_design(G, (prob, res))           # impulse, random, margins
    casbeam.save_controller((prob, res), "K.json")
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from .. import _threads
from .. import _validate as _v
from .._display import SummaryMixin
from ..errors import CasbeamError, CasbeamWarning, DesignError, DesignWarning
from . import _search
from .metrics import ResponseMetrics, _metrics_attribute, _tests, loop_margins
from .plant import BeamPlant
from .verification import DESIGN_TARGETS
from .simulation import closed_loop
from .weights import _short_source, derive_weights, design_plant

__all__ = [
    "ControllerDesign",
    "DesignEvaluation",
    "design_controller",
    "evaluate_design",
]


def _synthesise(P, method: str):
    from .. import hinf

    return hinf.hinfsyn(P, 1, 1, method=method)


@dataclass(frozen=True, eq=False, repr=False)
class ControllerDesign(SummaryMixin):
    """A verified controller for one rod: problem, synthesis, gate numbers, trade-off.

    Unpacks as the former tuple ``prob, res = design_controller(G)`` (and ``design[1]`` is the
    synthesis result), so code written for ``(DesignProblem, HinfResult)`` keeps working.

    Attributes
    ----------
    problem : DesignProblem
        The weighted problem of the chosen design (its reduced model and weights).
    synthesis : HinfResult
        The synthesis result (``gamma`` of the weighted problem; its controller is before the
        bandwidth limit).
    controller : LTISystem
        The controller ``u = K y`` [N per sensor unit] that was verified (bandwidth-limited
        when ``bandwidth`` or ``dt`` was given).
    verification : ControllerVerification
        The gate (:func:`casbeam.control.verification.verify_controller`) on the full-order
        plant, with ``dt`` when given.
    candidates : tuple of Candidate
        Every design the search tried, with its settings and full-order numbers
        (:meth:`trade_off` lists them); one entry for a single design.
    lqg : LQGYardstick or None
        The full-order LQG controller at the same actuator-force RMS (None when the loop is
        unstable or the yardstick failed).
    efficiency : float
        ``rms_ratio / lqg.rms_ratio``: 1 is as good as any linear controller with this force.
    settings : dict
        The chosen design's settings (modes, planes, control-weight scale, shape, bandwidth).
    dt, bandwidth : float or None
        Sample time [s] and controller bandwidth limit [rad/s] the design was made for.
    design_time_s : float
        Wall time of the design [s].

    Examples
    --------
    The paper's reproduced rod at 0.98 N (about 3 s: some 40 candidate designs):

    >>> from casbeam import paper_plant, design_controller
    >>> d = design_controller(paper_plant())
    >>> prob, res = d                                        # the former tuple
    >>> d.passed, d.controller.shape, bool(d.rms_ratio < 0.7), bool(d.efficiency < 1.2)
    (True, (1, 1), True, True)
    """

    problem: object
    synthesis: object
    controller: object
    verification: object
    candidates: tuple = ()
    lqg: object = None
    efficiency: float = float("nan")
    settings: dict = field(default_factory=dict)
    dt: float | None = None
    bandwidth: float | None = None
    design_time_s: float = float("nan")

    # the former return value was the tuple (DesignProblem, HinfResult)
    def __iter__(self):
        yield self.problem
        yield self.synthesis

    def __len__(self):
        return 2

    def __getitem__(self, i):
        return (self.problem, self.synthesis)[i]

    @property
    def gamma(self) -> float:
        """Weighted H-infinity level of the chosen synthesis."""
        return float(self.synthesis.gamma)

    @property
    def passed(self) -> bool:
        """The gate passed (every target met on the full-order plant)."""
        return bool(self.verification.passed)

    @property
    def rms_ratio(self) -> float:
        """Closed/open tip RMS under the random load (the gate's analytic value)."""
        return float(self.verification.rms_ratio)

    @property
    def weights_source(self) -> str:
        return self.problem.weights_source

    def trade_off(self) -> list:
        """One dict per candidate (settings and numbers), in the order they were tried."""
        return [c.row() for c in self.candidates]

    def summary(self) -> str:
        """One sentence: the result against the yardstick."""
        v = self.verification
        eff = ("" if not math.isfinite(self.efficiency) else
               f", within {self.efficiency:.2f}x of the best linear controller (LQG) with "
               f"this force")
        return (f"{'passes' if v.passed else 'FAILS'} the gate: RMS ratio {v.rms_ratio:.3g}, "
                f"modulus margin {v.modulus_margin:.3g}, force {v.force_rms_N:.3g} N RMS"
                f"{eff}")

    def _summary(self):
        v = self.verification
        return [("passed", v.passed), ("RMS ratio", v.rms_ratio),
                ("LQG efficiency", self.efficiency), ("modulus margin", v.modulus_margin),
                ("force RMS [N]", v.force_rms_N), ("slack probability", v.slack_probability),
                ("compliance ratio", v.compliance_ratio),
                ("controller order", v.controller_order),
                ("design modes", self.settings.get("n_modes")),
                ("candidates", len(self.candidates)), ("gamma", self.gamma),
                ("weights", _short_source(self.weights_source))]


def _check_plant(plant):
    """TypeError naming how to get a BeamPlant when ``plant`` is a state-space system."""
    if isinstance(plant, BeamPlant):
        return
    name = type(plant).__name__
    if all(hasattr(plant, k) for k in "ABCD") or (isinstance(plant, tuple) and len(plant) == 4):
        raise TypeError(
            f"design_controller needs a BeamPlant, got a state-space {name}: the search picks "
            "design models by the rod's modes (frequencies, mode shapes, static gains) and "
            "verifies on the full-order plant, and a (A, B, C, D) system has lost them.  Build "
            "the plant with casbeam.rod_plant(beam, cable, tip_mass=...), "
            "casbeam.beam_plant(fe_model, ...) or, from second-order arrays, "
            "casbeam.control.plant_from_arrays(M, K, B_w, b_u, C_q); for a generalized plant "
            "you have weighted yourself (python-control StateSpace, LTISystem or arrays) call "
            "casbeam.hinfsyn(P, nmeas, ncon) and check the controller with "
            "casbeam.verify_controller(beam_plant, K)")
    raise TypeError(f"plant must be a BeamPlant (casbeam.rod_plant, casbeam.beam_plant, "
                    f"casbeam.paper_plant), got {name}")


def _method(method) -> str:
    """The synthesis method, case-insensitive (``"LMI"``, ``"Riccati"``)."""
    m = method.lower() if isinstance(method, str) else method
    if m not in ("lmi", "riccati"):
        raise ValueError(f"method must be 'lmi' or 'riccati' (any case), got {method!r}")
    return m


def _planes_arg(planes):
    planes = planes.lower() if isinstance(planes, str) else planes
    if planes not in ("auto", "in-plane", "out-of-plane", None):
        raise ValueError(f"planes must be 'auto', 'in-plane', 'out-of-plane' or None, got "
                         f"{planes!r}")
    return planes


@_threads.limited
def design_controller(plant: BeamPlant, *, weights=None, n_modes: int | None = None,
                      planes: str | None = "auto", static_correction: bool | None = None,
                      method: str = "riccati", dt: float | None = None,
                      bandwidth: float | None = None, targets: dict | None = None,
                      yardstick: bool = True) -> ControllerDesign:
    """A controller for any rod, verified on its full-order plant: :class:`ControllerDesign`.

    By default it **searches** (``weights``, ``n_modes`` and ``static_correction`` not given):
    design models of ``n0 .. n0 + 2`` modes of the planes the cable acts in (``n0`` keeps
    every mode carrying >= 5 % of the cable channel's or the tip's static gain), the level of
    the control penalty (bisected so the cable force fits the pretension's budget and the
    margins hold), then a static-force penalty, a higher roll-off and a lower controller
    bandwidth on the best model - about 30 Riccati syntheses, each measured on the full-order
    plant; the screened winners are verified by the gate
    (:func:`casbeam.control.verification.verify_controller`) and the best that passes is
    returned with every candidate (``design.trade_off()``).  See ``casbeam.control._search``.

    The targets are the gate's (:data:`casbeam.control.verification.DESIGN_TARGETS`: modulus
    margin >= 0.5, compliance <= 1.1x open, impulse peak at most 1 % above open loop, slack
    probability <= 1.35e-3,
    and with ``dt`` a stable sampled loop) with one addition: the design must reduce the
    random tip RMS by at least 10 % (``rms_ratio_max`` 0.9; pass ``targets={"rms_ratio_max":
    1.0}`` to accept any improvement).

    Parameters
    ----------
    plant : BeamPlant
        Full-order plant of any rod (:func:`casbeam.rod_plant`, :func:`casbeam.beam_plant`,
        :func:`casbeam.paper_plant`).  A python-control ``StateSpace``, ``LTISystem`` or
        ``(A, B, C, D)`` is refused with a ``TypeError`` that says how to build one: the
        search needs the rod's modes, which a state-space system no longer carries (for a
        generalized plant use :func:`casbeam.hinfsyn`, then :func:`verify_controller`).
    weights : DesignWeights, optional
        Given weights: one design (no search), still gated (a missed target warns with
        :class:`casbeam.errors.DesignWarning`).  The paper's tuned sets are
        :func:`casbeam.paper_weights`.
    n_modes : int, optional
        Modes kept in the design model; given alone: one design with
        :func:`casbeam.derive_weights` of this plant (gated).
    planes : {"auto", "in-plane", "out-of-plane"} or None
        Plane of the kept modes ("auto": the planes whose modes the cable drives; None: the
        lowest modes of any plane).
    static_correction : bool, optional
        Keep the truncated modes' static response (the search uses it; a single design
        defaults to False).
    method : {"riccati", "lmi"}
        Synthesis method of :func:`casbeam.hinfsyn`, any case (the search is meant for
        Riccati).
    dt : float, optional
        Sample time of the real-time controller [s]: the controller bandwidth is limited to
        ``0.45 pi / dt`` (unless ``bandwidth`` is given) and the sampled loop (ZOH) is
        verified.
    bandwidth : float, optional
        Largest controller pole magnitude [rad/s]: the control weight rises a decade below
        it and faster controller modes are residualised (their static gain kept).
    targets : dict, optional
        Overrides of the targets (keys of ``DESIGN_TARGETS``; None skips one).
    yardstick : bool
        Compute the LQG yardstick (``design.lqg``, ``design.efficiency``).

    Returns
    -------
    ControllerDesign
        Unpacks as ``(DesignProblem, HinfResult)``; ``.controller``, ``.verification``,
        ``.candidates``, ``.efficiency``.

    Raises
    ------
    DesignError
        When no candidate passes; the message names the limit (e.g. the pretension keeping
        the cable taut at the required performance) and ``err.design`` holds the best
        candidate that passed the other targets (or None), ``err.candidates`` every candidate.

    Examples
    --------
    >>> from casbeam import paper_plant, design_controller
    >>> G = paper_plant()                          # config 2 (0.98 N), full order
    >>> prob, res = design_controller(G, n_modes=2)          # one design, gated
    >>> res.method, res.controller.shape           # (outputs, inputs)
    ('riccati', (1, 1))
    >>> bool(res.gamma < prob.open_loop_norm)
    True
    """
    t0 = time.perf_counter()
    _check_plant(plant)
    method = _method(method)
    planes = _planes_arg(planes)
    dt = None if dt is None else _v.positive("dt", dt)
    bw = None if bandwidth is None else _v.positive("bandwidth", bandwidth)
    if bw is None and dt is not None:
        bw = 0.45 * math.pi / dt
    T = _search.default_targets(targets)
    from .verification import verify_controller

    if weights is not None or n_modes is not None or static_correction is not None:
        n = 2 if n_modes is None else n_modes
        if planes == "auto":
            planes = _search.design_models(plant, "auto")[0]
        prob, res = _design(plant, weights, n, planes, bool(static_correction), method,
                            check=False)
        K = res.controller if bw is None else _search.residualise(res.controller, bw)
        v = verify_controller(plant, K, targets=T, dt=dt, warn=False)
        if not v.passed:
            warnings.warn(f"design_controller ({n} {planes or 'any-plane'} modes, "
                          f"{_short_source(prob.weights_source)} weights): "
                          f"{len(v.failures)} target(s) missed on the full-order plant: "
                          + " | ".join(v.failures) + " -- call design_controller(plant) "
                          "without weights/n_modes for the automatic search",
                          DesignWarning, stacklevel=3)
        settings = {"n_modes": n, "planes": planes, "static_correction": bool(static_correction),
                    "search": False}
        cand = _search.Candidate("given", n, bool(static_correction), planes, 1.0, {},
                                 float(res.gamma), {}, v.passed, v, prob, res, K)
        lq, eff = _yardstick(plant, v) if yardstick else (None, float("nan"))
        return ControllerDesign(prob, res, K, v, (cand,), lq, eff, settings, dt, bw,
                                time.perf_counter() - t0)

    best, cands, planes_used, models = _search.run(plant, targets=T, dt=dt, bandwidth=bw,
                                                   method=method, planes=planes,
                                                   verify=verify_controller)
    if best is None:
        raise _no_design(plant, cands, T, dt, planes_used, models)
    v = best.verification
    settings = {"n_modes": best.n_modes, "planes": best.planes,
                "static_correction": best.static_correction, "control_scale": best.lam,
                "shape": dict(best.shape), "stage": best.stage, "search": True}
    lq, eff = _yardstick(plant, v) if yardstick else (None, float("nan"))
    return ControllerDesign(best.problem, best.synthesis, best.controller, v, tuple(cands), lq,
                            eff, settings, dt, bw, time.perf_counter() - t0)


def _yardstick(plant, v):
    """The LQG at the design's force RMS and the efficiency (None, NaN if not meaningful)."""
    if not (v.stable and math.isfinite(v.force_rms_N) and v.force_rms_N > 0):
        return None, float("nan")
    from .lqg import lqg_yardstick

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DesignWarning)
            y = lqg_yardstick(plant, actuator_rms=v.force_rms_N, rtol=1e-3)
    except (CasbeamError, ValueError, np.linalg.LinAlgError):
        return None, float("nan")
    return y, float(v.rms_ratio / y.rms_ratio) if y.rms_ratio > 0 else float("nan")


def _no_design(plant, cands, T, dt, planes, models) -> DesignError:
    """The DesignError of a search where nothing passed, naming the physical limit."""
    from .lqg import lqg_controller

    target = T.get("rms_ratio_max") or 1.0
    pre = plant.pretension
    p_t = T.get("slack_probability_max") or DESIGN_TARGETS["slack_probability_max"]
    from scipy.special import erfcinv      # lazy: scipy.special costs 50 ms at import

    z = math.sqrt(2.0) * float(erfcinv(2.0 * p_t))          # taut pretension / force RMS
    # the best candidate that met every screened target except the RMS requirement
    relaxed = {**T, "rms_ratio_max": None}
    ok_but_rms = [c for c in cands if c.controller is not None
                  and _search.meets(c.screen, relaxed, pre, dt)]
    lines = []
    f_need, r_best = _search.taut_pretension_for(plant, target, lqg_controller=lqg_controller)
    if pre is not None and pre > 0:
        budget = pre / z
        f_budget_rms = None
        if ok_but_rms:
            b = min(ok_but_rms, key=lambda c: c.screen["rms_ratio"])
            f_budget_rms = b.screen["rms_ratio"]
        if f_need is None:
            lines.append(f"no linear controller reaches RMS ratio {target:.3g} with this cable "
                         f"at any force (the LQG with nearly unlimited force reaches "
                         f"{r_best:.3g}): the cable's line of action barely drives the modes "
                         "that carry the tip motion; move the anchor or sense/actuate "
                         "elsewhere")
        elif f_need * z > pre:
            p_need = f_need * z
            lines.append(f"keeping the cable taut needs {p_need:.3g} N of pretension; this rod "
                         f"has {pre:.3g} N (a reduction of the random tip RMS to {target:.3g} "
                         f"needs {f_need:.3g} N RMS of cable force even for the optimal "
                         f"linear controller; slack stays below {100 * p_t:.3g} % only up to "
                         f"{budget:.3g} N RMS)")
        else:
            lines.append(f"the pretension is not the limit (the optimal linear controller "
                         f"needs {f_need:.3g} N RMS of cable force for RMS ratio {target:.3g}, "
                         f"the budget is {budget:.3g} N RMS): the margin, compliance or "
                         "impulse targets are")
        if f_budget_rms is not None:
            lines.append(f"the best design within the force budget reaches RMS ratio "
                         f"{f_budget_rms:.3g} (pass targets={{'rms_ratio_max': 1.0}} to accept "
                         "it)")
    else:
        gated = [c for c in cands if c.verification is not None]
        if gated:
            lines.append("the best gated design misses: "
                         + " | ".join(gated[-1].verification.failures))
        else:
            lines.append("no candidate met the stability/margin/compliance targets on the "
                         "full-order plant")
    msg = (f"design_controller: none of {len(cands)} candidates ({', '.join(map(str, models))} "
           f"{planes or 'any-plane'} modes) passes the gate: " + "; ".join(lines))
    err = DesignError(msg)
    err.candidates = tuple(cands)
    err.design = None
    if ok_but_rms:
        b = min(ok_but_rms, key=lambda c: c.screen["rms_ratio"])
        err.design = b
    return err


def _design(plant, weights, n_modes, planes, static_correction, method, *, check):
    """One design without the BLAS wrapper: ``(DesignProblem, HinfResult)``; sweeps pass
    ``check=False`` because they report the full-order stability of every design."""
    if not isinstance(plant, BeamPlant):
        raise TypeError(f"plant must be a BeamPlant, got {type(plant).__name__}")
    method = _method(method)
    if planes == "auto":
        planes = _search.design_models(plant, "auto")[0]
    red = plant.reduced(planes=planes, n_modes=n_modes, static_correction=static_correction)
    # derived weights of a single design: the cable-force budget of the pretension
    W = (derive_weights(plant, n_modes=n_modes, planes=planes, force_rms="pretension")
         if weights is None else weights)
    prob = design_plant(red, W, plant=plant.full_order())
    res = _synthesise(prob.generalized, method)
    if check and red.modes is not None:
        _check_full_order(prob.plant, res.controller, red)
    return prob, res


def _check_full_order(full, K, red):
    """Warn when a controller designed on a reduced model destabilises the full-order plant."""
    cl = closed_loop(full, K)
    worst = float(np.max(np.linalg.eigvals(cl.A).real))
    if worst >= 0.0:
        warnings.warn(f"the controller designed on {red.modes.size} modes "
                      f"({', '.join(f'{w:.4g}' for w in red.omega)} rad/s) destabilises the "
                      f"full-order plant (closed-loop pole with real part {worst:.3g} 1/s): "
                      "spillover into the truncated modes; keep more modes (n_modes), use "
                      "static_correction=True, or penalise control more at high frequency "
                      "(larger Wu control_hf)", CasbeamWarning, stacklevel=5)


@dataclass(frozen=True, eq=False, repr=False)
class DesignEvaluation(SummaryMixin):
    """A controller measured on the full-order plant: metrics, margins, responses.

    Metric names (``rms_ratio``, ``settling_time_closed_s``, ...) are readable directly on
    this object; ``metrics, responses = evaluate_design(...)`` still unpacks as the former
    tuple.

    Attributes
    ----------
    metrics : ResponseMetrics
    responses : dict of SimulationResult
        ``impulse_open``, ``impulse_closed``, ``random_open``, ``random_closed`` (the closed
        ones only when the loop is stable).
    gain_margin_db, phase_margin_deg, modulus_margin : float
        Of the full-order loop (:func:`casbeam.loop_margins`); NaN if not computed.
    weights_source : str or None
        Where the design weights came from, when the design was passed in.

    Examples
    --------
    Get one from :func:`evaluate_design`:

    >>> from casbeam import paper_plant, design_controller, evaluate_design
    >>> G = paper_plant()
    >>> ev = evaluate_design(G, design_controller(G), t_impulse=1.0, random_duration=1.0)
    >>> ev.stable, bool(ev.rms_ratio < 0.8), bool(ev.gain_margin_db > 3.0)
    (True, True, True)
    """

    metrics: ResponseMetrics
    responses: dict = field(default_factory=dict)
    gain_margin_db: float = float("nan")
    phase_margin_deg: float = float("nan")
    modulus_margin: float = float("nan")
    weights_source: str | None = None

    def __iter__(self):
        # the former return value was the tuple (metrics, responses)
        yield self.metrics
        yield self.responses

    def __getattr__(self, item):
        return _metrics_attribute(self, item)

    def as_dict(self) -> dict:
        """Flat dict of plain numbers (metrics, margins, weights source)."""
        d = self.metrics.as_dict()
        d.update(gain_margin_db=float(self.gain_margin_db),
                 phase_margin_deg=float(self.phase_margin_deg),
                 modulus_margin=float(self.modulus_margin), weights_source=self.weights_source)
        return d

    def _summary(self):
        m = self.metrics
        out = [("stable", m.stable), ("settling open [s]", m.settling_time_open_s),
               ("settling closed [s]", m.settling_time_closed_s), ("RMS ratio", m.rms_ratio),
               ("GM [dB]", self.gain_margin_db), ("PM [deg]", self.phase_margin_deg),
               ("peak force [N]", m.peak_force_N)]
        if self.weights_source:
            out.append(("weights", _short_source(self.weights_source)))
        return out


@_threads.limited
def evaluate_design(plant: BeamPlant, controller, *, margins: bool = True,
                    impulse_direction: str = "y", t_impulse: float = 6.0,
                    dt_impulse: float = 1e-3, random=None, random_duration: float = 10.0,
                    random_dt: float = 1e-3, random_seed: int = 0,
                    random_bandwidth: float = 50.0) -> DesignEvaluation:
    """Impulse and random tests and loop margins of a controller on the full-order plant.

    Parameters
    ----------
    plant : BeamPlant
        Its full-order model is simulated.
    controller : LTISystem, (A, B, C, D), HinfResult or (DesignProblem, HinfResult)
        ``u = K y``; a design (the return value of :func:`design_controller`) also gives
        the weights' source.
    margins : bool
        Also compute :func:`casbeam.loop_margins`.
    impulse_direction, t_impulse, dt_impulse, random, random_duration, random_dt,
    random_seed, random_bandwidth
        As in :func:`casbeam.response_metrics` (durations and steps [s], bandwidth [Hz]).

    Returns
    -------
    DesignEvaluation
        Unpacks as ``(metrics, responses)``.

    Examples
    --------
    >>> from casbeam import paper_plant, design_controller
    >>> G = paper_plant()                          # config 2 (0.98 N), full order
    >>> prob, res = design_controller(G)           # 2 in-plane modes, Riccati
    >>> m, resp = evaluate_design(G, res.controller, t_impulse=2.0, random_duration=2.0)
    >>> sorted(resp)
    ['impulse_closed', 'impulse_open', 'random_closed', 'random_open']
    >>> resp["impulse_closed"].tip.shape           # 0..2 s at 1 ms; tip (x, y, z) [m]
    (2001, 3)
    """
    source = None
    K = controller
    if isinstance(K, ControllerDesign):
        source = K.weights_source
        K = K.controller
    elif isinstance(K, tuple) and len(K) == 2 and hasattr(K[1], "controller"):
        source = getattr(K[0], "weights_source", None)
        K = K[1].controller
    elif hasattr(K, "controller") and not all(hasattr(K, k) for k in "ABCD"):
        K = K.controller
    m, resp = _tests(plant, K, impulse_direction=impulse_direction, t_impulse=t_impulse,
                     dt_impulse=dt_impulse, random=random, random_duration=random_duration,
                     random_dt=random_dt, random_seed=random_seed,
                     random_bandwidth=random_bandwidth)
    gm = pm = mm = float("nan")
    if margins:
        gm, pm, mm = loop_margins(plant, K)
    return DesignEvaluation(m, resp, float(gm), float(pm), float(mm), source)
