"""hinfnorm against analytic peaks, slycot ab13dd (via control.linfnorm), dense sweeps and an
independent reference (tests/_hinf_reference.py) on a seeded campaign off the happy path."""

import pickle
import warnings

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from _hinf_reference import Reference, golden_max
from casbeam.errors import InaccurateSolutionWarning
from casbeam.hinf import hinfnorm
from casbeam.errors import UnstableSystemWarning
from casbeam.hinf.norm import NormBracket, hinfnorm_bracket
from casbeam.lti import LTISystem, sigma, similarity_transform, static_gain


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
    with pytest.warns(UnstableSystemWarning, match=r"unstable.*1\+0j"):
        nrm, w = hinfnorm(LTISystem([[1.0]], [[1.0]], [[1.0]], [[0.0]]))
    assert nrm == np.inf and np.isnan(w)
    # undamped oscillator at 3 rad/s: infinite, reported at the pole frequency
    osc = LTISystem([[0.0, 3.0], [-3.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    with pytest.warns(UnstableSystemWarning, match="imaginary axis"):
        nrm, w = hinfnorm(osc)
    assert nrm == np.inf and w == pytest.approx(3.0, rel=1e-12)


def test_unstable_warning_names_the_poles_and_options():
    # two right-half-plane poles (+2, +0.5) among stable ones: both named, rightmost first
    g = LTISystem(np.diag([-1.0, 2.0, -3.0, 0.5]), np.ones((4, 1)), np.ones((1, 4)), [[0.0]])
    with pytest.warns(UnstableSystemWarning) as rec:
        assert hinfnorm(g)[0] == np.inf
    msg = str(rec[0].message)
    assert "2 pole(s)" in msg and msg.index("2+0j") < msg.index("0.5+0j") and "-3" not in msg
    assert issubclass(UnstableSystemWarning, casbeam_warning())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert hinfnorm(g, unstable="ignore")[0] == np.inf          # silent on request
        assert hinfnorm(LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]]))[0] == 1.0  # stable
    with pytest.raises(ValueError, match="unstable"):
        hinfnorm(g, unstable="raise")
    with pytest.raises(ValueError, match="unstable must be"):
        hinfnorm(g, unstable="quiet")
    with pytest.warns(UnstableSystemWarning, match="hinfnorm_bracket"):
        b = hinfnorm_bracket(g)
    assert b.lower == b.upper == np.inf


def casbeam_warning():
    from casbeam.errors import CasbeamWarning
    return CasbeamWarning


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
    worst, slycot_misses = 0.0, 0
    for k in range(30):
        n, p, m = int(rng.integers(1, 12)), int(rng.integers(1, 4)), int(rng.integers(1, 4))
        g = rand_stable(rng, n, p, m, feedthrough, damping=1e-3 if k % 3 == 0 else None)
        ours, wpk = hinfnorm(g)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ref = control.linfnorm(g.to_control(), tol=1e-13)[0]
        # ab13dd misses peaks on some systems (seed 1235, system 14: it returns ||D|| = 2.6153
        # while the gain at 6.24 rad/s is 2.6356).  Such a miss is proven by an independent
        # evaluation (a plain numpy solve) of a gain above slycot's answer; it is counted, not
        # compared, and must stay rare.
        if ref < ours * (1 - 1e-8) and np.isfinite(wpk):
            G = g.C @ np.linalg.solve(1j * wpk * np.eye(g.nstates) - g.A, g.B) + g.D
            if np.linalg.svd(G, compute_uv=False)[0] > ref * (1 + 1e-8):
                slycot_misses += 1
                continue
        worst = max(worst, abs(ours - ref) / ref)
    # both are level-set methods with ~1e-10 relative accuracy: 1e-8 is the required agreement
    assert worst < 1e-8
    assert slycot_misses <= 2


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


# ----------------------------------------------------------------------------------------------
# seeded campaign off the happy path, against the independent reference of _hinf_reference.py


