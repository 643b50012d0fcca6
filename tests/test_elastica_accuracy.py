"""Error estimate, adaptive mesh, scale invariance and equilibrium stability of the statics."""

import math
import pickle
import warnings

import numpy as np
import pytest

from casbeam import (AccuracyWarning, Cable, TaperedBeam, UnstableEquilibriumWarning, paper,
                     solve_elastica, solve_elastica_sweep)

UNIFORM = TaperedBeam(1.0, 0.01, 0.01, 70e9, 2700.0)
EI_U = float(UNIFORM.EI(0.0))


# ------------------------------------------------------------------- estimate and adaptivity
def test_estimate_tracks_the_analytic_error_of_a_circular_arc():
    # pure tip moment: the exact shape is a circular arc of radius EI/M (closed form)
    M = 5.0 * EI_U
    R = EI_U / M
    exact = np.array([R * math.sin(1 / R), R * (1 - math.cos(1 / R))])
    for n in (2, 3, 4):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", AccuracyWarning)   # coarse on purpose
            sol = solve_elastica(UNIFORM, tip_moment=M, gravity=0.0, n_intervals=n,
                                 adaptive=False, degree=3)
        true = sol.tip - exact
        est = sol.error_estimate.tip_vector
        # the adjoint-weighted defect is asymptotically exact: 10 % on these coarse meshes
        # (the issue asks for a factor 10), and it gets the direction of the error right
        assert np.linalg.norm(est - true) < 0.1 * np.linalg.norm(true), (n, est, true)


def test_adaptive_default_meets_tol_position_from_a_coarse_start():
    M = 5.0 * EI_U
    R = EI_U / M
    exact = np.array([R * math.sin(1 / R), R * (1 - math.cos(1 / R))])
    with warnings.catch_warnings():
        warnings.simplefilter("error", AccuracyWarning)
        sol = solve_elastica(UNIFORM, tip_moment=M, gravity=0.0, n_intervals=1, degree=3)
    assert sol.stats["refinements"] >= 2 and sol.stats["n_intervals"] >= 4
    # 1e-8 L is the default tolerance; the estimate's own accuracy (10 %) gives the margin
    assert sol.error_estimate.tip <= 1e-8
    assert np.linalg.norm(sol.tip - exact) <= 1.2e-8


def test_accuracy_warning_names_the_estimate_when_the_budget_runs_out():
    with pytest.warns(AccuracyWarning, match=r"estimated tip error [0-9.e+-]+ m exceeds"):
        sol = solve_elastica(UNIFORM, tip_moment=5.0 * EI_U, gravity=0.0, n_intervals=1,
                             degree=2, max_intervals=2)
    assert sol.stats["n_intervals"] == 2 and sol.error_estimate.tip > 1e-8


def test_paper_configurations_keep_their_mesh_and_answer(paper_statics):
    # the paper's rod is accurate on the 8 x 5 mesh (estimate < 1e-10 m): nothing refined,
    # so the answers are those of the fixed mesh to round-off (issue: within 1e-10 m)
    for cfg, sol in paper_statics.items():
        assert sol.stats["refinements"] == 0 and sol.stats["n_unknowns"] == 196
        assert sol.error_estimate.tip < 1e-10
        fixed = solve_elastica(sol.beam, cable=sol.cable, tip_mass=sol.tip_mass, adaptive=False)
        assert np.max(np.abs(fixed.tip - sol.tip)) < 1e-12
        assert sol.stable and sol.branch == "zero-load branch"


def test_max_estimate_bounds_the_error_between_mesh_points():
    # inside the intervals the polynomials are O(h^(d+1)), not superconvergent
    M = 5.0 * EI_U
    R = EI_U / M
    sol = solve_elastica(UNIFORM, tip_moment=M, gravity=0.0)
    s = np.linspace(0.0, 1.0, 401)
    st = sol.evaluate(s)
    err = np.max(np.hypot(st.x - R * np.sin(s / R), st.y - R * (1 - np.cos(s / R))))
    # an estimate, not a bound: within a factor 10 either way
    assert 0.1 * err < sol.error_estimate.max < 10 * err


