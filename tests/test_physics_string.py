"""The cable's own mass and transverse dynamics (physics option ``cable_mass_per_length``):
closed forms of a taut string, the massless limit, exact calibration Jacobian (issue 24)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from _calibration_fd import assert_jacobian_is_exact

import casbeam as cb
from casbeam import paper
from casbeam.fem import _string
from casbeam.fem._physics import extra_dofs
from casbeam.sensitivity import _matching
from casbeam.sensitivity.calibration import _Model, _paper_cases

MU = 3.8e-4                       # kg/m, the docs' value for the paper's nylon cable
FE = {"prestress": True, "cable_ground": paper.REPRODUCED_CABLE_GROUND}


@pytest.fixture(scope="module")
def config2():
    return cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=0.015)


def _model(static, mu=MU, **kw):
    return cb.build_fe_model(static, physics={"cable_mass_per_length": mu}, **{**FE, **kw})


def test_string_with_the_tip_held_is_a_fixed_fixed_string(config2):
    # with every rod DOF held (the tip clamped), the appended block is the string alone
    m = _model(config2)
    n0 = int(m.dof_map.max()) + 1
    K, M = m.K.toarray()[n0:, n0:], m.M.toarray()[n0:, n0:]
    w2 = sla.eigh(K, M, eigvals_only=True)
    T, Lc, N = m.cable_tension, m.cable_length, _string.STRING_SEGMENTS
    n = np.arange(1, N)
    a = n * np.pi / N
    ll = Lc / N
    discrete = 6 * T / (MU * ll**2) * (1 - np.cos(a)) / (2 + np.cos(a))
    # two transverse directions: every frequency twice; exact discrete string to rounding
    np.testing.assert_allclose(w2, np.repeat(discrete, 2), rtol=1e-10)
    # against the continuum f_n = n / (2 L) sqrt(T / mu): consistent-mass dispersion error
    # (n pi / N)^2 / 24 (0.29 % for n = 1, 2.6 % for n = 3); the bound holds with 10 % margin
    f = np.sqrt(w2[::2][:3]) / (2 * np.pi)
    closed = n[:3] / (2 * Lc) * np.sqrt(T / MU)
    err = f / closed - 1
    assert np.all(err > 0)                           # consistent mass: from above
    assert np.all(err <= 1.1 * a[:3] ** 2 / 24)
    assert err[0] == pytest.approx(a[0] ** 2 / 24, rel=0.05)


def test_massless_string_condenses_to_the_standard_cable(config2):
    m0 = cb.build_fe_model(config2, **FE)
    m = _model(config2)
    n0 = m0.n_dof
    K = m.K.toarray()
    # static condensation of the interior nodes: exactly the massless cable's T / L_c
    Kc = K[:n0, :n0] - K[:n0, n0:] @ np.linalg.solve(K[n0:, n0:], K[n0:, :n0])
    np.testing.assert_allclose(Kc, m0.K.toarray(), rtol=0, atol=1e-9 * np.abs(K).max())
    # axial mass mu L_c / 3 along e on the tip (the transverse consistent share is on t1, t2)
    tip = m.dof_map[m.tip_node][:3]
    e = m.cable_direction
    dM = m.M.toarray()[np.ix_(tip, tip)] - m0.M.toarray()[np.ix_(tip, tip)]
    assert e @ dM @ e == pytest.approx(MU * m.cable_length / 3, rel=1e-12)
    # mu -> 0: the rod's modes of the standard model (effect ~ mu L_c / m_tip ~ 1e-7 at 1e-9
    # kg/m; asserted to 1e-6), and no appended mode among the lowest
    r0 = cb.modal_analysis(m0, n_modes=12)
    r = cb.modal_analysis(_model(config2, mu=1e-9), n_modes=12)
    np.testing.assert_allclose(r.frequencies_hz, r0.frequencies_hz, rtol=1e-6)
    assert np.all(_matching.appended_share(r) < 1e-3)


def test_string_modes_are_appended_and_planes_follow_the_dofs(config2):
    m = _model(config2)
    ins, trans = extra_dofs(m)
    assert ins.size == 2 * (_string.STRING_SEGMENTS - 1) and ins.sum() == ins.size // 2
    np.testing.assert_allclose(np.linalg.norm(trans, axis=1), 1.0)
    r = cb.modal_analysis(m, n_modes=20)
    share = _matching.appended_share(r)
    # config 2 (0.98 N): the first string pair near sqrt(T / mu) / (2 L_c) = 27.7 Hz, one in
    # each plane, with most of the kinetic energy in the cable
    f1 = np.sqrt(m.cable_tension / MU) / (2 * m.cable_length)
    pair = np.flatnonzero(share > 0.5)[:2]
    np.testing.assert_allclose(r.frequencies_hz[pair], f1, rtol=0.01)
    assert set(np.asarray(r.planes)[pair]) == {"in-plane", "out-of-plane"}


def test_string_options_are_validated(config2):
    for bad in (0.0, -1e-4, np.nan):
        with pytest.raises(ValueError, match="cable_mass_per_length"):
            _model(config2, mu=bad)
    with pytest.raises(ValueError, match="prestress"):
        cb.build_fe_model(config2, cable_ground=(0.0, 0.0),
                          physics={"cable_mass_per_length": MU})
    with pytest.raises(ValueError, match="hanging_weight_ratio"):
        cb.build_fe_model(config2, **FE, physics={"cable_mass_per_length": MU,
                                                  "hanging_weight_ratio": 1.0})
    # no cable (config 1): the option is void
    free = cb.solve_elastica(paper.TABLE1_BEAM, tip_mass=0.015)
    assert _model(free).n_dof == cb.build_fe_model(free, prestress=True).n_dof


def test_calibration_jacobian_with_the_string_is_exact():
    # every column: E and the tension move the tip (the string's length and direction), the
    # tension sets its stiffness, mu its mass, the tip mass and cable spring act on the rod
    cases = _paper_cases((2, 6), "table3", {2: 0.98, 6: 5.0}, paper.TIP_MASS)
    names = ("dynamic_tip_mass", "E", "cable_stiffness", "cable_mass_per_length", "tension@2")
    fe = {**FE, "physics": {"cable_mass_per_length": MU}}
    model = _Model(cases, names, {}, 10, 12, fe, {}, "assign_any")   # 12 rod modes + string
    theta = np.array([0.009, 35e9, 1200.0, MU, 0.98])
    assert_jacobian_is_exact(model, cases, theta, measured_only=True)


def test_below_its_modes_the_string_is_tip_mass():
    # the chosen calibration with and without the string (mu from the cable's data): far
    # below the string modes the cable adds mu L_c / 3 to the tip in every direction, and the
    # calibrated dynamic tip mass gives exactly that back (mean over the fitted configs 2, 3, 6;
    # measured 0.5 % apart, asserted to 10 %), while the held-out RMS moves by < 0.1 %
    from casbeam.sensitivity import crossval as cv
    a = cb.calibrate_paper(ftol=1e-6, **cv.chosen_options("clamp_translation"))
    b = cb.calibrate_paper(ftol=1e-6, **cv.chosen_options("clamp_translation+cable_string"))
    lc = [cb.build_fe_model(cb.solve_elastica(paper.TABLE1_BEAM.replace(
        E=b.result.parameters["E"]), cable=paper.cable(c), tip_mass=paper.TIP_MASS)).cable_length
        for c in (2, 3, 6)]
    drop = a.result.parameters["dynamic_tip_mass"] - b.result.parameters["dynamic_tip_mass"]
    assert drop == pytest.approx(_string.NYLON_MU * np.mean(lc) / 3, rel=0.1)
    assert abs(b.held_out.rms_percent - a.held_out.rms_percent) < 0.1
