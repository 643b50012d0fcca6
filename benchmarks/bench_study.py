"""Cost of one study point, stage by stage: the old code path vs this one vs a minimal floor.

A *study point* (issue 13) is what :func:`casbeam.parameter_study` does per parameter value:
a warm static solve, the FE assembly on the deformed shape (10 elements), 10 modes with all
post-processing, and the exact tension sensitivities of all 10 frequencies.  Each stage is
timed here through the public API (so the same script measures an older checkout, run in a
subprocess with ``--old REV``) and against a *floor*: a minimal implementation of the same
physics written below (dense assembly, Gauss-integrated taper, dense ``eigh``, complex-step
dK, eigenvalue derivatives) that shares no code with casbeam and is checked to agree with it.
The statics floor is the bare CasADi Newton on the same mesh from the same start (NumPy
buffers, no error estimate, stability check or solution object); the sweep row is the
100-point tension sweep 0..5 N with the branch check, its floor the bare Newton calls from
each previous point.

Also: the largest FE model (10,000 elements, or ``MAX_ELEMENTS`` where the code caps it:
assembly, eigen, sensitivities), the overhead of the ``_threads.limited`` decorator, and a
100-point study serial / 2 processes / dask LocalCluster with the default chunking.

Issue 21 and 22 rows, printed next to their floors and written to the JSON under
``new.targets``: the warm solve against the bare Newton measured in alternating batches
(target ratio <= 1.5 and <= 0.45 ms), the first solve of the paper's mesh in a new process
against a cold solve on a mesh already built (target < 10 ms), and ``import casbeam``
against numpy + scipy.linalg/sparse + casadi (target <= 0.6 CPU-s; see also
``bench_import.py``).  The first solve is also split into its parts in fresh processes
(the BLAS thread-pool scan of the first casbeam call, the mesh's CasADi build, the solve)
and set against the alternative of a persistent cache of the mesh's functions: their
CasADi serialization loaded in a new process (``new.cold_start``).  The opt-in compiled
cache (``CASBEAM_COMPILE=1``): the first solve of the paper's mesh in a new process with
the mesh's cold library cached against the default, processes alternating
(``new.cold_cache``; with the first warm re-solve after it in the same processes), and
the warm re-solve against the bare Newton with its compiled function
(``new.compiled_warm``); ``--cold-cache`` measures these rows alone (with the
default warm re-solve, ``new.warm_default``) and merges them into the existing JSON.

Usage: python benchmarks/bench_study.py [--quick] [--old REV] [--cold-cache]
Writes benchmarks/results/bench_study.json and bench_study.png.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import scipy.linalg as sla

HERE = Path(__file__).resolve().parent


# ------------------------------------------------------------------ floor (shares no casbeam code)
def _floor_matrices(X, s, d_root, d_tip, L, E, rho, nu, m_tip, k_c, ground):
    """Dense K, M (clamped root) of straight 3D Hermite/linear beam elements on nodes X.

    Written for speed with the fewest numpy calls, vectorised over elements and Gauss points;
    complex-safe (complex-step derivatives).
    """
    xg, wg = _FLOOR_GAUSS
    ne = X.shape[0] - 1
    d = X[1:] - X[:-1]
    Le = np.sqrt((d * d).sum(1))
    e1 = d / Le[:, None]
    e2 = np.stack([-e1[:, 1], e1[:, 0], 0 * e1[:, 0]], 1)          # z x e1
    e2 = e2 / np.sqrt((e2 * e2).sum(1))[:, None]
    e3 = np.stack([e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1],
                   e1[:, 2] * e2[:, 0] - e1[:, 0] * e2[:, 2],
                   e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]], 1)
    R = np.stack([e1, e2, e3], 2)
    sg = s[:-1, None] + xg[None, :] * (s[1:] - s[:-1])[:, None]
    D = d_root + (d_tip - d_root) * sg / L
    A, I = np.pi * D**2 / 4, np.pi * D**4 / 64
    G = E / (2 * (1 + nu))
    Lc = Le[:, None]
    x = xg[None, :]
    z = 0 * Lc * x
    H = [1 - 3 * x**2 + 2 * x**3 + z, Lc * (x - 2 * x**2 + x**3), 3 * x**2 - 2 * x**3 + z,
         Lc * (x**3 - x**2)]
    B2 = [(12 * x - 6) / Lc**2, (6 * x - 4) / Lc, (6 - 12 * x) / Lc**2, (6 * x - 2) / Lc]
    dt = np.result_type(X, E, d_root, complex if np.iscomplexobj(ground) else float)
    Bk = np.zeros((ne, 5, 4, 12), dt)
    Bm = np.zeros((ne, 5, 4, 12), dt)
    Bk[:, :, 0, 0], Bk[:, :, 0, 6] = -1 / Lc + z, 1 / Lc + z
    Bk[:, :, 1, 3], Bk[:, :, 1, 9] = -1 / Lc + z, 1 / Lc + z
    Bm[:, :, 0, 0], Bm[:, :, 0, 6] = 1 - x + z, x + z
    Bm[:, :, 3, 3], Bm[:, :, 3, 9] = 1 - x + z, x + z
    for k, (i2, i3, sg3) in enumerate(zip((1, 5, 7, 11), (2, 4, 8, 10), (1, -1, 1, -1))):
        Bk[:, :, 2, i2], Bk[:, :, 3, i3] = B2[k], sg3 * B2[k]
        Bm[:, :, 1, i2], Bm[:, :, 2, i3] = H[k], sg3 * H[k]
    wL = wg[None, :] * Lc
    ck = np.stack([E * A, 2 * G * I, E * I, E * I], 2) * wL[..., None]
    cm = np.stack([rho * A, rho * A, rho * A, 2 * rho * I], 2) * wL[..., None]
    ke = np.einsum("egri,egr,egrj->eij", Bk, ck, Bk, optimize=True)
    me = np.einsum("egri,egr,egrj->eij", Bm, cm, Bm, optimize=True)
    T = np.zeros((ne, 12, 12), dt)
    for b in range(4):
        T[:, 3 * b:3 * b + 3, 3 * b:3 * b + 3] = R
    ke = T @ ke @ T.transpose(0, 2, 1)
    me = T @ me @ T.transpose(0, 2, 1)
    n = 6 * (ne + 1)
    K = np.zeros((n, n), dt)
    M = np.zeros((n, n), dt)
    for e in range(ne):
        K[6 * e:6 * e + 12, 6 * e:6 * e + 12] += ke[e]
        M[6 * e:6 * e + 12, 6 * e:6 * e + 12] += me[e]
    t = slice(6 * ne, 6 * ne + 3)
    M[t, t] += m_tip * np.eye(3)
    dg = ground - X[-1]
    eg = dg / np.sqrt(dg @ dg)
    K[t, t] += k_c * np.outer(eg, eg)
    return K[6:, 6:], M[6:, 6:]


_FLOOR_GAUSS = tuple(a * 0.5 + b for a, b in zip(np.polynomial.legendre.leggauss(5),
                                                    (0.5, 0.0)))


def _floor_point(beam, X, s, dX, m_tip, k_c, ground):
    """Floor study point after the statics: assemble, eigh, complex-step dK/dT, d lambda."""
    args = (beam.d_root, beam.d_tip, beam.length, beam.E, beam.rho, beam.nu, m_tip, k_c, ground)
    K, M = _floor_matrices(X, s, *args)
    lam, phi = sla.eigh(K, M, subset_by_index=(0, 9))
    h = 1e-30
    Kc, Mc = _floor_matrices(X + 1j * h * dX, s, *args)
    dK, dM = Kc.imag / h, Mc.imag / h
    dlam = np.einsum("ij,ij->j", phi, dK @ phi) - lam * np.einsum("ij,ij->j", phi, dM @ phi)
    return lam, dlam


# ------------------------------------------------------------------ timing helpers
def _batch(fn, min_time):
    """Calls per timed batch so that one batch lasts at least ``min_time`` CPU-s."""
    fn()
    n = 1
    while True:
        t = time.process_time()
        for _ in range(n):
            fn()
        if time.process_time() - t >= min_time or n >= 4096:
            return n
        n *= 2


def _median(fn, repeat=7, min_time=0.05):
    n = _batch(fn, min_time)
    out = []
    for _ in range(repeat):
        t = time.process_time()
        for _ in range(n):
            fn()
        out.append((time.process_time() - t) / n)
    return float(np.median(out))


def _interleaved(fn, floor, rounds=15, min_time=0.02):
    """(median of fn, median of floor, median of the per-round ratio) [s]: the two measured
    in alternating batches, so that a load change on the shared machine hits both alike."""
    floor()
    n = _batch(fn, min_time)
    a, b = [], []
    for _ in range(rounds):
        for f, out in ((fn, a), (floor, b)):
            t = time.process_time()
            for _ in range(n):
                f()
            out.append((time.process_time() - t) / n)
    return (float(np.median(a)), float(np.median(b)),
            float(np.median(np.array(a) / np.array(b))))


_FIRST_SOLVE = r"""
import json, resource, sys, time
import casbeam as cb
from casbeam import paper
t = time.process_time()
cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS)
first = time.process_time() - t
t = time.process_time()
cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(3), tip_mass=paper.TIP_MASS)
print(json.dumps({"first": first, "built": time.process_time() - t}))
"""

_IMPORT = r"""
import json, resource
import {mod}
r = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({{"cpu": r.ru_utime + r.ru_stime}}))
"""


_COMPILED_WARM = r"""
import json, sys, time
sys.path.insert(0, sys.argv[1])
from bench_study import _interleaved, _newton_start
import casbeam as cb
from casbeam import paper
from casbeam.elastica import _warm
beam, cable = paper.TABLE1_BEAM, paper.cable(2)
base = cb.solve_elastica(beam, cable=cable, tip_mass=paper.TIP_MASS)
c2 = cable.replace(tension=cable.tension + 0.01)
warm = lambda: cb.solve_elastica(beam, cable=c2, tip_mass=paper.TIP_MASS, initial=base)
st = warm()
fn = _warm.warm_function(base._impl.prob, 2)
t0 = time.time()
while not fn.compiled and time.time() - t0 < 300:     # the background compile
    time.sleep(0.5)
    fn._next_check = 0.0
    fn.try_compiled()
