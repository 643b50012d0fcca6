"""COMPleib (Leibfritz 2004) as a test bed for H-infinity synthesis: a representative subset.

The full 55-plant run (every method, python-control with time limits) is in
``benchmarks/bench_hinf.py --compleib``; its best verified closed-loop norms are stored in
``tests/data/compleib_reference.json`` (with the method that found each).  Here every design is
checked independently of casbeam (``tests/_compleib.py``: own LFT, balanced LU gain grid with
golden-section refinement, Hamiltonian upper-bound test).
"""

import warnings

import numpy as np
import pytest
from _compleib import closed_loop, hinf_bracket, load, random_plant, reference, spectral_abscissa

from casbeam.errors import AssumptionError
from casbeam.hinf import hinfsyn

# claimed gamma vs the independent norm: the 1e-4 (the reference bracket itself is
# ~1e-6 wide, the rest is the synthesis' own verification)
CLAIM_RTOL = 1e-4
# within the 1e-3 of the best verified loop found by any method in the benchmark
BEST_RTOL = 1e-3
# ... plus an absolute 1e-6 (benchmarks/bench_hinf.py ATOL_ZERO): where the infimum is 0
# (AC1: SDP optimum ~5e-10; exact-reconstruction random plants) loops between 1e-13 and 1e-7
# differ by rounding, not by method
ATOL_ZERO = 1e-6

SUBSET = [
    "AC4", "HE5",            # regular: the Riccati conditions hold
    "AC5", "HE2", "NN3",     # singular: D21 = 0 (AC5, HE2), D12 = 0 and D21 = 0 (NN3)
    "NN11", "HF2D18",        # singular, where regularisation in the right units matters
    "AC18",                  # Clarabel fails on the plain SDP (|B1| ~ 360): retry ladder
    "AC1",                   # singular with an optimum ~ 0 (relative back-off matters)
    "FS", "HF2D14",          # badly scaled: gamma 7.8e4 and 5.3e5, entries over many decades
    "EB4",                   # the largest affordable here (n = 20)
]


def _check(P, nmeas, ncon, r):
    """Stable loop; claimed gamma equals the independent norm; returns that norm."""
    Acl, Bcl, Ccl, Dcl = closed_loop(P, r.controller.matrices(), nmeas, ncon)
    assert spectral_abscissa(Acl) < 0
    lo, up = hinf_bracket((Acl, Bcl, Ccl, Dcl))
    # lo is an attained gain: a claim below it is a false certificate
    # (+ 1e-12 absolute: two norm computations of a ~1e-11 loop agree to ~1e-14 only)
    assert r.gamma >= lo * (1 - CLAIM_RTOL) - 1e-12
    assert r.gamma <= lo * (1 + CLAIM_RTOL) + 1e-12
    return lo


@pytest.mark.filterwarnings("ignore::casbeam.errors.InaccurateSolutionWarning")
@pytest.mark.parametrize("name", SUBSET)
def test_lmi_on_compleib_subset(name):
    ref = reference()[name]
    P, nmeas, ncon = load(name)
    r = hinfsyn(P, nmeas, ncon, method="lmi")
    nrm = _check(P, nmeas, ncon, r)
    assert nrm <= ref["gamma"] * (1 + BEST_RTOL) + ATOL_ZERO, (nrm, ref)


@pytest.mark.parametrize("name", ["AC4", "HE5", "EB4"])
def test_riccati_on_regular_compleib(name):
    """On the regular plants the Riccati path reaches the same best verified loop."""
    ref = reference()[name]
    P, nmeas, ncon = load(name)
    r = hinfsyn(P, nmeas, ncon, method="riccati")
    assert _check(P, nmeas, ncon, r) <= ref["gamma"] * (1 + BEST_RTOL) + ATOL_ZERO


def _augment_unstable(P, nmeas, ncon, reach: str):
    """Add a mode s = +1 reached only by w (reach="w": not stabilisable) or seen only by z
    (reach="z": not detectable)."""
    A, B, C, D = P
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    m1, p1 = m - ncon, p - nmeas
    A2 = np.block([[A, np.zeros((n, 1))], [np.zeros((1, n)), np.ones((1, 1))]])
    b = np.zeros((1, m))
    c = np.zeros((p, 1))
    if reach == "w":
        b[0, :m1] = 1.0           # disturbance only: uncontrollable from u
        c[:, 0] = 1.0             # seen by every output
    else:
        c[:p1, 0] = 1.0           # performance only: unobservable from y
        b[0, :] = 1.0
    return A2, np.vstack([B, b]), np.hstack([C, c]), D


@pytest.mark.parametrize("method", ["lmi", "riccati"])
def test_non_stabilisable_and_non_detectable_are_named(method):
    """No SDP is attempted: the PBH test names the unstable mode, as on the Riccati path."""
    P, nmeas, ncon = load("AC4")
    with pytest.raises(AssumptionError, match=r"not stabilisable: mode s = 1 "):
        hinfsyn(_augment_unstable(P, nmeas, ncon, "w"), nmeas, ncon, method=method)
    with pytest.raises(AssumptionError, match=r"not detectable: mode s = 1 "):
        hinfsyn(_augment_unstable(P, nmeas, ncon, "z"), nmeas, ncon, method=method)


def test_reference_is_complete_and_stated():
    """Every stored plant has a reference entry saying how it was obtained."""
    import _compleib
    ref = reference()
    assert set(ref) == set(_compleib.names())
    for name, e in ref.items():
        assert e["how"], name
        assert (e["gamma"] is None) == bool(e.get("unsolved")), name


