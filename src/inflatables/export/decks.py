"""Input decks for other solvers: the continuum case as CalculiX and ABAQUS see it.

:func:`write_calculix` and :func:`write_abaqus` write the eighth model of a continuum case
(the default: x, y, z >= 0, the plates moving along x) with everything its k(p) comes
from, in the units the package uses inside (N, mm, MPa):

- the mesh: the same 10-node tetrahedra (C3D10 for CalculiX; C3D10H, hybrid, for
  ABAQUS), renumbered into the ABAQUS node order (corners, then the edges 1-2, 2-3,
  3-1, 1-4, 2-4, 3-4);
- the material: the law and constants the model uses (``*HYPERELASTIC, NEO HOOKE |
  MOONEY-RIVLIN | YEOH | OGDEN``) with D1 = 2 / K, so U = (J - 1)^2 / D1 has the same K
  as ours; our element keeps the volumetric energy on the element's mean dilatation
  (P2-P0), theirs at each point (CalculiX) or with a pressure unknown (ABAQUS), so
  their answers approach ours as the mesh converges;
- the symmetry planes (``*BOUNDARY`` on the nodes of x = 0, y = 0, z = 0);
- the cavity pressure as a distributed load on the cavity faces (``*DLOAD``, P1..P4),
  a follower load under NLGEOM;
- the plate: a rigid block (CalculiX: C3D8 elements in a ``*RIGID BODY``; ABAQUS: R3D3
  elements) whose face x = ``plate_start`` faces the particle, where our inflated
  particle first touches it; surface-to-surface penalty contact with our normal
  stiffness k_n (MPa/mm, ``PRESSURE-OVERCLOSURE=LINEAR``) and Coulomb friction mu with
  the stick slope k_t (``*FRICTION``);
- the steps: inflation to the pressure, then one step per plate closure (the plate's
  reference node moved by half the closure: the mirror plate does the other half), each
  printing the reference node's reaction force (``*NODE PRINT ... RF``) and, after
  inflation, every node's displacement (``U``), which :func:`read_calculix_dat` reads.

The force on the whole plate is 4 x the eighth's RF_x, the cavity volume 8 x the
eighth's (as in :class:`~inflatables.models.continuum.BuiltContinuumModel`).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.mesh import Mesh
from ..materials.material import Material

#: Our (gmsh) 10-node tetrahedron -> the ABAQUS / CalculiX node order.
ABAQUS_TET10 = np.array([0, 1, 2, 3, 4, 5, 6, 7, 9, 8])
#: The plate's grid: cells per side in y and z.
PLATE_CELLS = 8
#: The corners of the faces S1..S4 (P1..P4) of an ABAQUS tetrahedron.
TET_FACES = ((0, 1, 2), (0, 3, 1), (1, 3, 2), (2, 3, 0))


@dataclass(frozen=True)
class DeckCase:
    """What a deck needs besides the mesh (N, mm, MPa).

    material : the continuum model's material; kappa from its ``kappa_ratio``.
    pressure : the cavity pressure (MPa).
    closures : total plate closures from first contact (mm), increasing, > 0.
    plate_start : the plate's x at first contact (mm; our inflated particle's extent).
    normal_stiffness, tangential_stiffness : k_n, k_t (MPa/mm); friction : mu.
    """

    material: Material
    pressure: float
    closures: tuple[float, ...]
    plate_start: float
    normal_stiffness: float
    tangential_stiffness: float
    friction: float
    plate_size: tuple[float, float]  # (y, z) extent of the plate, mm
    #: the plate waits this far (mm) beyond ``plate_start`` while the particle inflates
    #: (out of reach, as in our protocol) and moves to it in the first closure step
    clearance: float = 1.0


def _law_cards(material: Material, abaqus: bool) -> list[str]:
    """``*HYPERELASTIC`` with the constants in MPa and D1 = 2 / K (1/MPa)."""
    c = [float(v) for v in material.constants]
    d1 = 2.0 / material.bulk_modulus
    law = material.law
    if law == "neo-hookean":
        return ["*HYPERELASTIC, NEO HOOKE", f"{c[0]:.10g}, {d1:.10g}"]
    if law == "mooney-rivlin":
        return ["*HYPERELASTIC, MOONEY-RIVLIN", f"{c[0]:.10g}, {c[1]:.10g}, {d1:.10g}"]
    if law == "yeoh":
        c = (c + [0.0, 0.0])[:3]
        return ["*HYPERELASTIC, YEOH", f"{c[0]:.10g}, {c[1]:.10g}, {c[2]:.10g}, {d1:.10g}, 0, 0"]
    if law == "ogden":
        n = len(c) // 2
        values = c + [d1] + [0.0] * (n - 1)  # mu_i, alpha_i pairs, then D1..Dn
        lines = [", ".join(f"{v:.10g}" for v in values[i : i + 8])
                 for i in range(0, len(values), 8)]  # fmt: skip
        return [f"*HYPERELASTIC, OGDEN, N={n}", *lines]
    raise ValueError(f"material law {law!r}: no deck card for it")


def element_faces(mesh: Mesh, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The element (0-based) and face number (1..4, ABAQUS) of each boundary triangle."""
    tets = mesh.tets[:, :4]
    lookup: dict[tuple[int, ...], tuple[int, int]] = {}
    for f, (a, b, c) in enumerate(TET_FACES):
        keys = np.sort(tets[:, [a, b, c]], axis=1)
        for e, key in enumerate(map(tuple, keys)):
            lookup[key] = (e, f + 1)
    out = [lookup.get(tuple(sorted(t))) for t in faces[:, :3].tolist()]
    if any(v is None for v in out):
        raise ValueError("a boundary triangle is not a face of any tetrahedron")
    elements, numbers = zip(*out, strict=True)
    return np.asarray(elements), np.asarray(numbers)


