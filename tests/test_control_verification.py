"""The verification gate (casbeam.control.verification) on plants where the answer is known.

Independent paths: closed forms of a single mode; the exact discrete-time expectation of the
package's random test (digital Butterworth, forwards-backwards, zero-order hold) against the
gate's continuous-time Lyapunov value; the package's own time-domain simulation with a
statistical tolerance derived from the record length; the sensitivity on a dense frequency
grid from the second-order FE frequency response; the sampled loop from scipy's
``cont2discrete``.

The two rods of issue 19 are measured with the controllers the default ``design_controller``
returned when the issue was filed (2 in-plane modes, derived weights, Riccati), frozen below
so that the gate's test does not move when the design defaults change.
"""

import math
import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from scipy import signal
from scipy.special import erfc

from casbeam import paper
from casbeam.beam import Cable, TaperedBeam
from casbeam.control.components import RayleighDamping
from casbeam.control.disturbances import random_disturbance
from casbeam.control.plant import plant_from_arrays, rod_plant
from casbeam.control.simulation import closed_loop, simulate_closed_loop
from casbeam.control.verification import (
    DESIGN_TARGETS,
    ControllerVerification,
    _disturbance_filter,
    verify_controller,
)
from casbeam.errors import CasbeamWarning, DesignWarning

# default design_controller(rod_plant(...)) at issue time: the paper rod as Table 1 states it
# (0.98 N, 15 g tip) and the GFRP whip (3 N); u = K y, sensor [m] -> command [N]
PAPER_ROD_K = (
    np.array([[-42752273.01494392, 60931956.16071303, 64.0, 0.0, 0.0, 0.0, 0.0], [-25624243.85925007, 36520521.44543252, 0.0, 128.0, 0.0, 0.0, 0.0], [-414736871.0618862, 591096672.8217779, 87.4636013107896, -0.1350286766727785, -4.774187839693189, 44.02537339417078, -403.341250955715], [-73496634.72252099, 104749574.12920699, 74.43483189132675, -24.512648684484404, 31.330039871870685, 34.296239688695785, 1808.9592687570037], [-25705.535183681037, 36636.25143644329, 0.0, 0.0, -201.3717485698679, 0.0, 0.0], [200972.13444996174, -286431.1344765664, 0.0, 0.0, 0.0, -201.3717485698679, 0.0], [-9.28567596993335, 0.02428794430734365, 29.070682601658508, -0.1194228289129274, 4.940021989594961, 15.114870324009766, -133.2710353691469]]),  # noqa: E501
    np.array([[-70000857424.68434], [-41956109336.68296], [-679073453996.3246], [-120340352804.1386], [-42089174.832921445], [329062408.2437851], [0.0]]),  # noqa: E501
    np.array([[-0.5803547481208344, 0.001517996519208978, 1.8169176626036567, -0.007463926807057962, 0.3087513743496851, 0.9446793952506104, 12.894436299293343]]),  # noqa: E501
    np.array([[0.0]]),
)
WHIP_K = (
    np.array([[-23007817.32050791, 78107108.81256732, 64.0, 0.0, 0.0, 0.0, 0.0], [-5262401.889048006, 17864840.94677516, 0.0, 128.0, 0.0, 0.0, 0.0], [-263029520.60969883, 892934470.4040332, 53.300623069265896, -1.437092821661, 3.0959870570222017, 42.33367085660892, -154.88497374202836], [-13436748.560109345, 45614982.051702216, 1.2021500395489884, -18.400712651298953, 20.167790945641656, 20.521338562157943, 551.1185683251613], [-35172.528009602174, 119403.62854860147, 0.0, 0.0, -167.7001807521258, 0.0, 0.0], [207320.79738330859, -703812.2309507458, 0.0, 0.0, 0.0, -167.7001807521258, 0.0], [-8.345023630422649, 0.4950572578836059, 37.797825782111566, -2.114930038782447, 15.22312723709237, 44.89020290884339, -105.24214524024103]]),  # noqa: E501
    np.array([[-132228960905.40802], [-30243717774.79469], [-1511665187918.2368], [-77222657910.87708], [-202140980.6862394], [1191495859.1942604], [0.0]]),  # noqa: E501
    np.array([[-0.26078198845070777, 0.015470539308862684, 1.1811820556909864, -0.06609156371195146, 0.4757227261591366, 1.402818840901356, 5.548688391851952]]),  # noqa: E501
    np.array([[0.0]]),
)

