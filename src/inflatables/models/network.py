"""The paper's spring-network particle model: Eq. 4 springs between plates, its parameters.

:class:`SpringModel` is a plain spec (softening ``a``, energy scale ``u_l`` or a target
modulus, spring construction, and the plates as a contact model, by default the paper's
rough plates); :meth:`SpringModel.build` turns it into a :class:`BuiltSpringModel` on
one mesh: the calibration (:func:`~inflatables.models.network_modulus.calibrate_network`), the
network term and the contact term.

Parameter choices (paper, "FEM Simulations for Type I Particles"):

- the network's small-strain Young's modulus is the physics, the mesh a numerical
  choice: by default u_l is calibrated so that the network's effective modulus is the
  paper's Y = 180 kPa whatever the mesh size (``youngs_modulus`` sets another); the
  paper's literal ``u_l = 0.018 N*mm`` (docs/errata.md, 1) is ``u_l=0.018``, whose
  modulus falls as mesh_size^-3 (202 kPa at 1 mm, 36 kPa at 2 mm). The effective modulus
  is the particle network's own affine modulus n_s u_l / 6 times the non-affine
  relaxation E / E_affine measured on a block in uniaxial tension at the same mesh size.
- rough plates (:class:`~inflatables.models.contact.RoughContact`): sphere diameter
  ``d_s = 0.75 <l0>`` (mean rest length of the mesh edges), lattice spacing d_s,
  ``u_p = 5 u_l``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.contracts import (
    ContactScales,
    ContactSpec,
    ContactTerm,
    MeshOptions,
    ParticleSpec,
    StateFields,
    Strains,
)
from ..core.mesh import Mesh
from ..experiment.analysis import particle_size
from ..terms.springs import CONSTRUCTIONS, U_L_DEFAULT, SpringNetwork, spring_network
from ..units import mpa_to_kpa
from .contact import RoughContact
from .network_modulus import NetworkCalibration, calibrate_network

#: The network's default small-strain Young's modulus (MPa): the paper's Y = 6 C1 = 180 kPa.
DEFAULT_MODULUS = 0.18


@dataclass(frozen=True)
class SpringModel:
    """Spring-network model parameters.

    a : softening parameter of Eq. 4, in [0, 1].
    u_l : spring energy scale (N*mm) taken literally, or None (the default) to calibrate it.
    youngs_modulus : the network's small-strain Young's modulus (MPa) u_l is calibrated to
        (None: ``DEFAULT_MODULUS``, the paper's 180 kPa); give u_l or this, not both.
    construction : ``"per-tet"`` (12 springs per tetrahedron) or ``"unique"``.
    contact : the plates (default: the paper's rough plates).
    """

    a: float = 0.0
    u_l: float | None = None
    youngs_modulus: float | None = None
    construction: str = "per-tet"
    contact: ContactSpec = RoughContact()

    #: the network has springs, not a material law (the contract's ``material``)
    material = None

    name = "springs"
    default_solver = "quasi-newton"
    default_force_tol = 1e-12  # x u_l / <l0>, the paper's criterion
    mesh_options = MeshOptions(order=1, symmetry="full")

    def __post_init__(self) -> None:
        if not (np.isfinite(self.a) and 0 <= self.a <= 1):
            raise ValueError(f"a = {self.a!r}: the softening parameter must lie in [0, 1]")
        if self.u_l is not None and not (np.isfinite(self.u_l) and self.u_l > 0):
            raise ValueError(f"u_l = {self.u_l!r} N*mm: must be > 0")
        if self.u_l is not None and self.youngs_modulus is not None:
            raise ValueError(
                f"u_l = {self.u_l!r} N*mm and youngs_modulus = {self.youngs_modulus!r} MPa: "
                "give one (u_l is taken literally, the modulus calibrates u_l), not both"
            )
        if self.youngs_modulus is not None and not (
            np.isfinite(self.youngs_modulus) and self.youngs_modulus > 0
        ):
            raise ValueError(f"youngs_modulus = {self.youngs_modulus!r} MPa: must be > 0")
        if self.construction not in CONSTRUCTIONS:
            raise ValueError(
                f"construction = {self.construction!r}: allowed values are "
                f"{', '.join(CONSTRUCTIONS)}"
            )

    def label(self) -> str:
        return f"{self.name}, a = {self.a:g}"

    @property
    def target_modulus(self) -> float | None:
        """The modulus (MPa) u_l is calibrated to, or None when u_l is taken literally."""
        if self.u_l is not None:
            return None
        return DEFAULT_MODULUS if self.youngs_modulus is None else self.youngs_modulus

    def describe(self) -> dict:
        return {"model": self.name, "a": self.a, "u_l_Nmm": self.u_l,
                "youngs_modulus_MPa": self.target_modulus, "construction": self.construction,
                "contact": self.contact.describe()}  # fmt: skip

    def build(self, mesh: Mesh, particle: ParticleSpec) -> BuiltSpringModel:
        calibration = calibrate_network(
            mesh, self.construction, U_L_DEFAULT if self.u_l is None else self.u_l,
            self.target_modulus,
        )  # fmt: skip
        network = spring_network(mesh, self.a, calibration.u_l, self.construction)
        l0 = mesh.mean_edge_length()
        scales = ContactScales(
            youngs_modulus=calibration.effective_modulus,
            energy_scale=calibration.u_l,
            mesh_size=float(mesh.info.get("mesh_size_mm", l0)),
            mean_rest_length=l0,
            mirrored=False,
        )
        return BuiltSpringModel(
            network=network,
            contact=self.contact.build(mesh, particle, scales),
            mesh=mesh,
            mean_rest_length=l0,
            calibration=calibration,
            affine_modulus=network.affine_modulus(mesh.volume()),
        )


@dataclass(frozen=True, eq=False)
class BuiltSpringModel:
    """The spring model's terms on one mesh (see :class:`SpringModel`)."""

    network: SpringNetwork
    contact: ContactTerm
    mesh: Mesh
    mean_rest_length: float
    calibration: NetworkCalibration
    affine_modulus: float  # MPa: n_s u_l / 6 of this mesh

    fixed = None  # no held DOFs: the particle is free between the plates
    dilatation = None  # springs have no volumetric field
    force_factor = 1.0
    volume_factor = 1.0
    align = True

    @property
    def elastic(self) -> SpringNetwork:
        return self.network

    def size(self, x: np.ndarray) -> tuple[float, float]:
        """R(p) and H(p) (mm) of the particle."""
        return particle_size(x, self.mesh.outer_faces)

    @property
    def force_scale(self) -> float:
        """u_l / <l0> (N): the paper's unit of the force tolerance."""
        return self.network.u_l / self.mean_rest_length

    def strains(self, x: np.ndarray) -> Strains:
        """Spring strains lambda_i - 1, weighted by their multiplicities (how often the
        paper lists each)."""
        return Strains(self.network.stretches(x) - 1.0, self.network.multiplicity, None, "springs")

    def fields(self, x: np.ndarray) -> StateFields:
        """Each node's largest spring strain, and the springs with their strains."""
        edges = self.network.edges
        strain = self.network.stretches(x) - 1
        node_max = np.zeros(self.mesh.n_nodes)
        np.maximum.at(node_max, edges[:, 0], strain)
        np.maximum.at(node_max, edges[:, 1], strain)
        return StateFields({"max_spring_strain": node_max}, {}, edges, {"spring_strain": strain})

    def summary(self) -> dict:
        net, cal = self.network, self.calibration
        return {
            "u_l_Nmm": net.u_l,
            "springs": net.n_springs,
            "unique_edges": len(net.edges),
            "mean_rest_length_mm": self.mean_rest_length,
            **self.contact.summary(),
            "effective_modulus_kPa": float(mpa_to_kpa(cal.effective_modulus)),
            "affine_modulus_kPa": float(mpa_to_kpa(self.affine_modulus)),
            "block_relaxation": cal.relaxation,
            "effective_poisson_ratio": cal.poisson_ratio,
        }

    def summary_line(self) -> str:
        s = self.summary()
        return (
            f"network: {s['springs']} springs ({self.network.construction}), u_l = "
            f"{s['u_l_Nmm']:.4g} N mm, effective Young's modulus "
            f"{s['effective_modulus_kPa']:.1f} kPa (n_s u_l / 6 = "
            f"{s['affine_modulus_kPa']:.1f} kPa times the non-affine relaxation "
            f"{s['block_relaxation']:.3f} measured on a block); {self.contact.summary_line()}"
        )
