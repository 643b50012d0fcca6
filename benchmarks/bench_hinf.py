"""Benchmark: H-infinity synthesis on flexible-structure plants (lightly damped modal chains).

Methods: our Riccati (two-Riccati + bisection), our LMI with Clarabel called directly on the
assembled cone program (``lmi-clarabel``: casbeam.hinf._sdp, with the decoupled-bound
certificate), the same LMI path through CVXPY (``lmi-cvxpy``: the previous pipeline, coupled
SDP on every plant), the LMI with SCS, and python-control's ``hinfsyn`` (SLICOT SB10AD).  For every design the closed-loop H-infinity norm
is recomputed independently (``casbeam.hinfnorm`` on ``F_l(P, K)``), so a method's own gamma is
never trusted.  Prints a table with CPU-s ratios to the Riccati design (the floor) and of direct to CVXPY,
and writes ``benchmarks/results/bench_hinf.json``.

Usage::

    python benchmarks/bench_hinf.py            # orders 10, 20, 30, 40
    python benchmarks/bench_hinf.py --quick    # orders 4, 8 (used by the benchmark notebook)

From a notebook: ``from bench_hinf import run; records = run((4, 8), METHODS, seed=0)``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
import warnings
from pathlib import Path

import numpy as np

from casbeam.hinf import disturbance_rejection_plant, hinfnorm, hinfsyn, makeweight
from casbeam.lti import LTISystem, is_stable, lft

METHODS = ("riccati", "lmi-clarabel", "lmi-cvxpy", "lmi-scs", "python-control")
ORDERS = (10, 20, 30, 40)
RESULTS = Path(__file__).resolve().parent / "results" / "bench_hinf.json"


def flexible_plant(order: int, seed: int = 0) -> LTISystem:
    """Weighted generalized plant of the given order (even, >= 4) from a modal chain.

    ``(order - 2) / 2`` modes with natural frequencies log-spaced in 5..300 rad/s (jittered),
    damping ratios 0.5-2 %, random seeded mode-shape gains; inputs [disturbance d, control u],
    outputs [tip y_perf, measurement y_meas].  Weights: Wp low-pass (DC 10, crossover 3 rad/s,
    HF 0.01), Wu high-pass (0.05 -> 10, crossover 100 rad/s), Wn = 1e-2, Wd = 1.  Built with
    :func:`casbeam.hinf.disturbance_rejection_plant` (Figure 8 structure).
    """
    if order < 4 or order % 2:
        raise ValueError(f"order must be an even integer >= 4, got {order!r}")
    rng = np.random.default_rng(seed + 1000 * order)
    k = (order - 2) // 2
    wn = np.geomspace(5.0, 300.0, k) * rng.uniform(0.95, 1.05, k)
    zeta = rng.uniform(0.005, 0.02, k)
    A = np.zeros((2 * k, 2 * k))
    B = np.zeros((2 * k, 2))
    C = np.zeros((2, 2 * k))
    for i in range(k):
        # modal coordinates q_i with states (q_i, q_i' / w_i): well scaled blocks
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0.0, wn[i]], [-wn[i], -2 * zeta[i] * wn[i]]]
        phi_d, phi_u = rng.uniform(0.5, 1.5) / (i + 1), rng.uniform(0.5, 1.5) / (i + 1)
        B[2 * i + 1] = [phi_d, phi_u]
        C[:, 2 * i] = [rng.uniform(0.5, 1.5), rng.uniform(-1.0, 1.0)] / wn[i]
    G = LTISystem(A, B, C, np.zeros((2, 2)))
    Wp = makeweight(10.0, 3.0, 0.01)
    Wu = makeweight(0.05, 100.0, 10.0)
    return disturbance_rejection_plant(G, n_dist=1, n_perf=1, Wn=1e-2, Wp=Wp, Wu=Wu)


def regular_plant(order: int, seed: int = 0) -> tuple[LTISystem, int, int]:
    """Random regular generalized plant: 3 disturbances, 2 controls, 3 performance outputs,
    2 measurements (D12 = [0; I], D21 = [0, I], D11 small), A shifted stable.  Returns
    ``(P, nmeas, ncon)``."""
    rng = np.random.default_rng(seed + 7 * order)
    n, m1, m2, p1, p2 = order, 3, 2, 3, 2
    A = rng.standard_normal((n, n))
    A = A - (np.max(np.linalg.eigvals(A).real) + rng.uniform(0.1, 1.0)) * np.eye(n)
    B = np.hstack([rng.standard_normal((n, m1)), rng.standard_normal((n, m2))])
    C = np.vstack([rng.standard_normal((p1, n)), rng.standard_normal((p2, n))])
    D = np.block([[0.1 * rng.standard_normal((p1, m1)), np.vstack([np.zeros((1, m2)), np.eye(m2)])],
                  [np.hstack([np.zeros((p2, 1)), np.eye(p2)]), np.zeros((p2, m2))]])
    return LTISystem(A, B, C, D), p2, m2


FAMILIES = ("flexible", "regular")


def _plant(family: str, order: int, seed: int):
    if family == "flexible":
        return flexible_plant(order, seed), 1, 1
    return regular_plant(order, seed)


def _python_control(P: LTISystem, nmeas: int = 1, ncon: int = 1):
    import control
    t = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        K, _, gam, _ = control.hinfsyn(P.to_control(), nmeas, ncon)
    return LTISystem(K.A, K.B, K.C, K.D), float(gam), time.perf_counter() - t


def run(orders=ORDERS, methods=METHODS, seed: int = 0, verbose: bool = True,
        scs_max_order: int = 8, families=("flexible",)) -> list[dict]:
    """Run the benchmark and return one record (dict) per (family, order, method).

    SCS (first order, slow to reach 1e-7) is skipped above ``scs_max_order``.  Each record
    has the wall time and the CPU time (``time.process_time``, all threads) of the design.
    """
    records = []
    for family, order in ((f, o) for f in families for o in orders):
        P, nm, nc = _plant(family, order, seed)
        for m in methods:
            rec = {"family": family, "order": order, "method": m, "seed": seed}
            if m == "lmi-scs" and order > scs_max_order:
                rec.update(status=f"skipped (order > scs_max_order = {scs_max_order})", gamma=None,
                           closed_loop_norm=None, wall_time=None)
                records.append(rec)
                continue
            try:
                c0 = time.process_time()
                if m == "python-control":
                    K, gam, wall = _python_control(P, nm, nc)
                    rec.update(gamma=gam, wall_time=wall, compile_time=None, solver_time=None,
                               status="ok", cpu_time=time.process_time() - c0)
                else:
                    t = time.perf_counter()
                    if m == "riccati":
                        # fast: best of 3 runs (the first call pays one-off LAPACK/BLAS setup)
                        walls = []
                        cpus = []
                        for _ in range(3):
                            t, c0 = time.perf_counter(), time.process_time()
                            r = hinfsyn(P, nm, nc, method="riccati")
                            walls.append(time.perf_counter() - t)
                            cpus.append(time.process_time() - c0)
                        t = time.perf_counter() - min(walls)
                        cpu = min(cpus)
                    else:
                        r = _lmi(P, nm, nc, m)
                        cpu = time.process_time() - c0
                    wall = time.perf_counter() - t
                    rec["cpu_time"] = cpu
                    rec["sdp_iterations"] = r.diagnostics.get("sdp_iterations")
                    rec["reconstruction"] = r.diagnostics.get("reconstruction")
                    K = r.controller
                    rec.update(gamma=r.gamma, wall_time=wall, synthesis_time=r.solve_time,
                               compile_time=r.diagnostics.get("compile_time"),
                               solver_time=r.diagnostics.get("solver_time"), status=r.status,
                               gamma_opt=r.diagnostics.get("gamma_opt"),
                               gamma_iterations=r.diagnostics.get("gamma_iterations"))
                cl = lft(P, K, nm, nc)
                rec["closed_loop_stable"] = bool(is_stable(cl))
                rec["closed_loop_norm"] = float(hinfnorm(cl)[0]) if rec["closed_loop_stable"] else float("inf")
            except Exception as exc:  # noqa: BLE001 - a failing peer is a result, not a crash
                rec.update(status=f"error: {type(exc).__name__}: {str(exc)[:200]}", gamma=None,
                           closed_loop_norm=None, wall_time=None)
            records.append(rec)
            if verbose:
                print(_row(rec), flush=True)
    _ratios(records)
    return records


def _lmi(P, nm: int, nc: int, m: str):
    """One LMI design: ``lmi-clarabel`` (Clarabel on the directly assembled program: the
    default path), ``lmi-cvxpy`` (the same path through CVXPY, no decoupled-bound
    certificate), ``lmi-scs`` (CVXPY + SCS)."""
    from casbeam.hinf import lmi
    old = lmi._DIRECT_CLARABEL
    lmi._DIRECT_CLARABEL = m != "lmi-cvxpy"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return hinfsyn(P, nm, nc, method="lmi", solver="SCS" if m == "lmi-scs" else "CLARABEL")
    finally:
        lmi._DIRECT_CLARABEL = old


def beam_design_records() -> list[dict]:
    """Riccati vs LMI (Clarabel) on the paper's beam design plant (order 7, as reproduced).

    The generalized plant is ``design_controller(paper_plant("as_reproduced"), weights=
    paper_weights("as_reproduced"))``'s ``prob.generalized`` (two in-plane modes, Figure 8
    weights); stored under the JSON key ``"beam"`` (not in ``records``: no model order).
    """
    import casbeam
    from casbeam.control import design_controller, paper_weights
    prob, _ = design_controller(casbeam.paper_plant("as_reproduced"),
                                weights=paper_weights("as_reproduced"), method="riccati")
    P = LTISystem(*prob.generalized)
    out = []
    for m in ("riccati", "lmi-clarabel"):
        t = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = hinfsyn(P, 1, 1, method=m.split("-")[0])
        wall = time.perf_counter() - t
        cl = lft(P, r.controller, 1, 1)
        out.append({"plant": "beam design (as_reproduced)", "order": P.nstates, "method": m,
                    "gamma": r.gamma, "gamma_opt": r.diagnostics.get("gamma_opt"),
                    "gamma_lower": r.diagnostics.get("gamma_lower"), "wall_time": wall,
                    "solver_time": r.diagnostics.get("solver_time"),
                    "closed_loop_norm": float(hinfnorm(cl)[0]) if is_stable(cl) else float("inf")})
    return out


def _ratios(records: list[dict]) -> None:
    base = {(r.get("family"), r["order"]): r for r in records
            if r["method"] == "riccati" and r.get("closed_loop_norm")}
    for r in records:
        b = base.get((r.get("family"), r["order"]))
        if b and r.get("closed_loop_norm") is not None and r.get("wall_time"):
            r["norm_ratio_vs_riccati"] = r["closed_loop_norm"] / b["closed_loop_norm"]
            r["time_ratio_vs_riccati"] = r["wall_time"] / b["wall_time"]
            if r.get("cpu_time") and b.get("cpu_time"):
                r["cpu_ratio_vs_riccati"] = r["cpu_time"] / b["cpu_time"]


def _fmt(x, f="{:.6g}"):
    return "-" if x is None else f.format(x)


def _row(r: dict) -> str:
    return (f"{r['order']:>5} {r['method']:>15} {_fmt(r.get('gamma')):>12} "
            f"{_fmt(r.get('closed_loop_norm')):>12} {_fmt(r.get('wall_time'), '{:.3f}'):>9} "
            f"{_fmt(r.get('compile_time'), '{:.3f}'):>9} {_fmt(r.get('solver_time'), '{:.3f}'):>9}  "
            f"{r.get('status', '')[:40]}")


def print_table(records: list[dict]) -> None:
    print(f"{'order':>5} {'method':>15} {'gamma':>12} {'||Tzw||':>12} {'wall s':>9} "
          f"{'compile':>9} {'solver':>9}  status")
    for r in records:
        print(_row(r))
    print("\nside by side against the floor (Riccati): CPU s (x Riccati's CPU), closed-loop "
          "norm / Riccati's; last column: LMI direct (lmi-clarabel) CPU / LMI via CVXPY CPU")
    keys = sorted({(r.get("family", "flexible"), r["order"]) for r in records},
                  key=lambda k: (k[0], k[1]))
    meths = [m for m in METHODS if any(r["method"] == m for r in records)]
    print(f"{'family':>9} {'order':>5} " + " ".join(f"{m + ' CPU s':>32}" for m in meths)
          + f" {'direct/cvxpy':>13}")
    for fam, order in keys:
        cells = []
        for m in meths:
            r = next((x for x in records if x.get("family", "flexible") == fam
                      and x["order"] == order and x["method"] == m), None)
            if r is None or r.get("cpu_time") is None:
                cells.append(f"{'-':>32}")
                continue
            ratio, cr = r.get("norm_ratio_vs_riccati"), r.get("cpu_ratio_vs_riccati")
            cells.append(f"{r['cpu_time']:>8.3f} (x{cr:<7.3g}) norm x{ratio:.6f}"
                         if ratio is not None and cr is not None else f"{r['cpu_time']:>32.3f}")
        dc = {m: next((x.get("cpu_time") for x in records if x.get("family", "flexible") == fam
                       and x["order"] == order and x["method"] == m), None)
              for m in ("lmi-clarabel", "lmi-cvxpy")}
        dcr = (f"{dc['lmi-clarabel'] / dc['lmi-cvxpy']:>13.3f}"
               if dc["lmi-clarabel"] and dc["lmi-cvxpy"] else f"{'-':>13}")
        print(f"{fam:>9} {order:>5} " + " ".join(cells) + " " + dcr)


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="orders 4 and 8 only")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--methods", nargs="*", default=list(METHODS))
    ap.add_argument("--out", default=str(RESULTS))
    ap.add_argument("--scs-max-order", type=int, default=8,
                    help="skip SCS above this order (it needs minutes at order 20)")
    ap.add_argument("--families", nargs="*", default=list(FAMILIES), choices=FAMILIES,
                    help="flexible modal chains (1 control, 1 measurement) and/or random "
                    "regular plants (2 controls, 2 measurements)")
    ap.add_argument("--orders", nargs="*", type=int, default=None)
    a = ap.parse_args(argv)
    orders = tuple(a.orders) if a.orders else ((4, 8) if a.quick else ORDERS)
    recs = run(orders, tuple(a.methods), a.seed, verbose=True, scs_max_order=a.scs_max_order,
               families=tuple(a.families))
    print()
    print_table(recs)
    try:
        beam = beam_design_records()
    except Exception as exc:  # noqa: BLE001 - the beam model is another stage's work
        beam = [{"status": f"error: {type(exc).__name__}: {str(exc)[:200]}"}]
    print("\nbeam design plant:")
    for b in beam:
        print("  " + ", ".join(f"{k}={_fmt(v) if isinstance(v, float) else v}" for k, v in b.items()))
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    import casbeam
    meta = {"python": platform.python_version(), "machine": platform.machine(),
            "casbeam": casbeam.__version__, "orders": list(orders), "seed": a.seed,
            "families": list(a.families), "cpu_count": os.cpu_count(),
            "scs_max_order": a.scs_max_order}
    out.write_text(json.dumps({"meta": meta, "records": recs, "beam": beam}, indent=2, default=float))
    print(f"\nwrote {out}")
    print(f"wrote {plot_records(recs)}")
    return recs


def plot_records(recs):
    """Synthesis time vs plant order per method -> results/bench_hinf.png."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _common import plot

    series = {}
    for m in dict.fromkeys(r["method"] for r in recs):
        pts = sorted((r["order"], r["wall_time"]) for r in recs
                     if r.get("family", "flexible") == "flexible"
                     if r["method"] == m and r.get("wall_time") is not None)
        if pts:
            series[m] = ([p[0] for p in pts], [p[1] for p in pts])
    return plot("bench_hinf", series, xlabel="plant order", ylabel="wall time [s]", logx=True,
                title="H-infinity synthesis: time vs plant order")


