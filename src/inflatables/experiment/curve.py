"""One curve: the protocol run on one mesh (:func:`run_curve`: inflate at every
pressure, compress each inflated state on the schedule of :mod:`inflatables.experiment.
schedule`, fit and record), and the record of one pressure (:func:`record`: k from the
force-closure curve, R, H, V and the top strains).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import numpy as np

from ..core.contracts import BuiltModel, ParticleModel, ParticleSpec
from ..core.mesh import Mesh
from ..solvers import (
    SolverOptions,
)
from ..solvers.policies import SolverStats
from .analysis import fit_stiffness, top_fraction_mean
from .protocol import (
    CompressionSweep,
    Curve,
    Inflated,
    PressureLimitError,
    PressureRecord,
    Protocol,
)
from .schedule import Compressions
from .setup import Experiment, experiment
from .steps import inflate


def record(exp: Experiment, inflated: Inflated, sweep: CompressionSweep) -> PressureRecord:
    """k from the sweep's force-closure curve, and R, H, V and the strains at p."""
    disp = np.r_[0.0, exp.closures]
    k, b = fit_stiffness(
        disp, sweep.forces, exp.protocol.fit_window(exp.particle.radius),
        exp.protocol.fit_through_origin,
    )  # fmt: skip
    x = inflated.x
    radius, height = exp.built.size(x)
    strains = exp.built.strains(x)
    by_volume = strains.weights if strains.volumes is None else strains.volumes
    return PressureRecord(
        pressure=inflated.pressure,
        stiffness=k,
        intercept=b,
        radius=radius,
        height=height,
        cavity_volume=exp.built.volume_factor * exp.volume.value(x),
        top_strain=top_fraction_mean(strains.values, exp.protocol.top_fraction, strains.weights),
        top_strain_by_volume=top_fraction_mean(
            strains.values, exp.protocol.top_fraction, by_volume
        ),  # fmt: skip
        closures=disp,
        forces=sweep.forces,
        forces_other_plate=sweep.others,
        iterations=(inflated.iterations, *sweep.iterations),
        inflated=x,
        compressed=sweep.x,
    )


def run_curve(
    spec: ParticleSpec,
    model: ParticleModel,
    mesh: Mesh,
    protocol: Protocol,
    solver: SolverOptions | None = None,
    progress: Callable[[int], None] | None = None,
    jobs: int | None = None,
    built: BuiltModel | None = None,
    up_to_limit: bool = False,
) -> Curve:
    """Run the protocol on one mesh (``built``: the model already built on it).

    The inflation sweep is sequential (each pressure starts from the previous inflated
    state); the compression sweeps at different pressures are independent and run in
    ``jobs`` processes when ``jobs > 1`` (None: min(cores, 4)), each started as soon as
    its inflated state is reached (:class:`Compressions`). ``progress(n)`` is called with
    the number of equilibria just finished.

    A pressure the particle cannot hold raises :class:`PressureLimitError`; with
    ``up_to_limit`` the curve instead ends at the highest pressure held (if at least two
    are), the limit recorded in :attr:`Curve.limit`.
    """
    start = time.perf_counter()
    if jobs is None:
        jobs = min(os.cpu_count() or 1, 4)
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ValueError(f"jobs = {jobs!r}: must be an integer >= 1")
    exp = experiment(spec, model, mesh, protocol, solver, built)
    built, solve = exp.built, exp.solve
    linear = exp.factoriser()
    stats = SolverStats()

    def tick(n: int) -> None:
        if progress is not None:
            progress(n)

    inflated: list[Inflated] = []
    limit = None
    with Compressions(exp, jobs, tick) as compressions:

        def reached(state: Inflated) -> None:
            inflated.append(state)
            compressions.submit(state)

        try:
            inflate(exp, linear, stats, tick, reached)
        except PressureLimitError as exc:
            if not (up_to_limit and len(inflated) >= 2):
                raise
            limit = {"message": str(exc), "held_kPa": exc.held_kpa}
        compressions.inflated()
        sweeps = compressions.results()
    for sweep in sweeps:
        stats.merge(sweep.stats)
    summary = built.summary()
    return Curve(
        seed=int(mesh.info.get("seed", 0)),
        mesh_counts={**mesh.counts(), "springs": summary.get("springs")},
        model_summary=summary,
        model_line=built.summary_line(),
        records=tuple(record(exp, s, w) for s, w in zip(inflated, sweeps, strict=True)),
        wall_time=time.perf_counter() - start,
        solver_stats={
            **stats.as_dict(),
            "force_tol_N": solve.force_tol,
            "method": solve.method,
            "jobs": jobs,
        },  # fmt: skip
        limit=limit,
    )
