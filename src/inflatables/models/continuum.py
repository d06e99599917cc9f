"""The paper's continuum model: a nearly incompressible hyperelastic solid between flat,
frictional plates (the ABAQUS model of Sec. II C), in the same interface as the springs.

:class:`ContinuumModel` is a plain spec; :meth:`ContinuumModel.build` turns it into
energy terms for one mesh. By default the mesh is the eighth x, y, z >= 0 of the particle
(the load case has the three mirror planes x = 0, y = 0, z = 0 when the plates move along
x), with 10-node tetrahedra; the DOFs normal to each symmetry plane are held, the force on
the plate is four times the eighth's and the cavity volume eight times.

Parameters: the material (:class:`~inflatables.models.hyperelastic.Material`, default
the literature Yeoh fit of Ecoflex 00-50, ``PRESETS["ecoflex-0050-yeoh"]``, with
K = 1000 mu: with the default same-radius cavity corner it is the reading that best
reproduces the measured k(p), README "Which reading of the paper"; the paper's
neo-Hookean C10 = 0.03 MPa is ``PRESETS["paper-neo-hookean"]``), the friction coefficient mu
(paper 0.15; 0: frictionless, inf: sticking), and the contact penalty stiffness
k_n = ``contact_stiffness`` * E / h (E the small-strain Young's modulus, h the mesh size).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ..analysis import particle_size
from ..mesh import Mesh
from .flat_plates import FlatPlates, flat_plates
from .hyperelastic import PRESETS, Hyperelastic, Material, hyperelastic


@dataclass(frozen=True)
class ContinuumModel:
    """Continuum model parameters (see the module docstring)."""

    material: Material = field(default_factory=lambda: PRESETS["ecoflex-0050-yeoh"])
    friction: float = 0.15
    contact_stiffness: float = 100.0
    symmetry: str = "eighth"
    order: int = 2

    def __post_init__(self) -> None:
        if not (self.friction >= 0):
            raise ValueError(f"friction = {self.friction!r}: mu must be >= 0 (inf: sticking)")
        if not (np.isfinite(self.contact_stiffness) and self.contact_stiffness > 0):
            raise ValueError(
                f"contact_stiffness = {self.contact_stiffness!r}: must be > 0 (units of E/h)"
            )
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
    def mesh_options(self) -> dict:
        return {"order": self.order, "symmetry": self.symmetry}

    def describe(self) -> dict:
        return {"model": self.name, **asdict(self)}

    def build(self, mesh: Mesh, spec) -> BuiltContinuumModel:
        if mesh.symmetry != self.symmetry or mesh.order != self.order:
            raise ValueError(
                f"the continuum model needs a mesh with symmetry={self.symmetry!r}, "
                f"order={self.order}; got symmetry={mesh.symmetry!r}, order={mesh.order}"
            )
        h = float(mesh.info.get("mesh_size_mm", mesh.mean_edge_length()))
        k_n = self.contact_stiffness * self.material.youngs_modulus / h
        eighth = self.symmetry == "eighth"
        plates = flat_plates(mesh, k_n, mu=self.friction, mirrored=eighth)
        fixed = np.zeros(mesh.nodes.shape, dtype=bool)
        if eighth:
            tol = 1e-9 * float(np.abs(mesh.nodes).max())
            fixed |= np.abs(mesh.nodes) < tol  # x = 0 holds u_x, y = 0 holds u_y, ...
        return BuiltContinuumModel(
            elastic=hyperelastic(mesh, self.material),
            plates=plates,
            mesh=mesh,
            fixed=fixed if eighth else None,
            force_factor=4.0 if eighth else 1.0,
            volume_factor=8.0 if eighth else 1.0,
            mesh_size=h,
        )


@dataclass(frozen=True, eq=False)
class BuiltContinuumModel:
    """The continuum model's terms on one mesh."""

    elastic: Hyperelastic
    plates: FlatPlates
    mesh: Mesh
    fixed: np.ndarray | None
    force_factor: float
    volume_factor: float
    mesh_size: float

    #: Flat plates: a compression step may start from a linear predictor.
    predict_compression = True

    @property
    def align(self) -> bool:
        """Whether inflated states are free to drift rigidly (only the full model)."""
        return self.fixed is None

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

    def strains(self, x: np.ndarray):
        """Element means of the maximum principal nominal strain <lambda_1> - 1 (M,),
        each element counted once (as an FE code lists them), and element volumes."""
        from ..analysis import principal_stretches

        lam = principal_stretches(x, self.elastic.cells, self.elastic.dn)[..., 0]  # (M, Q)
        w = self.elastic.wq
        return (lam * w).sum(axis=1) / w.sum(axis=1) - 1.0, None, self.elastic.volumes

    def summary(self) -> dict:
        m = self.elastic.material
        return {
            "law": m.law,
            "constants_MPa": list(m.constants),
            "shear_modulus_kPa": m.shear_modulus * 1e3,
            "bulk_modulus_kPa": m.bulk_modulus * 1e3,
            "youngs_modulus_kPa": m.youngs_modulus * 1e3,
            "contact_stiffness_MPa_per_mm": self.plates.normal_stiffness,
            "friction": self.plates.mu,
            "symmetry": self.mesh.symmetry,
            "order": self.mesh.order,
            "dofs": int(self.mesh.nodes.size - (0 if self.fixed is None else self.fixed.sum())),
        }
