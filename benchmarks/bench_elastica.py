"""Elastica solvers side by side: collocation (CasADi) vs shooting vs scipy solve_bvp.

All three solve the same first-order system at equal accuracy (tip error <= 1e-8 m
against a refined collocation reference).  Prints a table of median times and
ratios and writes ``benchmarks/results/bench_elastica.json``.

Accuracy section (issue 10): the cost of the a posteriori error estimate, adaptive mesh and
stability check on the paper's configurations (warm and cold) next to the fixed mesh
(``adaptive=False, check_stability=False``), the one-parameter static derivative at 11
nodes, the warm solve and sweep next to their bare root-finder calls (issue 13), and a seeded random-rod campaign against the independent Chebyshev reference of
``tests/_elastica_reference.py`` (share within 1e-6 L, estimate / true error, solve times,
continuation steps).

Issue 20 sections: the seeded near-bifurcation campaign of ``tests/test_elastica_branches.py``
(its generator, more cases: each cold solve against the load followed from zero; counts of
right / flagged / wrong and CPU times) and a random-tube campaign (constant walls, linear and
tabulated bores) against independent references: the unit-load deflection and the mass by
adaptive quadrature of the textbook annulus sections, the first frequency by Rayleigh-Ritz.

Run:  python benchmarks/bench_elastica.py [--quick] [--only bifurcation,tubes]
      (``--only`` runs those sections and updates them in the existing JSON, keeping the rest)
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from _common import median_time, plot, table, write_json  # noqa: E402

from casbeam import TaperedBeam, paper, solve_elastica, solve_elastica_sweep  # noqa: E402

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[1] / "tests"))
from _elastica_reference import Rod, extreme_rods, random_rods  # noqa: E402


def cases():
    uni = TaperedBeam(1.0, 0.01, 0.01, 1e9, 1000.0)
    return {
        "config6": dict(beam=paper.TABLE1_BEAM, kw=dict(cable=paper.cable(6), tip_mass=paper.TIP_MASS)),
        "uniform_tip_load": dict(beam=uni, kw=dict(tip_force=(0.0, -5.0 * float(uni.EI(0))),
                                                    gravity=0.0)),
    }


# Baseline tolerances chosen as the loosest that still give tip errors <= 1e-8 m on both cases
# (measured: shooting rtol 1e-8 -> 3e-10 m; solve_bvp tol 1e-7 -> 2e-10 m), so that every
# method is timed at (at least) the same accuracy as collocation's defaults.
SETTINGS = {"collocation": {}, "shooting": {"rtol": 1e-8}, "solve_bvp": {"tol": 1e-7}}


def run(quick=False):
    repeat = 3 if quick else 7
    records = []
    for name, case in cases().items():
        beam, kw = case["beam"], case["kw"]
        ref = solve_elastica(beam, n_intervals=48, degree=7, **kw)
        sol = {m: solve_elastica(beam, method=m, **kw, **o) for m, o in SETTINGS.items()}
        for m, s in sol.items():
            o = SETTINGS[m]
            err = float(np.max(np.abs(s.tip - ref.tip)))
            cold = median_time(lambda m=m, o=o: solve_elastica(beam, method=m, **kw, **o),
                               repeat=repeat, min_time=0.02)
            warm = median_time(lambda m=m, s=s, o=o: solve_elastica(beam, method=m, initial=s,
                                                                    **kw, **o),
                               repeat=repeat, min_time=0.02)
            records.append(dict(case=name, method=m, tip_error_m=err, cold_s=cold, warm_s=warm,
                                n_unknowns=int(s.stats.get("n_unknowns", -1))))
    # tension sweep 0..5 N, 100 points (collocation with warm starts; shooting warm-started too)
    P = np.linspace(0, 5, 100)
    beam = paper.TABLE1_BEAM
    sweep_col = median_time(lambda: solve_elastica_sweep(beam, P, cable=paper.cable(1),
                                                         tip_mass=paper.TIP_MASS),
                            repeat=repeat, min_time=0.05)

    sweep_fast = median_time(lambda: solve_elastica_sweep(beam, P, cable=paper.cable(1),
                                                          tip_mass=paper.TIP_MASS,
                                                          check_branch=False),
                             repeat=repeat, min_time=0.05)

    def shooting_sweep():
        prev = None
        for p in P:
            prev = solve_elastica(beam, cable=paper.cable(1, p), tip_mass=paper.TIP_MASS,
                                  method="shooting", initial=prev, **SETTINGS["shooting"])
    sweep_sh = median_time(shooting_sweep, repeat=1, min_time=0.0)
    # one exact gradient (all parameters) vs central finite differences of tip(tension)
    kw = dict(cable=paper.cable(6), tip_mass=paper.TIP_MASS)
    base = solve_elastica(beam, **kw)

    def exact():
        base._cache.clear()
        base._impl._dw.clear()
        return base.sensitivity("tension").tip

    def fd():
        h = 1e-5
        a = solve_elastica(beam, cable=paper.cable(6, 5 + h), tip_mass=paper.TIP_MASS, initial=base)
        b = solve_elastica(beam, cable=paper.cable(6, 5 - h), tip_mass=paper.TIP_MASS, initial=base)
        return (a.tip - b.tip) / (2 * h)
    # root-finder plugins: speed (cold/warm, config 6) and robustness (direct Newton from the
    # linear solution, no continuation, on a grid of tensions 0.5..10 N and anchors)
    solvers = {}
    grid = [(P, a) for P in np.linspace(0.5, 10.0, 8) for a in ((0.04, -0.233), (0.3, -0.6))]
    for solver in ("newton", "fast_newton", "kinsol"):
        o = dict(solver=solver)
        s0 = solve_elastica(beam, **kw, **o)
        cold = median_time(lambda o=o: solve_elastica(beam, **kw, **o), repeat=repeat, min_time=0.02)
        warm = median_time(lambda o=o, s0=s0: solve_elastica(beam, initial=s0, **kw, **o),
                           repeat=repeat, min_time=0.02)
        ok = 0
        for P, a in grid:
            try:
                solve_elastica(beam, cable=paper.cable(1, P).replace(anchor=a),
                               tip_mass=paper.TIP_MASS, continuation="never", **o)
                ok += 1
            except Exception:  # noqa: BLE001 - counting failures is the point
                pass
        solvers[solver] = dict(cold_s=cold, warm_s=warm, direct_success=ok, cases=len(grid))
    t_exact = median_time(exact, repeat=repeat)
    t_fd = median_time(fd, repeat=repeat)
    grad_err = float(np.max(np.abs(exact() - fd())) / np.max(np.abs(exact())))
    return dict(records=records, solvers=solvers, sweep100_collocation_s=sweep_col,
                sweep100_collocation_nobranch_s=sweep_fast, sweep100_shooting_s=sweep_sh,
                gradient_exact_s=t_exact, gradient_fd_s=t_fd, gradient_rel_diff=grad_err)


def process_time(fn, repeat=9, n=50):
    """Smallest CPU time per call [s] over ``repeat`` batches (robust on a loaded machine)."""
    fn()
    best = np.inf
    for _ in range(repeat):
        t = time.process_time()
        for _ in range(n):
            fn()
        best = min(best, (time.process_time() - t) / n)
    return float(best)


def run_accuracy(quick=False):
    """Estimate/adaptivity cost on the paper's configs and the random-rod campaign."""
    beam = paper.TABLE1_BEAM
    fixed = dict(adaptive=False, check_stability=False)
    rows = []
    s_nodes = np.linspace(0.0, beam.length, 11)
    for cfg in (1, 2, 3, 6):
        kw = dict(cable=paper.cable(cfg), tip_mass=paper.TIP_MASS)
        sol = solve_elastica(beam, **kw)
        ref = solve_elastica(beam, n_intervals=48, degree=7, adaptive=False, **kw)

        def deriv(sol=sol, kw=kw):
            solve_elastica(beam, initial=sol, **kw).derivative_at("tension", s_nodes)
        n = 5 if quick else 50
        t = {name: process_time(fn, n=n) for name, fn in (
            ("cold_default", lambda kw=kw: solve_elastica(beam, **kw)),
            ("cold_fixed", lambda kw=kw: solve_elastica(beam, **kw, **fixed)),
            ("warm_default", lambda kw=kw, sol=sol: solve_elastica(beam, initial=sol, **kw)),
            ("warm_fixed", lambda kw=kw, sol=sol: solve_elastica(beam, initial=sol, **kw,
                                                                 **fixed)),
            ("warm_plus_derivative_at", deriv))}
        rows.append(dict(config=cfg, **t, tip_error_m=float(np.max(np.abs(sol.tip - ref.tip))),
                         estimate_m=sol.error_estimate.tip,
                         n_intervals=sol.stats["n_intervals"],
                         stability_margin=sol.stability_margin))
    sol = solve_elastica(beam, cable=paper.cable(6), tip_mass=paper.TIP_MASS)
    sol.derivative_at("tension", s_nodes)
    t_deriv_cached = process_time(lambda: sol.derivative_at("tension", s_nodes), n=200)
    P = np.linspace(0, 5, 100)
    t_sweep = process_time(lambda: solve_elastica_sweep(beam, P, cable=paper.cable(1),
                                                        tip_mass=paper.TIP_MASS), n=1,
                           repeat=3 if quick else 5)
    # random-rod campaign (the rods of tests/test_elastica_campaign.py, more of them)
    n_rods = 20 if quick else 120
    camp = []
    for r in random_rods(n_rods, 20261215) + extreme_rods():
        from casbeam import AccuracyWarning, Cable, CasbeamError
        import warnings
        rod = TaperedBeam(r["L"], r["d0"], r["d1"], r["E"], r["rho"])
        cable = Cable(*r["cable"]) if r["cable"] else None
        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                sol = solve_elastica(rod, cable=cable, tip_mass=r["m"], tip_force=r["f"],
                                     tip_moment=r["M"])
            except CasbeamError as err:
                sol = err
        dt = time.perf_counter() - t0
        ref = Rod(r["L"], r["d0"], r["d1"], r["E"], r["rho"], tip_mass=r["m"], tip_force=r["f"],
                  tip_moment=r["M"], anchor=r["cable"][0] if r["cable"] else None,
                  tension=r["cable"][1] if r["cable"] else 0.0)
        try:
            tip_ref, _, _, ref_steps = ref.solve()
        except RuntimeError:
            tip_ref, ref_steps = None, -1
        rec = dict(L=r["L"], time_s=dt, ref_steps=ref_steps,
                   flagged=any(issubclass(w.category, AccuracyWarning) for w in caught))
        if isinstance(sol, Exception):
            rec.update(failure=type(sol).__name__, ref_failed=tip_ref is None)
        else:
            rec.update(steps=sol.stats["continuation_steps"], n_intervals=sol.stats["n_intervals"],
                       estimate_m=sol.error_estimate.tip, tip_angle=sol.tip_angle,
                       stable=sol.stable)
            if tip_ref is not None:
                rec["true_error_m"] = float(np.hypot(*(sol.tip - tip_ref)))
        camp.append(rec)
    ok = [c for c in camp if "true_error_m" in c]
    within = [c for c in ok if c["true_error_m"] <= 1e-6 * c["L"]]
    ratios = [c["estimate_m"] / c["true_error_m"] for c in ok
              if c["true_error_m"] > 1e-12 * c["L"] and c["estimate_m"] > 1e-12 * c["L"]]
    times = [c["time_s"] for c in camp]
    steps = [c["steps"] for c in camp if "steps" in c]
    summary = dict(rods=len(camp), compared=len(ok), within_1e6L=len(within),
                   share_within_1e6L=len(within) / max(len(ok), 1),
                   flagged=sum(c["flagged"] for c in camp),
                   no_equilibrium=sum(c.get("failure") == "NoEquilibriumError" for c in camp),
                   other_failures=sum("failure" in c and c["failure"] != "NoEquilibriumError"
                                      for c in camp),
                   estimate_over_true_min=float(np.min(ratios)) if ratios else None,
                   estimate_over_true_max=float(np.max(ratios)) if ratios else None,
                   median_time_s=float(np.median(times)), max_time_s=float(np.max(times)),
                   median_steps=float(np.median(steps)), max_steps=int(np.max(steps)),
                   max_true_error_over_L=float(max(c["true_error_m"] / c["L"] for c in ok)))
    return dict(paper=rows, derivative_at_cached_s=t_deriv_cached, sweep100_s=t_sweep,
                campaign=summary, campaign_rods=camp)


