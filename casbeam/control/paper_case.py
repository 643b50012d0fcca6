"""The paper's design case: its plant variants, our documented weights and the test protocol.

One caller of the generic API (:func:`casbeam.design_controller`,
:func:`casbeam.evaluate_design`); nothing here is needed to design for another rod.
"""

from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .. import _threads
from .. import _validate as _v
from .. import paper as _paper
from .._display import SummaryMixin
from ..reproduction import paper_case
from .components import Actuator, Sensor
from .design import design_controller
from .disturbances import random_disturbance
from .metrics import ResponseMetrics, _metrics_attribute, _tests
from .weights import _short_source, derive_weights
from .plant import BeamPlant, beam_plant, rod_plant
from .simulation import simulate_closed_loop

__all__ = [
    "DesignCaseResult",
    "PAPER_TARGETS",
    "paper_design_case",
    "paper_fe_model",
    "paper_plant",
    "paper_weights",
]


_VARIANTS = ("as_stated", "as_reproduced")


_RODS = ("table1", "control")


#: the paper plants kept inside :func:`_sharing_plants` ({(variant, rod, config, tension,
#: n_elements): BeamPlant}); None outside: every call builds its own plant
_SHARED_PLANTS: contextvars.ContextVar = contextvars.ContextVar("_SHARED_PLANTS", default=None)


@contextlib.contextmanager
def _sharing_plants():
    """Within the block, the design cases of one paper plant run on one plant object.

    The open-loop tests and the gate's open-loop numbers are kept per plant object
    (``casbeam.control.metrics``), so the LMI and Riccati cases of one variant simulate
    the open loop once (``casbeam reproduce``).  The plants are immutable; outside the
    block nothing is kept.

    Examples
    --------
    >>> from casbeam.control.paper_case import _PlantSource, _sharing_plants
    >>> with _sharing_plants():
    ...     a, b = (_PlantSource("table1").plant() for _ in range(2))
    >>> a is b, _PlantSource("table1").plant() is a
    (True, False)
    """
    token = _SHARED_PLANTS.set({})
    try:
        yield
    finally:
        _SHARED_PLANTS.reset(token)


@_threads.limited
def paper_fe_model(variant: str = "as_reproduced", *, config: int = 2, rod: str = "table1",
                   tension: float | None = None, n_elements: int = 10):
    """FE model of the paper's guyed rod (static shape + FE), for one named variant.

    Parameters
    ----------
    variant : {"as_stated", "as_reproduced"}
        The assumption sets of :func:`casbeam.reproduction.paper_case`:
        ``"as_stated"`` the paper's data verbatim (15 g tip mass, 1 kN/m cable
        spring grounded at the anchor, 10 elements, no prestress);
        ``"as_reproduced"`` the variant that matches Table 2 (5.1 g dynamic tip
        mass, spring grounded at the base).  A 0 N configuration keeps a
        zero-tension cable so that the actuator exists.
    config : int
        Configuration 1-6 (cable tension, see ``casbeam.paper.CONFIG_TENSIONS``).
    rod : {"table1", "control"}
        The Table 1 rod (0.965 m) or the rod of the control experiment
        (1.185 m, E = 4.4 GPa; the paper does not state that experiment's cable,
        we use the same anchor and the tension of ``config``).
    tension : float, optional
        Cable tension [N] overriding the configuration's.

    Examples
    --------
    >>> from casbeam import paper_fe_model
    >>> fe = paper_fe_model("as_reproduced", config=2)
    >>> fe.n_dof, fe.static.cable.tension                    # 10 elements x 6 DOFs; [N]
    (60, 0.98)
    """
    import dataclasses

    if variant not in _VARIANTS:
        raise ValueError(f"variant must be one of {_VARIANTS}, got {variant!r}")
    if rod not in _RODS:
        raise ValueError(f"rod must be one of {_RODS}, got {rod!r}")
    tensions = None
    if tension is not None:
        tensions = {int(config): _v.nonnegative("tension", tension)}
    case = paper_case(config, variant, n_elements=n_elements, tensions=tensions)
    if rod == "control":
        case = dataclasses.replace(case, beam=_paper.CONTROL_BEAM)
    if case.cable is None:
        # 0 N (config 1): keep the cable line (and its spring) so the actuator exists;
        # it can only pull, so the slack fraction will be about one half
        case = dataclasses.replace(case, cable=_paper.cable(2, 0.0))
    return case.fe_model(case.solve())


