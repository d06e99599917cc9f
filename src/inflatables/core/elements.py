"""Lagrange tetrahedra and triangles: shape functions, quadrature rules, reference maps.

Node orderings are gmsh's: a 10-node tetrahedron lists its corners 0-3, then the
mid-edge nodes of edges (0,1), (1,2), (0,2), (0,3), (2,3), (1,3); a 6-node triangle its
corners 0-2, then edges (0,1), (1,2), (2,0). Reference cells: the unit tetrahedron
(volume 1/6) and the unit triangle (area 1/2); weights below include those measures.
"""

from __future__ import annotations

import numpy as np

TET10_EDGES = np.array([(0, 1), (1, 2), (0, 2), (0, 3), (2, 3), (1, 3)])
TRI6_EDGES = np.array([(0, 1), (1, 2), (2, 0)])


def tet_rule(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Quadrature on the unit tetrahedron: points (Q, 3), weights (Q,) summing to 1/6."""
    if degree <= 1:
        return np.array([[0.25, 0.25, 0.25]]), np.array([1.0 / 6.0])
    if degree == 2:
        a, b = 0.5854101966249685, 0.1381966011250105
        pts = np.array([[b, b, b], [a, b, b], [b, a, b], [b, b, a]])
        return pts, np.full(4, 1.0 / 24.0)
    raise ValueError(f"tetrahedron quadrature of degree {degree} is not available (1 or 2)")


def triangle_rule(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Quadrature on the unit triangle: points (Q, 2), weights (Q,) summing to 1/2."""
    if degree <= 1:
        return np.array([[1 / 3, 1 / 3]]), np.array([0.5])
    if degree <= 4:  # Dunavant's 6-point rule, exact to degree 4
        rows = []
        for a, w in (
            (0.445948490915965, 0.223381589678011),
            (0.091576213509771, 0.109951743655322),
        ):
            b = 1 - 2 * a
            rows += [(a, a, w), (b, a, w), (a, b, w)]
        arr = np.array(rows)
        return arr[:, :2], 0.5 * arr[:, 2]
    raise ValueError(f"triangle quadrature of degree {degree} is not available (<= 4)")


def tet_shape(points: np.ndarray, nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Shape functions (Q, n) and their reference gradients (Q, n, 3), n = 4 or 10."""
    p = np.atleast_2d(points)
    lam = np.column_stack([1 - p.sum(axis=1), p])  # barycentric (Q, 4)
    dlam = np.array([[-1.0, -1.0, -1.0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])  # (4, 3)
    if nodes == 4:
        return lam, np.broadcast_to(dlam, (len(p), 4, 3)).copy()
    if nodes != 10:
        raise ValueError(f"tetrahedra with {nodes} nodes are not supported (4 or 10)")
    n = np.empty((len(p), 10))
    dn = np.empty((len(p), 10, 3))
    for i in range(4):
        n[:, i] = lam[:, i] * (2 * lam[:, i] - 1)
        dn[:, i] = (4 * lam[:, i] - 1)[:, None] * dlam[i]
    for k, (i, j) in enumerate(TET10_EDGES):
        n[:, 4 + k] = 4 * lam[:, i] * lam[:, j]
        dn[:, 4 + k] = 4 * (lam[:, i, None] * dlam[j] + lam[:, j, None] * dlam[i])
    return n, dn


def triangle_shape(points: np.ndarray, nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Shape functions (Q, n) and reference gradients (Q, n, 2), n = 3 or 6."""
    p = np.atleast_2d(points)
    lam = np.column_stack([1 - p.sum(axis=1), p])
    dlam = np.array([[-1.0, -1.0], [1, 0], [0, 1]])
    if nodes == 3:
        return lam, np.broadcast_to(dlam, (len(p), 3, 2)).copy()
    if nodes != 6:
        raise ValueError(f"triangles with {nodes} nodes are not supported (3 or 6)")
    n = np.empty((len(p), 6))
    dn = np.empty((len(p), 6, 2))
    for i in range(3):
        n[:, i] = lam[:, i] * (2 * lam[:, i] - 1)
        dn[:, i] = (4 * lam[:, i] - 1)[:, None] * dlam[i]
    for k, (i, j) in enumerate(TRI6_EDGES):
        n[:, 3 + k] = 4 * lam[:, i] * lam[:, j]
        dn[:, 3 + k] = 4 * (lam[:, i, None] * dlam[j] + lam[:, j, None] * dlam[i])
    return n, dn


def reference_gradients(nodes: np.ndarray, cells: np.ndarray, degree: int):
    """Physical shape-function gradients and quadrature weights of tetrahedra.

    Returns ``dN`` (M, Q, n, 3) = dN_a/dX at each quadrature point and ``w`` (M, Q), the
    weights times det(dX/dxi) (mm^3). Raises ``ValueError`` for inverted cells.
    """
    pts, wq = tet_rule(degree)
    _, dn_ref = tet_shape(pts, cells.shape[1])  # (Q, n, 3)
    x = nodes[cells]  # (M, n, 3)
    jac = np.einsum("mai,qaj->mqij", x, dn_ref)  # dX_i/dxi_j
    det = np.linalg.det(jac)
    if np.any(det <= 0):
        raise ValueError(f"{int(np.sum(det <= 0))} quadrature points have det(dX/dxi) <= 0")
    inv = np.linalg.inv(jac)  # dxi_j/dX_i
    dn = np.einsum("qaj,mqji->mqai", dn_ref, inv)
    return dn, det * wq
