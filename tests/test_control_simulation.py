"""Tests of casbeam.control (simulation, disturbances, metrics, the paper case): linear and nonlinear paths, disturbances, metrics, paper case."""

from __future__ import annotations

import numpy as np
import pytest

from casbeam.errors import CasbeamError
from casbeam.control import (
    PAPER_TARGETS,
    band_limited_noise,
    closed_loop,
    design_controller,
    h2_norm,
    impulse_disturbance,
    paper_design_case,
    random_disturbance,
    series_disturbance,
    settling_time,
    simulate_closed_loop,
    simulate_linear,
)
from casbeam.control import Actuator, DesignWeights, RayleighDamping, plant_from_arrays

# ----------------------------------------------------------------------------- small plants
_m, _k = 0.7, 250.0
_DAMP = RayleighDamping(sigma=0.3, tau=2e-3)


def _one_mode(actuator=None, pretension=None):
    return plant_from_arrays([[_m]], [[_k]], [[1.0]], [1.0], [[1.0]], damping=_DAMP,
                             actuator=actuator, output_names=("tip_y",),
                             disturbance_names=("y",), pretension=pretension)


def _two_mass(actuator=None, pretension=0.5):
    M = np.diag([1.0, 0.5])
    K = np.array([[300.0, -100.0], [-100.0, 100.0]])
    return plant_from_arrays(M, K, [[0.0], [1.0]], [0.0, 1.0], [[0.0, 1.0]], actuator=actuator,
                             output_names=("tip_y",), disturbance_names=("y",),
                             pretension=pretension)


def _derivative_controller(p=100.0, c=2.0):
    """u = -c p s / (s + p) y: filtered velocity feedback (stabilising, collocated)."""
    return ([[-p]], [[1.0]], [[c * p * p]], [[-c * p]])


# ----------------------------------------------------------------------------- linear path
def test_impulse_matches_analytic_damped_mode():
    G = _one_mode()
    c = _DAMP.sigma * _m + _DAMP.tau * _k
    wn = np.sqrt(_k / _m)
    zeta = c / (2 * np.sqrt(_k * _m))
    wd = wn * np.sqrt(1 - zeta**2)
    t = np.arange(0, 3.0, 1e-3)
    r = simulate_closed_loop(G, None, t=t, disturbance=impulse_disturbance("y", 2.5))
    exact = 2.5 / (_m * wd) * np.exp(-zeta * wn * t) * np.sin(wd * t)
    # the ZOH recursion is exact for zero input: only round-off accumulates (~N eps)
    assert np.max(np.abs(r.tip[:, 1] - exact)) <= 1e-8 * np.max(np.abs(exact))


def test_free_response_from_initial_displacement():
    G = _one_mode()
    c = _DAMP.sigma * _m + _DAMP.tau * _k
    wn = np.sqrt(_k / _m)
    zeta = c / (2 * np.sqrt(_k * _m))
    wd = wn * np.sqrt(1 - zeta**2)
    t = np.linspace(0.0, 2.0, 4001)
    r = simulate_linear(G.abcd, t, x0=[1e-2, 0.0])
    exact = 1e-2 * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    assert np.max(np.abs(r.y[:, 0] - exact)) <= 1e-8 * 1e-2


def test_step_response_zoh_exact():
    # constant input: ZOH is exact, x(t) = F/k [1 - e^(-zeta wn t)(cos wd t + ...)]
    G = _one_mode()
    c = _DAMP.sigma * _m + _DAMP.tau * _k
    wn = np.sqrt(_k / _m)
    zeta = c / (2 * np.sqrt(_k * _m))
    wd = wn * np.sqrt(1 - zeta**2)
    t = np.linspace(0, 5.0, 2001)
    F = np.zeros((t.size, 2))
    F[:, 0] = 3.0
    r = simulate_linear(G.abcd, t, F)
    exact = 3.0 / _k * (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t)
                                                      + zeta * wn / wd * np.sin(wd * t)))
    assert np.max(np.abs(r.y[:, 0] - exact)) <= 1e-8 * 3.0 / _k


