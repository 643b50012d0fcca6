"""Benchmark of casbeam.control on the paper's config-2 plant (full order, as stated).

Times: exact ZOH linear path vs Radau nonlinear path (same loop, same input), the
whole paper design case (design + impulse + random tests), and the robustness sweep.
Threads: notebook 3's cell (``paper_design_case(..., clipped=True)``, both methods) with the
whole process at one BLAS thread (the CLI) vs the process default (a fresh Jupyter kernel;
casbeam limits BLAS inside its calls), and a short case with casbeam's limit switched off
(``set_threads(None)``) to show what the limit prevents.  Quality: the 2 m carbon rod of
issue 12 designed with weights derived from its modes vs the paper rod's tuned weights.
Prints a table, writes benchmarks/results/bench_simulate.json and reports ratios (measured
within one run: absolute times depend on the machine's load).

Run:  python benchmarks/bench_simulate.py [--skip-threads-off]
"""

from __future__ import annotations

import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import casbeam
from casbeam.control import (
    design_controller,
    evaluate_design,
    impulse_disturbance,
    paper_design_case,
    random_disturbance,
    robustness_sweep,
    rod_plant,
    simulate_closed_loop,
)


def _best(fn, repeat=3):
    best = np.inf
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> dict:
    warnings.simplefilter("ignore")
    G = casbeam.paper_plant("as_stated", outputs=("tip_x", "tip_y"))
    # the as-stated plant's tuned weights (the former default), so times compare across runs
    W = casbeam.paper_weights("as_stated")
    _, syn = design_controller(G, weights=W, method="riccati")
    K = syn.controller
    rows = {}
    n_states = int(G.n_states + np.shape(K.A)[0])
    for dur, radau in ((0.2, True), (2.0, False)):
        t = np.arange(0, dur, 1e-3)
        rnd = random_disturbance(t[-1], 1e-3, directions=("x", "y"), seed=0)
        t_lin, lin = _best(lambda t=t, r=rnd: simulate_closed_loop(G, K, t=t, disturbance=r))
        t_ex, ex = _best(lambda t=t, r=rnd: simulate_closed_loop(
            G, K, t=t, disturbance=r, nonlinear=True, saturate=False), repeat=1)
        row = {"linear_s": t_lin, "exact_switching_s": t_ex,
               "ratio_exact_over_linear": t_ex / t_lin,
               "exact_max_rel_difference": float(np.max(np.abs(ex.tip - lin.tip))
                                                 / np.max(np.abs(lin.tip))),
               "n_states": n_states}
        if radau:
            t_ra, ra = _best(lambda t=t, r=rnd: simulate_closed_loop(
                G, K, t=t, disturbance=r, nonlinear=True, saturate=False, integrator="radau"),
                repeat=1)
            row.update(radau_s=t_ra, ratio_radau_over_exact=t_ra / t_ex,
                       radau_max_rel_difference=float(np.max(np.abs(ra.tip - lin.tip))
                                                      / np.max(np.abs(lin.tip))))
        rows[f"random_{dur:g}s"] = row
    # clipped cable (slack) and dead zone + lag, exact switching, 2 s
    t = np.arange(0, 2.0, 1e-3)
    rnd = random_disturbance(t[-1], 1e-3, directions=("x", "y"), seed=0)
    G2 = casbeam.paper_plant("as_stated", outputs=("tip_x", "tip_y"),
                             actuator=casbeam.Actuator(dead_zone=0.2, time_constant=0.005))
    _, syn2 = design_controller(G2, weights=W, method="riccati")
    t_sw, sw = _best(lambda: simulate_closed_loop(G2, syn2.controller, t=t, disturbance=rnd,
                                                  nonlinear=True, saturate=True), repeat=1)
    rows["deadzone_lag_slack_2s"] = {"exact_switching_s": t_sw,
                                     "n_switches": int(sw.stats["n_switches"]),
                                     "slack_fraction": sw.slack_fraction}
    t = np.arange(0, 8.0, 1e-3)
    rows["impulse_8s_linear_s"] = _best(
        lambda: simulate_closed_loop(G, K, t=t, disturbance=impulse_disturbance()))[0]
    for m in ("riccati", "lmi"):
        rows[f"paper_case_{m}_s"] = _best(lambda m=m: paper_design_case("as_stated", m),
                                          repeat=1)[0]
    rows["robustness_sweep_4configs_s"] = _best(
        lambda: robustness_sweep(K, variant="as_stated", configs=(1, 2, 3, 6)), repeat=1)[0]
    rows["threads"] = _threads_rows(skip_off="--skip-threads-off" in sys.argv)
    rows["carbon_rod"] = _carbon_rows()
    rows["env_OPENBLAS_NUM_THREADS"] = os.environ.get("OPENBLAS_NUM_THREADS", "unset")

    for k, v in rows.items():
        if isinstance(v, dict):
            print(k)
            for kk, vv in v.items():
                print(f"    {kk:32s} {vv:.4g}" if isinstance(vv, float) else f"    {kk:32s} {vv}")
        else:
            print(f"{k:36s} {v:.4g}" if isinstance(v, float) else f"{k:36s} {v}")
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _common import write_json

    write_json("bench_simulate", rows)
    plot_results(rows)
    return rows


