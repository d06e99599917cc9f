"""Sparse symmetric linear algebra for the Newton solver.

:class:`Cholesky` factorises symmetric positive definite matrices with CHOLMOD's
supernodal Cholesky (SuiteSparse, through the ``cvxopt`` wheel) and reuses the
symbolic analysis while the sparsity pattern stays the same, which it does for a fixed
mesh. A failed factorisation raises :class:`NotPositiveDefinite`, which is how the
Newton solver learns that its matrix needs a shift. Without cvxopt it falls back to
SciPy's SuperLU, which cannot certify definiteness (the caller then checks descent).

:func:`fill_reducing_ordering` computes a nested-dissection ordering of the node
graph with METIS (``pymetis``) or, without it, by recursive coordinate bisection
(:func:`nested_dissection`). On a type I particle mesh (3000 nodes) CHOLMOD's
factorisation takes about 75 ms with METIS, 125 ms with coordinate bisection and
175 ms with CHOLMOD's own AMD ordering.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

try:  # CHOLMOD through cvxopt's wheels
    import cvxopt
    import cvxopt.cholmod

    cvxopt.cholmod.options["supernodal"] = 2
    cvxopt.cholmod.options["print"] = 0
    HAVE_CHOLMOD = True
except ImportError:  # pragma: no cover - exercised only where cvxopt has no wheel
    HAVE_CHOLMOD = False


class NotPositiveDefinite(ArithmeticError):
    """The matrix handed to :class:`Cholesky` is not positive definite."""


def _adjacency(n: int, edges: np.ndarray) -> sp.csr_array:
    """Symmetric node adjacency matrix of an edge list."""
    rows = np.r_[edges[:, 0], edges[:, 1]]
    cols = np.r_[edges[:, 1], edges[:, 0]]
    return sp.coo_array((np.ones(len(rows)), (rows, cols)), shape=(n, n)).tocsr()


def nested_dissection(points: np.ndarray, edges: np.ndarray, leaf_size: int = 48) -> np.ndarray:
    """Node ordering (N,) by recursive coordinate bisection of a graph embedded in space.

    Each part is split at the median of its longest extent; the nodes of one half that
    touch the other half form the separator and are numbered after both halves.
    """
    n = len(points)
    adjacency = _adjacency(n, edges)
    order: list[np.ndarray] = []
    mark = np.zeros(n)

    def split(idx: np.ndarray) -> None:
        if len(idx) <= leaf_size:
            order.append(idx)
            return
        p = points[idx]
        axis = int(np.argmax(p.max(axis=0) - p.min(axis=0)))
        left_mask = p[:, axis] < np.median(p[:, axis])
        left, right = idx[left_mask], idx[~left_mask]
        if len(left) == 0 or len(right) == 0:
            order.append(idx)
            return
        mark[left] = 1.0
        touches = (adjacency[right] @ mark) > 0
        mark[left] = 0.0
        split(left)
        split(right[~touches])
        order.append(right[touches])

    split(np.arange(n))
    return np.concatenate(order)


def fill_reducing_ordering(points: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Nested-dissection node ordering (N,): METIS if available, else coordinate bisection."""
    try:
        import pymetis
    except ImportError:  # pragma: no cover - pymetis has wheels for the usual platforms
        return nested_dissection(points, edges)
    n = len(points)
    adjacency = _adjacency(n, edges)
    graph = pymetis.CSRAdjacency(
        adjacency.indptr.astype(np.int32), adjacency.indices.astype(np.int32)
    )
    perm, _ = pymetis.nested_dissection(graph)
    return np.asarray(perm, dtype=np.int64)


def dof_permutation(node_order: np.ndarray, dofs_per_node: int = 3) -> np.ndarray:
    """Expand a node ordering to node-major DOFs."""
    return (dofs_per_node * node_order[:, None] + np.arange(dofs_per_node)).ravel()


