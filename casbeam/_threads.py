"""BLAS thread control for casbeam's hot paths.

casbeam's work is many small dense linear-algebra problems (100-1000 unknowns).  A threaded
BLAS spends more time waking and synchronising its threads than computing on such sizes, and
on a busy machine (a Jupyter kernel beside a browser, two notebooks, a process pool) it
oversubscribes the cores: 10-100x slower than one thread was measured.  The public entry
points therefore run under a BLAS thread limit, by default one thread, set with
:func:`set_threads` or the environment variable ``CASBEAM_BLAS_THREADS``.  The limit applies
only while casbeam code runs; the caller's own NumPy work keeps its settings.

Only the outermost casbeam call sets the limit (nested calls cost a counter increment), and
the BLAS libraries are found once (numpy's and scipy's OpenBLAS from the process's memory
map, about 1 ms; anything else by a threadpoolctl scan, 20-25 ms with its import) and their
thread counts are then set directly (a few microseconds per call).
"""

from __future__ import annotations

import functools
import os
import sys
import threading
from contextlib import contextmanager

__all__ = ["get_threads", "set_threads", "blas_threads"]

_ENV = "CASBEAM_BLAS_THREADS"
_lock = threading.RLock()
_depth = 0
_libs = None
_UNSET = object()
_threads: object = _UNSET   # int >= 1, or None for "leave BLAS alone"


def _parse(value, what: str):
    if value is None:
        return None
    if isinstance(value, str):
        text = value.strip().lower()
        if text in ("", "none", "default", "off"):
            return None
        if not text.isdigit():
            raise ValueError(f"{what} must be a positive integer or 'none', got {value!r}")
        value = int(text)
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{what} must be a positive integer or None, got {type(value).__name__}")
    if value < 1:
        raise ValueError(f"{what} must be >= 1 (or None to leave BLAS as configured), "
                         f"got {value}")
    return value


def get_threads() -> int | None:
    """BLAS thread count that casbeam's entry points use (None: BLAS left as configured).

    Examples
    --------
    >>> import casbeam
    >>> casbeam.get_threads() in (None, 1, 2, 3, 4, 8, 16) or casbeam.get_threads() >= 1
    True
    """
    global _threads
    if _threads is _UNSET:
        _threads = _parse(os.environ.get(_ENV, "1"), f"environment variable {_ENV}")
    return _threads


def set_threads(n: int | None) -> int | None:
    """Set the BLAS thread count used inside casbeam; returns the previous setting.

    Parameters
    ----------
    n : int >= 1 or None
        Threads for BLAS/LAPACK while casbeam code runs.  ``1`` (the default, also via
        ``CASBEAM_BLAS_THREADS``) is fastest for casbeam's small problems; ``None`` leaves
        the BLAS as the process configured it (for very large FE models, say).

    Examples
    --------
    >>> import casbeam
    >>> old = casbeam.set_threads(1)
    >>> casbeam.get_threads()
    1
    >>> _ = casbeam.set_threads(old)
    """
    global _threads
    new = _parse(n, "n")
    with _lock:
        old = get_threads()
        _threads = new
    return old


_scanned_modules = -1

#: OpenBLAS's exported-symbol decorations (numpy's and scipy's wheels rename theirs
#: ``scipy_openblas_..64_``), the same list threadpoolctl tries
_OPENBLAS_AFFIXES = [(pre, suf) for pre in ("", "scipy_") for suf in ("", "64_", "_64")]
#: file names of other BLAS implementations (or of a generic ``libblas`` that may be any
#: of them): where one with a thread-control API is loaded, threadpoolctl's full scan
#: handles it
_OTHER_BLAS = ("mkl", "blis", "flexiblas", "libblas", "libcblas", "accelerate", "armpl",
               "nvpl", "libgoto")
#: the thread-control entry points that make a library one threadpoolctl controls.  A name
#: match alone is not enough: CasADi ships ``libblasfeo.so`` (a small-matrix BLAS without
#: threads), whose name contains "libblas"; it must not switch every call to the 20 ms scan
_THREAD_API = ("openblas_get_num_threads", "scipy_openblas_get_num_threads64_",
               "bli_thread_get_num_threads", "MKL_Get_Max_Threads", "mkl_get_max_threads",
               "flexiblas_get_num_threads", "goto_get_num_threads", "armpl_get_num_threads")


class _OpenBLAS:
    """Thread count of one loaded OpenBLAS with a pthreads (or no) threading layer, through
    its own ``openblas_get/set_num_threads`` (the calls threadpoolctl makes for it)."""

    def __init__(self, filepath, get, set_):
        self.filepath, self._get, self._set = filepath, get, set_

    def get_num_threads(self) -> int:
        return int(self._get())

    def set_num_threads(self, n: int) -> None:
        self._set(int(n))


def _mapped_libraries():
    """Paths of the shared libraries mapped into this process (Linux ``/proc/self/maps``),
    or None where that is not available."""
    try:
        with open("/proc/self/maps", "rb") as fh:     # about 1 ms: the kernel writes it
            text = fh.read()
    except OSError:
        return None
    # the path is the rest of the line; a shared object's name has ".so" in it (no regular
    # expression: compiling one costs more than this scan in a new process)
    paths = set()
    for line in text.split(b"\n"):
        if b".so" in line:
            cut = line.find(b"/")
            if cut >= 0 and b".so" in line[line.rfind(b"/"):]:
                paths.add(line[cut:].decode("utf-8", "surrogateescape"))
    return sorted(paths)


