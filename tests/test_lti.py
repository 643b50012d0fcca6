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
    similarity_transform,
    static_gain,
    zeros,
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


# ---------------------------------------------------------------- names, plants, zeros, repr


def test_signal_names_roundtrip_through_python_control():
    g = LTISystem(rand_sys(3).A, rand_sys(3).B, rand_sys(3).C, rand_sys(3).D,
                  input_names=["f1", "f2", "u"], output_names=["tip", "sensor"],
                  state_names=["q1", "q2", "v1", "v2"])
    c = g.to_control()
    assert c.input_labels == ["f1", "f2", "u"] and c.output_labels == ["tip", "sensor"]
    assert c.state_labels == ["q1", "q2", "v1", "v2"]
    back = as_lti(c)
    assert (back.input_names, back.output_names, back.state_names) == \
        (g.input_names, g.output_names, g.state_names)
    # python-control's generated names (u[0], y[0], x[0]) are not names the user gave
    plain = from_control(control.ss(g.A, g.B, g.C, g.D))
    assert plain.input_names is None and plain.output_names is None and plain.state_names is None
    # state-preserving operations keep the input/output names
    assert similarity_transform(g, 2.0 * np.eye(4)).output_names == ("tip", "sensor")
    assert balance(g)[0].input_names == ("f1", "f2", "u")
    with pytest.raises(ValueError, match="input_names must be 3 strings"):
        LTISystem(g.A, g.B, g.C, g.D, input_names=["a"])
    with pytest.raises(TypeError, match="output_names"):
        LTISystem(g.A, g.B, g.C, g.D, output_names=3)


class _PlantLike:
    """Duck-typed stand-in for casbeam's BeamPlant (A, B, C, D, names, as_lti())."""

    def __init__(self, g):
        self.A, self.B, self.C, self.D = g.A, g.B, g.C, g.D
        self.input_names, self.output_names = ("w", "u1", "u2"), ("z", "y")

    def as_lti(self):
        return LTISystem(self.A, self.B, self.C, self.D)


def test_plant_objects_are_accepted():
    g = rand_sys(4)
    pl = _PlantLike(g)
    h = as_lti(pl)
    assert h.input_names == ("w", "u1", "u2") and h.output_names == ("z", "y")
    np.testing.assert_array_equal(poles(pl), poles(g))
    np.testing.assert_array_equal(zeros(pl), zeros(g))
    # an object with only the four arrays also works
    bare = type("Bare", (), {"A": g.A, "B": g.B, "C": g.C, "D": g.D})()
    assert as_lti(bare).shape == g.shape


def test_beam_plant_is_accepted():
    import casbeam
    G = casbeam.paper_plant()
    g = as_lti(G)
    assert g.input_names == tuple(G.input_names) and g.output_names == tuple(G.output_names)
    np.testing.assert_array_equal(poles(G), np.linalg.eigvals(np.asarray(G.A)))
    assert zeros(G).ndim == 1


def test_zeros_against_python_control_and_analytic():
    # (2 s + 3) / ((s + 1)(s + 2)): one zero at -1.5
    g = LTISystem([[-1.0, 0.0], [0.0, -2.0]], [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    assert zeros(g) == pytest.approx([-1.5], rel=1e-12)
    for seed in range(5):
        h = rand_sys(seed, n=5, p=2, m=2)
        ours = zeros(h)
        ref = np.asarray(control.zeros(h.to_control()), dtype=complex)
        # both are generalized eigenvalues of the same pencil (QZ): 1e-8 relative to the
        # pencil's norm covers the conditioning of random zeros (matched by nearest, since
        # sorting conjugate pairs depends on rounding of the real parts)
        assert ours.size == ref.size
        dist = np.abs(ours[:, None] - ref[None, :])
        assert np.max(np.min(dist, axis=1)) <= 1e-8 * max(1.0, np.abs(ref).max())
        assert np.max(np.min(dist, axis=0)) <= 1e-8 * max(1.0, np.abs(ref).max())
    # non-square, two proportional outputs: the common zero is the SISO one, -5/3
    A, B = np.diag([-1.0, -2.0]), np.array([[1.0], [1.0]])
    ns = LTISystem(A, B, [[2.0, 1.0], [4.0, 2.0]], np.zeros((2, 1)))
    assert zeros(ns) == pytest.approx([-5.0 / 3.0], rel=1e-10)
    # a generic non-square system has no zeros
    assert zeros(rand_sys(9, n=4, p=3, m=1)).size == 0


def test_repr_html_and_pickle():
    import pickle
    g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]], output_names=["tip"])
    assert repr(g) == "LTISystem(nstates=1, ninputs=1, noutputs=1, outputs=[tip])"
    assert "<table>" in g._repr_html_() and "\n" not in repr(g)
    h = pickle.loads(pickle.dumps(g))
    np.testing.assert_array_equal(h.A, g.A)
    assert h.output_names == ("tip",) and not h.A.flags.writeable


def test_freqresp_invariant_under_bad_scaling():
    # a 10^+-6 diagonal similarity must not change G(jw) beyond rounding (the issue's
    # failure came from an unbalanced Hessenberg reduction)
    rng = np.random.default_rng(17)
    for seed in range(5):
        g = rand_sys(seed, n=6)
        h = similarity_transform(g, np.diag(10.0 ** rng.uniform(-6, 6, 6)))
        w = np.logspace(-2, 2, 30)
        G0, G1 = freqresp(g, w), freqresp(h, w)
        # backward-stable solves on the balanced system: ~1e-13 relative observed; 1e-10
        assert np.max(np.abs(G1 - G0)) <= 1e-10 * np.max(np.abs(G0))