def _chunks(values, n: int = 8) -> list[str]:
    values = list(values)
    return [", ".join(str(v) for v in values[i : i + n]) for i in range(0, len(values), n)]


def _plate(case: DeckCase, first_node: int, first_element: int, hexahedra: bool):
    """Nodes and elements (1-based ids) of the plate: a grid over y, z from -10% of its
    size, one layer 1 mm thick in x (hexahedra) or its face only (triangles)."""
    ny = nz = PLATE_CELLS
    (ly, lz), x0 = case.plate_size, case.plate_start + case.clearance
    ys = np.linspace(-0.1 * ly, ly, ny + 1)
    zs = np.linspace(-0.1 * lz, lz, nz + 1)
    layers = (x0, x0 + 1.0) if hexahedra else (x0,)
    nodes: list[tuple[float, float, float]] = []
    ids: dict[tuple[int, int, int], int] = {}
    for li, x in enumerate(layers):
        for j, y in enumerate(ys):
            for k, z in enumerate(zs):
                ids[(li, j, k)] = first_node + len(nodes)
                nodes.append((x, y, z))
    elements: list[tuple[int, list[int]]] = []
    for j in range(ny):
        for k in range(nz):
            face = [ids[(0, j, k)], ids[(0, j + 1, k)], ids[(0, j + 1, k + 1)], ids[(0, j, k + 1)]]
            if hexahedra:  # face 1-2-3-4 at x0, its normal -x: S1 faces the particle
                face += [ids[(1, j, k)], ids[(1, j + 1, k)], ids[(1, j + 1, k + 1)],
                         ids[(1, j, k + 1)]]  # fmt: skip
            else:  # two R3D3, ordered so that their positive normals point to -x
                face = face[::-1]
                elements.append((first_element + len(elements), [face[0], face[1], face[2]]))
                face = [face[0], face[2], face[3]]
            elements.append((first_element + len(elements), face))
    return nodes, elements


