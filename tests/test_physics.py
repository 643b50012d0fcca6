"""Optional boundary physics of the FE model (casbeam/fem/_physics.py) against closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

import casbeam
from casbeam import TaperedBeam, build_fe_model, modal_analysis, solve_elastica
from casbeam.fem import _physics

ROD = TaperedBeam(1.0, 0.01, 0.01, 70e9, 2700.0)      # uniform aluminium rod, 1 m, 10 mm


def _straight(tip_mass=0.0):
    return solve_elastica(ROD, tip_mass=tip_mass, gravity=0.0)


def _bending(modal, plane="in-plane"):
    f = np.asarray(modal.frequencies_hz)
    return f[np.asarray(modal.planes) == plane]


def _roots(det, n, fmax=2000.0):
    """The first ``n`` frequencies [Hz] where the 4x4 frequency determinant changes sign."""
    EI, mu, L = ROD.EI(0.0), ROD.mass_per_length(0.0), ROD.length
    grid = np.linspace(0.05, fmax, 40000)
    vals = []
    for f in grid:
        b = (mu * (2 * np.pi * f) ** 2 / EI) ** 0.25
        vals.append(det(b, 2 * np.pi * f, EI, L))
    vals = np.array(vals)
    out = []
    for i in np.flatnonzero(np.sign(vals[1:]) != np.sign(vals[:-1])):
        g = lambda f: det((mu * (2 * np.pi * f) ** 2 / EI) ** 0.25, 2 * np.pi * f, EI, L)
        r = brentq(g, grid[i], grid[i + 1], xtol=1e-12)
        if abs(g(0.5 * (grid[i] + grid[i + 1]))) < 1e3 * max(abs(vals[i]), abs(vals[i + 1])):
            out.append(r)
    return np.array(out[:n])


def _rows_tip(b, w, L, m=0.0, J=0.0, EI=1.0):
    ch, sh, c, s = np.cosh(b * L), np.sinh(b * L), np.cos(b * L), np.sin(b * L)
    # EI w''(L) = w^2 J w'(L);  -EI w'''(L) = w^2 m w(L)
    r3 = [EI * b**2 * ch - w**2 * J * b * sh, EI * b**2 * sh - w**2 * J * b * ch,
          -EI * b**2 * c + w**2 * J * b * s, -EI * b**2 * s - w**2 * J * b * c]
    r4 = [-EI * b**3 * sh - w**2 * m * ch, -EI * b**3 * ch - w**2 * m * sh,
          -EI * b**3 * s - w**2 * m * c, EI * b**3 * c - w**2 * m * s]
    return r3, r4


def _det_root_spring(kr=np.inf, kt=np.inf, m=0.0, J=0.0):
    def det(b, w, EI, L):
        # w = a1 cosh + a2 sinh + a3 cos + a4 sin; root: EI w''(0) = kr w'(0), EI w'''(0) = -kt w(0)
        if np.isinf(kt):
            r1 = [1.0, 0.0, 1.0, 0.0]
        else:
            r1 = [kt, EI * b**3, kt, -EI * b**3]
        if np.isinf(kr):
            r2 = [0.0, 1.0, 0.0, 1.0]
        else:
            r2 = [EI * b**2, -kr * b, -EI * b**2, -kr * b]
        r3, r4 = _rows_tip(b, w, L, m, J, EI)
        A = np.array([r1, r2, r3, r4])
        return np.linalg.det(A / np.abs(A).max(axis=1, keepdims=True))
    return det


@pytest.mark.parametrize("kr, kt", [(2e3, np.inf), (np.inf, 5e4), (1e3, 2e4)])
def test_compliant_clamp_matches_the_frequency_equation(kr, kt):
    # axial direction rigid (an axial root spring adds a rigid-rod axial mode, k / m_rod)
    phys = {"root_rotational_stiffness": kr, "root_translational_stiffness": (np.inf, kt, kt)}
    model = build_fe_model(_straight(), n_elements=40, physics=phys)
    f_fe = _bending(modal_analysis(model, n_modes=12))[:3]
    f_ex = _roots(_det_root_spring(kr, kt), 3)
    np.testing.assert_allclose(f_fe, f_ex, rtol=2e-5)
    # the clamp's compliance lowers every bending frequency below the clamped rod's
    f_clamped = _bending(modal_analysis(build_fe_model(_straight(), n_elements=40), n_modes=12))
    assert np.all(f_fe < f_clamped[:3])


def test_rigid_springs_reproduce_the_clamped_model():
    st = solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(3), tip_mass=0.015)
    ref = modal_analysis(build_fe_model(st, prestress=True), n_modes=10).frequencies_hz
    rig = build_fe_model(st, prestress=True, physics={"root_rotational_stiffness": np.inf})
    assert rig.n_dof == 66 and not rig._clamp
    f = modal_analysis(rig, n_modes=10).frequencies_hz
    np.testing.assert_allclose(f, ref, rtol=1e-6)


def test_tip_rotary_inertia_matches_the_frequency_equation():
    m, J = 0.2, 2e-4
    model = build_fe_model(_straight(tip_mass=m), n_elements=40,
                           physics={"tip_body_inertia": J})
    f_fe = _bending(modal_analysis(model, n_modes=12))[:3]
    f_ex = _roots(_det_root_spring(m=m, J=J), 3)
    np.testing.assert_allclose(f_fe, f_ex, rtol=2e-5)


def test_tip_body_drop_is_a_rigid_body_and_a_pendulum():
    st = solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2), tip_mass=0.015)
    e, J = 0.02, np.array([1e-6, 2e-6, 3e-6])
    base = build_fe_model(st, tip_mass=0.008)
    body = build_fe_model(st, tip_mass=0.008, physics={"tip_body_drop": e, "tip_body_inertia": J})
    dM = (body.M - base.M).toarray()
    dK = (body.K - base.K).toarray()
    tip = base.dof_map[-1]
    rng = np.random.default_rng(0)
    v = rng.standard_normal(base.n_dof)
    u, th = v[tip[:3]], v[tip[3:]]
    r = np.array([0.0, -e, 0.0])
    # kinetic energy of the rigid body minus the point mass at the node already in M
    T_body = 0.008 * np.sum((u + np.cross(th, r)) ** 2) + th @ (J * th) - 0.008 * u @ u
    assert v @ dM @ v == pytest.approx(T_body, rel=1e-12)
    # the hanging weight (static tip mass) is a pendulum on the tip rotations about X and Z
    np.testing.assert_allclose(np.diag(dK[np.ix_(tip[3:], tip[3:])]),
                               0.015 * 9.81 * e * np.array([1.0, 0.0, 1.0]), rtol=1e-12)
    assert abs(dK).sum() == pytest.approx(2 * 0.015 * 9.81 * e, rel=1e-12)


@pytest.mark.parametrize("name, phys", [
    ("root_rotational_stiffness", {"root_rotational_stiffness": 300.0}),
    ("root_translational_stiffness", {"root_translational_stiffness": (np.inf, 2e4, 2e4)}),
    ("tip_body_drop", {"tip_body_drop": 0.02, "tip_body_inertia": 1e-6}),
    ("tip_body_inertia", {"tip_body_drop": 0.02, "tip_body_inertia": 1e-6}),
    ("dynamic_tip_mass", {"tip_body_drop": 0.02}),
])
def test_physics_derivatives_are_exact(name, phys):
    st = solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2), tip_mass=0.015)
    model = build_fe_model(st, tip_mass=0.008, prestress=True, physics=phys)
    dK, dM = _physics.derivative(model, name)
    h = {"tip_body_inertia": 1e-8, "dynamic_tip_mass": 1e-5}.get(name, 1e-4)

    def mats(delta):
        p = dict(phys)
        tm = 0.008
        if name == "dynamic_tip_mass":
            tm += delta
        else:
            p[name] = np.asarray(p[name], float) + delta
        m = build_fe_model(st, tip_mass=tm, prestress=True, physics=p)
        return m.K.toarray(), m.M.toarray()

    (K1, M1), (K2, M2) = mats(h), mats(-h)
    scale = max(np.abs(dK).max(), np.abs(dM).max(), 1e-300)
    assert np.abs((K1 - K2) / (2 * h) - dK).max() <= 1e-6 * max(scale, np.abs(dK).max() + 1e-300)
    assert np.abs((M1 - M2) / (2 * h) - dM).max() <= 1e-6 * max(scale, np.abs(dM).max() + 1e-300)


def test_physics_options_are_validated():
    st = _straight()
    with pytest.raises(ValueError, match="unknown physics"):
        build_fe_model(st, physics={"clamp_spring": 1.0})
    with pytest.raises(ValueError, match="nonnegative"):
        build_fe_model(st, physics={"root_rotational_stiffness": -1.0})
    with pytest.raises(TypeError, match="mapping"):
        build_fe_model(st, physics=3.0)


def test_physics_survive_mesh_refinement_and_pickling():
    import pickle
    st = solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(3), tip_mass=0.015)
    phys = {"root_rotational_stiffness": (np.inf, 180.0, 180.0), "tip_body_drop": 0.01}
    model = build_fe_model(st, prestress=True, physics=phys)
    res = modal_analysis(model, n_modes=6, error_estimate=True)     # rebuilt on a finer mesh
    fine = modal_analysis(build_fe_model(st, prestress=True, physics=phys, n_elements=40),
                          n_modes=6)
    err = np.abs(res.frequencies_hz - fine.frequencies_hz)
    assert np.all(err <= 3 * res.frequency_error + 1e-9)
    auto = build_fe_model(st, prestress=True, physics=phys, n_elements="auto", frequency_rtol=1e-3)
    assert not auto._clamp and auto.n_elements >= 10
    back = pickle.loads(pickle.dumps(model))
    np.testing.assert_array_equal(back.K.toarray(), model.K.toarray())
    # no physics: the model is the clamped one, bit for bit
    plain = build_fe_model(st, prestress=True)
    same = build_fe_model(st, prestress=True, physics={})
    np.testing.assert_array_equal(plain.K.toarray(), same.K.toarray())
    assert plain._clamp and same._clamp
