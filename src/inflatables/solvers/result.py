"""What a minimiser returns, and the error raised when it did not converge."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import interrupts


class ConvergenceError(RuntimeError):
    """A minimiser stopped before reaching its force tolerance; its state is not an
    equilibrium and must not be reported as one. ``result`` holds the last state."""

    def __init__(self, message: str, result: MinimizeResult | None = None):
        super().__init__(message)
        self.result = result


@dataclass(frozen=True, eq=False)
class MinimizeResult:
    """Final state of a minimisation.

    ``x`` (N, 3) mm, ``energy`` N*mm, ``max_force`` the largest free-node force
    magnitude (N), ``iterations`` (force evaluations for FIRE, Newton steps for Newton).
    """

    x: np.ndarray
    energy: float
    max_force: float
    force_tol: float
    iterations: int
    converged: bool
    wall_time: float
    method: str
    message: str = ""
    stats: dict = field(default_factory=dict)

    def require(self) -> MinimizeResult:
        """Return self if converged, else raise :class:`ConvergenceError`."""
        if not self.converged:
            raise ConvergenceError(
                f"{self.method} did not converge: {self.message} (max force "
                f"{self.max_force:.3e} N > tolerance {self.force_tol:.3e} N after "
                f"{self.iterations} iterations)",
                self,
            )
        return self


def max_node_force(grad: np.ndarray, fixed: np.ndarray | None = None) -> float:
    """Largest force magnitude over nodes (N), ignoring fixed DOFs."""
    g = grad if fixed is None else np.where(fixed, 0.0, grad)
    return float(np.sqrt(np.max(np.einsum("ij,ij->i", g, g))))


def stop_reason(
    fmax: float,
    iterations: int,
    max_iter: int,
    started: float,
    max_time: float,
    what: str = "max_iter",
) -> str | None:
    """Why a minimiser must stop before converging, or None to go on. Also the
    minimisers' safe point for Ctrl-C and SIGTERM (:func:`inflatables.interrupts.check`)."""
    import time

    interrupts.check()
    if not np.isfinite(fmax):
        return "diverged: the energy or a force is not finite"
    if iterations >= max_iter:
        return f"reached {what} = {max_iter}"
    if time.perf_counter() - started > max_time:
        return f"reached max_time = {max_time:g} s"
    return None