M, KS, C = 2.0, 50.0, 0.2          # single mode: mass [kg], stiffness [N/m], damping [N s/m]


@pytest.fixture(scope="module")
def mode():
    # Rayleigh sigma M = 0.1 * 2 = 0.2 N s/m; collocated force and displacement sensor
    return plant_from_arrays([[M]], [[KS]], [[1.0]], [1.0], [[1.0]], output_names=["tip_y"],
                             disturbance_names=["y"], damping=RayleighDamping(0.1, 0.0),
                             pretension=1.0)


@pytest.fixture(scope="module")
def whip():
    rod = TaperedBeam(length=1.5, d_root=0.010, d_tip=0.004, E=40e9, rho=1900.0)
    return rod_plant(rod, Cable(anchor=(0.5, -0.4), tension=3.0, stiffness=2000.0),
                     tip_mass=0.03)


@pytest.fixture(scope="module")
def paper_rod():
    return rod_plant(paper.TABLE1_BEAM, paper.cable(2), tip_mass=0.015, tension=0.98)


@pytest.fixture(scope="module")
def whip_v(whip):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DesignWarning)
        return verify_controller(whip, WHIP_K, dt=1e-3)


def _velocity_feedback(gain=200.0, pole=100.0):
    # u = -gain s / (s + pole) y: a damper of gain / pole [N s/m] rolled off at `pole` [rad/s]
    return ([[-pole]], [[pole]], [[gain]], [[-gain]])


def _pd(kp, pole):
    # u = -(kp + c p s / (s + p)) y, c = 2 sqrt(kp m): a stiff, critically damped position loop
    # whose derivative is filtered at `pole` [rad/s]
    g = 2.0 * math.sqrt(kp * M) * pole
    return ([[-pole]], [[pole]], [[g]], [[-g - kp]])


# ----------------------------------------------------------------------- known answers
def test_zero_controller_changes_nothing(whip):
    with pytest.warns(DesignWarning, match="RMS ratio 1 >= 1"):
        v = verify_controller(whip, 0.0)
    # K = 0: the closed loop is the open loop, exactly (same numbers divided)
    assert v.stable and v.rms_ratio == 1.0 and v.compliance_ratio == 1.0
    assert v.impulse_peak_ratio == 1.0
    # S = 1: modulus margin 1, disk margin 1 / |1 - 1/2| = 2 (any gain, 90 deg)
    assert v.modulus_margin == pytest.approx(1.0, rel=1e-12)
    assert v.disk_margin == pytest.approx(2.0, rel=1e-12)
    assert v.disk_gain_margin_db == math.inf and v.disk_phase_margin_deg == pytest.approx(90.0)
    assert v.force_rms_N == 0.0 and v.slack_probability == 0.0
    assert len(v.failures) == 1 and not v.passed          # only "does not reduce"


def test_destabilising_gain_is_named(mode):
    # u = 2 k y (positive feedback): stiffness k - 2k < 0, a real pole at
    # (-c + sqrt(c^2 + 4 m k)) / (2 m)
    with pytest.warns(DesignWarning, match="closed loop unstable"):
        v = verify_controller(mode, 2.0 * KS)
    exact = (-C + math.sqrt(C**2 + 4.0 * M * KS)) / (2.0 * M)
    assert v.max_pole_real == pytest.approx(exact, rel=1e-10)
    assert not v.stable and not v.passed and v.rms_ratio == math.inf
    assert v.modulus_margin == 0.0 and v.slack_probability == 1.0