def run_speedpath(quick=False):
    """Issue 13: the warm paper solve and the 100-point sweep next to their bare root-finder
    calls (the CasADi Newton alone, same mesh, same start), i.e. the floor of this
    formulation; the difference is the estimate, the stability check and the Python around."""
    import casadi as ca
    beam = paper.TABLE1_BEAM
    kw = dict(cable=paper.cable(2), tip_mass=paper.TIP_MASS)
    prev = solve_elastica(beam, **kw)
    kw2 = dict(cable=paper.cable(2, 1.01 * paper.cable(2).tension), tip_mass=paper.TIP_MASS)
    sol = solve_elastica(beam, initial=prev, **kw2)
    prob, p = sol._impl.prob, sol._impl.p
    n = 20 if quick else 300
    warm = process_time(lambda: solve_elastica(beam, initial=prev, **kw2), n=n)
    z0 = prev._impl.w[prob.z_idx]       # the root finder's (condensed) unknowns
    rf_buffer = process_time(lambda: prob._rf_num(z0, p), n=n)
    rf_dm = process_time(lambda: prob.rf(ca.DM(z0), ca.DM(p)), n=n)
    P = np.linspace(0, 5, 100)
    sw = solve_elastica_sweep(beam, P, cable=paper.cable(1), tip_mass=paper.TIP_MASS)
    path = [(s._impl.prob, s._impl.p) for s in sw.solutions]
    starts = [s._impl.w[s._impl.prob.z_idx] for s in [sw.solutions[0], *sw.solutions[:-1]]]

    def bare_sweep():
        for (pr, pp), w0 in zip(path[1:], starts[1:]):
            pr._rf_num(w0, pp)
    reps = 3 if quick else 7
    sweep = process_time(lambda: solve_elastica_sweep(beam, P, cable=paper.cable(1),
                                                      tip_mass=paper.TIP_MASS), n=1, repeat=reps)
    sweep_bare = process_time(bare_sweep, n=1, repeat=reps)
    return dict(warm_s=warm, warm_rootfinder_buffer_s=rf_buffer, warm_rootfinder_dm_s=rf_dm,
                warm_iterations=sol.stats["iterations"], sweep100_s=sweep,
                sweep100_rootfinder_s=sweep_bare)


