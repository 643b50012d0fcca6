"""Shared fixtures: the paper's rod and its static configurations."""

import os

# Small dense linear algebra dominates the suite; a threaded BLAS on a busy 2-core machine
# made 130x130 eigenvalue problems ~70x slower.  Set before NumPy is first used.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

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
