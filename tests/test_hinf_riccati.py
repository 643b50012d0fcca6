"""Two-Riccati H-infinity synthesis: published/analytic optima, peers, assumptions, bad input."""

import warnings

import numpy as np
import pytest
from hinf_examples import octave_example, random_plant, scalar_output_feedback, sp_example_2_11

import casbeam
from casbeam.errors import AssumptionError, SynthesisError
from casbeam.hinf import hinfnorm, hinfsyn
from casbeam.lti import LTISystem, is_stable, lft


def check_certificate(r, P, nmeas, ncon):
    """Independent re-verification of a result (not trusting its own fields)."""
    cl = lft(P, r.controller, nmeas, ncon)
    assert is_stable(cl)
    nrm, _ = hinfnorm(cl)
    assert nrm <= r.gamma * (1 + 1e-6)
    assert nrm == pytest.approx(r.closed_loop_norm, rel=1e-9)   # same computation, same numbers


def test_skogestad_postlethwaite_2_11():
    ex = sp_example_2_11()
    r = hinfsyn(ex.plant, ex.nmeas, ex.ncon, method="riccati")
    # published to two decimals (1.37): |gamma - 1.37| <= 0.005
    assert abs(r.gamma - ex.gamma_opt) <= ex.gamma_abs_precision
    check_certificate(r, ex.plant, 1, 1)
    assert r.controller.nstates == ex.plant.nstates
    assert r.diagnostics["gamma_upper"] / r.diagnostics["gamma_lower"] - 1 <= 1e-6


@pytest.mark.parametrize("a", [-1.0, 0.0, 1.0])
def test_scalar_analytic_optimum(a):
    ex = scalar_output_feedback(a)
    r = hinfsyn(ex.plant, 1, 1, gamma_tol=1e-8)
    # bisection to 1e-8 relative: gamma within 2e-8 of a + sqrt(a^2 + 2) (from above)
    assert ex.gamma_opt * (1 - 1e-12) <= r.gamma <= ex.gamma_opt * (1 + 2e-8)
    check_certificate(r, ex.plant, 1, 1)


def test_octave_example_zero_optimum():
    ex = octave_example()
    r = hinfsyn(ex.plant, 1, 1)
    assert r.closed_loop_norm < 1e-6            # gamma_opt = 0 (exact state reconstruction)
    K = r.controller
    # same controller as Octave / SB10AD, to the gamma reached (~1e-6): 1e-5 absolute
    np.testing.assert_allclose([K.A[0, 0], K.B[0, 0] * K.C[0, 0], K.D[0, 0]], [-3, -1, 0], atol=1e-5)


def test_d22_loop_shift_does_not_change_the_optimum():
    # gamma_opt is independent of D22 (u -> y feedthrough is cancelled exactly by the shift)
    for seed in range(3):
        P0 = random_plant(seed, d11=True)
        P1 = random_plant(seed, d11=True, d22=True)
        assert np.any(P1.D[-1:, -1:] != 0)
        r0, r1 = hinfsyn(P0, 1, 1), hinfsyn(P1, 1, 1)
        assert r1.gamma == pytest.approx(r0.gamma, rel=3e-6)    # two bisections at 1e-6 each
        check_certificate(r1, P1, 1, 1)


def test_mimo_general_d11():
    P = random_plant(11, n=6, m1=3, m2=2, p1=3, p2=2, d11=True, d22=True)
    r = hinfsyn(P, 2, 2)
    check_certificate(r, P, 2, 2)
    assert r.gamma >= r.diagnostics["partition_bound"]


