"""Tests of casbeam.fem: element physics against analytic/independent references."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse.linalg as spla

import casbeam
from casbeam import paper
from casbeam.beam import TaperedBeam
from casbeam.fem import (
    StaticNotConvergedError,
    build_fe_model,
    build_fe_model_from_geometry,
    fe_matrix_derivatives,
)

UNIFORM = TaperedBeam(length=1.0, d_root=0.01, d_tip=0.01, E=70e9, rho=2700.0, nu=0.3)
BETA_L = np.array([1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349])


def _straight(beam, n, direction=(1.0, 0.0, 0.0)):
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    return np.linspace(0.0, beam.length, n + 1)[:, None] * d[None, :]


def _eig(model, k=None):
    lam, phi = sla.eigh(model.K.toarray(), model.M.toarray())
    return (lam, phi) if k is None else (lam[:k], phi[:, :k])


def _random_rotation(seed):
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _bending_hz(beam, n_modes=4):
    EI, rA = beam.EI(0.0), beam.mass_per_length(0.0)
    return BETA_L[:n_modes] ** 2 / beam.length**2 * np.sqrt(EI / rA) / (2 * np.pi)


# ------------------------------------------------------------------ uniform cantilever
def test_uniform_cantilever_bending_matches_euler_bernoulli():
    model = build_fe_model_from_geometry(UNIFORM, _straight(UNIFORM, 40))
    lam, _ = _eig(model, 8)
    f = np.sqrt(lam) / (2 * np.pi)
    # the two bending planes are exactly degenerate for a circular section
    ref = _bending_hz(UNIFORM)
    # 1e-4 is the requirement; the O(h^4) error of 40 Hermite elements is ~1e-7 for
    # mode 4, so this also guards the element formulation with a wide margin
    np.testing.assert_allclose(f[0::2], ref, rtol=1e-4)
    np.testing.assert_allclose(f[1::2], ref, rtol=1e-4)


def _mode_dominated_by(model, phi, comp):
    idx = model.dof_map[:, comp]
    idx = idx[idx >= 0]
    share = np.sum(phi[idx] ** 2, axis=0) / np.sum(phi**2, axis=0)
    return share > 0.9


def test_uniform_cantilever_axial_and_torsion():
    n = 100
    model = build_fe_model_from_geometry(UNIFORM, _straight(UNIFORM, n))
    lam, phi = _eig(model)
    f = np.sqrt(np.abs(lam)) / (2 * np.pi)
    axial = f[_mode_dominated_by(model, phi, 0)]
    torsion = f[_mode_dominated_by(model, phi, 3)]
    L = UNIFORM.length
    k = (2 * np.arange(1, 3) - 1) * np.pi / (2 * L)
    f_ax = k * np.sqrt(UNIFORM.E / UNIFORM.rho) / (2 * np.pi)
    f_to = k * np.sqrt(UNIFORM.G / UNIFORM.rho) / (2 * np.pi)
    # linear bar elements with consistent mass overestimate by (k h)^2/24: 1.0e-5 and 9.3e-5
    # for modes 1 and 2 at h = L/100, so 1e-4 holds and is tight
    np.testing.assert_allclose(axial[:2], f_ax, rtol=1e-4)
    np.testing.assert_allclose(torsion[:2], f_to, rtol=1e-4)
    # and the error is the predicted dispersion error (to 10 %), not an accident
    h = L / n
    np.testing.assert_allclose(axial[:2] / f_ax - 1, (k * h) ** 2 / 24, rtol=0.1)


def test_bending_convergence_is_fourth_order():
    ns = np.array([4, 8, 16, 32])
    ref = _bending_hz(UNIFORM, 2)
    errs = []
    for n in ns:
        lam, _ = _eig(build_fe_model_from_geometry(UNIFORM, _straight(UNIFORM, n)), 4)
        errs.append(np.sqrt(lam[2]) / (2 * np.pi) / ref[1] - 1)
    errs = np.array(errs)
    assert np.all(errs > 0)  # consistent mass: Rayleigh-Ritz upper bound
    slope = np.polyfit(np.log(1.0 / ns), np.log(errs), 1)[0]
    # cubic Hermite elements with consistent mass: eigenvalue error O(h^4) (second bending
    # mode, errors 1e-3 .. 3e-7, measured slope 3.93); +-0.2 excludes h^3 and h^5
    assert 3.8 < slope < 4.2, slope


# ------------------------------------------------------------------ invariance
def _curved_3d(n, seed):
    t = np.linspace(0, 1, n + 1)
    rng = np.random.default_rng(seed)
    c = rng.normal(size=3) * 0.2
    X = np.c_[t, c[0] * np.sin(2 * t), c[1] * t**2 + c[2] * t**3]
    return X


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_free_free_has_exactly_six_rigid_body_modes(seed):
    Q = _random_rotation(seed)
    beam = paper.TABLE1_BEAM
    for X in (_straight(beam, 8), _curved_3d(8, seed)):
        Xr = X @ Q.T
        orient = Q @ np.array([0.3, 0.1, 1.0])
        model = build_fe_model_from_geometry(beam, Xr, clamp=False, orientation=orient,
                                             tip_mass=0.01)
        lam, _ = _eig(model)
        # rigid-body eigenvalues are rounding-level: far below the first elastic one
        n_rigid = np.sum(np.abs(lam) < 1e-8 * lam[6])
        assert n_rigid == 6
        assert lam[6] > 1.0  # the first elastic mode is a real vibration (> 0.16 Hz)


def test_rotating_the_model_leaves_frequencies_unchanged():
    # a stocky rod: for the slender Table 1 rod the pencil's condition number (axial vs first
    # bending eigenvalue ~1e8) lets assembly rounding alone move omega_1 by ~1e-10
    beam = TaperedBeam(length=1.0, d_root=0.08, d_tip=0.03, E=35e9, rho=2150.0)
    X = _curved_3d(10, 5) * beam.length
    anchor = np.array([0.1, -0.3, 0.05])

    def forces(s):  # an arbitrary smooth stress state (global vectors)
        s = np.asarray(s)
        n = 100 * np.c_[-2.0 + s, 0.3 * s, 0.1 * np.ones_like(s)]
        m = 100 * np.c_[0.01 * s, 0.02 * (1 - s), 0.05 * s**2]
        return n, m

    kw = {"tip_mass": 1.0, "tip_rotary_inertia": 1e-3, "cable_stiffness": 1e5,
          "cable_tension": 200.0,
              "prestress": True}
    base = build_fe_model_from_geometry(beam, X, cable_ground=anchor, anchor=anchor,
                                        internal_forces=forces, orientation=(0, 0, 1), **kw)
    Q = _random_rotation(11)

    def rforces(s):
        n, m = forces(s)
        return n @ Q.T, m @ Q.T

    rot = build_fe_model_from_geometry(beam, X @ Q.T, cable_ground=Q @ anchor, anchor=Q @ anchor,
                                       internal_forces=rforces, orientation=Q @ [0, 0, 1], **kw)
    f0 = casbeam.modal_analysis(base, 10).frequencies_hz
    f1 = casbeam.modal_analysis(rot, 10).frequencies_hz
    # pure rounding differences (the issue requires 1e-10)
    np.testing.assert_allclose(f1, f0, rtol=1e-10)


# ------------------------------------------------------------------ matrix properties
def test_K_symmetric_psd_and_M_spd():
    sol = casbeam.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(3), tip_mass=0.015)
    for pre in (False, True):
        m = build_fe_model(sol, n_elements=10, prestress=pre)
        K, M = m.K.toarray(), m.M.toarray()
        assert np.abs(K - K.T).max() <= 1e-13 * np.abs(K).max()
        assert np.abs(M - M.T).max() <= 1e-13 * np.abs(M).max()
        lamK = np.linalg.eigvalsh(K)
        # PSD up to rounding of the largest (axial) stiffness entries
        assert lamK.min() > -1e-12 * lamK.max()
        np.linalg.cholesky(M)  # raises if M is not positive definite
        assert np.linalg.eigvalsh(M).min() > 0


def test_tip_mass_and_rotary_inertia_in_M():
    X = _straight(UNIFORM, 4)
    m0 = build_fe_model_from_geometry(UNIFORM, X)
    m1 = build_fe_model_from_geometry(UNIFORM, X, tip_mass=0.2, tip_rotary_inertia=(1e-3, 2e-3,
                                                                                    3e-3))
    dM = (m1.M - m0.M).toarray()
    t = m1.tip_node
    for c, v in zip(("ux", "uy", "uz", "rx", "ry", "rz"), (0.2, 0.2, 0.2, 1e-3, 2e-3, 3e-3),
                    strict=True):
        i = m1.dof_index(t, c)
        assert dM[i, i] == pytest.approx(v, rel=1e-12)
    assert np.count_nonzero(dM) == 6
    # consistent mass (partition of unity): a rigid translation of a free-free rod carries
    # exactly the rod mass plus the tip mass, here for the tapered Table 1 rod (exact Gauss)
    rod = paper.TABLE1_BEAM
    ff = build_fe_model_from_geometry(rod, _straight(rod, 7, (1, 2, 3)), clamp=False,
                                      tip_mass=0.2)
    for d in np.eye(3):
        r = ff.translation_vector(d)
        assert r @ (ff.M @ r) == pytest.approx(rod.mass + 0.2, rel=1e-12)


def test_tapered_cantilever_vs_chebyshev_spectral_reference():
    beam = paper.TABLE1_BEAM
    f_fe = np.sqrt(_eig(build_fe_model_from_geometry(beam, _straight(beam, 120)), 8)[0][0::2]) / (
        2 * np.pi)
    f_ref = _chebyshev_tapered(beam, 48)[:4]
    # independent spectral solution of (EI w'')'' = w^2 rhoA w, converged to ~1e-10; the FE
    # O(h^4) error with 120 elements is < 1e-7 for these modes, 1e-6 is the target
    np.testing.assert_allclose(f_fe[:4], f_ref, rtol=1e-6)


def _chebyshev_tapered(beam, N):
    """Chebyshev collocation of the cantilever (EI w'')'' = lam rhoA w on [0, L]."""
    L = beam.length
    k = np.arange(N + 1)
    x = np.cos(np.pi * k / N)  # [-1, 1]
    c = np.where((k == 0) | (k == N), 2.0, 1.0) * (-1.0) ** k
    X = np.tile(x, (N + 1, 1)).T
    dX = X - X.T
    D = np.outer(c, 1 / c) / (dX + np.eye(N + 1))
    D = D - np.diag(D.sum(axis=1))
    s = (x + 1) * L / 2
    D1 = D * 2 / L
    D2, D3, D4 = D1 @ D1, D1 @ D1 @ D1, D1 @ D1 @ D1 @ D1
    EI = beam.EI(s)
    # derivatives of EI exactly (linear diameter => EI is a quartic in s)
    dD = (beam.d_tip - beam.d_root) / L
    Dd = beam.diameter(s)
    EI1 = beam.E * np.pi / 64 * 4 * Dd**3 * dD
    EI2 = beam.E * np.pi / 64 * 12 * Dd**2 * dD**2
    A = np.diag(EI2) @ D2 + 2 * np.diag(EI1) @ D3 + np.diag(EI) @ D4
    B = np.diag(beam.mass_per_length(s))
    # x[0] = +1 is the tip (s = L), x[N] = -1 the clamp
    tip, root = 0, N
    A[root] = np.eye(N + 1)[root]
    A[root - 1] = D1[root]
    A[tip] = D2[tip]
    A[tip + 1] = (np.diag(EI) @ D3 + np.diag(EI1) @ D2)[tip]
    for r in (root, root - 1, tip, tip + 1):
        B[r] = 0.0
    lam = sla.eig(A, B, right=False)
    lam = np.real(lam[np.isfinite(lam) & (np.abs(np.imag(lam)) < 1e-6 * np.abs(lam))])
    lam = np.sort(lam[lam > 0])
    return np.sqrt(lam) / (2 * np.pi)


# ------------------------------------------------------------------ prestress
def test_prestress_euler_buckling_load():
    n = 20
    X = _straight(UNIFORM, n)
    P = 1.0

    def compress(s):
        s = np.asarray(s)
        return np.c_[-P * np.ones_like(s), 0 * s, 0 * s], np.zeros((s.size, 3))

    K0 = build_fe_model_from_geometry(UNIFORM, X).K.toarray()
    Kp = build_fe_model_from_geometry(UNIFORM, X, internal_forces=compress, prestress=True).K
    KG = Kp.toarray() - K0
    # buckling: (K0 + lam KG) phi = 0  <=>  K0 phi = lam (-KG) phi; -KG is PSD
    w = sla.eigvals(K0, -KG)
    w = np.sort(np.real(w[np.isfinite(w) & (np.real(w) > 0)]))
    p_cr = np.pi**2 * UNIFORM.EI(0) / (4 * UNIFORM.length**2)
    # consistent geometric stiffness converges as h^2 from above; 20 elements: < 1e-5
    np.testing.assert_allclose(w[:2], [p_cr, p_cr], rtol=1e-5)


@pytest.mark.parametrize("config", [1, 3])
def test_prestress_equals_elastica_tangent(config):
    """Tip compliance from K^-1 vs d(tip)/d(tip force) of the geometrically exact elastica."""
    cable = paper.cable(config) if config > 1 else None
    sol = casbeam.solve_elastica(paper.TABLE1_BEAM, cable=cable, tip_mass=0.015)
    C_ref = np.c_[sol.sensitivity("tip_force_x").tip, sol.sensitivity("tip_force_y").tip]
    errs = {}
    for n in (40, 160):
        # the elastica has a constant-tension cable: no spring (the spring is a dynamic model)
        m = build_fe_model(sol, n_elements=n, prestress=True, cable_stiffness=0.0)
        ix, iy = m.dof_index(m.tip_node, "ux"), m.dof_index(m.tip_node, "uy")
        C = np.array([spla.spsolve(m.K.tocsc(), m.load_vector(m.tip_node, e))[[ix, iy]]
                      for e in ((1, 0, 0), (0, 1, 0))]).T
        errs[n] = np.abs(C - C_ref).max() / np.abs(C_ref).max()
    # chord mesh on a curved rod converges as h^2 (measured 1.3e-5 / 1.1e-4 at n = 160);
    # the rest is the FE's finite EA vs the inextensible elastica (EI/(EA L^2) ~ 1e-6)
    assert errs[160] < 3e-4
    assert errs[40] / errs[160] > 3.5  # at least ~2nd order convergence
    # without the geometric stiffness the compliance is clearly different (>0.5 %)
    m = build_fe_model(sol, n_elements=40, prestress=False, cable_stiffness=0.0)
    ix, iy = m.dof_index(m.tip_node, "ux"), m.dof_index(m.tip_node, "uy")
    c_lin = spla.spsolve(m.K.tocsc(), m.load_vector(m.tip_node, (0, 1, 0)))[iy]
    assert abs(c_lin / C_ref[1, 1] - 1) > 5e-3


# ------------------------------------------------------------------ static integration
def test_mesh_on_static_solution():
    sol = casbeam.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(6), tip_mass=0.015)
    m = build_fe_model(sol, n_elements=10)
    ev = sol.evaluate(m.s_nodes)
    np.testing.assert_allclose(m.node_coords[:, 0], ev.x, atol=1e-15)
    np.testing.assert_allclose(m.node_coords[:, 1], ev.y, atol=1e-15)
    np.testing.assert_allclose(m.node_coords[-1, :2], sol.tip, atol=1e-12)
    np.testing.assert_allclose(m.cable_direction[:2], sol.cable_direction, atol=1e-12)
    assert m.cable_direction[2] == 0 and m.n_dof == 60 and m.tip_node == 10
    assert m.tip_mass == 0.015 and build_fe_model(sol, tip_mass=0.0).tip_mass == 0.0
    # the cable spring adds k e e^T at the tip translations
    dK = (m.K - build_fe_model(sol, cable_ground=None).K).toarray()
    t = [m.dof_index(10, c) for c in ("ux", "uy", "uz")]
    e = m.cable_direction
    np.testing.assert_allclose(dK[np.ix_(t, t)], 1e3 * np.outer(e, e), atol=1e-9)
    assert m.dof_index(0, "ux") == -1 and m.dof_index(-1, "rz") == 59
    b = m.load_vector(m.tip_node, m.cable_direction)
    assert b[t] @ e == pytest.approx(1.0)
    # a custom grounding point: spring axis from the tip to it
    g = (sol.tip[0], sol.tip[1] - 1.0)
    mg = build_fe_model(sol, cable_ground=g)
    np.testing.assert_allclose(mg.spring_direction, [0, -1, 0], atol=1e-15)


# ------------------------------------------------------------------ derivatives
def _fd(build, h):
    mp, mm = build(h), build(-h)
    return (mp.K - mm.K).toarray() / (2 * h), (mp.M - mm.M).toarray() / (2 * h)


def test_matrix_derivatives_vs_central_differences():
    beam = paper.TABLE1_BEAM
    X = _curved_3d(6, 3) * 0.9
    anchor = np.array([0.04, -0.233, 0.0])
    rng = np.random.default_rng(0)
    dX = rng.normal(size=X.shape) * 0.01
    dX[0] = 0.0

    def forces(s, scale=1.0):
        s = np.asarray(s)
        return scale * np.c_[-1.0 + s, 0.5 * s, 0 * s], scale * np.c_[0 * s, 0 * s, 0.03 * s]

    def dforces(s):
        return forces(s, 1.0)

    base = {"tip_mass": 0.015, "cable_ground": anchor, "cable_stiffness": 1e3, "anchor": anchor,
                "cable_tension": 2.0, "prestress": True}
    model = build_fe_model_from_geometry(beam, X, internal_forces=forces, **base)
    cases = {
        "E": ({"E": 1.0}, lambda h: {"beam": beam.replace(E=beam.E + h)}, 1e5),
        "rho": ({"rho": 1.0}, lambda h: {"beam": beam.replace(rho=beam.rho + h)}, 1e-2),
        "nu": ({"nu": 1.0}, lambda h: {"beam": beam.replace(nu=beam.nu + h)}, 1e-5),
        "d_tip": ({"d_tip": 1.0}, lambda h: {"beam": beam.replace(d_tip=beam.d_tip + h)}, 1e-7),
        "d_root": ({"d_root": 1.0}, lambda h: {"beam": beam.replace(d_root=beam.d_root + h)},
                   1e-7),
        "tip_mass": ({"tip_mass": 1.0}, lambda h: {"tip_mass": 0.015 + h}, 1e-5),
        "k": ({"cable_stiffness": 1.0}, lambda h: {"cable_stiffness": 1e3 + h}, 1e-2),
        "T": ({"cable_tension": 1.0}, lambda h: {"cable_tension": 2.0 + h}, 1e-4),
        "ax": ({"anchor_x": 1.0},
               lambda h: {"anchor": anchor + [h, 0, 0], "cable_ground": anchor + [h, 0, 0]}, 1e-6),
        "forces": ({"internal_forces": dforces},
                   lambda h: {"internal_forces": lambda s: forces(s, 1.0 + h)}, 1e-4),
    }
    for name, (dp, change, h) in cases.items():
        def build(eps, change=change):
            kw = dict(base, beam=beam, internal_forces=forces)
            kw.update(change(eps))
            b = kw.pop("beam")
            return build_fe_model_from_geometry(b, X, **kw)
        dK, dM = fe_matrix_derivatives(model, None, dp)
        fK, fM = _fd(build, h)
        # central differences carry O(h^2) truncation and eps/h rounding: ~1e-7 relative
        for exact, approx in ((dK.toarray(), fK), (dM.toarray(), fM)):
            scale = max(np.abs(exact).max(), np.abs(approx).max(), 1e-300)
            assert np.abs(exact - approx).max() <= 1e-6 * scale, name
    # node coordinates along a random direction
    dK, dM = fe_matrix_derivatives(model, dX, None)

    def build_x(eps):
        return build_fe_model_from_geometry(beam, X + eps * dX, internal_forces=forces,
                                            s_nodes=model.s_nodes, **base)
    fK, fM = _fd(build_x, 1e-6)
    assert np.abs(dK.toarray() - fK).max() <= 1e-6 * np.abs(fK).max()
    assert np.abs(dM.toarray() - fM).max() <= 1e-6 * np.abs(fM).max()
    # the derivative does not mutate the model
    np.testing.assert_array_equal(model.node_coords, X)


# ------------------------------------------------------------------ bad input
def test_bad_input():
    sol = casbeam.solve_elastica(paper.TABLE1_BEAM, tip_mass=0.015)
    with pytest.raises(ValueError, match="n_elements"):
        build_fe_model(sol, n_elements=0)
    with pytest.raises(TypeError, match="n_elements"):
        build_fe_model(sol, n_elements=2.5)
    with pytest.raises(TypeError, match="static"):
        build_fe_model("not a solution")
    bad = dataclasses.replace(sol, converged=False)
    with pytest.raises(StaticNotConvergedError, match="did not converge"):
        build_fe_model(bad)
    with pytest.raises(ValueError, match="tip_mass"):
        build_fe_model(sol, tip_mass=-1.0)
    with pytest.raises(ValueError, match="cable_ground"):
        build_fe_model(sol, cable_ground="base")
    with pytest.raises(ValueError, match="orientation"):
        build_fe_model_from_geometry(UNIFORM, _straight(UNIFORM, 3), orientation=(1, 0, 0))
    with pytest.raises(ValueError, match="node_coords"):
        build_fe_model_from_geometry(UNIFORM, np.zeros((1, 3)))
    with pytest.raises(ValueError, match="coincident"):
        build_fe_model_from_geometry(UNIFORM, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="prestress"):
        build_fe_model_from_geometry(UNIFORM, _straight(UNIFORM, 3), prestress=True)
    m = build_fe_model(sol, n_elements=2)
    with pytest.raises(ValueError, match="component"):
        m.dof_index(1, "uw")
    with pytest.raises(ValueError, match="node"):
        m.dof_index(5, "ux")
    with pytest.raises(ValueError, match="n_modes"):
        casbeam.modal_analysis(m, n_modes=m.n_dof + 1)
    with pytest.raises(ValueError, match="d_params"):
        fe_matrix_derivatives(m, None, {"length": 1.0})


@pytest.mark.parametrize("prestress", [False, True])
def test_chain_frequency_derivative_vs_finite_differences(prestress):
    """d(omega^2)/dT through statics + FE: node motion and internal forces from the elastica."""
    beam = paper.TABLE1_BEAM

    def chain(T):
        sol = casbeam.solve_elastica(beam, cable=paper.cable(3, tension=T), tip_mass=0.015)
        m = build_fe_model(sol, prestress=prestress)
        return sol, m, casbeam.modal_analysis(m, 6)

    T0, h = 2.015, 1e-4
    sol, m, r = chain(T0)
    sens = sol.sensitivity("tension")
    ev = sens.evaluate(m.s_nodes)
    dX = np.c_[ev.x, ev.y, np.zeros(m.n_nodes)]
    dK, dM = fe_matrix_derivatives(m, dX, {"cable_tension": 1.0, "internal_forces": sens})
    phi, lam = r.mode_shapes, r.eigenvalues
    dlam = np.einsum("ij,ij->j", phi, dK @ phi) - lam * np.einsum("ij,ij->j", phi, dM @ phi)
    fd = (chain(T0 + h)[2].eigenvalues - chain(T0 - h)[2].eigenvalues) / (2 * h)
    # simple modes; central differences of the whole chain have O(h^2) ~ 1e-8 truncation and
    # solver-tolerance noise: measured agreement 3e-7 (no prestress) and 1e-7 (prestress)
    np.testing.assert_allclose(dlam, fd, rtol=3e-6)


# ---------------------------------------------------------------------------------- issue 13
import json  # noqa: E402
import pickle  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

from casbeam.errors import InaccurateSolutionWarning  # noqa: E402

PINS = json.loads((Path(__file__).parent / "data" / "pinned_modal_010aa53.json").read_text())


class _Stored:
    """Internal forces (fx, fy, moment) stored at exactly the Gauss points of the pinned mesh."""

    def __init__(self, F):
        self.F = np.asarray(F, float)

    def __call__(self, s):
        if np.size(s) != self.F.shape[0]:
            raise ValueError("asked at other points than the stored Gauss points")
        z = np.zeros(self.F.shape[0])
        return np.c_[self.F[:, 0], self.F[:, 1], z], np.c_[z, z, self.F[:, 2]]


@pytest.mark.parametrize("rec", PINS["stage"],
                         ids=[f"cfg{r['config']}-prestress{r['prestress']}" for r in PINS["stage"]])
def test_pinned_values_of_commit_010aa53(rec):
    # The FE stage's inputs (node positions, Gauss-point forces and their tension derivatives)
    # were stored with the numbers of commit 010aa53, before the speed work, so only the
    # element, assembly, eigen and derivative code is under test.  Issue 13: frequencies and
    # d lambda identical to 1e-10 relative (measured: 2e-11 and 1e-11, rounding of the
    # reordered sums).
    anchor = rec["anchor"]
    model = build_fe_model_from_geometry(
        paper.TABLE1_BEAM, rec["node_coords"], rec["s_nodes"], tip_mass=rec["tip_mass"],
        cable_ground=anchor, cable_stiffness=rec["cable_stiffness"], anchor=anchor,
        cable_tension=rec["cable_tension"], internal_forces=_Stored(rec["gauss_forces"]),
        prestress=rec["prestress"])
    res = casbeam.modal_analysis(model, 10)
    np.testing.assert_allclose(res.frequencies_hz, rec["frequencies_hz"], rtol=1e-10, atol=0)
    if "dlambda_T" in rec:
        dK, dM = fe_matrix_derivatives(model, rec["d_node_coords"], {
            "cable_tension": 1.0, "internal_forces": _Stored(rec["d_gauss_forces"])})
        phi, lam = res.mode_shapes, res.eigenvalues
        dlam = np.einsum("ij,ij->j", phi, dK @ phi) - lam * np.einsum("ij,ij->j", phi, dM @ phi)
        ref = np.asarray(rec["dlambda_T"])
        assert np.max(np.abs(dlam - ref)) <= 1e-10 * np.max(np.abs(ref))


def test_pinned_chain_of_commit_010aa53():
    # the whole chain re-solves the statics, which its own stage may refine or rescale within
    # its tolerance (residual 1e-10): 1e-8 relative here, the 1e-10 pin of the FE stage above
    worst_f = worst_d = 0.0
    for rec in PINS["chain"][::3]:
        cab = None if rec["tension"] is None else paper.cable(rec["config"], rec["tension"])
        st = casbeam.solve_elastica(paper.TABLE1_BEAM, cable=cab, tip_mass=paper.TIP_MASS)
        fo = dict(rec["fe_options"])
        if not isinstance(fo["cable_ground"], str):
            fo["cable_ground"] = tuple(fo["cable_ground"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", InaccurateSolutionWarning)
            res = casbeam.modal_analysis(build_fe_model(st, **fo), 10)
        d = casbeam.frequency_sensitivities(st, list(rec["dfdp"]), modal=res, **fo)
        worst_f = max(worst_f, np.max(np.abs(res.frequencies_hz / rec["frequencies_hz"] - 1)))
        for p, v in rec["dfdp"].items():
            v = np.asarray(v)
            worst_d = max(worst_d, np.max(np.abs(np.asarray(d[p].dfdp) - v)) / np.max(np.abs(v)))
    assert worst_f <= 1e-8 and worst_d <= 1e-8


@pytest.fixture(scope="module")
def config3():
    return casbeam.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(3), tip_mass=paper.TIP_MASS)


def test_dense_and_sparse_assembly_agree(config3):
    # the small-model dense copies are scattered from the same values as the CSR matrices
    m = build_fe_model(config3)
    np.testing.assert_array_equal(m._dense[0], m.K.toarray())
    np.testing.assert_array_equal(m._dense[1], m.M.toarray())
    assert build_fe_model(config3, n_elements=60)._dense is None    # 360 DOFs: sparse only


def test_flags_and_sizes_are_validated(config3):
    with pytest.raises(TypeError, match="prestress must be True or False"):
        build_fe_model(config3, prestress="no")
    with pytest.raises(TypeError, match="prestress"):
        build_fe_model_from_geometry(UNIFORM, _straight(UNIFORM, 4), prestress="no")
    with pytest.raises(TypeError, match="clamp"):
        build_fe_model_from_geometry(UNIFORM, _straight(UNIFORM, 4), clamp=1)
    # refused before anything is allocated, naming the allowed range
    with pytest.raises(ValueError, match=r"n_elements = 10000000 is out of range \(allowed: 1\.\."):
        build_fe_model(config3, n_elements=10**7)
    with pytest.raises(ValueError, match="'auto'"):
        build_fe_model(config3, n_elements="fine")
    with pytest.raises(TypeError, match="n_elements"):
        build_fe_model(config3, n_elements=10.0)
    with pytest.raises(ValueError, match="frequency_rtol"):
        build_fe_model(config3, n_elements="auto", frequency_rtol=0.5)
    with pytest.raises(ValueError, match="n_gauss"):
        build_fe_model(config3, n_gauss=50)


def test_models_and_modes_pickle_with_short_repr(config3):
    model = build_fe_model(config3, prestress=True)
    res = casbeam.modal_analysis(model, 4)
    back = pickle.loads(pickle.dumps(res))
    np.testing.assert_array_equal(back.frequencies_hz, res.frequencies_hz)
    # the unpickled model still carries its static internal forces (no closure was lost)
    dK0 = fe_matrix_derivatives(model, d_params={"internal_forces": config3})[0]
    dK1 = fe_matrix_derivatives(back.model, d_params={"internal_forces": back.model.static})[0]
    np.testing.assert_allclose(dK1.toarray(), dK0.toarray(), rtol=0, atol=1e-12 * abs(dK0).max())
    for obj in (model, res):
        text = repr(obj)
        assert "\n" not in text and len(text) < 250
        assert "<table>" in obj._repr_html_()


def _loop(turns):
    rod = TaperedBeam(1.0, 0.01, 0.01, 70e9, 2700.0)
    return casbeam.solve_elastica(rod, tip_moment=2 * np.pi * turns * rod.EI(0.0), gravity=0.0)


def test_coarse_mesh_on_a_wound_rod_warns_paper_does_not(config3):
    # two full turns over 10 elements: 1.26 rad per element > MAX_ELEMENT_TURN, and the
    # frequencies are indeed far off (24 % measured; > 15 % asserted) against 320 elements
    wound = _loop(2.0)
    with pytest.warns(InaccurateSolutionWarning, match="n_elements='auto'"):
        coarse = casbeam.modal_analysis(build_fe_model(wound, n_elements=10), 4)
    fine = casbeam.modal_analysis(build_fe_model(wound, n_elements=320), 4)
    assert np.min(np.abs(coarse.frequencies_hz / fine.frequencies_hz - 1)) > 0.15
    with warnings.catch_warnings():
        warnings.simplefilter("error", InaccurateSolutionWarning)
        for cfg in (1, 2, 3, 6):   # the paper's shapes keep their default silently
            cab = None if cfg == 1 else paper.cable(cfg)
            build_fe_model(casbeam.solve_elastica(paper.TABLE1_BEAM, cable=cab,
                                                  tip_mass=paper.TIP_MASS))
        build_fe_model(_loop(2.0), n_elements=40)


# ------------------------------------------------------- independent reference (issue 13 speed work)
def _reference_matrices(X, s, beam, m_tip, k_c, ground):
    """Dense K, M (clamped root) of straight Hermite/linear 3D beam elements, written from the
    textbook forms element by element and Gauss point by Gauss point: no code shared with
    casbeam.fem (whose element core is a cached-table matrix product).  Complex-safe."""
    xg, wg = np.polynomial.legendre.leggauss(5)
    xg, wg = 0.5 * (xg + 1.0), 0.5 * wg
    ne = X.shape[0] - 1
    dt = np.result_type(X, complex if np.iscomplexobj(ground) else float)
    n = 6 * (ne + 1)
    K = np.zeros((n, n), dt)
    M = np.zeros((n, n), dt)
    E, rho, G = beam.E, beam.rho, beam.E / (2 * (1 + beam.nu))
    for e in range(ne):
        d = X[e + 1] - X[e]
        Le = np.sqrt(d @ d)
        e1 = d / Le
        e2 = np.array([-e1[1], e1[0], 0 * e1[0]])          # z x e1
        e2 = e2 / np.sqrt(e2 @ e2)
        e3 = np.array([e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                       e1[0] * e2[1] - e1[1] * e2[0]])
        T = np.kron(np.eye(4), np.stack([e1, e2, e3], axis=1))
        ke = np.zeros((12, 12), dt)
        me = np.zeros((12, 12), dt)
        for x, w in zip(xg, wg):
            D = beam.diameter(s[e] + x * (s[e + 1] - s[e]))
            A, I = np.pi * D**2 / 4, np.pi * D**4 / 64
            b = {k: np.zeros(12, dt) for k in ("ax", "tor", "b2", "b3", "u1", "t1", "u2", "u3")}
            b["ax"][[0, 6]] = [-1 / Le, 1 / Le]
            b["tor"][[3, 9]] = [-1 / Le, 1 / Le]
            b["u1"][[0, 6]] = [1 - x, x]
            b["t1"][[3, 9]] = [1 - x, x]
            H = [1 - 3 * x**2 + 2 * x**3, Le * (x - 2 * x**2 + x**3), 3 * x**2 - 2 * x**3,
                 Le * (x**3 - x**2)]
            ddH = [(12 * x - 6) / Le**2, (6 * x - 4) / Le, (6 - 12 * x) / Le**2,
                   (6 * x - 2) / Le]
            b["u2"][[1, 5, 7, 11]] = H
            b["b2"][[1, 5, 7, 11]] = ddH
            b["u3"][[2, 4, 8, 10]] = [H[0], -H[1], H[2], -H[3]]
            b["b3"][[2, 4, 8, 10]] = [ddH[0], -ddH[1], ddH[2], -ddH[3]]
            for k, c in (("ax", E * A), ("tor", 2 * G * I), ("b2", E * I), ("b3", E * I)):
                ke += w * Le * c * np.outer(b[k], b[k])
            for k, c in (("u1", rho * A), ("u2", rho * A), ("u3", rho * A), ("t1", 2 * rho * I)):
                me += w * Le * c * np.outer(b[k], b[k])
        sl = slice(6 * e, 6 * e + 12)
        K[sl, sl] += T @ ke @ T.T
        M[sl, sl] += T @ me @ T.T
    t = slice(6 * ne, 6 * ne + 3)
    M[t, t] += m_tip * np.eye(3)
    dg = ground - X[-1]
    eg = dg / np.sqrt(dg @ dg)
    K[t, t] += k_c * np.outer(eg, eg)
    return K[6:, 6:], M[6:, 6:]


@pytest.mark.parametrize("seed", range(12))
def test_random_rods_match_an_independent_assembly(seed):
    # seeded rods off the paper's path: length 0.3-3 m, root 2-20 mm, taper 0.1-1,
    # E 1-200 GPa, rho 1000-8000, nu 0.2-0.45, tip mass 0-0.1 kg, a cable spring to a random
    # ground, nodes on a random 3D curve with uneven spacing, 3-30 elements
    rng = np.random.default_rng(100 + seed)
    d = rng.uniform(0.002, 0.02)
    rod = TaperedBeam(rng.uniform(0.3, 3.0), d, d * rng.uniform(0.1, 1.0),
                      10 ** rng.uniform(9, np.log10(2e11)), rng.uniform(1000, 8000),
                      nu=rng.uniform(0.2, 0.45))
    ne = int(rng.integers(3, 31))
    t = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, ne - 1)]))
    ang = np.cumsum(rng.normal(0, 0.6, ne + 1)) * 0.3
    X = np.c_[np.cos(ang), np.sin(ang), 0.1 * np.sin(3 * ang)] * rod.length
    X[1:] = X[0] + np.cumsum(np.diff(X, axis=0) * np.diff(t)[:, None] * (ne / 1.0), axis=0) / ne
    chord = np.linalg.norm(np.diff(X, axis=0), axis=1)
    s = np.concatenate([[0], np.cumsum(chord)]) * rod.length / chord.sum()
    ground = X[-1] + rng.normal(0, 0.3, 3)
    m_tip, k_c = rng.uniform(0, 0.1), rng.uniform(0, 1e4)
    model = build_fe_model_from_geometry(rod, X, s, tip_mass=m_tip, cable_ground=ground,
                                         cable_stiffness=k_c)
    K, M = _reference_matrices(X, s, rod, m_tip, k_c, ground)
    # same quadrature, other summation order: agreement at rounding, entry by entry relative
    # to sqrt(K_ii K_jj) (the axial terms are up to 1e8 x the bending and torsion ones, so a
    # tolerance on the largest entry would not see an error in the small ones)
    def close(A, B, rtol, scale):
        d = np.sqrt(np.abs(np.diagonal(scale)))
        return np.max(np.abs(A - B) / np.outer(d, d)) <= rtol

    assert close(model.K.toarray(), K, 1e-12, K)
    assert close(model.M.toarray(), M, 1e-12, M)
    # the complex-step derivative for a random node motion, against the reference
    # differentiated by its own complex step (1e-10: the derivative of a rotation mixes the
    # axial terms into the bending entries, losing ~2 digits to rounding there)
    dX = rng.normal(0, 1e-2, X.shape)
    dX[0] = 0.0
    dK, dM = fe_matrix_derivatives(model, dX)
    h = 1e-30
    Kc, Mc = _reference_matrices(X + 1j * h * dX, s, rod, m_tip, k_c, ground + 0j)
    assert close(dK.toarray(), Kc.imag / h, 1e-10, K)
    assert close(dM.toarray(), Mc.imag / h, 1e-10, M)
