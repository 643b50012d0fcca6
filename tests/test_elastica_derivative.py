"""ElasticaSolution.derivative_at: the one-parameter static derivative used by the FE stage."""

import pickle

import numpy as np
import pytest

from casbeam import paper, solve_elastica
from casbeam.elastica import PARAMETERS

from _elastica_inputs import with_parameter

BASE = dict(cable=paper.cable(3), tip_mass=paper.TIP_MASS, tip_force=(0.05, -0.02),
            tip_moment=0.003)


@pytest.fixture(scope="module")
def sol():
    return solve_elastica(paper.TABLE1_BEAM, **BASE)


def _resolve(sol, param, v):
    beam, kw = with_parameter(sol.beam, BASE, param, v)
    # same mesh as sol (fixed), so the difference quotient differentiates the same discretisation
    return solve_elastica(beam, initial=sol, adaptive=False, n_intervals=sol.stats["n_intervals"],
                          **kw)


FIELDS = ("x", "y", "psi", "moment", "force_x", "force_y", "axial_force", "shear_force")


@pytest.mark.parametrize("param", PARAMETERS)
def test_derivative_at_matches_finite_differences_of_every_field(sol, param):
    # independent of the AD: central differences of warm re-solves at the 11 FE-like nodes.
    # Steps relative to the value: truncation ~(h/val)^2 ~ 1e-10 relative; round-off ~ (field value * 1e-14, the solve's
    # accuracy) / h, added to the tolerance because some derivatives (d force_x / d anchor_x)
    # are 1e-5 of their field; 1e-6 relative to the field's largest derivative is far above
    # both and far below any modelling slip.
    s = np.linspace(0.0, sol.beam.length, 11)
    val = sol.parameters[param]
    h = 1e-5 * max(abs(val), 1e-3)
    up, dn = _resolve(sol, param, val + h).evaluate(s), _resolve(sol, param, val - h).evaluate(s)
    d = sol.derivative_at(param, s)
    for name in FIELDS:
        fd = (getattr(up, name) - getattr(dn, name)) / (2 * h)
        scale = max(np.max(np.abs(fd)), 1e-12)
        roundoff = 1e-14 * np.max(np.abs(getattr(up, name))) / h
        np.testing.assert_allclose(getattr(d, name), fd, rtol=0, atol=1e-6 * scale + roundoff,
                                   err_msg=f"{param}: {name}")
    # and the same numbers as the full sensitivity object, to 1e-12 relative (contract)
    sens = sol.sensitivity(param).evaluate(s)
    for name in FIELDS:
        np.testing.assert_allclose(getattr(d, name), getattr(sens, name), rtol=1e-12, atol=0)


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
