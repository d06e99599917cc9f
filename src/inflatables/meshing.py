"""gmsh builders: particle spec -> tagged tetrahedral :class:`~inflatables.mesh.Mesh`.

The silicone is the region between the outer and cavity profiles of the spec (rounded
rectangles in the (rho, z) half-plane, see :mod:`inflatables.geometry`), revolved by
2 pi about z with OpenCASCADE and meshed with gmsh's 3D Delaunay algorithm at a target
edge length. Surfaces are tagged ``cavity`` and ``outer`` by testing a point of each
against the cavity profile, and the triangles are then oriented by their tetrahedra.

Independent mesh realisations (the paper's N_r repeated runs) come from ``seed``: it
sets gmsh's random seed and rotates the revolution seam about the axis by a
seed-dependent angle, which changes the surface and volume meshes while keeping the
solid the same. The same seed and size give the same mesh.
"""

from __future__ import annotations

import contextlib
import math

import numpy as np

from .geometry import RevolvedProfile
from .mesh import TET_FLIP, Mesh, orient_faces, tet_signed_volumes

GOLDEN = (math.sqrt(5) - 1) / 2


class MeshingError(RuntimeError):
    """gmsh could not build or mesh the particle."""


@contextlib.contextmanager
def gmsh_session():
    """Initialise gmsh quietly, single-threaded, and always finalise it."""
    import gmsh

    if gmsh.isInitialized():
        raise MeshingError("gmsh is already initialised by the caller; finalise it first")
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.Verbosity", 1)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.option.setNumber("Mesh.MaxNumThreads3D", 1)
        yield gmsh
    finally:
        gmsh.finalize()


def _profile_face(occ, p: RevolvedProfile) -> int:
    """Add the rounded rectangle ``p`` in the y = 0 plane (x = rho) and return its face tag."""
    eps = 1e-9 * max(p.rho_outer, p.half_height)
    ri, ro, h = p.rho_inner, p.rho_outer, p.half_height
    co, ci = p.outer_corner, (p.inner_corner if ri > 0 else 0.0)
    # Counter-clockwise corners; each entry is (point, arc centre or None).
    path = [
        ((ri + ci, -h), None),
        ((ro - co, -h), (ro - co, -h + co) if co > 0 else None),
        ((ro, -h + co), None),
        ((ro, h - co), (ro - co, h - co) if co > 0 else None),
        ((ro - co, h), None),
        ((ri + ci, h), (ri + ci, h - ci) if ci > 0 else None),
        ((ri, h - ci), None),
        ((ri, -h + ci), (ri + ci, -h + ci) if ci > 0 else None),
    ]
    # Drop consecutive duplicate points (zero-length straight segments).
    pts: list[tuple[tuple[float, float], tuple[float, float] | None]] = []
    for xy, centre in path:
        if pts and math.dist(pts[-1][0], xy) < eps:
            pts[-1] = (pts[-1][0], pts[-1][1] or centre)
            continue
        pts.append((xy, centre))
    if math.dist(pts[0][0], pts[-1][0]) < eps:
        last = pts.pop()
        pts[-1] = (pts[-1][0], pts[-1][1] or last[1])
    tags = [occ.addPoint(x, 0.0, z) for (x, z), _ in pts]
    curves = []
    for i, (_, centre) in enumerate(pts):
        a, b = tags[i], tags[(i + 1) % len(tags)]
        if centre is None:
            curves.append(occ.addLine(a, b))
        else:
            c = occ.addPoint(centre[0], 0.0, centre[1])
            curves.append(occ.addCircleArc(a, c, b))
    loop = occ.addCurveLoop(curves)
    return occ.addPlaneSurface([loop])


def _surface_points(gmsh, tag: int) -> np.ndarray:
    """Points (K, 3) on a surface's boundary curves (their parametric midpoints).

    The middle of a surface's parameter range need not lie on the surface (a flat ring
    is parametrised over its bounding square, whose centre is in the hole), but its
    boundary curves always do.
    """
    points = []
    for _, curve in gmsh.model.getBoundary([(2, tag)], oriented=False):
        lo, hi = gmsh.model.getParametrizationBounds(1, abs(curve))
        points.append(gmsh.model.getValue(1, abs(curve), [0.5 * (lo[0] + hi[0])]))
    return np.asarray(points, dtype=float).reshape(-1, 3)


SYMMETRIES = ("full", "eighth")