def _has_thread_api(ctypes, path: str) -> bool:
    """Whether the loaded library ``path`` exports a BLAS thread-control entry point (or
    cannot be inspected: then threadpoolctl decides)."""
    try:
        dll = ctypes.CDLL(path, mode=getattr(os, "RTLD_NOLOAD", 0))
    except OSError:
        return True
    return any(getattr(dll, sym, None) is not None for sym in _THREAD_API)


def _openblas_only():
    """The loaded BLAS libraries as :class:`_OpenBLAS` handles when every one is an OpenBLAS
    with a pthreads or sequential threading layer (numpy's and scipy's wheels), else None.

    About 1 ms: reading the memory map and one ``dlopen(RTLD_NOLOAD)`` per library, where
    threadpoolctl's import and scan take 20-25 ms (most of it building its module), the
    largest part of a new process's first casbeam call.  OpenMP-threaded OpenBLAS (its
    limit is per thread, through ``omp_set_num_threads``), MKL, BLIS, FlexiBLAS and others
    return None: threadpoolctl knows them."""
    paths = _mapped_libraries()
    if paths is None:
        return None
    import ctypes

    libs = []
    for path in paths:
        name = os.path.basename(path).lower()
        if "openblas" not in name:
            if any(key in name for key in _OTHER_BLAS) and _has_thread_api(ctypes, path):
                return None
            continue
        try:
            dll = ctypes.CDLL(path, mode=getattr(os, "RTLD_NOLOAD", 0))
        except OSError:
            return None
        for pre, suf in _OPENBLAS_AFFIXES:
            get = getattr(dll, f"{pre}openblas_get_num_threads{suf}", None)
            if get is not None:
                break
        else:
            return None
        set_ = getattr(dll, f"{pre}openblas_set_num_threads{suf}", None)
        parallel = getattr(dll, f"{pre}openblas_get_parallel{suf}", None)
        if set_ is None or parallel is None or parallel() not in (0, 1):
            return None          # the OpenMP layer (2) or an unknown build
        get.restype, get.argtypes = ctypes.c_int, []
        set_.restype, set_.argtypes = None, [ctypes.c_int]
        libs.append(_OpenBLAS(path, get, set_))
    return libs


def _blas_libs():
    """BLAS libraries loaded in the process.

    OpenBLAS builds as numpy and scipy ship them are found from the memory map (about 1 ms,
    :func:`_openblas_only`); anything else by a threadpoolctl scan (20-25 ms with its
    import in a new process).  The scan is repeated when modules were imported since the
    last one (a new extension may have brought its own BLAS); otherwise the cached handles
    are used.
    """
    global _libs, _scanned_modules
    if _libs is None or len(sys.modules) != _scanned_modules:
        libs = _openblas_only()
        if libs is None:
            from threadpoolctl import ThreadpoolController

            libs = [lib for lib in ThreadpoolController().lib_controllers
                    if lib.user_api == "blas"]
        _libs = libs
        _scanned_modules = len(sys.modules)
    return _libs


def _set(n: int) -> list:
    # Direct get/set on the cached library handles: threadpoolctl's own ``limit`` context
    # re-reads every library's state and builds objects (20-130 us per call, 10-30 % of a
    # warm static solve); this costs a few microseconds.
    saved = []
    for lib in _blas_libs():
        current = lib.get_num_threads()
        if current != n:
            lib.set_num_threads(n)
            saved.append((lib, current))
    return saved


@contextmanager
def blas_threads(n: int | None | object = _UNSET):
    """Context manager: run the block with casbeam's BLAS thread limit.

    Parameters
    ----------
    n : int >= 1 or None, optional
        Thread count for this block; default :func:`get_threads`.

    Examples
    --------
    >>> import numpy as np, casbeam
    >>> with casbeam.blas_threads(1):
    ...     x = np.linalg.solve(np.eye(3), np.ones(3))
    >>> x.tolist()
    [1.0, 1.0, 1.0]
    """
    saved = _enter(get_threads() if n is _UNSET else _parse(n, "n"))
    try:
        yield
    finally:
        _exit(saved)


def _enter(n):
    """Count one more casbeam call; the outermost sets ``n`` threads.  Returns what
    :func:`_exit` restores."""
    global _depth
    with _lock:
        outer = _depth == 0
        _depth += 1
    try:
        return _set(n) if outer and n is not None else ()
    except BaseException:
        with _lock:
            _depth -= 1
        raise


def _exit(saved):
    global _depth
    try:
        for lib, threads in saved:
            lib.set_num_threads(threads)
    finally:
        with _lock:
            _depth -= 1


def limited(func):
    """Decorator for public entry points: run ``func`` under :func:`blas_threads`."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        if _depth:  # already inside a casbeam call: the limit is set
            return func(*args, **kwargs)
        # _enter/_exit directly: blas_threads()'s generator context manager costs about
        # 2 us per call on entry points that take 0.3 ms (warm static solves)
        saved = _enter(get_threads())
        try:
            return func(*args, **kwargs)
        finally:
            _exit(saved)

    return wrapper
