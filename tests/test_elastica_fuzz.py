"""Bad input and honest failures of the statics (issue 10's fuzz list)."""

import copy
import math
import time

import numpy as np
import pytest

from casbeam import (Cable, ConvergenceError, NoEquilibriumError, TaperedBeam, paper,
                     solve_elastica, solve_elastica_sweep)

ROD = paper.TABLE1_BEAM


@pytest.mark.parametrize("kw,exc,words", [
    (dict(tol=1e300), ValueError, ["tol", "1e300", "0.0001"]),
    (dict(tol=0.0), ValueError, ["tol", "(0.0, 0.0001]"]),
    (dict(tol=-1e-12), ValueError, ["tol"]),
    (dict(max_iter=0), ValueError, ["max_iter", "[1, 1000]"]),
    (dict(max_iter=-1), ValueError, ["max_iter", "[1, 1000]"]),
    (dict(max_iter=1.5), TypeError, ["max_iter", "float"]),
    (dict(max_iter=True), TypeError, ["max_iter", "bool"]),
    (dict(n_intervals=10**7), ValueError, ["n_intervals", "10000000", "256"]),
    (dict(n_intervals=2.0), TypeError, ["n_intervals"]),
    (dict(max_intervals=10**6), ValueError, ["max_intervals"]),
    (dict(degree=0), ValueError, ["degree", "[1, 12]"]),
    (dict(adaptive="no"), TypeError, ["adaptive", "True or False"]),
    (dict(check_stability=1), TypeError, ["check_stability"]),
    (dict(tol_position=1.0), ValueError, ["tol_position"]),
    (dict(max_jump=math.inf), ValueError, ["max_jump"]),
    (dict(cabel=paper.cable(2)), TypeError, ["unexpected keyword argument 'cabel'"]),
    (dict(gravity=1e300), ValueError, ["gravity"]),
    (dict(tip_mass=math.nan), ValueError, ["tip_mass"]),
    (dict(tip_moment=1e300), ValueError, ["tip_moment"]),
])
def test_bad_solver_input_names_the_argument_and_range(kw, exc, words):
    with pytest.raises(exc) as err:
        solve_elastica(ROD, **kw)
    for w in words:
        assert w.replace("1e300", "1e+300") in str(err.value) or w in str(err.value), str(err.value)


@pytest.mark.parametrize("field,value", [("length", 1e300), ("E", 1e-300), ("E", 1e300),
                                         ("rho", 1e300), ("d_root", 1e300), ("d_tip", -1.0)])
def test_absurd_beam_values_are_refused_with_their_range(field, value):
    with pytest.raises(ValueError, match=f"{field} = .* out of range"):
        ROD.replace(**{field: value})


def test_absurd_cable_values_are_refused():
    with pytest.raises(ValueError, match="tension = 1e\\+300 is out of range"):
        Cable((0.0, -0.2), 1e300)
    with pytest.raises(ValueError, match="anchor"):
        Cable((1e300, 0.0), 1.0)


def test_sweep_validates_its_flags_and_values():
    with pytest.raises(TypeError, match="check_branch"):
        solve_elastica_sweep(ROD, [0.0, 1.0], cable=paper.cable(1), check_branch="yes")
    with pytest.raises(TypeError, match="progress"):
        solve_elastica_sweep(ROD, [0.0, 1.0], cable=paper.cable(1), progress=1)
    with pytest.raises(ValueError, match="tensions"):
        solve_elastica_sweep(ROD, [0.0, 1e300], cable=paper.cable(1))


def test_inputs_are_never_mutated():
    cable = paper.cable(6)
    tf = [0.01, -0.02]
    beam = copy.deepcopy(ROD)
    sol = solve_elastica(beam, cable=cable, tip_force=tf, tip_mass=0.015)
    warm = solve_elastica(beam, cable=cable.replace(tension=4.0), tip_force=tf, initial=sol)
    assert tf == [0.01, -0.02] and cable == paper.cable(6)
    assert (beam.length, beam.E, beam.d_root) == (ROD.length, ROD.E, ROD.d_root)
    assert warm.tip[1] > sol.tip[1]           # less tension, less pull towards the anchor
    assert sol.stats["continuation_steps"] >= 0 and sol.converged


def test_paper_anchor_at_1kN_says_the_tip_reaches_the_anchor_fast():
    # the paper's rod reaches its anchor near 26.4 N (found by the 30 N continuation below);
    # 1 kN must say so, with the load factor, within seconds (it took 23 s and said "stalled")
    t0 = time.perf_counter()
    with pytest.raises(NoEquilibriumError, match="tip reaches the cable anchor") as err:
        solve_elastica(ROD, cable=paper.cable(6, 1e3), tip_mass=paper.TIP_MASS)
    assert time.perf_counter() - t0 < 10.0     # generous for a loaded CI machine
    # the path ends 1-5 % of the way to 1 kN: between 24 and 27 N (a few % from the 30 N
    # value, where the smaller steps get closer to the anchor before stopping)
    assert 0.024 < err.value.load_factor < 0.027
    assert 24.0 < err.value.tension < 27.0
    with pytest.raises(NoEquilibriumError) as err30:
        solve_elastica(ROD, cable=paper.cable(6, 30.0), tip_mass=paper.TIP_MASS)
    assert 26.0 < err30.value.tension < 26.8
    assert isinstance(err30.value, ConvergenceError)


def test_continuation_never_lets_nan_through():
    beam = TaperedBeam(1.0, 0.01, 0.001, 1e9, 1000.0)
    sol = solve_elastica(beam, tip_moment=8.0 * float(beam.EI(1.0)), gravity=0.0)
    assert np.all(np.isfinite(sol.x)) and sol.stats["residual"] < 1e-10


def test_sweep_with_a_baseline_solver():
    # the baselines have no energy Hessian: the branch check must say so, not fail inside
    from casbeam import solve_elastica_sweep

    with pytest.raises(ValueError, match="check_branch=True needs method='collocation'"):
        solve_elastica_sweep(paper.TABLE1_BEAM, [0.0, 0.5], cable=paper.cable(2),
                             tip_mass=0.015, method="shooting")
    sw = solve_elastica_sweep(paper.TABLE1_BEAM, [0.0, 0.5], cable=paper.cable(2),
                              tip_mass=0.015, method="shooting", check_branch=False)
    ref = solve_elastica_sweep(paper.TABLE1_BEAM, [0.0, 0.5], cable=paper.cable(2),
                               tip_mass=0.015)
    # shooting vs collocation agree to 1e-8 m on the paper's rod (README / bench_elastica)
    np.testing.assert_allclose(sw.tip, ref.tip, atol=1e-8)
