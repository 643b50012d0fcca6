"""What ``casbeam reproduce`` shares between its design cases changes no number.

The report runs several designs on one paper plant (LMI and Riccati of each variant): inside
``paper_case._sharing_plants`` they get the same plant object, and the open-loop tests (two
simulations and the open loop's H-infinity / H2 norms) and the gate's open-loop numbers are
computed once per plant object (``metrics._open_loop``).  The open loop does not depend on
the controller, so every number must be *bit-identical* to separate runs: the comparisons
below are exact (``==``), not within a tolerance.  The robustness sweep and the pretension
search skip the norms they never report (``norms=False``): the responses are identical too.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

import casbeam as cb
from casbeam.control import metrics
from casbeam.control.paper_case import _PlantSource, _sharing_plants

SHORT = {"t_impulse": 1.0, "random_duration": 1.0}      # [s]: the protocol, shortened


def _same(a: dict, b: dict):
    assert a.keys() == b.keys()
    for k, v in a.items():
        if k == "synthesis_time_s":        # wall time
            continue
        if isinstance(v, float) and math.isnan(v):
            assert math.isnan(b[k]), k
        else:
            assert v == b[k], k


@pytest.fixture(scope="module")
def cases():
    W = cb.paper_weights()
    W2 = dataclasses.replace(W, control_dc=2 * W.control_dc, control_hf=2 * W.control_hf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cb.errors.DesignWarning)   # the tuned weights miss slack
        alone = [cb.paper_design_case(method="riccati", weights=w, **SHORT) for w in (W, W2)]
        with _sharing_plants():
            shared = [cb.paper_design_case(method="riccati", weights=w, **SHORT) for w in (W, W2)]
    return alone, shared


def test_shared_design_cases_share_the_plant_and_the_open_loop(cases):
    alone, (a, b) = cases
    assert a.problem.plant is b.problem.plant
    assert alone[0].problem.plant is not alone[1].problem.plant     # outside: one plant each
    for key in ("impulse_open", "random_open"):
        assert a.responses[key] is b.responses[key]
    # two controllers: the closed loops differ (the sharing did not copy those)
    assert a.rms_ratio != b.rms_ratio


def test_sharing_changes_no_number(cases):
    alone, shared = cases
    for x, y in zip(alone, shared):
        _same(x.as_dict(), y.as_dict())
        for key in x.responses:
            np.testing.assert_array_equal(x.responses[key].tip, y.responses[key].tip)


def test_sharing_is_scoped_to_the_block():
    with _sharing_plants():
        p = _PlantSource("table1").plant()
        assert _PlantSource("table1").plant() is p
        assert _PlantSource("table1").plant(tension=2.0) is not p    # another operating point
    assert _PlantSource("table1").plant() is not p


def test_without_norms_the_responses_and_metrics_are_the_same(cases):
    (case, _), _ = cases
    G, K = case.problem.plant, case.controller
    m, resp = metrics._tests(G, K, **SHORT)
    m0, resp0 = metrics._tests(G, K, norms=False, **SHORT)
    norms = {"hinf_norm", "h2_norm", "hinf_norm_open", "h2_norm_open"}
    d, d0 = m.as_dict(), m0.as_dict()
    assert all(math.isnan(d0[k]) for k in norms) and all(d[k] > 0 for k in norms)
    _same({k: v for k, v in d.items() if k not in norms},
          {k: v for k, v in d0.items() if k not in norms})
    for key in resp:
        np.testing.assert_array_equal(resp[key].tip, resp0[key].tip)


def test_a_given_disturbance_or_an_unseeded_test_is_not_kept():
    # kept results are keyed by the protocol; a disturbance object (its identity is not its
    # content) or seed=None (new forces every call) must be simulated again
    G = cb.paper_plant()
    d = cb.random_disturbance(0.5, 1e-3, seed=1)
    _, r1 = metrics._tests(G, None, t_impulse=0.2, random=d, norms=False)
    _, r2 = metrics._tests(G, None, t_impulse=0.2, random=d, norms=False)
    assert r1["random_open"] is not r2["random_open"]
    _, u1 = metrics._tests(G, None, t_impulse=0.2, random_duration=0.5, random_seed=None,
                           norms=False)
    _, u2 = metrics._tests(G, None, t_impulse=0.2, random_duration=0.5, random_seed=None,
                           norms=False)
    assert not np.array_equal(u1["random_open"].tip, u2["random_open"].tip)
    _, s1 = metrics._tests(G, None, t_impulse=0.2, random_duration=0.5, norms=False)
    _, s2 = metrics._tests(G, None, t_impulse=0.2, random_duration=0.5, norms=False)
    assert s1["random_open"] is s2["random_open"]                  # seeded default: kept


# ------------------------------------------------- what the full-order numbers skip (issue 22)
# The planar rod's full-order loops carry the out-of-plane FE states, which neither the
# in-plane tip forces nor the cable drive (exact zeros of A and B): the norms, Gramians and
# simulations work on the reachable (and observable) states only, and the time recursion
# runs by blocks of samples.  Each is checked against the computation it replaced, with the
# tolerance of that computation's own rounding (the recursions over 10^3-10^4 samples of a
# lightly damped loop: 1e-10 relative; the H-infinity level set: its tol 1e-10; the Gramian
# of the open loop, damping ratios ~1e-4, is conditioned ~1e8: 1e-6).

def _full_recursion(A, B, C, D, t, U, x0):
    """The former per-sample ZOH recursion on every state (the reference)."""
    import scipy.linalg as sla

    n, m = B.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = A, B
    Phi = sla.expm(big * (t[1] - t[0]))
    X = np.empty((t.size, n))
    X[0] = x0
    for k in range(t.size - 1):
        X[k + 1] = Phi[:n, :n] @ X[k] + Phi[:n, n:] @ U[k]
    return X @ C.T + U @ D.T, X


@pytest.fixture(scope="module")
def loop(cases):
    from casbeam.control.simulation import closed_loop

    (case, _), _ = cases
    return case.problem.plant, case.controller, closed_loop(case.problem.plant, case.controller)


def test_the_planar_loop_drops_exactly_the_undriven_out_of_plane_states(loop):
    from casbeam.control._linalg import _reachable

    G, _, cl = loop
    nw = G.n_disturbances
    live = _reachable(cl.A, cl.B[:, :nw])
    assert 0 < live.sum() < cl.A.shape[0]
    # what is dropped is decoupled: no driven state feeds it, no input reaches it
    assert not np.any(cl.A[np.ix_(~live, live)]) and not np.any(cl.B[~live])
    t = np.arange(400) * 1e-3
    U = np.column_stack([np.sin(40 * t), np.cos(25 * t), np.zeros_like(t)])
    r = cb.simulate_linear(cl, t, U)
    y0, x0 = _full_recursion(cl.A, cl.B, cl.C, cl.D, t, U, np.zeros(cl.A.shape[0]))
    assert np.all(r.x[:, ~live] == 0.0) and np.all(x0[:, ~live] == 0.0)
    np.testing.assert_allclose(r.y, y0, rtol=0, atol=1e-10 * np.abs(y0).max())
    # the poles from the two diagonal blocks are the poles of the whole loop
    from casbeam.control._linalg import _poles

    lam, full = _poles(cl.A, cl.B), np.linalg.eigvals(cl.A)
    assert lam.size == full.size
    gap = np.abs(lam[:, None] - full[None, :])
    scale = 1e-8 * np.maximum(np.abs(full), 1.0)
    assert np.all(gap.min(axis=1) <= scale.max()) and np.all(gap.min(axis=0) <= scale)
    assert cl.is_stable() == bool(full.real.max() < 0)


@pytest.mark.parametrize("N", [1, 2, 17, 1000])
def test_the_block_recursion_is_the_per_sample_recursion(N):
    from casbeam.control.simulation import _zoh_states

    rng = np.random.default_rng(N)
    n = 60          # > 16 x 3 inputs: the block path, not the per-sample fallback
    Q = np.linalg.qr(rng.standard_normal((n, n)))[0]
    Ad = Q @ np.diag(np.exp(-rng.uniform(1e-3, 0.1, n))) @ Q.T      # stable, |lambda| < 1
    Bd = rng.standard_normal((n, 3))
    x0 = rng.standard_normal(n)
    for U in (rng.standard_normal((N, 3)), np.zeros((N, 3))):
        X = _zoh_states(Ad, Bd, x0, U)
        ref = np.empty((N, n))
        ref[0] = x0
        for k in range(N - 1):
            ref[k + 1] = Ad @ ref[k] + Bd @ U[k]
        np.testing.assert_allclose(X, ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_norms_on_the_reduced_loop_are_those_of_the_full_loop(loop):
    from casbeam.control import _linalg
    from casbeam.hinf import hinfnorm

    G, K, cl = loop
    dist = list(cl.input_names[:G.n_disturbances])
    tips = [o for o in ("tip_x", "tip_y", "tip_z") if o in cl.output_names]
    A, B, C, D = cl.subsystem(dist, tips)
    assert _linalg._hinf((A, B, C, D)) == pytest.approx(
        hinfnorm((A, B, C, D), unstable="ignore")[0], rel=1e-9)
    Sn = cl.subsystem(["noise"], ["sensor"])
    S = (Sn[0], Sn[1], Sn[2], Sn[3] + 1.0)
    assert _linalg._hinf(S) == pytest.approx(hinfnorm(S, unstable="ignore")[0], rel=1e-9)
    w = np.logspace(0, 4, 50)
    full = np.array([C @ np.linalg.solve(1j * x * np.eye(A.shape[0]) - A, B) + D for x in w])
    np.testing.assert_allclose(_linalg._freq_eig(A, B, C, D, w), full, rtol=1e-8,
                               atol=1e-10 * np.abs(full).max())
    # the open loop's H2 norm: the Gramian of the reachable block against the full one
    import scipy.linalg as sla

    so = metrics.closed_loop(G, None).subsystem(dist, tips)
    P = sla.solve_continuous_lyapunov(so[0], -so[1] @ so[1].T)
    assert metrics.h2_norm(so) == pytest.approx(np.sqrt(np.trace(so[2] @ P @ so[2].T)),
                                                rel=1e-6)


def test_an_unstable_dropped_block_still_makes_the_norm_infinite():
    from casbeam.control import _linalg

    # state 2 is neither driven nor feeding the driven state; it is unstable: H-infinity
    # (and H2) of the system are infinite, as before the reduction
    A = np.array([[-1.0, 0.0], [0.0, 0.5]])
    B, C, D = np.array([[1.0], [0.0]]), np.array([[1.0, 1.0]]), np.zeros((1, 1))
    assert _linalg._hinf((A, B, C, D)) == math.inf
    assert metrics.h2_norm((A, B, C, D)) == math.inf
    A[1, 1] = -0.5                      # stable: the norm of 1 / (s + 1)
    assert _linalg._hinf((A, B, C, D)) == pytest.approx(1.0, rel=1e-9)


def test_the_clipped_cable_simulation_on_the_driven_states(loop, monkeypatch):
    from casbeam.control import _nonlinear

    G, K, _ = loop
    d = cb.random_disturbance(0.4, 1e-3, seed=2)
    red = cb.simulate_closed_loop(G, K, t=d.t, disturbance=d, nonlinear=True)
    # every state kept and every step through the step-by-step path: the former integration
    monkeypatch.setattr(_nonlinear, "_reachable", lambda A, B: np.ones(np.shape(A)[0], bool))
    monkeypatch.setattr(_nonlinear, "_QUIET", 0)
    full = cb.simulate_closed_loop(G, K, t=d.t, disturbance=d, nonlinear=True)
    assert red.stats["n_switches"] == full.stats["n_switches"] > 0
    # each switching time is sampled through an eigen-decomposition of the piece's matrix,
    # so each switch moves the state by about eps cond(V) relative (cond(V) ~ 2e6 on this
    # loop); 4 eps cond(V) per switch (12 switches: 2.3e-8) over the measured 1e-9 .. 3.3e-9
    # (numpy 2.x and 1.26 differ here: the same sums in another order)
    cond_v = np.linalg.cond(np.linalg.eig(loop[2].A)[1])
    tol = 4 * red.stats["n_switches"] * np.finfo(float).eps * cond_v
    for a, b in ((red.tip, full.tip), (red.force, full.force)):
        np.testing.assert_allclose(a, b, rtol=0, atol=tol * np.abs(b).max())


def test_the_gate_random_load_filter_is_the_butterworth_of_scipy():
    # the gate writes the prototype's poles itself (scipy.signal is not imported for them);
    # its filter H(s)^2 must have scipy's Butterworth poles, each twice, scaled to 50 Hz
    from scipy.signal import buttap

    from casbeam.control.verification import _disturbance_filter

    Af, _Bf, _Cf = _disturbance_filter(1, 50.0, 1.0)
    wc = 2 * np.pi * 50.0
    # the characteristic polynomials (each pole is double: a Jordan pair, whose computed
    # eigenvalues split by ~sqrt(eps); the polynomial coefficients do not)
    np.testing.assert_allclose(np.poly(Af), np.poly(np.repeat(wc * buttap(4)[1], 2)).real,
                               rtol=1e-9)
