"""Closed-loop time simulation of the guyed rod and its performance metrics.

The controller is designed on a reduced plant but always simulated against the
**full-order** finite-element plant (:meth:`BeamPlant.full_order`), so any
spillover into unmodelled modes shows up in the response.

Two integrators:

* :func:`simulate_linear` - exact zero-order-hold discretisation.  The input is
  held constant over each sample ``dt``; the block matrix exponential
  ``expm([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, I]]`` gives the state transition
  without truncation error, so the only errors are round-off (used for the
  impulse and random responses of the linear closed loop).
* :func:`simulate_closed_loop` with ``nonlinear=True`` - the servo dead zone, the actuator
  lag and the unilateral cable (tension ``P0 + f_a >= 0``, clipped) in the loop.
  Default ``integrator="exact"``: the dead zone and the clip are *continuous
  piecewise-linear* functions, so on each piece the loop is an affine LTI system
  that the matrix exponential integrates exactly; switching times are located
  by Brent's method on the closed-form flow (eigen-decomposition), and the
  integration continues on the next piece.  It is exact to root-finding
  precision and >100x faster than Radau on the full FE plant (see
  ``benchmarks/bench_simulate.py``).  Reference ``integrator="radau"``:
  scipy's ``solve_ivp`` with the implicit Radau IIA method (order 5).  Why
  Radau: the full-order FE plant is stiff (with Rayleigh damping the highest
  FE modes have real poles near ``-tau w^2 ~ -1e7 1/s``), so an explicit method
  would need steps below 1e-7 s; Radau is L-stable and uses the exact (piecewise
  constant) Jacobian we pass.  The right-hand side is only piecewise linear
  (kinks at the dead-zone edges and at the slack limit); terminal events locate
  each kink and the integration restarts there, so the error control never
  steps across a non-smooth point, and it also restarts at every input sample
  (zero-order-hold disturbances are discontinuous there).  With zero dead zone
  and no saturation both reproduce :func:`simulate_linear` to the integrator
  tolerance, and with the nonlinearities active they agree with each other to
  ~1e-9 (tested).

Sign conventions follow :mod:`casbeam.statespace`: the controller is ``u = K y``
(positive feedback convention of :func:`casbeam.hinfsyn`) with ``y`` the sensor
signal; ``f_a`` > 0 increases the cable tension.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from scipy import signal as _sig
from scipy.integrate import solve_ivp

from . import _validate as _v
from ._plot import axes as _axes
from .errors import CasbeamError
from .statespace import BeamPlant, _abcd

__all__ = [
    "PAPER_TARGETS",
    "ClosedLoop",
    "DesignCaseResult",
    "Disturbance",
    "PretensionResult",
    "ResponseMetrics",
    "RobustnessResult",
    "ScheduleResult",
    "SimulationResult",
    "TimeResponse",
    "band_limited_noise",
    "closed_loop",
    "design_controller",
    "evaluate_design",
    "h2_norm",
    "impulse_disturbance",
    "loop_margins",
    "min_pretension_taut",
    "paper_design_case",
    "paper_weights",
    "plot_impulse",
    "plot_random",
    "plot_robustness",
    "plot_singular_values",
    "plot_weights",
    "random_disturbance",
    "response_metrics",
    "robustness_sweep",
    "series_disturbance",
    "settling_time",
    "simulate_closed_loop",
    "simulate_linear",
    "tension_schedule",
]

_TIP = ("tip_x", "tip_y", "tip_z")


# ============================================================================ disturbances
@dataclass(frozen=True, eq=False)
class Disturbance:
    """A tip disturbance: an impulse, or a sampled force time series.

    Attributes
    ----------
    kind : {"impulse", "series"}
    direction : str or None
        For an impulse: ``"x"``, ``"y"`` or ``"z"`` (global axis of the tip force).
    magnitude : float
        Impulse [N s] (the tip receives a velocity jump of magnitude / mass).
    t, values : ndarray or None
        For a series: uniform sample times [s] (N,) and forces [N] (N, k),
        held constant over each sample (zero-order hold).
    directions : tuple of str
        Which plant disturbance inputs the series columns drive (``"x"``...).

    Examples
    --------
    Build one with :func:`impulse_disturbance`, :func:`random_disturbance` or
    :func:`series_disturbance`:

    >>> from casbeam import impulse_disturbance
    >>> d = impulse_disturbance("y", magnitude=0.5)       # 0.5 N s along global Y
    >>> d.kind, d.direction, d.magnitude
    ('impulse', 'y', 0.5)
    """

    kind: str
    direction: str | None = None
    magnitude: float = 1.0
    t: np.ndarray | None = None
    values: np.ndarray | None = None
    directions: tuple = ()


def impulse_disturbance(direction: str = "y", magnitude: float = 1.0) -> Disturbance:
    """Impulsive tip force along a global axis, magnitude [N s].

    Examples
    --------
    >>> impulse_disturbance("y").direction
    'y'
    """
    if direction not in ("x", "y", "z"):
        raise ValueError(f"direction must be 'x', 'y' or 'z', got {direction!r}")
    mag = _v.real_scalar("magnitude", magnitude)
    return Disturbance("impulse", direction=direction, magnitude=mag)


def series_disturbance(t, values, directions: Sequence[str] = ("x", "y")) -> Disturbance:
    """User-supplied tip force time series (zero-order hold between samples).

    Parameters
    ----------
    t : array_like (N,)
        Uniform sample times [s], strictly increasing.
    values : array_like (N,) or (N, k)
        Forces [N]; column ``i`` acts along ``directions[i]``.

    Examples
    --------
    >>> import numpy as np
    >>> from casbeam import series_disturbance
    >>> d = series_disturbance(np.linspace(0.0, 1.0, 11), np.zeros((11, 2)))    # forces [N]
    >>> d.kind, d.directions
    ('series', ('x', 'y'))
    """
    t = _uniform_time("t", t)
    vals = _v.finite_array("values", values)
    vals = vals.reshape(-1, 1) if vals.ndim == 1 else vals
    dirs = tuple(directions)
    if vals.shape != (t.size, len(dirs)):
        raise ValueError(f"values must have shape ({t.size}, {len(dirs)}) for t of length "
                         f"{t.size} and directions {dirs}, got {vals.shape}")
    for d in dirs:
        if d not in ("x", "y", "z"):
            raise ValueError(f"directions must be among 'x', 'y', 'z', got {d!r}")
    return Disturbance("series", t=t, values=vals, directions=dirs)


def _count(name: str, value, low: int) -> int:
    """``value`` as an int >= ``low``; integral floats (``100.0``) are accepted as before."""
    if isinstance(value, bool):
        raise TypeError(f"{name} must be an integer >= {low}, got {value!r}")
    try:
        v = int(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be an integer >= {low}, got {value!r}") from None
    if v != value:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    if v < low:
        raise ValueError(f"{name} must be >= {low}, got {value!r}")
    return v


def band_limited_noise(n_samples: int, dt: float, *, n_channels: int = 1, rms: float = 1.0,
                       bandwidth: float = 50.0, seed: int | None = 0, order: int = 4
                       ) -> np.ndarray:
    """Reproducible band-limited Gaussian noise with an exact RMS per channel.

    White Gaussian samples (``numpy.random.default_rng(seed)``) are filtered by
    a Butterworth low-pass of the given order and cut-off, run forwards and
    backwards (zero phase, no start-up transient in the kept window), and each
    channel is rescaled so that its RMS over the window equals ``rms``.

    Parameters
    ----------
    n_samples : int
        Number of samples, >= 16.
    dt : float
        Sample time [s], > 0.
    n_channels : int
        Independent channels (e.g. 2 for simultaneous X and Y forces).
    rms : float
        RMS of each channel [N], >= 0.
    bandwidth : float
        Cut-off frequency [Hz], in (0, Nyquist = 1 / (2 dt)).
    seed : int or None
        Same seed -> same signal.

    Returns
    -------
    ndarray (n_samples, n_channels)

    Examples
    --------
    >>> w = band_limited_noise(2000, 1e-3, n_channels=2, rms=1.0, seed=3)
    >>> np.allclose(np.sqrt(np.mean(w**2, axis=0)), 1.0)
    True
    """
    n = _count("n_samples", n_samples, 16)
    dt = _v.positive("dt", dt)
    k = _count("n_channels", n_channels, 1)
    order = _count("order", order, 1)
    rms = _v.nonnegative("rms", rms)
    nyq = 0.5 / dt
    bw = _v.real_scalar("bandwidth", bandwidth, low=0.0, high=nyq, low_open=True, high_open=True)
    rng = np.random.default_rng(seed)
    white = rng.standard_normal((n, k))
    sos = _sig.butter(int(order), bw / nyq, output="sos")
    col = _sig.sosfiltfilt(sos, white, axis=0)
    now = np.sqrt(np.mean(col**2, axis=0))
    return col * (rms / now)


def random_disturbance(duration: float, dt: float, *, rms: float = 1.0,
                       directions: Sequence[str] = ("x", "y"), bandwidth: float = 50.0,
                       seed: int | None = 0) -> Disturbance:
    """Simultaneous band-limited random tip forces (paper, Figure 12: 1 N RMS in X and Y).

    Each direction gets an independent channel of :func:`band_limited_noise`
    with the given RMS [N] over ``[0, duration]``; same seed, same forces.

    Examples
    --------
    >>> from casbeam import random_disturbance
    >>> d = random_disturbance(1.0, 1e-3, rms=0.5, seed=1)    # 1 s at 1 kHz, 0.5 N RMS
    >>> d.values.shape
    (1001, 2)
    """
    duration = _v.positive("duration", duration)
    dt = _v.positive("dt", dt)
    n = round(duration / dt) + 1
    t = np.arange(n) * dt
    vals = band_limited_noise(n, dt, n_channels=len(tuple(directions)), rms=rms,
                              bandwidth=bandwidth, seed=seed)
    return series_disturbance(t, vals, directions)


# ============================================================================ closed loop
@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """Plant in feedback with ``u = K (y + n)``; inputs ``[w; n]``.

    Outputs: the plant's physical outputs, then ``"sensor"`` (noise-free
    measurement), ``"u"`` (controller command) and ``"force"`` (actuator force
    ``f_a`` acting on the cable, after the lag).  States: plant first
    (``n_plant`` of them), then the controller.

    Examples
    --------
    Get one from :func:`closed_loop`:

    >>> from casbeam import paper_plant, design_controller, closed_loop
    >>> G = paper_plant()
    >>> prob, res = design_controller(G)
    >>> cl = closed_loop(G, res.controller)
    >>> cl.output_names[-3:], cl.n_plant                  # command u [N], force f_a [N]
    (('sensor', 'u', 'force'), 120)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    input_names: tuple
    output_names: tuple
    n_plant: int
    plant: BeamPlant
    controller: tuple

    @property
    def abcd(self):
        return self.A.copy(), self.B.copy(), self.C.copy(), self.D.copy()

    def is_stable(self) -> bool:
        """All closed-loop poles in the open left half plane."""
        return bool(np.max(np.linalg.eigvals(self.A).real) < 0.0)

    def output_index(self, name: str) -> int:
        try:
            return self.output_names.index(name)
        except ValueError:
            raise ValueError(f"output {name!r} not in {self.output_names}") from None

    def subsystem(self, inputs: Sequence[str], outputs: Sequence[str]) -> tuple:
        """``(A, B, C, D)`` restricted to named inputs and outputs."""
        ii = [self.input_names.index(i) for i in inputs]
        oo = [self.output_index(o) for o in outputs]
        return self.A, self.B[:, ii], self.C[oo], self.D[np.ix_(oo, ii)]


