"""The contracts between the parts: what an energy term, a contact, a particle model and a
built model must provide. Solvers see only :class:`EnergyTerm`; the protocol sees only
:class:`BuiltModel` and :class:`ContactTerm`; the simulation and the writers see only
:class:`ParticleModel` and what its built model reports. Nothing asks ``hasattr``.

Units: positions x (N, 3) in mm, energies in N*mm, forces in N, stiffness blocks in N/mm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, NamedTuple, Protocol, Self, runtime_checkable

import numpy as np
import scipy.sparse as sp

if TYPE_CHECKING:
    from ..geometry.particles import RevolvedProfile
    from ..materials.material import Material
    from .hessian import BlockHessian, Hessian
    from .mesh import Mesh


class ParticleSpec(Protocol):
    """A particle (:mod:`inflatables.geometry`): its size (mm), its ratios, and the outer
    and cavity profiles the mesher revolves."""

    @property
    def kind(self) -> str: ...

    @property
    def height(self) -> float: ...

    @property
    def radius(self) -> float: ...

    @property
    def thickness(self) -> float: ...

    @property
    def fillet_radius(self) -> float: ...

    @property
    def cap(self) -> float:
        """The end caps' thickness (mm; t unless set apart)."""
        ...

    @property
    def pillar_radius(self) -> float | None:
        """The central pillar's radius Ra (mm) of a type II particle; None for type I."""
        ...

    @property
    def r_over_t(self) -> float: ...

    @property
    def h_over_t(self) -> float: ...

    @property
    def R_over_t(self) -> float: ...  # noqa: N802 - the paper's symbol

    def outer_profile(self) -> RevolvedProfile: ...

    def cavity_profile(self) -> RevolvedProfile: ...

    def describe(self) -> dict: ...


@runtime_checkable
class EnergyTerm(Protocol):
    """An energy of the node positions, with its gradient and Hessian.

    - ``value(x)``: energy (N*mm);
    - ``value_and_gradient(x)``: energy and its gradient (N, 3) in N (minus the force on
      each node);
    - ``hessian(x, definite=False)``: 3x3 node blocks (N/mm); with ``definite=True`` a term
      may return a positive semi-definite approximation (its negative curvatures clamped),
      for use as a preconditioner.

    Terms are built by factories that close over the static data (topology, rest
    lengths, parameters); only x moves. Terms sum (:class:`~inflatables.core.energy.Total`),
    and a solver minimises whatever sum it is given.
    """

    def value(self, x: np.ndarray) -> float: ...

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]: ...

    def hessian(self, x: np.ndarray, definite: bool = False) -> Hessian: ...


