"""One controller over the cable-tension range: casbeam.control.robust on the paper's rod.

Cross-checks use independent paths: the paper's plants from `paper_plant` (paper_case) rather
than `rod_plant`, weighted plants from `design_plant`, norms from `lft` + `hinfnorm`, and
metrics from `response_metrics` / `loop_margins`.
"""

import pickle

import numpy as np
import pytest

from casbeam import (
    derive_weights,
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
from casbeam.lti import lft

FE = {"tip_mass": paper.REPRODUCED_TIP_MASS, "cable_ground": paper.REPRODUCED_CABLE_GROUND}
ROD = dict(tip_mass=paper.TIP_MASS, fe_options=FE)
TENSIONS = (0.98, 5.0)          # the ends of the range [N]
T_IMP, T_RND = 6.0, 3.0         # test windows [s]: open-loop settling is 3.8-5.5 s


@pytest.fixture(scope="module")
def design():
    return robust_controller(paper.TABLE1_BEAM, paper.cable(2), TENSIONS, order=4,
                             weights=paper_weights(), riccati_starts=1, n_random=1,
                             max_iter=150, t_impulse=T_IMP, random_duration=T_RND, **ROD)


def test_rod_plant_reproduces_paper_plant():
    # robust_controller builds plants by rod_plant; the paper's own path is paper_case
    G1 = rod_plant(paper.TABLE1_BEAM, paper.cable(2), tension=3.0, **ROD)
    G2 = paper_plant("as_reproduced", tension=3.0)
    # same statics and FE input: identical up to the statics solver's tolerance
    assert np.allclose(G1.omega_full, G2.omega_full, rtol=1e-9)
    assert np.allclose(G1.A, G2.A, rtol=1e-8, atol=1e-8 * np.abs(G2.A).max())


def test_targets_at_design_tensions(design):
    assert design.all_stable
    for m in design.per_tension:
        assert m.settling_time_closed_s <= ROBUST_TARGETS["settling_time_closed_s_max"]
        assert m.rms_ratio <= ROBUST_TARGETS["rms_ratio_max"]
        assert m.gain_margin_db > 6.0 and m.phase_margin_deg > 30.0    # usual design margins
    assert design.meets_targets["settling_closed"] and design.meets_targets["rms_ratio"]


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
    for m in design.per_tension:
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
    K2 = design_controller(paper_plant(), weights=paper_weights())[1].controller
    m_single, m_robust = check_tensions(K2, paper.TABLE1_BEAM, paper.cable(2), [5.0], **ROD)[0], \
        design.per_tension[-1]
    assert not m_single.stable and m_single.max_pole_real > 0
    assert m_robust.stable and m_robust.tension == 5.0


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


def test_default_weights_are_derived_from_the_middle_tension():
    Ts = [1.0, 2.0, 3.0]
    r = robust_controller(paper.TABLE1_BEAM, paper.cable(2), Ts, order=0, riccati_starts=0,
                          n_random=1, max_iter=5, t_impulse=0.5, random_duration=0.5, **ROD)
    W = derive_weights(rod_plant(paper.TABLE1_BEAM, paper.cable(2), tension=2.0, **ROD))
    assert r.weights == W
    # a few iterations from a low-gain static start: the (open-loop stable) rod stays stable
    assert r.controller.nstates == 0 and r.all_stable


def test_full_order_instability_is_not_silent(monkeypatch):
    # the design models are reduced; if the full-order measurement finds an unstable loop
    # the result must say so (here the measurement is forced to report one)
    import dataclasses

    from casbeam import CasbeamWarning
    from casbeam.control import robust as rb

    real = rb._measure

    def unstable(*a, **k):
        return dataclasses.replace(real(*a, **k), stable=False)

    monkeypatch.setattr(rb, "_measure", unstable)
    with pytest.warns(CasbeamWarning, match="destabilises the full-order plant"):
        r = robust_controller(paper.TABLE1_BEAM, paper.cable(2), [2.0], order=0,
                              weights=paper_weights(), riccati_starts=0, n_random=1, max_iter=5,
                              t_impulse=0.5, random_duration=0.5, **ROD)
    assert not r.all_stable and not r.meets_targets["stable_full_order"]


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
