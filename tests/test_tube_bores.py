"""Tubes with an inner diameter profile (issue 20): a linearly tapered bore
(``d_inner_root``, ``d_inner_tip``) and a tabulated one (``profile=(s, D, Di)``), through
the sections, statics, FE, modes, derivatives, save/load, the TOML case and the CLI.

References are independent of casbeam's own integrals: closed forms for uniform tubes and
adaptive quadrature (scipy ``quad``) of the section properties for tapered bores.
"""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest
from scipy.integrate import quad
from test_tubes import LOADS, assert_frequency_derivative_matches_fd

import casbeam as cb
from casbeam import Cable, TaperedBeam, cli, solve_elastica

E, RHO, NU = 70e9, 2700.0, 0.3
BETA1 = 1.8751040687119611          # first cantilever root beta_1 L
QUAD = dict(epsabs=0.0, epsrel=1e-13, limit=200)


def _bore(L=1.0, d=(0.02, 0.01), di=(0.016, 0.004)):
    return TaperedBeam(L, *d, E, RHO, nu=NU, d_inner_root=di[0], d_inner_tip=di[1])


def _lin(a, b, L):
    return lambda s: a + (b - a) * s / L


# ------------------------------------------------------------------------------ sections
def test_sections_of_a_linear_bore_are_the_annulus():
    rod = _bore()
    s = np.linspace(0.0, 1.0, 9)
    D, Di = 0.02 - 0.01 * s, 0.016 - 0.012 * s
    # the factored forms against the textbook ones: relative rounding ~ eps D^4 / (D^4 - Di^4)
    np.testing.assert_allclose(rod.inner_diameter(s), Di, rtol=1e-14)
    np.testing.assert_allclose(rod.area(s), np.pi / 4 * (D**2 - Di**2), rtol=1e-13)
    np.testing.assert_allclose(rod.inertia(s), np.pi / 64 * (D**4 - Di**4), rtol=1e-13)
    np.testing.assert_allclose(rod.polar(s), np.pi / 32 * (D**4 - Di**4), rtol=1e-13)
    # the exact (cubic) area integral and mass against adaptive quadrature
    for si in (0.3, 0.77, 1.0):
        ref = quad(lambda x: np.pi / 4 * ((0.02 - 0.01 * x) ** 2 - (0.016 - 0.012 * x) ** 2),
                   0.0, si, **QUAD)[0]
        assert rod.area_integral(si) == pytest.approx(ref, rel=1e-12)
    assert rod.mass == pytest.approx(RHO * float(rod.area_integral(1.0)), rel=1e-15)
    assert rod.is_tube and rod.wall is None


def test_tabulated_bore_sections_and_breakpoints():
    s_t, d_t, di_t = [0.0, 0.5, 0.5, 1.0], [0.02, 0.016, 0.012, 0.01], [0.014, 0.012, 0.0, 0.0]
    rod = TaperedBeam.from_profile(1.0, (s_t, d_t, di_t), E, RHO)
    assert rod.is_tube and rod.d_inner_root is None
    assert rod.inner_diameter(0.25) == pytest.approx(0.013, rel=1e-14)
    assert rod.inner_diameter(0.75) == 0.0                    # solid beyond the step
    np.testing.assert_array_equal(rod.breakpoints, [0.0, 0.5, 1.0])
    ref = sum(quad(lambda x: float(rod.area(x)), a, b, **QUAD)[0]
              for a, b in ((0.0, 0.5 - 1e-15), (0.5 + 1e-15, 1.0)))
    assert rod.mass == pytest.approx(RHO * ref, rel=1e-12)