@runtime_checkable
class MeanDilatation(Protocol):
    """The element mean dilatations of a mean-dilatation solid: the P0 field theta_e(x)
    = (1/V_e) int_e J dV its volumetric energy sum_e V_e K/2 (theta_e - 1)^2 depends on.

    A Newton solver may carry them as condensed unknowns (the three-field u, theta, p
    update, :mod:`inflatables.solvers.mixed`) instead of recomputing them from x after
    each step; it needs only these:

    - ``cells`` (M, n): the nodes of each element; ``volumes`` (M,): V_e (mm^3);
    - ``bulk_modulus``: K (MPa) of the quadratic volumetric energy, one value or one per
      element (M,) for a heterogeneous solid;
    - ``dilatations(x)``: theta_e (M,) and d theta_e / d x_a (M, n, 3), 1/mm;
    - ``dilatation_curvature(x, weights)``: the blocks (N/mm) of
      sum_e weights_e V_e d2 theta_e / dx dx, weights in MPa.
    """

    @property
    def cells(self) -> np.ndarray: ...

    @property
    def volumes(self) -> np.ndarray: ...

    @property
    def bulk_modulus(self) -> float | np.ndarray: ...

    def dilatations(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def dilatation_curvature(self, x: np.ndarray, weights: np.ndarray) -> BlockHessian: ...


@runtime_checkable
class ContactTerm(EnergyTerm, Protocol):
    """Two rigid plates normal to x, as an energy term with a life cycle.

    Plates are immutable; every change returns new plates. A compression sweep:

    1. ``with_anchors(x)`` at the inflated state (a fresh history);
    2. ``touching(x)``: the plate positions (left, right) at first contact (left is None
       when the model is cut by the plane x = 0 and the left plate is its mirror);
    3. for each closure: ``moved(left, right)``, then the equilibrium; if ``lagged`` (the
       energy depends on a lagged state, e.g. the normal pressure of Coulomb friction),
       ``lag_change(x)`` measures how far the lagged state is from the one x implies and
       ``relagged(x, weight)`` takes it (under-relaxed by ``weight``), until it settles;
       then ``committed(x)`` ends the step (friction anchors stick or slip);
    4. ``plate_forces(x)``: the normal force (N) on the right and the left plate (the
       mirror's equals the right one's).

    ``lag_follows``: the lagged state may follow the Newton iterate (``relagged`` at each
    iterate), and ``lag_coupling(x)`` is the part of the tangent that adds (a sparse
    (3N, 3N) matrix, or None where it adds nothing); otherwise the lag stays fixed within
    an equilibrium and ``lag_coupling`` is None.

    ``smooth``: the energy is smooth in the closure, so a closure step may start from a
    linear predictor (a rough sphere lattice is not: a predictor can select a
    neighbouring local minimum).
    """

    @property
    def lagged(self) -> bool: ...

    @property
    def smooth(self) -> bool: ...

    @property
    def lag_follows(self) -> bool: ...

    def lag_coupling(self, x: np.ndarray) -> sp.spmatrix | None: ...

    def with_anchors(self, x: np.ndarray) -> Self: ...

    def touching(self, x: np.ndarray) -> tuple[float | None, float]: ...

    def moved(self, left: float | None, right: float) -> Self: ...

    def lag_change(self, x: np.ndarray) -> float: ...

    def relagged(self, x: np.ndarray, weight: float = 1.0) -> Self: ...

    def committed(self, x: np.ndarray) -> Self: ...

    def plate_forces(self, x: np.ndarray) -> tuple[float, float]: ...

    def n_contacts(self, x: np.ndarray) -> int: ...

    def summary(self) -> dict:
        """The plates' parameters on this mesh (units in the key names)."""
        ...

    def summary_line(self) -> str:
        """The plates in a few words, with units."""
        ...


@dataclass(frozen=True)
class ContactScales:
    """What a model tells a contact spec to build its plates for one mesh.

    youngs_modulus : small-strain modulus of the particle's material (MPa).
    energy_scale : the spring energy scale u_l of the model or its equivalent (N*mm).
    mesh_size : the mesh's target edge length h (mm).
    mean_rest_length : mean corner-to-corner edge length <l0> (mm).
    mirrored : the model is cut by x = 0 (an eighth): only the right plate is simulated
        and node-based contacts weight each node by its share of the whole particle.
    """

    youngs_modulus: float
    energy_scale: float
    mesh_size: float
    mean_rest_length: float
    mirrored: bool


class ContactSpec(Protocol):
    """A contact model's parameters: builds a :class:`ContactTerm` for a mesh."""

    name: str

    def build(self, mesh: Mesh, particle: ParticleSpec, scales: ContactScales) -> ContactTerm: ...

    def describe(self) -> dict: ...


class MeshOptions(NamedTuple):
    """The mesh a model needs: element order (1: 4-node, 2: 10-node tetrahedra) and the
    part of the particle simulated (``"full"`` or ``"eighth"``), in the order
    :func:`~inflatables.geometry.meshing.mesh_particle` takes them (``*model.mesh_options``)."""

    order: int = 1
    symmetry: str = "full"


@dataclass(frozen=True, eq=False)
class Strains:
    """Strains of a state: nominal ``values`` lambda - 1, the ``weights`` with which each
    is counted (springs listed several times; None: once each), the ``volumes`` each
    stands for (mm^3; None for springs) and where they live: ``"elements"`` (one per
    element of the mesh, so a cross-section can show them) or ``"springs"``."""

    values: np.ndarray
    weights: np.ndarray | None
    volumes: np.ndarray | None
    on: Literal["elements", "springs"]


@dataclass(frozen=True, eq=False)
class StateFields:
    """Fields of one state for ParaView: ``point_data`` (N, ...) on the model's nodes,
    ``cell_data`` (M, ...) on its tetrahedra, and optionally a line mesh of the springs
    (``lines`` (E, 2) node pairs with ``line_data``)."""

    point_data: dict[str, np.ndarray]
    cell_data: dict[str, np.ndarray]
    lines: np.ndarray | None = None
    line_data: dict[str, np.ndarray] | None = None


@runtime_checkable
class BuiltModel(Protocol):
    """A model on one mesh: the terms the protocol minimises and what it measures.

    elastic : the particle's energy term.
    contact : the plates.
    fixed : (N, 3) mask of DOFs held at their initial value (symmetry planes), or None.
    force_factor : plate force of the whole particle / plate force of the model.
    volume_factor : cavity volume of the whole particle / of the model.
    align : inflated states are free to drift rigidly and are re-aligned with the mesh.
    force_scale : the unit of the force tolerance (N).
    dilatation : the element mean dilatations of a mean-dilatation solid (carried by the
        Newton solver as condensed unknowns), or None (a model without them).
    """

    @property
    def elastic(self) -> EnergyTerm: ...

    @property
    def dilatation(self) -> MeanDilatation | None: ...

    @property
    def contact(self) -> ContactTerm: ...

    @property
    def fixed(self) -> np.ndarray | None: ...

    @property
    def force_factor(self) -> float: ...

    @property
    def volume_factor(self) -> float: ...

    @property
    def align(self) -> bool: ...

    @property
    def force_scale(self) -> float: ...

    def size(self, x: np.ndarray) -> tuple[float, float]:
        """R(p) and H(p) of the whole particle (mm)."""
        ...

    def strains(self, x: np.ndarray) -> Strains: ...

    def fields(self, x: np.ndarray) -> StateFields: ...

    def summary(self) -> dict:
        """Plain values a user reports (units in the key names)."""
        ...

    def summary_line(self) -> str:
        """One line of text: the model's parameters on this mesh, with units."""
        ...


@runtime_checkable
class ParticleModel(Protocol):
    """A model's parameters (a plain frozen dataclass); builds a :class:`BuiltModel`.

    name : short name (``springs``, ``yeoh``, ...).
    default_solver, default_force_tol : what :class:`~inflatables.solvers.SolverOptions`
        falls back to (the tolerance in units of the built model's ``force_scale``).
    mesh_options : the mesh :func:`~inflatables.geometry.meshing.mesh_particle` must make.
    """

    @property
    def name(self) -> str: ...

    @property
    def default_solver(self) -> str: ...

    @property
    def default_force_tol(self) -> float: ...

    @property
    def mesh_options(self) -> MeshOptions: ...

    @property
    def material(self) -> Material | None:
        """The continuum's material (a law and its constants); None for a model whose
        elasticity is not a material law (the spring network)."""
        ...

    def label(self) -> str:
        """The model in a few words, for titles (``springs, a = 0``)."""
        ...

    def describe(self) -> dict:
        """Every parameter as JSON-ready values (for files and cache keys)."""
        ...

    def build(self, mesh: Mesh, particle: ParticleSpec) -> BuiltModel: ...