def _caught(fn, *a, **kw):
    import warnings
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = fn(*a, **kw)
    return out, caught


def _flagged(caught) -> bool:
    """A branch warning: the symmetric-bifurcation warning (plain CasbeamWarning, naming the
    other branch) or an UnstableEquilibriumWarning."""
    from casbeam import CasbeamWarning, UnstableEquilibriumWarning
    return any(w.category is CasbeamWarning or issubclass(w.category, UnstableEquilibriumWarning)
               for w in caught)


def run_bifurcation(quick=False):
    """Near-bifurcation campaign (issue 20): cold solve vs the load followed from zero.

    The cases come from the generator of ``tests/test_elastica_branches.py`` (taper 0.3-1,
    imperfection +-1e-9..1e-2 L, a cable anchored behind the clamp at 1.2-3 times the
    buckling load or a dead axial load at 1.2-20 times).  The loading path's side: the
    linear response at a third of the critical load (the unique, stable equilibrium there)
    deflects to the imperfection's side, and the path keeps it.  right: the cold solve is
    stable and on that side; flagged: it is not, but a branch warning says so; wrong:
    silently not (a NoEquilibriumError counts as wrong).  For cables the cold tip is also
    compared with the end of ``solve_elastica_sweep`` over 81 tensions 0..P (1e-7 L): with
    imperfections below ~1e-6 L such a sweep's steps cross the bifurcation too coarsely to
    keep the side, and it may end on the mirror image or the unstable straight state
    (``sweep_differs``; the sweep parameterises cable tensions only, so dead loads have
    the side criterion alone: a plain warm-started chain of solves stalls on the unstable
    straight state of a tiny imperfection and is no reference).
    """
    from casbeam import Cable, CasbeamError
    from test_elastica_branches import _campaign, _critical, _loads

    n = 16 if quick else 48
    rows = []
    for k, (beam, kind, eps, factor, ax) in enumerate(_campaign(n, 20261223)):
        try:
            Pc = _critical(beam, kind, ax)
        except Exception as err:  # noqa: BLE001 - a crash of the reference is a finding
            # (seed 20261223, case 26: a continuation='never' solve of the perfect problem
            # raises a RuntimeError from the CasADi adjoint, a statics bug to report)
            rows.append(dict(case=k, kind=kind, verdict="reference_failed", error=repr(err)))
            continue
        P = factor * Pc
        t0 = time.process_time()
        try:
            sol, caught = _caught(solve_elastica, beam, **_loads(beam, kind, eps, P, ax))
        except CasbeamError as err:
            sol, caught = err, []
        t_cold = time.process_time() - t0
        pre, _ = _caught(solve_elastica, beam, **_loads(beam, kind, eps, Pc / 3, ax))
        side = float(np.sign(np.mean(pre.psi)))
        t0 = time.process_time()
        path = dist = None
        if kind == "cable":
            try:
                sw, _ = _caught(solve_elastica_sweep, beam, np.linspace(0.0, P, 81),
                                cable=Cable((ax, eps), P), gravity=0.0)
                path = sw.tip[-1]
            except CasbeamError:
                pass
        t_path = time.process_time() - t0
        if isinstance(sol, Exception):
            verdict = "wrong"
        else:
            if path is not None:
                dist = float(np.max(np.abs(sol.tip - path)))
            same = bool(sol.stable) and side == float(np.sign(np.mean(sol.psi)))
            verdict = "right" if same else ("flagged" if _flagged(caught) else "wrong")
        rows.append(dict(case=k, kind=kind, critical_load_n=Pc, taper=beam.d_tip / beam.d_root,
                         imperfection=eps,
                         load_over_critical=factor, verdict=verdict, distance_m=dist,
                         warned=_flagged(caught), cold_cpu_s=t_cold, path_cpu_s=t_path,
                         sweep_differs=dist is not None and dist > 1e-7 * beam.length,
                         branch=getattr(sol, "branch", repr(sol))))
    count = {v: sum(r["verdict"] == v for r in rows) for v in ("right", "flagged", "wrong",
                                                               "reference_failed")}
    count["sweep_differs"] = sum(bool(r.get("sweep_differs")) for r in rows)
    done = [r for r in rows if "cold_cpu_s" in r]
    summary = dict(cases=len(rows), **count,
                   median_cold_cpu_s=float(np.median([r["cold_cpu_s"] for r in done])),
                   max_cold_cpu_s=float(np.max([r["cold_cpu_s"] for r in done])),
                   median_path_cpu_s=float(np.median([r["path_cpu_s"] for r in done
                                                      if r["kind"] == "cable"])))
    return dict(summary=summary, cases=rows)


