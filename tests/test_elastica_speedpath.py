"""The statics fast path (CasADi buffers, no DM conversion) against the plain DM calls.

The fast path must change no number: the same CasADi evaluation runs on NumPy buffers
instead of DM copies, so every comparison here is exact (tolerance 0), except where stated.
"""

import contextlib
import copy
from concurrent.futures import ThreadPoolExecutor

import casadi as ca
import numpy as np
import pytest

from casbeam import paper, solve_elastica

BEAM = paper.TABLE1_BEAM


def _solve(tension, initial=None):
    return solve_elastica(BEAM, cable=paper.cable(2, tension=tension), tip_mass=paper.TIP_MASS,
                          initial=initial)


def test_buffer_calls_equal_dm_calls():
    sol = _solve(3.0)
    impl = sol._impl
    prob, w, p = impl.prob, impl.w, impl.p
    # Newton from a perturbed start: the buffer root finder and the DM root finder run the
    # same code, so the iterates agree bit for bit
    w0 = w + 1e-3 * np.cos(np.arange(w.size))
    w_fast, ok, its, res = prob.newton(w0, p)
    z_dm = prob.rf(ca.DM(w0[prob.z_idx]), ca.DM(p))[0]
    w_dm = np.array(prob.expand(z_dm, ca.DM(p))[0].nonzeros())
    assert ok and its >= 1
    np.testing.assert_array_equal(w_fast, w_dm)
    assert res == float(prob.res_norm(ca.DM(w_fast), ca.DM(p)))
    np.testing.assert_array_equal(prob.adjoint(w, p), prob.adjoint_fn(w, p).full())
    e = np.zeros(p.size)
    e[0] = 1.0
    np.testing.assert_array_equal(prob.parameter_tangent(w, p, 0),
                                  np.array(prob.tangent_fn(w, p, e).nonzeros()))


def test_threads_get_their_own_buffers():
    # meshes (and their buffers) are shared between threads: concurrent warm solves must
    # give exactly the sequential answers
    base = _solve(2.0)
    tensions = np.linspace(2.0, 3.0, 16)
    seq = [_solve(t, initial=base).tip for t in tensions]
    with ThreadPoolExecutor(4) as ex:
        par = list(ex.map(lambda t: _solve(t, initial=base).tip, tensions))
    np.testing.assert_array_equal(np.array(par), np.array(seq))


def test_warm_call_keeps_its_inputs_and_equals_the_buffer_call():
    # _WarmFunction.call sets only the inputs that are not the last call's objects: the
    # same bits as _Numeric's call (which sets all of them), also after an input changed in
    # place (the evaluation reads the memory as it is), after a new object, and for an
    # input that must be converted (a non-contiguous view); a wrong size is rejected
    from casbeam.elastica import _warm
    base = _solve(2.0)
    sol = _solve(2.01, initial=base)
    impl = base._impl
    prob, p = impl.prob, sol._impl.p.copy()
    fn = _warm.warm_function(prob, 2)
    const, _, _ = _warm._constants(fn, impl, prob, p)
    args = [impl.w.copy(), impl.w.copy(), p, impl.scale.copy(), const.copy(), fn.no_ref]
    for _ in range(2):
        np.testing.assert_array_equal(fn.call(*args), fn.num(*args)[0])
    args[2][_warm._IDX["tension"]] += 1e-3            # in place: the same object
    np.testing.assert_array_equal(fn.call(*args), fn.num(*args)[0])
    args[0] = args[0] + 1e-6                         # a new object
    np.testing.assert_array_equal(fn.call(*args), fn.num(*args)[0])
    wide = np.repeat(args[1], 2)[::2]                # a strided view: converted per call
    assert not wide.flags.c_contiguous
    np.testing.assert_array_equal(fn.call(args[0], wide, *args[2:]), fn.num(*args)[0])
    out = fn.call(*args)
    assert out.size == fn.size and np.isfinite(out).all()
    with pytest.raises(ValueError):
        fn.call(args[0][:-1], *args[1:])


def test_sweep_equals_chained_public_solves():
    # the sweep validates the rod and loads once and copies the cable per point; chaining
    # the public solver by hand (full validation at every point) must give the same numbers
    from casbeam import solve_elastica_sweep
    tensions = np.linspace(0.0, 3.0, 7)
    sw = solve_elastica_sweep(BEAM, tensions, cable=paper.cable(1), tip_mass=paper.TIP_MASS)
    prev = None
    for i, t in enumerate(tensions):
        prev = solve_elastica(BEAM, cable=paper.cable(1, tension=float(t)),
                              tip_mass=paper.TIP_MASS, initial=prev, check_stability=False)
        assert sw.solutions[i].cable == prev.cable
        # the sweep starts Newton from an extrapolation of its last points (the chained
        # solves from the last point alone), so the two converge to the same equilibrium
        # along different Newton paths: equal to the solver's tolerance, not bit for bit.
        # Both residuals are <= 1e-12 (nondimensional, tol 1e-10 * 1e-2), which moves the
        # tip by about 1e-12 L (measured: 1.0e-12 m); 5e-12 m leaves rounding room while a
        # different equilibrium or a validation difference (mm, or exact inequality of the
        # cable) still fails
        np.testing.assert_allclose(sw.tip[i], prev.tip, rtol=0, atol=5e-12)
        # the estimate (about 5e-11 m here) weights the defects, which include the Newton
        # residual: it moves by that residual's size (measured 3e-13 m), 5e-12 m allowed
        assert abs(sw.solutions[i].error_estimate.tip - prev.error_estimate.tip) <= 5e-12
        # the lowest eigenvalue of the energy Hessian (condition ~1e6) moves by the state
        # change times its conditioning: measured 2e-12 relative, 1e-10 allowed
        assert sw.stability_margin[i] == pytest.approx(prev.stability_margin, rel=1e-10)


def test_sweep_predictor_cuts_newton_iterations_not_accuracy():
    # the sweep's Newton starts from a degree-4 extrapolation of its last five points: on the
    # paper's 0.05 N steps the start error is ~1e-6 (vs 1e-2 from the last point), so Newton
    # needs 2 iterations (residual check included) where it needed 4 -- and every point
    # is still the equilibrium an independent cold solve (from the unloaded rod) finds
    from casbeam import solve_elastica_sweep
    tensions = np.linspace(0.0, 5.0, 100)
    sw = solve_elastica_sweep(BEAM, tensions, cable=paper.cable(2), tip_mass=paper.TIP_MASS)
    its = np.array([s.stats["iterations"] for s in sw.solutions])
    assert np.all(its[5:] <= 2), its
    for i in (7, 50, 99):
        cold = _solve(float(tensions[i]))
        # both meet the Newton tolerance (residual <= 1e-12): tips agree to ~1e-12 L
        np.testing.assert_allclose(sw.tip[i], cold.tip, rtol=0, atol=5e-12)
        np.testing.assert_allclose(sw.solutions[i].psi, cold.psi, rtol=0, atol=1e-11)


