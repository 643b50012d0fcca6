"""LMI pole regions and mixed H2/H-infinity (casbeam.hinf.lmi_regions).

Independent references: closed-loop poles recomputed here with numpy, H2 norms by a scipy
Lyapunov solve, the H2-optimal (LQG) norm from two scipy Riccati equations, the Riccati
H-infinity optimum, and the fixed-order multi-model optimiser for the state-feedback bound.
"""

import numpy as np
import pytest
import scipy.linalg as sla

from casbeam import SynthesisError
from casbeam.hinf import (
    h2hinfsyn,
    hinfstruct,
    hinfsyn,
    hinfsyn_multimodel,
    hinfsyn_regional,
    hinfsyn_state_feedback,
    multimodel_state_feedback,
)
from casbeam.lti import LTISystem, lft

pytest.importorskip("cvxpy")


def _plant(k=4.0, c=0.08, rho=1.0, sigma=1.0):
    """Lightly damped mode (zeta = c / (2 sqrt k)); w = [force, sensor noise], z = [x; rho u],
    y = x + sigma n."""
    A = np.array([[0.0, 1.0], [-k, -c]])
    B = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 1.0]])
    C = np.array([[1.0, 0.0], [0.0, 0.0], [1.0, 0.0]])
    D = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, rho], [0.0, sigma, 0.0]])
    return LTISystem(A, B, C, D)


def _damping(p):
    return -p.real / np.abs(p)


def _h2(A, B, C):
    Pc = sla.solve_continuous_lyapunov(A, -B @ B.T)
    return float(np.sqrt(np.trace(C @ Pc @ C.T)))


@pytest.mark.parametrize("zeta_min, alpha", [(0.3, 0.0), (0.5, 0.5), (0.0, 1.0)])
def test_state_feedback_poles_in_region(zeta_min, alpha):
    P = _plant()
    r = hinfsyn_regional(P, 1, 1, zeta_min=zeta_min, alpha=alpha, state_feedback=True)
    F = r.controller.D
    p = np.linalg.eigvals(P.A + P.B[:, -1:] @ F)          # recomputed, not r.poles
    # the LMIs are strict by 1e-7 (relative); 1e-6 allows the SDP solver's accuracy
    assert np.all(_damping(p) >= zeta_min - 1e-6)
    assert np.all(p.real <= -alpha + 1e-6)
    assert r.hinf_norm <= r.gamma_bound * (1 + 1e-6)
    # constraining the poles can only cost performance
    g_free = hinfsyn_state_feedback(P, 1, nmeas=1).gamma
    assert r.gamma_bound >= g_free * (1 - 1e-5)


def test_output_feedback_poles_in_region_cost_performance():
    P = _plant()
    free = hinfsyn(P, 1, 1, gamma_tol=1e-8)
    p_free = np.linalg.eigvals(lft(P, free.controller).A)
    r = hinfsyn_regional(P, 1, 1, zeta_min=0.4, alpha=0.3)
    p = np.linalg.eigvals(lft(P, r.controller, 1, 1).A)
    assert _damping(p_free).min() < 0.4                    # the optimum is outside the region
    assert np.all(_damping(p) >= 0.4 - 1e-6) and np.all(p.real <= -0.3 + 1e-6)
    assert r.hinf_norm <= r.gamma_bound * (1 + 1e-6)
    assert r.hinf_norm >= free.gamma * (1 - 1e-6)           # nothing beats the optimum
    assert r.min_damping == pytest.approx(_damping(p).min(), abs=1e-9)


def _lqg_norm(P):
    """H2-optimal norm (ZDG Thm 14.7; here D12'[C1 D12] = [0 I], D21 [B1' D21'] = [0 I])."""
    A, B1, B2 = P.A, P.B[:, :2], P.B[:, 2:]
    C1, C2 = P.C[:2], P.C[2:]
    X = sla.solve_continuous_are(A, B2, C1.T @ C1, np.eye(1))
    Y = sla.solve_continuous_are(A.T, C2.T, B1 @ B1.T, np.eye(1))
    F = -B2.T @ X
    return float(np.sqrt(np.trace(B1.T @ X @ B1) + np.trace(F @ Y @ F.T)))


def test_pure_h2_bound_approaches_lqg_optimum():
    P = _plant()
    r = h2hinfsyn(P, 1, 1, h2_outputs=[0, 1], h2_inputs=[0, 1])
    cl = lft(P, r.controller, 1, 1)
    h2_true = _h2(cl.A, cl.B, cl.C)
    ref = _lqg_norm(P)
    assert r.h2_norm == pytest.approx(h2_true, rel=1e-8)    # verification = Lyapunov solve
    assert r.h2_bound >= h2_true * (1 - 1e-6)               # the LMI bound is an upper bound
    assert h2_true >= ref * (1 - 1e-6)                      # nothing beats the LQG optimum
    # the SDP optimum is the LQG optimum (convex, exact for full order); 1e-3 = SDP accuracy
    assert r.h2_bound <= ref * (1 + 1e-3)