def test_closed_loop_matches_independent_lft():
    from casbeam import lti
    G = _two_mass(actuator=Actuator(time_constant=0.01))
    K = _derivative_controller()
    cl = closed_loop(G, K)
    ref = lti.lft(G.abcd, K, 1, 1)  # w -> z (tip_y), a different implementation
    w = np.array([0.5, 10.0, 20.0, 300.0])
    A, B, C, D = cl.subsystem(["w_y"], ["tip_y"])
    H1 = np.array([C @ np.linalg.solve(1j * wi * np.eye(A.shape[0]) - A, B) + D for wi in w])
    H2 = np.array([ref.C @ np.linalg.solve(1j * wi * np.eye(ref.A.shape[0]) - ref.A, ref.B)
                   + ref.D for wi in w])
    assert np.max(np.abs(H1 - H2[:, :1, :1])) <= 1e-10 * np.max(np.abs(H2))


def test_h2_norm_single_mode_analytic():
    G = _one_mode()
    c = _DAMP.sigma * _m + _DAMP.tau * _k
    A, B, C, D = G.abcd
    # ||1 / (m s^2 + c s + k)||_2^2 = 1 / (2 c k)
    assert h2_norm((A, B[:, :1], C[:1], D[:1, :1])) == pytest.approx(np.sqrt(1 / (2 * c * _k)),
                                                                      rel=1e-10)


# ----------------------------------------------------------------------------- nonlinear path
@pytest.mark.parametrize("integrator", ["exact", "radau"])
def test_nonlinear_without_nonlinearity_equals_linear(integrator):
    G = _two_mass(actuator=Actuator(time_constant=0.01))
    K = _derivative_controller()
    t = np.arange(0, 1.0, 1e-3)
    for dist in (impulse_disturbance("y"),
                 random_disturbance(t[-1], 1e-3, directions=("y",), seed=4)):
        lin = simulate_closed_loop(G, K, t=t, disturbance=dist)
        nl = simulate_closed_loop(G, K, t=t, disturbance=dist, nonlinear=True,
                                  saturate=False, integrator=integrator)
        # Radau with rtol 1e-8 / atol 1e-12 on each 1 ms hold interval: the global
        # error stays far below 1e-6 of the peak (measured ~1e-13); the exact
        # integrator has a single piece here and differs by round-off only
        scale = np.max(np.abs(lin.tip))
        assert np.max(np.abs(nl.tip - lin.tip)) <= 1e-6 * scale
        assert np.max(np.abs(nl.force - lin.force)) <= 1e-6 * np.max(np.abs(lin.force))


@pytest.mark.parametrize("lag", [None, 0.01])
def test_exact_switching_matches_radau_with_dead_zone_and_slack(lag):
    G = _two_mass(actuator=Actuator(dead_zone=0.2, time_constant=lag), pretension=0.05)
    K = _derivative_controller()
    t = np.arange(0, 0.6, 1e-3)
    dist = random_disturbance(t[-1], 1e-3, rms=1.0, directions=("y",), seed=1)
    ex = simulate_closed_loop(G, K, t=t, disturbance=dist, nonlinear=True)
    ra = simulate_closed_loop(G, K, t=t, disturbance=dist, nonlinear=True, integrator="radau")
    lin = simulate_closed_loop(G, K, t=t, disturbance=dist)
    assert ex.stats["n_switches"] > 3 and ex.slack_fraction > 0.1
    # the nonlinearity matters (tens of % of the response) ...
    assert np.max(np.abs(ex.tip - lin.tip)) > 0.1 * np.max(np.abs(lin.tip))
    # ... and two independent integrators (exact pieces with located switches vs
    # Radau with events, rtol 1e-8) agree to well below 1e-6 (measured ~1e-9)
    assert np.max(np.abs(ex.tip - ra.tip)) <= 1e-6 * np.max(np.abs(ra.tip))
    assert np.max(np.abs(ex.force - ra.force)) <= 1e-6 * np.max(np.abs(ra.force))



@pytest.mark.parametrize("lag", [None, 0.01])
def test_exact_switching_expm_fallback_matches_modal_path(lag, monkeypatch):
    """The switching integrator's two ways of locating a crossing agree: closed-form modal
    flows (the default) and matrix exponentials (used when the eigenvectors are
    ill-conditioned, forced here).  Both integrate the same pieces exactly, so they differ by
    round-off in the switching times only: 1e-10 of the peak (measured ~1e-13)."""
    from casbeam.control import _nonlinear

    G = _two_mass(actuator=Actuator(dead_zone=0.2, time_constant=lag), pretension=0.05)
    K = _derivative_controller()
    t = np.arange(0, 0.6, 1e-3)
    dist = random_disturbance(t[-1], 1e-3, rms=1.0, directions=("y",), seed=1)
    ex = simulate_closed_loop(G, K, t=t, disturbance=dist, nonlinear=True)
    init = _nonlinear._Region.__init__

    def no_modal(self, *args, **kwargs):
        init(self, *args, **kwargs)
        self.ok_eig = False

    monkeypatch.setattr(_nonlinear._Region, "__init__", no_modal)
    fb = simulate_closed_loop(G, K, t=t, disturbance=dist, nonlinear=True)
    assert fb.stats["n_switches"] == ex.stats["n_switches"] > 3
    assert np.max(np.abs(fb.tip - ex.tip)) <= 1e-10 * np.max(np.abs(ex.tip))
    assert np.max(np.abs(fb.force - ex.force)) <= 1e-10 * np.max(np.abs(ex.force))