def test_branch_check_lowest_eigenvalue_matches_full_spectrum():
    # the sweep's margin comes from LAPACK's single-eigenvalue dsyevr after a Cholesky
    # test; the reference is NumPy's full symmetric spectrum (a different LAPACK driver).
    # Agreement to 1e-10 relative: the rounding level eps * |H| / lambda_min of this
    # Hessian (|H| ~ 1e5, lambda_min ~ 0.2) is ~1e-10
    import copy
    for config in (1, 2, 3, 6):
        impl = solve_elastica(BEAM, cable=paper.cable(config), tip_mass=paper.TIP_MASS)._impl
        ev = np.linalg.eigvalsh(impl.reduced_hessian())
        margin, sign = impl.branch_check()
        assert sign == 1 and ev[0] > 0
        assert margin == pytest.approx(ev[0], rel=1e-10)
        # an indefinite Hessian (two eigenvalues shifted below zero): Cholesky fails, the
        # full spectrum gives the margin and the determinant's sign (+1: an even count)
        bad = copy.copy(impl)
        bad._hess = impl.reduced_hessian() - 0.5 * (ev[1] + ev[2]) * np.eye(ev.size)
        bad._stable = None
        m_bad, s_bad = bad.branch_check()
        assert not bad.is_stable() and s_bad == 1
        assert m_bad == pytest.approx(ev[0] - 0.5 * (ev[1] + ev[2]), rel=1e-10)


def test_adjoint_from_transposed_qr_solve_equals_dense_solve():
    # the tip adjoint J^-T e_tip comes from a transposed solve with the QR factors of J
    # itself; reference: NumPy's dense LU of J^T (CasADi's Jacobian as a dense matrix).
    # cond(J) here is ~1e5 (measured), so both solves agree to ~eps * cond ~ 1e-11
    # relative; 1e-9 leaves rounding room while a wrong transpose (J^-1 e) fails by O(1)
    for config in (1, 6):
        impl = _solve(float(paper.cable(config).tension))._impl
        prob, w, p = impl.prob, impl.w, impl.p
        J = prob.jacobians(w, p)[0].toarray()
        e = np.zeros((prob.n, 2))
        e[prob.n - 4, 0] = e[prob.n - 3, 1] = 1.0
        ref = np.linalg.solve(J.T, e)
        lam = prob.adjoint(w, p)
        assert np.max(np.abs(lam - ref)) <= 1e-9 * np.max(np.abs(ref))
        assert np.max(np.abs(np.linalg.solve(J, e) - ref)) > 1e-3 * np.max(np.abs(ref))


def test_energy_hessian_cable_term_is_the_projector_form():
    # the cable's part of the reduced energy Hessian is built as the rank-one
    # T/dist v v^T (I - e e^T = n n^T); reference: the two-factor form
    # T/dist R^T (I - e e^T) R + T diag(e . (cos, sin)) with R = sqrt(wgt) (-sin, cos),
    # evaluated here from the state.  Same matrix to rounding: 1e-12 of |H|
    sol = _solve(4.0)
    impl = sol._impl
    prob, w, p = impl.prob, impl.w, impl.p
    H = prob.energy_hessian(w, p)
    p0 = p.copy()
    p0[0] = 0.0                                   # tension (index 0) off, same state
    H0 = prob.energy_hessian(w, p0)
    psi = w[prob.coll_psi]
    sqw = np.sqrt(prob.quad_weight)
    R = np.vstack([-sqw * np.sin(psi), sqw * np.cos(psi)])
    L = sol.beam.length
    r = np.array([w[-4], w[-3]])
    d = np.array(sol.cable.anchor) / L - r
    dist = np.linalg.norm(d)
    e = d / dist
    EI0 = sol.beam.E * np.pi * sol.beam.d_root ** 4 / 64
    T = sol.cable.tension / (EI0 / L**2)
    ref = T / dist * R.T @ (np.eye(2) - np.outer(e, e)) @ R \
        + T * np.diag(e[0] * np.cos(psi) + e[1] * np.sin(psi))
    assert np.max(np.abs((H - H0) - ref)) <= 1e-12 * np.max(np.abs(H))
    # symmetric to rounding (the LAPACK drivers read one triangle)
    assert np.max(np.abs(H - H.T)) <= 1e-14 * np.max(np.abs(H))


def test_branch_check_odd_negative_count_gives_negative_sign():
    # one eigenvalue shifted below zero: the determinant's sign is -1, the margin the
    # shifted lowest eigenvalue (rounding level 1e-10 relative, see above)
    import copy
    impl = _solve(3.0)._impl
    ev = np.linalg.eigvalsh(impl.reduced_hessian())
    bad = copy.copy(impl)
    bad._hess = impl.reduced_hessian() - 0.5 * (ev[0] + ev[1]) * np.eye(ev.size)
    bad._stable = None
    margin, sign = bad.branch_check()
    assert sign == -1 and not bad.is_stable()
    assert margin == pytest.approx(ev[0] - 0.5 * (ev[0] + ev[1]), rel=1e-10)


@pytest.mark.parametrize("dT", [1e-6, 1e-3, 1e-2, 1e-1, 1.0])
@pytest.mark.parametrize("k", [1, 2])
def test_newton_steps_are_the_root_finders_iterates(dT, k):
    # the warm path's Newton (up to k iterations in one CasADi call, then the root finder
    # if needed) against the root finder alone from the same start: the same iterates, so
    # the same vector bit for bit and the same iteration count, whether the k iterations
    # suffice (small steps) or the root finder continues (1 N needs 6 iterations)
    base = _solve(3.0)
    prob, w0 = base._impl.prob, base._impl.w
    p = _solve(3.0 + dT, initial=base)._impl.p
    w_rf, ok_rf, its_rf, res_rf = prob.newton(w0, p)
    w, ok, its, res, parts = prob.newton_steps(w0, p, k)
    assert ok and ok_rf and its == its_rf and res == res_rf
    np.testing.assert_array_equal(w, w_rf)
    # the Hessian parts come with the fixed-step result only, and then equal the NumPy
    # formula's Hessian (the same arithmetic in another evaluator: rounding level)
    if its <= k + 1:
        H = prob.hessian_from_parts(parts, p)
        H_ref = prob.energy_hessian(w, p)
        assert np.max(np.abs(H - H_ref)) <= 1e-14 * np.max(np.abs(H_ref))
    else:
        assert parts is None


