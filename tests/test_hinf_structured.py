"""Multi-model fixed-order H-infinity (casbeam.hinf.hinfstruct) and balanced truncation.

References: closed-form static-output-feedback optima (derived in the comments), the
full-order optimum of the Riccati synthesis (`hinfsyn`), finite differences of the norm, and
closed loops rebuilt here with `casbeam.lti.lft` and measured with `casbeam.hinfnorm`.
"""

import pickle

import numpy as np
import pytest
import scipy.linalg as sla

from casbeam import SynthesisError
from casbeam.hinf import balanced_truncation, hinfnorm, hinfstruct, hinfsyn
from casbeam.hinf.structured import _Loop, _fast_norm
from casbeam.lti import LTISystem, lft


def _first_order(a, b):
    """x' = a x + w + b u, z = [x; u], y = x: with u = k y, T = [1; k] / (s - a - b k)."""
    return ([[a]], [[1.0, b]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]])


def test_static_output_feedback_closed_form():
    # ||T||^2 = (1 + k^2) / (a + k)^2 (first-order low-pass, peak at w = 0); its stationary
    # point on the stable side (a + k < 0) is k = 1/a, gamma = 1 / sqrt(1 + a^2)
    a = -2.0
    r = hinfstruct([_first_order(a, 1.0)], 1, 1, 0, n_random=2)
    # smooth optimum: BFGS converges superlinearly, 1e-7 is far above the 1e-9 norm accuracy
    assert r.gamma == pytest.approx(1 / np.sqrt(1 + a * a), rel=1e-7)
    assert r.controller.D[0, 0] == pytest.approx(1 / a, abs=1e-4)   # f is flat: sqrt(rel)


def test_two_plant_kink_optimum():
    # b = +1 and b = -1: f1 = sqrt(1+k^2)/(1-k), f2 = sqrt(1+k^2)/(1+k) (a = -1), slopes +-1
    # at k = 0, so max(f1, f2) has a V-shaped minimum 1 at k = 0 (a nonsmooth optimum)
    r = hinfstruct([_first_order(-1.0, 1.0), _first_order(-1.0, -1.0)], 1, 1, 0, n_random=3)
    # near the kink the worst norm is 1 + |k|: 1e-6 on gamma means |k| <= 1e-6
    assert r.gamma == pytest.approx(1.0, abs=1e-6)
    assert abs(r.controller.D[0, 0]) < 1e-5
    assert set(r.diagnostics["active_plants"]) == {0, 1}       # both plants active at a kink


def _two_mode_plant():
    """Lightly damped mode with force disturbance, sensor noise and a control weight."""
    A = np.array([[0.0, 1.0], [-4.0, -0.08]])
    B1 = np.array([[0.0, 0.0], [1.0, 0.0]])
    B2 = np.array([[0.0], [1.0]])
    C1 = np.array([[1.0, 0.0], [0.0, 0.0]])
    D12 = np.array([[0.0], [0.3]])
    C2 = np.array([[1.0, 0.0]])
    D21 = np.array([[0.0, 0.1]])
    return LTISystem(A, np.hstack([B1, B2]), np.vstack([C1, C2]),
                     np.block([[np.zeros((2, 2)), D12], [D21, np.zeros((1, 1))]]))


def test_full_order_from_random_starts_reaches_riccati_optimum():
    P = _two_mode_plant()
    g_opt = hinfsyn(P, 1, 1, gamma_tol=1e-9).gamma
    r = hinfstruct([P], 1, 1, 2, riccati_starts=0, n_random=3, seed=1, max_iter=600, ftol=1e-9)
    # no controller beats the optimum (the Riccati bound is certified to 1e-9)
    assert r.gamma >= g_opt * (1 - 1e-6)
    # local nonsmooth optimisation from random starts: within 1e-3 of the global optimum
    assert r.gamma <= g_opt * (1 + 1e-3)


