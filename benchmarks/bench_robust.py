"""One controller for every tension vs a schedule of designs, on the paper's rod (as reproduced).

Measures, in one run (ratios are meaningful, absolute times depend on the machine's load):

* the multi-model fixed-order design (``robust_controller``, order 4, six tensions
  0.98-5 N) against a schedule of single Riccati designs (``tension_schedule``): wall time
  and the worst weighted norm / full-order metrics of each;
* the robust controller on a 20-point grid and at 50 seeded random tensions in 0.98-5 N
  (full order), with the slack-clipped cable, and the pretension that keeps the cable taut;
* the config-2 single design on the same grid (how much of the range it holds);
* trade-off curves: range covered vs worst weighted norm and metrics (order 4), and
  controller order vs the same (full range);
* what only the LMI adds: pole placement, mixed H2/H-infinity and the multi-model
  state-feedback bound (common Lyapunov) next to the output-feedback worst case.

Writes benchmarks/results/bench_robust.json and bench_robust.png.

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_robust.py [--quick]
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import RESULTS, write_json  # noqa: E402

import casbeam  # noqa: E402
from casbeam import paper  # noqa: E402
from casbeam.control.robust import (  # noqa: E402
    check_tensions,
    robust_controller,
    robust_min_pretension,
)
from casbeam.errors import CasbeamError, InaccurateSolutionWarning  # noqa: E402
from casbeam.lti import lft  # noqa: E402

QUICK = "--quick" in sys.argv
FE = {"tip_mass": paper.REPRODUCED_TIP_MASS, "cable_ground": paper.REPRODUCED_CABLE_GROUND}
ROD = dict(tip_mass=paper.TIP_MASS, fe_options=FE)
BEAM, CABLE = paper.TABLE1_BEAM, paper.cable(2)
W = casbeam.paper_weights()
LO, HI = 0.98, 5.0
DESIGN_T = np.linspace(LO, HI, 4 if QUICK else 6)
T_IMP, T_RND = 8.0, 6.0        # [s]; the open loop settles in 3.8-5.5 s


def _metrics(ms):
    return [m.as_dict() for m in ms]


def _worst(ms, key):
    vals = [getattr(m, key) for m in ms]
    return float(max(vals))


def robust_vs_schedule():
    t0 = time.perf_counter()
    # simulate=True: rob.metrics holds the simulated impulse/random tests (TensionMetrics);
    # rob.per_tension is the verification gate (ControllerVerification) at each tension
    rob = robust_controller(BEAM, CABLE, DESIGN_T, order=4, weights=W, clipped=True,
                            simulate=True, t_impulse=T_IMP, random_duration=T_RND,
                            progress=False, **ROD)
    t_rob = time.perf_counter() - t0
    t0 = time.perf_counter()
    sch = casbeam.tension_schedule(DESIGN_T, weights=W, random_duration=T_RND)
    t_sch = time.perf_counter() - t0
    # synthesis only: the schedule's Riccati designs on their own design plants
    t0 = time.perf_counter()
    sch_gammas = [casbeam.design_controller(casbeam.paper_plant(tension=float(T)), weights=W)[1]
                  .gamma for T in DESIGN_T]
    t_sch_syn = time.perf_counter() - t0
    return rob, sch, {
        "design_tensions_N": DESIGN_T.tolist(),
        "robust": {"wall_time_s": t_rob, "design_time_s": rob.design_time_s,
                   "synthesis_time_s": rob.synthesis.solve_time, "gamma": rob.gamma,
                   "weighted_norms": rob.weighted_norms.tolist(),
                   "single_model_gammas_4modes": rob.single_model_gammas.tolist(),
                   "starts": list(rob.synthesis.start_labels),
                   "start_gammas": rob.synthesis.start_gammas.tolist(),
                   "final_gammas": rob.synthesis.final_gammas.tolist(),
                   "iterations": rob.synthesis.iterations,
                   "function_evaluations": rob.synthesis.function_evaluations,
                   "per_tension": _metrics(rob.metrics),
                   "verification": [v.as_dict() for v in rob.per_tension],
                   "passed": rob.passed, "failures": list(rob.failures),
                   "trade_off": rob.trade_off, "meets_targets": rob.meets_targets,
                   "controller": rob.as_dict()["controller"]},
        "schedule": {"wall_time_s": t_sch, "synthesis_plus_build_time_s": t_sch_syn,
                     "gammas_2modes": [float(g) for g in sch_gammas],
                     "worst_gamma": float(max(sch_gammas)),
                     "per_tension": [m.as_dict() for m in sch.metrics]},
        "time_ratio_robust_over_schedule": t_rob / t_sch,
    }


def grid_checks(rob, sch):
    grid = np.linspace(LO, HI, 20)
    out = {"grid_N": grid.tolist()}
    ms = check_tensions(rob.controller, BEAM, CABLE, grid, full=True, t_impulse=T_IMP,
                        random_duration=T_RND, **ROD)
    out["robust_grid"] = _metrics(ms)
    out["robust_grid_all_stable"] = all(m.stable for m in ms)
    out["robust_grid_worst_settling_s"] = _worst(ms, "settling_time_closed_s")
    out["robust_grid_worst_rms_ratio"] = _worst(ms, "rms_ratio")
    rng = np.random.default_rng(20261215)
    rt = np.sort(rng.uniform(LO, HI, 10 if QUICK else 50))
    mr = check_tensions(rob.controller, BEAM, CABLE, rt, full=True, t_impulse=T_IMP,
                        random_duration=T_RND, **ROD)
    out["random_tensions_N"] = rt.tolist()
    out["robust_random_all_stable"] = all(m.stable for m in mr)
    out["robust_random_max_pole_real"] = _worst(mr, "max_pole_real")
    out["robust_random_worst_settling_s"] = _worst(mr, "settling_time_closed_s")
    out["robust_random_worst_rms_ratio"] = _worst(mr, "rms_ratio")
    # the schedule on the grid: nearest design (switching on the measured tension)
    msch = [check_tensions(sch.nearest(T), BEAM, CABLE, [T], full=True, t_impulse=T_IMP,
                           random_duration=T_RND, **ROD)[0] for T in grid]
    out["schedule_grid"] = _metrics(msch)
    out["schedule_grid_all_stable"] = all(m.stable for m in msch)
    # one design made at config 2 on the grid
    K2 = casbeam.design_controller(casbeam.paper_plant(), weights=W)[1].controller
    m2 = check_tensions(K2, BEAM, CABLE, grid, **ROD)
    out["config2_grid_stable"] = [bool(m.stable) for m in m2]
    out["config2_range_held_N"] = [float(g) for g, m in zip(grid, m2) if m.stable]
    return out


def pretension(rob):
    t0 = time.perf_counter()
    pr = robust_min_pretension(rob.controller, BEAM, CABLE, start=HI, rtol=0.02,
                               random_duration=T_RND, **ROD)
    return {"min_pretension_taut_N": pr.tension_N, "rms_ratio_there": pr.rms_ratio,
            "converged": pr.converged, "history": [list(h) for h in pr.history],
            "time_s": time.perf_counter() - t0,
            "clipped_rms_ratio_at_design_tensions":
                [m.rms_ratio_clipped for m in rob.metrics],
            "slack_fraction_at_design_tensions":
                [m.slack_fraction_clipped for m in rob.metrics]}


def _pad(K, k):
    """The same transfer function with ``k`` states: a decoupled fast stable state added."""
    A, B, C, D = K.matrices()
    while A.shape[0] < k:
        n = A.shape[0]
        fast = -10.0 * max(1.0, np.abs(np.linalg.eigvals(A)).max() if n else 1.0)
        A = np.block([[A, np.zeros((n, 1))], [np.zeros((1, n)), np.array([[fast]])]])
        B = np.vstack([B, np.zeros((1, B.shape[1]))])
        C = np.hstack([C, np.zeros((C.shape[0], 1))])
    return casbeam.LTISystem(A, B, C, D)


def _row(r, **extra):
    """Worst numbers of a robust design: the gate's analytic RMS ratio (per_tension are
    verifications) and, when simulated, the settling time (metrics)."""
    return {**extra, "gamma": r.gamma,
            "worst_settling_s": (_worst(r.metrics, "settling_time_closed_s") if r.metrics
                                 else float("nan")),
            "worst_rms_ratio": _worst(r.per_tension, "rms_ratio"),
            "worst_modulus_margin": float(min(v.modulus_margin for v in r.per_tension)),
            "all_stable": r.all_stable, "passed": r.passed, "design_time_s": r.design_time_s}


def tradeoffs(rob):
    """Range covered and order vs performance.  Warm starts make each curve consistent: a
    controller for a wider range is a start for a narrower one (so its gamma cannot be
    worse), and an order-k controller padded with a decoupled state starts order k + 1."""
    kw = dict(weights=W, t_impulse=T_IMP, random_duration=T_RND, **ROD)
    ranges = [_row(rob, range_N=[LO, HI], n_tensions=len(DESIGN_T))]
    K = rob.controller
    for hi in ((3.0, 2.0) if QUICK else (4.0, 3.0, 2.0, LO)):
        Ts = np.linspace(LO, hi, 1 if hi == LO else 4)
        try:
            r = robust_controller(BEAM, CABLE, Ts, order=4, starts=[K], progress=False, **kw)
            ranges.append(_row(r, range_N=[LO, hi], n_tensions=len(Ts)))
            K = r.controller
        except CasbeamError as exc:
            ranges.append({"range_N": [LO, hi], "error": str(exc)})
    ranges.sort(key=lambda x: x["range_N"][1])
    orders = [_row(rob, order=4)]
    prev = None
    for k in ((2,) if QUICK else (1, 2, 3, 6)):
        st = [_pad(prev, k)] if prev is not None and prev.nstates < k else []
        if k == 6:
            st = [_pad(rob.controller, 6)]
        try:
            r = robust_controller(BEAM, CABLE, DESIGN_T, order=k, starts=st, progress=False,
                                  **kw)
            orders.append(_row(r, order=k))
            prev = r.controller
        except CasbeamError as exc:
            orders.append({"order": k, "error": str(exc)})
    orders.sort(key=lambda x: x["order"])
    return {"range": ranges, "order": orders}


def lmi_additions(rob):
    from casbeam.hinf import h2hinfsyn, hinfsyn_regional
    from casbeam.hinf.lmi_regions import multimodel_state_feedback

    G = casbeam.paper_plant(tension=LO)
    prob = casbeam.design_plant(G.reduced(planes="in-plane", n_modes=2), W, plant=G)
    P = casbeam.LTISystem(*prob.generalized)
    ric = casbeam.hinfsyn(P, 1, 1)
    p_ric = np.linalg.eigvals(lft(P, ric.controller).A)
    zeta_ric = float(np.min(-p_ric.real / np.abs(p_ric)))
    out = {"plant": "config 2 (0.98 N), 2 in-plane modes + weights",
           "riccati": {"gamma": ric.gamma, "min_damping": zeta_ric,
                       "max_real": float(p_ric.real.max())}}
    m = casbeam.response_metrics(G, ric.controller, t_impulse=T_IMP, random_duration=T_RND)
    out["riccati"].update(settling_s=m.settling_time_closed_s, rms_ratio=m.rms_ratio)
    regs = []
    for zeta in (0.1, 0.2, 0.3):
        t0 = time.perf_counter()
        try:
            r = hinfsyn_regional(P, 1, 1, zeta_min=zeta, alpha=5.0)
            mm = casbeam.response_metrics(G, r.controller, t_impulse=T_IMP,
                                          random_duration=T_RND)
            regs.append({"zeta_min": zeta, "alpha": 5.0, "gamma_bound": r.gamma_bound,
                         "hinf_norm": r.hinf_norm, "min_damping": r.min_damping,
                         "max_real": r.max_real, "settling_s": mm.settling_time_closed_s,
                         "rms_ratio": mm.rms_ratio, "stable_full_order": mm.stable,
                         "time_s": time.perf_counter() - t0})
        except CasbeamError as exc:
            regs.append({"zeta_min": zeta, "error": str(exc)})
    out["regional"] = regs
    nd = 2                                   # disturbance inputs d_x, d_y; outputs z_tip_x, y
    mixed = []
    for f in (1.1, 1.5, 3.0):
        try:
            r = h2hinfsyn(P, 1, 1, h2_outputs=[0, 1], h2_inputs=list(range(nd)),
                          gamma=f * ric.gamma)
            mm = casbeam.response_metrics(G, r.controller, t_impulse=T_IMP,
                                          random_duration=T_RND)
            mixed.append({"gamma": f * ric.gamma, "h2_bound": r.h2_bound, "h2_norm": r.h2_norm,
                          "hinf_norm": r.hinf_norm, "rms_ratio": mm.rms_ratio,
                          "settling_s": mm.settling_time_closed_s,
                          "stable_full_order": mm.stable})
        except CasbeamError as exc:
            mixed.append({"gamma": f * ric.gamma, "error": str(exc)})
    cl = lft(P, ric.controller)
    out["riccati"]["h2_weighted_tip"] = casbeam.lti.h2norm(
        casbeam.LTISystem(cl.A, cl.B[:, :nd], cl.C[:2], cl.D[:2, :nd]))
    out["mixed"] = mixed
    # multi-model state feedback (common Lyapunov) on the robust design's plants.  The modal
    # states of each plant have arbitrary signs (eigenvectors), so a common gain needs common
    # coordinates: each mode's sign is fixed by a positive sensor coefficient
    gens = []
    for T in DESIGN_T:
        red = casbeam.paper_plant(tension=float(T)).reduced(planes="in-plane", n_modes=rob.n_modes)
        Pg = casbeam.LTISystem(*casbeam.design_plant(red, W).generalized)
        s = np.ones(Pg.nstates)
        nm = rob.n_modes
        for i in range(nm):            # plant states first: [eta_1..nm, eta_dot_1..nm]
            if red.C[-1, i] < 0:
                s[i] = s[i + nm] = -1.0
        S = np.diag(s)
        gens.append(casbeam.LTISystem(S @ Pg.A @ S, S @ Pg.B, Pg.C @ S, Pg.D))
    sfs = []
    for k in (1, 2, 3, len(gens)):
        t0 = time.perf_counter()
        try:
            sf = multimodel_state_feedback(gens[:k], 1, nmeas=1)
            sfs.append({"tensions_N": DESIGN_T[:k].tolist(), "gamma_bound": sf.gamma_bound,
                        "worst_norm": sf.hinf_norm, "time_s": time.perf_counter() - t0})
        except CasbeamError as exc:
            sfs.append({"tensions_N": DESIGN_T[:k].tolist(), "error": str(exc)})
    out["multimodel_state_feedback"] = sfs
    out["robust_output_feedback_gamma"] = rob.gamma
    out["single_model_output_feedback_lower_bound"] = float(rob.single_model_gammas.max())
    return out


def _plot(res):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, 3, figsize=(13, 3.8))
    g = res["grid"]
    T = g["grid_N"]
    axs[0].plot(T, [m["rms_ratio"] for m in g["robust_grid"]], "o-", label="robust (one K)")
    axs[0].plot(T, [m["rms_ratio"] if m["stable"] else np.nan for m in g["schedule_grid"]],
                "s--", label="schedule (nearest K)")
    axs[0].axhline(0.35, color="k", lw=0.8, ls=":")
    axs[0].set(xlabel="cable tension [N]", ylabel="RMS ratio closed/open",
               title="full-order plant, 20-point grid")
    axs[0].legend()
    axs[1].plot(T, [m["settling_time_closed_s"] for m in g["robust_grid"]], "o-", label="closed")
    axs[1].plot(T, [m["settling_time_open_s"] for m in g["robust_grid"]], "^-", label="open")
    axs[1].axhline(1.0, color="k", lw=0.8, ls=":")
    axs[1].set(xlabel="cable tension [N]", ylabel="2 % settling [s]", yscale="log")
    axs[1].legend()
    tr = [x for x in res["tradeoff"]["range"] if "gamma" in x]
    axs[2].plot([x["range_N"][1] for x in tr], [x["gamma"] for x in tr], "o-",
                label="worst weighted norm")
    axs[2].plot([x["range_N"][1] for x in tr], [10 * x["worst_rms_ratio"] for x in tr], "s-",
                label="10 x worst RMS ratio")
    axs[2].set(xlabel="upper end of the tension range [N] (from 0.98 N)", title="trade-off")
    axs[2].legend()
    for ax in axs:
        ax.grid(alpha=0.3)
    RESULTS.mkdir(exist_ok=True)
    fig.savefig(RESULTS / "bench_robust.png", dpi=110, bbox_inches="tight")
    plt.close(fig)


def main():
    warnings.simplefilter("ignore", InaccurateSolutionWarning)
    t0 = time.perf_counter()
    rob, sch, res_rs = robust_vs_schedule()
    print(f"robust: gamma {rob.gamma:.4g}, {res_rs['robust']['wall_time_s']:.1f} s; schedule "
          f"{res_rs['schedule']['wall_time_s']:.1f} s (worst gamma "
          f"{res_rs['schedule']['worst_gamma']:.4g})", flush=True)
    for m in rob.metrics:
        print("  ", m, flush=True)
    print("   gate:", "passed" if rob.passed else f"failed: {rob.failures}", flush=True)
    res = {"quick": QUICK, "robust_vs_schedule": res_rs}
    write_json("bench_robust", res)          # incremental: a later failure keeps these
    res["grid"] = grid_checks(rob, sch)
    print("grid/random stable:", res["grid"]["robust_grid_all_stable"],
          res["grid"]["robust_random_all_stable"], flush=True)
    res["pretension"] = pretension(rob)
    print("min taut pretension:", res["pretension"]["min_pretension_taut_N"], flush=True)
    write_json("bench_robust", res)
    res["lmi"] = lmi_additions(rob)
    print("lmi:", {k: v for k, v in res["lmi"].items() if k != "plant"}, flush=True)
    write_json("bench_robust", res)
    res["tradeoff"] = tradeoffs(rob)
    print("tradeoff:", res["tradeoff"], flush=True)
    res["total_time_s"] = time.perf_counter() - t0
    path = write_json("bench_robust", res)
    _plot(res)
    print("wrote", path)


if __name__ == "__main__":
    main()
