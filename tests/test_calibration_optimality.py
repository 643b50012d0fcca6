"""Calibration: scale-invariant stationarity check (noise-weighted fits) and tube parameters."""

from __future__ import annotations

import numpy as np
import pytest

import casbeam as cb
from casbeam import paper
from casbeam.sensitivity._optimality import first_order_optimal, optimality_tolerance


def test_first_order_check_is_invariant_to_residual_weights():
    # linear least squares with a nonzero residual: the exact optimum passes for any weight
    # scale (the old absolute test |g| <= 1e-6 max|J| failed above weights ~1e2); a point
    # displaced by 1e-3 of the solution does not
    rng = np.random.default_rng(3)
    J0, b = rng.normal(size=(20, 3)), rng.normal(size=20)
    x = np.linalg.lstsq(J0, b, rcond=None)[0]
    free = np.full(3, np.inf)
    for w in (1e-3, 1.0, 1e4):
        J, r = w * J0, w * (J0 @ x - b)
        assert first_order_optimal(J, r, x, -free, free, ftol=1e-10)
        rb = w * (J0 @ (x + 1e-3 * np.abs(x).max()) - b)
        assert not first_order_optimal(J, rb, x, -free, free, ftol=1e-10)
    # a bound that the gradient pushes against is active: a KKT point, not a failure
    xb = np.array([0.0, 0.0, 0.0])
    lo = np.array([0.0, -np.inf, -np.inf])
    J = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    assert first_order_optimal(J, np.array([1.0, 0.0, 0.0]), xb, lo, free, ftol=1e-10)
    assert not first_order_optimal(J, np.array([-1.0, 0.0, 0.0]), xb, lo, free, ftol=1e-10)
    # trf approaches a bound only asymptotically: 1e-5 from it (relative), a gradient pushing
    # towards it counts with that distance (Coleman-Li); half-way it does not
    J2 = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    r2 = np.array([1.0, 0.0, 1e-3])                       # cosine 1 with the first column
    lo2, hi2 = np.array([0.26, -np.inf]), np.full(2, np.inf)
    assert first_order_optimal(J2, r2, [0.26 + 1e-5, 0.0], lo2, hi2, ftol=1e-6)
    assert not first_order_optimal(J2, r2, [0.76, 0.0], lo2, hi2, ftol=1e-6)
    assert not first_order_optimal(J2, -r2, [0.26 + 1e-5, 0.0], lo2, hi2, ftol=1e-6)
    assert optimality_tolerance(1e-10) == pytest.approx(1e-4)


def _case(sigma=None):
    # config 2 with three measured entries, fitted by one parameter: a nonzero residual
    f = paper.TABLE3[:3, 1]
    return cb.CalibrationCase("2", paper.TABLE1_BEAM, f, paper.TABLE2_PLANES[:3, 1],
                              cable=paper.cable(2), tip_mass=0.015, sigma_hz=sigma)


def test_weighted_fit_reports_success_at_the_known_optimum():
    # sigma_i = s f_i makes the weighted residuals the relative ones over s: the optimum is
    # the unweighted one and the cost scales by 1 / s^2 (s = 1 %: gradient x 1e4)
    plain = cb.calibrate([_case()], ["dynamic_tip_mass"])
    s = 0.01
    weighted = cb.calibrate([_case(s * paper.TABLE3[:3, 1])], ["dynamic_tip_mass"])
    assert plain.success and weighted.success, weighted.message
    assert plain.fit.rms_percent > 1.0                          # a real residual
    # both stop on ftol = 1e-10 in the cost: the optimum agrees to ~1e-5 relative
    assert weighted.parameters["dynamic_tip_mass"] == pytest.approx(
        plain.parameters["dynamic_tip_mass"], rel=1e-5)
    assert weighted.cost == pytest.approx(plain.cost / s**2, rel=1e-6)
    # and it is a minimum: the cost rises on both sides (1e-3 relative step)
    m0 = weighted.parameters["dynamic_tip_mass"]
    sig = s * paper.TABLE3[:3, 1]
    costs = []
    for m in (m0 * (1 - 1e-3), m0, m0 * (1 + 1e-3)):
        pr = cb.predict([_case()], {"dynamic_tip_mass": m})
        costs.append(0.5 * np.sum(((pr.model_hz["2"] - paper.TABLE3[:3, 1]) / sig) ** 2))
    assert costs[1] < costs[0] and costs[1] < costs[2]


