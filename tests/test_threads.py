"""One compute thread per process where processes share the cores (inflatables.threads)."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numba
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from inflatables import threads
from inflatables.experiment.schedule import worker_init


def _blas_threads() -> list[int]:
    return [pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"]


def _probe() -> tuple[list[int], int]:
    return _blas_threads(), numba.get_num_threads()


needs_fork = pytest.mark.skipif(
    "fork" not in multiprocessing.get_all_start_methods(), reason="no fork on this platform"
)


@pytest.fixture
def two_threads():
    """BLAS and Numba at two threads for the test (skipped where they cannot have two),
    Numba as it was afterwards."""
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("Numba has a single thread here: nothing to limit")
    before = numba.get_num_threads()
    with threadpool_limits(2, user_api="blas"):
        if max(_blas_threads(), default=1) < 2:
            pytest.skip("BLAS runs a single thread here: nothing to limit")
        numba.set_num_threads(2)
        try:
            yield
        finally:
            numba.set_num_threads(before)


@needs_fork
def test_a_pool_worker_computes_on_one_thread(two_threads):
    """The initialiser of every pool that shares the cores (a curve's sweeps, a study's
    cases, the inverse fit) leaves each BLAS library and Numba at one thread, where the
    worker would otherwise inherit the parent's two."""
    ctx = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(1, mp_context=ctx) as pool:
        blas, jit = pool.submit(_probe).result()
    assert jit == 2 and max(blas) == 2  # the control: what a worker inherits
    with ProcessPoolExecutor(1, mp_context=ctx, initializer=worker_init) as pool:
        blas, jit = pool.submit(_probe).result()
    assert blas and set(blas) == {1}
    assert jit == 1


def test_limited_is_one_thread_inside_and_as_before_after(two_threads):
    with threads.limited():
        assert set(_blas_threads()) == {1}
        assert numba.get_num_threads() == 1
    assert max(_blas_threads()) == 2
    assert numba.get_num_threads() == 2