class _LowerPattern:
    """Scalar lower-triangle (CSC order) layout of a set of 3x3 block positions.

    Built once per sparsity pattern; afterwards a block Hessian is turned into the
    values of the lower triangle with one binary search and nine bincounts.
    """

    def __init__(self, n_nodes: int, keys: np.ndarray):
        self.n_nodes = n_nodes
        diag = np.arange(n_nodes, dtype=np.int64) * (n_nodes + 1)
        self.keys = np.union1d(keys, diag)
        r, c = self.keys // n_nodes, self.keys % n_nodes
        lower_blocks = np.flatnonzero(r >= c)
        p, q = np.divmod(np.arange(9), 3)
        rows = (3 * r[lower_blocks, None] + p).ravel()
        cols = (3 * c[lower_blocks, None] + q).ravel()
        source = (9 * lower_blocks[:, None] + np.arange(9)).ravel()
        keep = rows >= cols
        rows, cols, source = rows[keep], cols[keep], source[keep]
        order = np.lexsort((rows, cols))  # column-major, as CHOLMOD stores it
        self.rows, self.cols, self.source = rows[order], cols[order], source[order]
        self.diagonal = np.flatnonzero(self.rows == self.cols)

    def covers(self, keys: np.ndarray) -> np.ndarray | None:
        """Block slots of ``keys``, or None if some key is outside the pattern."""
        pos = np.minimum(np.searchsorted(self.keys, keys), len(self.keys) - 1)
        return pos if np.array_equal(self.keys[pos], keys) else None

    def values(self, pos: np.ndarray, blocks: np.ndarray) -> np.ndarray:
        flat = blocks.reshape(-1, 9)
        summed = np.empty((len(self.keys), 9))
        for k in range(9):
            summed[:, k] = np.bincount(pos, weights=flat[:, k], minlength=len(self.keys))
        return summed.ravel()[self.source]


