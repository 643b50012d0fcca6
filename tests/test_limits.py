"""Every documented maximum works at the maximum, or is refused with a clear error (issue 20).

Tolerances: the reference values are converged solutions on other meshes; the limits are
checked at the discretisation/rounding level their conditioning allows (stated per test).
"""

import time
import warnings

import numpy as np
import pytest

from casbeam import (InaccurateSolutionWarning, TaperedBeam, build_fe_model, modal_analysis,
                     paper, solve_elastica)
from casbeam.beam import MAX_PROFILE_POINTS
from casbeam.fem import MAX_ELEMENTS

KW = dict(cable=paper.cable(6), tip_mass=paper.TIP_MASS)


@pytest.fixture(scope="module")
def reference():
    return solve_elastica(paper.TABLE1_BEAM, n_intervals=32, degree=8, adaptive=False, **KW)


def test_n_intervals_at_the_maximum_is_accurate_and_affordable(reference):
    t0 = time.perf_counter()
    sol = solve_elastica(paper.TABLE1_BEAM, n_intervals=256, max_intervals=256, **KW)
    # measured 6-8 s and 0.35 GB on a loaded 2-core machine (1024 intervals needed 6 GiB)
    assert time.perf_counter() - t0 < 60.0
    # both meshes are converged to rounding: 1e-12 m is 1e4 eps of the 1 m scale, the
    # rounding accumulated over 1280 collocation angles
    assert np.max(np.abs(sol.tip - reference.tip)) < 1e-12
    assert sol.error_estimate.tip < 1e-12 and sol.stable


@pytest.mark.parametrize("kw, words", [
    (dict(n_intervals=257), "n_intervals = 257 is out of range"),
    (dict(max_intervals=1024), "max_intervals = 1024 is out of range"),
    (dict(n_intervals=200, degree=8), "n_intervals \\* degree"),
])
def test_meshes_beyond_the_maximum_are_refused(kw, words):
    with pytest.raises(ValueError, match=words):
        solve_elastica(paper.TABLE1_BEAM, **kw, **KW)


@pytest.mark.parametrize("degree", [8, 10, 12])
def test_error_estimate_is_right_at_high_degree(degree, reference):
    sol = solve_elastica(paper.TABLE1_BEAM, degree=degree, adaptive=False, **KW)
    true = float(np.hypot(*(sol.tip - reference.tip)))
    # both are at rounding here (true <= 1e-15 m); the estimate was 1.9e-8 at degree 12
    # (monomial Vandermonde inverse): now it stays below 1e-12 m, 1e4 below tol_position
    assert true < 1e-13 and sol.error_estimate.tip < 1e-12
    assert sol.error_estimate.n_intervals == 8


def test_profile_table_at_the_maximum_is_fast():
    s = np.linspace(0.0, 1.0, MAX_PROFILE_POINTS)
    d = 0.01 - 0.005 * s + 0.0005 * np.sin(7 * s)
    beam = TaperedBeam.from_profile(1.0, (s, d), 70e9, 2700.0)
    # the area integral of the table is exact and vectorised: against 8-point Gauss per
    # segment (exact for the quadratic integrand) to rounding
    u = np.linspace(0.0, 1.0, 37)
    gauss = np.array([beam._integrate_area(beam.breakpoints, v) for v in u])
    assert np.max(np.abs(beam.area_integral(u) - gauss)) < 1e-16
    t0 = time.perf_counter()
    sol = solve_elastica(beam, tip_force=(0.0, -5.0))
    assert time.perf_counter() - t0 < 30.0          # measured 2.5 s (201 points took 14 s)
    assert sol.error_estimate.within_tolerance
    with pytest.raises(ValueError, match="profile table has 258 points"):
        TaperedBeam.from_profile(1.0, (np.linspace(0, 1, 258), np.full(258, 0.01)), 70e9,
                                 2700.0)


def test_fe_mesh_at_the_maximum_is_accurate_and_beyond_is_refused():
    sol = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS)
    ref = modal_analysis(build_fe_model(sol, n_elements=400), 4).frequencies_hz
    with warnings.catch_warnings():
        warnings.simplefilter("error", InaccurateSolutionWarning)
        top = modal_analysis(build_fe_model(sol, n_elements=MAX_ELEMENTS), 4).frequencies_hz
    # rounding in the pencil (condition estimate 1.8e15 at 2000 elements) scatters the
    # frequencies by about 1e-5 relative between 400 and 3000 elements (measured 8.4e-6):
    # the maximum is where that scatter is still below the 1e-4 a frequency tolerance asks
    assert np.max(np.abs(top / ref - 1)) < 3e-5
    with pytest.raises(ValueError, match="out of range"):
        build_fe_model(sol, n_elements=MAX_ELEMENTS + 1)


def test_fe_ill_conditioning_is_detected(monkeypatch):
    import casbeam.modal as modal
    sol = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS)
    model = build_fe_model(sol, n_elements=MAX_ELEMENTS)
    res = modal_analysis(model, 2)
    kappa = modal.pencil_condition(model, float(res.eigenvalues[0]))
    # the estimate grows as n^4 (bending): 1.8e15 at 2000 elements on the paper's rod, so
    # eps * kappa = 0.4, below the warning level 1; lowering the level shows the warning
    assert 1e15 < kappa < 1e16
    monkeypatch.setattr(modal, "ILL_CONDITIONED", 0.1)
    with pytest.warns(InaccurateSolutionWarning, match="ill-conditioned"):
        modal_analysis(model, 2)


def test_positive_shift_is_refused():
    sol = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS)
    model = build_fe_model(sol, n_elements=40)
    with pytest.raises(ValueError, match="sigma = 1000000000000.0 is out of range"):
        modal_analysis(model, 4, method="sparse", sigma=1e12)
    low = modal_analysis(model, 4, method="sparse", sigma=-1e4).frequencies_hz
    dense = modal_analysis(model, 4, method="dense").frequencies_hz
    assert np.allclose(low, dense, rtol=1e-8)       # the lowest, at any shift below them
