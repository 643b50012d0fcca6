"""Weights and generalized-plant builders: exact magnitudes, augw equivalence, block algebra."""

import warnings

import numpy as np
import pytest

from casbeam.hinf import (
    disturbance_rejection_plant,
    highpass_weight,
    lowpass_weight,
    makeweight,
    mixed_sensitivity_plant,
    performance_weight,
)
from casbeam.lti import LTISystem, freqresp, lft

W = np.logspace(-3, 4, 29)


def mag(sys, w):
    return np.abs(freqresp(sys, np.atleast_1d(w))[:, 0, 0])


@pytest.mark.parametrize("order", [1, 2, 4])
@pytest.mark.parametrize("dc,cross,hf", [(100.0, 10.0, 0.1), (0.01, (50.0, 0.5), 10.0),
                                         (3.0, (2.0, 2.0), 0.5)])
def test_makeweight_exact_points(dc, cross, hf, order):
    Wt = makeweight(dc, cross, hf, order)
    wc, m = cross if isinstance(cross, tuple) else (cross, 1.0)
    # closed-form design: DC, crossover and HF magnitudes hold to rounding (1e-12)
    assert mag(Wt, 0.0)[0] == pytest.approx(dc, rel=1e-12)
    assert mag(Wt, wc)[0] == pytest.approx(m, rel=1e-12)
    assert mag(Wt, 1e12)[0] == pytest.approx(hf, rel=1e-6)   # |W(j1e12)| - hf ~ a/1e12
    assert Wt.nstates == order
    # monotone magnitude between the two asymptotes
    d = np.diff(mag(Wt, W))
    assert np.all(d <= 1e-12) if dc > hf else np.all(d >= -1e-12)


def test_makeweight_first_order_formula():
    # first order: W = (hf s + dc a)/(s + a), a = wc sqrt((1 - hf^2)/(dc^2 - 1))
    dc, wc, hf = 10.0, 5.0, 0.2
    a = wc * np.sqrt((1 - hf**2) / (dc**2 - 1))
    Wt = makeweight(dc, wc, hf)
    s = 1j * W
    np.testing.assert_allclose(freqresp(Wt, W)[:, 0, 0], (hf * s + dc * a) / (s + a), rtol=1e-13)


def test_weight_validation():
    with pytest.raises(ValueError, match="strictly between"):
        makeweight(10.0, (1.0, 20.0), 0.1)
    with pytest.raises(ValueError, match="strictly between"):
        makeweight(1.0, 1.0, 0.1)             # dc = mag = 1
    with pytest.raises(ValueError, match="dc_gain"):
        makeweight(-1.0, 1.0, 0.1)
    with pytest.raises(ValueError, match="order"):
        makeweight(10.0, 1.0, 0.1, order=0)
    with pytest.raises(ValueError, match="low-pass"):
        lowpass_weight(0.1, 1.0, 10.0)
    with pytest.raises(ValueError, match="high-pass"):
        highpass_weight(10.0, 1.0, 0.1)
    assert mag(highpass_weight(0.1, 10.0, 10.0), 10.0)[0] == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("order", [1, 2])
def test_performance_weight_formula(order):
    M, wb, A = 1.5, 10.0, 1e-4
    Wp = performance_weight(M, wb, A, order)
    s = 1j * W
    ref = ((s / M ** (1 / order) + wb) / (s + wb * A ** (1 / order))) ** order   # S&P eq. 2.105/6
    np.testing.assert_allclose(freqresp(Wp, W)[:, 0, 0], ref, rtol=1e-12)