def test_against_python_control_hinfsyn():
    control = pytest.importorskip("control")
    pytest.importorskip("slycot")
    wins = 0
    for seed in range(5):   # python-control's hinfsyn costs ~1 s per plant here
        P = random_plant(seed)
        r = hinfsyn(P, 1, 1)
        check_certificate(r, P, 1, 1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            K, _, gam, _ = control.hinfsyn(P.to_control(), 1, 1)
        # judge the peer by its own closed loop, never by its reported gamma
        cl = lft(P, LTISystem(K.A, K.B, K.C, K.D))
        peer = hinfnorm(cl)[0] if is_stable(cl) else np.inf
        # our certified gamma is never worse than what the peer's controller achieves
        # (1e-6: our bisection tolerance)
        assert r.gamma <= peer * (1 + 1e-6)
        # ... and its own claim is an upper bound of ours only up to its tolerance
        assert gam >= r.gamma * (1 - 1e-4) or peer > gam
        wins += peer > r.gamma * (1 + 1e-4)
    assert wins >= 1   # seed 4: python-control's controller does not even stabilise


def test_accepts_tuple_and_control_statespace():
    ex = scalar_output_feedback(0.0)
    P = ex.plant
    r1 = casbeam.hinfsyn((P.A, P.B, P.C, P.D), 1, 1)
    control = pytest.importorskip("control")
    r2 = casbeam.hinfsyn(P.to_control(), 1, 1)
    assert r1.gamma == pytest.approx(r2.gamma, rel=1e-12)   # identical computation
    Kc = r1.controller.to_control()
    assert isinstance(Kc, control.StateSpace)


# ---------------------------------------------------------------- assumptions and bad input


def _plant(A, B1, B2, C1, C2, D11, D12, D21):
    B1, B2, C1, C2, D11, D12, D21 = (np.asarray(x, dtype=float) for x in (B1, B2, C1, C2, D11, D12, D21))
    D22 = np.zeros((C2.shape[0], B2.shape[1]))
    return LTISystem(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, D22]]))


def test_rank_assumptions():
    a = [[-1.0]]
    # D12 = 0: no control penalty
    P = _plant(a, [[1.0, 0.0]], [[1.0]], [[1.0]], [[1.0]], [[0.0, 0.0]], [[0.0]], [[0.0, 1.0]])
    with pytest.raises(AssumptionError, match="D12 does not have full column rank") as exc:
        hinfsyn(P, 1, 1)
    # the message tells the user about both ways out
    assert "regularize=" in str(exc.value) and "method='lmi'" in str(exc.value)
    # D21 = 0: noise-free measurement
    P = _plant(a, [[1.0]], [[1.0]], [[1.0], [0.0]], [[1.0]], [[0.0], [0.0]], [[0.0], [1.0]], [[0.0]])
    with pytest.raises(AssumptionError, match="D21 does not have full row rank"):
        hinfsyn(P, 1, 1)
    # more controls than performance outputs
    P = _plant(a, [[1.0, 0.0]], [[1.0, 1.0]], [[1.0]], [[1.0]], [[0.0, 0.0]], [[1.0, 0.0]],
               [[0.0, 1.0]])
    with pytest.raises(AssumptionError, match="fewer performance outputs"):
        hinfsyn(P, 1, 2)


def test_stabilisability_and_detectability():
    A = np.diag([1.0, -1.0])        # unstable mode 1
    B1 = np.array([[1.0, 0.0], [1.0, 0.0]])
    C1 = np.array([[1.0, 1.0], [0.0, 0.0]])
    D11, D12, D21 = np.zeros((2, 2)), np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]])
    P = _plant(A, B1, [[0.0], [1.0]], C1, [[1.0, 1.0]], D11, D12, D21)
    with pytest.raises(AssumptionError, match="not stabilisable: mode s = 1"):
        hinfsyn(P, 1, 1)
    P = _plant(A, B1, [[1.0], [1.0]], C1, [[0.0, 1.0]], D11, D12, D21)
    with pytest.raises(AssumptionError, match="not detectable: mode s = 1"):
        hinfsyn(P, 1, 1)
    # the PBH test comes first, so a plant that is also singular (D21 = 0) still gets the
    # message that matters, with or without regularisation
    P = _plant(A, B1, [[0.0], [1.0]], C1, [[1.0, 1.0]], D11, D12, np.zeros((1, 2)))
    for reg in (None, 1e-3, "auto"):
        with pytest.raises(AssumptionError, match="not stabilisable: mode s = 1"):
            hinfsyn(P, 1, 1, regularize=reg)