def _common(mesh: Mesh, case: DeckCase, abaqus: bool) -> tuple[list[str], dict]:
    """The cards both decks share up to the steps, and the ids they refer to."""
    if mesh.order != 2 or mesh.symmetry != "eighth":
        raise ValueError("export inp: the deck is the eighth model with 10-node tetrahedra "
                         "(symmetry eighth, order 2)")  # fmt: skip
    x = mesh.nodes
    n_nodes = len(x)
    tets = mesh.tets[:, ABAQUS_TET10] + 1
    kind = "C3D10H" if abaqus else "C3D10"
    plate_nodes, plate_elements = _plate(case, n_nodes + 1, len(tets) + 1, hexahedra=not abaqus)
    ref = n_nodes + len(plate_nodes) + 1
    rot = ref + 1
    x_ref = case.plate_start + case.clearance + 0.5
    extra = [(x_ref, 0.0, 0.0)] * (1 if abaqus else 2)  # reference (and rotation) node
    every = np.concatenate([x, np.asarray(plate_nodes), np.asarray(extra)])
    lines = ["*HEADING", "inflatables continuum case (eighth model; N, mm, MPa)",
             "*NODE, NSET=NALL"]  # fmt: skip
    lines += [f"{i + 1}, {p[0]:.12g}, {p[1]:.12g}, {p[2]:.12g}" for i, p in enumerate(every)]
    lines += ["*NSET, NSET=NPART, GENERATE", f"1, {n_nodes}, 1",
              "*NSET, NSET=NPLATE, GENERATE", f"{n_nodes + 1}, {ref - 1}, 1",
              "*NSET, NSET=NREF", f"{ref}"]  # fmt: skip
    lines.append(f"*ELEMENT, TYPE={kind}, ELSET=EPART")
    lines += [f"{e + 1}, " + ", ".join(map(str, t)) for e, t in enumerate(tets)]
    lines.append(f"*ELEMENT, TYPE={'R3D3' if abaqus else 'C3D8'}, ELSET=EPLATE")
    lines += [f"{e}, " + ", ".join(map(str, nodes)) for e, nodes in plate_elements]
    lines += ["*MATERIAL, NAME=SILICONE", *_law_cards(case.material, abaqus),
              "*SOLID SECTION, ELSET=EPART, MATERIAL=SILICONE"]  # fmt: skip
    if abaqus:
        lines += [f"*RIGID BODY, REF NODE={ref}, ELSET=EPLATE"]
    else:
        lines += ["*MATERIAL, NAME=PLATE", "*ELASTIC", "1e5, 0.3",
                  "*SOLID SECTION, ELSET=EPLATE, MATERIAL=PLATE",
                  f"*RIGID BODY, NSET=NPLATE, REF NODE={ref}, ROT NODE={rot}"]  # fmt: skip
    tol = 1e-9 * float(np.abs(x).max())
    for name, axis in (("NSYMX", 0), ("NSYMY", 1), ("NSYMZ", 2)):
        ids = np.flatnonzero(np.abs(x[:, axis]) < tol) + 1
        lines += [f"*NSET, NSET={name}", *_chunks(ids)]
    cav_e, cav_f = element_faces(mesh, mesh.cavity_faces)
    out_e, out_f = element_faces(mesh, mesh.outer_faces)
    lines.append("*SURFACE, NAME=SPART, TYPE=ELEMENT")
    lines += [f"{e + 1}, S{f}" for e, f in zip(out_e, out_f, strict=True)]
    lines.append("*SURFACE, NAME=SPLATE, TYPE=ELEMENT")
    lines += [f"{e}, {'SPOS' if abaqus else 'S1'}" for e, _ in plate_elements]
    lines += ["*SURFACE INTERACTION, NAME=PLATES", "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR",
              f"{case.normal_stiffness:.10g}"]  # fmt: skip
    if case.friction > 0:
        mu = case.friction if math.isfinite(case.friction) else 1e3
        lines += ["*FRICTION", f"{mu:.10g}, {case.tangential_stiffness:.10g}"]
    lines += ["*CONTACT PAIR, INTERACTION=PLATES, TYPE=SURFACE TO SURFACE", "SPART, SPLATE",
              "*BOUNDARY", "NSYMX, 1, 1", "NSYMY, 2, 2", "NSYMZ, 3, 3",
              f"{ref}, 2, 6" if abaqus else f"{ref}, 2, 3"]  # fmt: skip
    if not abaqus:
        lines.append(f"{rot}, 1, 3")
    lines.append(f"{ref}, 1, 1, 0")
    dload = [f"{e + 1}, P{f}, {case.pressure:.10g}" for e, f in zip(cav_e, cav_f, strict=True)]
    return lines, {"ref": ref, "dload": dload, "n_nodes": n_nodes}


def _steps(case: DeckCase, ids: dict, abaqus: bool) -> list[str]:
    lines = ["** step 1: inflation to the cavity pressure",
             "*STEP, NLGEOM, INC=1000" if not abaqus else "*STEP, NLGEOM=YES, INC=1000",
             "*STATIC", "0.05, 1.0, 1e-6, 0.25", "*DLOAD", *ids["dload"],
             "*NODE PRINT, NSET=NPART", "U", "*NODE PRINT, NSET=NREF", "RF",
             "*END STEP"]  # fmt: skip
    for i, c in enumerate(case.closures, start=2):
        lines += [f"** step {i}: plate closure {c:g} mm (the plate moves {c / 2:g} mm)",
                  "*STEP, NLGEOM, INC=1000" if not abaqus else "*STEP, NLGEOM=YES, INC=1000",
                  "*STATIC", "0.25, 1.0, 1e-6, 0.5", "*BOUNDARY",
                  f"{ids['ref']}, 1, 1, {-(case.clearance + c / 2):.10g}",
                  "*NODE PRINT, NSET=NREF", "RF", "*END STEP"]  # fmt: skip
    return lines


