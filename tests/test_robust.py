"""One controller over the cable-tension range: casbeam.control.robust on the paper's rod.

Cross-checks use independent paths: the paper's plants from `paper_plant` (paper_case) rather
than `rod_plant`, weighted plants from `design_plant`, norms from `lft` + `hinfnorm`, and
metrics from `response_metrics` / `loop_margins`.
"""

import pickle
import time
import warnings

import numpy as np
import pytest
import scipy.linalg as sla

from casbeam import (
    design_controller,
    design_plant,
    hinfnorm,
    hinfsyn,
    loop_margins,
    paper,
    paper_plant,
    paper_weights,
    response_metrics,
    rod_plant,
)
from casbeam.control.robust import (
    ROBUST_TARGETS,
    check_tensions,
    robust_controller,
    robust_min_pretension,
)
from casbeam.beam import Cable, TaperedBeam
from casbeam.control.lqg import lqg_yardstick
from casbeam.errors import DesignError, DesignWarning
from casbeam.lti import lft

FE = {"tip_mass": paper.REPRODUCED_TIP_MASS, "cable_ground": paper.REPRODUCED_CABLE_GROUND}
ROD = dict(tip_mass=paper.TIP_MASS, fe_options=FE)
TENSIONS = (0.98, 5.0)          # the ends of the range [N]
T_IMP, T_RND = 6.0, 3.0         # test windows [s]: open-loop settling is 3.8-5.5 s


@pytest.fixture(scope="module")
def design():
    # the paper's tuned weights: fast settling, but 2 N RMS of cable force against 0.98 N of
    # pretension (the random test slackens the cable 28 % of the time at 0.98 N), which the
    # gate reports
    with pytest.warns(DesignWarning, match="slack probability"):
        return robust_controller(paper.TABLE1_BEAM, paper.cable(2), TENSIONS, order=4,
                                 weights=paper_weights(), riccati_starts=1, n_random=1,
                                 max_iter=150, simulate=True, t_impulse=T_IMP,
                                 random_duration=T_RND, **ROD)


def test_rod_plant_reproduces_paper_plant():
    # robust_controller builds plants by rod_plant; the paper's own path is paper_case
    G1 = rod_plant(paper.TABLE1_BEAM, paper.cable(2), tension=3.0, **ROD)
    G2 = paper_plant("as_reproduced", tension=3.0)
    # same statics and FE input: identical up to the statics solver's tolerance
    assert np.allclose(G1.omega_full, G2.omega_full, rtol=1e-9)
    assert np.allclose(G1.A, G2.A, rtol=1e-8, atol=1e-8 * np.abs(G2.A).max())


def test_targets_at_design_tensions(design):
    assert design.all_stable
    for m in design.metrics:
        assert m.settling_time_closed_s <= ROBUST_TARGETS["settling_time_closed_s_max"]
        assert m.rms_ratio <= ROBUST_TARGETS["rms_ratio_max"]
        assert m.gain_margin_db > 6.0 and m.phase_margin_deg > 30.0    # usual design margins
    # (the gate's stationary RMS ratio is not the 3 s simulation's, which starts at rest
    # while the open loop settles in 4-5 s)
    assert all(v.rms_ratio < 0.35 for v in design.per_tension)
    # ... and the gate says what the paper's tuned weights cost: the cable slackens
    assert not design.passed and not design.meets_targets["slack_probability"]
    assert design.meets_targets["rms_ratio"] and design.meets_targets["modulus_margin"]
    assert any("0.98 N: cable slack probability" in f for f in design.failures)


def test_gamma_is_the_independently_verified_worst_norm(design):
    K = design.controller
    norms, singles = [], []
    for T in TENSIONS:
        G = paper_plant("as_reproduced", tension=T)
        P = design_plant(G.reduced(planes="in-plane", n_modes=design.n_modes), paper_weights(),
                         plant=G).generalized
        norms.append(hinfnorm(lft(P, K, 1, 1))[0])
        singles.append(hinfsyn(P, 1, 1, gamma_tol=1e-8).gamma)
    # rebuilt on the paper_case path: equal to the statics tolerance
    assert design.gamma == pytest.approx(max(norms), rel=1e-6)
    assert np.allclose(design.weighted_norms, norms, rtol=1e-6)
    # one controller for all tensions cannot beat the optimum at the hardest tension
    assert design.gamma >= max(singles) * (1 - 1e-6)
    assert np.allclose(design.single_model_gammas, singles, rtol=1e-3)   # gamma_tol 1e-4 there


