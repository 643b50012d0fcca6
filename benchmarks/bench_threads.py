"""BLAS threads: a fresh Python (Jupyter-like) process with default settings vs the CLI's one thread.

Issue 12: casbeam's many small dense problems oversubscribe a threaded BLAS; a fresh Jupyter
kernel ran notebook 3's design cell 10-100x slower than the CLI, which pins BLAS to one
thread.  casbeam now limits BLAS inside its own entry points (``casbeam._threads``).  This
benchmark runs each workload in a fresh subprocess in three settings:

``cli``      ``OPENBLAS_NUM_THREADS=1`` (and the other BLAS variables) as the CLI and the
             tests run: the reference;
``default``  no thread variables at all, casbeam's defaults (what a new Jupyter kernel gets);
``old``      no thread variables and ``casbeam.set_threads(None)``: the library leaves BLAS
             alone, i.e. the behaviour before the fix.

and records wall and CPU time (CPU: all threads of the process) of the workload itself
(imports excluded, first calls included, as in a fresh kernel).  Workloads: the README tour,
notebook 3's ``paper_design_case(..., clipped=True)`` cell (Riccati and LMI), and the design of
a user's rod from a TOML case (``casbeam/cases/stepped_rod.toml``).  Target: ``default``
within 1.5x of ``cli`` in wall time.

Run:  python benchmarks/bench_threads.py [--repeat 2] [--quick]
Writes results/bench_threads.json and results/bench_threads.png.  Absolute times depend on
the machine's load; compare the ratios, which are measured within one run with the settings
interleaved.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import RESULTS, table, write_json  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
                "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS",
                "CASBEAM_BLAS_THREADS")

_WORKLOADS = {
    "readme_tour": '''
import re, matplotlib
matplotlib.use("Agg")
code = re.search(r"```python\\n(.*?)```", open(ROOT + "/README.md").read(), re.S).group(1)
import contextlib, io
with contextlib.redirect_stdout(io.StringIO()):
    exec(compile(code, "README tour", "exec"), {})
''',
    "notebook3_design_cell": '''
from casbeam import simulate
for method in ("riccati", "lmi"):
    simulate.paper_design_case("as_reproduced", method, clipped=True)
''',
    "user_rod_design": '''
from casbeam.cli import load_case
from casbeam.report import design_case
design_case(load_case(ROOT + "/casbeam/cases/stepped_rod.toml"))
''',
}
_QUICK = {"notebook3_design_cell": '''
from casbeam import simulate
simulate.paper_design_case("as_reproduced", "riccati", clipped=True)
'''}

_CHILD = '''
import json, os, sys, time, warnings
warnings.simplefilter("ignore")
ROOT = {root!r}
import numpy, scipy.linalg, casbeam
if {old!r}:
    casbeam.set_threads(None)
from threadpoolctl import threadpool_info
blas = [(i.get("internal_api"), i.get("num_threads")) for i in threadpool_info()
        if i.get("user_api") == "blas"]
t0, c0 = time.perf_counter(), time.process_time()
exec(compile({code!r}, "workload", "exec"), {{"ROOT": ROOT}})
print(json.dumps({{"wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,
                  "blas": blas}}))
'''


def _env(mode: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in _THREAD_VARS}
    if mode == "cli":
        env.update({k: "1" for k in _THREAD_VARS if k != "CASBEAM_BLAS_THREADS"})
    return env


def run_one(workload: str, code: str, mode: str, timeout: float = 3600.0) -> dict:
    src = _CHILD.format(root=str(ROOT), old=mode == "old", code=code)
    try:
        proc = subprocess.run([sys.executable, "-c", src], env=_env(mode), capture_output=True,
                              text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        # the old behaviour can take many minutes: record a lower bound instead of waiting
        return {"wall_s": float(timeout), "cpu_s": float("nan"), "blas": None,
                "timed_out": True}
    if proc.returncode != 0:
        raise RuntimeError(f"{workload}/{mode} failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2, help="fresh processes per setting")
    ap.add_argument("--quick", action="store_true", help="Riccati only in the notebook cell")
    ap.add_argument("--only", nargs="*", help="workloads to run")
    ap.add_argument("--merge", action="store_true",
                    help="keep the other workloads of an existing results file")
    ap.add_argument("--timeout", type=float, default=3600.0,
                    help="seconds per run; a run cut short counts as a lower bound [s]")
    args = ap.parse_args(argv)
    workloads = {k: (_QUICK.get(k, v) if args.quick else v) for k, v in _WORKLOADS.items()
                 if not args.only or k in args.only}
    modes = ("cli", "default", "old")
    raw = {w: {m: [] for m in modes} for w in workloads}
    t_start = time.perf_counter()
    for r in range(args.repeat):
        for w, code in workloads.items():
            # rotate the order each round so a drift of the machine's load hits all settings
            order = modes[r % 3:] + modes[:r % 3]
            for m in order:
                res = run_one(w, code, m, args.timeout)
                raw[w][m].append(res)
                print(f"  {w:22s} {m:8s} wall {res['wall_s']:7.2f} s  cpu {res['cpu_s']:7.2f} s"
                      f"  blas {res['blas']}", flush=True)
    summary, rows = {}, []
    if args.merge and (RESULTS / "bench_threads.json").is_file():
        prev = json.loads((RESULTS / "bench_threads.json").read_text())
        raw = {**{w: r for w, r in prev.get("raw", {}).items() if w not in raw}, **raw}
    import numpy as np

    for w in raw:
        best = {m: min(raw[w][m], key=lambda d: d["wall_s"]) for m in modes}
        s = {m: {"wall_s": best[m]["wall_s"], "cpu_s": best[m]["cpu_s"]} for m in modes}
        # ratios: median over the rounds of the ratio within a round (the settings of one
        # round run back to back, so they share the machine's load; a ratio of minima over
        # rounds would compare runs made under different loads)
        for m in ("default", "old"):
            for key, tag in (("wall_s", "wall"), ("cpu_s", "cpu")):
                s[f"{m}_over_cli_{tag}"] = float(np.median(
                    [a[key] / b[key] for a, b in zip(raw[w][m], raw[w]["cli"])]))
        s["meets_target_1_5x"] = s["default_over_cli_wall"] <= 1.5
        s["old_timed_out"] = bool(best["old"].get("timed_out", False))  # old/cli: lower bound
        summary[w] = s
        rows.append((w, f"{s['cli']['wall_s']:.2f}", f"{s['default']['wall_s']:.2f}",
                     f"{s['old']['wall_s']:.2f}", f"{s['default_over_cli_wall']:.2f}",
                     f"{s['old_over_cli_wall']:.2f}", f"{s['default_over_cli_cpu']:.2f}",
                     f"{s['old_over_cli_cpu']:.2f}"))
    print(table(rows, ["workload", "best cli [s]", "best default [s]", "best old [s]",
                       "default/cli", "old/cli", "cpu default/cli", "cpu old/cli"]))
    blas = raw[next(iter(raw))]["default"][0]["blas"]
    path = write_json("bench_threads", {
        "description": "fresh-process wall/CPU time of each workload (best of repeats; ratios: "
                       "median over rounds of the within-round ratio): cli = "
                       "OPENBLAS_NUM_THREADS=1, default = no thread variables, old = no "
                       "variables and casbeam.set_threads(None)",
        "repeat": {w: len(raw[w]["cli"]) for w in raw}, "quick": args.quick, "blas_default_process": blas,
        "load_average": os.getloadavg(), "total_time_s": time.perf_counter() - t_start,
        "results": summary, "raw": raw})
    _plot(summary)
    print(f"wrote {path}")


def _plot(summary):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    names = list(summary)
    modes = (("cli", "CLI: OPENBLAS_NUM_THREADS=1"), ("default", "fresh process, casbeam default"),
             ("old", "fresh process, set_threads(None) (old)"))
    fig, axs = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
    x = np.arange(len(names))
    for ax, key, label in ((axs[0], "wall_s", "wall time [s]"), (axs[1], "cpu_s", "CPU time [s]")):
        for k, (m, lab) in enumerate(modes):
            v = [summary[n][m][key] for n in names]
            bars = ax.bar(x + (k - 1) * 0.27, v, 0.27, label=lab)
            if m != "cli":
                tag = "wall" if key == "wall_s" else "cpu"
                ratio = [summary[n][f"{m}_over_cli_{tag}"] for n in names]
                for b, r in zip(bars, ratio):
                    ax.annotate(f"{r:.2f}x", (b.get_x() + b.get_width() / 2, b.get_height()),
                                ha="center", va="bottom", fontsize="x-small")
        ax.set_xticks(x, [n.replace("_", " ") for n in names], fontsize="small")
        ax.set_ylabel(label)
        ax.set_yscale("log")  # seconds to minutes: a linear axis hides the short bars
        ax.grid(alpha=0.3, axis="y", which="both")
    axs[0].set_title("wall time, best run (labels: median ratio vs CLI)")
    axs[1].set_title("CPU time, all threads (labels: median ratio vs CLI)")
    axs[1].legend(fontsize="x-small")
    RESULTS.mkdir(exist_ok=True)
    fig.savefig(RESULTS / "bench_threads.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
