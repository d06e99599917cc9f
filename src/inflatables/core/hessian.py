"""Sparse Hessians as lists of 3x3 node blocks.

:class:`BlockHessian` is a term's Hessian of the (N, 3) node positions (mm) as a list of
3x3 node blocks (N/mm), :class:`BlockSum` a sum of such lists kept apart (what
:class:`~inflatables.core.energy.Total` returns); the helpers build the block lists of
pair and mirrored interactions and scatter per-item vectors onto nodes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp


@dataclass(frozen=True, eq=False)
class BlockHessian:
    """A sparse (3N, 3N) matrix as a list of 3x3 node blocks: H[r, c] += blocks.

    ``rows``, ``cols`` are node indices (P,), ``blocks`` is (P, 3, 3). Repeated (r, c)
    pairs are summed. DOF order is node-major: DOF 3i + k is component k of node i.

    half : the matrix is symmetric and each off-diagonal pair is listed once: a block
        at (r, c), r != c, stands for itself and its transpose at (c, r) (an element's
        upper triangle of node pairs); blocks with r == c are taken as they are.
    fixed_pattern : ``rows`` and ``cols`` are the same array objects at every call of
        the term that made them (a fixed mesh pattern), so a factoriser may keep where
        each block goes (:class:`~inflatables.solvers.linear.Cholesky`).
    """

    n_nodes: int
    rows: np.ndarray
    cols: np.ndarray
    blocks: np.ndarray
    half: bool = False
    fixed_pattern: bool = False

    @property
    def parts(self) -> tuple[BlockHessian, ...]:
        return (self,)

    @staticmethod
    def concatenate(parts: Sequence[Hessian]) -> BlockSum:
        """The sum of these Hessians, kept as its parts (nothing is copied)."""
        return BlockSum(tuple(q for p in parts for q in p.parts))

    def scaled(self, factor: float) -> BlockHessian:
        return replace(self, blocks=factor * self.blocks)

    def full(self) -> BlockHessian:
        """The same matrix with both (r, c) and (c, r) listed (``half`` expanded)."""
        if not self.half:
            return self
        off = self.rows != self.cols
        return BlockHessian(
            self.n_nodes, np.concatenate([self.rows, self.cols[off]]),
            np.concatenate([self.cols, self.rows[off]]),
            np.concatenate([self.blocks, np.swapaxes(self.blocks[off], 1, 2)]),
        )  # fmt: skip

    def tobsr(self) -> sp.bsr_array:
        """Sum duplicates and return a BSR matrix with 3x3 blocks (sorted indices)."""
        h = self.full()
        n = h.n_nodes
        keys = h.rows.astype(np.int64) * n + h.cols
        uniq, inverse = np.unique(keys, return_inverse=True)
        flat = h.blocks.reshape(-1, 9)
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


@dataclass(frozen=True, eq=False)
class BlockSum:
    """A sum of :class:`BlockHessian` parts, kept apart so that a factoriser can reuse
    where the blocks of each fixed-pattern part go."""

    parts: tuple[BlockHessian, ...]

    @property
    def n_nodes(self) -> int:
        return self.parts[0].n_nodes

    def scaled(self, factor: float) -> BlockSum:
        return BlockSum(tuple(p.scaled(factor) for p in self.parts))

    def merged(self) -> BlockHessian:
        """One block list with both (r, c) and (c, r) of every pair."""
        full = [p.full() for p in self.parts]
        return BlockHessian(
            self.n_nodes, np.concatenate([p.rows for p in full]),
            np.concatenate([p.cols for p in full]), np.concatenate([p.blocks for p in full]),
        )  # fmt: skip

    def tobsr(self) -> sp.bsr_array:
        return self.merged().tobsr()

    def tocsr(self) -> sp.csr_array:
        return self.tobsr().tocsr()

    def toarray(self) -> np.ndarray:
        return self.tobsr().toarray()


#: What a term's ``hessian`` returns: one block list or a sum of them.
Hessian = BlockHessian | BlockSum


def pair_hessian(
    n_nodes: int, i: np.ndarray, j: np.ndarray, k: np.ndarray,
    pattern: tuple[np.ndarray, np.ndarray] | None = None,
) -> BlockHessian:  # fmt: skip
    """Hessian of a sum of pair energies U(x_j - x_i) with symmetric blocks ``k`` (P, 3, 3).

    Block (i, i) = (j, j) = k and (i, j) = (j, i) = -k, stored ``half`` (the (j, i) block
    implied). ``pattern``: the rows and cols of :func:`pair_pattern` kept by the caller (a
    fixed pattern).
    """
    rows, cols = pattern if pattern is not None else pair_pattern(i, j)
    return BlockHessian(n_nodes, rows, cols, np.concatenate([k, k, -k]), half=True,
                        fixed_pattern=pattern is not None)  # fmt: skip


def pair_pattern(i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rows and cols of :func:`pair_hessian`'s blocks."""
    return np.concatenate([i, j, i]), np.concatenate([i, j, j])


def mirrored_hessian(
    n_nodes: int, r: np.ndarray, c: np.ndarray, k: np.ndarray,
    pattern: tuple[np.ndarray, np.ndarray] | None = None,
) -> BlockHessian:  # fmt: skip
    """Hessian with block (r, c) = k and its mirror (c, r) = k^T, for r != c.

    Both are listed (not ``half``): the lower triangle then sums the blocks of each pair in
    the same order whichever way round its faces list it. ``pattern``: the rows and cols of
    :func:`mirrored_pattern` kept by the caller (a fixed pattern)."""
    rows, cols = pattern if pattern is not None else mirrored_pattern(r, c)
    return BlockHessian(n_nodes, rows, cols, np.concatenate([k, np.swapaxes(k, 1, 2)]),
                        fixed_pattern=pattern is not None)  # fmt: skip


def mirrored_pattern(r: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rows and cols of :func:`mirrored_hessian`'s blocks."""
    return np.concatenate([r, c]), np.concatenate([c, r])


def scatter_nodes(n_nodes: int, idx: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Sum per-item 3-vectors ``vectors`` (P, 3) onto nodes ``idx`` (P,) -> (N, 3)."""
    out = np.empty((n_nodes, 3))
    for k in range(3):
        out[:, k] = np.bincount(idx, weights=vectors[:, k], minlength=n_nodes)
    return out
