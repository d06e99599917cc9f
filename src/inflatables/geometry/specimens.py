"""What the models are verified against: specimen meshes and closed-form answers.

Specimens (meshed like a particle, through :mod:`inflatables.geometry.meshing`):

- :func:`mesh_block`: a cube [0, side]^3 for homogeneous (uniaxial) tests, its whole
  boundary tagged ``outer``; it also calibrates the spring network
  (:mod:`inflatables.models.network_modulus`);
- :func:`mesh_spherical_shell`: the eighth x, y, z >= 0 of a thick spherical shell, the
  inner surface tagged ``cavity`` so that the pressure load applies to it.

Closed form (MPa, mm; a material's own uniaxial closed form is
:func:`inflatables.materials.homogeneous.uniaxial_nominal_stress`):

- :func:`thick_sphere_pressure`: inflation of an incompressible neo-Hookean thick sphere
  (inner radius A, outer B) to the inner stretch a/A,
  p = int_a^b 2 mu (l^2 - l^-4) dr / r with l = r / (r^3 - a^3 + A^3)^(1/3).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import quad

from ..core.mesh import Mesh
from .meshing import MeshingError, gmsh_session, is_symmetry_plane, model_to_mesh, surface_points


def mesh_block(side: float = 10.0, mesh_size: float = 1.0, seed: int = 0, order: int = 1) -> Mesh:
    """A cube [0, side]^3 (mm) meshed like a particle, for material tests.

    Its whole boundary is tagged ``outer``; it has no cavity.
    """
    if not (side > 0 and mesh_size > 0 and mesh_size <= side / 2):
        raise ValueError(
            f"block side = {side!r} mm and mesh_size = {mesh_size!r} mm: need "
            "0 < mesh_size <= side/2"
        )
    try:
        with gmsh_session() as gmsh:
            model = gmsh.model
            model.add("block")
            vol = model.occ.addBox(0, 0, 0, side, side, side)
            model.occ.synchronize()
            surfaces = [t for _, t in model.getBoundary([(3, vol)], oriented=False)]
            gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size)
            gmsh.option.setNumber("Mesh.MeshSizeMin", 0.1 * mesh_size)
            gmsh.option.setNumber("Mesh.Algorithm3D", 1)
            gmsh.option.setNumber("Mesh.RandomSeed", seed + 1)
            gmsh.option.setNumber("Mesh.ElementOrder", order)
            model.mesh.generate(3)
            if order == 1:
                model.mesh.optimize("")
            groups = {"silicone": [vol], "outer": surfaces}
            info = {"mesh_size_mm": float(mesh_size), "seed": int(seed)}
            return model_to_mesh(model, groups, order, info)
    except MeshingError:
        raise
    except Exception as exc:
        raise MeshingError(f"gmsh failed to mesh a {side} mm block: {exc}") from exc


def mesh_spherical_shell(inner: float, outer: float, mesh_size: float, order: int = 2) -> Mesh:
    """The eighth x, y, z >= 0 of a spherical shell A <= |X| <= B (mm), for verification.

    The inner surface is tagged ``cavity`` (so the pressure load applies to it), the outer
    one ``outer``, the three cut planes ``symmetry``.
    """
    if not (0 < inner < outer and 0 < mesh_size <= outer - inner):
        raise ValueError(
            f"spherical shell A = {inner!r} mm, B = {outer!r} mm, mesh_size = {mesh_size!r} mm:"
            " need 0 < A < B and 0 < mesh_size <= B - A"
        )
    try:
        with gmsh_session() as gmsh:
            model, occ = gmsh.model, gmsh.model.occ
            model.add("shell")
            big = occ.addSphere(0, 0, 0, outer)
            small = occ.addSphere(0, 0, 0, inner)
            shell, _ = occ.cut([(3, big)], [(3, small)])
            box = occ.addBox(0, 0, 0, 2 * outer, 2 * outer, 2 * outer)
            part, _ = occ.intersect(shell, [(3, box)])
            occ.synchronize()
            vol = part[0][1]
            groups: dict[str, list[int]] = {"cavity": [], "outer": [], "symmetry": []}
            for _, tag in model.getBoundary([(3, vol)], oriented=False):
                if is_symmetry_plane(model, tag, 1e-6 * outer):
                    groups["symmetry"].append(tag)
                else:
                    r = float(np.linalg.norm(surface_points(model, tag), axis=1).mean())
                    groups["cavity" if abs(r - inner) < abs(r - outer) else "outer"].append(tag)
            gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size)
            gmsh.option.setNumber("Mesh.MeshSizeMin", 0.1 * mesh_size)
            gmsh.option.setNumber("Mesh.ElementOrder", order)
            gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)
            model.mesh.generate(3)
            info = {"mesh_size_mm": float(mesh_size), "seed": 0, "symmetry": "eighth"}
            return model_to_mesh(model, {"silicone": [vol], **groups}, order, info)
    except MeshingError:
        raise
    except Exception as exc:
        raise MeshingError(f"gmsh failed to mesh a spherical shell: {exc}") from exc


def thick_sphere_pressure(stretch: float, inner: float, outer: float, mu: float) -> float:
    """Cavity pressure (MPa) of a neo-Hookean thick sphere at inner stretch a/A."""
    a = stretch * inner
    c = a**3 - inner**3
    b = (outer**3 + c) ** (1 / 3)

    def lam(r):
        return r / (r**3 - c) ** (1 / 3)

    return quad(lambda r: 2 * mu * (lam(r) ** 2 - lam(r) ** -4) / r, a, b, epsrel=1e-12)[0]