def test_resolve_at_unchanged_parameters_is_verified_not_assumed():
    import dataclasses
    sol = _solve(3.0)
    again = _solve(3.0, initial=sol)
    # the initial solution itself, its residual re-checked: no Newton iteration
    assert again.stats["iterations"] == 0 and again.stats["residual"] <= 1e-10
    np.testing.assert_array_equal(again.tip, sol.tip)
    # an initial whose vector is off (here perturbed by 1e-6) fails the residual check and
    # is solved again: back on the equilibrium to the Newton tolerance (1e-12 L)
    impl = copy.copy(sol._impl)
    impl.w = sol._impl.w + 1e-6 * np.sin(np.arange(sol._impl.w.size))
    bad = dataclasses.replace(sol, _impl=impl)
    fixed = _solve(3.0, initial=bad)
    assert fixed.stats["iterations"] >= 2
    np.testing.assert_allclose(fixed.tip, sol.tip, rtol=0, atol=1e-11)


@pytest.mark.parametrize("case", ["no cable", "stepped profile"])
def test_warm_path_hessian_parts_off_the_paper_rod(case):
    # the Hessian parts of the warm Newton call on problems other than the paper's guyed
    # linear taper: no cable (the rank-one term vanishes; a tip force and self weight
    # remain) and a stepped profile (tabulated, non-linear taper: the weight beyond s comes
    # from the profile's own area integral).  Reference: the NumPy formula at the same
    # state; rounding level, 1e-13 of |H|
    from casbeam import Cable, TaperedBeam
    if case == "no cable":
        beam, kw = BEAM, dict(tip_force=(0.0, -1.0), tip_mass=0.01)
        kw2 = dict(tip_force=(0.0, -1.002), tip_mass=0.01)
    else:
        beam = TaperedBeam.from_profile(1.2, ([0.0, 0.6, 0.6, 1.2], [0.01, 0.01, 0.006, 0.006]),
                                        70e9, 2700.0)
        kw = dict(cable=Cable(anchor=(0.9, -0.6), tension=2.0), tip_mass=0.02)
        kw2 = dict(cable=Cable(anchor=(0.9, -0.6), tension=2.02), tip_mass=0.02)
    base = solve_elastica(beam, **kw)
    warm = solve_elastica(beam, initial=base, **kw2)
    impl = warm._impl
    # the fast path ran: the one-call warm solve (the Hessian itself) or newton_steps (parts)
    assert impl._hess is not None or impl._hess_parts is not None
    H = impl.reduced_hessian()
    H_ref = impl.prob.energy_hessian(impl.w, impl.p)
    assert np.max(np.abs(H - H_ref)) <= 1e-13 * np.max(np.abs(H_ref))
    assert warm.stable == base.stable


def test_study_chain_predictor_same_equilibria_fewer_iterations():
    # studies chain their static solves (solve_elastica_chained): along a line of the
    # path Newton starts from the sweep's extrapolation.  Reference: plain warm-started
    # public solves.  Same equilibria to the Newton tolerance (5e-12 m, as for the sweep);
    # never more Newton iterations than the plain chain, fewer once three points are on
    # the line (measured: 3 instead of 4 on 0.1 N steps, 2 instead of 3 on 1 g steps), and
    # a turn of the path (another parameter changes) restarts the line, still correct
    from casbeam.elastica._solve import solve_elastica_chained
    inputs = dict(beam=BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS)
    path = [(t, 0.015) for t in np.linspace(1.0, 2.0, 11)] + \
        [(2.0, m) for m in (0.016, 0.017, 0.018, 0.019, 0.020, 0.021)]
    history, prev = [], None
    for k, (t, m) in enumerate(path):
        inp = dict(inputs, cable=paper.cable(2, tension=float(t)), tip_mass=m)
        sol = solve_elastica_chained(inp, history, (t, m), {})
        ref = solve_elastica(**inp, initial=prev)
        np.testing.assert_allclose(sol.tip, ref.tip, rtol=0, atol=5e-12)
        its, its_ref = sol.stats["iterations"], ref.stats["iterations"]
        assert its <= its_ref, (k, its, its_ref)
        if k in range(3, 11) or k >= 14:
            assert its < its_ref, (k, its, its_ref)
        prev = ref
    assert len(history) == 5 and history[-1][0] == path[-1]


def _general_path(fn):
    """``fn()`` with the one-call warm solve switched off (the step-by-step general path)."""
    from casbeam.elastica import _warm
    real = _warm.solve
    _warm.solve = lambda *a: (None, None)
    try:
        return fn()
    finally:
        _warm.solve = real


@contextlib.contextmanager
def _one_call_answers():
    """Record, per warm solve inside the block, whether the one-call path answered."""
    from casbeam.elastica import _warm
    real, answered = _warm.solve, []

    def spy(*a):
        out = real(*a)
        answered.append(out[0] is not None)
        return out

    _warm.solve = spy
    try:
        yield answered
    finally:
        _warm.solve = real


_FIELDS = ("s", "x", "y", "psi", "moment", "force_x", "force_y", "axial_force",
           "shear_force", "tip", "clamp_force")