def test_imaginary_axis_conditions():
    A = -np.eye(2)
    B1 = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    # z2 = [1, -1] x + u and z1 = 0: A - B2 C12 has an eigenvalue at s = 0 unseen by C11
    C1 = np.array([[0.0, 0.0], [1.0, -1.0]])
    P = _plant(A, B1, [[0.0], [1.0]], C1, [[1.0, 0.0]], np.zeros((2, 3)), [[0.0], [1.0]],
               [[0.0, 0.0, 1.0]])
    with pytest.raises(AssumptionError, match=r"\[\[A - jwI, B2\], \[C1, D12\]\]"):
        hinfsyn(P, 1, 1)
    # dual: y = x1 + n and the noise also drives x1' = -x1 - n: A - B12 C2 has s = 0,
    # a mode the other disturbance (w1, acting on x2 only) cannot reach
    B1 = np.array([[0.0, -1.0], [1.0, 0.0]])
    C2 = np.array([[1.0, 0.0]])
    P = _plant(A, B1, [[1.0], [0.0]], np.array([[1.0, 0.0], [0.0, 0.0]]), C2,
               np.zeros((2, 2)), [[0.0], [1.0]], [[0.0, 1.0]])
    with pytest.raises(AssumptionError, match=r"\[\[A - jwI, B1\], \[C2, D21\]\]"):
        hinfsyn(P, 1, 1)


def test_bad_partition_and_values():
    P = scalar_output_feedback(0.0).plant
    with pytest.raises(ValueError, match="nmeas = 3 is out of range"):
        hinfsyn(P, 3, 1)
    with pytest.raises(ValueError, match="ncon = 0 is out of range"):
        hinfsyn(P, 1, 0)
    with pytest.raises(TypeError, match="nmeas must be an int"):
        hinfsyn(P, 1.5, 1)
    with pytest.raises(ValueError, match="finite"):
        hinfsyn((P.A, P.B, np.full(P.C.shape, np.nan), P.D), 1, 1)
    with pytest.raises(ValueError, match="method"):
        hinfsyn(P, 1, 1, method="magic")
    with pytest.raises(ValueError, match="gamma_tol"):
        hinfsyn(P, 1, 1, gamma_tol=0.9)


def test_infeasible_gamma_range():
    ex = scalar_output_feedback(0.0)               # gamma_opt = sqrt(2)
    with pytest.raises(SynthesisError, match="given gamma range"):
        hinfsyn(ex.plant, 1, 1, gamma_max=1.3)
    r = hinfsyn(ex.plant, 1, 1, gamma_max=1.5)     # a feasible cap still reaches the optimum
    assert r.gamma == pytest.approx(np.sqrt(2), rel=2e-6)
    with pytest.raises(ValueError, match="gamma_max"):
        hinfsyn(ex.plant, 1, 1, gamma_min=2.0, gamma_max=1.0)


# ---------------------------------------------------------------- gamma search


def _plain_bisection(test, lo, hi, tol):
    """Reference: geometric bisection on the feasibility test alone (no margins)."""
    steps = 0
    while hi / lo - 1 > tol:
        mid = np.sqrt(lo * hi)
        ok, _ = test(mid)
        hi, lo = (mid, lo) if ok else (hi, mid)
        steps += 1
    return lo, hi, steps


