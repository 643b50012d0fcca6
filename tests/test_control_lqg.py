"""The LQG yardstick (casbeam.control.lqg): closed forms of a single mode, optimality, rods.

Closed form: ``m x'' + c x' + k x = w + u``, ``y = x + v`` (collocated force, displacement
sensor), ``w`` white of intensity ``W``, ``v`` white of intensity ``V``, cost
``E x^2 + rho E u^2``.  Both Riccati problems have ``G(s) = 1 / (m s^2 + c s + k)`` as the
loop, so their closed-loop polynomials are the stable spectral factors of the symmetric root
locus ``(m s^2 + c s + k)(m s^2 - c s + k) + q`` with ``q = 1 / rho`` (LQR) and ``q = W / V``
(Kalman): ``m s^2 + c' s + k'`` with ``k' = sqrt(k^2 + q)`` and ``c' = sqrt(c^2 + 2 m (k' -
k))``.  The gains, the Riccati solutions and the variances follow in closed form below.
"""

import math
import warnings

import numpy as np
import pytest

from casbeam.beam import Cable, TaperedBeam
from casbeam.control.components import RayleighDamping
from casbeam.control.lqg import (
    SENSOR_NOISE,
    LQGYardstick,
    lqg_controller,
    lqg_efficiency,
    lqg_yardstick,
)
from casbeam.control.plant import plant_from_arrays, rod_plant
from casbeam.control.verification import verify_controller
from casbeam import paper
from casbeam.errors import DesignWarning

M, KS, C = 2.0, 50.0, 0.2          # [kg], [N/m], [N s/m]
RHO, V, W = 1e-3, 1e-4, 4.0        # weight [m^2/N^2], sensor noise [m^2 s], force [N^2 s]


@pytest.fixture(scope="module")
def mode():
    return plant_from_arrays([[M]], [[KS]], [[1.0]], [1.0], [[1.0]], output_names=["tip_y"],
                             disturbance_names=["y"], damping=RayleighDamping(0.1, 0.0),
                             pretension=1.0)


def _spectral_factor(q):
    k2 = math.sqrt(KS**2 + q)
    return k2, math.sqrt(C**2 + 2.0 * M * (k2 - KS))


def _closed_form():
    # LQR: u = -[f1 f2] x with m s^2 + (c + f2) s + (k + f1) the spectral factor for q = 1/rho
    k2, c2 = _spectral_factor(1.0 / RHO)
    f1, f2 = k2 - KS, c2 - C
    # F = R^-1 B' X, B = [0, 1/m]: X12 = m rho f1, X22 = m rho f2; X11 from the (1,2) entry
    X12, X22 = M * RHO * f1, M * RHO * f2
    X11 = KS / M * X22 + C / M * X12 + RHO * f1 * f2
    # Kalman: det(sI - A + L C) = s^2 + (l1 + c/m) s + (k + c l1)/m + l2 = (s^2 m + c'' s + k'')/m
    k3, c3 = _spectral_factor(W / V)
    l1 = (c3 - C) / M
    l2 = (k3 - KS) / M - l1 * C / M
    # L = Y C' / V: Y11 = V l1, Y12 = V l2; Y22 from the (1,2) entry of the filter equation
    Y11, Y12 = V * l1, V * l2
    Y22 = KS / M * Y11 + C / M * Y12 + V * l1 * l2
    # estimate: x_hat' = (A - B F) x_hat + L nu, nu of intensity V (innovations); with
    # a0 = (k + f1)/m, a1 = (c + f2)/m and b = L sqrt(V) the 2x2 Lyapunov equation gives
    a0, a1 = (KS + f1) / M, (C + f2) / M
    b1, b2 = l1 * math.sqrt(V), l2 * math.sqrt(V)
    S12 = -b1**2 / 2
    S22 = (b2**2 + a0 * b1**2) / (2 * a1)
    S11 = (S22 + a1 * b1**2 / 2 + b1 * b2) / a0
    # x = x_hat + e with E[x_hat e'] = 0: E x^2 = Y11 + S11; E u^2 = F S F'
    Eu2 = f1**2 * S11 + 2 * f1 * f2 * S12 + f2**2 * S22
    return dict(F=np.array([[f1, f2]]), L=np.array([[l1], [l2]]),
                X=np.array([[X11, X12], [X12, X22]]), Y=np.array([[Y11, Y12], [Y12, Y22]]),
                tip=Y11 + S11, force=Eu2)


