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
from _hinf_reference import golden_max
from casbeam.errors import InaccurateSolutionWarning
from casbeam.hinf import hinfnorm, hinfsyn
from casbeam.hinf._precise import LoopGain, needs_precision, precise_norm
from casbeam.lti import LTISystem, lft

mp = pytest.importorskip("mpmath")


def _mp_resp(A, B, C, D, s):
    n = A.shape[0]
    out = mp.matrix(D.tolist()) if D.size else mp.matrix(*D.shape)
    if n == 0:
        return out
    M = mp.matrix(n, n)
    for i in range(n):
        for j in range(n):
            M[i, j] = (s if i == j else 0) - mp.mpf(float(A[i, j]))
    return mp.matrix(C.tolist()) * _mp_solve(M, mp.matrix(B.tolist())) + out


def _mp_solve(M, B):
    X = mp.matrix(B.rows, B.cols)
    for j in range(B.cols):
        col = mp.lu_solve(M, B[:, j])
        for i in range(B.rows):
            X[i, j] = col[i]
    return X


def _mp_gain(P, K, ny, nu, w):
    A, B, C, D = (np.asarray(x, float) for x in P)
    p1, m1 = C.shape[0] - ny, B.shape[1] - nu
    with mp.workdps(40):
        s = mp.mpc(0, w)
        G = _mp_resp(A, B, C, D, s)
        Kw = _mp_resp(K.A, K.B, K.C, K.D, s)
        T = G[0:p1, 0:m1] + G[0:p1, m1:m1 + nu] * (
            Kw * _mp_solve(mp.eye(ny) - G[p1:p1 + ny, m1:m1 + nu] * Kw, G[p1:p1 + ny, 0:m1]))
        H = T.H * T
        ev = [H[0, 0]] if H.rows == 1 else mp.eighe(H, eigvals_only=True)
        return float(mp.sqrt(max(mp.re(e) for e in ev)))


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
