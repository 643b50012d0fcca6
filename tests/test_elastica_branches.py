"""Cold solves follow the loading path (issue 20): bifurcations, near-bifurcations, folds.

Tolerances: equilibria found along two different load paths (a cold solve and a sweep) are
the same discrete solution, so they agree to Newton's convergence (the residual is 1e-10 on
O(1) nondimensional rows, the solution error about cond(J) * 1e-12 ~ 1e-10); 1e-7 L leaves
room for ill-conditioned Jacobians close to a critical load, and any other equilibrium is
at least 1e-2 L away.
"""

import math
import warnings

import numpy as np
import pytest

from casbeam import Cable, CasbeamWarning, ConvergenceError, NoEquilibriumError, TaperedBeam, \
    solve_elastica, solve_elastica_sweep
from casbeam.elastica import _solve as solve_mod

UNIFORM = TaperedBeam(1.0, 0.01, 0.01, 70e9, 2700.0)
EI_U = float(UNIFORM.EI(0.0))


def _quiet(fn, *a, **kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = fn(*a, **kw)
    return out, caught


def test_issue_example_takes_the_side_the_loading_path_reaches():
    beam = TaperedBeam(length=1.0, d_root=0.01, d_tip=0.005, E=10e9, rho=2000.0)
    EI = 10e9 * math.pi * 0.01**4 / 64
    cable = Cable(anchor=(-0.5, 1e-3), tension=3 * EI)
    sol, caught = _quiet(solve_elastica, beam, cable=cable, gravity=0.0)
    # the issue's reference (and the sweep from zero load): (0.1715, +0.5431)
    assert sol.tip == pytest.approx([0.1715, 0.5431], abs=1e-4)
    assert sol.stable and "zero-load branch" in sol.branch
    assert not any("bifurcation of a mirror" in str(w.message) for w in caught)
    sw, _ = _quiet(solve_elastica_sweep, beam, np.linspace(0.0, 3 * EI, 61), cable=cable,
                   gravity=0.0)
    assert np.max(np.abs(sw.tip[-1] - sol.tip)) < 1e-7


def _campaign(n, seed):
    """Near-bifurcation cases: taper 0.3-1, imperfection +-1e-9..1e-2 L, a cable anchored
    behind the clamp (1.2-3 times the buckling load) or a dead axial load (1.2-20 times),
    the buckling load found numerically."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        taper = rng.uniform(0.3, 1.0)
        beam = TaperedBeam(1.0, 0.01, 0.01 * taper, 70e9, 2700.0)
        eps = float(np.exp(rng.uniform(np.log(1e-9), np.log(1e-2))) * rng.choice([-1, 1]))
        kind = "cable" if k % 2 == 0 else "dead"
        # behind the clamp, a cable folds the rod onto its anchor beyond about 3x
        top = 3.0 if kind == "cable" else 20.0
        factor = float(np.exp(rng.uniform(np.log(1.2), np.log(top))))
        out.append((beam, kind, eps, factor, float(rng.uniform(-0.8, -0.3))))
    return out


def _loads(beam, kind, eps, P, ax):
    if kind == "cable":
        return dict(cable=Cable((ax, eps), P), gravity=0.0)
    return dict(tip_force=(-P, eps * P), gravity=0.0)


def _critical(beam, kind, ax):
    """Load where the straight rod (perfect problem) loses stability, by bisection of the
    stability margin of continuation='never' solves (the straight state is exact there)."""
    lo, hi = 0.0, 50.0 * float(beam.EI(beam.length))
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        sol, _ = _quiet(solve_elastica, beam, continuation="never", adaptive=False,
                        check_stability=False, **_loads(beam, kind, 0.0, mid, ax))
        lo, hi = (mid, hi) if sol.stability_margin > 0 else (lo, mid)
    return hi


@pytest.mark.parametrize("case", range(16))
def test_near_bifurcation_campaign_cold_equals_path_from_zero(case):
    beam, kind, eps, factor, ax = _campaign(16, 20260120)[case]
    Pc = _critical(beam, kind, ax)
    P = factor * Pc
    sol, caught = _quiet(solve_elastica, beam, **_loads(beam, kind, eps, P, ax))
    assert sol.stable, sol.branch
    # the side: the linear response at a third of the critical load deflects the rod to the
    # side of the imperfection (unique, stable equilibrium); the cold solve keeps that side
    pre, _ = _quiet(solve_elastica, beam, **_loads(beam, kind, eps, Pc / 3, ax))
    side = np.sign(np.mean(pre.psi))
    assert side != 0
    assert np.sign(np.mean(sol.psi)) == side, (kind, eps, factor, sol.branch)
    # and it equals the load followed from zero in small steps (a sweep)
    if kind == "cable":
        sw, _ = _quiet(solve_elastica_sweep, beam, np.linspace(0.0, P, 81),
                       cable=Cable((ax, eps), P), gravity=0.0)
        assert np.max(np.abs(sw.tip[-1] - sol.tip)) < 1e-7 * beam.length, sw.branch
    assert not any(issubclass(w.category, CasbeamWarning) and "mirror" in str(w.message)
                   for w in caught)


def test_symmetric_bifurcation_picks_up_warns_and_branch_selects_the_mirror():
    loads = dict(tip_force=(-3.0 * EI_U, 0.0), gravity=0.0)
    with pytest.warns(CasbeamWarning, match="branch='down'"):
        up = solve_elastica(UNIFORM, **loads)
    assert up.stable and up.tip[1] > 0.1 and "buckled 'up'" in up.branch
    down, caught = _quiet(solve_elastica, UNIFORM, branch="down", **loads)
    assert not any("mirror" in str(w.message) for w in caught)
    assert down.tip == pytest.approx([up.tip[0], -up.tip[1]], abs=1e-9)
    assert "buckled 'down'" in down.branch
    with pytest.raises(ValueError, match="branch must be one of"):
        solve_elastica(UNIFORM, branch="left", **loads)


def test_false_limit_point_of_a_coarse_mesh_is_refined_away(monkeypatch):
    # a fold reported on the coarse meshes only (as the issue's 0.10 / 0.36 / 0.71 at 8 / 32
    # / 64 intervals): the solve refines, reaches the load, and equals the reference
    beam = TaperedBeam(1.0, 0.01, 0.006, 70e9, 2700.0)
    kw = dict(cable=Cable((0.3, -0.8), 4.0 * float(beam.EI(0.0))), tip_mass=0.05)
    ref = solve_elastica(beam, **kw)
    real = solve_mod.follow_path
    seen = []

    def fake(prob, *a, **k):
        seen.append(prob.N)
        if prob.N < 32:
            err = NoEquilibriumError("no equilibrium: fake fold", load_factor=0.1 * prob.N / 8)
            err.reason = "fold"
            raise err
        return real(prob, *a, **k)

    monkeypatch.setattr(solve_mod, "follow_path", fake)
    sol = solve_elastica(beam, **kw)
    assert seen == [8, 16, 32]
    assert np.max(np.abs(sol.tip - ref.tip)) < 1e-9 * beam.length
    assert sol.stats["path_intervals"] == 32


def test_confirmed_fold_says_where_and_on_which_meshes(monkeypatch):
    beam = TaperedBeam(1.0, 0.01, 0.006, 70e9, 2700.0)

    def fold(prob, *a, **k):
        err = NoEquilibriumError("no equilibrium: the load path from zero load turns back at "
                                 "a limit point at load factor 0.5", load_factor=0.5)
        err.reason = "fold"
        raise err

    monkeypatch.setattr(solve_mod, "follow_path", fold)
    with pytest.raises(NoEquilibriumError, match="confirmed on meshes of 8 and 16") as err:
        solve_elastica(beam, tip_force=(0.0, -1.0))
    assert err.value.load_factor == 0.5


def test_anchor_end_is_reported_as_the_anchor():
    # the paper's anchor pulls the tip onto itself near 26.4 N (tests/test_elastica_fuzz.py)
    from casbeam import paper
    with pytest.raises(NoEquilibriumError, match="tip reaches the cable anchor") as err:
        solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(6, 100.0), tip_mass=0.015)
    assert 0.2 < err.value.load_factor < 0.3 and err.value.reason == "anchor"


def test_continuation_never_is_labelled_as_not_following_the_path():
    sol, _ = _quiet(solve_elastica, UNIFORM, tip_force=(0.0, -1.0), continuation="never")
    assert "not followed" in sol.branch


# -- dead tip loads: the cold solve follows the load from zero (issue 20) ---------------------
def _dead_critical(beam):
    """Buckling load of the perfect problem under an axial dead tip load: bisection of the
    stability margin of the exactly straight state (continuation='never' keeps it), 40
    halvings of a bracket of 10 E I_root / L^2, so to ~1e-10 of the load: far below the knee
    of the smallest imperfection's path (|eps|^(2/3) ~ 1e-6 of the load).  Within ~1e-11 of
    the critical load the Jacobian is singular to round-off (the solve says so): there the
    midpoint is the critical load."""
    lo, hi = 0.0, 10.0 * float(beam.EI(0.0)) / beam.length**2

    def margin(P):
        sol, _ = _quiet(solve_elastica, beam, tip_force=(-P, 0.0), gravity=0.0,
                        continuation="never", adaptive=False, check_stability=False)
        return sol.stability_margin

    assert margin(hi) < 0 < margin(lo)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        try:
            lo, hi = (mid, hi) if margin(mid) > 0 else (lo, mid)
        except ConvergenceError as err:
            assert "singular collocation Jacobian" in str(err)
            return mid
    return 0.5 * (lo + hi)


def _dead_reference(beam, eps, P, Pc):
    """The loading path from zero, followed in this test's own loop of warm starts (not the
    path code): load factors graded toward the critical fraction tc = Pc / P with the
    scale of an imperfect pitchfork's knee, |eps|^(2/3) of the load (the stable branch
    bends there; steps of 0.2 knees resolve it, and steps 30 % of the distance to tc
    elsewhere).  Every state on the way must be stable: the loop did not step onto the
    unstable near-straight branch or the mirror image."""
    tc, knee = Pc / P, abs(eps) ** (2.0 / 3.0)
    k = np.arange(int(math.log(1.0 / knee) / math.log(1.3)) + 2)
    offsets = np.concatenate([-knee * 1.3 ** k[::-1], knee * np.linspace(-1.0, 3.0, 21),
                              3.0 * knee * 1.3 ** k])
    ts = tc * (1.0 + offsets)
    ts = np.unique(np.concatenate([ts[(ts > 0) & (ts < 1)], [1.0]]))
    prev = None
    for t in ts:
        prev, _ = _quiet(solve_elastica, beam, tip_force=(-t * P, t * eps * P), gravity=0.0,
                         initial=prev)
        assert prev.stable, (t, tc, eps)
    return prev


def _branch_warned(caught):
    return any(issubclass(w.category, CasbeamWarning) and "bifurcation" in str(w.message)
               for w in caught)


def test_issue_dead_load_example_follows_the_load_from_zero():
    # 1.62x the buckling load, tip force y = +4.944e-4 of the axial load: y is up, so the
    # imperfection deflects the rod up before the critical load and the path stays up.
    # The cold solve went down (0.4604, -0.6640), stable and unwarned: past the margin's
    # dip, a long step's predictor converged to the stable mirror image
    beam = TaperedBeam(1, 0.01, 0.005314439786251011, 70e9, 2700)
    P, eps = 62.1747, 4.944e-4
    sol, caught = _quiet(solve_elastica, beam, tip_force=(-P, eps * P), gravity=0.0)
    ref = _dead_reference(beam, eps, P, _dead_critical(beam))
    assert ref.tip[1] > 0.6
    assert sol.stable and not _branch_warned(caught)
    assert np.max(np.abs(sol.tip - ref.tip)) < 1e-7 * beam.length, sol.branch


def _dead_campaign(n, seed):
    """Dead axial tip loads with a transverse imperfection: taper 0.3-1, imperfection
    +-1e-9..1e-2 (of the axial load, log-uniform, random sign), 1-20x the buckling load."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        beam = TaperedBeam(1.0, 0.01, 0.01 * rng.uniform(0.3, 1.0), 70e9, 2700.0)
        eps = float(np.exp(rng.uniform(np.log(1e-9), np.log(1e-2))) * rng.choice([-1, 1]))
        out.append((beam, eps, float(np.exp(rng.uniform(0.0, np.log(20.0))))))
    return out


