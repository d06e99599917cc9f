"""gmsh: particle spec -> tagged gmsh model -> :class:`~inflatables.core.mesh.Mesh`.

Two steps, as in dolfinx's gmsh demos:

1. a builder, :func:`build_particle`, adds the particle's solid to a gmsh model and
   returns its physical groups by name (``silicone``; surfaces ``cavity``, ``outer``
   and, for an eighth, ``symmetry``). The silicone is the region between the outer and
   cavity profiles of the spec (rounded rectangles in the (rho, z) half-plane, see
   :mod:`inflatables.geometry`), revolved about z with OpenCASCADE. Surfaces are tagged
   ``cavity`` or ``outer`` by testing points of their boundary against the cavity
   profile;
2. :func:`generate` meshes the model with gmsh's 3D Delaunay algorithm at a target edge
   length, and :func:`model_to_mesh` converts it: nodes, the tetrahedra of the solid and
   the triangles of each surface group, renumbered and oriented by their tetrahedra.

:func:`mesh_particle` runs both in a gmsh session. Independent mesh realisations (the
paper's N_r repeated runs) come from ``seed``: it sets gmsh's random seed and rotates
the revolution seam about the axis by a seed-dependent angle, which changes the surface
and volume meshes while keeping the solid the same. The same seed and size give the
same mesh. Errors are raised, never returned.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
from typing import Any

import numpy as np

from ..core.contracts import ParticleSpec
from ..core.mesh import TET_FLIP, Mesh, orient_faces, tet_signed_volumes
from .particles import RevolvedProfile

GOLDEN = (math.sqrt(5) - 1) / 2
#: The ``gmsh.model`` API (a module of functions, untyped).
GmshModel = Any
SYMMETRIES = ("full", "eighth")
#: gmsh element types: tetrahedra and triangles of order 1 and 2.
TET_TYPE, TRI_TYPE = {1: 4, 2: 11}, {1: 2, 2: 9}


class MeshingError(RuntimeError):
    """gmsh could not build or mesh the particle."""


class InvalidMeshError(MeshingError):
    """gmsh made a mesh that is not a valid solid (an inverted curved tetrahedron, a
    surface triangle that belongs to no tetrahedron, surfaces that do not close)."""


@contextlib.contextmanager
def gmsh_session():
    """Initialise gmsh quietly, single-threaded, and always finalise it."""
    import gmsh

    if gmsh.isInitialized():
        raise MeshingError("gmsh is already initialised by the caller; finalise it first")
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    # gmsh's initialize replaces the handlers in C (SIGTERM then kills the process at once,
    # leaving its output folder's lock and temporaries): put ours back for the session, so
    # that Ctrl-C and SIGTERM are a request the run honours (inflatables.interrupts)
    _restore(handlers)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.Verbosity", 1)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.option.setNumber("Mesh.MaxNumThreads3D", 1)
        yield gmsh
    finally:
        gmsh.finalize()
        _restore(handlers)  # gmsh resets them in C; put ours back


def _restore(handlers: dict) -> None:
    for sig, handler in handlers.items():
        try:
            signal.signal(sig, handler if handler is not None else signal.SIG_DFL)
        except ValueError:  # not the main thread: signals are not ours to set
            pass


# -- 1. the builder ---------------------------------------------------------------------


def profile_face(occ, p: RevolvedProfile) -> int:
    """Add the rounded rectangle ``p`` in the y = 0 plane (x = rho) and return its face tag."""
    eps = 1e-9 * max(p.rho_outer, p.half_height)
    ri, ro, h = p.rho_inner, p.rho_outer, p.half_height
    co, ci = p.outer_corner, (p.inner_corner if ri > 0 else 0.0)
    coz = p.outer_corner_axial if co > 0 else 0.0
    # Counter-clockwise corners; each entry is (point, arc centre or None): the arc to
    # the next point, a quarter circle or (outer corners of unequal semi-axes) ellipse.
    path = [
        ((ri + ci, -h), None),
        ((ro - co, -h), (ro - co, -h + coz) if co > 0 else None),
        ((ro, -h + coz), None),
        ((ro, h - coz), (ro - co, h - coz) if co > 0 else None),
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
    for i, (start, centre) in enumerate(pts):
        a, b = tags[i], tags[(i + 1) % len(tags)]
        if centre is None:
            curves.append(occ.addLine(a, b))
            continue
        c = occ.addPoint(centre[0], 0.0, centre[1])
        end = pts[(i + 1) % len(pts)][0]
        ends = (math.dist(start, centre), math.dist(end, centre))
        if abs(ends[0] - ends[1]) <= eps:
            curves.append(occ.addCircleArc(a, c, b))
        else:  # an ellipse: its major axis through the farther end point
            major = a if ends[0] > ends[1] else b
            curves.append(occ.addEllipseArc(a, c, major, b))
    loop = occ.addCurveLoop(curves)
    return occ.addPlaneSurface([loop])


def surface_points(model: GmshModel, tag: int) -> np.ndarray:
    """Points (K, 3) on a surface's boundary curves (their parametric midpoints).

    The middle of a surface's parameter range need not lie on the surface (a flat ring
    is parametrised over its bounding square, whose centre is in the hole), but its
    boundary curves always do.
    """
    points = []
    for _, curve in model.getBoundary([(2, tag)], oriented=False):
        lo, hi = model.getParametrizationBounds(1, abs(curve))
        points.append(model.getValue(1, abs(curve), [0.5 * (lo[0] + hi[0])]))
    return np.asarray(points, dtype=float).reshape(-1, 3)


def is_symmetry_plane(model: GmshModel, tag: int, tol: float) -> bool:
    """Whether surface ``tag`` lies in one of the planes x = 0, y = 0 or z = 0."""
    box = np.array(model.getBoundingBox(2, tag))
    return bool(np.any((box[3:] - box[:3] < tol) & (np.abs(box[:3]) < tol)))


def tag_groups(model: GmshModel, volume: int, groups: dict[str, list[int]]) -> dict[str, list[int]]:
    """Add the physical groups (the solid ``silicone`` and each named surface group)."""
    model.addPhysicalGroup(3, [volume], name="silicone")
    for name, tags in groups.items():
        if tags:
            model.addPhysicalGroup(2, tags, name=name)
    return {"silicone": [volume], **groups}


def build_particle(
    model: GmshModel, spec: ParticleSpec, seed: int = 0, symmetry: str = "full"
) -> dict[str, list[int]]:
    """Add the particle ``spec`` (outer and cavity profiles) to the gmsh ``model``.

    ``symmetry="eighth"`` keeps the part x, y, z >= 0 (the mirror planes of a particle
    between plates moving along x) and ignores the seam rotation of ``seed``. Returns the
    physical groups by name: ``silicone`` (the volume), ``cavity``, ``outer`` and
    ``symmetry`` (surface tags).
    """
    outer, cavity = spec.outer_profile(), spec.cavity_profile()
    eighth = symmetry == "eighth"
    angle = 0.0 if eighth else 2 * math.pi * ((seed * GOLDEN) % 1.0)
    scale = max(outer.rho_outer, outer.half_height)
    occ = model.occ
    model.add("particle")
    solid_face = profile_face(occ, outer)
    hole_face = profile_face(occ, cavity)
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
    samples = cavity.outline()
    groups: dict[str, list[int]] = {"cavity": [], "outer": [], "symmetry": []}
    for _, tag in model.getBoundary([(3, volumes[0])], oriented=False):
        if is_symmetry_plane(model, tag, 1e-6 * scale):
            groups["symmetry"].append(tag)
            continue
        pts = surface_points(model, tag)
        rho = np.hypot(pts[:, 0], pts[:, 1])
        d = np.hypot(samples[None, :, 0] - rho[:, None], samples[None, :, 1] - pts[:, 2:3])
        groups["cavity" if d.min(axis=1).max() < 1e-3 * scale else "outer"].append(tag)
    if not groups["cavity"] or not groups["outer"]:
        raise MeshingError("could not identify the cavity and outer surfaces")
    if eighth and len(groups["symmetry"]) < 3:
        raise MeshingError("could not identify the three symmetry planes")
    return tag_groups(model, volumes[0], groups)


# -- 2. meshing and conversion ----------------------------------------------------------


def generate(
    model: GmshModel, mesh_size: float, seed: int = 0, order: int = 1, robust: bool = False
) -> None:
    """Mesh ``model`` in 3D at the target edge length ``mesh_size`` (mm).

    ``robust``: linear tetrahedra are made and optimised first, then raised to second
    order and the curved elements untangled (gmsh's high-order optimiser): the way to a
    valid 10-node mesh when a fillet is much smaller than the elements.
    """
    import gmsh

    gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size)
    gmsh.option.setNumber("Mesh.MeshSizeMin", 0.1 * mesh_size)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 1)
    gmsh.option.setNumber("Mesh.Algorithm3D", 1)  # Delaunay
    gmsh.option.setNumber("Mesh.RandomSeed", seed + 1)
    gmsh.option.setNumber("Mesh.ElementOrder", 1 if robust else order)
    gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)  # mid-edge nodes on the geometry
    model.mesh.generate(3)
    model.mesh.optimize("")
    if robust and order == 2:
        model.mesh.setOrder(2)
        model.mesh.optimize("HighOrder")


def _triangles(model: GmshModel, tags: list[int], order: int) -> np.ndarray:
    """The triangles (T, 3 order) of surfaces ``tags``, as gmsh node tags."""
    blocks = [np.empty((0, 3 * order), dtype=np.uint64)]
    for tag in tags:
        types, _, nodes = model.mesh.getElements(2, tag)
        blocks += [
            n.reshape(-1, 3 * order)
            for t, n in zip(types, nodes, strict=True)
            if t == TRI_TYPE[order]
        ]
    return np.concatenate(blocks)


def model_to_mesh(model: GmshModel, groups: dict[str, list[int]], order: int, info: dict) -> Mesh:
    """Convert the meshed gmsh ``model`` to a :class:`Mesh`: the tetrahedra of the
    ``silicone`` group and the triangles of the ``cavity``, ``outer`` and ``symmetry``
    groups. Raises :class:`InvalidMeshError` if they do not make a valid solid."""
    node_tags, coords, _ = model.mesh.getNodes()
    (volume,) = groups["silicone"]
    tet_types, _, tet_nodes = model.mesh.getElements(3, volume)
    if len(tet_types) != 1 or tet_types[0] != TET_TYPE[order]:
        raise MeshingError(f"expected tetrahedra of type {TET_TYPE[order]}, got {tet_types}")
    triangles = {
        name: _triangles(model, groups.get(name, []), order)
        for name in ("cavity", "outer", "symmetry")
    }
    return assemble(node_tags, coords, tet_nodes[0], triangles, {**info, "order": order})


def assemble(node_tags, coords, tet_nodes, triangles: dict[str, np.ndarray], info) -> Mesh:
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

    def faces(name: str, into_solid: bool) -> np.ndarray:
        tri = renumber[np.asarray(triangles[name], dtype=np.int64)]
        if not len(tri):
            return np.empty((0, 3 if per_cell == 4 else 6), dtype=np.int64)
        return orient_faces(xyz, tets, tri, into_solid=into_solid)

    try:
        mesh = Mesh(
            nodes=xyz, tets=tets, cavity_faces=faces("cavity", True),
            outer_faces=faces("outer", False), info=info,
            symmetry_faces=faces("symmetry", False),
        )  # fmt: skip
        mesh.check()
    except ValueError as exc:
        raise InvalidMeshError(f"gmsh produced an invalid mesh: {exc}") from exc
    if mesh.order == 2:
        from ..core.elements import reference_gradients

        try:
            reference_gradients(mesh.nodes, mesh.tets, 2)
        except ValueError as exc:
            raise InvalidMeshError(f"gmsh produced an invalid mesh: {exc}") from None
    return mesh


def check_mesh_options(
    spec: ParticleSpec, mesh_size: float, seed: int, order: int, symmetry: str
) -> None:
    """Raise ValueError naming the option unless a particle can be meshed this way."""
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


def mesh_particle(
    spec: ParticleSpec,
    mesh_size: float = 1.0,
    seed: int = 0,
    order: int = 1,
    symmetry: str = "full",
) -> Mesh:
    """Mesh a particle spec (anything with ``outer_profile()`` and ``cavity_profile()``).

    Parameters
    ----------
    mesh_size : target tetrahedron edge length (mm), ``t/40 <= mesh_size <= min(4t, H/2)``.
    seed : integer >= 0 selecting an independent mesh realisation.
    order : 1 (4-node tetrahedra) or 2 (10-node tetrahedra with curved faces).
    symmetry : ``"full"`` or ``"eighth"`` (see :func:`build_particle`).

    If the mesh comes out invalid (a curved 10-node tetrahedron inverted on a fillet much
    smaller than the elements, or a surface triangle gmsh's optimiser detached), it is
    made again the careful way (:func:`generate` with ``robust=True``). Valid meshes are
    never remeshed, so they stay as they were.
    """
    check_mesh_options(spec, mesh_size, seed, order, symmetry)
    return apart(_mesh_particle, spec, mesh_size, seed, order, symmetry)


def apart(fn, *args):
    """``fn(*args)`` in a forked child process, its result (or exception) sent back.

    gmsh aborts the whole process on some internal errors (a C++ exception in its
    high-order optimiser, "Failed to reach critical value in pass 1 for measure(s):
    ScaledJac", measured on a type II disc of H/t = 3.2), which no ``try`` can catch: a
    sweep's worker died with it and its designs were lost. In a child, the abort becomes
    a :class:`MeshingError` with gmsh's last words. The mesh is the same (the same calls,
    its arrays pickled back). Where fork is not available, runs in this process."""
    if not hasattr(os, "fork"):  # pragma: no cover - not on Linux or macOS
        return fn(*args)
    import pickle
    import tempfile

    with tempfile.TemporaryFile() as err:
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: compute, send, and leave without Python's exit handlers
            try:
                os.close(read)
                from .. import interrupts

                interrupts.worker_init()
                import faulthandler

                faulthandler.disable()  # an abort's last words are gmsh's, not a dump
                os.dup2(err.fileno(), 2)
                try:
                    payload = (True, fn(*args))
                except BaseException as exc:  # sent back to be raised there
                    payload = (False, exc)
                try:
                    data = pickle.dumps(payload)
                except Exception:  # an exception that does not pickle: its message
                    data = pickle.dumps((False, MeshingError(str(payload[1]))))
                with os.fdopen(write, "wb") as pipe:
                    pipe.write(data)
            finally:
                os._exit(0)
        os.close(write)
        with os.fdopen(read, "rb") as pipe:
            data = pipe.read()
        _, status = os.waitpid(pid, 0)
        if not data:
            err.seek(0)
            words = " ".join(err.read().decode(errors="replace").split()[-40:])
            code = (f"signal {os.WTERMSIG(status)}" if os.WIFSIGNALED(status)
                    else f"exit code {os.WEXITSTATUS(status)}")  # fmt: skip
            raise MeshingError(f"gmsh aborted while meshing ({code}): {words or 'no message'}")
    ok, value = pickle.loads(data)
    if ok:
        return value
    raise value


def _mesh_particle(spec: ParticleSpec, mesh_size: float, seed: int, order: int,
                   symmetry: str) -> Mesh:  # fmt: skip
    """:func:`mesh_particle`'s work, in the child process."""
    last: InvalidMeshError | None = None
    for robust in (False, True):
        try:
            with gmsh_session() as gmsh:
                groups = build_particle(gmsh.model, spec, seed, symmetry)
                generate(gmsh.model, mesh_size, seed, order, robust)
                info = {"mesh_size_mm": float(mesh_size), "seed": int(seed),
                        "gmsh": gmsh.__version__, "order": order, "symmetry": symmetry}  # fmt: skip
                return model_to_mesh(gmsh.model, groups, order, info)
        except InvalidMeshError as exc:
            last = exc
        except MeshingError:
            raise
        except Exception as exc:  # gmsh raises plain Exception with its log message
            raise MeshingError(
                f"gmsh failed to mesh the particle ({spec!r}, mesh_size={mesh_size} mm): {exc}"
            ) from exc
    raise MeshingError(
        f"gmsh made an invalid mesh of {spec!r} at mesh_size = {mesh_size} mm: {last}; "
        "use a smaller mesh_size"
    ) from last