@_threads.limited
def paper_plant(variant: str = "as_reproduced", *, config: int = 2, rod: str = "table1",
                tension: float | None = None, n_elements: int = 10,
                outputs: Sequence[str] = ("tip_x", "tip_y", "tip_z", "cable"),
                actuator: Actuator | None = None, sensor: Sensor | None = None,
                damping=None) -> BeamPlant:
    """Full-order beam plant of the paper's case (tip forces X, Y; cable sensor).

    Damping defaults to the paper's Rayleigh values (eq. 28).  Reduce with
    ``.reduced(planes="in-plane", n_modes=2)`` for the paper's design model.

    Parameters
    ----------
    variant, config, rod, tension, n_elements
        As in :func:`paper_fe_model` (``tension`` [N]).
    outputs : sequence of str
        Physical outputs (see :func:`beam_plant`; displacements [m], velocities [m/s]).
    actuator : Actuator, optional
        Default ideal (no lag, unit gain [N/N]).
    sensor : Sensor, optional
        Default the in-line cable sensor, unit gain.
    damping : RayleighDamping or ModalDamping, optional
        Default the paper's Rayleigh damping (eq. 28).

    Returns
    -------
    BeamPlant

    Examples
    --------
    >>> from casbeam import paper_plant
    >>> G = paper_plant("as_reproduced", config=2)           # full order, 10 elements
    >>> G.A.shape, G.pretension                              # 2 x 60 states; [N]
    ((120, 120), 0.98)
    >>> G.reduced(planes="in-plane", n_modes=2).A.shape      # the design model
    (4, 4)
    """
    fe = paper_fe_model(variant, config=config, rod=rod, tension=tension, n_elements=n_elements)
    return beam_plant(fe, disturbances=("x", "y"), outputs=outputs, actuator=actuator,
                      sensor=sensor, damping=damping)


#: Targets of the issue for the "as reproduced" model (full-order closed loop).
PAPER_TARGETS = {"settling_time_closed_s_max": 0.5, "settling_time_open_s_min": 5.0,
                 "rms_ratio_max": 0.22}