def _random_case(seed, n=4, k=2):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    P = LTISystem(A, rng.standard_normal((n, 3)), rng.standard_normal((3, n)),
                  np.block([[0.1 * rng.standard_normal((2, 2)), rng.standard_normal((2, 1))],
                            [rng.standard_normal((1, 2)), np.zeros((1, 1))]]))
    Om = 0.1 * rng.standard_normal((k + 1, k + 1))
    Om[:k, :k] -= 2.0 * np.eye(k)
    return P, Om


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_norm_gradient_matches_finite_differences(seed):
    P, Om = _random_case(seed)
    lp = _Loop(P, 1, 1, 2)
    f, g, w = lp.norm(Om)
    assert np.isfinite(f) and 0 <= w < np.inf
    h = 1e-5
    fd = np.zeros_like(Om)
    for idx in np.ndindex(Om.shape):
        E = np.zeros_like(Om)
        E[idx] = h
        fd[idx] = (lp.norm(Om + E, False)[0] - lp.norm(Om - E, False)[0]) / (2 * h)
    # central differences: truncation O(h^2) ~ 1e-10, norm rounding 1e-9 f / h ~ 1e-4 f
    assert np.allclose(g, fd, rtol=0, atol=2e-4 * max(1.0, f))


@pytest.mark.parametrize("seed", [0, 1])
def test_abscissa_gradient_matches_finite_differences(seed):
    P, Om = _random_case(seed)
    lp = _Loop(P, 1, 1, 2)
    a, g = lp.abscissa(Om)
    h = 1e-6
    fd = np.zeros_like(Om)
    for idx in np.ndindex(Om.shape):
        E = np.zeros_like(Om)
        E[idx] = h
        fd[idx] = (lp.abscissa(Om + E)[0] - lp.abscissa(Om - E)[0]) / (2 * h)
    # simple rightmost eigenvalue: smooth, FD error O(h^2) + eps / h ~ 1e-10
    assert np.allclose(g, fd, atol=1e-6)


def test_fast_norm_agrees_with_hinfnorm():
    # the optimiser's own norm against the certified one on a seeded campaign, including
    # lightly damped peaks (zeta down to 1e-4)
    rng = np.random.default_rng(7)
    for _ in range(20):
        n = int(rng.integers(2, 9))
        zeta = 10.0 ** rng.uniform(-4, -1)
        wn = 10.0 ** rng.uniform(-1, 3, size=n // 2 + 1)
        blocks = [np.array([[0.0, x], [-x, -2 * zeta * x]]) for x in wn]
        A = sla.block_diag(*blocks)
        m = A.shape[0]
        T = np.eye(m) + 0.3 * rng.standard_normal((m, m))
        A = T @ A @ np.linalg.inv(T)
        B, C = rng.standard_normal((m, 2)), rng.standard_normal((2, m))
        D = 0.1 * rng.standard_normal((2, 2))
        ref = hinfnorm(LTISystem(A, B, C, D))[0]
        got = _fast_norm(A, B, C, D)[0]
        # both are evaluated gains; at a resonance of damping zeta the evaluation of
        # G(j w) itself is only good to ~cond(j w - A) eps ~ (|A| / (zeta w)) eps: up to
        # ~2e-9 here (modal form, pivoted solve and balanced solve differ by that much),
        # so the two may differ by 1e-8 either way, not more
        assert ref * (1 - 1e-8) <= got <= ref * (1 + 1e-8)


def _spring_family(ks):
    """Mass-spring-damper x'' = -k x - 0.1 x' + w + u at several stiffnesses."""
    out = []
    for k in ks:
        A = np.array([[0.0, 1.0], [-k, -0.1]])
        B = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 1.0]])
        C = np.array([[1.0, 0.0], [0.0, 0.0], [1.0, 0.0]])
        D = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.5], [0.0, 0.05, 0.0]])
        out.append(LTISystem(A, B, C, D))
    return out


