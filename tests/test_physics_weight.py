"""The hanging weight as a dynamic boundary condition (one appended DOF) and mode matching.

Closed form: a uniform cantilever whose tip carries a transverse spring ``k`` to a mass
``m`` (the weight, free otherwise) has the tip force ``-K(w) w`` with the dynamic stiffness
``K(w) = k m w^2 / (m w^2 - k)``; the frequency equation is the tip-mass one of
tests/test_physics.py with the mass replaced by ``-K(w) / w^2 = k m / (k - m w^2)``.
"""

from __future__ import annotations

import numpy as np
import pytest
from _calibration_fd import assert_jacobian_is_exact
from test_physics import ROD, _bending, _det_root_spring, _roots

import casbeam
from casbeam import build_fe_model, build_fe_model_from_geometry, modal_analysis, paper
from casbeam.fem import _physics
from casbeam.sensitivity import _matching
from casbeam.sensitivity.calibration import _Model, _paper_cases

K_SPRING, M_WEIGHT = 2000.0, 0.5        # [N/m], [kg]: weight alone at 10.1 Hz, rod at 7.1 Hz


def _rod_with_weight(n=40, ratio=1.0):
    xyz = np.c_[np.linspace(0.0, ROD.length, n + 1), np.zeros(n + 1), np.zeros(n + 1)]
    # spring along -Y (in-plane bending), tension T = m g so the weight is M_WEIGHT at ratio 1;
    # no prestress: the closed form has no geometric stiffness
    T = M_WEIGHT * _physics.STANDARD_GRAVITY
    base = build_fe_model_from_geometry(ROD, xyz, cable_ground=(ROD.length, -1.0, 0.0),
                                        cable_stiffness=K_SPRING, anchor=(ROD.length, -1.0, 0.0),
                                        cable_tension=T)
    return base, _physics.apply(base, {"hanging_weight_ratio": ratio})


def _det_weight(k, m):
    plain = _det_root_spring()

    def det(b, w, EI, L):
        # the tip-mass rows with the weight's dynamic mass k m / (k - m w^2)
        return _det_root_spring(m=k * m / (k - m * w**2))(b, w, EI, L) if w > 0 else \
            plain(b, w, EI, L)
    return det


def test_weight_on_a_cantilever_matches_the_frequency_equation():
    base, model = _rod_with_weight()
    assert model.n_dof == base.n_dof + 1
    res = modal_analysis(model, n_modes=14)
    f_fe = _bending(res)[:4]
    # the determinant changes sign at the pole w^2 = k / m too: not a root
    pole = np.sqrt(K_SPRING / M_WEIGHT) / (2 * np.pi)
    f_ex = _roots(_det_weight(K_SPRING, M_WEIGHT), 6)
    f_ex = f_ex[np.abs(f_ex / pole - 1) > 1e-6][:4]
    # 40 Hermite elements: discretisation error ~1e-7 on these modes; 2e-5 as in test_physics
    np.testing.assert_allclose(f_fe, f_ex, rtol=2e-5)
    # the weight couples in-plane only: the out-of-plane cantilever modes are untouched
    # (rounding-level differences of the eigen-solver, 1e-9 relative)
    ref = modal_analysis(build_fe_model_from_geometry(
        ROD, base.node_coords, cable_ground=(ROD.length, -1.0, 0.0), cable_stiffness=0.0),
        n_modes=14)
    np.testing.assert_allclose(_bending(res, "out-of-plane")[:3],
                               _bending(ref, "out-of-plane")[:3], rtol=1e-9)
    # one more in-plane mode than the grounded spring: the weight's own
    grounded = modal_analysis(base, n_modes=13)
    f_in, f_gr = _bending(res), _bending(grounded)
    assert f_in[0] < f_gr[0]            # below the weight's resonance the spring acts as mass


def test_a_heavy_weight_is_the_grounded_spring():
    # m -> inf: the weight stands still, the spring is grounded.  With the weight's own
    # frequency w_w = sqrt(k/m), the rod modes shift by ~ (w_w / w)^2: 1e-5 at ratio 1e4
    base, heavy = _rod_with_weight(n=20, ratio=1e4)
    f_h = modal_analysis(heavy, n_modes=12)
    share = _matching.appended_share(f_h)
    rod = share < 0.5
    assert np.sum(~rod) == 1 and share[0] > 0.99        # the lowest mode is the weight's
    f_g = modal_analysis(base, n_modes=11).frequencies_hz
    np.testing.assert_allclose(np.asarray(f_h.frequencies_hz)[rod], f_g, rtol=2e-4)