prob = base._impl.prob
z, p = _newton_start(prob, base._impl.w), st._impl.p
a, b, r = _interleaved(warm, lambda: prob._rf_num(z, p))
print(json.dumps({"compiled": fn.compiled, "compile_wait_s": time.time() - t0,
                  "warm": a, "floor": b, "ratio": r}))
"""


def compiled_warm() -> dict:
    """The warm solve with the opt-in compiled cache (``CASBEAM_COMPILE=1``, a temporary
    ``CASBEAM_CACHE_DIR``), against the same bare Newton, in a fresh process."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "PYTHONPATH": str(HERE.parent), "OPENBLAS_NUM_THREADS": "1",
               "CASBEAM_COMPILE": "1", "CASBEAM_CACHE_DIR": tmp}
        res = subprocess.run([sys.executable, "-c", _COMPILED_WARM, str(HERE)], env=env,
                             cwd=str(HERE.parent), capture_output=True, text=True)
        if res.returncode:
            return {"error": res.stderr[-500:]}
        return json.loads(res.stdout.strip().splitlines()[-1])


_FILL_CACHE = r"""
import json, time
import casbeam as cb
from casbeam import paper
from casbeam.elastica import _store
t = time.process_time()
sol = cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS)
first = time.process_time() - t
c2 = paper.cable(2, tension=paper.cable(2).tension + 0.01)
cb.solve_elastica(paper.TABLE1_BEAM, cable=c2, tip_mass=paper.TIP_MASS, initial=sol)
t0 = time.time()
for c in _store._children:
    c.wait()
print(json.dumps({"first": first, "compile_wait_s": time.time() - t0}))
"""

