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
