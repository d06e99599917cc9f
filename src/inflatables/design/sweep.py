"""Design sweeps: a space-filling sample of a design space, run as a study on Dask.

A sweep is a study (:mod:`inflatables.studies.runner`): one
:class:`~inflatables.studies.runner.Case` per feasible design point, each cached under
its key, so a killed sweep resumes and a longer sample (``n`` larger, same seed)
computes only the new points. It runs on
``dask.distributed``: by default a :class:`distributed.LocalCluster` of one single-threaded
worker process per core of this machine, or, given a scheduler address, the cluster
behind it with no other change (the cases and results are plain picklable data, and the
package must be importable on its workers). Every design point ends in one outcome:

- ``ok``: k(p), R(p) at every sweep pressure;
- ``limit``: the particle balloons; its results up to the highest pressure it holds;
- ``failed``: no result (a minimiser that did not converge, a mesh gmsh could not make),
  with the reason;
- ``infeasible``: the ratios make no particle (the geometry's reason); not run;
- ``pending``: not computed yet (an atlas written from the cache alone while the sweep
  is unfinished, ``cached_only``).

:func:`atlas_rows` turns the results into the atlas's tidy table (one row per design and
pressure); :func:`outcome_rows` keeps one row per design with its outcome, so nothing is
lost.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.contracts import ParticleModel
from ..moved import renamed
from ..studies.result import CaseResult
from ..studies.runner import Case, cached_results, in_cache, run_case, run_study
from ..units import psi_to_kpa
from .space import DesignPoint, DesignSpace

#: Default sweep pressures: 0 to 1 psi in 0.25 psi steps (the type I experiments' range,
#: and where type II particles of the paper still hold), kPa.
DEFAULT_PRESSURES_KPA = tuple(float(p) for p in psi_to_kpa(np.arange(0.0, 1.001, 0.25)))


@dataclass(frozen=True)
class DesignSweep:
    """A design sweep: the space, its sample and how each design is simulated (the
    model, the pressures in kPa, the mesh size as a multiple of t)."""

    space: DesignSpace
    n: int
    model: ParticleModel
    pressures_kpa: tuple[float, ...] = DEFAULT_PRESSURES_KPA
    mesh_per_t: float = 1.0
    seed: int = 0
    method: str = "sobol"
    #: designs added after the sample (ratios in the order of ``space.names``), e.g. by
    #: adaptive sampling (:func:`extend_adaptively`); numbered n, n + 1, ...
    extra: tuple[tuple[float, ...], ...] = ()

    def points(self) -> list[DesignPoint]:
        points = self.space.sample(self.n, self.seed, self.method)
        for j, row in enumerate(self.extra):
            points.append(self.space.point(self.n + j, self.space.ratios(row)))
        return points

    def cases(self, points: Sequence[DesignPoint] | None = None) -> list[Case | None]:
        """One case per design point (None where the point is infeasible)."""
        points = self.points() if points is None else points
        mesh = self.mesh_per_t * self.space.thickness
        out: list[Case | None] = []
        for p in points:
            if p.particle is None:
                out.append(None)
                continue
            tags = tuple(sorted({**p.ratios, "t_mm": p.thickness, "design": p.index}.items()))
            out.append(Case(p.particle, self.model, self.pressures_kpa, mesh_size=mesh,
                            label=f"design {p.index}", tags=tags))  # fmt: skip
        return out


def run_single_threaded(case: Case) -> dict:
    """:func:`~inflatables.studies.runner.run_case` on a worker that shares the machine with
    others: the kernels' and BLAS's threads limited to one (the workers already use the
    cores, :mod:`inflatables.threads`)."""
    from ..threads import single_threaded

    single_threaded()
    return run_case(case)


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None):
    """A ``distributed.Client``: on the cluster at ``scheduler`` (an address such as
    ``tcp://10.0.0.5:8786``), or on a new LocalCluster of ``workers`` single-threaded
    worker processes (None: one per core). The local cluster is closed afterwards."""
    from distributed import Client, LocalCluster

    if scheduler:
        client = Client(scheduler, timeout="30s")
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1
    # Dask's own warnings (a worker's unmanaged memory, a slow event loop, a task that
    # raised: our cases return their failures instead) are not the user's business here
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)  # fmt: skip
    try:
        with Client(cluster) as client:
            yield client
    finally:
        cluster.close()


def run_sweep(
    sweep: DesignSweep,
    cache: Path,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = False,
    local: bool = False,
    task: Callable[[Case], dict] = run_single_threaded,
    cached_only: bool = False,
) -> tuple[list[DesignPoint], list[CaseResult | None]]:
    """The sweep's design points and their results (None for infeasible points), from
    ``cache`` where present, the rest computed on Dask (``local``: on a local process
    pool instead, for comparisons; the results are the same; ``cached_only``: not
    computed, but recorded as pending). Where every design is cached no cluster is
    started (a resumed adaptive sweep lists its designs again each round)."""
    points = sweep.points()
    cases = sweep.cases(points)
    feasible = [c for c in cases if c is not None]
    if not feasible:
        results: list[CaseResult] = []
    elif cached_only:
        pending = CaseResult(pending="not computed yet: not in the cache")
        results = [r if r is not None else pending
                   for r in cached_results(feasible, cache)]  # fmt: skip
    elif all(in_cache(feasible, cache)):  # nothing to compute: no cluster or pool started
        results = run_study(feasible, cache, progress=progress, task=task)
    elif local:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
            results = run_study(feasible, cache, executor=pool, progress=progress, task=task)
    else:
        with dask_client(scheduler, workers) as client:
            results = run_study(feasible, cache, executor=client.get_executor(),
                                progress=progress, task=task)  # fmt: skip
    found = iter(results)
    return points, [None if c is None else next(found) for c in cases]


def outcome(result: CaseResult | None) -> str:
    """``ok``, ``limit``, ``failed``, ``infeasible`` or ``pending`` (module doc)."""
    return "infeasible" if result is None else result.outcome


def outcome_rows(points: Sequence[DesignPoint], results: Sequence[CaseResult | None]) -> dict:
    """One row per design point: its ratios, outcome, reason and wall time."""
    names = list(points[0].ratios) if points else []
    rows: dict[str, list] = {k: [] for k in ("design", *names, "t_mm", "outcome", "reason",
                                             "p_max_held_kPa", "wall_time_s")}  # fmt: skip
    for p, r in zip(points, results, strict=True):
        rows["design"].append(p.index)
        for name in names:
            rows[name].append(p.ratios[name])
        rows["t_mm"].append(p.thickness)
        kind = outcome(r)
        rows["outcome"].append(kind)
        reason = p.infeasible if r is None else r.reason
        rows["reason"].append(" ".join(str(reason).split()))
        held = float(r.pressures_kpa.max()) if r is not None and kind in ("ok", "limit") \
            else float("nan")
        rows["p_max_held_kPa"].append(held)
        rows["wall_time_s"].append(float("nan") if r is None else r.wall_time_s)
    return rows


def atlas_rows(points: Sequence[DesignPoint], results: Sequence[CaseResult | None]) -> dict:
    """The atlas's tidy table: one row per design with a result and pressure held: the
    ratios, t (mm), p (kPa), k (N/mm), k0/t (N/mm^2), k/k0, R (mm) and R/R0."""
    names = list(points[0].ratios) if points else []
    keys = ("design", *names, "t_mm", "pressure_kPa", "k_N_per_mm", "k0_over_t_N_per_mm2",
            "k_over_k0", "radius_mm", "R_over_R0")  # fmt: skip
    rows: dict[str, list] = {k: [] for k in keys}
    for p, r in zip(points, results, strict=True):
        if outcome(r) not in ("ok", "limit"):
            continue
        assert r is not None and r.table is not None
        k, radius = r.stiffness, r.radius
        for i, pressure in enumerate(r.table["pressure_kPa"]):
            rows["design"].append(p.index)
            for name in names:
                rows[name].append(p.ratios[name])
            rows["t_mm"].append(p.thickness)
            rows["pressure_kPa"].append(float(pressure))
            rows["k_N_per_mm"].append(float(k[i]))
            rows["k0_over_t_N_per_mm2"].append(float(k[0] / p.thickness))
            rows["k_over_k0"].append(float(k[i] / k[0]))
            rows["radius_mm"].append(float(radius[i]))
            rows["R_over_R0"].append(float(radius[i] / radius[0]))
    return rows


#: the names of 0.6 (deprecated, removed in 0.8)
__getattr__ = renamed(__name__, {"Sweep": "DesignSweep"})
