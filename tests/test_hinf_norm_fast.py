"""hinfnorm's fast path (issue 21): a start (SLICOT AB13DD's peak through slycot for n <= 15,
else a modal search) + casbeam's Hamiltonian level test and accurate gain, with SLICOT MB03XD
(opt-in) or dgeev for the Hamiltonian; all against the certified bracket (the classic path)
on badly scaled, lightly damped, near-imaginary-pole and peak-at-infinity systems of order
3-60, and a wrong start that the level test must correct."""

import numpy as np
import pytest
from hinf_examples import random_modal, random_stable

from casbeam.hinf import _hameig
from casbeam.hinf.norm import _fast_bracket, hinfnorm, hinfnorm_bracket
from casbeam.lti import LTISystem, similarity_transform


def _dense(rng, n, d=True):
    return random_stable(rng, n, feedthrough=d)


def _modal(rng, k, zeta):
    return random_modal(rng, k, zeta)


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


@pytest.mark.parametrize("ab13dd", [True, False])
def test_both_starts_match_the_certified_bracket(ab13dd, monkeypatch):
    """The AB13DD start (slycot) and casbeam's own modal start (no slycot, or
    CASBEAM_AB13DD=0) give the same norm: the start only seeds casbeam's level test, whose
    accurate gain is returned (1e-9: the test above's tolerance, 2 tol = 2e-10 plus the
    bracket's own rounding)."""
    from casbeam.hinf import _normfast
    monkeypatch.setattr(_normfast, "_AB13DD", None if ab13dd else False)
    if ab13dd and not _normfast._ab13dd():
        pytest.skip("slycot not installed")
    rng = np.random.default_rng(2122)
    for g in [_dense(rng, n, d=bool(n % 2)) for n in (3, 8, 15)] + [_modal(rng, 5, 1e-4)]:
        ref = hinfnorm_bracket(g)
        nrm, _w = hinfnorm(g)
        assert nrm == pytest.approx(ref.lower, rel=1e-9)
        assert nrm <= ref.upper * (1 + 1e-12)


def test_wrong_ab13dd_start_costs_levels_not_accuracy(monkeypatch):
    """A start at the wrong frequency (a stand-in for a wrong AB13DD answer) is corrected by
    the level test: the peak of this two-mode chain is at the sharper resonance, the start is
    put at the other one."""
    from casbeam.hinf import _normfast
    g = LTISystem([[-0.01, 1.0, 0, 0], [-1.0, -0.01, 0, 0], [0, 0, -0.001, 10.0],
                   [0, 0, -10.0, -0.001]], [[0.0], [1.0], [0.0], [1.0]],
                  [[1.0, 0.0, 1.0, 0.0]], [[0.0]])
    monkeypatch.setattr(_normfast, "_AB13DD", lambda *a: (1.0, 1.0))   # gain, frequency
    monkeypatch.setattr(_normfast, "_slicot_start",
                        lambda gb, tol: (float(_normfast._accurate(gb, np.array([1.0]))[0]), 1.0))
    r = _normfast.fast_norm(g, 1e-10)
    ref = hinfnorm_bracket(g)
    assert r is not None and r[3] >= 2                  # it had to move the level
    assert r[0] == pytest.approx(ref.lower, rel=1e-9)
    assert abs(r[2] - 10.0) < 0.01                      # the sharper resonance, ~10 rad/s


def _bench_families(seed):
    """The benchmark's families (benchmarks/bench_hinfnorm.py, versus_ab13dd) at n = 5, 10,
    20: dense with and without D, the same badly scaled (10^+-6), lightly damped chains
    (zeta 1e-4..1e-2) with D."""
    rng = np.random.default_rng(seed)
    out = []
    for n in (5, 10, 20):
        for d in (False, True):
            g = random_stable(rng, n, feedthrough=d)
            out += [g, similarity_transform(g, np.diag(10.0 ** rng.uniform(-6, 6, n)))]
        out.append(random_modal(rng, n // 2, float(10.0 ** rng.uniform(-4, -2)),
                                feedthrough=True))
    return out