def closed_loop(plant: BeamPlant, controller=None, *, full_order: bool = True) -> ClosedLoop:
    """Interconnect a beam plant with a controller ``u = K y`` (None: open loop).

    Parameters
    ----------
    plant : BeamPlant
        From :func:`casbeam.beam_plant`.  Inputs ``[w; u]``, last output the sensor.
    controller : LTISystem, StateSpace, (A, B, C, D) or None
        One input (the sensor signal), one output (the command ``u`` [N]).
        E.g. ``hinfsyn(...).controller``.
    full_order : bool
        Close the loop around the full-order FE plant (default), not the
        reduced design model.

    Raises
    ------
    CasbeamError
        If the loop is algebraically ill-posed (``1 - Dk Dyu = 0``).

    Returns
    -------
    ClosedLoop

    Examples
    --------
    >>> from casbeam import paper_plant, design_controller
    >>> G = paper_plant()                          # config 2 (0.98 N), full order
    >>> prob, res = design_controller(G)           # 2 in-plane modes, Riccati
    >>> cl = closed_loop(G, res.controller)
    >>> cl.input_names, cl.is_stable()
    (('w_x', 'w_y', 'noise'), True)
    """
    if not isinstance(plant, BeamPlant):
        raise TypeError(f"plant must be a BeamPlant, got {type(plant).__name__}")
    P = plant.full_order() if full_order else plant
    A, B, C, D = P.abcd
    nw = P.n_disturbances
    n = A.shape[0]
    if controller is None:
        Ak, Bk, Ck, Dk = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.zeros((1, 1))
    else:
        Ak, Bk, Ck, Dk = _abcd(controller)
        if Bk.shape[1] != 1 or Ck.shape[0] != 1:
            raise ValueError(f"controller must have 1 input and 1 output, got "
                             f"{Bk.shape[1]} inputs and {Ck.shape[0]} outputs")
    nk = Ak.shape[0]
    Bw, Bu = B[:, :nw], B[:, nw:]
    Cz, Cy = C[:-1], C[-1:]
    Dzw, Dzu = D[:-1, :nw], D[:-1, nw:]
    Dyw, Dyu = D[-1:, :nw], D[-1:, nw:]
    E = 1.0 - float((Dk @ Dyu)[0, 0])
    if abs(E) < 1e-12:
        raise CasbeamError("closed loop is ill-posed: 1 - Dk*Dyu = 0; the controller "
                           "feedthrough cancels the plant feedthrough, use a strictly proper "
                           "controller or a model without static correction")
    # u = Ux [x; xk] + Uw [w; n]  (solve the algebraic loop once)
    Ux = np.hstack([Dk @ Cy, Ck]) / E
    Uw = np.hstack([Dk @ Dyw, Dk]) / E
    Yx = np.hstack([Cy, np.zeros((1, nk))]) + Dyu @ Ux
    Yw = np.hstack([Dyw, np.ones((1, 1))]) + Dyu @ Uw
    Acl = np.zeros((n + nk, n + nk))
    Acl[:n, :n] = A
    Acl[:n] += Bu @ Ux
    Acl[n:, n:] = Ak
    Acl[n:] += Bk @ Yx
    Bcl = np.zeros((n + nk, nw + 1))
    Bcl[:n, :nw] = Bw
    Bcl[:n] += Bu @ Uw
    Bcl[n:] += Bk @ Yw
    Cz_cl = np.hstack([Cz, np.zeros((Cz.shape[0], nk))]) + Dzu @ Ux
    Dz_cl = np.hstack([Dzw, np.zeros((Cz.shape[0], 1))]) + Dzu @ Uw
    Cy_cl = np.hstack([Cy, np.zeros((1, nk))]) + Dyu @ Ux
    Dy_cl = np.hstack([Dyw, np.zeros((1, 1))]) + Dyu @ Uw
    # actuator force: the lag state (last plant state) or gain * command
    if P.actuator.time_constant is None:
        Cf, Df = P.actuator.gain * Ux, P.actuator.gain * Uw
    else:
        Cf = np.zeros((1, n + nk))
        Cf[0, n - 1] = 1.0
        Df = np.zeros((1, nw + 1))
    Ccl = np.vstack([Cz_cl, Cy_cl, Ux, Cf])
    Dcl = np.vstack([Dz_cl, Dy_cl, Uw, Df])
    outs = tuple(P.output_names[:-1]) + ("sensor", "u", "force")
    ins = tuple(P.input_names[:nw]) + ("noise",)
    return ClosedLoop(Acl, Bcl, Ccl, Dcl, ins, outs, n, P, (Ak, Bk, Ck, Dk))


# ============================================================================ linear path
@dataclass(frozen=True, eq=False)
class TimeResponse:
    """Sampled response of a linear system: ``t`` (N,), ``y`` (N, p), ``x`` (N, n).

    Examples
    --------
    Get one from :func:`simulate_linear`; here the step response of ``1 / (s + 1)``:

    >>> import numpy as np
    >>> from casbeam import simulate_linear
    >>> r = simulate_linear(([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), np.linspace(0.0, 1.0, 11),
    ...                     np.ones((11, 1)))
    >>> r.y.shape, bool(abs(r.y[-1, 0] - (1 - np.exp(-1.0))) < 1e-12)    # t = 1 s
    ((11, 1), True)
    """

    t: np.ndarray
    y: np.ndarray
    x: np.ndarray


def simulate_linear(sys, t, u=None, x0=None) -> TimeResponse:
    """Exact zero-order-hold simulation of ``x' = A x + B u, y = C x + D u``.

    Parameters
    ----------
    sys : (A, B, C, D), LTISystem, StateSpace or ClosedLoop
    t : array_like (N,)
        Uniform time grid [s] starting anywhere.
    u : array_like (N, m) or None
        Input samples, held constant on ``[t_k, t_k+1)``; None = zero input.
    x0 : array_like (n,) or None
        Initial state (an impulse ``B e_j`` gives the impulse response).

    Returns
    -------
    TimeResponse

    Notes
    -----
    ``expm([[A, B], [0, 0]] dt)`` yields ``Ad = e^{A dt}`` and
    ``Bd = int_0^dt e^{A s} ds B`` in one call; the recursion
    ``x_{k+1} = Ad x_k + Bd u_k`` is then exact for piecewise-constant input.

    Examples
    --------
    >>> r = simulate_linear(([[-1.0]], [[0.0]], [[1.0]], [[0.0]]), [0.0, 1.0], x0=[1.0])
    >>> bool(abs(r.y[1, 0] - np.exp(-1.0)) < 1e-14)
    True
    """
    A, B, C, D = _abcd(sys)
    t = _uniform_time("t", t)
    n, m = B.shape
    N = t.size
    if u is None:
        U = np.zeros((N, m))
    else:
        U = _v.finite_array("u", u)
        U = U.reshape(N, -1) if U.ndim == 1 else U
        if U.shape != (N, m):
            raise ValueError(f"u must have shape ({N}, {m}), got {U.shape}")
    x = np.zeros(n) if x0 is None else _v.finite_array("x0", x0).reshape(-1)
    if x.size != n:
        raise ValueError(f"x0 must have {n} entries, got {x.size}")
    dt = t[1] - t[0] if N > 1 else 0.0
    big = np.zeros((n + m, n + m))
    big[:n, :n] = A
    big[:n, n:] = B
    Phi = sla.expm(big * dt)
    Ad, Bd = Phi[:n, :n], Phi[:n, n:]
    X = np.empty((N, n))
    X[0] = x
    # the recursion is a sequential dependence; Bd u precomputed as one matrix product
    BU = U @ Bd.T
    AdT = Ad.T
    with np.errstate(over="ignore", invalid="ignore"):  # checked just below
        for k in range(N - 1):
            X[k + 1] = X[k] @ AdT + BU[k]
        Y = X @ C.T + U @ D.T
    if not np.all(np.isfinite(Y)):
        raise CasbeamError("linear simulation overflowed (unstable system or huge dt); "
                           "check the closed-loop poles")
    return TimeResponse(t, Y, X)