def test_single_mode_closed_forms(mode):
    # static compliance 1 / (k - K0) for a static gain K0 = 10 N/m (softening, 1.25x)
    v = verify_controller(mode, 10.0, warn=False, bandwidth=None)
    assert v.compliance_ratio == pytest.approx(KS / (KS - 10.0), rel=1e-12)
    # white force of intensity W on m x'' + c x' + k x: E x^2 = W / (2 c k) (K = 0)
    v0 = verify_controller(mode, 0.0, warn=False, bandwidth=None, force_rms=3.0)
    assert v0.rms_open_m == pytest.approx(math.sqrt(9.0 / (2 * C * KS)), rel=1e-10)
    # S = (m s^2 + c s + k) / (m s^2 + c s + k - K0): |S| peaks at w = 0 below the resonance
    # for K0 < 0 (stiffening): 1 / ||S|| = min over w of |1 - K0 G|, closed form on a grid
    v1 = verify_controller(mode, -30.0, warn=False)
    for f, mm in ((lambda p: np.abs(p / (p + 30.0)), v1.modulus_margin),
                  (lambda p: np.abs(p / (p + 30.0) - 0.5), v1.disk_margin)):
        w = np.linspace(0.0, 20.0, 20001)
        a = f(KS - M * w**2 + 1j * C * w)
        i = int(np.argmax(a))
        w = np.linspace(w[max(i - 1, 0)], w[i + 1], 20001)    # the peak lies in that cell
        # spacing 1e-7 rad/s against a peak width zeta w ~ 0.05 rad/s: error ~ (2e-6)^2
        assert 1.0 / f(KS - M * w**2 + 1j * C * w).max() == pytest.approx(mm, rel=1e-9)


def test_good_controller_passes(mode):
    with warnings.catch_warnings():
        warnings.simplefilter("error", CasbeamWarning)
        v = verify_controller(mode, _velocity_feedback(), dt=1e-3)
    assert v.passed and v.failures == () and v.sampled_stable
    assert v.controller_order == 1 and v.controller_fastest_pole_rad_s == pytest.approx(100.0)
    assert v.rms_ratio < 0.35 and v.impulse_peak_ratio < 0.9     # measured 0.302, 0.868


# ----------------------------------------------------------------- random-load RMS
def _exact_discrete_rms(G, K, dt=1e-3, bandwidth=50.0):
    """Expected RMS of the package's random test, exactly in discrete time: filtfilt of a
    digital Butterworth has the spectrum of the causal cascade Hd(z)^2; ZOH into the loop."""
    b, a = signal.butter(4, bandwidth / (0.5 / dt))
    Af, Bf, Cf, Df = signal.tf2ss(np.convolve(b, b), np.convolve(a, a))
    Pf = sla.solve_discrete_lyapunov(Af, Bf @ Bf.T, method="bilinear")
    s = math.sqrt((Cf @ Pf @ Cf.T + Df @ Df.T)[0, 0])
    Cf, Df = Cf / s, Df / s
    cl = closed_loop(G, K)
    n, nw = cl.A.shape[0], G.n_disturbances
    big = np.zeros((n + nw, n + nw))
    big[:n, :n], big[:n, n:] = cl.A, cl.B[:, :nw]
    E = sla.expm(big * dt)
    Ad, Bd = E[:n, :n], E[:n, n:]
    I = np.eye(nw)
    AF, BF, CF, DF = (np.kron(I, X) for X in (Af, Bf, Cf, Df))
    A = np.block([[Ad, Bd @ CF], [np.zeros((AF.shape[0], n)), AF]])
    B = np.vstack([Bd @ DF, BF])
    P = sla.solve_discrete_lyapunov(A, B @ B.T, method="bilinear")
    rows = [cl.output_index(o) for o in ("tip_x", "tip_y", "tip_z")]
    Ct = np.hstack([cl.C[rows], np.zeros((3, AF.shape[0]))])
    return math.sqrt(np.trace(Ct @ P @ Ct.T))