def mesh_particle(
    spec, mesh_size: float = 1.0, seed: int = 0, order: int = 1, symmetry: str = "full"
) -> Mesh:
    """Mesh a particle spec; see :func:`_mesh_particle`.

    If the mesh comes out invalid (a curved 10-node tetrahedron inverted on a fillet much
    smaller than the elements, or a surface triangle gmsh's optimiser detached), it is
    made again the careful way: linear tetrahedra optimised first, then raised to second
    order and the curved elements untangled (gmsh's high-order optimiser). Valid meshes
    are never remeshed, so they stay as they were.
    """
    try:
        return _checked(_mesh_particle(spec, mesh_size, seed, order, symmetry, False))
    except _InvalidMesh:
        pass
    try:
        return _checked(_mesh_particle(spec, mesh_size, seed, order, symmetry, True))
    except _InvalidMesh as exc:
        raise MeshingError(
            f"gmsh made an invalid mesh of {spec!r} at mesh_size = {mesh_size} mm: {exc}; "
            "use a smaller mesh_size"
        ) from exc


class _InvalidMesh(Exception):
    pass


def _checked(mesh_or_error):
    if isinstance(mesh_or_error, Exception):
        raise _InvalidMesh(str(mesh_or_error))
    mesh = mesh_or_error
    if mesh.order == 2:
        from .elements import reference_gradients

        try:
            reference_gradients(mesh.nodes, mesh.tets, 2)
        except ValueError as exc:
            raise _InvalidMesh(str(exc)) from None
    return mesh