# ============================================================================ full simulation
@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Closed-loop (or open-loop) time response of the beam.

    Attributes
    ----------
    t : ndarray (N,) [s]
    tip : ndarray (N, 3)
        Tip displacement (x, y, z) from the static shape [m] (zeros for
        components the plant does not output).
    sensor : ndarray (N,)
        Measured signal (noise-free) [sensor units].
    command : ndarray (N,)
        Controller command ``u`` [N].
    force : ndarray (N,)
        Actuator force ``f_a`` actually applied to the cable (after dead zone,
        lag and the slack clip) [N].
    tension : ndarray (N,) or None
        Cable tension ``P0 + f_a`` [N] (None if the plant has no pretension).
    slack : ndarray of bool (N,)
        Where the requested tension ``P0 + f_a`` is < 0 (cable slack).
    disturbance : ndarray (N, n_w)
        Disturbance force samples [N] (zeros for an impulse).
    nonlinear : bool
    stats : dict

    Examples
    --------
    Get one from :func:`simulate_closed_loop`:

    >>> import numpy as np
    >>> from casbeam import paper_plant, simulate_closed_loop, impulse_disturbance
    >>> G = paper_plant()
    >>> r = simulate_closed_loop(G, None, t=np.arange(0.0, 0.5, 1e-3),      # open loop
    ...                          disturbance=impulse_disturbance("y"))
    >>> r.tip.shape, r.nonlinear, float(r.tension[0])                      # [m], [N]
    ((500, 3), False, 0.98)
    """

    t: np.ndarray
    tip: np.ndarray
    sensor: np.ndarray
    command: np.ndarray
    force: np.ndarray
    tension: np.ndarray | None
    slack: np.ndarray
    disturbance: np.ndarray
    nonlinear: bool
    stats: dict = field(default_factory=dict)

    @property
    def tip_norm(self) -> np.ndarray:
        """Euclidean norm of the tip displacement [m]."""
        return np.linalg.norm(self.tip, axis=1)

    @property
    def slack_fraction(self) -> float:
        return float(np.mean(self.slack))


def simulate_closed_loop(plant: BeamPlant, controller=None, *, t, disturbance: Disturbance,
             nonlinear: bool = False, saturate: bool = True, noise_seed: int | None = None,
             integrator: str = "exact", rtol: float = 1e-8, atol: float = 1e-12,
             full_order: bool = True) -> SimulationResult:
    """Time simulation of the (full-order) beam plant with an optional controller.

    Parameters
    ----------
    plant : BeamPlant
    controller : LTISystem, StateSpace, (A, B, C, D) or None (open loop)
    t : array_like
        Uniform time grid [s] starting at 0; a series disturbance must be
        sampled on the same grid.
    disturbance : Disturbance
        :func:`impulse_disturbance`, :func:`random_disturbance` or
        :func:`series_disturbance`.
    nonlinear : bool
        Include the actuator dead zone (``plant.actuator.dead_zone``) and,
        with ``saturate``, the unilateral cable (tension clipped at 0).
    integrator : {"exact", "radau"}
        Nonlinear path only.  ``"exact"`` (default): piecewise-linear exact
        integration with located switching times (fast); ``"radau"``: scipy
        ``solve_ivp`` Radau with events (reference, slow on the full FE plant).
        See the module notes.
    saturate : bool
        Clip the cable force at ``-P0`` (nonlinear path only; the linear path
        reports ``slack`` without clipping).
    noise_seed : int or None
        If given and ``plant.sensor.noise_rms > 0``, add white measurement noise.
    rtol, atol : float
        Radau tolerances (``integrator="radau"``).

    Returns
    -------
    SimulationResult

    Examples
    --------
    A 1 N s tip impulse; the controller damps the tip motion within 1.5 s:

    >>> import numpy as np
    >>> from casbeam import (paper_plant, design_controller, simulate_closed_loop,
    ...                      impulse_disturbance)
    >>> G = paper_plant()
    >>> prob, res = design_controller(G)
    >>> t = np.arange(0.0, 2.0, 1e-3)                                      # [s]
    >>> imp = impulse_disturbance("y")
    >>> op = simulate_closed_loop(G, None, t=t, disturbance=imp)
    >>> cl = simulate_closed_loop(G, res.controller, t=t, disturbance=imp)
    >>> late = t > 1.5
    >>> bool(np.abs(cl.tip[late]).max() < 1e-3 * np.abs(op.tip[late]).max())
    True
    >>> cl.force.shape                                                      # f_a [N]
    (2000,)
    """
    cl = closed_loop(plant, controller, full_order=full_order)
    t = _uniform_time("t", t)
    P = cl.plant
    nw = P.n_disturbances
    dist_names = [n[2:] for n in P.input_names[:nw]]
    W = np.zeros((t.size, nw))
    x0 = np.zeros(cl.A.shape[0])
    if not isinstance(disturbance, Disturbance):
        raise TypeError(f"disturbance must be a Disturbance, got {type(disturbance).__name__}")
    if disturbance.kind == "impulse":
        if disturbance.direction not in dist_names:
            raise ValueError(f"impulse direction {disturbance.direction!r} is not a disturbance "
                             f"input of this plant ({dist_names})")
        j = dist_names.index(disturbance.direction)
        x0 = cl.B[:, j] * disturbance.magnitude
    else:
        if disturbance.t.size != t.size or not np.allclose(disturbance.t, t, rtol=0,
                                                           atol=1e-9 * max(1.0, t[-1])):
            raise ValueError("the series disturbance must be sampled on the simulation grid t")
        for c, d in enumerate(disturbance.directions):
            if d not in dist_names:
                raise ValueError(f"series direction {d!r} is not a disturbance input of this "
                                 f"plant ({dist_names})")
            W[:, dist_names.index(d)] += disturbance.values[:, c]
    noise = np.zeros(t.size)
    if noise_seed is not None and P.sensor.noise_rms > 0:
        noise = np.random.default_rng(noise_seed).standard_normal(t.size) * P.sensor.noise_rms
    U = np.column_stack([W, noise])
    if integrator not in ("exact", "radau"):
        raise ValueError(f"integrator must be 'exact' or 'radau', got {integrator!r}")
    if nonlinear and integrator == "radau":
        Y, stats = _simulate_nonlinear(cl, t, U, x0, saturate, rtol, atol)
    elif nonlinear:
        Y, stats = _simulate_switching(cl, t, U, x0, saturate)
    else:
        Y = simulate_linear(cl, t, U, x0).y
        stats = {"method": "zoh-expm"}
    tip = np.zeros((t.size, 3))
    for k, name in enumerate(_TIP):
        if name in cl.output_names:
            tip[:, k] = Y[:, cl.output_index(name)]
    force = Y[:, cl.output_index("force")]
    pre = P.pretension
    tension = None if pre is None else pre + force
    slack = np.zeros(t.size, bool) if pre is None else (pre + stats.pop("requested", force)) < 0
    return SimulationResult(t, tip, Y[:, cl.output_index("sensor")], Y[:, cl.output_index("u")],
                            force, tension, slack, W, nonlinear, stats)


class _Region:
    """Affine closed-loop dynamics ``X' = A X + B [w; n; 1]`` on one piece of the nonlinearity."""

    def __init__(self, A, B, dt):
        n, m = B.shape
        big = np.zeros((n + m, n + m))
        big[:n, :n] = A
        big[:n, n:] = B
        Phi = sla.expm(big * dt)
        self.Ad, self.Bd = Phi[:n, :n], Phi[:n, n:]
        self.A, self.B = A, B
        lam, V = np.linalg.eig(A)
        self.ok_eig = bool(np.linalg.cond(V) < 1e8)
        self.lam, self.V = lam, V
        self.Vinv = np.linalg.inv(V) if self.ok_eig else None

    def modal(self, X, Ue):
        """Modal coordinates of the state and of the (constant) forcing."""
        return self.Vinv @ X, self.Vinv @ (self.B @ Ue)

    def flow(self, z0, gz, tau):
        """State after ``tau`` from modal data (exact for constant forcing)."""
        lt = self.lam * tau
        e = np.exp(lt)
        small = np.abs(lt) < 1e-8
        phi = np.where(small, tau * (1 + lt / 2), (e - 1) / np.where(small, 1.0, self.lam))
        return (self.V @ (e * z0 + phi * gz)).real

    def flow_expm(self, X, Ue, tau):
        n, m = self.B.shape
        big = np.zeros((n + m, n + m))
        big[:n, :n] = self.A
        big[:n, n:] = self.B
        Phi = sla.expm(big * tau)
        return Phi[:n, :n] @ X + Phi[:n, n:] @ Ue