# ------------------------------------------------------------------------------ scaling
@pytest.mark.parametrize("k", [1e-3, 1e3])
def test_scaling_material_and_loads_changes_neither_shape_nor_steps(k):
    # E, rho, tension, tip mass and tip loads times k: the same nondimensional problem
    b = paper.TABLE1_BEAM
    base = dict(cable=paper.cable(6), tip_mass=0.015, tip_force=(0.01, 0.02),
                tip_moment=0.001)
    ref = solve_elastica(b, **base)
    c = base["cable"]
    sol = solve_elastica(b.replace(E=b.E * k, rho=b.rho * k), cable=c.replace(tension=c.tension * k),
                         tip_mass=0.015 * k, tip_force=(0.01 * k, 0.02 * k), tip_moment=0.001 * k)
    s = np.linspace(0.0, b.length, 51)
    a, r = sol.evaluate(s), ref.evaluate(s)
    # identical nondimensional iterates up to the round-off of the scaled inputs: 1e-10 L
    assert np.max(np.hypot(a.x - r.x, a.y - r.y)) < 1e-10 * b.length
    assert np.allclose(a.moment, k * r.moment, rtol=1e-9, atol=1e-12 * k)
    # step counts within 2x (issue); in fact equal
    assert ref.stats["continuation_steps"] / 2 <= sol.stats["continuation_steps"] \
        <= 2 * max(ref.stats["continuation_steps"], 1)
    assert sol.stats["n_intervals"] == ref.stats["n_intervals"]


# ---------------------------------------------------------------------------- stability
def test_stability_margin_matches_euler_buckling_of_a_uniform_cantilever():
    # second variation of a straight uniform cantilever under an axial dead load P:
    # -psi'' - (P L^2/EI) psi on psi(0) = psi'(1) = 0 has lowest eigenvalue pi^2/4 - P L^2/EI
    for f in (0.0, 1.0, 2.4):
        sol = solve_elastica(UNIFORM, tip_force=(-f * EI_U, 0.0), gravity=0.0)
        assert sol.stability_margin == pytest.approx(math.pi**2 / 4 - f, abs=1e-8)
        assert sol.stable
    with pytest.warns(UnstableEquilibriumWarning, match="unstable"):
        sol = solve_elastica(UNIFORM, tip_force=(-3.0 * EI_U, 0.0), gravity=0.0,
                             continuation="never")
    assert sol.stability_margin == pytest.approx(math.pi**2 / 4 - 3.0, abs=1e-8)
    assert sol.stable is False


def test_near_symmetric_compression_continues_to_the_buckled_stable_branch():
    # issue case: anchor 1e-6 off the axis behind the tip, P = 20 EI/L^2 (far beyond the
    # critical load): the straight equilibrium is unstable; the branch connected to zero
    # load (through the tiny imperfection) is buckled and stable
    cable = Cable((0.0, 1e-6), 20.0 * EI_U)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnstableEquilibriumWarning)
        sol = solve_elastica(UNIFORM, cable=cable, gravity=0.0)
    assert sol.stable and sol.stability_margin > 1.0
    assert "buckled" in sol.branch
    assert np.hypot(*sol.tip) < 0.5           # folded back towards the anchor at the clamp
    # the sweep from zero load follows the same branch
    sw = solve_elastica_sweep(UNIFORM, np.linspace(0.0, 20.0 * EI_U, 41), cable=cable,
                              gravity=0.0)
    assert np.max(np.abs(sw.tip[-1] - sol.tip)) < 1e-9
    assert np.all(sw.stability_margin > 0) and "switched" in sw.branch
    assert repr(sw).startswith("ElasticaSweep(") and len(repr(sw)) < 400
    assert pickle.loads(pickle.dumps(sw)).tip == pytest.approx(sw.tip, abs=0)
    # the other side of the imperfection gives the mirror image
    mirror = solve_elastica(UNIFORM, cable=Cable((0.0, -1e-6), 20.0 * EI_U), gravity=0.0)
    assert mirror.tip == pytest.approx([sol.tip[0], -sol.tip[1]], abs=1e-6)


def test_solution_pickles_with_its_estimate_and_stability(paper_statics):
    sol = paper_statics[6]
    back = pickle.loads(pickle.dumps(sol))
    assert back.error_estimate.tip == sol.error_estimate.tip
    assert back.stability_margin == pytest.approx(sol.stability_margin, rel=1e-12)
    assert "tip error est." in repr(sol) and len(repr(sol)) < 300
