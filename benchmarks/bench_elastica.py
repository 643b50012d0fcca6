"""Elastica solvers side by side: collocation (CasADi) vs shooting vs scipy solve_bvp.

All three solve the same first-order system at equal accuracy (tip error <= 1e-8 m
against a refined collocation reference).  Prints a table of median times and
ratios and writes ``benchmarks/results/bench_elastica.json``.

Run:  python benchmarks/bench_elastica.py [--quick]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from _common import median_time, plot, table, write_json  # noqa: E402

from casbeam import TaperedBeam, paper, solve_elastica, solve_elastica_sweep  # noqa: E402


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
        base._impl._dw = None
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
    path = write_json("bench_elastica", res)
    fig = plot("bench_elastica", {f"{r['case']}\n{r['method']}, {w}": r[f"{w}_s"] * 1e3
                                  for r in res["records"] for w in ("cold", "warm")},
               xlabel="", ylabel="time per solve [ms]", kind="bar",
               title="elastica solvers at equal accuracy (<= 1e-8 m)")
    print(f"wrote {fig}")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
