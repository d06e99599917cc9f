"""The inflation load: cavity volume V(x) and the pressure energy -p V(x).

With the cavity triangles oriented out of the cavity (see :mod:`inflatables.core.mesh`),

    V(x) = (1/6) sum_f x_a . (x_b x x_c),

exact for the polyhedral cavity. Its gradient on node a is (1/6) sum_f x_b x x_c; for a
closed surface this equals the paper's Eq. 6, p A_f split evenly on the three nodes of
each triangle (docs/errata.md, 7), so the load is conservative and the whole problem is
a minimisation of U_elastic + U_contact - p V. The pressure p is in MPa, V in mm^3 and
the energy in N*mm. The load follows the deforming surface (a follower load) because it
is the derivative of V at the current positions.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numba
import numpy as np

from ..core.elements import triangle_rule, triangle_shape
from ..core.hessian import BlockHessian, mirrored_hessian, mirrored_pattern, scatter_nodes
from ..core.mesh import Mesh


def _skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices [v]_x, shape (P, 3, 3), so that [v]_x w = v x w."""
    s = np.zeros(v.shape[:-1] + (3, 3))
    s[..., 0, 1], s[..., 0, 2] = -v[..., 2], v[..., 1]
    s[..., 1, 0], s[..., 1, 2] = v[..., 2], -v[..., 0]
    s[..., 2, 0], s[..., 2, 1] = -v[..., 1], v[..., 0]
    return s


