"""Exact frequency sensitivities vs independent central finite differences."""

import warnings

import numpy as np
import pytest
import scipy.linalg as sla

import casbeam as cb
from casbeam import paper
from casbeam.sensitivity.core import _get_parameter, _set_parameter, _static_inputs

TOL = 1e-13  # static residual for the FD re-solves: keeps statics noise far below 1e-6


def _accurate_freqs(static, fe_options, n_modes=10):
    """Frequencies refined by inverse iteration + Rayleigh quotient (independent of eigh).

    The dense subset eigensolver carries ~5e-9 relative error on the lowest eigenvalue
    (K mixes axial and bending scales); refinement removes it so FD noise stays < 1e-8.
    """
    m = cb.build_fe_model(static, **fe_options)
    r = cb.modal_analysis(m, n_modes)
    K, M = m.K.toarray(), m.M.toarray()
    out = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # K - sigma M is nearly singular by design
        for i in range(n_modes):
            lam, phi = r.eigenvalues[i], r.mode_shapes[:, i]
            for _ in range(2):
                # shift 1e-9 below lam: an exactly singular K - lam M (a converged eigenvalue;
                # newer SciPy raises on it) is avoided while one step still amplifies the
                # wanted eigenspace ~1e9 times over its neighbours
                sigma = lam * (1.0 - 1e-9)
                x = sla.solve(K - sigma * M, M @ phi, assume_a="sym")
                phi = x / np.sqrt(x @ M @ x)
                lam = phi @ K @ phi
            out.append(np.sqrt(lam) / (2 * np.pi))
    return np.array(out)


def _fd(static, parameter, fe_options, rel=1e-3, zero_step=1e-4):
    """Richardson-extrapolated central difference (O(h^4)) of the refined frequencies.

    ``zero_step`` is the step of parameters whose value is zero (tip forces): 1e-4 N keeps
    the eigenvalue round-off (~1e-11 relative) well below the 1e-6 bar; 1e-5 N did not.
    """
    inp = _static_inputs(static)
    v0 = _get_parameter(inp, fe_options, parameter)
    h = rel * abs(v0) if v0 != 0 else zero_step
    D = []
    for hh in (h, 2 * h):
        f = []
        for s in (1, -1):
            i2, f2 = _set_parameter(inp, fe_options, parameter, v0 + s * hh)
            st = cb.solve_elastica(**i2, initial=static, tol=TOL)
            f.append(_accurate_freqs(st, f2))
        D.append((f[0] - f[1]) / (2 * hh))
    return (4 * D[0] - D[1]) / 3


@pytest.fixture(scope="module")
def config2():
    return cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS,
                             tol=TOL)


PARAMS = [p for p in cb.SENSITIVITY_PARAMETERS if p != "nu"]


@pytest.mark.parametrize("prestress", [False, True])
@pytest.mark.parametrize("parameter", PARAMS)
def test_ad_matches_fd(config2, parameter, prestress):
    fo = {"prestress": prestress}
    d = cb.frequency_sensitivity(config2, parameter, **fo)
    assert d.degenerate_groups == ()  # config 2: all modes well separated
    fd = _fd(config2, parameter, fo)
    # 1e-6 relative (the bar); measured agreement is 1e-9..1e-7.  Modes that do not
    # depend on p at all (e.g. out-of-plane modes vs the in-plane cable spring) are exactly
    # 0 in AD and FD noise (~1e-13 of the largest entry) in FD: absolute floor 1e-9 of max.
    np.testing.assert_allclose(np.asarray(d), fd, rtol=1e-6, atol=1e-9 * np.abs(fd).max())


def test_nu_only_moves_torsion_coupled_modes(config2):
    # bending of a planar rod is independent of G = E/(2(1+nu)) except via torsion coupling
    # of out-of-plane modes; compare with FD in absolute terms scaled by f/nu
    d = cb.frequency_sensitivity(config2, "nu", n_modes=10)
    fd = _fd(config2, "nu", {})
    scale = d.frequencies_hz / 0.3
    np.testing.assert_allclose(np.asarray(d) / scale, fd / scale, atol=1e-8)  # FD noise level
    inplane = d.planes == "in-plane"
    assert np.all(np.abs(np.asarray(d)[inplane]) <= 1e-12 * scale[inplane])