def test_mixed_h2_hinf_trades_h2_for_the_hinf_bound():
    P = _plant()
    g_opt = hinfsyn(P, 1, 1, gamma_tol=1e-8).gamma
    bounds = []
    for g in (1.05 * g_opt, 1.5 * g_opt, 5.0 * g_opt):
        r = h2hinfsyn(P, 1, 1, h2_outputs=[0], h2_inputs=[0], gamma=g)
        cl = lft(P, r.controller, 1, 1)
        assert r.hinf_norm <= g * (1 + 1e-6)
        assert r.h2_bound >= _h2(cl.A, cl.B[:, :1], cl.C[:1]) * (1 - 1e-6)
        bounds.append(r.h2_bound)
    # a looser H-infinity level enlarges the feasible set: the H2 bound cannot increase
    assert bounds[0] >= bounds[1] * (1 - 1e-5) >= bounds[2] * (1 - 2e-5)


def test_multimodel_state_feedback_bounds_output_feedback():
    plants = [_plant(k, rho=0.5, sigma=0.05) for k in (1.0, 2.0, 4.0)]
    sf = hinfsyn_multimodel(plants, 1, nmeas=1)
    of = hinfstruct(plants, 1, 1, 1, riccati_starts=1, n_random=1, max_iter=100)
    # the common-Lyapunov SF level is certified for the SF loop; with the state measured
    # (no noise, no estimation) it is below what one output-feedback controller reaches
    assert sf.gamma <= of.gamma
    assert max(sf.closed_loop_norms) <= sf.gamma * (1 + 1e-6)


def test_multimodel_state_feedback_region_and_cross_check():
    plants = [_plant(k, rho=0.5, sigma=0.05) for k in (1.0, 2.0, 4.0)]
    r = multimodel_state_feedback(plants, 1, nmeas=1)
    # the same convex problem solved by the LMI module's own code: equal to SDP accuracy
    ref = hinfsyn_multimodel(plants, 1, nmeas=1)
    assert r.gamma_bound == pytest.approx(ref.gamma, rel=1e-3)
    # one gain for all plants cannot beat each plant's own optimal state feedback
    worst_single = max(hinfsyn_state_feedback(P, 1, nmeas=1).gamma for P in plants)
    assert r.gamma_bound >= worst_single * (1 - 1e-5)
    rr = multimodel_state_feedback(plants, 1, nmeas=1, zeta_min=0.3, alpha=0.2)
    for P in plants:
        p = np.linalg.eigvals(P.A + P.B[:, -1:] @ rr.controller.D)
        assert np.all(_damping(p) >= 0.3 - 1e-6) and np.all(p.real <= -0.2 + 1e-6)
    assert rr.gamma_bound >= r.gamma_bound * (1 - 1e-5)       # the region costs performance


def test_result_pickles_with_a_short_repr():
    import pickle

    r = hinfsyn_regional(_plant(), 1, 1, zeta_min=0.3, state_feedback=True)
    r2 = pickle.loads(pickle.dumps(r))
    assert np.array_equal(r2.controller.D, r.controller.D) and r2.min_damping == r.min_damping
    assert repr(r).startswith("LMIDesign(") and len(repr(r)) < 250


def test_infeasible_region_raises():
    # a mode at -0.1 that the input cannot move: Re s <= -1 is impossible
    P = LTISystem(np.diag([-0.1, -1.0]), [[1.0, 0.0], [1.0, 1.0]],
                  [[1.0, 1.0], [0.0, 0.0], [1.0, 1.0]],
                  [[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    with pytest.raises(SynthesisError, match="Hint"):
        hinfsyn_regional(P, 1, 1, alpha=1.0, state_feedback=True)


def test_bad_inputs():
    P = _plant()
    with pytest.raises(ValueError, match="zeta_min"):
        hinfsyn_regional(P, 1, 1, zeta_min=1.0)
    with pytest.raises(ValueError, match="alpha"):
        hinfsyn_regional(P, 1, 1, alpha=-1.0)
    with pytest.raises(ValueError, match="h2_outputs"):
        h2hinfsyn(P, 1, 1, h2_outputs=[5], h2_inputs=[0])
    A, B, C, D = P.matrices()
    D[0, 0] = 0.5                   # force -> x feedthrough that u cannot cancel
    with pytest.raises(ValueError, match="feedthrough"):
        h2hinfsyn(LTISystem(A, B, C, D), 1, 1, h2_outputs=[0], h2_inputs=[0])
    A, B, C, D = P.matrices()
    D[-1, -1] = 0.2
    with pytest.raises(ValueError, match="D22"):
        hinfsyn_regional(LTISystem(A, B, C, D), 1, 1)
