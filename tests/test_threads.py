"""casbeam's BLAS thread limit: applied inside entry points only, restored after, validated."""

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

import casbeam
from casbeam import _threads


def _blas_threads():
    """Thread count of every loaded BLAS library, by file."""
    return {lib["filepath"]: lib["num_threads"] for lib in threadpool_info()
            if lib["user_api"] == "blas"}


def test_limit_applies_inside_and_is_restored_after():
    probe = _threads.limited(_blas_threads)
    with threadpool_limits(limits=2, user_api="blas"):   # the caller's own setting
        # (a library started with OPENBLAS_NUM_THREADS=1 may not go above 1: compare with
        # what the caller actually has, not with 2)
        before = _blas_threads()
        old = casbeam.set_threads(1)
        try:
            assert set(probe().values()) == {1}
            assert _blas_threads() == before              # restored for the caller's own work
            casbeam.set_threads(None)                     # "leave BLAS alone"
            assert probe() == before
        finally:
            casbeam.set_threads(old)


def test_nested_calls_keep_the_outer_limit_and_exceptions_restore():
    @_threads.limited
    def inner():
        return _blas_threads()

    @_threads.limited
    def outer():
        with casbeam.blas_threads(2):                     # nested block: no second limit
            return inner()

    with threadpool_limits(limits=2, user_api="blas"):
        before = _blas_threads()
        assert set(outer().values()) == {1}

        @_threads.limited
        def fails():
            raise RuntimeError("boom")

        with pytest.raises(RuntimeError):
            fails()
        assert _blas_threads() == before and _threads._depth == 0


def test_a_blas_loaded_after_the_first_call_is_limited_too(monkeypatch):
    _threads.limited(lambda: None)()                      # the cache exists
    monkeypatch.setattr(_threads, "_scanned_modules", -5)  # as if a module was imported since
    probe = _threads.limited(_blas_threads)
    with threadpool_limits(limits=2, user_api="blas"):
        assert set(probe().values()) == {1}


@pytest.mark.parametrize("bad, exc", [(0, ValueError), (-1, ValueError), (1.5, TypeError),
                                      (True, TypeError), ("two", ValueError)])
def test_set_threads_rejects_bad_values(bad, exc):
    with pytest.raises(exc, match="n must be"):
        casbeam.set_threads(bad)


def test_environment_variable(monkeypatch):
    monkeypatch.setattr(_threads, "_threads", _threads._UNSET)
    monkeypatch.setenv("CASBEAM_BLAS_THREADS", "3")
    assert casbeam.get_threads() == 3
    monkeypatch.setattr(_threads, "_threads", _threads._UNSET)
    monkeypatch.setenv("CASBEAM_BLAS_THREADS", "none")
    assert casbeam.get_threads() is None
    monkeypatch.setattr(_threads, "_threads", _threads._UNSET)
    monkeypatch.setenv("CASBEAM_BLAS_THREADS", "0")
    with pytest.raises(ValueError, match="CASBEAM_BLAS_THREADS"):
        casbeam.get_threads()


def test_results_do_not_depend_on_the_thread_setting():
    A = np.random.default_rng(1).standard_normal((50, 50))
    solve = _threads.limited(lambda: np.linalg.eigvalsh(A + A.T))
    old = casbeam.set_threads(1)
    try:
        one = solve()
        casbeam.set_threads(None)
        np.testing.assert_allclose(solve(), one, rtol=1e-12)
    finally:
        casbeam.set_threads(old)


def test_memory_map_scan_finds_the_libraries_threadpoolctl_finds():
    # the cheap scan (issue 21: threadpoolctl's import and scan were 20-25 ms of a new
    # process's first solve) must see every BLAS threadpoolctl sees, or hand over to it.
    # It may see more: CasADi's own OpenBLAS (casadi/libcasadi-tp-openblas.so, loaded by its
    # LAPACK linear-solver plugins) has a name threadpoolctl does not recognise; limiting it
    # too is what casbeam wants.  Load it first, so the superset case is always exercised.
    import os

    import casadi as ca
    from threadpoolctl import ThreadpoolController

    A = ca.DM([[2.0, 1.0], [1.0, 3.0]])
    ca.Linsol("probe", "lapackqr", A.sparsity()).solve(A, ca.DM([1.0, 2.0]))
    _load_blasfeo()
    full = [lib for lib in ThreadpoolController().lib_controllers if lib.user_api == "blas"]
    fast = _threads._openblas_only()
    if fast is None:        # another BLAS or an OpenMP layer: threadpoolctl is used
        assert any(lib.internal_api != "openblas" or lib.threading_layer == "openmp"
                   for lib in full)
        return
    fast_paths = {os.path.realpath(lib.filepath) for lib in fast}
    full_paths = {os.path.realpath(lib.filepath) for lib in full}
    assert full_paths <= fast_paths, sorted(full_paths - fast_paths)
    assert all("openblas" in os.path.basename(p).lower() for p in fast_paths - full_paths)
    with threadpool_limits(limits=2, user_api="blas"):
        before = _blas_threads()
        by_path = {os.path.realpath(k): v for k, v in before.items()}
        known = [lib for lib in fast if os.path.realpath(lib.filepath) in by_path]
        assert len(known) == len(full)
        assert all(lib.get_num_threads() == by_path[os.path.realpath(lib.filepath)]
                   for lib in known)
        extra = [(lib, lib.get_num_threads()) for lib in fast if lib not in known]
        for lib in fast:
            lib.set_num_threads(1)
        assert set(_blas_threads().values()) == {1}     # threadpoolctl reads the change
        assert all(lib.get_num_threads() == 1 for lib in fast)   # and the extras took it
        for lib in known:
            lib.set_num_threads(by_path[os.path.realpath(lib.filepath)])
        for lib, n in extra:
            lib.set_num_threads(n)
        assert _blas_threads() == before


def _load_blasfeo():
    """Load CasADi's libblasfeo (a BLAS without threads, loaded by some CasADi plugins; its
    name contains "libblas") if this CasADi ships it."""
    import ctypes
    import glob
    import os

    import casadi as ca

    for path in sorted(glob.glob(os.path.join(os.path.dirname(ca.__file__), "libblasfeo.so*"))):
        ctypes.CDLL(path)
        return path
    return None


def test_a_blas_without_threads_does_not_force_the_slow_scan():
    # CI (fresh venv, xdist worker that had run a CasADi blasfeo user) fell back to the
    # threadpoolctl scan on every call because "libblasfeo" matched "libblas" by name
    before = _threads._openblas_only()
    if before is None or _load_blasfeo() is None:
        pytest.skip("another BLAS is loaded here, or this CasADi ships no libblasfeo")
    after = _threads._openblas_only()
    assert after is not None
    assert sorted(lib.filepath for lib in after) == sorted(lib.filepath for lib in before)


def test_threadpoolctl_scan_is_the_fallback(monkeypatch):
    monkeypatch.setattr(_threads, "_openblas_only", lambda: None)
    monkeypatch.setattr(_threads, "_scanned_modules", -5)
    probe = _threads.limited(_blas_threads)
    with threadpool_limits(limits=2, user_api="blas"):
        assert set(probe().values()) == {1}
    monkeypatch.setattr(_threads, "_scanned_modules", -5)   # the next call rescans