def test_noise_weighted_paper_fit_succeeds():
    # the fit of the chosen model weighted by sigma_i^2 = (s f)^2 + D^2/12: cost (m - n) / 2
    from casbeam.sensitivity.crossval import noise_weighted
    pc = noise_weighted()
    res = pc.result
    m, n = len(res.fit.table), len(res.names)
    assert res.success, res.message
    assert res.cost == pytest.approx((m - n) / 2, rel=1e-3)   # s solves the moment equation


def _tube(wall):
    return cb.TaperedBeam(2.0, 0.012, 0.005, 120e9, 1600.0, nu=0.3, wall=wall)


def _tube_case(wall, f=None, name="a"):
    cable = cb.Cable(anchor=(0.1, -0.6), tension=2.0, stiffness=1000.0)
    if f is None:
        f = np.ones(6)
    return cb.CalibrationCase(name, _tube(wall), f, cable=cable, tip_mass=0.005)


def test_calibrate_recovers_a_tube_wall_thickness():
    # synthetic frequencies of the tapered_tube case at a 0.8 mm wall; start at 0.6 mm.  The
    # data are exact, so the fit must return the truth to the solver's tolerance
    truth = 0.8e-3
    f = cb.predict([_tube_case(truth)], None, n_modes=8).model_hz["a"]
    res = cb.calibrate([_tube_case(0.6e-3, f)], ["wall"], n_modes=8)
    assert res.success
    assert res.parameters["wall"] == pytest.approx(truth, rel=1e-6)
    assert res.fit.rms_percent < 1e-5
    # the Jacobian column is the exact d f / d wall: against a central difference
    h = 1e-3 * truth
    fp, fm = (cb.predict([_tube_case(truth + d)], None, n_modes=8).model_hz["a"]
              for d in (h, -h))
    np.testing.assert_allclose(res.jacobian_hz[:, 0], (fp - fm) / (2 * h), rtol=1e-4)


def test_tube_parameter_on_a_solid_rod_is_refused():
    case = cb.CalibrationCase("2", paper.TABLE1_BEAM, [2.8, 6.0], ["out-of-plane", "in-plane"],
                              cable=paper.cable(2), tip_mass=0.015)
    with pytest.raises(ValueError, match=r"'wall'.*hollow tube.*solid"):
        cb.calibrate([case], ["wall"])
    with pytest.raises(ValueError, match=r"'d_inner_root'.*bore.*constant wall"):
        cb.calibrate([_tube_case(0.8e-3)], ["d_inner_root"])


def test_calibrate_recovers_a_tapered_bore():
    # a bore tapering from 10.4 to 3.6 mm (the tapered_tube case's alternative) with the root
    # diameter unknown: exact synthetic data, start 10 % low
    cable = cb.Cable(anchor=(0.1, -0.6), tension=2.0, stiffness=1000.0)

    def case(di0, f=None):
        beam = cb.TaperedBeam(2.0, 0.012, 0.005, 120e9, 1600.0, nu=0.3, d_inner_root=di0,
                              d_inner_tip=0.0036)
        return cb.CalibrationCase("b", beam, np.ones(6) if f is None else f, cable=cable,
                                  tip_mass=0.005)
    f = cb.predict([case(0.0104)], None, n_modes=8).model_hz["b"]
    res = cb.calibrate([case(0.0094, f)], ["d_inner_root"], n_modes=8)
    assert res.success and res.parameters["d_inner_root"] == pytest.approx(0.0104, rel=1e-6)