def test_rms_matches_exact_discrete_expectation(whip, whip_v):
    # the gate realises |H_butter(jw)|^4 with the analog filter H(s)^2; the random test uses
    # the bilinear digital filter at 1 kHz, zero-order held.  Over the plant's band (< 50 Hz)
    # they differ by the ZOH droop and the warping, measured 0.07 %: allow 0.3 %
    assert whip_v.rms_closed_m == pytest.approx(_exact_discrete_rms(whip, WHIP_K), rel=3e-3)
    assert whip_v.rms_open_m == pytest.approx(_exact_discrete_rms(whip, None), rel=3e-3)


def test_rms_matches_time_domain_simulation(whip, whip_v):
    T, burn, dt = 40.0, 2.0, 1e-3
    d = random_disturbance(T + burn, dt, seed=7)
    r = simulate_closed_loop(whip, WHIP_K, t=d.t, disturbance=d)
    keep = d.t >= burn                              # closed loop settles in 0.6 s
    ms = np.mean(r.tip_norm[keep] ** 2)
    # statistical tolerance: for a Gaussian stationary z the time average of |z|^2 over T has
    # Var = (1/T) int Cov(|z(0)|^2, |z(t)|^2) dt = 4 tr(C X C') / T with
    # A X + X A' + P C' C P = 0 (P the stationary covariance of plant + filter)
    cl = closed_loop(whip, WHIP_K)
    Af, Bf, Cf = _disturbance_filter(2, 50.0, 1.0)
    n, nf = cl.A.shape[0], Af.shape[0]
    A = np.block([[cl.A, cl.B[:, :2] @ Cf], [np.zeros((nf, n)), Af]])
    B = np.vstack([np.zeros((n, Bf.shape[1])), Bf])
    rows = [cl.output_index(o) for o in ("tip_x", "tip_y", "tip_z")]
    Ct = np.hstack([cl.C[rows], np.zeros((3, nf))])
    P = sla.solve_continuous_lyapunov(A, -B @ B.T)
    X = sla.solve_continuous_lyapunov(A, -P @ Ct.T @ Ct @ P)
    # the gate solves its own (reduced, balanced) Lyapunov equation: two solutions of an
    # equation conditioned 2 |A| |P| / |B B'| ~ 1.4e10 on this loop (|BK| ~ 1e12) agree to
    # about eps cond = 3e-6 (measured 9e-9 .. 2.2e-7 across numpy 1.26 and 2.x); 10 eps cond
    cond = (2 * np.linalg.norm(A, "fro") * np.linalg.norm(P, "fro")
            / np.linalg.norm(B @ B.T, "fro"))
    assert np.trace(Ct @ P @ Ct.T) == pytest.approx(whip_v.rms_closed_m**2,
                                                    rel=10 * np.finfo(float).eps * cond)
    sd = math.sqrt(4.0 * np.trace(Ct @ X @ Ct.T) / T)
    # 4 sigma plus the 0.3 % filter approximation (on the mean square: 0.6 %)
    assert abs(ms - whip_v.rms_closed_m**2) < 4 * sd + 6e-3 * ms
    assert sd < 0.05 * ms                            # the check is not vacuous


def test_slack_probability_against_monte_carlo(whip, whip_v):
    # Gaussian force: P(f < -P0) = erfc(P0 / (sqrt 2 sigma)) / 2 with the gate's sigma
    p = whip_v.slack_probability
    assert p == pytest.approx(0.5 * erfc(3.0 / (math.sqrt(2) * whip_v.force_rms_N)), rel=1e-12)
    assert 0.2 < p < 0.3                             # the issue: "slack 25 % of the time"
    T, burn, dt = 40.0, 2.0, 1e-3
    d = random_disturbance(T + burn, dt, seed=11)
    r = simulate_closed_loop(whip, WHIP_K, t=d.t, disturbance=d)   # linear: slack not clipped
    frac = np.mean(r.slack[d.t >= burn])
    # variance of the time fraction of an indicator of a stationary Gaussian process:
    # Cov(1{f(0)<a}, 1{f(t)<a}) <= |rho(t)| p (1 - p) (Hermite expansion), so
    # Var <= p (1 - p) int |rho| dt / T, int over (-inf, inf); rho from the analytic model
    cl = closed_loop(whip, WHIP_K)
    Af, Bf, Cf = _disturbance_filter(2, 50.0, 1.0)
    n, nf = cl.A.shape[0], Af.shape[0]
    A = np.block([[cl.A, cl.B[:, :2] @ Cf], [np.zeros((nf, n)), Af]])
    B = np.vstack([np.zeros((n, Bf.shape[1])), Bf])
    c = np.hstack([cl.C[cl.output_index("force")], np.zeros(nf)])
    P = sla.solve_continuous_lyapunov(A, -B @ B.T)
    step = sla.expm(A * 2e-3)
    x, acf = P @ c, []
    for _ in range(5000):                            # 10 s: the correlation is gone by then
        acf.append(c @ x)
        x = step @ x
    acf = np.abs(np.array(acf)) / acf[0]
    assert acf[-100:].max() < 1e-3
    int_rho = 2.0 * 2e-3 * acf.sum()
    sd = math.sqrt(p * (1 - p) * int_rho / T)
    assert abs(frac - p) < 4 * sd + 0.01             # 0.01: Gaussian tails of a 1 N RMS fit
    assert sd < 0.05