def test_array_protocol(config2):
    d = cb.frequency_sensitivity(config2, "E")
    arr = np.asarray(d)
    assert arr.shape == (10,) and len(d) == 10 and d[3] == arr[3]
    assert list(d) == list(arr)


def test_scaling_identities_straight_rod():
    # no gravity, no cable: the rod stays straight, K is proportional to E and (without tip
    # mass) M to rho, so f ~ sqrt(E / rho) exactly: E df/dE = f / 2, rho df/drho = -f / 2
    st = cb.solve_elastica(paper.TABLE1_BEAM, gravity=0.0)
    for p, sign in (("E", 0.5), ("rho", -0.5)):
        d = cb.frequency_sensitivity(st, p)
        val = getattr(paper.TABLE1_BEAM, p)
        # projected (degenerate-pair) values too; 1e-10: rounding of the eigen-solve only
        np.testing.assert_allclose(val * np.asarray(d), sign * d.frequencies_hz, rtol=1e-10)


def test_modal_reuse_and_contract_modes(config2):
    model = cb.build_fe_model(config2, n_elements=10)
    modal = cb.modal_analysis(model, n_modes=10)
    a = cb.frequency_sensitivity(config2, "tension", modal=modal)
    b = cb.frequency_sensitivity(config2, "tension")
    np.testing.assert_allclose(a.frequencies_hz, modal.frequencies_hz, rtol=1e-12)
    np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-10)
    other = cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(3), tip_mass=paper.TIP_MASS)
    with pytest.raises(ValueError, match="not computed on this static"):
        cb.frequency_sensitivity(other, "E", modal=modal)


def test_fe_tip_mass_override_removes_dynamic_part(config2):
    # with a fixed FE tip mass only the static sag changes: d f/d m_tip is much smaller
    full = np.asarray(cb.frequency_sensitivity(config2, "tip_mass"))
    static_only = cb.frequency_sensitivity(config2, "tip_mass", tip_mass=paper.TIP_MASS)
    fd = _fd(config2, "tip_mass", {"tip_mass": paper.TIP_MASS})
    np.testing.assert_allclose(np.asarray(static_only), fd, rtol=1e-6)
    assert np.abs(np.asarray(static_only)[0]) < np.abs(full[0])


# ---------------------------------------------------------------------------------- degenerate
@pytest.fixture(scope="module")
def straight():
    """P = 0, no gravity, zero-stiffness cable: a straight rod with exact XY/XZ pairs."""
    cab = cb.Cable(paper.CABLE_ANCHOR, 0.0, 0.0)
    return cb.solve_elastica(paper.TABLE1_BEAM, cable=cab, gravity=0.0, tip_mass=paper.TIP_MASS,
                             tol=TOL)


def test_degenerate_pairs_flagged_and_sum_matches_fd(straight):
    d = cb.frequency_sensitivity(straight, "E", prestress=True)
    assert d.degenerate_groups == ((0, 1), (2, 3), (4, 5), (6, 7), (8, 9))
    fd = _fd(straight, "E", {"prestress": True})  # the pair stays degenerate along E
    pair_sum = np.asarray(d).reshape(5, 2).sum(axis=1)
    np.testing.assert_allclose(pair_sum, fd.reshape(5, 2).sum(axis=1), rtol=1e-6)


def _one_sided(static, parameter, fe_options, h):
    """Second-order forward difference of the sorted frequencies (parameter >= 0 only)."""
    inp = _static_inputs(static)
    v0 = _get_parameter(inp, fe_options, parameter)
    f = []
    for k in (0, 1, 2):
        i2, f2 = _set_parameter(inp, fe_options, parameter, v0 + k * h)
        st = cb.solve_elastica(**i2, initial=static, tol=TOL)
        f.append(np.sort(_accurate_freqs(st, f2)))
    return (-3 * f[0] + 4 * f[1] - f[2]) / (2 * h)