def _mesh_particle(spec, mesh_size, seed, order, symmetry, robust):
    """Mesh a particle spec (``TypeI`` or any spec with outer/cavity profiles).

    Parameters
    ----------
    spec : particle specification with ``outer_profile()`` and ``cavity_profile()``.
    mesh_size : target tetrahedron edge length (mm), ``0 < mesh_size <= H/2``.
    seed : integer >= 0 selecting an independent mesh realisation.
    order : 1 (4-node tetrahedra) or 2 (10-node tetrahedra with curved faces).
    symmetry : ``"full"`` or ``"eighth"``: the part x >= 0, y >= 0, z >= 0, whose
        symmetry planes are tagged (the mirror planes of a type I particle between
        plates moving along x). The eighth ignores the seam rotation of ``seed``.
    """
    if not (isinstance(mesh_size, (int, float)) and math.isfinite(mesh_size) and mesh_size > 0):
        raise ValueError(f"mesh_size = {mesh_size!r} mm: must be a length > 0 mm")
    limit = min(spec.thickness * 4, spec.height / 2)
    if mesh_size > limit:
        raise ValueError(
            f"mesh_size = {mesh_size:g} mm: too coarse for this particle, allowed "
            f"0 < mesh_size <= {limit:g} mm"
        )
    if mesh_size < spec.thickness / 40:
        raise ValueError(
            f"mesh_size = {mesh_size:g} mm: too fine (more than 40 elements through the wall); "
            f"allowed >= {spec.thickness / 40:g} mm"
        )
    if not (isinstance(seed, (int, np.integer)) and seed >= 0):
        raise ValueError(f"seed = {seed!r}: must be an integer >= 0")
    if order not in (1, 2):
        raise ValueError(f"order = {order!r}: allowed values are 1 and 2")
    if symmetry not in SYMMETRIES:
        raise ValueError(f"symmetry = {symmetry!r}: allowed values are {', '.join(SYMMETRIES)}")
    outer, cavity = spec.outer_profile(), spec.cavity_profile()
    eighth = symmetry == "eighth"
    angle = 0.0 if eighth else 2 * math.pi * ((seed * GOLDEN) % 1.0)
    scale = max(outer.rho_outer, outer.half_height)
    tol = 1e-6 * scale
    try:
        with gmsh_session() as gmsh:
            occ = gmsh.model.occ
            gmsh.model.add("particle")
            solid_face = _profile_face(occ, outer)
            hole_face = _profile_face(occ, cavity)
            cut, _ = occ.cut([(2, solid_face)], [(2, hole_face)])
            if eighth:
                upper = occ.addRectangle(0, 0, 0, 1.5 * outer.rho_outer, 1.5 * outer.half_height)
                occ.rotate([(2, upper)], 0, 0, 0, 1, 0, 0, math.pi / 2)  # into the xz-plane
                cut, _ = occ.intersect(cut, [(2, upper)])
            if angle:
                occ.rotate(cut, 0, 0, 0, 0, 0, 1, angle)
            revolved = occ.revolve(cut, 0, 0, 0, 0, 0, 1, math.pi / 2 if eighth else 2 * math.pi)
            occ.synchronize()
            volumes = [tag for dim, tag in revolved if dim == 3]
            if len(volumes) != 1:
                raise MeshingError(f"revolving the profile gave {len(volumes)} volumes, not 1")
            surfaces = [t for _, t in gmsh.model.getBoundary([(3, volumes[0])], oriented=False)]
            samples = cavity.outline()
            groups: dict[str, list[int]] = {"cavity": [], "outer": [], "symmetry": []}
            for tag in surfaces:
                lo = np.array(gmsh.model.getBoundingBox(2, tag))
                extent = lo[3:] - lo[:3]
                if np.any((extent < tol) & (np.abs(lo[:3]) < tol)):
                    groups["symmetry"].append(tag)
                    continue
                pts = _surface_points(gmsh, tag)
                rho = np.hypot(pts[:, 0], pts[:, 1])
                d = np.hypot(samples[None, :, 0] - rho[:, None], samples[None, :, 1] - pts[:, 2:3])
                groups["cavity" if d.min(axis=1).max() < 1e-3 * scale else "outer"].append(tag)
            if not groups["cavity"] or not groups["outer"]:
                raise MeshingError("could not identify the cavity and outer surfaces")
            if eighth and len(groups["symmetry"]) < 3:
                raise MeshingError("could not identify the three symmetry planes")
            gmsh.model.addPhysicalGroup(3, volumes, name="silicone")
            for name, tags in groups.items():
                if tags:
                    gmsh.model.addPhysicalGroup(2, tags, name=name)
            gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size)
            gmsh.option.setNumber("Mesh.MeshSizeMin", 0.1 * mesh_size)
            gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
            gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 1)
            gmsh.option.setNumber("Mesh.Algorithm3D", 1)  # Delaunay
            gmsh.option.setNumber("Mesh.RandomSeed", seed + 1)
            gmsh.option.setNumber("Mesh.ElementOrder", 1 if robust else order)
            gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)  # mid-edge nodes on the geometry
            gmsh.model.mesh.generate(3)
            gmsh.model.mesh.optimize("")
            if robust and order == 2:
                gmsh.model.mesh.setOrder(2)
                gmsh.model.mesh.optimize("HighOrder")
            node_tags, coords, _ = gmsh.model.mesh.getNodes()
            tet_type, tri_type = (4, 2) if order == 1 else (11, 9)
            tet_types, _, tet_nodes = gmsh.model.mesh.getElements(3, volumes[0])
            if len(tet_types) != 1 or tet_types[0] != tet_type:
                raise MeshingError(f"expected tetrahedra of type {tet_type}, got {tet_types}")
            tri = {}
            for name, tags in groups.items():
                blocks = [np.empty((0, 3 * order), dtype=np.uint64)]
                for tag in tags:
                    types, _, nodes = gmsh.model.mesh.getElements(2, tag)
                    blocks += [
                        n.reshape(-1, 3 * order) for t, n in zip(types, nodes, strict=True)
                        if t == tri_type
                    ]  # fmt: skip
                tri[name] = np.concatenate(blocks)
            version = gmsh.__version__
    except MeshingError:
        raise
    except Exception as exc:  # gmsh raises plain Exception with its log message
        raise MeshingError(
            f"gmsh failed to mesh the particle ({spec!r}, mesh_size={mesh_size} mm): {exc}"
        ) from exc

    info = {
        "mesh_size_mm": float(mesh_size),
        "seed": int(seed),
        "gmsh": version,
        "order": order,
        "symmetry": symmetry,
    }
    try:
        return _assemble(node_tags, coords, tet_nodes[0], tri["cavity"], tri["outer"], info,
                         symmetry_tri=tri["symmetry"])  # fmt: skip
    except ValueError as exc:  # e.g. a surface triangle that is no tetrahedron's face
        return exc