@pytest.mark.parametrize("kw, needle", [
    (dict(d_inner_root=0.02, d_inner_tip=0.004), r"d_inner_root = 0.02 m .* >= the outer"),
    (dict(d_inner_root=0.004, d_inner_tip=0.0101), r"d_inner_tip = 0.0101 .* 0 <= Di < D"),
    (dict(d_inner_root=-1e-3, d_inner_tip=0.0), r"d_inner_root = -0.001 .*0 <= Di < D"),
    (dict(d_inner_root=0.004), "d_inner_root needs its partner"),
    (dict(d_inner_tip=0.004), "d_inner_tip needs its partner"),
    (dict(d_inner_root=8.0, d_inner_tip=2.0), r"did you mean d_inner_root = 0.008 m \(8 mm\)"),
    (dict(wall=1e-3, d_inner_root=0.004, d_inner_tip=0.0), "use one of them"),
    (dict(d_inner_root=float("nan"), d_inner_tip=0.0), "d_inner_root must be finite"),
])
def test_bore_validation_names_the_field(kw, needle):
    with pytest.raises(ValueError, match=needle):
        TaperedBeam(1.0, 0.02, 0.01, E, RHO, **kw)


def test_tabulated_bore_validation():
    s, d = [0.0, 0.5, 1.0], [0.02, 0.015, 0.01]
    with pytest.raises(ValueError, match=r"profile Di = 0.015 m .* at s = 0.5 m"):
        TaperedBeam.from_profile(1.0, (s, d, [0.01, 0.015, 0.0]), E, RHO)   # Di = D inside
    with pytest.raises(ValueError, match="as many points as s"):
        TaperedBeam.from_profile(1.0, (s, d, [0.01, 0.0]), E, RHO)
    with pytest.raises(ValueError, match="profile Di .* out of range"):
        TaperedBeam.from_profile(1.0, (s, d, [0.01, -1e-3, 0.0]), E, RHO)
    with pytest.raises(ValueError, match="must then be None"):
        TaperedBeam.from_profile(1.0, (s, d, [0.01, 0.01, 0.0]), E, RHO, wall=1e-3)
    # a linear bore over a table outer profile is checked at every table point (exact: D - Di
    # is linear between them), here at the waist s = 0.5
    with pytest.raises(ValueError, match="at s = 0.5 m"):
        TaperedBeam.from_profile(1.0, (s, [0.02, 0.009, 0.01]), E, RHO,
                                 d_inner_root=0.01, d_inner_tip=0.008)


# ------------------------------------------------------------------------------ statics
def _uniform_kinds(D=0.02, Di=0.015, L=1.0):
    return {"linear bore": TaperedBeam(L, D, D, E, RHO, d_inner_root=Di, d_inner_tip=Di),
            "table bore": TaperedBeam.from_profile(L, ([0, L], [D, D], [Di, Di]), E, RHO),
            "callable + bore": TaperedBeam.from_profile(L, lambda s: np.full_like(s, D), E, RHO,
                                                        d_inner_root=Di, d_inner_tip=Di),
            "wall": TaperedBeam(L, D, D, E, RHO, wall=(D - Di) / 2)}


def test_uniform_tube_tip_deflection_closed_forms():
    D, Di, L = 0.02, 0.015, 1.0
    I, A = np.pi / 64 * (D**4 - Di**4), np.pi / 4 * (D**2 - Di**2)
    P = 0.05
    for name, rod in _uniform_kinds(D, Di, L).items():
        # tip load PL^3 / (3 EI); gravity q L^4 / (8 EI).  delta / L ~ 1e-4 here: the
        # geometric nonlinearity is O((delta / L)^2) relative, so rel 1e-6 bounds it
        sol = solve_elastica(rod, tip_force=(0.0, -P), gravity=0.0)
        assert sol.tip[1] == pytest.approx(-P * L**3 / (3 * E * I), rel=1e-6), name
        sol = solve_elastica(rod, gravity=9.81)
        assert sol.tip[1] == pytest.approx(-RHO * A * 9.81 * L**4 / (8 * E * I), rel=1e-5), name