def _random_tube(rng):
    """A random tube: L 0.5-3 m, D_root 5-30 mm, taper 0.3-1, E 10-200 GPa, rho 1000-8000,
    and a bore: constant wall, linear inner taper or a 5-point tabulated bore."""
    L = rng.uniform(0.5, 3.0)
    d0 = rng.uniform(0.005, 0.03)
    d1 = d0 * rng.uniform(0.3, 1.0)
    E, rho = np.exp(rng.uniform(np.log(1e10), np.log(2e11))), rng.uniform(1000.0, 8000.0)
    kind = ("wall", "inner", "inner-table")[int(rng.integers(3))]
    if kind == "wall":
        beam = TaperedBeam(L, d0, d1, E, rho, wall=0.5 * d1 * rng.uniform(0.02, 0.9))
    elif kind == "inner":
        r0, r1 = rng.uniform(0.0, 0.95, 2)
        beam = TaperedBeam(L, d0, d1, E, rho, d_inner_root=r0 * d0, d_inner_tip=r1 * d1)
    else:
        s = np.linspace(0.0, L, 5)
        D = d0 + (d1 - d0) * s / L
        beam = TaperedBeam.from_profile(L, (s, D, D * rng.uniform(0.0, 0.95, 5)), E, rho)
    return beam, kind


