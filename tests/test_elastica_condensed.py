"""Newton's condensed system (x, y, m eliminated inside each interval) against the full one.

The elimination is exact, so the condensed solution expanded to the full vector must solve
the full collocation residual, and Newton on the full system -- written here with SciPy's
sparse LU on the full CasADi Jacobian, sharing no code with the condensed solve -- must
reach the same equilibrium.  Residuals are nondimensional; the root finder stops at
``tol * 1e-2 = 1e-12``.
"""

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from casbeam import Cable, TaperedBeam, paper, solve_elastica

BEAM = paper.TABLE1_BEAM


def _full_newton(prob, w0, p, max_iter=30):
    """Plain Newton on the full 4-state system (SciPy LU): the independent reference."""
    w = w0.copy()
    for it in range(1, max_iter + 1):
        g = np.asarray(prob.g(w, p)).ravel()
        if np.max(np.abs(g)) <= prob.tol * 1e-2:
            return w, it
        Jw, _ = prob.jacobians(w, p)
        w = w - spla.splu(Jw.tocsc()).solve(g)
    raise AssertionError("reference Newton did not converge")


CASES = {
    "paper, config 2": (BEAM, dict(cable=paper.cable(2), tip_mass=paper.TIP_MASS), {}),
    "radau, degree 3": (BEAM, dict(cable=paper.cable(6), tip_mass=paper.TIP_MASS),
                        dict(scheme="radau", degree=3)),
    "degree 1": (BEAM, dict(cable=paper.cable(1), tip_mass=paper.TIP_MASS),
                 dict(degree=1, n_intervals=64, adaptive=False)),
    "degree 8, no cable": (BEAM, dict(tip_force=(0.3, -0.5), tip_moment=0.02), dict(degree=8)),
    "stepped profile": (TaperedBeam(1.2, 0.012, 0.006, 3e10, 1800.0,
                                    profile=([0.0, 0.6, 0.6, 1.2], [0.012, 0.012, 0.008, 0.006])),
                        dict(cable=Cable(anchor=(0.3, -0.8), tension=20.0), tip_mass=0.05), {}),
}


@pytest.mark.filterwarnings("ignore::casbeam.AccuracyWarning")   # degree 1, fixed mesh
@pytest.mark.parametrize("case", list(CASES))
def test_condensed_solution_solves_the_full_system(case):
    beam, loads, opts = CASES[case]
    sol = solve_elastica(beam, **loads, **opts)
    prob, w, p = sol._impl.prob, sol._impl.w, sol._impl.p
    assert prob.nz == prob.N * (prob.degree + 4) + 4 < prob.n
    # the full residual at the expanded condensed solution: the root finder's 1e-12 plus
    # rounding of the expansion (measured <= 2.3e-14 in all); 1e-11
    # fails for an elimination that misses a term (O(h) residuals, 1e-3 and up)
    assert prob.residual_norm(w, p) <= 1e-11
    # an independent Newton on the full system, from a start 1e-3 off, reaches the same
    # equilibrium: both stop at residual 1e-12, and the solution moves by the residual
    # times the conditioning of J (about 1e4 here): 1e-8 allowed, measured <= 1.1e-13
    w0 = w + 1e-3 * np.sin(np.arange(w.size))
    w_ref, _ = _full_newton(prob, w0, p)
    # the expansion of the reference's condensed entries reproduces the reference where it
    # copies (psi everywhere; x, y, m at interval starts) and where it integrates the
    # eliminated x, y, m: to the reference's own residual, 1e-11 of |w|
    z = w_ref[prob.z_idx]
    w2 = np.asarray(prob.expand(z, p)[0]).ravel()
    np.testing.assert_array_equal(w2[prob.z_idx], z)
    np.testing.assert_allclose(w2, w_ref, rtol=0, atol=1e-11 * np.max(np.abs(w_ref)))
    w_c, ok, its, res = prob.newton(w0, p)
    assert ok and res <= 1e-11
    np.testing.assert_allclose(w_c, w_ref, rtol=0, atol=1e-8)


def test_condensed_newton_takes_the_full_newtons_iterations():
    # the elimination is exact and linear in the eliminated unknowns, so Newton's
    # convergence is the full system's: the same number of iterations from the same warm
    # start (0.1 N and 1 N steps of the paper's rod), plus or minus one where the last
    # residual lands near the tolerance
    base = solve_elastica(BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS)
    prob, w0 = base._impl.prob, base._impl.w
    for dT in (0.1, 1.0):
        p = solve_elastica(BEAM, cable=paper.cable(2, tension=paper.cable(2).tension + dT),
                           tip_mass=paper.TIP_MASS, initial=base)._impl.p
        _, its_ref = _full_newton(prob, w0, p)
        _, ok, its, _ = prob.newton(w0, p)
        assert ok and abs(its - its_ref) <= 1


@pytest.mark.parametrize("degree", [3, 5])
def test_radau_scheme_agrees_with_legendre(degree):
    # Radau IIA collocation (the last point is the interval end) against Gauss-Legendre on
    # the paper's config 6: two discretisations of the same elastica, each within its own
    # error estimate (<= tol_position 1e-8 L), so the tips differ by at most the sum of the
    # estimates (measured: 2.4e-10 L apart at degree 5, estimates 3.4e-10 and 3e-11 L)
    kw = dict(cable=paper.cable(6), tip_mass=paper.TIP_MASS)
    leg = solve_elastica(BEAM, **kw)
    rad = solve_elastica(BEAM, scheme="radau", degree=degree, **kw)
    L = BEAM.length
    assert rad.error_estimate.tip <= 1e-8 * L
    gap = np.max(np.abs(rad.tip - leg.tip))
    assert gap <= 2.0 * (rad.error_estimate.tip + leg.error_estimate.tip)
    assert rad.stats["scheme"] == "radau"


@pytest.mark.filterwarnings("ignore::casbeam.AccuracyWarning")
@pytest.mark.parametrize("case", ["paper, config 2", "degree 8, no cable", "stepped profile"])
def test_condensed_tangent_is_the_full_systems(case):
    # the solution path's tangent dw/dp_j from the condensed system (its QR, then the
    # expansion's directional derivative) against the full system's -J^-1 dg/dp_j (SciPy
    # LU, full CasADi Jacobians) for every parameter: at a solution w = expand(z, p)
    # identically, so the two agree to the residual times cond(J) (about 1e4), measured
    # <= 7.8e-14 of |dw| on these three problems; 1e-10 allowed
    from casbeam.elastica._results import _NP
    beam, loads, opts = CASES[case]
    sol = solve_elastica(beam, **loads, **opts)
    prob, w, p = sol._impl.prob, sol._impl.w, sol._impl.p
    Jw, Jp = prob.jacobians(w, p)
    lu = spla.splu(Jw.tocsc())
    for j in range(_NP):
        ref = -lu.solve(Jp[:, j].toarray().ravel())
        dw = prob.parameter_tangent(w, p, j)
        assert np.max(np.abs(dw - ref)) <= 1e-10 * max(np.max(np.abs(ref)), 1e-300), j
