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
    pb, rb = cb.design_controller(base, n_modes=4)
    ps, rs = cb.design_controller(scaled, n_modes=4)
    f = np.sqrt(k_scale / m_scale)
    Wb, Ws = pb.weights, ps.weights
    assert Ws.perf_crossover == pytest.approx(f * Wb.perf_crossover, rel=1e-10)
    assert Ws.control_crossover == pytest.approx(f * Wb.control_crossover, rel=1e-10)
    assert Ws.perf_dc == pytest.approx(k_scale * Wb.perf_dc, rel=1e-10)
    assert Ws.control_dc == pytest.approx(Wb.control_dc, rel=1e-10)
    assert ps.open_loop_norm == pytest.approx(pb.open_loop_norm, rel=1e-8)
    assert rs.gamma == pytest.approx(rb.gamma, rel=1e-5)


def test_carbon_rod_gets_a_meaningful_design(carbon):
    # the case: a 2 m carbon rod.  Derived weights: stable on the full-order plant,
    # RMS ratio well below 1 (measured 0.30) and better than the paper's tuned set applied
    # blindly (measured 0.63), settling shortened at least 3x (3.4 s -> 0.66 s)
    G, (prob, res), ev = carbon
    assert ev.stable and ev.weights_source.startswith("derived from the rod's modes")
    assert ev.rms_ratio < 0.4
    assert ev.settling_time_closed_s < ev.settling_time_open_s / 3
    assert ev.gain_margin_db > 3.0 and ev.phase_margin_deg > 30.0
    paper = cb.evaluate_design(G, cb.design_controller(G, weights=cb.paper_weights()),
                               margins=False, t_impulse=1.0, random_duration=6.0)
    assert ev.rms_ratio < paper.rms_ratio
    assert "derived" in repr(ev) and "\n" not in repr(ev)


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
    ev = cb.evaluate_design(G, cb.design_controller(G, n_modes=4), margins=False,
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