_FIRST_SOLVE_CACHE = r"""
import gc, json, sys, time
import casbeam as cb
from casbeam import paper
if sys.argv[1] == "collected":
    gc.collect()
t = time.process_time()
sol = cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS)
first = time.process_time() - t
prob = sol._impl.prob
cold_sx = not prob.__dict__.get("_deferred", False)
# the first warm re-solve (a study's next point): the one-call warm function
c2 = paper.cable(2, tension=paper.cable(2).tension + 0.01)
t = time.process_time()
ws = cb.solve_elastica(paper.TABLE1_BEAM, cable=c2, tip_mass=paper.TIP_MASS, initial=sol)
warm = time.process_time() - t
print(json.dumps({"first": first, "compiled": prob.__dict__.get("_cold") is not None,
                  "sx_built": cold_sx, "warm": warm,
                  "warm_sx_built": not prob.__dict__.get("_deferred", False),
                  "w": sol._impl.w.tolist(), "w_warm": ws._impl.w.tolist(),
                  "iterations": sol.stats["iterations"],
                  "warm_iterations": ws.stats["iterations"]}))
"""


def cold_cache(runs: int = 7) -> dict:
    """The first solve of the paper's mesh in a new process with the opt-in compiled cache
    (``CASBEAM_COMPILE=1``, a temporary ``CASBEAM_CACHE_DIR`` filled by a first process and
    its background compile) against the default (no cache), processes alternating; CPU
    time of the ``solve_elastica`` call (import excluded), medians and minima of ``runs``.

    Twice: as imported, and after a ``gc.collect()`` following the import: a new process's
    first full garbage collection (about 46,000 objects after ``import casbeam``, 18-23 ms)
    falls into whatever call allocates next, here usually the first solve, on either path.
    Each process then runs the first warm re-solve (the tension 0.01 N higher, warm-started
    from that solution, as a study's next point): with the cache it loads the compiled warm
    function and still builds no SX problem (``cached_runs_sx_built_by_warm``).  Also: the
    first solve that schedules the compiles (an empty cache, the VM path plus the code
    generation, then a warm solve that schedules the warm function's) and their wall time."""
    import tempfile

    env = {k: v for k, v in os.environ.items() if k not in ("CASBEAM_COMPILE", "CC")}
    env.update(PYTHONPATH=str(HERE.parent), OPENBLAS_NUM_THREADS="1")

    def run(code, extra, *args):
        res = subprocess.run([sys.executable, "-c", code, *args], env={**env, **extra},
                             cwd=str(HERE.parent), check=True, capture_output=True, text=True)
        return json.loads(res.stdout.strip().splitlines()[-1])

    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        on = {"CASBEAM_COMPILE": "1", "CASBEAM_CACHE_DIR": tmp}
        fill = run(_FILL_CACHE, on)
        out["first_solve_scheduling_compile_ms"] = 1e3 * fill["first"]
        out["compile_wait_s"] = fill["compile_wait_s"]
        for mode in ("as_imported", "collected"):
            cached, default = [], []
            for _ in range(runs):
                cached.append(run(_FIRST_SOLVE_CACHE, on, mode))
                default.append(run(_FIRST_SOLVE_CACHE, {}, mode))
            dev = max(float(np.max(np.abs(np.subtract(c[k], d[k]))))
                      for c, d in zip(cached, default) for k in ("w", "w_warm"))
            out[mode] = {
                "cached_ms_median": 1e3 * float(np.median([c["first"] for c in cached])),
                "cached_ms_min": 1e3 * min(c["first"] for c in cached),
                "default_ms_median": 1e3 * float(np.median([d["first"] for d in default])),
                "default_ms_min": 1e3 * min(d["first"] for d in default),
                "cached_runs_compiled": sum(c["compiled"] for c in cached),
                "cached_runs_sx_built": sum(c["sx_built"] for c in cached),
                "warm_cached_ms_median": 1e3 * float(np.median([c["warm"] for c in cached])),
                "warm_cached_ms_min": 1e3 * min(c["warm"] for c in cached),
                "warm_default_ms_median": 1e3 * float(np.median([d["warm"] for d in default])),
                "warm_default_ms_min": 1e3 * min(d["warm"] for d in default),
                "cached_runs_sx_built_by_warm": sum(c["warm_sx_built"] for c in cached),
                "same_iterations": all(c["iterations"] == d["iterations"] and
                                       c["warm_iterations"] == d["warm_iterations"]
                                       for c, d in zip(cached, default)),
                "max_abs_dev_w": dev, "runs": runs}
    return out


def cold_cache_rows(cc: dict) -> list:
    """Table rows (label, cached ms, default ms, ratio) of :func:`cold_cache`."""
    rows = []
    for mode, label in (("as_imported", "as imported"),
                        ("collected", "after gc.collect() following the import")):
        r = cc[mode]
        rows.append((f"first solve, new process, {label} (median)",
                     f"{r['cached_ms_median']:.1f}", f"{r['default_ms_median']:.1f}",
                     f"{r['default_ms_median'] / r['cached_ms_median']:.1f}"))
        rows.append((f"first solve, new process, {label} (min)", f"{r['cached_ms_min']:.1f}",
                     f"{r['default_ms_min']:.1f}",
                     f"{r['default_ms_min'] / r['cached_ms_min']:.1f}"))
        if "warm_cached_ms_median" in r:
            rows.append((f"first warm re-solve after it, {label} (median)",
                         f"{r['warm_cached_ms_median']:.1f}",
                         f"{r['warm_default_ms_median']:.1f}",
                         f"{r['warm_default_ms_median'] / r['warm_cached_ms_median']:.1f}"))
            rows.append((f"first warm re-solve after it, {label} (min)",
                         f"{r['warm_cached_ms_min']:.1f}", f"{r['warm_default_ms_min']:.1f}",
                         f"{r['warm_default_ms_min'] / r['warm_cached_ms_min']:.1f}"))
    return rows