# --------------------------------------------------------------------------- margins
def test_margins_against_dense_grid(whip, whip_v):
    # S = 1 / (1 - K G_yu) from the second-order FE frequency response (not the first-order
    # state space the gate uses) and K's own matrices
    assert whip.actuator.time_constant is None and whip.actuator.gain == 1.0
    Ak, Bk, Ck, _ = WHIP_K
    eye = np.eye(Ak.shape[0])

    def S(w):
        g = whip.full.frequency_response(w)[:, -1, -1]
        k = np.array([(Ck @ np.linalg.solve(1j * wi * eye - Ak, Bk))[0, 0] for wi in w])
        return 1.0 / (1.0 - k * g)

    # the peak of |S| is at w = 0 here (positive static feedback: |S(0)| = 4.59)
    w = np.concatenate([[0.0], np.logspace(-3, 4, 3000)])
    for f, mm in ((lambda s: s, whip_v.modulus_margin),
                  (lambda s: s - 0.5, whip_v.disk_margin)):
        a = np.abs(f(S(w)))
        i = int(np.argmax(a))
        fine = np.linspace(w[max(i - 1, 0)], w[i + 1], 1001)   # the peak lies in one cell
        peak = max(a[i], np.abs(f(S(fine))).max())
        # grid resolution: a cell is 0.5 % of w wide, the fine spacing 1e-5 w, against a
        # relative peak width >= 2 zeta ~ 1e-2: the sampled peak is off by < (1e-3)^2
        assert 1.0 / peak == pytest.approx(mm, rel=1e-6)
    # the guarantees of the disk margin
    al = whip_v.disk_margin
    assert whip_v.disk_gain_margin_db == pytest.approx(20 * np.log10((2 + al) / (2 - al)))
    assert whip_v.disk_phase_margin_deg == pytest.approx(np.degrees(2 * np.arctan(al / 2)))


# ---------------------------------------------------------------------- sampled loop
def _sampled_radius(G, K, dt, method):
    A, B, C, D = G.abcd
    Ap, Bp, Cp, Dp, _ = signal.cont2discrete((A, B[:, -1:], C[-1:], D[-1:, -1:]), dt, "zoh")
    Ak, Bk, Ck, Dk, _ = signal.cont2discrete(tuple(np.array(m, float) for m in K), dt, method)
    assert not Dp.any()
    top = np.hstack([Ap + Bp @ Dk @ Cp, Bp @ Ck])
    bot = np.hstack([Bk @ Cp, Ak])
    return np.max(np.abs(np.linalg.eigvals(np.vstack([top, bot]))))


