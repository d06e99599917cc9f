"""Ensembles of packings over seeds, on Dask: the same particles and protocol from
independent random starts, with the spread over seeds as the error bar of every
measured quantity.

Each seed is one task (:func:`run_seed`): it writes the LAMMPS files in a temporary
folder on its worker, runs them there and returns every file it wrote as bytes, so a
remote cluster (``scheduler``) needs no shared file system; :func:`run_ensemble`
hands the tasks out through :func:`inflatables.design.sweep.dask_client` (a local
cluster of single-threaded workers by default) and :func:`ensemble_stats` turns the
responses into means and standard errors per protocol step. Units as
:mod:`.granular`: the 2d stresses and moduli in N/mm.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..tasks import freeze, run_frozen
from .granular import Compress, Inflate, Response, random_packing, run_inputs, write_inputs
from .tables import Kind


def run_seed(kinds: tuple[Kind, ...], kind_of: np.ndarray, phi: float, seed: int,
             protocol: Compress | Inflate, mpi: int = 1) -> dict[str, bytes]:  # fmt: skip
    """One packing of ``kinds`` (``kind_of`` per particle) from random positions at area
    fraction ``phi`` (``seed``), run through ``protocol``: every file of its folder."""
    from ..threads import single_threaded

    single_threaded()
    packing = random_packing(list(kinds), kind_of, phi, seed)
    with tempfile.TemporaryDirectory(prefix=f"packing_seed_{seed}_") as tmp:
        write_inputs(Path(tmp), packing, protocol)
        run_inputs(Path(tmp), mpi=mpi)
        return {p.name: p.read_bytes() for p in Path(tmp).iterdir() if p.is_file()}


def run_ensemble(kinds: tuple[Kind, ...], kind_of: np.ndarray, phi: float, seeds,
                 protocol: Compress | Inflate, mpi: int = 1, scheduler: str | None = None,
                 workers: int | None = None) -> dict[int, dict[str, bytes]]:  # fmt: skip
    """:func:`run_seed` for every seed of ``seeds`` on Dask: {seed: files}. RuntimeError
    naming the seed if one fails."""
    seeds = [int(s) for s in seeds]
    jobs = [(tuple(kinds), np.asarray(kind_of), float(phi), s, protocol, int(mpi)) for s in seeds]
    return dict(zip(seeds, run_jobs(jobs, scheduler, workers), strict=True))


def run_jobs(jobs: list[tuple], scheduler: str | None = None,
             workers: int | None = None) -> list[dict[str, bytes]]:  # fmt: skip
    """:func:`run_seed` of each argument tuple of ``jobs`` on one Dask cluster, in order.
    RuntimeError naming the seed of the first that fails."""
    from ..design.sweep import dask_client

    tasks = [freeze(run_seed, *job) for job in jobs]
    with dask_client(scheduler, workers or min(len(jobs), _cores())) as client:
        futures = [client.submit(run_frozen, t, pure=False) for t in tasks]
        out = []
        for job, future in zip(jobs, futures, strict=True):
            try:
                out.append(future.result())
            except Exception as exc:
                raise RuntimeError(f"packing seed {job[3]}: {exc}") from None
    return out


def _cores() -> int:
    import os

    return os.cpu_count() or 1


def write_files(folder: Path, files: dict[str, bytes]) -> None:
    """Write a seed's files (:func:`run_seed`) into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        (folder / name).write_bytes(data)


@dataclass(frozen=True)
class EnsembleStats:
    """Per protocol step: the mean over seeds and its standard error (std / sqrt(n),
    ddof 1; nan with one seed) of the area fraction, the 2d pressure, B and G (N/mm)."""

    seeds: int
    inflation: np.ndarray
    mean: dict[str, np.ndarray]
    error: dict[str, np.ndarray]


def mean_and_error(values) -> tuple[np.ndarray, np.ndarray]:
    """The mean over seeds (axis 0) and its standard error std / sqrt(n) (ddof 1; nan
    with one seed)."""
    values = np.asarray(values, dtype=float)
    n = len(values)
    error = (values.std(axis=0, ddof=1) / np.sqrt(n) if n > 1
             else np.full(values.shape[1:], np.nan))  # fmt: skip
    return values.mean(axis=0), error


def ensemble_stats(responses: list[Response]) -> EnsembleStats:
    """Means and standard errors over the responses of one protocol's seeds."""
    if not responses:
        raise ValueError("ensemble_stats: no responses")
    steps = {len(r.phi) for r in responses}
    if len(steps) != 1:
        raise ValueError(f"ensemble_stats: the seeds ran different numbers of steps {steps}")
    n = len(responses)
    fields = {"phi": "phi", "pressure_N_per_mm": "pressure",
              "bulk_modulus_N_per_mm": "bulk_modulus",
              "shear_modulus_N_per_mm": "shear_modulus"}  # fmt: skip
    mean, error = {}, {}
    for name, attr in fields.items():
        mean[name], error[name] = mean_and_error([getattr(r, attr) for r in responses])
    return EnsembleStats(n, responses[0].inflation, mean, error)

