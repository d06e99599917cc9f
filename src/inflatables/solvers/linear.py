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

import numba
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


@numba.njit(cache=True)
def _scatter(values, index, blocks):
    """values[index[j]] += blocks[j] for every entry j with index[j] >= 0."""
    for j in range(index.shape[0]):
        k = index[j]
        if k >= 0:
            values[k] += blocks[j]


class _Layout:
    """Scalar lower-triangle (CSC order) layout of a symmetric set of 3x3 block positions.

    Built once per sparsity pattern. ``lower[s, 3p + q]`` is where entry (p, q) of block
    slot ``s`` goes in the value array, or -1 for an entry above the diagonal (which the
    mirror block supplies).
    """

    def __init__(self, n_nodes: int, keys: np.ndarray):
        self.n_nodes = n_nodes
        n = np.int64(n_nodes)
        r, c = keys // n, keys % n
        diag = np.arange(n_nodes, dtype=np.int64) * (n + 1)
        self.keys = np.union1d(np.union1d(keys, c * n + r), diag)  # symmetric pattern
        r, c = self.keys // n, self.keys % n
        p, q = np.divmod(np.arange(9), 3)
        rows = 3 * r[:, None] + p  # (S, 9)
        cols = 3 * c[:, None] + q
        lower = rows >= cols
        order = np.lexsort((rows[lower], cols[lower]))  # column-major, as CHOLMOD stores it
        self.rows, self.cols = rows[lower][order], cols[lower][order]
        self.lower = np.full(rows.shape, -1, dtype=np.int64)
        where = np.empty(len(order), dtype=np.int64)
        where[order] = np.arange(len(order))
        self.lower[lower] = where
        self.diagonal = np.flatnonzero(self.rows == self.cols)
        self._fixed: tuple[np.ndarray, bool, np.ndarray, np.ndarray] | None = None

    def slots(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray | None:
        """Block slots of the pairs (rows, cols), or None if one is outside the pattern."""
        keys = rows.astype(np.int64) * self.n_nodes + cols
        pos = np.minimum(np.searchsorted(self.keys, keys), len(self.keys) - 1)
        return pos if np.array_equal(self.keys[pos], keys) else None

    def index(self, part) -> np.ndarray | None:
        """Where each entry of ``part``'s blocks goes (P * 9,), -1 for none."""
        pos = self.slots(part.rows, part.cols)
        if pos is None:
            return None
        index = self.lower[pos]
        if part.half:  # an upper block (r < c) stands for its lower mirror (c, r)
            upper = np.flatnonzero(part.rows < part.cols)
            mirror = self.slots(part.cols[upper], part.rows[upper])
            assert mirror is not None  # the pattern is symmetric
            index[upper] = self.lower[mirror][:, [0, 3, 6, 1, 4, 7, 2, 5, 8]]
        return index.ravel()

    def held(self, fixed: np.ndarray, drop: bool) -> tuple[np.ndarray, np.ndarray]:
        """Where the DOFs ``fixed`` go (cached for the last mask and ``drop``).

        ``drop``: the value positions kept (those outside a held DOF's row and column, and
        every diagonal) and the held diagonals as positions in the kept values. Otherwise
        the positions in a held DOF's row or column (to zero) and its diagonals."""
        if self._fixed is None or self._fixed[1] != drop or not np.array_equal(
            self._fixed[0], fixed
        ):  # fmt: skip
            held = fixed[self.rows] | fixed[self.cols]
            if drop:
                first = np.flatnonzero(~held | (self.rows == self.cols))
                diag = np.flatnonzero(held[first])
            else:
                first = np.flatnonzero(held)
                diag = self.diagonal[fixed[self.rows[self.diagonal]]]
            self._fixed = (fixed.copy(), drop, first, diag)
        return self._fixed[2], self._fixed[3]


class Cholesky:
    """Reusable sparse Cholesky factorisation ``A = L L^T`` of SPD matrices.

    :meth:`factor_shifted` takes a :class:`~inflatables.core.energy.BlockHessian` and a
    relative diagonal shift; it keeps the sparsity pattern, CHOLMOD's matrix and the
    symbolic analysis between calls, so a refactorisation costs the numeric phase.
    :meth:`factor` takes any SciPy sparse matrix.

    Parameters
    ----------
    permutation : optional fill-reducing DOF ordering (e.g. from
        :func:`fill_reducing_ordering`); CHOLMOD's AMD is used otherwise.
    backend : ``"cholmod"`` (default when available) or ``"superlu"``.
    drop_held : leave the rows and columns of held DOFs out of CHOLMOD's pattern (a
        smaller analysis and factor: on the type I eighth model 8% faster factorisations
        and 10% faster back-solves). The default keeps them in the pattern as identity
        rows: the same matrix, but the factors differ in the last bits, and a minimiser
        whose path turns on them (the spring network between rough plates) would move.
    """

    def __init__(
        self, permutation: np.ndarray | None = None, backend: str | None = None,
        drop_held: bool = False,
    ):  # fmt: skip
        if backend is None:
            backend = "cholmod" if HAVE_CHOLMOD else "superlu"
        if backend not in ("cholmod", "superlu"):
            raise ValueError(f"backend = {backend!r}: allowed values are cholmod, superlu")
        if backend == "cholmod" and not HAVE_CHOLMOD:
            raise ValueError("backend = 'cholmod' needs the cvxopt package")
        self.backend = backend
        self.certifies_definiteness = backend == "cholmod"
        self.permutation = permutation
        self.drop_held = drop_held
        self._layout: _Layout | None = None
        self._slots: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._base: np.ndarray | None = None  # lower-triangle values of ``_assembled``
        self._assembled = None
        self._matrix = None
        self._kept: np.ndarray | None = None  # the value positions ``_matrix`` was made of
        self._symbolic = None
        self._factor = None
        self.n_factorizations = 0
        self.shift_hint = 0.0  # last relative shift a caller found to work

    def forget(self) -> None:
        """Drop the numeric state (the factorisation, the values last assembled, the shift
        hint) and keep the pattern, its slots and the symbolic analysis: the instance then
        factorises and solves as a fresh one would, without redoing the analysis."""
        self._factor = None
        self._assembled = None
        self._base = None
        self.shift_hint = 0.0

    # -- block Hessians ------------------------------------------------------------------
    def factor_shifted(self, h, relative_shift: float, fixed: np.ndarray | None = None) -> float:
        """Factorise ``H + mu I`` with ``mu = relative_shift * mean|diag H|``; returns mu.

        ``h`` is a :class:`~inflatables.core.energy.BlockHessian` or a sum of them of a
        symmetric matrix; only the lower triangle is used. ``fixed`` (3N,) marks DOFs held
        in place: their rows and columns are replaced by those of the identity (times the
        diagonal scale), so a solve returns zero there for a zero right-hand side.

        The values are written straight into the lower triangle through slots computed
        once per pattern (and kept for parts with a fixed pattern); the assembled values
        of the last ``h`` are kept, so a retry of the same ``h`` with another shift
        touches only the diagonal.
        """
        if self.backend != "cholmod":
            a = h.tocsr()
            mu = relative_shift * (float(np.mean(np.abs(a.diagonal()))) or 1.0)
            if fixed is not None:
                keep = sp.diags_array((~fixed).astype(float))
                a = keep @ a @ keep + sp.diags_array(fixed.astype(float) * a.diagonal().mean())
            self.factor(a + sp.diags_array(np.full(a.shape[0], mu)))
            return mu
        if h is not self._assembled or self._base is None:
            self._base = self._assemble(h)
            self._assembled = h
        lay = self._layout
        assert lay is not None
        vals = self._base.copy()
        scale = float(np.mean(np.abs(vals[lay.diagonal]))) or 1.0
        mu = relative_shift * scale
        vals[lay.diagonal] += mu
        keep = None
        if fixed is not None and self.drop_held:
            keep, diag = lay.held(fixed, drop=True)
            vals = vals[keep]
            vals[diag] = scale
        elif fixed is not None:
            zero, diag = lay.held(fixed, drop=False)
            vals[zero] = 0.0
            vals[diag] = scale
        self._numeric(vals, keep)
        return mu

    def _assemble(self, h) -> np.ndarray:
        """The lower-triangle values of ``h`` in the layout (rebuilt if ``h`` leaves it)."""
        parts = h.parts
        indices = [self._index(p) for p in parts]
        if any(i is None for i in indices):
            keys = np.concatenate([p.rows.astype(np.int64) * p.n_nodes + p.cols for p in parts])
            self._layout = _Layout(parts[0].n_nodes, np.unique(keys))
            self._slots.clear()
            self._matrix, self._symbolic = None, None
            indices = [self._index(p) for p in parts]
        lay = self._layout
        assert lay is not None
        vals = np.zeros(len(lay.rows))
        for part, index in zip(parts, indices, strict=True):
            assert index is not None
            _scatter(vals, index, np.ascontiguousarray(part.blocks, dtype=float).reshape(-1))
        return vals

    def _index(self, part) -> np.ndarray | None:
        """The value positions of ``part``'s entries (kept for a fixed-pattern part)."""
        if self._layout is None:
            return None
        if part.fixed_pattern:
            kept = self._slots.get(id(part.rows))
            if kept is not None and kept[0] is part.rows and kept[1] is part.cols:
                return kept[2]
        index = self._layout.index(part)
        if index is not None and part.fixed_pattern:
            if len(self._slots) >= 16:  # a term that makes new arrays each call: no leak
                self._slots.clear()
            self._slots[id(part.rows)] = (part.rows, part.cols, index)
        return index

    def _numeric(self, vals: np.ndarray, keep: np.ndarray | None) -> None:
        """Factorise the layout's values ``vals`` (those at the positions ``keep`` only,
        when given: a held DOF's row and column leave the pattern, so the analysis and
        the factor skip them)."""
        self.n_factorizations += 1
        layout = self._layout
        assert layout is not None
        if self._matrix is None or keep is not self._kept:
            size = 3 * layout.n_nodes
            rows, cols = (layout.rows, layout.cols) if keep is None else (
                layout.rows[keep], layout.cols[keep])  # fmt: skip
            self._kept = keep
            self._matrix = cvxopt.spmatrix(
                cvxopt.matrix(vals),
                cvxopt.matrix(rows.astype(np.int64)),
                cvxopt.matrix(cols.astype(np.int64)),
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
        self._layout = self._matrix = self._base = None  # the block pattern no longer matches
        self._slots.clear()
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