def test_lqg_closed_form(mode):
    ref = _closed_form()
    c = lqg_controller(mode, weight=RHO, sensor_noise=V, bandwidth=None, force_rms=math.sqrt(W))
    # the Riccati solutions are refined to a relative residual < 1e-10; closed forms are
    # evaluated in double precision: 1e-8 relative
    for name, got in (("F", c.feedback_gain), ("L", c.estimator_gain),
                      ("X", c.control_riccati), ("Y", c.filter_riccati)):
        np.testing.assert_allclose(got, ref[name], rtol=1e-8, err_msg=name)
    assert c.tip_variance == pytest.approx(ref["tip"], rel=1e-8)
    assert c.force_variance == pytest.approx(ref["force"], rel=1e-8)
    # the controller u = K y: K(s) = -F (sI - A + B F + L C)^-1 L, in the plant's coordinates
    A = np.array([[0.0, 1.0], [-KS / M, -C / M]])
    B = np.array([[0.0], [1.0 / M]])
    Cy = np.array([[1.0, 0.0]])
    Ak = A - B @ ref["F"] - ref["L"] @ Cy
    K = c.controller
    for w in (0.0, 1.0, 5.0, 30.0, 1e3):
        want = (-ref["F"] @ np.linalg.solve(1j * w * np.eye(2) - Ak, ref["L"]))[0, 0]
        got = (K.C @ np.linalg.solve(1j * w * np.eye(K.nstates) - K.A, K.B) + K.D)[0, 0]
        assert abs(got - want) <= 1e-8 * abs(want)


def test_yardstick_hits_the_force(mode):
    y = lqg_yardstick(mode, actuator_rms=0.5, sensor_noise=V, bandwidth=None,
                      force_rms=math.sqrt(W))
    assert isinstance(y, LQGYardstick) and y.converged
    assert y.actuator_rms == pytest.approx(0.5, rel=1e-6)
    # the gate measures the same controller alike (no sensor noise, the same random load)
    v = verify_controller(mode, y.controller, bandwidth=None, force_rms=math.sqrt(W), warn=False)
    assert v.force_rms_N == pytest.approx(y.actuator_rms, rel=1e-10)
    assert v.rms_ratio == pytest.approx(y.rms_ratio, rel=1e-10)
    # the weight found gives the same controller through lqg_controller
    c = lqg_controller(mode, weight=y.weight, sensor_noise=V, bandwidth=None,
                       force_rms=math.sqrt(W))
    np.testing.assert_allclose(c.feedback_gain, y.lqg.feedback_gain, rtol=1e-10)
    # more force, less tip motion
    y2 = lqg_yardstick(mode, actuator_rms=1.0, sensor_noise=V, bandwidth=None,
                       force_rms=math.sqrt(W))
    assert y2.rms_ratio < y.rms_ratio < 1.0


def test_lqg_beats_other_controllers(mode):
    # H2 optimality: at equal force no controller has a lower RMS ratio (up to the small
    # sensor noise the LQG is designed with, which the gate's measure leaves out)
    for K in (([[-100.0]], [[100.0]], [[200.0]], [[-200.0]]),     # -200 s / (s + 100)
              ([[-30.0]], [[30.0]], [[30.0]], [[-30.0]]),          # -30 s / (s + 30)
              -20.0):                                               # stiffening
        e = lqg_efficiency(mode, K)
        assert e >= 1.0 - 1e-3
    # the LQG's own controller: efficiency 1 (to the root-find tolerance)
    y = lqg_yardstick(mode, actuator_rms=0.3)
    assert lqg_efficiency(mode, y.controller) == pytest.approx(1.0, rel=1e-5)
    assert y.efficiency(2 * y.rms_ratio) == pytest.approx(2.0)


def test_unreachable_force_warns(mode):
    with pytest.warns(DesignWarning, match="more than any LQG"):
        y = lqg_yardstick(mode, actuator_rms=1e3)
    assert not y.converged and y.actuator_rms < 1e3


