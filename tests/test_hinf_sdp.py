"""Clarabel on the directly assembled cone program (casbeam.hinf._sdp) against CVXPY and
against analytic H-infinity optima.

Tolerances: both routes stop at Clarabel's default 1e-8 relative gap / feasibility; two such
solutions of the same well-posed SDP agree to ~1e-8 relative times the problem's condition
(here <= 1e2: random data of unit size), so 1e-6 is asserted.  Analytic optima that are
attained (finite R, S) are asserted to 1e-6; infima approached as R or S diverge (bounded by
the 1e8 trace cap) to 1e-5.
"""

import numpy as np
import pytest
from hinf_examples import modal_chain_plant, random_plant, scalar_output_feedback

from casbeam.hinf import hinfsyn, lmi
from casbeam.hinf._common import as_partitioned
from casbeam.hinf._sdp import (LMIProgram, add_coupling, add_projected, decoupled_bound,
                               min_gamma, settings, smat, svec)

cp = pytest.importorskip("cvxpy")
_ST = settings(None, lmi._direct_method())


def test_svec_is_clarabels_triangle_isometry():
    rng = np.random.default_rng(0)
    X, Y = (0.5 * (M + M.T) for M in rng.standard_normal((2, 4, 4)))
    # upper triangle column by column, sqrt(2) off the diagonal (Clarabel's PSDTriangleConeT)
    Z = np.arange(1.0, 10.0).reshape(3, 3)
    Z = Z + Z.T
    r2 = np.sqrt(2)
    assert svec(Z) == pytest.approx([Z[0, 0], r2 * Z[0, 1], Z[1, 1], r2 * Z[0, 2], r2 * Z[1, 2],
                                     Z[2, 2]], rel=1e-15)
    # the inner products agree (the scaling that makes the cone self-dual in svec space)
    assert svec(X) @ svec(Y) == pytest.approx(np.trace(X @ Y), rel=1e-13)
    # (sqrt(2) * x / sqrt(2): one rounding at most)
    assert np.allclose(smat(svec(X), 4), X, rtol=4e-16, atol=0)


def _random_lmi(seed):
    """min t s.t. C0 + He(L1 X R1) + He(L2 Y R2) <= t I, X >= 0, trace X <= 3, ||Y|| <= 1."""
    rng = np.random.default_rng(seed)
    m, n, (r, c) = 5, 3, (2, 3)
    C0 = rng.standard_normal((m, m))
    C0 = C0 + C0.T
    L1, R1 = rng.standard_normal((m, n)), rng.standard_normal((n, m))
    L2, R2 = rng.standard_normal((m, r)), rng.standard_normal((c, m))
    return C0, L1, R1, L2, R2, m, n, r, c


@pytest.mark.parametrize("seed", range(5))
def test_random_lmis_direct_equals_cvxpy(seed):
    C0, L1, R1, L2, R2, m, n, r, c = _random_lmi(seed)
    p = LMIProgram()
    X, Y, t = p.sym(n), p.full(r, c), p.scalar()
    p.psd(m, const=C0, he=[(X, L1, R1), (Y, L2, R2)], scalars=[(t, -np.eye(m))], negative=True)
    p.psd(n, blocks=[(X, 0)])
    # [[I, Y], [Y', I]] >= 0 as He([I; 0] Y [0 I]) + I
    p.psd(r + c, const=np.eye(r + c), he=[(Y, np.eye(r + c)[:, :r], np.eye(r + c)[r:])])
    p.trace_le(X, 3.0)
    p.objective(t, 1.0)
    sol = p.solve(_ST)
    assert sol.status == "Solved"

    Xc, Yc, tc = cp.Variable((n, n), symmetric=True), cp.Variable((r, c)), cp.Variable()
    F = C0 + L1 @ Xc @ R1 + (L1 @ Xc @ R1).T + L2 @ Yc @ R2 + (L2 @ Yc @ R2).T
    cons = [0.5 * (F + F.T) << tc * np.eye(m), Xc >> 0, cp.trace(Xc) <= 3.0,
            cp.bmat([[np.eye(r), Yc], [Yc.T, np.eye(c)]]) >> 0]
    cp.Problem(cp.Minimize(tc), cons).solve(solver="CLARABEL")
    assert sol.value(t) == pytest.approx(tc.value, rel=1e-6, abs=1e-8)
    # and the direct solution is feasible for the CVXPY constraints (to Clarabel's 1e-8)
    Xv, Yv = sol.value(X), sol.value(Y)
    Fv = C0 + L1 @ Xv @ R1 + (L1 @ Xv @ R1).T + L2 @ Yv @ R2 + (L2 @ Yv @ R2).T
    assert np.linalg.eigvalsh(Fv).max() <= sol.value(t) + 1e-6
    assert np.linalg.norm(Yv, 2) <= 1 + 1e-6 and np.trace(Xv) <= 3 + 1e-6