@pytest.mark.filterwarnings("ignore::casbeam.errors.InaccurateSolutionWarning")
@pytest.mark.parametrize("kind", ["scaled", "lightly damped", "singular", "d22", "unstable"])
def test_seeded_random_plants_lmi_vs_regularised_riccati(kind):
    """Off the happy path: the LMI loop is verified independently and is within 1e-3 of the
    regularised Riccati design (z += eps u, y += eps v, verified on the original plant), the
    independent competitor that solves every kind here."""
    for seed in range(2):
        P, nmeas, ncon = random_plant(seed, kind)
        r = hinfsyn(P, nmeas, ncon, method="lmi")
        nrm = _check(P, nmeas, ncon, r)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                q = hinfsyn(P, nmeas, ncon, method="riccati", regularize=1e-6)
            except AssumptionError:
                continue
        cl = closed_loop(P, q.controller.matrices(), nmeas, ncon)
        if spectral_abscissa(cl[0]) < 0:
            assert nrm <= hinf_bracket(cl)[0] * (1 + BEST_RTOL) + ATOL_ZERO, (kind, seed)


@pytest.mark.filterwarnings("ignore::casbeam.errors.InaccurateSolutionWarning")
@pytest.mark.parametrize("name", ["EB4", "HE7"])
def test_lmi_matches_riccati_at_n20(name):
    """n = 20 regular plants (2-4 CPU-s, benchmarks/bench_hinf_compleib.py): the LMI's
    verified loop is within 1e-4 relative of the Riccati loop's, or below it (1e-4: the
    LMI path's own certificate tolerance _GOOD; both norms independent, ~1e-6 brackets)."""
    P, nmeas, ncon = load(name)
    lm = _check(P, nmeas, ncon, hinfsyn(P, nmeas, ncon, method="lmi"))
    rc = _check(P, nmeas, ncon, hinfsyn(P, nmeas, ncon, method="riccati"))
    assert lm <= rc * (1 + 1e-4), (lm, rc)


@pytest.mark.parametrize("name", ["AGS", "BDT1"])
def test_singular_plant_certified_by_the_decoupled_bound(name):
    """Singular plants (D21 rank deficient) of order >= 10: a regularised Riccati loop within
    1e-4 of the regular side's decoupled bound is returned without the coupled SDP; the
    loop is the best known one (1e-4: that certificate's tolerance) and gamma_opt (the bound)
    is below the independent norm up to the solver's accuracy (1e-6)."""
    ref = reference()[name]
    P, nmeas, ncon = load(name)
    r = hinfsyn(P, nmeas, ncon, method="lmi")
    # the bound is the regular side's Hamiltonian bisection (casbeam.hinf._lmi_bounds), the
    # same number as that side's SDP (tests/test_hinf_sdp.py)
    assert "certified by the decoupled Riccati bound" in r.diagnostics["reconstruction"]
    nrm = _check(P, nmeas, ncon, r)
    assert nrm <= ref["gamma"] * (1 + 1e-4), (nrm, ref)
    assert r.diagnostics["gamma_opt"] <= nrm * (1 + 1e-6)
    assert nrm <= r.diagnostics["gamma_opt"] * (1 + 1e-4)


@pytest.mark.slow
def test_cse2_n60_certified_by_the_regular_side_bound():
    """CSE2 (n = 60, D21 = 0; ~15 CPU-s, was no answer in 200): a regularised Riccati loop
    certified by the R side's Hamiltonian bound.  Claimed gamma = independent norm
    (CLAIM_RTOL), the loop within BEST_RTOL of the best known one, and within 1e-4 (the
    certificate's tolerance) of the bound, which is below it up to the bisection's 1e-8."""
    ref = reference()["CSE2"]
    P, nmeas, ncon = load("CSE2")
    r = hinfsyn(P, nmeas, ncon, method="lmi")
    assert "certified by the decoupled Riccati bound" in r.diagnostics["reconstruction"]
    nrm = _check(P, nmeas, ncon, r)
    assert nrm <= ref["gamma"] * (1 + BEST_RTOL), (nrm, ref)
    assert r.diagnostics["gamma_opt"] <= nrm * (1 + 1e-6)
    assert nrm <= r.diagnostics["gamma_opt"] * (1 + 1e-4)


def test_cm1_on_clarabel_without_scs(monkeypatch):
    """CM1 (n = 20, lightly damped, D21 2x1): certified by the R side's bound with no SDP;
    and its coupled SDP - where Clarabel ended in NumericalError at every scaling of the old
    ladder, then SCS ran - is solved by Clarabel at the frequency-scaled retry.  Both loops
    verified independently and within BEST_RTOL of the best known one."""
    from casbeam.hinf import lmi
    ref = reference()["CM1"]
    P, nmeas, ncon = load("CM1")
    r = hinfsyn(P, nmeas, ncon, method="lmi")
    assert "certified by the decoupled Riccati bound" in r.diagnostics["reconstruction"]
    assert _check(P, nmeas, ncon, r) <= ref["gamma"] * (1 + BEST_RTOL)
    monkeypatch.setattr(lmi, "_singular_certificate", lambda *a, **k: (None, None))
    with warnings.catch_warnings(record=True) as ws:
        warnings.simplefilter("always")
        r = hinfsyn(P, nmeas, ncon, method="lmi")
    assert not [w for w in ws if "trying SCS" in str(w.message)]
    assert r.diagnostics["solver"] == "CLARABEL"
    assert _check(P, nmeas, ncon, r) <= ref["gamma"] * (1 + BEST_RTOL)
