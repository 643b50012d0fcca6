"""Physics checks of the elastica solvers (casbeam.elastica)."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.special import ellipe, ellipeinc, ellipk, ellipkinc

from casbeam.elastica import PARAMETERS
from casbeam import (AccuracyWarning, Cable, ConvergenceError, TaperedBeam, paper, solve_elastica,
                     solve_elastica_sweep)

from _elastica_inputs import with_parameter

UNIFORM = TaperedBeam(1.0, 0.01, 0.01, 1.0e9, 1000.0)
EI_U = float(UNIFORM.EI(0.0))


def bisshopp_drucker(alpha):
    """Tip angle, tip x / L and tip deflection / L of a cantilever under a vertical tip load.

    Bisshopp & Drucker (1945): sqrt(alpha) = K(k) - F(phi1, k), k^2 = (1 + sin th0)/2,
    sin phi1 = 1/(sqrt(2) k); x/L = sqrt(2 sin th0 / alpha);
    delta/L = 1 - 2/sqrt(alpha) (E(k) - E(phi1, k)).  alpha = P L^2 / EI.
    """
    def k_phi(th0):
        k = math.sqrt((1 + math.sin(th0)) / 2)
        return k, math.asin(1 / (math.sqrt(2) * k))

    def f(th0):
        k, phi1 = k_phi(th0)
        return ellipk(k * k) - ellipkinc(phi1, k * k) - math.sqrt(alpha)

    th0 = brentq(f, 1e-12, math.pi / 2 - 1e-12, xtol=1e-15)
    k, phi1 = k_phi(th0)
    x = math.sqrt(2 * math.sin(th0) / alpha)
    d = 1 - 2 / math.sqrt(alpha) * (ellipe(k * k) - ellipeinc(phi1, k * k))
    return th0, x, d


def test_bisshopp_drucker_reference_matches_mattiasson_table():
    # Mattiasson (1981), Table 1, PL^2/EI = 1: v/L = 0.30172, u/L = 0.05643, theta = 0.46135
    th0, x, d = bisshopp_drucker(1.0)
    assert abs(d - 0.30172) < 1e-5 and abs((1 - x) - 0.05643) < 1e-5
    assert abs(th0 - 0.46135) < 1e-5


@pytest.mark.parametrize("alpha", [0.2, 1.0, 2.0, 5.0, 10.0])
def test_tip_load_matches_elliptic_integral_solution(alpha):
    th0, x, d = bisshopp_drucker(alpha)
    sol = solve_elastica(UNIFORM, tip_force=(0.0, -alpha * EI_U), gravity=0.0)
    # 1e-5 relative is the requirement; the default mesh reaches ~1e-10
    assert sol.tip[0] == pytest.approx(x, rel=1e-5)
    assert -sol.tip[1] == pytest.approx(d, rel=1e-5)
    assert -sol.tip_angle == pytest.approx(th0, rel=1e-5)


@pytest.mark.parametrize("kappa_L", [0.5, 2.0, 5.0])
def test_pure_tip_moment_gives_circular_arc(kappa_L):
    M = kappa_L * EI_U  # curvature M/EI = kappa_L / L with L = 1
    R = 1.0 / kappa_L
    sol = solve_elastica(UNIFORM, tip_moment=M, gravity=0.0)
    # tip (a mesh point, where Gauss collocation is superconvergent) to 1e-9 on the default mesh
    assert sol.tip == pytest.approx([R * np.sin(1 / R), R * (1 - np.cos(1 / R))], abs=1e-9)
    # between mesh points the degree-5 polynomials are O(h^6): 16 intervals for 1e-9
    sol = solve_elastica(UNIFORM, tip_moment=M, gravity=0.0, n_intervals=16)
    s = np.linspace(0, 1, 17)
    st = sol.evaluate(s)
    np.testing.assert_allclose(st.x, R * np.sin(s / R), atol=1e-9)
    np.testing.assert_allclose(st.y, R * (1 - np.cos(s / R)), atol=1e-9)
    np.testing.assert_allclose(st.moment, M, rtol=1e-12)


def test_stepped_profile_tip_moment_gives_two_arcs():
    # two uniform segments: curvature M/EI jumps at the step; exact piecewise arcs
    L, s1 = 1.0, 0.4
    beam = TaperedBeam.from_profile(L, ([0, s1, s1, L], [0.012, 0.012, 0.008, 0.008]), 1e9, 1000.0)
    M = 2.0
    k1, k2 = M / float(beam.EI(0.1)), M / float(beam.EI(0.9))
    sol = solve_elastica(beam, tip_moment=M, gravity=0.0)
    psi1 = k1 * s1
    x1, y1 = math.sin(psi1) / k1, (1 - math.cos(psi1)) / k1
    psiL = psi1 + k2 * (L - s1)
    xL = x1 + (math.sin(psiL) - math.sin(psi1)) / k2
    yL = y1 - (math.cos(psiL) - math.cos(psi1)) / k2
    # same 1e-9 as the single arc: the mesh is aligned with the step
    assert sol.tip == pytest.approx([xL, yL], abs=1e-9)


def test_small_load_limit_matches_linear_euler_bernoulli_on_tapered_beam(table1_beam):
    beam = table1_beam
    L = beam.length

    def linear_tip(F):  # unit-load method, independent quadrature: w = int (L-s)^2 F / EI ds
        return -F * quad(lambda s: (L - s) ** 2 / float(beam.EI(s)), 0, L, epsabs=0, epsrel=1e-13)[0]

    rel = []
    for F in (1e-3, 5e-4):
        sol = solve_elastica(beam, tip_force=(0.0, -F), gravity=0.0)
        rel.append(abs(sol.tip[1] - linear_tip(F)) / abs(linear_tip(F)))
    # the geometric nonlinearity of the vertical deflection is odd in F: error ~ F^2
    assert rel[0] < 1e-3
    assert rel[0] / rel[1] == pytest.approx(4.0, rel=0.05)


def test_global_equilibrium_of_clamp_reactions(paper_statics):
    gx, gw = np.polynomial.legendre.leggauss(12)
    for cfg, sol in paper_statics.items():
        beam, g = sol.beam, sol.gravity
        P = sol.cable.tension
        f_cable = P * sol.cable_direction
        f_tip = f_cable + np.array([0.0, -sol.tip_mass * g])
        weight = beam.rho * g * beam.area_integral(beam.length)
        force_sum = sol.clamp_force + f_tip + np.array([0.0, -weight])
        scale = max(1.0, P, weight)
        assert np.max(np.abs(force_sum)) < 1e-10 * scale  # exact up to round-off
        # moments about the clamp: composite Gauss quadrature of x(s) rho g A(s)
        edges = np.linspace(0, beam.length, 65)
        wmom = 0.0
        for a, b in zip(edges[:-1], edges[1:]):
            s = 0.5 * (a + b) + 0.5 * (b - a) * gx
            st = sol.evaluate(s)
            wmom += 0.5 * (b - a) * np.sum(gw * st.x * beam.rho * g * beam.area(s))
        tip = sol.tip
        moment_sum = sol.clamp_moment + (tip[0] * f_tip[1] - tip[1] * f_tip[0]) - wmom
        assert abs(moment_sum) < 1e-10 * scale


def test_collocation_matches_shooting_and_solve_bvp_on_paper_configs(table1_beam):
    for cfg, P in ((1, 0.0), (2, 0.98), (3, 2.015), (4, 3.0), (5, 4.0), (6, 5.0)):
        kw = dict(cable=paper.cable(1, P), tip_mass=paper.TIP_MASS)
        col = solve_elastica(table1_beam, **kw)
        sh = solve_elastica(table1_beam, method="shooting", **kw)
        # issue requirement: tip within 1e-8 m; shooting uses rtol 1e-11
        assert np.max(np.abs(col.tip - sh.tip)) < 1e-8, cfg
    bvp = solve_elastica(table1_beam, method="solve_bvp", initial=col, **kw)
    assert np.max(np.abs(col.tip - bvp.tip)) < 1e-8


def test_default_mesh_accuracy_and_convergence_order(table1_beam):
    kw = dict(cable=paper.cable(6), tip_mass=paper.TIP_MASS)
    ref = solve_elastica(table1_beam, n_intervals=48, degree=6, **kw)
    sol = solve_elastica(table1_beam, **kw)
    assert np.max(np.abs(sol.tip - ref.tip)) < 1e-8  # issue: 1e-8 m with default settings
    assert sol.stats["n_unknowns"] <= 200
    # Gauss-Legendre collocation of degree d is superconvergent, O(h^(2d)), at mesh points
    # (fixed meshes: the adaptive default would refine the coarse ones to the tolerance)
    d = 3
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)   # coarse on purpose
        errs = [np.max(np.abs(solve_elastica(table1_beam, n_intervals=n, degree=d, grading=1.0,
                                             adaptive=False, **kw).tip - ref.tip))
                for n in (8, 16, 32)]
    slope = np.polyfit(np.log([8, 16, 32]), np.log(errs), 1)[0]
    assert -slope > 2 * d - 0.7


@pytest.mark.parametrize("param", PARAMETERS)
def test_sensitivity_matches_central_finite_differences(param, table1_beam):
    base = dict(cable=paper.cable(3), tip_mass=paper.TIP_MASS, tip_force=(0.05, -0.02),
                tip_moment=0.003, gravity=9.81)
    sol = solve_elastica(table1_beam, **base)
    val = sol.parameters[param]
    h = 1e-5 * max(abs(val), 1e-2 if param != "E" else 1.0)

    def tip_at(v):
        beam, kw = with_parameter(table1_beam, base, param, v)
        s = solve_elastica(beam, initial=sol, **kw)
        return np.concatenate([s.tip, [s.tip_angle], s.evaluate([0.5]).moment])

    fd = (tip_at(val + h) - tip_at(val - h)) / (2 * h)
    d = sol.sensitivity(param)
    ad = np.concatenate([d.tip, [d.tip_angle], d.evaluate([0.5]).moment])
    # central FD truncation ~h^2 ~ 1e-10 relative; round-off ~1e-15/h; 1e-6 is the bar
    np.testing.assert_allclose(ad, fd, rtol=1e-6, atol=1e-9 * np.max(np.abs(fd)))


def test_sensitivity_on_grid_equals_evaluate(paper_statics):
    sol = paper_statics[6]
    d = sol.sensitivity("tension")
    np.testing.assert_allclose(d.evaluate(sol.s).y, d.y, atol=1e-13)
    assert d.tip == pytest.approx([d.x[-1], d.y[-1]])


def test_cold_start_reaches_large_tension(table1_beam):
    # the paper's anchor: 20 N curls the rod past vertical (tip angle below -pi/2)
    sol = solve_elastica(table1_beam, cable=paper.cable(6, 20.0), tip_mass=paper.TIP_MASS)
    assert sol.tip_angle < -math.pi / 2
    ref = solve_elastica(table1_beam, cable=paper.cable(6, 20.0), tip_mass=paper.TIP_MASS,
                         method="shooting", initial=sol)
    assert np.max(np.abs(sol.tip - ref.tip)) < 1e-8
    # 50 N with a farther anchor
    far = solve_elastica(table1_beam, cable=Cable((0.3, -2.0), 50.0), tip_mass=paper.TIP_MASS)
    assert far.tip_angle < -math.pi / 2 and far.stats["residual"] < 1e-10
    # beyond ~26.5 N the paper's tip reaches its anchor: a clear error, not garbage
    with pytest.raises(ConvergenceError, match="anchor"):
        solve_elastica(table1_beam, cable=paper.cable(6, 30.0), tip_mass=paper.TIP_MASS)


def test_sweep_follows_branch_and_matches_cold_solves(table1_beam):
    P = np.linspace(0, 5, 21)
    sw = solve_elastica_sweep(table1_beam, P, cable=paper.cable(1), tip_mass=paper.TIP_MASS)
    assert sw.tip.shape == (21, 2) and np.all(sw.jacobian_sign == sw.jacobian_sign[0])
    assert "principal" in sw.branch
    cold = solve_elastica(table1_beam, cable=paper.cable(1, 5.0), tip_mass=paper.TIP_MASS)
    assert np.max(np.abs(sw.tip[-1] - cold.tip)) < 1e-10
    # the tip moves monotonically down as the tension grows
    assert np.all(np.diff(sw.tip[:, 1]) < 0)


def test_solvers_agree_on_kinsol_and_fast_newton(paper_statics, table1_beam):
    ref = paper_statics[6]
    for solver in ("fast_newton", "kinsol"):
        s = solve_elastica(table1_beam, cable=ref.cable, tip_mass=ref.tip_mass, solver=solver)
        assert np.max(np.abs(s.tip - ref.tip)) < 1e-10


def test_inputs_are_not_mutated_and_solution_records_them(table1_beam):
    cable = paper.cable(2)
    tf = [0.1, 0.0]
    sol = solve_elastica(table1_beam, cable=cable, tip_force=tf, tip_mass=0.01)
    assert tf == [0.1, 0.0] and sol.cable is cable and sol.beam is table1_beam
    assert sol.tip_force == (0.1, 0.0) and sol.tip_mass == 0.01


# -------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("field,value", [("length", 0.0), ("d_root", -1e-3), ("d_tip", 0.0),
                                         ("E", -1.0), ("rho", 0.0), ("length", math.nan),
                                         ("E", math.inf)])
def test_beam_rejects_bad_values(field, value):
    kw = dict(length=1.0, d_root=0.01, d_tip=0.005, E=1e9, rho=1000.0)
    kw[field] = value
    with pytest.raises(ValueError, match=field):
        TaperedBeam(**kw)


def test_bad_inputs_raise_clear_errors(table1_beam):
    with pytest.raises(ValueError, match="tension"):
        Cable((0.0, -0.2), -1.0)
    with pytest.raises(ValueError, match="anchor"):
        Cable((0.0, math.nan), 1.0)
    with pytest.raises(ValueError, match="anchor"):
        Cable((0.0, 1.0, 2.0), 1.0)
    with pytest.raises(ValueError, match="coincides"):
        solve_elastica(table1_beam, cable=Cable((table1_beam.length, 0.0), 1.0))
    with pytest.raises(ValueError, match="tip_mass"):
        solve_elastica(table1_beam, tip_mass=-0.1)
    with pytest.raises(ValueError, match="tip_force"):
        solve_elastica(table1_beam, tip_force=(0.0, math.inf))
    with pytest.raises(ValueError, match="tip_force"):
        solve_elastica(table1_beam, tip_force=(0.0, 1.0, 2.0))
    with pytest.raises(TypeError, match="beam"):
        solve_elastica("rod")
    with pytest.raises(ValueError, match="method"):
        solve_elastica(table1_beam, method="euler")
    with pytest.raises(TypeError, match="option"):
        solve_elastica(table1_beam, n_interval=3)
    with pytest.raises(ValueError, match="n_intervals"):
        solve_elastica(table1_beam, n_intervals=0)
    sol = solve_elastica(table1_beam, cable=paper.cable(2))
    with pytest.raises(ValueError, match="parameter"):
        sol.sensitivity("length")
    with pytest.raises(ValueError, match="s must lie"):
        sol.evaluate([2.0])


def test_non_convergence_raises_with_residual_and_hint(table1_beam):
    with pytest.raises(ConvergenceError) as err:
        solve_elastica(table1_beam, cable=paper.cable(6, 5.0), continuation="never", max_iter=1)
    assert err.value.residual > 0 and "Hint" in str(err.value)


def test_cold_solve_lands_on_the_principal_branch(table1_beam):
    # At 31 GPa / 21 g / 5 N a plain Newton from the straight rod converged to a second,
    # compressed equilibrium (tip above the clamp line); cold solves must instead return the
    # equilibrium reached continuously from the unloaded rod.
    beam = table1_beam.replace(E=31e9)
    cold = solve_elastica(beam, cable=paper.cable(6), tip_mass=0.021)
    sweep = solve_elastica_sweep(beam, np.linspace(0, 5.0, 26), cable=paper.cable(6),
                                 tip_mass=0.021)
    assert np.max(np.abs(cold.tip - sweep.tip[-1])) < 1e-10
    assert cold.tip[1] < -0.3  # bent down towards the anchor, not compressed upwards



@settings(max_examples=15, deadline=None)
@given(P=st.floats(0.0, 4.0), ax_=st.floats(-0.3, 0.3), ay=st.floats(-0.6, -0.15),
       m=st.floats(0.0, 0.05), fx=st.floats(-0.3, 0.3), fy=st.floats(-0.3, 0.3),
       M=st.floats(-0.05, 0.05))
def test_random_loads_satisfy_global_equilibrium(P, ax_, ay, m, fx, fy, M):
    beam = paper.TABLE1_BEAM
    sol = solve_elastica(beam, cable=Cable((ax_, ay), P), tip_mass=m, tip_force=(fx, fy),
                         tip_moment=M)
    g = sol.gravity
    f_tip = P * sol.cable_direction + np.array([fx, fy - m * g])
    weight = beam.rho * g * beam.area_integral(beam.length)
    # force balance is exact in the formulation: round-off only
    assert np.max(np.abs(sol.clamp_force + f_tip - [0.0, weight])) < 1e-10 * max(1.0, P)
    # moment balance about the clamp needs the computed shape: Gauss quadrature of x rho g A
    gx, gw = np.polynomial.legendre.leggauss(10)
    edges = np.linspace(0, beam.length, 49)
    wmom = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        s = 0.5 * (a + b) + 0.5 * (b - a) * gx
        wmom += 0.5 * (b - a) * np.sum(gw * sol.evaluate(s).x * beam.rho * g * beam.area(s))
    tip = sol.tip
    total = sol.clamp_moment + M + tip[0] * f_tip[1] - tip[1] * f_tip[0] - wmom
    assert abs(total) < 1e-9 * max(1.0, P)
