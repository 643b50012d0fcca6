"""Performance metrics of a closed loop: settling, RMS, H2/H-infinity norms, loop margins.

Every metric is measured on the **full-order** plant (impulse and random tests); see
:func:`response_metrics` and :func:`loop_margins`.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .. import _threads
from .. import _validate as _v
from .._display import SummaryMixin
from ._linalg import _abcd, _dc, _freq_eig, _hinf, _reduced
from .disturbances import Disturbance, impulse_disturbance, random_disturbance
from .plant import BeamPlant
from .simulation import _TIP, closed_loop, simulate_closed_loop

__all__ = [
    "ResponseMetrics",
    "h2_norm",
    "loop_margins",
    "response_metrics",
    "settling_time",
]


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


@_threads.limited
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
    if np.any(D != 0):
        return float("inf")
    # eig(A) is that of the reachable-and-observable block with that of the rest, and only
    # the first enters the Gramian's trace: one small Lyapunov equation (:func:`_reduced`)
    (A, B, C, _), lam = _reduced((A, B, C, D))
    if A.shape[0]:
        lam = np.concatenate([lam, np.linalg.eigvals(A)])
    if lam.size and np.max(lam.real) >= 0:
        return float("inf")
    if A.shape[0] == 0:      # no state both driven and seen: G = D = 0
        return 0.0
    Pg = sla.solve_continuous_lyapunov(A, -B @ B.T)
    return float(np.sqrt(max(np.trace(C @ Pg @ C.T), 0.0)))


@dataclass(frozen=True, repr=False)
class ResponseMetrics(SummaryMixin):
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
        """Plain ``{name: float or bool}`` of every metric."""
        return {k: (bool(v) if isinstance(v, (bool, np.bool_)) else float(v))
                for k, v in self.__dict__.items()}

    def _summary(self):
        return [("stable", self.stable), ("settling open [s]", self.settling_time_open_s),
                ("settling closed [s]", self.settling_time_closed_s),
                ("RMS ratio", self.rms_ratio), ("peak force [N]", self.peak_force_N),
                ("taut pretension [N]", self.min_pretension_taut_N)]


@_threads.limited
def _metrics_attribute(obj, item):
    """``__getattr__`` of the results that hold a ``metrics`` (ResponseMetrics) field: a
    metric name (``settling_time_closed_s``, ``rms_ratio``, ...) reads it from ``metrics``."""
    if item.startswith("_") or item == "metrics":
        raise AttributeError(item)
    m = obj.__dict__.get("metrics")
    if m is not None and hasattr(m, item):
        return getattr(m, item)
    raise AttributeError(f"{type(obj).__name__!r} object has no attribute {item!r}")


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
    The paper's tuned weights (they reach its RMS target with more cable force than the
    0.98 N pretension gives, and the design warns so) against the automatic design, which
    keeps the cable taut:

    >>> import warnings
    >>> from casbeam import paper_plant, paper_weights, design_controller
    >>> G = paper_plant()                          # config 2 (0.98 N), full order
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")
    ...     tuned = design_controller(G, weights=paper_weights())
    >>> m = response_metrics(G, tuned.controller, t_impulse=2.0, random_duration=2.0)
    >>> m.stable, bool(m.rms_ratio < 0.22)          # the paper's RMS target
    (True, True)
    >>> auto = response_metrics(G, design_controller(G).controller, random_duration=2.0)
    >>> auto.stable, bool(auto.rms_ratio < 0.9), bool(auto.min_pretension_taut_N < 0.98 * 1.5)
    (True, True, True)
    """
    return _tests(plant, controller, impulse_direction=impulse_direction, t_impulse=t_impulse,
                  dt_impulse=dt_impulse, random=random, random_duration=random_duration,
                  random_dt=random_dt, random_seed=random_seed,
                  random_bandwidth=random_bandwidth)[0]


#: open-loop responses and norms per plant and test protocol: they do not depend on the
#: controller, so the designs tested on one plant object (LMI and Riccati) share them
_OPEN = weakref.WeakKeyDictionary()


def _open_loop(plant, key, compute):
    """``compute()`` once per plant object and ``key`` (``key`` None: not kept)."""
    if key is None:
        return compute()
    per = _OPEN.setdefault(plant, {})
    if key not in per:
        per[key] = compute()
    return per[key]


def _tests(plant, controller, *, impulse_direction="y", t_impulse=6.0, dt_impulse=1e-3,
           random=None, random_duration=10.0, random_dt=1e-3, random_seed=0,
           random_bandwidth=50.0, norms=True):
    # norms=False: the H-infinity and H2 norms are NaN (callers that read only the responses
    # skip the norms of the lightly damped loops, which they never report)
    _hinf_, h2_ = (_hinf, h2_norm) if norms else ((lambda s: float("nan")),) * 2

    def dc_(s):
        return float(np.linalg.norm(_dc(s), 2))

    cl_open = closed_loop(plant, None)
    cl = closed_loop(plant, controller)
    stable = cl.is_stable()
    ti = np.arange(round(t_impulse / dt_impulse) + 1) * dt_impulse
    imp = impulse_disturbance(impulse_direction)
    key = None      # kept: the default random test with a seed (a given one is not)
    if random is None:
        if isinstance(random_seed, (int, np.integer)):
            key = (impulse_direction, ti.size, float(dt_impulse), float(random_duration),
                   float(random_dt), random_seed, float(random_bandwidth))
        dirs = [n[2:] for n in plant.input_names[:plant.n_disturbances]]
        random = random_disturbance(random_duration, random_dt, rms=1.0, directions=dirs,
                                    bandwidth=random_bandwidth, seed=random_seed)
    ro, qo = _open_loop(plant, key, lambda: (
        simulate_closed_loop(plant, None, t=ti, disturbance=imp),
        simulate_closed_loop(plant, None, t=random.t, disturbance=random)))
    resp = {"impulse_open": ro, "random_open": qo}
    dist = list(cl.input_names[:plant.n_disturbances])
    tips = [o for o in _TIP if o in cl.output_names]
    so = cl_open.subsystem(dist, tips)
    hinf_o, h2_o = _open_loop(plant, key and key + ("norms",), lambda: (_hinf(so), h2_norm(so))) \
        if norms else (float("nan"), float("nan"))
    rms_o = float(np.sqrt(np.mean(qo.tip_norm**2)))
    ts_o = settling_time(ti, ro.tip_norm)
    if not stable:
        inf, nan = float("inf"), float("nan")
        m = ResponseMetrics(ts_o, inf, float(ro.tip_norm.max()), inf, rms_o, inf, inf, inf, inf,
                            inf, nan, inf, inf, hinf_o, h2_o, dc_(so), nan, False)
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
        _hinf_(sc), h2_(sc), hinf_o, h2_o, dc_(so), dc_(sc), True)
    return m, resp


@_threads.limited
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