@dataclass(frozen=True, eq=False, repr=False)
class DesignCaseResult(SummaryMixin):
    """Everything measured on one design of the paper's case.

    The numbers are in :attr:`metrics` (a :class:`ResponseMetrics`); its
    fields are also readable directly on this object
    (``result.settling_time_closed_s``).  :meth:`as_dict` gives a flat dict of
    plain numbers for ``results.json``.

    Attributes
    ----------
    name, variant, method, rod : str
    config : int
    pretension_N : float
        Static cable tension of the case [N].
    design_modes_rad_s : ndarray
        Natural frequencies of the modes kept in the design model [rad/s].
    gamma : float
        H-infinity level certified by the synthesis (weighted, design model).
    open_loop_weighted_norm : float
        ``||T_zw||_inf`` of the weighted design plant with ``u = 0``.
    closed_loop_weighted_norm : float
        Independently computed ``||F_l(P, K)||_inf`` (design model).
    metrics : ResponseMetrics
        Full-order closed-loop numbers (impulse and random tests).
    problem : DesignProblem
    synthesis : HinfResult
    responses : dict of SimulationResult
        ``impulse_open``, ``impulse_closed``, ``random_open``, ``random_closed``
        (and ``random_clipped`` with ``clipped=True``).
    extra : dict
        With ``clipped=True``: ``rms_ratio_clipped`` and ``slack_fraction_clipped``
        of the random test with the unilateral cable simulated (force clipped at
        ``-pretension``, exact switching integrator).

    Examples
    --------
    Get one from :func:`paper_design_case`:

    >>> from casbeam import paper_design_case
    >>> case = paper_design_case(method="riccati", t_impulse=1.0, random_duration=1.0)
    >>> case.config, case.pretension_N                                     # [N]
    (2, 0.98)
    >>> case.metrics.stable, case.design_modes_rad_s.shape                 # [rad/s]
    (True, (2,))
    """

    name: str
    variant: str
    method: str
    rod: str
    config: int
    pretension_N: float
    design_modes_rad_s: np.ndarray
    gamma: float
    open_loop_weighted_norm: float
    closed_loop_weighted_norm: float
    metrics: ResponseMetrics
    problem: object
    synthesis: object
    responses: dict = field(repr=False, default_factory=dict)
    extra: dict = field(default_factory=dict)

    def __getattr__(self, item):
        # delegate metric names (settling_time_closed_s, rms_ratio, ...) to metrics
        return _metrics_attribute(self, item)

    @property
    def controller(self):
        """The controller ``u = K y`` (LTISystem)."""
        return self.synthesis.controller

    @property
    def meets_targets(self) -> dict:
        """Each issue target (:data:`PAPER_TARGETS`) -> True/False."""
        m = self.metrics
        return {"settling_closed": bool(m.stable and m.settling_time_closed_s
                                        <= PAPER_TARGETS["settling_time_closed_s_max"]),
                "settling_open": bool(m.settling_time_open_s
                                      > PAPER_TARGETS["settling_time_open_s_min"]),
                "rms_ratio": bool(m.stable and m.rms_ratio <= PAPER_TARGETS["rms_ratio_max"]),
                "stable_full_order": bool(m.stable)}

    def as_dict(self) -> dict:
        d = {"name": self.name, "variant": self.variant, "method": self.method,
             "rod": self.rod, "config": int(self.config), "pretension_N": float(self.pretension_N),
             "design_modes_rad_s": [float(w) for w in self.design_modes_rad_s],
             "gamma": float(self.gamma),
             "open_loop_weighted_norm": float(self.open_loop_weighted_norm),
             "closed_loop_weighted_norm": float(self.closed_loop_weighted_norm),
             "controller_order": int(np.shape(self.controller.A)[0]),
             "synthesis_time_s": float(getattr(self.synthesis, "solve_time", float("nan")))}
        d.update(self.metrics.as_dict())
        d.update({k: float(v) for k, v in self.extra.items()})
        d["meets_targets"] = self.meets_targets
        d["weights_source"] = self.weights_source
        return d

    @property
    def weights_source(self) -> str:
        """Where the design weights came from (the paper's tuned set, derived, given)."""
        return self.problem.weights.source

    def _summary(self):
        m = self.metrics
        return [("name", self.name), ("gamma", self.gamma), ("stable", m.stable),
                ("settling open [s]", m.settling_time_open_s),
                ("settling closed [s]", m.settling_time_closed_s), ("RMS ratio", m.rms_ratio),
                ("peak force [N]", m.peak_force_N),
                ("weights", _short_source(self.weights_source))]


def paper_weights(variant: str = "as_reproduced", rod: str = "table1"):
    """Our documented weights for the paper's design case (see ``docs/control.md``).

    The paper shows its weights only as a plot (Figure 9), so these are ours
    (:class:`casbeam.DesignWeights`; unit static disturbance weight, 1e-4 m
    sensor noise, first-order weights):

    ============== ===== ============================== ==================================
    variant        rod   Wp (on tip x, y) [1/m]         Wu (on u) [1/N]
    ============== ===== ============================== ==================================
    as_reproduced  table DC 30, 21.2 at 200 rad/s, 0.03  DC 0.3, 0.9 at 100 rad/s, HF 3
    as_reproduced  ctrl  DC 100, 70.7 at 50 rad/s, 0.1   DC 0.3, 0.9 at 30 rad/s, HF 3
    as_stated      both  DC 100, 70.7 at 200 rad/s, 0.1  DC 0.1, 0.3 at 100 rad/s, HF 1
    ============== ===== ============================== ==================================

    Chosen by a coarse search for a full-order-stable design with good margins
    that meets the issue's targets with the least cable force (as reproduced:
    GM 10 dB, PM 72 deg, modulus margin 0.81 at config 2).

    Parameters
    ----------
    variant : {"as_reproduced", "as_stated"}
    rod : {"table1", "control"}

    Returns
    -------
    DesignWeights

    Examples
    --------
    >>> from casbeam import paper_weights
    >>> w = paper_weights("as_reproduced", "table1")
    >>> w.perf_dc, w.control_dc                    # [1/m], [1/N]
    (30.0, 0.3)
    """
    from .weights import DesignWeights

    if variant not in ("as_stated", "as_reproduced"):
        raise ValueError(f"variant must be 'as_stated' or 'as_reproduced', got {variant!r}")
    if rod not in ("table1", "control"):
        raise ValueError(f"rod must be 'table1' or 'control', got {rod!r}")
    src = f"paper_weights({variant!r}, {rod!r}): tuned for the paper's rod"
    if variant == "as_reproduced" and rod == "table1":
        return DesignWeights(perf_dc=30.0, perf_hf=0.03, control_dc=0.3, control_hf=3.0,
                             source=src)
    if variant == "as_reproduced":
        return DesignWeights(perf_dc=100.0, perf_hf=0.1, perf_crossover=50.0, control_dc=0.3,
                             control_hf=3.0, control_crossover=30.0, source=src)
    return DesignWeights(source=src)


