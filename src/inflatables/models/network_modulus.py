"""The spring network's modulus: measured on a block, then used to set u_l.

A spring network's Young's modulus is not n_s u_l / 6 alone: nodes relax non-affinely.
:func:`uniaxial_block_test` measures E and nu the way a materials tester would, on a cube
meshed at the particle's mesh size: the top face is displaced by a strain ``strain``
along z (frictionless grips: only z is held on the top and bottom faces), the body
relaxes to equilibrium, and E = sigma / eps from the reaction force, nu from the
lateral contraction of the side faces. :func:`network_block_test` does it for a network
(cached per construction and mesh size), and :func:`calibrate_network` turns it into the
u_l and the moduli of a network on a particle mesh.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import TypeVar

import numpy as np

from ..core.contracts import EnergyTerm
from ..core.mesh import Mesh
from ..geometry.specimens import mesh_block
from ..solvers.newton import newton_minimize

T = TypeVar("T", bound=EnergyTerm)


@dataclass(frozen=True)
class BlockTest:
    """Outcome of a uniaxial small-strain test (modulus in MPa)."""

    youngs_modulus: float
    poisson_ratio: float
    affine_modulus: float
    side: float
    mesh_size: float
    n_nodes: int


def uniaxial_block_test(
    elastic_factory: Callable[[Mesh], T],
    side: float,
    mesh_size: float,
    seed: int = 0,
    strain: float = 1e-4,
    affine: Callable[[T, float], float] | None = None,
) -> BlockTest:
    """Measure E and nu of the energy built by ``elastic_factory(mesh)`` on a cube.

    ``affine(term, volume)``, if given, is the term's affine modulus (MPa) to report
    beside the measured one (NaN otherwise).
    """
    mesh = mesh_block(side, mesh_size, seed)
    term = elastic_factory(mesh)
    x = mesh.nodes.copy()
    z = x[:, 2]
    tol = 1e-6 * mesh_size
    bottom, top = np.abs(z) < tol, np.abs(z - side) < tol
    x[:, 2] *= 1.0 + strain  # affine start
    fixed = np.zeros_like(x, dtype=bool)
    fixed[bottom | top, 2] = True
    corner = int(np.argmin(np.linalg.norm(mesh.nodes, axis=1)))
    along_x = int(np.argmin(np.linalg.norm(mesh.nodes - [side, 0, 0], axis=1)))
    fixed[corner, :2] = True
    fixed[along_x, 1] = True
    scale = np.abs(term.value_and_gradient(x)[1]).max()
    result = newton_minimize(term, x, force_tol=1e-10 * scale, fixed=fixed).require()
    _, grad = term.value_and_gradient(result.x)
    force = float(grad[top, 2].sum())  # the body pulls the top face down
    youngs = force / side**2 / strain
    left, right = mesh.nodes[:, 0] < tol, mesh.nodes[:, 0] > side - tol
    width = result.x[right, 0].mean() - result.x[left, 0].mean()
    lateral = width / (mesh.nodes[right, 0].mean() - mesh.nodes[left, 0].mean()) - 1.0
    return BlockTest(
        youngs_modulus=youngs,
        poisson_ratio=-lateral / strain,
        affine_modulus=float(affine(term, mesh.volume())) if affine else float("nan"),
        side=side,
        mesh_size=mesh_size,
        n_nodes=mesh.n_nodes,
    )


@lru_cache(maxsize=32)
def network_block_test(construction: str, mesh_size: float, seed: int = 0) -> BlockTest:
    """Block test of a spring network (u_l = 1 N*mm) at ``mesh_size``; cube side 10 mesh sizes."""
    from ..terms.springs import spring_network

    return uniaxial_block_test(
        lambda m: spring_network(m, a=1.0, u_l=1.0, construction=construction),
        side=10.0 * mesh_size,
        mesh_size=mesh_size,
        seed=seed,
        affine=lambda term, volume: term.affine_modulus(volume),
    )


@dataclass(frozen=True)
class NetworkCalibration:
    """The energy scale and moduli of a spring network on one particle mesh.

    u_l : spring energy scale used (N*mm).
    effective_modulus : the network's small-strain Young's modulus (MPa): its affine
        modulus times the non-affine relaxation measured on a block.
    relaxation : E / E_affine of the block at the same mesh size.
    poisson_ratio : measured on the block.
    """

    u_l: float
    effective_modulus: float
    relaxation: float
    poisson_ratio: float


def calibrate_network(
    mesh: Mesh, construction: str, u_l: float, youngs_modulus: float | None = None
) -> NetworkCalibration:
    """u_l and the effective modulus of a network on ``mesh``.

    With ``youngs_modulus`` (MPa) u_l is chosen so the effective modulus is that value;
    otherwise ``u_l`` (N*mm) is used as given. The effective modulus is the particle
    network's own affine modulus n_s u_l / 6 (thin walls pack more tetrahedra per mm^3
    than a block meshed at the same size: 209 vs 179 kPa at 1 mm) times the non-affine
    relaxation measured on the block (0.97).
    """
    from ..terms.springs import spring_network

    mesh_size = float(mesh.info.get("mesh_size_mm", mesh.mean_edge_length()))
    block = network_block_test(construction, mesh_size)
    relaxation = block.youngs_modulus / block.affine_modulus
    per_unit_u_l = relaxation * spring_network(mesh, 1.0, 1.0, construction).affine_modulus(
        mesh.volume()
    )
    scale = u_l if youngs_modulus is None else youngs_modulus / per_unit_u_l
    return NetworkCalibration(
        u_l=scale,
        effective_modulus=per_unit_u_l * scale,
        relaxation=relaxation,
        poisson_ratio=block.poisson_ratio,
    )