@pytest.mark.parametrize("case", ["paper", "no cable", "stepped profile", "predictor"])
def test_one_call_warm_solve_equals_the_general_path(case):
    # the warm solve in one CasADi call (Newton, residuals, Hessian, estimate and fields,
    # casbeam.elastica._warm) against the step-by-step path on the same inputs.  Newton
    # runs the same MX graph, and the fields and the Hessian the same arithmetic in the
    # same order: equal bit for bit.  The estimate sums the defects (1e-10 of O(1)
    # derivatives, which cancel) in another order (sparse products instead of BLAS), so
    # it agrees to the rounding of the defect relative to its size: measured 1e-5, 1e-3
    # allowed (the estimate is itself accurate to ~10 %)
    from casbeam import Cable, TaperedBeam
    from casbeam.elastica._solve import solve_elastica_chained
    beam, kw, kw2 = BEAM, dict(cable=paper.cable(2), tip_mass=paper.TIP_MASS), None
    if case == "no cable":
        kw, kw2 = dict(tip_force=(0.0, -1.0), tip_mass=0.01), dict(tip_force=(0.0, -1.002),
                                                                    tip_mass=0.01)
    elif case == "stepped profile":
        beam = TaperedBeam.from_profile(1.2, ([0.0, 0.6, 0.6, 1.2], [0.01, 0.01, 0.006, 0.006]),
                                        70e9, 2700.0)
        kw = dict(cable=Cable(anchor=(0.9, -0.6), tension=2.0), tip_mass=0.02)
        kw2 = dict(cable=Cable(anchor=(0.9, -0.6), tension=2.02), tip_mass=0.02)
    if kw2 is None:
        kw2 = dict(kw, cable=kw["cable"].replace(tension=kw["cable"].tension + 0.01))
    with _one_call_answers() as calls:
        if case == "predictor":
            # a study's chain: once its points converge in two iterations, Newton starts
            # from the extrapolation of the line and the one call takes one iteration
            inputs = dict(beam=beam, **kw)
            history = []
            ts = paper.cable(2).tension + 0.01 * np.arange(7)
            for t in ts:
                solve_elastica_chained(dict(inputs, cable=paper.cable(2, tension=t)), history,
                                       (t,), {})
            history.pop()
            inp = dict(inputs, cable=paper.cable(2, tension=ts[-1]))
            fast = solve_elastica_chained(inp, history, (ts[-1],), {})
            history.pop()
            slow = _general_path(lambda: solve_elastica_chained(inp, history, (ts[-1],), {}))
            assert fast.stats["iterations"] == 2
        else:
            base = solve_elastica(beam, **kw)
            fast = solve_elastica(beam, initial=base, **kw2)
            slow = _general_path(lambda: solve_elastica(beam, initial=base, **kw2))
    assert calls and calls[-1], calls                 # the one-call path answered
    for f in _FIELDS:
        np.testing.assert_array_equal(getattr(fast, f), getattr(slow, f), err_msg=f)
    assert (fast.tip_angle, fast.clamp_moment, fast.branch) == \
        (slow.tip_angle, slow.clamp_moment, slow.branch)
    np.testing.assert_array_equal(fast._impl.reduced_hessian(), slow._impl.reduced_hessian())
    assert fast.stable == slow.stable and fast.stability_margin == slow.stability_margin
    assert {k: v for k, v in fast.stats.items() if k != "time"} == \
        {k: v for k, v in slow.stats.items() if k != "time"}
    ef, es = fast.error_estimate, slow.error_estimate
    # plus a rounding floor of 1e-13 L: the stepped rod's two arcs are nearly exact
    # (estimate 4e-15 m, all of it rounding, which differs by 20 % between the two sums)
    tol = 1e-3 * es.tip + 1e-13 * beam.length
    assert abs(ef.tip - es.tip) <= tol and abs(ef.max - es.max) <= tol
    np.testing.assert_allclose(ef.tip_vector, es.tip_vector, rtol=0, atol=tol)
    np.testing.assert_allclose(ef.per_interval, es.per_interval, rtol=0, atol=tol)
    assert (ef.n_intervals, ef.refinements, ef.tolerance) == \
        (es.n_intervals, es.refinements, es.tolerance)
    # what is computed later from the solution (derivatives, evaluation off the grid) is the
    # same too: the tip force the fields used is cached on the solution
    np.testing.assert_array_equal(fast.sensitivity("tip_mass").y, slow.sensitivity("tip_mass").y)
    s = np.linspace(0.0, beam.length, 7)
    np.testing.assert_array_equal(fast.evaluate(s).shear_force, slow.evaluate(s).shear_force)


def test_one_call_warm_solve_leaves_unusual_steps_to_the_general_path():
    # a 1 N step needs more Newton iterations than the one call takes, a step to an
    # unstable equilibrium must warn, and an estimate near the tolerance needs a fresh
    # adjoint: the one-call path declines (returns None) and the general path answers
    base = _solve(paper.cable(2).tension)
    with _one_call_answers() as answered:
        big = _solve(3.0, initial=base)
        assert answered == [False] and big.stats["iterations"] > 3
        tight = solve_elastica(BEAM, cable=paper.cable(2, tension=paper.cable(2).tension + 0.01),
                               tip_mass=paper.TIP_MASS, initial=base, tol_position=2e-10)
        assert answered[-1] is False and tight._impl.adjoint_fresh
    np.testing.assert_allclose(big.tip, _solve(3.0).tip, rtol=0, atol=5e-12)


