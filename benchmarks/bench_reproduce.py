"""CPU time of ``casbeam reproduce`` (issue 22: at most 20 CPU-s; the README quotes it).

Runs the command in a fresh process (``python -m casbeam.cli reproduce --out TMP --quiet``,
one BLAS thread as the CLI sets it), ``--runs`` times, and reports its CPU seconds (user +
system of the process and every child it waited for, ``resource.RUSAGE_CHILDREN``) and the
wall time.  A second pass runs the report's steps in one process with a CPU timer around
each step (``casbeam.report._STEPS``), so a regression names its stage.

Usage: python benchmarks/bench_reproduce.py [--runs 1] [--no-steps] [--target 20]
Writes benchmarks/results/bench_reproduce.json.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

_STEP_DRIVER = r"""
import json, sys, time, resource
from casbeam import report
out = sys.argv[1]
times = []
steps = []
for text, fn in report._STEPS:
    def timed(rep, fn=fn, text=text):
        t = time.process_time()
        fn(rep)
        times.append((text, time.process_time() - t))
    steps.append((text, timed))
report._STEPS = tuple(steps)
t = time.process_time()
report.reproduce(out, progress=False)
r = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"steps": times, "total_cpu_s": r.ru_utime + r.ru_stime}))
"""


def _env():
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
           "MPLBACKEND": "Agg", "OPENBLAS_NUM_THREADS": "1"}
    return env


def run_cli() -> dict:
    """One ``casbeam reproduce`` in a child process: CPU seconds (incl. its children), wall."""
    with tempfile.TemporaryDirectory() as tmp:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "casbeam.cli", "reproduce", "--out",
                        str(Path(tmp) / "report"), "--quiet"], env=_env(), cwd=str(ROOT),
                       check=True, capture_output=True, text=True)
        wall = time.perf_counter() - t
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"cpu_s": cpu, "wall_s": wall}


def run_steps() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        res = subprocess.run([sys.executable, "-c", _STEP_DRIVER, str(Path(tmp) / "report")],
                             env=_env(), cwd=str(ROOT), check=True, capture_output=True, text=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(runs: int, steps: bool, target: float) -> int:
    sys.path.insert(0, str(HERE))
    from _common import table, write_json

    cli = [run_cli() for _ in range(runs)]
    best = min(c["cpu_s"] for c in cli)
    print(table([(f"run {i + 1}", f"{c['cpu_s']:.1f}", f"{c['wall_s']:.1f}")
                 for i, c in enumerate(cli)], ["casbeam reproduce", "CPU s", "wall s"]))
    payload = {"cli_runs": cli, "best_cpu_s": best, "target_cpu_s": target,
               "met": best <= target}
    if steps:
        st = run_steps()
        print()
        print(table([(text, f"{t:.2f}") for text, t in st["steps"]], ["step", "CPU s"]))
        print(f"in-process total (incl. import): {st['total_cpu_s']:.1f} CPU-s")
        payload["steps"] = st
    print(f"\ntarget: casbeam reproduce <= {target} CPU-s: "
          f"{'met' if payload['met'] else 'NOT met'} (best {best:.1f})")
    path = write_json("bench_reproduce", payload)
    print(f"wrote {path}")
    return 0 if payload["met"] else 1


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--no-steps", action="store_true")
    ap.add_argument("--target", type=float, default=20.0)
    a = ap.parse_args()
    raise SystemExit(main(a.runs, not a.no_steps, a.target))
