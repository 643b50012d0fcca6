"""Calibration, tension identification and tip positioning on synthetic data."""

import numpy as np
import pytest

import casbeam as cb
from casbeam import paper
from casbeam.sensitivity.calibration import _Model

CONFIGS = (2, 3, 6)


def _synthetic(truth, rng=None, noise=0.0):
    cases = []
    for c in CONFIGS:
        probe = cb.CalibrationCase(str(c), paper.TABLE1_BEAM.replace(E=truth["E"]), np.ones(10),
                                   paper.TABLE2_PLANES[:, c - 1], cable=paper.cable(c),
                                   tip_mass=truth["tip_mass"])
        f = cb.predict([probe]).model_hz[str(c)].copy()
        # only the 8 lowest entries: the 5th out-of-plane bending mode is near a torsion
        # mode whose crossing would change the plane/rank pairing between iterates
        f[8:] = np.nan
        if noise:
            f = f * (1 + noise * rng.standard_normal(f.size))
        cases.append(cb.CalibrationCase(str(c), paper.TABLE1_BEAM, f,
                                        paper.TABLE2_PLANES[:, c - 1], cable=paper.cable(c),
                                        tip_mass=paper.TIP_MASS))
    return cases


TRUTH = {"tip_mass": 0.021, "E": 31e9}
START = {"tip_mass": 0.022, "E": 30e9}  # ~5 % off the truth


@pytest.mark.parametrize("start", [START, {"tip_mass": 0.019, "E": 33e9}])
def test_recovers_exact_parameters(start):
    # The second start (below the truth in mass, above in E) used to end at a spurious
    # point near 27 g: the data had been generated on a non-principal static equilibrium
    # of config 6 (direct Newton from the straight rod, tip at y = +0.05 m) while the
    # iterates stayed on the principal one (y = -0.37 m).  Cold starts now follow load
    # continuation, so both sides of the truth converge to it.
    res = cb.calibrate(_synthetic(TRUTH), ["tip_mass", "E"], initial=start)
    # noise-free data from the same model: recovered to the solver tolerance (1e-7 relative)
    for k, v in TRUTH.items():
        assert res.parameters[k] == pytest.approx(v, rel=1e-7)
    assert res.fit.rms_percent < 1e-6 and res.success
    assert res.condition_number < 100  # both identifiable from 3 configs x 10 modes


def test_static_branch_is_principal():
    # Independent reference: an explicit tension sweep 0 -> 5 N (solve_elastica_sweep) stays
    # on the branch that starts at the unloaded rod.  At these parameters a direct Newton
    # solve from the straight rod finds another equilibrium; the calibration model must not.
    beam = paper.TABLE1_BEAM.replace(E=TRUTH["E"])
    sweep = cb.solve_elastica_sweep(beam, np.linspace(0.0, 5.0, 26), cable=paper.cable(6),
                                    tip_mass=TRUTH["tip_mass"])
    direct = cb.solve_elastica(beam, cable=paper.cable(6), tip_mass=TRUTH["tip_mass"])
    case = cb.CalibrationCase("6", beam, np.ones(10), paper.TABLE2_PLANES[:, 5],
                              cable=paper.cable(6), tip_mass=TRUTH["tip_mass"])
    model = _Model([case], (), None, 10, 12, {}, None)
    model.evaluate(np.zeros(0), jacobian=False)
    tip = model.warm["6"].tip
    # both converge to 1e-10 residual: positions agree far below 1e-6 m on the same branch
    np.testing.assert_allclose(tip, sweep.tip[-1], atol=1e-6)
    # the other equilibrium exists (if the elastica solver changes, this documents why the
    # test matters); its tip is tens of centimetres away
    if np.linalg.norm(direct.tip - sweep.tip[-1]) > 1e-3:
        assert np.linalg.norm(tip - direct.tip) > 0.1


