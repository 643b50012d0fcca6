"""Small timing helpers shared by the benchmark scripts."""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"


def median_time(fn, repeat=7, min_time=0.05):
    """Median wall time [s] of ``fn()`` over ``repeat`` batches (each >= ``min_time``)."""
    fn()  # warm-up (JIT-free, but caches, imports, CasADi maps)
    n = 1
    while True:
        t = time.perf_counter()
        for _ in range(n):
            fn()
        dt = time.perf_counter() - t
        if dt >= min_time or n >= 1 << 16:
            break
        n *= 2
    samples = []
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(n):
            fn()
        samples.append((time.perf_counter() - t) / n)
    return float(np.median(samples))


def machine():
    return {"python": platform.python_version(), "machine": platform.machine(),
            "cpus": os.cpu_count()}


def write_json(name, payload):
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / f"{name}.json"
    path.write_text(json.dumps({"machine": machine(), **payload}, indent=2, default=float))
    return path


def table(rows, headers):
    widths = [max(len(str(h)), *(len(f"{r[i]}") for r in rows)) for i, h in enumerate(headers)]
    line = "  ".join(f"{h:>{w}}" for h, w in zip(headers, widths))
    out = [line, "-" * len(line)]
    for r in rows:
        out.append("  ".join(f"{c:>{w}}" for c, w in zip(r, widths)))
    return "\n".join(out)


def plot(name, series, *, xlabel, ylabel, logx=False, logy=True, title=None, kind="line"):
    """Write ``results/<name>.png``: ``series`` maps a label to (x, y) (lines) or to a value (bars)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4))
    if kind == "bar":
        labels = list(series)
        ax.bar(range(len(labels)), [series[k] for k in labels])
        ax.set_xticks(range(len(labels)), labels, rotation=30, ha="right")
    else:
        for label, (x, y) in series.items():
            ax.plot(x, y, "o-", label=label)
        ax.legend()
    ax.set_xscale("log" if logx else "linear")
    ax.set_yscale("log" if logy else "linear")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    if title:
        ax.set_title(title)
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / f"{name}.png"
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def checkout(rev: str) -> Path:
    """Checkout directory of ``rev`` (a path as is, else a detached git worktree in /tmp)."""
    import subprocess

    tree = Path(rev) if Path(rev).is_dir() else Path(f"/tmp/casbeam_bench_{rev}")
    if not tree.exists():
        subprocess.run(["git", "worktree", "add", "--detach", str(tree), rev], check=True,
                       cwd=Path(__file__).resolve().parent.parent, capture_output=True)
    return tree

