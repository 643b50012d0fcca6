"""The control workflow for any rod: derived weights, named results, sweeps, plots, reprs.

Independent references: dimensional analysis (a stiffness/mass rescaling of the plant leaves
the weighted H-infinity problem unchanged when the weights are derived from the plant), the
paper's hand-tuned weights, a tension-independent plant for which the minimum taut pretension
is the peak negative cable force of its one design, and python-control's signal names.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import casbeam as cb

CARBON = cb.TaperedBeam(length=2.0, d_root=0.012, d_tip=0.004, E=120e9, rho=1600.0)
CARBON_CABLE = cb.Cable(anchor=(0.08, -0.48), tension=5.0)


@pytest.fixture(scope="module")
def carbon():
    G = cb.rod_plant(CARBON, CARBON_CABLE, tip_mass=0.02)
    design = cb.design_controller(G)
    return G, design, cb.evaluate_design(G, design, t_impulse=4.0, random_duration=6.0)


def _chain(k_scale=1.0, m_scale=1.0, pretension=None):
    """A 4-mass chain clamped at one end, force and sensor at the free end (collocated)."""
    n = 4
    K = np.zeros((n, n))
    for i in range(n):
        K[i, i] += 400.0
        if i + 1 < n:
            K[i, i] += 400.0
            K[i, i + 1] = K[i + 1, i] = -400.0
    M = np.diag([1.0, 0.8, 0.6, 0.3])
    e = np.zeros(n)
    e[-1] = 1.0
    return cb.plant_from_arrays(m_scale * M, k_scale * K, e.reshape(n, 1), e, e.reshape(1, n),
                                damping=cb.ModalDamping(0.01), output_names=("tip_y",),
                                disturbance_names=("y",), pretension=pretension)


# ----------------------------------------------------------------------------- derived weights
def test_derived_weights_reproduce_the_paper_tuned_set():
    # the ratios of derive_weights were read off the tuned as-reproduced design; rebuilt from
    # the plant they must land within 15 % of it (measured: 0-15 %, the Wp DC being the
    # largest, 34.4 vs 30 /m)
    W = cb.derive_weights(cb.paper_plant())
    P = cb.paper_weights()
    for k in ("perf_dc", "perf_crossover", "control_dc", "control_crossover", "control_hf",
              "noise"):
        assert getattr(W, k) == pytest.approx(getattr(P, k), rel=0.15), k
    assert W.performance_outputs == ("tip_x", "tip_y")
    assert W.source.startswith("derived from the rod's modes") and "155" in W.source


@pytest.mark.parametrize("k_scale, m_scale", [(9.0, 1.0), (1.0, 0.25), (0.01, 3.0)])
def test_derived_design_is_invariant_under_rescaling(k_scale, m_scale):
    # K -> a K, M -> b M with constant modal damping gives G(s) -> G(s / sqrt(a/b)) / a: the
    # derived weights follow (crossovers x sqrt(a/b), Wp DC x a, Wu DC unchanged, noise / a),
    # so the weighted problem is the same up to a frequency scaling and its optimal gamma
    # must not change.  Tolerance 1e-5: the bisection of hinfsyn stops at a relative gap of
    # about 1e-6 of gamma on each problem.
    base, scaled = _chain(), _chain(k_scale, m_scale)
    pb, rb = cb.design_controller(base, n_modes=4, yardstick=False)
    ps, rs = cb.design_controller(scaled, n_modes=4, yardstick=False)
    f = np.sqrt(k_scale / m_scale)
    Wb, Ws = pb.weights, ps.weights
    assert Ws.perf_crossover == pytest.approx(f * Wb.perf_crossover, rel=1e-10)
    assert Ws.control_crossover == pytest.approx(f * Wb.control_crossover, rel=1e-10)
    assert Ws.perf_dc == pytest.approx(k_scale * Wb.perf_dc, rel=1e-10)
    assert Ws.control_dc == pytest.approx(Wb.control_dc, rel=1e-10)
    assert ps.open_loop_norm == pytest.approx(pb.open_loop_norm, rel=1e-8)
    assert rs.gamma == pytest.approx(rb.gamma, rel=1e-5)


def test_carbon_rod_gets_a_meaningful_design(carbon):
    # the case: a 2 m carbon rod.  The automatic design: stable on the full-order
    # plant, RMS ratio well below 1 within the 5 N pretension's force budget (measured 0.42)
    # and better than the paper's tuned set applied blindly (measured 0.63), settling
    # shortened at least 3x (3.4 s -> 0.59 s)
    G, (prob, res), ev = carbon
    assert ev.stable and ev.weights_source.startswith("automatic design")
    assert "derived from the rod's modes" in ev.weights_source
    assert ev.rms_ratio < 0.45
    assert ev.settling_time_closed_s < ev.settling_time_open_s / 3
    assert ev.gain_margin_db > 3.0 and ev.phase_margin_deg > 30.0
    paper = cb.evaluate_design(G, cb.design_controller(G, weights=cb.paper_weights()),
                               margins=False, t_impulse=1.0, random_duration=6.0)
    assert ev.rms_ratio < paper.rms_ratio
    assert "automatic design" in repr(ev) and "\n" not in repr(ev)


def test_evaluation_is_named_and_still_unpacks(carbon):
    G, (prob, res), ev = carbon
    m, resp = ev
    assert m is ev.metrics and resp is ev.responses
    assert ev.rms_ratio == m.rms_ratio and ev.as_dict()["rms_ratio"] == m.rms_ratio
    # the margins are those of loop_margins (same function, same plant): identical
    gm, pm, mm = cb.loop_margins(G, res.controller)
    assert (ev.gain_margin_db, ev.phase_margin_deg, ev.modulus_margin) == (gm, pm, mm)
    with pytest.raises(AttributeError):
        ev.no_such_metric


# ----------------------------------------------------------------------------- sweeps, any rod
def test_sweep_and_schedule_take_a_users_rod(carbon):
    G, (prob, res), _ = carbon
    rs = cb.robustness_sweep((prob, res), rod=CARBON, cable=CARBON_CABLE, tip_mass=0.02,
                             tensions=(5.0, 8.0), t_impulse=3.0, random_duration=3.0)
    assert rs.labels == ("P=5 N", "P=8 N") and rs.tensions_N.tolist() == [5.0, 8.0]
    # at its own tension the sweep rebuilds exactly the design's plant: same closed loop as
    # evaluate_design on G (the random test is shorter, so compare stability and margins)
    gm, pm, _ = cb.loop_margins(G, res.controller)
    assert rs.stable[0] and rs.gain_margin_db[0] == pytest.approx(gm, rel=1e-9)
    sc = cb.tension_schedule([3.0, 8.0], rod=CARBON, cable=CARBON_CABLE, tip_mass=0.02,
                             random_duration=2.0)
    assert sc.all_stable and all(m.rms_ratio < 0.5 for m in sc.metrics)
    assert "tensions" in repr(sc)


def test_min_pretension_of_a_tension_independent_plant_is_its_peak_force():
    # a plant that does not change with tension has one design; the cable stays taut iff
    # P >= max(-f_a) of that design, so the bisection must bracket that force: the answer
    # hi satisfies F <= hi <= F / (1 - rtol)
    rtol = 0.01
    G = _chain(pretension=1.0)
    # all 4 modes in the design model: with 2 the chain's close modes spill over (unstable)
    W = cb.derive_weights(G, n_modes=4)       # the static force scale: tension-independent
    ev = cb.evaluate_design(G, cb.design_controller(G, weights=W, n_modes=4), margins=False,
                            t_impulse=1.0, random_duration=6.0)
    F = ev.min_pretension_taut_N
    assert ev.stable and 0.1 < F < 10.0
    pr = cb.min_pretension_taut(plant_factory=lambda p: _chain(pretension=p), start=F / 10,
                                rtol=rtol, n_modes=4)
    assert pr.converged
    assert F <= pr.tension_N <= F / (1 - rtol)
    assert pr.rms_ratio == pytest.approx(ev.rms_ratio, rel=1e-12)


def test_sweeps_reject_bad_sources():
    K = ([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(TypeError, match="cable"):
        cb.robustness_sweep(K, rod=CARBON, tensions=(1.0,))
    with pytest.raises(ValueError, match="configs"):
        cb.robustness_sweep(K, rod=CARBON, cable=CARBON_CABLE, configs=(2,))
    with pytest.raises(ValueError, match="rod"):
        cb.tension_schedule([1.0], rod="carbon")
    with pytest.raises(TypeError, match="plant_factory"):
        cb.tension_schedule([1.0], plant_factory=3.0)
    with pytest.raises(TypeError, match="plant"):
        cb.derive_weights("not a plant")
    with pytest.raises(ValueError, match="start"):
        cb.min_pretension_taut(plant_factory=lambda p: _chain(pretension=p))
    with pytest.raises(TypeError, match="beam"):
        cb.rod_plant("table1", CARBON_CABLE)
    with pytest.raises(ValueError, match="tip_mass"):  # would be ignored: the paper's own
        cb.tension_schedule([1.0], rod="table1", tip_mass=0.02)


def test_paper_protocol_runs_on_a_users_rod():
    case = cb.paper_design_case(method="riccati", rod=CARBON, cable=CARBON_CABLE, tip_mass=0.02,
                                t_impulse=2.0, random_duration=2.0)
    assert case.variant == "user" and case.config == 0 and case.pretension_N == 5.0
    assert case.weights_source.startswith("derived from the rod's modes")
    assert case.metrics.stable and case.rms_ratio < 0.5
    assert case.as_dict()["weights_source"] == case.weights_source


def test_design_warns_when_the_reduced_design_destabilises_the_full_plant():
    # two of the chain's four modes (9.4, 24.7 | 36.8, 49.1 rad/s): the truncated modes are
    # close to the design band and the derived design spills over into them
    G = _chain()
    with pytest.warns(cb.CasbeamWarning, match="full-order"):
        cb.design_controller(G, n_modes=2)


# ----------------------------------------------------------------------------- Jupyter habits
def test_results_have_short_reprs_and_pickle(carbon, tmp_path):
    G, (prob, res), ev = carbon
    items = [G, G.reduced(planes="in-plane", n_modes=2), prob, ev, ev.metrics,
             ev.responses["impulse_closed"], cb.closed_loop(G, res.controller),
             cb.impulse_disturbance("y"), cb.discretize_controller(res, 1e-3)]
    for obj in items:
        r = repr(obj)
        # one line, a few hundred characters (the plant used to print 670 lines)
        assert "\n" not in r and len(r) < 700, (type(obj).__name__, r[:200])
        assert "<table>" in obj._repr_html_()
        back = pickle.loads(pickle.dumps(obj))
        assert type(back) is type(obj) and repr(back) == r
    # the rod length (the plots' linear-range scale) survives reduction and expansion
    assert G.rod_length == G.reduced(n_modes=3).rod_length == prob.design.full_order().rod_length == 2.0
    back = pickle.loads(pickle.dumps(res))
    np.testing.assert_array_equal(back.controller.A, res.controller.A)


def test_to_control_keeps_the_signal_names():
    control = pytest.importorskip("control")
    G = cb.paper_plant().reduced(planes="in-plane", n_modes=2)
    sys = G.to_control()
    assert isinstance(sys, control.StateSpace)
    assert sys.input_labels == ["w_x", "w_y", "u"]
    assert sys.output_labels == ["tip_x", "tip_y", "tip_z", "cable", "sensor"]
    # same numbers as the plant (a relabelled copy, not a different realisation)
    np.testing.assert_array_equal(np.asarray(sys.A), G.A)


# ----------------------------------------------------------------------------- figures
def test_impulse_plot_flags_motion_outside_the_linear_range():
    mpl = pytest.importorskip("matplotlib")
    mpl.use("Agg")
    import matplotlib.pyplot as plt

    case = cb.paper_design_case(method="riccati", t_impulse=2.0, random_duration=1.0)
    L = case.problem.plant.rod_length
    peak = case.responses["impulse_open"].tip_norm.max()
    assert L == pytest.approx(0.965) and peak > 0.1 * L  # 1 N s: metres of open-loop motion
    ax = cb.plot_impulse(case)
    assert len(ax.patches) == 1 and "outside the linear model" in ax.texts[0].get_text()
    assert ax.get_title() == "tip impulse 1 N s"
    # 0.01 N s scales the linear response by 1/100: ~3 cm, below 10 % of L: no warning,
    # and the lines are exactly the scaled ones
    ax2 = cb.plot_impulse(case, impulse=0.01)
    assert len(ax2.patches) == 0 and not ax2.texts
    np.testing.assert_allclose(ax2.get_lines()[0].get_ydata(),
                               case.responses["impulse_open"].tip_norm * 1e3 * 0.01,
                               rtol=1e-12)
    with pytest.raises(ValueError, match="impulse"):
        cb.plot_impulse(case, impulse=-1.0)
    plt.close("all")


def test_robustness_plot_separates_units_and_marks_unstable_points():
    mpl = pytest.importorskip("matplotlib")
    mpl.use("Agg")
    import matplotlib.pyplot as plt

    f = np.array
    rs = cb.RobustnessResult(("a", "b", "c"), f([1.0, 2.0, 3.0]), f([True, False, True]),
                             f([-1.0, 0.5, -1.0]), f([5.0, 5.0, 5.0]), f([0.3, np.inf, 0.4]),
                             f([0.2, np.inf, 0.25]), f([10.0, 0.0, 8.0]), f([60.0, 0.0, 50.0]),
                             f([0.8, 0.0, 0.7]), f([1.0, np.inf, 1.2]))
    ax = cb.plot_robustness(rs)
    axes = ax.figure.axes
    assert len(axes) == 2  # seconds on the left axis, the ratio on its twin
    assert "[s]" in ax.get_ylabel() and "[-]" in axes[1].get_ylabel()
    marks = [ln for ln in ax.get_lines() if ln.get_label().startswith("unstable")]
    assert len(marks) == 1 and marks[0].get_xdata().tolist() == [1]
    colours = [t.get_color() for t in ax.get_xticklabels()]
    assert colours[1] == "tab:red" and colours[0] != "tab:red"
    # the unstable point is not drawn as a number (inf) on either axis
    assert np.isnan(axes[1].get_lines()[0].get_ydata()[1])
    plt.close("all")


# ----------------------------------------------------------------------------- automatic design
# The rods: the paper's rod as Table 1 states it (15 g tip, no clamp spring) at 0.98,
# 3 and 5 N, and a 1.5 m GFRP whip.  Each default design is checked here with a closed loop
# built from the plant's matrices (no casbeam closed_loop), white tip forces for the RMS
# (the gate uses the band-limited random test, so the two RMS ratios differ a little), and a
# frequency grid for the modulus margin.
import scipy.linalg as sla  # noqa: E402

from casbeam.control.design import ControllerDesign  # noqa: E402
from casbeam.errors import DesignError, DesignWarning  # noqa: E402

GFRP = cb.TaperedBeam(length=1.5, d_root=0.010, d_tip=0.004, E=40e9, rho=1900.0)
GFRP_CABLE = cb.Cable(anchor=(0.5, -0.4), tension=3.0, stiffness=2000.0)


def _rods():
    from casbeam import paper
    from casbeam.control.plant import rod_plant

    out = {f"paper {T:g} N": rod_plant(paper.TABLE1_BEAM, paper.cable(2), tip_mass=0.015,
                                       tension=T) for T in (0.98, 3.0, 5.0)}
    out["gfrp"] = rod_plant(GFRP, GFRP_CABLE, tip_mass=0.030)
    return out


@pytest.fixture(scope="module")
def auto():
    res = {}
    for name, G in _rods().items():
        try:
            res[name] = (G, cb.design_controller(G))
        except DesignError as err:  # noqa: PERF203
            res[name] = (G, err)
    return res


def _loop(G, K):
    """Full-order closed loop by hand: x' = A x + Bw w + Bu u, y = Cy x, u = K y."""
    A, B, C, D = G.full_order().abcd
    nw = G.n_disturbances
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(m, float)) for m in (K.A, K.B, K.C, K.D))
    assert np.all(D[-1, nw:] == 0.0)  # no static correction in the full model: D_yu = 0
    nk = Ak.shape[0]
    Bu, Cy = B[:, nw:], C[-1:]
    Acl = np.block([[A + Bu @ Dk @ Cy, Bu @ Ck], [Bk @ Cy, Ak]])
    Bcl = np.vstack([B[:, :nw], np.zeros((nk, nw))])
    tips = [G.output_index(o) for o in ("tip_x", "tip_y", "tip_z")]
    Ct = np.hstack([C[tips], np.zeros((3, nk))])
    Cu = np.hstack([Dk @ Cy, Ck])
    return Acl, Bcl, Ct, Cu, (A, B[:, :nw], C[tips])