def test_degenerate_split_by_tension_at_zero(straight):
    # with prestress the cable's lateral stiffness T/Lc acts fully out of plane but only
    # partly in plane: tension splits each pair at first order
    fo = {"prestress": True}
    d = cb.frequency_sensitivity(straight, "tension", **fo)
    assert (0, 1) in d.degenerate_groups
    fd = _one_sided(straight, "tension", fo, h=1e-4)
    split = np.asarray(d)[:2]
    assert abs(split[1] - split[0]) > 0.05 * abs(split[0])  # a real split, not noise
    # O(h^2) one-sided FD: h = 1e-4 N gives ~1e-6 relative
    np.testing.assert_allclose(split, fd[:2], rtol=1e-5)
    # pair sum (smooth) also agrees
    np.testing.assert_allclose(split.sum(), fd[:2].sum(), rtol=1e-5)


def test_slightly_broken_symmetry_approaches_projected(straight):
    fo = {"prestress": True}
    d0 = np.asarray(cb.frequency_sensitivity(straight, "tension", **fo))
    st = cb.solve_elastica(paper.TABLE1_BEAM, cable=cb.Cable(paper.CABLE_ANCHOR, 1e-2, 0.0),
                           gravity=0.0, tip_mass=paper.TIP_MASS, tol=TOL)
    d = cb.frequency_sensitivity(st, "tension", **fo)
    assert (0, 1) not in d.degenerate_groups  # split beyond gap_rtol: ordinary formula
    fd = _fd(st, "tension", fo, rel=1e-3)
    np.testing.assert_allclose(np.asarray(d)[:2], fd[:2], rtol=1e-6)
    # continuity: at P = 0.01 N the simple derivatives are within 1 % of the projected ones
    np.testing.assert_allclose(np.asarray(d)[:2], d0[:2], rtol=1e-2)


def test_cable_stiffness_splits_in_plane_only(straight):
    d = cb.frequency_sensitivity(straight, "cable_stiffness")
    arr = np.asarray(d).reshape(5, 2)
    # the spring lies in the XY plane: one mode of each pair is unaffected (exactly 0)
    assert np.all(np.abs(arr[:, 0]) < 1e-12 * arr[:, 1])
    assert np.all(arr[:, 1] > 0)


# ---------------------------------------------------------------------------------- Nelson
def test_nelson_mode_shape_derivative_matches_fd(config2):
    modes = [1, 3]  # the two lowest in-plane modes (the controller's design modes)
    d = cb.mode_shape_sensitivity(config2, "tension", modes)
    inp = _static_inputs(config2)
    h = 1e-4
    phis = []
    for s in (1, -1):
        i2, _ = _set_parameter(inp, {}, "tension", config2.cable.tension + s * h)
        st = cb.solve_elastica(**i2, initial=config2, tol=TOL)
        phis.append(cb.modal_analysis(cb.build_fe_model(st)).mode_shapes[:, modes])
    base = cb.modal_analysis(cb.build_fe_model(config2)).mode_shapes[:, modes]
    for p in phis:  # align signs with the base shapes
        p *= np.sign(np.sum(p * base, axis=0))[None, :]
    fd = (phis[0] - phis[1]) / (2 * h)
    # O(h^2) FD, shapes from eigh: agreement to 1e-5 of the largest component
    np.testing.assert_allclose(d.dphi, fd, atol=1e-5 * np.abs(fd).max())
    np.testing.assert_allclose(d.dfdp, np.asarray(cb.frequency_sensitivity(
        config2, "tension"))[modes], rtol=1e-12)


def test_nelson_refuses_degenerate_mode(straight):
    with pytest.raises(ValueError, match="degenerate cluster"):
        cb.mode_shape_sensitivity(straight, "E", 0)


# ---------------------------------------------------------------------------------- bad input
def test_bad_input(config2):
    with pytest.raises(ValueError, match="parameter must be one of"):
        cb.frequency_sensitivity(config2, "length")
    with pytest.raises(TypeError, match="unknown FE option"):
        cb.frequency_sensitivity(config2, "E", n_gaus=3)
    nocab = cb.solve_elastica(paper.TABLE1_BEAM, tip_mass=0.015)
    with pytest.raises(ValueError, match="needs a static solution with a cable"):
        cb.frequency_sensitivity(nocab, "tension")
    with pytest.raises(ValueError, match="gap_rtol"):
        cb.frequency_sensitivity(config2, "E", gap_rtol=-1.0)
    with pytest.raises(ValueError, match="out of range"):
        cb.mode_shape_sensitivity(config2, "E", [10])
