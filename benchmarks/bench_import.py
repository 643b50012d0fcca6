"""CPU time of ``import casbeam`` in a fresh interpreter (issue 22: at most 0.6 CPU-s).

Each sample is a new Python process that imports the module and reports its own CPU time
(user + system, ``resource.getrusage``), so interpreter start-up is included, as a user
sees it.  Rows:

* ``casbeam`` with a bytecode cache (the installed case: pip writes ``.pyc`` files);
* ``casbeam`` compiled from source on every import (``PYTHONDONTWRITEBYTECODE`` set and no
  cache, as in some CI and sandbox setups);
* the floor: ``numpy``, ``scipy.linalg``, ``scipy.sparse`` and ``casadi``, which casbeam
  needs at import;
* ``python -c pass`` (the interpreter alone).

It also lists the heavy optional modules that ``import casbeam`` must *not* load
(scipy.signal, scipy.optimize, scipy.integrate, scipy.stats, scipy.special, cvxpy, clarabel,
matplotlib, pandas, control) and fails (exit code 1) if one is loaded or the median exceeds
the target.

Usage: python benchmarks/bench_import.py [--runs 7] [--target 0.6]
Writes benchmarks/results/bench_import.json.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

HEAVY = ("scipy.signal", "scipy.optimize", "scipy.integrate", "scipy.stats", "scipy.special",
         "scipy.interpolate", "cvxpy", "clarabel", "matplotlib", "pandas", "control", "tqdm")

_PROBE = r"""
import resource, sys, json
import {module}
r = resource.getrusage(resource.RUSAGE_SELF)
heavy = sorted(m for m in {heavy!r} if m in sys.modules)
print(json.dumps({{"cpu": r.ru_utime + r.ru_stime, "heavy": heavy}}))
"""


def _sample(module: str, env: dict) -> dict:
    code = _PROBE.format(module=module, heavy=HEAVY) if module else \
        "import resource, json; r = resource.getrusage(resource.RUSAGE_SELF); " \
        "print(json.dumps({'cpu': r.ru_utime + r.ru_stime, 'heavy': []}))"
    res = subprocess.run([sys.executable, "-c", code], env=env, cwd=str(ROOT), check=True,
                         capture_output=True, text=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def measure(runs: int = 7) -> dict:
    base = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
            "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    with tempfile.TemporaryDirectory() as pyc:
        cached = {k: v for k, v in base.items() if k != "PYTHONDONTWRITEBYTECODE"}
        cached["PYTHONPYCACHEPREFIX"] = pyc        # a private bytecode cache, written once
        # the site-packages bytecode of numpy, scipy and casadi as installed, casbeam's own
        # source compiled at every import (unless casbeam/__pycache__ exists)
        nocache = {k: v for k, v in base.items() if k != "PYTHONPYCACHEPREFIX"}
        nocache["PYTHONDONTWRITEBYTECODE"] = "1"
        _sample("casbeam", cached)                 # fills the cache
        rows = {"casbeam (bytecode cached)": ("casbeam", cached),
                "casbeam (compiled from source)": ("casbeam", nocache),
                "numpy + scipy.linalg/sparse + casadi": ("numpy, scipy.linalg, scipy.sparse, casadi",
                                                        cached),
                "python -c pass": ("", cached)}
        out = {}
        for label, (mod, env) in rows.items():
            samples = [_sample(mod, env) for _ in range(runs)]
            cpu = [s["cpu"] for s in samples]
            out[label] = {"median_cpu_s": statistics.median(cpu), "min_cpu_s": min(cpu),
                          "samples": cpu, "heavy_loaded": samples[0]["heavy"]}
    return out


def main(runs: int, target: float) -> int:
    sys.path.insert(0, str(HERE))
    from _common import table, write_json

    out = measure(runs)
    print(table([(k, f"{v['median_cpu_s']:.3f}", f"{v['min_cpu_s']:.3f}",
                  ", ".join(v["heavy_loaded"]) or "-") for k, v in out.items()],
                ["import", "median CPU s", "min CPU s", "heavy modules loaded"]))
    ok = all(out[k]["median_cpu_s"] <= target and not out[k]["heavy_loaded"]
             for k in ("casbeam (bytecode cached)",))
    print(f"\ntarget: import casbeam <= {target} CPU-s (bytecode cached) and no heavy module: "
          f"{'met' if ok else 'NOT met'}")
    path = write_json("bench_import", {"rows": out, "target_cpu_s": target, "met": ok,
                                       "heavy_modules_checked": list(HEAVY)})
    print(f"wrote {path}")
    return 0 if ok else 1


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--target", type=float, default=0.6)
    a = ap.parse_args()
    raise SystemExit(main(a.runs, a.target))
