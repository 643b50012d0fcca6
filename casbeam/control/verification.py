"""The verification gate: is a controller safe and useful on the full-order rod?

:func:`verify_controller` measures one controller ``u = K y`` (casbeam's positive-feedback
convention, as :func:`casbeam.control.simulation.closed_loop`) on the **full-order** plant and
compares every number with :data:`DESIGN_TARGETS`:

* closed-loop stability (largest pole real part);
* margins that stay valid when ``K`` itself is unstable: the modulus margin ``1 / ||S||_inf``
  and the symmetric disk margin ``1 / ||S - 1/2||_inf`` with ``S = (1 - G_yu K)^-1`` the
  sensitivity at the sensor, with the gain and phase margins they guarantee; and the classical
  gain and phase margins of :func:`casbeam.control.metrics.loop_margins`;
* closed vs open RMS of the tip displacement norm under the random tip forces of the package's
  random test (:func:`casbeam.control.metrics.response_metrics`: independent 1 N RMS forces
  along every disturbance input, white Gaussian noise through a 4th-order 50 Hz Butterworth
  low-pass run forwards and backwards).  It is computed **analytically**: the forward-backward
  filter has the power spectrum ``|H(j w)|^4``, realised by the causal filter ``H(s)^2``
  (two 4th-order analog Butterworth sections in series) scaled to the RMS; the stationary
  covariance of plant + controller + filter is one Lyapunov equation;
* closed vs open peak of the tip displacement norm after a 1 N s tip impulse (exact
  matrix-exponential stepping on the impulse test's grid, 6 s at 1 ms);
* static tip compliance closed vs open (largest singular value of the DC map tip forces ->
  tip displacements [m/N]);
* the slack probability of the cable: ``P(f_a < -P0)`` for the Gaussian dynamic cable force
  ``f_a`` (the ``force`` output of the closed loop) with the analytic RMS, at the
  pretension ``P0 = plant.pretension``, and the pretension that would meet the target;
* the controller's own poles (number unstable, largest real part, fastest ``|p|``), and with
  a sample time ``dt`` the fastest pole against the Nyquist frequency ``pi / dt`` and the
  spectral radius of the sampled loop (plant ZOH, controller ZOH or Tustin, no computation
  delay).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from .. import _threads
from .. import _validate as _v
from .._display import SummaryMixin
from ..errors import DesignWarning
from ._linalg import _abcd, _dc, _hinf, _poles, _reachable
from .metrics import _open_loop, loop_margins
from .plant import BeamPlant
from .simulation import _TIP, closed_loop

__all__ = ["DESIGN_TARGETS", "ControllerVerification", "verify_controller"]

#: Default targets of :func:`verify_controller` (the closed loop, and with ``dt`` the sampled
#: loop, must also be stable; that is not negotiable):
#:
#: ``modulus_margin_min`` 0.5
#:     ``1 / ||S||_inf >= 0.5`` guarantees GM >= 6.0 dB and PM >= 29.0 deg.
#: ``rms_ratio_max`` 1.0
#:     closed/open tip RMS under the random load strictly below 1 (the controller helps).
#: ``compliance_ratio_max`` 1.1
#:     static tip compliance at most 10 % above the open loop's (positioning is not spoilt).
#: ``impulse_peak_ratio_max`` 1.01
#:     the peak tip displacement after a tip impulse is at most 1 % larger than without
#:     control.  The first swing after an impulse is set by the rod's inertia before the loop
#:     has acted (a quarter period of the first mode), so a merely weak controller leaves it
#:     unchanged up to a few parts in 1e4 (1.0008 measured for a controller that only damps),
#:     and a sampled peak moves by that much between grid points; 1 % separates "unchanged"
#:     from a controller that really makes the first swing larger (the GFRP whip of issue 19:
#:     1.18).
#: ``slack_probability_max`` 1.35e-3
#:     the Gaussian cable force exceeds the pretension (cable slack, the linear model invalid)
#:     at most 0.135 % of the time: ``P(Z > 3)``, i.e. a pretension of at least 3 force RMS.
#: ``controller_pole_nyquist_max`` 0.5
#:     with ``dt``: fastest controller pole ``<= 0.5 pi / dt`` (a sampled controller cannot
#:     reproduce dynamics near or above the Nyquist frequency).
#:
#: Pass ``targets={"key": value}`` to change some, ``None`` to skip one.
DESIGN_TARGETS = {
    "modulus_margin_min": 0.5,
    "rms_ratio_max": 1.0,
    "compliance_ratio_max": 1.1,
    "impulse_peak_ratio_max": 1.01,
    # 0.5 erfc(3 / sqrt 2), scipy.special's value (a literal: scipy.special costs 50 ms
    # at import)
    "slack_probability_max": 0.0013498980316300959,
    "controller_pole_nyquist_max": 0.5,
}


@dataclass(frozen=True, eq=False, repr=False)
class ControllerVerification(SummaryMixin):
    """A controller measured on the full-order plant against :data:`DESIGN_TARGETS`.

    Attributes
    ----------
    stable : bool
        Full-order closed loop stable.
    max_pole_real : float
        Largest real part of the closed-loop poles [1/s].
    modulus_margin : float
        ``1 / ||S||_inf`` (0 when unstable) [-]: the distance of the Nyquist curve of the
        loop from the critical point.
    disk_margin : float
        Symmetric disk margin ``alpha = 1 / ||S - 1/2||_inf`` (0 when unstable) [-].
    disk_gain_margin_db, disk_phase_margin_deg : float
        Gain and phase variations the loop tolerates, simultaneously, by the disk margin:
        ``20 log10((2 + alpha) / (2 - alpha))`` [dB] and ``2 atan(alpha / 2)`` [deg].
    gain_margin_db, phase_margin_deg : float
        Classical margins of :func:`casbeam.control.metrics.loop_margins` [dB], [deg]
        (``inf`` without a crossing; 0 when unstable).
    rms_open_m, rms_closed_m, rms_ratio : float
        Stationary RMS of the tip displacement norm under the random tip forces [m], and
        closed/open (``inf`` when unstable).
    impulse_peak_open_m, impulse_peak_closed_m, impulse_peak_ratio : float
        Peak tip displacement norm after the tip impulse [m], and closed/open.
    compliance_open_m_per_N, compliance_closed_m_per_N, compliance_ratio : float
        Static tip compliance [m/N] (NaN closed loop when unstable), and closed/open.
    force_rms_N : float
        RMS of the cable actuator force ``f_a`` under the random load [N].
    pretension_N : float
        Static cable tension ``P0`` (NaN if the plant has none) [N].
    slack_probability : float
        ``P(f_a < -P0)`` for the Gaussian ``f_a`` (1 when unstable, NaN without pretension).
    taut_pretension_N : float
        Pretension for which the slack probability equals its target [N].
    controller_order, controller_unstable_poles : int
        States of ``K``; poles with positive real part.
    controller_max_pole_real, controller_fastest_pole_rad_s : float
        Of the controller's poles [1/s], [rad/s] (``-inf``, 0 for a static gain).
    dt_s, nyquist_rad_s : float
        Sample time [s] and ``pi / dt`` [rad/s] (NaN without ``dt``).
    sampled_spectral_radius : float
        Largest ``|z|`` of the sampled closed loop (NaN without ``dt``).
    sampled_stable : bool or None
        ``sampled_spectral_radius < 1`` (None without ``dt``).
    sampling : str
        Controller discretisation of the sampled-loop check (``"zoh"`` or ``"tustin"``).
    targets : dict
        The targets applied (``None``: skipped).
    failures : tuple of str
        One sentence per missed target, with the numbers and what to try.

    Examples
    --------
    Get one from :func:`verify_controller`:

    >>> from casbeam.control.plant import plant_from_arrays
    >>> G = plant_from_arrays([[1.0]], [[100.0]], [[1.0]], [1.0], [[1.0]],
    ...                       output_names=["tip_y"], disturbance_names=["y"])
    >>> v = verify_controller(G, 0.0, warn=False)       # no control at all
    >>> v.rms_ratio, v.compliance_ratio, v.passed
    (1.0, 1.0, False)
    >>> v.failures[0][:20]
    'RMS ratio 1 >= 1: th'
    """

    stable: bool
    max_pole_real: float
    modulus_margin: float
    disk_margin: float
    disk_gain_margin_db: float
    disk_phase_margin_deg: float
    gain_margin_db: float
    phase_margin_deg: float
    rms_open_m: float
    rms_closed_m: float
    rms_ratio: float
    impulse_peak_open_m: float
    impulse_peak_closed_m: float
    impulse_peak_ratio: float
    compliance_open_m_per_N: float
    compliance_closed_m_per_N: float
    compliance_ratio: float
    force_rms_N: float
    pretension_N: float
    slack_probability: float
    taut_pretension_N: float
    controller_order: int
    controller_unstable_poles: int
    controller_max_pole_real: float
    controller_fastest_pole_rad_s: float
    dt_s: float
    nyquist_rad_s: float
    sampled_spectral_radius: float
    sampled_stable: bool | None
    sampling: str
    targets: dict = field(default_factory=dict)
    failures: tuple = ()

    @property
    def passed(self) -> bool:
        """Every target met."""
        return not self.failures

    def as_dict(self) -> dict:
        """Plain ``{name: float, int, bool, str, None}`` of every number, plus ``passed``,
        ``failures`` (list of str) and ``targets`` (dict)."""
        def plain(v):
            if isinstance(v, (bool, np.bool_)):
                return bool(v)
            return int(v) if isinstance(v, (int, np.integer)) else \
                float(v) if isinstance(v, (float, np.floating)) else v

        out = {k: plain(v) for k, v in self.__dict__.items()}
        out.update(failures=list(self.failures), targets=dict(self.targets))
        out["passed"] = self.passed
        return out

    def _summary(self):
        rows = [("passed", self.passed), ("stable", self.stable),
                ("modulus margin", self.modulus_margin), ("GM [dB]", self.gain_margin_db),
                ("PM [deg]", self.phase_margin_deg), ("RMS ratio", self.rms_ratio),
                ("impulse peak ratio", self.impulse_peak_ratio),
                ("compliance ratio", self.compliance_ratio),
                ("slack probability", self.slack_probability),
                ("controller unstable poles", self.controller_unstable_poles),
                ("fastest controller pole [rad/s]", self.controller_fastest_pole_rad_s)]
        if self.sampled_stable is not None:
            rows.append(("sampled spectral radius", self.sampled_spectral_radius))
        rows.append(("failures", len(self.failures)))
        return rows


# ------------------------------------------------------------------ shared analytic helpers

def _erfc(x):
    from scipy.special import erfc     # lazy: scipy.special costs 50 ms at import
    return erfc(x)


def _erfcinv(x):
    from scipy.special import erfcinv  # lazy: scipy.special costs 50 ms at import
    return erfcinv(x)


def _controller(K):
    """``(A, B, C, D)`` of a SISO controller given in any accepted form."""
    if K is None:
        raise TypeError("K must be a controller (LTISystem, (A, B, C, D), a result with "
                        ".controller, a python-control StateSpace or a real static gain), "
                        "got None")
    if isinstance(K, tuple) and len(K) == 2 and hasattr(K[1], "controller"):
        K = K[1].controller                       # (DesignProblem, HinfResult)
    elif hasattr(K, "controller") and not all(hasattr(K, k) for k in "ABCD"):
        K = K.controller                          # HinfResult, LQGYardstick, ...
    if isinstance(K, (int, float, np.integer, np.floating)) and not isinstance(K, bool):
        k = _v.real_scalar("K", K)
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[k]])
    try:
        A, B, C, D = _abcd(K)
    except TypeError:
        raise TypeError(f"K must be a controller (LTISystem, (A, B, C, D), a result with "
                        f".controller, a python-control StateSpace or a real static gain), "
                        f"got {type(K).__name__}") from None
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise ValueError(f"K must have 1 input (the sensor) and 1 output (the command), got "
                         f"{B.shape[1]} inputs and {C.shape[0]} outputs")
    n = A.shape[0]
    return A.reshape(n, n), B.reshape(n, 1), C.reshape(1, n), D.reshape(1, 1)


def _section(wc: float, zeta: float):
    """``wc^2 / (s^2 + 2 zeta wc s + wc^2)`` with states ``[x, x' / wc]`` (balanced scale)."""
    A = np.array([[0.0, wc], [-wc, -2.0 * zeta * wc]])
    return A, np.array([[0.0], [wc]]), np.array([[1.0, 0.0]])


def _disturbance_filter(n_channels: int, bandwidth, force_rms: float):
    """``(Af, Bf, Cf)``: unit-intensity white noise -> ``n_channels`` independent forces
    with the spectrum of the random test (``|Butterworth_4|^4``, RMS ``force_rms``), or None
    for white forces of intensity ``force_rms^2`` [N^2 s] (``bandwidth=None``)."""
    if bandwidth is None:
        return None
    wc = 2.0 * np.pi * bandwidth
    # the analog Butterworth prototype's poles, as scipy.signal.buttap(4) writes them
    # (without importing scipy.signal, which pulls in scipy.stats: ~0.8 CPU-s)
    m = np.arange(-3.0, 4.0, 2.0)
    poles = -np.exp(1j * np.pi * m / 8.0)
    zetas = [-p.real for p in poles if p.imag > 0]
    secs = [_section(wc, z) for z in zetas] * 2              # H(s)^2: 4 second-order sections
    A = np.zeros((8, 8))
    B = np.zeros((8, 1))
    C = np.zeros((1, 8))
    for i, (a, b, _) in enumerate(secs):                     # series: section i feeds i + 1
        s = slice(2 * i, 2 * i + 2)
        A[s, s] = a
        if i == 0:
            B[s] = b
        else:
            A[s, 2 * i - 2:2 * i] = b @ secs[i - 1][2]
    C[0, 6:8] = secs[-1][2]
    P = sla.solve_continuous_lyapunov(A, -B @ B.T)
    C = C * (force_rms / math.sqrt(float((C @ P @ C.T)[0, 0])))
    eye = np.eye(n_channels)
    return np.kron(eye, A), np.kron(eye, B), np.kron(eye, C)


def _stationary_cov(A, Bw, C, Dw, filt, force_rms: float = 1.0) -> np.ndarray:
    """Stationary covariance of ``C x + Dw w`` for ``x' = A x + Bw w`` (``A`` stable) with
    ``w`` the filtered forces of :func:`_disturbance_filter` (or white if ``filt`` is None)."""
    if filt is None:
        if np.any(Dw != 0.0):
            return np.full((C.shape[0], C.shape[0]), np.inf)
        Aa, Ba, Ca = A, Bw * force_rms, C
    else:
        Af, Bf, Cf = filt
        n, nf = A.shape[0], Af.shape[0]
        Aa = np.block([[A, Bw @ Cf], [np.zeros((nf, n)), Af]])
        Ba = np.vstack([np.zeros((n, Bf.shape[1])), Bf])
        Ca = np.hstack([C, Dw @ Cf])
    # the states the forces do not reach have zero covariance (exactly): one Lyapunov
    # equation on the others (the in-plane half of a planar rod's loop)
    live = _reachable(Aa, Ba)
    Aa, Ba, Ca = Aa[np.ix_(live, live)], Ba[live], Ca[:, live]
    P = sla.solve_continuous_lyapunov(Aa, -Ba @ Ba.T)
    P = 0.5 * (P + P.T)
    return Ca @ P @ Ca.T


def _random_rms(cl, filt, force_rms: float = 1.0) -> tuple:
    """``(tip RMS [m], force RMS [N])`` of a stable :class:`ClosedLoop` under the random load."""
    nw = cl.plant.n_disturbances
    tips = [cl.output_index(o) for o in _TIP if o in cl.output_names]
    rows = tips + [cl.output_index("force")]
    cov = _stationary_cov(cl.A, cl.B[:, :nw], cl.C[rows], cl.D[np.ix_(rows, range(nw))], filt,
                          force_rms)
    d = np.maximum(np.diag(cov), 0.0)
    return float(np.sqrt(d[:-1].sum())), float(np.sqrt(d[-1]))


def _impulse_peak(cl, j: int, duration: float, dt: float) -> float:
    """Peak tip displacement norm after a unit impulse on input ``j``, sampled every ``dt``
    on ``[0, duration]`` (exact ``expm`` stepping in blocks of 64 samples)."""
    tips = [cl.output_index(o) for o in _TIP if o in cl.output_names]
    live = _reachable(cl.A, cl.B[:, [j]])    # the others stay exactly zero
    A = cl.A[np.ix_(live, live)]
    Ct = cl.C[np.ix_(tips, live)]
    x = cl.B[live, j].copy()
    n_steps = int(round(duration / dt)) + 1
    Phi = sla.expm(A * dt)
    blk = min(64, n_steps)
    CP = np.empty((blk, Ct.shape[0], Ct.shape[1]))      # C Phi^k, k < blk
    M = np.eye(A.shape[0])
    for k in range(blk):
        CP[k] = Ct @ M
        M = Phi @ M
    PhiB = M                                            # Phi^blk
    peak = 0.0
    done = 0
    while done < n_steps:
        m = min(blk, n_steps - done)
        Y = CP[:m] @ x
        peak = max(peak, float(np.sqrt((Y**2).sum(axis=1)).max()))
        x = PhiB @ x
        done += m
    return peak


def _discrete(A, B, C, D, dt, method):
    n = A.shape[0]
    if n == 0:
        return A, B, C, D
    if method == "zoh":
        big = np.zeros((n + B.shape[1], n + B.shape[1]))
        big[:n, :n] = A
        big[:n, n:] = B
        E = sla.expm(big * dt)
        return E[:n, :n], E[:n, n:], C, D
    M = np.eye(n) - 0.5 * dt * A                        # Tustin
    Ad = np.linalg.solve(M, np.eye(n) + 0.5 * dt * A)
    MB = np.linalg.solve(M, B)
    return Ad, MB * dt, C @ np.linalg.inv(M), D + 0.5 * dt * (C @ MB)


def _sampled_radius(P, K, dt: float, method: str) -> float:
    """Spectral radius of the sampled loop: ZOH plant ``u -> sensor``, controller sampled by
    ``method``, ``u_k = K(y_k)`` without computation delay."""
    A, B, C, D = P.abcd
    Ap, Bp, Cp, Dp = _discrete(A, B[:, -1:], C[-1:], D[-1:, -1:], dt, "zoh")
    Ak, Bk, Ck, Dk = _discrete(*K, dt, method)
    n, nk = Ap.shape[0], Ak.shape[0]
    E = 1.0 - float((Dk @ Dp)[0, 0])
    if abs(E) < 1e-12:
        return float("inf")
    Ux = np.hstack([Dk @ Cp, Ck]) / E                   # u_k = Ux [xp; xk]
    Acl = np.zeros((n + nk, n + nk))
    Acl[:n, :n] = Ap
    Acl[:n] += Bp @ Ux
    Acl[n:, :n] = Bk @ Cp
    Acl[n:, n:] = Ak
    Acl[n:] += Bk @ Dp @ Ux
    return float(np.max(np.abs(np.linalg.eigvals(Acl))))


def _targets(targets) -> dict:
    out = dict(DESIGN_TARGETS)
    if targets is None:
        return out
    if not isinstance(targets, Mapping):
        raise TypeError(f"targets must be a dict of {sorted(DESIGN_TARGETS)}, got "
                        f"{type(targets).__name__}")
    for k, val in targets.items():
        if k not in DESIGN_TARGETS:
            raise ValueError(f"unknown target {k!r}; the targets are {sorted(DESIGN_TARGETS)}")
        out[k] = None if val is None else _v.nonnegative(f"targets[{k!r}]", val)
    return out


def _ratio(closed: float, open_: float) -> float:
    if open_ > 0:
        return closed / open_
    return 1.0 if closed == 0 else float("inf")


def _db(x):
    return float(20.0 * np.log10(x)) if x > 0 else float("-inf")


# --------------------------------------------------------------------------------- the gate
@_threads.limited
def verify_controller(plant: BeamPlant, K, *, targets: Mapping | None = None,
                      dt: float | None = None, warn: bool = True, sampling: str = "zoh",
                      bandwidth: float | None = 50.0, force_rms: float = 1.0,
                      impulse_direction: str | None = None, impulse_duration: float = 6.0,
                      impulse_dt: float = 1e-3) -> ControllerVerification:
    """Measure a controller on the full-order plant and check it against the design targets.

    Parameters
    ----------
    plant : BeamPlant
        Its full-order model (:meth:`BeamPlant.full_order`) is used; it needs at least one
        tip displacement output (``tip_x``, ``tip_y``, ``tip_z``).
    K : LTISystem, (A, B, C, D), HinfResult, (DesignProblem, HinfResult), StateSpace or float
        The controller, ``u = K y`` (sensor signal -> command [N]; positive feedback as in
        :func:`casbeam.control.simulation.closed_loop`).  Anything with ``.controller`` is
        unwrapped; a real number is a static gain.
    targets : dict, optional
        Overrides of :data:`DESIGN_TARGETS` (``None`` values skip that check).
    dt : float, optional
        Sample time of the real-time loop [s], > 0: adds the controller-pole/Nyquist check
        and the sampled-loop stability check.
    warn : bool
        Issue a :class:`casbeam.errors.DesignWarning` listing every missed target.
    sampling : {"zoh", "tustin"}
        How the controller is discretised for the sampled-loop check (the plant is always
        ZOH: the actuator command is held).
    bandwidth : float or None
        Cut-off of the random tip forces [Hz] (the random test's 50 Hz); ``None``: white
        forces of intensity ``force_rms**2`` [N^2 s].
    force_rms : float
        RMS of each random tip force [N], > 0 (the random test's 1 N).  Ratios do not depend
        on it; the force RMS and the slack probability do.
    impulse_direction : {"x", "y", "z"}, optional
        Axis of the 1 N s tip impulse (default ``"y"``, or the plant's first disturbance).
    impulse_duration, impulse_dt : float
        Window and sampling of the impulse peak [s] (the impulse test's 6 s at 1 ms).

    Returns
    -------
    ControllerVerification

    Raises
    ------
    TypeError, ValueError
        Bad input (naming the argument and the value).

    Warns
    -----
    DesignWarning
        When ``warn`` and a target is missed (the numbers and what to try).

    Examples
    --------
    A 1 kg, 100 N/m mode with collocated force and displacement sensor: velocity feedback
    ``u = -2 s/(1 + s/100) y`` damps it.

    >>> from casbeam.control.plant import plant_from_arrays
    >>> G = plant_from_arrays([[1.0]], [[100.0]], [[1.0]], [1.0], [[1.0]],
    ...                       output_names=["tip_y"], disturbance_names=["y"])
    >>> K = ([[-100.0]], [[100.0]], [[200.0]], [[-200.0]])   # -200 s / (s + 100)
    >>> v = verify_controller(G, K, warn=False)
    >>> v.stable, bool(v.rms_ratio < 0.5), bool(v.modulus_margin > 0.5), v.passed
    (True, True, True, True)
    """
    if not isinstance(plant, BeamPlant):
        raise TypeError(f"plant must be a BeamPlant, got {type(plant).__name__}")
    if not isinstance(warn, (bool, np.bool_)):
        raise TypeError(f"warn must be True or False, got {warn!r}")
    sampling = sampling.lower() if isinstance(sampling, str) else sampling
    if sampling not in ("zoh", "tustin"):
        raise ValueError(f"sampling must be 'zoh' or 'tustin' (any case), got {sampling!r}")
    dt = None if dt is None else _v.positive("dt", dt)
    bw = None if bandwidth is None else _v.positive("bandwidth", bandwidth)
    frms = _v.positive("force_rms", force_rms)
    t_imp = _v.positive("impulse_duration", impulse_duration)
    dt_imp = _v.positive("impulse_dt", impulse_dt)
    T = _targets(targets)
    Kabcd = _controller(K)
    P = plant.full_order()
    dirs = [n[2:] for n in P.input_names[:P.n_disturbances]]
    if impulse_direction is None:
        impulse_direction = "y" if "y" in dirs else dirs[0]
    if impulse_direction not in dirs:
        raise ValueError(f"impulse_direction must be one of the plant's disturbance "
                         f"directions {dirs}, got {impulse_direction!r}")
    if not any(o in P.output_names for o in _TIP):
        raise ValueError(f"the plant has no tip displacement output ({', '.join(_TIP)}); "
                         f"its outputs are {P.output_names}")
    filt = _disturbance_filter(P.n_disturbances, bw, frms)
    j_imp = dirs.index(impulse_direction)
    nan, inf = float("nan"), float("inf")

    # ---- open loop and closed loop
    clo = closed_loop(P, None)
    cl = closed_loop(P, Kabcd)
    lam_cl = _poles(cl.A, cl.B)
    pole = float(np.max(lam_cl.real))
    stable = pole < 0.0
    nw = P.n_disturbances
    tips = [o for o in _TIP if o in cl.output_names]
    dist = list(cl.input_names[:nw])
    # the open loop does not depend on K: once per plant object and protocol (the gate of
    # several designs on one plant)
    rms_o, peak_o, comp_o = _open_loop(P, ("verify", bw, frms, j_imp, t_imp, dt_imp), lambda: (
        _random_rms(clo, filt, frms)[0], _impulse_peak(clo, j_imp, t_imp, dt_imp),
        float(np.linalg.norm(_dc(clo.subsystem(dist, tips)), 2))))
    pre = nan if P.pretension is None else float(P.pretension)
    if stable:
        rms_c, f_rms = _random_rms(cl, filt, frms)
        peak_c = _impulse_peak(cl, j_imp, t_imp, dt_imp)
        comp_c = float(np.linalg.norm(_dc(cl.subsystem(dist, tips)), 2))
        with np.errstate(divide="ignore", invalid="ignore"):   # |L| = 0 (K = 0) is fine
            gm, pm, mm = loop_margins(P, Kabcd)
        A_, B_, C_, D_ = cl.subsystem(["noise"], ["sensor"])
        dm = 1.0 / _hinf((A_, B_, C_, D_ + 0.5))        # S - 1/2 = T_{n->y} + 1/2
        slack = nan if not math.isfinite(pre) else 0.0 if f_rms == 0.0 else \
            float(0.5 * _erfc(pre / (math.sqrt(2.0) * f_rms)))
    else:
        rms_c = f_rms = peak_c = inf
        comp_c = nan
        gm = pm = mm = dm = 0.0
        slack = 1.0 if math.isfinite(pre) else nan
    rms_r, peak_r = _ratio(rms_c, rms_o), _ratio(peak_c, peak_o)
    comp_r = _ratio(comp_c, comp_o) if stable else nan
    p_t = T["slack_probability_max"]
    if math.isfinite(f_rms):
        z = math.sqrt(2.0) * float(_erfcinv(2.0 * p_t)) if p_t and 0 < p_t < 0.5 else nan
        taut = f_rms * z if p_t else nan
    else:
        taut = inf
    if dm >= 2.0:
        dgm, dpm = inf, 180.0 * 2.0 * math.atan(dm / 2.0) / math.pi
    else:
        dgm = _db((2.0 + dm) / (2.0 - dm))
        dpm = math.degrees(2.0 * math.atan(dm / 2.0))

    # ---- controller poles and the sampled loop
    Ak = Kabcd[0]
    lam = np.linalg.eigvals(Ak) if Ak.shape[0] else np.zeros(0, complex)
    k_unst = int(np.sum(lam.real > 0.0))
    k_max = float(lam.real.max()) if lam.size else -inf
    k_fast = float(np.abs(lam).max()) if lam.size else 0.0
    if dt is not None:
        nyq = math.pi / dt
        rho = _sampled_radius(P, Kabcd, dt, sampling)
        s_stable = bool(rho < 1.0)
    else:
        nyq = rho = nan
        s_stable = None

    # ---- targets
    fails = []
    if not stable:
        w_bad = float(abs(lam_cl[np.argmax(lam_cl.real)].imag))
        fails.append(f"closed loop unstable: pole with real part {pole:.3g} 1/s at "
                     f"{w_bad:.4g} rad/s on the full-order plant (the other performance "
                     "numbers are meaningless); the controller drives a mode its design model "
                     "omits or misrepresents: keep more modes, use static correction, or "
                     "penalise control more at high frequency")
    else:
        m_t = T["modulus_margin_min"]
        if m_t is not None and mm < m_t:
            fails.append(f"modulus margin {mm:.3g} < {m_t:.3g} (disk margin {dm:.3g}: "
                         f"guaranteed GM {dgm:.3g} dB, PM {dpm:.3g} deg; classical GM "
                         f"{gm:.3g} dB, PM {pm:.3g} deg): the loop is close to instability; "
                         "lower the performance bandwidth or level, or raise the control "
                         "penalty / its high-frequency roll-off")
        r_t = T["rms_ratio_max"]
        if r_t is not None and not rms_r < r_t:
            fails.append(f"RMS ratio {rms_r:.3g} >= {r_t:.3g}: the controller "
                         f"{'amplifies' if rms_r > 1 else 'does not reduce'} the random tip "
                         f"motion (closed {rms_c:.3g} m, open {rms_o:.3g} m RMS); raise the "
                         "performance weight over the rod's first modes or keep those modes "
                         "in the design model")
        c_t = T["compliance_ratio_max"]
        if c_t is not None and comp_r > c_t:
            fails.append(f"static tip compliance {comp_r:.3g}x open ({comp_c:.3g} vs "
                         f"{comp_o:.3g} m/N; target <= {c_t:.3g}x): the controller's static "
                         "gain softens the rod, so the tip sags more under a steady load; "
                         "penalise low-frequency control (control weight at DC) or remove the "
                         "controller's static gain (a zero at s = 0)")
        i_t = T["impulse_peak_ratio_max"]
        if i_t is not None and peak_r > i_t:
            fails.append(f"impulse peak ratio {peak_r:.3g} > {i_t:.3g} (closed {peak_c:.3g} m, "
                         f"open {peak_o:.3g} m after a 1 N s tip impulse): the controller "
                         "makes the first swing larger; reduce the low-frequency control "
                         "authority or shape the performance weight at the first mode")
        if p_t is not None and math.isfinite(pre) and slack > p_t:
            fails.append(f"cable slack probability {slack:.3g} > {p_t:.3g}: the dynamic cable "
                         f"force has RMS {f_rms:.3g} N against a pretension of {pre:.3g} N; "
                         f"keeping the cable taut needs {taut:.3g} N of pretension: raise it, "
                         "or penalise the actuator force more (larger control weight)")
    if dt is not None:
        q_t = T["controller_pole_nyquist_max"]
        if q_t is not None and k_fast > q_t * nyq:
            fails.append(f"fastest controller pole {k_fast:.3g} rad/s is {k_fast / nyq:.3g}x "
                         f"the Nyquist frequency pi/dt = {nyq:.4g} rad/s (target <= {q_t:.3g}x)"
                         f": a controller sampled at dt = {dt:.3g} s cannot reproduce it; "
                         "residualise the fast modes (casbeam.discretize_controller "
                         "fast_modes='residualize'), limit the controller bandwidth in the "
                         "design, or sample faster")
        if not s_stable:
            fails.append(f"sampled loop unstable at dt = {dt:.3g} s with the {sampling.upper()}"
                         f" controller: spectral radius {rho:.4g} >= 1; try Tustin "
                         "(sampling='tustin'), residualise the fast controller modes, sample "
                         "faster, or design with the sample time")
    out = ControllerVerification(
        bool(stable), pole, float(mm), float(dm), float(dgm), float(dpm), float(gm), float(pm),
        rms_o, float(rms_c), float(rms_r), peak_o, float(peak_c), float(peak_r), comp_o,
        float(comp_c), float(comp_r), float(f_rms), pre, float(slack), float(taut),
        int(Ak.shape[0]), k_unst, k_max, k_fast, nan if dt is None else dt, float(nyq),
        float(rho), s_stable, sampling, T, tuple(fails))
    if warn and fails:
        warnings.warn(f"controller verification: {len(fails)} target(s) missed on the "
                      "full-order plant: " + " | ".join(fails), DesignWarning, stacklevel=3)
    return out