# ------------------------------------------------------------------------------- COMPleib

COMPLEIB_METHODS = ("riccati", "riccati-reg", "lmi", "python-control")
COMPLEIB_RESULTS = Path(__file__).resolve().parent / "results" / "bench_hinf_compleib.json"
#: the LMI's SDP has two n x n symmetric unknowns and 2n-sized cones: above this order it needs
#: more than the per-plant time limit on one core, so it is not started (reported as skipped)
LMI_MAX_ORDER = 50
#: relative regularisation of the Riccati fallback (z += eps u, y += eps v)
REG_EPS = 1e-6


def _tests_dir() -> Path:
    return Path(__file__).resolve().parent.parent / "tests"


def _load(name: str):
    """A COMPleib plant by name, or ``"random:<kind>:<seed>"`` (tests/_compleib.random_plant)."""
    import sys
    sys.path.insert(0, str(_tests_dir()))
    import _compleib
    if name.startswith("random:"):
        _, kind, seed = name.split(":")
        return _compleib.random_plant(int(seed), kind)
    return _compleib.load(name)


def random_names(nseeds: int) -> list[str]:
    """Names of the seeded random plants: every kind, seeds 0 .. nseeds - 1."""
    import sys
    sys.path.insert(0, str(_tests_dir()))
    import _compleib
    return [f"random:{k}:{s}" for k in _compleib.RANDOM_KINDS for s in range(nseeds)]


