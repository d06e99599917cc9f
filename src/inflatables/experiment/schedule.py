"""The schedule of a curve's compression sweeps: one per inflated state, in forked worker
processes while the inflation goes on (:class:`Compressions`), the longest first, each
handed out as an index, a pressure and a private copy of its state (the workers inherit
the experiment when they are forked: :mod:`inflatables.tasks`).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import multiprocessing.pool
import threading
import time
from collections.abc import Iterator

import numpy as np

from .. import interrupts, threads
from .protocol import CompressionSweep, Inflated
from .setup import Experiment
from .steps import compress


def worker_init() -> None:
    """Worker initialiser (:func:`inflatables.interrupts.worker_init`: the run that forked
    this worker handles Ctrl-C and SIGTERM, and the worker dies with it). Parallel kernels
    and BLAS run on one thread in a worker (the processes already use the cores,
    :mod:`inflatables.threads`)."""
    interrupts.worker_init()
    threads.single_threaded()  # the sweeps share the cores: no threads within each


#: The experiment a forked sweep worker compresses on: inherited when the worker is forked
#: (:func:`_sweep_worker_init`), before the inflation starts, never pickled, never changed
#: by the process that inflates (a forked worker has its own copy of memory).
_WORKER_EXPERIMENT: Experiment | None = None


def _sweep_worker_init(exp: Experiment) -> None:
    """Initialiser of a sweep worker: the experiment it inherited, and :func:`worker_init`."""
    global _WORKER_EXPERIMENT
    _WORKER_EXPERIMENT = exp
    worker_init()


def _compress_task(task: tuple[int, float, np.ndarray]) -> tuple[int, CompressionSweep]:
    """A sweep in a worker: the task carries only what changes from sweep to sweep."""
    i, pressure, x_inflated = task
    assert _WORKER_EXPERIMENT is not None, "a sweep worker is made by Compressions"
    return i, compress(_WORKER_EXPERIMENT, pressure, x_inflated)


class Compressions:
    """The compression sweeps of a curve, one per inflated state, started as the inflation
    reaches each: with ``jobs > 1`` in that many forked processes (where the platform
    allows), so the sweeps of the pressures already held run while the inflation goes on
    (and while it searches for a limit point); with ``jobs = 1`` one after the other once
    the inflation is done. A sweep depends on its own pressure and state only, so the
    results do not depend on the schedule. Use as a context manager: leaving it on an
    error, Ctrl-C or SIGTERM stops the workers at once.

    The workers are handed one sweep at a time, and a worker that frees up takes the
    highest pressure inflated so far: the sweeps of the most inflated particles take the
    most iterations, so the last sweeps to run, while other workers may idle, are short
    ones (longest first).

    The inflation counts as one of the ``jobs``: while this process inflates, ``jobs - 1``
    sweeps run, and all ``jobs`` once it is over (:meth:`inflated`). Eleven sweeps and the
    inflation on 2 cores are twelve tasks of about the same length; with both workers
    sweeping beside the inflation (three processes on two cores), the odd eleventh
    sweep ran alone at the end: the Yeoh r/t = 0 curve of ``benchmarks/speed_table.py``
    took a median 21.2 s that way and takes 20.3 s so (six interleaved runs of each on 2
    cores), every k the same to the bit. In parallel the workers and this process compute
    on one thread each (:mod:`inflatables.threads`).
    """

    def __init__(self, exp: Experiment, jobs: int, tick):
        self.exp, self.tick = exp, tick
        self.parallel = (
            jobs > 1 and len(exp.protocol.pressures) > 1
            and "fork" in multiprocessing.get_all_start_methods()
        )  # fmt: skip
        self.workers = min(jobs, len(exp.protocol.pressures))
        self.pool: multiprocessing.pool.Pool | None = None
        self.tasks: list[tuple[int, float, np.ndarray]] = []
        self.waiting: list[tuple[int, float, np.ndarray]] = []  # inflated, not yet handed out
        self.pending: dict[int, multiprocessing.pool.AsyncResult] = {}
        self.running = 0
        self.inflating = True  # while this process inflates, it holds one job's core
        self.lock = threading.Lock()
        self._threads = contextlib.ExitStack()

    def __enter__(self) -> Compressions:
        if self.parallel:
            # The workers are forked now, before the inflation starts: each inherits the
            # experiment as it is (never pickled), and no change this process makes to it
            # while it inflates (its terms' caches fill) can reach them. A task carries
            # only an index, a pressure and a copy of the inflated state (:meth:`submit`).
            ctx = multiprocessing.get_context("fork")
            self.pool = ctx.Pool(self.workers, initializer=_sweep_worker_init,
                                 initargs=(self.exp,))  # fmt: skip
            # this process computes beside its workers: one thread too
            self._threads.enter_context(threads.limited())
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if self.pool is not None:
            with self.lock:
                pool, self.pool = self.pool, None  # no more hand-outs from the callbacks
            if kind is None:
                pool.close()
            else:  # an error, Ctrl-C or SIGTERM: stop the workers now
                pool.terminate()
            pool.join()
        self._threads.close()

    def submit(self, state: Inflated) -> None:
        """Start (or queue) the sweep of the next inflated state: the task is its index,
        its pressure and a copy of the state that nothing else references, so the pool's
        task thread may pickle it whenever it likes (:mod:`inflatables.tasks`)."""
        task = (len(self.tasks), float(state.pressure), np.array(state.x, copy=True))
        self.tasks.append(task)
        if self.parallel:
            with self.lock:
                self.waiting.append(task)
                self._hand_out()

    def _hand_out(self) -> None:
        """Give free workers the highest pressures waiting (call with the lock held); while
        this process inflates, one worker fewer."""
        free = self.workers - (1 if self.inflating else 0)
        while self.pool is not None and self.waiting and self.running < free:
            task = max(self.waiting, key=lambda t: t[1])
            self.waiting.remove(task)
            self.running += 1
            self.pending[task[0]] = self.pool.apply_async(
                _compress_task, (task,), callback=self._finished, error_callback=self._finished
            )

    def _finished(self, _result) -> None:
        """A sweep ended (the pool's result thread): its worker takes the next one."""
        with self.lock:
            self.running -= 1
            self._hand_out()

    def inflated(self) -> None:
        """The inflation is over (or stopped at a limit): its core takes sweeps too."""
        with self.lock:
            self.inflating = False
            self._hand_out()

    def results(self) -> Iterator[CompressionSweep]:
        """The sweeps of every submitted state, in order, each as soon as it is done (waits
        that see Ctrl-C and SIGTERM, :mod:`inflatables.interrupts`)."""
        if not self.parallel:
            for _, p, x in self.tasks:
                sweep = compress(self.exp, p, x)
                self.tick(len(self.exp.closures))
                yield sweep
            return
        for i in range(len(self.tasks)):
            while i not in self.pending:  # not handed out yet: a worker frees up for it
                interrupts.check()
                time.sleep(interrupts.POLL)
            sweep = interrupts.wait(self.pending[i])[1]
            self.tick(len(self.exp.closures))
            yield sweep
