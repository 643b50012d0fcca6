"""Reproduction of the paper's Table 2 (FE frequencies) and comparison with Table 3 (measured)."""

from __future__ import annotations

import numpy as np
import pytest

import casbeam
from casbeam import paper, reproduction


@pytest.fixture(scope="module")
def tables():
    return {v: reproduction.reproduce_table2(v) for v in paper.VARIANTS}


def test_contract_shapes():
    assert paper.TABLE2.shape == (10, 6) and paper.TABLE3.shape == (10, 6)
    assert np.isnan(paper.TABLE3).sum() == 13  # the paper's (i)-(v) "very close" entries


def test_as_reproduced_matches_table2(tables):
    t = tables["as_reproduced"]
    assert t.shape == (10, 6) and np.all(np.isfinite(t))
    cmp = reproduction.compare_tables(t)
    # independent recomputation of the RMS over all 60 entries
    rms = 100 * np.sqrt(np.mean((t / paper.TABLE2 - 1) ** 2))
    assert cmp.rms_percent == pytest.approx(rms, rel=1e-12) and cmp.n_entries == 60
    # measured 1.675 %; the goal is <= 2 %, 1.8 % leaves room for solver-level changes
    # (elastica tolerance, eigen rounding move it by < 1e-6) but catches any model change
    assert cmp.rms_percent < 1.8
    assert cmp.max_abs_percent < 4.5  # measured 4.27 % (config 2, first in-plane mode)
    # every configuration is reproduced to < 2.6 % RMS (measured 1.03 .. 2.17 %)
    assert np.all(cmp.rms_per_config < 2.6)


def test_as_stated_is_far_from_table2(tables):
    t = tables["as_stated"]
    cmp = reproduction.compare_tables(t)
    # the measured fact of the issue: with Table 1 and 15 g the first bending mode is ~2.7 Hz,
    # not the paper's 4.40 Hz (the tip mass dominates the first mode)
    assert t[0, 0] == pytest.approx(2.68, abs=0.02)
    assert paper.TABLE2[0, 0] / t[0, 0] > 1.6
    # measured 17.44 % RMS (the 1st modes are 40 % low, the 3rd in-plane ones 30 % low)
    assert 16.0 < cmp.rms_percent < 19.0


def test_plane_matching(tables):
    for v, t in tables.items():
        for c in range(6):
            for plane in ("in-plane", "out-of-plane"):
                rows = paper.TABLE2_PLANES[:, c] == plane
                assert rows.sum() == 5
                assert np.all(np.diff(t[rows, c]) > 0), (v, c, plane)
    # config 1 has no cable: the two planes of the (almost straight) rod are nearly degenerate
    t = tables["as_reproduced"]
    np.testing.assert_allclose(t[0::2, 0], t[1::2, 0], rtol=5e-3)


def test_table3_comparison(tables):
    for v, want in (("as_stated", 13.87), ("as_reproduced", 19.75)):
        cmp = reproduction.compare_tables(tables[v], paper.TABLE3)
        assert cmp.n_entries == 47
        # measured values; 0.1 % absolute margin for solver-level changes
        assert cmp.rms_percent == pytest.approx(want, abs=0.1)
    text = cmp.table()
    assert "RMS" in text and "n/a" in text


def test_fit_recovers_published_constants():
    fit = reproduction.fit_reproduction()
    # the constants were produced by this fit; least_squares converges to ~1e-6 relative
    assert fit["tip_mass"] == pytest.approx(paper.REPRODUCED_TIP_MASS, rel=2e-3)
    assert fit["tensions"][4] == pytest.approx(paper.INFERRED_TENSIONS[4], rel=2e-3)
    assert fit["tensions"][5] == pytest.approx(paper.INFERRED_TENSIONS[5], rel=2e-3)
    # inferred tensions lie between configs 3 (2.015 N) and 6 (5 N), ordered like the configs
    assert 2.015 < fit["tensions"][4] < fit["tensions"][5] < 5.0
    assert fit["rms_percent"] < 1.8


def test_paper_case_inputs():
    c = reproduction.paper_case(3, "as_reproduced")
    assert c.cable.tension == 2.015 and c.static_tip_mass == paper.TIP_MASS
    assert c.fe_options["cable_ground"] == paper.REPRODUCED_CABLE_GROUND
    s = reproduction.paper_case(4, "as_stated")
    assert s.cable.tension == paper.INFERRED_TENSIONS[4] and s.fe_options["tip_mass"] == 0.015
    assert reproduction.paper_case(1).cable is None
    m = c.fe_model()
    assert isinstance(m, casbeam.FEModel) and m.n_elements == 10
    np.testing.assert_allclose(m.spring_direction[:2], -m.node_coords[-1, :2]
                               / np.linalg.norm(m.node_coords[-1, :2]), atol=1e-12)
    with pytest.raises(ValueError, match="variant"):
        reproduction.paper_case(2, "as_guessed")
    with pytest.raises(ValueError, match="config"):
        reproduction.paper_case(7)
    with pytest.raises(ValueError, match="shape"):
        reproduction.compare_tables(np.zeros((9, 6)))
