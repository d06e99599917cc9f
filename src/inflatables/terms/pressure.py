"""The inflation load: cavity volume V(x) and the pressure energy -p V(x).

With the cavity triangles oriented out of the cavity (see :mod:`inflatables.mesh`),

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

import numpy as np

from ..elements import triangle_rule, triangle_shape
from ..energy import BlockHessian, mirrored_hessian, mirrored_pattern, scatter_nodes
from ..mesh import Mesh


def _skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices [v]_x, shape (P, 3, 3), so that [v]_x w = v x w."""
    s = np.zeros(v.shape[:-1] + (3, 3))
    s[..., 0, 1], s[..., 0, 2] = -v[..., 2], v[..., 1]
    s[..., 1, 0], s[..., 1, 2] = v[..., 2], -v[..., 0]
    s[..., 2, 0], s[..., 2, 1] = -v[..., 1], v[..., 0]
    return s


@dataclass(frozen=True, eq=False)
class CavityVolume:
    """V(x) of a closed, oriented triangle surface ``faces`` (F, 3) on N nodes (mm^3)."""

    n_nodes: int
    faces: np.ndarray

    def value(self, x: np.ndarray) -> float:
        a, b, c = (x[self.faces[:, i]] for i in range(3))
        return float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0)

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        a, b, c = (x[self.faces[:, i]] for i in range(3))
        bc, ca, ab = np.cross(b, c), np.cross(c, a), np.cross(a, b)
        vol = float(np.einsum("ij,ij->", a, bc) / 6.0)
        idx = self.faces.T.ravel()
        grad = scatter_nodes(self.n_nodes, idx, np.concatenate([bc, ca, ab]) / 6.0)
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

    def __post_init__(self) -> None:
        pts, w = triangle_rule(4)
        n, dn = triangle_shape(pts, 6)
        object.__setattr__(self, "_m", np.stack([n, dn[..., 0], dn[..., 1]]))  # (3, Q, 6)
        object.__setattr__(self, "_w", w / 3.0)

    def _fields(self, x):
        u = np.einsum("kqa,fai->kfqi", self._m, x[self.faces])  # u0 = x, u1 = x_xi, u2 = x_eta
        return u[0], u[1], u[2]

    def value(self, x: np.ndarray) -> float:
        u0, u1, u2 = self._fields(x)
        return float(np.einsum("q,fqi,fqi->", self._w, u0, np.cross(u1, u2)))

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        u0, u1, u2 = self._fields(x)
        c12, c20, c01 = np.cross(u1, u2), np.cross(u2, u0), np.cross(u0, u1)
        vol = float(np.einsum("q,fqi,fqi->", self._w, u0, c12))
        m0, m1, m2 = self._m
        g = np.einsum("q,qa,fqi->fai", self._w, m0, c12)
        g += np.einsum("q,qa,fqi->fai", self._w, m1, c20)
        g += np.einsum("q,qa,fqi->fai", self._w, m2, c01)
        return vol, scatter_nodes(self.n_nodes, self.faces.ravel(), g.reshape(-1, 3))

    def hessian(self, x: np.ndarray, definite: bool = False) -> BlockHessian:
        """Blocks (a, b) = sum_q w [ (M0a M1b - M1a M0b)(-[x_eta]) + (M0a M2b - M2a M0b)[x_xi]
        + (M1a M2b - M2a M1b)(-[x]) ], [v] the cross-product matrix."""
        u0, u1, u2 = self._fields(x)
        m0, m1, m2 = self._m

        def pair(p, q):
            return np.einsum("q,qa,qb->qab", self._w, p, q) - np.einsum(
                "q,qa,qb->qab", self._w, q, p
            )

        blocks = (
            np.einsum("qab,fqij->fabij", pair(m0, m1), -_skew(u2))
            + np.einsum("qab,fqij->fabij", pair(m0, m2), _skew(u1))
            + np.einsum("qab,fqij->fabij", pair(m1, m2), -_skew(u0))
        )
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
