"""Closed-loop time simulation of the guyed rod.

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

Sign conventions follow :mod:`casbeam.control.plant`: the controller is ``u = K y``
(positive feedback convention of :func:`casbeam.hinfsyn`) with ``y`` the sensor
signal; ``f_a`` > 0 increases the cable tension.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from .. import _threads
from .. import _validate as _v
from .._display import SummaryMixin
from ..errors import CasbeamError
from ._linalg import _abcd, _poles, _reachable, _uniform_time
from ._nonlinear import _simulate_nonlinear, _simulate_switching
from .disturbances import Disturbance
from .plant import BeamPlant

__all__ = [
    "ClosedLoop",
    "SimulationResult",
    "TimeResponse",
    "closed_loop",
    "simulate_closed_loop",
    "simulate_linear",
]


_TIP = ("tip_x", "tip_y", "tip_z")


@dataclass(frozen=True, eq=False, repr=False)
class ClosedLoop(SummaryMixin):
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
        return bool(np.max(_poles(self.A, self.B).real) < 0.0)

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

    def _summary(self):
        return [("states", self.A.shape[0]), ("plant states", self.n_plant),
                ("controller states", self.A.shape[0] - self.n_plant),
                ("stable", self.is_stable()), ("inputs", self.input_names)]


@_threads.limited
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


@dataclass(frozen=True, eq=False, repr=False)
class TimeResponse(SummaryMixin):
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

    def _summary(self):
        return [("samples", self.t.size), ("t_end [s]", float(self.t[-1])),
                ("outputs", self.y.shape[1]), ("states", self.x.shape[1])]


@_threads.limited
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
    ``x_{k+1} = Ad x_k + Bd u_k`` is then exact for piecewise-constant input (evaluated by
    blocks of 16 samples, see ``_zoh_states``).  States that
    neither a nonzero input column nor ``x0`` reaches through the nonzero pattern of ``A``
    are not stepped: they stay exactly zero (``x`` holds zeros there, as the full recursion
    would).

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
    Y, X = _zoh_response(A, B, C, D, t, U, x, states=True)
    return TimeResponse(t, Y, X)


def _zoh_response(A, B, C, D, t, U, x, *, states: bool):
    """``(Y, X)`` of :func:`simulate_linear` from checked arrays (``X`` None unless
    ``states``: :func:`simulate_closed_loop` reads the outputs only)."""
    N, n = t.size, A.shape[0]
    m = B.shape[1]
    dt = t[1] - t[0] if N > 1 else 0.0
    # only the states the input or x0 reach are stepped: the others stay exactly zero (the
    # out-of-plane half of a planar rod's full-order loop), and the recursion's cost is
    # quadratic in the states
    live = _reachable(A, np.column_stack([B[:, np.any(U != 0, axis=0)], x]))
    r = int(live.sum())
    big = np.zeros((r + m, r + m))
    big[:r, :r] = A[np.ix_(live, live)]
    big[:r, r:] = B[live]
    Phi = sla.expm(big * dt)
    Ad, Bd = Phi[:r, :r], Phi[:r, r:]
    with np.errstate(over="ignore", invalid="ignore"):  # checked just below
        Xr = _zoh_states(Ad, Bd, x[live], U)
        Y = Xr @ C[:, live].T + U @ D.T
    if not np.all(np.isfinite(Y)):
        raise CasbeamError("linear simulation overflowed (unstable system or huge dt); "
                           "check the closed-loop poles")
    X = None
    if states:
        X = Xr if r == n else np.zeros((N, n))
        if r < n:
            X[:, live] = Xr
    return Y, X


#: samples per block of :func:`_zoh_states` (16: about the fastest on the paper's 67-state
#: loops, 3x faster than one matrix-vector product per sample; 64 is slower again)
_BLOCK = 16


def _zoh_states(Ad, Bd, x0, U) -> np.ndarray:
    """The states ``x_0 .. x_{N-1}`` (rows) of ``x_{k+1} = Ad x_k + Bd u_k``.

    By blocks of ``L = _BLOCK`` samples: inside a block,
    ``x_{k+j} = Ad^j x_k + sum_{i<j} Ad^(j-1-i) Bd u_{k+i}``, the free part one product with
    ``[Ad^1 .. Ad^L]`` and the forced part one product of the block's inputs with the
    (block Toeplitz) impulse responses ``Ad^l Bd``, all blocks at once; only the block starts
    are a sequential recursion.  The same sums as one matrix-vector product per sample,
    grouped differently (they agree to rounding, ~1e-14 relative on the paper's loops), in a
    few large products instead of ``N`` small ones, whose call overhead dominated.  Falls
    back to the per-sample recursion when the powers or the Toeplitz matrix would be large
    (many states or inputs).
    """
    N, n = U.shape[0], Ad.shape[0]
    on = np.any(U != 0, axis=0)           # inputs that are zero throughout add nothing
    U, Bd = U[:, on], Bd[:, on]
    m = U.shape[1]
    L = min(_BLOCK, max(N - 1, 1))
    X = np.empty((N, n))
    X[0] = x0
    if N == 1:
        return X
    if L * n * n > 2e6 or L * L * m * n > 2e6 or L * m > n:
        BU = U @ Bd.T                     # per sample: the sequential recursion
        AdT = Ad.T
        for k in range(N - 1):
            X[k + 1] = X[k] @ AdT + BU[k]
        return X
    M = Ad.T                              # row form: x_{k+1}^T = x_k^T M + u_k^T Bd^T
    Mp = np.empty((L, n, n))              # M^1 .. M^L
    Mp[0] = M
    for j in range(1, L):
        Mp[j] = Mp[j - 1] @ M
    steps = N - 1
    nb = -(-steps // L)
    if m:
        H = np.empty((L, m, n))           # Bd^T M^l, l = 0 .. L-1
        H[0] = Bd.T
        H[1:] = Bd.T @ Mp[:-1]
        T = np.zeros((L, m, L, n))        # input i of a block -> state j + 1 >= i + 1
        for i in range(L):
            T[i, :, i:, :] = H[:L - i].transpose(1, 0, 2)
        Up = np.zeros((nb * L, m))
        Up[:steps] = U[:steps]
        F = (Up.reshape(nb, L * m) @ T.reshape(L * m, L * n)).reshape(nb, L, n)
    else:
        F = np.zeros((nb, L, n))
    starts = np.empty((nb, n))
    x, ML = X[0], Mp[-1]
    for b in range(nb):
        starts[b] = x
        x = x @ ML + F[b, -1]
    free = starts @ Mp.transpose(1, 0, 2).reshape(n, L * n)
    X[1:] = (free.reshape(nb, L, n) + F).reshape(nb * L, n)[:steps]
    return X


@dataclass(frozen=True, eq=False, repr=False)
class SimulationResult(SummaryMixin):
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
        """Fraction of the samples with the cable slack (requested tension < 0)."""
        return float(np.mean(self.slack))

    def _summary(self):
        tn = self.tip_norm
        return [("t_end [s]", float(self.t[-1])), ("samples", self.t.size),
                ("peak tip [m]", float(tn.max())),
                ("RMS tip [m]", float(np.sqrt(np.mean(tn**2)))),
                ("peak |f_a| [N]", float(np.abs(self.force).max())),
                ("slack fraction", self.slack_fraction), ("nonlinear", self.nonlinear)]


@_threads.limited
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
    A 1 N s tip impulse; the paper's tuned controller damps the tip motion within 1.5 s
    (it needs more cable force than the 0.98 N pretension gives: the design warns so):

    >>> import numpy as np, warnings
    >>> from casbeam import (paper_plant, paper_weights, design_controller,
    ...                      simulate_closed_loop, impulse_disturbance)
    >>> G = paper_plant()
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")
    ...     prob, res = design_controller(G, weights=paper_weights())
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
    impulse = {}
    if not isinstance(disturbance, Disturbance):
        raise TypeError(f"disturbance must be a Disturbance, got {type(disturbance).__name__}")
    if disturbance.kind == "impulse":
        if disturbance.direction not in dist_names:
            raise ValueError(f"impulse direction {disturbance.direction!r} is not a disturbance "
                             f"input of this plant ({dist_names})")
        j = dist_names.index(disturbance.direction)
        x0 = cl.B[:, j] * disturbance.magnitude
        impulse = {"impulse_N_s": float(disturbance.magnitude),
                   "impulse_direction": disturbance.direction}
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
        Y = _zoh_response(cl.A, cl.B, cl.C, cl.D, t, U, x0, states=False)[0]
        stats = {"method": "zoh-expm"}
    stats.update(impulse)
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