def _modal(rng, k, zetas, p, m, feedthrough):
    """k lightly damped modes in real modal form with random (dense) B, C."""
    wn = np.sort(rng.uniform(1.0, 100.0, k))
    A = np.zeros((2 * k, 2 * k))
    for i, (w, z) in enumerate(zip(wn, zetas)):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[-z * w, w * np.sqrt(1 - z * z)],
                                              [-w * np.sqrt(1 - z * z), -z * w]]
    D = rng.standard_normal((p, m)) if feedthrough else np.zeros((p, m))
    return LTISystem(A, rng.standard_normal((2 * k, m)), rng.standard_normal((p, 2 * k)), D)


def _nonminimal(rng, g):
    """Append 2 uncontrollable and 2 unobservable stable states, then mix all the states by a
    random orthogonal similarity (the transfer function is that of ``g``)."""
    n, m, p = g.nstates, g.ninputs, g.noutputs
    u, o = slice(n, n + 2), slice(n + 2, n + 4)           # uncontrollable, unobservable
    A = np.zeros((n + 4, n + 4))
    A[:n, :n] = g.A
    A[n:, n:] = np.diag(-rng.uniform(0.5, 50.0, 4))
    A[:n, u] = rng.standard_normal((n, 2))    # x_u drives x but nothing drives x_u
    A[o, :n] = rng.standard_normal((2, n))    # x drives x_o but x_o drives nothing seen
    B = np.vstack([g.B, np.zeros((2, m)), rng.standard_normal((2, m))])
    C = np.hstack([g.C, rng.standard_normal((p, 2)), np.zeros((p, 2))])
    Q, _ = np.linalg.qr(rng.standard_normal((n + 4, n + 4)))
    return similarity_transform(LTISystem(A, B, C, g.D), Q)


def _scaled(rng, g, decades=6.0):
    """Diagonal state similarity 10^+-decades: same transfer function, badly scaled."""
    return similarity_transform(g, np.diag(10.0 ** rng.uniform(-decades, decades, g.nstates)))


def _campaign(seed):
    rng = np.random.default_rng(seed)
    cases = []
    for k in range(6):   # dense random MIMO, D != 0 on half
        n, p, m = int(rng.integers(2, 10)), int(rng.integers(1, 4)), int(rng.integers(1, 4))
        cases.append(("random", rand_stable(rng, n, p, m, bool(k % 2))))
    for z in (1e-6, 1e-4, 1e-2):  # lightly damped modal chains
        k = int(rng.integers(1, 5))
        cases.append((f"zeta={z:g}", _modal(rng, k, [z] * k, int(rng.integers(1, 3)),
                                            int(rng.integers(1, 3)), bool(rng.integers(2)))))
    # a pole 1e-9 (relative) from the imaginary axis: norm ~ 1e9, still finite
    cases.append(("near-axis", _modal(rng, 2, [1e-9, 0.05], 1, 1, False)))
    base = list(cases)
    for name, g in base:
        cases.append((name + ", scaled 1e+-6", _scaled(rng, g)))
    for name, g in base[:4] + base[6:8]:
        cases.append((name + ", non-minimal", _nonminimal(rng, g)))
    return cases


@pytest.mark.parametrize("seed", [11, 12])
def test_campaign_against_independent_reference(seed):
    for name, g in _campaign(seed):
        ref, _wref = Reference(g.A, g.B, g.C, g.D).norm()
        b = hinfnorm_bracket(g)
        assert b.certified, name
        # 1e-8 relative (the target): both sides evaluate gains by backward-stable
        # solves, whose rounding is ~ eps / zeta <= 1e-10 relative here even at zeta = 1e-6
        # (1e-7 at the 1e-9 near-axis pole, where the reference's golden section also only
        # resolves the peak to ~1e-9); the refinements converge to ~1e-12.
        rtol = 1e-6 if name.startswith("near-axis") else 1e-8
        assert b.lower == pytest.approx(ref, rel=rtol), name
        # hinfnorm (no certificate, the fast path used to verify syntheses) is as accurate
        assert hinfnorm(g)[0] == pytest.approx(ref, rel=rtol), name
        # the certified upper bound really is one (the reference's gains never exceed it) ...
        assert ref <= b.upper * (1 + rtol), name
        # ... and the bracket is as narrow as asked (2 tol, tol = 1e-10)
        assert b.relative_width <= 2e-10 * (1 + 1e-6), name
        # the reference's own Hamiltonian (a different formula) finds no crossing just above
        assert Reference(g.A, g.B, g.C, g.D).crossings(b.upper * (1 + 1e-8)).size == 0, name


