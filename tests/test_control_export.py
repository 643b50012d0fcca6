"""Controller export: save/load round trips (.npz, .mat, .json) and discretisation (ZOH, Tustin).

References shared with no code of casbeam.control.export: the continuous step response from a
matrix exponential (scipy.linalg.expm), the frequency response from casbeam.lti.freqresp, and the
Tustin frequency-warping identity.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.linalg as sla

import casbeam as cb
from casbeam.errors import CasbeamWarning

FORMATS = (".npz", ".mat", ".json")


def _random_controller(rng, n, *, max_pole=50.0):
    """A random stable SISO controller of order n with poles of modulus <= max_pole [rad/s]."""
    if n == 0:
        return cb.LTISystem(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)),
                            rng.normal(size=(1, 1)))
    poles, m = [], 0
    while m < n:
        if n - m >= 2 and rng.random() < 0.6:
            r, th = rng.uniform(0.05, 1.0) * max_pole, rng.uniform(0.1, 1.4)
            poles.append(np.array([[-r * np.cos(th), r * np.sin(th)],
                                   [-r * np.sin(th), -r * np.cos(th)]]))
            m += 2
        else:
            poles.append(np.array([[-rng.uniform(0.05, 1.0) * max_pole]]))
            m += 1
    T = rng.normal(size=(n, n)) + 3 * np.eye(n)  # well-conditioned similarity
    A = T @ sla.block_diag(*poles) @ np.linalg.inv(T)
    return cb.LTISystem(A, rng.normal(size=(n, 1)), rng.normal(size=(1, n)),
                        rng.normal(size=(1, 1)) * rng.integers(0, 2))


@pytest.fixture(scope="module")
def paper_design():
    G = cb.paper_plant()
    return cb.design_controller(G, weights=cb.paper_weights())


# ----------------------------------------------------------------------------- round trips
@pytest.mark.parametrize("suffix", FORMATS)
def test_round_trip_random_controllers_is_exact(tmp_path, suffix):
    # float64 is stored verbatim in npz/mat, and json writes repr-exact floats, so the
    # matrices must come back bit-identical (tolerance 0)
    rng = np.random.default_rng(12)
    for i in range(12):
        K = _random_controller(rng, int(rng.integers(0, 7)))
        path = cb.save_controller(K, tmp_path / f"K{i}{suffix}", metadata={"i": i})
        s = cb.load_controller(path)
        for k in "ABCD":
            np.testing.assert_array_equal(getattr(s.controller, k), getattr(K, k))
        assert s.dt is None and s.metadata["i"] == i and s.metadata["time"] == "continuous"
        # stored response sample = the controller's response computed by casbeam.lti.freqresp
        # (a different code path): same formula, round-off only (1e-10 relative)
        ref = cb.lti.freqresp(K, s.omega)
        assert np.max(np.abs(s.response - ref)) <= 1e-10 * np.max(np.abs(ref))


@pytest.mark.parametrize("suffix", FORMATS)
def test_design_round_trip_keeps_metadata(tmp_path, suffix, paper_design):
    prob, res = paper_design
    path = cb.save_controller((prob, res), tmp_path / f"K{suffix}", metadata={"rod": "paper"})
    s = cb.load_controller(path)
    m = s.metadata
    assert m["gamma"] == res.gamma and m["method"] == "riccati" and m["rod"] == "paper"
    assert m["weights"]["perf_dc"] == prob.weights.perf_dc
    assert m["plant"]["design_states"] == prob.design.n_states == 4
    assert m["plant"]["pretension_N"] == 0.98
    assert m["casbeam_version"] == cb.__version__
    # the synthesis result comes back whole: same gamma, and its closed loop has the same
    # H-infinity norm (recomputed independently from the stored matrices, 1e-9 relative)
    r2 = cb.load_hinf_result(path)
    assert r2.gamma == res.gamma
    assert abs(cb.hinfnorm(r2.closed_loop)[0] - res.closed_loop_norm) <= 1e-9 * res.gamma


def test_hinfresult_round_trip(tmp_path, paper_design):
    _, res = paper_design
    p = cb.save_controller(res, tmp_path / "K.mat")
    r2 = cb.load_hinf_result(p)
    np.testing.assert_array_equal(r2.controller.A, res.controller.A)
    assert r2.closed_loop_norm == res.closed_loop_norm


def test_json_is_plain_and_edits_are_refused(tmp_path):
    K = cb.LTISystem([[-3.0, 1.0], [0.0, -7.0]], [[1.0], [2.0]], [[1.0, 0.5]], [[0.0]])
    p = cb.save_controller(K, tmp_path / "K.json")
    doc = json.loads(p.read_text())
    assert doc["A"] == [[-3.0, 1.0], [0.0, -7.0]] and doc["dt"] is None
    doc["A"][1][1] = -7.5  # a changed pole moves the response by ~7 %: far above 1e-6
    p.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="do not reproduce"):
        cb.load_controller(p)


def test_save_refuses_bad_arguments(tmp_path):
    K = ([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(ValueError, match="path"):
        cb.save_controller(K, tmp_path / "K.txt")
    p = cb.save_controller(K, tmp_path / "K.npz")
    # refuses to overwrite by default (like `casbeam design` without --force)
    before = p.read_bytes()
    with pytest.raises(FileExistsError, match="overwrite=True"):
        cb.save_controller(([[-2.0]], [[1.0]], [[1.0]], [[0.0]]), p)
    with pytest.raises(FileExistsError):
        cb.save_controller(K, p, overwrite=False)
    assert p.read_bytes() == before
    K2 = ([[-2.0]], [[1.0]], [[1.0]], [[0.0]])
    assert cb.save_controller(K2, p, overwrite=True) == p
    assert cb.load_controller(p).controller.A[0, 0] == -2.0
    with pytest.raises(TypeError, match="overwrite"):
        cb.save_controller(K, p, overwrite="yes")
    with pytest.raises(TypeError, match="metadata"):
        cb.save_controller(K, p, metadata={"f": object()}, overwrite=True)
    with pytest.raises(TypeError, match="K_or_result"):
        cb.save_controller("not a controller", p, overwrite=True)
    (tmp_path / "other.json").write_text('{"format": "something else"}')
    with pytest.raises(ValueError, match="not a casbeam controller"):
        cb.load_controller(tmp_path / "other.json")


@pytest.mark.parametrize("suffix, content", [
    (".mat", b"garbage that is not a MATLAB file" * 8),         # "Unknown mat file type"
    (".npz", b"PK\x03\x04truncated"),                            # BadZipFile
    (".json", b"{not json"),
])
def test_load_damaged_file_names_path_and_format(tmp_path, suffix, content):
    p = tmp_path / f"bad{suffix}"
    p.write_bytes(content)
    with pytest.raises(ValueError) as err:
        cb.load_controller(p)
    msg = str(err.value)
    assert str(p) in msg and "not a casbeam controller file: expected" in msg
    assert {".mat": "MATLAB 5 .mat", ".npz": "NumPy .npz", ".json": "JSON"}[suffix] in msg
    # a truncated real file too
    good = cb.save_controller(([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), tmp_path / f"K{suffix}")
    data = good.read_bytes()
    good.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="not a casbeam controller file"):
        cb.load_controller(good)
    with pytest.raises(FileNotFoundError, match="no such controller file"):
        cb.load_controller(tmp_path / f"missing{suffix}")


# ----------------------------------------------------------------------------- discretisation
def _step_continuous(K, t):
    """y(t) = C A^-1 (e^{A t} - I) B + D for a unit step (A invertible): exact reference."""
    A, B, C, D = K.matrices()
    n = A.shape[0]
    return np.array([(C @ np.linalg.solve(A, (sla.expm(A * tk) - np.eye(n)) @ B) + D)[0, 0]
                     for tk in t])


def _step_discrete(Kd, n_steps):
    x = np.zeros(Kd.nstates)
    out = []
    for _ in range(n_steps):
        out.append((Kd.C @ x + Kd.D[:, 0])[0])
        x = Kd.A @ x + Kd.B[:, 0]
    return np.array(out)


def test_zoh_is_step_invariant_random_campaign():
    # ZOH is exact for piecewise-constant input: the sampled step responses agree to
    # round-off of expm and of the recursion (1e-9 relative to the peak)
    rng = np.random.default_rng(5)
    for _ in range(15):
        K = _random_controller(rng, int(rng.integers(1, 6)))
        dt = float(rng.uniform(1e-3, 2e-2))
        Kd = cb.discretize_controller(K, dt, "zoh")
        N = 60
        ref = _step_continuous(K, dt * np.arange(N))
        got = _step_discrete(Kd, N)
        assert np.max(np.abs(got - ref)) <= 1e-9 * max(np.max(np.abs(ref)), 1.0)


def test_tustin_is_the_warped_continuous_response_random_campaign():
    # the bilinear map gives Kd(e^{j w dt}) = K(j (2/dt) tan(w dt / 2)) exactly (up to the
    # round-off of the solves, 1e-9 relative); below Nyquist/10 the warping moves the
    # frequency by at most tan(pi/20)/(pi/20) - 1 = 0.83 %
    rng = np.random.default_rng(8)
    for _ in range(15):
        K = _random_controller(rng, int(rng.integers(1, 6)))
        dt = float(rng.uniform(1e-3, 2e-2))
        Kd = cb.discretize_controller(K, dt, "tustin")
        w = np.linspace(0.01, 0.9, 40) * np.pi / dt
        ref = cb.lti.freqresp(K, 2.0 / dt * np.tan(w * dt / 2))
        got = Kd.frequency_response(w)
        assert np.max(np.abs(got - ref)) <= 1e-9 * np.max(np.abs(ref))


@pytest.mark.parametrize("method", ["zoh", "tustin"])
def test_discrete_matches_continuous_below_nyquist_over_10(method):
    # controllers with all poles below Nyquist/20: at w <= Nyquist/10 the discrete response
    # departs from the continuous one by O(w dt) (ZOH: the hold's half-sample delay
    # e^{-j w dt/2} and the pole mapping, |.| <= (w + max|pole|) dt; Tustin: the 0.83 %
    # frequency warp times the response slope).  Bound: (w + max|pole|) dt relative to the
    # peak response, with the measured worst case well inside it.
    rng = np.random.default_rng(21)
    for _ in range(15):
        dt = float(rng.uniform(1e-3, 1e-2))
        K = _random_controller(rng, int(rng.integers(1, 6)), max_pole=np.pi / dt / 20)
        Kd = cb.discretize_controller(K, dt, method)
        w = np.logspace(-2, 0, 50) * np.pi / dt / 10
        H = cb.lti.freqresp(K, w)[:, 0, 0]
        Hd = Kd.frequency_response(w)[:, 0, 0]
        pmax = np.max(np.abs(np.linalg.eigvals(K.A)))
        bound = (w + pmax) * dt * np.max(np.abs(H))
        assert np.all(np.abs(Hd - H) <= bound)
        # the static gain is preserved exactly by both maps (z = 1 <-> s = 0)
        np.testing.assert_allclose(Kd.dc_gain(), cb.lti.dcgain(K), rtol=1e-10, atol=1e-12)


def _sampled_loop_radius(prob, Kd):
    """Spectral radius of the ZOH-sampled full-order plant (120 states) with Kd in the loop."""
    from scipy.signal import cont2discrete

    A, B, C, D = prob.plant.abcd
    Ap, Bp, Cp, _Dp, _ = cont2discrete((A, B[:, -1:], C[-1:], D[-1:, -1:]), Kd.dt)
    # u[k] = Ck xk + Dk y[k], y[k] = Cp x[k] (no plant feedthrough on the sensor)
    Acl = np.block([[Ap + Bp @ Kd.D @ Cp, Bp @ Kd.C], [Kd.B @ Cp, Kd.A]])
    return float(np.max(np.abs(np.linalg.eigvals(Acl))))


def test_discretised_paper_controller_keeps_the_sampled_loop_stable(paper_design):
    # real-time use at 1 kHz.  The paper's Riccati controller has a real pole at about
    # -2e5 rad/s, far above Nyquist (3142 rad/s); residualised (the default) the sampled loop
    # is stable with either method
    prob, res = paper_design
    for method in ("zoh", "tustin"):
        Kd = cb.discretize_controller(res, 1e-3, method)
        assert Kd.n_residualized == 1
        assert _sampled_loop_radius(prob, Kd) < 1.0
        # residualising keeps the static gain exactly (x_fast' = 0); the round-off is that of
        # the Schur/Sylvester split of poles 2e5 and ~1e2 rad/s apart and of (I - Ad)^-1
        # (measured 4e-9 relative), so 1e-7
        np.testing.assert_allclose(Kd.dc_gain(), cb.lti.dcgain(res.controller), rtol=1e-7)
    # kept and ZOH-sampled, that mode destabilises the 1 kHz loop (radius 1.004): the reason
    # residualising is the default; the user is warned
    with pytest.warns(CasbeamWarning, match="Nyquist"):
        Kd = cb.discretize_controller(res, 1e-3, fast_modes="keep")
    assert _sampled_loop_radius(prob, Kd) > 1.0


def test_discretize_validates_and_warns():
    K = ([[-1e4]], [[1.0]], [[1e4]], [[0.0]])
    with pytest.raises(ValueError, match="dt"):
        cb.discretize_controller(K, 0.0)
    with pytest.raises(ValueError, match="method"):
        cb.discretize_controller(K, 1e-3, "euler")
    with pytest.raises(ValueError, match="fast_modes"):
        cb.discretize_controller(K, 1e-3, fast_modes="drop")
    with pytest.warns(CasbeamWarning, match="Nyquist"):  # pole 1e4 rad/s > pi/1e-3
        cb.discretize_controller(K, 1e-3, fast_modes="keep")
    with pytest.raises(ValueError, match="unstable"):  # an unstable fast mode has no DC gain
        cb.discretize_controller(([[1e4]], [[1.0]], [[1.0]], [[0.0]]), 1e-3)
    Kd = cb.discretize_controller(([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), 0.1)
    with pytest.raises(ValueError, match="already discrete"):
        cb.discretize_controller(Kd, 0.1)


@pytest.mark.parametrize("suffix", FORMATS)
def test_discrete_round_trip(tmp_path, suffix):
    Kd = cb.discretize_controller(([[-5.0, 2.0], [-2.0, -5.0]], [[1.0], [0.0]], [[0.0, 3.0]],
                                   [[0.1]]), 2e-3, "tustin")
    s = cb.load_controller(cb.save_controller(Kd, tmp_path / f"Kd{suffix}"))
    assert s.dt == 2e-3 and s.controller.method == "tustin"
    np.testing.assert_array_equal(s.controller.A, Kd.A)
    # stored sample goes up to the Nyquist frequency of the discrete controller
    assert abs(s.omega[-1] - np.pi / 2e-3) <= 1e-9 * np.pi / 2e-3
    assert "tustin" in repr(s.controller) and "continuous" not in repr(s)


# ------------------------------------------------------------------ the sampled closed loop
def _zoh(A, B, dt):
    """ZOH discretisation by the matrix exponential of [[A, B], [0, 0]] dt (not scipy's
    cont2discrete, which casbeam uses)."""
    n, m = B.shape
    M = sla.expm(np.block([[A, B], [np.zeros((m, n)), np.zeros((m, m))]]) * dt)
    return M[:n, :n], M[:n, n:]


def _sampled_radius(plant, Kd, dt):
    """Spectral radius of the sampled loop built here: full-order plant u -> sensor, ZOH at
    dt, and the discrete controller u[k] = Kd y[k] (no computation delay)."""
    F = plant.full_order()
    A, B, C, D = F.abcd
    nw = F.n_disturbances
    Bu, Cy = B[:, nw:], C[-1:]
    assert not np.any(D[-1:, nw:])                   # no feedthrough u -> sensor
    Ad, Bd = _zoh(A, Bu, dt)
    Acl = np.block([[Ad + Bd @ Kd.D @ Cy, Bd @ Kd.C], [Kd.B @ Cy, Kd.A]])
    return float(np.max(np.abs(np.linalg.eigvals(Acl))))


@pytest.fixture(scope="module")
def paper_riccati():
    """The paper's plant and its Riccati design (paper weights), u = K y."""
    from casbeam.control.design import design_controller
    from casbeam.control.paper_case import paper_plant, paper_weights

    G = paper_plant()
    out = design_controller(G, weights=paper_weights())
    K = out[1].controller if isinstance(out, tuple) else out.controller
    return G, K


