"""The paper's experiment on one mesh: inflate, bring plates to contact, compress, fit k.

At each pressure p (increasing from 0):

1. inflate the free particle from the previous inflated state to equilibrium at p
   (energy U_elastic - p V); record R(p), H(p), V(p) and the top 1% of strains;
2. place the two plates at first contact with the inflated particle;
3. close them symmetrically (each plate by half the closure) in steps of 0.35 mm up to
   ``max_strain`` times the undeformed diameter 2R (README erratum 6: 10%, i.e. 2 mm
   for R = 10 mm), minimising at fixed p after each step, and record the normal force
   on one plate;
4. fit k (N/mm) by least squares over closures up to ``fit_max_strain`` 2R.

Every equilibrium must reach the force tolerance; otherwise the curve stops with an
error (:class:`PressureLimitError` if the inflation itself fails), never with a number.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace

import numpy as np

from .analysis import fit_stiffness, rigid_align, top_fraction_mean
from .energy import Total
from .models.pressure import PressureLoad, cavity_volume
from .solvers import METHODS, Cholesky, ConvergenceError, SecantMemory, dof_permutation, minimize
from .solvers.linear import fill_reducing_ordering
from .units import mpa_to_kpa


class PressureLimitError(RuntimeError):
    """The particle cannot be held in equilibrium at a requested pressure.

    ``held_kpa`` is the highest requested pressure that was held (kPa).
    """

    def __init__(self, message: str, held_kpa: float = 0.0):
        super().__init__(message)
        self.held_kpa = held_kpa


@dataclass(frozen=True)
class Protocol:
    """Compression protocol (lengths in mm, pressures in MPa).

    pressures : increasing, starting at 0 (k0 is the stiffness at p = 0).
    step : plate closure per step (paper 0.35 mm).
    max_strain : total closure as a fraction of the undeformed diameter 2R (0.10).
    fit_max_strain : fit window as a fraction of 2R (0.10).
    fit_through_origin : fit F = k d instead of F = k d + b.
    top_fraction : fraction of largest strains averaged for the "top 1%" (0.01).
    """

    pressures: tuple[float, ...]
    step: float = 0.35
    max_strain: float = 0.10
    fit_max_strain: float = 0.10
    fit_through_origin: bool = False
    top_fraction: float = 0.01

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
        if not (0 < self.max_strain <= 0.5):
            raise ValueError(f"max_strain = {self.max_strain!r}: allowed range (0, 0.5]")
        if not (0 < self.fit_max_strain <= self.max_strain):
            raise ValueError(
                f"fit_max_strain = {self.fit_max_strain!r}: allowed range (0, max_strain = "
                f"{self.max_strain}]"
            )
        if not (0 < self.top_fraction <= 1):
            raise ValueError(f"top_fraction = {self.top_fraction!r}: allowed range (0, 1]")

    def closures(self, radius: float) -> np.ndarray:
        """Plate closures (mm) of the compression steps, the last one exactly 2R max_strain."""
        total = self.max_strain * 2 * radius
        n = math.ceil(total / self.step - 1e-9)
        return np.minimum(self.step * np.arange(1, n + 1), total)


@dataclass(frozen=True)
class SolverOptions:
    """Minimiser choice and stopping rule.

    method : ``"quasi-newton"``, ``"newton"`` or ``"fire"``; None picks the model's
        default (quasi-Newton for the spring network, Newton for the continuum).
    force_tol : tolerance on every node's force, in units of the model's force scale
        (u_l/<l0> for springs, paper 1e-12; mu h^2 for the continuum, 1e-10: its
        round-off floor is near 2e-12). None: the model's default.
    max_time : wall-clock limit per equilibrium (s).
    max_iterations : per equilibrium (None: the method's default).
    max_step : cap on any node's displacement in one Newton-type iteration, in units of
        the mean rest length <l0> (0.5: a step cannot carry a node past a plate sphere).
    """

    method: str | None = None
    force_tol: float | None = None
    max_time: float = 600.0
    max_iterations: int | None = None
    max_step: float = 0.5

    def __post_init__(self) -> None:
        if not (self.max_step > 0):
            raise ValueError(f"max_step = {self.max_step!r} <l0>: must be > 0")
        if self.method is not None and self.method not in METHODS:
            raise ValueError(f"solver = {self.method!r}: allowed values are {', '.join(METHODS)}")
        if self.force_tol is not None and not (0 < self.force_tol < 1):
            raise ValueError(f"force_tol = {self.force_tol!r}: allowed range (0, 1)")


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
    records: tuple[PressureRecord, ...]
    wall_time: float
    solver_stats: dict

    @property
    def pressures(self) -> np.ndarray:
        return np.array([r.pressure for r in self.records])

    @property
    def stiffness(self) -> np.ndarray:
        return np.array([r.stiffness for r in self.records])

    @property
    def k0(self) -> float:
        return self.records[0].stiffness


def _extrapolate(history: list[tuple[float, np.ndarray]], s: float) -> np.ndarray:
    """Linear predictor from the last two (parameter, state) pairs at parameter ``s``."""
    if len(history) < 2:
        return history[-1][1]
    (s1, x1), (s2, x2) = history[-2], history[-1]
    return x2 + (x2 - x1) * ((s - s2) / (s2 - s1))


@dataclass(frozen=True, eq=False)
class _Sweep:
    """What one compression sweep needs; shared with forked workers by reference."""

    built: object
    volume: object
    solver: SolverOptions
    tol: float
    closures: np.ndarray
    ordering: np.ndarray
    max_step: float  # mm


_SWEEP: _Sweep | None = None  # set before forking workers (copy-on-write)
#: Passes per step for frictional plates (lagged normal pressure) and their tolerance,
#: relative to the largest contact pressure (1e-4 changes k by < 1e-6 relative).
LAG_ITERATIONS, LAG_TOLERANCE = 30, 1e-4
#: Force tolerance of the passes before the lagged pressure settles, x the final one.
LAG_LOOSE = 1e4
#: Plain passes before a lagged pressure whose change stops halving is under-relaxed
#: (see FlatPlates.relagged).
LAG_PLAIN, LAG_RELAXATION = 4, 0.5
#: Halvings of a load increment before a pressure or closure step is declared unreachable.
MAX_CUTS = 6


def _equilibrium(
    energy, x0, sweep: _Sweep, linear: Cholesky, what: str, secants=None, reuse_base: bool = False,
    tol: float | None = None,
):  # fmt: skip
    tol = sweep.tol if tol is None else tol
    result = minimize(
        energy, x0, sweep.solver.method, tol, max_time=sweep.solver.max_time,
        linear=linear, max_iterations=sweep.solver.max_iterations, max_step=sweep.max_step,
        secants=secants, reuse_base=reuse_base, fixed=sweep.built.fixed,
    )  # fmt: skip
    if (
        not result.converged
        and result.message.startswith("no descent step")
        and (sweep.solver.method != "fire")
    ):
        # A (quasi-)Newton stall on a non-smooth energy (the rough plates' sphere lattice
        # against a coarse network): finish this equilibrium with FIRE, the paper's own
        # minimiser, which needs no descent direction, from where the stall left off.
        # The next equilibrium starts with the fast method again.
        stalled = result
        result = minimize(
            energy, stalled.x, "fire", tol, max_time=sweep.solver.max_time, fixed=sweep.built.fixed
        )
        result.stats["fallbacks"] = 1
        result.stats["fallback_fire_steps"] = result.iterations
        if not result.converged:
            raise ConvergenceError(
                f"{what}: {stalled.method}: {stalled.message} (max force "
                f"{stalled.max_force:.3e} N); then FIRE: {result.message} (max force "
                f"{result.max_force:.3e} N, tolerance {tol:.3e} N)", result,
            )  # fmt: skip
    if not result.converged:
        raise ConvergenceError(
            f"{what}: {result.message} (max force {result.max_force:.3e} N, tolerance "
            f"{tol:.3e} N)", result,
        )  # fmt: skip
    return result


def _close(sweep, load, plates, left0, right0, x, history, delta, step, what, secants, linear,
           predict):  # fmt: skip
    """Equilibrium with the plates closed by ``delta`` (mm) from first contact, repeated
    until a frictional contact pressure settles; returns the committed plates and state."""
    plates = plates.moved(None if left0 is None else left0 + delta / 2, right0 - delta / 2)
    what = (
        f"{what} (closure {delta:.4g} mm)" if not np.isclose(delta, sweep.closures[step]) else what
    )
    # Rough plates: start from the previous equilibrium, as FIRE does in the paper
    # (on the corrugated lattice a predictor can select a neighbouring local
    # minimum). Flat plates (``predict_compression``): a linear predictor from the
    # last two equilibria, which halves the Newton iterations of a step.
    # After the first step the quasi-Newton base is the exact Hessian factorised
    # near the previous equilibrium, which saves a factorisation per step.
    # Frictional plates repeat the step until their lagged normal pressure settles;
    # while it is still moving, a pass is solved to a looser force tolerance
    # (LAG_LOOSE x): the pressure it implies is already far more accurate than
    # LAG_TOLERANCE; the settled pass is then finished to the full tolerance.
    if predict:
        x = _extrapolate(history, float(delta))
    iterations, seconds, counters = 0, 0.0, {}

    def solve(energy, x0, reuse: bool, tol: float | None = None):
        nonlocal iterations, seconds
        res = _equilibrium(energy, x0, sweep, linear, what, secants, reuse, tol=tol)
        iterations += res.iterations
        seconds += res.wall_time
        _count(counters, res.stats)
        return res

    previous, stalled = np.inf, False
    lagged = getattr(plates, "lagged", False)
    for lag in range(LAG_ITERATIONS):
        energy = Total((sweep.built.elastic, load, plates))
        res = solve(energy, x, step > 0 or lag > 0, sweep.tol * LAG_LOOSE if lagged else None)
        x = res.x
        change = plates.lag_change(x) if lagged else 0.0
        if change <= LAG_TOLERANCE:
            if lagged:  # finish the settled pass to the full tolerance
                res = solve(energy, x, True)
                x = res.x
            break
        stalled = stalled or (lag >= LAG_PLAIN and change > 0.5 * previous)
        plates = plates.relagged(x, LAG_RELAXATION if stalled else 1.0)
        previous = change
    else:
        raise ConvergenceError(
            f"{what}: the contact pressure of the frictional plates did not settle in "
            f"{LAG_ITERATIONS} passes (last change {change:.2e} > {LAG_TOLERANCE})"
        )
    return {"x": x, "plates": plates.committed(x), "result": res, "iterations": iterations,
            "seconds": seconds, "counters": counters}  # fmt: skip


def _compress(sweep: _Sweep, pressure: float, x_inflated: np.ndarray, linear=None) -> dict:
    """Bring the plates to contact and close them step by step at fixed pressure."""
    linear = linear or Cholesky(dof_permutation(sweep.ordering))
    load = PressureLoad(sweep.volume, pressure)
    plates = sweep.built.plates.with_anchors(x_inflated)
    left0, right0 = plates.touching(x_inflated)
    x = x_inflated
    history = [(0.0, x)]
    predict = getattr(sweep.built, "predict_compression", False)
    secants = SecantMemory(50, x.size) if sweep.solver.method == "quasi-newton" else None
    forces, others, iters, max_force, seconds = [0.0], [0.0], [], 0.0, 0.0
    counters: dict[str, float] = {}
    factor = sweep.built.force_factor
    for step, delta in enumerate(sweep.closures):
        what = f"compression by {delta:.3g} mm at {mpa_to_kpa(pressure):.4g} kPa"
        # A closure increment that does not converge is halved (MAX_CUTS times at most);
        # the intermediate closures are solved and committed in turn, so friction sees a
        # finer loading path, and only the protocol's closures are recorded.

        def close(target: float, step: int = step, what: str = what):
            nonlocal x, plates, seconds
            out = _close(sweep, load, plates, left0, right0, x, history, target, step, what,
                         secants, linear, predict)  # fmt: skip
            x, plates = out["x"], out["plates"]
            iters.append(out["iterations"])
            seconds += out["seconds"]
            for key, value in out["counters"].items():
                counters[key] = counters.get(key, 0) + value
            history.append((target, x))
            return out["result"]

        results, cuts = _cut_increments(close, history[-1][0], float(delta))
        res = results[-1]
        counters["cuts"] = counters.get("cuts", 0) + cuts
        f_right, f_left = plates.plate_forces(x)
        forces.append(factor * f_right)
        others.append(factor * f_left)
        max_force = max(max_force, res.max_force)
    return {
        "forces": np.array(forces),
        "others": np.array(others),
        "iterations": iters,
        "x": x,
        "max_force": max_force,
        "seconds": seconds,
        "counters": counters,
    }


def _count(counters: dict, stats: dict) -> None:
    """Add a minimiser's numeric counters (factorisations, timings) to ``counters``."""
    for key in ("factorizations", "evaluations", "t_factor", "t_solve", "t_hessian", "fallbacks",
                "fallback_fire_steps"):  # fmt: skip
        if key in stats:
            counters[key] = counters.get(key, 0) + stats[key]


def _inflate(sweep: _Sweep, linear, built, history: list, p: float, reuse: bool):
    """Equilibrium at pressure ``p`` from the last inflated state, cutting the increment.

    The pressure is first applied in one increment (with a linear predictor); if that does
    not converge, the increment is halved repeatedly (``MAX_CUTS`` times at most), each
    intermediate equilibrium starting from the previous one. Only the final state is
    returned; ``result.stats["cuts"]`` counts the halvings.
    """
    x = history[-1][1]

    def inflate(target: float):
        nonlocal x
        what = f"inflation to {mpa_to_kpa(target):.4g} kPa"
        energy = Total((built.elastic, PressureLoad(sweep.volume, target)))
        start = _extrapolate(history, target) if target == p and x is history[-1][1] else x
        res = _equilibrium(energy, start, sweep, linear, what, reuse_base=reuse)
        x = res.x
        return res

    results, cuts = _cut_increments(inflate, history[-1][0], p)
    res = results[-1]
    res.stats["cuts"] = cuts
    return res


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


#: dp/dV below this fraction of its largest value marks an inflation limit point.
LIMIT_SLOPE = 0.35


def _cut_increments(solve, start: float, end: float) -> tuple[list, int]:
    """Reach the load parameter ``end`` from ``start`` (a pressure, a closure).

    ``solve(value)`` finds the equilibrium at ``value`` from the last one reached and
    raises :class:`ConvergenceError` if it cannot; the increment is then halved
    (``MAX_CUTS`` times at most) and the intermediate values are solved in turn. Returns
    the results of the successful calls (the last is at ``end``) and the number of cuts.
    """
    targets, cuts, reached, results = [end], 0, start, []
    while targets:
        target = targets[-1]
        try:
            results.append(solve(target))
        except ConvergenceError:
            if cuts >= MAX_CUTS:
                raise
            cuts += 1
            targets.append(0.5 * (reached + target))
            continue
        targets.pop()
        reached = target
    return results, cuts


def _compress_task(index_pressure_state):
    i, pressure, x_inflated = index_pressure_state
    return i, _compress(_SWEEP, pressure, x_inflated)


def run_curve(
    spec,
    model,
    mesh,
    protocol: Protocol,
    solver: SolverOptions = SolverOptions(),
    progress=None,
    jobs: int | None = None,
) -> Curve:
    """Run the protocol on one mesh.

    The inflation sweep is sequential (each pressure starts from the previous inflated
    state); the compression sweeps at different pressures are independent and run in
    ``jobs`` forked processes when ``jobs > 1`` (None: min(cores, 4); the results do
    not depend on it, and on platforms without ``fork`` they run here). On 2 cores two
    jobs cut a type I curve from about 21 s to 15 s. ``progress(n)`` is called with the
    number of equilibria just finished.
    """
    global _SWEEP
    start = time.perf_counter()
    if jobs is None:
        jobs = min(os.cpu_count() or 1, 4)
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ValueError(f"jobs = {jobs!r}: must be an integer >= 1")
    built = model.build(mesh, spec)
    if solver.method is None:
        solver = replace(solver, method=model.default_solver)
    if solver.force_tol is None:
        solver = replace(solver, force_tol=model.default_force_tol)
    ordering = fill_reducing_ordering(mesh.nodes, mesh.edges)
    sweep = _Sweep(
        built,
        cavity_volume(mesh),
        solver,
        solver.force_tol * built.force_scale,
        protocol.closures(spec.radius),
        ordering,
        solver.max_step * mesh.mean_edge_length(),
    )
    linear = Cholesky(dof_permutation(ordering))
    stats = {"equilibria": 0, "iterations": 0, "max_force_N": 0.0, "time_s": 0.0}

    def tick(n: int) -> None:
        if progress is not None:
            progress(n)

    # 1. Inflation sweep. The inflated state of a free particle is defined up to a rigid
    # motion; it is moved back onto the undeformed mesh (least squares), so that its
    # registry with the plate lattice does not depend on the minimiser's drift.
    inflated, history = [], [(0.0, mesh.nodes.copy())]
    for p in protocol.pressures:
        try:
            res = _inflate(sweep, linear, built, history, float(p), len(inflated) > 1)
        except ConvergenceError as exc:
            held = mpa_to_kpa(inflated[-1][0]) if inflated else 0.0
            raise PressureLimitError(
                f"pressure p = {mpa_to_kpa(p):.4g} kPa cannot be held by this particle: "
                f"{exc}; the highest pressure reached was {held:.4g} kPa. "
                + _limit_diagnosis(
                    [(q, built.volume_factor * sweep.volume.value(x)) for q, x, _ in inflated]
                ),
                held_kpa=held,
            ) from exc
        x = rigid_align(res.x, mesh.nodes) if built.align else res.x
        if p > 0:
            history.append((float(p), x))
        inflated.append((float(p), x, res))
        stats["equilibria"] += 1
        stats["iterations"] += res.iterations
        stats["time_s"] += res.wall_time
        stats["max_force_N"] = max(stats["max_force_N"], res.max_force)
        _count(stats, res.stats)
        tick(1)

    # 2. Compression sweeps, one per pressure.
    tasks = [(i, p, x) for i, (p, x, _) in enumerate(inflated)]
    sweeps: dict[int, dict] = {}
    if jobs > 1 and len(tasks) > 1 and "fork" in multiprocessing.get_all_start_methods():
        _SWEEP = sweep
        try:
            ctx = multiprocessing.get_context("fork")
            with ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), mp_context=ctx) as pool:
                for i, out in pool.map(_compress_task, tasks):
                    sweeps[i] = out
                    tick(len(sweep.closures))
        finally:
            _SWEEP = None
    else:
        for i, p, x in tasks:
            sweeps[i] = _compress(sweep, p, x, linear)
            tick(len(sweep.closures))

    records = []
    for i, (p, x_inf, res) in enumerate(inflated):
        out = sweeps[i]
        stats["equilibria"] += len(out["iterations"])
        stats["iterations"] += sum(out["iterations"])
        stats["time_s"] += out["seconds"]
        stats["max_force_N"] = max(stats["max_force_N"], out["max_force"])
        for key, value in out["counters"].items():
            stats[key] = stats.get(key, 0) + value
        disp = np.r_[0.0, sweep.closures]
        k, b = fit_stiffness(
            disp,
            out["forces"],
            protocol.fit_max_strain * 2 * spec.radius,
            protocol.fit_through_origin,
        )
        radius, height = built.size(x_inf)
        strain, counts, volumes = built.strains(x_inf)
        records.append(
            PressureRecord(
                pressure=p,
                stiffness=k,
                intercept=b,
                radius=radius,
                height=height,
                cavity_volume=built.volume_factor * sweep.volume.value(x_inf),
                top_strain=top_fraction_mean(strain, protocol.top_fraction, counts),
                top_strain_by_volume=top_fraction_mean(
                    strain, protocol.top_fraction, counts if volumes is None else volumes
                ),
                closures=disp,
                forces=out["forces"],
                forces_other_plate=out["others"],
                iterations=(res.iterations, *out["iterations"]),
                inflated=x_inf,
                compressed=out["x"],
            )  # fmt: skip
        )
    return Curve(
        seed=int(mesh.info.get("seed", 0)),
        mesh_counts={**mesh.counts(), "springs": built.summary().get("springs")},
        model_summary=built.summary(),
        records=tuple(records),
        wall_time=time.perf_counter() - start,
        solver_stats={**stats, "force_tol_N": sweep.tol, "method": solver.method, "jobs": jobs},
    )