def _check_design(G, d):
    Acl, Bcl, Ct, Cu, (A, Bw, Ctip) = _loop(G, d.controller)
    assert np.linalg.eigvals(Acl).real.max() < 0.0
    Pc = sla.solve_continuous_lyapunov(Acl, -Bcl @ Bcl.T)
    Po = sla.solve_continuous_lyapunov(A, -Bw @ Bw.T)
    rms = np.sqrt(np.trace(Ct @ Pc @ Ct.T) / np.trace(Ctip @ Po @ Ctip.T))
    # modulus margin min |1 - G_yu K| on a grid with the plant's own frequencies
    w = np.unique(np.concatenate([np.geomspace(1.0, 1e5, 4000), G.omega_full]))
    Gf = G.full_order()
    g = np.array([(Gf.C[-1] @ np.linalg.solve(1j * x * np.eye(A.shape[0]) - A, Gf.B[:, -1]))
                  for x in w[::4]])
    K = d.controller
    k = np.array([(np.atleast_2d(K.C) @ np.linalg.solve(1j * x * np.eye(K.A.shape[0]) - K.A,
                                                          K.B))[0, 0] + K.D[0, 0]
                  for x in w[::4]])
    mm = np.min(np.abs(1.0 - g * k))
    return rms, mm, Acl


