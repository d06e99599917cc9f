"""Rigid frictionless plates at any normals around a particle (a particle confined in a
packing: three plates at 120 degrees, four at 90 degrees).

Plate i is the plane n_i . x = c_i with outward unit normal n_i; the particle is
inside where n_i . x <= c_i. As for the two flat plates
(:mod:`inflatables.terms.flat_plates`), contact is a penalty at the quadrature points
of the outer surface: a point past a plate by d = n_i . p - c_i > 0 stores
(k_n / 2) d^2 per unit area. The energy is convex and smooth (C1, piecewise C2). Lengths
mm, pressures MPa, energies N*mm, forces N.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..core.hessian import BlockHessian
from ..core.mesh import Mesh
from .flat_plates import face_blocks, face_gradient, face_points, surface_quadrature


@dataclass(frozen=True, eq=False)
class ConfiningPlates:
    """Plates at ``normals`` (P, 3) unit, placed at ``offsets`` (P,) mm (see the module
    docstring), acting on the outer faces of a mesh."""

    n_nodes: int
    faces: np.ndarray  # (F, n) outer faces
    shape: np.ndarray  # (Q, n)
    weights: np.ndarray  # (F, Q) reference areas, mm^2
    normal_stiffness: float  # k_n, MPa/mm
    normals: np.ndarray  # (P, 3)
    offsets: np.ndarray  # (P,)

    smooth = True
    lag_follows = False
    lagged = False

    def moved(self, offsets) -> ConfiningPlates:
        offsets = np.asarray(offsets, dtype=float)
        if offsets.shape != self.offsets.shape:
            raise ValueError(f"offsets: one per plate ({len(self.offsets)})")
        return replace(self, offsets=offsets)

    def points(self, x: np.ndarray) -> np.ndarray:
        return face_points(self.shape, self.faces, np.ascontiguousarray(x, dtype=float))

    def _depths(self, x: np.ndarray) -> np.ndarray:
        """d (F, Q, P) >= 0: how far each contact point is past each plate (mm)."""
        return np.maximum(self.points(x) @ self.normals.T - self.offsets, 0.0)

    def value(self, x: np.ndarray) -> float:
        d = self._depths(x)
        return float(0.5 * self.normal_stiffness * np.sum(self.weights[..., None] * d * d))

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        d = self._depths(x)
        wd = self.weights[..., None] * d
        energy = 0.5 * self.normal_stiffness * float(np.sum(wd * d))
        gq = self.normal_stiffness * (wd @ self.normals)  # (F, Q, 3)
        return energy, face_gradient(self.shape, self.faces, np.ascontiguousarray(gq),
                                      self.n_nodes)  # fmt: skip

    def hessian(self, x: np.ndarray, definite: bool = False) -> BlockHessian:
        """Exact Hessian (PSD): k_n w n n^T at each point past a plate."""
        active = (self._depths(x) > 0) * (self.normal_stiffness * self.weights[..., None])
        nn = np.einsum("pi,pj->pij", self.normals, self.normals)
        hq = np.einsum("fqp,pij->fqij", active, nn)
        touched = np.flatnonzero(np.any(active.reshape(len(self.faces), -1) > 0, axis=1))
        f = self.faces[touched]
        blocks = face_blocks(self.shape, touched, np.ascontiguousarray(hq))
        n = f.shape[1]
        rows = np.repeat(f, n, axis=1).ravel()
        cols = np.tile(f, (1, n)).ravel()
        return BlockHessian(self.n_nodes, rows, cols, blocks.reshape(-1, 3, 3))

    def plate_forces(self, x: np.ndarray) -> np.ndarray:
        """The normal force (N) on each plate, pushing it outwards."""
        d = self._depths(x)
        return self.normal_stiffness * np.einsum("fq,fqp->p", self.weights, d)

    def touching(self, x: np.ndarray) -> np.ndarray:
        """Each plate's offset (mm) at first contact with the surface at ``x``."""
        nodes = x[np.unique(self.faces)] @ self.normals.T
        pts = self.points(x) @ self.normals.T
        return np.maximum(nodes.max(axis=0), pts.reshape(-1, len(self.normals)).max(axis=0))


def confining_plates(mesh: Mesh, normal_stiffness: float, normals) -> ConfiningPlates:
    """Plates at ``normals`` acting on the outer surface of a whole ``mesh``, out of reach."""
    if not (np.isfinite(normal_stiffness) and normal_stiffness > 0):
        raise ValueError(f"normal_stiffness = {normal_stiffness!r} MPa/mm: must be > 0")
    normals = np.asarray(normals, dtype=float)
    if normals.ndim != 2 or normals.shape[1] != 3:
        raise ValueError("normals: (P, 3)")
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    faces, n, area = surface_quadrature(mesh)
    return ConfiningPlates(mesh.n_nodes, faces, n, area, float(normal_stiffness), normals,
                           np.full(len(normals), np.inf))  # fmt: skip
