"""Hollow tapered tubes (``TaperedBeam(wall=t)``): annulus section properties through the
statics, the FE model, the sensitivities, the TOML case and the CLI (issue 20)."""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest

import casbeam as cb
from casbeam import Cable, TaperedBeam, solve_elastica
from casbeam import cli

E, RHO, NU = 70e9, 2700.0, 0.3
BETA = (1.8751040687119611, 4.6940911329741745, 7.8547574382376126)   # cantilever beta_n L


def _uniform_tube(D=0.02, t=0.001, L=1.0):
    return TaperedBeam(L, D, D, E, RHO, nu=NU, wall=t)


def _annulus(D, t):
    Di = D - 2 * t
    return np.pi / 4 * (D**2 - Di**2), np.pi / 64 * (D**4 - Di**4)


# ------------------------------------------------------------------------------ sections
def test_section_properties_are_the_annulus():
    rod = TaperedBeam(1.5, 0.03, 0.01, E, RHO, wall=0.002)
    s = np.linspace(0.0, 1.5, 7)
    D = 0.03 + (0.01 - 0.03) * s / 1.5
    A, I = _annulus(D, 0.002)
    np.testing.assert_allclose(rod.area(s), A, rtol=1e-13)
    np.testing.assert_allclose(rod.inertia(s), I, rtol=1e-13)
    np.testing.assert_allclose(rod.polar(s), 2 * I, rtol=1e-13)
    np.testing.assert_allclose(rod.inner_diameter(s), D - 0.004, rtol=1e-14)
    # mass: int rho pi t (D - t) ds, closed form for the linear taper
    mass = RHO * np.pi * 0.002 * (1.5 * (0.03 + 0.01) / 2 - 0.002 * 1.5)
    assert rod.mass == pytest.approx(mass, rel=1e-13)
    np.testing.assert_allclose(rod.area_integral(s), [
        np.pi * 0.002 * (si * 0.03 + (0.01 - 0.03) * si**2 / 3.0 - 0.002 * si) for si in s],
        rtol=1e-13, atol=0)


def test_thin_walls_have_no_cancellation():
    # t / D = 1e-6: the stable forms keep full precision (pi t (D - t), (D^2 + Di^2)(D + Di) 2t)
    from fractions import Fraction as Fr
    D, t = 0.02, 2e-8
    rod = _uniform_tube(D=D, t=t)
    exact_d4 = Fr(D) ** 4 - (Fr(D) - 2 * Fr(t)) ** 4            # exact rational arithmetic
    assert rod.inertia(0.5) == pytest.approx(np.pi / 64 * float(exact_d4), rel=1e-14)
    assert rod.area(0.5) == pytest.approx(np.pi * float(Fr(t) * (Fr(D) - Fr(t))), rel=1e-15)
    # the naive difference of fourth powers loses ~6 digits here
    naive = np.pi / 64 * (D**4 - (D - 2 * t) ** 4)
    assert abs(naive / (np.pi / 64 * float(exact_d4)) - 1) > 1e-12


def test_wall_validation():
    with pytest.raises(ValueError, match="thicker than half"):
        TaperedBeam(1.0, 0.02, 0.01, E, RHO, wall=0.006)
    with pytest.raises(ValueError, match=r"did you mean wall = 0.001 m \(1 mm\)"):
        TaperedBeam(1.0, 0.02, 0.01, E, RHO, wall=1.0)       # mm typed
    for bad in (0.0, -1e-3, float("nan")):
        with pytest.raises(ValueError):
            TaperedBeam(1.0, 0.02, 0.01, E, RHO, wall=bad)
    with pytest.raises(ValueError, match="thicker than half"):       # table: its thinnest point
        TaperedBeam.from_profile(1.0, ([0, 0.5, 1.0], [0.02, 0.004, 0.01]), E, RHO, wall=0.003)
    # wall = D/2 is a solid section: the annulus formulas give the solid's values
    full = TaperedBeam(1.0, 0.02, 0.02, E, RHO, wall=0.01)
    solid = TaperedBeam(1.0, 0.02, 0.02, E, RHO)
    assert full.inertia(0.3) == pytest.approx(solid.inertia(0.3), rel=1e-14)
    assert full.mass == pytest.approx(solid.mass, rel=1e-14)


def test_solid_rod_is_unchanged_by_the_feature():
    rod = TaperedBeam(1.0, 0.02, 0.01, E, RHO)
    assert rod.wall is None and not rod.is_tube
    assert rod.inertia(0.5) == np.pi * 0.015**4 / 64.0
    assert "wall" not in cb.elastica.PARAMETERS and "wall" not in cb.SENSITIVITY_PARAMETERS
    sol = solve_elastica(rod, tip_force=(0.0, -1.0))
    with pytest.raises(ValueError, match="hollow tube"):
        sol.sensitivity("wall")
    with pytest.raises(ValueError, match="hollow tube"):
        cb.frequency_sensitivity(sol, "wall")