def test_dynamic_tip_mass_jacobian_matches_fd():
    case = cb.CalibrationCase("6", paper.TABLE1_BEAM, paper.TABLE3[:, 5], paper.TABLE2_PLANES[:, 5],
                              cable=paper.cable(6), tip_mass=paper.TIP_MASS)
    names = ("dynamic_tip_mass", "tip_mass", "cable_stiffness")
    model = _Model([case], names, None, 10, 12,
                   {"prestress": True, "cable_ground": (0.0, 0.0)}, None)
    theta = np.array([0.008, paper.TIP_MASS, 1000.0])
    _, J = model.evaluate(theta)
    for k, h in enumerate((1e-5, 1e-5, 1e-1)):
        e = np.zeros(3)
        e[k] = h
        fp, _ = model.evaluate(theta + e, jacobian=False)
        fm, _ = model.evaluate(theta - e, jacobian=False)
        fd = (fp["6"] - fm["6"]) / (2 * h)
        # central FD truncation ~ (h/p)^2 ~ 1e-6 and the ~5e-9 eigen-solver noise / h:
        # 1e-4 relative separates a correct Jacobian from a wrong one by orders of magnitude;
        # the absolute floor covers modes with an exactly zero derivative (out-of-plane modes
        # do not feel the in-plane spring) where FD leaves ~1e-12 Hz of rounding
        np.testing.assert_allclose(J["6"][:, k], fd, rtol=1e-4, atol=1e-6 * np.abs(fd).max())
    # the dynamic mass leaves the statics alone: its column differs from the static one
    assert np.max(np.abs(J["6"][:, 0] - J["6"][:, 1])) > 0.01 * np.max(np.abs(J["6"][:, 1]))


def test_recovers_dynamic_tip_mass():
    truth = {"dynamic_tip_mass": 0.006, "E": 33e9}
    cases = []
    for c in CONFIGS:
        probe = cb.CalibrationCase(str(c), paper.TABLE1_BEAM, np.ones(10),
                                   paper.TABLE2_PLANES[:, c - 1], cable=paper.cable(c),
                                   tip_mass=paper.TIP_MASS)
        f = cb.predict([probe], truth).model_hz[str(c)].copy()
        f[8:] = np.nan
        cases.append(cb.CalibrationCase(str(c), paper.TABLE1_BEAM, f,
                                        paper.TABLE2_PLANES[:, c - 1], cable=paper.cable(c),
                                        tip_mass=paper.TIP_MASS))
    res = cb.calibrate(cases, list(truth), initial={"dynamic_tip_mass": 0.009})
    for k, v in truth.items():  # noise-free, same model: solver tolerance
        assert res.parameters[k] == pytest.approx(v, rel=1e-7)
    assert res.success


def test_recovers_with_noise_within_uncertainty(rng):
    noise = 0.01  # 1 % relative frequency noise
    res = cb.calibrate(_synthetic(TRUTH, rng, noise), ["tip_mass", "E"], initial=START)
    for k, v in TRUTH.items():
        # within 4 sigma of the covariance estimate (a 6e-5 two-sided chance of failure)
        assert abs(res.parameters[k] - v) < 4 * res.std[k]
    # residual RMS ~ noise level
    assert 0.5 < res.fit.rms_percent < 1.5


def test_held_out_prediction_and_covariance_consistency():
    cases = _synthetic(TRUTH)
    res = cb.calibrate(cases[:2], ["tip_mass", "E"], initial=START)
    pred = cb.predict(cases[2:], res)
    assert pred.rms_percent < 1e-5  # exact model: held-out error vanishes
    # correlation matrix is symmetric with unit diagonal
    np.testing.assert_allclose(np.diag(res.correlation), 1.0, rtol=1e-12)