def _sampled_radius(G, K, dt=1e-3):
    A, B, C, _ = G.full_order().abcd
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n:] = A, B[:, -1:]
    E = sla.expm(M * dt)
    Ad, Bd = E[:n, :n], E[:n, n:]
    nk = K.A.shape[0]
    Mk = np.zeros((nk + 1, nk + 1))
    Mk[:nk, :nk], Mk[:nk, nk:] = K.A, K.B
    Ek = sla.expm(Mk * dt)
    Akd, Bkd = Ek[:nk, :nk], Ek[:nk, nk:]
    Cy = C[-1:]
    Acl = np.block([[Ad + Bd @ K.D @ Cy, Bd @ K.C], [Bkd @ Cy, Akd]])
    return np.abs(np.linalg.eigvals(Acl)).max()


@pytest.mark.parametrize("name", ["paper 0.98 N", "paper 3 N", "paper 5 N", "gfrp"])
def test_default_design_passes_the_gate_or_names_the_limit(auto, name):
    from casbeam.control.lqg import lqg_yardstick

    G, d = auto[name]
    if isinstance(d, DesignError):
        # refused: only where the best linear controller with a third of the pretension as
        # force RMS cannot reach RMS ratio 0.6 either (measured: 0.94 at 3 N, 0.98 at 5 N)
        assert "pretension" in str(d) and f"this rod has {G.pretension:.3g} N" in str(d)
        y = lqg_yardstick(G, actuator_rms=G.pretension / 3.0)
        assert y.rms_ratio > 0.6
        assert len(d.candidates) >= 10
        return
    assert d.passed and d.verification.stable
    rms, mm, _ = _check_design(G, d)
    # independent RMS (white forces) close to the gate's (band-limited); both below 0.9-ish
    assert rms < 0.95 and abs(rms - d.rms_ratio) < 0.05
    assert mm >= 0.5 * (1 - 1e-3) and d.verification.modulus_margin >= 0.5
    assert d.verification.compliance_ratio <= 1.1
    assert d.verification.impulse_peak_ratio <= 1.0
    assert d.verification.slack_probability <= d.verification.targets["slack_probability_max"]
    assert d.efficiency < 1.3                    # measured 1.00-1.05
    assert _sampled_radius(G, d.controller) < 1.0


