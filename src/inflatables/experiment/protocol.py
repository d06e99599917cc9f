"""The paper's experiment on one mesh: inflate, touch, close, fit, record.

At each pressure p (increasing from 0):

1. **inflate** the free particle from the previous inflated state to equilibrium at p
   (energy U_elastic - p V); record R(p), H(p), V(p) and the top 1% of strains;
2. **touch**: place the two plates at first contact with the inflated particle;
3. **close** them (both by half the closure, or one by all of it: the same equilibrium
   up to a rigid translation) in steps of 0.35 mm up to the total closure, by default the
   experiments' 2 mm of plate travel from the first contact ("The maximum displacement
   is 2 mm", Methods; 10% of 2R for the type I particles, 5% for the type II discs; a
   fraction of 2R instead with ``max_strain``), minimising at fixed p after each step,
   and record the normal force on one plate;
4. **fit** k (N/mm) by least squares over the closures in the fit window (default: all
   of them), and **record** everything measured at p.

Every equilibrium must reach the force tolerance; otherwise the curve stops with an
error (:class:`PressureLimitError` if the inflation itself fails), never with a number.
How an equilibrium is found (FIRE fallback, increment cutting, staggered friction) is
the business of :mod:`inflatables.solvers.policies`; this module only says what is
solved, in which order, and what is measured.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import multiprocessing.pool
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from .. import interrupts, threads
from ..core.contracts import BuiltModel, ContactTerm, ParticleModel, ParticleSpec
from ..core.energy import Total
from ..core.mesh import Mesh
from ..solvers import (
    Cholesky,
    ConvergenceError,
    MinimizeResult,
    SecantMemory,
    SolverOptions,
    dof_permutation,
)
from ..solvers.lagging import FollowingLag
from ..solvers.linear import fill_reducing_ordering
from ..solvers.policies import Equilibrium, SolverStats, Staggering, cut_increments
from ..terms.pressure import CavityVolume, PressureLoad, QuadraticCavityVolume, cavity_volume
from ..units import mpa_to_kpa
from .analysis import fit_stiffness, rigid_align, top_fraction_mean


class PressureLimitError(RuntimeError):
    """The particle cannot be held in equilibrium at a requested pressure.

    ``held_kpa`` is the highest requested pressure that was held (kPa).
    """

    def __init__(self, message: str, held_kpa: float = 0.0):
        super().__init__(message)
        self.held_kpa = held_kpa


#: The experiments' plate travel (mm): "The maximum displacement is 2 mm" (paper, Methods).
EXPERIMENT_CLOSURE = 2.0

#: Ways of moving the plates (see :class:`Protocol`).
MOVING = ("both", "one")


@dataclass(frozen=True)
class Protocol:
    """Compression protocol (lengths in mm, pressures in MPa).

    pressures : increasing, starting at 0 (k0 is the stiffness at p = 0).
    step : plate closure per step (paper 0.35 mm).
    closure : total plate closure (mm), counted from the first contact. The default
        (``closure`` and ``max_strain`` both None) is the experiments' protocol,
        :data:`EXPERIMENT_CLOSURE` = 2 mm whatever the particle's size (10% of 2R for
        the 20 mm type I particles, 5% for the 40 mm type II discs).
    max_strain : total closure as a fraction of the undeformed diameter 2R instead
        (docs/errata.md, 6: the paper's "10%"); give ``closure`` or ``max_strain``.
    fit_closure, fit_max_strain : the fit window in mm or as a fraction of 2R (at most
        the total closure; default: the whole closure).
    fit_through_origin : fit F = k d instead of F = k d + b.
    top_fraction : fraction of largest strains averaged for the "top 1%" (0.01).
    moving : ``"both"`` plates close symmetrically by half the closure each, or ``"one"``
        moves by the whole closure and the other stays, as in the materials tester.
        For plates that are planes (flat or rough) the two are the same equilibrium up to
        a rigid translation of everything along the compression axis, so the forces are
        the same (shown in the tests); a model cut by the symmetry plane x = 0 can only
        close both.
    """

    pressures: tuple[float, ...]
    step: float = 0.35
    closure: float | None = None
    max_strain: float | None = None
    fit_closure: float | None = None
    fit_max_strain: float | None = None
    fit_through_origin: bool = False
    top_fraction: float = 0.01
    moving: str = "both"

    def __post_init__(self) -> None:
        p = np.asarray(self.pressures, dtype=float)
        if p.size == 0 or not np.all(np.isfinite(p)) or np.any(p < 0):
            raise ValueError("pressures: need at least one finite pressure >= 0")
        if p[0] != 0 or np.any(np.diff(p) <= 0):
            raise ValueError(
                "pressures: must start at 0 and increase strictly (k/k0 needs k at p = 0); "
                f"got {', '.join(f'{v:g}' for v in mpa_to_kpa(p))} kPa"
            )
        if not (0 < self.step):
            raise ValueError(f"step = {self.step!r} mm: must be > 0 mm")
        for name, mm in (("closure", self.closure), ("fit_closure", self.fit_closure)):
            if mm is not None and not (np.isfinite(mm) and mm > 0):
                raise ValueError(f"{name} = {mm!r} mm: must be > 0 mm")
        for name, ratio in (("max_strain", self.max_strain),
                            ("fit_max_strain", self.fit_max_strain)):  # fmt: skip
            if ratio is not None and not (0 < ratio <= 0.5):
                raise ValueError(f"{name} = {ratio!r}: allowed range (0, 0.5]")
        if self.closure is not None and self.max_strain is not None:
            raise ValueError(
                f"closure = {self.closure!r} mm and max_strain = {self.max_strain!r}: give one "
                "of them (the total closure in mm, or as a fraction of 2R)"
            )
        if self.fit_closure is not None and self.fit_max_strain is not None:
            raise ValueError(
                f"fit_closure = {self.fit_closure!r} mm and fit_max_strain = "
                f"{self.fit_max_strain!r}: give one of them"
            )
        if self.fit_max_strain is not None and self.max_strain is not None:
            if self.fit_max_strain > self.max_strain:
                raise ValueError(
                    f"fit_max_strain = {self.fit_max_strain!r}: allowed range (0, max_strain = "
                    f"{self.max_strain}]"
                )
        if self.fit_closure is not None and self.closure is not None:
            if self.fit_closure > self.closure:
                raise ValueError(
                    f"fit_closure = {self.fit_closure!r} mm: allowed range (0, closure = "
                    f"{self.closure} mm]"
                )
        if not (0 < self.top_fraction <= 1):
            raise ValueError(f"top_fraction = {self.top_fraction!r}: allowed range (0, 1]")
        if self.moving not in MOVING:
            raise ValueError(f"moving = {self.moving!r}: allowed values are {', '.join(MOVING)}")

    def total_closure(self, radius: float) -> float:
        """The total plate closure (mm) for a particle of undeformed radius ``radius`` (mm);
        ValueError if it exceeds R (a closure of half the diameter)."""
        if self.max_strain is not None:
            return float(self.max_strain * 2 * radius)
        total = EXPERIMENT_CLOSURE if self.closure is None else float(self.closure)
        if total > radius:
            what = "closure" if self.closure is not None else "closure (default, the experiments')"
            raise ValueError(
                f"{what} = {total:g} mm: allowed range (0, {radius:g} mm] for this particle "
                f"(at most half its diameter 2R = {2 * radius:g} mm); set the closure in mm "
                "or max_strain"
            )
        return total

    def fit_window(self, radius: float) -> float:
        """The largest closure (mm) the stiffness fit uses (at most the total closure)."""
        total = self.total_closure(radius)
        if self.fit_closure is not None:
            window = float(self.fit_closure)
        elif self.fit_max_strain is not None:
            window = float(self.fit_max_strain * 2 * radius)
        else:
            return total
        if window > total * (1 + 1e-12):
            name = "fit_closure" if self.fit_closure is not None else "fit_max_strain"
            value = self.fit_closure if self.fit_closure is not None else self.fit_max_strain
            raise ValueError(
                f"{name} = {value!r}: the fit window ({window:g} mm) exceeds the total "
                f"closure ({total:g} mm)"
            )
        return window

    def closures(self, radius: float) -> np.ndarray:
        """Plate closures (mm) of the compression steps, the last one exactly the total."""
        total = self.total_closure(radius)
        n = math.ceil(total / self.step - 1e-9)
        return np.minimum(self.step * np.arange(1, n + 1), total)

    def describe(self, radius: float) -> dict:
        """The protocol as plain data, with the closures it implies for radius R (mm)."""
        return {
            "step_mm": self.step,
            "closure_mm": self.total_closure(radius),
            "closure_option_mm": self.closure,
            "max_strain_of_diameter": self.max_strain,
            "fit_window_mm": self.fit_window(radius),
            "fit_closure_option_mm": self.fit_closure,
            "fit_max_strain_of_diameter": self.fit_max_strain,
            "fit_through_origin": self.fit_through_origin,
            "top_fraction": self.top_fraction,
            "moving": self.moving,
            "closures_mm": list(map(float, self.closures(radius))),
        }


@dataclass(frozen=True, eq=False)
class PressureRecord:
    """Everything measured at one pressure (N, mm, MPa)."""

    pressure: float
    stiffness: float
    intercept: float
    radius: float
    height: float
    cavity_volume: float
    top_strain: float  # mean of the largest fraction of strains, each counted as listed
    top_strain_by_volume: float  # the same weighted by volume (continuum; springs: as listed)
    closures: np.ndarray
    forces: np.ndarray
    forces_other_plate: np.ndarray
    iterations: tuple[int, ...]
    inflated: np.ndarray = field(repr=False)
    compressed: np.ndarray = field(repr=False)


@dataclass(frozen=True, eq=False)
class Curve:
    """k(p) and the other records of one mesh realisation."""

    seed: int
    mesh_counts: dict
    model_summary: dict
    model_line: str
    records: tuple[PressureRecord, ...]
    wall_time: float
    solver_stats: dict
    #: Why the curve ends before the requested pressures (``up_to_limit``):
    #: ``{"message": ..., "held_kPa": ...}``, or None.
    limit: dict | None = None

    @property
    def pressures(self) -> np.ndarray:
        return np.array([r.pressure for r in self.records])

    @property
    def stiffness(self) -> np.ndarray:
        return np.array([r.stiffness for r in self.records])

    @property
    def k0(self) -> float:
        return self.records[0].stiffness


@dataclass(frozen=True, eq=False)
class Experiment:
    """What every sweep of one curve shares. Plain data: the compression sweeps may run in
    other processes, which inherit it when they are forked (:class:`Compressions`).

    solve : the equilibrium policy (method, force tolerance in N, FIRE fallback).
    closures : plate closures of the compression steps (mm).
    ordering : fill-reducing node ordering of the mesh, for the linear solvers.
    """

    particle: ParticleSpec
    mesh: Mesh
    built: BuiltModel
    protocol: Protocol
    volume: CavityVolume | QuadraticCavityVolume
    solve: Equilibrium
    closures: np.ndarray
    ordering: np.ndarray
    staggering: Staggering = Staggering()

    def factoriser(self) -> Cholesky:
        """A fresh sparse Cholesky with the mesh's ordering. Between smooth plates the held
        DOFs leave its pattern; between rough ones they stay as identity rows: on the
        corrugated lattice a last-bit change of a factor can select another local
        minimum (up to 2.6% in the spring network's k on the type II study), so that
        path is kept as its results were computed."""
        return Cholesky(dof_permutation(self.ordering), drop_held=self.built.contact.smooth)

    def sweep_factoriser(self) -> Cholesky:
        """The factoriser of a compression sweep: this process's last one if it was made for
        the same ordering, its numeric state dropped (:meth:`Cholesky.forget`), so that
        the sweeps a process runs on one mesh share the sparsity pattern and the symbolic
        analysis and each still starts as on a fresh factoriser."""
        key = self.ordering.tobytes()
        kept = _SWEEP_FACTORISER.get(key)
        if kept is None:
            _SWEEP_FACTORISER.clear()
            kept = _SWEEP_FACTORISER[key] = self.factoriser()
        kept.forget()
        return kept


#: The last sweep factoriser of this process, by the ordering it was made for.
_SWEEP_FACTORISER: dict[bytes, Cholesky] = {}


@dataclass(frozen=True, eq=False)
class Inflated:
    """The equilibrium at one pressure (MPa) and the minimiser's iterations to reach it."""

    pressure: float
    x: np.ndarray
    iterations: int


@dataclass(frozen=True, eq=False)
class Sweep:
    """One compression sweep: plate forces (N) at closures 0, c_1, ... (force on the right
    plate, ``others`` on the left), the iterations of each closure step, the last state,
    and the cost."""

    forces: np.ndarray
    others: np.ndarray
    iterations: list[int]
    x: np.ndarray
    stats: SolverStats


def _extrapolate(history: list[tuple[float, np.ndarray]], s: float) -> np.ndarray:
    """Linear predictor from the last two (parameter, state) pairs at parameter ``s``."""
    if len(history) < 2:
        return history[-1][1]
    (s1, x1), (s2, x2) = history[-2], history[-1]
    return x2 + (x2 - x1) * ((s - s2) / (s2 - s1))


# -- 1. inflate ---------------------------------------------------------------------------


def inflate(
    exp: Experiment, linear: Cholesky, stats: SolverStats, tick,
    reached: Callable[[Inflated], None] | None = None,
) -> list[Inflated]:  # fmt: skip
    """The inflation sweep: equilibrium at each pressure, from the previous one
    (``reached(state)`` is called with each as soon as it is found).

    A pressure is first applied in one increment (from a linear predictor where the
    equilibrium policy wants one, :attr:`Equilibrium.extrapolates`); if that does not
    converge the increment is halved. The inflated state of a free particle is
    defined up to a rigid motion; it is moved back onto the undeformed mesh (least
    squares), so that its registry with the plates does not depend on the minimiser's
    drift.
    """
    inflated: list[Inflated] = []
    history = [(0.0, exp.mesh.nodes.copy())]
    # The step cap guards contact. The condensed Newton inflates without it (6 iterations
    # instead of 12 from the undeformed mesh); the spring network keeps it: uncapped, its
    # quasi-Newton reaches other inflated states (the 1 mm quickstart's k at 1 psi: -1.6%).
    free = replace(exp.solve, max_step=np.inf) if exp.solve.dilatation is not None else exp.solve
    for p in map(float, exp.protocol.pressures):
        x, reuse = history[-1][1], len(inflated) > 1

        def at(target: float, p: float = p, reuse: bool = reuse) -> MinimizeResult:
            nonlocal x
            energy = Total((exp.built.elastic, PressureLoad(exp.volume, target)))
            predicted = (
                exp.solve.extrapolates and target == p and x is history[-1][1] and len(history) > 1
            )
            start = _extrapolate(history, target) if predicted else x
            res = free(energy, start, f"inflation to {mpa_to_kpa(target):.4g} kPa",
                       linear=linear, reuse_base=reuse,
                       predicted_from=x if predicted else None)  # fmt: skip
            stats.add(res)
            x = res.x
            return res

        try:
            results, cuts = cut_increments(at, history[-1][0], p)
        except ConvergenceError as exc:
            raise _pressure_limit(exp, p, inflated, exc) from exc
        res = results[-1]
        stats.cuts += cuts
        stats.equilibrium(res.max_force)
        x = rigid_align(res.x, exp.mesh.nodes) if exp.built.align else res.x
        if p > 0:
            history.append((p, x))
        inflated.append(Inflated(p, x, res.iterations))
        tick(1)
        if reached is not None:
            reached(inflated[-1])
    return inflated


def _pressure_limit(exp: Experiment, p: float, inflated: list[Inflated], exc) -> Exception:
    held = mpa_to_kpa(inflated[-1].pressure) if inflated else 0.0
    path = [(s.pressure, exp.built.volume_factor * exp.volume.value(s.x)) for s in inflated]
    return PressureLimitError(
        f"pressure p = {mpa_to_kpa(p):.4g} kPa cannot be held by this particle: {exc}; the "
        f"highest pressure reached was {held:.4g} kPa. " + _limit_diagnosis(path),
        held_kpa=float(held),
    )


#: dp/dV below this fraction of its largest value marks an inflation limit point.
LIMIT_SLOPE = 0.35


def _limit_diagnosis(pv: list[tuple[float, float]]) -> str:
    """Why inflation stopped, from the pressure-volume path ``[(p, V), ...]`` reached.

    Near a limit point (a balloon's maximum pressure) the pressure-volume slope dp/dV
    falls to zero; a slope still close to its largest value points instead to the solver.
    """
    if len(pv) < 3:
        return "Too few pressures were held to tell a limit point from a solver failure"
    p, v = np.array(pv).T
    slopes = np.diff(p) / np.diff(v)
    ratio = slopes[-1] / slopes.max()
    text = (
        f"dp/dV fell from at most {mpa_to_kpa(slopes.max()):.3g} to "
        f"{mpa_to_kpa(slopes[-1]):.3g} kPa/mm^3 ({100 * ratio:.0f}%)"
    )
    if ratio < LIMIT_SLOPE:
        return text + ": a limit point, the particle balloons (no equilibrium at higher p)"
    return text + ": not a limit point by this measure; the minimiser may need more time"


# -- 2, 3. touch and close ------------------------------------------------------------------


@dataclass
class _Plates:
    """The state of a compression sweep between closure steps."""

    contact: ContactTerm
    x: np.ndarray
    history: list[tuple[float, np.ndarray]]


def compress(exp: Experiment, pressure: float, x_inflated: np.ndarray) -> Sweep:
    """Touch, then close the plates step by step at fixed pressure.

    Rough plates start each step from the previous equilibrium (on the corrugated lattice
    a predictor can select a neighbouring local minimum); smooth ones from a linear
    predictor of the last two equilibria, which halves the Newton iterations of a step.
    After the first step the quasi-Newton base is the exact Hessian factorised near the
    previous equilibrium. A closure increment that does not converge is halved; the
    intermediate closures are solved and committed in turn (friction sees a finer
    loading path) and only the protocol's closures are recorded.

    A sweep starts from a factoriser without numeric state (its pattern and analysis
    kept from the process's last sweep of the mesh, :meth:`Experiment.sweep_factoriser`)
    and a fresh secant memory, so its result depends on its own pressure and inflated
    state only, not on which other pressures were asked
    for nor on the order the sweeps run in (serially or in parallel).
    """
    linear = exp.sweep_factoriser()
    load = PressureLoad(exp.volume, pressure)
    contact = exp.built.contact.with_anchors(x_inflated)
    left0, right0 = contact.touching(x_inflated)
    state = _Plates(contact, x_inflated, [(0.0, x_inflated)])
    secants = SecantMemory(50, x_inflated.size) if exp.solve.method == "quasi-newton" else None
    stats = SolverStats()
    factor = exp.built.force_factor
    forces, others, iterations = [0.0], [0.0], []
    for step, delta in enumerate(map(float, exp.closures)):
        what = f"compression by {delta:.3g} mm at {mpa_to_kpa(pressure):.4g} kPa"

        def close(target: float, step: int = step, what: str = what) -> MinimizeResult:
            if not np.isclose(target, exp.closures[step]):
                what = f"{what} (closure {target:.4g} mm)"
            plates = _moved(state.contact, exp.protocol.moving, left0, right0, target)
            predicted = plates.smooth and len(state.history) > 1
            start = _extrapolate(state.history, target) if predicted else state.x
            if not predicted and exp.protocol.moving == "one":
                # the particle starts where the plates' midplane has moved (as it does
                # in the symmetric closure), not squeezed from one side
                start = start.copy()
                start[:, 0] -= 0.5 * (target - state.history[-1][0])
            before = stats.iterations

            def solve(
                term: ContactTerm, x: np.ndarray, reuse: bool, tol_factor: float,
                following: bool = False,
            ) -> MinimizeResult:  # fmt: skip
                """``following``: the lag of ``term`` follows the Newton iterate."""
                origin = state.x if predicted and x is start else None
                lagging = FollowingLag((exp.built.elastic, load), term) if following else None
                res = exp.solve(Total((exp.built.elastic, load, term)), x, what,
                                tol=exp.solve.force_tol * tol_factor, linear=linear,
                                secants=secants, reuse_base=reuse,
                                predicted_from=origin, lagging=lagging)  # fmt: skip
                stats.add(res)
                return res

            def follow(term: ContactTerm, x: np.ndarray, reuse: bool) -> MinimizeResult:
                return solve(term, x, reuse, 1.0, following=True)

            coupled = exp.solve.method == "newton" and hasattr(plates, "lag_coupling")
            res, plates = exp.staggering.solve(solve, plates, start, step > 0, what,
                                               follow if coupled else None)  # fmt: skip
            state.x, state.contact = res.x, plates.committed(res.x)
            state.history.append((target, res.x))
            iterations.append(stats.iterations - before)
            stats.equilibrium(res.max_force)
            return res

        _, cuts = cut_increments(close, state.history[-1][0], delta)
        stats.cuts += cuts
        f_right, f_left = state.contact.plate_forces(state.x)
        forces.append(factor * f_right)
        others.append(factor * f_left)
    return Sweep(np.array(forces), np.array(others), iterations, state.x, stats)


ONE_PLATE_MIRRORED = (
    "moving = 'one': this model is cut by the symmetry plane x = 0 and simulates one plate; "
    "it can only close both (the same equilibrium, translated); use the full model "
    "(symmetry 'full') to move one plate"
)


def _moved(contact: ContactTerm, moving: str, left0: float | None, right0: float,
           closure: float) -> ContactTerm:  # fmt: skip
    """The plates closed by ``closure`` (mm) from their first contact at (left0, right0):
    both by half (``moving="both"``), or the right one by all of it (``"one"``)."""
    if moving == "one":
        if left0 is None:
            raise ValueError(ONE_PLATE_MIRRORED)
        return contact.moved(left0, right0 - closure)
    return contact.moved(None if left0 is None else left0 + closure / 2, right0 - closure / 2)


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


def _compress_task(task: tuple[int, float, np.ndarray]) -> tuple[int, Sweep]:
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

    def results(self) -> list[Sweep]:
        """The sweeps of every submitted state, in order (waits that see Ctrl-C and
        SIGTERM, :mod:`inflatables.interrupts`)."""
        if not self.parallel:
            sweeps = []
            for _, p, x in self.tasks:
                sweeps.append(compress(self.exp, p, x))
                self.tick(len(self.exp.closures))
            return sweeps
        sweeps = []
        for i in range(len(self.tasks)):
            while i not in self.pending:  # not handed out yet: a worker frees up for it
                interrupts.check()
                time.sleep(interrupts.POLL)
            sweeps.append(interrupts.wait(self.pending[i])[1])
            self.tick(len(self.exp.closures))
        return sweeps


# -- 4. fit and record ------------------------------------------------------------------------


def record(exp: Experiment, inflated: Inflated, sweep: Sweep) -> PressureRecord:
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


def experiment(
    spec: ParticleSpec,
    model: ParticleModel,
    mesh: Mesh,
    protocol: Protocol,
    solver: SolverOptions | None = None,
    built: BuiltModel | None = None,
) -> Experiment:
    """What the sweeps of one curve share: the model built on ``mesh`` (unless ``built``),
    the equilibrium policy from ``solver`` and the model's defaults, the closures."""
    built = built if built is not None else model.build(mesh, spec)
    protocol.fit_window(spec.radius)  # the closure against the particle's size
    if protocol.moving == "one" and built.contact.touching(mesh.nodes)[0] is None:
        raise ValueError(ONE_PLATE_MIRRORED)
    solver = (solver or SolverOptions()).resolved(model.default_solver, model.default_force_tol)
    assert solver.method is not None and solver.force_tol is not None
    solve = Equilibrium(
        solver.method, solver.force_tol * built.force_scale, max_time=solver.max_time,
        max_iterations=solver.max_iterations, max_step=solver.max_step * mesh.mean_edge_length(),
        fixed=built.fixed, dilatation=built.dilatation,
    )  # fmt: skip
    return Experiment(spec, mesh, built, protocol, cavity_volume(mesh), solve,
                      protocol.closures(spec.radius),
                      fill_reducing_ordering(mesh.nodes, mesh.coupled_pairs))  # fmt: skip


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