def _compleib_worker(name: str, method: str) -> dict:
    """One (plant, method) design in this process: JSON-able claim and controller matrices."""
    P, nmeas, ncon = _load(name)
    t = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if method == "python-control":
            import control
            K, _, gam, _ = control.hinfsyn(control.ss(*P), nmeas, ncon)
            Km, st = (K.A, K.B, K.C, K.D), "ok"
        else:
            opts = {}
            if method == "riccati-reg":
                import inspect
                from casbeam.hinf import hinfsyn_riccati
                if "regularize" not in inspect.signature(hinfsyn_riccati).parameters:
                    return {"status": "skipped (this casbeam has no regularize= option)"}
                opts["regularize"] = REG_EPS
            r = hinfsyn(P, nmeas, ncon, method=method.split("-")[0], **opts)
            gam, Km, st = r.gamma, r.controller.matrices(), r.status
    wall = time.perf_counter() - t
    return {"gamma": float(gam), "K": [np.asarray(M, float).tolist() for M in Km],
            "wall_time": wall, "status": st}


def _verify_claim(P, nmeas, ncon, rec: dict) -> None:
    """Independent verification (tests/_compleib.py: own LFT, balanced grid + Hamiltonian)."""
    import sys
    sys.path.insert(0, str(_tests_dir()))
    import _compleib
    K = rec.pop("K")
    Acl, Bcl, Ccl, Dcl = _compleib.closed_loop(P, K, nmeas, ncon)
    rec["controller_order"] = len(K[0])
    rec["spectral_abscissa"] = _compleib.spectral_abscissa(Acl)
    rec["closed_loop_stable"] = bool(rec["spectral_abscissa"] < 0)
    if rec["closed_loop_stable"]:
        lo, up = _compleib.hinf_bracket((Acl, Bcl, Ccl, Dcl))
        rec["closed_loop_norm"], rec["norm_certified_upper"] = lo, up
        rec["hinfnorm"] = float(hinfnorm(LTISystem(Acl, Bcl, Ccl, Dcl))[0])
    else:
        rec["closed_loop_norm"] = float("inf")