def test_the_gfrp_whip_gets_a_useful_controller(auto):
    # LQG at a third of the pretension reaches 0.59 here, so a refusal is not acceptable;
    # measured: RMS ratio 0.64, LQG efficiency 1.05, modulus margin 0.93, compliance 1.0x
    # (the nominal design: GM 3.6 dB, compliance 3.1x, slack 25 %)
    G, d = auto["gfrp"]
    assert isinstance(d, ControllerDesign)
    assert d.rms_ratio < 0.7 and d.verification.modulus_margin > 0.8
    assert d.verification.compliance_ratio < 1.05


def test_the_paper_rod_at_098_N_is_controlled_within_its_force_budget(auto):
    # measured: RMS ratio 0.88 with 0.32 N RMS of cable force (budget 0.98 / 3 = 0.327 N),
    # as good as the LQG at that force (efficiency 1.00)
    G, d = auto["paper 0.98 N"]
    assert isinstance(d, ControllerDesign)
    assert d.verification.force_rms_N <= G.pretension / 3.0 * (1 + 1e-9)
    assert d.rms_ratio < 0.9 and d.efficiency < 1.1


def test_design_keeps_the_trade_off_and_still_unpacks(auto):
    G, d = auto["gfrp"]
    prob, res = d
    assert prob is d.problem and res is d.synthesis and d[1] is res and d.gamma == res.gamma
    rows = d.trade_off()
    assert 10 <= len(rows) <= 60                      # a few dozen syntheses
    assert {"n_modes", "control_scale", "rms_ratio", "modulus_margin", "passed"} <= set(rows[0])
    passed = [c for c in d.candidates if c.passed]
    assert passed and min(c.verification.rms_ratio for c in passed) == d.rms_ratio
    r = repr(d)
    assert "\n" not in r and len(r) < 700 and "<table>" in d._repr_html_()
    ev = cb.evaluate_design(G, d, margins=False, t_impulse=1.0, random_duration=2.0)
    assert ev.weights_source.startswith("automatic design") and ev.stable


