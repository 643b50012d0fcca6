"""The shared evaluations of the calibration (sensitivity/_reuse.py) against the plain path."""

import numpy as np
import pytest

from casbeam import paper, solve_elastica
from casbeam.fem import build_fe_model, fe_matrix_derivatives
from casbeam.sensitivity import _reuse
from casbeam.sensitivity import crossval as cv


@pytest.mark.parametrize("physics", [{}, {"root_translational_stiffness": (np.inf, 2e4, 2e4)}])
def test_tip_terms_equal_the_complex_step(physics):
    # dM / d m_tip and dK / d k assembled directly are the complex step's numbers: both are
    # exact (linear terms), so they agree to rounding of a unit entry
    st = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(3), tip_mass=paper.TIP_MASS)
    model = build_fe_model(st, prestress=True, cable_ground=paper.REPRODUCED_CABLE_GROUND,
                           tip_mass=0.0085, physics=physics)
    for p in ("tip_mass", "cable_stiffness"):
        dK, dM = fe_matrix_derivatives(model, None, {p: 1.0})
        fK, fM = _reuse._tip_directions(model, p)
        np.testing.assert_allclose(fK, dK.toarray(), rtol=0, atol=1e-12)
        np.testing.assert_allclose(fM, dM.toarray(), rtol=0, atol=1e-12)


def test_cache_lives_only_inside_shared():
    assert _reuse._current() is None
    with _reuse.shared():
        with _reuse.shared():             # nested: the same cache
            inner = _reuse._current()
        assert _reuse._current() is inner and inner is not None
    assert _reuse._current() is None


def test_shared_splits_equal_the_plain_computation():
    # Two splits, warm-started from the default split as the report does, with and without
    # the shared evaluations (tight ftol = 1e-8 instead of the report's 1e-4).  The cached
    # statics come from another iterate's warm start instead of a cold continuation, so the
    # frequencies differ at the static solver's tolerance; near the optimum trust-region
    # steps then reduce the cost by amounts of that size and the two paths may stop at
    # different points of the same flat valley.  What is bounded is the cost (the stopping
    # test: relative decrease < ftol) and, through it, the parameters along well-determined
    # directions (~sqrt(ftol) = 1e-4).
    # * (2, 4, 5): both stop at the same point; held-out RMS equal to 2.5e-8 relative.
    # * (1, 2, 6): the assignment phase stops after 5 instead of 10 evaluations at a cost
    #   equal to 1.5e-7 relative, but 5e-4 apart along the cable-spring / clamp-stiffness
    #   trade-off (the clamp's relative 1-sigma is 0.8): held-out 6.3857 vs 6.3872 %
    #   (2.3e-4 relative).  At the report's ftol = 1e-4 the same split moves 6.381 -> 6.387 %,
    #   within the 0.05 % the report's test allows for that scatter.
    start = cv.calibrate_paper(**cv.chosen_options()).result.parameters
    splits = [(1, 2, 6), (2, 4, 5)]
    plain = []
    for sp in splits:       # the plain path: no shared evaluations anywhere
        pc = cv.calibrate_paper(fit_configs=sp, initial=start, ftol=1e-8, **cv.chosen_options())
        plain.append(pc.held_out.rms_percent)
    assert _reuse._current() is None
    fast = cv.split_study(splits=splits, initial=start, ftol=1e-8)
    assert fast[1] == pytest.approx(plain[1], rel=1e-6)
    assert fast[0] == pytest.approx(plain[0], rel=1e-3)