@_threads.limited
def paper_design_case(variant: str = "as_reproduced", method: str = "lmi", *,
                      rod="table1", config: int = 2, weights=None, n_modes: int = 2,
                      cable=None, tip_mass: float = 0.0, plant_options: dict | None = None,
                      static_correction: bool = False, n_elements: int = 10,
                      t_impulse: float = 8.0, random_duration: float = 10.0,
                      dt: float = 1e-3, random_seed: int = 0, random_bandwidth: float = 50.0,
                      tension: float | None = None, clipped: bool = False
                      ) -> DesignCaseResult:
    """The paper's H-infinity design case, designed on the reduced model, tested on the full one.

    Config 2 of the Table 1 rod (``rod="table1"``) or the 1.185 m rod of the
    control experiment (``rod="control"``), reduced to ``n_modes`` in-plane
    modes, weights :func:`paper_weights` (or ``weights``), synthesised by
    ``method`` (``"lmi"`` or ``"riccati"``).  Tests: a 1 N s tip impulse along
    Y (settling of the tip-displacement norm, 2 %), and simultaneous 1 N RMS
    band-limited random forces along X and Y (``random_bandwidth`` Hz, seed
    ``random_seed``) for ``random_duration`` s.  ``clipped=True`` also runs the
    random test with the unilateral cable (tension clipped at 0; a few seconds).

    The same protocol runs on a user's rod: ``rod=TaperedBeam(...)`` with ``cable`` (and
    ``tip_mass`` [kg], ``plant_options`` of :func:`casbeam.rod_plant`); weights are then
    derived from its modes unless given, and ``variant``/``config`` do not apply (the result
    says ``variant="user"``, ``config=0``).

    Returns
    -------
    DesignCaseResult
        ``gamma``, ``settling_time_open_s``, ``settling_time_closed_s``,
        ``rms_ratio``, ``min_pretension_taut_N``, ``slack_fraction``, ... .

    Examples
    --------
    >>> r = paper_design_case("as_stated", "riccati")            # doctest: +SKIP
    >>> r.settling_time_open_s, r.rms_ratio                      # doctest: +SKIP
    """
    src = _PlantSource(rod, variant=variant, cable=cable, tip_mass=tip_mass,
                       n_elements=n_elements, plant_options=plant_options)
    plant = src.plant(tension=tension, config=config)
    W = src.weights(plant, weights, n_modes)
    if not src.is_paper:
        variant, config, rod = "user", 0, f"TaperedBeam(L={rod.length:g} m)"
    # gated like every design (a missed target warns); the LQG yardstick is not part of the
    # paper's case, so it is not computed
    prob, syn = design_controller(plant, weights=W, n_modes=n_modes,
                                  static_correction=static_correction, method=method,
                                  yardstick=False)
    metrics, resp = _tests(plant, syn.controller, t_impulse=t_impulse, dt_impulse=dt,
                           random_duration=random_duration, random_dt=dt,
                           random_seed=random_seed, random_bandwidth=random_bandwidth)
    extra = {}
    if clipped and metrics.stable and "random_open" in resp:
        rnd = random_disturbance(random_duration, dt, rms=1.0, directions=("x", "y"),
                                 bandwidth=random_bandwidth, seed=random_seed)
        rc = simulate_closed_loop(plant, syn.controller, t=rnd.t, disturbance=rnd,
                                  nonlinear=True, saturate=True)
        resp["random_clipped"] = rc
        rms_o = np.sqrt(np.mean(resp["random_open"].tip_norm ** 2))
        extra = {"rms_ratio_clipped": float(np.sqrt(np.mean(rc.tip_norm**2)) / rms_o),
                 "slack_fraction_clipped": rc.slack_fraction}
    name = f"{rod}-config{config}-{variant}-{method}"
    return DesignCaseResult(name, variant, method, rod, int(config), float(plant.pretension),
                            prob.design.omega.copy(), float(syn.gamma), prob.open_loop_norm,
                            float(syn.closed_loop_norm), metrics, prob, syn, resp, extra)


