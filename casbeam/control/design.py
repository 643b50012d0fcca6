"""Controller design for any rod: reduce, weight (given or derived from the rod), synthesise,
and evaluate on the full-order plant.

The workflow for a user's rod::

    G = casbeam.rod_plant(beam, cable, tip_mass=0.02)      # full-order plant
    prob, res = casbeam.design_controller(G)               # weights derived from G's modes
    ev = casbeam.evaluate_design(G, (prob, res))           # impulse, random, margins
    casbeam.save_controller((prob, res), "K.json")
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from .. import _threads
from .._display import SummaryMixin
from ..errors import CasbeamWarning
from .metrics import ResponseMetrics, _metrics_attribute, _tests, loop_margins
from .plant import BeamPlant
from .simulation import closed_loop
from .weights import _short_source, derive_weights, design_plant

__all__ = [
    "DesignEvaluation",
    "design_controller",
    "evaluate_design",
]


def _synthesise(P, method: str):
    from .. import hinf

    return hinf.hinfsyn(P, 1, 1, method=method)


@_threads.limited
def design_controller(plant: BeamPlant, *, weights=None, n_modes: int = 2,
                      planes: str | None = "in-plane", static_correction: bool = False,
                      method: str = "riccati"):
    """Reduce, weight and synthesise: ``(DesignProblem, HinfResult)``.

    The design model keeps the lowest ``n_modes`` modes of ``planes`` (the
    paper: 2 in-plane modes); the controller is returned in ``result.controller``.

    Parameters
    ----------
    plant : BeamPlant
        Full-order plant of any rod (:func:`casbeam.rod_plant`, :func:`casbeam.beam_plant`,
        :func:`casbeam.paper_plant`).
    weights : DesignWeights, optional
        Default: :func:`casbeam.derive_weights` of this plant (scaled to its own design
        modes, compliance and cable force; ``prob.weights_source`` says so).  The paper's
        tuned sets are :func:`casbeam.paper_weights`.
    n_modes : int
        Modes kept in the design model.
    planes : {"in-plane", "out-of-plane"} or None
        Plane of the kept modes (None: the lowest modes of any plane).
    static_correction : bool
        Keep the truncated modes' static response (see :func:`casbeam.modal_reduce`).
    method : {"riccati", "lmi"}
        Synthesis method of :func:`casbeam.hinfsyn`.

    Returns
    -------
    (DesignProblem, HinfResult)
        The controller maps the sensor signal to the command ``u`` [N].

    Examples
    --------
    >>> from casbeam import paper_plant, design_controller
    >>> G = paper_plant()                          # config 2 (0.98 N), full order
    >>> prob, res = design_controller(G)           # 2 in-plane modes, Riccati
    >>> res.method, res.controller.shape           # (outputs, inputs)
    ('riccati', (1, 1))
    >>> bool(res.gamma < prob.open_loop_norm)
    True
    >>> prob.weights_source[:28]
    "derived from the rod's modes"
    """
    return _design(plant, weights, n_modes, planes, static_correction, method, check=True)


def _design(plant, weights, n_modes, planes, static_correction, method, *, check):
    """design_controller without the BLAS wrapper; sweeps pass ``check=False`` because they
    report the full-order stability of every design in their result."""
    if not isinstance(plant, BeamPlant):
        raise TypeError(f"plant must be a BeamPlant, got {type(plant).__name__}")
    if method not in ("lmi", "riccati"):
        raise ValueError(f"method must be 'lmi' or 'riccati', got {method!r}")
    red = plant.reduced(planes=planes, n_modes=n_modes, static_correction=static_correction)
    W = derive_weights(plant, n_modes=n_modes, planes=planes) if weights is None else weights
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
    >>> ev.stable, bool(ev.rms_ratio < 0.5), bool(ev.gain_margin_db > 3.0)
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
    if isinstance(K, tuple) and len(K) == 2 and hasattr(K[1], "controller"):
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