def test_dead_zone_and_slack_clip():
    dz = 0.2
    G = _two_mass(actuator=Actuator(dead_zone=dz), pretension=0.05)
    K = _derivative_controller()
    t = np.arange(0, 0.6, 1e-3)
    dist = random_disturbance(t[-1], 1e-3, rms=1.0, directions=("y",), seed=1)
    nl = simulate_closed_loop(G, K, t=t, disturbance=dist, nonlinear=True, saturate=True)
    lin = simulate_closed_loop(G, K, t=t, disturbance=dist)
    inside = np.abs(nl.command) < dz / 2
    assert inside.any() and (~inside).any()
    # ideal actuator: no force inside the dead zone, g (|u| - dz/2) sign(u) outside,
    # clipped so the cable never pushes (tension >= 0)
    assert np.all(nl.force[inside] == 0.0)
    expect = np.maximum(np.sign(nl.command) * np.maximum(np.abs(nl.command) - dz / 2, 0), -0.05)
    assert np.allclose(nl.force, expect, atol=1e-12)
    assert nl.tension.min() >= -1e-12
    assert nl.slack_fraction > 0 and lin.slack_fraction > 0
    assert nl.stats["n_switches"] > 0


def test_full_order_fe_nonlinear_equals_linear_short():
    casbeam = pytest.importorskip("casbeam")
    G = casbeam.paper_plant("as_stated", outputs=("tip_x", "tip_y"))
    _, syn = design_controller(G, method="riccati")
    t = np.arange(0, 0.05, 1e-3)
    lin = simulate_closed_loop(G, syn.controller, t=t, disturbance=impulse_disturbance("y"))
    imp = impulse_disturbance("y")
    nl = simulate_closed_loop(G, syn.controller, t=t, disturbance=imp, nonlinear=True,
                              saturate=False, integrator="radau")
    ex = simulate_closed_loop(G, syn.controller, t=t, disturbance=imp, nonlinear=True,
                              saturate=False)
    # stiff full-order plant (poles to ~-1e7 1/s): Radau still matches the exact path
    assert np.max(np.abs(nl.tip - lin.tip)) <= 1e-5 * np.max(np.abs(lin.tip))
    assert np.max(np.abs(ex.tip - lin.tip)) <= 1e-10 * np.max(np.abs(lin.tip))


# ----------------------------------------------------------------------------- disturbances
def test_band_limited_noise_rms_seed_and_band():
    w = band_limited_noise(20000, 1e-3, n_channels=2, rms=1.3, bandwidth=40.0, seed=11)
    assert np.allclose(np.sqrt(np.mean(w**2, axis=0)), 1.3, rtol=1e-12)  # rescaled exactly
    assert np.array_equal(w, band_limited_noise(20000, 1e-3, n_channels=2, rms=1.3,
                                                bandwidth=40.0, seed=11))
    other = band_limited_noise(20000, 1e-3, n_channels=2, rms=1.3, bandwidth=40.0, seed=12)
    assert not np.allclose(w, other)
    # independent channels: sample correlation ~ 1/sqrt(N_eff) ~ 0.03
    assert abs(np.corrcoef(w[:, 0], w[:, 1])[0, 1]) < 0.1
    spec = np.abs(np.fft.rfft(w[:, 0]))**2
    f = np.fft.rfftfreq(w.shape[0], 1e-3)
    # 4th-order Butterworth run twice: -48 dB/octave beyond the cut-off
    assert spec[f > 80.0].sum() / spec.sum() < 1e-3


def test_random_disturbance_grid():
    d = random_disturbance(2.0, 1e-3, rms=1.0, directions=("x", "y"), seed=0)
    assert d.t.size == 2001 and d.values.shape == (2001, 2)
    assert np.allclose(np.sqrt(np.mean(d.values**2, axis=0)), 1.0, rtol=1e-12)