def _tube_references(beam, f_guess):
    """(unit-load tip deflection per newton [m/N], mass [kg], f1 [Hz]) from the textbook
    annulus sections: adaptive quadrature (split at the profile's breakpoints), and the
    first root of the clamped-free Euler-Bernoulli frequency determinant, integrating
    ``w' = theta, theta' = M / EI, M' = V, V' = omega^2 rho A w`` from the clamp (DOP853,
    rtol 1e-12, restarted at every breakpoint) with brentq near ``f_guess`` [Hz].  (A
    textbook FE reference lost ~1e-7 to the eigensolver's rounding at fine meshes, and a
    global polynomial Ritz basis converged only to ~1e-4 on the kinked tabulated bores.)"""
    from scipy.integrate import quad, solve_ivp
    from scipy.optimize import brentq
    L = beam.length
    kind = beam._hollow
    if kind == "inner-table":
        s_t, D_t = beam._table
        Di_t = beam._inner_table[1]
        D = lambda s: np.interp(s, s_t, D_t)          # noqa: E731
        Di = lambda s: np.interp(s, s_t, Di_t)        # noqa: E731
    else:
        D = lambda s: beam.d_root + (beam.d_tip - beam.d_root) * s / L   # noqa: E731
        if kind == "wall":
            Di = lambda s: D(s) - 2 * beam.wall       # noqa: E731
        else:
            di0, di1 = beam.d_inner_root, beam.d_inner_tip
            Di = lambda s: di0 + (di1 - di0) * s / L  # noqa: E731
    EI = lambda s: beam.E * np.pi / 64 * (D(s) ** 4 - Di(s) ** 4)   # noqa: E731
    mA = lambda s: beam.rho * np.pi / 4 * (D(s) ** 2 - Di(s) ** 2)  # noqa: E731
    bp = beam.breakpoints
    opt = dict(epsabs=0.0, epsrel=1e-12, limit=200)
    defl = sum(quad(lambda s: (L - s) ** 2 / EI(s), a, b, **opt)[0] for a, b in zip(bp, bp[1:]))
    mass = sum(quad(mA, a, b, **opt)[0] for a, b in zip(bp, bp[1:]))

    # nondimensional (u = s / L, w / L, M L / EI_0, V L^2 / EI_0): every state is O(1), so
    # one absolute tolerance fits all
    EI0, m0 = EI(0.0), mA(0.0)

    def det(f):
        om2 = (2 * np.pi * f) ** 2 * m0 * L**4 / EI0
        rhs = lambda u, y: [y[1], y[2] * EI0 / EI(u * L), y[3],   # noqa: E731
                            om2 * mA(u * L) / m0 * y[0]]
        ends = []
        for y in ([0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]):
            for a, b in zip(bp / L, bp[1:] / L):
                y = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1]
            ends.append(y[2:])
        return ends[0][0] * ends[1][1] - ends[0][1] * ends[1][0]

    for width in (1e-3, 1e-2, 1e-1):
        lo, hi = f_guess * (1 - width), f_guess * (1 + width)
        if det(lo) * det(hi) < 0:
            return defl, mass, brentq(det, lo, hi, xtol=1e-14 * f_guess, rtol=1e-14)
    raise RuntimeError(f"no frequency root within 10 % of {f_guess} Hz")