# ------------------------------------------------------------------------------ statics
def test_tip_deflection_small_load_closed_form():
    # uniform tube, tip load: PL^3 / (3 EI) (small deflection, relative 1e-6 from the
    # geometric nonlinearity at this load); gravity alone: q L^4 / (8 EI)
    rod = _uniform_tube()
    A, I = _annulus(0.02, 0.001)
    P = 0.05
    sol = solve_elastica(rod, tip_force=(0.0, -P), gravity=0.0)
    assert sol.tip[1] == pytest.approx(-P / (3 * E * I), rel=1e-6)
    sol = solve_elastica(rod, gravity=9.81)
    assert sol.tip[1] == pytest.approx(-RHO * A * 9.81 / (8 * E * I), rel=1e-5)


def test_large_deflection_equals_the_equivalent_solid_rod():
    # without gravity only EI matters: a tube and the solid rod of the same I bend the same,
    # far into the nonlinear range (a linear taper of I is not a linear taper of D, so uniform)
    rod = _uniform_tube(D=0.02, t=0.0015)
    d_eq = (64 * float(rod.inertia(0.0)) / np.pi) ** 0.25
    solid = TaperedBeam(1.0, d_eq, d_eq, E, RHO)
    P = 3.0 * float(rod.EI(0.0))                   # PL^2 / EI = 3: a large bend
    kw = dict(tip_force=(0.0, -P), gravity=0.0)
    a, b = solve_elastica(rod, **kw), solve_elastica(solid, **kw)
    assert a.tip[1] < -0.5
    np.testing.assert_allclose(a.tip, b.tip, atol=1e-9)
    # with a cable too
    kw = dict(cable=Cable((0.1, -0.6), 2 * P), gravity=0.0)
    np.testing.assert_allclose(solve_elastica(rod, **kw).tip, solve_elastica(solid, **kw).tip,
                               atol=1e-9)


def test_table_profile_tube_equals_linear_taper_tube():
    lin = TaperedBeam(1.2, 0.016, 0.006, E, RHO, wall=0.001)
    tab = TaperedBeam.from_profile(1.2, ([0.0, 1.2], [0.016, 0.006]), E, RHO, wall=0.001)
    kw = dict(cable=Cable((0.1, -0.4), 3.0), tip_mass=0.01)
    a, b = solve_elastica(lin, **kw), solve_elastica(tab, **kw)
    np.testing.assert_allclose(a.tip, b.tip, atol=1e-10)
    np.testing.assert_allclose(a.clamp_moment, b.clamp_moment, rtol=1e-9)
    # and the callable profile
    fn = lambda s: 0.016 + (0.006 - 0.016) * np.asarray(s) / 1.2   # noqa: E731
    c = solve_elastica(TaperedBeam.from_profile(1.2, fn, E, RHO, wall=0.001), **kw)
    np.testing.assert_allclose(a.tip, c.tip, atol=1e-9)


def test_tube_and_solid_problems_do_not_share_a_mesh():
    # same geometry numbers, solid then tube then solid: each solve is its own residual
    solid = TaperedBeam(1.0, 0.02, 0.01, E, RHO)
    tube = solid.replace(wall=0.002)
    kw = dict(tip_force=(0.0, -5.0))
    s1 = solve_elastica(solid, **kw)
    t1 = solve_elastica(tube, **kw)
    s2 = solve_elastica(solid, **kw)
    assert np.array_equal(s1.tip, s2.tip)
    assert t1.tip[1] < s1.tip[1] - 1e-3                 # the tube is softer
    assert pickle.loads(pickle.dumps(t1._impl.prob)).tube


# ------------------------------------------------------------------------------ derivatives
TUBES = {
    "linear": lambda: TaperedBeam(1.0, 0.02, 0.01, E, RHO, wall=0.0015),
    "table": lambda: TaperedBeam.from_profile(1.0, ([0.0, 0.4, 0.4, 1.0],
                                                    [0.02, 0.016, 0.012, 0.008]), E, RHO,
                                              wall=0.0015),
}
LOADS = dict(cable=Cable((0.08, -0.5), 4.0), tip_mass=0.02, tip_force=(0.1, -1.0))
FIELDS = ("x", "y", "psi", "moment", "force_x", "force_y", "axial_force", "shear_force")