def test_series_disturbance_superposition():
    G = _one_mode()
    t = np.arange(0, 1.0, 1e-3)
    f = np.sin(7 * t)
    r1 = simulate_closed_loop(G, None, t=t, disturbance=series_disturbance(t, f, ("y",)))
    r2 = simulate_closed_loop(G, None, t=t, disturbance=series_disturbance(t, 2 * f, ("y",)))
    assert np.allclose(r2.tip, 2 * r1.tip, rtol=0, atol=1e-15)


def test_settling_time_definition():
    t = np.linspace(0, 10, 100001)
    assert settling_time(t, np.exp(-2 * t)) == pytest.approx(np.log(50) / 2, abs=1e-4)
    y = np.exp(-t) * np.cos(30 * t)
    ts = settling_time(t, y)
    assert np.all(np.abs(y[t > ts]) <= 0.02) and abs(y[t == ts][0]) > 0.02


# ----------------------------------------------------------------------------- bad input
def test_bad_inputs():
    G = _one_mode()
    t = np.arange(0, 0.1, 1e-3)
    with pytest.raises(ValueError, match="uniform"):
        simulate_closed_loop(G, None, t=np.array([0.0, 0.1, 0.3]),
                             disturbance=impulse_disturbance())
    with pytest.raises(ValueError, match="direction"):
        impulse_disturbance("q")
    with pytest.raises(ValueError, match="not a disturbance input"):
        simulate_closed_loop(G, None, t=t, disturbance=impulse_disturbance("x"))
    with pytest.raises(ValueError, match="grid"):
        simulate_closed_loop(G, None, t=t,
                             disturbance=series_disturbance(t[:50], np.ones(50), ("y",)))
    with pytest.raises(ValueError, match="bandwidth"):
        band_limited_noise(100, 1e-3, bandwidth=600.0)
    with pytest.raises(ValueError, match="rms"):
        band_limited_noise(100, 1e-3, rms=-1.0)
    with pytest.raises(ValueError, match="1 input"):
        closed_loop(G, ([[-1.0]], [[1.0, 1.0]], [[1.0]], [[0.0, 0.0]]))
    with pytest.raises(TypeError, match="BeamPlant"):
        closed_loop("plant", None)
    with pytest.raises(ValueError, match="shape"):
        series_disturbance(t, np.ones((t.size, 3)), ("x", "y"))
    with pytest.raises(CasbeamError, match="overflow|unstable"):
        simulate_linear(([[5.0]], [[0.0]], [[1.0]], [[0.0]]), np.arange(0, 200.0, 1.0),
                        x0=[1e300])
    with pytest.raises(ValueError, match="method"):
        design_controller(G, method="magic")
    with pytest.raises(ValueError, match="integrator"):
        simulate_closed_loop(G, None, t=t, disturbance=impulse_disturbance(), nonlinear=True,
                             integrator="euler")


# ----------------------------------------------------------------------------- paper case
@pytest.fixture(scope="module")
def stated():
    """As-stated config-2 designs (cached: built once for the module)."""
    return {m: paper_design_case("as_stated", m, random_duration=6.0) for m in ("riccati", "lmi")}


def test_as_stated_case_numbers(stated):
    r = stated["riccati"]
    # the paper's data verbatim: open loop settles in ~3.3 s (independent model: 3.3 s)
    assert 3.0 < r.settling_time_open_s < 3.6
    assert r.stable and r.settling_time_closed_s < 0.5 * r.settling_time_open_s
    # one in-line sensor cannot separate X and Y forces: the ratio stays near 0.4
    assert 0.3 < r.rms_ratio < 0.5
    # the weighted norm falls a lot; gamma is certified by an independent norm
    assert r.closed_loop_weighted_norm <= r.gamma * (1 + 1e-6)
    assert r.gamma < 0.1 * r.open_loop_weighted_norm
    # the design model keeps the first two in-plane modes
    assert np.allclose(r.design_modes_rad_s, r.problem.plant.omega_full[
        r.problem.plant.mode_planes == "in-plane"][:2])
    lmi = stated["lmi"]
    # both synthesis methods give full-order-stable designs; the LMI gamma cannot beat the
    # Riccati optimum (bisection to 1e-6) by more than the SDP accuracy
    assert lmi.stable and lmi.settling_time_closed_s < 0.5 * lmi.settling_time_open_s
    assert lmi.gamma >= r.gamma * (1 - 1e-3)
    assert lmi.closed_loop_weighted_norm <= lmi.gamma * (1 + 1e-6)
    d = r.as_dict()
    assert {"gamma", "settling_time_open_s", "settling_time_closed_s", "rms_ratio",
            "min_pretension_taut_N"} <= set(d)


