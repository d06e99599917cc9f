"""Contact models: the plates a particle is compressed between, as a parameter of any model.

Each spec is a plain frozen dataclass that builds its energy term
(:class:`~inflatables.core.contracts.ContactTerm`) for a mesh from the scales the model
reports (:class:`~inflatables.core.contracts.ContactScales`):

- :class:`RoughContact`: the paper's rough plates (Eq. 5), square lattices of spheres of
  diameter d_s = ``sphere_factor`` <l0> with that spacing, one sphere per mesh node,
  u_p = ``contact_ratio`` x the model's spring energy scale (u_l for the network, the u_l
  of a network of the same modulus on the same mesh for the continuum:
  :func:`equivalent_spring_energy`). The corrugation holds the surface laterally.
- :class:`FlatContact`: the paper's ABAQUS plates, rigid planes with a penalty
  k_n = ``contact_stiffness`` x E / h at the surface quadrature points and Coulomb
  friction ``friction`` (0 frictionless, inf sticking).

:data:`CONTACTS` maps the names (the CLI's ``--contact``) to the specs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.contracts import ContactScales, ParticleSpec
from ..core.mesh import Mesh
from ..terms.flat_plates import FlatPlates, flat_plates
from ..terms.rough_plates import RoughPlates, rough_plates


def symmetry_node_weights(mesh: Mesh) -> np.ndarray:
    """Each node's share of the whole particle for an eighth mesh (N,): 1 inside, 1/2 on
    one symmetry plane, 1/4 on two (a node on a plane stands for fewer mirror images)."""
    tol = 1e-9 * float(np.abs(mesh.nodes).max())
    return 0.5 ** np.sum(np.abs(mesh.nodes) < tol, axis=1)


def whole_mean_edge_length(mesh: Mesh) -> float:
    """<l0> (mm) of the whole particle from an eighth mesh: each corner edge weighted by
    its share of the mirror images (1/2 if it lies in a symmetry plane, 1/4 on two), so
    that an eighth and the mirrored whole build the same lattice."""
    tol = 1e-9 * float(np.abs(mesh.nodes).max())
    on = np.abs(mesh.nodes) < tol
    e = mesh.edges
    weight = 0.5 ** np.sum(on[e[:, 0]] & on[e[:, 1]], axis=1)
    length = np.linalg.norm(mesh.nodes[e[:, 1]] - mesh.nodes[e[:, 0]], axis=1)
    return float(np.sum(weight * length) / np.sum(weight))


def equivalent_spring_energy(mesh: Mesh, youngs_modulus: float) -> float:
    """u_l (N*mm) of a per-tetrahedron spring network of Young's modulus E on ``mesh``:
    the affine estimate E = n_s u_l / 6 with n_s = 12 N_tet / V springs per mm^3."""
    density = 12.0 * len(mesh.tets) / mesh.volume()
    return 6.0 * youngs_modulus / density


@dataclass(frozen=True)
class RoughContact:
    """Rough plates (paper Eq. 5; see the module docstring).

    sphere_factor : d_s / <l0> (paper 0.75).
    contact_ratio : u_p / u_l (paper 5).
    lattice_offset : (y, z) of one plate-lattice site, as fractions of d_s (0 or 0.5
        keeps the lattice symmetric about y = 0 and z = 0, as an eighth model needs).
    """

    sphere_factor: float = 0.75
    contact_ratio: float = 5.0
    lattice_offset: tuple[float, float] = (0.0, 0.0)

    name = "rough"

    def __post_init__(self) -> None:
        if not (0 < self.sphere_factor <= 2):
            raise ValueError(f"sphere_factor = {self.sphere_factor!r}: allowed range (0, 2]")
        if not (self.contact_ratio > 0):
            raise ValueError(f"contact_ratio = {self.contact_ratio!r}: must be > 0")

    def describe(self) -> dict:
        return {"contact": self.name, "sphere_diameter_in_mean_rest_length": self.sphere_factor,
                "u_p_in_u_l": self.contact_ratio,
                "lattice_offset_in_sphere_diameters": list(self.lattice_offset)}  # fmt: skip

    def build(self, mesh: Mesh, particle: ParticleSpec, scales: ContactScales) -> RoughPlates:
        if scales.mirrored and not all(2 * v == round(2 * v) for v in self.lattice_offset):
            raise ValueError(
                f"lattice_offset = {self.lattice_offset!r}: a model cut by symmetry planes "
                "needs a lattice symmetric about them (offsets 0 or 0.5)"
            )
        d_s = self.sphere_factor * scales.mean_rest_length
        return rough_plates(
            mesh.n_nodes,
            diameter=d_s,
            u_p=self.contact_ratio * scales.energy_scale,
            half_extent=(2.0 * particle.radius, particle.height),
            offset=(self.lattice_offset[0] * d_s, self.lattice_offset[1] * d_s),
            mirrored=scales.mirrored,
            node_weights=symmetry_node_weights(mesh) if scales.mirrored else None,
        )


@dataclass(frozen=True)
class FlatContact:
    """Flat frictional plates (the paper's ABAQUS contact; see the module docstring).

    friction : Coulomb coefficient mu (paper 0.15; 0 frictionless, inf sticking).
    contact_stiffness : the penalty k_n in units of E / h (default 100).
    """

    friction: float = 0.15
    contact_stiffness: float = 100.0

    name = "flat"

    def __post_init__(self) -> None:
        if not (self.friction >= 0):
            raise ValueError(f"friction = {self.friction!r}: mu must be >= 0 (inf: sticking)")
        if not (np.isfinite(self.contact_stiffness) and self.contact_stiffness > 0):
            raise ValueError(
                f"contact_stiffness = {self.contact_stiffness!r}: must be > 0 (units of E/h)"
            )

    def describe(self) -> dict:
        return {"contact": self.name, "friction": self.friction,
                "contact_stiffness_in_E_per_mesh_size": self.contact_stiffness}  # fmt: skip

    def build(self, mesh: Mesh, particle: ParticleSpec, scales: ContactScales) -> FlatPlates:
        k_n = self.contact_stiffness * scales.youngs_modulus / scales.mesh_size
        return flat_plates(mesh, k_n, mu=self.friction, mirrored=scales.mirrored)


#: Contact models by name.
CONTACTS: dict[str, type[RoughContact] | type[FlatContact]] = {
    "rough": RoughContact,
    "flat": FlatContact,
}
