"""The paper's continuum model: a nearly incompressible hyperelastic solid between plates
(the ABAQUS model of Sec. II C: flat, frictional plates by default).

:class:`ContinuumModel` is a plain spec; :meth:`ContinuumModel.build` turns it into a
:class:`BuiltContinuumModel` on one mesh. By default the mesh is the eighth x, y, z >= 0
of the particle (the load case has the three mirror planes x = 0, y = 0, z = 0 when the
plates move along x), with 10-node tetrahedra; the DOFs normal to each symmetry plane are
held, the force on the plate is four times the eighth's and the cavity volume eight times.

Parameters: the material (:class:`~inflatables.materials.Material`, default the
literature Yeoh fit of Ecoflex 00-50, ``PRESETS["ecoflex-0050-yeoh"]``, with K = 1000 mu:
with the default same-radius cavity corner it is the reading that best reproduces the
measured k(p), docs/readings.md; the paper's neo-Hookean C10 = 0.03 MPa is
``PRESETS["paper-neo-hookean"]``) and the contact model
(:class:`~inflatables.models.contact.FlatContact`: Coulomb friction mu, paper 0.15, and
the penalty stiffness k_n = ``contact_stiffness`` * E / h, E the small-strain Young's
modulus, h the mesh size; or the paper's rough plates,
:class:`~inflatables.models.contact.RoughContact`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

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
from ..experiment.analysis import particle_size, principal_stretches
from ..materials.files import PRESETS
from ..materials.material import Material
from ..terms.hyperelastic import Hyperelastic, hyperelastic
from ..units import mpa_to_kpa
from .contact import FlatContact, equivalent_spring_energy, whole_mean_edge_length
from .fabrication import Fabrication


@dataclass(frozen=True)
class ContinuumModel:
    """Continuum model parameters (see the module docstring)."""

    material: Material = field(default_factory=lambda: PRESETS["ecoflex-0050-yeoh"])
    contact: ContactSpec = FlatContact()
    symmetry: str = "eighth"
    order: int = 2
    #: seam and inlet patch (:mod:`inflatables.models.fabrication`); default none
    fabrication: Fabrication = Fabrication()

    def __post_init__(self) -> None:
        if self.symmetry not in ("eighth", "full"):
            raise ValueError(f"symmetry = {self.symmetry!r}: allowed values are eighth, full")
        if self.order not in (1, 2):
            raise ValueError(f"order = {self.order!r}: allowed values are 1 and 2")

    default_solver = "newton"  # the Hessian is accurate; quasi-Newton needs more passes
    default_force_tol = 1e-10  # x mu h^2; the round-off floor of the forces is near 2e-12

    @property
    def name(self) -> str:
        return self.material.law

    @property
    def mesh_options(self) -> MeshOptions:
        return MeshOptions(order=self.order, symmetry=self.symmetry)

    def label(self) -> str:
        return self.name

    def describe(self) -> dict:
        m = self.material
        material = {"law": m.law, "constants": list(m.constants),
                    "constant_units": list(m.definition.constant_units(len(m.constants))),
                    "kappa_ratio": m.kappa_ratio, "source": m.source}  # fmt: skip
        out = {"model": self.name, "material": material,
               "contact": self.contact.describe(), "symmetry": self.symmetry,
               "order": self.order}  # fmt: skip
        if self.fabrication.describe():  # the ideal particle keeps its cache keys
            out["fabrication"] = self.fabrication.describe()
        return out

    def build(self, mesh: Mesh, particle: ParticleSpec) -> BuiltContinuumModel:
        if mesh.symmetry != self.symmetry or mesh.order != self.order:
            raise ValueError(
                f"the continuum model needs a mesh with symmetry={self.symmetry!r}, "
                f"order={self.order}; got symmetry={mesh.symmetry!r}, order={mesh.order}"
            )
        h = float(mesh.info.get("mesh_size_mm", mesh.mean_edge_length()))
        eighth = self.symmetry == "eighth"
        youngs = self.material.youngs_modulus
        scales = ContactScales(
            youngs_modulus=youngs,
            energy_scale=equivalent_spring_energy(mesh, youngs),
            mesh_size=h,
            mean_rest_length=whole_mean_edge_length(mesh) if eighth else mesh.mean_edge_length(),
            mirrored=eighth,
        )
        fixed = np.zeros(mesh.nodes.shape, dtype=bool)
        if eighth:
            tol = 1e-9 * float(np.abs(mesh.nodes).max())
            fixed |= np.abs(mesh.nodes) < tol  # x = 0 holds u_x, y = 0 holds u_y, ...
        scale = self.fabrication.modulus_scale(particle, mesh.nodes, mesh.tets)
        return BuiltContinuumModel(
            elastic=hyperelastic(mesh, self.material, modulus_scale=scale),
            contact=self.contact.build(mesh, particle, scales),
            mesh=mesh,
            fixed=fixed if eighth else None,
            force_factor=4.0 if eighth else 1.0,
            volume_factor=8.0 if eighth else 1.0,
            mesh_size=h,
            fabrication=self.fabrication,
        )


@dataclass(frozen=True, eq=False)
class BuiltContinuumModel:
    """The continuum model's terms on one mesh."""

    elastic: Hyperelastic
    contact: ContactTerm
    mesh: Mesh
    fixed: np.ndarray | None
    force_factor: float
    volume_factor: float
    mesh_size: float
    fabrication: Fabrication = Fabrication()

    @property
    def align(self) -> bool:
        """Whether inflated states are free to drift rigidly (only the full model)."""
        return self.fixed is None

    @property
    def dilatation(self) -> Hyperelastic:
        """The solid's element mean dilatations (a Newton solver's condensed unknowns)."""
        return self.elastic

    @property
    def force_scale(self) -> float:
        """mu h^2 (N): the unit of the force tolerance."""
        return self.elastic.material.shear_modulus * self.mesh_size**2

    def size(self, x: np.ndarray) -> tuple[float, float]:
        """R(p) and H(p) (mm); a cut model measures from its symmetry planes."""
        if self.fixed is None:
            return particle_size(x, self.mesh.outer_faces)
        outer = x[self.mesh.outer_nodes]
        return float(np.hypot(outer[:, 0], outer[:, 1]).max()), float(2 * outer[:, 2].max())

    def strains(self, x: np.ndarray) -> Strains:
        """Element means of the maximum principal nominal strain <lambda_1> - 1 (M,),
        each element counted once (as an FE code lists them), with element volumes."""
        lam = principal_stretches(x, self.elastic.cells, self.elastic.dn)[..., 0]  # (M, Q)
        w = self.elastic.wq
        values = (lam * w).sum(axis=1) / w.sum(axis=1) - 1.0
        return Strains(values, None, self.elastic.volumes, "elements")

    def fields(self, x: np.ndarray) -> StateFields:
        """The maximum principal strain of each element (mean over its quadrature points)."""
        lam = principal_stretches(x, self.elastic.cells, self.elastic.dn)
        return StateFields({}, {"max_principal_strain": lam[..., 0].mean(axis=1) - 1})

    def summary(self) -> dict:
        m = self.elastic.material
        return {
            "law": m.law,
            "constants": list(m.constants),
            "constant_units": list(m.definition.constant_units(len(m.constants))),
            "shear_modulus_kPa": float(mpa_to_kpa(m.shear_modulus)),
            "bulk_modulus_kPa": float(mpa_to_kpa(m.bulk_modulus)),
            "youngs_modulus_kPa": float(mpa_to_kpa(m.youngs_modulus)),
            **self.contact.summary(),
            "symmetry": self.mesh.symmetry,
            "order": self.mesh.order,
            **({"fabrication": self.fabrication.describe()} if self.fabrication.active else {}),
            "dofs": int(self.mesh.nodes.size - (0 if self.fixed is None else self.fixed.sum())),
        }

    def summary_line(self) -> str:
        m = self.elastic.material
        law = m.definition
        names, units = law.constant_names(len(m.constants)), law.constant_units(len(m.constants))
        constants = ", ".join(
            f"{n} = {float(mpa_to_kpa(c)):g} kPa" if u == "MPa" else f"{n} = {c:g}"
            for n, c, u in zip(names, m.constants, units, strict=True)
        )
        s = self.summary()
        return (
            f"continuum: {m.law}, {constants}, E = {s['youngs_modulus_kPa']:.1f} kPa, "
            f"K/mu = {m.kappa_ratio:g}, {self.contact.summary_line()}, {s['symmetry']} model, "
            f"{s['dofs']} DOFs{self.fabrication.summary_line()}"
        )