@pytest.mark.parametrize("seed", [0, 3, 5])
def test_margin_guided_search_matches_plain_bisection(seed):
    from casbeam.hinf._common import as_partitioned, balanced, without_d22
    from casbeam.hinf.riccati import _GammaTest, _normalise
    P = random_plant(seed, d11=True)
    r = hinfsyn(P, 1, 1)
    lo, hi = r.diagnostics["gamma_lower"], r.diagnostics["gamma_upper"]
    # the bracket is re-certified by a fresh existence test (not the search's own records)
    npl, _, _ = _normalise(without_d22(as_partitioned(P, 1, 1)[1]))
    test = _GammaTest(balanced(npl))
    assert test(hi)[0] and hi / lo - 1 <= 1e-6
    assert lo == r.diagnostics["partition_bound"] or not test(lo)[0]
    # plain bisection from a bracket 10x around it lands in the same place: both brackets
    # have relative width <= 1e-6 around the same optimum, so they overlap
    blo, bhi, steps = _plain_bisection(test, lo / 10, hi * 10, 1e-6)
    assert blo <= hi and lo <= bhi
    # ... and the margin-guided search needs fewer tests than bisection from a decade
    # bracket (~22), counting its bracketing tests
    assert r.diagnostics["gamma_iterations"] < steps


# ---------------------------------------------------------------- scaling and regularisation


def test_badly_scaled_plant_same_optimum():
    # a 10^+-6 diagonal state similarity leaves the problem unchanged; before the norm fix it
    # gave false SynthesisErrors and results 10 % above the optimum
    rng = np.random.default_rng(21)
    for seed in range(4):
        P = random_plant(seed, n=5)
        T = np.diag(10.0 ** rng.uniform(-6, 6, 5))
        Ti = np.linalg.inv(T)
        Ps = LTISystem(Ti @ P.A @ T, Ti @ P.B, P.C @ T, P.D)
        r, rs = hinfsyn(P, 1, 1), hinfsyn(Ps, 1, 1)
        check_certificate(rs, Ps, 1, 1)
        # both searches stop within gamma_tol = 1e-6 above the same optimum; the back-off
        # may add up to 10^0.5 gamma_tol: 1e-5
        assert rs.gamma == pytest.approx(r.gamma, rel=1e-5)


