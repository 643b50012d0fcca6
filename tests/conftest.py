"""Shared fixtures: the paper's rod and its static configurations."""

import numpy as np
import pytest

from casbeam import paper, solve_elastica


@pytest.fixture(scope="session")
def table1_beam():
    return paper.TABLE1_BEAM


@pytest.fixture(scope="session")
def paper_statics():
    """Static solutions of the paper's configurations 1, 2, 3, 6 (stated tensions, 15 g tip mass)."""
    return {c: solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(c), tip_mass=paper.TIP_MASS)
            for c in (1, 2, 3, 6)}


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)
