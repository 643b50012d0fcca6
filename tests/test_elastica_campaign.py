"""Seeded random-rod campaign: default statics against an independent spectral reference.

The reference (``tests/_elastica_reference.py``) shares no code with casbeam: a global
Chebyshev collocation refined until two grids agree on the tip to 1e-12 L.  Every
converged default solve must be within 1e-6 L of it or carry an AccuracyWarning, and the
solution's own error estimate must be within a factor 10 of the true error wherever both
exceed 1e-12 L (below that, both are round-off).
"""

import math
import warnings

import numpy as np
import pytest

from casbeam import AccuracyWarning, Cable, CasbeamError, NoEquilibriumError, TaperedBeam, \
    solve_elastica

from _elastica_reference import Rod, extreme_rods, random_rods

SEED = 20261215
N_RANDOM = 40


def _run(r):
    beam = TaperedBeam(r["L"], r["d0"], r["d1"], r["E"], r["rho"])
    cable = Cable(*r["cable"]) if r["cable"] else None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            sol = solve_elastica(beam, cable=cable, tip_mass=r["m"], tip_force=r["f"],
                                 tip_moment=r["M"])
        except NoEquilibriumError as err:
            sol = err
    flagged = any(issubclass(w.category, AccuracyWarning) for w in caught)
    ref = Rod(r["L"], r["d0"], r["d1"], r["E"], r["rho"], tip_mass=r["m"], tip_force=r["f"],
              tip_moment=r["M"], anchor=r["cable"][0] if r["cable"] else None,
              tension=r["cable"][1] if r["cable"] else 0.0)
    try:
        tip_ref = ref.solve()[0]
    except RuntimeError:
        tip_ref = ref.failed_at      # a float: where the reference's load path ended
    return sol, flagged, tip_ref


@pytest.fixture(scope="module")
def campaign():
    return [(r, *_run(r)) for r in random_rods(N_RANDOM, SEED) + extreme_rods()]


def test_campaign_covers_the_hard_cases(campaign):
    sols = [(r, s) for r, s, _, _ in campaign if not isinstance(s, CasbeamError)]
    assert len(campaign) >= 48
    # heavy hanging rods: the tip hangs (nearly) straight down
    assert sum(abs(s.tip_angle + math.pi / 2) < 0.1 for _, s in sols) >= 4
    # tips rotating beyond a full turn
    assert sum(abs(s.tip_angle) > 2 * math.pi for _, s in sols) >= 3
    # most rods converge; the rest are honest "no equilibrium" answers
    assert len(sols) >= 0.9 * len(campaign)


def test_every_converged_default_solve_is_accurate_or_flagged(campaign):
    checked = 0
    for r, sol, flagged, tip_ref in campaign:
        if isinstance(sol, CasbeamError) or not isinstance(tip_ref, np.ndarray):
            continue
        checked += 1
        err = float(np.hypot(*(sol.tip - tip_ref)))
        # the bar: 1e-6 L (the default tol_position, 1e-8 L, is met with margin)
        assert err <= 1e-6 * r["L"] or flagged, (r, err)
    assert checked >= 0.9 * len(campaign)


def test_error_estimate_within_a_factor_10_of_the_true_error(campaign):
    ratios = []
    for r, sol, _, tip_ref in campaign:
        if isinstance(sol, CasbeamError) or not isinstance(tip_ref, np.ndarray):
            continue
        true = float(np.hypot(*(sol.tip - tip_ref)))
        est = sol.error_estimate.tip
        if true > 1e-12 * r["L"] and est > 1e-12 * r["L"]:
            ratios.append(est / true)
            # factor 10 is the requirement (the adjoint-weighted defect is
            # asymptotically exact; measured ratios are 0.9-1.1 above round-off)
            assert 0.1 < est / true < 10.0, (r, est, true)
    assert len(ratios) >= 20      # the check must actually run on most rods


def test_no_equilibrium_answers_agree_with_the_reference(campaign):
    # where casbeam says "no equilibrium", the independent continuation also ends, at the
    # same load factor (both stop as the tip reaches the anchor: within 1 %)
    n = 0
    for r, sol, _, tip_ref in campaign:
        if isinstance(sol, NoEquilibriumError):
            n += 1
            assert isinstance(tip_ref, float), r
            assert 0.0 < sol.load_factor < 1.0
            assert abs(sol.load_factor - tip_ref) < 0.01 * tip_ref, (sol.load_factor, tip_ref)
            assert "no equilibrium" in str(sol)
    assert n >= 1
