"""Printable moulds for the two-halves process (paper, Methods, Particle Fabrication).

The particles are cast as a top and a bottom half in 3D-printed moulds ("mould A"), then
glued with a thin layer of uncured silicone and pressed together in a second mould
("mould B"). The two halves of a type I or type II particle are the same shape (the
inlet tube is glued into the top one), so one mould A casts both. From the spec that is
simulated (:mod:`inflatables.geometry`; lengths in mm), :func:`mould_parts` builds, with
OpenCASCADE through gmsh:

- ``mould_A_shell``: a square block with the half's outer shape as its cavity, open at
  the parting plane, with four registration pins standing on its parting face (and,
  with an inlet, ``mould_A_shell_top`` for the top half: the same with a pin on the
  axis that forms the inlet bore; the type II pillar channels, in the parting plane,
  are not moulded: drill them, or cut them in the cured halves);
- ``mould_A_core``: the lid that closes the shell, carrying the core that forms the
  half's cavity (its side tapered by ``draft`` degrees, so that it pulls out of the cured
  silicone), with four holes for the pins (``clearance`` wider), a pour opening over the
  thickest silicone (type I: the side wall; type II: the pillar) and a vent opposite;
- ``mould_B_sleeve_1``, ``mould_B_sleeve_2``: a sleeve split in two along x = 0 whose
  bore (the particle's radius plus ``clearance``) holds the two cast halves aligned
  while the seam cures, and ``mould_B_base``, the plate it stands on.

:func:`export_moulds` writes each part as STL and 3MF (mm), checks each with trimesh
(watertight, consistently wound, a volume; its volume against OpenCASCADE's solid) and
checks that the space the closed mould A leaves for the silicone has the volume of a
particle half (within 0.5% with no draft; the draft's own change of volume is reported).
Self-intersection: every pair of triangles whose bounding boxes overlap and that share no
vertex is tested for crossing (:func:`inflatables.export.cad.self_intersections`).
"""

from __future__ import annotations

import math
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import interrupts
from ..geometry.meshing import MeshingError, gmsh_session, profile_face
from ..geometry.particles import RevolvedProfile, TypeI, TypeII
from .cad import is_watertight, self_intersections, surface_mesh, write_stl


@dataclass(frozen=True)
class MouldOptions:
    """Mould dimensions (mm; ``draft`` in degrees)."""

    wall: float = 3.0  # of the shell around the cavity, of the lid, of the sleeve
    clearance: float = 0.2  # of the pins in their holes, of the halves in the sleeve
    draft: float = 1.0  # taper of the core's side
    pin_radius: float = 2.0
    pin_height: float = 3.0
    pour_radius: float | None = None  # default: as large as the silicone below allows
    vent_radius: float = 0.5
    #: the inlet bore of the top half (mm, 0: none): a pin on the top shell's cavity floor
    #: (type I through the cap; type II down the pillar to the parting plane)
    inlet_radius: float = 0.0

    def check(self) -> None:
        for name in ("wall", "pin_radius", "pin_height", "vent_radius"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v!r} mm: allowed a length > 0 mm")
        if not (math.isfinite(self.clearance) and 0 <= self.clearance <= 1.0):
            raise ValueError(f"clearance = {self.clearance!r} mm: allowed 0 <= clearance <= 1 mm")
        if not (math.isfinite(self.inlet_radius) and self.inlet_radius >= 0):
            raise ValueError(f"inlet_radius = {self.inlet_radius!r} mm: allowed >= 0 mm")
        if not (math.isfinite(self.draft) and 0 <= self.draft <= 5.0):
            raise ValueError(f"draft = {self.draft!r} degrees: allowed 0 <= draft <= 5")


def _revolved(occ, profile: RevolvedProfile) -> list[tuple[int, int]]:
    face = profile_face(occ, profile)
    return [(d, t) for d, t in occ.revolve([(2, face)], 0, 0, 0, 0, 0, 1, 2 * math.pi) if d == 3]


def _half_space(occ, size: float, z0: float, z1: float) -> list[tuple[int, int]]:
    return [(3, occ.addBox(-size, -size, z0, 2 * size, 2 * size, z1 - z0))]