def test_linear_bore_against_quadrature_of_EI():
    # unit-load method (small deflection): delta = int_0^L P (L - s)^2 / EI(s) ds, with EI(s)
    # from the textbook annulus formula and adaptive quadrature: independent of casbeam's
    # factored sections and of its collocation
    L, d, di = 1.2, (0.024, 0.008), (0.02, 0.002)
    rod = _bore(L, d, di)
    D, Di = _lin(*d, L), _lin(*di, L)
    EI = lambda s: E * np.pi / 64 * (D(s) ** 4 - Di(s) ** 4)    # noqa: E731
    P = 0.02
    ref = quad(lambda s: P * (L - s) ** 2 / EI(s), 0.0, L, **QUAD)[0]
    assert ref / L < 1e-3                                  # small deflection, as assumed
    sol = solve_elastica(rod, tip_force=(0.0, -P), gravity=0.0)
    # nonlinearity O((delta / L)^2) ~ 1e-7 relative; collocation error far below
    assert -sol.tip[1] == pytest.approx(ref, rel=1e-6)
    # the weight: clamp moment g int rho A(s) s ds on the undeflected rod (same order)
    solg = solve_elastica(rod, gravity=9.81)
    m_ref = 9.81 * RHO * quad(lambda s: np.pi / 4 * (D(s) ** 2 - Di(s) ** 2) * s, 0, L, **QUAD)[0]
    assert abs(solg.clamp_moment) == pytest.approx(m_ref, rel=1e-6)


def test_tabulated_bore_equals_the_linear_bore_it_tabulates():
    L, d, di = 1.0, (0.02, 0.01), (0.016, 0.004)
    s = np.linspace(0.0, L, 5)
    tab = TaperedBeam.from_profile(L, (s, _lin(*d, L)(s), _lin(*di, L)(s)), E, RHO)
    kw = dict(cable=Cable((0.1, -0.5), 80.0), tip_mass=0.02)
    a, b = solve_elastica(_bore(L, d, di), **kw), solve_elastica(tab, **kw)
    assert a.tip[1] < -0.05                                 # a large, nonlinear bend
    # the same section, discretised differently (table breakpoints align the mesh):
    # both converged to the solver's tolerance (error estimates ~1e-10 L)
    np.testing.assert_allclose(a.tip, b.tip, atol=1e-9)
    np.testing.assert_allclose(a.clamp_moment, b.clamp_moment, rtol=1e-8)


def test_bore_problems_survive_pickling_and_do_not_share_meshes():
    solid = TaperedBeam(1.0, 0.02, 0.01, E, RHO)
    kw = dict(tip_force=(0.0, -5.0))
    tips = [solve_elastica(b, **kw).tip for b in (
        solid, solid.replace(d_inner_root=0.016, d_inner_tip=0.006), solid.replace(wall=0.002),
        solid)]
    assert np.array_equal(tips[0], tips[3])
    assert tips[1][1] < tips[0][1] - 1e-3 and tips[2][1] < tips[0][1] - 1e-3
    sol = solve_elastica(solid.replace(d_inner_root=0.016, d_inner_tip=0.006), **kw)
    s = np.linspace(0.0, 1.0, 5)
    ref = sol.derivative_at("d_inner_tip", s).y
    blob = pickle.dumps(sol)
    from casbeam.elastica import _collocation
    _collocation._PROBLEMS.clear()      # unpickling rebuilds the bore's residual from its key
    back = pickle.loads(blob)
    assert back._impl.prob.tube == "inner" and back._impl.prob is not sol._impl.prob
    # the rebuilt residual is the same function: the same derivative to rounding
    np.testing.assert_allclose(back.derivative_at("d_inner_tip", s).y, ref, rtol=1e-10,
                               atol=1e-12 * np.abs(ref).max())


# ------------------------------------------------------------------------------ derivatives
BORES = {
    "linear": lambda: _bore(),
    "table outer": lambda: TaperedBeam.from_profile(
        1.0, ([0.0, 0.4, 0.4, 1.0], [0.02, 0.017, 0.015, 0.01]), E, RHO,
        d_inner_root=0.014, d_inner_tip=0.004),
}
FIELDS = ("x", "y", "psi", "moment", "force_x", "force_y", "axial_force", "shear_force")


