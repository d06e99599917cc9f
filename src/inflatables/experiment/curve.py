"""One curve: the protocol run on one mesh as a job (:class:`CurveJob`: the inflation
step, and at each pressure it reaches a compression step on the schedule of
:mod:`inflatables.experiment.schedule`, each pressure handed to a callback as soon as its
sweep is done), the record of one pressure (:func:`record`: k from the force-closure
curve, R, H, V and the top strains) and :func:`run_curve`, the job with :func:`record` as
its callback.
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
from .analysis import fit_stiffness, fit_stiffness_after_threshold, top_fraction_mean
from .protocol import (
    CompressionSweep,
    Curve,
    Inflated,
    PressureLimitError,
    PressureRecord,
    Protocol,
    WarmStart,
)
from .schedule import Compressions
from .setup import Experiment, experiment
from .steps import InflationStep


def record(exp: Experiment, inflated: Inflated, sweep: CompressionSweep,
           keep_states: bool = False) -> PressureRecord:  # fmt: skip
    """k from the sweep's force-closure curve, and R, H, V and the strains at p (and the
    state at each closure with ``keep_states``)."""
    disp = np.r_[0.0, exp.closures]
    window = exp.protocol.fit_window(exp.particle.radius)
    if exp.protocol.contact_threshold > 0:
        k, b, _ = fit_stiffness_after_threshold(
            disp, sweep.forces, window, exp.protocol.contact_threshold,
            exp.protocol.fit_through_origin,
        )  # fmt: skip
    else:
        k, b = fit_stiffness(disp, sweep.forces, window, exp.protocol.fit_through_origin)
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
        closed_states=sweep.states if keep_states else (),
    )


class CurveJob:
    """The steps of one curve, run in order (FElupe's ``Job(steps, callback)`` pattern):
    the inflation step (:class:`~inflatables.experiment.steps.InflationStep`) and, at each
    pressure it reaches, a compression step (:class:`~inflatables.experiment.steps.
    CompressionStep`), scheduled by :class:`~inflatables.experiment.schedule.Compressions`
    over ``jobs`` processes. ``progress(n)`` is called with the number of equilibria just
    finished.
    """

    def __init__(self, exp: Experiment, jobs: int,
                 progress: Callable[[int], None] | None = None):  # fmt: skip
        if not (isinstance(jobs, int) and jobs >= 1):
            raise ValueError(f"jobs = {jobs!r}: must be an integer >= 1")
        self.exp, self.jobs, self.progress = exp, jobs, progress
        self.stats = SolverStats()
        self.limit: dict | None = None

    def _tick(self, n: int) -> None:
        if self.progress is not None:
            self.progress(n)

    def evaluate(self, callback: Callable[[Inflated, CompressionSweep], None],
                 up_to_limit: bool = False) -> None:  # fmt: skip
        """Run the steps; ``callback(state, sweep)`` with each pressure's inflated state
        and compression sweep, in order of pressure, as soon as the sweep is done.

        A pressure the particle cannot hold raises :class:`PressureLimitError`; with
        ``up_to_limit`` the job instead ends at the highest pressure held (if at least two
        are), the limit kept in :attr:`limit`. The solver counts of every step are summed
        in :attr:`stats`.
        """
        exp, linear = self.exp, self.exp.factoriser()
        inflated: list[Inflated] = []
        with Compressions(exp, self.jobs, self._tick) as compressions:
            try:
                for state in InflationStep(exp).generate(linear, self.stats):
                    inflated.append(state)
                    self._tick(1)
                    compressions.submit(state)
            except PressureLimitError as exc:
                if not (up_to_limit and len(inflated) >= 2):
                    raise
                self.limit = {"message": str(exc), "held_kPa": exc.held_kpa}
            compressions.inflated()
            for state, sweep in zip(inflated, compressions.results(), strict=True):
                self.stats.merge(sweep.stats)
                callback(state, sweep)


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
    callback: Callable[[PressureRecord], None] | None = None,
    warm: WarmStart | None = None,
    keep_states: bool = False,
) -> Curve:
    """Run the protocol on one mesh (``built``: the model already built on it).

    The inflation sweep is sequential (each pressure starts from the previous inflated
    state); the compression sweeps at different pressures are independent and run in
    ``jobs`` processes when ``jobs > 1`` (None: min(cores, 4)), each started as soon as
    its inflated state is reached (:class:`CurveJob`). ``progress(n)`` is called with
    the number of equilibria just finished, ``callback(record)`` with each pressure's
    :class:`PressureRecord` (in order of pressure) as soon as it is complete.

    A pressure the particle cannot hold raises :class:`PressureLimitError`; with
    ``up_to_limit`` the curve instead ends at the highest pressure held (if at least two
    are), the limit recorded in :attr:`Curve.limit`.

    ``warm``: start each equilibrium from a nearby problem's curve on the same mesh
    (:class:`WarmStart`, e.g. ``WarmStart.from_curve(other)``); ``keep_states``: keep the
    state at every closure in the records (``closed_states``), so that this curve can be
    one.
    """
    start = time.perf_counter()
    if jobs is None:
        jobs = min(os.cpu_count() or 1, 4)
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ValueError(f"jobs = {jobs!r}: must be an integer >= 1")
    exp = experiment(spec, model, mesh, protocol, solver, built, warm)
    records: list[PressureRecord] = []

    def recorded(state: Inflated, sweep: CompressionSweep) -> None:
        records.append(record(exp, state, sweep, keep_states))
        if callback is not None:
            callback(records[-1])

    job = CurveJob(exp, jobs, progress)
    job.evaluate(recorded, up_to_limit)
    built, solve = exp.built, exp.solve
    summary = built.summary()
    return Curve(
        seed=int(mesh.info.get("seed", 0)),
        mesh_counts={**mesh.counts(), "springs": summary.get("springs")},
        model_summary=summary,
        model_line=built.summary_line(),
        records=tuple(records),
        wall_time=time.perf_counter() - start,
        solver_stats={
            **job.stats.as_dict(),
            "force_tol_N": solve.force_tol,
            "method": solve.method,
            "jobs": jobs,
        },  # fmt: skip
        limit=job.limit,
    )
