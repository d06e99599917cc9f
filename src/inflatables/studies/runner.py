"""Running many cases: each cached on disk, run on any executor.

A :class:`Case` is one call of :func:`~inflatables.experiment.simulate.simulate` on one mesh seed:
particle, model, pressures (kPa), mesh size, seed, protocol overrides and solver options.
Its :meth:`Case.key` hashes every input and :data:`RESULTS_SCHEMA`, the version of the
results, so a result is reused only by the very same case computed by code that gives
the same numbers (the rule for bumping it: CONTRIBUTING.md). :func:`run_study` looks each case up in
the cache folder, runs the missing ones on an executor and stores each result as soon as
it arrives (written to a temporary file and renamed, so a killed study leaves only whole
results); a re-run resumes where it stopped and a finished study re-renders at once.

The executor is anything with the :class:`concurrent.futures.Executor` interface: by
default a local process pool with ``jobs`` workers (``jobs = 1`` runs here), and e.g.
``distributed.Client(...).get_executor()`` runs the same study on a Dask cluster. A case
and its result are plain picklable data. A case whose particle cannot hold all its
pressures (a limit point) keeps the pressures it holds and says so in ``limit``. A
continuum case also keeps its strain cross-sections at the highest pressure
(``sections``, see :meth:`~inflatables.experiment.simulate.SimulationResult.strain_sections`).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import interrupts
from ..core.contracts import ParticleModel
from ..experiment.protocol import PressureLimitError
from ..experiment.schedule import worker_init
from ..geometry.particles import TypeI, TypeII
from ..output.folder import write_atomically
from ..solvers import SolverOptions
from ..tasks import freeze, run_frozen
from ..version import __version__
from .result import CaseResult

#: The version of the results. Bump it with every change that can move a number a user
#: sees (a default, a tolerance, a protocol detail, a solver change that lands elsewhere),
#: and say so in CHANGELOG.md: cached cases are keyed by it, so the bump recomputes them.
RESULTS_SCHEMA = 5


@dataclass(frozen=True)
class Case:
    """One simulation of a study (lengths mm, pressures kPa)."""

    particle: TypeI | TypeII
    model: ParticleModel
    pressures_kpa: tuple[float, ...]
    mesh_size: float = 1.0
    seed: int = 0
    protocol: tuple[tuple[str, object], ...] = ()  # Protocol overrides as (name, value)
    solver: SolverOptions = field(default_factory=SolverOptions)
    label: str = ""  # for tables and figures; not part of the key
    tags: tuple[tuple[str, str | float], ...] = ()  # what it stands for in a study; not keyed

    def inputs(self) -> dict:
        """Every input that determines the result and the results schema, as JSON-ready
        values, and the package version that computed it (recorded, not keyed)."""
        return {
            "particle": self.particle.describe(),
            "model": self.model.describe(),
            "pressures_kPa": [float(p) for p in self.pressures_kpa],
            "mesh_size_mm": float(self.mesh_size),
            "seed": int(self.seed),
            "protocol": {k: v for k, v in self.protocol},
            "solver": self.solver.describe(),
            "results_schema": RESULTS_SCHEMA,
            "version": __version__,
        }

    def tag(self, name: str, default: str | float | None = None) -> str | float | None:
        return dict(self.tags).get(name, default)

    def mesh_problem(self) -> str | None:
        """Why this particle cannot be meshed at the case's mesh size (too coarse for its
        wall or height, too fine), or None: checked without meshing."""
        from ..geometry.meshing import check_mesh_options

        try:
            check_mesh_options(self.particle, self.mesh_size, self.seed,
                               *self.model.mesh_options)  # fmt: skip
        except ValueError as exc:
            return str(exc)
        return None

    def key(self) -> str:
        """Hash of the inputs and the results schema (not of the package version: a
        release that moves no number keeps its cache)."""
        keyed = {k: v for k, v in self.inputs().items() if k != "version"}
        text = json.dumps(keyed, sort_keys=True, default=_plain)
        return hashlib.sha256(text.encode()).hexdigest()[:24]


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def run_case(case: Case, jobs: int = 1) -> dict:
    """Simulate one case and return its result as plain data (``jobs``: processes for its
    compression sweeps; its numbers do not depend on them).

    A case that cannot produce a result (a minimiser that does not converge, a mesh gmsh
    cannot make, a mesh size the particle cannot be meshed at) returns
    ``{"failed": message, ...}``: never numbers. Failures are as
    deterministic as results, so they are cached too.
    """
    from ..geometry.meshing import MeshingError
    from ..solvers import ConvergenceError

    start = time.perf_counter()
    problem = case.mesh_problem()  # a design a sweep's mesh cannot mesh fails, with why
    if problem is not None:
        return {"inputs": case.inputs(), "label": case.label,
                "failed": f"cannot be meshed: {problem}", "wall_time_s": 0.0}  # fmt: skip
    try:
        return _run_case(case, start, jobs)
    except (ConvergenceError, PressureLimitError, MeshingError) as exc:
        return {"inputs": case.inputs(), "label": case.label, "failed": str(exc),
                "wall_time_s": time.perf_counter() - start}  # fmt: skip


def _run_case(case: Case, start: float, jobs: int) -> dict:
    from ..experiment.simulate import simulate

    # A particle that balloons keeps the pressures it holds (the curve ends there, its
    # limit recorded; fewer than two held pressures is a failure).
    result = simulate(
        case.particle, case.model, list(case.pressures_kpa), trials=1, seed=case.seed,
        mesh_size=case.mesh_size, solver=case.solver, protocol=dict(case.protocol), jobs=jobs,
        up_to_limit=True,
    )  # fmt: skip
    limit = result.limit
    table = {k: np.asarray(v).tolist() for k, v in result.table().items()}
    curve = result.curves[0]
    return {
        "inputs": case.inputs(),
        "label": case.label,
        "table": table,
        "forces": [r.forces.tolist() for r in curve.records],
        "closures_mm": [r.closures.tolist() for r in curve.records],
        "mesh": curve.mesh_counts,
        "model": curve.model_summary,
        "limit": limit,  # None, or why the requested pressures were cut short
        "sections": [
            {
                **sec,
                "polygons": [np.round(q, 4).tolist() for q in sec["polygons"]],
                "values": np.round(sec["values"], 6).tolist(),
            }
            for sec in result.strain_sections()
        ],  # lambda_1 - 1 on y = 0 at the highest pressure (continuum), for figures
        "wall_time_s": time.perf_counter() - start,
        "host_pid": os.getpid(),
    }


def _store(path: Path, result: dict) -> CaseResult:
    """Write ``result`` atomically; return it as it reads back (tuples become lists), so
    fresh and cached results are the same data."""
    text = json.dumps(result, default=_plain)
    write_atomically(path, text)
    return CaseResult.from_json(json.loads(text))


def cached_results(cases: Sequence[Case], cache: Path, retry_failed: bool = False
                   ) -> list[CaseResult | None]:  # fmt: skip
    """Each case's result from ``cache``, or None where it is not there (or is a failure
    and ``retry_failed``, or a foreign or damaged file: computed again)."""
    results: list[CaseResult | None] = []
    for case in cases:
        path = Path(cache) / f"{case.key()}.json"
        stored = None
        if path.exists():
            try:
                data = json.loads(path.read_text())
                stored = CaseResult.from_json(data) if isinstance(data, dict) else None
            except (ValueError, TypeError):
                stored = None
            if stored is not None and retry_failed and stored.failed is not None:
                stored = None
        results.append(stored)
    return results


def in_cache(cases: Sequence[Case], cache: Path, retry_failed: bool = False) -> list[bool]:
    """Which cases :func:`run_study` will serve from ``cache`` rather than compute."""
    out = []
    for case in cases:
        path = Path(cache) / f"{case.key()}.json"
        hit = path.exists()
        if hit and retry_failed:
            try:
                hit = "failed" not in json.loads(path.read_text())
            except ValueError:
                hit = False
        out.append(hit)
    return out


def _seconds(case: Case) -> float:
    """The estimated time of ``case`` on one core (s; 0 where it cannot be estimated)."""
    from ..experiment.estimates import estimate_case

    try:
        return estimate_case(case).seconds
    except (AttributeError, TypeError, ValueError):
        return 0.0


def run_study(
    cases: Sequence[Case],
    cache: Path,
    jobs: int = 1,
    executor: Executor | None = None,
    progress: bool = False,
    retry_failed: bool = False,
    task: Callable[[Case], dict] | None = None,
) -> list[CaseResult]:
    """Results of ``cases`` in order (:class:`~inflatables.studies.result.CaseResult`),
    from ``cache`` where present, else computed.

    ``executor``: any concurrent.futures executor (None: a process pool of ``jobs``
    workers, or this process when ``jobs == 1``; a case run in this process uses the cores
    for its compression sweeps, min(cores, 4) processes). An executor gets the cases
    longest first (:func:`~inflatables.experiment.estimates.estimate_case`). Each result is
    stored in ``cache`` the moment it arrives, so an interrupted study loses at most the cases in
    flight.
    ``retry_failed``: recompute the cases cached as failures (after a change of solver
    or code that the key does not see), keep the cached results. ``task``: what an
    executor's workers run for a case (default :func:`run_case`).
    """
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ValueError(f"jobs = {jobs!r}: must be an integer >= 1")
    cache = Path(cache)
    cache.mkdir(parents=True, exist_ok=True)
    paths = [cache / f"{case.key()}.json" for case in cases]
    results = cached_results(cases, cache, retry_failed)
    todo = [i for i, r in enumerate(results) if r is None]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(cases), initial=len(cases) - len(todo), unit="case", desc="study")
    try:
        if todo and executor is None and jobs == 1:
            sweeps = min(os.cpu_count() or 1, 4)
            for i in todo:
                results[i] = _store(paths[i], run_case(cases[i], sweeps))
                if bar:
                    bar.update(1)
        elif todo:
            own = executor is None
            pool = executor or ProcessPoolExecutor(max_workers=min(jobs, len(todo)),
                                                   initializer=worker_init)
            try:
                # the longest cases first, so that the last ones to finish are short
                # and no worker idles long at the end (the results do not depend on it)
                # each case pickled here as it is handed out (inflatables.tasks)
                futures = {
                    pool.submit(run_frozen, freeze(task or run_case, cases[i])): i
                    for i in sorted(todo, key=lambda i: -_seconds(cases[i]))
                }
                for future in interrupts.as_completed(list(futures)):  # sees Ctrl-C, SIGTERM
                    # let go of each future once read: a Dask cluster then forgets the
                    # result, and a worker that dies later costs no finished case again
                    i = futures.pop(future)
                    results[i] = _store(paths[i], future.result())
                    if bar:
                        bar.update(1)
            except BaseException:
                if own and isinstance(pool, ProcessPoolExecutor):  # an error, Ctrl-C or
                    interrupts.stop_workers(pool)  # SIGTERM: stop the cases running now
                raise
            finally:
                if own:
                    pool.shutdown(cancel_futures=True)
    finally:
        if bar:
            bar.close()
    return [r for r in results if r is not None]
