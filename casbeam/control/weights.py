"""Design weights and the weighted generalized plant (the paper's Figure 8).

:class:`DesignWeights` holds the weights; :func:`derive_weights` builds them from a plant's
own modes and cable-force scale when a user gives none; :func:`design_plant` assembles the
generalized plant that :func:`casbeam.hinfsyn` solves.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .. import _threads
from .. import _validate as _v
from .. import lti as _lti
from .._display import SummaryMixin
from .components import _OUTPUT_NAMES
from ._linalg import _select_modes
from .plant import BeamPlant

__all__ = [
    "derive_weights",
    "DesignProblem",
    "DesignWeights",
    "design_plant",
]


@dataclass(frozen=True)
class DesignWeights:
    """Weights of the paper's Figure 8 interconnection (our choice; the paper does not state them).

    The generalized plant has inputs ``[d; n; u]`` and outputs ``[Wp y_p; Wu u; y_s]``:

    * ``d`` - tip disturbance forces (one per plant disturbance input), scaled
      by the static weight ``Wd = disturbance`` [N per unit d];
    * ``n`` - sensor noise, static weight ``Wn = noise`` [sensor units];
    * ``Wp`` - first-order low-pass on each performance output
      (``performance_outputs``, tip displacements [m]): DC gain ``perf_dc``
      [1/m], ``|Wp| = perf_dc / sqrt(2)`` at ``perf_crossover`` [rad/s],
      high-frequency gain ``perf_hf``; it emphasises the band of the two
      design modes (36.2 and 152 rad/s in the paper);
    * ``Wu`` - first-order high-pass on the command [1/N]: ``control_dc`` at DC,
      ``3 * control_dc`` at ``control_crossover`` [rad/s], ``control_hf`` at
      high frequency; it penalises control effort above the design band so
      the controller rolls off before the unmodelled modes (spillover);
      ``static_penalty`` [1/N] > 0 adds a parallel low-pass
      ``static_penalty * wc / (s + wc)`` (``wc = static_corner`` rad/s) that
      penalises static control force, so the controller does not change the
      static tip compliance (a vibration controller must not degrade
      positioning).

    Each weight is :func:`casbeam.hinf.makeweight` (MATLAB's form, ``order``
    identical first-order sections ``(h s + g a) / (s + a)``), so it has
    exactly the stated DC, crossover and high-frequency magnitudes.

    The defaults are the paper's "as stated" set (:func:`casbeam.paper_weights`), tuned for
    the paper's 0.965 m rod; for another rod use :func:`derive_weights` (what
    :func:`casbeam.design_controller` does when no weights are given).  ``source`` says where
    a set came from (shown in reports and saved with an exported controller; not compared).

    Examples
    --------
    >>> w = DesignWeights()
    >>> round(float(abs(w.frequency_response("perf", [w.perf_crossover])[0]) / w.perf_dc), 4)
    0.7071
    """

    perf_dc: float = 100.0
    perf_crossover: float = 200.0
    perf_hf: float = 0.1
    control_dc: float = 0.1
    control_crossover: float = 100.0
    control_hf: float = 1.0
    disturbance: float = 1.0
    noise: float = 1e-4
    performance_outputs: tuple = ("tip_x", "tip_y")
    perf_order: int = 1
    control_order: int = 1
    static_penalty: float = 0.0
    static_corner: float = 5.0
    source: str = field(default="given", compare=False)

    def __post_init__(self):
        if not isinstance(self.source, str):
            raise TypeError(f"source must be a str, got {type(self.source).__name__}")
        object.__setattr__(self, "static_penalty",
                           _v.nonnegative("static_penalty", self.static_penalty))
        object.__setattr__(self, "static_corner", _v.positive("static_corner", self.static_corner))
        for k in ("perf_order", "control_order"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 1 <= v <= 4:
                raise ValueError(f"{k} must be an integer in [1, 4], got {v!r}")
        for k in ("perf_dc", "perf_crossover", "perf_hf", "control_dc", "control_crossover",
                  "control_hf", "disturbance", "noise"):
            object.__setattr__(self, k, _v.positive(k, getattr(self, k)))
        if not self.perf_hf < self.perf_dc / np.sqrt(2) < self.perf_dc:
            raise ValueError(f"Wp must be low-pass: need perf_hf < perf_dc/sqrt(2), got "
                             f"perf_hf={self.perf_hf!r}, perf_dc={self.perf_dc!r}")
        if not self.control_dc < 3 * self.control_dc < self.control_hf:
            raise ValueError(f"Wu must be high-pass: need control_hf > 3 control_dc, got "
                             f"control_hf={self.control_hf!r}, control_dc={self.control_dc!r}")
        outs = tuple(self.performance_outputs)
        if not outs or any(o not in _OUTPUT_NAMES for o in outs):
            raise ValueError(f"performance_outputs must be among {_OUTPUT_NAMES}, got {outs!r}")
        object.__setattr__(self, "performance_outputs", outs)

    def _abcd(self, which: str):
        if which == "perf":
            return _makeweight(self.perf_dc, self.perf_crossover,
                                       self.perf_dc / np.sqrt(2), self.perf_hf, self.perf_order)
        if which == "control":
            A, B, C, D = _makeweight(self.control_dc, self.control_crossover,
                                             3 * self.control_dc, self.control_hf,
                                             self.control_order)
            if self.static_penalty > 0:  # parallel low-pass: penalty * wc / (s + wc)
                wc, k = self.static_corner, self.static_penalty
                n = A.shape[0]
                A = np.block([[A, np.zeros((n, 1))], [np.zeros((1, n)), -wc * np.ones((1, 1))]])
                B = np.vstack([B, [[1.0]]])
                C = np.hstack([C, [[k * wc]]])
            return A, B, C, D
        raise ValueError(f"which must be 'perf' or 'control', got {which!r}")

    def frequency_response(self, which: str, omega) -> np.ndarray:
        """Complex response of ``Wp`` (``"perf"``) or ``Wu`` (``"control"``) at ``omega`` [rad/s]."""
        a, b, c, d = self._abcd(which)
        d = float(np.asarray(d).reshape(-1)[0])
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        eye = np.eye(a.shape[0])
        return np.array([d + (c @ np.linalg.solve(1j * wi * eye - a, b))[0, 0] for wi in w])


@dataclass(frozen=True, eq=False, repr=False)
class DesignProblem(SummaryMixin):
    """A weighted H-infinity design problem built on a beam plant.

    Attributes
    ----------
    plant : BeamPlant
        Full-order plant (simulation, validation).
    design : BeamPlant
        Reduced plant the controller is designed on.
    weights : DesignWeights
    generalized : tuple (A, B, C, D)
        Generalized plant, inputs ``[d..., n, u]``, outputs ``[z_p..., z_u, y]``
        (``nmeas = ncon = 1``); see :func:`design_plant`.
    input_names, output_names : tuple of str
    open_loop_norm : float
        Weighted H-infinity norm from ``[d; n]`` to ``[z_p; z_u]`` with ``u = 0``
        (the paper's "without control" 3.8326, with its own weights).

    Examples
    --------
    Get one from :func:`design_plant` (or :func:`casbeam.design_controller`):

    >>> from casbeam import paper_plant, design_plant, hinfsyn
    >>> G = paper_plant()
    >>> prob = design_plant(G.reduced(planes="in-plane", n_modes=2))
    >>> prob.input_names, prob.output_names
    (('d_x', 'd_y', 'n', 'u'), ('z_tip_x', 'z_tip_y', 'z_u', 'y'))
    >>> r = hinfsyn(prob.generalized, 1, 1)                 # nmeas = ncon = 1
    >>> bool(r.gamma < prob.open_loop_norm)
    True
    """

    plant: BeamPlant
    design: BeamPlant
    weights: DesignWeights
    generalized: tuple
    input_names: tuple
    output_names: tuple
    open_loop_norm: float

    def as_lti(self):
        """The generalized plant as :class:`casbeam.LTISystem`."""
        cls = getattr(_lti, "LTISystem", None)
        return self.generalized if cls is None else cls(*self.generalized)

    @property
    def weights_source(self) -> str:
        """Where the weights came from (given, the paper's, or derived from the rod's modes)."""
        return self.weights.source

    def _summary(self):
        return [("design states", self.design.n_states),
                ("design modes [rad/s]", self.design.omega),
                ("generalized states", self.generalized[0].shape[0]),
                ("open-loop weighted norm", self.open_loop_norm),
                ("weights", _short_source(self.weights_source))]


@_threads.limited
def design_plant(G: BeamPlant, weights: DesignWeights | None = None, *,
                 plant: BeamPlant | None = None) -> DesignProblem:
    """Generalized plant of the paper's Figure 8 for a (reduced) beam plant.

    ``z_p = Wp y_p``, ``z_u = Wu u``, ``y = y_s + Wn n`` with ``y_p`` the
    performance outputs and ``y_s`` the sensor signal of ``G`` driven by
    ``Wd d`` and the command ``u``; assembled by
    :func:`casbeam.hinf.disturbance_rejection_plant`.

    Parameters
    ----------
    G : BeamPlant
        Design model (e.g. two in-plane modes); must have the weights'
        ``performance_outputs`` among its outputs.
    weights : DesignWeights, optional
    plant : BeamPlant, optional
        Full-order plant kept in the result (default ``G.full_order()``).

    Returns
    -------
    DesignProblem

    Examples
    --------
    >>> from casbeam import paper_plant, design_plant
    >>> G = paper_plant()
    >>> prob = design_plant(G.reduced(planes="in-plane", n_modes=2))   # default weights
    >>> prob.design.A.shape, prob.plant.A.shape              # design vs full order
    ((4, 4), (120, 120))
    """
    if not isinstance(G, BeamPlant):
        raise TypeError(f"G must be a BeamPlant, got {type(G).__name__}")
    from ..hinf import disturbance_rejection_plant  # lti < hinf < control

    W = (replace(DesignWeights(), source="DesignWeights() defaults: the paper's as-stated set, "
                 "tuned for its 0.965 m rod") if weights is None else weights)
    if not isinstance(W, DesignWeights):
        raise TypeError(f"weights must be DesignWeights, got {type(W).__name__}")
    perf = [G.output_index(o) for o in W.performance_outputs]
    A, B, C, D = G.abcd
    nw = G.n_disturbances
    rows = perf + [C.shape[0] - 1]  # [y_perf; y_sensor]
    Gsel = _lti.LTISystem(A, B, C[rows], D[rows])
    Wp = _lti.append(*[_lti.LTISystem(*W._abcd("perf")) for _ in perf])
    Wu = _lti.LTISystem(*W._abcd("control"))
    Wd = W.disturbance * np.eye(nw)
    Wn = W.noise * np.eye(1)
    P = disturbance_rejection_plant(Gsel, nw, len(perf), Wd=Wd, Wn=Wn, Wp=Wp, Wu=Wu)
    gen = (np.array(P.A), np.array(P.B), np.array(P.C), np.array(P.D))
    names_in = tuple(f"d_{nm[2:]}" for nm in G.input_names[:nw]) + ("n", "u")
    names_out = tuple(f"z_{o}" for o in W.performance_outputs) + ("z_u", "y")
    AA, BB, CC, DD = gen
    open_sys = (AA, BB[:, :-1], CC[:-1], DD[:-1, :-1])
    return DesignProblem(G.full_order() if plant is None else plant, G, W, gen, names_in,
                         names_out, _weighted_norm(open_sys))


#: Ratios of :func:`derive_weights`, read off the paper's tuned "as reproduced" design (Table 1
#: rod, config 2: design modes 37.7 and 155 rad/s, static tip compliance 0.0873 m/N, cable
#: force scale 3.16 N, whose tuned weights are Wp DC 30 /m at 200 rad/s, Wu DC 0.3 /N at
#: 100 rad/s, noise 1e-4 m).  With ``force_rms="static"`` derive_weights reproduces that set
#: within 15 %.
_DERIVE = {"perf_crossover": 1.3, "perf_dc": 3.0, "perf_hf": 1e-3, "control_crossover": 0.65,
           "control_dc": 1.0, "control_hf": 10.0, "noise": 4e-3}

#: Force RMS budget of a cable actuator as a fraction of its pretension: ``P0 / 3`` keeps a
#: Gaussian cable force above ``-P0`` 99.87 % of the time (the gate's slack target 1.35e-3).
TAUT_SIGMAS = 3.0


@_threads.limited
def derive_weights(plant: BeamPlant, *, n_modes: int = 2, planes: str | None = "in-plane",
                   disturbance: float = 1.0, performance_outputs=None,
                   force_rms="static") -> DesignWeights:
    """Design weights scaled to a rod's own modes, compliance and cable-force budget.

    The weights of the paper's tuned design expressed as ratios (``_DERIVE``), applied to
    this plant, so the weighted problem has the same shape for any rod:

    * ``Wp`` crossover ``1.3 w_n`` with ``w_n`` the highest design mode [rad/s] (the
      performance band covers the modes the controller acts on), DC gain
      ``3 / (disturbance * c_tip)`` [1/m] with ``c_tip`` the static compliance from the tip
      forces to the performance outputs [m/N] (a weighted output of 1 is a third of the
      static deflection under the disturbance), high-frequency gain ``1e-3`` of DC;
    * ``Wu`` DC ``1 / F`` [1/N] with ``F`` the force scale of the cable actuator (below),
      ``3 / F`` at ``0.65 w_n``, high-frequency ``10 / F``;
    * sensor noise ``4e-3 * disturbance * c_ws`` [sensor units] (0.4 % of the static reading
      ``c_ws`` of the disturbance).

    With ``force_rms="pretension"`` (what :func:`casbeam.design_controller` uses) the force
    scale ``F`` is the force a cable can actually apply: a cable only pulls, so the dynamic force must stay above ``-P0`` (``P0`` the pretension, [N]); for a
    Gaussian force that means an RMS of at most ``P0 / 3`` (slack 0.135 % of the time), and
    ``F = disturbance * P0 / 3`` [N].

    Why not the paper's force scale: the first version used ``F = disturbance * c_ws / c_us``,
    the cable force whose static sensor reading equals the disturbance's.  That is a unit,
    not a limit: it ignores the pretension, so on the paper's rod as Table 1 states it (15 g
    tip) the derived designs asked for 4-10 N RMS of cable force against 0.98-5 N of
    pretension (slack most of the time, the linear model invalid), and at that authority the
    near-optimal central controller had unstable and fast (1e4-1e7 rad/s) poles that
    destabilised the full-order plant.  The force scale is the level of the problem; the
    ratios above only shape it.  ``force_rms="static"`` (the default, kept so sweeps such as
    :func:`casbeam.min_pretension_taut` design the same controller at every pretension) is
    the former scale; it reproduces the paper's tuned set, which ignores slack.  A number [N]
    sets ``F``.

    Parameters
    ----------
    plant : BeamPlant
        Any beam plant (full order or reduced; its full model gives the static numbers).
    n_modes, planes
        The design modes, as in :func:`casbeam.design_controller`.
    disturbance : float
        Disturbance scale [N], > 0 (the static weight ``Wd``).
    performance_outputs : sequence of str, optional
        Default: the tip displacements along the plant's disturbance directions.
    force_rms : "static", "pretension" or float
        The force scale ``F`` [N]: the static sensor equivalence (default), the pretension's
        budget ``P0 / 3`` (the static scale when the plant has no pretension), or a given RMS
        force budget.

    Returns
    -------
    DesignWeights
        With ``source`` stating the numbers it was derived from.

    Examples
    --------
    On the paper's rod the static scale gives a set close to the tuned one
    (``paper_weights()``: Wp DC 30 /m at 200 rad/s, Wu DC 0.3 /N at 100 rad/s); the
    pretension's scale is the 0.98 N pretension's force budget, 0.327 N RMS:

    >>> from casbeam import paper_plant, derive_weights
    >>> W = derive_weights(paper_plant())
    >>> round(W.perf_crossover, -1), round(W.control_crossover, -1), round(W.control_dc, 2)
    (200.0, 100.0, 0.32)
    >>> round(1 / derive_weights(paper_plant(), force_rms="pretension").control_dc, 3)  # F [N]
    0.327
    >>> W.source.startswith("derived from the rod's modes")
    True
    """
    if not isinstance(plant, BeamPlant):
        raise TypeError(f"plant must be a BeamPlant, got {type(plant).__name__}")
    wd = _v.positive("disturbance", disturbance)
    if not (isinstance(force_rms, str) and force_rms in ("pretension", "static")):
        if isinstance(force_rms, (str, bool)):
            raise ValueError(f"force_rms must be 'pretension', 'static' or a force [N] > 0, "
                             f"got {force_rms!r}")
        force_rms = _v.positive("force_rms", force_rms)
    idx = _select_modes(plant.omega_full, plant.mode_planes, None, planes, n_modes)
    w_n = float(plant.omega_full[idx].max())
    full = plant.full_order()
    nw = full.n_disturbances
    if performance_outputs is None:
        dirs = [nm[2:] for nm in full.input_names[:nw]]
        outs = tuple(f"tip_{d}" for d in dirs if f"tip_{d}" in full.output_names)
        if not outs:
            outs = tuple(o for o in full.output_names[:-1] if o in _OUTPUT_NAMES)
        if not outs:
            raise ValueError(f"plant has no tip outputs to weigh ({full.output_names}); give "
                             "performance_outputs")
    else:
        outs = tuple(performance_outputs)
    dc = full.dc_gain()
    rows = [full.output_index(o) for o in outs]
    c_tip = float(np.linalg.norm(dc[np.ix_(rows, range(nw))], 2))
    c_ws = float(np.linalg.norm(dc[-1, :nw]))
    c_us = float(abs(dc[-1, -1]))
    if not c_tip > 0:
        raise ValueError("the disturbances do not reach the performance outputs statically "
                         f"({outs}); give weights or other performance_outputs")
    if not (c_us > 0 and c_ws > 0):
        raise ValueError(f"the sensor does not see the actuator or the disturbance statically "
                         f"(|u -> sensor| = {c_us:.3g}, |w -> sensor| = {c_ws:.3g}); derived "
                         "weights need both, give weights")
    pre = plant.pretension
    if force_rms == "pretension" and pre is not None and pre > 0:
        F = wd * float(pre) / TAUT_SIGMAS
        f_txt = f"cable force budget {F:.3g} N RMS (pretension {float(pre):.4g} N / 3)"
    elif isinstance(force_rms, str):
        F = wd * c_ws / c_us
        f_txt = f"cable force scale {F:.3g} N (static sensor equivalence)"
    else:
        F = float(force_rms)
        f_txt = f"cable force budget {F:.3g} N RMS (given)"
    r = _DERIVE
    W = DesignWeights(perf_dc=r["perf_dc"] / (wd * c_tip), perf_crossover=r["perf_crossover"] * w_n,
                      perf_hf=r["perf_dc"] * r["perf_hf"] / (wd * c_tip),
                      control_dc=r["control_dc"] / F, control_crossover=r["control_crossover"] * w_n,
                      control_hf=r["control_hf"] / F, disturbance=wd,
                      noise=r["noise"] * wd * c_ws, performance_outputs=outs)
    src = (f"derived from the rod's modes: highest design mode {w_n:.4g} rad/s (Wp crossover "
           f"{W.perf_crossover:.4g}, Wu crossover {W.control_crossover:.4g} rad/s), static tip "
           f"compliance {c_tip:.3g} m/N (Wp DC {W.perf_dc:.3g} /m), {f_txt} "
           f"(Wu DC {W.control_dc:.3g} /N), noise {W.noise:.3g}")
    return replace(W, source=src)


def _short_source(source: str) -> str:
    """The label of a weights source for one-line summaries (the text before its colon)."""
    return source.split(":", 1)[0]


def _makeweight(dc, wc, mag, hf, order):
    from ..hinf import makeweight  # MATLAB makeweight form

    W = makeweight(dc, (wc, mag), hf, order)
    return np.array(W.A), np.array(W.B), np.array(W.C), np.array(W.D)


def _weighted_norm(sys) -> float:
    from ..hinf import hinfnorm

    return float(hinfnorm(sys, unstable="ignore")[0])