@pytest.mark.filterwarnings("ignore::casbeam.errors.InaccurateSolutionWarning")
@pytest.mark.parametrize("seed", range(6))
def test_stage1_direct_vs_cvxpy_formulation(seed):
    """The Gahinet-Apkarian SDP of casbeam.hinf.lmi, both assemblies, judged by the Riccati
    optimum (an independent method, bracket [gamma_lower, gamma] 1e-6 wide).

    This SDP is ill-conditioned near its optimum (the coupling turns singular there): both
    routes stop 3e-9 .. 2e-4 above the Riccati optimum on these plants (measured: seed 2, both
    'optimal_inaccurate', 1.7e-4 direct and 2.1e-4 via CVXPY), so the 1e-6 agreement of the
    well-conditioned LMIs above is not to be had; the direct assembly must be no less accurate
    than CVXPY's (2x, plus 1e-5 for the spread between two stops of the same IPM).
    """
    P = random_plant(seed)
    _, pl0 = as_partitioned(P, 1, 1)
    pl, _su, _sy, c = lmi._scaled(pl0, 1.0)
    g_d, R, S, _ = min_gamma(pl, lmi._CAP, {}, _ST)
    g_c, *_ = _cvxpy_stage1(pl)
    ric = hinfsyn(P, 1, 1, method="riccati")
    lo, up = ric.diagnostics["gamma_lower"], ric.gamma
    err_d, err_c = (abs(g * c - up) / up for g in (g_d, g_c))
    assert err_d <= 2 * err_c + 1e-5
    assert g_d * c >= lo * (1 - 1e-6)            # a primal point: never below the optimum
    assert err_d <= 3e-4                         # both routes' worst here: 2.1e-4
    # the direct point satisfies the coupling to the solver's feasibility tolerance (1e-8,
    # relative to the size of the iterate: here |R| ~ 3e3)
    n = R.shape[0]
    cpl = np.block([[R, np.eye(n)], [np.eye(n), S]])
    assert np.linalg.eigvalsh(cpl).min() >= -1e-8 * np.linalg.norm(cpl, 2)


def _cvxpy_stage1(pl):
    old = lmi._DIRECT_CLARABEL
    lmi._DIRECT_CLARABEL = False
    try:
        return lmi._min_gamma(None, pl, "CLARABEL", {}, {}, lmi._CAP)
    finally:
        lmi._DIRECT_CLARABEL = old


@pytest.mark.parametrize("a", [-1.0, 0.0, 1.0])
def test_textbook_scalar_optimum_and_its_decoupled_bound(a):
    """x' = a x + w1 + u, z = [x; u], y = x + w2: gamma_opt = a + sqrt(a^2 + 2) (DGKF, see
    hinf_examples); each projected LMI alone is the full-information (resp. output-estimation)
    problem, whose optimum is 1 / sqrt(1 + a^2) for a < 0 (attained: X = (a + sqrt(a^2 + q)) / q
    with q = 1 - g^-2 exists and stabilises down to q = -a^2) and 1 for a >= 0 (an infimum:
    below g = 1 the stabilising X is negative)."""
    ex = scalar_output_feedback(a)
    _, pl0 = as_partitioned(ex.plant, 1, 1)
    pl, _su, _sy, c = lmi._scaled(pl0, 1.0)
    g, _R, _S, _ = min_gamma(pl, lmi._CAP, {}, _ST)
    assert g * c == pytest.approx(ex.gamma_opt, rel=1e-6)
    lb = decoupled_bound(pl, lmi._CAP, {}, _ST) * c
    want = 1.0 / np.sqrt(1.0 + a * a) if a < 0 else 1.0
    assert lb == pytest.approx(want, rel=1e-6 if a < 0 else 1e-5)
    assert lb < ex.gamma_opt           # here the coupling binds: no certificate from the bound


