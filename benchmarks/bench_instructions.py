"""Instruction counts of the statics hot paths: this checkout vs an older one (callgrind).

CPU times on a shared virtual machine vary by 20 % or more between runs, sometimes 2x
within minutes, which hides the 10-30 % changes of a speed pass.
``valgrind --tool=callgrind`` counts executed instructions instead. For the same binary
and inputs the count repeats whatever else the machine is doing. It does not see cache
misses, so it complements the timed benchmarks (``bench_study``, ``bench_elastica``) and
does not replace them.  The hash seed is fixed (``PYTHONHASHSEED=0``): with random seeds the
count of the same code moves by a few per cent.

Each workload runs in a fresh interpreter under callgrind twice: once with N repetitions
after a warm-up, once with 0. The difference divided by N is the cost of one call, with
imports, mesh builds and the warm-up removed. Workloads (the paper rod, config 2 unless
noted):

* ``warm``: a warm static solve, +0.01 N from a converged solution.
* ``resolve``: the same solve at unchanged parameters (e.g. loading a saved solution).
* ``sweep``: the 100-point tension sweep 0..5 N with the branch check (config 1).
* ``study_point``: a warm solve, the FE model, 10 modes and their 10 tension sensitivities.
* ``study``: a 100-point tension study 0..5 N with 10 modes and their sensitivities
  (``tension_sweep``, serial).

Usage: python benchmarks/bench_instructions.py [--old REV] [--quick]
``REV`` is a git revision (checked out as a detached worktree in /tmp) or a directory;
default 1cc9a35, the code before the statics speed passes of 2026-12-15.
Writes benchmarks/results/bench_instructions.json and bench_instructions.png. It needs
valgrind (Debian package ``valgrind``).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _common import checkout, plot, table, write_json  # noqa: E402

DRIVER = r'''
import sys
import numpy as np
import casbeam as cb
from casbeam import paper
mode, n = sys.argv[1], int(sys.argv[2])
beam, cable = paper.TABLE1_BEAM, paper.cable(2)
base = cb.solve_elastica(beam, cable=cable, tip_mass=paper.TIP_MASS)
c2 = cable.replace(tension=cable.tension + 0.01)
P = np.linspace(0.0, 5.0, 100)
if mode == "warm":
    f = lambda: cb.solve_elastica(beam, cable=c2, tip_mass=paper.TIP_MASS, initial=base)
elif mode == "resolve":
    f = lambda: cb.solve_elastica(beam, cable=cable, tip_mass=paper.TIP_MASS, initial=base)
elif mode == "sweep":
    f = lambda: cb.solve_elastica_sweep(beam, P, cable=paper.cable(1), tip_mass=paper.TIP_MASS)
elif mode == "study":
    f = lambda: cb.tension_sweep(beam, P, cable=cable, tip_mass=paper.TIP_MASS, n_modes=10)
else:
    def f():
        st = cb.solve_elastica(beam, cable=c2, tip_mass=paper.TIP_MASS, initial=base)
        modal = cb.modal_analysis(cb.build_fe_model(st), 10)
        return cb.frequency_sensitivity(st, "tension", modal=modal)
for _ in range(3):
    f()
for _ in range(n):
    f()
'''

#: repetitions per workload (the sweep is 100 solves per repetition)
REPS = {"warm": 60, "resolve": 60, "sweep": 3, "study_point": 30, "study": 1}


def _count(tree: Path, driver: Path, mode: str, n: int) -> int:
    # a fixed hash seed: string hashing and dict layout otherwise move the count by a few %
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1",
           "CASBEAM_BLAS_THREADS": "1", "PYTHONHASHSEED": "0"}
    res = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null",
                          sys.executable, str(driver), mode, str(n)], env=env, cwd=str(tree),
                         capture_output=True, text=True, check=True)
    m = re.search(r"Collected\s*:\s*(\d+)", res.stderr)
    if m is None:
        raise RuntimeError(f"callgrind gave no count for {mode} in {tree}:\n{res.stderr[-2000:]}")
    return int(m.group(1))


def per_call(tree: Path, driver: Path, mode: str, n: int) -> float:
    """Instructions of one call of ``mode`` with the casbeam in ``tree``."""
    return (_count(tree, driver, mode, n) - _count(tree, driver, mode, 0)) / n


def main(old: str, quick: bool) -> dict:
    if shutil.which("valgrind") is None:
        raise SystemExit("valgrind is not installed (Debian: apt-get install valgrind)")
    trees = {"old": checkout(old), "new": HERE.parent}
    with tempfile.TemporaryDirectory() as tmp:
        driver = Path(tmp) / "driver.py"
        driver.write_text(DRIVER)
        out = {}
        for mode, n in REPS.items():
            n = max(1, n // 3) if quick else n
            out[mode] = {k: per_call(t, driver, mode, n) for k, t in trees.items()}
    rows = [(m, f"{v['old'] / 1e6:.3f}", f"{v['new'] / 1e6:.3f}", f"{v['old'] / v['new']:.2f}")
            for m, v in out.items()]
    print(table(rows, ["workload", "old M instr", "new M instr", "old/new"]))
    path = write_json("bench_instructions", {"old_rev": old, "workloads": out})
    print(f"wrote {path}")
    series = {f"{m} ({lbl})": v[lbl] / 1e6 for m, v in out.items() for lbl in ("old", "new")}
    fig = plot("bench_instructions", series, xlabel="", ylabel="instructions per call [M]",
               kind="bar", logy=True, title=f"callgrind: {old} vs this checkout")
    print(f"wrote {fig}")
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", default="1cc9a35")
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    main(a.old, a.quick)
