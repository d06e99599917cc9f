"""Sums of energy terms.

A term is an :class:`~inflatables.core.contracts.EnergyTerm` (value, gradient, Hessian of
the (N, 3) node positions in mm); :class:`Total` sums terms and is itself a term, so
solvers minimise whatever sum they are given and know nothing about particles. Hessians
are block lists (:mod:`inflatables.core.hessian`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .contracts import EnergyTerm
from .hessian import BlockHessian, BlockSum


@dataclass(frozen=True)
class Total:
    """Sum of energy terms (itself an energy term)."""

    terms: Sequence[EnergyTerm]

    def value(self, x: np.ndarray) -> float:
        return float(sum(t.value(x) for t in self.terms))

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        energy, grad = 0.0, np.zeros_like(x)
        for term in self.terms:
            e, g = term.value_and_gradient(x)
            energy += e
            grad += g
        return energy, grad

    def hessian(self, x: np.ndarray, definite: bool = False) -> BlockSum:
        return BlockHessian.concatenate([t.hessian(x, definite=definite) for t in self.terms])