def test_decoupled_bound_never_exceeds_the_coupled_optimum():
    for seed in range(4):
        _, pl0 = as_partitioned(random_plant(seed, n=5), 1, 1)
        pl, _su, _sy, _c = lmi._scaled(pl0, 1.0)
        g, *_ = min_gamma(pl, lmi._CAP, {}, _ST)
        # a relaxation: <= up to both solves' 1e-8 tolerances
        assert decoupled_bound(pl, lmi._CAP, {}, _ST) <= g * (1 + 1e-6)


def test_flexible_plant_certified_by_the_bound_with_one_design(monkeypatch):
    """n = 14 lightly damped chain: the coupling is inactive, the decoupled SDP bound and one
    Riccati design meet within 1e-4, and that design is the result (no coupled SDP)."""
    P = modal_chain_plant(6, seed=2)
    assert P.nstates >= lmi._FAST_MIN_ORDER
    calls = []
    real = lmi._sdp.min_gamma
    monkeypatch.setattr(lmi._sdp, "min_gamma", lambda *a, **k: calls.append(1) or real(*a, **k))
    r = hinfsyn(P, 1, 1, method="lmi")
    assert r.diagnostics["reconstruction"].startswith("Riccati, certified")
    assert not calls                                      # the coupled SDP was not needed
    lb = r.diagnostics["gamma_opt"]
    # the certificate: the verified loop is within 1e-4 of the SDP lower bound (its solver
    # tolerance 1e-8 may put the bound a little above the loop)
    assert lb * (1 - 1e-6) <= r.gamma <= lb * (1 + 1e-4)
    ric = hinfsyn(P, 1, 1, method="riccati")
    assert r.gamma >= ric.diagnostics["gamma_lower"] * (1 - 1e-6)
    # the coupled SDP (CVXPY route, the previous pipeline) finds the same optimum to 1e-4
    monkeypatch.setattr(lmi, "_DIRECT_CLARABEL", False)
    old = hinfsyn(P, 1, 1, method="lmi")
    assert old.gamma == pytest.approx(r.gamma, rel=1e-4)


def test_bad_settings_and_bounds_are_named():
    p = LMIProgram()
    X = p.sym(2)
    with pytest.raises(ValueError, match="bound"):
        p.trace_le(X, -1.0)
    add_coupling(p, X, p.sym(2))
    with pytest.raises(ValueError, match="no_such_setting"):
        p.solve({"no_such_setting": 1})
    # through the public entry point: named, not swallowed by the solver-failure ladder
    with pytest.raises(ValueError, match="max_iters"):
        hinfsyn(scalar_output_feedback(0.0).plant, 1, 1, method="lmi",
                solver_options={"max_iters": 10})


def test_projected_lmis_hold_at_the_stage1_point():
    """The direct stage-1 point makes each projected LMI negative semidefinite (the same
    matrices rebuilt with NumPy from the plant, not from the assembly)."""
    _, pl0 = as_partitioned(random_plant(1), 1, 1)
    pl, _su, _sy, _c = lmi._scaled(pl0, 1.0)
    g, R, S, _ = min_gamma(pl, lmi._CAP, {}, _ST)
    n, m1, _m2, p1, _p2 = pl.dims
    A, B1, C1, D11 = pl.A, pl.B1, pl.C1, pl.D11
    NR = lmi._null(np.hstack([pl.B2.T, pl.D12.T]))
    TR = np.block([[NR, np.zeros((n + p1, m1))], [np.zeros((m1, NR.shape[1])), np.eye(m1)]])
    MR = np.block([[A @ R + R @ A.T, R @ C1.T, B1], [C1 @ R, -g * np.eye(p1), D11],
                   [B1.T, D11.T, -g * np.eye(m1)]])
    scale = np.linalg.norm(MR, 2)
    assert np.linalg.eigvalsh(TR.T @ MR @ TR).max() <= 1e-6 * scale
    p = LMIProgram()
    Rv = p.sym(n)
    add_projected(p, pl, Rv, None, g)        # the assembly's own constant at this level
    q, Am, b, _cones = p.assemble()
    resid = b - Am @ svec(R)                  # = -svec(LMI_R(R)) >= 0 in the cone
    assert np.linalg.eigvalsh(smat(resid, TR.shape[1])).min() >= -1e-6 * scale


