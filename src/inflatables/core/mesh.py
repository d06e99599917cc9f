"""The tetrahedral mesh of a particle: an immutable dataclass and its derived topology.

Nodes are in mm. Tetrahedra (4 or 10 nodes, gmsh ordering, corners first) are stored
with positive orientation. The tagged surfaces are oriented triangle lists (3 or 6
nodes): ``cavity_faces`` with normals pointing out of the cavity (into the silicone),
``outer_faces`` and ``symmetry_faces`` (the cut planes of a reduced model) with normals
pointing away from the solid. With that convention the cavity volume of straight-sided
faces is ``sum(x_a . (x_b x x_c)) / 6 > 0``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

#: The six edges of a tetrahedron as local node pairs.
TET_EDGES = np.array([(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)])
#: The four faces of a tetrahedron (local nodes) and the node opposite each.
TET_FACES = np.array([(1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2)])
TET_OPPOSITE = np.array([0, 1, 2, 3])
#: Node permutations that reverse a cell's orientation (swap corners 2 and 3 of a tet,
#: 1 and 2 of a triangle, with their mid-edge nodes).
TET_FLIP = {4: np.array([0, 1, 3, 2]), 10: np.array([0, 1, 3, 2, 4, 9, 7, 6, 8, 5])}
TRI_FLIP = {3: np.array([0, 2, 1]), 6: np.array([0, 2, 1, 5, 4, 3])}


def tet_signed_volumes(nodes: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Signed volumes (mm^3) of tetrahedra ``tets`` (M, 4) on ``nodes`` (N, 3)."""
    a, b, c, d = (nodes[tets[:, i]] for i in range(4))
    return np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a)) / 6.0


def _face_keys(faces: np.ndarray, n_nodes: int) -> np.ndarray:
    s = np.sort(faces, axis=1).astype(np.int64)
    return (s[:, 0] * n_nodes + s[:, 1]) * n_nodes + s[:, 2]


