"""BLAS thread control for casbeam's hot paths.

casbeam's work is many small dense linear-algebra problems (100-1000 unknowns).  A threaded
BLAS spends more time waking and synchronising its threads than computing on such sizes, and
on a busy machine (a Jupyter kernel beside a browser, two notebooks, a process pool) it
oversubscribes the cores: 10-100x slower than one thread was measured.  The public entry
points therefore run under a BLAS thread limit, by default one thread, set with
:func:`set_threads` or the environment variable ``CASBEAM_BLAS_THREADS``.  The limit applies
only while casbeam code runs; the caller's own NumPy work keeps its settings.

Only the outermost casbeam call sets the limit (nested calls cost a counter increment), and
the BLAS libraries are found once (a threadpoolctl scan, about 3 ms) and their thread counts
are then set directly (a few microseconds per call).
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


def _blas_libs():
    """BLAS libraries loaded in the process (a threadpoolctl scan, about 3 ms).

    The scan is repeated when modules were imported since the last one (a new extension may
    have brought its own BLAS); otherwise the cached handles are used.
    """
    global _libs, _scanned_modules
    if _libs is None or len(sys.modules) != _scanned_modules:
        from threadpoolctl import ThreadpoolController

        _libs = [lib for lib in ThreadpoolController().lib_controllers
                 if lib.user_api == "blas"]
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