@pytest.mark.parametrize("kind", sorted(TUBES))
def test_wall_derivative_matches_finite_differences(kind):
    rod = TUBES[kind]()
    sol = solve_elastica(rod, **LOADS)
    assert sol.parameters["wall"] == 0.0015
    s = np.linspace(0.0, rod.length, 11)
    h = 1e-7
    up = solve_elastica(rod.replace(wall=0.0015 + h), initial=sol, **LOADS).evaluate(s)
    dn = solve_elastica(rod.replace(wall=0.0015 - h), initial=sol, **LOADS).evaluate(s)
    d = sol.derivative_at("wall", s)
    for name in FIELDS:
        fd = (getattr(up, name) - getattr(dn, name)) / (2 * h)
        scale = max(np.max(np.abs(fd)), 1e-12)
        np.testing.assert_allclose(getattr(d, name), fd, rtol=0, atol=1e-6 * scale,
                                   err_msg=name)
    sens = sol.sensitivity("wall")
    np.testing.assert_allclose(sens.evaluate(s).y, d.y, rtol=1e-12, atol=0)


@pytest.mark.parametrize("param", ["d_root", "d_tip", "rho", "E"])
def test_other_derivatives_of_a_tube(param):
    rod = TUBES["linear"]()
    sol = solve_elastica(rod, **LOADS)
    val = getattr(rod, param)
    h = 1e-6 * val
    tips = [solve_elastica(rod.replace(**{param: v}), initial=sol, **LOADS)
            for v in (val + h, val - h)]
    fd = (np.r_[tips[0].tip, tips[0].clamp_moment] - np.r_[tips[1].tip, tips[1].clamp_moment]
          ) / (2 * h)
    d = sol.sensitivity(param)
    ad = np.r_[d.tip, -d.moment[0]]
    np.testing.assert_allclose(ad, fd, rtol=1e-6, atol=1e-8 * np.max(np.abs(fd)))


@pytest.mark.parametrize("prestress", [False, True])
@pytest.mark.parametrize("param", ["wall", "d_root"])
def test_frequency_derivative_matches_finite_differences(param, prestress):
    assert_frequency_derivative_matches_fd(TUBES["linear"](), param, {"prestress": prestress})


def assert_frequency_derivative_matches_fd(rod, param, fo):
    """Exact d f / d param of ``rod`` under LOADS against central differences of re-solves
    (shared with tests/test_tube_bores.py)."""
    sol = solve_elastica(rod, **LOADS)
    d = cb.frequency_sensitivity(sol, param, **fo)
    val = getattr(rod, param)
    # 1e-4 relative: truncation ~1e-8; smaller steps drown in the re-solves' noise (1e-6
    # relative gave 7e-6 on the small in-plane modes, 1e-3 gives the h^2 term, 5e-6)
    h = 1e-4 * val

    def freqs(v):
        s = solve_elastica(rod.replace(**{param: v}), initial=sol, **LOADS)
        return np.asarray(cb.frequency_sensitivity(s, "E", **fo).frequencies_hz)

    fd = (freqs(val + h) - freqs(val - h)) / (2 * h)
    np.testing.assert_allclose(np.asarray(d), fd, rtol=1e-6, atol=1e-9 * np.abs(fd).max())


def test_fe_matrix_wall_derivative_complex_step_vs_fd():
    rod = TUBES["table"]()
    X = np.c_[np.linspace(0, 1, 9), np.zeros((9, 2))]
    model = cb.build_fe_model_from_geometry(rod, X)
    dK, dM = cb.fe_matrix_derivatives(model, d_params={"wall": 1.0})
    h = 1e-8
    mp = cb.build_fe_model_from_geometry(rod.replace(wall=rod.wall + h), X)
    mm = cb.build_fe_model_from_geometry(rod.replace(wall=rod.wall - h), X)
    for a, up, dn in ((dK, mp.K, mm.K), (dM, mp.M, mm.M)):
        fd = (up - dn) / (2 * h)
        assert abs(a - fd).max() <= 1e-6 * abs(fd).max()
    solid = cb.build_fe_model_from_geometry(TaperedBeam(1.0, 0.02, 0.01, E, RHO), X)
    with pytest.raises(ValueError, match="hollow tube"):
        cb.fe_matrix_derivatives(solid, d_params={"wall": 1.0})


