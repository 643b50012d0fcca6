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

Run:  python benchmarks/bench_elastica.py [--quick]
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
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
    path = write_json("bench_elastica", res)
    fig = plot("bench_elastica", {f"{r['case']}\n{r['method']}, {w}": r[f"{w}_s"] * 1e3
                                  for r in res["records"] for w in ("cold", "warm")},
               xlabel="", ylabel="time per solve [ms]", kind="bar",
               title="elastica solvers at equal accuracy (<= 1e-8 m)")
    print(f"wrote {fig}")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