@pytest.mark.filterwarnings("ignore::casbeam.errors.InaccurateSolutionWarning")
@pytest.mark.parametrize("make", [lambda: random_plant(2, n=10), lambda: modal_chain_plant(5)])
def test_regular_plants_within_1e4_of_riccati_with_one_verification(make, monkeypatch):
    """Regular plants where the coupling binds (no certificate from the decoupled bound): the
    coupled SDP runs, its optimum may sit above the Riccati one (ill-conditioned near it), and
    the uncertified Riccati loop competes; the result is within 1e-4 of the Riccati optimum
    (bracket [gamma_lower, gamma], 1e-6 wide), and one loop is verified, not twelve."""
    P = make()
    from casbeam.hinf import _common, riccati
    count = []
    real = _common.verify
    for mod in (lmi, riccati):
        monkeypatch.setattr(mod, "verify", lambda *a, **k: count.append(1) or real(*a, **k))
    r = hinfsyn(P, 1, 1, method="lmi")
    n_verified = len(count)
    ric = hinfsyn(P, 1, 1, method="riccati")
    assert ric.diagnostics["gamma_lower"] * (1 - 1e-6) <= r.gamma <= ric.gamma * (1 + 1e-4)
    assert n_verified == 1


@pytest.mark.filterwarnings("ignore::casbeam.errors.InaccurateSolutionWarning")
@pytest.mark.parametrize("name,side", [("AGS", "R"), ("AC5", "R"), ("HE2", "R"),
                                       ("HF2D18", "R")])
def test_regular_side_bound_equals_the_decoupled_sdp_bound(name, side):
    """The Hamiltonian bisection of casbeam.hinf._lmi_bounds is the optimum of the regular
    side's projected LMI (the full-information problem): it matches the decoupled SDP bound
    on singular COMPleib plants (observed 2e-9 .. 1.2e-8 relative; 1e-6 asserted, the
    module's 1e-6 for two solutions of a well-posed SDP of unit-size data)."""
    from _compleib import load

    from casbeam.hinf._lmi_bounds import regular_side_bound
    P, nmeas, ncon = load(name)
    _, pl0 = as_partitioned(P, nmeas, ncon)
    pl, _su, _sy, _c = lmi._scaled(pl0, 1.0)
    sdp = decoupled_bound(pl, lmi._CAP, {}, _ST, sides=side)
    assert regular_side_bound(pl, side) == pytest.approx(sdp, rel=1e-6)


def test_regular_side_bound_of_the_s_side_is_the_dual_r_side():
    """The S-LMI of a plant is the R-LMI of its dual (A', C', B', D'): on random regular
    plants the S-side bisection equals the S-side SDP bound (seeds whose SDP ends 'Solved':
    observed <= 2.1e-8 relative, 1e-6 asserted as above; where Clarabel ends 'AlmostSolved'
    its optimum is up to 1.3e-6 above the bisection's, the SDP's stopping point being
    slightly interior) and is the dual's R-side bisection (the same arithmetic: exact)."""
    from casbeam.hinf._common import Plant
    from casbeam.hinf._lmi_bounds import regular_side_bound
    for seed in (0, 1, 4):
        _, pl0 = as_partitioned(random_plant(seed, n=5), 1, 1)
        pl, _su, _sy, _c = lmi._scaled(pl0, 1.0)
        dual = Plant(pl.A.T, pl.C1.T, pl.C2.T, pl.B1.T, pl.B2.T, pl.D11.T, pl.D21.T, pl.D12.T,
                     pl.D22.T)
        sdp = decoupled_bound(pl, lmi._CAP, {}, _ST, sides="S")
        assert regular_side_bound(pl, "S") == pytest.approx(sdp, rel=1e-6)
        assert regular_side_bound(pl, "S") == regular_side_bound(dual, "R")


def test_frequency_scaling_keeps_the_closed_loop_norm():
    """A controller of the frequency-scaled plant, mapped back, gives the same closed-loop
    norm on the original plant (the map is exact; 1e-8: two norm computations)."""
    from casbeam.hinf import hinfnorm
    from casbeam.hinf._lmi_bounds import freq_scaled, freq_unscaled
    from casbeam.lti import lft
    P = random_plant(0, n=6)
    _, pl = as_partitioned(P, 1, 1)
    ps = freq_scaled(pl, 256.0).to_lti()
    r = hinfsyn(ps, 1, 1, method="riccati")
    K = freq_unscaled(r.controller, 256.0)
    assert hinfnorm(lft(P, K, 1, 1))[0] == pytest.approx(r.closed_loop_norm, rel=1e-8)
