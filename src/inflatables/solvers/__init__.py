"""Minimisers that know energies and arrays, nothing about particles, and the policies
that make them robust (FIRE fallback, increment cutting, staggered lagged terms)."""

from __future__ import annotations

from .fire import FireParams, fire_minimize
from .linear import Cholesky, NotPositiveDefinite, dof_permutation, nested_dissection
from .methods import METHODS, minimize
from .newton import newton_minimize
from .options import SolverOptions
from .quasi_newton import SecantMemory, quasi_newton_minimize
from .result import ConvergenceError, MinimizeResult, max_node_force

__all__ = [
    "METHODS",
    "Cholesky",
    "ConvergenceError",
    "FireParams",
    "MinimizeResult",
    "NotPositiveDefinite",
    "SecantMemory",
    "SolverOptions",
    "dof_permutation",
    "fire_minimize",
    "max_node_force",
    "minimize",
    "nested_dissection",
    "newton_minimize",
    "quasi_newton_minimize",
]