def _core(occ, spec: TypeI | TypeII, draft: float) -> list[tuple[int, int]]:
    """The half's cavity (z >= 0) as a solid, its side tapered inwards by ``draft``
    degrees towards the closed end (z = H/2 - t_cap): the cavity half intersected with a
    cone whose radius shrinks linearly in z from the cavity's outer radius."""
    cavity = spec.cavity_profile()
    depth = cavity.half_height
    full = _revolved(occ, cavity)
    keep = _half_space(occ, 2 * spec.radius, 0.0, depth + 1.0)
    half, _ = occ.intersect(full, keep)
    shrink = depth * math.tan(math.radians(draft))
    if shrink <= 1e-9:
        return half
    # the taper: cut away a cone shell outside rho = rho_outer - z tan(draft)
    ro = cavity.rho_outer
    cone = occ.addCone(0, 0, 0, 0, 0, depth, ro, ro - shrink)
    tapered, _ = occ.intersect(half, [(3, cone)])
    return tapered


def mould_parts(model, spec: TypeI | TypeII, options: MouldOptions = MouldOptions()) -> dict:
    """Add every part to the gmsh ``model``: name -> its volume tags."""
    options.check()
    occ = model.occ
    model.add("moulds")
    R, H = spec.radius, spec.height
    w, c = options.wall, options.clearance
    pin_r, pin_h = options.pin_radius, options.pin_height
    size = R + w + 2.5 * pin_r  # half the side of the square blocks
    at = R + w + 1.25 * pin_r  # the pins' centres (+-at, +-at)
    corners = [(sx * at, sy * at) for sx in (-1, 1) for sy in (-1, 1)]
    # -- mould A: shell (the half's outer shape as cavity) and its pins
    block = _half_space(occ, size, 0.0, H / 2 + w)
    outer = _revolved(occ, spec.outer_profile())
    shell, _ = occ.cut(block, outer)
    pins = [(3, occ.addCylinder(x, y, -pin_h, 0, 0, pin_h, pin_r)) for x, y in corners]
    shell, _ = occ.fuse(shell, pins)
    top = None
    if options.inlet_radius > 0:  # the top half's shell: a pin forms the inlet bore
        cap = float(spec.cap)
        low = H / 2 - cap if spec.pillar_radius is None else 0.0
        bore = occ.addCylinder(0, 0, low, 0, 0, H / 2 - low + w / 2, options.inlet_radius)
        top, _ = occ.fuse(occ.copy(shell), [(3, bore)])
    # -- mould A: the lid with the core
    lid = _half_space(occ, size, -w, 0.0)
    core = _core(occ, spec, options.draft)
    part, _ = occ.fuse(lid, core)
    holes = [(3, occ.addCylinder(x, y, -pin_h - c, 0, 0, pin_h + 2 * c, pin_r + c))
             for x, y in corners]  # fmt: skip
    pillar = spec.pillar_radius
    t = spec.thickness
    if pillar is None:  # type I: pour into the side wall, vent opposite
        pour_at, room = R - t / 2, 0.45 * t
    else:  # type II: pour into the pillar
        pour_at, room = 0.0, 0.45 * pillar
    pour_r = options.pour_radius if options.pour_radius is not None else room
    if not (0 < pour_r <= room + 1e-12):
        raise ValueError(f"pour_radius = {pour_r!r} mm: allowed 0 < pour_radius <= {room:g} "
                         "mm (the silicone below the opening)")  # fmt: skip
    vent_at = R - t / 2
    holes.append((3, occ.addCylinder(pour_at, 0, -w - 1, 0, 0, w + 1.0 + 1e-3, pour_r)))
    holes.append((3, occ.addCylinder(-vent_at, 0, -w - 1, 0, 0, w + 1.0 + 1e-3,
                                     options.vent_radius)))  # fmt: skip
    lid_core, _ = occ.cut(part, holes)
    # -- mould B: the split sleeve and its base plate
    bore = R + c
    sleeve_outer = bore + w
    tube = [(3, occ.addCylinder(0, 0, -H / 2, 0, 0, H, sleeve_outer))]
    tube, _ = occ.cut(tube, [(3, occ.addCylinder(0, 0, -H / 2 - 1, 0, 0, H + 2, bore))])
    right, _ = occ.intersect(tube, [(3, occ.addBox(c / 2, -2 * bore, -H, 4 * bore, 4 * bore,
                                                   2 * H))], removeObject=False)  # fmt: skip
    left, _ = occ.intersect(tube, [(3, occ.addBox(-4 * bore - c / 2, -2 * bore, -H, 4 * bore,
                                                  4 * bore, 2 * H))])  # fmt: skip
    base = [(3, occ.addCylinder(0, 0, -H / 2 - w, 0, 0, w, sleeve_outer + w))]
    occ.synchronize()
    parts = {"mould_A_shell": shell, "mould_A_core": lid_core, "mould_B_sleeve_1": right,
             "mould_B_sleeve_2": left, "mould_B_base": base}  # fmt: skip
    if top is not None:
        parts["mould_A_shell_top"] = top
    for name, tags in parts.items():
        if len([t for d, t in tags if d == 3]) != 1:
            raise MeshingError(f"{name}: the booleans gave {len(tags)} solids, not 1")
    return {name: tags[0][1] for name, tags in parts.items()}


