"""hinfnorm against analytic peaks, slycot ab13dd (via control.linfnorm) and dense sweeps."""

import warnings

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from casbeam.hinf import hinfnorm
from casbeam.lti import LTISystem, sigma, static_gain


def rand_stable(rng, n, p, m, feedthrough=True, damping=None):
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + rng.uniform(0.01, 1.0)) * np.eye(n)
    if damping is not None:  # lightly damped modal chain: sharp peaks are the hard case
        k = n // 2
        wn = np.sort(rng.uniform(1.0, 100.0, k))
        A = np.zeros((2 * k, 2 * k))
        for i, w in enumerate(wn):
            A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0.0, w], [-w, -2 * damping * w]]
        n = 2 * k
    D = rng.standard_normal((p, m)) if feedthrough else np.zeros((p, m))
    return LTISystem(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), D)


def test_second_order_analytic_peak():
    # |G| peaks at w = wn sqrt(1 - 2 z^2) with value 1 / (2 z sqrt(1 - z^2))
    for wn, z in ((10.0, 0.05), (150.0, 1e-3), (1.0, 0.5)):
        g = LTISystem([[0, 1], [-wn**2, -2 * z * wn]], [[0], [wn**2]], [[1, 0]], [[0]])
        nrm, w = hinfnorm(g)
        assert nrm == pytest.approx(1 / (2 * z * np.sqrt(1 - z * z)), rel=1e-9)  # tol 1e-10 default
        # the peak location is only quadratically determined by the gain: sqrt(1e-10)-level
        assert w == pytest.approx(wn * np.sqrt(1 - 2 * z * z), rel=1e-4)


def test_first_order_peak_at_dc_and_at_infinity():
    nrm, w = hinfnorm(LTISystem([[-2.0]], [[1.0]], [[3.0]], [[0.0]]))   # 3/(s+2)
    assert nrm == pytest.approx(1.5, rel=1e-12) and w == 0.0
    # (s + 1)/(s + 2) = 1 - 1/(s+2): supremum 1 approached as w -> inf (D)
    nrm, w = hinfnorm(LTISystem([[-2.0]], [[1.0]], [[-1.0]], [[1.0]]))
    assert nrm == pytest.approx(1.0, rel=1e-12) and w == np.inf


def test_static_gain():
    nrm, w = hinfnorm(static_gain([[3.0, 4.0]]))
    assert nrm == pytest.approx(5.0, rel=1e-14) and w == 0.0


def test_unstable_and_marginal_documented_behaviour():
    nrm, w = hinfnorm(LTISystem([[1.0]], [[1.0]], [[1.0]], [[0.0]]))
    assert nrm == np.inf and np.isnan(w)
    # undamped oscillator at 3 rad/s: infinite, reported at the pole frequency
    nrm, w = hinfnorm(LTISystem([[0.0, 3.0], [-3.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]]))
    assert nrm == np.inf and w == pytest.approx(3.0, rel=1e-12)


def test_bad_input():
    g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(ValueError, match="tol"):
        hinfnorm(g, tol=0.0)
    with pytest.raises(ValueError, match="tol"):
        hinfnorm(g, tol=0.5)
    with pytest.raises(ValueError, match="finite"):
        hinfnorm(([[np.inf]], [[1.0]], [[1.0]], [[0.0]]))


@pytest.mark.parametrize("feedthrough", [True, False])
def test_against_slycot_ab13dd(feedthrough):
    control = pytest.importorskip("control")
    pytest.importorskip("slycot")
    rng = np.random.default_rng(1234 + feedthrough)
    worst = 0.0
    for k in range(30):
        n, p, m = int(rng.integers(1, 12)), int(rng.integers(1, 4)), int(rng.integers(1, 4))
        g = rand_stable(rng, n, p, m, feedthrough, damping=1e-3 if k % 3 == 0 else None)
        ours, _ = hinfnorm(g)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ref = control.linfnorm(g.to_control(), tol=1e-13)[0]
        worst = max(worst, abs(ours - ref) / ref)
    # both are level-set methods with ~1e-10 relative accuracy: 1e-8 is the required agreement
    assert worst < 1e-8


def test_against_dense_sweep_with_refinement():
    rng = np.random.default_rng(7)
    for k in range(10):
        g = rand_stable(rng, 8, 2, 2, feedthrough=bool(k % 2), damping=0.01 if k < 5 else None)
        ours, wpk = hinfnorm(g)
        w = np.logspace(-3, 4, 20000)
        sv = sigma(g, w)[:, 0]
        # refine every grid-local maximum within 1% of the best one (peaks may be close)
        best = sv[0]
        for i in np.flatnonzero((sv[1:-1] >= sv[:-2]) & (sv[1:-1] >= sv[2:])) + 1:
            if sv[i] < 0.99 * sv.max():
                continue
            res = minimize_scalar(lambda x, g=g: -sigma(g, [x])[0, 0], bounds=(w[i - 1], w[i + 1]),
                                  method="bounded", options={"xatol": 1e-13 * w[i + 1],
                                                             "maxiter": 2000})
            best = max(best, sv[i], -res.fun)
        sweep = max(best, sv[-1], sigma(g, [0.0])[0, 0], sigma(g, [1e12])[0, 0])
        # the sweep is a lower bound (never above the true norm beyond rounding) ...
        assert sweep <= ours * (1 + 1e-12)
        # ... and the refined sweep reaches the peak to the optimiser's accuracy
        assert sweep == pytest.approx(ours, rel=1e-7)
        # the reported frequency really attains the norm (to the 1e-10 tolerance used)
        val = sigma(g, [wpk])[0, 0] if np.isfinite(wpk) else np.linalg.norm(g.D, 2)
        assert val == pytest.approx(ours, rel=1e-9)
