"""Benchmark of the FE assembly and modal analysis (casbeam.fem, casbeam.modal).

Measures, on the paper's Table 1 rod meshed on its config-3 static shape:

* assembly time and 10-mode eigen time for 10, 100, 1000, 10000 elements,
  with the peak Python heap (tracemalloc) of assembly + eigen, and the
  memory per element (linear memory <=> roughly constant bytes/element);
* dense ``eigh`` vs sparse shift-invert ``eigsh`` on the same models;
* the full chain "statics + FE + 10 modes" for each of the paper's 6 configurations.

Targets (issue 3): 10-element chain <= 5 ms; 10000 elements <= 2 s and linear memory.
Prints a table and writes ``benchmarks/results/bench_modal.json``.

Run: ``python benchmarks/bench_modal.py [--quick]``.
"""

from __future__ import annotations

import platform
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

import casbeam
from casbeam import paper


def _best(fn, repeat):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times)), out


def _peak(fn):
    tracemalloc.start()
    tracemalloc.reset_peak()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak


def main(quick: bool = False) -> dict:
    beam = paper.TABLE1_BEAM
    sol = casbeam.solve_elastica(beam, cable=paper.cable(3), tip_mass=paper.TIP_MASS)
    rows = []
    sizes = (10, 100, 1000) if quick else (10, 100, 1000, 10000)
    f_ref = None
    for n in sizes:
        rep = 20 if n <= 100 else (3 if n <= 1000 else 2)
        t_asm, t_asm_med, model = _best(lambda n=n: casbeam.build_fe_model(sol, n_elements=n), rep)
        t_eig, t_eig_med, res = _best(lambda model=model: casbeam.modal_analysis(model, 10), rep)
        peak = _peak(lambda n=n: casbeam.modal_analysis(casbeam.build_fe_model(sol, n_elements=n),
                                                          10))
        if n == 1000:
            f_ref = res.frequencies_hz
        rows.append({"n_elements": n, "n_dof": model.n_dof, "method": res.method,
                         "assembly_s": t_asm, "eig_s": t_eig, "total_s": t_asm + t_eig,
                         "assembly_median_s": t_asm_med, "eig_median_s": t_eig_med,
                         "peak_bytes": peak, "bytes_per_element": peak / n,
                         "f1_hz": float(res.frequencies_hz[0]),
                         "f10_hz": float(res.frequencies_hz[-1])})
    for r in rows:  # accuracy vs the 1000-element model (rounding limits very fine meshes)
        r["f_rel_diff_vs_1000"] = None if f_ref is None else float(
            np.max(np.abs(np.array([r["f1_hz"], r["f10_hz"]]) / f_ref[[0, -1]] - 1)))

    paths = []
    for n in (10, 100) if quick else (10, 100, 300):
        model = casbeam.build_fe_model(sol, n_elements=n)
        rep = 10 if n <= 100 else 2
        td, _, rd = _best(lambda model=model: casbeam.modal_analysis(model, 10, method="dense"),
                          rep)
        ts, _, rs = _best(lambda model=model: casbeam.modal_analysis(model, 10, method="sparse"),
                          rep)
        paths.append({"n_elements": n, "n_dof": model.n_dof, "dense_s": td, "sparse_s": ts,
                          "sparse_over_dense": ts / td,
                          "max_rel_freq_diff": float(np.max(np.abs(rs.frequencies_hz
                                                                / rd.frequencies_hz - 1)))})

    chain = []
    tensions = dict(paper.CONFIG_TENSIONS)
    tensions.update(getattr(paper, "INFERRED_TENSIONS", {}))
    for cfg in range(1, 7):
        T = tensions[cfg]
        cab = None if not T else paper.cable(cfg, tension=T)

        def run(cab=cab):
            s = casbeam.solve_elastica(beam, cable=cab, tip_mass=paper.TIP_MASS)
            return casbeam.modal_analysis(casbeam.build_fe_model(s, n_elements=10), 10)
        run()  # warm-up (CasADi function construction is cached per problem shape)
        t, t_med, _ = _best(run, 10)
        chain.append({"config": cfg, "tension_N": T, "chain_s": t, "chain_median_s": t_med})

    out = {"python": sys.version.split()[0], "machine": platform.machine(),
               "numpy": np.__version__, "scaling": rows, "dense_vs_sparse": paths, "chain": chain,
               "targets": {"chain_10_el_s": 5e-3, "n10000_total_s": 2.0}}
    print(f"{'elements':>9} {'DOFs':>7} {'path':>6} {'assembly ms':>12} {'eig ms':>9} "
          f"{'total ms':>9} {'peak MB':>8} {'B/elem':>8} {'df vs 1000':>11}")
    for r in rows:
        d = r["f_rel_diff_vs_1000"]
        print(f"{r['n_elements']:9d} {r['n_dof']:7d} {r['method']:>6} "
              f"{1e3 * r['assembly_s']:12.2f} "
              f"{1e3 * r['eig_s']:9.2f} {1e3 * r['total_s']:9.2f} {r['peak_bytes'] / 1e6:8.2f} "
              f"{r['bytes_per_element']:8.0f} {'' if d is None else f'{d:11.1e}'}")
    print(f"\n{'elements':>9} {'dense ms':>9} {'sparse ms':>10} {'sparse/dense':>13} {'max df':>9}")
    for p in paths:
        print(f"{p['n_elements']:9d} {1e3 * p['dense_s']:9.2f} {1e3 * p['sparse_s']:10.2f} "
              f"{p['sparse_over_dense']:13.2f} {p['max_rel_freq_diff']:9.1e}")
    print(f"\n{'config':>7} {'T [N]':>7} {'statics+FE+10 modes ms':>23} {'vs 5 ms target':>15}")
    for c in chain:
        print(f"{c['config']:7d} {c['tension_N'] or 0.0:7.3f} {1e3 * c['chain_s']:23.2f} "
              f"{c['chain_s'] / 5e-3:15.2f}")
    big = [r for r in rows if r["n_elements"] == 10000]
    if big:
        print(f"\n10000 elements: {big[0]['total_s']:.2f} s (target 2 s, ratio "
              f"{big[0]['total_s'] / 2.0:.2f}); bytes/element 1000 -> 10000: "
              f"{rows[2]['bytes_per_element']:.0f} -> {big[0]['bytes_per_element']:.0f}")
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _common import write_json

    write_json("bench_modal", out)
    plot_results(out)
    return out


def plot_results(out):
    """Assembly + 10 modes time vs number of elements -> results/bench_modal.png."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _common import plot

    rows = out["scaling"]
    n = [r["n_elements"] for r in rows]
    return plot("bench_modal", {"assembly": (n, [r["assembly_s"] for r in rows]),
                                "10 modes": (n, [r["eig_s"] for r in rows]),
                                "total": (n, [r["total_s"] for r in rows])},
                xlabel="elements", ylabel="time [s]", logx=True,
                title="FE assembly and modal analysis scaling")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