def test_spillover_is_visible():
    import casbeam

    G = casbeam.paper_plant("as_stated", outputs=("tip_x", "tip_y"))
    W = DesignWeights(control_dc=0.03, control_crossover=200.0, control_hf=30.0)
    prob, syn = design_controller(G, weights=W, method="riccati")
    # stable on the 2-mode design model, unstable on the full FE plant: spillover
    assert closed_loop(prob.design, syn.controller, full_order=False).is_stable()
    assert not closed_loop(G, syn.controller).is_stable()


@pytest.fixture(scope="module")
def reproduced():
    """As-reproduced config-2 designs, both methods (cached for the module)."""
    return {m: paper_design_case("as_reproduced", m) for m in ("riccati", "lmi")}


@pytest.mark.parametrize("method", ["riccati", "lmi"])
def test_as_reproduced_targets(reproduced, method):
    r = reproduced[method]
    # the targets, full-order plant (spillover included)
    assert r.stable
    assert r.settling_time_open_s > PAPER_TARGETS["settling_time_open_s_min"]
    assert r.settling_time_closed_s <= PAPER_TARGETS["settling_time_closed_s_max"]
    assert r.rms_ratio <= PAPER_TARGETS["rms_ratio_max"]
    assert all(r.meets_targets.values())
    # independent model of the issue: open loop settles in about 5.4 s
    assert 5.0 < r.settling_time_open_s < 6.0
    # the design modes are the model's first two in-plane modes (paper: 36.2, 152 rad/s)
    assert r.design_modes_rad_s[0] == pytest.approx(36.2, rel=0.1)
    assert r.design_modes_rad_s[1] == pytest.approx(152.0, rel=0.1)
    # with the paper's 0.98 N the cable would go slack: the controller needs more tension
    assert r.slack_fraction > 0.05 and r.min_pretension_taut_N > 0.98
    # the vibration controller must not degrade static tip positioning
    assert r.dc_compliance_closed <= r.dc_compliance_open
    assert r.hinf_norm < r.hinf_norm_open and r.h2_norm < r.h2_norm_open


def test_as_reproduced_lmi_vs_riccati(reproduced):
    ric, lmi = reproduced["riccati"], reproduced["lmi"]
    # the Riccati bisection (tol 1e-6) is the optimum; the LMI cannot beat it beyond the
    # SDP accuracy, and its certified gamma holds on an independently computed norm
    assert lmi.gamma >= ric.gamma * (1 - 1e-3)
    assert lmi.closed_loop_weighted_norm <= lmi.gamma * (1 + 1e-6)
    assert ric.closed_loop_weighted_norm <= ric.gamma * (1 + 1e-6)


# ----------------------------------------------------------------------------- margins, sweeps
def test_loop_margins_analytic_single_mode():
    from casbeam.control import loop_margins

    G = _one_mode()
    c = _DAMP.sigma * _m + _DAMP.tau * _k
    kg = 400.0
    # static gain u = -kg y: L = kg / (k - m w^2 + j c w)
    K = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[-kg]])
    gm, pm, mm = loop_margins(G, K)
    # |L| = 1: (k - m w^2)^2 + c^2 w^2 = kg^2, a quadratic in w^2
    a, b, cc = _m**2, c**2 - 2 * _k * _m, _k**2 - kg**2
    w2 = (-b + np.sqrt(b * b - 4 * a * cc)) / (2 * a)
    w = np.sqrt(w2)
    phase = np.degrees(np.arctan2(c * w, _k - _m * w2))
    assert gm == np.inf  # a second-order loop never reaches -180 deg
    # grid interpolation of the crossing (6000 log points): well below 0.1 deg
    assert pm == pytest.approx(180.0 - phase, abs=0.1)
    ww = np.linspace(0.1, 200.0, 400001)
    L = kg / (_k - _m * ww**2 + 1j * c * ww)
    # modulus margin is exact (H-infinity norm of S); the dense grid brackets it from above
    assert mm <= np.min(np.abs(1 + L)) * (1 + 1e-9)
    assert mm == pytest.approx(np.min(np.abs(1 + L)), rel=1e-4)


