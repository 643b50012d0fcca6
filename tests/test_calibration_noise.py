"""Measurement error as part of the model: resolution from ties, noise level, intervals,
cross-plane matching (issue 24)."""

from __future__ import annotations

import numpy as np
import pytest

import casbeam as cb
from casbeam import paper
from casbeam.sensitivity import _matching
from casbeam.sensitivity import crossval as cv
from casbeam.sensitivity._noise import tie_resolution


def test_tie_resolution_recovers_a_known_grid():
    # 40 synthetic tables of 30 rows x 6 values, uniform over 5-20 Hz ranges, rounded to a
    # 0.5 Hz grid.  The composite likelihood with the unbiased range is ~10 % low on average
    # (pairs of one row are not independent); without the range correction it was 30 % low.
    rng = np.random.default_rng(1)
    est, inside = [], 0
    for _ in range(40):
        lo, span = rng.uniform(5, 100, 30), rng.uniform(5, 20, 30)
        table = np.round(rng.uniform(lo[:, None], (lo + span)[:, None], (30, 6)) / 0.5) * 0.5
        out = tie_resolution(table)
        est.append(out["resolution_hz"])
        inside += out["interval_95"][0] <= 0.5 <= out["interval_95"][1]
    assert np.mean(est) == pytest.approx(0.5, rel=0.15)
    assert inside >= 36          # a 95 % interval: >= 36 of 40 (binomial 5 % tail at 35)


def test_table3_resolution_supports_the_line_spacing():
    out = tie_resolution(paper.TABLE3)
    assert (out["ties"], out["pairs"]) == (4, 106)
    # the 0.15625 Hz line spacing (2.81, 3.28, 4.06 Hz on it) is inside the 95 % interval
    lo, hi = out["interval_95"]
    assert lo < cv.RESOLUTION_HZ < hi and out["resolution_hz"] == pytest.approx(0.163, abs=0.002)
    with pytest.raises(ValueError, match="tie_hz"):
        tie_resolution(paper.TABLE3, tie_hz=0.0)


def test_noise_level_solves_its_moment_equation():
    e = np.array([0.05, -0.08, 0.02, 0.1, -0.03])
    f = np.array([2.8, 6.0, 14.0, 40.0, 90.0])
    # no resolution: the familiar sqrt(RSS / (m - n))
    assert cv.noise_level(e, f, 2) == pytest.approx(np.sqrt(e @ e / 3), rel=1e-15)
    s = cv.noise_level(e, f, 2, resolution_hz=0.5)
    c2 = 0.5**2 / (12 * f**2)
    assert np.sum(e**2 / (s**2 + c2)) == pytest.approx(3.0, rel=1e-10)
    assert s < np.sqrt(e @ e / 3)               # part of the scatter is the grid's
    # residuals the grid explains alone: no model error
    assert cv.noise_level(1e-4 * np.ones(5), f, 2, resolution_hz=0.5) == 0.0
    with pytest.raises(ValueError, match="more entries"):
        cv.noise_level(e[:2], f[:2], 2)


def test_interval_covariance_is_the_calibrations_and_weighting_changes_little():
    pc = cb.calibrate_paper(**cv.chosen_options())
    pi = cv.prediction_intervals(pc)               # no resolution: s^2 (J^T J)^-1 exactly
    for k in pc.result.names:
        # the same Jacobian and the same s: equal to rounding of the SVD (measured 1e-9)
        assert pi.std[k] == pytest.approx(pc.result.std[k], rel=1e-6)
    # weighting each entry by sqrt((s f)^2 + D^2 / 12): D^2 / 12 is (0.045 Hz)^2, 1.6 % of the
    # lowest mode against s ~ 9 %: the held-out RMS moves by < 0.1 % (measured 0.01 %)
    pw = cv.noise_weighted()
    assert abs(pw.held_out.rms_percent - pc.held_out.rms_percent) < 0.1


def test_cross_plane_assignment_repairs_swapped_plane_labels():
    # measured = the model's first 6 modes, with the labels of one in-plane/out-of-plane
    # pair swapped: the plane-rank pairing picks the wrong modes, "assign_any" the right ones
    st = cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(3), tip_mass=0.015)
    res = cb.modal_analysis(cb.build_fe_model(st, prestress=True), n_modes=12)
    planes = np.asarray(res.planes)[:6].copy()
    i, j = np.flatnonzero(planes == "in-plane")[1], np.flatnonzero(planes == "out-of-plane")[1]
    planes[[i, j]] = planes[[j, i]]
    case = cb.CalibrationCase("x", paper.TABLE1_BEAM, res.frequencies_hz[:6], planes,
                              cable=paper.cable(3), tip_mass=0.015)
    np.testing.assert_array_equal(_matching.pair_modes(case, res, "assign_any"), np.arange(6))
    assert not np.array_equal(_matching.pair_modes(case, res, "rank"), np.arange(6))