def test_sampled_loop_unstable_zoh_warns_and_names_tustin(paper_riccati):
    from casbeam.errors import DesignWarning

    G, K = paper_riccati
    assert float(np.min(np.linalg.eigvals(K.A).real)) < -1e5       # the fast real pole
    # 1 kHz, ZOH with the fast mode kept: the sampled loop is unstable
    with pytest.warns(DesignWarning, match="UNSTABLE") as rec:
        Kd = cb.discretize_controller(K, 1e-3, "zoh", fast_modes="keep", plant=G)
    ref = _sampled_radius(G, Kd, 1e-3)
    assert ref > 1.0 and Kd.sampled_loop_radius == pytest.approx(ref, rel=1e-9)
    assert Kd.sampled_loop_stable is False
    msg = " ".join(str(w.message) for w in rec if w.category is DesignWarning)
    assert "tustin" in msg and f"{ref:.6g}" in msg
    # the alternatives it names are stable, checked here
    assert Kd.alternatives["tustin"] < 1.0 and Kd.alternatives["zoh"] < 1.0
    Kt = cb.discretize_controller(K, 1e-3, "tustin", plant=G)
    assert _sampled_radius(G, Kt, 1e-3) == pytest.approx(Kd.alternatives["tustin"], rel=1e-9)
    # 500 Hz with the defaults (fast mode residualised): ZOH unstable, Tustin stable
    with pytest.warns(DesignWarning, match="method='tustin'"):
        K2 = cb.discretize_controller(K, 2e-3, plant=G)
    assert _sampled_radius(G, K2, 2e-3) == pytest.approx(K2.sampled_loop_radius, rel=1e-9)
    assert K2.sampled_loop_radius > 1.0 > K2.alternatives["tustin"]
    Kt2 = cb.discretize_controller(K, 2e-3, "tustin", plant=G)
    assert _sampled_radius(G, Kt2, 2e-3) < 1.0