def _loop_parts(cl: ClosedLoop, saturate: bool):
    """Pieces of a closed loop shared by the nonlinear integrators.

    Returns (plant, n_disturbances, plant ABCD (first order), controller ABCD, lag time
    constant, actuator gain, half dead-zone width, lowest cable force).
    """
    P = cl.plant
    nw = P.n_disturbances
    abcd = P.structural.first_order()
    if np.any(abcd[3][-1, nw:] != 0):
        raise CasbeamError("the nonlinear path needs a plant without actuator feedthrough to the "
                           "sensor (no static correction); simulate the full-order plant")
    fmin = -P.pretension if (saturate and P.pretension is not None) else -np.inf
    return (P, nw, abcd, cl.controller, P.actuator.time_constant, P.actuator.gain,
            0.5 * P.actuator.dead_zone, fmin)


def _simulate_switching(cl: ClosedLoop, t, U, x0, saturate):
    """Exact integration of the piecewise-linear loop (dead zone, slack clip, lag).

    The dead zone and the clip are continuous piecewise-linear functions, so on
    each piece the closed loop is an affine LTI system, integrated exactly by a
    matrix exponential over the zero-order-hold sample.  The switching
    function (distance of the element's input to its breakpoints) is sampled
    at 16 points of each step in closed form (eigen-decomposition of the
    piece's matrix); the first crossing is located by Brent's method, the
    integration switches to the next piece there and continues.  Crossings
    that enter and leave a piece between two of the 16 points are missed (the
    time scale of such a visit is below dt/16).
    """
    from scipy.optimize import brentq

    P, nw, (As, Bs, Cs, Ds), (Ak, Bk, Ck, Dk), lag, g, h, fmin = _loop_parts(cl, saturate)
    ns, nk = As.shape[0], Ak.shape[0]
    nf = 0 if lag is None else 1
    n = ns + nf + nk
    m = nw + 2  # [w; n; 1]
    Bw, bu = Bs[:, :nw], Bs[:, nw]
    Cy, Dyw = Cs[-1], Ds[-1, :nw]
    # command u_c = cu . X + du . [w; n; 1]
    cu = np.zeros(n)
    cu[:ns] = Dk[0, 0] * Cy
    if nk:
        cu[ns + nf:] = Ck[0]
    du = np.concatenate([Dk[0, 0] * Dyw, [Dk[0, 0]], [0.0]])
    # A0, B0: linear part with the nonlinear paths removed
    A0 = np.zeros((n, n))
    B0 = np.zeros((n, m))
    A0[:ns, :ns] = As
    B0[:ns, :nw] = Bw
    if nk:
        A0[ns + nf:, :ns] = np.outer(Bk[:, 0], Cy)
        A0[ns + nf:, ns + nf:] = Ak
        B0[ns + nf:, :nw] = np.outer(Bk[:, 0], Dyw)
        B0[ns + nf:, nw] = Bk[:, 0]
    # scalar piecewise-linear elements: (input row c, input feed d, breakpoints, pieces
    # [(slope, offset)], output column b)
    elems = []

    def pieces_dead_clip(scale, clip):
        """``clip(scale * dz(s))`` as ordered breakpoints and (slope, offset) pieces."""
        bps, pcs = [], []
        if np.isfinite(clip):
            s_clip = clip / scale - h  # scale*(s + h) = clip
            bps.append(s_clip)
            pcs.append((0.0, clip))
        pcs.append((scale, scale * h))  # s in (s_clip, -h]: scale (s + h)
        if h > 0:
            bps.append(-h)
            pcs.append((0.0, 0.0))
            bps.append(h)
            pcs.append((scale, -scale * h))
        else:
            pcs[-1] = (scale, 0.0)
        return np.array(bps), pcs

    if lag is None:
        bps, pcs = pieces_dead_clip(g, fmin)
        b = np.zeros(n)
        b[:ns] = bu
        elems.append((cu, du, bps, pcs, b))
    else:
        A0[ns, ns] = -1.0 / lag
        bps, pcs = pieces_dead_clip(g, -np.inf)
        b = np.zeros(n)
        b[ns] = 1.0 / lag
        elems.append((cu, du, bps, pcs, b))
        cf = np.zeros(n)
        cf[ns] = 1.0
        if np.isfinite(fmin):
            bps2, pcs2 = np.array([fmin]), [(0.0, fmin), (1.0, 0.0)]
        else:
            bps2, pcs2 = np.zeros(0), [(1.0, 0.0)]
        b2 = np.zeros(n)
        b2[:ns] = bu
        elems.append((cf, np.zeros(m), bps2, pcs2, b2))

    dt = t[1] - t[0] if t.size > 1 else 1.0
    regions = {}

    def region(key):
        if key not in regions:
            A = A0.copy()
            B = B0.copy()
            for (c, d, _bp, pcs, b), k in zip(elems, key):
                a, off = pcs[k]
                A += a * np.outer(b, c)
                B += a * np.outer(b, d)
                B[:, -1] += off * b
            regions[key] = _Region(A, B, dt)
        return regions[key]

    def piece_of(val, bps):
        return int(np.searchsorted(bps, val, side="left"))

    def key_of(X, Ue):
        return tuple(piece_of(c @ X + d @ Ue, bp) for c, d, bp, _p, _b in elems)

    def outputs(X, Ue):
        uc = cu @ X + du @ Ue
        vals = [pcs[piece_of(c @ X + d @ Ue, bp)] for c, d, bp, pcs, _b in elems]
        s_vals = [c @ X + d @ Ue for c, d, _bp, _pcs, _b in elems]
        if lag is None:
            a, off = vals[0]
            force = a * s_vals[0] + off
            requested = g * np.sign(uc) * max(abs(uc) - h, 0.0)
        else:
            a, off = vals[1]
            force = a * s_vals[1] + off
            requested = X[ns]
        return uc, force, requested

    N = t.size
    out = np.empty((N, cl.C.shape[0]))
    requested = np.empty(N)
    X = x0.astype(float).copy()
    taus = np.linspace(0.0, dt, 17)[1:]
    n_switch = 0
    for k in range(N):
        Ue = np.concatenate([U[k, :nw], [U[k, nw]], [1.0]])
        uc, force, req = outputs(X, Ue)
        z = Cs[:-1] @ X[:ns] + Ds[:-1, :nw] @ U[k, :nw]
        out[k] = np.concatenate([z, [Cs[-1] @ X[:ns] + Dyw @ U[k, :nw]], [uc], [force]])
        requested[k] = req
        if k == N - 1:
            break
        left = dt
        guard = 0
        while left > 0:
            key = key_of(X, Ue)
            R = region(key)
            if left == dt:
                X_end = R.Ad @ X + R.Bd @ Ue
            elif R.ok_eig:
                z0, gz = R.modal(X, Ue)
                X_end = R.flow(z0, gz, left)
            else:
                X_end = R.flow_expm(X, Ue, left)
            if key_of(X_end, Ue) == key and not _crosses_inside(R, X, Ue, elems, key, left,
                                                                 taus * (left / dt)):
                X = X_end
                break
            # locate the first crossing of a breakpoint inside [0, left]
            z0, gz = R.modal(X, Ue) if R.ok_eig else (None, None)

            def state(tau, X=X, Ue=Ue, R=R, z0=z0, gz=gz):
                return R.flow(z0, gz, tau) if R.ok_eig else R.flow_expm(X, Ue, tau)

            grid = np.concatenate([taus * (left / dt)])
            prev = 0.0
            hit = None
            for tau in grid:
                if key_of(state(tau), Ue) != key:
                    hit = (prev, tau)
                    break
                prev = tau
            if hit is None:  # only the end point changed by round-off: accept it
                X = X_end
                break
            # which element and breakpoint: the first that changed at hit[1]
            Xh = state(hit[1])
            for ei, (c, d, bp, _p, _b) in enumerate(elems):
                k_old, k_new = key[ei], piece_of(c @ Xh + d @ Ue, bp)
                if k_new != k_old:
                    edge = bp[min(k_old, k_new)]
                    fn = (lambda tau, c=c, d=d, edge=edge, Ue=Ue: c @ state(tau) + d @ Ue - edge)
                    break
            a_, b_ = hit
            try:
                tau_s = brentq(fn, a_, b_, xtol=1e-14 * dt, rtol=1e-12)
            except ValueError:
                tau_s = b_
            # step just past the crossing so the new piece is seen
            tau_s = min(left, tau_s + 1e-12 * dt)
            X = state(tau_s)
            left -= tau_s
            n_switch += 1
            guard += 1
            if guard > 1000:
                raise CasbeamError("too many switchings of the dead zone / slack cable within "
                                   "one sample; reduce dt")
            if left <= 1e-15 * dt:
                break
    stats = {"method": "exact-switching", "n_switches": n_switch, "n_regions": len(regions),
             "requested": requested}
    return out, stats


def _crosses_inside(R, X, Ue, elems, key, left, taus):
    """True if some element's input leaves its piece at one of the interior sample times."""
    if not R.ok_eig:
        return False
    z0, gz = R.modal(X, Ue)
    for tau in taus[:-1]:
        Xt = R.flow(z0, gz, tau)
        for (c, d, bp, _p, _b), k in zip(elems, key):
            if int(np.searchsorted(bp, c @ Xt + d @ Ue, side="left")) != k:
                return True
    return False