def test_multimodel_improves_on_every_start_and_is_verified():
    plants = _spring_family([1.0, 2.0, 4.0])
    starts = [LTISystem([[-5.0]], [[1.0]], [[-1.0]], [[0.0]]),
              LTISystem([[-20.0]], [[2.0]], [[-5.0]], [[0.0]])]
    r = hinfstruct(plants, 1, 1, 1, starts=starts, riccati_starts=1, n_random=1, max_iter=100)
    finite = r.start_gammas[np.isfinite(r.start_gammas)]
    assert finite.size >= 2
    assert r.gamma <= finite.min() * (1 + 1e-9)
    # every plant re-verified here with the public lft + hinfnorm
    norms = [hinfnorm(lft(P, r.controller, 1, 1))[0] for P in plants]
    assert np.allclose(norms, r.norms, rtol=1e-9)
    assert r.gamma == pytest.approx(max(norms), rel=1e-12)
    # a common controller cannot beat the best controller of the hardest plant alone
    g_single = max(hinfsyn(P, 1, 1, gamma_tol=1e-9).gamma for P in plants)
    assert r.gamma >= g_single * (1 - 1e-6)
    r2 = pickle.loads(pickle.dumps(r))
    assert r2.gamma == r.gamma and "gamma=" in repr(r) and len(repr(r)) < 200


def test_unstabilisable_by_static_feedback_raises():
    # double integrator, position measured: s^2 - k has no root in the open left half plane
    P = LTISystem([[0.0, 1.0], [0.0, 0.0]], [[0.0, 0.0], [1.0, 1.0]],
                  [[1.0, 0.0], [0.0, 0.0], [1.0, 0.0]],
                  [[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    with pytest.raises(SynthesisError, match="stabilises"):
        hinfstruct([P], 1, 1, 0, n_random=2, max_iter=50)


def test_bad_inputs():
    P = _two_mode_plant()
    A, B, C, D = P.matrices()
    D[-1, -1] = 0.1
    with pytest.raises(ValueError, match="D22"):
        hinfstruct([LTISystem(A, B, C, D)], 1, 1, 1)
    with pytest.raises(ValueError, match="order"):
        hinfstruct([P], 1, 1, -1)
    with pytest.raises(ValueError, match="starts\\[0\\]"):
        hinfstruct([P], 1, 1, 2, starts=[LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])])
    with pytest.raises(ValueError, match="at least one"):
        hinfstruct([], 1, 1, 1)
    with pytest.raises(ValueError, match="no starts"):
        hinfstruct([P], 1, 1, 1, riccati_starts=0, n_random=0)
    P0 = P.matrices()
    hinfstruct([P], 1, 1, 0, n_random=1, max_iter=5)
    assert all(np.array_equal(x, y) for x, y in zip(P.matrices(), P0))   # inputs untouched


def _hsv(G):
    """Hankel singular values from the two Gramians (reference, scipy only)."""
    Pc = sla.solve_continuous_lyapunov(G.A, -G.B @ G.B.T)
    Qo = sla.solve_continuous_lyapunov(G.A.T, -G.C.T @ G.C)
    return np.sort(np.sqrt(np.abs(np.linalg.eigvals(Pc @ Qo))))[::-1]


def test_balanced_truncation_error_bound():
    rng = np.random.default_rng(3)
    n = 8
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.3) * np.eye(n)
    G = LTISystem(A, rng.standard_normal((n, 2)), rng.standard_normal((2, n)),
                  rng.standard_normal((2, 2)))
    s = _hsv(G)
    for r in (2, 4, 6):
        Gr = balanced_truncation(G, r)
        assert Gr.nstates == r
        E = LTISystem(sla.block_diag(G.A, Gr.A), np.vstack([G.B, Gr.B]),
                      np.hstack([G.C, -Gr.C]), G.D - Gr.D)
        err = hinfnorm(E)[0]
        # Glover's bound: ||G - Gr||_inf <= 2 sum of the discarded Hankel singular values
        assert err <= 2 * s[r:].sum() * (1 + 1e-6)
        # and at least the first discarded one (the Hankel-norm lower bound)
        assert err >= s[r] * (1 - 1e-6)


def test_balanced_truncation_keeps_unstable_poles():
    A = np.diag([0.5, -1.0, -50.0, -200.0])
    G = LTISystem(A, np.ones((4, 1)), np.ones((1, 4)), [[0.0]])
    Gr = balanced_truncation(G, 2)
    p = np.sort(np.linalg.eigvals(Gr.A).real)
    assert p[-1] == pytest.approx(0.5, rel=1e-10)
    with pytest.raises(ValueError, match="unstable"):
        balanced_truncation(G, 0)