def write_calculix(path: Path, mesh: Mesh, case: DeckCase) -> None:
    """``path`` (``ccx -i NAME`` runs it): the CalculiX deck (module docstring)."""
    lines, ids = _common(mesh, case, abaqus=False)
    Path(path).write_text("\n".join(lines + _steps(case, ids, abaqus=False)) + "\n")


def write_abaqus(path: Path, mesh: Mesh, case: DeckCase) -> None:
    """``path``: the ABAQUS/Standard deck (C3D10H, R3D3 plate; module docstring). Not run
    here: checked by :func:`check_deck` and by meshio reading its mesh back."""
    lines, ids = _common(mesh, case, abaqus=True)
    Path(path).write_text("\n".join(lines + _steps(case, ids, abaqus=True)) + "\n")


# -- reading results and checking decks ------------------------------------------------------

#: The keywords our decks use (the syntax check accepts nothing else).
KEYWORDS = {"*HEADING", "*NODE", "*ELEMENT", "*MATERIAL", "*HYPERELASTIC", "*ELASTIC",
            "*SOLID SECTION", "*RIGID BODY", "*NSET", "*SURFACE", "*SURFACE INTERACTION",
            "*SURFACE BEHAVIOR", "*FRICTION", "*CONTACT PAIR", "*BOUNDARY", "*STEP",
            "*STATIC", "*DLOAD", "*NODE PRINT", "*END STEP"}  # fmt: skip