def _simulate_nonlinear(cl: ClosedLoop, t, U, x0, saturate, rtol, atol):
    """Radau integration of the loop with dead zone / lag / slack clip (see module notes)."""
    # full order (closed_loop used full_order)
    P, nw, (As, Bs, Cs, Ds), (Ak, Bk, Ck, Dk), lag, g, half, f_min = _loop_parts(cl, saturate)
    ns, nk = As.shape[0], Ak.shape[0]
    nf = 0 if lag is None else 1
    # state layout: [structural (ns); lag (nf); controller (nk)] = closed-loop layout of cl
    Bw, bu = Bs[:, :nw], Bs[:, nw]
    Cy, Dyw = Cs[-1], Ds[-1, :nw]

    def command(X, w, nse):
        y = Cy @ X[:ns] + Dyw @ w + nse
        return float(Ck[0] @ X[ns + nf:]) + Dk[0, 0] * y, y

    def dead(uc):
        return np.sign(uc) * max(abs(uc) - half, 0.0)

    def forces(X, w, nse):
        uc, y = command(X, w, nse)
        fd = g * dead(uc)
        f_req = X[ns] if lag is not None else fd
        return uc, y, fd, f_req, max(f_req, f_min)

    def jac_matrix(X, w, nse):
        uc, _, _, f_req, _ = forces(X, w, nse)
        J = np.zeros((ns + nf + nk, ns + nf + nk))
        J[:ns, :ns] = As
        J[ns + nf:, :ns] = np.outer(Bk[:, 0], Cy) if nk else 0.0
        if nk:
            J[ns + nf:, ns + nf:] = Ak
        du_dX = np.zeros(ns + nf + nk)
        du_dX[:ns] = Dk[0, 0] * Cy
        if nk:
            du_dX[ns + nf:] = Ck[0]
        active_dz = abs(uc) > half
        if lag is None:
            if active_dz and f_req > f_min:
                J[:ns] += np.outer(bu, g * du_dX)
        else:
            if f_req > f_min:
                J[:ns, ns] = bu
            J[ns, ns] = -1.0 / lag
            if active_dz:
                J[ns] += g * du_dX / lag
        return J

    def rhs(_t, X, w, nse):
        _uc, y, fd, _f_req, f = forces(X, w, nse)
        dX = np.empty_like(X)
        dX[:ns] = As @ X[:ns] + Bw @ w + bu * f
        if lag is not None:
            dX[ns] = (fd - X[ns]) / lag
        if nk:
            dX[ns + nf:] = Ak @ X[ns + nf:] + Bk[:, 0] * y
        return dX

    def make_events():
        evs = []
        if half > 0:
            for s in (half, -half):
                ev = (lambda _t, X, w, nse, s=s: command(X, w, nse)[0] - s)
                ev.terminal = True
                evs.append(ev)
        if np.isfinite(f_min):
            if lag is None:
                ev = (lambda _t, X, w, nse: forces(X, w, nse)[3] - f_min)
            else:
                ev = (lambda _t, X, w, nse: X[ns] - f_min)
            ev.terminal = True
            evs.append(ev)
        return evs

    events = make_events() or None
    X = x0.copy()
    N = t.size
    out = np.empty((N, cl.C.shape[0]))
    requested = np.empty(N)
    n_events = 0
    n_fev = 0

    def record(k, X, w, nse):
        uc, _y, _fd, f_req, f = forces(X, w, nse)
        z = Cs[:-1] @ X[:ns] + Ds[:-1, :nw] @ w
        out[k] = np.concatenate([z, [Cs[-1] @ X[:ns] + Dyw @ w], [uc], [f]])
        requested[k] = f_req

    for k in range(N):
        w, nse = U[k, :nw], U[k, nw]
        record(k, X, w, nse)
        if k == N - 1:
            break
        t0, t1 = t[k], t[k + 1]
        guard = 0
        while t0 < t1 - 1e-15 * max(1.0, t1):
            sol = solve_ivp(rhs, (t0, t1), X, method="Radau", args=(w, nse), rtol=rtol,
                            atol=atol, jac=lambda _t, X, w, nse: jac_matrix(X, w, nse),
                            events=events)
            n_fev += sol.nfev
            if sol.status < 0:
                raise CasbeamError(f"Radau integration failed at t = {t0:.6g} s: {sol.message}; "
                                   "try a smaller sample time or looser tolerances")
            X = sol.y[:, -1]
            if sol.status == 1:  # stopped at a kink: step a hair past it and restart
                n_events += 1
                t_ev = sol.t[-1]
                nudge = min(1e-9 * max(1.0, t1), t1 - t_ev)
                X = X + nudge * rhs(t_ev, X, w, nse)
                t0 = t_ev + nudge
                guard += 1
                if guard > 10_000:
                    raise CasbeamError("too many dead-zone/slack switchings in one sample "
                                       "(chattering); increase the dead zone or the actuator lag")
            else:
                t0 = t1
    # the cl output order: physical..., sensor, u, force
    stats = {"method": "radau-events", "n_events": n_events, "nfev": n_fev,
             "requested": requested}
    return out, stats


# ============================================================================ metrics
def settling_time(t, y, band: float = 0.02) -> float:
    """Time after which ``|y|`` stays within ``band`` times its peak ``max |y|``.

    Definition used throughout casbeam: the last sample time at which
    ``|y(t)| > band * max|y|`` (the end of the 2 % envelope), with ``y`` a
    response that decays to zero (impulse response).  Returns ``t[0]`` if
    ``y`` is identically zero; returns ``t[-1]`` (not settled within the
    window) if the last sample is still outside the band.

    Examples
    --------
    >>> tt = np.linspace(0, 10, 10001)
    >>> round(settling_time(tt, np.exp(-tt)), 3)  # exp(-t) = 0.02 at t = ln 50
    3.912
    """
    t = _v.finite_array("t", t)
    a = np.abs(_v.finite_array("y", y))
    band = _v.real_scalar("band", band, low=0.0, high=1.0, low_open=True, high_open=True)
    if a.shape != t.shape:
        raise ValueError(f"y must have the shape of t {t.shape}, got {a.shape}")
    if t.ndim == 1 and np.any(np.diff(t) < 0):
        raise ValueError("t must be non-decreasing (sample times in order)")
    peak = a.max() if a.size else 0.0
    if peak == 0.0:
        return float(t[0])
    out = np.flatnonzero(a > band * peak)
    return float(t[out[-1]])


def h2_norm(sys) -> float:
    """H2 norm of a stable strictly proper system (controllability Gramian).

    ``||G||_2^2 = trace(C P C^T)`` with ``A P + P A^T + B B^T = 0``.  Returns
    ``inf`` for a nonzero ``D`` or an unstable ``A``.

    Examples
    --------
    >>> from casbeam import LTISystem, h2_norm
    >>> round(h2_norm(LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])), 6)    # sqrt(1/2)
    0.707107
    """
    A, B, C, D = _abcd(sys)
    if A.shape[0] and np.max(np.linalg.eigvals(A).real) >= 0:
        return float("inf")
    if np.any(D != 0):
        return float("inf")
    Pg = sla.solve_continuous_lyapunov(A, -B @ B.T)
    return float(np.sqrt(max(np.trace(C @ Pg @ C.T), 0.0)))


@dataclass(frozen=True)
class ResponseMetrics:
    """Numbers that summarise a closed-loop design (all SI).

    Attributes
    ----------
    settling_time_open_s, settling_time_closed_s : float
        2 % settling of the tip-displacement norm after a tip impulse (see
        :func:`settling_time`).
    peak_open_m, peak_closed_m : float
        Peak tip displacement norm in the impulse response [m].
    rms_open_m, rms_closed_m : float
        RMS of the tip displacement norm under the random disturbance [m].
    rms_ratio : float
        ``rms_closed / rms_open``.
    peak_force_N, rms_force_N : float
        Peak |f_a| and RMS f_a in the random test [N].
    min_pretension_taut_N : float
        ``max(-f_a)`` in the random test: the least pretension that keeps the
        cable taut under this design and disturbance [N].
    slack_fraction : float
        Fraction of the random test during which ``P0 + f_a < 0``.
    hinf_norm, h2_norm : float
        Of the closed loop from the disturbances to the tip displacements.
    hinf_norm_open, h2_norm_open : float
    dc_compliance_open, dc_compliance_closed : float
        Largest singular value of the static map from tip forces to tip
        displacements [m/N].
    stable : bool
        Full-order closed loop stable.

    Examples
    --------
    Get one from :func:`response_metrics` (or ``DesignCaseResult.metrics``):

    >>> from casbeam import paper_plant, design_controller, response_metrics
    >>> G = paper_plant()
    >>> prob, res = design_controller(G)
    >>> m = response_metrics(G, res.controller, t_impulse=2.0, random_duration=2.0)
    >>> m.stable, bool(m.hinf_norm < m.hinf_norm_open)
    (True, True)
    >>> bool(m.settling_time_closed_s < m.settling_time_open_s)          # [s]
    True
    """

    settling_time_open_s: float
    settling_time_closed_s: float
    peak_open_m: float
    peak_closed_m: float
    rms_open_m: float
    rms_closed_m: float
    rms_ratio: float
    peak_force_N: float
    rms_force_N: float
    min_pretension_taut_N: float
    slack_fraction: float
    hinf_norm: float
    h2_norm: float
    hinf_norm_open: float
    h2_norm_open: float
    dc_compliance_open: float
    dc_compliance_closed: float
    stable: bool

    def as_dict(self) -> dict:
        return {k: (bool(v) if isinstance(v, (bool, np.bool_)) else float(v))
                for k, v in self.__dict__.items()}