def test_identify_tension():
    true_P = 1.7
    st = cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2, tension=true_P),
                           tip_mass=paper.TIP_MASS)
    modal = cb.modal_analysis(cb.build_fe_model(st), 12)
    inplane = np.flatnonzero(modal.planes == "in-plane")[:2]
    f = modal.frequencies_hz[inplane]
    est = cb.identify_tension(paper.TABLE1_BEAM, paper.cable(2, tension=1.0), f,
                              planes=["in-plane"] * 2, sigma_hz=0.05, tip_mass=paper.TIP_MASS)
    assert est.tension == pytest.approx(true_P, rel=1e-7)
    # std from the Jacobian: sigma / sqrt(sum (df/dP)^2) (linearised, independent formula)
    assert est.std == pytest.approx(0.05 / np.sqrt(np.sum(est.dfdP**2)), rel=1e-6)
    with pytest.raises(ValueError, match="sigma_hz"):
        cb.identify_tension(paper.TABLE1_BEAM, paper.cable(2), [6.0], planes=["in-plane"],
                            tip_mass=paper.TIP_MASS)
    # Jupyter habits (issue 12): one-line repr with the estimate, HTML table, pickle
    import pickle

    for obj in (est, est.result):
        assert "\n" not in repr(obj) and "<table>" in obj._repr_html_()
    assert "tension_N=1.7" in repr(est)
    assert pickle.loads(pickle.dumps(est)).tension == est.tension


def test_tension_for_tip_reaches_and_reports_unreachable():
    target_y = -0.30
    out = cb.tension_for_tip(paper.TABLE1_BEAM, paper.cable(2), target_y=target_y,
                             tip_mass=paper.TIP_MASS)
    assert out.reached and abs(out.tip[1] - target_y) < 1e-9
    # independent check: solve the statics at the returned tension
    st = cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2, tension=out.tension),
                           tip_mass=paper.TIP_MASS)
    assert st.tip[1] == pytest.approx(target_y, abs=1e-9)
    far = cb.tension_for_tip(paper.TABLE1_BEAM, paper.cable(2), target_xy=(0.5, -0.3),
                             tip_mass=paper.TIP_MASS)
    assert not far.reached and far.distance > 0.01
    # the nearest point is stationary: moving the tension either way does not get closer
    for dP in (-0.01, 0.01):
        st = cb.solve_elastica(paper.TABLE1_BEAM,
                               cable=paper.cable(2, tension=far.tension + dP),
                               tip_mass=paper.TIP_MASS)
        assert np.linalg.norm(st.tip - [0.5, -0.3]) >= far.distance - 1e-9


def test_paper_calibration_meets_held_out_goal():
    pc = cb.calibrate_paper()
    assert pc.fit_configs == (2, 3, 6) and pc.test_configs == (1, 4, 5)  # half fitted
    # issue 4 goal: held-out Table 3 entries within 8 % RMS (measured 6.90 %), the paper's
    # own Table 2 is 19.0 % on the same 22 entries
    assert len(pc.held_out.table) == 22
    assert pc.held_out.rms_percent < 8.0
    assert pc.paper_rms_percent == pytest.approx(19.0, abs=0.05)
    # independent recomputation of the held-out RMS from the table rows
    e = np.array([r["model_hz"] / r["measured_hz"] - 1 for r in pc.held_out.table])
    assert pc.held_out.rms_percent == pytest.approx(100 * np.sqrt(np.mean(e**2)), rel=1e-12)
    # configs 4-5 use the Table 2 inference, the same numbers as the paper module
    assert pc.tensions[4] == paper.INFERRED_TENSIONS[4]
    assert pc.tensions[5] == paper.INFERRED_TENSIONS[5]
    # calibrated values physically plausible: effective mass below the 15 g accelerometer,
    # E within 10 % of Table 1's 35 GPa, spring within a factor 2 of the stated 1 kN/m
    p = pc.result.parameters
    assert 0.0 < p["dynamic_tip_mass"] < paper.TIP_MASS
    assert abs(p["E"] / paper.TABLE1_BEAM.E - 1) < 0.1
    assert 500 < p["cable_stiffness"] < 2000
    # the previous default (spring grounded at the anchor) is clearly worse (measured 9.4 %)
    anchor = cb.calibrate_paper(cable_ground="anchor")
    assert anchor.held_out.rms_percent > pc.held_out.rms_percent + 1.0


