"""Benchmark: LMI vs Riccati H-infinity synthesis on the larger COMPleib plants (20 <= n <= 60).

Issue 21: "every held-out-style COMPleib plant up to n = 60 answers within 120 s".  Each
(plant, method) runs in a fresh process (``timeout``-capped) and reports its CPU time
(``time.process_time``, all threads), the verified closed-loop norm (recomputed by
``tests/_compleib.py``, which shares no code with casbeam: own LFT, balanced LU gain grid
with golden-section refinement), and for the LMI ``gamma_opt``, the reconstruction route, the
SDP iterations and solver times.  Riccati is the floor: plain two-Riccati on regular plants,
``regularize="auto"`` on singular ones (D12/D21 rank deficient).

Prints a table (plant, n, LMI CPU-s, Riccati CPU-s, ratio, both verified norms, relative gap
LMI/Riccati - 1) and merges the records into ``benchmarks/results/bench_hinf_compleib.json``
under the key ``"large"`` (the 55-plant run of ``bench_hinf.py --compleib`` keeps its
``records``).

Usage::

    python benchmarks/bench_hinf_compleib.py                 # the 9 plants below, 200 s cap
    python benchmarks/bench_hinf_compleib.py --plants EB4 HE7 --timeout 150
    python benchmarks/bench_hinf_compleib.py --methods lmi --merge   # keep the stored Riccati

With ``--merge`` the stored records of the (plant, method) pairs not re-run are kept (and the
meta says which pairs are from this run); without it the section is replaced.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
TESTS = HERE.parent / "tests"
RESULTS = HERE / "results" / "bench_hinf_compleib.json"
#: the stored COMPleib plants with 20 <= n <= 60 (CDP, n = 120, and HF1, 130, are beyond)
PLANTS = ("CM1", "CM1_IS", "EB4", "HE7", "IH", "JE2", "DLR3", "LAH", "CSE2")
METHODS = ("lmi", "riccati")
#: the issue's budget per plant (CPU-s)
BUDGET = 120.0


def _worker(name: str, method: str) -> dict:
    """One design in this (fresh) process; JSON-able record with the controller."""
    sys.path.insert(0, str(TESTS))
    import _compleib

    from casbeam.errors import AssumptionError
    from casbeam.hinf import hinfsyn
    P, nmeas, ncon = _compleib.load(name)
    rec: dict = {"plant": name, "n": int(P[0].shape[0]), "method": method}
    c0 = time.process_time()
    with warnings.catch_warnings(record=True) as ws:
        warnings.simplefilter("always")
        try:
            if method == "lmi":
                r = hinfsyn(P, nmeas, ncon, method="lmi")
            else:
                try:
                    r = hinfsyn(P, nmeas, ncon, method="riccati")
                    rec["variant"] = "plain"
                except AssumptionError:
                    r = hinfsyn(P, nmeas, ncon, method="riccati", regularize="auto")
                    rec["variant"] = "regularize='auto'"
        except Exception as exc:  # noqa: BLE001 - a clear error is an answer
            rec.update(status=f"error: {type(exc).__name__}: {str(exc)[:300]}",
                       cpu_time=time.process_time() - c0)
            return rec
    rec["cpu_time"] = time.process_time() - c0
    d = r.diagnostics
    rec.update(status=r.status, gamma=float(r.gamma), wall_time=float(r.solve_time),
               warnings=sorted({f"{w.category.__name__}: {str(w.message)[:120]}" for w in ws}))
    for k in ("gamma_opt", "reconstruction", "sdp_iterations", "solver_time", "compile_time",
              "backoff", "regularize", "norm_evaluation"):
        if k in d:
            v = d[k]
            rec[k] = v if isinstance(v, (str, int, type(None))) else float(v)
    # independent check (no casbeam code)
    Acl, Bcl, Ccl, Dcl = _compleib.closed_loop(P, r.controller.matrices(), nmeas, ncon)
    rec["spectral_abscissa"] = _compleib.spectral_abscissa(Acl)
    rec["closed_loop_stable"] = bool(rec["spectral_abscissa"] < 0)
    if rec["closed_loop_stable"]:
        lo, up = _compleib.hinf_bracket((Acl, Bcl, Ccl, Dcl))
        rec["closed_loop_norm"], rec["norm_certified_upper"] = float(lo), float(up)
    return rec


def _cpu_cap(seconds: float):
    """preexec_fn: the worker is killed (SIGXCPU/SIGKILL) after ``seconds`` of CPU."""
    def cap():
        import resource
        s = int(np.ceil(seconds))
        resource.setrlimit(resource.RLIMIT_CPU, (s, s + 5))
    return cap


def run(plants=PLANTS, methods=METHODS, timeout: float = 200.0, verbose: bool = True) -> list:
    """Every (plant, method) in a fresh process capped at ``timeout`` CPU-s (RLIMIT_CPU; the
    machine is shared, so a wall limit would measure the load), and 5x that in wall time."""
    recs = []
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
           "MPLBACKEND": "Agg"}
    for name in plants:
        for m in methods:
            t = time.perf_counter()
            c0 = os.times()
            try:
                out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker",
                                      name, m], capture_output=True, text=True,
                                     timeout=5 * timeout, env=env,
                                     preexec_fn=_cpu_cap(timeout))
                line = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
                c1 = os.times()
                cpu = c1.children_user + c1.children_system - c0.children_user - c0.children_system
                rec = json.loads(line[-1]) if line else {
                    "plant": name, "method": m, "cpu_time": cpu,
                    "status": (f"timeout ({timeout:g} CPU-s)" if out.returncode < 0 else
                               f"error: worker died: {out.stderr[-300:]}")}
            except subprocess.TimeoutExpired:
                c1 = os.times()
                rec = {"plant": name, "method": m, "status": f"timeout ({5 * timeout:g} s wall)",
                       "cpu_time": (c1.children_user + c1.children_system
                                    - c0.children_user - c0.children_system) or None}
            rec["process_wall"] = time.perf_counter() - t
            recs.append(rec)
            if verbose:
                print(f"{name:>7} {m:>8} cpu {rec.get('cpu_time') or float('nan'):8.2f} s  "
                      f"norm {rec.get('closed_loop_norm', float('nan')):.9g}  "
                      f"{rec.get('reconstruction', rec.get('variant', ''))}  "
                      f"{rec.get('status', '')[:80]}", flush=True)
    return recs


def table(recs: list) -> list[dict]:
    """Rows plant, n, LMI / Riccati CPU-s, ratio, verified norms, relative gap."""
    rows = []
    for name in dict.fromkeys(r["plant"] for r in recs):
        lm = next((r for r in recs if r["plant"] == name and r["method"] == "lmi"), {})
        rc = next((r for r in recs if r["plant"] == name and r["method"] == "riccati"), {})
        gl, gr = lm.get("closed_loop_norm"), rc.get("closed_loop_norm")
        cl, cr = lm.get("cpu_time"), rc.get("cpu_time")
        rows.append({"plant": name, "n": lm.get("n", rc.get("n")), "lmi_cpu": cl,
                     "riccati_cpu": cr, "ratio": cl / cr if cl and cr else None,
                     "lmi_norm": gl, "riccati_norm": gr,
                     "rel_gap": gl / gr - 1.0 if gl is not None and gr else None,
                     "lmi_gamma_opt": lm.get("gamma_opt"),
                     "lmi_route": lm.get("reconstruction", lm.get("status")),
                     "lmi_iterations": lm.get("sdp_iterations"),
                     "riccati_variant": rc.get("variant", rc.get("status")),
                     "within_budget": bool(cl is not None and cl <= BUDGET
                                           and (gl is not None or lm.get("status", "")
                                                .startswith("error")))})
    return rows


def _f(x, f="{:.6g}"):
    return "-" if x is None else f.format(x)


def print_table(rows: list[dict]) -> None:
    print(f"{'plant':>7} {'n':>3} {'LMI CPU-s':>9} {'Ric CPU-s':>9} {'ratio':>7} "
          f"{'LMI norm':>12} {'Riccati norm':>12} {'gap':>9} {'its':>4}  LMI route")
    for r in rows:
        print(f"{r['plant']:>7} {_f(r['n'], '{}'):>3} {_f(r['lmi_cpu'], '{:.2f}'):>9} "
              f"{_f(r['riccati_cpu'], '{:.2f}'):>9} {_f(r['ratio'], '{:.1f}'):>7} "
              f"{_f(r['lmi_norm']):>12} {_f(r['riccati_norm']):>12} "
              f"{_f(r['rel_gap'], '{:+.1e}'):>9} {_f(r['lmi_iterations'], '{}'):>4}  "
              f"{str(r['lmi_route'])[:60]}")


def main(argv=None) -> list:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plants", nargs="*", default=list(PLANTS))
    ap.add_argument("--methods", nargs="*", default=list(METHODS), choices=METHODS)
    ap.add_argument("--timeout", type=float, default=200.0)
    ap.add_argument("--out", default=str(RESULTS))
    ap.add_argument("--merge", action="store_true",
                    help="keep the stored records of the (plant, method) pairs not re-run")
    a = ap.parse_args(argv)
    recs = run(a.plants, a.methods, a.timeout)
    out = Path(a.out)
    data = json.loads(out.read_text()) if out.exists() else {}
    merged = None
    if a.merge and "large" in data:
        new = {(r["plant"], r["method"]) for r in recs}
        kept = [r for r in data["large"]["records"] if (r["plant"], r["method"]) not in new]
        order = {p: k for k, p in enumerate(PLANTS)}
        recs = sorted(kept + recs, key=lambda r: (order.get(r["plant"], len(order)),
                                                  METHODS.index(r["method"])))
        merged = (f"re-run: {sorted(new)}; kept from {data['large']['meta'].get('date')}: "
                  f"{sorted((r['plant'], r['method']) for r in kept)}")
    rows = table(recs)
    print()
    print_table(rows)
    import platform

    import casbeam
    data["large"] = {"meta": {"python": platform.python_version(), "casbeam": casbeam.__version__,
                              "timeout_s": a.timeout, "budget_cpu_s": BUDGET,
                              "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                              "load_average": os.getloadavg()[0],
                              "source": "benchmarks/bench_hinf_compleib.py"},
                     "rows": rows, "records": recs}
    if merged:
        data["large"]["meta"]["merged"] = merged
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(data, indent=1, default=float))
    print(f"wrote {out}")
    return rows


if __name__ == "__main__":
    if len(sys.argv) >= 4 and sys.argv[1] == "--worker":
        res = _worker(sys.argv[2], sys.argv[3])
        print(json.dumps(res, default=lambda x: float(x) if np.isscalar(x) else str(x)),
              flush=True)
    else:
        main()