def test_hanging_mass_and_its_derivative():
    _, model = _rod_with_weight(n=4)
    assert _physics.hanging_mass(model) == pytest.approx(M_WEIGHT, rel=1e-15)
    assert model.M.toarray()[-1, -1] == pytest.approx(M_WEIGHT, rel=1e-15)
    dK, dM = _physics.derivative(model, "hanging_weight_ratio")
    # linear in the ratio: exactly the mass per unit ratio on the weight's DOF
    assert not dK.any() and dM[-1, -1] == pytest.approx(M_WEIGHT) and np.count_nonzero(dM) == 1
    ins, R = _physics.extra_dofs(model)
    assert ins.tolist() == [True] and R[0] @ R[0] == pytest.approx(1.0)


def test_weight_options_are_validated():
    st = casbeam.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=0.015)
    with pytest.raises(ValueError, match="hanging_weight_ratio"):
        build_fe_model(st, physics={"hanging_weight_ratio": 0.0})
    with pytest.raises(ValueError, match="cable spring"):
        build_fe_model(st, cable_ground=None, physics={"hanging_weight_ratio": 1.0})
    # no cable (the paper's config 1): no weight, the option is void
    free = casbeam.solve_elastica(paper.TABLE1_BEAM, tip_mass=0.015)
    m = build_fe_model(free, physics={"hanging_weight_ratio": 1.0})
    assert m.n_dof == build_fe_model(free).n_dof
    with pytest.raises(ValueError, match="matching"):
        cb_case = _paper_cases((2,), "table3", {2: 0.98}, paper.TIP_MASS)
        _Model(cb_case, (), {}, 10, 12, {}, {}, "nearest")


def test_calibration_jacobian_with_the_weight_is_exact():
    # every column, including E (the spring axis turns with the static tip), the cable
    # spring (the tip-weight coupling) and the tension (the weight's mass T / g)
    cases = _paper_cases((2, 6), "table3", {2: 0.98, 6: 5.0}, paper.TIP_MASS)
    names = ("dynamic_tip_mass", "E", "cable_stiffness", "hanging_weight_ratio", "tension@2")
    fe = {"prestress": True, "cable_ground": paper.REPRODUCED_CABLE_GROUND,
          "physics": {"hanging_weight_ratio": 1.0}}
    model = _Model(cases, names, {}, 10, 12, fe, {})
    theta = np.array([0.009, 35e9, 1200.0, 1.1, 0.98])
    assert_jacobian_is_exact(model, cases, theta)


def test_weight_modes_do_not_take_a_rank_and_assignment_skips_extra_modes():
    # config 6 (5 N: a 0.51 kg weight at ~1 Hz): with the weight's mode set aside, the
    # rod modes paired by rank stay within (w_w / w)^2 <= (1 / 6.4)^2 = 2.4 % of the
    # grounded-spring model's
    cases = _paper_cases((6,), "table3", {6: 5.0}, paper.TIP_MASS)
    fe = {"prestress": True, "cable_ground": paper.REPRODUCED_CABLE_GROUND, "tip_mass": 0.009}
    g = _Model(cases, (), {}, 10, 12, fe, {}).evaluate(np.zeros(0), jacobian=False)[0]["6"]
    w = _Model(cases, (), {}, 10, 12, {**fe, "physics": {"hanging_weight_ratio": 1.0}},
               {}).evaluate(np.zeros(0), jacobian=False)[0]["6"]
    ok = np.isfinite(cases[0].measured_hz)
    np.testing.assert_allclose(w[ok], g[ok], rtol=0.024)
    # minimum-cost assignment: measured = the model's in-plane modes with one left out (the
    # 2nd): the assignment finds the others exactly, the rank pairing is shifted
    st = casbeam.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=0.015)
    res = modal_analysis(build_fe_model(st, prestress=True), n_modes=12)
    ip = np.flatnonzero(np.asarray(res.planes) == "in-plane")
    keep = np.delete(ip, 1)[:4]
    case = casbeam.CalibrationCase("x", paper.TABLE1_BEAM, res.frequencies_hz[keep],
                                   ["in-plane"] * 4, cable=paper.cable(2), tip_mass=0.015)
    np.testing.assert_array_equal(_matching.pair_modes(case, res, "assign"), keep)
    assert not np.array_equal(_matching.pair_modes(case, res, "rank"), keep)