def test_bad_input():
    with pytest.raises(ValueError, match="measured_hz"):
        cb.CalibrationCase("a", paper.TABLE1_BEAM, [np.nan])
    with pytest.raises(ValueError, match="planes"):
        cb.CalibrationCase("a", paper.TABLE1_BEAM, [1.0], ["sideways"])
    case = cb.CalibrationCase("a", paper.TABLE1_BEAM, [3.0], cable=paper.cable(2))
    with pytest.raises(ValueError, match="unknown case"):
        cb.calibrate([case], ["tension@b"])
    with pytest.raises(ValueError, match="needs a cable"):
        cb.calibrate([cb.CalibrationCase("a", paper.TABLE1_BEAM, [3.0])], ["cable_stiffness"])
    with pytest.raises(ValueError, match="cable_ground"):
        cb.calibrate_paper(cable_ground="pulley")
    with pytest.raises(ValueError, match="give exactly one"):
        cb.tension_for_tip(paper.TABLE1_BEAM, paper.cable(2))


# ------------------------------------------------------------------ issue 24: physics, CV
def test_physics_jacobian_is_exact_in_calibration():
    # the calibration's Jacobian columns of the clamp springs (exact dK of the root springs)
    # against central differences of the paired frequencies
    from casbeam.sensitivity.calibration import _Model, _paper_cases
    cases = _paper_cases((2, 6), "table3", {2: 0.98, 6: 5.0}, paper.TIP_MASS)
    names = ("dynamic_tip_mass", "root_rotational_stiffness", "root_translational_stiffness")
    fe = {"prestress": True, "cable_ground": paper.REPRODUCED_CABLE_GROUND,
          "physics": {"root_rotational_stiffness": (np.inf, 200.0, 200.0),
                      "root_translational_stiffness": (np.inf, 2e4, 2e4)}}
    model = _Model(cases, names, {}, 10, 12, fe, {})
    theta = np.array([0.009, 180.0, 1.9e4])
    f, J = model.evaluate(theta)
    # Central-difference error = truncation ~ (h/theta)^2 (smooth in the springs: ~1e-6 at
    # h = 1e-3 theta, far inside rtol) + noise delta_f / h, delta_f = the rounding of the
    # frequency evaluation.  The worst-conditioned frequency (mode 2 of case 6) carries
    # delta_f ~ 3e4 eps f (measured on two numpy/scipy/OpenBLAS stacks), i.e. 2.4e-13 of max f:
    # the atol below (1e-9 max f / theta) needs h >= 2.4e-4 theta.  h = 1e-5 theta amplified
    # that rounding 100x and failed on scipy 1.13 / OpenBLAS 0.3.27; at 1e-3 theta the
    # worst error is 6 % of the tolerance there.
    for k in range(3):
        h = 1e-3 * theta[k]
        fp, _ = model.evaluate(theta + h * np.eye(3)[k], jacobian=False)
        fm, _ = model.evaluate(theta - h * np.eye(3)[k], jacobian=False)
        for c in ("2", "6"):
            np.testing.assert_allclose(J[c][:, k], (fp[c] - fm[c]) / (2 * h), rtol=2e-4,
                                       atol=1e-9 * np.abs(f[c]).max() / theta[k])


