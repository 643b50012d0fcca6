"""The automatic search behind :func:`casbeam.control.robust.robust_controller` (private).

One controller of a fixed order for the plants at several cable tensions.  The steps:

1. *Design model*: the planes the cable acts in and the largest mode count ``n0`` that the
   single-tension search (:func:`casbeam.control._search.design_models`) picks at any of the
   design tensions, with static correction.  :func:`casbeam.hinf.hinfstruct` needs a
   strictly proper measurement (``D22 = 0``), so the static correction of the cable channel
   (a feedthrough ``u -> sensor``) is realised as a first-order lag at twice the first
   omitted mode (the static gain is kept; the truncated modes respond in phase up to about
   there anyway).
2. *Weights*: :func:`casbeam.derive_weights` of the plant at the **lowest** design tension with
   the force budget of its pretension (``P_min / 3``: the cable must stay taut at every
   tension, and one controller's force RMS barely changes with the tension, so the lowest
   pretension is the binding one), the control weight scaled by ``lam``; the same weights for
   every tension (``gamma`` is then one number over the range).
3. *Level*: ``lam`` bisected on a log scale (as the single-tension search) to the smallest
   value whose candidate meets the safety targets (everything but the RMS requirement) on
   the full-order plant at **every** design tension; the candidate of a level is the lowest
   tension's Riccati design reduced to the order (cheap, and close to the multi-model optimum
   when the level is right).
4. *Synthesis* at that level: the full-order Riccati design of every design tension, reduced
   to the order by balanced truncation, and any given starts, evaluated on every design plant;
   the best ones start :func:`casbeam.hinf.hinfstruct` (which adds its own random start, and
   its static-gain multistart at order 0).
5. The result is screened at every design tension; when a safety target is missed there the
   level is raised a quarter decade and the synthesis restarted from the last controller (at
   most three times), and a static-force penalty is tried when the compliance is the problem.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import replace

import numpy as np

from ..errors import AssumptionError, CasbeamError, InaccurateSolutionWarning, SynthesisError
from . import _search
from .weights import design_plant

__all__: list = []

#: hinfstruct's options in the automatic robust design (the caller's ``**options`` override)
STRUCT_DEFAULTS = {"riccati_starts": 0, "n_random": 1, "n_finish": 1, "max_iter": 100,
                   "ftol": 1e-4}
#: how many of the evaluated starts go to hinfstruct
N_STARTS = 2
#: level raises after a failed screen of the synthesised controller
N_RAISES = 3


def lag_static_correction(gen, a: float):
    """The generalized plant with its ``u -> y`` feedthrough ``D22`` realised as
    ``D22 a / (s + a)`` (one more state), so that ``D22 = 0``."""
    A, B, C, D = (np.array(x, dtype=float) for x in gen)
    d = float(D[-1, -1])
    if d == 0.0:
        return A, B, C, D
    n = A.shape[0]
    A2 = np.zeros((n + 1, n + 1))
    A2[:n, :n] = A
    A2[n, n] = -a
    B2 = np.vstack([B, np.zeros((1, B.shape[1]))])
    B2[n, -1] = a
    C2 = np.hstack([C, np.zeros((C.shape[0], 1))])
    C2[-1, n] = d
    D2 = D.copy()
    D2[-1, -1] = 0.0
    return A2, B2, C2, D2


class Range:
    """The full-order plants at the design tensions (sorted), their screens and design models.

    ``screen(K)`` measures a controller at every design tension with the single-tension
    search's :class:`casbeam.control._search.Screen` (analytic RMS, force, slack, compliance,
    modulus margin on a grid); ``safe_only`` skips the RMS requirement and stops at the first
    tension that misses a target (the lowest and highest tensions first).
    """

    def __init__(self, plants, targets, dt, *, n_modes=None, planes="auto",
                 static_correction=True):
        self.plants = list(plants)
        self.targets, self.dt = targets, dt
        self.screens = [_search.Screen(G, targets, dt) for G in self.plants]
        models = [_search.design_models(G, planes) for G in self.plants]
        self.planes = models[0][0]
        n_max = min(m[2] for m in models)
        self.n0 = min(max(m[1] for m in models), n_max)
        self.n = self.n0 if n_modes is None else int(n_modes)
        self.n_max = n_max
        self.static_correction = bool(static_correction)
        order = [0, len(self.plants) - 1] + list(range(1, len(self.plants) - 1))
        self._order = list(dict.fromkeys(order))

    @property
    def tensions(self):
        return [float(G.pretension) for G in self.plants]

    def lag(self, G, n) -> float:
        om = np.sort(G.omega_full if self.planes is None
                     else G.omega_full[G.mode_planes == self.planes])
        return 2.0 * float(om[n]) if n < om.size else 2.0 * float(om[-1])

    def gen(self, i: int, W, n=None):
        n = self.n if n is None else n
        G = self.plants[i]
        red = G.reduced(planes=self.planes, n_modes=n, static_correction=self.static_correction)
        gen = design_plant(red, W, plant=G).generalized
        return lag_static_correction(gen, self.lag(G, n))

    def gens(self, W, n=None) -> list:
        return [self.gen(i, W, n) for i in range(len(self.plants))]

    def screen(self, K, *, safe_only: bool):
        """``(ok, rows)``: every target met (RMS skipped when ``safe_only``), and the screened
        numbers per tension (only the tensions measured)."""
        T = {**self.targets, "rms_ratio_max": None} if safe_only else self.targets
        rows, ok = {}, True
        for i in self._order:
            s = self.screens[i]
            m = s.measure(K)
            rows[i] = m
            if not _search.meets(m, T, s.pre, self.dt):
                ok = False
                if safe_only:
                    break
        return ok, [rows[i] for i in sorted(rows)]


def riccati_start(P, order: int, bandwidth=None):
    """``(gamma, controller reduced to order)`` of the full-order Riccati design of ``P``
    (``(nan, None)`` where it fails)."""
    from ..hinf import balanced_truncation, hinfsyn_riccati

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", InaccurateSolutionWarning)
            r = hinfsyn_riccati(P, 1, 1, gamma_tol=1e-4)
    except (SynthesisError, AssumptionError, CasbeamError, ValueError, np.linalg.LinAlgError):
        return float("nan"), None
    K = r.controller
    if bandwidth is not None:
        K = _search.residualise(K, bandwidth)
    try:
        return float(r.gamma), balanced_truncation(K, order)
    except (ValueError, np.linalg.LinAlgError):
        return float(r.gamma), None


def worst_norm(gens, K) -> float:
    """Worst weighted closed-loop norm of ``K`` over ``gens`` (inf if it destabilises one)."""
    from ..hinf import hinfnorm
    from ..lti import is_stable, lft

    worst = 0.0
    for P in gens:
        cl = lft(P, K, 1, 1)
        if not is_stable(cl):
            return float("inf")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", InaccurateSolutionWarning)
            worst = max(worst, float(hinfnorm(cl, 1e-4, unstable="ignore")[0]))
    return worst


def level_search(rng: Range, *, order, shape, bandwidth, log: list, tick=None):
    """The smallest level ``lam`` (log grid of the single-tension search) whose candidate
    meets the safety targets at every design tension; None if even the largest misses.
    Appends ``(stage, lam, ok, worst screened numbers)`` rows to ``log``."""
    lo, hi = _search._LAM_RANGE

    def ok_at(lam):
        W = _search._weights(rng.plants[0], rng.n, rng.planes, lam, shape, bandwidth)
        _g, K = riccati_start(rng.gen(0, W), order, bandwidth)
        if K is None:
            log.append(row("level", lam, shape, False, []))
            return False
        ok, rows = rng.screen(K, safe_only=True)
        log.append(row("level", lam, shape, ok, rows))
        if tick is not None:
            tick()
        return ok

    if not ok_at(10.0**hi):
        return None
    best = hi
    for _ in range(_search._LAM_STEPS):
        mid = 0.5 * (lo + hi)
        if ok_at(10.0**mid):
            hi = best = mid
        else:
            lo = mid
    return 10.0**best


def row(stage, lam, shape, ok, rows) -> dict:
    """One line of the search record: the worst screened numbers over the tensions measured."""
    def worst(key, fn=max):
        vals = [r[key] for r in rows if key in r]
        return float(fn(vals)) if vals else float("nan")

    return {"stage": stage, "control_scale": float(lam), **{f"shape_{k}": v for k, v in
                                                            shape.items()},
            "ok": bool(ok), "tensions_screened": len(rows),
            "worst_rms_ratio": worst("rms_ratio"), "worst_force_rms_N": worst("force_rms_N"),
            "worst_slack_probability": worst("slack_probability"),
            "worst_compliance_ratio": worst("compliance_ratio"),
            "worst_modulus_margin": worst("modulus_margin", min),
            "all_stable": bool(rows) and all(r["stable"] for r in rows)}


def synthesise(rng: Range, W, *, order, starts=(), options=None, bandwidth=None, n=None):
    """``(synthesis, single_model_gammas, start_record, gens)`` of one multi-model design."""
    from ..hinf import hinfstruct
    from ..lti import as_lti

    gens = rng.gens(W, n)
    singles, cands = [], []
    for T, P in zip(rng.tensions, gens):
        g, K = riccati_start(P, order, bandwidth)
        singles.append(g)
        if K is not None:
            cands.append((f"riccati {T:.4g} N", K))
    for j, K in enumerate(starts):
        K = as_lti(K)
        if K.nstates == order:
            cands.append((f"given {j}", K))
    record = [(lab, worst_norm(gens, K)) for lab, K in cands]
    best = sorted(range(len(cands)), key=lambda j: record[j][1])[:N_STARTS]
    opt = dict(STRUCT_DEFAULTS)
    opt["static_starts"] = 12 if order == 0 else 0
    opt.update(options or {})
    user = list(opt.pop("starts", None) or ())
    picked = [cands[j][1] for j in best if np.isfinite(record[j][1])]
    syn = hinfstruct(gens, 1, 1, order, starts=picked + user, **opt)
    return syn, np.asarray(singles, dtype=float), tuple(record), gens, cands


def pick(rng: Range, controllers, safe_targets):
    """``(index, rows, safe)`` of the controller with the best screened RMS among those meeting
    the safety targets at every design tension (else the one with the best RMS)."""
    best = None
    for j, K in enumerate(controllers):
        ok, rows = rng.screen(K, safe_only=True)
        if ok:
            rows = rng.screen(K, safe_only=False)[1]
        rms = max(r["rms_ratio"] for r in rows)
        key = (not ok, rms if ok else np.inf, j)
        if best is None or key < best[0]:
            best = (key, j, rows, ok)
    return best[1], best[2], best[3]


def limit_reason(rng: Range, bad_idx, target: float) -> tuple:
    """``(lines, lqg rows)``: what the full-order LQG at each failing tension's own force
    budget (pretension / 3) reaches, i.e. whether any linear controller could."""
    from .lqg import lqg_yardstick
    from ..errors import DesignWarning

    out = []
    for i in bad_idx:
        G = rng.plants[i]
        P0 = float(G.pretension)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DesignWarning)
                y = lqg_yardstick(G, actuator_rms=P0 / _search.TAUT, rtol=1e-2)
            out.append((P0, float(y.rms_ratio)))
        except (CasbeamError, ValueError, np.linalg.LinAlgError):
            out.append((P0, float("nan")))
    return out


def check_grid(beam_plant, tensions, K, targets, dt):
    """Screened gate (``_search.Screen``) of ``K`` at each tension: a list of dicts."""
    rows = []
    for T in tensions:
        try:
            G = beam_plant(T)
        except CasbeamError as exc:
            rows.append({"tension": float(T), "stable": False, "error": str(exc)[:200]})
            continue
        s = _search.Screen(G, targets, dt)
        m = s.measure(K)
        m["tension"] = float(T)
        m["passed"] = bool(s.passes(m))
        rows.append(m)
    return rows


def grid_between(Ts, per_interval: int) -> np.ndarray:
    """``per_interval`` equally spaced tensions strictly inside each design interval."""
    Ts = np.unique(np.asarray(Ts, dtype=float))
    pts = [np.linspace(a, b, per_interval + 2)[1:-1] for a, b in zip(Ts[:-1], Ts[1:])]
    return np.concatenate(pts) if pts else np.zeros(0)


def fmt(x) -> str:
    return "nan" if x is None or not math.isfinite(x) else f"{x:.3g}"


def screen_failures(r: dict, T: dict, dt) -> list:
    """Sentences for the targets a screened row misses."""
    P = r.get("tension", float("nan"))
    if "error" in r:
        return [f"{P:.4g} N: no plant ({r['error']})"]
    if not r.get("stable"):
        return [f"{P:.4g} N: closed loop unstable (pole real part {r['max_pole_real']:.3g} 1/s)"]
    out = []
    checks = (("modulus_margin_min", "modulus_margin", "modulus margin", "<"),
              ("rms_ratio_max", "rms_ratio", "RMS ratio", ">="),
              ("compliance_ratio_max", "compliance_ratio", "compliance ratio", ">"),
              ("slack_probability_max", "slack_probability", "slack probability", ">"))
    for key, name, text, op in checks:
        t = T.get(key)
        if t is None:
            continue
        v = r[name]
        bad = v < t if op == "<" else v >= t if op == ">=" else v > t
        if bad:
            out.append(f"{P:.4g} N: {text} {v:.3g} {op} {t:.3g}")
    if dt is not None and "sampled_spectral_radius" in r and not r["sampled_spectral_radius"] < 1:
        out.append(f"{P:.4g} N: sampled loop unstable (spectral radius "
                   f"{r['sampled_spectral_radius']:.4g})")
    return out


def no_range_design(rng, log, T, res):
    """The DesignError of the automatic robust design, naming the tensions and the limit."""
    from ..errors import DesignError

    Ts = rng.tensions
    span = f"{min(Ts):.4g}-{max(Ts):.4g} N"
    budget = min(Ts) / _search.TAUT
    lines, limits = [], ()
    if res is None:
        last = [r for r in log if r.get("stage") == "level"]
        w = last[-1] if last else {}
        lines.append(
            f"even the largest control penalty misses a safety target on the full-order "
            f"plant (worst screened: modulus margin {fmt(w.get('worst_modulus_margin'))}"
            f", slack probability {fmt(w.get('worst_slack_probability'))}, compliance "
            f"ratio {fmt(w.get('worst_compliance_ratio'))}, all stable "
            f"{w.get('all_stable')}): the design models miss the loop's dynamics or the cable "
            "cannot act on the rod; try n_modes, fewer or closer tensions, or a schedule")
    else:
        rms_t = T.get("rms_ratio_max")
        bad_rms = [i for i, v in enumerate(res.per_tension)
                   if rms_t is not None and v.stable and not v.rms_ratio < rms_t]
        other = [f for f in res.failures if "RMS ratio" not in f]
        if bad_rms:
            limits = tuple(limit_reason(rng, bad_rms, rms_t))
            phys = [(P, r) for P, r in limits if not r < rms_t]
            reach = [(P, r) for P, r in limits if r < rms_t]
            worst = ", ".join(f"{res.per_tension[i].rms_ratio:.3g} at {Ts[i]:.4g} N"
                              for i in bad_rms)
            lines.append(f"the RMS ratio target {rms_t:.3g} is missed ({worst})")
            if phys:
                lines.append(
                    "the pretension is the limit: at " + ", ".join(
                        f"{P:.4g} N the optimal linear controller (full-order LQG) with the "
                        f"force budget that keeps the cable taut ({P / _search.TAUT:.3g} N RMS = "
                        f"P/3) reaches only RMS ratio {r:.3g}" for P, r in phys)
                    + "; no controller can do better there: raise the pretension, "
                    "shorten the range, or accept less (targets={'rms_ratio_max': 1.0})")
            if reach:
                lines.append(
                    "at " + ", ".join(f"{P:.4g} N (LQG reaches {r:.3g})" for P, r in reach)
                    + f" a dedicated controller could: one order-{res.order} controller with "
                    f"the lowest tension's force budget ({budget:.3g} N RMS) cannot cover "
                    f"{span}; split the range, use casbeam.tension_schedule, or raise the "
                    "order")
        if other:
            lines.append("other targets missed: " + " | ".join(other[:6])
                         + (" ..." if len(other) > 6 else ""))
    err = DesignError(f"robust_controller: no controller meets the targets over {span} "
                      f"(order {res.order if res is not None else '?'}, {rng.n} "
                      f"{rng.planes or 'any-plane'} modes, force budget {budget:.3g} N RMS): "
                      + "; ".join(lines))
    err.design = res
    err.candidates = tuple(log)
    err.limits = limits
    return err


def progress_bar(progress, total, desc):
    """A tqdm bar (disabled unless ``progress``; None: only when stderr is a terminal)."""
    import sys

    from tqdm.auto import tqdm

    if progress is None:
        progress = bool(getattr(sys.stderr, "isatty", lambda: False)())
    return tqdm(total=total, desc=desc, unit="step", disable=not progress, leave=False)


def with_controller(syn, K, gens):
    """The synthesis record with another controller (a reduced single-tension design that did
    better on the full-order screen) and its verified weighted norms."""
    from ..hinf import hinfnorm
    from ..lti import lft

    norms = np.array([hinfnorm(lft(P, K, 1, 1))[0] for P in gens])
    return replace(syn, controller=K, norms=norms, gamma=float(norms.max()))
