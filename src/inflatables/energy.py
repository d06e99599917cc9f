"""Sums of energy terms and their sparse Hessians.

A term is an :class:`~inflatables.contracts.EnergyTerm` (value, gradient, Hessian of the
(N, 3) node positions in mm). :class:`BlockHessian` is the Hessian as a list of 3x3 node
blocks (N/mm); :class:`Total` sums terms and is itself a term, so solvers minimise
whatever sum they are given and know nothing about particles. The helpers build the
block lists of pair and mirrored interactions and scatter per-item vectors onto nodes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

if TYPE_CHECKING:
    from .contracts import EnergyTerm


@dataclass(frozen=True, eq=False)
class BlockHessian:
    """A sparse (3N, 3N) matrix as a list of 3x3 node blocks: H[r, c] += blocks.

    ``rows``, ``cols`` are node indices (P,), ``blocks`` is (P, 3, 3). Repeated (r, c)
    pairs are summed. DOF order is node-major: DOF 3i + k is component k of node i.
    """

    n_nodes: int
    rows: np.ndarray
    cols: np.ndarray
    blocks: np.ndarray

    @staticmethod
    def concatenate(parts: Sequence[BlockHessian]) -> BlockHessian:
        return BlockHessian(
            parts[0].n_nodes,
            np.concatenate([p.rows for p in parts]),
            np.concatenate([p.cols for p in parts]),
            np.concatenate([p.blocks for p in parts]),
        )

    def scaled(self, factor: float) -> BlockHessian:
        return BlockHessian(self.n_nodes, self.rows, self.cols, factor * self.blocks)

    def tobsr(self) -> sp.bsr_array:
        """Sum duplicates and return a BSR matrix with 3x3 blocks (sorted indices)."""
        n = self.n_nodes
        keys = self.rows.astype(np.int64) * n + self.cols
        uniq, inverse = np.unique(keys, return_inverse=True)
        flat = self.blocks.reshape(-1, 9)
        data = np.empty((len(uniq), 9))
        for k in range(9):
            data[:, k] = np.bincount(inverse, weights=flat[:, k], minlength=len(uniq))
        block_rows = uniq // n
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(block_rows, minlength=n), out=indptr[1:])
        return sp.bsr_array(
            (data.reshape(-1, 3, 3), (uniq % n).astype(np.int64), indptr),
            shape=(3 * n, 3 * n),
        )

    def tocsr(self) -> sp.csr_array:
        return self.tobsr().tocsr()

    def toarray(self) -> np.ndarray:
        return self.tobsr().toarray()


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

    def hessian(self, x: np.ndarray, definite: bool = False) -> BlockHessian:
        return BlockHessian.concatenate([t.hessian(x, definite=definite) for t in self.terms])


def pair_hessian(n_nodes: int, i: np.ndarray, j: np.ndarray, k: np.ndarray) -> BlockHessian:
    """Hessian of a sum of pair energies U(x_j - x_i) with symmetric blocks ``k`` (P, 3, 3).

    Block (i, i) = (j, j) = k and (i, j) = (j, i) = -k.
    """
    return BlockHessian(
        n_nodes, np.concatenate([i, j, i, j]), np.concatenate([i, j, j, i]),
        np.concatenate([k, k, -k, -k]),
    )  # fmt: skip


def mirrored_hessian(n_nodes: int, r: np.ndarray, c: np.ndarray, k: np.ndarray) -> BlockHessian:
    """Hessian with block (r, c) = k and its mirror (c, r) = k^T, for r != c."""
    return BlockHessian(
        n_nodes, np.concatenate([r, c]), np.concatenate([c, r]),
        np.concatenate([k, np.swapaxes(k, 1, 2)]),
    )  # fmt: skip


def scatter_nodes(n_nodes: int, idx: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Sum per-item 3-vectors ``vectors`` (P, 3) onto nodes ``idx`` (P,) -> (N, 3)."""
    out = np.empty((n_nodes, 3))
    for k in range(3):
        out[:, k] = np.bincount(idx, weights=vectors[:, k], minlength=n_nodes)
    return out
