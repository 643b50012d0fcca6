"""Tests of casbeam.control.plant: the beam plant, damping, actuator and modal reduction.

Most checks run on a small, independent straight-cantilever FE model written
here (Hermite beam elements, 6 DOFs per node) that exposes the FEModel
interface, so the plant code is verified against closed-form beam results
without depending on the elastica/FE stages.  One test uses the real pipeline
when it is available.
"""

from __future__ import annotations

import types

import numpy as np
import pytest

from casbeam.control import (
    Actuator,
    BeamPlant,
    ModalDamping,
    RayleighDamping,
    Sensor,
    append_actuator,
    beam_plant,
    modal_reduce,
    plant_from_arrays,
    plant_from_control,
    plant_to_control,
    structural_model,
)

_COMP = ("ux", "uy", "uz", "rx", "ry", "rz")


def _bend(EI, m, h):
    k = EI / h**3 * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                              [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])
    mm = m * h / 420 * np.array([[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                                 [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]])
    return k, mm


class _Cantilever:
    """Straight uniform cantilever along +x, FEModel-like (root node 0 clamped)."""

    def __init__(self, n_el=12, L=1.0, EIz=2.0, EIy=3.0, EA=1e5, GJ=1.5, m=0.3,
                 tip_mass=0.0, cable_k=0.0, anchor=(0.04, -0.233), tension=0.98):
        self.L, self.EIz, self.EIy, self.m = L, EIz, EIy, m
        h = L / n_el
        nn = n_el + 1
        ndof = 6 * nn
        K = np.zeros((ndof, ndof))
        M = np.zeros((ndof, ndof))
        for e in range(n_el):
            a, b = 6 * e, 6 * (e + 1)
            bar = np.array([[1.0, -1.0], [-1.0, 1.0]])
            bm = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0
            for comp, stiff, inert in ((0, EA, m), (3, GJ, m * 1e-4)):
                ii = [a + comp, b + comp]
                K[np.ix_(ii, ii)] += stiff / h * bar
                M[np.ix_(ii, ii)] += inert * h * bm
            # XY plane: (uy, rz); XZ plane: (uz, -ry)
            k, mm = _bend(EIz, m, h)
            ii = [a + 1, a + 5, b + 1, b + 5]
            K[np.ix_(ii, ii)] += k
            M[np.ix_(ii, ii)] += mm
            k, mm = _bend(EIy, m, h)
            T = np.diag([1.0, -1.0, 1.0, -1.0])
            ii = [a + 2, a + 4, b + 2, b + 4]
            K[np.ix_(ii, ii)] += T @ k @ T
            M[np.ix_(ii, ii)] += T @ mm @ T
        tip = 6 * n_el
        M[tip:tip + 3, tip:tip + 3] += tip_mass * np.eye(3)
        d = np.array([anchor[0] - L, anchor[1], 0.0])
        d /= np.linalg.norm(d)
        K[tip:tip + 3, tip:tip + 3] += cable_k * np.outer(d, d)
        self._free = np.arange(6, ndof)  # clamp node 0
        self.K = K[np.ix_(self._free, self._free)]
        self.M = M[np.ix_(self._free, self._free)]
        self.n_dof = self._free.size
        self.node_coords = np.column_stack([np.linspace(0, L, nn), np.zeros(nn), np.zeros(nn)])
        self.tip_node = n_el
        self.cable_direction = d
        self.static = types.SimpleNamespace(cable=types.SimpleNamespace(tension=tension),
                                            tip=np.array([L, 0.0]))

    def dof_index(self, node, component):
        if node == 0:
            raise KeyError("root node is clamped")
        return 6 * (node - 1) + _COMP.index(component)

    def load_vector(self, node, direction):
        f = np.zeros(self.n_dof)
        for k in range(3):
            f[self.dof_index(node, _COMP[k])] = direction[k]
        return f


@pytest.fixture(scope="module")
def cant():
    return _Cantilever()


@pytest.fixture(scope="module")
def cant_cable():
    return _Cantilever(tip_mass=0.015, cable_k=1e3 * 1e-3)


def test_static_compliance_matches_euler_bernoulli(cant):
    G = beam_plant(cant, disturbances=("y", "z"), outputs=("tip_y", "tip_z"))
    dc = G.dc_gain()
    # Hermite elements are nodally exact for tip loads: only round-off separates us from
    # L^3 / (3 EI).  A backward-stable solve of K x = f is accurate to ~eps * cond(K) (K mixes
    # EA = 1e5 with EI = 2: cond ~ 1e8); 20 eps cond leaves room for the modal route that
    # dc_gain takes (eigendecomposition, then a sum over modes) on any BLAS.
    tol = 20 * np.finfo(float).eps * np.linalg.cond(cant.K)
    assert 1e-9 < tol < 1e-6  # guard: the bound is meaningful for this model
    assert dc[0, 0] == pytest.approx(cant.L**3 / (3 * cant.EIz), rel=tol)
    assert dc[1, 1] == pytest.approx(cant.L**3 / (3 * cant.EIy), rel=tol)
    assert abs(dc[0, 1]) < 1e-12  # the planes are decoupled on a straight beam


def test_first_bending_frequency_and_planes(cant):
    G = beam_plant(cant)
    wz = 1.8751040687**2 * np.sqrt(cant.EIz / (cant.m * cant.L**4))
    wy = 1.8751040687**2 * np.sqrt(cant.EIy / (cant.m * cant.L**4))
    inplane = G.omega_full[G.mode_planes == "in-plane"]
    outplane = G.omega_full[G.mode_planes == "out-of-plane"]
    # 12 cubic elements: first-mode frequency error ~ (h/L)^4 ~ 5e-5 at most
    assert inplane[0] == pytest.approx(wz, rel=1e-5)
    assert outplane[0] == pytest.approx(wy, rel=1e-5)


def test_first_order_equals_second_order_response(cant_cable):
    G = beam_plant(cant_cable, disturbances=("x", "y", "z"),
                   outputs=("tip_x", "tip_y", "tip_vy", "cable"))
    w = np.array([0.3, 7.0, 60.0, 400.0])
    H1 = G.frequency_response(w)
    H2 = G.full.frequency_response(w)
    # two independent linear solves of the same model: agreement to round-off
    assert np.max(np.abs(H1 - H2)) <= 1e-8 * np.max(np.abs(H2))


def test_rayleigh_damping_ratios_from_poles(cant):
    damp = RayleighDamping(sigma=0.2, tau=2e-4)
    G = beam_plant(cant, damping=damp, modes=range(6))
    lam = np.linalg.eigvals(G.A)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(np.abs(lam))]
    zeta = -lam.real / np.abs(lam)
    # modal projection of a proportional D is exact: poles to eigen-solver precision
    assert np.allclose(np.abs(lam), G.omega, rtol=1e-9)
    assert np.allclose(zeta, damp.ratio(G.omega), rtol=1e-8)