def test_loop_margins_gain_margin_third_order():
    from scipy.optimize import brentq

    from casbeam.control import loop_margins

    G = _one_mode()
    c = _DAMP.sigma * _m + _DAMP.tau * _k
    kg, p = 20.0, 20.0
    K = ([[-p]], [[1.0]], [[-kg * p]], [[0.0]])  # u = -kg p/(s+p) y
    gm, _, _ = loop_margins(G, K)

    def L(w):
        return kg * p / (1j * w + p) / (_k - _m * w**2 + 1j * c * w)

    w180 = brentq(lambda w: L(w).imag, 19.0, 100.0)  # phase crossover, found independently
    assert L(w180).real < 0
    assert gm == pytest.approx(20 * np.log10(1 / abs(L(w180))), abs=0.02)


def test_robustness_sweep_consistent_with_case(reproduced):
    from casbeam.control import robustness_sweep

    r = reproduced["riccati"]
    rb = robustness_sweep(r.controller, variant="as_reproduced", configs=(2,))
    assert rb.labels == ("config 2",) and rb.all_stable
    # same plant, controller and impulse: identical settling time (window 6 s vs 8 s)
    assert rb.settling_time_closed_s[0] == pytest.approx(r.settling_time_closed_s, abs=1e-12)
    assert rb.gain_margin_db[0] > 6.0 and rb.phase_margin_deg[0] > 45.0
    assert 0.5 < rb.modulus_margin[0] <= 1.0
    assert "config 2" in rb.table()


def test_plot_functions_draw_the_responses(reproduced):
    mpl = pytest.importorskip("matplotlib")
    mpl.use("Agg")
    import matplotlib.pyplot as plt

    from casbeam.control import plot_impulse, plot_random, plot_singular_values, plot_weights

    r = reproduced["riccati"]
    fig, axs = plt.subplots(2, 2)
    assert plot_weights(r.problem.weights, axs[0, 0], plant=r.problem.design) is axs[0, 0]
    plot_singular_values(r, axs[0, 1], omega=np.logspace(0, 3, 200))
    ax = plot_impulse(r, axs[1, 0])
    closed = ax.get_lines()[1].get_ydata()
    assert np.allclose(closed, r.responses["impulse_closed"].tip_norm * 1e3)
    ax = plot_random(r, axs[1, 1])
    assert len(ax.get_lines()) == 2
    # the singular-value peak of the open loop matches the independent H-inf norm (m/N)
    sv_open = axs[0, 1].get_lines()[0].get_ydata()
    assert np.max(sv_open) <= r.hinf_norm_open * (1 + 1e-9)
    plt.close(fig)
    assert plot_impulse(r).figure is not None
    plt.close("all")


def test_sensor_noise_reproducible_and_scaled():
    from casbeam.control import Sensor

    G = _two_mass()
    Gn = type(G)(**{**G.__dict__, "sensor": Sensor(noise_rms=1e-3)})
    K = _derivative_controller()
    t = np.arange(0, 0.5, 1e-3)
    dist = series_disturbance(t, np.zeros(t.size), ("y",))
    a = simulate_closed_loop(Gn, K, t=t, disturbance=dist, noise_seed=3)
    b = simulate_closed_loop(Gn, K, t=t, disturbance=dist, noise_seed=3)
    c = simulate_closed_loop(Gn, K, t=t, disturbance=dist, noise_seed=4)
    quiet = simulate_closed_loop(Gn, K, t=t, disturbance=dist)  # no seed: noise off
    assert np.array_equal(a.tip, b.tip) and not np.allclose(a.tip, c.tip)
    assert np.all(quiet.tip == 0.0)
    # linear in the noise: doubling its RMS doubles the response (same seed)
    G2 = type(G)(**{**G.__dict__, "sensor": Sensor(noise_rms=2e-3)})
    d = simulate_closed_loop(G2, K, t=t, disturbance=dist, noise_seed=3)
    assert np.allclose(d.tip, 2 * a.tip, rtol=1e-12, atol=1e-18)


def test_as_reproduced_clipped_cable():
    r = paper_design_case("as_reproduced", "riccati", random_duration=3.0, clipped=True)
    rc = r.responses["random_clipped"]
    # the cable can only pull: the applied force never goes below -pretension
    assert rc.force.min() >= -r.pretension_N - 1e-12
    assert rc.tension.min() >= -1e-12
    assert 0.05 < r.extra["slack_fraction_clipped"] < 0.9
    # losing the pull half of the time costs performance but the loop keeps working
    assert r.rms_ratio < r.extra["rms_ratio_clipped"] < 1.0
    assert {"rms_ratio_clipped", "slack_fraction_clipped"} <= set(r.as_dict())
