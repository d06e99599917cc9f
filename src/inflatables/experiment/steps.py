"""The experiment's two steps on one mesh, each a ramp whose :meth:`generate` yields one
equilibrium after the other (FElupe's ``Step(items, ramp).generate()`` pattern; the job
that runs them and records each pressure by a callback is
:class:`inflatables.experiment.curve.CurveJob`):

- :class:`InflationStep`: the free particle from one of the protocol's pressures to the
  next, yielding each inflated state (:class:`~inflatables.experiment.protocol.Inflated`);
- :class:`CompressionStep`: at one pressure, touch, then close the plates step by step,
  yielding each of the protocol's closures (:class:`Closed`).

:func:`inflate` and :func:`compress` run a step to its end. Here too: the predictors each
equilibrium starts from, and the diagnosis of a pressure the particle cannot hold (a limit
point of the pressure-volume path, or the minimiser).

How an equilibrium is found (FIRE fallback, increment cutting, staggered friction) is
the business of :mod:`inflatables.solvers.policies`; the steps only say what is solved,
in which order, and what is measured.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace

import numpy as np

from ..core.contracts import ContactTerm
from ..core.energy import Total
from ..solvers import (
    Cholesky,
    ConvergenceError,
    MinimizeResult,
    SecantMemory,
)
from ..solvers.lagging import FollowingLag
from ..solvers.policies import SolverStats, cut_increments
from ..terms.pressure import PressureLoad
from ..units import mpa_to_kpa
from .analysis import rigid_align
from .protocol import CompressionSweep, Inflated, PressureLimitError
from .setup import ONE_PLATE_MIRRORED, Experiment


def extrapolate(history: list[tuple[float, np.ndarray]], s: float) -> np.ndarray:
    """Linear predictor from the last two (parameter, state) pairs at parameter ``s``."""
    if len(history) < 2:
        return history[-1][1]
    (s1, x1), (s2, x2) = history[-2], history[-1]
    return x2 + (x2 - x1) * ((s - s2) / (s2 - s1))


@dataclass(frozen=True)
class InflationStep:
    """The inflation ramp: equilibrium at each of the protocol's pressures in turn, each
    from the previous one.

    A pressure is first applied in one increment (from a linear predictor where the
    equilibrium policy wants one, :attr:`Equilibrium.extrapolates`); if that does not
    converge the increment is halved. The inflated state of a free particle is
    defined up to a rigid motion; it is moved back onto the undeformed mesh (least
    squares), so that its registry with the plates does not depend on the minimiser's
    drift. With a warm start (:attr:`Experiment.warm`) a pressure it holds is first tried
    from the nearby problem's inflated state there.
    """

    exp: Experiment

    def generate(self, linear: Cholesky, stats: SolverStats) -> Iterator[Inflated]:
        """Yield the inflated state at each pressure as soon as it is found (solver counts
        added to ``stats``); a pressure the particle cannot hold raises
        :class:`PressureLimitError` from the iteration."""
        exp = self.exp
        inflated: list[Inflated] = []
        history = [(0.0, exp.mesh.nodes.copy())]
        # The step cap guards contact. The condensed Newton inflates without it (6 iterations
        # instead of 12 from the undeformed mesh); the spring network keeps it: uncapped, its
        # quasi-Newton reaches other inflated states (the 1 mm quickstart's k at 1 psi: -1.6%).
        free = exp.solve
        if free.dilatation is not None:
            free = replace(free, max_step=np.inf)
        shape = exp.mesh.nodes.shape
        for p in map(float, exp.protocol.pressures):
            x, reuse = history[-1][1], len(inflated) > 1
            warm = None if exp.warm is None or p == 0 else exp.warm.inflated_at(p, shape)

            def at(target: float, p: float = p, reuse: bool = reuse,
                   warm: np.ndarray | None = warm) -> MinimizeResult:  # fmt: skip
                nonlocal x
                energy = Total((exp.built.elastic, PressureLoad(exp.volume, target)))
                first = target == p and x is history[-1][1]
                what = f"inflation to {mpa_to_kpa(target):.4g} kPa"
                if first and warm is not None:  # the nearby problem's state first
                    try:
                        res = free(energy, warm, what, linear=linear, reuse_base=reuse)
                    except ConvergenceError as exc:  # then as without it
                        if exc.result is not None:
                            stats.add(exc.result)
                    else:
                        stats.add(res)
                        x = res.x
                        return res
                predicted = exp.solve.extrapolates and first and len(history) > 1
                start = extrapolate(history, target) if predicted else x
                res = free(energy, start, what, linear=linear, reuse_base=reuse,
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
            yield inflated[-1]


def inflate(
    exp: Experiment, linear: Cholesky, stats: SolverStats, tick: Callable[[int], None],
    reached: Callable[[Inflated], None] | None = None,
) -> list[Inflated]:  # fmt: skip
    """The inflation step run to its end: every inflated state (``tick(1)`` and
    ``reached(state)`` called as each is found)."""
    inflated = []
    for state in InflationStep(exp).generate(linear, stats):
        inflated.append(state)
        tick(1)
        if reached is not None:
            reached(state)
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


@dataclass
class _Plates:
    """The state of a compression sweep between closure steps."""

    contact: ContactTerm
    x: np.ndarray
    history: list[tuple[float, np.ndarray]]


@dataclass(frozen=True, eq=False)
class Closed:
    """One of the protocol's closures reached by a compression step: the closure (mm),
    the plates' forces on the whole particle (N; ``force`` the right plate's), the Newton
    or quasi-Newton iterations of each increment solved to reach it, and the state."""

    closure: float
    force: float
    force_other: float
    iterations: tuple[int, ...]
    x: np.ndarray


@dataclass(frozen=True, eq=False)
class CompressionStep:
    """The compression ramp at one pressure (MPa) from its inflated state (mm)."""

    exp: Experiment
    pressure: float
    x_inflated: np.ndarray

    def generate(self, stats: SolverStats) -> Iterator[Closed]:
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

        With a warm start (:attr:`Experiment.warm`, smooth plates) each of the protocol's
        closures starts from the nearby problem's state at that closure instead.

        Yields each of the protocol's closures as it is reached (solver counts added to
        ``stats``).
        """
        exp, pressure, x_inflated = self.exp, self.pressure, self.x_inflated
        linear = exp.sweep_factoriser()
        load = PressureLoad(exp.volume, pressure)
        contact = exp.built.contact.with_anchors(x_inflated)
        left0, right0 = contact.touching(x_inflated)
        state = _Plates(contact, x_inflated, [(0.0, x_inflated)])
        secants = SecantMemory(50, x_inflated.size) if exp.solve.method == "quasi-newton" else None
        factor = exp.built.force_factor
        for step, delta in enumerate(map(float, exp.closures)):
            what = f"compression by {delta:.3g} mm at {mpa_to_kpa(pressure):.4g} kPa"
            iterations: list[int] = []  # of each increment solved to reach this closure
            tried: list[bool] = []  # the warm start is tried once (then this sweep's own start)

            def close(target: float, step: int = step, what: str = what,
                      iterations: list[int] = iterations,
                      tried: list[bool] = tried) -> MinimizeResult:  # fmt: skip
                at_closure = np.isclose(target, exp.closures[step])
                if not at_closure:
                    what = f"{what} (closure {target:.4g} mm)"
                plates = _moved(state.contact, exp.protocol.moving, left0, right0, target)
                warm = None
                if exp.warm is not None and plates.smooth and at_closure and not tried:
                    warm = exp.warm.closed_at(pressure, step, x_inflated.shape)
                    tried.append(True)
                predicted = plates.smooth and len(state.history) > 1
                start = extrapolate(state.history, target) if predicted else state.x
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

                coupled = exp.solve.method == "newton" and plates.lag_follows
                solved = None
                if warm is not None:  # the nearby problem's state first, then as without it
                    try:
                        solved = exp.staggering.solve(solve, plates, warm, step > 0, what,
                                                      follow if coupled else None)  # fmt: skip
                    except ConvergenceError:
                        solved = None
                if solved is None:
                    solved = exp.staggering.solve(solve, plates, start, step > 0, what,
                                                  follow if coupled else None)  # fmt: skip
                res, plates = solved
                state.x, state.contact = res.x, plates.committed(res.x)
                state.history.append((target, res.x))
                iterations.append(stats.iterations - before)
                stats.equilibrium(res.max_force)
                return res

            _, cuts = cut_increments(close, state.history[-1][0], delta)
            stats.cuts += cuts
            f_right, f_left = state.contact.plate_forces(state.x)
            yield Closed(delta, factor * f_right, factor * f_left, tuple(iterations), state.x)


def compress(exp: Experiment, pressure: float, x_inflated: np.ndarray) -> CompressionSweep:
    """The compression step at ``pressure`` (MPa) run to its end: the forces at every
    closure (0 at first contact), the iterations and the last state."""
    stats = SolverStats()
    forces, others, x = [0.0], [0.0], x_inflated
    iterations: list[int] = []
    states = []
    for closed in CompressionStep(exp, pressure, x_inflated).generate(stats):
        forces.append(closed.force)
        others.append(closed.force_other)
        iterations.extend(closed.iterations)
        x = closed.x
        states.append(x)
    return CompressionSweep(np.array(forces), np.array(others), iterations, x, stats,
                            tuple(states))  # fmt: skip


def _moved(contact: ContactTerm, moving: str, left0: float | None, right0: float,
           closure: float) -> ContactTerm:  # fmt: skip
    """The plates closed by ``closure`` (mm) from their first contact at (left0, right0):
    both by half (``moving="both"``), or the right one by all of it (``"one"``)."""
    if moving == "one":
        if left0 is None:
            raise ValueError(ONE_PLATE_MIRRORED)
        return contact.moved(left0, right0 - closure)
    return contact.moved(None if left0 is None else left0 + closure / 2, right0 - closure / 2)
