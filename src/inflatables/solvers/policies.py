"""Solver policies: how a particle-agnostic minimiser is made robust, as composable pieces.

- :class:`Equilibrium`: one equilibrium of any energy to a force tolerance with the chosen
  method; where a (quasi-)Newton run stalls for want of a descent direction (a
  non-smooth energy, such as a sphere lattice against a coarse network) it is finished
  by FIRE from where it stopped (``fallback``); a run that does not converge raises
  :class:`~inflatables.solvers.result.ConvergenceError`, so no caller can mistake it for
  an equilibrium.
- :func:`cut_increments`: reach a load parameter (a pressure, a closure) from the last
  one reached, halving the increment when an equilibrium cannot be found.
- :class:`Staggering`: minimise with a term whose energy depends on a lagged state (the
  normal pressure that sets a Coulomb slip limit) until that state settles.
- :class:`SolverStats`: what the minimisations cost, added up.

They know energies, arrays and result objects, nothing about particles or plates.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, fields, replace
from typing import Protocol, Self, TypeVar

import numpy as np

from ..core.contracts import EnergyTerm, MeanDilatation
from .lagging import Lagging
from .linear import Cholesky
from .methods import minimize
from .mixed import linearised_dilatation
from .quasi_newton import SecantMemory
from .result import ConvergenceError, MinimizeResult

R = TypeVar("R")

#: Halvings of a load increment before a pressure or closure step is declared unreachable.
MAX_CUTS = 6


@dataclass(frozen=True, eq=False)
class Equilibrium:
    """Minimise an energy to ``force_tol`` (N) on every free node, or raise.

    method : ``"quasi-newton"``, ``"newton"`` or ``"fire"``.
    max_time : s per minimisation; max_iterations : None for the method's default.
    max_step : cap on any node's displacement per Newton-type iteration (mm).
    fixed : (N, 3) mask of DOFs held at their initial value, or None.
    fallback : finish a (quasi-)Newton stall ("no descent step") with FIRE.
    dilatation : element dilatations Newton carries as condensed unknowns, or None.
    """

    method: str
    force_tol: float
    max_time: float = np.inf
    max_iterations: int | None = None
    max_step: float = np.inf
    fixed: np.ndarray | None = None
    fallback: bool = True
    dilatation: MeanDilatation | None = None

    @property
    def extrapolates(self) -> bool:
        """Whether a new load level should start from a linear predictor of the last two
        equilibria. Not for a Newton run carrying the dilatations: its first step from the
        last equilibrium is the linearised response itself (inflation from 0.5 to 1 psi,
        1 mm type I: 6 iterations from the last state, 13 from the predictor)."""
        return self.dilatation is None or self.method != "newton"

    def run(
        self, energy: EnergyTerm, x0: np.ndarray, tol: float | None = None,
        linear: Cholesky | None = None, secants: SecantMemory | None = None,
        reuse_base: bool = False, predicted_from: np.ndarray | None = None,
        lagging: Lagging | None = None,
    ) -> MinimizeResult:  # fmt: skip
        """The minimiser's result, converged or not (the FIRE fallback applied).

        ``predicted_from``: the equilibrium ``x0`` was extrapolated from (the carried
        dilatations are then linearised from it, :mod:`inflatables.solvers.mixed`)."""
        tol = self.force_tol if tol is None else tol
        carried = None
        if self.dilatation is not None and predicted_from is not None:
            carried = linearised_dilatation(self.dilatation, predicted_from, x0)
        result = minimize(
            energy, x0, self.method, tol, max_time=self.max_time, linear=linear,
            max_iterations=self.max_iterations, max_step=self.max_step, secants=secants,
            reuse_base=reuse_base, fixed=self.fixed, dilatation=self.dilatation,
            carried=carried, lagging=lagging,
        )  # fmt: skip
        if (
            self.fallback
            and not result.converged
            and result.message.startswith("no descent step")
            and self.method != "fire"
        ):
            stalled = result
            result = minimize(energy, stalled.x, "fire", tol, max_time=self.max_time,
                              fixed=self.fixed)  # fmt: skip
            result.stats["fallbacks"] = 1
            result.stats["fallback_fire_steps"] = result.iterations
            if not result.converged:
                result = replace(result, message=(
                    f"{stalled.method}: {stalled.message} (max force {stalled.max_force:.3e} "
                    f"N); then FIRE: {result.message}"
                ))  # fmt: skip
        return result

    def __call__(self, energy: EnergyTerm, x0: np.ndarray, what: str, **options) -> MinimizeResult:
        """The converged result of :meth:`run`; ConvergenceError naming ``what`` otherwise."""
        result = self.run(energy, x0, **options)
        if not result.converged:
            raise ConvergenceError(
                f"{what}: {result.message} (max force {result.max_force:.3e} N, tolerance "
                f"{result.force_tol:.3e} N)", result,
            )  # fmt: skip
        return result


def cut_increments(
    solve: Callable[[float], R], start: float, end: float, max_cuts: int = MAX_CUTS
) -> tuple[list[R], int]:
    """Reach the load parameter ``end`` from ``start`` (a pressure, a closure).

    ``solve(value)`` finds the equilibrium at ``value`` from the last one reached and
    raises :class:`ConvergenceError` if it cannot; the increment is then halved
    (``max_cuts`` times at most) and the intermediate values are solved in turn. Returns
    the results of the successful calls (the last is at ``end``) and the number of cuts.
    """
    targets, cuts, reached, results = [end], 0, start, []
    while targets:
        target = targets[-1]
        try:
            results.append(solve(target))
        except ConvergenceError:
            if cuts >= max_cuts:
                raise
            cuts += 1
            targets.append(0.5 * (reached + target))
            continue
        targets.pop()
        reached = target
    return results, cuts


class LaggedTerm(Protocol):
    """A term whose energy depends on a lagged state (see :class:`Staggering`)."""

    @property
    def lagged(self) -> bool: ...

    def lag_change(self, x: np.ndarray) -> float: ...

    def relagged(self, x: np.ndarray, weight: float = 1.0) -> Self: ...


L = TypeVar("L", bound=LaggedTerm)


@dataclass(frozen=True)
class Staggering:
    """Repeat a minimisation until a lagged state settles (fixed-point passes).

    passes : at most this many passes.
    tolerance : the lagged state has settled when ``lag_change`` (relative) is below it
        (1e-4 moves the plate force of a frictional closure by < 1e-6 relative).
    loose : passes before the state settles are solved to ``loose`` x the force
        tolerance (the state they imply is already far more accurate than
        ``tolerance``); the settled pass is then finished to the full tolerance and the
        state checked again there, so ``loose`` changes the cost, not the answer.
    plain, relaxation : after ``plain`` passes, a change that stops halving switches
        to under-relaxed updates with this weight (ending two-cycles of points on the
        edge of a contact).
    coupled : where the caller can (``follow``), first solve with the lagged state
        following the iterate (:mod:`inflatables.solvers.lagging`: one Newton run with
        the consistent tangent instead of passes); the passes remain the fallback.
    """

    passes: int = 30
    tolerance: float = 1e-4
    loose: float = 1e4
    plain: int = 4
    relaxation: float = 0.5
    coupled: bool = True

    def solve(
        self,
        solve: Callable[[L, np.ndarray, bool, float], MinimizeResult],
        term: L,
        x0: np.ndarray,
        reuse: bool,
        what: str,
        follow: Callable[[L, np.ndarray, bool], MinimizeResult] | None = None,
    ) -> tuple[MinimizeResult, L]:
        """The settled equilibrium and the term lagged at it.

        ``solve(term, x, reuse, tol_factor)`` minimises with ``term`` from ``x`` to
        ``tol_factor`` x the force tolerance (``reuse``: the linear solver may keep its
        factorisation); a term that is not ``lagged`` is solved once. ``follow(term, x,
        reuse)``: the same minimisation with the lagged state following the iterate.
        """
        if not term.lagged:
            return solve(term, x0, reuse, 1.0), term
        if self.coupled and follow is not None:
            try:
                result = follow(term, x0, reuse)
            except ConvergenceError:
                pass  # the passes below, from the same start
            else:  # the lag is the one result.x implies: settled by construction
                return result, term.relagged(result.x)
        x, previous, stalled = x0, np.inf, False
        change = np.inf
        factor = self.loose
        for lag in range(self.passes):
            result = solve(term, x, reuse or lag > 0, factor)
            x = result.x
            change = term.lag_change(x)
            if change <= self.tolerance:
                if factor == 1.0:
                    return result, term
                # Settled on a loose state: finish to the full tolerance, and check the
                # state again there (so that ``loose`` changes the cost, not the answer).
                factor = 1.0
                result = solve(term, x, True, factor)
                x = result.x
                change = term.lag_change(x)
                if change <= self.tolerance:
                    return result, term
            stalled = stalled or (lag >= self.plain and change > 0.5 * previous)
            term = term.relagged(x, self.relaxation if stalled else 1.0)
            previous = change
        raise ConvergenceError(
            f"{what}: the lagged state (the contact pressure of frictional plates) did not "
            f"settle in {self.passes} passes (last change {change:.2e} > {self.tolerance})"
        )


@dataclass
class SolverStats:
    """Counters of the minimisations of a curve (times in s, forces in N)."""

    equilibria: int = 0
    iterations: int = 0
    max_force: float = 0.0  # N
    time_s: float = 0.0
    factorizations: int = 0
    evaluations: int = 0
    t_factor: float = 0.0
    t_solve: float = 0.0
    t_hessian: float = 0.0
    fallbacks: int = 0
    fallback_fire_steps: int = 0
    cuts: int = 0

    _FROM_RESULT = ("factorizations", "evaluations", "t_factor", "t_solve", "t_hessian",
                    "fallbacks", "fallback_fire_steps")  # fmt: skip

    def add(self, result: MinimizeResult) -> None:
        """Count one minimisation."""
        self.iterations += result.iterations
        self.time_s += result.wall_time
        for key in self._FROM_RESULT:
            if key in result.stats:
                setattr(self, key, getattr(self, key) + result.stats[key])

    def equilibrium(self, max_force: float) -> None:
        """Count one equilibrium reached, with its largest residual force (N)."""
        self.equilibria += 1
        self.max_force = max(self.max_force, max_force)

    def merge(self, other: SolverStats) -> None:
        for f in fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            setattr(self, f.name, max(a, b) if f.name == "max_force" else a + b)

    def as_dict(self) -> dict:
        """The counters, with units in the key names."""
        units = {"max_force": "max_force_N", "t_factor": "t_factor_s", "t_solve": "t_solve_s",
                 "t_hessian": "t_hessian_s"}  # fmt: skip
        return {units.get(k, k): v for k, v in asdict(self).items()}