def test_design_with_a_sample_time_limits_the_controller_poles():
    G = _rods()["gfrp"]
    d = cb.design_controller(G, dt=2e-3, yardstick=False)
    v = d.verification
    assert v.sampled_stable and v.controller_fastest_pole_rad_s <= 0.5 * np.pi / 2e-3
    assert d.passed and _sampled_radius(G, d.controller, 2e-3) < 1.0


def test_explicit_design_is_single_and_gated():
    G = _rods()["paper 3 N"]
    with pytest.warns(DesignWarning, match="target"):
        d = cb.design_controller(G, n_modes=2, yardstick=False)
    assert len(d.candidates) == 1 and not d.passed


def test_design_refuses_state_space_plants_saying_how_to_build_one():
    import control

    G = cb.paper_plant()
    for sys in (cb.plant_to_control(G), cb.LTISystem(*G.full_order().abcd), G.full_order().abcd):
        with pytest.raises(TypeError, match=r"needs a BeamPlant.*rod_plant.*hinfsyn"):
            cb.design_controller(sys)
    with pytest.raises(TypeError, match="plant must be a BeamPlant"):
        cb.design_controller("rod")
    assert isinstance(cb.plant_to_control(G), control.StateSpace)


def test_method_strings_are_case_insensitive():
    P = ([[0.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
         [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    assert cb.hinfsyn(P, 1, 1, method="Riccati").method == "riccati"
    G = cb.paper_plant()
    with pytest.warns(DesignWarning):                   # the single design misses targets
        d = cb.design_controller(G, n_modes=2, method="RICCATI", planes="In-Plane",
                                 yardstick=False)
    assert d.synthesis.method == "riccati" and d.settings["planes"] == "in-plane"
    with pytest.raises(ValueError, match="any case"):
        cb.design_controller(G, n_modes=2, method="hinf")
    K = d.controller
    Kd = cb.discretize_controller(K, 1e-3, "Tustin", fast_modes="Residualize")
    assert Kd.method == "tustin"
    v = cb.verify_controller(G, K, dt=1e-3, sampling="TUSTIN", warn=False)
    assert v.sampling == "tustin"


def test_robustness_as_dict_has_no_margins_for_unstable_points():
    import json

    f = np.array
    rs = cb.RobustnessResult(("a", "b"), f([1.0, 2.0]), f([True, False]), f([-1.0, 0.5]),
                             f([5.0, 5.0]), f([0.3, np.inf]), f([0.2, np.inf]),
                             f([10.0, 13.1]), f([60.0, 90.0]), f([0.8, 0.6]),
                             f([1.0, np.inf]))
    d = rs.as_dict()
    assert d["stable"] == [True, False]
    assert d["gain_margin_db"] == [10.0, None] and d["phase_margin_deg"] == [60.0, None]
    assert d["modulus_margin"] == [0.8, None]
    json.dumps(d)                                       # None -> null, plain JSON
    row = rs.table().splitlines()[2]
    assert "unstable" in row and "13.1" not in row and "90.0" not in row


def test_python_control_round_trip_closes_u_equals_K_y_with_positive_sign():
    # the docs/control.md snippet: ct.feedback(G, K, sign=+1) is casbeam's u = K y loop
    ct = pytest.importorskip("control")
    G = cb.paper_plant()
    d = cb.design_controller(G, yardstick=False)
    Gyu = cb.plant_to_control(G)[["sensor"], ["u"]]
    K = ct.ss(d.controller.A, d.controller.B, d.controller.C, d.controller.D)
    good, bad = ct.feedback(Gyu, K, sign=+1), ct.feedback(Gyu, K)
    p_cb = np.sort_complex(np.linalg.eigvals(cb.closed_loop(G, d.controller).A))
    p_ct = np.sort_complex(np.linalg.eigvals(good.A))
    assert np.max(p_ct.real) < 0 and np.max(np.linalg.eigvals(bad.A).real) > 0
    assert np.max(p_ct.real) == pytest.approx(np.max(p_cb.real), rel=1e-6)
    # casbeam.lti.feedback documents and follows the same sign
    cl = cb.lti.feedback(cb.LTISystem(*[np.asarray(m) for m in (Gyu.A, Gyu.B, Gyu.C, Gyu.D)]),
                         d.controller, sign=+1)
    assert np.max(np.linalg.eigvals(cl.A).real) < 0
    # frequency-response layouts
    w = np.logspace(0, 3, 7)
    H = cb.lti.freqresp(good, w, layout="python-control")
    Hc = ct.frequency_response(good, w, squeeze=False).complex
    assert H.shape == Hc.shape == (1, 1, 7)
    assert np.max(np.abs(H - Hc)) <= 1e-6 * np.max(np.abs(Hc))
    assert cb.lti.freqresp(good, w).shape == (7, 1, 1)
    with pytest.raises(ValueError, match="layout"):
        cb.lti.freqresp(good, w, layout="matlab")