def _run_group(name: str, group: list[str], limit: float) -> dict:
    """Run the methods of ``group`` in one worker process (one import), within ``limit`` s.

    Returns ``{method: result}``; the method running when the limit hits gets ``timeout``,
    the ones after it are not run (``timeout`` too: the group shares the limit).
    """
    import subprocess
    import sys
    cmd = [sys.executable, str(Path(__file__).resolve()), "--compleib-worker", name, ",".join(group)]
    for _attempt in range(3):
        t = time.perf_counter()
        try:
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=limit,
                                 env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
            stdout, died = out.stdout, out.returncode != 0
            err = out.stderr[-300:]
        except subprocess.TimeoutExpired as exc:
            so = exc.stdout or ""
            stdout, died, err = so.decode() if isinstance(so, bytes) else so, False, ""
        got = {}
        for ln in stdout.splitlines():
            if ln.startswith("{"):
                d = json.loads(ln)
                got[d.pop("method")] = d
        if died and not got:
            time.sleep(20.0)               # an import error of a tree being edited: retry
            continue
        wall = time.perf_counter() - t
        return {m: got.get(m, {"status": "timeout" if not died else f"error: worker died: {err}",
                               "wall_time": wall}) for m in group}
    return {m: {"status": f"error: worker died: {err}"} for m in group}