@pytest.mark.parametrize("param", ["d_inner_root", "d_inner_tip"])
@pytest.mark.parametrize("kind", sorted(BORES))
def test_bore_derivatives_match_finite_differences(kind, param):
    rod = BORES[kind]()
    sol = solve_elastica(rod, **LOADS)
    val = getattr(rod, param)
    assert sol.parameters[param] == val
    s = np.linspace(0.0, rod.length, 11)
    # h = 1e-7 m: centred truncation ~h^2 |f'''| ~ 1e-9 relative, rounding eps / h ~ 1e-9
    h = 1e-7
    up = solve_elastica(rod.replace(**{param: val + h}), initial=sol, **LOADS).evaluate(s)
    dn = solve_elastica(rod.replace(**{param: val - h}), initial=sol, **LOADS).evaluate(s)
    d = sol.derivative_at(param, s)
    for name in FIELDS:
        fd = (getattr(up, name) - getattr(dn, name)) / (2 * h)
        # truncation: 1e-6 of the field's largest derivative; rounding of the re-solves:
        # ~20 eps |field| / h (x ~ L has an absolute noise floor above its small derivative)
        noise = 20 * np.finfo(float).eps * np.max(np.abs(getattr(up, name))) / h
        atol = 1e-6 * np.max(np.abs(fd)) + noise
        np.testing.assert_allclose(getattr(d, name), fd, rtol=0, atol=atol, err_msg=name)


def test_bore_parameters_are_refused_where_undefined():
    wall = solve_elastica(TaperedBeam(1.0, 0.02, 0.01, E, RHO, wall=1e-3), gravity=0.0,
                          tip_force=(0.0, -1.0))
    table = solve_elastica(TaperedBeam.from_profile(1.0, ([0, 1], [0.02, 0.01], [0.01, 0.0]),
                                                    E, RHO), gravity=0.0, tip_force=(0.0, -1.0))
    bore = solve_elastica(_bore(), gravity=0.0, tip_force=(0.0, -1.0))
    with pytest.raises(ValueError, match="linearly tapered bore.*constant wall"):
        wall.sensitivity("d_inner_root")
    with pytest.raises(ValueError, match="profile table"):
        table.sensitivity("d_inner_tip")
    with pytest.raises(ValueError, match="constant wall.*linear inner taper"):
        bore.sensitivity("wall")
    with pytest.raises(ValueError, match="linearly tapered bore"):
        cb.frequency_sensitivity(wall, "d_inner_tip")
    assert "wall" not in bore.parameters and "d_inner_root" not in wall.parameters


@pytest.mark.parametrize("param", ["d_inner_root", "d_inner_tip"])
def test_bore_frequency_derivative_matches_finite_differences(param):
    # the wall's check (test_tubes) under the same loads: h = 1e-4 of the diameter
    assert_frequency_derivative_matches_fd(BORES["linear"](), param, {"prestress": True})


def test_fe_matrix_bore_derivative_complex_step_vs_fd():
    rod = BORES["table outer"]()
    X = np.c_[np.linspace(0, 1, 9), np.zeros((9, 2))]
    model = cb.build_fe_model_from_geometry(rod, X)
    h = 1e-8
    for param in ("d_inner_root", "d_inner_tip"):
        dK, dM = cb.fe_matrix_derivatives(model, d_params={param: 1.0})
        v = getattr(rod, param)
        mp = cb.build_fe_model_from_geometry(rod.replace(**{param: v + h}), X)
        mm = cb.build_fe_model_from_geometry(rod.replace(**{param: v - h}), X)
        for a, up, dn in ((dK, mp.K, mm.K), (dM, mp.M, mm.M)):
            fd = (up - dn) / (2 * h)     # K, M quadratic-quartic in Di: truncation ~ (h/Di)^2
            assert abs(a - fd).max() <= 1e-6 * abs(fd).max()
    wall = cb.build_fe_model_from_geometry(TaperedBeam(1.0, 0.02, 0.01, E, RHO, wall=1e-3), X)
    with pytest.raises(ValueError, match="linearly tapered bore"):
        cb.fe_matrix_derivatives(wall, d_params={"d_inner_root": 1.0})