def orient_faces(
    nodes: np.ndarray, tets: np.ndarray, faces: np.ndarray, *, into_solid: bool
) -> np.ndarray:
    """Orient boundary triangles by the tetrahedron each belongs to.

    ``into_solid=True`` makes normals point into the solid (the cavity convention),
    ``False`` out of it (the outer-surface convention). Raises ``ValueError`` if a
    triangle is not a face of any tetrahedron.
    """
    n = len(nodes)
    tets = tets[:, :4]
    local = tets[:, TET_FACES]  # (M, 4, 3)
    keys = _face_keys(local.reshape(-1, 3), n)
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    query = _face_keys(faces[:, :3], n)
    pos = np.searchsorted(sorted_keys, query)
    pos = np.minimum(pos, len(sorted_keys) - 1)
    if not np.all(sorted_keys[pos] == query):
        raise ValueError("a surface triangle is not a face of any tetrahedron")
    flat = order[pos]
    opposite = tets[flat // 4, TET_OPPOSITE[flat % 4]]
    a, b, c = (nodes[faces[:, i]] for i in range(3))
    normal = np.cross(b - a, c - a)
    inward = np.einsum("ij,ij->i", normal, nodes[opposite] - a) > 0
    flip = ~inward if into_solid else inward
    out = faces.copy()
    out[flip] = faces[flip][:, TRI_FLIP[faces.shape[1]]]
    return out


def boundary_faces(tets: np.ndarray, n_nodes: int) -> np.ndarray:
    """Triangles that belong to exactly one tetrahedron (unoriented), shape (F, 3)."""
    local = tets[:, :4][:, TET_FACES].reshape(-1, 3)
    keys = _face_keys(local, n_nodes)
    uniq, idx, counts = np.unique(keys, return_index=True, return_counts=True)
    return local[idx[counts == 1]]


@dataclass(frozen=True, eq=False)
class Mesh:
    """A tetrahedral particle mesh (lengths in mm).

    Attributes
    ----------
    nodes : (N, 3) float, node positions.
    tets : (M, 4) or (M, 10) int, positively oriented tetrahedra.
    cavity_faces : (F, 3) or (F, 6) int, cavity surface, normals out of the cavity.
    outer_faces : (G, 3) or (G, 6) int, outer surface, normals outward.
    info : free-form provenance (mesh size, seed, order, symmetry, gmsh version).
    symmetry_faces : faces on the symmetry planes of a reduced model (else empty).
    """

    nodes: np.ndarray
    tets: np.ndarray
    cavity_faces: np.ndarray
    outer_faces: np.ndarray
    info: dict = field(default_factory=dict)
    symmetry_faces: np.ndarray = field(default_factory=lambda: np.empty((0, 3), dtype=np.int64))

    def __post_init__(self) -> None:
        for name in ("nodes", "tets", "cavity_faces", "outer_faces", "symmetry_faces"):
            getattr(self, name).setflags(write=False)

    @property
    def order(self) -> int:
        """Element order: 1 (4-node) or 2 (10-node tetrahedra)."""
        return 2 if self.tets.shape[1] == 10 else 1

    @property
    def symmetry(self) -> str:
        return self.info.get("symmetry", "full")

    @property
    def corners(self) -> np.ndarray:
        """The corner nodes (M, 4) of the tetrahedra."""
        return self.tets[:, :4]

    # -- transforms return new meshes ------------------------------------------------
    def with_nodes(self, nodes: np.ndarray) -> Mesh:
        """Same topology on new node positions (e.g. a deformed state)."""
        return replace(self, nodes=np.array(nodes, dtype=float))

    def scaled(self, factor: float) -> Mesh:
        """The same mesh with every length multiplied by ``factor`` (mesh size included)."""
        info = {**self.info, "scaled_by": factor * self.info.get("scaled_by", 1.0)}
        if "mesh_size_mm" in info:
            info["mesh_size_mm"] = info["mesh_size_mm"] * factor
        return replace(self, nodes=self.nodes * factor, info=info)

    # -- topology ----------------------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    @cached_property
    def _edge_data(self) -> tuple[np.ndarray, np.ndarray]:
        pairs = np.sort(self.corners[:, TET_EDGES].reshape(-1, 2), axis=1).astype(np.int64)
        keys = pairs[:, 0] * self.n_nodes + pairs[:, 1]
        uniq, counts = np.unique(keys, return_counts=True)
        edges = np.stack([uniq // self.n_nodes, uniq % self.n_nodes], axis=1)
        return edges, counts

    @property
    def edges(self) -> np.ndarray:
        """Unique tetrahedron edges (E, 2), i < j."""
        return self._edge_data[0]

    @property
    def edge_tet_counts(self) -> np.ndarray:
        """Number of tetrahedra sharing each unique edge (E,)."""
        return self._edge_data[1]

    @cached_property
    def coupled_pairs(self) -> np.ndarray:
        """Unique node pairs (P, 2), i < j, that share a tetrahedron: the graph of the
        stiffness matrix (the edges for 4-node tetrahedra; with the mid-edge nodes for
        10-node ones), which a fill-reducing ordering must see."""
        if self.order == 1:
            return self.edges
        a, b = np.triu_indices(self.tets.shape[1], k=1)
        pairs = np.sort(np.stack([self.tets[:, a].ravel(), self.tets[:, b].ravel()], axis=1),
                        axis=1).astype(np.int64)  # fmt: skip
        keys = np.unique(pairs[:, 0] * self.n_nodes + pairs[:, 1])
        return np.stack([keys // self.n_nodes, keys % self.n_nodes], axis=1)

    @cached_property
    def tet_volumes(self) -> np.ndarray:
        """Volumes (mm^3) of the cells, curved faces included for 10-node tetrahedra."""
        if self.order == 1:
            return tet_signed_volumes(self.nodes, self.tets)
        from .elements import reference_gradients

        return reference_gradients(self.nodes, self.tets, 2)[1].sum(axis=1)

    @cached_property
    def outer_nodes(self) -> np.ndarray:
        """Indices of nodes on the outer surface."""
        return np.unique(self.outer_faces)

    @cached_property
    def cavity_nodes(self) -> np.ndarray:
        return np.unique(self.cavity_faces)

    def mean_edge_length(self) -> float:
        """Mean rest length <l0> of the unique (corner-to-corner) edges (mm)."""
        d = self.nodes[self.edges[:, 1]] - self.nodes[self.edges[:, 0]]
        return float(np.linalg.norm(d, axis=1).mean())

    def volume(self) -> float:
        """Volume of the solid (mm^3)."""
        return float(self.tet_volumes.sum())

    def counts(self) -> dict[str, int]:
        """Sizes a user reports: nodes, tetrahedra, unique edges, surface triangles."""
        return {
            "nodes": self.n_nodes,
            "tetrahedra": len(self.tets),
            "unique_edges": len(self.edges),
            "cavity_triangles": len(self.cavity_faces),
            "outer_triangles": len(self.outer_faces),
        }

    def check(self) -> None:
        """Raise ``ValueError`` if the mesh is not a valid closed tetrahedral solid."""
        if np.any(tet_signed_volumes(self.nodes, self.corners) <= 0):
            raise ValueError("mesh has inverted or degenerate tetrahedra")
        tagged = np.concatenate(
            [self.cavity_faces[:, :3], self.outer_faces[:, :3], self.symmetry_faces[:, :3]]
        )
        bnd = boundary_faces(self.tets, self.n_nodes)
        if len(bnd) != len(tagged) or not np.array_equal(
            np.sort(_face_keys(bnd, self.n_nodes)), np.sort(_face_keys(tagged, self.n_nodes))
        ):
            raise ValueError("tagged surfaces do not match the boundary of the tetrahedra")


def mirror_eighth(mesh: Mesh, tol: float = 1e-9, with_map: bool = False):
    """The full particle from an eighth x, y, z >= 0 by reflection in the three planes.

    Nodes on a symmetry plane are shared, so the full mesh is conforming and carries the
    same discretisation as the eighth (used to check the symmetry reduction and to show
    whole particles in ParaView). Cells are re-oriented after each reflection.
    ``with_map=True`` also returns ``(source, signs)`` so that a state x of the eighth
    maps to the full mesh as ``x[source] * signs``.
    """
    if mesh.symmetry != "eighth":
        raise ValueError(f"mirror_eighth needs an eighth mesh, got symmetry={mesh.symmetry!r}")
    scale = float(np.abs(mesh.nodes).max())
    nodes, tets, cav, out, signs = [], [], [], [], []
    offset = 0
    for sx in (1, -1):
        for sy in (1, -1):
            for sz in (1, -1):
                sign = np.array([sx, sy, sz], dtype=float)
                nodes.append(mesh.nodes * sign)
                signs.append(np.broadcast_to(sign, mesh.nodes.shape))
                flip = sx * sy * sz < 0
                t, c, o = mesh.tets + offset, mesh.cavity_faces + offset, mesh.outer_faces + offset
                if flip:
                    t = t[:, TET_FLIP[t.shape[1]]]
                    c = c[:, TRI_FLIP[c.shape[1]]]
                    o = o[:, TRI_FLIP[o.shape[1]]]
                tets.append(t)
                cav.append(c)
                out.append(o)
                offset += mesh.n_nodes
    xyz = np.concatenate(nodes)
    key = np.round(xyz / (tol * scale)).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    # renumber so that the first copy keeps the eighth's numbering order
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    new = rank[inverse]
    full = Mesh(
        nodes=xyz[first[order]],
        tets=new[np.concatenate(tets)],
        cavity_faces=new[np.concatenate(cav)],
        outer_faces=new[np.concatenate(out)],
        info={**mesh.info, "symmetry": "full", "mirrored_from": "eighth"},
    )
    full.check()
    if not with_map:
        return full
    picked = first[order]
    return full, picked % mesh.n_nodes, np.concatenate(signs)[picked]