def _assemble(node_tags, coords, tet_nodes, cavity_tri, outer_tri, info, symmetry_tri=None) -> Mesh:
    """gmsh arrays -> :class:`Mesh`: renumber used nodes, orient tets and faces, check."""
    per_cell = 10 if info.get("order", 1) == 2 else 4
    tets_g = np.asarray(tet_nodes, dtype=np.int64).reshape(-1, per_cell)
    used = np.unique(tets_g)
    top = int(node_tags.max()) + 1
    lookup = np.full(top, -1, dtype=np.int64)
    lookup[node_tags.astype(np.int64)] = np.arange(len(node_tags))
    xyz = coords.reshape(-1, 3)[lookup[used]]
    renumber = np.full(top, -1, dtype=np.int64)
    renumber[used] = np.arange(len(used))
    tets = renumber[tets_g]
    negative = tet_signed_volumes(xyz, tets[:, :4]) < 0
    tets[negative] = tets[negative][:, TET_FLIP[per_cell]]

    def faces(tri):
        return renumber[np.asarray(tri, dtype=np.int64)]

    cav = orient_faces(xyz, tets, faces(cavity_tri), into_solid=True)
    out = orient_faces(xyz, tets, faces(outer_tri), into_solid=False)
    sym = np.empty((0, cav.shape[1]), dtype=np.int64)
    if symmetry_tri is not None and len(symmetry_tri):
        sym = orient_faces(xyz, tets, faces(symmetry_tri), into_solid=False)
    mesh = Mesh(
        nodes=xyz, tets=tets, cavity_faces=cav, outer_faces=out, info=info, symmetry_faces=sym
    )
    try:
        mesh.check()
    except ValueError as exc:
        raise MeshingError(f"gmsh produced an invalid mesh: {exc}") from exc
    return mesh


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
            occ = gmsh.model.occ
            gmsh.model.add("block")
            vol = occ.addBox(0, 0, 0, side, side, side)
            occ.synchronize()
            surfaces = [t for _, t in gmsh.model.getBoundary([(3, vol)], oriented=False)]
            gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size)
            gmsh.option.setNumber("Mesh.MeshSizeMin", 0.1 * mesh_size)
            gmsh.option.setNumber("Mesh.Algorithm3D", 1)
            gmsh.option.setNumber("Mesh.RandomSeed", seed + 1)
            gmsh.option.setNumber("Mesh.ElementOrder", order)
            gmsh.model.mesh.generate(3)
            if order == 1:
                gmsh.model.mesh.optimize("")
            node_tags, coords, _ = gmsh.model.mesh.getNodes()
            _, _, tet_nodes = gmsh.model.mesh.getElements(3, vol)
            tri_type = 2 if order == 1 else 9
            tris = []
            for tag in surfaces:
                types, _, nodes = gmsh.model.mesh.getElements(2, tag)
                tris += [
                    n.reshape(-1, 3 * order) for t, n in zip(types, nodes, strict=True)
                    if t == tri_type
                ]  # fmt: skip
    except Exception as exc:
        raise MeshingError(f"gmsh failed to mesh a {side} mm block: {exc}") from exc
    return _assemble(
        node_tags,
        coords,
        tet_nodes[0],
        np.empty((0, 3 * order), dtype=np.int64),
        np.concatenate(tris),
        {"mesh_size_mm": float(mesh_size), "seed": int(seed), "order": order},
    )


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
    tol = 1e-6 * outer
    try:
        with gmsh_session() as gmsh:
            occ = gmsh.model.occ
            gmsh.model.add("shell")
            big = occ.addSphere(0, 0, 0, outer)
            small = occ.addSphere(0, 0, 0, inner)
            shell, _ = occ.cut([(3, big)], [(3, small)])
            box = occ.addBox(0, 0, 0, 2 * outer, 2 * outer, 2 * outer)
            part, _ = occ.intersect(shell, [(3, box)])
            occ.synchronize()
            vol = part[0][1]
            groups: dict[str, list[int]] = {"cavity": [], "outer": [], "symmetry": []}
            for _, tag in gmsh.model.getBoundary([(3, vol)], oriented=False):
                lo = np.array(gmsh.model.getBoundingBox(2, tag))
                if np.any((lo[3:] - lo[:3] < tol) & (np.abs(lo[:3]) < tol)):
                    groups["symmetry"].append(tag)
                else:
                    r = float(np.linalg.norm(_surface_points(gmsh, tag), axis=1).mean())
                    groups["cavity" if abs(r - inner) < abs(r - outer) else "outer"].append(tag)
            gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size)
            gmsh.option.setNumber("Mesh.MeshSizeMin", 0.1 * mesh_size)
            gmsh.option.setNumber("Mesh.ElementOrder", order)
            gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)
            gmsh.model.mesh.generate(3)
            node_tags, coords, _ = gmsh.model.mesh.getNodes()
            _, _, tet_nodes = gmsh.model.mesh.getElements(3, vol)
            tri_type = 2 if order == 1 else 9
            tri = {}
            for name, tags in groups.items():
                blocks = [np.empty((0, 3 * order), dtype=np.uint64)]
                for tag in tags:
                    types, _, nodes = gmsh.model.mesh.getElements(2, tag)
                    blocks += [
                        n.reshape(-1, 3 * order) for t, n in zip(types, nodes, strict=True)
                        if t == tri_type
                    ]  # fmt: skip
                tri[name] = np.concatenate(blocks)
    except Exception as exc:
        raise MeshingError(f"gmsh failed to mesh a spherical shell: {exc}") from exc
    return _assemble(
        node_tags, coords, tet_nodes[0], tri["cavity"], tri["outer"],
        {"mesh_size_mm": float(mesh_size), "seed": 0, "order": order, "symmetry": "eighth"},
        symmetry_tri=tri["symmetry"],
    )  # fmt: skip