class _PlantSource:
    """Where the operating-point plants of a sweep come from.

    A paper rod by name (``"table1"``, ``"control"``, with ``variant``), a user's rod
    (``TaperedBeam`` + ``Cable`` + tip mass, through :func:`casbeam.rod_plant`), or a
    ``plant_factory(tension) -> BeamPlant``.
    """

    def __init__(self, rod, *, variant="as_reproduced", cable=None, tip_mass=0.0,
                 n_elements=10, plant_factory=None, plant_options=None):
        from ..beam import Cable, TaperedBeam

        self.rod, self.variant, self.cable, self.n_elements = rod, variant, cable, n_elements
        self.factory, self.options = plant_factory, dict(plant_options or {})
        self.tip_mass = _v.nonnegative("tip_mass", tip_mass)
        if plant_factory is not None:
            if not callable(plant_factory):
                raise TypeError(f"plant_factory must be callable (tension [N] -> BeamPlant), got "
                                f"{type(plant_factory).__name__}")
            self.kind = "factory"
        elif isinstance(rod, str):
            if rod not in _RODS:
                raise ValueError(f"rod must be one of {_RODS} or a TaperedBeam, got {rod!r}")
            if variant not in _VARIANTS:
                raise ValueError(f"variant must be one of {_VARIANTS}, got {variant!r}")
            self.kind = "paper"
        elif isinstance(rod, TaperedBeam):
            if not isinstance(cable, Cable):
                raise TypeError(f"cable must be a Cable when rod is a TaperedBeam (the actuator "
                                f"pulls along it), got {type(cable).__name__}")
            self.kind = "rod"
        else:
            raise TypeError(f"rod must be one of {_RODS} or a TaperedBeam (or give "
                            f"plant_factory), got {type(rod).__name__}")
        if self.kind == "paper":
            # the paper's rods carry their own cable and tip mass: refuse what would be ignored
            for name, given in (("plant_options", bool(self.options)), ("cable", cable is not None),
                                ("tip_mass", self.tip_mass != 0.0)):
                if given:
                    raise ValueError(f"{name} applies to a TaperedBeam rod, not to the paper's "
                                     f"rod {rod!r} (which has its own)")

    @property
    def is_paper(self) -> bool:
        return self.kind == "paper"

    @property
    def default_tension(self):
        if self.kind == "paper":
            return _paper.CONFIG_TENSIONS[2]
        if self.kind == "rod":
            return float(self.cable.tension)
        return None

    def plant(self, tension=None, config=None) -> BeamPlant:
        if self.kind == "paper":
            config = 2 if config is None else config
            shared = _SHARED_PLANTS.get()
            key = (self.variant, self.rod, config, tension, self.n_elements)
            if shared is not None and key in shared:
                return shared[key]
            G = paper_plant(self.variant, config=config, rod=self.rod, tension=tension,
                            n_elements=self.n_elements)
            if shared is not None:
                shared[key] = G
            return G
        if self.kind == "rod":
            return rod_plant(self.rod, self.cable, tip_mass=self.tip_mass, tension=tension,
                             n_elements=self.n_elements, **self.options)
        G = self.factory(tension)
        if not isinstance(G, BeamPlant):
            raise TypeError(f"plant_factory({tension!r}) must return a BeamPlant, got "
                            f"{type(G).__name__}")
        return G

    def weights(self, plant, weights, n_modes=2, planes="in-plane"):
        """Given weights, else the paper's tuned set (paper rods) or weights derived from the plant."""
        if weights is not None:
            return weights
        if self.kind == "paper":
            return paper_weights(self.variant, self.rod)
        return derive_weights(plant, n_modes=n_modes, planes=planes)