@pytest.mark.parametrize("ab13dd", [True, False])
def test_fast_path_against_the_independent_reference(ab13dd, monkeypatch):
    """Both starts on the benchmark's families against tests/_hinf_reference.py (dense grid
    + golden section, its own balancing and solves, and its own Zhou-Doyle-Glover
    Hamiltonian).  1e-8 relative: the issue's target, and what both sides resolve (the gains
    are backward-stable solves, error ~ eps cond(j w I - A) <= 1e-16 * 1e4 / zeta ~ 1e-10 at
    zeta = 1e-4 on the balanced state; golden section converges to ~1e-12).  The fast path's
    bracket is 2 tol wide and the reference Hamiltonian finds no crossing 1e-8 above it."""
    from _hinf_reference import Reference

    from casbeam.hinf import _normfast
    monkeypatch.setattr(_normfast, "_AB13DD", None if ab13dd else False)
    if ab13dd and not _normfast._ab13dd():
        pytest.skip("slycot not installed")
    tol = 1e-10
    for g in _bench_families(2123):
        ref = Reference(g.A, g.B, g.C, g.D)
        want, _w = ref.norm()
        r = _normfast.fast_norm(g, tol)
        assert r is not None                       # none of these needs the classic path
        lo, up, w, _it = r
        assert lo == pytest.approx(want, rel=1e-8)
        assert lo < up <= lo * (1.0 + 2.0 * tol) * (1.0 + 1e-12)
        assert ref.crossings(up * (1.0 + 1e-8)).size == 0
        # the returned frequency attains the value (the reference's own solve, 1e-9: its
        # rounding at the peak, eps cond ~ 1e-12, plus the SVD's)
        if np.isfinite(w):
            assert ref.gain(w)[0] == pytest.approx(lo, rel=1e-9)


def test_zoom_finds_a_peak_next_to_the_bracket_end():
    """A resonance peaking 1.4e-6 (relative 2.5e-8) inside a bracket 2.7e-3 wide (the case
    that made the one-round zoom return the bracket's end and cost a second level): the
    parabola in 1 / gain^2 through the points next to the end recovers the analytic peak
    1 / (2 z sqrt(1 - z^2)) at wn sqrt(1 - 2 z^2) to 1e-12 (rounding of the modal sums,
    eps / z ~ 1e-13)."""
    from casbeam.hinf import _normfast
    wn, z = 55.0, 1e-3
    g = LTISystem([[0.0, 1.0], [-wn * wn, -2.0 * z * wn]], [[0.0], [wn * wn]], [[1.0, 0.0]],
                  [[0.0]])
    gb = _normfast._balanced(g)
    p, V = _normfast._eig(gb.A, vectors=True)
    modal = _normfast._modal_of(gb, p, V)
    wpk = wn * np.sqrt(1.0 - 2.0 * z * z)
    lo = wpk - 1.4e-6
    w, v = _normfast._zoom(modal, np.array([lo]), np.array([lo + 2.7e-3]))
    assert v[0] == pytest.approx(1.0 / (2.0 * z * np.sqrt(1.0 - z * z)), rel=1e-12)
    assert abs(w[0] - wpk) <= 1e-6 * wn * z          # sqrt(1e-12) of the peak's width


def test_zoom_next_to_a_zero_gain():
    """A zero gain among the parabola's points (a transmission zero or an underflowed
    response on a closed loop's 1e7 rad/s band: COMPleib NN10's central controller) gives
    the best sampled point, not a division by zero.  Stand-in gain g(w)^2 = w^2 exp(-w/a)
    (peak at 2a = 1e-3, zero at w = 0) on [0, 1]: the second round's samples are 1/512
    apart, its best is the one next to w = 0, and the returned (w, gain) is a sample: the
    gain is the function's own value there (to rounding)."""
    from casbeam.hinf import _normfast
    a = 5e-4

    def gain2(w, squared=True):
        v2 = w * w * np.exp(-w / a)
        return v2 if squared else np.sqrt(v2)

    w, v = _normfast._zoom(gain2, np.array([0.0]), np.array([1.0]))
    assert 0.0 < w[0] < 2.0 / 32.0
    assert v[0] == pytest.approx(np.sqrt(gain2(w[0])), rel=1e-14)
    assert v[0] >= 0.5 * np.sqrt(gain2(2.0 * a))      # near the peak, not at the zero
