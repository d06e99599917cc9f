"""The paper's spring-network particle model: Eq. 4 springs, rough plates, its parameters.

:class:`SpringModel` is a plain spec (softening ``a``, energy scale ``u_l``, spring
construction, plate parameters); :meth:`SpringModel.build` turns it into the energy
terms for one mesh. The protocol only uses the built model's interface: ``elastic``,
``plates``, ``force_scale``, ``strains`` and ``fields``, so other models (the
continuum model of a later issue) can slot in.

Parameter choices (paper, "FEM Simulations for Type I Particles"):

- ``u_l = 0.018 N*mm`` (README erratum 1), or, if ``youngs_modulus`` is given, u_l is
  calibrated so that the network's effective small-strain modulus has that value. The
  effective modulus is the particle network's own affine modulus n_s u_l / 6 times the
  non-affine relaxation E / E_affine measured on a block in uniaxial tension at the same
  mesh size (:mod:`inflatables.calibration`). Use the modulus when changing the mesh
  size or the scale: at fixed u_l the modulus falls as mesh_size^-3.
- sphere diameter ``d_s = 0.75 <l0>`` (mean rest length of the mesh edges), lattice
  spacing d_s, ``u_p = 5 u_l``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..analysis import particle_size
from ..calibration import network_block_test
from ..mesh import Mesh
from .plates import rough_plates
from .springs import CONSTRUCTIONS, U_L_DEFAULT, SpringNetwork, spring_network


@dataclass(frozen=True)
class SpringModel:
    """Spring-network model parameters.

    a : softening parameter of Eq. 4, in [0, 1].
    u_l : spring energy scale (N*mm), used when ``youngs_modulus`` is None.
    youngs_modulus : target small-strain modulus (MPa) to calibrate u_l, or None.
    construction : ``"per-tet"`` (12 springs per tetrahedron) or ``"unique"``.
    sphere_factor : d_s / <l0> (paper 0.75).
    contact_ratio : u_p / u_l (paper 5).
    lattice_offset : (y, z) of one plate-lattice site, as fractions of d_s.
    """

    a: float = 0.0
    u_l: float = U_L_DEFAULT
    youngs_modulus: float | None = None
    construction: str = "per-tet"
    sphere_factor: float = 0.75
    contact_ratio: float = 5.0
    lattice_offset: tuple[float, float] = (0.0, 0.0)

    name = "springs"
    default_solver = "quasi-newton"
    default_force_tol = 1e-12  # x u_l / <l0>, the paper's criterion
    mesh_options = {"order": 1, "symmetry": "full"}

    def __post_init__(self) -> None:
        if not (np.isfinite(self.a) and 0 <= self.a <= 1):
            raise ValueError(f"a = {self.a!r}: the softening parameter must lie in [0, 1]")
        if not (np.isfinite(self.u_l) and self.u_l > 0):
            raise ValueError(f"u_l = {self.u_l!r} N*mm: must be > 0")
        if self.youngs_modulus is not None and not (
            np.isfinite(self.youngs_modulus) and self.youngs_modulus > 0
        ):
            raise ValueError(f"youngs_modulus = {self.youngs_modulus!r} MPa: must be > 0")
        if self.construction not in CONSTRUCTIONS:
            raise ValueError(
                f"construction = {self.construction!r}: allowed values are "
                f"{', '.join(CONSTRUCTIONS)}"
            )
        if not (0 < self.sphere_factor <= 2):
            raise ValueError(f"sphere_factor = {self.sphere_factor!r}: allowed range (0, 2]")
        if not (self.contact_ratio > 0):
            raise ValueError(f"contact_ratio = {self.contact_ratio!r}: must be > 0")

    def describe(self) -> dict:
        return {"model": self.name, **asdict(self)}

    def build(self, mesh: Mesh, spec) -> BuiltSpringModel:
        mesh_size = float(mesh.info.get("mesh_size_mm", mesh.mean_edge_length()))
        block = network_block_test(self.construction, mesh_size)
        # Effective small-strain modulus of *this* network: its own affine modulus
        # n_s u_l / 6 (thin walls pack more tetrahedra per mm^3 than a block meshed at
        # the same size: 209 vs 179 kPa at 1 mm) times the non-affine relaxation factor
        # measured on the block (0.97).
        relaxation = block.youngs_modulus / block.affine_modulus
        per_unit_u_l = relaxation * spring_network(
            mesh, self.a, 1.0, self.construction
        ).affine_modulus(mesh.volume())
        u_l = self.u_l if self.youngs_modulus is None else self.youngs_modulus / per_unit_u_l
        network = spring_network(mesh, self.a, u_l, self.construction)
        l0 = mesh.mean_edge_length()
        d_s = self.sphere_factor * l0
        plates = rough_plates(
            mesh.n_nodes,
            diameter=d_s,
            u_p=self.contact_ratio * u_l,
            half_extent=(2.0 * spec.radius, spec.height),
            offset=(self.lattice_offset[0] * d_s, self.lattice_offset[1] * d_s),
        )
        return BuiltSpringModel(
            network=network,
            plates=plates,
            mesh_outer_faces=mesh.outer_faces,
            mean_rest_length=l0,
            effective_modulus=per_unit_u_l * u_l,
            affine_modulus=network.affine_modulus(mesh.volume()),
            block_relaxation=relaxation,
            poisson_ratio=block.poisson_ratio,
        )


@dataclass(frozen=True, eq=False)
class BuiltSpringModel:
    """The spring model's terms on one mesh (see :class:`SpringModel`)."""

    network: SpringNetwork
    plates: object
    mesh_outer_faces: np.ndarray
    mean_rest_length: float
    effective_modulus: float  # MPa: affine modulus x measured block relaxation
    affine_modulus: float  # MPa: n_s u_l / 6 of this mesh
    block_relaxation: float  # E / E_affine measured on a block at the same mesh size
    poisson_ratio: float  # measured on the block

    fixed = None  # no held DOFs: the particle is free between the plates
    force_factor = 1.0
    volume_factor = 1.0
    align = True

    @property
    def elastic(self) -> SpringNetwork:
        return self.network

    def size(self, x: np.ndarray) -> tuple[float, float]:
        """R(p) and H(p) (mm) of the particle."""
        return particle_size(x, self.mesh_outer_faces)

    @property
    def force_scale(self) -> float:
        """u_l / <l0> (N): the paper's unit of the force tolerance."""
        return self.network.u_l / self.mean_rest_length

    def strains(self, x: np.ndarray):
        """Spring strains lambda_i - 1, their multiplicities (how often the paper lists
        each), and no volumes."""
        return self.network.stretches(x) - 1.0, self.network.multiplicity, None

    def summary(self) -> dict:
        net = self.network
        return {
            "u_l_Nmm": net.u_l,
            "springs": net.n_springs,
            "unique_edges": len(net.edges),
            "mean_rest_length_mm": self.mean_rest_length,
            "sphere_diameter_mm": self.plates.diameter,
            "u_p_Nmm": self.plates.u_p,
            "effective_modulus_kPa": self.effective_modulus * 1e3,
            "affine_modulus_kPa": self.affine_modulus * 1e3,
            "block_relaxation": self.block_relaxation,
            "effective_poisson_ratio": self.poisson_ratio,
        }