def response_metrics(plant: BeamPlant, controller, *, impulse_direction: str = "y",
                     t_impulse: float = 6.0, dt_impulse: float = 1e-3,
                     random: Disturbance | None = None, random_duration: float = 10.0,
                     random_dt: float = 1e-3, random_seed: int = 0,
                     random_bandwidth: float = 50.0) -> ResponseMetrics:
    """Impulse and random tests of a design on the full-order plant, as numbers.

    The impulse [1 N s] acts at the tip along ``impulse_direction``; the random
    test (default) applies independent 1 N RMS band-limited forces along every
    disturbance input of the plant (the paper's X and Y).

    Parameters
    ----------
    plant : BeamPlant
        Its full-order model is simulated.
    controller : LTISystem, StateSpace, (A, B, C, D) or None
        ``u = K y`` (command in N per sensor unit); None gives the open loop twice.
    impulse_direction : {"x", "y", "z"}
        Axis of the 1 N s tip impulse.
    t_impulse, dt_impulse : float
        Duration and step of the impulse test [s].
    random : Disturbance, optional
        A series disturbance replacing the default random test.
    random_duration, random_dt : float
        Duration and step of the random test [s].
    random_seed : int
        Seed of the random forces.
    random_bandwidth : float
        Bandwidth of the random forces [Hz].

    Returns
    -------
    ResponseMetrics

    Examples
    --------
    >>> from casbeam import paper_plant, design_controller
    >>> G = paper_plant()                          # config 2 (0.98 N), full order
    >>> prob, res = design_controller(G)           # 2 in-plane modes, Riccati
    >>> m = response_metrics(G, res.controller, t_impulse=2.0, random_duration=2.0)
    >>> m.stable, bool(m.rms_ratio < 0.22)          # the issue's RMS target
    (True, True)
    """
    return _tests(plant, controller, impulse_direction=impulse_direction, t_impulse=t_impulse,
                  dt_impulse=dt_impulse, random=random, random_duration=random_duration,
                  random_dt=random_dt, random_seed=random_seed,
                  random_bandwidth=random_bandwidth)[0]


# ============================================================================ private
def _uniform_time(name, t) -> np.ndarray:
    t = _v.finite_array(name, t, ndim=1)
    if t.size < 1:
        raise ValueError(f"{name} must have at least one sample")
    if t.size > 1:
        d = np.diff(t)
        if np.any(d <= 0) or np.ptp(d) > 1e-9 * max(d[0], 1e-300) * t.size:
            raise ValueError(f"{name} must be a uniform, strictly increasing time grid")
    return t


def _dc(sys):
    A, B, C, D = sys
    return D - C @ np.linalg.solve(A, B)


def _hinf(sys) -> float:
    """H-infinity norm via casbeam.hinf when available, else a dense frequency sweep."""
    try:
        from .hinf import hinfnorm  # the Hamiltonian algorithm (hinf issue)
    except ImportError:
        hinfnorm = None
    if hinfnorm is not None:
        return float(hinfnorm(sys)[0])
    return _hinf_sweep(sys)


def _hinf_sweep(sys, n: int = 4000) -> float:
    """Peak singular value on a log grid refined around the modal frequencies."""
    A, B, C, D = sys
    lam = np.linalg.eigvals(A)
    if np.max(lam.real) >= 0:
        return float("inf")
    wn = np.abs(lam)
    w = np.unique(np.concatenate([np.logspace(-2, 5, n), wn[wn > 0],
                                  np.abs(lam.imag[lam.imag > 0])]))
    I = np.eye(A.shape[0])
    best = np.linalg.norm(_dc(sys), 2)
    for wi in w:
        G = C @ np.linalg.solve(1j * wi * I - A, B) + D
        best = max(best, np.linalg.svd(G, compute_uv=False)[0])
    return float(best)


# ============================================================================ paper design case
#: Targets of the issue for the "as reproduced" model (full-order closed loop).
PAPER_TARGETS = {"settling_time_closed_s_max": 0.5, "settling_time_open_s_min": 5.0,
                 "rms_ratio_max": 0.22}


@dataclass(frozen=True, eq=False)
class DesignCaseResult:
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
        if item.startswith("_") or item == "metrics":
            raise AttributeError(item)
        m = self.__dict__.get("metrics")
        if m is not None and hasattr(m, item):
            return getattr(m, item)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {item!r}")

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
        return d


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
    from .statespace import DesignWeights

    if variant not in ("as_stated", "as_reproduced"):
        raise ValueError(f"variant must be 'as_stated' or 'as_reproduced', got {variant!r}")
    if rod not in ("table1", "control"):
        raise ValueError(f"rod must be 'table1' or 'control', got {rod!r}")
    if variant == "as_reproduced" and rod == "table1":
        return DesignWeights(perf_dc=30.0, perf_hf=0.03, control_dc=0.3, control_hf=3.0)
    if variant == "as_reproduced":
        return DesignWeights(perf_dc=100.0, perf_hf=0.1, perf_crossover=50.0, control_dc=0.3,
                             control_hf=3.0, control_crossover=30.0)
    return DesignWeights()


def _synthesise(P, method: str):
    from . import hinf

    fn = getattr(hinf, "hinfsyn", None)
    if fn is not None:
        return fn(P, 1, 1, method=method)
    if method == "riccati":
        return hinf.hinfsyn_riccati(P, 1, 1)
    if method == "lmi":
        from .hinf.lmi import hinfsyn_lmi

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
    from .statespace import design_plant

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


