"""LMI H-infinity synthesis: against Riccati, analytic optima, singular problems, multi-model."""

import warnings

import numpy as np
import pytest
from hinf_examples import (
    octave_example,
    random_plant,
    scalar_output_feedback,
    scalar_state_feedback,
    sp_example_2_11,
)

from casbeam.errors import AssumptionError, InaccurateSolutionWarning, SynthesisError
from casbeam.hinf import hinfnorm, hinfsyn, hinfsyn_multimodel, hinfsyn_state_feedback
from casbeam.lti import LTISystem, is_stable, lft

# Near the optimum Clarabel may report "optimal_inaccurate" (surfaced as a warning by design);
# these tests verify every closed loop independently, so the warning is expected there.
_inaccurate_ok = pytest.mark.filterwarnings("ignore::casbeam.errors.InaccurateSolutionWarning")


def check_certificate(r, P, nmeas, ncon):
    cl = lft(P, r.controller, nmeas, ncon)
    assert is_stable(cl)
    assert hinfnorm(cl)[0] <= r.gamma * (1 + 1e-6)


@_inaccurate_ok
def test_skogestad_postlethwaite_2_11_both_methods():
    ex = sp_example_2_11()
    ric = hinfsyn(ex.plant, 1, 1, method="riccati")
    lmi = hinfsyn(ex.plant, 1, 1, method="lmi")
    check_certificate(lmi, ex.plant, 1, 1)
    assert abs(lmi.gamma - ex.gamma_opt) <= ex.gamma_abs_precision      # published 1.37
    # the SDP optimum and the certified LMI design are within 1e-3 of the Riccati optimum
    # (this LMI optimum is approached only as S -> inf, Y is singular: 1e-3 is what
    # Clarabel's 1e-8 tolerances deliver here)
    assert abs(lmi.diagnostics["gamma_opt"] / ric.gamma - 1) < 1e-3
    assert abs(lmi.gamma / ric.gamma - 1) < 1e-3
    # never below the certified Riccati optimum (beyond the Riccati bisection tolerance)
    assert lmi.closed_loop_norm >= ric.diagnostics["gamma_lower"] * (1 - 1e-6)
    assert lmi.diagnostics["compile_time"] > 0 and lmi.diagnostics["solver"] == "CLARABEL"


@pytest.mark.parametrize("a", [-1.0, 0.0, 1.0])
def test_scalar_analytic_optimum(a):
    ex = scalar_output_feedback(a)
    r = hinfsyn(ex.plant, 1, 1, method="lmi")
    # SDP optimum to solver precision (1e-6), certified design within the 1e-4 back-off
    assert r.diagnostics["gamma_opt"] == pytest.approx(ex.gamma_opt, rel=1e-6)
    assert ex.gamma_opt * (1 - 1e-6) <= r.gamma <= ex.gamma_opt * (1 + 2e-4)
    check_certificate(r, ex.plant, 1, 1)


def test_octave_example_zero_optimum():
    ex = octave_example()
    r = hinfsyn(ex.plant, 1, 1, method="lmi")
    # gamma_opt = 0: the SDP reaches it to its absolute tolerance
    assert r.closed_loop_norm < 1e-3
    check_certificate(r, ex.plant, 1, 1)


@_inaccurate_ok
def test_random_plants_lmi_vs_riccati():
    for seed in range(6):
        for kw in ({}, {"d11": True, "d22": True}):
            P = random_plant(seed, **kw)
            ric = hinfsyn(P, 1, 1, method="riccati")
            lmi = hinfsyn(P, 1, 1, method="lmi")
            check_certificate(lmi, P, 1, 1)
            # the SDP optimum agrees with the Riccati bisection to 1e-3 (target), and
            # a certified controller exists within 2% of it (reconstruction target)
            assert abs(lmi.diagnostics["gamma_opt"] / ric.gamma - 1) < 1e-3
            assert lmi.gamma <= 1.02 * ric.gamma
            # an independent method cannot beat the Riccati optimum (1e-6: bisection tol)
            assert lmi.closed_loop_norm >= ric.diagnostics["gamma_lower"] * (1 - 1e-6)


