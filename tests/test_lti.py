"""Tests of casbeam.lti against analytic results and python-control."""

import numpy as np
import pytest

from casbeam.lti import (
    LTISystem,
    as_lti,
    balance,
    dcgain,
    feedback,
    freqresp,
    from_control,
    h2norm,
    is_stable,
    lft,
    parallel,
    poles,
    series,
    sigma,
    static_gain,
)

control = pytest.importorskip("control")

W = np.logspace(-2, 3, 41)


def first_order(a, k=1.0):
    return LTISystem([[-a]], [[1.0]], [[k]], [[0.0]])


def rand_sys(seed, n=4, p=2, m=3):
    """Seeded random stable system (eigenvalues of A shifted to Re <= -0.5)."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    return LTISystem(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)),
                     rng.standard_normal((p, m)))


def ref_resp(s, w):
    """python-control frequency response as (len(w), p, m) (SISO returns a 1-D array)."""
    r = np.asarray(s(1j * w))
    return r.reshape(1, 1, -1).transpose(2, 0, 1) if r.ndim == 1 else np.moveaxis(r, 2, 0)


def test_shapes_and_validation():
    g = LTISystem(np.zeros((2, 2)), np.ones((2, 3)), np.ones((1, 2)), np.zeros((1, 3)))
    assert (g.nstates, g.ninputs, g.noutputs) == (2, 3, 1)
    with pytest.raises(ValueError, match="B must have shape"):
        LTISystem(np.zeros((2, 2)), np.ones((3, 3)), np.ones((1, 2)), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="C must have shape"):
        LTISystem(np.zeros((2, 2)), np.ones((2, 3)), np.ones((1, 3)), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="square"):
        LTISystem(np.zeros((2, 3)), np.ones((2, 3)), np.ones((1, 2)), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="finite"):
        LTISystem([[np.nan]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(TypeError):
        as_lti("not a system")
    with pytest.raises(ValueError, match="length 3"):
        as_lti(([[1.0]], [[1.0]], [[1.0]]))


def test_immutable_and_inputs_not_mutated():
    A = np.array([[-1.0]])
    g = LTISystem(A, [[1.0]], [[1.0]], [[0.0]])
    A[0, 0] = 5.0                      # the system keeps its own copy
    assert g.A[0, 0] == -1.0
    with pytest.raises(ValueError):
        g.A[0, 0] = 3.0                # read-only arrays
    with pytest.raises(AttributeError):
        g.A = np.eye(1)                # frozen dataclass


def test_static_gain_and_dcgain():
    k = static_gain([[2.0, 3.0]])
    assert k.nstates == 0 and k.shape == (1, 2)
    np.testing.assert_array_equal(freqresp(k, [1.0])[0], [[2.0, 3.0]])
    # 3/(s+2): DC gain 1.5 exactly (one division)
    assert dcgain(first_order(2.0, 3.0))[0, 0] == pytest.approx(1.5, rel=1e-15)
    with pytest.raises(ValueError, match="pole at s = 0"):
        dcgain(LTISystem([[0.0]], [[1.0]], [[1.0]], [[0.0]]))


def test_control_roundtrip_and_freqresp():
    g = rand_sys(0)
    s = g.to_control()
    back = from_control(s)
    np.testing.assert_array_equal(back.A, g.A)
    ref = ref_resp(s, W)
    # same formula, different linear solves: agreement to rounding (1e-9 relative of |G|)
    np.testing.assert_allclose(freqresp(g, W), ref, rtol=1e-9, atol=1e-12)
    assert as_lti(s).shape == g.shape
    assert as_lti((g.A, g.B, g.C, g.D)).nstates == 4


def test_sigma_diagonal():
    # diag(1/(s+1), 2/(s+3)): singular values are the two magnitudes, sorted
    g = LTISystem(np.diag([-1.0, -3.0]), np.eye(2), np.diag([1.0, 2.0]), np.zeros((2, 2)))
    sv = sigma(g, W)
    m1, m2 = 1 / np.abs(1j * W + 1), 2 / np.abs(1j * W + 3)
    np.testing.assert_allclose(sv, np.sort(np.c_[m1, m2], axis=1)[:, ::-1], rtol=1e-12)


def test_series_parallel_feedback_against_control():
    g1 = rand_sys(1, n=3, p=2, m=2)
    g2 = rand_sys(2, n=2, p=2, m=2)
    c1, c2 = g1.to_control(), g2.to_control()
    for ours, ref in ((series(g1, g2), control.series(c1, c2)),
                      (parallel(g1, g2), control.parallel(c1, c2)),
                      (feedback(g1, g2), control.feedback(c1, c2)),
                      (feedback(g1, g2, sign=1), control.feedback(c1, c2, sign=1))):
        np.testing.assert_allclose(freqresp(ours, W), ref_resp(ref, W),
                                   rtol=1e-8, atol=1e-10)   # interconnection rounding only


def test_lft_octave_example():
    # Octave/SB10AD closed loop of the python-control test (u = K y convention)
    P = LTISystem([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 1.0], [1.0, 0.0]])
    K = LTISystem([[-3.0]], [[1.0]], [[-1.0]], [[0.0]])
    cl = lft(P, K)
    np.testing.assert_allclose(cl.A, [[-1, -1], [1, -3]], atol=1e-15)
    np.testing.assert_allclose(cl.B, [[1], [1]], atol=1e-15)
    np.testing.assert_allclose(cl.C, [[1, -1]], atol=1e-15)
    with pytest.raises(ValueError, match="nmeas"):
        lft(P, K, nmeas=2, ncon=1)


def test_lft_matches_feedback_with_feedthrough():
    # F_l of P = [[G, G], [G, G]] with -K equals negative feedback: independent code paths
    G = rand_sys(3, n=3, p=1, m=1)
    K = rand_sys(4, n=2, p=1, m=1)
    P = LTISystem(G.A, np.hstack([G.B, G.B]), np.vstack([G.C, G.C]), np.tile(G.D, (2, 2)))
    ours = lft(P, LTISystem(K.A, K.B, -K.C, -K.D))
    ref = control.feedback(G.to_control(), K.to_control())
    np.testing.assert_allclose(freqresp(ours, W), ref_resp(ref, W), rtol=1e-8, atol=1e-10)


def test_h2norm_analytic_and_stability():
    # ||1/(s+a)||_2 = 1/sqrt(2a)
    assert h2norm(first_order(4.0)) == pytest.approx(1 / np.sqrt(8.0), rel=1e-13)
    assert h2norm(LTISystem([[1.0]], [[1.0]], [[1.0]], [[0.0]])) == np.inf
    assert h2norm(LTISystem([[-1.0]], [[1.0]], [[1.0]], [[1.0]])) == np.inf
    assert is_stable(first_order(1.0)) and not is_stable(first_order(-1.0))
    np.testing.assert_allclose(np.sort(poles(LTISystem(np.diag([-1.0, -2.0]), np.ones((2, 1)),
                                                        np.ones((1, 2)), [[0.0]])).real), [-2, -1])


def test_balance_preserves_response():
    rng = np.random.default_rng(5)
    T = np.diag(10.0 ** rng.uniform(-4, 4, 4))
    g = rand_sys(6)
    bad = LTISystem(np.linalg.inv(T) @ g.A @ T, np.linalg.inv(T) @ g.B, g.C @ T, g.D)
    gb, _t = balance(bad)
    np.testing.assert_allclose(freqresp(gb, W), freqresp(bad, W), rtol=1e-10, atol=1e-12)
    # the scaling removes most of the 1e8 spread of the entries
    spread = lambda M: np.abs(M[M != 0]).max() / np.abs(M[M != 0]).min()
    assert spread(gb.A) < spread(bad.A) / 100