def test_fast_pole_controller_unstable_sampled_loop(whip, whip_v):
    # the whip's nominal controller: poles at +277 and +45 rad/s and one at -5.1e6 rad/s
    assert whip_v.controller_unstable_poles == 2
    assert whip_v.controller_max_pole_real == pytest.approx(276.7, abs=0.5)
    assert whip_v.controller_fastest_pole_rad_s > 1e3 * whip_v.nyquist_rad_s
    assert whip_v.sampled_stable is False and whip_v.sampled_spectral_radius > 1.1
    assert whip_v.sampled_spectral_radius == pytest.approx(
        _sampled_radius(whip, WHIP_K, 1e-3, "zoh"), rel=1e-9)
    assert any("sampled loop unstable" in f for f in whip_v.failures)
    assert any("Nyquist" in f for f in whip_v.failures)
    vt = verify_controller(whip, WHIP_K, dt=1e-3, sampling="tustin", warn=False)
    assert vt.sampled_spectral_radius == pytest.approx(
        _sampled_radius(whip, WHIP_K, 1e-3, "bilinear"), rel=1e-9)


def test_fast_pole_pd_sampled_loop(mode):
    # a 70 rad/s position loop (kp = 1e4 N/m, critically damped): with the derivative filter
    # at 1e3 rad/s the ZOH-sampled loop at 1 kHz is stable; with the filter at 2e4 rad/s
    # (6x the 3142 rad/s Nyquist frequency) the ZOH controller differentiates over one sample,
    # its gain there is 20x too high and the sampled loop is unstable, though the continuous
    # loop is better damped; Tustin keeps it stable (the finding on the rods)
    slow, fast = _pd(1e4, 1e3), _pd(1e4, 2e4)
    v = verify_controller(mode, slow, dt=1e-3, warn=False)
    assert v.sampled_spectral_radius == pytest.approx(
        _sampled_radius(mode, slow, 1e-3, "zoh"), rel=1e-12)
    assert v.sampled_stable and v.stable
    with pytest.warns(DesignWarning, match="sampled loop unstable") as rec:
        vf = verify_controller(mode, fast, dt=1e-3)
    assert "Nyquist" in str(rec[0].message) and "Tustin" in str(rec[0].message)
    assert vf.stable and vf.modulus_margin > 0.9                  # continuous: fine
    assert vf.sampled_spectral_radius == pytest.approx(
        _sampled_radius(mode, fast, 1e-3, "zoh"), rel=1e-12)
    assert vf.sampled_spectral_radius > 1.1                         # measured 1.190
    vt = verify_controller(mode, fast, dt=1e-3, sampling="tustin", warn=False)
    assert vt.sampled_stable and vt.sampled_spectral_radius == pytest.approx(
        _sampled_radius(mode, fast, 1e-3, "bilinear"), rel=1e-12)


# ------------------------------------------------------------------- the rods
def test_paper_rod_as_stated_default_design_destabilises(paper_rod):
    with pytest.warns(DesignWarning, match="closed loop unstable") as rec:
        v = verify_controller(paper_rod, PAPER_ROD_K, dt=1e-3)
    assert "pole with real part" in str(rec[0].message)
    assert not v.stable and v.max_pole_real > 0.5       # measured +1.0 1/s (a real pole)
    assert v.controller_unstable_poles == 2 and not v.passed


def test_whip_nominal_design_numbers(whip_v):
    v = whip_v
    # the issue (loop_margins, 10 s simulation): GM 3.6 dB, PM 15 deg, impulse peak 0.256 vs
    # 0.216 m, compliance 3.1x, slack 25 %; measured 3.52 dB, 14.9 deg, 0.2568 vs 0.2170 m,
    # 3.04x, 23.7 % (Gaussian; the 10 s record counts 24.7 %)
    assert v.stable
    assert 3.2 < v.gain_margin_db < 3.9 and 13.5 < v.phase_margin_deg < 16.5
    assert v.impulse_peak_closed_m == pytest.approx(0.2568, rel=0.01)
    assert v.impulse_peak_open_m == pytest.approx(0.2170, rel=0.01)
    assert 2.9 < v.compliance_ratio < 3.2
    assert v.modulus_margin < 0.25 and v.disk_phase_margin_deg < 15.0
    assert v.rms_ratio < 1.0
    text = " | ".join(v.failures)
    for what in ("modulus margin", "static tip compliance", "impulse peak ratio",
                 "cable slack probability", "sampled loop unstable"):
        assert what in text
    assert "taut needs 12.6 N" in text                # 3 x 4.19 N RMS; the rod has 3 N
    assert not any("RMS ratio" in f for f in v.failures)