def test_regularize_analytic_singular_optimum():
    # x' = w + u, z = [x; u], y = x (D21 = 0: the state is measured without noise).  With
    # u = -k x the loop is [1; -k] / (s + k), norm sqrt(1 + k^2) / k at w = 0: the infimum
    # over controllers is 1, approached as k -> inf and never attained.
    P = ([[0.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    with pytest.raises(AssumptionError, match="D21 does not have full row rank"):
        hinfsyn(P, 1, 1)
    r = hinfsyn(P, 1, 1, regularize="auto")
    check_certificate(r, P, 1, 1)
    assert r.closed_loop_norm == r.gamma            # gamma IS the verified norm
    # at the infimum to double precision: the search on the verified norm goes down to
    # eps ~ 1e-12, where the loop's norm sqrt(1 + k^2) / k = 1 + 1 / (2 k^2) (k ~ 1 / eps)
    # rounds to 1.0; never below it
    assert 1.0 <= r.gamma <= 1.0 + 1e-4
    # a fixed eps gives a controller verified on the original plant, never below the infimum
    r1 = hinfsyn(P, 1, 1, regularize=0.1)
    check_certificate(r1, P, 1, 1)
    assert r1.diagnostics["regularize"] == 0.1
    assert 1.0 < r1.gamma <= r1.diagnostics["gamma_regularized"] * (1 + 1e-6)
    assert r.gamma <= r1.gamma
    # a regular plant with "auto" is designed directly (same answer as without)
    ex = scalar_output_feedback(1.0)
    assert hinfsyn(ex.plant, 1, 1, regularize="auto").gamma == hinfsyn(ex.plant, 1, 1).gamma
    for bad in (0.0, -1.0, "yes", True):
        with pytest.raises((ValueError, TypeError), match="regularize"):
            hinfsyn(P, 1, 1, regularize=bad)


# COMPleib (tests/data/compleib, README there): a tiny private loader and an independent
# closed loop + norm (tests/_hinf_reference.py), so nothing here trusts casbeam's lft/hinfnorm

_COMPLEIB = __import__("pathlib").Path(__file__).resolve().parent / "data" / "compleib"


def _compleib(name):
    import scipy.io as sio
    d = sio.loadmat(_COMPLEIB / f"{name}.mat")
    nx, nw, nu, nz, ny = (int(np.squeeze(d[k])) for k in ("nx", "nw", "nu", "nz", "ny"))

    def get(key, r, c):
        M = np.asarray(d.get(key, np.zeros((r, c))), float)
        return np.zeros((r, c)) if M.size == 0 else M.reshape(r, c)

    A, B1, B2 = get("A", nx, nx), get("B1", nx, nw), get("B", nx, nu)
    C1, C2 = get("C1", nz, nx), get("C", ny, nx)
    D = np.block([[get("D11", nz, nw), get("D12", nz, nu)], [get("D21", ny, nw), np.zeros((ny, nu))]])
    return (A, np.hstack([B1, B2]), np.vstack([C1, C2]), D), ny, nu


def _independent_closed_loop(P, K, ny, nu):
    """F_l(P, K) for D22 = 0 written out: u = Ck xk + Dk y, y = C2 x + D21 w."""
    A, B, C, D = P
    m1, p1 = B.shape[1] - nu, C.shape[0] - ny
    B1, B2, C1, C2 = B[:, :m1], B[:, m1:], C[:p1], C[p1:]
    D11, D12, D21 = D[:p1, :m1], D[:p1, m1:], D[p1:, :m1]
    Ak, Bk, Ck, Dk = K.A, K.B, K.C, K.D
    Acl = np.block([[A + B2 @ Dk @ C2, B2 @ Ck], [Bk @ C2, Ak]])
    Bcl = np.vstack([B1 + B2 @ Dk @ D21, Bk @ D21])
    Ccl = np.hstack([C1 + D12 @ Dk @ C2, D12 @ Ck])
    return Acl, Bcl, Ccl, D11 + D12 @ Dk @ D21


# name: (why it is in the subset, an upper bound the design must reach).  The bounds are
# the best verified loops the issue reports for other methods (NN11: regularised Riccati
# 0.0195; AC5: 657; AC1: 9.5e-7) or, where it reports none, this design's own verified value
# (measured 2026-12-15, all methods) times 1 + 1e-3, so a regression by more than the
# issue's 1e-3 fails.
_SINGULAR = {
    "AC1": ("integrator unseen by z: state regularisation", 9.5e-7),
    "AC5": ("D21 = 0, closed loop cond ~1e21", 657.0 * (1 + 1e-3)),
    "NN11": ("rank-deficient D12", 0.0195),
    "HE2": ("D21 = 0", 2.41815 * (1 + 1e-3)),
    "TF2": ("imaginary-axis zero of [A, B1; C2, D21]: state regularisation", 5200.0 * (1 + 1e-3)),
    "ROC2": ("both D12, D21 singular, axis modes", 0.0410357 * (1 + 1e-3)),
    # its closed loops have Hamiltonians with ||H|| ~ 1e8 whose eigenvalues are off by 1e-3:
    # before the sweep guard, hinfnorm (and slycot) claimed 0.0001651, 1.2 % below the truth
    "IH": ("ill-conditioned closed loop: the norm's sweep guard", 0.000167069 * (1 + 1e-3)),
}


@pytest.mark.parametrize("name", sorted(_SINGULAR))
def test_compleib_singular_regularized(name):
    from _hinf_reference import Reference
    P, ny, nu = _compleib(name)
    with pytest.raises(AssumptionError, match="singular"):
        hinfsyn(P, ny, nu)
    r = hinfsyn(P, ny, nu, regularize="auto")
    A, B, C, D = _independent_closed_loop(P, r.controller, ny, nu)
    assert np.max(np.linalg.eigvals(A).real) < 0.0          # stabilising on the original plant
    ref, _ = Reference(A, B, C, D).norm()
    # the claim is the closed loop's norm (the 1e-4 target; measured <= 6e-6, the
    # worst being AC5, whose closed loop is so ill-conditioned that two double-precision
    # evaluations of the gain differ by that much)
    assert r.gamma == pytest.approx(ref, rel=1e-4), _SINGULAR[name][0]
    assert r.gamma <= _SINGULAR[name][1], _SINGULAR[name][0]


def test_compleib_regular_and_scaled():
    from _hinf_reference import Reference
    P, ny, nu = _compleib("AC4")                 # regular: D12, D21 full rank
    r = hinfsyn(P, ny, nu)
    T = np.diag(10.0 ** np.array([-6.0, 3.0, 6.0, -2.0]))
    Ti = np.linalg.inv(T)
    Ps = (Ti @ P[0] @ T, Ti @ P[1], P[2] @ T, P[3])
    rs = hinfsyn(Ps, ny, nu)
    assert rs.gamma == pytest.approx(r.gamma, rel=1e-5)     # gamma_tol 1e-6 + back-off
    ref, _ = Reference(*_independent_closed_loop(Ps, rs.controller, ny, nu)).norm()
    assert rs.gamma == pytest.approx(ref, rel=1e-6)         # measured 3e-9


def test_result_repr_and_pickle():
    import pickle
    ex = scalar_output_feedback(0.0)
    r = hinfsyn(ex.plant, 1, 1)
    text = repr(r)
    assert text.startswith("HinfResult(method=riccati, gamma=1.414") and "\n" not in text
    assert "<table>" in r._repr_html_()
    back = pickle.loads(pickle.dumps(r))
    assert back.gamma == r.gamma and back.diagnostics == r.diagnostics
    np.testing.assert_array_equal(back.controller.A, r.controller.A)


def _mp_gain(A, B, C, D, w, digits=40):
    """sigma_max(G(j w)) in 40-digit arithmetic (mpmath LU and Hermitian eigenvalues)."""
    mp = pytest.importorskip("mpmath")
    with mp.workdps(digits):
        n = A.shape[0]
        M = mp.matrix([[(1j * w if i == j else 0) - float(A[i, j]) for j in range(n)]
                       for i in range(n)])
        X = mp.matrix(n, B.shape[1])
        for j in range(B.shape[1]):
            col = mp.lu_solve(M, mp.matrix([float(x) for x in B[:, j]]))
            for i in range(n):
                X[i, j] = col[i]
        G = mp.matrix(C.tolist()) * X + mp.matrix(D.tolist())
        ev = mp.eighe(G.H * G, eigvals_only=True)
        return float(mp.sqrt(max(mp.re(e) for e in ev)))


def test_compleib_ac5_claim_against_40_digit_gain():
    # AC5's regularised closed loop has cond(A) ~ 1e21: double-precision gains are only good
    # to ~1e-6 here (casbeam and the reference both overestimate by 7e-7 and 8e-7 against
    # 40 digits, measured), so the claim is checked against mpmath at the reported peak
    P, ny, nu = _compleib("AC5")
    r = hinfsyn(P, ny, nu, regularize="auto")
    A, B, C, D = _independent_closed_loop(P, r.controller, ny, nu)
    _, wpk = hinfnorm(LTISystem(A, B, C, D))
    exact = _mp_gain(A, B, C, D, wpk)
    # the claim is the double-precision gain at that peak: equal to the exact one within the
    # double-precision error (1e-5 covers the measured 7e-7 with margin; the issue asks 1e-4)
    assert r.gamma == pytest.approx(exact, rel=1e-5)


def test_regularize_auto_repairs_an_imaginary_axis_zero():
    # the plant of test_imaginary_axis_conditions (z2 = [1, -1] x + u, z1 = 0: a zero at s = 0
    # of the control-to-performance channel) is regular but violates the axis condition;
    # "auto" regularises and verifies on the original plant
    A = -np.eye(2)
    B1 = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    C1 = np.array([[0.0, 0.0], [1.0, -1.0]])
    P = _plant(A, B1, [[0.0], [1.0]], C1, [[1.0, 0.0]], np.zeros((2, 3)), [[0.0], [1.0]],
               [[0.0, 0.0, 1.0]])
    with pytest.raises(AssumptionError, match="imaginary-axis"):
        hinfsyn(P, 1, 1)
    r = hinfsyn(P, 1, 1, regularize="auto")
    check_certificate(r, P, 1, 1)
    # (z += eps u already restores the rank here: the zero came from D12 = [0; 1] leaving u
    # weighted only through z2, which cancels the x-term at s = 0)
    assert r.diagnostics["regularize"] > 0.0
    # K = 0 is stabilising (A = -I) with norm ||[0, 0; 1, -1] (sI + I)^-1 B1|| = sqrt(2) at
    # w = 0; the optimum cannot be worse than that
    assert r.gamma <= np.sqrt(2) * (1 + 1e-6)


def _hidden_unstable_plant(seed, which):
    """A plant whose unstable mode s = 0.5 has a zero input row (``which="B2"``) or a zero
    output column (``"C2"``) in modal coordinates, hidden by a random similarity and a
    10^+-4 diagonal state scaling (the transfer function and the PBH verdict are unchanged)."""
    rng = np.random.default_rng(seed)
    n = 5
    A = np.diag([0.5, -1.0, -2.0, -3.0, -4.0]) + np.triu(rng.standard_normal((n, n)), 1)
    B1, B2 = rng.standard_normal((n, 2)), rng.standard_normal((n, 1))
    C1, C2 = rng.standard_normal((2, n)), rng.standard_normal((1, n))
    if which == "B2":
        # e0' is then a left eigenvector of A (eigenvalue 0.5) with e0' B2 = 0
        A[0, 1:] = 0.0
        B2[0] = 0.0
    else:
        C2[0, 0] = 0.0                    # e0 is a right eigenvector (A upper triangular)
    T = rng.standard_normal((n, n)) @ np.diag(10 ** rng.uniform(-4, 4, n))
    Ti = np.linalg.inv(T)
    D = np.block([[np.zeros((2, 2)), np.array([[0.0], [1.0]])],
                  [np.array([[0.0, 1.0]]), np.zeros((1, 1))]])
    return LTISystem(Ti @ A @ T, Ti @ np.hstack([B1, B2]), np.vstack([C1, C2]) @ T, D)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pbh_same_verdict_on_both_paths_scaled(seed):
    """One PBH test (casbeam.hinf._common.pbh_check) for both methods: a truly
    non-stabilisable / non-detectable mode behind a 1e+-4 scaling raises on both, and the
    COMPleib plants the old Riccati test called non-stabilisable (NN10) or non-detectable
    (ROC2) pass it (the LMI path returns stable closed loops on both)."""
    pytest.importorskip("cvxpy")
    for which, what in (("B2", "not stabilisable"), ("C2", "not detectable")):
        P = _hidden_unstable_plant(seed, which)
        for method, kw in (("riccati", {}), ("riccati", {"regularize": "auto"}), ("lmi", {})):
            with pytest.raises(AssumptionError, match=rf"{what}: mode s = 0\.5\b"):
                hinfsyn(P, 1, 1, method=method, **kw)


@pytest.mark.parametrize("name", ["NN10", "ROC2"])
def test_pbh_no_false_positive_on_compleib(name):
    from casbeam.hinf._common import as_partitioned, pbh_check
    P, ny, nu = _compleib(name)
    pbh_check(as_partitioned(P, ny, nu)[1])          # raises AssumptionError on a failure
    r = hinfsyn(P, ny, nu, method="riccati", regularize="auto")
    A, B, C, D = _independent_closed_loop(P, r.controller, ny, nu)
    assert np.max(np.linalg.eigvals(A).real) < 0.0   # a stabilising controller exists


# regularize="auto" against the LMI on singular COMPleib plants (issue 21).  The LMI values are
# the independently verified norms of hinfsyn_lmi's loops stored in
# tests/data/compleib_reference.json ("methods": "lmi"; own LFT and grid + Hamiltonian norm
# in tests/_compleib.py), so the test does not depend on the LMI code of the day.  Measured
# 2026-12-23 (auto / LMI - 1): BDT1 +3.0e-7, HF2D_IS7 +4.5e-8, NN8 +6.0e-8, WEC2 +2.9e-8,
# and lower than the LMI: NN3 -1.0e-2, ROC9 -1.4e-3.  AC18 was +1.95e-3 with one eps for all
# channels (rows of C2 7e-3 and 1e3: below eps ~ 2e-3 its Riccati tests are unreliable, the
# bisection ends below the singular optimum and the central controllers need large
# back-offs); with eps per channel +3.8e-4 (slow test below).  Known gap (not tested): AC1,
# whose infimum is 0 (3.3e-7 vs the LMI's 2.6e-10, both ~0 against the plant's unit scale).
_AUTO_VS_LMI = {
    "BDT1": "nw < ny and nz < nu (dimensions)",
    "HF2D_IS7": "D21 = 0",
    "NN3": "rank-deficient D12; loop verified in long double",
    "NN8": "D21 = 0; loop verified in long double",
    # was +1.7e-2: the search kept eps = 5.9e-9, whose loop (|K| ~ 1.5e16) is 6.214 exactly
    # (60-digit mpmath, from P's and K's realisations) but 6.39 formed in double; auto now
    # ranks such loops by their double-precision norm too (measured -1.2e-5)
    "NN12": "D21 = 0; loop reproducible in double",
    "ROC9": "dimensions",
    "WEC2": "D21 = 0",
}
#: claim vs independent double-precision norm where the loop itself is not reproducible to
#: 1e-6 in double: NN12's controller has |K| ~ 3e12, so any double-formed loop is off by up to
#: ~|K| u ~ 1e-4 relative (three double references: 6.2831684, 6.2832005, 6.2832649; the
#: claim 6.2831681 equals a 60-digit mpmath evaluation from P's and K's realisations)
_CLAIM_RTOL = {"NN12": 1e-4}
#: designs of regularize="auto" per family of eps (common, per channel): at most the 12
#: decades and the golden-section search's 6 (its two interior points, then one per step)
_AUTO_MAX_DESIGNS = 12 + 6


@pytest.mark.parametrize("name", sorted(_AUTO_VS_LMI) + [
    pytest.param("AC18", marks=pytest.mark.slow)])
def test_regularize_auto_reaches_the_lmi_loop(name):
    from _compleib import reference
    from _hinf_reference import Reference

    from casbeam.hinf import hinfsyn_riccati
    P, ny, nu = _compleib(name)
    lmi = reference()[name]["methods"]["lmi"]
    r = hinfsyn_riccati(P, ny, nu, regularize="auto")
    A, B, C, D = _independent_closed_loop(P, r.controller, ny, nu)
    why = _AUTO_VS_LMI.get(name, "D21 = 0, channels 5 decades apart (eps per channel)")
    assert np.max(np.linalg.eigvals(A).real) < 0.0, why
    ref, _ = Reference(A, B, C, D).norm()
    # the result's gamma is its loop's verified norm, not the regularised design's level
    # (which bounds it up to the verification's evaluation tolerance NORM_RTOL)
    from casbeam.hinf._common import NORM_RTOL
    assert r.gamma == r.closed_loop_norm
    assert r.gamma <= r.diagnostics["gamma_regularized"] * (1.0 + NORM_RTOL)
    # ... and agrees with the independent double-precision norm: the 1e-6 on claims
    # (measured <= 3.6e-7, NN3, where the reference itself is the less accurate one: its
    # loop has |K| ~ 1e6 and casbeam evaluates it in long double)
    assert r.gamma == pytest.approx(ref, rel=_CLAIM_RTOL.get(name, 1e-6)), why
    # the target: within 1e-3 of the LMI's verified loop where that one is lower
    assert ref <= lmi * (1.0 + 1e-3), why
    nfam = r.diagnostics["regularize_families"]
    assert len(r.diagnostics["regularize_ladder"]) <= _AUTO_MAX_DESIGNS * nfam
    if name == "AC18":          # the per-channel family is the one that reaches it
        assert nfam == 2 and r.diagnostics["regularize_channels"] is not None
