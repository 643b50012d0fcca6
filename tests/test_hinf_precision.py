"""Verification of ill-conditioned closed loops (issue 21: claims off by 1e-5 on loops with
|K| = 1e9..1e15).

The reference is independent of casbeam: the gain of F_l(P, K)(jw) in 40-digit mpmath, formed
from the plant's and the controller's (double) matrices without any double-precision closed
loop, maximised by golden section in log frequency around the claimed peak.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from _compleib import load
from _hinf_reference import golden_max, mp_loop_gain
from casbeam.errors import InaccurateSolutionWarning
from casbeam.hinf import hinfnorm, hinfsyn
from casbeam.hinf._precise import LoopGain, needs_precision, precise_norm
from casbeam.lti import LTISystem, lft

mp = pytest.importorskip("mpmath")


def _mp_gain(P, K, ny, nu, w):
    # the loop's gain with every step in 40-digit mpmath from P's and K's own matrices
    return mp_loop_gain(P, K.matrices(), ny, nu, w, dps=40)


def _mp_norm_near(P, K, ny, nu, w0, span=1.5, iters=40):
    f = (lambda t: _mp_gain(P, K, ny, nu, float(np.exp(t))))
    best = golden_max(f, np.log(w0) - np.log(span), np.log(w0) + np.log(span), iters)
    return max(best, _mp_gain(P, K, ny, nu, w0))


def _reference(P, r, ny, nu):
    """40-digit norm of the returned loop near its peak (located by casbeam, value not)."""
    pn, pw, _acc, _how = precise_norm(LTISystem(*P), r.controller, ny, nu, r.closed_loop,
                                      hinfnorm(r.closed_loop)[1])
    assert 0.0 < pw < np.inf
    return _mp_norm_near(P, r.controller, ny, nu, pw)


_EXTENDED = pytest.mark.skipif(np.finfo(np.longdouble).eps > 1e-18,
                               reason="long double is not extended precision here")


@_EXTENDED
def test_riccati_auto_claim_on_an_ill_conditioned_loop():
    # NN12, riccati + regularize="auto": |K| ~ 1e12; the double-precision loop's norm of the
    # chosen controller is 1.6e-2 off (measured), the claim must be within 1e-6 of 40 digits
    P, ny, nu = load("NN12")
    r = hinfsyn(LTISystem(*P), ny, nu, method="riccati", regularize="auto")
    d = r.diagnostics
    assert d["norm_evaluation"] in ("long double", "mpmath")
    assert d["norm_accuracy"] <= 1e-8
    ref = _reference(P, r, ny, nu)
    assert r.closed_loop_norm == pytest.approx(ref, rel=1e-8)
    assert r.gamma == pytest.approx(ref, rel=1e-6)


@_EXTENDED
def test_lmi_claim_on_an_ill_conditioned_loop():
    # NN17 (D21 singular), LMI: |K| ~ 3e11; the claim was 1.67e-5 above the loop's norm
    pytest.importorskip("cvxpy")
    P, ny, nu = load("NN17")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InaccurateSolutionWarning)
        r = hinfsyn(LTISystem(*P), ny, nu, method="lmi")
    assert r.diagnostics["norm_evaluation"] in ("long double", "mpmath")
    ref = _reference(P, r, ny, nu)
    assert r.gamma == pytest.approx(ref, rel=1e-8)


def test_well_conditioned_loop_stays_in_double():
    from casbeam.hinf._common import _NORM_INFO, precisely_verified, verify
    P = LTISystem([[-1.0, 1.0], [0.0, -2.0]], [[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]],
                  [[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]],
                  [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    K = LTISystem([[-3.0]], [[1.0]], [[-0.5]], [[0.0]])
    ok, cl, nrm, _ = verify(P, K, 1, 1, np.inf)
    assert ok and not precisely_verified(cl)
    assert _NORM_INFO[cl]["norm_evaluation"] == "double"
    assert nrm == hinfnorm(lft(P, K, 1, 1))[0]


@_EXTENDED
def test_loop_gain_against_mpmath_with_a_huge_controller():
    # a first-order plant and a high-gain controller whose pole sits at -1e10: the loop
    # formed in double carries errors of eps |K| ~ 1e-6; the frequency-response LFT does not
    P = ([[-1.0, 0.0], [0.0, -2.0]], [[1.0, 1.0], [0.0, 1.0]], [[1.0, 1.0], [1.0, 0.5]],
         [[0.0, 1e-3], [1e-3, 0.0]])
    K = LTISystem([[-1e10]], [[1e10]], [[-3e9]], [[0.0]])
    Pl = LTISystem(*P)
    cl = lft(Pl, K, 1, 1)
    nrm, w = hinfnorm(cl)
    assert needs_precision(Pl, K, 1, 1, nrm, w)
    lg = LoopGain(Pl, K, 1, 1)
    for wi in (0.1, 1.0, 30.0):
        assert float(lg(np.array([wi]))[0]) == pytest.approx(_mp_gain(P, K, 1, 1, wi),
                                                              rel=1e-12)
    pn, pw, acc, _how = precise_norm(Pl, K, 1, 1, cl, w)
    ref = _mp_norm_near(P, K, 1, 1, pw if 0.0 < pw < np.inf else 1e-3)
    assert pn == pytest.approx(ref, rel=1e-9) and acc <= 1e-8


# COMPleib JE2 (n = 21), hinfsyn_lmi (about 90 CPU-s, so stored): tests/data/je2_lmi_loop.npz
# holds the closed loop (A, B, C, D) as formed in double by tests/_compleib.closed_loop, the
# controller (AK, BK, CK, DK; |BK| ~ 2e12) and the claimed gamma.  Double-precision gains
# of this loop are off by up to 2.2e-6 (balanced with B and C) and 2.5e-5 (A-only scipy
# balancing) below 1 rad/s, so every double-precision "independent" maximum is a maximum of
# rounding noise: tests/_compleib.hinf_bracket 42.352395 (+2.5e-5; now refined in extended
# precision, see the test after the next), _hinf_reference
# Reference 42.351391 (+1.3e-6), control.linfnorm / AB13DD 42.36637 at w = 0 (+3.6e-4),
# against the values below.  Measured with tests/_hinf_reference.mp_gain / mp_loop_gain
# (30 digits; 40 agree to all 16) and golden_max over [90, 110] / [85, 115] rad/s
# (22 / 24 iterations); the gain is flat there (98.81 and 98.94 rad/s differ by 3e-12).
_JE2 = "je2_lmi_loop.npz"
#: sup_w sigma_max of the stored (double) closed-loop matrices taken as exact
_JE2_LOOP_NORM = 42.35133464813653
#: sup_w sigma_max of F_l(P, K) from the plant's and the controller's own matrices
_JE2_LFT_NORM = 42.3513308443074


def _je2():
    from pathlib import Path
    return np.load(Path(__file__).resolve().parent / "data" / _JE2)


@_EXTENDED
def test_je2_lmi_loop_norm_against_extended_reference_and_mpmath():
    from _hinf_reference import ExtendedReference, mp_gain
    from casbeam.hinf.norm import _bracket, hinfnorm_bracket
    d = _je2()
    A, B, C, D = d["A"], d["B"], d["C"], d["D"]
    # the independent reference, its solve in long double: its error is the double one
    # (<= 2.2e-6 measured over its grid) times eps_ld / eps_d = 4.9e-4, ~1.1e-9; 1e-8
    ref, wref = ExtendedReference(A, B, C, D).norm()
    assert 90.0 < wref < 110.0
    assert mp_gain(A, B, C, D, wref) == pytest.approx(_JE2_LOOP_NORM, rel=1e-10)   # flat
    assert ref == pytest.approx(_JE2_LOOP_NORM, rel=1e-8)
    cl = LTISystem(A, B, C, D)
    nrm, w = hinfnorm(cl)
    # hinfnorm's gain is one mixed-precision refinement step on the balanced loop (measured
    # +3.2e-10 at its peak); 1e-8 is 30x that and 100x inside the 1e-6 of a claim
    assert mp_gain(A, B, C, D, w) == pytest.approx(_JE2_LOOP_NORM, rel=1e-10)
    assert nrm == pytest.approx(_JE2_LOOP_NORM, rel=1e-8)
    assert nrm >= ref * (1.0 - 1e-8)            # no higher peak on the reference's grid
    for b in (hinfnorm_bracket(cl), _bracket(cl, 1e-10, certify=False)):
        assert b.lower == pytest.approx(_JE2_LOOP_NORM, rel=1e-8)
        assert b.upper >= _JE2_LOOP_NORM        # the bracket holds the truth
    n8, _w8 = hinfnorm(cl, 1e-8)
    assert n8 == pytest.approx(_JE2_LOOP_NORM, rel=2e-8)


@_EXTENDED
def test_je2_lmi_claim_against_mpmath_lft():
    from casbeam.hinf._common import NORM_RTOL, _NORM_INFO, verify
    d = _je2()
    P, ny, nu = load("JE2")
    K = LTISystem(d["AK"], d["BK"], d["CK"], d["DK"])
    ok, cl, nrm, why = verify(LTISystem(*P), K, ny, nu, float(d["gamma"]))
    assert ok, why
    info = _NORM_INFO[cl]
    # |BK| 2e12: the double loop is 9e-8 off (its norm is _JE2_LOOP_NORM), so verify must
    # have switched to the frequency-response LFT in extended precision
    assert info["norm_evaluation"] in ("long double", "mpmath")
    assert info["norm_accuracy"] <= 1e-9
    # the claim: within the estimated accuracy (1.7e-11 measured) of the 30-digit norm,
    # and the verified bound gamma (1 + NORM_RTOL) above it
    assert nrm == pytest.approx(_JE2_LFT_NORM, rel=1e-9)
    assert float(d["gamma"]) * (1.0 + NORM_RTOL) >= _JE2_LFT_NORM
    _pn, pw, _acc, _how = precise_norm(LTISystem(*P), K, ny, nu, cl, hinfnorm(cl)[1])
    K4 = (d["AK"], d["BK"], d["CK"], d["DK"])
    assert mp_loop_gain(P, K4, ny, nu, pw) == pytest.approx(_JE2_LFT_NORM, rel=1e-10)


@_EXTENDED
def test_compleib_bracket_is_not_a_maximum_of_rounding_noise_on_je2():
    # tests/_compleib.hinf_bracket (the COMPleib tests' and benchmarks' judge of every claim)
    # refines each gain once with an extended-precision residual; in double alone it read
    # 42.352395 (+2.5e-5) at 0.0068 rad/s, so JE2's correct claim looked like a false
    # certificate.  Refined, its error is about (eps cond)^2 + eps_ld cond ~ 1e-10 (measured
    # 1.4e-10); 1e-8 leaves 70x, 100x inside a claim's 1e-6.  Its upper end must hold the truth
    from _compleib import hinf_bracket
    d = _je2()
    lo, up = hinf_bracket((d["A"], d["B"], d["C"], d["D"]))
    assert lo == pytest.approx(_JE2_LOOP_NORM, rel=1e-8)
    assert up >= _JE2_LOOP_NORM