def startup(runs: int = 5, old_tree: Path | None = None) -> dict:
    """New-process costs: the first solve of the paper's mesh (its build included) against a
    cold solve on a mesh already built, and ``import casbeam`` against numpy + scipy.linalg /
    sparse + casadi (CPU seconds, medians of ``runs`` fresh interpreters; bytecode cached).
    With ``old_tree`` the first solve of that checkout is measured too, its processes
    alternating with this one's (``first_solve_new_process_old``)."""
    import tempfile

    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env.update(PYTHONPATH=str(HERE.parent), OPENBLAS_NUM_THREADS="1")

    def run(code, tree=HERE.parent):
        res = subprocess.run([sys.executable, "-c", code], env={**env, "PYTHONPATH": str(tree)},
                             cwd=str(tree), check=True, capture_output=True, text=True)
        return json.loads(res.stdout.strip().splitlines()[-1])

    with tempfile.TemporaryDirectory() as tmp:
        env["PYTHONPYCACHEPREFIX"] = tmp
        run(_IMPORT.format(mod="casbeam"))
        if old_tree is not None:
            run(_IMPORT.format(mod="casbeam"), old_tree)
        first, first_old = [], []
        for _ in range(runs):
            first.append(run(_FIRST_SOLVE))
            if old_tree is not None:
                first_old.append(run(_FIRST_SOLVE, old_tree))
        imp = [run(_IMPORT.format(mod="casbeam"))["cpu"] for _ in range(runs)]
        base = [run(_IMPORT.format(mod="numpy, scipy.linalg, scipy.sparse, casadi"))["cpu"]
                for _ in range(runs)]
    out = {"first_solve_new_process": float(np.median([f["first"] for f in first])),
           "cold_solve_built_mesh": float(np.median([f["built"] for f in first])),
           "import_casbeam": float(np.median(imp)),
           "import_floor": float(np.median(base))}
    if first_old:
        out["first_solve_new_process_old"] = float(np.median([f["first"] for f in first_old]))
    return out


_COLD_PARTS = r"""
import json, time
import casbeam as cb
from casbeam import _threads, paper
from casbeam.elastica import _collocation
t = time.process_time()
_threads._blas_libs()                       # threadpoolctl: import and library scan
t1 = time.process_time()
prob = _collocation.problem(paper.TABLE1_BEAM, True, 8, 5, "legendre", 1.6, "newton", 1e-10, 30)
t2 = time.process_time()
cb.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=paper.TIP_MASS)
t3 = time.process_time()
print(json.dumps({"blas_scan": t1 - t, "build_mesh": t2 - t1, "solve_on_built_mesh": t3 - t2}))
"""

#: the functions a cold solve evaluates (root finder, expansion, residual, tangent, adjoint):
#: what a persistent cache would hold.  The warm path's (``gz``, ``_jac_gz``,
#: ``_hess_parts_fn``) are built on first use since issue 21, outside the timed build
_SERIALIZED = ("g", "res_norm", "expand", "rf_short", "tangent_fn", "adjoint_fn")

_SERIALIZE = r"""
import json, sys, time
import casadi as ca
from casbeam import paper
from casbeam.elastica import _collocation
t = time.process_time()
prob = _collocation.problem(paper.TABLE1_BEAM, True, 8, 5, "legendre", 1.6, "newton", 1e-10, 30)
build = time.process_time() - t
names = sys.argv[2].split(",")
fs = ca.FileSerializer(sys.argv[1])
for n in names:
    fs.pack(getattr(prob, n))
del fs
print(json.dumps({"build": build}))
"""

_DESERIALIZE = r"""
import json, os, sys, time
import casadi as ca
import casbeam
t = time.process_time()
fd = ca.FileDeserializer(sys.argv[1])
fns = [fd.unpack() for _ in sys.argv[2].split(",")]
print(json.dumps({"deserialize": time.process_time() - t, "bytes": os.path.getsize(sys.argv[1])}))
"""


def cold_start(runs: int = 3) -> dict:
    """Where the first solve of the paper's mesh in a new process goes (CPU s, medians of
    fresh interpreters): the BLAS thread-pool scan of the first casbeam call, the mesh's
    CasADi build, and the solve itself; and the alternative of a persistent cache of the
    mesh's functions: CasADi's own serialization (``FileSerializer``, binary, root finder
    included) of what the build makes, loaded in a fresh process."""
    import tempfile

    env = {**os.environ, "PYTHONPATH": str(HERE.parent), "OPENBLAS_NUM_THREADS": "1"}

    def run(code, *args):
        res = subprocess.run([sys.executable, "-c", code, *args], env=env, check=True,
                             cwd=str(HERE.parent), capture_output=True, text=True)
        return json.loads(res.stdout.strip().splitlines()[-1])

    parts = [run(_COLD_PARTS) for _ in range(runs)]
    out = {k: float(np.median([r[k] for r in parts])) for k in parts[0]}
    names = ",".join(_SERIALIZED)
    with tempfile.TemporaryDirectory() as tmp:
        path = str(Path(tmp) / "mesh.casadi")
        out["build_serialized_set"] = float(np.median([run(_SERIALIZE, path, names)["build"]
                                                       for _ in range(runs)]))
        des = [run(_DESERIALIZE, path, names) for _ in range(runs)]
    out["deserialize_serialized_set"] = float(np.median([d["deserialize"] for d in des]))
    out["serialized_bytes"] = des[0]["bytes"]
    out["serialized_functions"] = list(_SERIALIZED)
    return out


def _forget(st):
    # benchmark only: drop the static derivative caches so every call pays for it
    getattr(st, "_cache", {}).clear()
    impl = getattr(st, "_impl", None)
    if impl is not None and hasattr(impl, "_dw"):
        if isinstance(impl._dw, dict):
            impl._dw.clear()
        else:
            impl._dw = None
    if impl is not None and hasattr(impl, "_fac"):
        impl._fac = None
    for name in ("_deriv_cache", "_derivative_cache"):
        c = getattr(st, name, None)
        if isinstance(c, dict):
            c.clear()