def run_compleib(names=None, methods=COMPLEIB_METHODS, timeout: float = 120.0,
                 verbose: bool = True, pc_timeout: float = 30.0, partial=None) -> list[dict]:
    """Every (COMPleib plant, method) in a subprocess with a time limit, verified here.

    casbeam's methods share one worker per plant (limit ``timeout`` s); python-control runs
    alone (limit ``pc_timeout`` s: on regular plants it answers in well under 1 s, on singular
    ones it may never return).  Records: ``plant, n, method, gamma`` (the method's claim),
    ``closed_loop_norm`` (independent), ``wall_time``, ``status`` (``"ok"``, ``"error: ..."``,
    ``"timeout"``, ``"skipped ..."``); :func:`judge_compleib` adds the verdicts.
    """
    import sys
    sys.path.insert(0, str(_tests_dir()))
    import _compleib
    names = _compleib.names() if names is None else list(names)
    recs = []
    for name in names:
        P, nmeas, ncon = _load(name)
        n = P[0].shape[0]
        ours = [m for m in methods if m != "python-control" and not (m == "lmi" and n > LMI_MAX_ORDER)]
        res = _run_group(name, ours, timeout) if ours else {}
        if "python-control" in methods:
            res.update(_run_group(name, ["python-control"], pc_timeout))
        for m in methods:
            rec = {"plant": name, "n": n, "method": m, "gamma": None, "closed_loop_norm": None,
                   "wall_time": None}
            if m not in res:
                rec["status"] = f"skipped (n > {LMI_MAX_ORDER})"
            else:
                rec.update(res[m])
                if "K" in rec:
                    try:
                        _verify_claim(P, nmeas, ncon, rec)
                    except Exception as exc:  # noqa: BLE001 - a broken claim is a result
                        rec["status"] = f"error: verification: {exc}"
                        rec.pop("K", None)
            recs.append(rec)
            if verbose:
                print(_crow(rec), flush=True)
            if partial is not None:        # a long run can be inspected (or resumed) midway
                Path(partial).write_text(json.dumps(recs, default=float))
    judge_compleib(recs)
    return recs


