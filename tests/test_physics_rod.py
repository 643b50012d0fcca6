"""Rod and sensor physics of the FE model (casbeam/fem/_physics.py) against closed forms:
Timoshenko shear and rotary inertia, the sensor cable's tip spring, and the out-of-plane
geometric stiffness of the gravity bending moment (lateral-torsional buckling)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import brentq

import casbeam
from casbeam import (TaperedBeam, build_fe_model, build_fe_model_from_geometry, modal_analysis,
                     solve_elastica)
from casbeam.fem import _physics

THICK = TaperedBeam(1.0, 0.1, 0.1, 70e9, 2700.0)      # L / d = 10: shear worth 0.6 % on f1
SLIM = TaperedBeam(1.0, 0.01, 0.01, 70e9, 2700.0)


def _in_plane(modal):
    return np.asarray(modal.frequencies_hz)[np.asarray(modal.planes) == "in-plane"]


def _sign_roots(fn, grid):
    v = np.array([fn(f) for f in grid])
    return np.array([brentq(fn, grid[i], grid[i + 1], xtol=1e-12)
                     for i in np.flatnonzero(np.sign(v[1:]) != np.sign(v[:-1]))])


def _timoshenko_det(rod, kappa, f):
    """Frequency determinant of the uniform Timoshenko cantilever (clamped-free).

    W, Psi ~ exp(l x): kGA (l^2 W - l Psi) + rho A w^2 W = 0 and EI l^2 Psi + kGA (l W - Psi)
    + rho I w^2 Psi = 0 give kGA EI l^4 + (kGA rho I + rho A EI) w^2 l^2
    + rho A w^2 (rho I w^2 - kGA) = 0; boundary conditions W = Psi = 0 at the root,
    EI Psi' = 0 and kGA (W' - Psi) = 0 at the tip."""
    w, L, d = 2 * np.pi * f, rod.length, rod.d_root
    A, I = np.pi * d**2 / 4, np.pi * d**4 / 64
    EI, kGA, rA, rI = rod.E * I, kappa * rod.G * A, rod.rho * A, rod.rho * I
    cols = []
    for r in np.roots([kGA * EI, (kGA * rI + rA * EI) * w**2, rA * w**2 * (rI * w**2 - kGA)]).real:
        q = kGA * r + rA * w**2
        if r > 0:   # W = cosh, Psi = c sinh;  W = sinh, Psi = c cosh
            a = np.sqrt(r)
            c = q / (kGA * a)
            ch, sh = np.cosh(a * L), np.sinh(a * L)
            cols += [[1.0, 0.0, EI * c * a * ch, kGA * (a - c) * sh],
                     [0.0, c, EI * c * a * sh, kGA * (a - c) * ch]]
        else:       # W = cos, Psi = c sin;  W = sin, Psi = -c cos
            b = np.sqrt(-r)
            c = q / (kGA * b)
            co, si = np.cos(b * L), np.sin(b * L)
            cols += [[1.0, 0.0, EI * c * b * co, -kGA * (b + c) * si],
                     [0.0, -c, EI * c * b * si, kGA * (b + c) * co]]
    D = np.array(cols).T
    return np.linalg.det(D / np.abs(D).max(axis=1, keepdims=True))


def test_timoshenko_matches_the_cantilever_frequency_equation():
    kappa = _physics.circular_shear_coefficient(THICK.nu)
    assert kappa == pytest.approx(6 * 1.3 / 8.8)
    st = solve_elastica(THICK, gravity=0.0)
    f_fe = _in_plane(modal_analysis(build_fe_model(
        st, n_elements=40, physics={"rod_shear_coefficient": kappa}), n_modes=12))[:3]
    f_ex = _sign_roots(lambda f: _timoshenko_det(THICK, kappa, f), np.linspace(5, 1500, 3000))[:3]
    np.testing.assert_allclose(f_fe, f_ex, rtol=3e-4)
    np.testing.assert_allclose(f_fe[0], f_ex[0], rtol=1e-5)
    # Euler-Bernoulli is 0.6 / 3.9 / 8.9 % too stiff here: the test discriminates
    f_eb = _in_plane(modal_analysis(build_fe_model(st, n_elements=40), n_modes=12))[:3]
    assert np.all(f_eb / f_ex - 1 > [0.005, 0.03, 0.08])
    # the out-of-plane bending modes get the same correction (the other bending plane)
    res = modal_analysis(build_fe_model(st, n_elements=40,
                                        physics={"rod_shear_coefficient": kappa}), n_modes=12)
    f_out = np.asarray(res.frequencies_hz)[np.asarray(res.planes) == "out-of-plane"][:2]
    np.testing.assert_allclose(f_out, f_ex[:2], rtol=3e-4)


def test_rotary_inertia_alone_is_the_rayleigh_beam():
    # kappa = inf: rotary inertia only; the Rayleigh cantilever equation is the Timoshenko one
    # with kGA -> inf (taken as 1e6 x the physical value)
    st = solve_elastica(THICK, gravity=0.0)
    f_fe = _in_plane(modal_analysis(build_fe_model(
        st, n_elements=40, physics={"rod_shear_coefficient": np.inf}), n_modes=12))[:3]
    f_ex = _sign_roots(lambda f: _timoshenko_det(THICK, 1e6, f), np.linspace(5, 1500, 3000))[:3]
    np.testing.assert_allclose(f_fe, f_ex, rtol=3e-4)


def test_timoshenko_is_below_0p05_percent_on_the_paper_rod():
    # issue 24: shear and rotary inertia of the slender tapered rod are negligible
    kappa = _physics.circular_shear_coefficient(0.3)
    worst = 0.0
    for c in (1, 3, 6):
        st = solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(c)
                            if c > 1 else None, tip_mass=0.015)
        f0 = modal_analysis(build_fe_model(st, prestress=True, tip_mass=0.008), n_modes=10)
        f1 = modal_analysis(build_fe_model(st, prestress=True, tip_mass=0.008,
                                           physics={"rod_shear_coefficient": kappa}), n_modes=10)
        rel = np.asarray(f1.frequencies_hz) / np.asarray(f0.frequencies_hz) - 1
        assert np.all(rel <= 1e-9)                       # always softer
        worst = max(worst, float(np.max(-rel)))
    assert 1e-6 < worst <= 5e-4


def _tip_spring_det(rod, k, f):
    # cantilever w = a cosh + b sinh + c cos + d sin, tip: w'' = 0, EI w''' = k w
    EI, mu, L = rod.EI(0.0), rod.mass_per_length(0.0), rod.length
    b = (mu * (2 * np.pi * f) ** 2 / EI) ** 0.25
    ch, sh, co, si = np.cosh(b * L), np.sinh(b * L), np.cos(b * L), np.sin(b * L)
    A = np.array([[1, 0, 1, 0], [0, 1, 0, 1], [ch, sh, -co, -si],
                  [EI * b**3 * sh - k * ch, EI * b**3 * ch - k * sh,
                   EI * b**3 * si - k * co, -EI * b**3 * co - k * si]])
    return np.linalg.det(A / np.abs(A).max(axis=1, keepdims=True))


def test_sensor_cable_spring_matches_the_frequency_equation():
    k = 40.0                                              # N/m (rod tip: 3 EI / L^3 = 43 N/m)
    st = solve_elastica(SLIM, gravity=0.0)
    res = modal_analysis(build_fe_model(st, n_elements=40,
                                        physics={"sensor_cable_stiffness": k}), n_modes=12)
    f_ex = _sign_roots(lambda f: _tip_spring_det(SLIM, k, f), np.linspace(0.5, 500, 5000))[:3]
    for plane in ("in-plane", "out-of-plane"):            # isotropic spring: both planes
        f = np.asarray(res.frequencies_hz)[np.asarray(res.planes) == plane][:3]
        np.testing.assert_allclose(f, f_ex, rtol=2e-5)
    # per-axis: a spring along Z only stiffens the out-of-plane modes alone
    one = modal_analysis(build_fe_model(st, n_elements=40,
                                        physics={"sensor_cable_stiffness": (0, 0, k)}), n_modes=6)
    np.testing.assert_allclose(np.asarray(one.frequencies_hz)[np.asarray(one.planes)
                                                              == "out-of-plane"][:2], f_ex[:2],
                               rtol=2e-5)


@pytest.mark.parametrize("name, phys, h", [
    ("sensor_cable_stiffness", {"sensor_cable_stiffness": 3.0}, 1e-3),
    ("rod_shear_coefficient", {"rod_shear_coefficient": 0.886}, 1e-4),
    ("root_rotational_stiffness", {"root_rotational_stiffness": 300.0,
                                   "rod_shear_coefficient": 0.886,
                                   "sensor_cable_stiffness": 3.0}, 1e-3),
])
def test_rod_physics_derivatives_are_exact(name, phys, h):
    st = solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2), tip_mass=0.015)
    model = build_fe_model(st, tip_mass=0.008, prestress=True, physics=phys)
    dK, dM = _physics.derivative(model, name)

    def mats(delta):
        p = {**phys, name: float(phys[name]) + delta}
        m = build_fe_model(st, tip_mass=0.008, prestress=True, physics=p)
        return m.K.toarray(), m.M.toarray()

    (K1, M1), (K2, M2) = mats(h), mats(-h)
    for num, ex in (((K1 - K2) / (2 * h), dK), ((M1 - M2) / (2 * h), dM)):
        assert np.abs(num - ex).max() <= 1e-6 * max(np.abs(ex).max(), np.abs(dK).max(), 1e-300)


def test_rod_physics_are_validated():
    st = solve_elastica(SLIM, gravity=0.0)
    with pytest.raises(ValueError, match="> 0"):
        build_fe_model(st, physics={"rod_shear_coefficient": 0.0})
    with pytest.raises(ValueError, match="nonnegative"):
        build_fe_model(st, physics={"sensor_cable_stiffness": -1.0})
    with pytest.raises(ValueError, match="finite"):
        build_fe_model(st, physics={"sensor_cable_stiffness": np.inf})
    # kappa = inf is allowed (rotary inertia only), zero sensor stiffness is the plain model
    plain = build_fe_model(st)
    zero = build_fe_model(st, physics={"sensor_cable_stiffness": 0.0})
    np.testing.assert_array_equal(plain.K.toarray(), zero.K.toarray())


# ------------------------------------------------------------- gravity prestress out of plane
def _buckling_factor(forces, n=60):
    """Smallest load factor of K0 + lam Kg(forces) singular, straight cantilever along X."""
    xyz = np.c_[np.linspace(0, 1, n + 1), np.zeros(n + 1), np.zeros(n + 1)]
    K0 = build_fe_model_from_geometry(SLIM, xyz).K.toarray()
    K1 = build_fe_model_from_geometry(SLIM, xyz, internal_forces=forces, prestress=True).K.toarray()
    lam = sla.eigvals(K0, -(K1 - K0))
    lam = lam[np.isfinite(lam)]
    lam = np.real(lam[np.abs(np.imag(lam)) < 1e-6 * np.abs(lam)])
    return float(np.min(np.abs(lam)))


@pytest.mark.parametrize("load, coefficient, power, rtol", [
    ("tip", 4.0126, 2, 2e-4),          # Prandtl / Michell: P L^2 = 4.013 sqrt(EI GJ)
    ("weight", 12.85, 3, 1e-3),        # own weight: q L^3 = 12.85 sqrt(EI GJ) (Timoshenko-Gere)
])
def test_bending_moment_stiffens_the_out_of_plane_bending_and_torsion(load, coefficient,
                                                                     power, rtol):
    """The in-plane bending moment of the statics (here a tip load or the self-weight, both
    down -Y) enters the out-of-plane geometric stiffness through the bending-torsion terms
    ``M3 (u3' th1' - th1 u3'')``: the lateral-torsional buckling load of the straight
    cantilever is the closed form (prebuckling deflection neglected, load at the axis)."""
    def forces(s):
        s = np.asarray(s)
        z = np.zeros_like(s)
        if load == "tip":       # unit tip load: n = -e_Y, moment about Z of the outer part
            return np.c_[z, -np.ones_like(s), z], np.c_[z, z, -(1 - s)]
        return np.c_[z, -(1 - s), z], np.c_[z, z, -(1 - s) ** 2 / 2]   # unit weight per length

    EI, GJ = SLIM.EI(0.0), SLIM.G * 2 * SLIM.EI(0.0) / SLIM.E
    assert _buckling_factor(forces) == pytest.approx(coefficient * np.sqrt(EI * GJ), rel=rtol)


def test_paper_statics_carry_the_self_weight_moment_into_the_fe_model():
    # config 1 (no cable): the root moment the FE model's geometric stiffness uses is the
    # weight of rod and accelerometer times their lever arms
    rod = casbeam.paper.TABLE1_BEAM
    st = solve_elastica(rod, tip_mass=0.015)
    model = build_fe_model(st, prestress=True)
    s = np.linspace(0, rod.length, 4001)
    x = np.asarray(st.evaluate(s).x)
    mu = np.asarray(rod.mass_per_length(s))
    f = mu * 9.81 * (x - x[0])
    arm = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(s))) + 0.015 * 9.81 * (x[-1] - x[0])
    n, m = model._internal_forces(np.array([0.0]))
    assert abs(float(m[0, 2])) == pytest.approx(arm, rel=1e-4)
    assert float(np.linalg.norm(n[0])) == pytest.approx(9.81 * (float(np.sum(
        0.5 * (mu[1:] + mu[:-1]) * np.diff(s))) + 0.015), rel=1e-4)
    # and dropping the moments from the prestress changes the out-of-plane frequencies
    no_m = build_fe_model_from_geometry(
        rod, model.node_coords, model.s_nodes, tip_mass=model.tip_mass, prestress=True,
        internal_forces=lambda q: (model._internal_forces(q)[0], 0 * model._internal_forces(q)[1]))
    f1 = modal_analysis(model, n_modes=6)
    f0 = modal_analysis(no_m, n_modes=6)
    out = np.asarray(f1.planes) == "out-of-plane"
    assert np.max(np.abs(np.asarray(f1.frequencies_hz)[out] /
                         np.asarray(f0.frequencies_hz)[out] - 1)) > 1e-4