def test_modal_damping_ratios_from_poles(cant):
    G = beam_plant(cant, damping=ModalDamping([0.01, 0.02, 0.05]))
    lam = np.linalg.eigvals(G.A)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(np.abs(lam))][:5]
    zeta = -lam.real / np.abs(lam)
    # full order, D built from all modes: exact up to eigen-solver round-off
    assert np.allclose(zeta, [0.01, 0.02, 0.05, 0.05, 0.05], rtol=1e-7)


def test_reduction_with_all_modes_is_exact(cant_cable):
    G = beam_plant(cant_cable)
    Gr = G.reduced(modes=range(G.omega_full.size))
    w = np.array([1.0, 30.0, 300.0])
    Hf, Hr = G.frequency_response(w), Gr.frequency_response(w)
    # a change of coordinates only
    assert np.max(np.abs(Hf - Hr)) <= 1e-8 * np.max(np.abs(Hf))


def test_two_inplane_modes_static_correction(cant_cable):
    G = beam_plant(cant_cable)
    Gr = G.reduced(planes="in-plane", n_modes=2, static_correction=True)
    Gt = G.reduced(planes="in-plane", n_modes=2, static_correction=False)
    assert Gr.n_states == 4 and np.all(Gr.mode_planes[Gr.modes] == "in-plane")
    # residual flexibility makes the DC gain exact (a linear-algebra identity)
    assert np.allclose(Gr.dc_gain(), G.dc_gain(), rtol=1e-9, atol=1e-14)
    # truncation alone misses a measurable part of the static tip-y compliance
    iy, jy = G.output_index("tip_y"), G.input_index("w_y")
    err_t = abs(Gt.dc_gain()[iy, jy] / G.dc_gain()[iy, jy] - 1)
    assert err_t > 1e-3
    # around the first in-plane resonance the 2-mode model tracks the full one:
    # the neglected modes' dynamic amplification there is below 1 % of the response
    w1 = Gr.omega[0]
    w = w1 * np.array([0.5, 0.9, 1.0, 1.1])
    Hf = G.frequency_response(w)[:, iy, jy]
    Hr = Gr.frequency_response(w)[:, iy, jy]
    assert np.max(np.abs(Hr / Hf - 1)) < 1e-2