def test_per_tension_metrics_match_response_metrics(design):
    K = design.controller
    for m in design.metrics:
        G = paper_plant("as_reproduced", tension=m.tension)
        ref = response_metrics(G, K, t_impulse=T_IMP, random_duration=T_RND)
        gm, pm, mm = loop_margins(G, K)
        # same simulation on a plant equal to 1e-8: metrics equal to the sample (1 ms) / 1e-6
        assert m.settling_time_closed_s == pytest.approx(ref.settling_time_closed_s, abs=1.5e-3)
        assert m.rms_ratio == pytest.approx(ref.rms_ratio, rel=1e-6)
        assert m.min_pretension_taut_N == pytest.approx(ref.min_pretension_taut_N, rel=1e-6)
        assert (m.gain_margin_db, m.phase_margin_deg) == pytest.approx((gm, pm), rel=1e-6)
        assert m.taut == (m.min_pretension_taut_N <= m.tension)


def test_random_tensions_inside_the_range_stay_stable(design):
    # seeded points between the two design tensions, where no plant was designed for
    rng = np.random.default_rng(2024)
    Ts = np.sort(rng.uniform(0.98, 5.0, 6))
    ms = check_tensions(design.controller, paper.TABLE1_BEAM, paper.cable(2), Ts, **ROD)
    assert [m.tension for m in ms] == pytest.approx(Ts.tolist())
    assert all(m.stable for m in ms), [(m.tension, m.max_pole_real) for m in ms]


def test_single_design_loses_the_range_the_robust_one_holds(design):
    # the motivation: a design made at config 2 (0.98 N) destabilises 5 N
    with pytest.warns(DesignWarning):            # the single design is gated too
        K2 = design_controller(paper_plant(), weights=paper_weights())[1].controller
    m_single, m_robust = check_tensions(K2, paper.TABLE1_BEAM, paper.cable(2), [5.0], **ROD)[0], \
        design.metrics[-1]
    assert not m_single.stable and m_single.max_pole_real > 0
    assert m_robust.stable and m_robust.tension == 5.0 and design.per_tension[-1].stable


def test_min_pretension_keeps_the_unilateral_cable_taut(design):
    # at the found tension the random test needs at most that pretension; 5 % below it
    # (the bisection tolerance) it needed more, unless the search stopped at its start
    pr = robust_min_pretension(design.controller, paper.TABLE1_BEAM, paper.cable(2), start=5.0,
                               rtol=0.05, random_duration=T_RND, **ROD)
    assert pr.converged
    P = pr.tension_N
    m = check_tensions(design.controller, paper.TABLE1_BEAM, paper.cable(2), [P], full=True,
                       t_impulse=1.0, random_duration=T_RND, **ROD)[0]
    assert m.stable and m.min_pretension_taut_N <= P
    # (tension, required, rms, stable): the largest failing tension brackets P from below
    # to the bisection tolerance
    untaut = [h[0] for h in pr.history if h[1] > h[0] or not h[3]]
    if untaut:
        assert max(untaut) < P and P - max(untaut) <= 0.05 * P * (1 + 1e-12)


def test_slack_clip_agrees_with_linear_when_the_cable_stays_taut(design):
    # the nonlinear simulation clips the cable force at -P; at 12 N the random test never
    # reaches it (pretension needed ~7.7 N), so the clipped loop is the linear loop (exact
    # piecewise-linear integrator; equal to ~1e-9), while at 0.98 N the cable slackens
    hi, lo = check_tensions(design.controller, paper.TABLE1_BEAM, paper.cable(2), [12.0, 0.98],
                            full=True, clipped=True, t_impulse=1.0, random_duration=1.0, **ROD)
    assert hi.stable and hi.taut and hi.slack_fraction_clipped == 0.0
    assert hi.rms_ratio_clipped == pytest.approx(hi.rms_ratio, rel=1e-6)
    assert not lo.taut and lo.slack_fraction_clipped > 0.0
    assert np.isfinite(lo.rms_ratio_clipped)


def test_result_is_picklable_with_short_repr(design):
    r = pickle.loads(pickle.dumps(design))
    assert r.gamma == design.gamma
    assert np.array_equal(r.controller.A, design.controller.A)
    text = repr(design)
    assert text.startswith("RobustDesign(") and len(text) < 250 and "gamma=" in text
    d = design.as_dict()
    assert len(d["per_tension"]) == len(TENSIONS) and d["order"] == 4