def test_bad_input(mode):
    with pytest.raises(TypeError, match="plant must be a BeamPlant"):
        lqg_yardstick("rod", actuator_rms=1.0)
    with pytest.raises(ValueError, match="actuator_rms"):
        lqg_yardstick(mode, actuator_rms=0.0)
    with pytest.raises(ValueError, match="sensor_noise"):
        lqg_controller(mode, weight=1.0, sensor_noise=-1.0)
    with pytest.raises(ValueError, match="weight"):
        lqg_controller(mode, weight=0.0)
    with pytest.raises(ValueError, match="weight_bounds"):
        lqg_yardstick(mode, actuator_rms=1.0, weight_bounds=(1.0, 1e-3))
    no_tip = plant_from_arrays([[1.0]], [[1.0]], [[1.0]], [1.0], [[1.0]])
    with pytest.raises(ValueError, match="no tip displacement output"):
        lqg_controller(no_tip, weight=1.0)
    assert SENSOR_NOISE == 1e-12


# ------------------------------------------------------------------------ the rods
@pytest.mark.slow                      # 2-5 s each: ~10 Riccati equations of 136 states
@pytest.mark.parametrize("rod, limit", [
    # paper rod as Table 1 states it, 0.98 N: measured RMS ratio 0.874 at 0.327 N
    ("paper", (0.85, 0.90)),
    # the GFRP whip, 3 N: measured 0.592 at 1 N
    ("whip", (0.57, 0.61)),
])
def test_yardstick_on_rods_at_a_third_of_the_pretension(rod, limit):
    if rod == "paper":
        G = rod_plant(paper.TABLE1_BEAM, paper.cable(2), tip_mass=0.015, tension=0.98)
    else:
        G = rod_plant(TaperedBeam(length=1.5, d_root=0.010, d_tip=0.004, E=40e9, rho=1900.0),
                      Cable(anchor=(0.5, -0.4), tension=3.0, stiffness=2000.0), tip_mass=0.03)
    y = lqg_yardstick(G, actuator_rms=G.pretension / 3)
    assert y.converged and y.actuator_rms == pytest.approx(G.pretension / 3, rel=1e-6)
    assert limit[0] < y.rms_ratio < limit[1]
    # the refusal criterion: the paper rod at 0.98 N cannot reach RMS ratio 0.6 with
    # a 1/3-pretension force, whatever the linear controller; the whip can, just
    assert (y.rms_ratio > 0.6) == (rod == "paper")
    if rod == "paper":
        return                              # the gate on a 256-state loop takes 3 s: once
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DesignWarning)
        v = verify_controller(G, y.controller)
    # on the full-order plant: stable, well inside the margins, not softening the rod; the
    # slack probability sits at the 3-sigma target (force RMS = pretension / 3)
    assert v.stable and v.modulus_margin > 0.5 and v.compliance_ratio < 1.1
    assert v.impulse_peak_ratio <= 1.0 and v.rms_ratio == pytest.approx(y.rms_ratio, rel=1e-9)
    assert v.slack_probability == pytest.approx(1.35e-3, rel=1e-3)


# ------------------------------------------------- stiff random rods (the efficiency bug)
@pytest.mark.slow                      # ~3 s design + ~1 s yardstick per rod
@pytest.mark.parametrize("index", [1, 8, 13])
def test_efficiency_of_default_designs_on_stiff_rods_is_at_least_one(index):
    # rods of benchmarks/bench_control_any_rod.py (seed 19) where the design reaches RMS ratio
    # 0.01-0.44: with the former absolute sensor noise (1e-12 m^2 s) the LQG came out worse
    # than the design (efficiency 0.13, 0.10) or failed (NaN, rod 13); with the noise relative
    # to the open-loop sensor RMS it bounds the design (measured 1.14, 1.71, 1.14)
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from bench_control_any_rod import random_rod

    from casbeam import design_controller

    rng = np.random.default_rng(19)
    for _ in range(index + 1):
        desc, beam, cable = random_rod(rng)
    G = rod_plant(beam, cable, tip_mass=desc["tip_mass_kg"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        d = design_controller(G)
    assert d.passed and d.lqg is not None and math.isfinite(d.efficiency)
    assert d.efficiency >= 1.0 - 1e-3
    # the yardstick's controller, measured by the gate, is what the efficiency divides by
    assert d.lqg.actuator_rms <= d.verification.force_rms_N * (1 + 1e-3)
    assert d.efficiency == pytest.approx(d.rms_ratio / d.lqg.rms_ratio, rel=1e-12)