def _threads_rows(skip_off: bool) -> dict:
    """Notebook 3, cell 5 at one BLAS thread for the whole process vs the process default."""
    from threadpoolctl import threadpool_info, threadpool_limits

    default = max(d["num_threads"] for d in threadpool_info() if d["user_api"] == "blas")

    def cell():
        for m in ("riccati", "lmi"):
            paper_design_case("as_reproduced", m, clipped=True)

    cell()  # warm-up: imports, CVXPY problem compilation caches
    t_cli = t_nb = np.inf
    for _ in range(2):  # alternate, so a load change hits both
        with threadpool_limits(1, user_api="blas"):
            t_cli = min(t_cli, _best(cell, repeat=1)[0])
        t_nb = min(t_nb, _best(cell, repeat=1)[0])
    out = {"default_blas_threads": int(default), "cell5_cli_1thread_s": t_cli,
           "cell5_default_threads_s": t_nb, "ratio_default_over_cli": t_nb / t_cli}
    if not skip_off:
        def short():
            return paper_design_case("as_reproduced", "riccati", t_impulse=1.0,
                                     random_duration=1.0)

        t_on = _best(short, repeat=1)[0]
        old = casbeam.set_threads(None)
        try:
            t_off = _best(short, repeat=1)[0]
        finally:
            casbeam.set_threads(old)
        out.update(short_case_limit_on_s=t_on, short_case_limit_off_s=t_off,
                   ratio_limit_off_over_on=t_off / t_on)
    return out


def _carbon_rows() -> dict:
    """Issue 12's 2 m carbon rod: RMS ratio with derived weights vs the paper's tuned set."""
    rod = casbeam.TaperedBeam(length=2.0, d_root=0.012, d_tip=0.004, E=120e9, rho=1600.0)
    G = rod_plant(rod, casbeam.Cable(anchor=(0.08, -0.48), tension=5.0), tip_mass=0.02)
    out = {}
    for lab, W in (("derived", None), ("paper_tuned", casbeam.paper_weights()),
                   ("paper_as_stated_defaults", casbeam.DesignWeights())):
        t0 = time.perf_counter()
        ev = evaluate_design(G, design_controller(G, weights=W))
        out[f"{lab}_rms_ratio"] = float(ev.rms_ratio)
        out[f"{lab}_settling_closed_s"] = float(ev.settling_time_closed_s)
        out[f"{lab}_design_and_tests_s"] = time.perf_counter() - t0
    out["settling_open_s"] = float(ev.settling_time_open_s)
    return out


def plot_results(rows):
    """Linear vs exact switching vs Radau time for 0.2 s of the loop -> results/bench_simulate.png."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _common import plot

    r = rows["random_0.2s"]
    bars = {"linear (ZOH)": r["linear_s"], "exact switching": r["exact_switching_s"]}
    if "radau_s" in r:
        bars["Radau + events"] = r["radau_s"]
    return plot("bench_simulate", bars, xlabel="", ylabel="time [s]", kind="bar",
                title=f"0.2 s of the {r['n_states']}-state closed loop")


if __name__ == "__main__":
    main()