def test_sampled_loop_stable_default_is_silent(paper_riccati):
    import warnings

    G, K = paper_riccati
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Kd = cb.discretize_controller(K, 1e-3, plant=G)     # ZOH, fast mode residualised
    assert Kd.sampled_loop_stable and Kd.alternatives == {}
    assert Kd.sampled_loop_radius == pytest.approx(_sampled_radius(G, Kd, 1e-3), rel=1e-9)
    # no plant: nothing checked
    assert np.isnan(cb.discretize_controller(K, 1e-3).sampled_loop_radius)


def test_sampled_loop_lti_plant_and_prewarp():
    # first-order plant 1/(s + 1), static u = -k y: the loop pole is e^-dt - k (1 - e^-dt)
    P = ([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    dt = 0.1
    for k, stable in ((1.0, True), (25.0, False)):
        if stable:
            Kd = cb.discretize_controller(([], [], [], [[-k]]), dt, plant=P)
        else:
            with pytest.warns(cb.errors.CasbeamWarning, match="no method is stable"):
                Kd = cb.discretize_controller(([], [], [], [[-k]]), dt, plant=P)
        a = np.exp(-dt)
        assert Kd.sampled_loop_radius == pytest.approx(abs(a - k * (1 - a)), rel=1e-12)
        assert Kd.sampled_loop_stable is stable
    # prewarped Tustin: the discrete response equals the continuous one at w0
    K = ([[-10.0]], [[1.0]], [[10.0]], [[0.0]])
    w0 = 200.0
    Kd = cb.discretize_controller(K, 1e-2, "tustin", prewarp=w0)
    cont = 10.0 / (1j * w0 + 10.0)
    assert Kd.frequency_response([w0])[0, 0, 0] == pytest.approx(cont, rel=1e-12)
    assert Kd.prewarp == w0
    with pytest.raises(ValueError, match="prewarp"):
        cb.discretize_controller(K, 1e-2, "zoh", prewarp=w0)
    with pytest.raises(ValueError, match="Nyquist"):
        cb.discretize_controller(K, 1e-2, "tustin", prewarp=1e3)
    with pytest.raises(ValueError, match="inputs"):
        cb.discretize_controller(K, 1e-2, plant=([[-1.0]], [[1.0, 1.0]], [[1.0]], [[0.0, 0.0]]))