#: below this level (absolute) an optimum counts as 0: plants whose infimum is 0 (AC1, exact
#: state reconstruction) have loops anywhere between 1e-13 and 1e-7 depending on the method's
#: last digits, and a relative comparison there measures rounding, not the method
ATOL_ZERO = 1e-6


def judge_compleib(recs: list[dict], rtol_claim: float = 1e-4, rtol_best: float = 1e-3,
                   atol: float = ATOL_ZERO) -> dict:
    """Verdicts in place: best verified loop per plant, and wrong answers per method.

    A *wrong answer* is a returned controller whose loop is unstable, whose claimed gamma is
    below the independently computed norm by more than ``rtol_claim`` (false certificate), or
    whose norm is more than ``rtol_best`` above the best verified loop of any method (both
    with the absolute floor ``atol``: see :data:`ATOL_ZERO`).
    """
    best = {}
    for r in recs:
        nrm = r.get("closed_loop_norm")
        if r.get("closed_loop_stable") and nrm is not None and np.isfinite(nrm):
            if r["plant"] not in best or nrm < best[r["plant"]][0]:
                best[r["plant"]] = (nrm, r["method"])
    counts = {}
    for r in recs:
        c = counts.setdefault(r["method"], {"ok": 0, "wrong": 0, "error": 0, "timeout": 0,
                                            "skipped": 0})
        st = r.get("status", "")
        if st == "timeout":
            c["timeout"] += 1
            r["verdict"] = "timeout"
            continue
        if st.startswith("skipped"):
            c["skipped"] += 1
            r["verdict"] = "skipped"
            continue
        if r.get("closed_loop_norm") is None:
            c["error"] += 1
            r["verdict"] = "error"
            continue
        b = best.get(r["plant"], (np.inf, None))[0]
        why = []
        if not r.get("closed_loop_stable"):
            why.append("unstable loop")
        else:
            if r["gamma"] < r["closed_loop_norm"] * (1 - rtol_claim) - 1e-12:
                why.append("false certificate")
            if r["closed_loop_norm"] > b * (1 + rtol_best) + atol:
                why.append(f"{r['closed_loop_norm'] / b - 1:.2g} above best")
        r["best"] = b
        r["verdict"] = "; ".join(why) if why else "ok"
        c["wrong" if why else "ok"] += 1
    return counts