def test_import_loads_no_heavy_optional_module():
    # start-up (issue 22): ``import casbeam`` (and the CLI's modules) must not load the heavy
    # optional libraries; they are imported inside the functions that use them.  A fresh
    # interpreter, so that earlier tests' imports do not count.  Time itself is measured by
    # benchmarks/bench_import.py (0.39 CPU-s with a bytecode cache, target 0.6)
    import json
    import subprocess
    import sys
    heavy = ("scipy.signal", "scipy.optimize", "scipy.integrate", "scipy.stats",
             "scipy.special", "scipy.interpolate", "cvxpy", "clarabel", "matplotlib", "pandas",
             "control", "tqdm")
    code = ("import json, sys; import casbeam, casbeam.cli, casbeam.report; "
            f"print(json.dumps(sorted(m for m in {heavy!r} if m in sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout
    assert json.loads(out.strip().splitlines()[-1]) == []


def test_store_is_off_by_default_and_keys_what_builds_the_function(monkeypatch, tmp_path):
    # the compiled-function cache writes nothing unless CASBEAM_COMPILE=1; its directory
    # follows CASBEAM_CACHE_DIR, then XDG_CACHE_HOME; "off" disables it.  The key changes
    # with the mesh and the function and is None for a callable profile (an object id)
    from casbeam import TaperedBeam
    from casbeam.elastica import _store
    monkeypatch.delenv("CASBEAM_COMPILE", raising=False)
    monkeypatch.setenv("CASBEAM_CACHE_DIR", str(tmp_path))
    assert not _store.enabled() and _store.cache_dir() == tmp_path
    monkeypatch.setenv("CASBEAM_CACHE_DIR", "off")
    monkeypatch.setenv("CASBEAM_COMPILE", "1")
    assert _store.cache_dir() is None and not _store.enabled()
    monkeypatch.delenv("CASBEAM_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert _store.cache_dir() == tmp_path / "xdg" / "casbeam"
    a = _solve(2.0)._impl.prob
    b = solve_elastica(BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS, n_intervals=4,
                       adaptive=False, tol_position=1e-3)._impl.prob
    assert _store.key(a, "warm2") != _store.key(b, "warm2") != _store.key(b, "warm1")
    rod = TaperedBeam.from_profile(1.0, lambda s: 0.01 - 0.004 * s, 70e9, 2700.0)
    c = solve_elastica(rod, tip_force=(0.0, -1.0), n_intervals=2, adaptive=False,
                       tol_position=1e-3)._impl.prob
    assert _store.key(c, "warm2") is None
    # a tube nests its solid profile's key: a callable one is an object id there too
    tube = TaperedBeam.from_profile(1.0, lambda s: 0.01 - 0.004 * s, 70e9, 2700.0, wall=1e-3)
    t = solve_elastica(tube, tip_force=(0.0, -1.0), n_intervals=2, adaptive=False,
                       tol_position=1e-3)._impl.prob
    assert t.key[0][1][0] == "callable" and _store.key(t, "cold") is None
    assert not list(tmp_path.rglob("*.so"))


def test_compiled_warm_function_equals_the_vm_and_survives_a_corrupt_library(monkeypatch,
                                                                            tmp_path):
    # opt-in (CASBEAM_COMPILE=1): the warm solve's one-call function as generated C,
    # compiled in the background, loaded with casadi.external.  The same operations in the
    # same order (no fused multiply-adds): every field, the Hessian and the estimate equal
    # the virtual machine's bit for bit.  A corrupt library fails its checksum, is deleted
    # and rebuilt, and the solve runs on the virtual machine meanwhile
    import shutil
    import time
    from casbeam.elastica import _store, _warm
    if shutil.which("cc") is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("CASBEAM_COMPILE", "1")
    monkeypatch.setenv("CASBEAM_CACHE_DIR", str(tmp_path))
    kw = dict(tip_mass=paper.TIP_MASS, n_intervals=2, degree=3, adaptive=False,
              tol_position=1e-3)
    base = solve_elastica(BEAM, cable=paper.cable(2), **kw)
    prob = base._impl.prob
    prob.__dict__.pop("_warm_fns", None)
    c2 = paper.cable(2, tension=paper.cable(2).tension + 0.01)
    try:
        vm = solve_elastica(BEAM, cable=c2, initial=base, **kw)
        fn = _warm.warm_function(prob, 2)
        assert not fn.compiled and vm._impl._hess is not None   # the one-call path ran
        t0 = time.time()
        while not fn.compiled and time.time() - t0 < 240:
            time.sleep(0.5)
            fn._next_check = 0.0
            fn.try_compiled()
        assert fn.compiled, "the background compile did not finish in 240 s"
        cm = solve_elastica(BEAM, cable=c2, initial=base, **kw)
        for f in _FIELDS:
            np.testing.assert_array_equal(getattr(cm, f), getattr(vm, f), err_msg=f)
        np.testing.assert_array_equal(cm._impl.reduced_hessian(), vm._impl.reduced_hessian())
        assert cm.error_estimate.tip == vm.error_estimate.tip
        # corrupt the library: the checksum fails, it is deleted, the VM answers.  (A new
        # file renamed over it, as casbeam itself writes: truncating a mapped library in
        # place would crash every process that has it loaded, SIGBUS)
        so = _store._paths(tmp_path, _store.key(prob, "warm2"))[0]
        bad = so.with_suffix(".bad")
        bad.write_bytes(so.read_bytes()[:1000])
        bad.replace(so)
        prob.__dict__.pop("_warm_fns", None)
        again = solve_elastica(BEAM, cable=c2, initial=base, **kw)
        assert not _warm.warm_function(prob, 2).compiled
        np.testing.assert_array_equal(again.x, vm.x)
    finally:
        prob.__dict__.pop("_warm_fns", None)
        for c in _store._children:
            c.wait(timeout=240)


def _wait_for_compiles():
    from casbeam.elastica import _store
    for c in _store._children:
        c.wait(timeout=240)


def _fresh_meshes(monkeypatch):
    # as in a new process: no mesh built (the solver's last-mesh shortcut included)
    from casbeam.elastica import _collocation, _solve
    monkeypatch.setattr(_collocation, "_PROBLEMS", {})
    monkeypatch.setattr(_solve, "_LAST_MESH", [None])


def _cold_solve(**extra):
    # a small mesh of its own (compiles in about 2 s), cold: follow_path, Newton, estimate
    return solve_elastica(BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS, n_intervals=2,
                          degree=3, adaptive=False, tol_position=1e-3, **extra)


def test_compiled_cold_path_equals_the_vm_without_building_the_mesh(monkeypatch, tmp_path):
    # opt-in (CASBEAM_COMPILE=1): the first solve of a mesh whose library is cached loads
    # the compiled cold functions and runs the root finder's loop in Python (._cold)
    # instead of building the SX problem.  Same iterations; the solution agrees with the
    # virtual machine's to k eps cond(J) (measured: bit for bit, the same operations in
    # the same order).  What the library does not hold (sensitivities, a warm re-solve)
    # builds the SX problem on first use and agrees as well
    import shutil
    from casbeam.elastica import _cold
    if shutil.which("cc") is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("CASBEAM_COMPILE", "1")
    monkeypatch.setenv("CASBEAM_CACHE_DIR", str(tmp_path))
    _fresh_meshes(monkeypatch)
    try:
        vm = _cold_solve()
        assert vm._impl.prob._cold is None               # no library yet: the VM, compiled
        _wait_for_compiles()
        _fresh_meshes(monkeypatch)
        cm = _cold_solve()
        prob = cm._impl.prob
        assert prob._cold is not None and prob._deferred and "g" not in prob.__dict__
        # the NumPy matrices came from the cache too: the same bytes, shapes, memory order
        stored = _cold.arrays(prob)
        assert stored and "G_adj" in stored
        for k in stored:
            a, b = np.asarray(getattr(prob, k)), np.asarray(getattr(vm._impl.prob, k))
            assert a.tobytes() == b.tobytes() and a.shape == b.shape and a.dtype == b.dtype \
                and a.flags.f_contiguous == b.flags.f_contiguous, k
        p, w = vm._impl.p, vm._impl.w
        Jw, _ = vm._impl.prob.jacobians(w, p)
        tol = 100 * np.finfo(float).eps * np.linalg.cond(Jw.toarray()) * np.max(np.abs(w))
        assert tol < 1e-6
        np.testing.assert_allclose(cm._impl.w, w, rtol=0, atol=tol)
        assert cm.stats["iterations"] == vm.stats["iterations"]
        assert cm.stats["continuation_steps"] == vm.stats["continuation_steps"]
        assert cm.branch == vm.branch and cm.stable == vm.stable
        np.testing.assert_allclose(cm.error_estimate.tip, vm.error_estimate.tip, rtol=1e-6)
        for f in _FIELDS:
            np.testing.assert_allclose(getattr(cm, f), getattr(vm, f), rtol=0,
                                       atol=tol * BEAM.length * 1e3, err_msg=f)
        # the residual check of the result, on the compiled residual
        assert cm.stats["residual"] <= 1e-10
        # sensitivities: the compiled tangent; a warm re-solve: the SX problem, on demand
        np.testing.assert_allclose(cm.sensitivity("tension").tip, vm.sensitivity("tension").tip,
                                   rtol=1e-8, atol=1e-14)
        c2 = paper.cable(2, tension=paper.cable(2).tension + 0.01)
        kw = dict(tip_mass=paper.TIP_MASS, n_intervals=2, degree=3, adaptive=False,
                  tol_position=1e-3)
        np.testing.assert_allclose(solve_elastica(BEAM, cable=c2, initial=cm, **kw).tip,
                                   solve_elastica(BEAM, cable=c2, initial=vm, **kw).tip,
                                   rtol=0, atol=1e-12)
        assert not prob._deferred
    finally:
        _wait_for_compiles()


def test_cached_cold_and_warm_solves_build_no_sx_problem(monkeypatch, tmp_path):
    # opt-in (CASBEAM_COMPILE=1), both libraries cached: a fresh mesh's cold solve and the
    # warm re-solves after it (the first one, and the second from the same initial, which
    # adds the Weyl certificate's reference parts) load the compiled functions and never
    # build the SX problem.  They agree with the virtual machine's to k eps cond(J)
    # (measured: bit for bit, the same operations in the same order)
    import shutil
    from casbeam.elastica import _store, _warm
    if shutil.which("cc") is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("CASBEAM_COMPILE", "1")
    monkeypatch.setenv("CASBEAM_CACHE_DIR", str(tmp_path))
    # the one-call path answers where its two Newton steps converge and the estimate is
    # below a tenth of the tolerance (this coarse mesh: a small step, a loose tolerance)
    kw = dict(tip_mass=paper.TIP_MASS, n_intervals=2, degree=3, adaptive=False,
              tol_position=1e-2 * BEAM.length)
    c2 = paper.cable(2, tension=paper.cable(2).tension + 1e-3)
    _fresh_meshes(monkeypatch)
    try:
        vm = _cold_solve()
        vm_warm = [solve_elastica(BEAM, cable=c2, initial=vm, **kw) for _ in range(2)]
        vfn = _warm.warm_function(vm._impl.prob, 2)
        assert not vfn.compiled
        # the layout the cache is checked against, from the dimensions: the built functions'
        assert vfn.expected() == _store.layout([vfn.num.fn, vm._impl.prob._hess_parts_fn])
        _wait_for_compiles()
        _fresh_meshes(monkeypatch)
        cm = _cold_solve()
        prob = cm._impl.prob
        cm_warm = [solve_elastica(BEAM, cable=c2, initial=cm, **kw) for _ in range(2)]
        fn = _warm.warm_function(prob, 2)
        assert fn.compiled and prob._deferred and "g" not in prob.__dict__
        assert "_hess_parts_fn" not in prob.__dict__ and cm._impl._weyl is not None
        p, w = vm._impl.p, vm._impl.w
        Jw, _ = vm._impl.prob.jacobians(w, p)
        tol = 100 * np.finfo(float).eps * np.linalg.cond(Jw.toarray()) * np.max(np.abs(w))
        assert tol < 1e-6
        for a, b in zip(cm_warm, vm_warm):
            assert a._impl._hess_parts is not None       # the one-call path answered
            np.testing.assert_allclose(a._impl.w, b._impl.w, rtol=0, atol=tol)
            for f in _FIELDS:
                np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=0,
                                           atol=tol * BEAM.length * 1e3, err_msg=f)
            assert a.stats["iterations"] == b.stats["iterations"]
            assert a.stable == b.stable and a.branch == b.branch
            np.testing.assert_allclose(a.error_estimate.tip, b.error_estimate.tip, rtol=1e-6)
        np.testing.assert_allclose(cm._impl._weyl[2], vm._impl._weyl[2], rtol=0,
                                   atol=tol * 1e3)
    finally:
        _wait_for_compiles()


def test_compiled_cold_path_falls_back_on_a_corrupt_library_or_no_compiler(monkeypatch,
                                                                           tmp_path):
    # a library that fails its checksum is deleted and the mesh built on the VM (same
    # numbers); without a compiler (CC=/nonexistent) nothing is compiled and the VM answers
    import shutil
    from casbeam.elastica import _cold, _store
    if shutil.which("cc") is None:
        pytest.skip("no C compiler")
    monkeypatch.delenv("CASBEAM_COMPILE", raising=False)
    _fresh_meshes(monkeypatch)
    ref = _cold_solve()                                 # the default path
    monkeypatch.setenv("CASBEAM_COMPILE", "1")
    monkeypatch.setenv("CASBEAM_CACHE_DIR", str(tmp_path / "nocc"))
    monkeypatch.setenv("CC", "/nonexistent")
    _fresh_meshes(monkeypatch)
    before = list(_store._children)
    sol = _cold_solve()
    assert sol._impl.prob._cold is None and _store._children == before
    assert not list((tmp_path / "nocc").glob("*.so"))
    np.testing.assert_array_equal(sol._impl.w, ref._impl.w)
    monkeypatch.delenv("CC")
    monkeypatch.setenv("CASBEAM_CACHE_DIR", str(tmp_path))
    _fresh_meshes(monkeypatch)
    try:
        _cold_solve()
        _wait_for_compiles()
        so = _store._paths(tmp_path, _store.key(sol._impl.prob, _cold.LIBRARY))[0]
        assert so.exists()
        bad = so.with_suffix(".bad")          # renamed over it, as casbeam writes (SIGBUS)
        bad.write_bytes(so.read_bytes()[:2000] + b"garbage")
        bad.replace(so)
        arrays = _store.path(sol._impl.prob, _cold.LIBRARY, ".arrays")
        raw = bytearray(arrays.read_bytes())
        raw[-3] ^= 1                            # one bit of the stored matrices: the CRC fails
        arrays.with_suffix(".bad").write_bytes(bytes(raw))
        arrays.with_suffix(".bad").replace(arrays)
        assert _cold.arrays(sol._impl.prob) is None
        _fresh_meshes(monkeypatch)
        again = _cold_solve()
        assert again._impl.prob._cold is None           # checksum failed: the VM
        assert arrays.exists() and _cold.arrays(again._impl.prob) is not None   # stored anew
        np.testing.assert_array_equal(again._impl.w, ref._impl.w)
    finally:
        _wait_for_compiles()


def test_generated_qr_fails_where_the_vm_fails(tmp_path):
    # CasADi's QR solver raises on a singular matrix (an R diagonal entry below 1e-12); its
    # generated C does not test and returns the overflowed solve.  The store adds the test
    # to the generated code, so a compiled function fails where the virtual machine does
    # (the compiled cold path then hands the call to the VM, which raises as before)
    import shutil
    import subprocess
    from casbeam.elastica import _store
    cc = shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    A, b = ca.MX.sym("A", 2, 2), ca.MX.sym("b", 2)
    lin = ca.Linsol("test_qr", "qr", ca.Sparsity.dense(2, 2))
    f = ca.Function("qr_solve", [A, b], [lin.solve(A, b)])
    cg = ca.CodeGenerator("qr_solve.c", {"with_header": False})
    cg.add(f)
    cg.generate(str(tmp_path) + "/")
    c_file, so = tmp_path / "qr_solve.c", tmp_path / "qr_solve.so"
    assert _store._singular_checks(c_file)
    assert "if (casadi_qr_singular(0, 0, " in c_file.read_text()
    subprocess.run([cc, *_store.CFLAGS, str(c_file), "-o", str(so), "-lm"], check=True)
    ext = ca.external("qr_solve", str(so))
    good = (ca.DM([[2.0, 1.0], [1.0, 3.0]]), ca.DM([1.0, 2.0]))
    np.testing.assert_array_equal(ext(*good).full(), f(*good).full())
    singular = (ca.DM([[1.0, 2.0], [2.0, 4.0]]), ca.DM([1.0, 2.0]))
    for fn in (f, ext):
        with pytest.raises(RuntimeError):
            fn(*singular)


def test_warm_result_sets_the_attributes_of_init():
    # the one-call warm solve builds its CollocationImpl without __init__ (issue 21): it
    # must set exactly the attributes __init__ sets, so a field added to __init__ later
    # cannot be missing from warm results
    from casbeam.elastica._impl import CollocationImpl
    sol = _solve(2.0)
    impl = sol._impl
    ref = CollocationImpl(impl.prob, impl.w, impl.p)
    fast = CollocationImpl._warm_result(impl.prob, impl.w, impl.p, impl.scale, impl.Xp, None,
                                        None, None, None, None)
    assert set(fast.__dict__) == set(ref.__dict__)
    np.testing.assert_array_equal(fast.scale, ref.scale)


def test_dataclass_constructor_equals_the_generated_init():
    # _warm._constructor fills a frozen dataclass's dict at once; it must give the object the
    # generated __init__ gives, call the default factories anew for every object, and hand
    # any other call (a wrong number of values) to the generated __init__, which raises
    import dataclasses
    from casbeam.elastica import _warm
    from casbeam.elastica._results import ElasticaSolution

    @dataclasses.dataclass(frozen=True)
    class Box:
        a: float
        b: np.ndarray
        c: dict = dataclasses.field(default_factory=dict)

    make = _warm._constructor(Box)
    x, y = make(1.0, np.ones(2)), Box(1.0, np.ones(2))
    assert x.__dict__.keys() == y.__dict__.keys() and x.a == y.a and x.c == {}
    assert make(1.0, None).c is not make(1.0, None).c
    with pytest.raises(TypeError):
        make(1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        x.a = 2.0

    @dataclasses.dataclass(frozen=True)
    class Checked:
        a: float

        def __post_init__(self):
            raise ValueError("checked")

    assert _warm._constructor(Checked) is Checked       # a __post_init__ must run
    base = _solve(paper.cable(2).tension)
    warm = _solve(paper.cable(2).tension + 0.01, initial=base)
    names = [f.name for f in dataclasses.fields(ElasticaSolution)]
    again = _warm._new_solution(*[getattr(warm, n) for n in names[:-1]])
    assert list(again.__dict__) == names and again._cache == {}


def _stable_cases(rng, nc=12):
    """Random (H0 parts, H parts, bending) straddling the Weyl certificate's threshold."""
    A = rng.standard_normal((nc, nc))
    B = A @ A.T / nc + 0.5 * np.eye(nc)
    v0, d0, k0 = rng.standard_normal(nc), rng.standard_normal(nc) * 0.1, abs(rng.normal())
    H0 = B + k0 * np.outer(v0, v0) + np.diag(d0)
    scale = rng.choice([1e-3, 1e-2, 0.1, 0.3, 1.0]) * np.linalg.eigvalsh(H0)[0]
    v = v0 + scale * rng.standard_normal(nc) / np.sqrt(nc)
    d = d0 + scale * rng.standard_normal(nc)
    k = abs(k0 + scale * rng.normal())
    return B, (v0, d0, k0, H0), (v, d, k)


def test_weyl_certificate_is_rigorous_and_tight():
    # _stable_near may answer True only where the Hessian is positive definite (a wrong
    # sign or norm in the rank-two bound certifies indefinite matrices among these draws,
    # half of which are indefinite or near it), and its bound of |H - H0|_2 must be the
    # exact norm of the rank-two part up to its stated rounding allowance (1e-6 of k v.v
    # + k0 v0.v0) plus the diagonal's max: a loose bound would still be rigorous but would
    # leave every solve to the Cholesky test
    from casbeam.elastica import _warm
    rng = np.random.default_rng(21)
    certified = indefinite = 0
    for _ in range(400):
        B, (v0, d0, k0, H0), (v, d, k) = _stable_cases(rng)
        H = B + k * np.outer(v, v) + np.diag(d)
        lam0, lam = np.linalg.eigvalsh(H0)[0], np.linalg.eigvalsh(H)[0]
        weyl = [v @ v, v0 @ v0, v @ v0, np.abs(d - d0).max()]
        ok = _warm._stable_near((lam0, k0, None), k, weyl)
        certified += ok
        indefinite += lam <= 0
        if ok:
            assert lam > 0
        R = k * np.outer(v, v) - k0 * np.outer(v0, v0)
        exact = np.abs(np.linalg.eigvalsh(R)).max()
        allowance = 1e-6 * (k * (v @ v) + k0 * (v0 @ v0))
        # the certificate is lam0 - bound > 0, with bound = rank2 + max|d - d0|: probe it
        # at lam0 = exact + diag (+-): tight means just above it passes, below fails
        diag = weyl[3]
        above = exact + diag + 2 * allowance + 1e-12
        below = exact + diag - 1e-9 * (1 + exact)
        assert _warm._stable_near((above, k0, None), k, weyl)
        assert not _warm._stable_near((below, k0, None), k, weyl)
    assert certified >= 50 and indefinite >= 20, (certified, indefinite)


def test_reused_initial_is_certified_stable_without_cholesky():
    # the second warm solve from one initial knows the initial's lowest eigenvalue: the
    # one call's parts certify stability (no Hessian formed, no Cholesky test), and the
    # solution equals the general path's bit for bit (the Hessian, formed later from the
    # same parts, and its lowest eigenvalue too)
    t0 = paper.cable(2).tension
    base = _solve(t0)
    first = _solve(t0 + 0.01, initial=base)
    assert first.stats["iterations"] <= 3           # the one call answered
    assert first._impl._hess is not None           # first use: the Cholesky test ran
    second = _solve(t0 - 0.01, initial=base)
    assert base._impl._weyl[0] > 0 and second._impl._hess is None
    assert second._impl._stable is True
    slow = _general_path(lambda: _solve(t0 - 0.01, initial=base))
    for f in _FIELDS:
        np.testing.assert_array_equal(getattr(second, f), getattr(slow, f), err_msg=f)
    np.testing.assert_array_equal(second._impl.reduced_hessian(), slow._impl.reduced_hessian())
    assert second.stable and second.stability_margin == slow.stability_margin


def test_mesh_and_option_caches_follow_the_inputs():
    # validation once per object (issue 21): the last mesh is reused by identity of the rod
    # and of the validated options; other options or another rod must get their own mesh
    t0 = paper.cable(2).tension
    base = _solve(t0)
    coarse = solve_elastica(BEAM, cable=paper.cable(2, tension=t0 + 0.01),
                            tip_mass=paper.TIP_MASS, initial=base, n_intervals=4,
                            adaptive=False, tol_position=1e-3)
    assert coarse._impl.prob.N == 4
    again = _solve(t0 + 0.02, initial=base)
    assert again._impl.prob is base._impl.prob and again._impl.prob.N == 8
    from casbeam import TaperedBeam
    other = TaperedBeam(BEAM.length, BEAM.d_root, BEAM.d_tip, BEAM.E, BEAM.rho)
    sol = solve_elastica(other, cable=paper.cable(2, tension=t0 + 0.02),
                         tip_mass=paper.TIP_MASS, initial=base)
    np.testing.assert_array_equal(sol.tip, again.tip)
    with pytest.raises(ValueError, match="degree"):
        solve_elastica(BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS, degree=40)


# -- the first solve of a mesh (issue 21) ------------------------------------------------------
def test_root_finders_given_the_condensed_jacobian_iterate_bit_for_bit_as_self_built():
    # the mesh hands its SX Jacobian of gz to the root finders ("jacobian_function", 5-6 ms
    # of the build each) instead of letting them differentiate gz again: the same
    # expression, so the same iterates, residual and iteration count from any start
    from casbeam.elastica._numeric import _Numeric

    sol = _solve(3.0)
    prob, w, p = sol._impl.prob, sol._impl.w, sol._impl.p
    solver, gz_aux, opts = prob._rf_args
    assert "jacobian_function" in opts
    plain = {k: v for k, v in opts.items() if k != "jacobian_function"}
    own = {"short": (prob._rf_short_num, _Numeric(ca.rootfinder("a", solver, gz_aux,
                                                                 {**plain, "max_iter": 8}))),
           "full": (prob._rf_num, _Numeric(ca.rootfinder("b", solver, gz_aux, plain)))}
    rng = np.random.default_rng(21)
    for k in range(24):
        w0 = w + rng.normal(0.0, 10.0 ** rng.uniform(-8, -0.5), w.size)
        q = p.copy()
        q[-2] = rng.uniform(0.2, 1.0)             # the load factor: other equilibria too
        for given, built in own.values():
            za, ra = given(w0[prob.z_idx], q)
            zb, rb = built(w0[prob.z_idx], q)
            np.testing.assert_array_equal(za, zb)
            np.testing.assert_array_equal(ra, rb)
            assert given.stats()["iter_count"] == built.stats()["iter_count"]


def test_a_plain_cold_solve_builds_none_of_the_lazy_functions():
    # what a cold solve does not evaluate is built on first use (about 15 ms of a new mesh's
    # build); a cold solve on a fresh mesh must not trigger it, and building it afterwards
    # changes no number of a later solve
    from casbeam.elastica import _collocation

    beam = BEAM
    kw = dict(cable=paper.cable(2), tip_mass=paper.TIP_MASS, n_intervals=7)   # a fresh mesh
    _collocation._PROBLEMS.clear()
    a = solve_elastica(beam, **kw)
    prob = a._impl.prob
    assert prob.N == 7
    built = [name for name in _collocation.Collocation._LAZY if name in prob.__dict__]
    assert built == [], built
    for name in _collocation.Collocation._LAZY:
        getattr(prob, name)
    b = solve_elastica(beam, **kw)
    np.testing.assert_array_equal(a._impl.w, b._impl.w)
    assert a.stability_margin == b.stability_margin
    assert a.error_estimate.tip == b.error_estimate.tip


def test_numeric_call_keeps_converted_arguments_alive():
    # _Numeric hands CasADi raw pointers: an argument it converts (a list, a strided view)
    # must live until the evaluation. Before the fix the first converted copy was freed when
    # the loop moved on, and 2x + y came out wrong on every one of these calls (exact
    # arithmetic in both: the comparison is bitwise)
    from casbeam.elastica._numeric import _Numeric

    n = 2000
    x, y = ca.SX.sym("x", n), ca.SX.sym("y", n)
    f = _Numeric(ca.Function("f", [x, y], [2 * x + y]))
    rng = np.random.default_rng(0)
    for _ in range(20):
        a, b = rng.standard_normal(n), rng.standard_normal(2 * n)[::2]
        np.testing.assert_array_equal(f(a.tolist(), b)[0], 2 * a + b)


def test_deferred_names_are_exactly_what_the_symbolic_build_sets():
    # a mesh served by the compiled cache builds its SX problem when one of _SYMBOLIC's
    # names is asked for; a name the build sets but the list misses would raise
    # AttributeError on a cached mesh only (so a test on the VM path would never see it)
    from casbeam.elastica import _collocation

    prob = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), n_intervals=5)._impl.prob
    built = _collocation._SYMBOLIC | set(_collocation.Collocation._LAZY)
    fresh = object.__new__(_collocation.Collocation)
    fresh.__dict__.update({k: v for k, v in prob.__dict__.items() if k not in built})
    fresh._cold = None
    before = set(fresh.__dict__)
    fresh._symbolic()
    assert set(fresh.__dict__) - before == set(_collocation._SYMBOLIC) - before
