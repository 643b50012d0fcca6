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
from casbeam.hinf._structnorm import _Norms
from casbeam.hinf.structured import _Loop, _fast_norm
from casbeam.lti import LTISystem, lft

import _compleib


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
        hinfstruct([P], 1, 1, 1, riccati_starts=0, n_random=0, static_starts=0)
    with pytest.raises(ValueError, match="n_finish"):
        hinfstruct([P], 1, 1, 1, n_finish=0)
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


# ------------------------------------------------------------------ batched optimiser norm
def _as_generalized(A, B, C, D):
    """``(A, B, C, D)`` as a generalized plant whose closed loop with any static K is itself
    (B2 = 0, C2 = 0), so that the batched evaluator measures exactly ``(A, B, C, D)``."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    return LTISystem(A, np.hstack([B, np.zeros((n, 1))]), np.vstack([C, np.zeros((1, n))]),
                     np.block([[D, np.zeros((p, 1))], [np.zeros((1, m + 1))]]))


def test_batched_norm_agrees_with_hinfnorm():
    # the sampled-and-refined norm of the search (grid, resonance bands, zoom, parabola)
    # against the certified one, lightly damped peaks included (zeta down to 1e-4), 1-3
    # inputs/outputs (closed forms of sigma_max for 1 x 1 .. 3 x 3 Gram matrices)
    rng = np.random.default_rng(11)
    for _ in range(30):
        n = int(rng.integers(2, 9))
        zeta = 10.0 ** rng.uniform(-4, -1)
        wn = 10.0 ** rng.uniform(-1, 3, size=n // 2 + 1)
        A = sla.block_diag(*[np.array([[0.0, x], [-x, -2 * zeta * x]]) for x in wn])
        m = A.shape[0]
        T = np.eye(m) + 0.3 * rng.standard_normal((m, m))
        A = T @ A @ np.linalg.inv(T)
        p, q = int(rng.integers(1, 5)), int(rng.integers(1, 5))
        B, C, D = rng.standard_normal((m, q)), rng.standard_normal((p, m)), \
            0.1 * rng.standard_normal((p, q))
        ref = hinfnorm(LTISystem(A, B, C, D))[0]
        nm = _Norms([_Loop(_as_generalized(A, B, C, D), 1, 1, 0)])
        got = nm.all(np.zeros((1, 1)))[0][0]
        # evaluated gains: the modal form at a resonance of damping zeta is good to
        # ~(|A| / (zeta w)) eps, ~1e-8 here
        assert ref * (1 - 1e-7) <= got <= ref * (1 + 1e-7)


def test_batched_gradient_matches_finite_differences():
    plants = _spring_family([1.0, 2.0, 4.0])
    nm = _Norms([_Loop(P, 1, 1, 1) for P in plants])
    Om = np.array([[-5.0, 1.0], [1.0, -0.5]])        # stabilises all three
    f, g = nm.worst(Om)
    assert np.isfinite(f)
    h = 1e-6
    fd = np.zeros_like(Om)
    for idx in np.ndindex(Om.shape):
        E = np.zeros_like(Om)
        E[idx] = h
        fd[idx] = (nm.worst(Om + E, False)[0] - nm.worst(Om - E, False)[0]) / (2 * h)
    # the gradient is taken at the located peak frequency, good to ~sqrt(1e-9) relative:
    # O(1e-4) on a resonance, as for _Loop.norm
    assert np.allclose(g, fd, rtol=0, atol=2e-4 * max(1.0, f))
    # and the worst norm is the one of lft + hinfnorm
    K = LTISystem(Om[:1, :1], Om[:1, 1:], Om[1:, :1], Om[1:, 1:])
    assert f == pytest.approx(max(hinfnorm(lft(P, K, 1, 1))[0] for P in plants), rel=1e-8)


# ------------------------------------------------------------------ COMPleib, static gains
# Best static (order-0) gains known for these plants (a plain multistart BFGS found AC6
# 4.114, NN8 2.886, NN4 1.367); the default hinfstruct must reach them.  Every value is
# verified here by an independent norm: tests/_compleib.py builds the closed loop itself
# and brackets its norm by a dense balanced frequency grid refined by golden section, with
# a Hamiltonian eigenvalue check of the upper level (numpy/scipy only, no casbeam code).
COMPLEIB_STATIC = {"AC6": 4.12, "NN8": 2.89, "NN4": 1.37}


@pytest.mark.parametrize("name", sorted(COMPLEIB_STATIC))
def test_compleib_static_output_feedback(name):
    P, ny, nu = _compleib.load(name)
    r = hinfstruct([P], ny, nu, 0)
    K = r.controller
    assert K.nstates == 0
    cl = _compleib.closed_loop(P, (K.A, K.B, K.C, K.D), ny, nu)
    assert _compleib.spectral_abscissa(cl[0]) < 0
    lo, hi = _compleib.hinf_bracket(cl)
    assert np.isfinite(hi)                          # the Hamiltonian check certified it
    assert hi <= COMPLEIB_STATIC[name]
    assert r.gamma == pytest.approx(lo, rel=1e-6)   # casbeam's value is the true norm
    assert any(lab.startswith("static") for lab in r.start_labels)


def test_embedded_static_start_at_higher_order():
    # order 1 on NN8 starts from the order-0 optimum embedded (fast decoupled state), so it
    # is at least as good as static output feedback (verified independently)
    P, ny, nu = _compleib.load("NN8")
    r = hinfstruct([P], ny, nu, 1, riccati_starts=1, n_random=1)
    assert any(lab.startswith("static embedded") for lab in r.start_labels)
    K = r.controller
    cl = _compleib.closed_loop(P, (K.A, K.B, K.C, K.D), ny, nu)
    lo, hi = _compleib.hinf_bracket(cl)
    assert np.isfinite(hi) and hi <= COMPLEIB_STATIC["NN8"]
    assert r.gamma == pytest.approx(lo, rel=1e-6)