# ------------------------------------------------------------------- API and validation
def test_result_api(whip_v):
    d = whip_v.as_dict()
    assert d["passed"] is False and isinstance(d["failures"], list)
    assert d["targets"] == DESIGN_TARGETS and isinstance(d["rms_ratio"], float)
    assert repr(whip_v).startswith("ControllerVerification(passed=False, stable=True")
    assert "<table>" in whip_v._repr_html_()
    assert isinstance(whip_v, ControllerVerification)
    with pytest.raises(AttributeError):
        whip_v.rms_ratio = 0.0                       # frozen


def test_accepts_controller_forms(mode):
    from casbeam.lti import LTISystem

    K = _velocity_feedback()
    ref = verify_controller(mode, K, warn=False).rms_ratio
    for form in (LTISystem(*K), [np.array(m) for m in K],
                 type("Res", (), {"controller": LTISystem(*K)})()):
        assert verify_controller(mode, form, warn=False).rms_ratio == pytest.approx(ref)
    control = pytest.importorskip("control")
    assert verify_controller(mode, control.ss(*K), warn=False).rms_ratio == pytest.approx(ref)


def test_targets_override(mode):
    v = verify_controller(mode, 0.0, targets={"rms_ratio_max": None}, warn=False)
    assert v.passed and v.targets["rms_ratio_max"] is None
    v = verify_controller(mode, _velocity_feedback(), targets={"modulus_margin_min": 0.999},
                          warn=False)
    assert any(f.startswith("modulus margin") for f in v.failures)


@pytest.mark.parametrize("kwargs, err, text", [
    ({"dt": -1e-3}, ValueError, "dt"),
    ({"dt": "1 ms"}, TypeError, "dt"),
    ({"targets": {"rms": 1.0}}, ValueError, "unknown target 'rms'"),
    ({"targets": [0.5]}, TypeError, "targets"),
    ({"targets": {"rms_ratio_max": -1.0}}, ValueError, "rms_ratio_max"),
    ({"sampling": "foh"}, ValueError, "sampling"),
    ({"warn": 1}, TypeError, "warn"),
    ({"bandwidth": 0.0}, ValueError, "bandwidth"),
    ({"impulse_direction": "z"}, ValueError, "impulse_direction"),
])
def test_bad_input(mode, kwargs, err, text):
    with pytest.raises(err, match=text):
        verify_controller(mode, 0.0, **kwargs)


def test_bad_plant_and_controller(mode):
    with pytest.raises(TypeError, match="plant must be a BeamPlant"):
        verify_controller("rod", 0.0)
    with pytest.raises(TypeError, match="K must be a controller"):
        verify_controller(mode, None)
    with pytest.raises(TypeError, match="K must be a controller"):
        verify_controller(mode, "K")
    with pytest.raises(ValueError, match="1 input"):
        verify_controller(mode, ([[-1.0]], [[1.0, 1.0]], [[1.0]], [[0.0, 0.0]]))
    no_tip = plant_from_arrays([[1.0]], [[1.0]], [[1.0]], [1.0], [[1.0]])
    with pytest.raises(ValueError, match="no tip displacement output"):
        verify_controller(no_tip, 0.0)


def test_impulse_peak_tolerance_lets_a_weak_controller_pass(mode):
    # the first swing after a tip impulse is set by inertia before the loop acts: a slight
    # softening (K = +0.05 N/m on 50 N/m) raises it by ~0.05 %, within the 1 % tolerance;
    # a 20 % softening raises it by ~12 % and fails
    assert DESIGN_TARGETS["impulse_peak_ratio_max"] == 1.01
    v = verify_controller(mode, 0.05, warn=False)
    assert 1.0 < v.impulse_peak_ratio < 1.01
    assert not any("impulse peak" in f for f in v.failures)
    v = verify_controller(mode, 10.0, warn=False)
    assert v.stable and v.impulse_peak_ratio > 1.05
    assert any("impulse peak ratio" in f for f in v.failures)
