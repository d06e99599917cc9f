"""Rough rigid plates (paper Eq. 5): square lattices of fixed spheres normal to x.

Each plate is a square lattice of spheres of diameter d_s with spacing d_s in a plane
x = const (the plates move along x, perpendicular to the cylinder axis z). Every mesh
node carries a sphere of the same diameter. A node and a plate sphere at distance r
interact only while they overlap (docs/errata.md, 2: the Heaviside factor is
Theta(1 - r/d_s), purely repulsive):

    U = (u_p / 2) (r / d_s - 1)^2   for r < d_s,   0 otherwise.

Neighbour search is a cell list on the lattice itself: a node can only overlap the
four lattice sites of the cell its (y, z) falls in, and only nodes within d_s of a
plate in x are examined, so the cost is linear in the number of nodes near a plate.

On a model cut by the symmetry planes (an eighth, x, y, z >= 0) only the right plate is
simulated (``mirrored``) and each node's pair energies are weighted by its share of the
whole particle (``node_weights``: 1/2 on one plane, 1/4 on two), so the eighth's energy
is an eighth of the whole particle's and its plate force a quarter of the whole plate's.
The lattice is symmetric about y = 0 and z = 0 (offset 0 or half a spacing). Positions
in mm, energies in N*mm, forces in N.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..core.hessian import BlockHessian, scatter_nodes

RIGHT, LEFT = 0, 1


@dataclass(frozen=True, eq=False)
class RoughPlates:
    """Two parallel rough plates at x = ``left`` and x = ``right`` (sphere centres, mm).

    Attributes
    ----------
    n_nodes : number of mesh nodes.
    diameter : sphere diameter d_s (mm), also the lattice spacing.
    u_p : contact energy scale (N*mm).
    left, right : x of the plates' sphere centres (mm), ``left < right``.
    offset : (y, z) of one lattice site (mm); the lattice is symmetric about y = 0 and
        z = 0 when the offset is 0 or half a spacing.
    half_extent : (Y, Z) half sizes of the plates (mm): sites with |y| > Y or |z| > Z
        do not exist.
    mirrored : the left plate is the mirror image of the right in x = 0 (not simulated).
    node_weights : (N,) share of each node in the whole particle, or None (all 1).
    """

    n_nodes: int
    diameter: float
    u_p: float
    left: float
    right: float
    offset: tuple[float, float] = (0.0, 0.0)
    half_extent: tuple[float, float] = (np.inf, np.inf)
    mirrored: bool = False
    node_weights: np.ndarray | None = None

    #: No lagged state: the sphere lattice holds the particle by its corrugation alone.
    lagged = False
    #: The corrugated lattice is not smooth: a predictor can pick a neighbouring minimum.
    smooth = False
    #: No lag to follow.
    lag_follows = False

    def lag_coupling(self, x: np.ndarray) -> None:
        """Nothing: the lattice has no lagged state."""
        return None

    def moved(self, left: float | None, right: float) -> RoughPlates:
        """The same plates at new x positions (``left`` ignored when mirrored)."""
        left = self.left if self.mirrored or left is None else float(left)
        return replace(self, left=left, right=float(right))

    # Rough plates have no history: the step life cycle of frictional plates is trivial.
    def with_anchors(self, x: np.ndarray) -> RoughPlates:
        return self

    def relagged(self, x: np.ndarray, weight: float = 1.0) -> RoughPlates:
        return self

    def lag_change(self, x: np.ndarray) -> float:
        return 0.0

    def committed(self, x: np.ndarray) -> RoughPlates:
        return self

    @property
    def n_spheres_per_plate(self) -> int:
        """M, the number of spheres in one plate (finite only for a finite extent)."""
        ny = 2 * int(np.floor(self.half_extent[0] / self.diameter)) + 1
        nz = 2 * int(np.floor(self.half_extent[1] / self.diameter)) + 1
        return ny * nz

    def _cell_sites(self, y: np.ndarray, z: np.ndarray):
        """The four lattice sites (y, z) around each point, as arrays (P, 4)."""
        d = self.diameter
        jy = np.floor((y - self.offset[0]) / d)[:, None] + np.array([0, 1, 0, 1])
        jz = np.floor((z - self.offset[1]) / d)[:, None] + np.array([0, 0, 1, 1])
        cy, cz = self.offset[0] + jy * d, self.offset[1] + jz * d
        exists = (np.abs(cy) <= self.half_extent[0] + 1e-12) & (
            np.abs(cz) <= self.half_extent[1] + 1e-12
        )
        return cy, cz, exists

    def pairs(self, x: np.ndarray):
        """Overlapping (node, plate sphere) pairs.

        Returns node indices (P,), plate ids (P,) (0 right, 1 left), separation vectors
        x_node - x_sphere (P, 3) and distances (P,).
        """
        d = self.diameter
        out_nodes, out_plate, out_sep = [], [], []
        for plate, xp in ((RIGHT, self.right), (LEFT, self.left)):
            near = np.flatnonzero(np.abs(x[:, 0] - xp) < d)
            if near.size == 0:
                continue
            p = x[near]
            cy, cz, exists = self._cell_sites(p[:, 1], p[:, 2])
            sep = np.empty(cy.shape + (3,))
            sep[..., 0] = (p[:, 0] - xp)[:, None]
            sep[..., 1] = p[:, 1:2] - cy
            sep[..., 2] = p[:, 2:3] - cz
            hit = exists & (np.einsum("pkc,pkc->pk", sep, sep) < d * d)
            rows, _ = np.nonzero(hit)
            out_nodes.append(near[rows])
            out_plate.append(np.full(rows.size, plate))
            out_sep.append(sep[hit])
        if not out_nodes:
            empty = np.empty(0, dtype=np.int64)
            return empty, empty, np.empty((0, 3)), np.empty(0)
        sep = np.concatenate(out_sep)
        return (
            np.concatenate(out_nodes),
            np.concatenate(out_plate),
            sep,
            np.linalg.norm(sep, axis=1),
        )

    def _pair_energy(self, nodes: np.ndarray, r: np.ndarray) -> float:
        u = (r / self.diameter - 1.0) ** 2
        if self.node_weights is not None:
            u = self.node_weights[nodes] * u
        return float(0.5 * self.u_p * np.sum(u))

    def value(self, x: np.ndarray) -> float:
        nodes, _, _, r = self.pairs(x)
        return self._pair_energy(nodes, r)

    def _pair_gradients(self, x):
        nodes, plate, sep, r = self.pairs(x)
        d = self.diameter
        du = self.u_p * (r / d - 1.0) / d  # dU/dr < 0
        if self.node_weights is not None:
            du = self.node_weights[nodes] * du
        grad = (du / r)[:, None] * sep
        return nodes, plate, sep, r, du, grad

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        nodes, _, _, r, _, grad = self._pair_gradients(x)
        return self._pair_energy(nodes, r), scatter_nodes(self.n_nodes, nodes, grad)

    def hessian(self, x: np.ndarray, definite: bool = False) -> BlockHessian:
        """Exact contact Hessian; ``definite=True`` drops the negative lateral term."""
        nodes, _, sep, r, du, _ = self._pair_gradients(x)
        n = sep / r[:, None]
        nn = n[:, :, None] * n[:, None, :]
        d2u = self.u_p / self.diameter**2
        if self.node_weights is not None:
            d2u = self.node_weights[nodes] * d2u
        lateral = np.maximum(du / r, 0.0) if definite else du / r
        k = (d2u - lateral)[:, None, None] * nn + lateral[:, None, None] * np.eye(3)
        return BlockHessian(self.n_nodes, nodes, nodes, k)

    def plate_forces(self, x: np.ndarray) -> tuple[float, float]:
        """Normal force (N, >= 0) the particle exerts on the right and on the left plate
        (the mirror for a cut model).

        The force on a plate sphere is -dU/dx_sphere = +dU/dx_node for each pair; the
        right plate is pushed towards +x, the left towards -x.
        """
        _, plate, _, _, _, grad = self._pair_gradients(x)
        right = float(grad[plate == RIGHT, 0].sum())
        left = right if self.mirrored else float(-grad[plate == LEFT, 0].sum())
        return right, left

    def n_contacts(self, x: np.ndarray) -> int:
        return int(self.pairs(x)[0].size)

    def summary(self) -> dict:
        return {"sphere_diameter_mm": self.diameter, "u_p_Nmm": self.u_p}

    def summary_line(self) -> str:
        return f"rough plates (spheres d_s = {self.diameter:.4g} mm, u_p = {self.u_p:.4g} N mm)"

    def touching(self, x: np.ndarray) -> tuple[float | None, float]:
        """Plate positions (left, right) at which each plate first touches a node sphere
        (left None when mirrored).

        A plate approaching from +x first touches the node maximising
        x_n + sqrt(d_s^2 - rho^2), rho being the in-plane distance to a lattice site.
        """
        d = self.diameter
        cy, cz, exists = self._cell_sites(x[:, 1], x[:, 2])
        rho2 = (x[:, 1:2] - cy) ** 2 + (x[:, 2:3] - cz) ** 2
        reach = np.where(exists & (rho2 < d * d), np.sqrt(np.maximum(d * d - rho2, 0)), -np.inf)
        reach = reach.max(axis=1)
        ok = np.isfinite(reach)
        if not np.any(ok):
            raise ValueError("no node lies within the plates' extent")
        right = float(np.max(x[ok, 0] + reach[ok]))
        left = None if self.mirrored else float(np.min(x[ok, 0] - reach[ok]))
        return left, right


def rough_plates(
    n_nodes: int,
    diameter: float,
    u_p: float,
    half_extent: tuple[float, float],
    offset: tuple[float, float] = (0.0, 0.0),
    left: float = -np.inf,
    right: float = np.inf,
    mirrored: bool = False,
    node_weights: np.ndarray | None = None,
) -> RoughPlates:
    """Rough plates, initially out of reach (at -inf and +inf)."""
    if not (np.isfinite(diameter) and diameter > 0):
        raise ValueError(f"sphere diameter d_s = {diameter!r} mm: must be > 0 mm")
    if not (np.isfinite(u_p) and u_p > 0):
        raise ValueError(f"u_p = {u_p!r} N*mm: must be > 0")
    if node_weights is not None and np.shape(node_weights) != (n_nodes,):
        raise ValueError(f"node_weights: need one weight per node ({n_nodes},)")
    return RoughPlates(
        n_nodes, float(diameter), float(u_p), left, right,
        (float(offset[0]), float(offset[1])), (float(half_extent[0]), float(half_extent[1])),
        bool(mirrored), None if node_weights is None else np.asarray(node_weights, dtype=float),
    )  # fmt: skip