def test_nonminimal_realisation_has_the_minimal_norm():
    # hidden (uncontrollable / unobservable) stable modes do not change the transfer function
    rng = np.random.default_rng(8)
    for k in range(6):
        g = rand_stable(rng, int(rng.integers(2, 8)), 2, 2, feedthrough=bool(k % 2))
        # 1e-9: each value is certified to 2e-10; the mixing similarity costs a few eps * cond
        assert hinfnorm(_nonminimal(rng, g))[0] == pytest.approx(hinfnorm(g)[0], rel=1e-9)


def test_scaling_does_not_change_the_norm():
    # the failure: a 10^+-6 diagonal similarity changed the norm by up to 30x
    rng = np.random.default_rng(5)
    for _ in range(20):
        g = rand_stable(rng, 6, 2, 2, feedthrough=False)
        h = _scaled(rng, g)
        assert hinfnorm(h)[0] == pytest.approx(hinfnorm(g)[0], rel=1e-9)


def test_bracket_result_and_validation():
    g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    b = hinfnorm_bracket(g)
    assert isinstance(b, NormBracket) and b.certified
    assert b.lower == pytest.approx(1.0, rel=1e-14) and 1.0 <= b.upper
    assert repr(b).startswith("NormBracket(lower=1") and "<table>" in b._repr_html_()
    assert pickle.loads(pickle.dumps(b)) == b
    with pytest.raises(ValueError, match="tol"):
        hinfnorm_bracket(g, tol=1.0)
    unstable = hinfnorm_bracket(LTISystem([[1.0]], [[1.0]], [[1.0]], [[0.0]]), unstable="ignore")
    assert unstable.lower == np.inf and np.isnan(unstable.peak_frequency)


def test_sharp_peaks_are_certified():
    # zeta = 1e-6: the nearly defective Hamiltonian pair at the peak is decided by the local
    # gain maximisation, so the 2 tol bracket is proven, without a warning
    rng = np.random.default_rng(3)
    g = _modal(rng, 3, [1e-6] * 3, 2, 2, True)
    with warnings.catch_warnings():
        warnings.simplefilter("error", InaccurateSolutionWarning)
        hinfnorm(g)
    b = hinfnorm_bracket(g)
    assert b.certified and b.relative_width <= 2e-10 * (1 + 1e-6)


# ------------------------------------------- wide time-scale spread: a 40-digit reference
#
# Closed loops of near-optimal designs can have a controller pole at -1e7..-4e7 rad/s next
# to a plant at ~1 rad/s.  cond(j w I - A) is then 1e8..1e11, so any double-precision solve
# gives the gain only to eps * cond ~ 1e-8..1e-5 relative: the gain of such a loop is flat
# to ~1e-8 over decades, the noise creates false maxima, and the pre-fix hinfnorm returned
# the noisy gain (NN3: 1.2e-5 off for the independent double-precision reference).  The
# reference here is 40-digit mpmath on the exact (double) matrices, maximised by golden
# section in log frequency, which shares nothing with casbeam.
#
# Tolerance 1e-8 relative: the accuracy target.  It is also what the mechanism can
# deliver: the mixed-precision refinement of the response limits the error to about
# eps_long_double * cond(j w I - A) ~ 1e-19 * 1e11 = 1e-8 (measured: 2e-9 on NN3, 1e-11 on
# the random d22 loop, < 1e-9 on the synthetic one), against 1e-8..1e-5 before.


def _mp_gain(A, B, C, D, w, mp):
    n = A.shape[0]
    M = mp.matrix(n, n)
    for i in range(n):
        for j in range(n):
            M[i, j] = mp.mpc(-A[i, j], w if i == j else 0.0)
    G = mp.matrix(D.tolist())
    Cm = mp.matrix(C.tolist())
    for j in range(B.shape[1]):
        G[:, j] = G[:, j] + Cm * mp.lu_solve(M, mp.matrix(B[:, j].tolist()))
    if min(G.rows, G.cols) == 1:
        return mp.sqrt(sum(abs(G[i, j]) ** 2 for i in range(G.rows) for j in range(G.cols)))
    ev = mp.eighe(G.H * G, eigvals_only=True)
    return mp.sqrt(max(mp.re(e) for e in ev))