def test_bad_inputs_name_the_argument():
    cab = paper.cable(2)
    with pytest.raises(TypeError, match="beam"):
        robust_controller("rod", cab, [1.0])
    with pytest.raises(TypeError, match="cable"):
        robust_controller(paper.TABLE1_BEAM, None, [1.0])
    with pytest.raises(ValueError, match="tensions"):
        robust_controller(paper.TABLE1_BEAM, cab, [-1.0, 2.0])
    with pytest.raises(ValueError, match="tensions"):
        robust_controller(paper.TABLE1_BEAM, cab, [])
    with pytest.raises(TypeError, match="options"):
        robust_controller(paper.TABLE1_BEAM, cab, [1.0], bogus=3)
    with pytest.raises(TypeError, match="weights"):
        robust_controller(paper.TABLE1_BEAM, cab, [1.0], weights={"perf_dc": 3})
    with pytest.raises(ValueError, match="n_modes"):
        robust_controller(paper.TABLE1_BEAM, cab, [1.0], n_modes=0)
    with pytest.raises(ValueError, match="grid"):
        robust_controller(paper.TABLE1_BEAM, cab, [1.0], grid=-1)
    with pytest.raises(ValueError, match="order"):
        robust_controller(paper.TABLE1_BEAM, cab, [1.0], order=-1)


# ------------------------------------------------------------------ the automatic design
def _closed_loop_numpy(G, K):
    """Full-order closed loop ``u = K y`` (positive feedback) built here from the plant's
    matrices, independent of casbeam's closed_loop: ``(A_cl, B_w, C_tip)``."""
    A, B, C, D = (np.asarray(x, float) for x in G.full_order().abcd)
    nw = G.n_disturbances
    Bw, bu, cy = B[:, :nw], B[:, -1:], C[-1:]
    assert np.all(D[-1:, :] == 0.0)
    Ak, Bk, Ck, Dk = (np.asarray(getattr(K, k), float) for k in "ABCD")
    nk = Ak.shape[0]
    Acl = np.block([[A + bu @ Dk @ cy, bu @ Ck], [Bk @ cy, Ak]])
    Bcl = np.vstack([Bw, np.zeros((nk, nw))])
    tips = [G.output_index(o) for o in ("tip_x", "tip_y")]
    Ccl = np.hstack([C[tips], np.zeros((2, nk))])
    return Acl, Bcl, Ccl, (A, Bw, C[tips])


def _white_rms(A, B, C):
    """Stationary tip RMS under unit white forces (a Lyapunov equation)."""
    P = sla.solve_continuous_lyapunov(A, -B @ B.T)
    return float(np.sqrt(np.trace(C @ P @ C.T)))


@pytest.fixture(scope="module")
def auto_paper():
    t0 = time.process_time()
    r = robust_controller(paper.TABLE1_BEAM, paper.cable(2), np.linspace(0.98, 5.0, 6), **ROD)
    return r, time.process_time() - t0


def test_automatic_design_passes_the_gate_over_the_range(auto_paper):
    r, cpu = auto_paper
    assert r.passed and r.all_stable and not r.failures
    assert r.controller.nstates == 4 and r.settings["automatic"]
    # force budget of the lowest tension, 10 % RMS reduction everywhere
    assert r.settings["force_budget_N"] == pytest.approx(0.98 / 3)
    assert r.targets["rms_ratio_max"] == 0.9
    assert r.grid.tensions.size == 15 and r.grid.passed
    t = r.trade_off
    assert t["worst_rms_ratio"] < 0.75 and t["worst_modulus_margin"] > 0.9
    assert t["worst_force_rms_N"] <= 0.98 / 3 and t["worst_compliance_ratio"] <= 1.1
    assert t["worst_impulse_peak_ratio"] <= 1.0
    # Riccati optima to gamma_tol 1e-4: a lower bound to that tolerance
    assert r.gamma >= np.nanmax(r.single_model_gammas) * (1 - 2e-4)
    assert r.design_time_s > 0 and "RMS" in r.table()
    assert cpu < 15.0        # goal 5 CPU-s (measured 4.5 s alone; shared CI machines vary)


