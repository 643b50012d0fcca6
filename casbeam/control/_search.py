"""The automatic design search behind :func:`casbeam.design_controller` (private).

One candidate is one Riccati synthesis on a reduced design model with one set of weights,
measured on the **full-order** plant.  The search is small and deterministic:

1. *Design models*: the lowest ``n0``, ``n0 + 1`` and ``n0 + 2`` modes of the planes the cable
   acts in, with static correction; ``n0`` is the smallest count that keeps every mode carrying
   at least 5 % of the cable channel's static gain (``u -> sensor``) or of the tip compliance
   (at least 2).  On the paper's rod at 3-5 N the third in-plane mode carries 96-99 % of the
   cable channel: a lowest-two-modes model drops the loop's dominant dynamics.
2. *Level* (control penalty): the weights of :func:`casbeam.derive_weights` (force scale: the
   pretension's force budget) with the control weight scaled by ``lam``; ``lam`` is bisected
   on a log scale to the smallest value whose design passes the screen.  Every screened target
   (margin, slack, compliance, stability) improves as ``lam`` grows and the RMS ratio worsens,
   so the smallest passing ``lam`` is the best design of that shape.
3. *Shape*, on the best model: a static-force penalty (keeps the static tip compliance), a
   control roll-off one octave higher, and a 10x noise weight (a lower controller bandwidth),
   each bisected again.

The screen measures, on the full-order plant, exactly what the gate
(:func:`casbeam.control.verification.verify_controller`) measures except the impulse peak:
stability, analytic RMS and force RMS under the random load, slack probability, static
compliance and the modulus margin on a dense grid (the plant's modal response is factorised
once).  The screened winner of every stage is then verified by the gate itself; a candidate
the gate rejects is replaced by the next larger ``lam``.

With a bandwidth limit (``bandwidth=`` or ``dt=``) the controller's modes faster than the limit
are residualised (their static gain kept) before measuring, and the control weight rises to
its high-frequency level one decade below the limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.linalg as sla

from ..errors import CasbeamError
from ..lti import LTISystem
from .simulation import _TIP, closed_loop
from .verification import DESIGN_TARGETS, _disturbance_filter, _random_rms, _sampled_radius
from .weights import TAUT_SIGMAS, derive_weights, design_plant

__all__: list = []

#: log10 range of the control-penalty scale ``lam`` and the number of bisection steps
_LAM_RANGE = (-1.0, 2.5)
_LAM_STEPS = 6
#: shape variants of stage 3 (name, settings)
_SHAPES = (("static force penalty", {"static_penalty": 10.0}),
           ("roll-off one octave higher", {"rolloff": 2.0}),
           ("10x sensor-noise weight", {"noise": 10.0}))


@dataclass(frozen=True, eq=False)
class Candidate:
    """One design of the search: its settings and its full-order numbers.

    ``screen`` holds the screened numbers (stability, RMS ratio, force RMS, slack probability,
    compliance ratio, modulus margin, fastest controller pole); ``verification`` the gate's
    :class:`ControllerVerification` when the candidate was gated (else None).
    """

    stage: str
    n_modes: int
    static_correction: bool
    planes: str | None
    lam: float
    shape: dict
    gamma: float
    screen: dict
    passed_screen: bool
    verification: object = None
    problem: object = field(default=None, repr=False)
    synthesis: object = field(default=None, repr=False)
    controller: object = field(default=None, repr=False)

    @property
    def passed(self) -> bool:
        """Gated and passed the gate."""
        return self.verification is not None and self.verification.passed

    def row(self) -> dict:
        """Plain dict of the settings and numbers (one row of the trade-off table)."""
        d = {"stage": self.stage, "n_modes": self.n_modes,
             "static_correction": self.static_correction, "planes": self.planes,
             "control_scale": self.lam, **{f"shape_{k}": v for k, v in self.shape.items()},
             "gamma": self.gamma, "passed_screen": self.passed_screen,
             "gated": self.verification is not None, "passed": self.passed}
        d.update(self.screen)
        return d


class Screen:
    """Cheap full-order measurements of many controllers on one plant (see module doc)."""

    def __init__(self, plant, targets: dict, dt=None):
        P = plant.full_order()
        self.P, self.targets, self.dt = P, targets, dt
        self.filt = _disturbance_filter(P.n_disturbances, 50.0, 1.0)
        clo = closed_loop(P, None)
        self.rms_open = _random_rms(clo, self.filt, 1.0)[0]
        nw = P.n_disturbances
        self.dist = list(clo.input_names[:nw])
        self.tips = [o for o in _TIP if o in clo.output_names]
        self.comp_open = _compliance(clo, self.dist, self.tips)
        A, B, C, D = P.abcd
        lam, V = np.linalg.eig(A)
        bu = np.linalg.solve(V, B[:, -1])
        cy = C[-1] @ V
        w_lo = max(1e-2, 0.1 * float(np.min(P.omega_full)))
        w_hi = 3.0 * float(np.max(P.omega_full))
        self.w = np.unique(np.concatenate([np.geomspace(w_lo, w_hi, 2500), P.omega_full]))
        self.g = (cy * bu / (1j * self.w[:, None] - lam)).sum(axis=1) + D[-1, -1]
        self.pre = None if P.pretension is None else float(P.pretension)

    def measure(self, K) -> dict:
        Ak, Bk, Ck, Dk = (np.asarray(K.A, float), np.asarray(K.B, float),
                          np.asarray(K.C, float), np.asarray(K.D, float))
        cl = closed_loop(self.P, (Ak, Bk, Ck, Dk))
        pole = float(np.max(np.linalg.eigvals(cl.A).real))
        kp = np.linalg.eigvals(Ak) if Ak.shape[0] else np.zeros(0)
        out = {"stable": pole < 0.0, "max_pole_real": pole,
               "controller_fastest_pole_rad_s": float(np.abs(kp).max()) if kp.size else 0.0,
               "controller_unstable_poles": int(np.sum(kp.real > 0))}
        inf = float("inf")
        if pole >= 0.0:
            out.update(rms_ratio=inf, force_rms_N=inf, slack_probability=1.0,
                       compliance_ratio=inf, modulus_margin=0.0)
            return out
        tip, f_rms = _random_rms(cl, self.filt, 1.0)
        out["rms_ratio"] = tip / self.rms_open
        out["force_rms_N"] = f_rms
        from scipy.special import erfc     # lazy: scipy.special costs 50 ms at import

        out["slack_probability"] = (float(0.5 * erfc(self.pre / (math.sqrt(2.0) * f_rms)))
                                    if self.pre is not None and f_rms > 0 else 0.0)
        out["compliance_ratio"] = _compliance(cl, self.dist, self.tips) / self.comp_open
        if Ak.shape[0]:
            lk, Vk = np.linalg.eig(Ak)
            bk = np.linalg.solve(Vk, Bk[:, 0])
            k = (Ck[0] @ Vk * bk / (1j * self.w[:, None] - lk)).sum(axis=1) + Dk[0, 0]
        else:
            k = np.full(self.w.size, Dk[0, 0])
        out["modulus_margin"] = float(np.min(np.abs(1.0 - k * self.g)))
        if self.dt is not None:
            rho = _sampled_radius(self.P, (Ak, Bk, Ck, Dk), self.dt, "zoh")
            out["sampled_spectral_radius"] = rho
        return out

    def passes(self, m: dict) -> bool:
        return meets(m, self.targets, self.pre, self.dt)


def meets(m: dict, T: dict, pre, dt) -> bool:
    """Screened numbers ``m`` against the targets ``T`` (None entries skipped)."""
    if not m.get("stable"):
        return False
    checks = [("modulus_margin_min", lambda t: m["modulus_margin"] >= t),
              ("rms_ratio_max", lambda t: m["rms_ratio"] < t),
              ("compliance_ratio_max", lambda t: m["compliance_ratio"] <= t),
              ("slack_probability_max", lambda t: pre is None or m["slack_probability"] <= t)]
    for key, ok in checks:
        if T.get(key) is not None and not ok(T[key]):
            return False
    if dt is not None:
        if not m["sampled_spectral_radius"] < 1.0:
            return False
        q = T.get("controller_pole_nyquist_max")
        if q is not None and m["controller_fastest_pole_rad_s"] > q * math.pi / dt:
            return False
    return True


def _compliance(cl, dist, tips) -> float:
    A, B, C, D = cl.subsystem(dist, tips)
    return float(np.linalg.norm(D - C @ np.linalg.solve(A, B), 2))


def design_models(plant, planes="auto") -> tuple:
    """``(planes, n0, n_max)``: the planes the cable and the disturbances act in, the smallest
    mode count keeping every mode with >= 5 % of a static channel, and the available count."""
    P = plant.full_order()
    phi = P._phi_full
    b_u = P.full.B[:, -1]
    c_y = P.full.Cq[-1]
    share = np.abs((c_y @ phi) * (phi.T @ b_u)) / P.omega_full**2
    share = share / max(share.sum(), 1e-300)
    nw = P.n_disturbances
    tips = [i for i, o in enumerate(P.output_names) if o in _TIP]
    perf = np.zeros_like(share)
    for i in tips:
        for j in range(nw):
            s = np.abs((P.full.Cq[i] @ phi) * (phi.T @ P.full.B[:, j])) / P.omega_full**2
            perf += s / max(s.sum(), 1e-300)
    perf = perf / max(perf.sum(), 1e-300)
    if planes == "auto":
        act = {p for p in np.unique(P.mode_planes) if share[P.mode_planes == p].sum() > 1e-6}
        planes = str(act.pop()) if len(act) == 1 else None
    sel = np.arange(P.omega_full.size) if planes is None else \
        np.flatnonzero(P.mode_planes == planes)
    order = sel[np.argsort(P.omega_full[sel])]
    key = np.flatnonzero((share[order] >= 0.05) | (perf[order] >= 0.05))
    n0 = max(2, int(key.max()) + 1 if key.size else 2)
    return planes, min(n0, order.size), order.size


def _weights(plant, n_modes, planes, lam, shape, bandwidth):
    W = derive_weights(plant, n_modes=n_modes, planes=planes, force_rms="pretension")
    kw = {"control_dc": W.control_dc * lam, "control_hf": W.control_hf * lam}
    if shape.get("rolloff"):
        kw["control_crossover"] = W.control_crossover * shape["rolloff"]
    if shape.get("noise"):
        kw["noise"] = W.noise * shape["noise"]
    if shape.get("static_penalty"):
        # a parallel low-pass on the command, 10x the control weight below the first mode / 5
        kw["static_penalty"] = shape["static_penalty"] * kw["control_dc"]
        kw["static_corner"] = float(np.min(plant.omega_full)) / 5.0
    if bandwidth is not None:
        # the control weight reaches its high-frequency level a decade below the limit
        kw["control_crossover"] = min(kw.get("control_crossover", W.control_crossover),
                                      bandwidth / 10.0)
    desc = ", ".join(f"{k} {v:.3g}" for k, v in shape.items())
    src = (f"automatic design: {n_modes} {planes or 'any-plane'} modes, control weight x "
           f"{lam:.3g}{', ' + desc if desc else ''}; base {W.source}")
    return replace(W, source=src, **kw)


def residualise(K, bandwidth: float) -> LTISystem:
    """Keep the controller's modes with ``|p| <= bandwidth`` [rad/s]; replace the faster ones
    by their static gain (singular perturbation of the block-diagonalised controller)."""
    A, B, C, D = (np.asarray(K.A, float), np.asarray(K.B, float), np.asarray(K.C, float),
                  np.asarray(K.D, float))
    n = A.shape[0]
    if n == 0:
        return LTISystem(A, B, C, D)
    T, Z, k = sla.schur(A, output="real", sort=lambda re, im: math.hypot(re, im) <= bandwidth)
    if k == n:
        return LTISystem(A, B, C, D)
    A11, A12, A22 = T[:k, :k], T[:k, k:], T[k:, k:]
    Bz, Cz = Z.T @ B, C @ Z
    # decouple: [I X; 0 I] with A11 X - X A22 = -A12
    X = sla.solve_sylvester(A11, -A22, -A12) if k else np.zeros((0, n - k))
    B1 = Bz[:k] - X @ Bz[k:]
    B2 = Bz[k:]
    C1 = Cz[:, :k]
    C2 = Cz[:, k:] + C1 @ X
    Df = D - C2 @ np.linalg.solve(A22, B2)
    return LTISystem(A11, B1, C1, Df)


def synthesise(plant, n_modes, planes, lam, shape, bandwidth, method):
    """``(problem, synthesis, controller)`` of one candidate (controller bandwidth-limited)."""
    from .. import hinf

    red = plant.reduced(planes=planes, n_modes=n_modes, static_correction=True)
    W = _weights(plant, n_modes, planes, lam, shape, bandwidth)
    prob = design_plant(red, W, plant=plant.full_order())
    res = hinf.hinfsyn(prob.generalized, 1, 1, method=method, gamma_tol=1e-3) \
        if method == "riccati" else hinf.hinfsyn(prob.generalized, 1, 1, method=method)
    K = res.controller
    if bandwidth is not None:
        K = residualise(K, bandwidth)
    return prob, res, K


def _candidate(screen, plant, stage, n, planes, lam, shape, bandwidth, method):
    try:
        prob, res, K = synthesise(plant, n, planes, lam, shape, bandwidth, method)
    except (CasbeamError, np.linalg.LinAlgError, ValueError) as exc:
        return Candidate(stage, n, True, planes, lam, dict(shape), float("nan"),
                         {"error": str(exc)[:200], "stable": False}, False)
    m = screen.measure(K)
    return Candidate(stage, n, True, planes, lam, dict(shape), float(res.gamma), m,
                     screen.passes(m), None, prob, res, K)


def bisect_level(screen, plant, stage, n, planes, shape, bandwidth, method, out: list):
    """The smallest ``lam`` on the log grid whose design meets the safety targets (all but the
    RMS requirement, which worsens as ``lam`` grows), or None if the largest misses them;
    appends every candidate to ``out``."""
    safe = {**screen.targets, "rms_ratio_max": None}

    def ok(c):
        return c.controller is not None and meets(c.screen, safe, screen.pre, screen.dt)

    lo, hi = _LAM_RANGE
    top = _candidate(screen, plant, stage, n, planes, 10.0**hi, shape, bandwidth, method)
    out.append(top)
    if not ok(top):
        return None
    best = top
    for _ in range(_LAM_STEPS):
        mid = 0.5 * (lo + hi)
        c = _candidate(screen, plant, stage, n, planes, 10.0**mid, shape, bandwidth, method)
        out.append(c)
        if ok(c):
            hi, best = mid, c
        else:
            lo = mid
    return best if best.passed_screen else None


def gate(plant, cand: Candidate, targets, dt, screen, bandwidth, method, out: list,
         verify):
    """Verify a screened winner with the gate; on failure try up to 3 larger levels."""
    c = cand
    for _ in range(4):
        v = verify(plant, c.controller, targets=targets, dt=dt, warn=False)
        c = replace(c, verification=v)
        _replace(out, c)
        if v.passed:
            return c
        c = _candidate(screen, plant, c.stage, c.n_modes, c.planes, c.lam * 10**0.25,
                       c.shape, bandwidth, method)
        out.append(c)
        if not c.passed_screen:
            break
    return None


def _replace(out, c):
    for i, o in enumerate(out):
        if o.controller is c.controller:
            out[i] = c
            return
    out.append(c)


def run(plant, *, targets, dt, bandwidth, method, planes, verify):
    """The search; returns ``(best or None, candidates, planes, models)``."""
    screen = Screen(plant, targets, dt)
    planes, n0, n_max = design_models(plant, planes)
    models = [n for n in (n0, n0 + 1, n0 + 2) if n <= n_max]
    cands: list = []
    winners = []
    for n in models:
        w = bisect_level(screen, plant, f"modes {n}", n, planes, {}, bandwidth, method, cands)
        if w is not None:
            winners.append(w)
    gated = []
    for w in sorted(winners, key=lambda c: c.screen["rms_ratio"]):
        g = gate(plant, w, targets, dt, screen, bandwidth, method, cands, verify)
        if g is not None:
            gated.append(g)
            break
    n_best = gated[0].n_modes if gated else (models[-1] if models else n0)
    shape_winners = []
    for name, shape in _SHAPES:
        w = bisect_level(screen, plant, name, n_best, planes, shape, bandwidth, method, cands)
        if w is not None:
            shape_winners.append(w)
    best_rms = min((g.verification.rms_ratio for g in gated), default=float("inf"))
    for w in sorted(shape_winners, key=lambda c: c.screen["rms_ratio"]):
        if w.screen["rms_ratio"] >= best_rms:
            break
        g = gate(plant, w, targets, dt, screen, bandwidth, method, cands, verify)
        if g is not None:
            gated.append(g)
            break
    best = min(gated, key=lambda c: c.verification.rms_ratio) if gated else None
    return best, cands, planes, models


def taut_pretension_for(plant, rms_target: float, *, lqg_controller, rms_open=None):
    """``(force_rms [N] the LQG needs for rms_target, best LQG RMS ratio)``: the trade-off of
    the optimal linear controller, bisected on its weight (None if unreachable)."""
    P = plant.full_order()
    filt = _disturbance_filter(P.n_disturbances, 50.0, 1.0)
    if rms_open is None:
        rms_open = _random_rms(closed_loop(P, None), filt, 1.0)[0]

    def at(log_rho):
        lq = lqg_controller(P, weight=10.0**log_rho)
        tip, force = _random_rms(closed_loop(P, lq.controller), filt, 1.0)
        return tip / rms_open, force

    lo, hi = -12.0, 4.0
    r_lo, f_lo = at(lo)
    if r_lo > rms_target:
        return None, r_lo
    r_hi, f_hi = at(hi)
    if r_hi <= rms_target:
        return f_hi, r_lo
    for _ in range(9):
        mid = 0.5 * (lo + hi)
        r, f = at(mid)
        if r <= rms_target:
            lo, f_lo = mid, f
        else:
            hi = mid
    return f_lo, r_lo


def default_targets(targets) -> dict:
    """The gate's targets with the design's RMS requirement (a 10 % reduction)."""
    T = dict(DESIGN_TARGETS)
    T["rms_ratio_max"] = 0.9
    if targets:
        T.update(targets)
    return T


TAUT = TAUT_SIGMAS