# ------------------------------------------------------------------------------ modal
def test_thin_walled_cantilever_frequencies():
    # straight uniform tube (no gravity): bending f_n = (beta_n L)^2 / (2 pi L^2) sqrt(EI/rho A);
    # torsion f = 1/(4L) sqrt(G/rho) (J = polar moment: the polar rotary inertia); axial
    # f = 1/(4L) sqrt(E/rho).  Thin-walled (t/D = 1/50): I = pi R^3 t, A = 2 pi R t to O(t/R)^2
    L, D, t = 1.0, 0.02, 0.0004
    rod = _uniform_tube(D=D, t=t, L=L)
    model = cb.build_fe_model(solve_elastica(rod, gravity=0.0), n_elements=40)
    res = cb.modal_analysis(model, n_modes=12)
    f = np.asarray(res.frequencies_hz)
    A, I = _annulus(D, t)
    bend = [b**2 / (2 * np.pi * L**2) * math.sqrt(E * I / (RHO * A)) for b in BETA]
    for k, fb in enumerate(bend):                      # each bending mode is a pair
        # FE discretisation error of 40 Hermite elements: 1e-6 at the third mode
        np.testing.assert_allclose(f[2 * k:2 * k + 2], fb, rtol=1e-5)
    G = E / (2 * (1 + NU))
    f_tor, f_ax = math.sqrt(G / RHO) / (4 * L), math.sqrt(E / RHO) / (4 * L)
    # the torsion element is linear: its discretisation error (k h)^2 / 24 = 6.4e-5 here
    k_tor = int(np.argmin(np.abs(f - f_tor)))
    assert f[k_tor] == pytest.approx(f_tor * (1 + (np.pi / 80) ** 2 / 24), rel=1e-6)
    # thin-walled closed form (mean radius R): sqrt(EI / rho A) = R sqrt(E / (2 rho))
    R = (D - t) / 2
    thin = BETA[0]**2 / (2 * np.pi * L**2) * R * math.sqrt(E / (2 * RHO))
    assert f[0] == pytest.approx(thin, rel=(t / R) ** 2)
    res_ax = cb.modal_analysis(model, n_modes=40)
    assert np.min(np.abs(np.asarray(res_ax.frequencies_hz) - f_ax)) <= 1e-4 * f_ax


def test_tube_mass_matrix_total_mass():
    rod = TaperedBeam(1.0, 0.02, 0.008, E, RHO, wall=0.001)
    model = cb.build_fe_model(solve_elastica(rod, gravity=0.0), n_elements=10)
    assert model.mass_total == pytest.approx(rod.mass, rel=1e-12)


# ------------------------------------------------------------------------------ TOML and CLI
def test_case_file_and_cli(tmp_path, capsys):
    case = cli.resources.files("casbeam").joinpath("cases", "tapered_tube.toml")
    c = cli.load_case(case)
    assert c.beam.wall == 0.0008 and c.beam.is_tube
    assert cli.main(["statics", str(case), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = solve_elastica(c.beam, cable=c.cable, **c.loads)
    assert out["tip_m"] == pytest.approx(ref.tip.tolist(), abs=1e-12)
    solid = ref.beam.replace(wall=None)
    assert abs(solve_elastica(solid, cable=c.cable, **c.loads).tip[1] - ref.tip[1]) > 1e-3
    assert cli.main(["modes", str(case), "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["modes"]) == 8
    # a wall too thick for the rod: one-line case error naming the field
    bad = tmp_path / "bad.toml"
    bad.write_text(case.read_text().replace("wall = 0.0008", "wall = 0.004"))
    with pytest.raises(cli.CaseError, match=r"\[beam\] wall"):
        cli.load_case(bad)
    bad.write_text(case.read_text().replace("wall = 0.0008", "wall = -1.0"))
    with pytest.raises(cli.CaseError, match="wall"):
        cli.load_case(bad)
    # a tabulated profile with a wall
    tab = tmp_path / "tab.toml"
    tab.write_text("[beam]\nlength = 1.0\nE = 70e9\nrho = 2700.0\nwall = 0.001\n"
                   "profile = { s = [0.0, 1.0], d = [0.02, 0.01] }\n")
    assert cli.load_case(tab).beam.wall == 0.001


def test_rotary_inertia_of_a_tube_in_the_rayleigh_beam():
    # Rayleigh beam (rotary inertia rho I, no shear): the first-order frequency drop scales
    # with the radius of gyration squared I / A = (D^2 + Di^2) / 16, so a thin tube's drop is
    # (D^2 + Di^2) / D^2 times the solid rod's of the same outer diameter
    D, t = 0.05, 0.002
    drops = []
    for wall in (None, t):
        rod = TaperedBeam(1.0, D, D, E, RHO, wall=wall)
        st = solve_elastica(rod, gravity=0.0)
        f = [np.asarray(cb.modal_analysis(cb.build_fe_model(st, n_elements=40, physics=ph),
                                          n_modes=6).frequencies_hz)[2]   # 2nd bending
             for ph in (None, {"rod_shear_coefficient": np.inf})]
        drops.append(1 - f[1] / f[0])
    Di = D - 2 * t
    assert drops[1] / drops[0] == pytest.approx((D**2 + Di**2) / D**2, rel=2e-2)