def test_mixed_sensitivity_matches_augw_and_closed_loop_blocks():
    control = pytest.importorskip("control")
    rng = np.random.default_rng(3)
    A = rng.standard_normal((3, 3)) - 3 * np.eye(3)
    G = LTISystem(A, rng.standard_normal((3, 2)), rng.standard_normal((2, 3)), np.zeros((2, 2)))
    W1 = performance_weight(2.0, 1.0, 1e-2)
    W2 = makeweight(0.1, 10.0, 10.0)
    W3 = makeweight(0.1, 20.0, 2.0)
    P = mixed_sensitivity_plant(G, W1, W2, W3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = control.augw(G.to_control(), W1.to_control(), W2.to_control(), W3.to_control())
    # same transfer matrix as MATLAB/python-control augw (SISO weights repeated diagonally);
    # atol 1e-9: structural zeros come out as ~1e-11 rounding (|W1(0)| = 50, 9 states)
    np.testing.assert_allclose(freqresp(P, W), np.moveaxis(ref(1j * W), 2, 0), rtol=1e-9, atol=1e-9)
    # minimal by construction: states of G and of each (diagonal) weight once
    assert P.nstates == 3 + 2 * (1 + 1 + 1)
    # with a static K, F_l(P, K) = [W1 S; W2 K S; W3 T] with S = (I + G K)^-1 (u = K y, y = e)
    K = np.array([[0.3, 0.0], [0.1, 0.2]])
    cl = freqresp(lft(P, K), W)
    g = freqresp(G, W)
    for i, wi in enumerate(W):
        S = np.linalg.inv(np.eye(2) + g[i] @ K)
        T = g[i] @ K @ S
        w1, w2, w3 = (freqresp(x, [wi])[0, 0, 0] for x in (W1, W2, W3))
        # atol 1e-8 on entries up to ~2e2: relative rounding of the 9-state closed loop
        np.testing.assert_allclose(cl[i], np.vstack([w1 * S, w2 * K @ S, w3 * T]), rtol=1e-9, atol=1e-8)


def test_disturbance_rejection_plant_blocks():
    # 2 modes, inputs [d, u], outputs [tip, measured]
    A = np.array([[0, 1, 0, 0], [-100, -0.2, 0, 0], [0, 0, 0, 1], [0, 0, -900, -0.6]], float)
    B = np.array([[0, 0], [1, 0.5], [0, 0], [0.3, 1.0]])
    C = np.array([[1, 0, 1, 0], [0.5, 0, -1, 0]], float)
    G = LTISystem(A, B, C, np.zeros((2, 2)))
    Wd = makeweight(2.0, 30.0, 0.1)
    Wn = 0.01
    Wp = makeweight(10.0, 5.0, 0.1)
    Wu = makeweight(0.1, 50.0, 10.0)
    P = disturbance_rejection_plant(G, n_dist=1, n_perf=1, Wd=Wd, Wn=Wn, Wp=Wp, Wu=Wu)
    assert P.shape == (3, 3) and P.nstates == 4 + 3
    g, p = freqresp(G, W), freqresp(P, W)
    wd, wp, wu = (freqresp(x, W)[:, 0, 0] for x in (Wd, Wp, Wu))
    # inputs [w_d, w_n, u], outputs [Wp y_perf, Wu u, y_meas + n]: each entry by hand
    expect = np.zeros_like(p)
    expect[:, 0, 0] = wp * g[:, 0, 0] * wd
    expect[:, 0, 2] = wp * g[:, 0, 1]
    expect[:, 1, 2] = wu
    expect[:, 2, 0] = g[:, 1, 0] * wd
    expect[:, 2, 1] = Wn
    expect[:, 2, 2] = g[:, 1, 1]
    np.testing.assert_allclose(p, expect, rtol=1e-9, atol=1e-13)
    # without noise / effort weights those channels disappear
    P2 = disturbance_rejection_plant(G, 1, 1)
    assert P2.shape == (2, 2)


def test_plant_builder_validation():
    G = LTISystem([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], np.zeros((2, 2)))
    with pytest.raises(ValueError, match="n_dist"):
        disturbance_rejection_plant(G, 2, 1)
    with pytest.raises(ValueError, match="n_perf"):
        disturbance_rejection_plant(G, 1, 0)
    with pytest.raises(ValueError, match="Wu must have 1 inputs"):
        disturbance_rejection_plant(G, 1, 1, Wu=np.eye(2))
    with pytest.raises(ValueError, match="at least one"):
        mixed_sensitivity_plant(G)