def _newton_start(prob, w):
    # the root finder's unknowns: the condensed vector since the condensed Newton (its
    # entries of w), the full vector before
    idx = getattr(prob, "z_idx", None)
    return w if idx is None else w[idx]


def _static_derivative(st, s):
    if hasattr(type(st), "derivative_at"):
        return st.derivative_at("tension", s)
    return st.sensitivity("tension").evaluate(s)


def _paper_warm():
    """The paper rod's config-2 statics and the warm re-solve every row times: 0.01 N more
    tension, started from it."""
    import casbeam as cb
    from casbeam import paper

    beam, cable = paper.TABLE1_BEAM, paper.cable(2)
    base = cb.solve_elastica(beam, cable=cable, tip_mass=paper.TIP_MASS)
    cab2 = cable.replace(tension=cable.tension + 0.01)

    def warm():
        return cb.solve_elastica(beam, cable=cab2, tip_mass=paper.TIP_MASS, initial=base)

    return base, warm


def measure(quick: bool) -> dict:
    """Stage times [s] of the casbeam found on sys.path (CPU time, 1 BLAS thread)."""
    import casbeam as cb
    from casbeam import paper

    beam, cable = paper.TABLE1_BEAM, paper.cable(2)
    base, warm = _paper_warm()
    st = warm()
    model = cb.build_fe_model(st)
    modal = cb.modal_analysis(model, 10)
    s_nodes = np.asarray(model.s_nodes)
    out = {"casbeam": cb.__file__}
    out["warm_static"] = _median(warm)
    # 100-point tension sweep with the branch check (stability margin at every point)
    P = np.linspace(0.0, 5.0, 100)

    def sweep():
        return cb.solve_elastica_sweep(beam, P, cable=paper.cable(1), tip_mass=paper.TIP_MASS)
    sweep_sol = sweep()
    out["static_sweep"] = _median(sweep, min_time=0.0, repeat=9 if not quick else 3)
    out["fe_assembly"] = _median(lambda: cb.build_fe_model(st))
    out["eigen"] = _median(lambda: cb.modal_analysis(model, 10))

    def sens():
        _forget(st)
        return cb.frequency_sensitivity(st, "tension", modal=modal)

    out["sensitivities"] = _median(sens)

    def deriv():
        _forget(st)
        return _static_derivative(st, s_nodes)

    out["static_derivative"] = _median(deriv)

    def point():
        s2 = warm()
        m2 = cb.modal_analysis(cb.build_fe_model(s2), 10)
        return cb.frequency_sensitivity(s2, "tension", modal=m2)

    out["whole_point"] = _median(point)
    d = sens()
    out["frequencies_hz"] = modal.frequencies_hz.tolist()
    out["dfdT"] = np.asarray(d.dfdp).tolist()
    # large model: one run each (seconds), linear memory is checked in bench_modal
    n_big = 2000 if quick else 10000
    try:        # issue 20 capped the FE model (MAX_ELEMENTS): the largest allowed
        from casbeam.fem._model import MAX_ELEMENTS
        n_big = min(n_big, MAX_ELEMENTS)
    except ImportError:
        pass
    for key in ("big_assembly", "big_eigen", "big_sensitivities"):
        out[key] = float("inf")
    for _ in range(2):  # best of 2: seconds-long runs on a shared machine
        t = time.process_time()
        big = cb.build_fe_model(st, n_elements=n_big)
        out["big_assembly"] = min(out["big_assembly"], time.process_time() - t)
        t = time.process_time()
        bm = cb.modal_analysis(big, 10)
        out["big_eigen"] = min(out["big_eigen"], time.process_time() - t)
        _forget(st)
        t = time.process_time()
        cb.frequency_sensitivity(st, "tension", modal=bm)
        out["big_sensitivities"] = min(out["big_sensitivities"], time.process_time() - t)
        del big, bm
    out["big_elements"] = n_big
    # the floor, on the same static shape and derivative
    ev = st.evaluate(s_nodes)
    X = np.c_[ev.x, ev.y, np.zeros(s_nodes.size)]
    dv = st.sensitivity("tension").evaluate(s_nodes)
    dX = np.c_[dv.x, dv.y, np.zeros(s_nodes.size)]
    ground = np.array([*cable.anchor, 0.0])
    fl = (beam, X, s_nodes, dX, paper.TIP_MASS, cable.stiffness, ground)
    lam_f, dlam_f = _floor_point(*fl)
    out["floor_freq_rel_dev"] = float(np.max(np.abs(np.sqrt(lam_f) / (2 * np.pi)
                                                    / modal.frequencies_hz - 1)))
    out["floor_dlam_rel_dev"] = float(np.max(np.abs(dlam_f - d.dlambda))
                                      / np.max(np.abs(d.dlambda)))
    args = fl[2:]
    out["floor_fe_assembly"] = _median(lambda: _floor_matrices(
        X, s_nodes, beam.d_root, beam.d_tip, beam.length, beam.E, beam.rho, beam.nu,
        paper.TIP_MASS, cable.stiffness, ground))
    K, M = _floor_matrices(X, s_nodes, beam.d_root, beam.d_tip, beam.length, beam.E,
                           beam.rho, beam.nu, paper.TIP_MASS, cable.stiffness, ground)
    out["floor_eigen"] = _median(lambda: sla.eigh(K, M, subset_by_index=(0, 9)))
    out["floor_point_after_statics"] = _median(lambda: _floor_point(*fl))
    out["floor_sensitivities"] = out["floor_point_after_statics"] - out["floor_fe_assembly"] \
        - out["floor_eigen"]
    # kernel floor of the static derivative: a prefactored solve of the static Jacobian's
    # size and the interpolation to the nodes (what any exact IFT derivative must do)
    n_unk = int(st.stats.get("n_unknowns", 196))
    A = np.random.default_rng(0).standard_normal((n_unk, n_unk)) + n_unk * np.eye(n_unk)
    lu = sla.lu_factor(A)
    E = np.random.default_rng(1).standard_normal((s_nodes.size * 4, n_unk))
    b = np.ones(n_unk)
    out["floor_static_derivative"] = _median(lambda: E @ sla.lu_solve(lu, b))
    # statics floor: the bare CasADi Newton (same mesh, same start, NumPy buffers), i.e.
    # the solve without the error estimate, the stability check and the solution object
    impl = getattr(base, "_impl", None)
    prob = getattr(impl, "prob", None)
    p2 = getattr(st._impl, "p", None)
    if prob is not None and hasattr(prob, "_rf_num"):
        w_start = _newton_start(prob, impl.w)
        out["floor_warm_static"] = _median(lambda: prob._rf_num(w_start, p2))
        # the issue-21 target is a ratio: warm solve and bare Newton in alternating batches
        a, b, r = _interleaved(warm, lambda: prob._rf_num(w_start, p2))
        out["warm_static_interleaved"], out["floor_warm_static_interleaved"] = a, b
        out["warm_static_over_floor"] = r
        path = [(s_._impl.prob, s_._impl.p) for s_ in sweep_sol.solutions]
        starts = [_newton_start(s_._impl.prob, s_._impl.w) for s_ in sweep_sol.solutions[:-1]]

        def bare_sweep():
            for (pr, pp), w0 in zip(path[1:], starts):
                pr._rf_num(w0, pp)
        out["floor_static_sweep"] = _median(bare_sweep, min_time=0.0)
    else:
        out["floor_warm_static"] = out["floor_static_sweep"] = float("nan")
    out["floor_whole_point"] = out["floor_point_after_statics"] + out["floor_static_derivative"]
    # decorator overhead: a limited no-op vs the bare call
    try:
        from casbeam import _threads

        f = _threads.limited(lambda: None)
        out["limited_overhead"] = _median(f) - _median(lambda: None)
    except (ImportError, AttributeError):
        out["limited_overhead"] = float("nan")
    del args
    return out