def test_automatic_design_checked_at_50_tensions_independently(auto_paper):
    # 50 seeded tensions in the range, closed loop built here: stable, and the RMS under
    # white tip forces below the open loop's (a different disturbance model than the gate's
    # band-limited one, so not equal to its ratio)
    r, _ = auto_paper
    Ts = np.sort(np.random.default_rng(7).uniform(0.98, 5.0, 50))
    worst_pole, worst_ratio = -np.inf, 0.0
    for P0 in Ts:
        G = rod_plant(paper.TABLE1_BEAM, paper.cable(2), tension=float(P0), **ROD)
        Acl, Bcl, Ccl, (A, Bw, Ct) = _closed_loop_numpy(G, r.controller)
        worst_pole = max(worst_pole, float(np.linalg.eigvals(Acl).real.max()))
        if P0 in Ts[::10]:
            worst_ratio = max(worst_ratio, _white_rms(Acl, Bcl, Ccl) / _white_rms(A, Bw, Ct))
    assert worst_pole < 0.0
    assert worst_ratio < 1.0
    # the gate's own numbers at the design tensions agree with a closed loop built here
    v = r.per_tension[0]
    G = rod_plant(paper.TABLE1_BEAM, paper.cable(2), tension=0.98, **ROD)
    Acl = _closed_loop_numpy(G, r.controller)[0]
    assert v.max_pole_real == pytest.approx(float(np.linalg.eigvals(Acl).real.max()), rel=1e-6)


@pytest.mark.slow
def test_paper_rod_as_stated_is_refused_with_the_pretension_limit():
    # Table 1's rod with its 15 g tip: at 2.6-5 N not even the optimal linear controller with
    # the taut-cable force budget (P/3) reduces the tip RMS by 10 %
    Ts = np.linspace(0.98, 5.0, 6)
    with pytest.raises(DesignError, match="the pretension is the limit") as exc:
        robust_controller(paper.TABLE1_BEAM, paper.cable(2), Ts, tip_mass=paper.TIP_MASS)
    err = exc.value
    assert "5 N" in str(err) and "LQG" in str(err)
    limits = dict(err.limits)
    assert {2.588, 5.0} <= {round(P, 3) for P in limits}
    for P0 in (2.588, 5.0):
        G = rod_plant(paper.TABLE1_BEAM, paper.cable(2), tension=P0, tip_mass=paper.TIP_MASS)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DesignWarning)
            y = lqg_yardstick(G, actuator_rms=P0 / 3)
        assert y.rms_ratio > 0.9                       # the limit is real
    # the best candidate is kept: stable, within the force budget, but too weak
    d = err.design
    assert d is not None and d.all_stable and not d.passed
    assert d.trade_off["worst_slack_probability"] <= d.targets["slack_probability_max"]


WHIP = TaperedBeam(length=1.5, d_root=0.010, d_tip=0.004, E=40e9, rho=1900.0)
WHIP_CABLE = Cable(anchor=(0.5, -0.4), tension=3.0, stiffness=2000.0)


@pytest.mark.slow
def test_gfrp_whip_over_1_to_8_N_is_safe_and_never_worse_than_open_loop():
    # one order-4 controller with the 1 N force budget (0.33 N RMS) over 1-8 N: safe at every
    # checked tension and better than no control everywhere, but not by 10 % at 1 and 5-8 N,
    # where a dedicated LQG could (the error says so: the range is the limit)
    with pytest.raises(DesignError, match="a dedicated controller could") as exc:
        robust_controller(WHIP, WHIP_CABLE, [1.0, 2.0, 3.5, 5.0, 8.0], tip_mass=0.030)
    d = exc.value.design
    assert d is not None and d.all_stable
    rms = [v.rms_ratio for v in d.per_tension] + list(d.grid.rms_ratio)
    assert max(rms) < 1.0
    assert d.trade_off["worst_modulus_margin"] >= 0.5
    assert d.trade_off["worst_slack_probability"] <= d.targets["slack_probability_max"]
    assert d.trade_off["worst_compliance_ratio"] <= 1.1
    for P0, r_lqg in exc.value.limits:
        assert r_lqg < 0.9
    # independent check: stable closed loop built here at the ends and in the middle
    for P0 in (1.0, 4.5, 8.0):
        G = rod_plant(WHIP, WHIP_CABLE, tension=P0, tip_mass=0.030)
        assert np.linalg.eigvals(_closed_loop_numpy(G, d.controller)[0]).real.max() < 0