def paper_design_case(variant: str = "as_reproduced", method: str = "lmi", *,
                      rod: str = "table1", config: int = 2, weights=None, n_modes: int = 2,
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
    from .statespace import paper_plant

    plant = paper_plant(variant, config=config, rod=rod, tension=tension, n_elements=n_elements)
    W = paper_weights(variant, rod) if weights is None else weights
    prob, syn = design_controller(plant, weights=W, n_modes=n_modes,
                                  static_correction=static_correction, method=method)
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


def _tests(plant, controller, *, impulse_direction="y", t_impulse=6.0, dt_impulse=1e-3,
           random=None, random_duration=10.0, random_dt=1e-3, random_seed=0,
           random_bandwidth=50.0):
    cl_open = closed_loop(plant, None)
    cl = closed_loop(plant, controller)
    stable = cl.is_stable()
    ti = np.arange(round(t_impulse / dt_impulse) + 1) * dt_impulse
    imp = impulse_disturbance(impulse_direction)
    if random is None:
        dirs = [n[2:] for n in plant.input_names[:plant.n_disturbances]]
        random = random_disturbance(random_duration, random_dt, rms=1.0, directions=dirs,
                                    bandwidth=random_bandwidth, seed=random_seed)
    ro = simulate_closed_loop(plant, None, t=ti, disturbance=imp)
    qo = simulate_closed_loop(plant, None, t=random.t, disturbance=random)
    resp = {"impulse_open": ro, "random_open": qo}
    dist = list(cl.input_names[:plant.n_disturbances])
    tips = [o for o in _TIP if o in cl.output_names]
    so = cl_open.subsystem(dist, tips)
    rms_o = float(np.sqrt(np.mean(qo.tip_norm**2)))
    ts_o = settling_time(ti, ro.tip_norm)
    if not stable:
        inf, nan = float("inf"), float("nan")
        m = ResponseMetrics(ts_o, inf, float(ro.tip_norm.max()), inf, rms_o, inf, inf, inf, inf,
                            inf, nan, inf, inf, _hinf(so), h2_norm(so),
                            float(np.linalg.norm(_dc(so), 2)), nan, False)
        return m, resp
    rc = simulate_closed_loop(plant, controller, t=ti, disturbance=imp)
    qc = simulate_closed_loop(plant, controller, t=random.t, disturbance=random)
    resp.update(impulse_closed=rc, random_closed=qc)
    sc = cl.subsystem(dist, tips)
    rms_c = float(np.sqrt(np.mean(qc.tip_norm**2)))
    slack = qc.slack_fraction if plant.pretension is not None else float("nan")
    m = ResponseMetrics(
        ts_o, settling_time(ti, rc.tip_norm), float(ro.tip_norm.max()), float(rc.tip_norm.max()),
        rms_o, rms_c, rms_c / rms_o, float(np.max(np.abs(qc.force))),
        float(np.sqrt(np.mean(qc.force**2))), float(max(0.0, -qc.force.min())), slack,
        _hinf(sc), h2_norm(sc), _hinf(so), h2_norm(so), float(np.linalg.norm(_dc(so), 2)),
        float(np.linalg.norm(_dc(sc), 2)), True)
    return m, resp


# ============================================================================ robustness
@dataclass(frozen=True, eq=False)
class RobustnessResult:
    """One controller evaluated on several operating points (configs, tensions).

    Arrays are indexed like ``labels``.  Margins are of the loop
    ``L = -K G_yu`` (negative-feedback convention of the ``u = K y`` loop) on
    the full-order plant: ``gain_margin_db`` the smallest |gain change| [dB]
    that reaches the -180 deg crossing, ``phase_margin_deg`` the smallest phase
    margin at a unit-gain crossing, ``modulus_margin = 1 / ||S||_inf`` (the
    distance of the Nyquist curve to -1, exact via the H-infinity norm).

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
        return bool(np.all(self.stable))

    def table(self) -> str:
        """Plain-text table of the sweep."""
        head = (f"{'case':>14} {'P [N]':>7} {'stable':>6} {'ts_open':>8} {'ts_cl':>7} "
                f"{'rms':>6} {'GM dB':>7} {'PM deg':>7} {'mod.m':>6} {'P_taut':>7}")
        rows = [head]
        for i, lab in enumerate(self.labels):
            rows.append(f"{lab:>14} {self.tensions_N[i]:7.3f} {bool(self.stable[i])!s:>6} "
                        f"{self.settling_time_open_s[i]:8.3f} {self.settling_time_closed_s[i]:7.3f}"
                        f" {self.rms_ratio[i]:6.3f} {self.gain_margin_db[i]:7.2f} "
                        f"{self.phase_margin_deg[i]:7.1f} {self.modulus_margin[i]:6.3f} "
                        f"{self.min_pretension_taut_N[i]:7.3f}")
        return "\n".join(rows)

    def as_dict(self) -> dict:
        out = {"labels": list(self.labels)}
        for k, v in self.__dict__.items():
            if k != "labels":
                out[k] = [bool(x) if v.dtype == bool else float(x) for x in v]
        return out


def loop_margins(plant: BeamPlant, controller, *, omega=None) -> tuple:
    """``(gain_margin_db, phase_margin_deg, modulus_margin)`` of the full-order loop.

    Gain and phase margins are read from ``L(j w) = -K(j w) G_yu(j w)`` on a
    dense grid (default 6000 log-spaced points in [1e-1, 1e5] rad/s plus the
    plant's natural frequencies) with linear interpolation at the crossings;
    ``inf`` when there is no crossing.  The modulus margin is exact.

    Parameters
    ----------
    plant : BeamPlant
        Its full-order model is used.
    controller : LTISystem, StateSpace or (A, B, C, D)
        ``u = K y``.
    omega : array_like, optional
        Frequency grid [rad/s].

    Returns
    -------
    (float, float, float)
        Gain margin [dB], phase margin [deg], modulus margin ``1 / ||S||_inf`` [-].

    Examples
    --------
    >>> from casbeam import paper_plant, design_controller
    >>> G = paper_plant()                          # config 2 (0.98 N), full order
    >>> prob, res = design_controller(G)           # 2 in-plane modes, Riccati
    >>> gm, pm, mm = loop_margins(G, res.controller)
    >>> bool(gm > 3.0 and pm > 30.0 and 0.0 < mm <= 1.0)
    True
    """
    P = plant.full_order()
    A, B, C, D = P.abcd
    Ak, Bk, Ck, Dk = _abcd(controller)
    w = (np.unique(np.concatenate([np.logspace(-1, 5, 6000), P.omega_full]))
         if omega is None else np.asarray(omega, float))
    g = _freq_eig(A, B[:, -1:], C[-1:], D[-1:, -1:], w)[:, 0, 0]
    k = _freq_eig(Ak, Bk, Ck, Dk, w)[:, 0, 0] if Ak.shape[0] else np.full(w.size, Dk[0, 0])
    L = -k * g
    mag = np.abs(L)
    ph = np.angle(L)
    gm = np.inf
    im = L.imag
    for i in np.flatnonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0):
        f = im[i] / (im[i] - im[i + 1])
        re = L.real[i] + f * (L.real[i + 1] - L.real[i])
        if re < 0:
            gm = min(gm, abs(20 * np.log10(1.0 / abs(re))))
    pm = np.inf
    lm = np.log(mag)
    for i in np.flatnonzero(np.sign(lm[:-1]) * np.sign(lm[1:]) < 0):
        f = lm[i] / (lm[i] - lm[i + 1])
        phi = ph[i] + f * np.angle(np.exp(1j * (ph[i + 1] - ph[i])))
        pm = min(pm, abs(np.degrees(np.angle(np.exp(1j * (phi - np.pi))))))
    cl = closed_loop(plant, controller)
    if not cl.is_stable():
        return gm, pm, 0.0
    A_, B_, C_, D_ = cl.subsystem(["noise"], ["sensor"])
    S = (A_, B_, C_, D_ + 1.0)  # y_meas = y + n: S = 1 + T_{n -> y}
    return float(gm), float(pm), 1.0 / _hinf(S)


def robustness_sweep(controller, *, variant: str = "as_reproduced", rod: str = "table1",
                     configs: Sequence[int] = (1, 2, 3, 6), tensions: Sequence[float] = (),
                     n_elements: int = 10, t_impulse: float = 6.0, random_duration: float = 6.0,
                     dt: float = 1e-3, random_seed: int = 0) -> RobustnessResult:
    """Evaluate one controller across configurations and/or cable tensions.

    Each operating point rebuilds the static shape and the FE model (the
    geometry changes with tension) and runs the impulse and random tests on
    the full-order closed loop (see :func:`paper_design_case`).  Configs 4 and
    5 use the tensions inferred by ``casbeam.paper`` (``INFERRED_TENSIONS``).

    Parameters
    ----------
    controller : LTISystem, StateSpace or (A, B, C, D)
        ``u = K y`` (e.g. ``design_controller(...)[1].controller``).
    variant, rod : str
        As in :func:`casbeam.paper_plant`.
    configs : sequence of int
        Paper configurations 1-6 (their cable tensions).
    tensions : sequence of float
        Extra operating points: config 2's geometry at these tensions [N].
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
    from . import paper as _paper
    from .statespace import paper_plant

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
        G = paper_plant(variant, config=c, rod=rod, tension=p, n_elements=n_elements)
        m, _ = _tests(G, controller, t_impulse=t_impulse, dt_impulse=dt,
                      random_duration=random_duration, random_dt=dt, random_seed=random_seed)
        cl = closed_loop(G, controller)
        gm, pm, mm = loop_margins(G, controller)
        for key, val in (("P", G.pretension), ("stable", m.stable),
                         ("pole", np.max(np.linalg.eigvals(cl.A).real)),
                         ("tso", m.settling_time_open_s), ("tsc", m.settling_time_closed_s),
                         ("rms", m.rms_ratio), ("gm", gm), ("pm", pm), ("mm", mm),
                         ("taut", m.min_pretension_taut_N)):
            cols[key].append(val)
    arr = {k: np.asarray(v, dtype=bool if k == "stable" else float) for k, v in cols.items()}
    return RobustnessResult(tuple(p[0] for p in points), arr["P"], arr["stable"], arr["pole"],
                            arr["tso"], arr["tsc"], arr["rms"], arr["gm"], arr["pm"], arr["mm"],
                            arr["taut"])


@dataclass(frozen=True)
class PretensionResult:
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


def min_pretension_taut(variant: str = "as_reproduced", method: str = "riccati", *,
                        rod: str = "table1", weights=None, n_modes: int = 2,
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
    variant, method, rod, weights, n_modes
        As in :func:`paper_design_case`.
    rms_target : float
        Target RMS ratio closed/open [-].
    require_rms_target : bool
        Also require ``rms_ratio <= rms_target`` for "taut".
    effort_scales : sequence of float
        Multipliers of the control weight ``Wu`` [-] tried at each tension.
    start : float, optional
        First tension tried [N] (default config 2's 0.98 N).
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
    from . import paper as _paper
    from .statespace import paper_plant

    P = _paper.CONFIG_TENSIONS[2] if start is None else _v.positive("start", start)
    p_max = _v.positive("p_max", p_max)
    rtol = _v.positive("rtol", rtol)
    hist = []
    cache = {}

    W0 = paper_weights(variant, rod) if weights is None else weights
    scales = sorted((_v.positive("effort_scales", x) for x in effort_scales), reverse=True)
    if not scales:
        raise ValueError("effort_scales must not be empty")

    def design_at(p):
        G = paper_plant(variant, tension=p, rod=rod, n_elements=n_elements)
        m = None
        for lam in scales:
            W = dataclasses.replace(W0, control_dc=W0.control_dc * lam,
                                    control_hf=W0.control_hf * lam)
            try:
                _, syn = design_controller(G, weights=W, n_modes=n_modes, method=method)
            except CasbeamError:
                continue
            m, _ = _tests(G, syn.controller, t_impulse=1.0, random_duration=random_duration,
                          random_dt=dt, random_seed=random_seed)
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

    lo = 0.0
    while not taut(P):
        lo = P
        P *= 2.0
        if P > p_max:
            return PretensionResult(float("nan"), float("nan"), False, False, tuple(hist))
    hi = P
    while lo > 0 and hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if taut(mid):
            hi = mid
        else:
            lo = mid
    m = cache[hi]
    return PretensionResult(float(hi), float(m.rms_ratio), bool(m.rms_ratio <= rms_target), True,
                            tuple(hist))


@dataclass(frozen=True, eq=False)
class ScheduleResult:
    """Controllers designed at several cable tensions (gain scheduling over tension).

    ``controllers[i]`` is designed and evaluated at ``tensions_N[i]``;
    ``metrics[i]`` is its :class:`ResponseMetrics` on the full-order plant there.
    Between grid points, pick the nearest design (or interpolate the
    measured tension); the sweep shows how far each design holds.

    Examples
    --------
    Get one from :func:`tension_schedule`:

    >>> from casbeam import tension_schedule
    >>> sc = tension_schedule([0.98, 2.0], random_duration=1.0)            # [N]
    >>> len(sc.controllers), sc.metrics[1].stable
    (2, True)
    """

    tensions_N: np.ndarray
    controllers: tuple
    metrics: tuple

    @property
    def all_stable(self) -> bool:
        return all(m.stable for m in self.metrics)

    def nearest(self, tension: float):
        """Controller designed at the tension closest to ``tension`` [N]."""
        i = int(np.argmin(np.abs(self.tensions_N - _v.nonnegative("tension", tension))))
        return self.controllers[i]


def tension_schedule(tensions: Sequence[float], *, variant: str = "as_reproduced",
                     method: str = "riccati", rod: str = "table1", weights=None,
                     n_modes: int = 2, random_duration: float = 6.0, dt: float = 1e-3,
                     random_seed: int = 0, n_elements: int = 10) -> ScheduleResult:
    """Gain-scheduling remedy: one H-infinity design per cable tension [N].

    The multi-model LMI of :mod:`casbeam.hinf` is a state-feedback design and
    does not apply to the single in-line sensor, so when one controller
    cannot hold the tension range (see :func:`robustness_sweep`) the natural
    output-feedback remedy is a schedule of designs over the measured static
    tension (the servo's torque gives it).

    Parameters
    ----------
    tensions : sequence of float
        Static cable tensions [N], >= 0 (config 2's geometry).
    variant, method, rod, weights, n_modes, n_elements
        As in :func:`paper_design_case`.
    random_duration, dt : float
        Random test duration and time step [s].
    random_seed : int

    Returns
    -------
    ScheduleResult

    Examples
    --------
    >>> from casbeam import tension_schedule
    >>> sc = tension_schedule([0.98, 2.0], random_duration=1.0)
    >>> sc.tensions_N.tolist(), len(sc.controllers)            # [N]
    ([0.98, 2.0], 2)
    >>> all(m.stable for m in sc.metrics)
    True
    """
    from .statespace import paper_plant

    Ps = np.array([_v.nonnegative("tension", p) for p in tensions], dtype=float)
    if Ps.size == 0:
        raise ValueError("tensions must not be empty")
    ctrls, mets = [], []
    for p in Ps:
        G = paper_plant(variant, tension=float(p), rod=rod, n_elements=n_elements)
        W = paper_weights(variant, rod) if weights is None else weights
        _, syn = design_controller(G, weights=W, n_modes=n_modes, method=method)
        m, _ = _tests(G, syn.controller, random_duration=random_duration, random_dt=dt,
                      random_seed=random_seed, dt_impulse=dt)
        ctrls.append(syn.controller)
        mets.append(m)
    return ScheduleResult(Ps, tuple(ctrls), tuple(mets))


def _freq_eig(A, B, C, D, w):
    """``C (jw I - A)^-1 B + D`` on a grid via an eigen-decomposition (fast for long grids)."""
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) > 1e10:  # defective / ill-conditioned: fall back to solves
        eye = np.eye(A.shape[0])
        return np.array([C @ np.linalg.solve(1j * wi * eye - A, B) + D for wi in w])
    CV = C @ V
    WB = np.linalg.solve(V, B)
    return np.einsum("pi,wi,im->wpm", CV, 1.0 / (1j * w[:, None] - lam[None, :]), WB) + D


# ============================================================================ plots
# Figures 9-12 of the paper; each takes ax=None (new figure) and returns the axes.
def plot_weights(weights, ax=None, *, plant: BeamPlant | None = None, omega=None):
    """Figure 9: |Wp|, |Wu| (and optionally the plant's |G_yu|) versus frequency.

    Parameters
    ----------
    weights : DesignWeights
    ax : matplotlib Axes, optional
        Created when missing.
    plant : BeamPlant, optional
        Also draw its ``|u -> sensor|`` [sensor units per N].
    omega : array_like, optional
        Frequency grid [rad/s] (default 1 .. 1e4).

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> from casbeam import paper_weights, plot_weights
    >>> ax = plot_weights(paper_weights())
    >>> ax.get_xlabel()
    'frequency [rad/s]'
    """
    ax = _axes(ax, figsize=(6.4, 4.0))
    w = np.logspace(0, 4, 800) if omega is None else np.asarray(omega, float)
    ax.loglog(w, np.abs(weights.frequency_response("perf", w)), label="Wp (performance)")
    ax.loglog(w, np.abs(weights.frequency_response("control", w)), label="Wu (control)")
    if plant is not None:
        A, B, C, D = plant.abcd
        g = _freq_eig(A, B[:, -1:], C[-1:], D[-1:, -1:], w)[:, 0, 0]
        ax.loglog(w, np.abs(g), "k--", lw=0.8, label="plant u -> sensor")
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("magnitude")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_singular_values(case: DesignCaseResult, ax=None, *, omega=None):
    """Figure 10: largest singular value, disturbance -> tip, open and closed loop (full order).

    Parameters
    ----------
    case : DesignCaseResult
        From :func:`paper_design_case`.
    ax : matplotlib Axes, optional
        Created when missing.
    omega : array_like, optional
        Frequency grid [rad/s] (default 1 .. 1e4).

    Returns
    -------
    matplotlib Axes
        Singular values in m/N.

    Examples
    --------
    >>> from casbeam import paper_design_case
    >>> case = paper_design_case(method="riccati", t_impulse=1.0, random_duration=1.0)
    >>> ax = plot_singular_values(case)
    >>> ax.get_ylabel()
    'max singular value [m/N]'
    """
    ax = _axes(ax, figsize=(6.4, 4.0))
    w = np.logspace(0, 4, 1500) if omega is None else np.asarray(omega, float)
    plant = case.problem.plant
    for K, lab, sty in ((None, "open loop", "-"), (case.controller, "closed loop", "-")):
        cl = closed_loop(plant, K)
        dist = list(cl.input_names[:plant.n_disturbances])
        tips = [o for o in _TIP if o in cl.output_names]
        H = _freq_eig(*cl.subsystem(dist, tips), w)
        sv = np.linalg.svd(H, compute_uv=False)[:, 0]
        ax.loglog(w, sv, sty, label=lab)
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("max singular value [m/N]")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return ax


def _plot_responses(case, ax, keys, component, **line_kw):
    ax = _axes(ax, figsize=(6.4, 4.0))
    for key, lab, col in ((keys[0], "open loop", "0.6"), (keys[1], "closed loop", "k")):
        r = case.responses.get(key)
        if r is None:
            continue
        y = r.tip_norm if component == "norm" else r.tip[:, "xyz".index(component)]
        ax.plot(r.t, y * 1e3, color=col, label=lab, **line_kw)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"tip displacement {component} [mm]")
    ax.legend()
    return ax


def plot_impulse(case: DesignCaseResult, ax=None, *, component: str = "norm"):
    """Figure 11: tip impulse response, open vs closed loop (``component`` x, y, z or norm).

    Parameters
    ----------
    case : DesignCaseResult
        From :func:`paper_design_case`.
    ax : matplotlib Axes, optional
        Created when missing.
    component : {"norm", "x", "y", "z"}

    Returns
    -------
    matplotlib Axes
        Time [s] against tip displacement [mm].

    Examples
    --------
    >>> from casbeam import paper_design_case
    >>> case = paper_design_case(method="riccati", t_impulse=1.0, random_duration=1.0)
    >>> ax = plot_impulse(case, component="y")
    >>> ax.get_ylabel()
    'tip displacement y [mm]'
    """
    return _plot_responses(case, ax, ("impulse_open", "impulse_closed"), component)


def plot_random(case: DesignCaseResult, ax=None, *, component: str = "norm"):
    """Figure 12: tip response to the random X/Y forces, open (grey) vs closed loop (black).

    Parameters
    ----------
    case : DesignCaseResult
        From :func:`paper_design_case`.
    ax : matplotlib Axes, optional
        Created when missing.
    component : {"norm", "x", "y", "z"}

    Returns
    -------
    matplotlib Axes
        Time [s] against tip displacement [mm].

    Examples
    --------
    >>> from casbeam import paper_design_case
    >>> case = paper_design_case(method="riccati", t_impulse=1.0, random_duration=1.0)
    >>> ax = plot_random(case)
    >>> len(ax.lines)                              # open and closed loop
    2
    """
    return _plot_responses(case, ax, ("random_open", "random_closed"), component, lw=0.8)


def plot_robustness(result: RobustnessResult, ax=None):
    """Settling time and RMS ratio across the sweep (one controller).

    Parameters
    ----------
    result : RobustnessResult
    ax : matplotlib Axes, optional
        Created when missing.

    Returns
    -------
    matplotlib Axes
        Closed-loop settling time [s] and RMS ratio [-] per operating point.

    Examples
    --------
    >>> from casbeam import paper_plant, design_controller
    >>> G = paper_plant()                          # config 2 (0.98 N), full order
    >>> prob, res = design_controller(G)           # 2 in-plane modes, Riccati
    >>> from casbeam import robustness_sweep
    >>> rs = robustness_sweep(res.controller, configs=(2, 3), t_impulse=1.0,
    ...                       random_duration=1.0)
    >>> ax = plot_robustness(rs)
    >>> [t.get_text() for t in ax.get_xticklabels()]
    ['config 2', 'config 3']
    """
    ax = _axes(ax, figsize=(6.4, 4.0))
    x = np.arange(len(result.labels))
    ax.plot(x, result.settling_time_closed_s, "o-", label="settling closed [s]")
    ax.plot(x, result.rms_ratio, "s-", label="RMS ratio")
    ax.set_xticks(x, result.labels, rotation=30)
    ax.legend()
    ax.grid(True, alpha=0.3)
    return ax
