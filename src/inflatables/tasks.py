"""Work handed to other processes, fixed at the moment it is handed out.

A process pool does not pickle a task when it is submitted: ``multiprocessing.Pool``'s
task thread and ``ProcessPoolExecutor``'s queue feeder pickle it later, in another
thread, while the submitting thread goes on. Whatever the task references can then be
changed while it is being pickled (``RuntimeError: dictionary changed size during
iteration``, seen one run in four on a loaded machine when a curve's compression sweeps
were handed the whole experiment while the inflation went on filling its caches), or
captured half-updated, so that a worker's numbers would depend on timing.

Every pool of the package therefore hands out either a task whose contents nothing else
references (a curve's sweeps: index, pressure and a private copy of the inflated state,
with the experiment inherited once by the forked workers, :mod:`inflatables.experiment.protocol`),
or a task pickled here, in the handing-out thread, at submission (:func:`freeze`), which
the worker unpickles and runs (:func:`run_frozen`). Later changes of the objects the task
was made from cannot reach the worker.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable
from typing import Any

__all__ = ["freeze", "run_frozen"]


def freeze(func: Callable[..., Any], *args: Any) -> bytes:
    """``func(*args)`` as bytes, pickled now in the calling thread (``func`` and every
    argument must be picklable: module-level functions, plain data)."""
    return pickle.dumps((func, args), protocol=pickle.HIGHEST_PROTOCOL)


def run_frozen(task: bytes) -> Any:
    """Run a task made by :func:`freeze` (in the worker)."""
    func, args = pickle.loads(task)
    return func(*args)
