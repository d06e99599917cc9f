"""The sparse Cholesky: block lists (half and full) written straight into CHOLMOD's lower
triangle through kept slots, shift retries, held DOFs; against dense linear algebra."""

from __future__ import annotations

import numpy as np
import pytest

from inflatables.core.hessian import BlockHessian
from inflatables.solvers.linear import HAVE_CHOLMOD, Cholesky

pytestmark = pytest.mark.skipif(not HAVE_CHOLMOD, reason="CHOLMOD (cvxopt) is not installed")


def _parts(rng, n=12, pairs=30):
    """A symmetric positive definite matrix as a half part (pairs) and a full diagonal part."""
    r = rng.integers(0, n, pairs)
    c = (r + rng.integers(1, n, pairs)) % n  # r != c
    k = rng.standard_normal((pairs, 3, 3))
    k = 0.5 * (k + np.swapaxes(k, 1, 2))
    a = np.eye(3) * (2.0 + np.abs(k).sum(axis=(1, 2)).max() * pairs)
    pair = BlockHessian(n, np.concatenate([r, c, r]), np.concatenate([r, c, c]),
                        np.concatenate([k, k, -k]), half=True, fixed_pattern=True)  # fmt: skip
    diag = BlockHessian(n, np.arange(n), np.arange(n), np.repeat(a[None], n, axis=0))
    return pair, diag


def _dense_shifted(h, shift, fixed=None):
    a = h.toarray()
    scale = np.mean(np.abs(np.diag(a)))
    a = a + shift * scale * np.eye(len(a))
    if fixed is not None:
        a[fixed, :] = 0.0
        a[:, fixed] = 0.0
        a[fixed, fixed] = scale
    return a


def test_half_blocks_stand_for_their_mirror(rng):
    pair, _ = _parts(rng)
    full = pair.full()
    assert not full.half and len(full.rows) == len(pair.rows) + len(pair.rows) // 3
    a = pair.toarray()
    assert np.allclose(a, a.T, atol=0) and np.array_equal(a, full.toarray())


def test_a_block_sum_is_factorised_as_its_assembled_matrix(rng):
    pair, diag = _parts(rng)
    h = BlockHessian.concatenate([pair, diag])
    fixed = np.zeros(3 * pair.n_nodes, dtype=bool)
    fixed[[0, 7, 20]] = True
    b = rng.standard_normal(3 * pair.n_nodes)
    b[fixed] = 0.0
    chol = Cholesky()
    chol.factor_shifted(h, 1e-3, fixed)
    assert np.allclose(chol.solve(b), np.linalg.solve(_dense_shifted(h, 1e-3, fixed), b),
                       rtol=1e-10, atol=1e-12)  # fmt: skip
    # a retry of the same matrix with another shift touches only the diagonal
    chol.factor_shifted(h, 1e-1, fixed)
    assert np.allclose(chol.solve(b), np.linalg.solve(_dense_shifted(h, 1e-1, fixed), b),
                       rtol=1e-10, atol=1e-12)  # fmt: skip


def test_kept_slots_follow_new_values_and_new_patterns(rng):
    pair, diag = _parts(rng)
    chol = Cholesky()
    chol.factor_shifted(BlockHessian.concatenate([pair, diag]), 0.0)
    # the same pattern arrays with other values: the kept slots must carry the new values
    scaled = BlockHessian.concatenate([pair.scaled(0.5), diag])
    chol.factor_shifted(scaled, 0.0)
    b = rng.standard_normal(3 * pair.n_nodes)
    assert np.allclose(chol.solve(b), np.linalg.solve(scaled.toarray(), b), rtol=1e-10)
    # a block outside the pattern rebuilds the layout
    extra = BlockHessian(pair.n_nodes, np.array([0]), np.array([pair.n_nodes - 1]),
                         0.01 * np.eye(3)[None], half=True)  # fmt: skip
    grown = BlockHessian.concatenate([pair, diag, extra])
    chol.factor_shifted(grown, 0.0)
    assert np.allclose(chol.solve(b), np.linalg.solve(grown.toarray(), b), rtol=1e-10)


@pytest.mark.parametrize("drop_held", [True, False])
def test_held_dofs_leave_the_pattern_and_a_new_mask_gets_its_own(rng, drop_held):
    """Held rows and columns are dropped from CHOLMOD's matrix (their diagonal kept at the
    scale), or kept as identity rows: each mask, and none, solves its own system,
    switching back and forth."""
    pair, diag = _parts(rng)
    h = BlockHessian.concatenate([pair, diag])
    n = 3 * pair.n_nodes
    masks = [np.zeros(n, dtype=bool) for _ in range(2)]
    masks[0][[0, 7, 20]] = True
    masks[1][[1, 2, 30, 35]] = True
    chol = Cholesky(drop_held=drop_held)
    for fixed in (masks[0], masks[1], None, masks[0]):
        b = rng.standard_normal(n)
        if fixed is not None:
            b[fixed] = 0.0
        chol.factor_shifted(h, 1e-3, fixed)
        expected = np.linalg.solve(_dense_shifted(h, 1e-3, fixed), b)
        assert np.allclose(chol.solve(b), expected, rtol=1e-10, atol=1e-12)
        if fixed is not None:
            assert np.all(chol.solve(b)[fixed] == 0.0)


def test_a_forgotten_factoriser_works_as_a_fresh_one(rng):
    """forget() keeps the pattern and the analysis, drops the numeric state: what follows
    is what a fresh factoriser gives, to the bit."""
    pair, diag = _parts(rng)
    h = BlockHessian.concatenate([pair, diag])
    fixed = np.zeros(3 * pair.n_nodes, dtype=bool)
    fixed[[4, 5]] = True
    used = Cholesky(drop_held=True)
    used.factor_shifted(BlockHessian.concatenate([pair.scaled(2.0), diag]), 1e-2, fixed)
    used.shift_hint = 1e-3
    used.forget()
    assert not used.has_factor and used.shift_hint == 0.0
    fresh = Cholesky(drop_held=True)
    b = rng.standard_normal(3 * pair.n_nodes)
    for chol in (used, fresh):
        chol.factor_shifted(h, 1e-6, fixed)
    assert np.array_equal(used.solve(b), fresh.solve(b))