def write_reference(recs: list[dict], path: Path) -> Path:
    """``tests/data/compleib_reference.json``: per plant the best verified loop of any method.

    The norm is the independent one (tests/_compleib.py), of a stable loop; plants no method
    solved get ``gamma: null`` with every method's reason.
    """
    plants = {}
    for name in dict.fromkeys(r["plant"] for r in recs):
        rs = [r for r in recs if r["plant"] == name]
        ok = [r for r in rs if r.get("closed_loop_stable") and r.get("closed_loop_norm") is not None
              and np.isfinite(r["closed_loop_norm"])]
        if ok:
            b = min(ok, key=lambda r: r["closed_loop_norm"])
            plants[name] = {"gamma": b["closed_loop_norm"], "n": b["n"],
                            "how": f"{b['method']}: independent norm of its stable loop",
                            "norm_certified_upper": b.get("norm_certified_upper"),
                            "methods": {r["method"]: r.get("closed_loop_norm") for r in ok}}
        else:
            plants[name] = {"gamma": None, "n": rs[0]["n"], "unsolved": True,
                            "how": "; ".join(f"{r['method']}: {r.get('status', '')[:160]}"
                                             for r in rs)}
    meta = {"source": "benchmarks/bench_hinf.py --compleib (every method, verified by "
                      "tests/_compleib.py: own LFT, balanced LU grid + refinement)"}
    path.write_text(json.dumps({"meta": meta, "plants": plants}, indent=1, default=float))
    return path


def _crow(r: dict) -> str:
    return (f"{r['plant']:>20} {r['n']:>4} {r['method']:>14} {_fmt(r.get('gamma')):>12} "
            f"{_fmt(r.get('closed_loop_norm')):>12} {_fmt(r.get('wall_time'), '{:.2f}'):>8}  "
            f"{r.get('verdict', r.get('status', ''))[:60]}")


def short_status(r: dict) -> str:
    """One or two words for a record without a loop (timeout, singular, axis zero, ...)."""
    st = r.get("status", "")
    return ("timeout" if st == "timeout" else "skipped" if st.startswith("skipped")
            else "not stabilisable" if "stabilisable" in st else "not detectable"
            if "detectable" in st else "singular" if "rank" in st or "nmeas" in st
            else "axis zero" if "imaginary-axis" in st else "error")


def markdown_compleib(recs: list[dict]) -> str:
    """The per-plant table of docs/hinf.md: verified norm (time) per method, or the reason."""
    methods = [m for m in COMPLEIB_METHODS if any(r["method"] == m for r in recs)]
    by = {}
    for r in recs:
        by.setdefault(r["plant"], {})[r["method"]] = r

    def cell(r):
        if r is None:
            return "-"
        v = r.get("verdict", "")
        if r.get("closed_loop_norm") is None:
            return short_status(r)
        t = r.get("wall_time")
        flag = "" if v == "ok" else f" **{v}**"
        return f"{r['closed_loop_norm']:.6g} ({t:.2g} s){flag}" if t else f"{r['closed_loop_norm']:.6g}{flag}"

    lines = ["| plant | n | " + " | ".join(methods) + " |", "|---|---|" + "---|" * len(methods)]
    for name, rs in by.items():
        n = next(iter(rs.values()))["n"]
        lines.append(f"| {name} | {n} | " + " | ".join(cell(rs.get(m)) for m in methods) + " |")
    return "\n".join(lines)


