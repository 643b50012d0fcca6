"""Opt-in persistent cache of compiled mesh functions (generated C, loaded with ``external``).

CasADi's SX virtual machine costs about 17 machine instructions per operation on the
statics' functions; the same functions as generated C, compiled once, give identical bits
and run 2.3x faster (the warm solve's Newton steps 64 instead of 147 us on the paper's
mesh).  Loading a compiled library takes about 1 ms.  Compiling takes seconds (8-17 s per
paper-size function), so it never runs in the solve: the first use of a function schedules
a compile in a detached background process, and later uses (in this process once it is
done, or in any later process) load the library.

Off by default.  ``CASBEAM_COMPILE=1`` turns it on; it needs a C compiler (``CC``, else
``cc``).  Libraries go to ``CASBEAM_CACHE_DIR`` (default ``$XDG_CACHE_HOME/casbeam`` or
``~/.cache/casbeam``; ``CASBEAM_CACHE_DIR=off`` disables the cache).  A library is keyed by
everything that determines the function: the mesh's problem key, the function's name, the
casbeam, casadi and numpy versions, the identity of the elastica sources that build it
(:func:`_sources`), the platform and the compiler flags.  It is written under a temporary
name and renamed, with a SHA-256 checksum in a sidecar file written last; a library whose checksum does not match
(truncated, corrupt, half-written by a crashed compile) is deleted and rebuilt, and any
failure to load falls back to the virtual machine.  Meshes of callable profiles are not
cached (their key holds an object id).  Files are only ever replaced by renaming, never
rewritten in place: a loaded library is mapped, and truncating it in place would crash
every process that has it loaded (SIGBUS); a renamed-over or deleted file is safe.

What is compiled: the warm solve's one-call function with the energy Hessian's parts
(:mod:`._warm`, one library per mesh and iteration count), which brings the warm solve
within 1.5x of the bare root finder (0.124 against 0.121 ms on the paper's rod), and a
mesh's cold library (:mod:`._cold`: the Newton step, tangent, expansion, residual and
adjoint, one library per mesh).  Both are checked against sizes computed from the mesh's
dimensions and loaded without building anything, so that the first solve of a cached mesh
in a new process, and the warm re-solves after it, build no SX problem at all.  A library
may hold several functions (:func:`layout` records their sizes, checked when loading
without the CasADi originals).  CasADi's QR
solver fails on a singular matrix (an R diagonal entry below 1e-12) where its generated
code would not: :func:`_singular_checks` adds the same test to the generated C, so a
compiled function fails exactly where the virtual machine does.

CasADi's own serialization was no alternative (issue 21, measured by
``benchmarks/bench_study.py``, CPU time in fresh processes on the paper's mesh): the nine
functions a mesh builds eagerly (residual, expansion, condensed residual and Jacobian, the
short root finder, tangent, adjoint, Hessian parts) serialize to 3.3 MB
(``casadi.FileSerializer``, binary, the root finder included) and load in 40 ms, against
53-76 ms to build them; about 1 us per SX instruction, 3x slower than re-creating the same
function from one already in memory.  A first solve from such a cache would still cost
about 45 ms (load, the NumPy precomputation, the BLAS thread-pool scan of the first
casbeam call, the solve), so no serialized cache is kept.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

ENV_COMPILE = "CASBEAM_COMPILE"
ENV_DIR = "CASBEAM_CACHE_DIR"
#: -ffp-contract=off: no fused multiply-adds, so the compiled code rounds as the VM does
CFLAGS = ("-O1", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math")
#: a compile lock older than this is stale (a killed compile)
_LOCK_AGE = 600.0
_SOURCES = ("_collocation.py", "_basis.py", "_condensed.py", "_tube.py", "_warm.py",
            "_cold.py", "_results.py", "_store.py")
_source_hash = None
_children: list = []        # background compiles (polled, so that none is left a zombie)

_COMPILE = r"""
import hashlib, json, os, subprocess, sys
cc, c_file, so, meta, lock, key, layout = sys.argv[1:8]
flags = sys.argv[8:]
tmp = f"{so}.{os.getpid()}.tmp"
try:
    subprocess.run([cc, *flags, c_file, "-o", tmp, "-lm"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    digest = hashlib.sha256(open(tmp, "rb").read()).hexdigest()
    os.replace(tmp, so)
    with open(meta + ".tmp", "w") as f:
        json.dump({"key": key, "sha256": digest, "functions": json.loads(layout)}, f)
    os.replace(meta + ".tmp", meta)
finally:
    for path in (tmp, c_file, lock):
        try:
            os.remove(path)
        except OSError:
            pass
"""


def cache_dir() -> Path | None:
    """The cache directory, or None when the cache is disabled."""
    v = os.environ.get(ENV_DIR)
    if v is not None:
        return None if v.strip().lower() in ("", "0", "off", "none", "false") else Path(v)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "casbeam"


def _compiler():
    return shutil.which(os.environ.get("CC", "cc"))


def enabled() -> bool:
    """Whether compiled functions are loaded and scheduled (``CASBEAM_COMPILE=1``)."""
    return os.environ.get(ENV_COMPILE, "").strip().lower() in ("1", "true", "yes", "on") and \
        cache_dir() is not None


def _sources():
    """The identity of the sources that build the cached functions: name, size and
    modification time (ns) of each, as Python's own bytecode cache validates a module
    against its source.  (Hashing their contents cost 0.6-0.8 ms of a 10 ms first solve;
    an edit that kept both size and nanosecond mtime would also run stale bytecode.)"""
    global _source_hash
    if _source_hash is None:
        here = Path(__file__).resolve().parent
        ids = []
        for name in _SOURCES:
            st = (here / name).stat()
            ids.append((name, st.st_size, st.st_mtime_ns))
        _source_hash = hashlib.sha256(repr(ids).encode()).hexdigest()
    return _source_hash


def _by_id(profile_key) -> bool:
    """Whether a profile key (a tube's nests its solid profile's) names a callable by its
    object id: ids repeat across processes, so such a mesh is never cached."""
    return isinstance(profile_key, tuple) and bool(profile_key) and (
        profile_key[0] == "callable" or any(_by_id(k) for k in profile_key))


def key(prob, name: str) -> str | None:
    """The cache key of ``prob``'s function ``name`` (None: not cacheable)."""
    pk = prob.key
    if pk is None or _by_id(pk[0]):
        return None
    from .._version import __version__
    text = repr((pk, name, __version__, ca.__version__, np.__version__, sys.platform,
                 platform.machine(), CFLAGS, _sources()))
    return hashlib.sha256(text.encode()).hexdigest()[:40]


def path(prob, name: str, suffix: str) -> Path | None:
    """The cache file ``<key><suffix>`` of ``prob``'s ``name`` (None: no cache or no key)."""
    d = cache_dir()
    k = key(prob, name)
    return None if d is None or k is None else d / f"{k}{suffix}"


def _paths(d: Path, k: str):
    return d / f"{k}.so", d / f"{k}.json", d / f"{k}.lock"


def _discard(*paths):
    for p in paths:
        try:
            p.unlink()
        except OSError:
            pass


def layout(fns) -> dict:
    """``{name: [nnz_in, nnz_out]}`` of CasADi functions: what a library must provide."""
    return {f.name(): [[f.nnz_in(i) for i in range(f.n_in())],
                       [f.nnz_out(i) for i in range(f.n_out())]] for f in fns}


def _external(so: Path, name: str, shape):
    """``casadi.external(name)`` from ``so`` if it has the inputs and outputs ``shape``
    (``[nnz_in, nnz_out]``), else None."""
    try:
        ext = ca.external(name, str(so))
    except RuntimeError:
        return None
    got = [[ext.nnz_in(i) for i in range(ext.n_in())],
           [ext.nnz_out(i) for i in range(ext.n_out())]]
    return ext if got == [list(v) for v in shape] else None


def load_set(prob, name: str, expected: dict):
    """The functions of ``prob``'s library ``name`` (``{function: casadi.external}``, each
    with the sizes of :func:`layout`'s ``expected``) if the cache holds a valid one, else
    None.  A library that fails its checksum or its sizes is deleted (unless a compile of
    it runs), so that :func:`schedule` rebuilds it; nothing is scheduled here."""
    d = cache_dir()
    k = key(prob, name)
    if d is None or k is None:
        return None
    so, meta, lock = _paths(d, k)
    if not (so.exists() and meta.exists()):
        return None
    try:
        info = json.loads(meta.read_text())
        # the checksum before dlopen: a truncated or half-written library must never load
        ok = info.get("key") == k and info.get("functions") == expected and \
            hashlib.sha256(so.read_bytes()).hexdigest() == info.get("sha256")
    except (OSError, ValueError):
        ok = False
    if ok:
        exts = {n: _external(so, n, shape) for n, shape in expected.items()}
        if all(e is not None for e in exts.values()):
            return exts
    if not lock.exists():
        _discard(so, meta)          # corrupt or stale: rebuilt by the next schedule
    return None


#: ``casadi_qr(sp_a, nz_a, w, sp_v, nz_v, sp_r, nz_r, beta, prinv, pc);`` in generated code
_QR_CALL = re.compile(r"^([ \t]*)casadi_qr\(" + ", ".join([r"(\w+)"] * 10) + r"\);[ \t]*$",
                      re.M)


def _singular_checks(c_file: Path) -> bool:
    """Add the virtual machine's singularity test after every QR factorization of the
    generated C in ``c_file``; False (do not compile) where a call does not have the
    expected form.

    CasADi's QR linear solver fails (a RuntimeError) when an R diagonal entry is below
    its ``eps`` (1e-12); its generated code does not test, and would return the
    overflowed solve instead.  With the test the compiled function fails (return code 1,
    a RuntimeError from the call) exactly where the virtual machine does."""
    text = c_file.read_text()
    calls = len(re.findall(r"^[ \t]*casadi_qr\(", text, re.M))
    found = _QR_CALL.findall(text)
    if len(found) != calls or (calls and "casadi_qr_singular(casadi_real* rmin" not in text):
        return False
    if calls:
        text = _QR_CALL.sub(lambda m: m.group(0) + f"\n{m.group(1)}if (casadi_qr_singular("
                            f"0, 0, {m.group(8)}, {m.group(7)}, {m.group(11)}, 1e-12)) "
                            "return 1;", text)
        c_file.write_text(text)
    return True


def schedule(prob, name: str, fns) -> bool:
    """Generate C for ``fns`` (a CasADi Function or a sequence of them, one library) and
    compile it in a detached background process (unless a compile of the same key runs).
    True if a compile was started."""
    fns = [fns] if isinstance(fns, ca.Function) else list(fns)
    d = cache_dir()
    k = key(prob, name)
    cc = _compiler()
    if d is None or k is None or cc is None:
        return False
    so, meta, lock = _paths(d, k)
    try:
        d.mkdir(parents=True, exist_ok=True)
        try:
            if time.time() - lock.stat().st_mtime > _LOCK_AGE:
                _discard(lock)
        except OSError:
            pass
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)   # one compile per key
        os.close(fd)
    except OSError:
        return False
    c_file = d / f"casbeam_{k}_{os.getpid()}.c"
    try:
        cg = ca.CodeGenerator(c_file.name, {"with_header": False})
        for f in fns:
            cg.add(f)
        cg.generate(str(d) + os.sep)
        if not _singular_checks(c_file):
            _discard(c_file, lock)
            return False
        _children[:] = [c for c in _children if c.poll() is None]
        _children.append(subprocess.Popen(
            [sys.executable, "-c", _COMPILE, cc, str(c_file), str(so), str(meta), str(lock), k,
             json.dumps(layout(fns)), *CFLAGS], stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
    except (OSError, RuntimeError):
        _discard(c_file, lock)
        return False
    return True
