"""Benchmark of casbeam.hinfnorm: speed and accuracy against the pre-fix version ("today").

Cases (seeded): dense random systems of order 10, 40, 80 (2 inputs, 2 outputs), the same
after a 10^+-6 diagonal state similarity (the issue's failure: "5761.6 instead of 183.894"),
lightly damped modal chains (zeta = 1e-6, order 20), and the closed loop of a regularised
near-singular COMPleib design (IH, order 42, ||H|| ~ 1e8: the Hamiltonian is unreliable).

Columns: median wall time of the pre-fix ``hinfnorm`` (loaded from git commit ``BASELINE``
with its own ``lti.freqresp``; skipped when git history is unavailable), of today's
``hinfnorm`` (fast path, used to verify syntheses) and of ``hinfnorm_bracket`` (certified),
and of slycot's ab13dd via ``control.linfnorm`` when installed; the worst relative error
of each against an accuracy reference: the independent grid + golden-section + Hamiltonian
norm of ``tests/_hinf_reference.py`` for orders <= 42, the certified bracket above.

Targets (issue 11): 1e-8 relative accuracy on scaled, lightly damped and MIMO systems; no
slower than today (scaled systems: no slower than 2x today).

Issue 21 (``versus_ab13dd``, key ``"ab13dd"`` in the JSON): total CPU seconds
(``time.process_time``, one thread) of ``hinfnorm`` before this work (git ``HEAD`` when the
working tree differs from it, else skipped), of today's ``hinfnorm`` and of SLICOT AB13DD
through ``control.linfnorm(tol=1e-10)``, measured interleaved in the same run (best of 3
passes per class) on seeded random systems of order 5-60: dense, badly scaled (10^+-6
state similarity), lightly damped modal chains (zeta 1e-4..1e-2), with and without
feedthrough; plus the worst relative disagreement with the certified bracket
(``hinfnorm_bracket``).  Target: today / AB13DD <= 2 at 1e-8 accuracy.

Run: ``python benchmarks/bench_hinfnorm.py [--quick] [--ab13dd-only]``; writes
``benchmarks/results/bench_hinfnorm.json`` and ``.png``.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import time
import types
import warnings
from pathlib import Path

import numpy as np
from _common import median_time, plot, table, write_json

from casbeam.hinf import hinfnorm
from casbeam.hinf.norm import hinfnorm_bracket
from casbeam.lti import LTISystem, similarity_transform

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from _hinf_reference import Reference  # noqa: E402

#: the last commit before the norm fix (issue 11)
BASELINE = "010aa53"
#: the last commit before the mixed-precision refinement of the frequency response (the
#: wide time-scale-spread closed loops of issue 11's follow-up)
PREVIOUS = "7d5bd55"


def _baseline(commit: str = BASELINE):
    """The hinfnorm of git ``commit`` with its own lti module, or None (default: the pre-fix
    one: Hessenberg, no balancing)."""
    try:
        src = {f: subprocess.run(["git", "show", f"{commit}:casbeam/{f}"], cwd=ROOT,
                                 capture_output=True, text=True, check=True).stdout
               for f in ("lti.py", "hinf/norm.py")}
    except (OSError, subprocess.CalledProcessError):
        return None
    lti = types.ModuleType(f"casbeam._lti_{commit}")
    lti.__package__ = "casbeam"
    sys.modules[lti.__name__] = lti      # before exec: dataclasses look their module up
    exec(compile(src["lti.py"], "baseline lti.py", "exec"), lti.__dict__)
    norm = types.ModuleType(f"casbeam.hinf._norm_{commit}")
    norm.__package__ = "casbeam.hinf"
    code = src["hinf/norm.py"].replace("from ..lti import", f"from casbeam._lti_{commit} import")
    sys.modules[norm.__name__] = norm
    exec(compile(code, "baseline norm.py", "exec"), norm.__dict__)
    return norm.hinfnorm


def _slycot():
    if importlib.util.find_spec("control") is None or importlib.util.find_spec("slycot") is None:
        return None
    import control

    def ab13dd(g):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return float(control.linfnorm(control.ss(g.A, g.B, g.C, g.D), tol=1e-10)[0])
    return ab13dd


def _dense(rng, n):
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + rng.uniform(0.05, 1.0)) * np.eye(n)
    return LTISystem(A, rng.standard_normal((n, 2)), rng.standard_normal((2, n)), np.zeros((2, 2)))


def _scaled(rng, g):
    return similarity_transform(g, np.diag(10.0 ** rng.uniform(-6, 6, g.nstates)))


def _modal(rng, k, zeta):
    wn = np.sort(rng.uniform(1.0, 100.0, k))
    A = np.zeros((2 * k, 2 * k))
    for i, w in enumerate(wn):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[-zeta * w, w], [-w, -zeta * w]]
    return LTISystem(A, rng.standard_normal((2 * k, 2)), rng.standard_normal((2, 2 * k)),
                     rng.standard_normal((2, 2)))


def _ih_closed_loop():
    import _compleib  # the LMI work's loader (tests/_compleib.py)
    from casbeam.hinf import hinfsyn_riccati
    from casbeam.lti import lft
    P, ny, nu = _compleib.load("IH")
    r = hinfsyn_riccati(P, ny, nu, regularize="auto")
    return lft(P, r.controller, ny, nu)


def cases(quick: bool):
    rng = np.random.default_rng(2026)
    count = 3 if quick else 6
    out = {}
    for n in ((10, 40) if quick else (10, 40, 80)):
        base = [_dense(rng, n) for _ in range(count)]
        out[f"dense n={n}"] = base
        out[f"scaled n={n}"] = [_scaled(rng, g) for g in base]
    out["zeta=1e-6 n=20"] = [_modal(rng, 10, 1e-6) for _ in range(count)]
    try:
        out["IH closed loop n=42"] = [_ih_closed_loop()]
    except Exception as exc:            # the loader lives in another work item's file
        print(f"(IH closed loop skipped: {exc})")
    return out


def run(quick: bool = False) -> dict:
    old, prev, peer = _baseline(), _baseline(PREVIOUS), _slycot()
    recs = []
    for name, systems in cases(quick).items():
        refs = []
        for g in systems:
            if g.nstates <= 42:
                refs.append(Reference(g.A, g.B, g.C, g.D).norm()[0])
            else:
                refs.append(hinfnorm_bracket(g).lower)
        rec = {"case": name, "count": len(systems), "order": systems[0].nstates,
               "reference": "independent" if systems[0].nstates <= 42 else "certified bracket"}
        methods = {"new": lambda g: hinfnorm(g)[0], "bracket": lambda g: hinfnorm_bracket(g).lower}
        if old is not None:
            methods["old"] = lambda g: old((g.A, g.B, g.C, g.D))[0]
        if prev is not None:
            methods["prev"] = lambda g: prev((g.A, g.B, g.C, g.D))[0]
        if peer is not None:
            methods["slycot"] = peer
        for key, fn in methods.items():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                vals = [fn(g) for g in systems]
                t = median_time(lambda: [fn(g) for g in systems], repeat=3, min_time=0.02)
            rec[f"time_{key}"] = t / len(systems)
            rec[f"err_{key}"] = float(max(abs(v - r) / r for v, r in zip(vals, refs)))
        if "time_old" in rec:
            rec["speed_ratio_new_over_old"] = rec["time_new"] / rec["time_old"]
        if "time_prev" in rec:
            rec["speed_ratio_new_over_prev"] = rec["time_new"] / rec["time_prev"]
        recs.append(rec)
    return {"baseline_commit": BASELINE, "previous_commit": PREVIOUS, "records": recs}


def _ab13dd_cases(quick: bool):
    rng = np.random.default_rng(21)
    per = 3 if quick else 10
    out = {}
    for n in (5, 10, 20, 40, 60):
        dense = []
        for i in range(per):
            g = _dense(rng, n)
            if i % 2:
                g = LTISystem(g.A, g.B, g.C, rng.standard_normal((2, 2)))
            dense.append(g)
        out[f"dense n={n}"] = dense
        out[f"scaled n={n}"] = [_scaled(rng, g) for g in dense]
        out[f"damped n={n}"] = [_modal(rng, max(n // 2, 1), float(10.0 ** rng.uniform(-4, -2)))
                                for _ in range(per)]
    return out


def versus_ab13dd(quick: bool = False) -> dict:
    """CPU of hinfnorm (before / today) against AB13DD, interleaved in one run."""
    peer = _slycot()
    if peer is None:
        return {"skipped": "python-control/slycot not installed"}
    diff = subprocess.run(["git", "diff", "--quiet", "HEAD", "--", "casbeam/hinf/norm.py",
                           "casbeam/lti.py"], cwd=ROOT).returncode if (ROOT / ".git").exists() else 0
    before = _baseline("HEAD") if diff else None
    methods = {"today": lambda g: hinfnorm(g)[0], "ab13dd": peer}
    if before is not None:
        methods["before"] = lambda g: before((g.A, g.B, g.C, g.D))[0]
    recs, total = [], {k: 0.0 for k in methods}
    for name, systems in _ab13dd_cases(quick).items():
        refs = [hinfnorm_bracket(g).lower for g in systems]
        rec = {"case": name, "count": len(systems)}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for fn in methods.values():          # warm-up
                fn(systems[0])
            best = {k: np.inf for k in methods}
            vals = {}
            for _ in range(3):
                for key, fn in methods.items():
                    t = time.process_time()
                    vals[key] = [fn(g) for g in systems]
                    best[key] = min(best[key], time.process_time() - t)
        for key in methods:
            rec[f"cpu_{key}"] = best[key]
            total[key] += best[key]
            rec[f"err_{key}"] = float(max(abs(v - r) / r for v, r in zip(vals[key], refs)))
        rec["ratio_today_ab13dd"] = best["today"] / best["ab13dd"]
        if "before" in methods:
            rec["ratio_before_ab13dd"] = best["before"] / best["ab13dd"]
        recs.append(rec)
    out = {"records": recs, "total_cpu": total,
           "ratio_today_ab13dd": total["today"] / total["ab13dd"]}
    if "before" in total:
        out["ratio_before_ab13dd"] = total["before"] / total["ab13dd"]
    return out


def _print_ab13dd(res):
    if "records" not in res:
        print(f"AB13DD comparison skipped: {res.get('skipped')}")
        return
    rows = [[r["case"], r["count"], *(f"{1e3 * r[k] / r['count']:.3f}" if k in r else "-"
                                      for k in ("cpu_before", "cpu_today", "cpu_ab13dd")),
             *(f"{r[k]:.2f}" if k in r else "-" for k in ("ratio_before_ab13dd",
                                                          "ratio_today_ab13dd")),
             *(f"{r[k]:.1e}" if k in r else "-" for k in ("err_before", "err_today",
                                                          "err_ab13dd"))]
            for r in res["records"]]
    print(table(rows, ["case", "k", "before ms", "today ms", "AB13DD ms", "before/AB",
                       "today/AB", "err before", "err today", "err AB13DD"]))
    t = res["total_cpu"]
    print("total CPU s: " + ", ".join(f"{k} {v:.3f}" for k, v in t.items())
          + f"; today/AB13DD {res['ratio_today_ab13dd']:.2f}"
          + (f", before/AB13DD {res['ratio_before_ab13dd']:.2f}" if "ratio_before_ab13dd"
             in res else ""))


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    ab = versus_ab13dd(quick="--quick" in argv)
    _print_ab13dd(ab)
    if "--ab13dd-only" in argv:          # keep the other records of the last full run
        import json
        from _common import RESULTS
        path = RESULTS / "bench_hinfnorm.json"
        old = json.loads(path.read_text()) if path.exists() else {}
        old.pop("machine", None)
        write_json("bench_hinfnorm", {**old, "ab13dd": ab})
        return {"ab13dd": ab}
    res = run(quick="--quick" in argv)
    res["ab13dd"] = ab
    rows = []
    for r in res["records"]:
        rows.append([r["case"], r["count"],
                     *(f"{1e3 * r[k]:.2f}" if k in r else "-" for k in
                       ("time_old", "time_new", "time_bracket", "time_slycot")),
                     *(f"{r[k]:.2f}" if k in r else "-" for k in
                       ("speed_ratio_new_over_old", "speed_ratio_new_over_prev")),
                     *(f"{r[k]:.1e}" if k in r else "-" for k in
                       ("err_old", "err_prev", "err_new", "err_bracket", "err_slycot"))])
    print(table(rows, ["case", "k", "old ms", "new ms", "bracket ms", "slycot ms", "new/old",
                       "new/prev", "err old", "err prev", "err new", "err bracket",
                       "err slycot"]))
    write_json("bench_hinfnorm", res)
    recs = res["records"]
    series = {}
    for key, label in (("err_old", "pre-fix hinfnorm"), ("err_new", "hinfnorm"),
                       ("err_slycot", "slycot ab13dd")):
        if all(key in r for r in recs):
            series[label] = (list(range(len(recs))), [max(r[key], 1e-17) for r in recs])
    if series:
        plot("bench_hinfnorm", series, xlabel="case: " + ", ".join(
            f"{i} {r['case']}" for i, r in enumerate(recs)), ylabel="worst relative error",
            logy=True, title="hinfnorm accuracy (1e-17 = exact)")
    return res


if __name__ == "__main__":
    main()
