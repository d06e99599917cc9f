"""Work handed to worker processes is fixed when handed out: a curve's sweeps under
delayed hand-outs, slow pickling and CPU load give the serial run's k to the bit, and
frozen tasks do not see later changes of what they were made from."""

from __future__ import annotations

import multiprocessing.reduction
import os
import pickle
import random
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from inflatables.experiment.curve import run_curve
from inflatables.experiment.protocol import Protocol
from inflatables.experiment.schedule import Compressions
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.models.continuum import ContinuumModel
from inflatables.solvers.policies import Equilibrium
from inflatables.tasks import freeze, run_frozen
from inflatables.units import kpa_to_mpa

RUNS = 20


def _cpu_load(n: int) -> list[subprocess.Popen]:
    """``n`` processes that spin on the cores beside the curve."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


@pytest.mark.slow
def test_sweeps_handed_out_late_and_pickled_slowly_under_load_give_the_serial_k(monkeypatch):
    """The race of issue 29: the pool's task thread pickled the whole experiment while this
    process inflated and filled its terms' caches ("dictionary changed size during
    iteration" one run in four on a loaded machine: the first inflation above 0 fills the
    cached properties of the cavity volume and the dilatation's layout). Here every
    hand-out waits a random 0-30 ms, every inflation starts after a random 0-0.3 s, the
    task thread sleeps (the GIL released) on every array and dict it pickles, so the
    inflation runs on in the middle of every pickling, and a process spins on a core
    (two under ``pytest -n auto``, with the other test process): 20 parallel curves, each
    with the forces and k of the serial run to the bit."""
    spec = TypeI.from_ratios(r_over_t=0.0)
    model = ContinuumModel()
    mesh = mesh_particle(spec, 2.0, 0, *model.mesh_options)
    protocol = Protocol(tuple(kpa_to_mpa(v) for v in (0.0, 3.0, 6.0)), closure=0.7)
    serial = run_curve(spec, model, mesh, protocol, jobs=1)

    rng = random.Random(29)
    hand_out = Compressions._hand_out

    def late_hand_out(self):
        time.sleep(rng.uniform(0.0, 0.03))  # with the lock held, as a slow pool would
        hand_out(self)

    def slow_reducer(self, obj):
        if isinstance(obj, np.ndarray | dict):
            time.sleep(0.002)  # another thread runs meanwhile
        return NotImplemented

    parent = os.getpid()
    call = Equilibrium.__call__

    def late_inflation(self, energy, x0, what, **options):
        if os.getpid() == parent and what.startswith("inflation"):
            time.sleep(rng.uniform(0.0, 0.3))  # the next pressure starts during the pickling
        return call(self, energy, x0, what, **options)

    monkeypatch.setattr(Equilibrium, "__call__", late_inflation)
    monkeypatch.setattr(Compressions, "_hand_out", late_hand_out)
    monkeypatch.setattr(multiprocessing.reduction.ForkingPickler, "reducer_override",
                        slow_reducer, raising=False)  # fmt: skip
    load = _cpu_load(1)  # with the suite's other test process: both cores busy
    try:
        for run in range(RUNS):
            curve = run_curve(spec, model, mesh, protocol, jobs=2)
            assert np.array_equal(curve.stiffness, serial.stiffness), run
            for a, b in zip(curve.records, serial.records, strict=True):
                assert np.array_equal(a.forces, b.forces), (run, a.pressure)
                assert np.array_equal(a.compressed, b.compressed), (run, a.pressure)
    finally:
        for process in load:
            process.kill()
            process.wait()
    assert serial.k0 > 0 and serial.stiffness.size == 3


class _RecordingPool:
    """A pool that keeps the arguments it is handed (and runs nothing)."""

    def __init__(self):
        self.handed: list[tuple] = []

    def apply_async(self, func, args, callback=None, error_callback=None):
        self.handed.append(args)


def test_a_sweep_task_carries_only_an_index_a_pressure_and_its_own_state():
    """What the pool's task thread pickles, whenever it does: no experiment (the workers
    inherit it when forked), and a copy of the inflated state that no one else holds."""
    from inflatables.experiment.protocol import Inflated

    class Experiment:  # what Compressions reads of one
        protocol = Protocol(tuple(kpa_to_mpa(v) for v in (0.0, 1.0)))
        closures = np.array([0.35])

    compressions = Compressions(Experiment(), 2, lambda n: None)
    if not compressions.parallel:
        pytest.skip("this platform cannot fork worker processes")
    pool = compressions.pool = _RecordingPool()
    state = Inflated(0.0, np.ones((4, 3)), 0)
    compressions.submit(state)
    ((task,),) = pool.handed
    index, pressure, x = task
    assert (index, pressure) == (0, 0.0) and type(pressure) is float
    assert isinstance(x, np.ndarray) and np.array_equal(x, state.x)
    assert not np.shares_memory(x, state.x)  # the state may change: the task's does not
    state.x[0, 0] = 7.0
    assert x[0, 0] == 1.0


def _sum_of(values: dict) -> float:
    return float(sum(values["numbers"]))


def test_a_frozen_task_does_not_see_later_changes():
    """:func:`freeze` pickles at hand-out: a change after it does not reach the worker."""
    values = {"numbers": [1.0, 2.0]}
    task = freeze(_sum_of, values)
    values["numbers"].append(100.0)
    values["late"] = True
    assert run_frozen(task) == 3.0
    with ProcessPoolExecutor(1) as pool:
        frozen = pool.submit(run_frozen, freeze(_sum_of, values))
        values["numbers"].append(1000.0)  # after the hand-out: not seen
        assert frozen.result() == 103.0


def test_a_task_that_cannot_be_pickled_fails_where_it_is_handed_out():
    """Not later in the pool's thread, where the error would surface as a hang or at
    another task's wait."""
    with pytest.raises((pickle.PicklingError, AttributeError, TypeError)):
        freeze(lambda: 1)
