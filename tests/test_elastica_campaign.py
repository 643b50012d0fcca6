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

from _elastica_reference import Rod

SEED = 20261215
N_RANDOM = 40


def _random_rods(n, seed):
    """Rods across the issue's ranges: length 0.3-3 m, root 2-20 mm, taper 0.1-1,
    E 1-200 GPa, tip mass 0-0.1 kg, cable anywhere, tip force and moment."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        L = rng.uniform(0.3, 3.0)
        d0 = math.exp(rng.uniform(math.log(2e-3), math.log(20e-3)))
        d1 = d0 * rng.uniform(0.1, 1.0)
        E = math.exp(rng.uniform(math.log(1e9), math.log(200e9)))
        rho = rng.uniform(1000.0, 8000.0)
        EI0 = E * math.pi * d0**4 / 64
        EIt = E * math.pi * d1**4 / 64
        m = rng.uniform(0.0, 0.1) if rng.random() < 0.7 else 0.0
        f = tuple(rng.normal(0.0, 1.0, 2) * EI0 / L**2) if rng.random() < 0.5 else (0.0, 0.0)
        M = rng.uniform(-6, 6) * EIt / L if rng.random() < 0.5 else 0.0
        cable = None
        if rng.random() < 0.6:
            while True:
                a = rng.uniform(-1.5, 1.5, 2) * L
                if math.hypot(a[0] - L, a[1]) > 0.2 * L:
                    break
            cable = (tuple(a), rng.uniform(0.0, 5.0) * EI0 / L**2)
        out.append(dict(L=L, d0=d0, d1=d1, E=E, rho=rho, m=m, f=f, M=M, cable=cable))
    return out


def _extreme_rods():
    """Off the happy path on purpose: heavy hanging rods (self weight up to ~1e3 EI/L^2)
    and tip moments that curl the tip through more than one full turn."""
    rods = []
    for L, d0, E, rho in ((3.0, 2e-3, 1e9, 8000.0), (2.5, 2.5e-3, 2e9, 7800.0),
                          (2.8, 3e-3, 1.5e9, 7000.0), (3.0, 4e-3, 1e9, 7500.0)):
        rods.append(dict(L=L, d0=d0, d1=0.5 * d0, E=E, rho=rho, m=0.05, f=(0.0, 0.0), M=0.0,
                         cable=None))
    for kappa, taper in ((7.5, 1.0), (9.0, 0.9), (8.0, 0.8), (12.0, 1.0)):
        L, d0, E = 1.0, 0.01, 70e9
        EI0 = E * math.pi * d0**4 / 64
        rods.append(dict(L=L, d0=d0, d1=taper * d0, E=E, rho=2700.0, m=0.0, f=(0.0, 0.0),
                         M=kappa * EI0 * taper**4 / L, cable=None))
    return rods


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
    return [(r, *_run(r)) for r in _random_rods(N_RANDOM, SEED) + _extreme_rods()]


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