class Cholesky:
    """Reusable sparse Cholesky factorisation ``A = L L^T`` of SPD matrices.

    :meth:`factor_shifted` takes a :class:`~inflatables.energy.BlockHessian` and a
    relative diagonal shift; it keeps the sparsity pattern, CHOLMOD's matrix and the
    symbolic analysis between calls, so a refactorisation costs the numeric phase.
    :meth:`factor` takes any SciPy sparse matrix.

    Parameters
    ----------
    permutation : optional fill-reducing DOF ordering (e.g. from
        :func:`fill_reducing_ordering`); CHOLMOD's AMD is used otherwise.
    backend : ``"cholmod"`` (default when available) or ``"superlu"``.
    """

    def __init__(self, permutation: np.ndarray | None = None, backend: str | None = None):
        if backend is None:
            backend = "cholmod" if HAVE_CHOLMOD else "superlu"
        if backend not in ("cholmod", "superlu"):
            raise ValueError(f"backend = {backend!r}: allowed values are cholmod, superlu")
        if backend == "cholmod" and not HAVE_CHOLMOD:
            raise ValueError("backend = 'cholmod' needs the cvxopt package")
        self.backend = backend
        self.certifies_definiteness = backend == "cholmod"
        self.permutation = permutation
        self._layout: _LowerPattern | None = None
        self._matrix = None
        self._symbolic = None
        self._factor = None
        self.n_factorizations = 0
        self.shift_hint = 0.0  # last relative shift a caller found to work

    # -- block Hessians ------------------------------------------------------------------
    def factor_shifted(self, h, relative_shift: float, fixed: np.ndarray | None = None) -> float:
        """Factorise ``H + mu I`` with ``mu = relative_shift * mean|diag H|``; returns mu.

        ``h`` is a BlockHessian holding both (r, c) and (c, r) blocks of a symmetric
        matrix; only the lower triangle is used. ``fixed`` (3N,) marks DOFs held in
        place: their rows and columns are replaced by those of the identity (times the
        diagonal scale), so a solve returns zero there for a zero right-hand side.
        """
        if self.backend != "cholmod":
            a = h.tocsr()
            mu = relative_shift * (float(np.mean(np.abs(a.diagonal()))) or 1.0)
            if fixed is not None:
                keep = sp.diags_array((~fixed).astype(float))
                a = keep @ a @ keep + sp.diags_array(fixed.astype(float) * a.diagonal().mean())
            self.factor(a + sp.diags_array(np.full(a.shape[0], mu)))
            return mu
        n = h.n_nodes
        keys = h.rows.astype(np.int64) * n + h.cols
        pos = None if self._layout is None else self._layout.covers(keys)
        if pos is None:
            self._layout = _LowerPattern(n, np.unique(keys))
            pos = self._layout.covers(keys)
            self._matrix, self._symbolic = None, None
        lay = self._layout
        assert lay is not None and pos is not None
        vals = lay.values(pos, h.blocks)
        diag = vals[lay.diagonal]
        scale = float(np.mean(np.abs(diag))) or 1.0
        mu = relative_shift * scale
        vals[lay.diagonal] += mu
        if fixed is not None:
            vals[fixed[lay.rows] | fixed[lay.cols]] = 0.0
            vals[lay.diagonal[fixed[lay.rows[lay.diagonal]]]] = scale
        self._numeric(vals)
        return mu

    def _numeric(self, vals: np.ndarray) -> None:
        self.n_factorizations += 1
        layout = self._layout
        assert layout is not None
        if self._matrix is None:
            size = 3 * layout.n_nodes
            self._matrix = cvxopt.spmatrix(
                cvxopt.matrix(vals),
                cvxopt.matrix(layout.rows.astype(np.int64)),
                cvxopt.matrix(layout.cols.astype(np.int64)),
                (size, size),
            )
            if self.permutation is not None:
                perm = cvxopt.matrix(np.asarray(self.permutation, dtype=np.int64))
                self._symbolic = cvxopt.cholmod.symbolic(self._matrix, p=perm)
            else:
                self._symbolic = cvxopt.cholmod.symbolic(self._matrix)
        else:
            self._matrix.V = cvxopt.matrix(vals)
        self._factor = None
        try:
            cvxopt.cholmod.numeric(self._matrix, self._symbolic)
        except ArithmeticError as exc:
            raise NotPositiveDefinite(f"not positive definite at column {exc}") from exc
        self._factor = self._symbolic

    # -- general sparse matrices -----------------------------------------------------
    def factor(self, a) -> None:
        """Factorise a symmetric SciPy sparse matrix ``a`` (its lower triangle is read)."""
        a = sp.csc_array(a)
        if self.backend == "superlu":
            self.n_factorizations += 1
            if self.permutation is not None:
                p = self.permutation
                a = a[p][:, p].tocsc()
                spec = "NATURAL"
            else:
                spec = "MMD_AT_PLUS_A"
            try:
                self._factor = spla.splu(a, permc_spec=spec, options={"SymmetricMode": True})
            except RuntimeError as exc:  # exactly singular
                raise NotPositiveDefinite(str(exc)) from exc
            return
        # General matrices are rare here (constrained DOFs); no pattern caching.
        lower = sp.tril(a, format="coo")
        order = np.lexsort((lower.row, lower.col))
        n = a.shape[0]
        matrix = cvxopt.spmatrix(
            cvxopt.matrix(lower.data[order].astype(float)),
            cvxopt.matrix(lower.row[order].astype(np.int64)),
            cvxopt.matrix(lower.col[order].astype(np.int64)),
            (n, n),
        )
        if self.permutation is not None:
            perm = cvxopt.matrix(np.asarray(self.permutation, dtype=np.int64))
            symbolic = cvxopt.cholmod.symbolic(matrix, p=perm)
        else:
            symbolic = cvxopt.cholmod.symbolic(matrix)
        self._layout = self._matrix = None  # the block pattern no longer matches
        self.n_factorizations += 1
        self._factor = None
        try:
            cvxopt.cholmod.numeric(matrix, symbolic)
        except ArithmeticError as exc:
            raise NotPositiveDefinite(f"not positive definite at column {exc}") from exc
        self._factor = symbolic

    @property
    def has_factor(self) -> bool:
        """True when the last factorisation succeeded and can be used by :meth:`solve`."""
        return self._factor is not None

    def solve(self, b: np.ndarray) -> np.ndarray:
        """Solve ``A x = b`` with the last successful factorisation."""
        if self._factor is None:
            raise RuntimeError("factor() must succeed before solve()")
        if self.backend == "superlu":
            if self.permutation is not None:
                p = self.permutation
                out = np.empty_like(b)
                out[p] = self._factor.solve(b[p])
                return out
            return self._factor.solve(b)
        rhs = cvxopt.matrix(np.asarray(b, dtype=float).copy())
        cvxopt.cholmod.solve(self._factor, rhs)
        return np.asarray(rhs).ravel()
