"""Tests of casbeam.modal: eigen-solutions, plane labels, effective masses, MAC, tracking."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

import casbeam
from casbeam import paper
from casbeam.fem import build_fe_model, build_fe_model_from_geometry
from casbeam.modal import mac, modal_analysis, track_modes


def _straight(beam, n):
    return np.c_[np.linspace(0.0, beam.length, n + 1), np.zeros(n + 1), np.zeros(n + 1)]


@pytest.fixture(scope="module")
def config3():
    return casbeam.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(3), tip_mass=0.015)


def test_modes_mass_orthonormal_and_eigen_equation(config3):
    m = build_fe_model(config3, n_elements=10)
    r = modal_analysis(m, 10)
    phi = r.mode_shapes
    G = phi.T @ (m.M @ phi)
    # explicit normalisation + LAPACK orthogonality: rounding level
    np.testing.assert_allclose(G, np.eye(10), atol=1e-10)
    Kr = phi.T @ (m.K @ phi)
    np.testing.assert_allclose(Kr, np.diag(r.omega**2), atol=1e-8 * r.omega[-1] ** 2)
    assert np.all(np.diff(r.frequencies_hz) >= 0)
    np.testing.assert_allclose(r.omega, 2 * np.pi * r.frequencies_hz, rtol=1e-15)
    # independent recomputation of the eigenvalues with plain scipy eigh
    lam = sla.eigh(m.K.toarray(), m.M.toarray(), eigvals_only=True)[:10]
    np.testing.assert_allclose(r.omega**2, lam, rtol=1e-9)
    assert r.residual.max() < 1e-12


def test_dense_and_sparse_paths_agree(config3):
    m = build_fe_model(config3, n_elements=60)
    rd = modal_analysis(m, 8, method="dense")
    rs = modal_analysis(m, 8, method="sparse")
    assert rd.method == "dense" and rs.method == "sparse"
    # both are converged to rounding on a well separated spectrum
    np.testing.assert_allclose(rs.frequencies_hz, rd.frequencies_hz, rtol=1e-9)
    np.testing.assert_allclose(np.diag(mac(rd.mode_shapes, rs.mode_shapes, m.M)), 1.0, atol=1e-8)
    assert list(rs.planes) == list(rd.planes)
    # auto picks the sparse path for big models
    big = build_fe_model(config3, n_elements=200)
    assert modal_analysis(big, 4).method == "sparse"


def test_plane_labels_straight_rod_pairs():
    beam = paper.TABLE1_BEAM
    m = build_fe_model_from_geometry(beam, _straight(beam, 10), tip_mass=0.015)
    r = modal_analysis(m, 8)
    # exactly degenerate pairs are split into pure planes
    np.testing.assert_allclose(r.frequencies_hz[0::2], r.frequencies_hz[1::2], rtol=1e-9)
    assert sorted(r.planes[:2]) == ["in-plane", "out-of-plane"]
    assert np.all((r.inplane_fraction < 1e-9) | (r.inplane_fraction > 1 - 1e-9))


def test_plane_labels_with_cable_follow_the_paper_pattern(config3):
    r = modal_analysis(build_fe_model(config3, n_elements=10), 6)
    # the cable stiffens the XY plane: the first mode is out-of-plane, then in-plane
    # (Table 2, config 3: modes 1, 3, 5 without asterisk)
    assert list(r.planes[:2]) == ["out-of-plane", "in-plane"]
    assert np.all((r.inplane_fraction < 1e-12) | (r.inplane_fraction > 1 - 1e-12))


def test_effective_masses_sum_to_moving_mass():
    beam = paper.TABLE1_BEAM
    m = build_fe_model_from_geometry(beam, _straight(beam, 6), tip_mass=0.015)
    r = modal_analysis(m, m.n_dof)
    for d in range(3):
        rv = m.translation_vector(np.eye(3)[d])
        # completeness of the mass-normalised modal basis: sum Gamma^2 = r^T M r
        assert r.effective_mass[:, d].sum() == pytest.approx(rv @ (m.M @ rv), rel=1e-10)
    # the first (bending) pair carries most of its plane's mass, the axial mode none laterally
    assert r.effective_mass[:2, 1:].sum() > 0.3 * (rv @ (m.M @ rv))


def test_mac_properties():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(20, 3))
    assert mac(a[:, 0], a[:, 0]) == pytest.approx(1.0)
    assert mac(a[:, 0], -3.0 * a[:, 0]) == pytest.approx(1.0)  # scale and sign invariant
    q, _ = np.linalg.qr(a)
    C = mac(q, q)
    np.testing.assert_allclose(C, np.eye(3), atol=1e-14)
    Mw = np.diag(rng.uniform(1, 2, 20))
    assert 0.0 <= mac(a[:, 0], a[:, 1], Mw) <= 1.0
    with pytest.raises(ValueError, match="rows"):
        mac(a[:5, 0], a[:, 1])


def test_track_modes_through_a_crossing():
    beam = paper.TABLE1_BEAM
    X = _straight(beam, 10)
    tip = X[-1]
    results = []
    for J in np.r_[0.0, np.geomspace(1e-8, 3e-6, 8)]:
        # a vertical tip spring lifts the in-plane family; a rotary inertia about Z (in-plane
        # rotation only) then pulls the third in-plane mode (41.13 Hz) down through the
        # unaffected third out-of-plane mode (41.04 Hz): a true crossing, no coupling
        m = build_fe_model_from_geometry(beam, X, tip_mass=0.015, cable_ground=tip + [0, -1, 0],
                                         cable_stiffness=300.0, tip_rotary_inertia=(0, 0, J))
        results.append(modal_analysis(m, 6))
    tr = track_modes(results)
    # every tracked branch keeps its plane and the MAC between steps stays high ...
    for b in range(6):
        assert len(set(tr.planes[:, b])) == 1
    assert tr.mac.min() > 0.9
    # ... while ranking by frequency would have swapped them: the branches cross
    f0, f1 = tr.frequencies_hz[0], tr.frequencies_hz[-1]
    crossed = [(a, b) for a in range(6) for b in range(6) if f0[a] < f0[b] and f1[a] > f1[b]]
    assert crossed, (f0, f1)
    for a, b in crossed:
        assert tr.planes[0, a] != tr.planes[0, b]
        assert np.all(np.diff(tr.frequencies_hz[:, b]) <= 1e-9)  # the loaded branch falls
    assert np.any(tr.index[-1] != np.arange(6))  # indices were really re-assigned


def test_bad_input():
    beam = paper.TABLE1_BEAM
    m = build_fe_model_from_geometry(beam, _straight(beam, 2))
    with pytest.raises(ValueError, match="n_modes"):
        modal_analysis(m, 0)
    with pytest.raises(ValueError, match="n_modes"):
        modal_analysis(m, 13)
    with pytest.raises(TypeError, match="n_modes"):
        modal_analysis(m, 2.0)
    with pytest.raises(ValueError, match="method"):
        modal_analysis(m, 2, method="qr")
    with pytest.raises(TypeError, match="FEModel"):
        modal_analysis("model")
    with pytest.raises(ValueError, match="at least one"):
        track_modes([])


# ---------------------------------------------------------------------------------- issue 10
import warnings  # noqa: E402

from casbeam import TaperedBeam  # noqa: E402
from casbeam.errors import InaccurateSolutionWarning  # noqa: E402


def _loop(turns):
    rod = TaperedBeam(1.0, 0.01, 0.01, 70e9, 2700.0)
    return casbeam.solve_elastica(rod, tip_moment=2 * np.pi * turns * rod.EI(0.0), gravity=0.0)


def _freqs(static, n, k=10):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InaccurateSolutionWarning)
        return modal_analysis(build_fe_model(static, n_elements=n), k).frequencies_hz


def _random_rod(seed):
    # ranges of the campaign (length 0.3-3 m, root 2-20 mm, taper 0.1-1, E 1-200 GPa,
    # tip mass 0-0.1 kg); heavy hanging rods included by the soft E end
    rng = np.random.default_rng(seed)
    d = rng.uniform(0.002, 0.02)
    rod = TaperedBeam(rng.uniform(0.3, 3.0), d, d * rng.uniform(0.1, 1.0),
                      10 ** rng.uniform(9.0, np.log10(2e11)), 2000.0)
    return casbeam.solve_elastica(rod, tip_mass=rng.uniform(0.0, 0.1))


@pytest.mark.parametrize("case", ["loop", "paper6", "random1", "random6"])
def test_auto_mesh_meets_its_frequency_tolerance(case):
    static = {"loop": lambda: _loop(1.0),
              "paper6": lambda: casbeam.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(6),
                                                       tip_mass=paper.TIP_MASS),
              "random1": lambda: _random_rod(1), "random6": lambda: _random_rod(6)}[case]()
    rtol = 1e-3
    model = build_fe_model(static, n_elements="auto", frequency_rtol=rtol)
    f = modal_analysis(model, 10).frequencies_hz
    # reference: 640 elements, whose own error is (n/640)^2 of the auto mesh's, < 1e-5 here
    f_ref = _freqs(static, 640)
    err = np.abs(f / f_ref - 1)
    assert err.max() <= rtol, (model.n_elements, err)
    assert model.relative_frequency_error.max() <= rtol
    # the estimate is honest where the error is resolved: never below half the true error,
    # at most 10x above it (the bar; the h^2 rate over-estimates on nearly straight
    # rods, where the h^4 of the Hermite bending shows: 4x seen)
    true = err[err > 1e-6]
    est = model.relative_frequency_error[:10][err > 1e-6]
    assert np.all(est <= 10 * true) and np.all(est >= true / 2)


def test_convergence_rate_on_curved_shapes_is_h2():
    # straight elements on a curved centre line: geometry error O(h^2) dominates the
    # O(h^4) of the Hermite bending, the rate RICHARDSON_RATE relies on (3 meshes, 6 modes)
    from casbeam.modal import RICHARDSON_RATE

    for static in (_loop(1.0), casbeam.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(3),
                                                      tip_mass=paper.TIP_MASS)):
        f20, f40, f80 = (_freqs(static, n, 6) for n in (20, 40, 80))
        rate = np.log2(np.abs(f20 - f40) / np.abs(f40 - f80))
        assert np.all(np.abs(rate - RICHARDSON_RATE) < 0.25), rate   # measured 1.99-2.04


def test_error_estimate_on_the_default_mesh():
    static = casbeam.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2),
                                    tip_mass=paper.TIP_MASS)
    r = modal_analysis(build_fe_model(static), 6, error_estimate=True)
    true = np.abs(r.frequencies_hz - _freqs(static, 640, 6))
    # two meshes and the h^2 rate: never below half the true 10-element error, at most 3x
    # above it (measured 0.97-2.06x; the nearly straight 6th mode converges faster)
    assert np.all(r.frequency_error <= 3 * true) and np.all(r.frequency_error >= true / 2)
    with pytest.raises(ValueError, match="bare geometry"):
        xyz = np.c_[np.linspace(0, 1, 11), np.zeros(11), np.zeros(11)]
        modal_analysis(build_fe_model_from_geometry(TaperedBeam(1.0, 0.01, 0.01, 70e9, 2700.0),
                                                    xyz), 2, error_estimate=True)
    with pytest.raises(TypeError, match="error_estimate"):
        modal_analysis(build_fe_model(static), 2, error_estimate="yes")