@pytest.mark.parametrize("case", range(12))
def test_dead_load_campaign_cold_equals_the_load_followed_from_zero(case):
    beam, eps, factor = _dead_campaign(12, 7)[case]
    Pc = _dead_critical(beam)
    P = factor * Pc
    sol, caught = _quiet(solve_elastica, beam, tip_force=(-P, eps * P), gravity=0.0)
    if _branch_warned(caught):
        return                      # a flagged branch choice is allowed (none expected)
    ref = _dead_reference(beam, eps, P, Pc)
    # the side of the imperfection: y is up, a transverse force eps P deflects to sign(eps)
    assert np.sign(ref.tip[1]) == np.sign(eps)
    assert sol.stable, sol.branch
    assert np.max(np.abs(sol.tip - ref.tip)) < 1e-7 * beam.length, (eps, factor, sol.branch)


# -- a state exactly at a critical load (issue 20) ---------------------------------------------
def test_equilibrium_exactly_at_a_bifurcation_raises_a_casbeam_error():
    # the straight rod at (to round-off) its buckling tension: J is singular (cond 1e15),
    # CasADi's QR refused the estimate's adjoint solve and a bare RuntimeError escaped
    beam = TaperedBeam(1, 0.01, 0.009592446353939115, 70e9, 2700)
    cable = Cable((-0.32811786100718454, 0), 195.14903721522)
    for kw in (dict(continuation="never", adaptive=False, check_stability=False), {}):
        with pytest.raises(ConvergenceError, match="singular collocation Jacobian") as err:
            _quiet(solve_elastica, beam, cable=cable, gravity=0.0, **kw)
        assert "move them slightly off it" in err.value.hint
    # 1e-6 below it the straight rod is a regular, stable equilibrium (margin ~ 2.5e-6)
    sol, _ = _quiet(solve_elastica, beam, cable=cable.replace(tension=cable.tension
                                                              * (1 - 1e-6)), gravity=0.0)
    assert sol.stable and abs(sol.tip[1]) < 1e-12 and sol.stability_margin > 0
    # a warm start from there onto the critical tension: the one-call Newton's QR (taken
    # even when no step is needed) refused the singular J with a bare RuntimeError; the root
    # finder continues instead, and the straight rod, an exact equilibrium, is returned
    for kw in ({}, dict(continuation="never")):
        warm, _ = _quiet(solve_elastica, beam, cable=cable, gravity=0.0, initial=sol, **kw)
        assert warm.tip[0] == pytest.approx(1.0, abs=1e-12) and abs(warm.tip[1]) < 1e-12
        assert abs(warm.stability_margin) < 1e-6       # neutral: at the critical load