def test_singular_problem_where_riccati_fails():
    # x' = -x + w + u, z = [x; 0.1 u]-free version: z = x only (D12 = 0), y = x + n
    P = LTISystem([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    with pytest.raises(AssumptionError):
        hinfsyn(P, 1, 1, method="riccati")
    r = hinfsyn(P, 1, 1, method="lmi")
    check_certificate(r, P, 1, 1)
    # independent reference: the regular problem with a small control penalty eps u has
    # gamma(eps) >= the singular infimum, so the LMI result must not exceed it (eps = 1e-2,
    # plus the LMI back-off 1e-2 at most)
    eps = 1e-2
    Preg = LTISystem([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
                     [[0.0, 0.0, 0.0], [0.0, 0.0, eps], [0.0, 1.0, 0.0]])
    g_reg = hinfsyn(Preg, 1, 1).gamma
    assert r.gamma <= g_reg * 1.01


def test_scs_solver_selectable():
    ex = scalar_output_feedback(0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InaccurateSolutionWarning)
        r = hinfsyn(ex.plant, 1, 1, method="lmi", solver="SCS")
    check_certificate(r, ex.plant, 1, 1)
    assert r.diagnostics["solver"] == "SCS"
    # a first-order solver at 1e-7 tolerances: the design is within 1% of sqrt(2)
    assert r.gamma == pytest.approx(np.sqrt(2), rel=1e-2)


def _starved_scs(P):
    try:
        hinfsyn(P, 1, 1, method="lmi", solver="SCS",
                solver_options={"max_iters": 30, "eps_abs": 1e-12, "eps_rel": 1e-12})
    except SynthesisError:
        pass   # the warning must have been raised before any failure


def test_inaccurate_status_is_a_warning():
    ex = scalar_output_feedback(0.0)
    with pytest.warns(InaccurateSolutionWarning):
        _starved_scs(ex.plant)


def test_bad_solver_and_partition():
    ex = scalar_output_feedback(0.0)
    with pytest.raises(ValueError, match="solver"):
        hinfsyn(ex.plant, 1, 1, method="lmi", solver="MOSEKX")
    with pytest.raises(ValueError, match="ncon"):
        hinfsyn(ex.plant, 1, 5, method="lmi")


# ------------------------------------------------------------------------ state feedback


@pytest.mark.parametrize("a", [-1.0, -3.0])
def test_state_feedback_analytic(a):
    P, g_opt = scalar_state_feedback(a)
    r = hinfsyn_state_feedback(P, 1)
    assert r.diagnostics["gamma_opt"] == pytest.approx(g_opt, rel=1e-6)   # SDP precision
    assert g_opt * (1 - 1e-6) <= r.gamma <= g_opt * (1 + 2e-4)            # back-off 1e-4
    # the optimal gain is F = 1/a
    assert r.controller.D[0, 0] == pytest.approx(1.0 / a, rel=2e-2)
    assert hinfnorm(r.closed_loop)[0] <= r.gamma * (1 + 1e-6)


def test_state_feedback_bounds_output_feedback():
    # full-state information can only help: gamma_sf <= gamma_of (Riccati) for the same z
    P = random_plant(3, n=4)
    of = hinfsyn(P, 1, 1)
    sf = hinfsyn_state_feedback(P, 1, nmeas=1)
    assert sf.gamma <= of.gamma * (1 + 1e-6)
    assert sf.controller.D.shape == (1, 4)


def test_multimodel_common_gain():
    pl = [scalar_state_feedback(a)[0] for a in (-1.0, -3.0)]
    r = hinfsyn_multimodel(pl, 1)
    singles = [hinfsyn_state_feedback(p, 1).gamma for p in pl]
    # one gain for both plants costs at least the worse single-plant optimum
    assert r.gamma >= max(singles) * (1 - 1e-6)
    assert len(r.closed_loops) == 2
    for cl, nrm in zip(r.closed_loops, r.closed_loop_norms):
        assert is_stable(cl) and hinfnorm(cl)[0] == pytest.approx(nrm, rel=1e-12)
        assert nrm <= r.gamma * (1 + 1e-6)
    # with a single plant the multi-model design is the state-feedback design
    one = hinfsyn_multimodel(pl[:1], 1)
    assert one.gamma == pytest.approx(singles[0], rel=1e-4)


def test_multimodel_bad_input():
    with pytest.raises(ValueError, match="non-empty"):
        hinfsyn_multimodel([], 1)
    p1 = scalar_state_feedback(-1.0)[0]
    p2 = random_plant(0)
    with pytest.raises(ValueError, match="same sizes"):
        hinfsyn_multimodel([p1, p2], 1)


def test_flexible_structure_all_methods():
    """Lightly damped modal chain (order 8): LMI vs Riccati, judged by their closed loops.

    (python-control on this family: see benchmarks/bench_hinf.py; ~5 s per plant.)
    """
    from hinf_examples import modal_chain_plant
    P = modal_chain_plant(3, seed=1)
    ric = hinfsyn(P, 1, 1, method="riccati")
    lmi = hinfsyn(P, 1, 1, method="lmi")
    check_certificate(ric, P, 1, 1)
    check_certificate(lmi, P, 1, 1)
    assert abs(lmi.gamma / ric.gamma - 1) < 1e-3            # target: within 1e-3 of Riccati
    assert lmi.closed_loop_norm >= ric.diagnostics["gamma_lower"] * (1 - 1e-6)


def test_multimodel_output_feedback_heuristic():
    from casbeam.hinf import hinfsyn_multimodel_output
    plants = [scalar_output_feedback(a).plant for a in (-1.0, -0.5, 0.0)]
    r = hinfsyn_multimodel_output(plants, 1, 1)
    worst_single = max(scalar_output_feedback(a).gamma_opt for a in (-1.0, -0.5, 0.0))
    # one controller cannot beat the hardest plant's own optimum (sqrt(2) at a = 0) ...
    assert r.gamma >= worst_single * (1 - 1e-6)
    # ... and here the common-Lyapunov heuristic gets within 1 % of it (backoff 1e-2)
    assert r.gamma <= worst_single * 1.01
    for P, cl, nrm in zip(plants, r.closed_loops, r.closed_loop_norms):
        assert is_stable(cl) and nrm <= r.gamma * (1 + 1e-6)
        assert hinfnorm(lft(P, r.controller))[0] == pytest.approx(nrm, rel=1e-9)
    with pytest.raises(ValueError, match="D22 = 0"):
        hinfsyn_multimodel_output([random_plant(0, d22=True)], 1, 1)


@_inaccurate_ok
def test_closed_form_reconstruction_meets_the_1e3_target():
    """The controller is rebuilt in closed form from the stage-1 (R, S) (no second SDP) and the
    certified design is within the issue's 1e-3 of the Riccati optimum on every plant here."""
    from hinf_examples import modal_chain_plant
    P = modal_chain_plant(3, seed=1)
    ric = hinfsyn(P, 1, 1, method="riccati")
    lmi = hinfsyn(P, 1, 1, method="lmi")
    check_certificate(lmi, P, 1, 1)
    assert lmi.diagnostics["reconstruction"] == "explicit"
    # lightly damped chain: the closed-form design reaches the Riccati bisection bracket
    # [gamma_lower, gamma] (1e-6 wide) to 1e-5 (measured 4e-7; the SDP optimum is 1.5e-5 off)
    assert ric.diagnostics["gamma_lower"] * (1 - 1e-6) <= lmi.gamma <= ric.gamma * (1 + 1e-5)
    for seed in range(6):
        for kw in ({}, {"d11": True, "d22": True}):
            P = random_plant(seed, **kw)
            ric = hinfsyn(P, 1, 1, method="riccati")
            lmi = hinfsyn(P, 1, 1, method="lmi")
            # the closed form is tried first; where it is more than 1e-4 above the SDP optimum
            # (seed 0 with D11/D22: 8e-4) the regularised reconstruction is tried too and the
            # better verified loop wins
            assert lmi.diagnostics["reconstruction"].startswith(("explicit", "regularised"))
            # issue target 1e-3 (measured worst 1.2e-5 with the regularised candidate); gamma
            # is the independently computed closed-loop norm, so it is a real, verified design
            assert abs(lmi.gamma / ric.gamma - 1) < 1e-3
            assert lmi.gamma == pytest.approx(lmi.closed_loop_norm, rel=1e-12)


def test_explicit_controller_unit():
    """The closed-form minimiser solves the fixed-Lyapunov bounded-real LMI it is built from."""
    from casbeam.hinf._common import Plant
    from casbeam.hinf.lmi import _explicit_controller, _xcl_from_rs
    # scalar plant a = 0 (gamma_opt = sqrt 2): R = S = r with r^2 > 1 satisfies the coupling
    # strictly and, for r = 1.5 at gamma = 2, both projected LMIs (-2 r + r^2/g + ... < 0)
    pl = Plant(np.zeros((1, 1)), np.array([[1.0, 0.0]]), np.array([[1.0]]),
               np.array([[1.0], [0.0]]), np.array([[1.0]]), np.zeros((2, 2)),
               np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), np.zeros((1, 1)))
    g = 2.0
    X = _xcl_from_rs(np.eye(1) * 1.5, np.eye(1) * 1.5)
    K = _explicit_controller(pl, X, g)
    P = LTISystem(pl.A, np.hstack([pl.B1, pl.B2]), np.vstack([pl.C1, pl.C2]),
                  np.block([[pl.D11, pl.D12], [pl.D21, pl.D22]]))
    cl = lft(P, K, 1, 1)
    A, B, C, D = cl.matrices()
    brl = np.block([[A.T @ X + X @ A, X @ B, C.T], [B.T @ X, -g * np.eye(2), D.T],
                    [C, D, -g * np.eye(2)]])
    # X certifies ||T_zw|| < g for this K: the LMI is negative definite (margin >> rounding)
    assert np.linalg.eigvalsh(0.5 * (brl + brl.T)).max() < -1e-6
    assert is_stable(cl) and hinfnorm(cl)[0] < g
