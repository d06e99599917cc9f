"""One compute thread per process where several processes share the cores.

The parallel parts of a run (a curve's compression sweeps, a study's cases, a design
sweep's Dask workers, the inverse fit) put one process on each core. Left alone, the
BLAS libraries that NumPy and SciPy load (OpenBLAS: two thread pools of one thread per
core) and Numba's parallel kernels each start a thread per core in every one of those
processes, and OpenBLAS's idle threads spin after a call on the cores the other
processes compute on. Measured on 2 cores: two processes each multiplying 400 x 400
matrices 300 times take 2.4 s each at once with two BLAS threads apiece, against 0.45 s
for one alone, and 0.81 s each at once with one thread; the test suite under
``pytest -n auto`` took 327 s with the libraries' defaults and 265 s with one thread
per test process (and 2.1 fewer CPU-minutes). A curve's own kernels make few BLAS calls:
the speed table's curves are as fast either way (within the run-to-run noise) and
every k is the same to the bit. No kernel here gains from a second BLAS thread (a
serial curve took 38.6 s with one and 38.7 s with two).

:func:`single_threaded` is for a worker process (its pools stay at one thread);
:func:`limited` for the process that starts the workers and computes beside them (the
inflation of a curve), for as long as they run.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import numba
from threadpoolctl import threadpool_limits

__all__ = ["limited", "single_threaded"]


def single_threaded() -> None:
    """In a worker process: Numba's kernels and every BLAS library on one thread."""
    numba.set_num_threads(1)
    threadpool_limits(1, user_api="blas")


@contextlib.contextmanager
def limited() -> Iterator[None]:
    """The calling thread's Numba kernels and the process's BLAS libraries on one thread
    inside the block, as they were after it."""
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        with threadpool_limits(1, user_api="blas"):
            yield
    finally:
        numba.set_num_threads(before)
