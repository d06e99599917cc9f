"""The user's choice of minimiser and stopping rule, resolved against a model's defaults."""

from __future__ import annotations

from dataclasses import dataclass, replace

from .methods import METHODS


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

    def resolved(self, default_method: str, default_force_tol: float) -> SolverOptions:
        """These options with the model's defaults filled in where None."""
        return replace(
            self,
            method=self.method if self.method is not None else default_method,
            force_tol=self.force_tol if self.force_tol is not None else default_force_tol,
        )

    def describe(self) -> dict:
        """JSON-ready, with units in the key names."""
        return {
            "method": self.method,
            "force_tol_in_force_scale": self.force_tol,
            "max_time_s": self.max_time,
            "max_iterations": self.max_iterations,
            "max_step_in_mean_rest_length": self.max_step,
        }
