"""hinfnorm's fast path (issue 21): modal search + one Hamiltonian level, SLICOT MB03XD where
slycot is installed, the dgeev path where it is not; both against the certified bracket
(the classic path) on badly scaled, lightly damped, near-imaginary-pole and peak-at-infinity
systems of order 5-60."""

import numpy as np
import pytest

from casbeam.hinf import _hameig
from casbeam.hinf.norm import _fast_bracket, hinfnorm, hinfnorm_bracket
from casbeam.lti import LTISystem, similarity_transform


def _dense(rng, n, d=True):
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + rng.uniform(0.05, 1.0)) * np.eye(n)
    D = rng.standard_normal((2, 2)) if d else np.zeros((2, 2))
    return LTISystem(A, rng.standard_normal((n, 2)), rng.standard_normal((2, n)), D)


def _modal(rng, k, zeta):
    wn = np.sort(rng.uniform(1.0, 100.0, k))
    A = np.zeros((2 * k, 2 * k))
    for i, w in enumerate(wn):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[-zeta * w, w], [-w, -zeta * w]]
    return LTISystem(A, rng.standard_normal((2 * k, 2)), rng.standard_normal((2, 2 * k)),
                     np.zeros((2, 2)))


def _systems():
    rng = np.random.default_rng(2121)
    out = []
    for n in (5, 12, 20, 40, 60):
        g = _dense(rng, n, d=bool(n % 2))
        out.append(g)
        out.append(similarity_transform(g, np.diag(10.0 ** rng.uniform(-6, 6, n))))
        out.append(_modal(rng, max(n // 2, 1), 10.0 ** rng.uniform(-6, -2)))
    # near-imaginary poles: zeta = 1e-9
    out.append(_modal(rng, 6, 1e-9))
    # peak at infinity: (s + 1)/(s + 2) plus a small resonance
    out.append(LTISystem([[-2.0, 0, 0], [0, -0.1, 3], [0, -3, -0.1]], [[1.0], [0.01], [0.0]],
                         [[-1.0, 0.01, 0.0]], [[1.0]]))
    return out


def _opt_in(monkeypatch, on: bool):
    """The structured solver is opt-in (CASBEAM_HAMILTONIAN=slicot): switch it for one test."""
    monkeypatch.setenv("CASBEAM_HAMILTONIAN", "slicot" if on else "")
    monkeypatch.setattr(_hameig, "_FN", None)   # re-read the setting on the next call
    return _hameig.available()


def test_structured_solver_is_opt_in(monkeypatch):
    assert not _opt_in(monkeypatch, False)


@pytest.mark.parametrize("structured", [True, False])
def test_fast_path_matches_the_certified_bracket(structured, monkeypatch):
    if not _opt_in(monkeypatch, structured) and structured:
        pytest.skip("slycot (SLICOT MB03XD) not installed")
    for g in _systems():
        ref = hinfnorm_bracket(g)
        nrm, w = hinfnorm(g)
        assert nrm == pytest.approx(ref.lower, rel=1e-9)
        assert nrm <= ref.upper * (1 + 1e-12)
        if ref.peak_frequency == np.inf:
            assert w == np.inf


def test_structured_eigenvalues_agree_with_dgeev(monkeypatch):
    if not _opt_in(monkeypatch, True):
        pytest.skip("slycot (SLICOT MB03XD) not installed")
    rng = np.random.default_rng(3)
    for n in (12, 30):
        F = rng.standard_normal((n, n))
        G = rng.standard_normal((n, n))
        Q = rng.standard_normal((n, n))
        G, Q = G + G.T, Q + Q.T
        lam = _hameig.hamiltonian_eigvals(F, G, Q)
        ref = np.linalg.eigvals(np.block([[F, G], [Q, -F.T]]))
        assert lam.shape == (n,)          # half the spectrum; signs vary by SLICOT version
        for x in np.concatenate([lam, -lam.conj()]):
            assert np.min(np.abs(ref - x)) <= 1e-10 * np.abs(ref).max()


def test_fast_path_hands_over_when_it_cannot_decide():
    # a Jordan chain (defective A): the modal evaluator is unreliable -> classic path
    n = 8
    A = -np.eye(n) + np.diag(np.ones(n - 1), 1)
    g = LTISystem(A, np.ones((n, 1)), np.ones((1, n)), [[0.0]])
    assert _fast_bracket(g, 1e-10) is None
    assert hinfnorm(g)[0] == pytest.approx(hinfnorm_bracket(g).lower, rel=1e-9)
    # unstable: classic path (it reports the poles)
    assert _fast_bracket(LTISystem([[1.0]], [[1.0]], [[1.0]], [[0.0]]), 1e-10) is None
