"""Controller design for any rod: reduce, weight (given or derived from the rod), synthesise,
and evaluate on the full-order plant."""

from __future__ import annotations

from .. import _threads
from .metrics import _tests
from .plant import BeamPlant

__all__ = [
    "design_controller",
    "evaluate_design",
]


def _synthesise(P, method: str):
    from .. import hinf

    fn = getattr(hinf, "hinfsyn", None)
    if fn is not None:
        return fn(P, 1, 1, method=method)
    if method == "riccati":
        return hinf.hinfsyn_riccati(P, 1, 1)
    if method == "lmi":
        from ..hinf.lmi import hinfsyn_lmi

        return hinfsyn_lmi(P, 1, 1)
    raise ValueError(f"method must be 'lmi' or 'riccati', got {method!r}")


def design_controller(plant: BeamPlant, *, weights=None, n_modes: int = 2,
                      planes: str | None = "in-plane", static_correction: bool = False,
                      method: str = "riccati"):
    """Reduce, weight and synthesise: ``(DesignProblem, HinfResult)``.

    The design model keeps the lowest ``n_modes`` modes of ``planes`` (the
    paper: 2 in-plane modes); the controller is returned in ``result.controller``.

    Parameters
    ----------
    plant : BeamPlant
        Full-order plant (e.g. :func:`casbeam.paper_plant`).
    weights : DesignWeights, optional
        Default ``DesignWeights()``; see :func:`paper_weights`.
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
    """
    from .weights import design_plant

    if method not in ("lmi", "riccati"):
        raise ValueError(f"method must be 'lmi' or 'riccati', got {method!r}")
    red = plant.reduced(planes=planes, n_modes=n_modes, static_correction=static_correction)
    prob = design_plant(red, weights, plant=plant.full_order())
    return prob, _synthesise(prob.generalized, method)


def evaluate_design(plant: BeamPlant, controller, **kw):
    """:class:`ResponseMetrics` and the four responses of a controller on the full plant.

    Returns ``(metrics, responses)``; keyword arguments as :func:`response_metrics`
    (durations and steps in s).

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
    return _tests(plant, controller, **kw)