def check_deck(path: Path) -> dict[str, int]:
    """A keyword check of a deck: every keyword known, every data line a comma list of
    numbers or names, every referenced set or surface defined, steps closed. Returns
    the count of each keyword; ValueError naming the line otherwise."""
    counts: dict[str, int] = {}
    defined: set[str] = set()
    open_step = False
    keyword = ""
    for number, raw in enumerate(Path(path).read_text().splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("**"):
            continue
        if line.startswith("*"):
            word, *params = [p.strip() for p in line.split(",")]
            keyword = word.upper()
            if word.upper() not in KEYWORDS:
                raise ValueError(f"{path}:{number}: unknown keyword {word}")
            counts[word.upper()] = counts.get(word.upper(), 0) + 1
            options = dict((p.split("=", 1) + [""])[:2] for p in params)
            for key in ("NSET", "ELSET", "NAME"):
                if key in options and word.upper() != "*RIGID BODY":
                    defined.add(options[key])
            for key in ("ELSET", "NSET", "INTERACTION", "MATERIAL"):
                if key in options and options[key] not in defined and word.upper() in (
                        "*SOLID SECTION", "*RIGID BODY", "*CONTACT PAIR"):
                    raise ValueError(f"{path}:{number}: {key}={options[key]} is not defined")
            if word.upper() == "*STEP":
                if open_step:
                    raise ValueError(f"{path}:{number}: *STEP inside a step")
                open_step = True
            if word.upper() == "*END STEP":
                open_step = False
            continue
        if keyword == "*HEADING":  # free text
            continue
        if not re.fullmatch(r"[\w.+\-]+(\s*,\s*[\w.+\-]*)*", line):
            raise ValueError(f"{path}:{number}: malformed data line {line!r}")
    if open_step:
        raise ValueError(f"{path}: the last *STEP is not closed")
    return counts


def read_calculix_dat(path: Path, n_nodes: int, ref: int) -> tuple[np.ndarray, list[float]]:
    """From a CalculiX .dat file of our deck: the displacements (n_nodes, 3) at the end
    of the inflation step and the reference node's RF_x (N) at the end of every step
    (the inflation's first, then one per closure)."""
    text = Path(path).read_text()
    header = re.compile(
        r"^\s*(displacements|forces) \(\w+,\w+,\w+\) for set (\w+) and time\s+(\S+)", re.M
    )
    found = list(header.finditer(text))
    u = None
    rf: list[float] = []
    for i, m in enumerate(found):
        end = found[i + 1].start() if i + 1 < len(found) else len(text)
        rows = []
        for line in text[m.end() : end].splitlines():
            parts = line.split()
            if len(parts) == 4:
                rows.append([int(parts[0])] + [float(v) for v in parts[1:]])
        t = float(m.group(3))  # total time: step k ends at k
        at_end = t >= 1.0 - 1e-9 and abs(t - round(t)) < 1e-9
        if m.group(1) == "displacements" and abs(t - 1.0) < 1e-9 and len(rows) >= n_nodes:
            arr = np.array(rows)
            u = np.zeros((n_nodes, 3))
            u[arr[:, 0].astype(int) - 1] = arr[:, 1:]
        if m.group(1) == "forces" and at_end:
            rf += [r[1] for r in rows if r[0] == ref]
    if u is None:
        raise ValueError(f"{path}: no displacements of the {n_nodes} particle nodes")
    return u, rf


# -- a case and our own answers for it ----------------------------------------------------


def export_inp(particle, model, folder: Path, pressure: float, mesh_size: float = 2.0,
               seed: int = 0, step: float = 0.35, closure: float | None = None) -> dict:
    """Write ``folder/calculix.inp``, ``folder/abaqus.inp`` and ``folder/expected.json``
    for the continuum ``model`` of ``particle`` at the cavity pressure ``pressure``
    (MPa), closed in steps of ``step`` mm to ``closure`` mm (default the protocol's
    2 mm). Runs our own model first: the plate starts where our inflated particle first
    touches it, and expected.json holds our answers (cavity volume after inflation,
    mm^3; the whole plate's force at each closure, N). Returns expected.json's content."""
    import json

    from ..experiment.protocol import Protocol, run_curve
    from ..geometry.meshing import mesh_particle
    from ..solvers import SolverOptions

    if getattr(model, "material", None) is None:
        raise ValueError("export inp: a continuum model (--model neo-hookean | mooney-rivlin "
                         "| yeoh | ogden); the spring network has no deck")  # fmt: skip
    if model.fabrication.active:
        raise ValueError("export inp: fabrication features (seam, inlet patch) are not "
                         "written to decks; export the ideal particle")  # fmt: skip
    if model.symmetry != "eighth":
        raise ValueError("export inp: the deck is the eighth model (--symmetry eighth)")
    if not (math.isfinite(pressure) and pressure >= 0):
        raise ValueError(f"pressure = {pressure!r} MPa: must be >= 0")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    mesh = mesh_particle(particle, mesh_size, seed, model.order, model.symmetry)
    protocol = Protocol(tuple(sorted({0.0, float(pressure)})), step=step, closure=closure)
    curve = run_curve(particle, model, mesh, protocol, SolverOptions(), jobs=1)
    record = curve.records[-1]
    built = model.build(mesh, particle)
    plates = built.contact
    case = DeckCase(
        material=model.material, pressure=float(pressure),
        closures=tuple(float(c) for c in record.closures[1:]),
        plate_start=float(record.radius),
        normal_stiffness=float(plates.normal_stiffness),
        tangential_stiffness=float(plates.tangential_stiffness), friction=float(plates.mu),
        plate_size=(1.5 * particle.radius, float(particle.height)),
    )  # fmt: skip
    write_calculix(folder / "calculix.inp", mesh, case)
    write_abaqus(folder / "abaqus.inp", mesh, case)
    expected = {
        "units": {"length": "mm", "force": "N", "pressure": "MPa", "volume": "mm^3"},
        "particle": particle.describe(), "model": model.describe(),
        "mesh": {**mesh.counts(), "mesh_size_mm": mesh_size, "seed": seed},
        "pressure_MPa": float(pressure), "pressure_kPa": float(pressure) * 1e3,
        "plate_start_mm": case.plate_start,
        "cavity_volume_after_inflation_mm3": float(record.cavity_volume),
        "closures_mm": [float(c) for c in record.closures],
        "plate_force_N": [float(f) for f in record.forces],
        "stiffness_N_per_mm": float(record.stiffness),
        "calculix_reference_node": _reference_node(mesh),
        "how_to_compare": "CalculiX: ccx -i calculix; the cavity volume is 8 x the eighth's "
        "(displacements printed at the end of step 1), the whole plate's force -4 x RF_x of "
        "the reference node at the end of each closure step (read_calculix_dat)",
    }  # fmt: skip
    (folder / "expected.json").write_text(json.dumps(expected, indent=1))
    return expected


def _reference_node(mesh: Mesh) -> int:
    """The plate's reference node id in the CalculiX deck (after the particle's nodes and
    the plate's two layers of grid nodes)."""
    return int(mesh.n_nodes + 2 * (PLATE_CELLS + 1) ** 2 + 1)