def test_actuator_lag_is_first_order_in_series(cant_cable):
    T = 0.02
    G0 = beam_plant(cant_cable, modes=[0, 1, 2])
    G1 = beam_plant(cant_cable, modes=[0, 1, 2], actuator=Actuator(time_constant=T, gain=2.0))
    assert G1.n_states == G0.n_states + 1
    assert np.any(np.isclose(np.linalg.eigvals(G1.A), -1 / T, rtol=1e-12))
    w = np.array([0.5, 20.0, 200.0])
    H0 = G0.frequency_response(w)[:, :, -1]
    H1 = G1.frequency_response(w)[:, :, -1]
    expect = H0 * (2.0 / (1 + 1j * w * T))[:, None]
    assert np.max(np.abs(H1 - expect)) <= 1e-10 * np.max(np.abs(expect))
    # disturbance channels do not see the actuator
    assert np.allclose(G1.frequency_response(w)[:, :, 0], G0.frequency_response(w)[:, :, 0],
                       rtol=1e-10, atol=0)


def test_cable_sign_and_sensor_gain(cant_cable):
    G = beam_plant(cant_cable, outputs=("cable",), sensor=Sensor(gain=-3.0))
    d = cant_cable.cable_direction
    tipdofs = [cant_cable.dof_index(cant_cable.tip_node, c) for c in ("ux", "uy", "uz")]
    b = np.zeros(cant_cable.n_dof)
    b[tipdofs] = d
    expect = b @ np.linalg.solve(cant_cable.K, b)  # d^T K^-1 d > 0: pulling moves tip to anchor
    dc = G.dc_gain()
    assert expect > 0
    assert dc[0, -1] == pytest.approx(expect, rel=1e-9)
    assert dc[1, -1] == pytest.approx(-3.0 * expect, rel=1e-9)  # sensor row = gain * cable
    assert G.output_names == ("cable", "sensor") and G.input_names[-1] == "u"


def test_control_roundtrip(cant_cable):
    pytest.importorskip("control")
    G = beam_plant(cant_cable, modes=[0, 1])
    sys = plant_to_control(G)
    A, B, C, D = plant_from_control(sys)
    for a, b in zip((A, B, C, D), G.abcd):
        assert np.array_equal(a, b)
    w = np.array([3.0, 50.0])
    Hc = np.array([sys(1j * wi) for wi in w])
    H = G.frequency_response(w)
    # python-control evaluates the same matrices by its own solver: round-off only
    assert np.max(np.abs(Hc - H)) <= 1e-10 * np.max(np.abs(H))


def test_structural_model_and_append_actuator_small():
    m = structural_model([[2.0]], [[8.0]], [[1.0]], [[1.0]], damping=RayleighDamping(0.0, 0.0))
    A, B, C, D = m.first_order()
    assert np.allclose(A, [[0, 1], [-4, 0]]) and np.allclose(B, [[0], [0.5]])
    A2, B2, _C2, _D2 = append_actuator(A, B, C, D, Actuator(time_constant=0.1))
    assert A2.shape == (3, 3) and A2[2, 2] == -10.0 and B2[2, 0] == 10.0 and B2[1, 0] == 0.0
    red = modal_reduce(m, None, [0])
    assert red.omega[0] == pytest.approx(2.0, rel=1e-14)


def test_inputs_not_mutated():
    M = np.eye(2)
    K = np.array([[2.0, -1.0], [-1.0, 1.0]])
    M0, K0 = M.copy(), K.copy()
    plant_from_arrays(M, K, [[0.0], [1.0]], [0.0, 1.0], [[0.0, 1.0]])
    assert np.array_equal(M, M0) and np.array_equal(K, K0)


def test_bad_inputs(cant):
    with pytest.raises(ValueError, match="disturbances"):
        beam_plant(cant, disturbances=("w",))
    with pytest.raises(ValueError, match="outputs"):
        beam_plant(cant, outputs=("tip_q",))
    with pytest.raises(ValueError, match="modes"):
        beam_plant(cant, modes=[10_000])
    with pytest.raises(ValueError, match="planes"):
        beam_plant(cant, planes="diagonal", n_modes=2)
    with pytest.raises(ValueError, match="n_modes"):
        beam_plant(cant, planes="in-plane")
    with pytest.raises(ValueError, match="time_constant"):
        Actuator(time_constant=-1.0)
    with pytest.raises(ValueError, match="dead_zone"):
        Actuator(dead_zone=-0.1)
    with pytest.raises(ValueError, match="gain"):
        Sensor(gain=0.0)
    with pytest.raises(ValueError, match="zeta"):
        ModalDamping([-0.1])
    with pytest.raises(ValueError, match="sigma"):
        RayleighDamping(sigma=float("nan"))
    with pytest.raises(ValueError, match="finite"):
        structural_model([[1.0]], [[np.inf]], [[1.0]], [[1.0]])
    with pytest.raises(TypeError, match="damping"):
        structural_model([[1.0]], [[1.0]], [[1.0]], [[1.0]], damping="lots")
    with pytest.raises(TypeError):
        plant_to_control("not a system")


