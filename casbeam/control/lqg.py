"""The achievable-performance yardstick: the full-order LQG (H2-optimal) controller.

For the random tip forces of the package's random test (the disturbance model of
:func:`casbeam.control.verification.verify_controller`: independent forces along every
disturbance input with the spectrum of a 4th-order Butterworth low-pass applied forwards and
backwards), the same actuator and the same sensor, the controller minimising

    J = E |z|^2 + rho E (g u)^2,        z = the tip displacements [m],

(``g`` the actuator gain, so ``g u`` is the commanded cable force [N]) with measurement noise
of intensity ``V`` on the sensor is the LQG controller: a Kalman filter of the plant and the
disturbance filter, and the LQR state feedback of the same augmented model.  Sweeping the
weight ``rho`` traces the best tip RMS any linear controller reaches for a given actuator force
RMS (Lagrange duality of the convex H2 problem); :func:`lqg_yardstick` finds ``rho`` by a
root-find on ``log rho`` so that the closed-loop actuator-force RMS equals a requested value,
and :func:`lqg_efficiency` compares any controller with it at its own force RMS.

Both RMS values are measured exactly as the gate measures them (disturbance only, no sensor
noise, full-order plant), so ratios are comparable.  The sensor noise ``V`` sets how close
the yardstick comes to the noise-free optimum, and that optimum has no finite floor (a perfect
sensor allows an arbitrarily fast estimator).  By default it is relative to the plant
(:data:`SENSOR_NOISE_RATIO`: a 60 dB sensor, noise RMS over the disturbance band 1e-3 of the
open-loop sensor RMS): a fixed absolute intensity dominated the sensor signal of stiff rods and
gave efficiencies of 0.1-0.5, i.e. an LQG worse than the designs it is meant to bound.
Modal blocks that no input drives or no output sees are dropped before the Riccati equations
(they change no closed-loop transfer); on the FE plants they made the Hamiltonian ill-posed.  With an actuator lag the command ``u`` (not the lagged force) is
penalised, which makes the yardstick slightly conservative there.

The Riccati equations are solved by :func:`scipy.linalg.solve_continuous_are` (QZ with
balancing) on the plant in its real modal (block-diagonal) coordinates, each state scaled to
unit norm of its input column, which keeps the ~140-state FE problems well conditioned; the
residuals are checked.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .. import _threads
from .. import _validate as _v
from .._display import SummaryMixin
from ..errors import CasbeamError, DesignWarning
from ..lti import LTISystem
from .plant import BeamPlant
from .simulation import _TIP, closed_loop
from .verification import _controller, _disturbance_filter, _random_rms, _stationary_cov

__all__ = ["SENSOR_NOISE", "SENSOR_NOISE_RATIO", "LQGController", "LQGYardstick", "lqg_controller",
           "lqg_efficiency", "lqg_yardstick"]

#: A displacement sensor's noise intensity [m^2 s] (two-sided spectral density; white noise of
#: this intensity sampled at ``dt`` has RMS ``sqrt(V / dt)``: 0.03 mm at 1 kHz).  No longer the
#: default: an absolute level dominates on stiff rods (open-loop sensor RMS ~1 mm, designs at
#: RMS ratio 0.01), where the noise-limited LQG came out 2-10x *worse* than the H-infinity
#: designs it is meant to bound.  Pass it as ``sensor_noise=SENSOR_NOISE`` for that sensor.
SENSOR_NOISE = 1e-12

#: Default sensor noise relative to the plant (``sensor_noise=None``): the noise RMS over the
#: disturbance band ``B`` (the ``bandwidth``, 50 Hz for white forces) is this fraction of the
#: open-loop sensor RMS under the random load, ``V = (ratio * sigma_y)^2 / (2 B)`` (a 60 dB
#: sensor).  Measured on the stiff rods of ``benchmarks/bench_control_any_rod.py`` (rods 1,
#: 8, 11, 13, 15: design RMS ratios 0.01-0.44) the yardstick then lies below every
#: design (efficiency 1.14-1.93); 1e-4 and below make the Kalman Riccati equation of some
#: FE plants unsolvable in double precision.
SENSOR_NOISE_RATIO = 1e-3


@dataclass(frozen=True, eq=False, repr=False)
class LQGController(SummaryMixin):
    """One LQG controller of a plant and the random-force model, for a given weight.

    Attributes
    ----------
    controller : LTISystem
        ``u = K y`` (casbeam's positive-feedback convention): sensor signal -> command [N].
        States: the estimate of the plant states then of the disturbance-filter states.
    weight : float
        Control weight ``rho`` [m^2 / N^2].
    sensor_noise : float
        Measurement-noise intensity ``V`` [sensor unit^2 s].
    bandwidth : float or None
        Cut-off of the disturbance model [Hz] (None: white forces).
    feedback_gain : ndarray (1, n)
        LQR gain ``F``, ``u = -F x_hat``, in the augmented coordinates ``[x; x_filter]``.
    estimator_gain : ndarray (n, 1)
        Kalman gain ``L``.
    control_riccati, filter_riccati : ndarray (n, n)
        Stabilising solutions ``X`` (LQR) and ``Y`` (Kalman error covariance).
    tip_variance, force_variance : float
        ``E |z|^2`` [m^2] and ``E (g u)^2`` [N^2] of the LQG loop including the sensor noise
        (the H2 quantities; the gate's numbers exclude the noise).

    Examples
    --------
    Get one from :func:`lqg_controller`:

    >>> from casbeam.control.plant import plant_from_arrays
    >>> G = plant_from_arrays([[1.0]], [[100.0]], [[1.0]], [1.0], [[1.0]],
    ...                       output_names=["tip_y"], disturbance_names=["y"])
    >>> c = lqg_controller(G, weight=1e-4, bandwidth=None, sensor_noise=1e-6)
    >>> c.controller.nstates, c.feedback_gain.shape
    (2, (1, 2))
    """

    controller: LTISystem
    weight: float
    sensor_noise: float
    bandwidth: float | None
    feedback_gain: np.ndarray
    estimator_gain: np.ndarray
    control_riccati: np.ndarray
    filter_riccati: np.ndarray
    tip_variance: float
    force_variance: float

    def _summary(self):
        return [("weight", self.weight), ("controller states", self.controller.nstates),
                ("tip RMS [m]", math.sqrt(self.tip_variance)),
                ("force RMS [N]", math.sqrt(self.force_variance))]


@dataclass(frozen=True, eq=False, repr=False)
class LQGYardstick(SummaryMixin):
    """The full-order LQG controller at a given actuator-force RMS (:func:`lqg_yardstick`).

    Attributes
    ----------
    controller : LTISystem
        ``u = K y`` (casbeam's convention).
    rms_ratio : float
        Closed/open RMS of the tip displacement norm under the random load (the gate's
        definition: full order, no sensor noise).
    actuator_rms : float
        Closed-loop RMS of the actuator force ``f_a`` under that load [N].
    target_actuator_rms : float
        The requested value [N].
    weight : float
        Control weight ``rho`` found [m^2 / N^2].
    rms_open_m, rms_closed_m : float
        Tip RMS open and closed loop [m].
    converged : bool
        ``actuator_rms`` matches the target to ``rtol``; False when the target is beyond the
        force the cheapest-control end of the weight range uses (then the LQG at that end is
        returned and a :class:`casbeam.errors.DesignWarning` says so).
    evaluations : int
        LQG designs tried.
    lqg : LQGController
        Gains, Riccati solutions and H2 variances.

    Examples
    --------
    Get one from :func:`lqg_yardstick`; ``efficiency(ratio)`` divides another controller's RMS
    ratio by the yardstick's:

    >>> from casbeam.control.plant import plant_from_arrays
    >>> G = plant_from_arrays([[1.0]], [[100.0]], [[1.0]], [1.0], [[1.0]],
    ...                       output_names=["tip_y"], disturbance_names=["y"])
    >>> y = lqg_yardstick(G, actuator_rms=0.5)
    >>> round(y.actuator_rms, 6), bool(y.rms_ratio < 1.0), round(y.efficiency(y.rms_ratio), 6)
    (0.5, True, 1.0)
    """

    controller: LTISystem
    rms_ratio: float
    actuator_rms: float
    target_actuator_rms: float
    weight: float
    rms_open_m: float
    rms_closed_m: float
    converged: bool
    evaluations: int
    lqg: LQGController

    def efficiency(self, rms_ratio: float) -> float:
        """``rms_ratio / self.rms_ratio``: how far a controller of that RMS ratio is from the
        LQG optimum at the same force (1 = optimal)."""
        return float(_v.positive("rms_ratio", rms_ratio) / self.rms_ratio)

    def _summary(self):
        return [("RMS ratio", self.rms_ratio), ("actuator RMS [N]", self.actuator_rms),
                ("target [N]", self.target_actuator_rms), ("weight", self.weight),
                ("converged", self.converged), ("controller states", self.controller.nstates)]


# ------------------------------------------------------------------------- the LQG problem
class _Problem:
    """The augmented model ``[x; x_filter]`` in scaled modal coordinates, and the Kalman
    filter (independent of the control weight), built once per plant."""

    def __init__(self, plant: BeamPlant, sensor_noise: float, bandwidth, force_rms: float):
        P = plant.full_order()
        self.P = P
        A, B, C, D = P.abcd
        nw = P.n_disturbances
        tips = [P.output_index(o) for o in _TIP if o in P.output_names]
        if not tips:
            raise ValueError(f"the plant has no tip displacement output ({', '.join(_TIP)}); "
                             f"its outputs are {P.output_names}")
        Bw, Bu = B[:, :nw], B[:, nw:]
        Cz, Cy = C[tips], C[-1:]
        Dzw, Dzu, Dyw, Dyu = D[tips, :nw], D[tips, nw:], D[-1:, :nw], D[-1:, nw:]
        if np.any(Dyw != 0.0) or np.any(Dzw != 0.0):
            raise ValueError("the plant has a direct feedthrough from the disturbances; the "
                             "LQG yardstick needs a strictly proper disturbance path")
        filt = _disturbance_filter(nw, bandwidth, force_rms)
        if filt is None:
            Aa, Ga = A, Bw * force_rms
            Bua, Cza, Cya = Bu, Cz, Cy
        else:
            Af, Bf, Cf = filt
            n, nf = A.shape[0], Af.shape[0]
            Aa = np.block([[A, Bw @ Cf], [np.zeros((nf, n)), Af]])
            Ga = np.vstack([np.zeros((n, Bf.shape[1])), Bf])
            Bua = np.vstack([Bu, np.zeros((nf, 1))])
            Cza = np.hstack([Cz, np.zeros((Cz.shape[0], nf))])
            Cya = np.hstack([Cy, np.zeros((1, nf))])
        # plant states in scaled real modal coordinates x = T xi (block-diagonal A); the
        # disturbance-filter states (repeated poles, a Jordan chain) are kept as they are.
        # Modal blocks that no input drives or no output sees (e.g. the out-of-plane modes
        # of an in-plane cable and sensor, coupled at 1e-11) change no closed-loop transfer:
        # they are dropped exactly; kept, their Hamiltonian eigenvalues sit on the lightly
        # damped open-loop poles and the Riccati solvers fail at small sensor noise.
        Tp, blocks = _modal_basis(A, with_blocks=True)
        keep = _coupled_blocks(np.linalg.solve(Tp, B), C[tips + [C.shape[0] - 1]] @ Tp,
                               blocks)
        nf = Aa.shape[0] - A.shape[0]
        T = sla.block_diag(Tp[:, keep], np.eye(nf))
        Ti = sla.block_diag(np.linalg.inv(Tp)[keep], np.eye(nf))
        self.n_dropped = A.shape[0] - keep.size
        self.T, self.Ti = T, Ti
        self.A = Ti @ Aa @ T
        self.G = Ti @ Ga
        self.Bu = Ti @ Bua
        self.Cz, self.Cy = Cza @ T, Cya @ T
        self.Dzu, self.Dyu = Dzu, Dyu
        self.g = P.actuator.gain
        self.V = sensor_noise
        Y = _care(self.A.T, self.Cy.T, self.G @ self.G.T, np.array([[sensor_noise]]), None,
                  "Kalman filter")
        self.Y = Y
        self.L = Y @ self.Cy.T / sensor_noise

    def design(self, rho: float, X0=None):
        A, Bu, Cz = self.A, self.Bu, self.Cz
        R = np.array([[rho * self.g**2]]) + self.Dzu.T @ self.Dzu
        X = _care(A, Bu, Cz.T @ Cz, R, Cz.T @ self.Dzu, "LQR", X0)
        F = np.linalg.solve(R, Bu.T @ X + self.Dzu.T @ Cz)
        L = self.L
        Ak = A - Bu @ F - L @ (self.Cy - self.Dyu @ F)
        return X, F, (Ak, L, -F, np.zeros((1, 1)))

    def variances(self, X, F) -> tuple:
        """H2 variances of the LQG loop with the sensor noise (separation principle)."""
        Acl = self.A - self.Bu @ F
        Lv = self.L * math.sqrt(self.V)                   # innovations of intensity V
        S = sla.solve_continuous_lyapunov(Acl, -Lv @ Lv.T)
        Cz = self.Cz - self.Dzu @ F
        tip = float(np.trace(self.Cz @ self.Y @ self.Cz.T) + np.trace(Cz @ S @ Cz.T))
        force = float(self.g**2 * (F @ S @ F.T)[0, 0])
        return tip, force


def _modal_basis(A, with_blocks: bool = False):
    """Real block-diagonalising basis of ``A`` (eigenvectors, complex pairs split into real
    and imaginary parts), columns scaled to unit norm; identity if ``A`` is defective.

    With ``with_blocks``, also the list of index arrays of the diagonal blocks (1 or 2
    columns each; one block of everything for the identity).  A pair whose imaginary parts
    are at rounding level (a double real pole split by rounding) is kept as a pair: two
    copies of the real part would make the basis singular."""
    n = A.shape[0]
    eye = (np.eye(n), [np.arange(n)]) if with_blocks else np.eye(n)
    lam, V = np.linalg.eig(A)
    if not np.all(np.isfinite(V)) or np.linalg.cond(V) > 1e10:
        return eye
    cols, blocks = [], []
    done = np.zeros(lam.size, bool)
    for i in np.argsort(-np.abs(lam), kind="stable"):
        if done[i]:
            continue
        done[i] = True
        v = V[:, i]
        j = np.zeros(0, int)
        if lam[i].imag != 0.0:
            j = np.flatnonzero(~done & np.isclose(lam, lam[i].conj(), rtol=1e-10, atol=0))
        if j.size:
            done[j[0]] = True
            blocks.append(np.arange(len(cols), len(cols) + 2))
            cols += [v.real, v.imag]
        else:
            blocks.append(np.arange(len(cols), len(cols) + 1))
            cols.append(v.real)
    T = np.column_stack(cols)
    T /= np.linalg.norm(T, axis=0)
    if np.linalg.cond(T) > 1e10:
        return eye
    return (T, blocks) if with_blocks else T


def _coupled_blocks(Bm, Cm, blocks, tol: float = 1e-9) -> np.ndarray:
    """Indices of the modal states in blocks with an input row above ``tol`` times the
    largest and an output column above ``tol`` times the largest (the others are decoupled
    from every input or every output)."""
    bmax = max(float(np.abs(Bm).max(initial=0.0)), 1e-300)
    cmax = max(float(np.abs(Cm).max(initial=0.0)), 1e-300)
    keep = [b for b in blocks
            if np.abs(Bm[b]).max(initial=0.0) > tol * bmax
            and np.abs(Cm[:, b]).max(initial=0.0) > tol * cmax]
    return np.concatenate(keep) if keep else np.zeros(0, int)


def _care(A, B, Q, R, S, what: str, X0=None) -> np.ndarray:
    """Stabilising solution of ``A'X + XA - (XB + S) R^-1 (B'X + S') + Q = 0``: scipy's QZ
    solver (or the warm start ``X0``, a stabilising solution for nearby data), refined by
    Newton-Kleinman steps (one Lyapunov equation each) until the relative residual is below
    1e-10; the FE plants' poles span 1e1-1e7 1/s and the QZ result alone can be off by 1e-3."""
    Sm = np.zeros(B.shape) if S is None else S

    def gain(X):
        return np.linalg.solve(R, B.T @ X + Sm.T)

    def residual(X):
        F = gain(X)
        res = A.T @ X + X @ A - F.T @ R @ F + Q
        return np.linalg.norm(res, 1) / max(np.linalg.norm(Q, 1), np.linalg.norm(A.T @ X, 1),
                                            1e-300)

    if X0 is None:
        try:
            X = sla.solve_continuous_are(A, B, Q, R, s=S)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise CasbeamError(f"the {what} Riccati equation has no stabilising solution "
                               f"({exc}); the plant must be stabilisable from the actuator "
                               "and detectable from the sensor") from None
    else:
        X = X0
    X = 0.5 * (X + X.T)
    r = residual(X)
    for _ in range(8):
        if r < 1e-10:
            break
        F = gain(X)
        Ak = A - B @ F
        if np.max(np.linalg.eigvals(Ak).real) >= 0.0:
            break
        Xn = sla.solve_continuous_lyapunov(Ak.T, -(Q + F.T @ R @ F - Sm @ F - F.T @ Sm.T))
        Xn = 0.5 * (Xn + Xn.T)
        rn = residual(Xn)
        if not rn < r:
            break
        X, r = Xn, rn
    if not np.all(np.isfinite(X)) or r > 1e-7:
        raise CasbeamError(f"the {what} Riccati solution is inaccurate (relative residual "
                           f"{r:.2e}); check the plant's scaling")
    return X


def _controller_lti(prob: _Problem, K) -> LTISystem:
    """The controller in the original augmented coordinates ``x_hat = T xi_hat``, or in the
    scaled modal coordinates of the kept states when decoupled modes were dropped."""
    Ak, Bk, Ck, Dk = K
    if prob.n_dropped:
        return LTISystem(Ak, Bk, Ck, Dk, input_names=("sensor",), output_names=("u",))
    T, Ti = prob.T, prob.Ti
    return LTISystem(T @ Ak @ Ti, T @ Bk, Ck @ Ti, Dk, input_names=("sensor",),
                     output_names=("u",))


def _check(plant, sensor_noise, bandwidth, force_rms):
    if not isinstance(plant, BeamPlant):
        raise TypeError(f"plant must be a BeamPlant, got {type(plant).__name__}")
    bw = None if bandwidth is None else _v.positive("bandwidth", bandwidth)
    frms = _v.positive("force_rms", force_rms)
    if sensor_noise is None:
        V = _relative_noise(plant.full_order(), bw, frms)
    else:
        V = _v.positive("sensor_noise", sensor_noise)
    return V, bw, frms


def _relative_noise(P, bw, frms) -> float:
    """``(SENSOR_NOISE_RATIO * sigma_y)^2 / (2 B)``: the default sensor-noise intensity."""
    A, B, C, D = P.abcd
    nw = P.n_disturbances
    filt = _disturbance_filter(nw, bw, frms)
    var = float(_stationary_cov(A, B[:, :nw], C[-1:], D[-1:, :nw], filt, frms)[0, 0])
    if not (math.isfinite(var) and var > 0.0):
        raise ValueError("the open-loop sensor signal has no finite positive RMS under the "
                         "random load; pass sensor_noise explicitly")
    band = 50.0 if bw is None else bw
    return (SENSOR_NOISE_RATIO**2) * var / (2.0 * band)


@_threads.limited
def lqg_controller(plant: BeamPlant, *, weight: float, sensor_noise: float | None = None,
                   bandwidth: float | None = 50.0, force_rms: float = 1.0) -> LQGController:
    """Full-order LQG controller minimising ``E|z|^2 + weight E(g u)^2`` for the random load.

    Parameters
    ----------
    plant : BeamPlant
        Its full-order model is used (actuator, sensor and tip outputs as given).
    weight : float
        Control weight ``rho`` [m^2 / N^2], > 0.
    sensor_noise : float or None
        Sensor-noise intensity ``V`` [sensor unit^2 s], > 0; None: relative to the plant,
        :data:`SENSOR_NOISE_RATIO` of the open-loop sensor RMS over the disturbance band.
    bandwidth : float or None
        Cut-off of the random tip forces [Hz]; None: white forces of intensity
        ``force_rms**2`` [N^2 s] (textbook checks).
    force_rms : float
        RMS of each random tip force [N].

    Returns
    -------
    LQGController

    Examples
    --------
    >>> from casbeam.control.plant import plant_from_arrays
    >>> G = plant_from_arrays([[1.0]], [[100.0]], [[1.0]], [1.0], [[1.0]],
    ...                       output_names=["tip_y"], disturbance_names=["y"])
    >>> c = lqg_controller(G, weight=1e-4)          # 50 Hz band-limited 1 N RMS force
    >>> c.controller.nstates                         # 2 plant + 8 filter states
    10
    """
    V, bw, frms = _check(plant, sensor_noise, bandwidth, force_rms)
    rho = _v.positive("weight", weight)
    prob = _Problem(plant, V, bw, frms)
    return _lqg(prob, rho, bw)


def _lqg(prob: _Problem, rho: float, bw) -> LQGController:
    X, F, K = prob.design(rho)
    tip, force = prob.variances(X, F)
    T, Ti = prob.T, prob.Ti
    return LQGController(_controller_lti(prob, K), float(rho), float(prob.V), bw, F @ Ti,
                         T @ prob.L, Ti.T @ X @ Ti, T @ prob.Y @ T.T, tip, force)


@_threads.limited
def lqg_yardstick(plant: BeamPlant, *, actuator_rms: float, sensor_noise: float | None = None,
                  bandwidth: float | None = 50.0, force_rms: float = 1.0, rtol: float = 1e-6,
                  weight_bounds: tuple | None = None) -> LQGYardstick:
    """The LQG controller whose closed-loop actuator-force RMS equals ``actuator_rms``.

    The weight ``rho`` is bracketed by decade steps from the natural scale
    ``rho0 = (rms_open / force_rms)^2`` (the force RMS falls as ``rho`` grows; near the
    cheap-control end, where the sensor noise limits the Kalman filter, it levels off and
    may even turn, so the largest ``rho`` meeting the target is taken), then found by Brent's
    method on ``log rho``.  Each step is one LQR Riccati equation (the Kalman filter does not
    depend on ``rho``) and one Lyapunov equation of the closed loop.

    Parameters
    ----------
    plant : BeamPlant
        Its full-order model is used.
    actuator_rms : float
        Target RMS of the cable actuator force under the random load [N], > 0.
    sensor_noise, bandwidth, force_rms
        As in :func:`lqg_controller`.
    rtol : float
        Relative tolerance on the actuator RMS.
    weight_bounds : (float, float), optional
        Smallest and largest ``rho`` tried [m^2 / N^2]; default ``(1e-10, 1e6) rho0``.

    Returns
    -------
    LQGYardstick

    Warns
    -----
    DesignWarning
        When ``actuator_rms`` is more than any LQG of the weight range uses (the result is
        the one with the most force, ``converged=False``).

    Examples
    --------
    >>> from casbeam.control.plant import plant_from_arrays
    >>> G = plant_from_arrays([[1.0]], [[100.0]], [[1.0]], [1.0], [[1.0]],
    ...                       output_names=["tip_y"], disturbance_names=["y"])
    >>> y = lqg_yardstick(G, actuator_rms=0.9)      # 0.9 N against a 1 N RMS disturbance
    >>> round(y.actuator_rms, 6), bool(0.0 < y.rms_ratio < 0.5)
    (0.9, True)
    """
    V, bw, frms = _check(plant, sensor_noise, bandwidth, force_rms)
    target = _v.positive("actuator_rms", actuator_rms)
    rtol = _v.real_scalar("rtol", rtol, low=0.0, high=0.1, low_open=True)
    prob = _Problem(plant, V, bw, frms)
    P = prob.P
    filt = _disturbance_filter(P.n_disturbances, bw, frms)
    rms_open = _random_rms(closed_loop(P, None), filt, frms)[0]
    rho0 = (rms_open / frms) ** 2
    if weight_bounds is None:
        lo, hi = 1e-10 * rho0, 1e6 * rho0
    else:
        if len(weight_bounds) != 2:
            raise ValueError(f"weight_bounds must be (low, high), got {weight_bounds!r}")
        lo = _v.positive("weight_bounds[0]", weight_bounds[0])
        hi = _v.positive("weight_bounds[1]", weight_bounds[1])
        if not lo < hi:
            raise ValueError(f"weight_bounds must be increasing, got {weight_bounds!r}")
    cache = {}

    def measure(log_rho):
        if log_rho not in cache:
            X, F, K = prob.design(math.exp(log_rho))
            K_lti = _controller_lti(prob, K)
            tip, force = _random_rms(closed_loop(P, K_lti), filt, frms)
            cache[log_rho] = (tip, force, X, F, K_lti)
        return cache[log_rho]

    def f(log_rho):
        return math.log(measure(log_rho)[1] / target)

    a_lim, b_lim = math.log(lo), math.log(hi)
    step = math.log(10.0)
    x = min(max(math.log(rho0), a_lim), b_lim)
    bracket = None
    if f(x) == 0.0:
        bracket = (x, x)
    elif f(x) > 0.0:                      # too much force: raise rho
        while bracket is None and x < b_lim:
            xn = min(x + step, b_lim)
            if f(xn) <= 0.0:
                bracket = (x, xn)
            x = xn
        if bracket is None:
            raise ValueError(f"actuator_rms = {target!r} N is below what the LQG uses at the "
                             f"largest weight {hi:.3g} ({measure(b_lim)[1]:.4g} N); raise "
                             "weight_bounds[1]")
    else:                                 # too little force: lower rho while the force grows
        while bracket is None and x > a_lim:
            xn = max(x - step, a_lim)
            try:
                fn = f(xn)
            except CasbeamError:          # the cheap-control end is ill-conditioned
                break
            if fn >= 0.0:
                bracket = (xn, x)
            elif fn <= f(x):
                break                     # the force levels off below the target
            x = xn
    converged = bracket is not None
    if converged:
        # d log(force) / d log(rho) is O(1) or smaller: an x tolerance of rtol / 10 on
        # log(rho) meets rtol on the force RMS
        best = next((b for b in bracket if f(b) == 0.0), None)
        if best is None:
            from scipy.optimize import brentq   # lazy: a start-up cost

            best = brentq(f, *bracket, xtol=0.1 * rtol, maxiter=200)
    else:
        best = max(cache, key=lambda k: cache[k][1])
        warnings.warn(f"lqg_yardstick: the requested actuator RMS {target:.4g} N is more than "
                      f"any LQG of weight >= {math.exp(best):.3g} uses (at most "
                      f"{cache[best][1]:.4g} N, with sensor noise {V:.3g}); returning that "
                      "controller", DesignWarning, stacklevel=3)
    tip, force, X, F, K_lti = measure(best)
    rho = math.exp(best)
    tv, fv = prob.variances(X, F)
    T, Ti = prob.T, prob.Ti
    lq = LQGController(K_lti, rho, float(V), bw, F @ Ti, T @ prob.L, Ti.T @ X @ Ti,
                       T @ prob.Y @ T.T, tv, fv)
    return LQGYardstick(K_lti, tip / rms_open, force, target, rho, rms_open, tip,
                        bool(converged and abs(force / target - 1.0) <= rtol), len(cache), lq)


@_threads.limited
def lqg_efficiency(plant: BeamPlant, K, *, sensor_noise: float | None = None,
                   bandwidth: float | None = 50.0, force_rms: float = 1.0) -> float:
    """RMS ratio of controller ``K`` divided by the LQG's at the same actuator-force RMS.

    1 means ``K`` is as good as any linear controller can be with that much force (for this
    disturbance model, sensor and actuator); 1.3 means its tip RMS is 30 % above the optimum.
    ``inf`` when ``K`` destabilises the full-order plant.

    Parameters
    ----------
    plant : BeamPlant
    K : LTISystem, (A, B, C, D), HinfResult, StateSpace or float
        ``u = K y`` (as :func:`casbeam.control.verification.verify_controller` accepts).
    sensor_noise, bandwidth, force_rms
        As in :func:`lqg_yardstick`.

    Returns
    -------
    float

    Examples
    --------
    Velocity feedback on a single mode is within a few percent of the LQG at its force:

    >>> from casbeam.control.plant import plant_from_arrays
    >>> G = plant_from_arrays([[1.0]], [[100.0]], [[1.0]], [1.0], [[1.0]],
    ...                       output_names=["tip_y"], disturbance_names=["y"])
    >>> e = lqg_efficiency(G, ([[-100.0]], [[100.0]], [[200.0]], [[-200.0]]))  # -200 s/(s+100)
    >>> bool(1.0 <= e < 1.5)
    True
    """
    V, bw, frms = _check(plant, sensor_noise, bandwidth, force_rms)
    Kabcd = _controller(K)
    P = plant.full_order()
    filt = _disturbance_filter(P.n_disturbances, bw, frms)
    cl = closed_loop(P, Kabcd)
    if not cl.is_stable():
        return float("inf")
    tip, force = _random_rms(cl, filt, frms)
    if force == 0.0:
        return 1.0
    rms_open = _random_rms(closed_loop(P, None), filt, frms)[0]
    y = lqg_yardstick(P, actuator_rms=force, sensor_noise=V, bandwidth=bw, force_rms=frms)
    return float((tip / rms_open) / y.rms_ratio)