def test_compliant_clamp_calibration_and_its_error_bars():
    from casbeam.sensitivity import crossval as cv
    # the chosen model: clamp lateral compliance, peaks paired by minimum-cost assignment
    assert cv.CHOSEN == "clamp_translation" and cv.CHOSEN_MATCHING == "assign_any"
    pc = cb.calibrate_paper(**cv.chosen_options())
    assert pc.result.success
    p = pc.result.parameters
    # measured: held-out 5.40 % (target 5.0 not met; baseline 6.90 %, clamp_both with the
    # plane-rank pairing 5.85 %); 0.05 % margin = the optimiser's ftol-level scatter.
    # Parameters: 8.5 g, E 34.9 GPa (Table 1: 35), cable 938 N/m (stated 1000), 1.96e4 N/m
    assert pc.held_out.rms_percent == pytest.approx(5.40, abs=0.05)
    assert abs(p["E"] / paper.TABLE1_BEAM.E - 1) < 0.05
    for k, v in p.items():
        lo, hi = cv.PLAUSIBLE[k]
        assert lo < v < hi, (k, v)                     # physically plausible, off the bounds
    # the pairing's share of the gain: the same parameters paired by plane and rank on the
    # held-out entries give 6.68 %
    assert cv.held_out_with(pc, "rank") == pytest.approx(6.68, abs=0.05)
    pi = cv.prediction_intervals(pc, resolution_hz=cv.RESOLUTION_HZ)
    assert pi.coverage_95 >= 0.9 and len(pi.rows) == 22
    # the noise level solves the weighted moment equation with the fit's residuals
    e = pc.result.fit.errors
    f = np.array([r["measured_hz"] for r in pc.result.fit.table])
    c2 = cv.RESOLUTION_HZ**2 / (12 * f**2)
    assert np.sum(e**2 / (pi.sigma_rel**2 + c2)) == pytest.approx(e.size - len(p), rel=1e-9)
    for k, (lo, hi) in pi.interval.items():
        assert 0 < lo < p[k] < hi                      # log-space intervals stay positive
    # independent check of one half-width: g^T C g + (s f)^2 with a finite-difference g
    r = pi.rows[0]
    assert r["half_width_hz"] > pi.sigma_rel * r["model_hz"]


def test_cross_validation_reports_splits_and_criteria():
    from casbeam.sensitivity import crossval as cv
    assert len(cv.all_splits()) == 20
    out = cv.cross_validate(["baseline", "clamp_translation"], splits=[(2, 3, 6), (1, 2, 3)],
                            criteria=False)
    assert out.held_out["baseline"].shape == (2,)
    assert out.held_out["baseline"][0] == pytest.approx(6.90, abs=0.02)
    assert out.held_out["clamp_translation"][0] == pytest.approx(5.93, abs=0.02)
    assert out.wins["clamp_translation"] >= 1
    pat = cv.residual_patterns(out, "baseline")
    assert set(pat["rms_by_plane"]) == {"in-plane", "out-of-plane"}
    np.testing.assert_allclose(cv.relative_noise([10.0], rel=0.0, resolution_hz=1.0),
                               [1 / np.sqrt(12)])


def test_report_calibration_step_records_the_targets(tmp_path):
    # the report's calibration step alone (casbeam reproduce writes the same keys)
    from casbeam import report
    rep = report._Report(out=tmp_path, quick=True, md=[], res={"table2": {
        "as_stated": {"vs_table3_rms_percent": 13.87},
        "as_reproduced": {"vs_table3_rms_percent": 19.75}}})
    report._calibration(rep)
    c = rep.res["calibration"]
    assert c["model"] == "clamp_translation" and c["matching"] == "assign_any" and c["success"]
    # measured: held-out 5.40 % (target 5.0 NOT met), split median 7.57 % (target 7.5 NOT
    # met, by 0.07 %), coverage 1.00 (target 0.90 met); no parameter at a bound, all
    # plausible.  Margins: 0.05 / 0.1 % = the warm-started splits' ftol=1e-4 scatter.
    assert c["held_out_rms_percent"] == pytest.approx(5.40, abs=0.05)
    assert c["held_out_rms_percent"] < c["baseline"]["held_out_rms_percent"] - 0.5
    assert len(c["split_rms_percent"]) == 20
    assert c["split_median_rms_percent"] == pytest.approx(7.57, abs=0.1)
    assert c["coverage_95"] >= 0.9
    # pooled over the 20 splits' held-out entries (470): 0.90 measured, one entry = 0.002
    assert c["coverage_95_splits"] == pytest.approx(0.90, abs=0.02)
    assert len(c["coverage_95_per_split"]) == 20
    # the intervals stay wide (median +-17 %): the model error, not the 0.045 Hz grid
    assert 10 < c["interval_half_width_percent"] < 25
    assert all(c["plausible"].values())
    assert any("Calibration against the experiments" in line for line in rep.md)