def _mp_norm(A, B, C, D, starts):
    """Largest 40-digit gain found by golden section over [w/10, 10 w] (log frequency) from
    each start frequency (rad/s)."""
    mp = pytest.importorskip("mpmath")
    A, B, C, D = (np.asarray(x, float) for x in (A, B, C, D))
    best = mp.mpf(0)
    with mp.workdps(40):
        for w0 in starts:
            f = (lambda t: _mp_gain(A, B, C, D, float(np.exp(t)), mp))
            # 70 golden steps: 0.618^70 * 4.6 ~ 1e-14 in log w
            peak = golden_max(f, np.log(w0) - np.log(10.0), np.log(w0) + np.log(10.0), 70)
            best = max(best, peak, _mp_gain(A, B, C, D, float(w0), mp))
        best = max(best, _mp_gain(A, B, C, D, 0.0, mp))
    return float(best)


# the 1e-8 accuracy on these loops needs an extended long double (x86: 64-bit mantissa);
# where long double is double the response is as accurate as a plain pivoted solve
_EXTENDED = pytest.mark.skipif(np.finfo(np.longdouble).eps > 1e-18,
                               reason="long double is not extended precision here")


def _check_spread_loop(A, B, C, D, starts):
    g = LTISystem(A, B, C, D)
    nrm, w = hinfnorm(g)
    ref = _mp_norm(A, B, C, D, list(starts) + ([w] if 0.0 < w < np.inf else []))
    assert nrm == pytest.approx(ref, rel=1e-8)        # see the block comment above
    b = hinfnorm_bracket(g)
    assert b.lower == pytest.approx(ref, rel=1e-8)


def _lmi_loop(P, ny, nu):
    from _compleib import closed_loop
    from casbeam.hinf import hinfsyn
    pytest.importorskip("cvxpy")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InaccurateSolutionWarning)
        K = hinfsyn(LTISystem(*P), ny, nu, method="lmi").controller
    return closed_loop(P, (K.A, K.B, K.C, K.D), ny, nu)


@_EXTENDED
def test_wide_spread_compleib_nn3_lmi_loop():
    from _compleib import load
    loop = _lmi_loop(*load("NN3"))
    p = np.linalg.eigvals(loop[0])
    assert np.max(p.real) < 0.0
    # the gain is flat over decades around 1..10 rad/s: start the reference there
    _check_spread_loop(*loop, starts=[0.3, 3.0, 30.0])


@_EXTENDED
def test_wide_spread_random_d22_lmi_loop():
    from _compleib import random_plant
    loop = _lmi_loop(*random_plant(1, "d22"))
    p = np.abs(np.linalg.eigvals(loop[0]))
    assert p.max() / p.min() > 1e6          # the feature under test: a controller pole ~1e7
    _check_spread_loop(*loop, starts=[0.1, 1.0, 10.0])


@_EXTENDED
def test_wide_spread_synthetic_lightly_damped():
    """A zeta = 1e-3 resonance at 2 rad/s and a pole at -4e7 rad/s mixed by a random
    similarity: cond(j w I - A) ~ 1e10 at the peak, where plain double precision loses 1e-6."""
    rng = np.random.default_rng(7)
    wn, z = 2.0, 1e-3
    Am = np.zeros((4, 4))
    Am[:2, :2] = [[0.0, wn], [-wn, -2 * z * wn]]
    Am[2, 2], Am[3, 3] = -0.7, -4e7
    T = rng.standard_normal((4, 4)) + 3.0 * np.eye(4)
    A = T @ Am @ np.linalg.inv(T)
    B = T @ rng.standard_normal((4, 2))
    C = rng.standard_normal((2, 4)) @ np.linalg.inv(T)
    D = 0.1 * rng.standard_normal((2, 2))
    p = np.abs(np.linalg.eigvals(A))
    assert p.max() / p.min() > 1e7
    _check_spread_loop(A, B, C, D, starts=[wn * np.sqrt(1 - 2 * z * z)])
