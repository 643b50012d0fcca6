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

Issue 21 (``versus_ab13dd``, key ``"ab13dd"`` in the JSON): CPU seconds
(``time.process_time``, one thread) per system of ``hinfnorm`` before this work (git
``HEAD``'s ``lti.py``, ``hinf/norm.py`` and ``hinf/_normfast.py`` when the working tree's
differ, else skipped; each system converted once to that commit's ``LTISystem``, outside
the timing), of today's ``hinfnorm``
(AB13DD start through slycot, casbeam's level test and accurate gain on top), of today's
without slycot (``own``: the modal start) and of SLICOT AB13DD through
``control.linfnorm(tol=1e-10)``, interleaved per system (best of 3 rounds of 5 calls) on
seeded random systems of order 5-60 (generators shared with tests/test_hinf_norm_fast.py in
tests/hinf_examples.py): dense, badly scaled (10^+-6 state similarity), lightly damped modal
chains (zeta 1e-4..1e-2), with and without feedthrough; per class the median time and the
median per-system ratio to AB13DD, the totals, the median ratio over all systems with
n <= 20, and the worst relative disagreement with the certified bracket
(``hinfnorm_bracket``).  Target: median per-system today / AB13DD <= 2 at n <= 20, 1e-8
accuracy.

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
from hinf_examples import random_modal, random_stable  # noqa: E402  (shared with the tests)

#: the last commit before the norm fix (issue 11)
BASELINE = "010aa53"
#: the last commit before the mixed-precision refinement of the frequency response (the
#: wide time-scale-spread closed loops of issue 11's follow-up)
PREVIOUS = "7d5bd55"


def _git_show(commit: str, path: str):
    """The text of ``path`` at git ``commit``, or None (no git, or no such file there)."""
    try:
        return subprocess.run(["git", "show", f"{commit}:{path}"], cwd=ROOT,
                              capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None


def _module(name: str, package: str, code: str, label: str):
    mod = types.ModuleType(name)
    mod.__package__ = package
    sys.modules[name] = mod      # before exec: dataclasses look their module up
    exec(compile(code, label, "exec"), mod.__dict__)
    return mod


def _baseline(commit: str = BASELINE):
    """The hinfnorm of git ``commit`` with its own lti module and (where it has one) its own
    fast path ``hinf/_normfast.py``, or None (default: the pre-fix one: Hessenberg, no
    balancing)."""
    src = {f: _git_show(commit, f"casbeam/{f}") for f in ("lti.py", "hinf/norm.py",
                                                           "hinf/_normfast.py")}
    if src["lti.py"] is None or src["hinf/norm.py"] is None:
        return None
    tag = commit.replace("~", "_").replace("^", "_")
    lti_name = f"casbeam._lti_{tag}"
    lti = _module(lti_name, "casbeam", src["lti.py"], "baseline lti.py")
    code = src["hinf/norm.py"].replace("from ..lti import", f"from {lti_name} import")
    if src["hinf/_normfast.py"] is not None:
        fast_name = f"casbeam.hinf._normfast_{tag}"
        _module(fast_name, "casbeam.hinf", src["hinf/_normfast.py"].replace(
            "from ..lti import", f"from {lti_name} import"), "baseline _normfast.py")
        code = code.replace("from ._normfast import", f"from {fast_name} import")
    fn = _module(f"casbeam.hinf._norm_{tag}", "casbeam.hinf", code, "baseline norm.py").hinfnorm
    fn.LTISystem = lti.LTISystem        # to convert the systems once, outside the timing
    return fn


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
    return random_stable(rng, n)


def _scaled(rng, g):
    return similarity_transform(g, np.diag(10.0 ** rng.uniform(-6, 6, g.nstates)))


def _modal(rng, k, zeta):
    return random_modal(rng, k, zeta, feedthrough=True)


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


def _own_start(g):
    """hinfnorm with the AB13DD start switched off (what runs without slycot)."""
    from casbeam.hinf import _normfast
    saved, _normfast._AB13DD = _normfast._AB13DD, False
    try:
        return hinfnorm(g)[0]
    finally:
        _normfast._AB13DD = saved


def versus_ab13dd(quick: bool = False) -> dict:
    """CPU of hinfnorm (before / today / today without slycot) against AB13DD, per system,
    interleaved in one run: each system's time is the best of 3 rounds of 5 calls per
    method (CPU time, ``time.process_time``)."""
    peer = _slycot()
    if peer is None:
        return {"skipped": "python-control/slycot not installed"}
    diff = subprocess.run(["git", "diff", "--quiet", "HEAD", "--", "casbeam/hinf/norm.py",
                           "casbeam/hinf/_normfast.py", "casbeam/lti.py"],
                          cwd=ROOT).returncode if (ROOT / ".git").exists() else 0
    before = _baseline("HEAD") if diff else None
    methods = {"today": lambda g: hinfnorm(g)[0], "own": _own_start, "ab13dd": peer}
    if before is not None:
        # each system converted once to the commit's own LTISystem (no validation in the loop)
        conv = {}

        def _before(g):
            if id(g) not in conv:
                conv[id(g)] = (g, before.LTISystem(g.A, g.B, g.C, g.D))
            return before(conv[id(g)][1])[0]
        methods["before"] = _before
    recs, total = [], {k: 0.0 for k in methods}
    small = {k: [] for k in methods}              # per-system ratios to AB13DD, n <= 20
    for name, systems in _ab13dd_cases(quick).items():
        refs = [hinfnorm_bracket(g).lower for g in systems]
        rec = {"case": name, "count": len(systems)}
        per = {k: [] for k in methods}
        vals = {k: [] for k in methods}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for g in systems:
                for fn in methods.values():      # warm-up
                    fn(g)
                best = {k: np.inf for k in methods}
                for _ in range(3):
                    for key, fn in methods.items():
                        t = time.process_time()
                        for _ in range(5):
                            v = fn(g)
                        best[key] = min(best[key], (time.process_time() - t) / 5)
                        if len(vals[key]) < len(per[key]) + 1:
                            vals[key].append(v)
                for key in methods:
                    per[key].append(best[key])
        for key in methods:
            t = np.array(per[key])
            rec[f"cpu_{key}"] = float(t.sum())
            rec[f"median_ms_{key}"] = float(1e3 * np.median(t))
            total[key] += float(t.sum())
            rec[f"err_{key}"] = float(max(abs(v - r) / r for v, r in zip(vals[key], refs)))
            if key != "ab13dd":
                ratio = t / np.array(per["ab13dd"])
                rec[f"median_ratio_{key}_ab13dd"] = float(np.median(ratio))
                if systems[0].nstates <= 20:
                    small[key].extend(ratio.tolist())
        rec["ratio_today_ab13dd"] = rec["cpu_today"] / rec["cpu_ab13dd"]
        if "before" in methods:
            rec["ratio_before_ab13dd"] = rec["cpu_before"] / rec["cpu_ab13dd"]
        recs.append(rec)
    out = {"records": recs, "total_cpu": total,
           "ratio_today_ab13dd": total["today"] / total["ab13dd"],
           "ratio_own_ab13dd": total["own"] / total["ab13dd"],
           "median_ratio_n_le_20": {k: float(np.median(v)) for k, v in small.items() if v},
           "timing": "CPU s (time.process_time), best of 3 x 5 calls per system, interleaved"}
    if "before" in total:
        out["ratio_before_ab13dd"] = total["before"] / total["ab13dd"]
    return out


def _print_ab13dd(res):
    if "records" not in res:
        print(f"AB13DD comparison skipped: {res.get('skipped')}")
        return
    keys = ("before", "today", "own", "ab13dd")
    rows = [[r["case"], r["count"],
             *(f"{r[f'median_ms_{k}']:.3f}" if f"median_ms_{k}" in r else "-" for k in keys),
             *(f"{r[f'median_ratio_{k}_ab13dd']:.2f}" if f"median_ratio_{k}_ab13dd" in r
               else "-" for k in ("before", "today", "own")),
             *(f"{r[f'err_{k}']:.1e}" if f"err_{k}" in r else "-" for k in keys)]
            for r in res["records"]]
    print(table(rows, ["case", "k", "before ms", "today ms", "own ms", "AB13DD ms",
                       "before/AB", "today/AB", "own/AB", "err before", "err today",
                       "err own", "err AB13DD"]))
    t = res["total_cpu"]
    print("total CPU s: " + ", ".join(f"{k} {v:.3f}" for k, v in t.items())
          + f"; today/AB13DD {res['ratio_today_ab13dd']:.2f}, own/AB13DD "
          f"{res['ratio_own_ab13dd']:.2f}"
          + (f", before/AB13DD {res['ratio_before_ab13dd']:.2f}" if "ratio_before_ab13dd"
             in res else ""))
    print("median per-system ratio to AB13DD, n <= 20: " + ", ".join(
        f"{k} {v:.2f}" for k, v in res["median_ratio_n_le_20"].items()))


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