def test_beam_plant_type(cant):
    assert isinstance(beam_plant(cant, modes=[0]), BeamPlant)


# ----------------------------------------------------------------------------- design plant
def test_design_weights_magnitudes():
    from casbeam.control import DesignWeights

    for order in (1, 2):
        w = DesignWeights(perf_order=order, control_order=order)
        p = np.abs(w.frequency_response("perf", [1e-6, w.perf_crossover, 1e9]))
        u = np.abs(w.frequency_response("control", [1e-6, w.control_crossover, 1e9]))
        # makeweight is exact at the crossover; DC / HF limits reached to ~1e-6 relative
        assert np.allclose(p, [w.perf_dc, w.perf_dc / np.sqrt(2), w.perf_hf], rtol=1e-5)
        assert np.allclose(u, [w.control_dc, 3 * w.control_dc, w.control_hf], rtol=1e-5)
    with pytest.raises(ValueError, match="perf_hf"):
        DesignWeights(perf_hf=200.0)
    with pytest.raises(ValueError, match="control_order"):
        DesignWeights(control_order=0)


def test_design_plant_blocks_match_weighted_plant(cant_cable):
    from casbeam.control import DesignWeights, design_plant

    G = beam_plant(cant_cable, outputs=("tip_x", "tip_y", "cable")).reduced(
        planes="in-plane", n_modes=2)
    W = DesignWeights(disturbance=2.0, noise=3e-4, static_penalty=1.0, control_order=2)
    prob = design_plant(G, W)
    A, B, C, D = prob.generalized
    assert prob.input_names == ("d_x", "d_y", "n", "u")
    assert prob.output_names == ("z_tip_x", "z_tip_y", "z_u", "y")
    w = np.array([0.7, G.omega[0], 90.0, 2000.0])
    Hg = G.frequency_response(w)  # outputs tip_x, tip_y, cable, sensor; inputs w_x, w_y, u
    wp = W.frequency_response("perf", w)
    wu = W.frequency_response("control", w)
    for i, wi in enumerate(w):
        P = C @ np.linalg.solve(1j * wi * np.eye(A.shape[0]) - A, B) + D
        # independent assembly from the plant's and the weights' own responses
        expect = np.zeros((4, 4), complex)
        expect[0:2, 0:2] = wp[i] * Hg[i, 0:2, 0:2] * W.disturbance
        expect[0:2, 3] = wp[i] * Hg[i, 0:2, 2]
        expect[2, 3] = wu[i]
        expect[3, 0:2] = Hg[i, 3, 0:2] * W.disturbance
        expect[3, 2] = W.noise
        expect[3, 3] = Hg[i, 3, 2]
        assert np.max(np.abs(P - expect)) <= 1e-9 * np.max(np.abs(expect))
    # open-loop weighted norm: u = 0, [d; n] -> [z_p; z_u]
    sweep = max(np.linalg.svd(C[:-1] @ np.linalg.solve(1j * wi * np.eye(A.shape[0]) - A,
                                                       B[:, :-1]) + D[:-1, :-1],
                              compute_uv=False)[0] for wi in np.linspace(0.5, 1.5, 2001)
                * G.omega[0])
    assert prob.open_loop_norm >= sweep * (1 - 1e-9)
    assert prob.open_loop_norm <= sweep * 1.01  # the peak is at the first mode; grid is 5e-4 wide


def test_static_shares_sum_to_one_and_collocated_nonnegative(cant_cable):
    G = beam_plant(cant_cable)
    sh = G.static_shares("u", "sensor")
    # spectral identity K^-1 = sum phi phi^T / w^2: exact up to round-off, which for the
    # mass-normalised eigenvectors of (K, M) is ~eps * cond(K) relative on K^-1's entries
    tol = 20 * np.finfo(float).eps * np.linalg.cond(cant_cable.K)
    assert sh.sum() == pytest.approx(1.0, rel=tol)
    # collocated force/displacement pair: every residue is a square (>= 0)
    assert np.all(sh >= -1e-12)
    shy = G.static_shares("w_y", "tip_y")
    assert shy.sum() == pytest.approx(1.0, rel=tol)
    # a straight cantilever's first bending mode carries ~97 % of the tip compliance
    assert shy[G.mode_planes == "in-plane"][0] == pytest.approx(0.97, abs=0.01)