# ------------------------------------------------------------------------------ modal
def test_uniform_bore_cantilever_frequencies():
    # straight uniform tube: bending f1 = beta_1^2 / (2 pi) sqrt(EI / (rho A L^4)) (a pair);
    # torsion f = sqrt(G / rho) / (4 L) (J = 2 I: polar rotary inertia rho J)
    L, D, Di = 1.0, 0.02, 0.012
    A, I = np.pi / 4 * (D**2 - Di**2), np.pi / 64 * (D**4 - Di**4)
    f1 = BETA1**2 / (2 * np.pi) * math.sqrt(E * I / (RHO * A * L**4))
    f_tor = math.sqrt(E / (2 * (1 + NU)) / RHO) / (4 * L)
    for name, rod in _uniform_kinds(D, Di, L).items():
        if name == "callable + bore":
            continue                 # the same numbers as the linear bore (probe-checked)
        model = cb.build_fe_model(solve_elastica(rod, gravity=0.0), n_elements=40)
        f = np.asarray(cb.modal_analysis(model, n_modes=12).frequencies_hz)
        # 40 Hermite elements: discretisation error ~1e-9 at the first mode
        np.testing.assert_allclose(f[:2], f1, rtol=1e-7, err_msg=name)
        # linear torsion elements: error (k h)^2 / 24 with k = pi / (2 L), h = L / 40
        k_tor = int(np.argmin(np.abs(f - f_tor)))
        assert f[k_tor] == pytest.approx(f_tor * (1 + (np.pi / 80) ** 2 / 24), rel=1e-6), name
        assert model.mass_total == pytest.approx(RHO * A * L, rel=1e-12), name


def test_bore_and_wall_give_the_same_timoshenko_beam():
    # a constant bore D - 2 t is the wall-t tube: shear and rotary inertia (rho I) from the
    # bore's sections equal the wall's (two code paths): they differ by the rounding of the
    # factored forms (~eps D / 2t), which the eigensolver amplifies by up to lambda_max /
    # lambda_min (~1e5 here): 1e-10 relative
    D, t = 0.05, 0.002
    freqs = []
    for rod in (TaperedBeam(1.0, D, D, E, RHO, wall=t),
                TaperedBeam(1.0, D, D, E, RHO, d_inner_root=D - 2 * t, d_inner_tip=D - 2 * t)):
        model = cb.build_fe_model(solve_elastica(rod, gravity=0.0), n_elements=20,
                                  physics={"rod_shear_coefficient": 0.53})
        freqs.append(np.asarray(cb.modal_analysis(model, n_modes=6).frequencies_hz))
    solid = cb.build_fe_model(solve_elastica(TaperedBeam(1.0, D, D, E, RHO), gravity=0.0),
                              n_elements=20, physics={"rod_shear_coefficient": 0.53})
    f_solid = np.asarray(cb.modal_analysis(solid, n_modes=6).frequencies_hz)
    np.testing.assert_allclose(freqs[1], freqs[0], rtol=1e-10)
    assert np.all(np.abs(freqs[0] / f_solid - 1) > 1e-3)     # and not the solid rod's


def test_tapered_bore_frequencies_against_rayleigh_ritz():
    # independent reference: Rayleigh-Ritz with the clamped polynomials u^(k+2), k < 10, and
    # the textbook sections under 60-point Gauss quadrature (exact for these integrands).
    # Its f1, f2 change by < 2e-8, 7e-7 from 8 to 10 terms (converged from above)
    import scipy.linalg as sla
    L, d, di = 1.0, (0.02, 0.01), (0.016, 0.004)
    D, Di = _lin(*d, L), _lin(*di, L)
    x, w = np.polynomial.legendre.leggauss(60)
    u, w = (x + 1) / 2, w / 2
    k = np.arange(10)[:, None]
    phi, phi2 = u**(k + 2), (k + 2) * (k + 1) * u**k / L**2
    EI = E * np.pi / 64 * (D(u * L) ** 4 - Di(u * L) ** 4)
    mA = RHO * np.pi / 4 * (D(u * L) ** 2 - Di(u * L) ** 2)
    lam = sla.eigh((phi2 * EI * w) @ phi2.T * L, (phi * mA * w) @ phi.T * L, eigvals_only=True)
    f_ref = np.sqrt(lam[:2]) / (2 * np.pi)
    model = cb.build_fe_model(solve_elastica(_bore(L, d, di), gravity=0.0), n_elements=40)
    f = np.asarray(cb.modal_analysis(model, n_modes=4).frequencies_hz)
    # each bending mode is a pair; 40 Hermite elements: discretisation error < 1e-8 (f1)
    np.testing.assert_allclose(f[[0, 2]], f_ref, rtol=1e-6)
    np.testing.assert_allclose(f[0], f_ref[0], rtol=1e-7)


