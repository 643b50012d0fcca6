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
casbeam, casadi and numpy versions, a hash of the elastica sources that build it, the
platform and the compiler flags.  It is written under a temporary name and renamed, with
a BLAKE2 checksum in a sidecar file written last; a library whose checksum does not match
(truncated, corrupt, half-written by a crashed compile) is deleted and rebuilt, and any
failure to load falls back to the virtual machine.  Meshes of callable profiles are not
cached (their key holds an object id).  Files are only ever replaced by renaming, never
rewritten in place: a loaded library is mapped, and truncating it in place would crash
every process that has it loaded (SIGBUS); a renamed-over or deleted file is safe.

What is compiled so far: the warm solve's one-call function (:mod:`._warm`), which brings
the warm solve within 1.5x of the bare root finder (0.18 against 0.12 ms on the paper's
rod).  The cold path (and with it the first solve of a mesh in a new process) still builds
the SX problem: the Newton root finder cannot be generated ("Code generation not supported
for Newton"), so a cached cold path needs a generated Newton step in a loop that reproduces
the root finder's iteration.

CasADi's own serialization does not close that gap either (issue 21, measured by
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
_SOURCES = ("_collocation.py", "_basis.py", "_condensed.py", "_warm.py", "_results.py",
            "_store.py")
_source_hash = None
_children: list = []        # background compiles (polled, so that none is left a zombie)

_COMPILE = r"""
import hashlib, json, os, subprocess, sys
cc, c_file, so, meta, lock, key = sys.argv[1:7]
flags = sys.argv[7:]
tmp = f"{so}.{os.getpid()}.tmp"
try:
    subprocess.run([cc, *flags, c_file, "-o", tmp, "-lm"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    digest = hashlib.blake2b(open(tmp, "rb").read()).hexdigest()
    os.replace(tmp, so)
    with open(meta + ".tmp", "w") as f:
        json.dump({"key": key, "blake2b": digest}, f)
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
    global _source_hash
    if _source_hash is None:
        h = hashlib.sha256()
        here = Path(__file__).resolve().parent
        for name in _SOURCES:
            h.update((here / name).read_bytes())
        _source_hash = h.hexdigest()
    return _source_hash


def key(prob, name: str) -> str | None:
    """The cache key of ``prob``'s function ``name`` (None: not cacheable)."""
    pk = prob.key
    if pk is None or (pk[0] is not None and pk[0][0] == "callable"):
        return None
    from .._version import __version__
    text = repr((pk, name, __version__, ca.__version__, np.__version__, sys.platform,
                 platform.machine(), CFLAGS, _sources()))
    return hashlib.sha256(text.encode()).hexdigest()[:40]


def _paths(d: Path, k: str):
    return d / f"{k}.so", d / f"{k}.json", d / f"{k}.lock"


def _discard(*paths):
    for p in paths:
        try:
            p.unlink()
        except OSError:
            pass


def load(prob, name: str, fn: ca.Function):
    """The compiled twin of ``fn`` (a ``casadi.external`` Function) if the cache holds a
    valid one, else None (and a compile is scheduled when none runs)."""
    d = cache_dir()
    k = key(prob, name)
    if d is None or k is None:
        return None
    so, meta, lock = _paths(d, k)
    if so.exists() and meta.exists():
        try:
            info = json.loads(meta.read_text())
            ok = info.get("key") == k and \
                hashlib.blake2b(so.read_bytes()).hexdigest() == info.get("blake2b")
        except (OSError, ValueError):
            ok = False
        if ok:
            try:
                ext = ca.external(fn.name(), str(so))
            except RuntimeError:
                ext = None
            if ext is not None and ext.n_in() == fn.n_in() and ext.n_out() == fn.n_out() and \
                    all(ext.nnz_in(i) == fn.nnz_in(i) for i in range(fn.n_in())) and \
                    all(ext.nnz_out(i) == fn.nnz_out(i) for i in range(fn.n_out())):
                return ext
        if not lock.exists():
            _discard(so, meta)          # corrupt or stale: rebuilt below
    schedule(prob, name, fn)
    return None


def schedule(prob, name: str, fn: ca.Function) -> bool:
    """Generate C for ``fn`` and compile it in a detached background process (unless a
    compile of the same key runs).  True if a compile was started."""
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
    try:
        stem = f"casbeam_{k}_{os.getpid()}"
        cg = ca.CodeGenerator(f"{stem}.c", {"with_header": False})
        cg.add(fn)
        cg.generate(str(d) + os.sep)
        _children[:] = [c for c in _children if c.poll() is None]
        _children.append(subprocess.Popen(
            [sys.executable, "-c", _COMPILE, cc, str(d / f"{stem}.c"), str(so), str(meta),
             str(lock), k, *CFLAGS], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL, start_new_session=True))
    except (OSError, RuntimeError):
        _discard(lock)
        return False
    return True