@numba.njit(cache=True)
def _cross(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """out = a x b."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@numba.njit(cache=True)
def _linear_volume_gradient(faces, x):
    """x_b x x_c (F, 3) of each face (a, b, c), and dV/dx (N, 3): (1/6) x_b x x_c on node
    a, cyclically. The sums run in the order of NumPy's ``np.cross`` and ``bincount``
    over the faces' a, then b, then c nodes, so the gradient is the same to the bit as
    a vectorised one: between rough plates the spring network's path, and the local
    minimum it ends in, can turn on the last bit (docs/model.md)."""
    n_f = faces.shape[0]
    bc = np.empty((n_f, 3))
    grad = np.zeros((x.shape[0], 3))
    v = np.empty(3)
    for corner in range(3):
        for f in range(n_f):
            a, b, c = faces[f, corner], faces[f, (corner + 1) % 3], faces[f, (corner + 2) % 3]
            _cross(x[b], x[c], v)
            if corner == 0:
                for i in range(3):  # by element: a row assignment costs Numba 2.4 s to compile
                    bc[f, i] = v[i]
            for i in range(3):
                grad[a, i] += v[i] / 6.0
    return bc, grad


@dataclass(frozen=True, eq=False)
class CavityVolume:
    """V(x) of a closed, oriented triangle surface ``faces`` (F, 3) on N nodes (mm^3)."""

    n_nodes: int
    faces: np.ndarray

    def value(self, x: np.ndarray) -> float:
        a, b, c = (x[self.faces[:, i]] for i in range(3))
        return float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0)

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        bc, grad = _linear_volume_gradient(self.faces, np.ascontiguousarray(x, dtype=float))
        vol = float(np.einsum("ij,ij->", x[self.faces[:, 0]], bc) / 6.0)
        return vol, grad

    def hessian(self, x: np.ndarray, definite: bool = False) -> BlockHessian:
        """Blocks d2V/dx_a dx_b = -[x_c]_x / 6 for each cyclic (a, b, c); no diagonal.

        V has no positive semi-definite part to keep, so ``definite`` is ignored.
        """
        pos = x[self.faces]  # (F, 3, 3)
        r, c = self._pairs
        opposite = np.concatenate([pos[:, 2], pos[:, 0], pos[:, 1]])
        return mirrored_hessian(self.n_nodes, r, c, -_skew(opposite) / 6.0, self._pattern)

    @cached_property
    def _pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """The cyclic node pairs (a, b) of each face."""
        f = self.faces
        return (np.concatenate([f[:, 0], f[:, 1], f[:, 2]]),
                np.concatenate([f[:, 1], f[:, 2], f[:, 0]]))  # fmt: skip

    @cached_property
    def _pattern(self) -> tuple[np.ndarray, np.ndarray]:
        return mirrored_pattern(*self._pairs)

    def area_vectors(self, x: np.ndarray) -> np.ndarray:
        """Oriented area vectors A_f (F, 3), mm^2, pointing out of the cavity."""
        a, b, c = (x[self.faces[:, i]] for i in range(3))
        return 0.5 * np.cross(b - a, c - a)

    def paper_forces(self, x: np.ndarray, pressure: float) -> np.ndarray:
        """The paper's Eq. 6 load: p A_f split evenly on each triangle's nodes (N, 3), N."""
        share = pressure * self.area_vectors(x) / 3.0
        return scatter_nodes(self.n_nodes, self.faces.T.ravel(), np.tile(share, (3, 1)))


@numba.njit(cache=True)
def _face_fields(m: np.ndarray, faces: np.ndarray, x: np.ndarray, f: int, u: np.ndarray) -> None:
    """u[k, q] = sum_a m[k, q, a] x[faces[f, a]]: the position (k = 0) and its two
    tangents (k = 1, 2) at each quadrature point q of face f."""
    for k in range(3):
        for q in range(m.shape[1]):
            for i in range(3):
                s = 0.0
                for a in range(m.shape[2]):
                    s += m[k, q, a] * x[faces[f, a], i]
                u[k, q, i] = s


@numba.njit(cache=True)
def _quadratic_volume(m, w, faces, x, grad):
    """V = sum_f sum_q w_q x . (x_xi x x_eta); with ``grad`` (N, 3) given, dV/dx is added
    to it: node a of face f gets w_q (M0a x_xi x x_eta + M1a x_eta x x + M2a x x x_xi)."""
    n_q, n_a = m.shape[1], m.shape[2]
    u = np.empty((3, n_q, 3))
    c12, c20, c01 = np.empty(3), np.empty(3), np.empty(3)
    vol = 0.0
    for f in range(faces.shape[0]):
        _face_fields(m, faces, x, f, u)
        for q in range(n_q):
            _cross(u[1, q], u[2, q], c12)
            vol += w[q] * (u[0, q, 0] * c12[0] + u[0, q, 1] * c12[1] + u[0, q, 2] * c12[2])
            if grad is not None:
                _cross(u[2, q], u[0, q], c20)
                _cross(u[0, q], u[1, q], c01)
                for a in range(n_a):
                    node = faces[f, a]
                    for i in range(3):
                        grad[node, i] += w[q] * (
                            m[0, q, a] * c12[i] + m[1, q, a] * c20[i] + m[2, q, a] * c01[i]
                        )
    return vol


@numba.njit(cache=True)
def _shape_pairs(m, w):
    """P[k, q, a, b] (3, Q, n, n) = w_q (Mi_a Mj_b - Mj_a Mi_b) for (i, j) = (0, 1), (0, 2),
    (1, 2): the face-independent factors of the curved cavity volume's Hessian."""
    n_q, n_a = m.shape[1], m.shape[2]
    out = np.empty((3, n_q, n_a, n_a))
    for k, (i, j) in enumerate(((0, 1), (0, 2), (1, 2))):
        for q in range(n_q):
            for a in range(n_a):
                for b in range(n_a):
                    out[k, q, a, b] = w[q] * (m[i, q, a] * m[j, q, b] - m[j, q, a] * m[i, q, b])
    return out


@numba.njit(cache=True)
def _quadratic_volume_hessian(m, pairs, faces, x):
    """The (F, n, n, 3, 3) node blocks of d2V/dx2 (:meth:`QuadraticCavityVolume.hessian`):
    each block is the cross-product matrix [c] of c = sum_q (-P01 x_eta + P02 x_xi - P12 x),
    ``pairs`` the P of :func:`_shape_pairs`."""
    n_f, n_q, n_a = faces.shape[0], m.shape[1], m.shape[2]
    u = np.empty((3, n_q, 3))
    out = np.zeros((n_f, n_a, n_a, 3, 3))
    c = np.empty(3)
    for f in range(n_f):
        _face_fields(m, faces, x, f, u)
        for a in range(n_a):
            for b in range(n_a):
                c[:] = 0.0
                for q in range(n_q):
                    p01, p02, p12 = pairs[0, q, a, b], pairs[1, q, a, b], pairs[2, q, a, b]
                    for i in range(3):
                        c[i] += -p01 * u[2, q, i] + p02 * u[1, q, i] - p12 * u[0, q, i]
                blk = out[f, a, b]
                blk[0, 1], blk[0, 2] = -c[2], c[1]
                blk[1, 0], blk[1, 2] = c[2], -c[0]
                blk[2, 0], blk[2, 1] = -c[1], c[0]
    return out


@dataclass(frozen=True, eq=False)
class QuadraticCavityVolume:
    """V(x) of an oriented surface of 6-node (curved) triangles (F, 6), in mm^3.

    V = (1/3) int x . n dA = (1/3) sum_f sum_q w_q [x, x_xi, x_eta] with the 6-point
    degree-4 rule, exact for quadratic faces (the integrand has degree 4). Open surfaces
    whose missing parts lie on planes through the origin (the cuts of a symmetric
    model) are allowed: x . n = 0 there.
    """

    n_nodes: int
    faces: np.ndarray
    _m: np.ndarray = field(init=False, repr=False)  # (3, Q, 6) N, dN/dxi, dN/deta
    _w: np.ndarray = field(init=False, repr=False)  # (Q,) weights / 3
    _products: np.ndarray = field(init=False, repr=False)  # (3, Q, 6, 6) :func:`_shape_pairs`

    def __post_init__(self) -> None:
        pts, w = triangle_rule(4)
        n, dn = triangle_shape(pts, 6)
        object.__setattr__(self, "_m", np.stack([n, dn[..., 0], dn[..., 1]]))  # (3, Q, 6)
        object.__setattr__(self, "_w", w / 3.0)
        object.__setattr__(self, "_products", _shape_pairs(self._m, self._w))

    def value(self, x: np.ndarray) -> float:
        return float(_quadratic_volume(self._m, self._w, self.faces, x, None))

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        grad = np.zeros((self.n_nodes, 3))
        vol = _quadratic_volume(self._m, self._w, self.faces, x, grad)
        return float(vol), grad

    def hessian(self, x: np.ndarray, definite: bool = False) -> BlockHessian:
        """Blocks (a, b) = sum_q w [ (M0a M1b - M1a M0b)(-[x_eta]) + (M0a M2b - M2a M0b)[x_xi]
        + (M1a M2b - M2a M1b)(-[x]) ], [v] the cross-product matrix."""
        blocks = _quadratic_volume_hessian(self._m, self._products, self.faces, x)
        rows, cols = self._pattern
        return BlockHessian(self.n_nodes, rows, cols, blocks.reshape(-1, 3, 3),
                            fixed_pattern=True)  # fmt: skip

    @cached_property
    def _pattern(self) -> tuple[np.ndarray, np.ndarray]:
        f = self.faces
        return np.repeat(f, 6, axis=1).ravel(), np.tile(f, (1, 6)).ravel()


@dataclass(frozen=True, eq=False)
class PressureLoad:
    """Energy -p V(x) of a gas at fixed pressure ``pressure`` (MPa) in the cavity."""

    volume: CavityVolume | QuadraticCavityVolume
    pressure: float

    def value(self, x: np.ndarray) -> float:
        return -self.pressure * self.volume.value(x)

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        v, g = self.volume.value_and_gradient(x)
        return -self.pressure * v, -self.pressure * g

    def hessian(self, x: np.ndarray, definite: bool = False) -> BlockHessian:
        """Exact in both modes: the follower load's curvature is what destabilises a
        balloon, so it is kept even in the preconditioner."""
        return self.volume.hessian(x).scaled(-self.pressure)


def cavity_volume(mesh: Mesh) -> CavityVolume | QuadraticCavityVolume:
    """The cavity volume functional of a mesh's tagged cavity surface (3- or 6-node faces).

    For a reduced (symmetric) mesh this is the volume of the part of the cavity it holds.
    """
    faces = np.ascontiguousarray(mesh.cavity_faces)
    if faces.shape[1] == 6:
        return QuadraticCavityVolume(n_nodes=mesh.n_nodes, faces=faces)
    return CavityVolume(n_nodes=mesh.n_nodes, faces=faces)