def merge_compleib(base: Path, new: Path, out: Path = COMPLEIB_RESULTS, reference=None) -> dict:
    """Replace ``base``'s records of the methods run in ``new`` (e.g. an LMI-only re-run with
    the final code) and re-judge; writes ``out`` (and the reference file if given)."""
    b, nw = json.loads(Path(base).read_text()), json.loads(Path(new).read_text())
    redo = {r["method"] for r in nw["records"]}
    key = {(r["plant"], r["method"]): r for r in nw["records"]}
    recs = [key.get((r["plant"], r["method"]), r) if r["method"] in redo else r
            for r in b["records"]]
    for r in recs:
        r.pop("verdict", None)
        r.pop("best", None)
    counts = judge_compleib(recs)
    meta = {**b["meta"], "merged": f"{sorted(redo)} from a later run ({nw['meta'].get('casbeam')})"}
    Path(out).write_text(json.dumps({"meta": meta, "counts": counts, "records": recs}, indent=1,
                                    default=float))
    if reference:
        write_reference(recs, Path(reference))
    return counts


def main_compleib(argv) -> list[dict]:
    ap = argparse.ArgumentParser(description="COMPleib section of the H-infinity benchmark")
    ap.add_argument("--compleib", action="store_true")
    ap.add_argument("--plants", nargs="*", default=None)
    ap.add_argument("--random", type=int, default=0, metavar="N",
                    help="seeded random plants (N seeds of each kind) instead of COMPleib")
    ap.add_argument("--methods", nargs="*", default=list(COMPLEIB_METHODS))
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--pc-timeout", type=float, default=30.0)
    ap.add_argument("--out", default=str(COMPLEIB_RESULTS))
    ap.add_argument("--reference", default=None,
                    help="also write the best verified gammas here (tests/data/compleib_reference.json)")
    a = ap.parse_args(argv)
    names = random_names(a.random) if a.random else a.plants
    recs = run_compleib(names, tuple(a.methods), a.timeout, pc_timeout=a.pc_timeout,
                        partial=str(a.out) + ".partial")
    counts = judge_compleib(recs)
    print()
    for r in recs:
        print(_crow(r))
    print("\ncounts:", json.dumps(counts))
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    import casbeam
    meta = {"python": platform.python_version(), "machine": platform.machine(),
            "casbeam": casbeam.__version__, "timeout_s": a.timeout, "pc_timeout_s": a.pc_timeout, "lmi_max_order": LMI_MAX_ORDER,
            "regularize": REG_EPS}
    out.write_text(json.dumps({"meta": meta, "counts": counts, "records": recs}, indent=1,
                              default=float))
    print(f"wrote {out}")
    if a.reference:
        print(f"wrote {write_reference(recs, Path(a.reference))}")
    return recs


if __name__ == "__main__":
    import sys as _sys
    if len(_sys.argv) >= 2 and _sys.argv[1] == "--compleib-worker":
        for _m in _sys.argv[3].split(","):
            try:
                res = _compleib_worker(_sys.argv[2], _m)
            except Exception as exc:  # noqa: BLE001 - reported to the parent as a result
                res = {"status": f"error: {type(exc).__name__}: {str(exc)[:300]}"}
            print(json.dumps({"method": _m, **res}, default=float), flush=True)
    elif len(_sys.argv) >= 2 and _sys.argv[1] == "--merge":
        # --merge BASE.json NEW.json OUT.json [REFERENCE.json]
        print(json.dumps(merge_compleib(*[Path(x) for x in _sys.argv[2:4]], Path(_sys.argv[4]),
                                        *(_sys.argv[5:6] or [None]))))
    elif "--compleib" in _sys.argv[1:]:
        main_compleib(_sys.argv[1:])
    else:
        main()