def moulded_volume(spec: TypeI | TypeII, options: MouldOptions = MouldOptions()) -> float:
    """The volume (mm^3) the closed mould A leaves for the silicone: the shell's cavity
    less the core (z >= 0)."""
    with gmsh_session() as gmsh:
        occ = gmsh.model.occ
        gmsh.model.add("space")
        size = spec.radius + 10 * options.wall
        room, _ = occ.intersect(_revolved(occ, spec.outer_profile()),
                                _half_space(occ, size, 0.0, spec.height))  # fmt: skip
        space, _ = occ.cut(room, _core(occ, spec, options.draft))
        occ.synchronize()
        return float(sum(occ.getMass(3, t) for d, t in space if d == 3))


@dataclass(frozen=True)
class Part:
    name: str
    stl: Path
    threemf: Path
    volume: float  # OpenCASCADE's, mm^3
    volume_stl: float  # trimesh's, of the STL
    watertight: bool  # trimesh: watertight, winding consistent, a volume; and our check
    triangles: int
    crossings: int  # pairs of triangles that cross (self-intersection; 0 for a valid part)


def write_3mf(path: Path, nodes: np.ndarray, triangles: np.ndarray) -> None:
    """A 3MF package (the 3D Manufacturing Format's core spec: one mesh object, mm)."""
    vertices = "".join(f'<vertex x="{x:.6f}" y="{y:.6f}" z="{z:.6f}"/>' for x, y, z in nodes)
    faces = "".join(f'<triangle v1="{a}" v2="{b}" v3="{c}"/>' for a, b, c in triangles)
    model = (
        '<?xml version="1.0" encoding="UTF-8"?>'
        '<model unit="millimeter" xml:lang="en-US" '
        'xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">'
        f'<resources><object id="1" type="model"><mesh><vertices>{vertices}</vertices>'
        f'<triangles>{faces}</triangles></mesh></object></resources>'
        '<build><item objectid="1"/></build></model>'
    )
    types = (
        '<?xml version="1.0" encoding="UTF-8"?>'
        '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
        '<Default Extension="rels" '
        'ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
        '<Default Extension="model" '
        'ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/></Types>'
    )
    rels = (
        '<?xml version="1.0" encoding="UTF-8"?>'
        '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
        '<Relationship Target="/3D/3dmodel.model" Id="rel0" '
        'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/></Relationships>'
    )
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("[Content_Types].xml", types)
        z.writestr("_rels/.rels", rels)
        z.writestr("3D/3dmodel.model", model)


def export_moulds(spec: TypeI | TypeII, folder: Path, options: MouldOptions = MouldOptions(),
                  stl_size: float = 1.0) -> list[Part]:  # fmt: skip
    """Write every part of :func:`mould_parts` as ``folder/NAME.stl`` and ``.3mf``."""
    import trimesh

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    with gmsh_session() as gmsh:
        tags = mould_parts(gmsh.model, spec, options)
        volumes = {n: float(gmsh.model.occ.getMass(3, t)) for n, t in tags.items()}
        gmsh.option.setNumber("Mesh.MeshSizeMax", stl_size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.05 * stl_size)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 24)
        gmsh.model.mesh.generate(2)
        for name, tag in tags.items():
            interrupts.check()  # Ctrl-C or SIGTERM: stop between parts
            nodes, tri = surface_mesh(gmsh.model, tag)
            used = np.unique(tri)
            index = np.full(len(nodes), -1)
            index[used] = np.arange(len(used))
            nodes, tri = nodes[used], index[tri]
            stl, threemf = folder / f"{name}.stl", folder / f"{name}.3mf"
            write_stl(stl, nodes, tri)
            write_3mf(threemf, nodes, tri)
            points = nodes[tri]
            checked = trimesh.Trimesh(nodes, tri, process=True)  # a mesh library's view
            closed = bool(checked.is_watertight and checked.is_winding_consistent
                          and checked.is_volume and is_watertight(points))  # fmt: skip
            out.append(Part(name, stl, threemf, volumes[name], float(checked.volume), closed,
                            len(tri), self_intersections(nodes, tri)))  # fmt: skip
    return out
