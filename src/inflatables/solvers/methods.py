"""Dispatch to a minimiser by name; the names a user may choose."""

from __future__ import annotations

import numpy as np

from ..contracts import EnergyTerm
from .fire import fire_minimize
from .linear import Cholesky
from .newton import newton_minimize
from .quasi_newton import SecantMemory, quasi_newton_minimize
from .result import MinimizeResult

METHODS = ("quasi-newton", "newton", "fire")


def minimize(
    energy: EnergyTerm,
    x0: np.ndarray,
    method: str,
    force_tol: float,
    max_time: float = np.inf,
    linear: Cholesky | None = None,
    max_iterations: int | None = None,
    fixed: np.ndarray | None = None,
    max_step: float = np.inf,
    secants: SecantMemory | None = None,
    reuse_base: bool = False,
) -> MinimizeResult:
    """Dispatch to :func:`quasi_newton_minimize`, :func:`newton_minimize` or
    :func:`fire_minimize` (``secants`` and ``reuse_base``: quasi-Newton only, ignored
    by the others)."""
    if method == "quasi-newton":
        return quasi_newton_minimize(
            energy, x0, force_tol, max_iter=max_iterations or 5000, max_time=max_time,
            linear=linear, max_step=max_step, secants=secants, reuse_base=reuse_base,
            fixed=fixed,
        )  # fmt: skip
    if method == "newton":
        return newton_minimize(
            energy, x0, force_tol, max_iter=max_iterations or 200, max_time=max_time,
            fixed=fixed, linear=linear, max_step=max_step,
        )  # fmt: skip
    if method == "fire":
        return fire_minimize(
            energy, x0, force_tol, max_steps=max_iterations or 1_000_000, max_time=max_time,
            fixed=fixed,
        )  # fmt: skip
    raise ValueError(f"solver = {method!r}: allowed values are {', '.join(METHODS)}")