def run_tubes(quick=False):
    """Random tubes against independent references (issue 20): worst errors and CPU time."""
    from casbeam import build_fe_model, modal_analysis
    rng = np.random.default_rng(20261223)
    rows = []
    for _ in range(12 if quick else 60):
        beam, kind = _random_tube(rng)
        st0 = solve_elastica(beam, gravity=0.0)
        t0 = time.process_time()
        mod = modal_analysis(build_fe_model(st0, n_elements=40), n_modes=2)
        t_modal = time.process_time() - t0
        f1 = float(np.asarray(mod.frequencies_hz)[0])
        defl, mass, f1_ref = _tube_references(beam, f1)
        P = 1e-5 * beam.length / defl           # tip deflection 1e-5 L: nonlinearity ~1e-10
        t0 = time.process_time()
        sol = solve_elastica(beam, tip_force=(0.0, -P), gravity=0.0)
        t_static = time.process_time() - t0
        est = modal_analysis(build_fe_model(st0, n_elements=40), n_modes=2,
                             error_estimate=True).frequency_error[0] / f1
        err = abs(-sol.tip[1] - P * defl)
        # relative to the 1e-5 L deflection; the solver's tolerance is on the position (in L)
        rows.append(dict(kind=kind, length=beam.length, deflection_rel_error=float(
            err / (P * defl)), deflection_error_over_L=float(err / beam.length),
            estimate_over_error=float(sol.error_estimate.tip / max(err, 1e-300)),
            mass_rel_error=float(abs(beam.mass / mass - 1)),
            f1_rel_error=float(abs(f1 / f1_ref - 1)),
            f1_error_estimate=float(abs(est)), static_cpu_s=t_static,
            modal_cpu_s=t_modal))
    summary = {"tubes": len(rows)}
    for kind in ("wall", "inner", "inner-table", None):
        sel = [r for r in rows if kind is None or r["kind"] == kind]
        if not sel:
            continue
        summary[kind or "all"] = dict(
            n=len(sel), worst_deflection_rel_error=max(r["deflection_rel_error"] for r in sel),
            worst_deflection_error_over_L=max(r["deflection_error_over_L"] for r in sel),
            worst_mass_rel_error=max(r["mass_rel_error"] for r in sel),
            worst_f1_rel_error=max(r["f1_rel_error"] for r in sel),
            f1_estimate_over_error=[float(min(q)), float(max(q))] if (q := [
                r["f1_error_estimate"] / r["f1_rel_error"] for r in sel
                if r["f1_rel_error"] > 1e-9]) else None,
            median_static_cpu_s=float(np.median([r["static_cpu_s"] for r in sel])),
            median_modal_cpu_s=float(np.median([r["modal_cpu_s"] for r in sel])))
    return dict(summary=summary, cases=rows)