# ------------------------------------------------------------------------------ io, TOML, CLI
def test_save_and_load_bore_solutions(tmp_path):
    kw = dict(cable=Cable((0.1, -0.5), 2.0), tip_mass=0.01)
    for rod in (_bore(), TaperedBeam.from_profile(1.0, ([0, 0.5, 1], [0.02, 0.015, 0.01],
                                                         [0.012, 0.01, 0.0]), E, RHO)):
        sol = solve_elastica(rod, **kw)
        for ext in ("json", "npz"):
            path = cb.io.save(sol, tmp_path / f"sol.{ext}")
            back = cb.io.load(path)
            assert back.beam._hollow == rod._hollow
            np.testing.assert_array_equal(back.beam.inner_diameter([0.2, 0.7]),
                                          rod.inner_diameter([0.2, 0.7]))
            np.testing.assert_allclose(back.tip, sol.tip, atol=1e-12)


CASE = """[beam]
length = 1.5
d_root = 0.016
d_tip = 0.008
{bore}
E = 120e9
rho = 1600.0

[cable]
anchor = [0.1, -0.5]
tension = 2.0

[loads]
tip_mass = 0.005

[mesh]
n_elements = 10
n_modes = 4
"""


def test_case_file_bores_and_cli(tmp_path, capsys):
    lin = tmp_path / "lin.toml"
    lin.write_text(CASE.format(bore="d_inner_root = 0.013\nd_inner_tip = 0.005"))
    c = cli.load_case(lin)
    assert (c.beam.d_inner_root, c.beam.d_inner_tip) == (0.013, 0.005)
    assert cli.main(["statics", str(lin), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = solve_elastica(c.beam, cable=c.cable, **c.loads)
    assert out["tip_m"] == pytest.approx(ref.tip.tolist(), abs=1e-12)
    assert cli.main(["modes", str(lin), "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["modes"]) == 4
    tab = tmp_path / "tab.toml"
    tab.write_text(CASE.format(bore="profile = { s = [0.0, 1.5], d = [0.016, 0.008], "
                                    "d_inner = [0.013, 0.005] }"))
    t = cli.load_case(tab)
    assert t.beam._hollow == "inner-table"
    # the tabulated bore is the same linear bore: the same equilibrium
    np.testing.assert_allclose(solve_elastica(t.beam, cable=t.cable, **t.loads).tip, ref.tip,
                               atol=1e-9)
    closed = tmp_path / "closed.toml"          # a bore closing to a solid tip: Di = 0 allowed
    closed.write_text(CASE.format(bore="d_inner_root = 0.013\nd_inner_tip = 0.0"))
    assert cli.load_case(closed).beam.inner_diameter(1.5) == 0.0
    bad = tmp_path / "bad.toml"
    bad.write_text(CASE.format(bore="d_inner_root = 13.0\nd_inner_tip = 5.0"))   # mm typed
    with pytest.raises(cli.CaseError, match=r"\[beam\] d_inner_root = 13.* did you mean"):
        cli.load_case(bad)
    bad.write_text(CASE.format(bore="d_inner_root = 0.013"))
    with pytest.raises(cli.CaseError, match=r"\[beam\] d_inner_root needs its partner"):
        cli.load_case(bad)
