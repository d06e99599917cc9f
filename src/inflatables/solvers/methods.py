"""Dispatch to a minimiser by name; the names a user may choose."""

from __future__ import annotations

import numpy as np

from ..core.contracts import EnergyTerm, MeanDilatation
from .fire import fire_minimize
from .lagging import Lagging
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
    dilatation: MeanDilatation | None = None,
    carried: np.ndarray | None = None,
    lagging: Lagging | None = None,
) -> MinimizeResult:
    """Dispatch to :func:`quasi_newton_minimize`, :func:`newton_minimize` or
    :func:`fire_minimize`. ``reuse_base``: start from the factorisation ``linear`` holds
    (quasi-Newton: as its base; Newton: for a first back-solve step); ``secants``:
    quasi-Newton only; ``dilatation`` and the dilatations ``carried`` from a predictor:
    Newton only (condensed three-field update)."""
    if lagging is not None and method != "newton":
        raise ValueError(f"solver = {method!r}: only newton lets a lagged state follow the "
                         "iterate")  # fmt: skip
    if method == "quasi-newton":
        return quasi_newton_minimize(
            energy, x0, force_tol, max_iter=max_iterations or 5000, max_time=max_time,
            linear=linear, max_step=max_step, secants=secants, reuse_base=reuse_base,
            fixed=fixed,
        )  # fmt: skip
    if method == "newton":
        return newton_minimize(
            energy, x0, force_tol, max_iter=max_iterations or 200, max_time=max_time,
            fixed=fixed, linear=linear, max_step=max_step, dilatation=dilatation,
            reuse_factor=reuse_base, carried=carried, lagging=lagging,
        )  # fmt: skip
    if method == "fire":
        return fire_minimize(
            energy, x0, force_tol, max_steps=max_iterations or 1_000_000, max_time=max_time,
            fixed=fixed,
        )  # fmt: skip
    raise ValueError(f"solver = {method!r}: allowed values are {', '.join(METHODS)}")
