"""Design weights and the weighted generalized plant (the paper's Figure 8).

:class:`DesignWeights` holds the weights; :func:`derive_weights` builds them from a plant's
own modes and cable-force scale when a user gives none; :func:`design_plant` assembles the
generalized plant that :func:`casbeam.hinfsyn` solves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _threads
from .. import _validate as _v
from .. import lti as _lti
from .._display import SummaryMixin
from .components import _OUTPUT_NAMES
from .plant import BeamPlant

__all__ = [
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

    def __post_init__(self):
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


@dataclass(frozen=True, eq=False)
class DesignProblem:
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
        cls = getattr(_lti, "LTISystem", None)
        return self.generalized if cls is None else cls(*self.generalized)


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

    W = DesignWeights() if weights is None else weights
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


def _makeweight(dc, wc, mag, hf, order):
    from ..hinf import makeweight  # MATLAB makeweight form

    W = makeweight(dc, (wc, mag), hf, order)
    return np.array(W.A), np.array(W.B), np.array(W.C), np.array(W.D)


def _weighted_norm(sys) -> float:
    from ..hinf import hinfnorm

    return float(hinfnorm(sys)[0])

