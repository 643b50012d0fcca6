"""ElasticaSolution.derivative_at: the one-parameter static derivative used by the FE stage."""

import pickle

import numpy as np
import pytest

from casbeam import PARAMETERS, paper, solve_elastica

BASE = dict(cable=paper.cable(3), tip_mass=paper.TIP_MASS, tip_force=(0.05, -0.02),
            tip_moment=0.003)


@pytest.fixture(scope="module")
def sol():
    return solve_elastica(paper.TABLE1_BEAM, **BASE)


@pytest.mark.parametrize("param", PARAMETERS)
def test_derivative_at_equals_casadi_ad_of_the_fields(sol, param):
    # derivative_at differentiates the load model analytically in NumPy; the reference is
    # CasADi's AD of the symbolic field expressions (the solver's own model) at the same dw/dp.
    # Both are exact: only round-off (1e-12 of the largest entry) separates them.
    from casbeam.elastica import _IDX, _NP
    s = np.linspace(0.0, sol.beam.length, 11)
    impl, prob = sol._impl, sol._impl.prob
    j = _IDX[param]
    dw = impl.dw(j).reshape(-1, 4)
    E = prob.interpolation(s / prob.L)
    dp = np.zeros(_NP)
    dp[j] = 1.0
    ref = prob.field_derivatives(E @ impl.X(), impl.X()[-1, :2], impl.p, s / prob.L,
                                 prob.aint_at(sol.beam, s), E @ dw, dw[-1, :2], dp)
    d = sol.derivative_at(param, s)
    got = np.array([d.x, d.y, d.psi, d.moment, d.force_x, d.force_y, d.axial_force,
                    d.shear_force])
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))
    # and the same numbers as the full sensitivity object, to 1e-12 relative (contract)
    sens = sol.sensitivity(param).evaluate(s)
    np.testing.assert_allclose(d.moment, sens.moment, rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(d.y, sens.y, rtol=1e-12, atol=1e-300)


def test_derivative_at_matches_finite_difference_of_node_positions(sol):
    # independent of the AD: central differences of warm re-solves, truncation ~h^2 ~ 1e-10
    s = np.linspace(0.0, sol.beam.length, 11)
    h = 1e-4
    P = sol.cable.tension
    up = solve_elastica(sol.beam, **{**BASE, "cable": sol.cable.replace(tension=P + h)},
                        initial=sol)
    dn = solve_elastica(sol.beam, **{**BASE, "cable": sol.cable.replace(tension=P - h)},
                        initial=sol)
    fd = (up.evaluate(s).y - dn.evaluate(s).y) / (2 * h)
    d = sol.derivative_at("tension", s)
    np.testing.assert_allclose(d.y, fd, rtol=1e-6, atol=1e-9 * np.max(np.abs(fd)))
    fd_ax = (up.evaluate(s).axial_force - dn.evaluate(s).axial_force) / (2 * h)
    np.testing.assert_allclose(d.axial_force, fd_ax, rtol=1e-6, atol=1e-9 * np.max(np.abs(fd_ax)))


def test_derivative_at_validates_and_solution_pickles(sol):
    with pytest.raises(ValueError, match="parameter"):
        sol.derivative_at("length", [0.1])
    with pytest.raises(ValueError, match="s must lie"):
        sol.derivative_at("tension", [-0.5])
    back = pickle.loads(pickle.dumps(sol))
    s = np.array([0.0, 0.3, sol.beam.length])
    np.testing.assert_array_equal(back.tip, sol.tip)
    np.testing.assert_allclose(back.derivative_at("E", s).y, sol.derivative_at("E", s).y,
                               rtol=1e-13, atol=0)
    np.testing.assert_allclose(back.evaluate(s).psi, sol.evaluate(s).psi, rtol=0, atol=1e-15)
    text = repr(sol)
    assert text.startswith("ElasticaSolution(") and len(text) < 300