def _print_issue20(res):
    b = res["bifurcation"]["summary"]
    print(f"\nnear-bifurcation campaign ({b['cases']} cases): cold solve on the path's side "
          f"{b['right']}, flagged {b['flagged']}, wrong {b['wrong']}, reference crashed "
          f"{b['reference_failed']} (81-point sweep from zero ends elsewhere: "
          f"{b['sweep_differs']}); cold CPU median {b['median_cold_cpu_s'] * 1e3:.1f} ms, max "
          f"{b['max_cold_cpu_s'] * 1e3:.0f} ms; cable sweep from zero median "
          f"{b['median_path_cpu_s'] * 1e3:.0f} ms")
    t = res["tubes"]["summary"]
    print(table([(k, v["n"], f"{v['worst_deflection_rel_error']:.1e}",
                  f"{v['worst_deflection_error_over_L']:.1e}",
                  f"{v['worst_mass_rel_error']:.1e}", f"{v['worst_f1_rel_error']:.1e}",
                  "-" if v["f1_estimate_over_error"] is None else
                  "{:.2f}-{:.2f}".format(*v["f1_estimate_over_error"]),
                  f"{v['median_static_cpu_s'] * 1e3:.1f}", f"{v['median_modal_cpu_s'] * 1e3:.1f}")
                 for k, v in t.items() if k != "tubes"],
                ["tubes", "n", "deflection err", "(in L)", "mass err", "f1 err (40 el.)",
                 "f1 est/err", "static [ms]", "modal [ms]"]))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", metavar="SECTIONS",
                    help="comma-separated sections among bifurcation,tubes: run those only and "
                         "update them in the existing JSON")
    args = ap.parse_args(argv)
    if args.only:
        import json

        from _common import RESULTS
        only = set(args.only.split(","))
        if not only <= {"bifurcation", "tubes"}:
            ap.error(f"--only takes bifurcation and/or tubes, got {args.only!r}")
        path = RESULTS / "bench_elastica.json"
        res = json.loads(path.read_text()) if path.exists() else {}
        res.pop("machine", None)
        for name, fn in (("bifurcation", run_bifurcation), ("tubes", run_tubes)):
            if name in only:
                res[name] = fn(args.quick)
        if {"bifurcation", "tubes"} <= set(res):
            _print_issue20(res)
        print(f"wrote {write_json('bench_elastica', res)}")
        return
    res = run(args.quick)
    rows = []
    for r in res["records"]:
        col = next(c for c in res["records"] if c["case"] == r["case"] and c["method"] == "collocation")
        rows.append((r["case"], r["method"], f"{r['tip_error_m']:.1e}", r["n_unknowns"],
                     f"{r['cold_s'] * 1e3:.2f}", f"{r['warm_s'] * 1e3:.3f}",
                     f"{r['cold_s'] / col['cold_s']:.0f}x", f"{r['warm_s'] / col['warm_s']:.0f}x"))
    print(table(rows, ["case", "method", "tip err [m]", "unknowns", "cold [ms]", "warm [ms]",
                       "cold/colloc", "warm/colloc"]))
    warm6 = next(r for r in res["records"] if r["case"] == "config6" and r["method"] == "collocation")
    print(f"\n100-point tension sweep 0..5 N: collocation {res['sweep100_collocation_s'] * 1e3:.1f} ms "
          f"({res['sweep100_collocation_nobranch_s'] * 1e3:.1f} ms without the branch check), "
          f"shooting {res['sweep100_shooting_s'] * 1e3:.0f} ms "
          f"({res['sweep100_shooting_s'] / res['sweep100_collocation_s']:.0f}x)")
    print(f"exact gradient (IFT, all 12 parameters) {res['gradient_exact_s'] * 1e3:.3f} ms = "
          f"{res['gradient_exact_s'] / warm6['cold_s']:.2f}x a cold solve, "
          f"{res['gradient_exact_s'] / warm6['warm_s']:.2f}x a warm solve; "
          f"central FD (1 parameter) {res['gradient_fd_s'] * 1e3:.3f} ms; "
          f"relative difference {res['gradient_rel_diff']:.1e}")
    print("\nroot finders (config 6; robustness = direct Newton without continuation):")
    print(table([(k, f"{v['cold_s'] * 1e3:.2f}", f"{v['warm_s'] * 1e3:.3f}",
                  f"{v['direct_success']}/{v['cases']}") for k, v in res["solvers"].items()],
                ["solver", "cold [ms]", "warm [ms]", "direct success"]))
    acc = run_accuracy(args.quick)
    res["accuracy"] = acc
    print("\naccuracy machinery on the paper's configurations (CPU ms, best of batches):")
    print(table([(r["config"], f"{r['cold_fixed'] * 1e3:.2f}", f"{r['cold_default'] * 1e3:.2f}",
                  f"{r['warm_fixed'] * 1e3:.3f}", f"{r['warm_default'] * 1e3:.3f}",
                  f"{r['warm_default'] / r['warm_fixed']:.2f}x",
                  f"{r['warm_plus_derivative_at'] * 1e3:.3f}", f"{r['tip_error_m']:.1e}",
                  f"{r['estimate_m']:.1e}", r["n_intervals"]) for r in acc["paper"]],
                ["config", "cold fixed", "cold default", "warm fixed", "warm default",
                 "warm cost", "warm+deriv", "tip err [m]", "estimate [m]", "N"]))
    print(f"derivative_at('tension', 11 nodes), cached factorisation: "
          f"{acc['derivative_at_cached_s'] * 1e6:.0f} us; 100-point sweep with stability "
          f"check: {acc['sweep100_s'] * 1e3:.1f} ms")
    spd = run_speedpath(args.quick)
    res["speedpath"] = spd
    print(f"\nwarm paper solve (config 2, +1 % tension, {spd['warm_iterations']} Newton "
          f"iteration(s)): {spd['warm_s'] * 1e3:.3f} ms; its bare root finder "
          f"{spd['warm_rootfinder_buffer_s'] * 1e3:.3f} ms (NumPy buffers), "
          f"{spd['warm_rootfinder_dm_s'] * 1e3:.3f} ms (DM in/out) -> "
          f"{spd['warm_s'] / spd['warm_rootfinder_dm_s']:.2f}x the DM root finder; "
          f"100-point sweep {spd['sweep100_s'] * 1e3:.1f} ms, its root-finder calls alone "
          f"{spd['sweep100_rootfinder_s'] * 1e3:.1f} ms")
    c = acc["campaign"]
    print(f"\nrandom-rod campaign ({c['rods']} rods, {c['compared']} compared with the Chebyshev "
          f"reference): {c['share_within_1e6L'] * 100:.1f} % within 1e-6 L (worst "
          f"{c['max_true_error_over_L']:.1e} L), {c['flagged']} flagged, "
          f"{c['no_equilibrium']} no-equilibrium answers, {c['other_failures']} other failures; "
          f"estimate/true in [{c['estimate_over_true_min']:.2f}, {c['estimate_over_true_max']:.2f}]; "
          f"solve time median {c['median_time_s'] * 1e3:.1f} ms, max {c['max_time_s'] * 1e3:.0f} ms "
          f"(first use of a mesh includes its CasADi build); continuation steps median "
          f"{c['median_steps']:.0f}, max {c['max_steps']}")
    pts = [r for r in acc["campaign_rods"] if "true_error_m" in r]
    plot("bench_elastica_campaign",
         {"true tip error / L": (np.arange(len(pts)), [max(r["true_error_m"] / r["L"], 1e-17)
                                                        for r in pts]),
          "estimate / L": (np.arange(len(pts)), [max(r["estimate_m"] / r["L"], 1e-17)
                                                 for r in pts])},
         xlabel="rod", ylabel="tip error / L", title="random rods: estimate vs reference")
    res["bifurcation"] = run_bifurcation(args.quick)
    res["tubes"] = run_tubes(args.quick)
    _print_issue20(res)
    path = write_json("bench_elastica", res)
    fig = plot("bench_elastica", {f"{r['case']}\n{r['method']}, {w}": r[f"{w}_s"] * 1e3
                                  for r in res["records"] for w in ("cold", "warm")},
               xlabel="", ylabel="time per solve [ms]", kind="bar",
               title="elastica solvers at equal accuracy (<= 1e-8 m)")
    print(f"wrote {fig}")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