def study_scaling(quick: bool) -> dict:
    """100-point tension study: serial, 2 processes, dask LocalCluster (default chunking)."""
    import casbeam as cb
    from casbeam import paper
    from casbeam.sensitivity import studies as _studies

    P = np.linspace(0.0, 6.0, 40 if quick else 100)
    kw = dict(cable=paper.cable(2), tip_mass=paper.TIP_MASS)

    def warm(ex):  # one small chunk per worker, so every worker has imported and compiled
        cb.tension_sweep(paper.TABLE1_BEAM, P[:8], **kw, executor=ex, chunk_size=2)

    t0 = time.perf_counter()
    ser = cb.tension_sweep(paper.TABLE1_BEAM, P, **kw)
    out = {"points": int(P.size), "serial_s": time.perf_counter() - t0}
    with ProcessPoolExecutor(2) as ex:
        warm(ex)
        out["auto_chunk_2_workers"] = _studies._chunk_size("auto", P.size, ex)
        t0 = time.perf_counter()
        par = cb.tension_sweep(paper.TABLE1_BEAM, P, **kw, executor=ex)
        out["processes2_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        cb.tension_sweep(paper.TABLE1_BEAM, P, **kw, executor=ex, chunk_size=50)
        out["processes2_chunk50_s"] = time.perf_counter() - t0
        # a tension x tip-mass map; the 100 x 100 target is projected from its
        # time per point (the cost is linear in the points: chunks are independent)
        nm = 10 if quick else 30
        t0 = time.perf_counter()
        cb.parameter_map(paper.TABLE1_BEAM, ("tension", "tip_mass"),
                         (np.linspace(0.0, 6.0, nm), np.linspace(0.005, 0.03, nm)),
                         cable=paper.cable(2), executor=ex)
        out["map_points"] = nm * nm
        out["map_2proc_s"] = time.perf_counter() - t0
        out["map_100x100_projected_s"] = out["map_2proc_s"] * 1e4 / (nm * nm)
    same = cb.tension_sweep(paper.TABLE1_BEAM, P, **kw, chunk_size=out["auto_chunk_2_workers"])
    out["processes2_identical_to_serial_same_chunks"] = bool(
        np.array_equal(same.frequencies_hz, par.frequencies_hz))
    out["processes2_max_rel_dev_from_default_serial"] = float(
        np.max(np.abs(par.frequencies_hz / ser.frequencies_hz - 1)))
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        return out
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as lc, Client(lc) as client:
        ex = client.get_executor()
        warm(ex)
        t0 = time.perf_counter()
        dk = cb.tension_sweep(paper.TABLE1_BEAM, P, **kw, executor=ex)
        out["dask2_s"] = time.perf_counter() - t0
    out["dask2_identical_to_serial_same_chunks"] = bool(
        np.array_equal(same.frequencies_hz, dk.frequencies_hz))
    return out


STAGES = [("warm static solve", "warm_static"),
          ("static sweep, 100 points (branch check)", "static_sweep"),
          ("FE assembly (10 el.)", "fe_assembly"),
          ("eigen-solve + post-processing", "eigen"),
          ("10 frequency sensitivities (tension)", "sensitivities"),
          ("static derivative at the FE nodes", "static_derivative"),
          ("whole study point", "whole_point")]


def _measure_in(tree: Path, quick: bool) -> dict:
    """Stage times of the casbeam in ``tree``, measured in a fresh subprocess."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1"}
    cmd = [sys.executable, str(HERE / "bench_study.py"), "--measure-only"] + (
        ["--quick"] if quick else [])
    res = subprocess.run(cmd, env=env, cwd=str(tree), check=True, capture_output=True,
                         text=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def _best(runs):
    # per-stage minimum over alternating runs: the machine is shared, the minimum is the
    # least disturbed measurement of each stage
    out = dict(runs[0])
    for k, v in runs[0].items():
        if isinstance(v, float):
            out[k] = min(r[k] for r in runs)
    return out


def warm_default() -> dict:
    """The default warm re-solve (CasADi VM; ``CASBEAM_COMPILE`` must be unset) against the
    bare root finder from the same start, in alternating batches (as :func:`measure`)."""
    if os.environ.get("CASBEAM_COMPILE") is not None:
        raise RuntimeError("warm_default measures the virtual machine: unset CASBEAM_COMPILE")
    base, warm = _paper_warm()
    st = warm()
    prob = base._impl.prob
    w_start, p2 = _newton_start(prob, base._impl.w), st._impl.p
    a, b, r = _interleaved(warm, lambda: prob._rf_num(w_start, p2))
    return {"warm": a, "floor": b, "ratio": r}


def cold_cache_only(runs: int) -> None:
    """``--cold-cache``: the issue-21 statics rows alone (the cached first solve against the
    default, the warm re-solve against the bare Newton, default and compiled), merged into
    the existing ``bench_study.json`` (``new.cold_cache``, ``new.warm_default``,
    ``new.compiled_warm`` and their ``new.targets``); the other rows are kept as measured."""
    from _common import RESULTS, table, write_json

    path = RESULTS / "bench_study.json"
    data = json.loads(path.read_text()) if path.exists() else {"new": {}}
    data.pop("machine", None)
    new = data.setdefault("new", {})
    wd, cw, cc = warm_default(), compiled_warm(), cold_cache(runs)
    new.update(warm_default=wd, compiled_warm=cw, cold_cache=cc)
    nan = float("nan")
    print(table([("warm re-solve (default: CasADi VM)", f"{1e3 * wd['warm']:.3f}",
                  f"{1e3 * wd['floor']:.3f}", f"{wd['ratio']:.2f}"),
                 ("warm re-solve (opt-in compiled cache)", f"{1e3 * cw.get('warm', nan):.3f}",
                  f"{1e3 * cw.get('floor', nan):.3f}", f"{cw.get('ratio', nan):.2f}")],
                ["warm re-solve [CPU ms]", "casbeam", "bare Newton", "ratio"]))
    print()
    print(table(cold_cache_rows(cc), ["[CPU ms]", "cached (CASBEAM_COMPILE=1)", "default",
                                      "default/cached"]))
    print(f"(cache filled by one first solve, {cc['first_solve_scheduling_compile_ms']:.0f} ms "
          f"with the code generation, and a background compile of {cc['compile_wait_s']:.0f} s)")
    targets = new.setdefault("targets", {})
    targets.update(_cold_cache_targets(cc, wd, cw))
    print(f"wrote {write_json('bench_study', data)}")


def _cold_cache_targets(cc, wd, cw):
    out = {"first_solve_new_process_cached_ms": {"value": cc["as_imported"]["cached_ms_median"],
                                                 "target": 10.0},
           "first_solve_new_process_cached_after_gc_ms": {
               "value": cc["collected"]["cached_ms_median"], "target": 10.0},
           "first_solve_new_process_ms": {"value": cc["as_imported"]["default_ms_median"],
                                          "target": 10.0},
           "warm_static_over_bare_newton": {"value": wd["ratio"], "target": 1.5},
           "warm_static_ms": {"value": 1e3 * wd["warm"], "target": 0.45},
           "warm_static_over_bare_newton_compiled_cache": {"value": cw.get("ratio"),
                                                           "target": 1.5}}
    for v in out.values():
        v["met"] = v["value"] is not None and v["value"] <= v["target"]
    return out


def main(quick: bool, old: str | None, runs: int = 2):
    from _common import checkout, plot, table, write_json

    if old:
        # old and new alternate, each in its own process (--runs times): same load for both
        told, tnew = checkout(old), HERE.parent
        runs_old, runs_new = [], []
        for _ in range(runs):
            runs_old.append(_measure_in(told, quick))
            runs_new.append(_measure_in(tnew, quick))
        ref, new = _best(runs_old), _best(runs_new)
    else:
        ref, new = None, measure(quick)
    rows = []
    for label, key in STAGES:
        fl = new.get(f"floor_{key}", float("nan"))
        o = ref[key] if ref else float("nan")
        rows.append((label, f"{1e3 * o:.3f}", f"{1e3 * new[key]:.3f}", f"{1e3 * fl:.3f}",
                     f"{o / new[key]:.2f}", f"{new[key] / fl:.2f}"))
    print(table(rows, ["stage", "old ms", "new ms", "floor ms", "old/new", "new/floor"]))
    big = [("assembly", "big_assembly"), ("eigen", "big_eigen"),
           ("sensitivities", "big_sensitivities")]
    print(f"\n{new['big_elements']} elements [s]:")
    print(table([(lbl, f"{ref[k] if ref else float('nan'):.3f}", f"{new[k]:.3f}")
                 for lbl, k in big], ["stage", "old s", "new s"]))
    if ref:
        fr = np.max(np.abs(np.array(new["frequencies_hz"]) / ref["frequencies_hz"] - 1))
        dr = np.max(np.abs(np.array(new["dfdT"]) - ref["dfdT"])) / np.max(np.abs(ref["dfdT"]))
        print(f"\nnew vs old: frequencies {fr:.1e}, df/dT {dr:.1e} (max relative)")
        new["old_vs_new_freq"], new["old_vs_new_dfdT"] = float(fr), float(dr)
    print(f"floor vs casbeam: frequencies {new['floor_freq_rel_dev']:.1e}, d lambda "
          f"{new['floor_dlam_rel_dev']:.1e}")
    print(f"_threads.limited overhead per call: {1e6 * new['limited_overhead']:.1f} us")
    cw = compiled_warm()
    new["compiled_warm"] = cw
    su = startup(3 if quick else 5, told if old else None)
    # issue 21's statics rows next to their floors (warm: alternating batches, CPU ms)
    nan = float("nan")
    rows = [("warm re-solve (default: CasADi VM)", 1e3 * new.get("warm_static_interleaved", nan),
             1e3 * new.get("floor_warm_static_interleaved", nan),
             new.get("warm_static_over_floor", nan), "<= 1.5 and <= 0.45 ms"),
            ("warm re-solve (opt-in compiled cache)", 1e3 * cw.get("warm", nan),
             1e3 * cw.get("floor", nan), cw.get("ratio", nan), "<= 1.5"),
            ("first solve of the paper's mesh in a new process",
             1e3 * su["first_solve_new_process"], 1e3 * su["cold_solve_built_mesh"],
             su["first_solve_new_process"] / su["cold_solve_built_mesh"], "< 10 ms"),
            ("import casbeam", 1e3 * su["import_casbeam"], 1e3 * su["import_floor"],
             su["import_casbeam"] / su["import_floor"], "<= 600 ms")]
    print()
    print(table([(r[0], f"{r[1]:.3f}", f"{r[2]:.3f}", f"{r[3]:.2f}", r[4]) for r in rows],
                ["statics (issue 21) [CPU ms]", "casbeam", "floor", "ratio", "target"]))
    if not cw.get("compiled"):
        print(f"compiled cache not available: {cw}")
    else:
        print(f"(compiled cache: compiled in the background in {cw['compile_wait_s']:.0f} s)")
    print("(floors: the bare CasADi root finder from the same start (warm rows); a cold solve "
          "on a mesh already built; numpy + scipy.linalg/sparse + casadi)")
    if "first_solve_new_process_old" in su:
        print(f"first solve in a new process, alternating processes: old "
              f"{1e3 * su['first_solve_new_process_old']:.1f} ms, new "
              f"{1e3 * su['first_solve_new_process']:.1f} ms")
    new["startup"] = su
    cc = new["cold_cache"] = cold_cache(3 if quick else 7)
    print(table(cold_cache_rows(cc), ["[CPU ms]", "cached (CASBEAM_COMPILE=1)", "default",
                                      "default/cached"]))
    cs = cold_start(3)
    new["cold_start"] = cs
    print(table([("BLAS thread-pool scan (first casbeam call)", f"{1e3 * cs['blas_scan']:.1f}"),
                 ("build of the paper's mesh (CasADi problem)", f"{1e3 * cs['build_mesh']:.1f}"),
                 ("the cold solve on the built mesh", f"{1e3 * cs['solve_on_built_mesh']:.1f}"),
                 ("persistent cache: build of its functions",
                  f"{1e3 * cs['build_serialized_set']:.1f}"),
                 (f"persistent cache: casadi deserialization ({cs['serialized_bytes'] / 1e6:.1f}"
                  " MB)", f"{1e3 * cs['deserialize_serialized_set']:.1f}")],
                ["first solve in a new process, by part", "CPU ms"]))
    targets = {
        "warm_static_over_bare_newton": {"value": new.get("warm_static_over_floor"),
                                         "target": 1.5},
        "warm_static_over_bare_newton_compiled_cache": {"value": cw.get("ratio"),
                                                        "target": 1.5},
        "warm_static_ms": {"value": 1e3 * new.get("warm_static_interleaved", new["warm_static"]),
                           "target": 0.45},
        "first_solve_new_process_ms": {"value": 1e3 * su["first_solve_new_process"],
                                       "target": 10.0},
        "deserialize_over_build": {"value": cs["deserialize_serialized_set"]
                                   / cs["build_serialized_set"], "target": 1.0},
        "import_casbeam_cpu_s": {"value": su["import_casbeam"], "target": 0.6},
        "first_solve_new_process_cached_ms": {"value": cc["as_imported"]["cached_ms_median"],
                                              "target": 10.0},
        "first_solve_new_process_cached_after_gc_ms": {
            "value": cc["collected"]["cached_ms_median"], "target": 10.0},
    }
    for v in targets.values():
        v["met"] = v["value"] is not None and v["value"] <= v["target"]
    new["targets"] = targets
    sc = study_scaling(quick)
    print(f"\n{sc['points']}-point tension study [s wall]: serial {sc['serial_s']:.2f}; 2 "
          f"processes {sc['processes2_s']:.2f} with auto chunks of {sc['auto_chunk_2_workers']}"
          f" ({sc['processes2_chunk50_s']:.2f} with the old fixed 50); identical to serial "
          f"with the same chunks: {sc['processes2_identical_to_serial_same_chunks']}, max "
          f"deviation from the default serial run "
          f"{sc['processes2_max_rel_dev_from_default_serial']:.1e}")
    print(f"{sc['map_points']}-point tension x tip-mass map on 2 processes: "
          f"{sc['map_2proc_s']:.2f} s, projected 100 x 100: {sc['map_100x100_projected_s']:.0f} s")
    if "dask2_s" in sc:
        print(f"dask LocalCluster, 2 workers: {sc['dask2_s']:.2f} s, identical: "
              f"{sc['dask2_identical_to_serial_same_chunks']}")
    path = write_json("bench_study", {"new": new, "old": ref, "old_rev": old, "study": sc})
    print(f"wrote {path}")
    series = {f"{lbl}": new[k] * 1e3 for lbl, k in STAGES}
    fig = plot("bench_study", series, xlabel="", ylabel="CPU time [ms] (this code)",
               kind="bar", logy=True, title="one study point, by stage (paper rod, 10 el.)")
    print(f"wrote {fig}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--old", default=None,
                    help="git revision (or checkout directory) to compare against")
    ap.add_argument("--runs", type=int, default=2,
                    help="alternating old/new measurement processes each (per-stage minimum)")
    ap.add_argument("--measure-only", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--cold-cache", action="store_true",
                    help="only the issue-21 statics rows (cached first solve, warm ratios), "
                         "merged into the existing JSON")
    a = ap.parse_args()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    if a.measure_only:
        print(json.dumps(measure(a.quick), default=float))
    elif a.cold_cache:
        sys.path.insert(0, str(HERE))
        cold_cache_only(7 if not a.quick else 3)
    else:
        sys.path.insert(0, str(HERE))
        main(a.quick, a.old, a.runs)
