"""Input decks for CalculiX and ABAQUS: well-formed, readable, and checked by CalculiX."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest

from inflatables.cli import main
from inflatables.export.decks import ABAQUS_TET10, check_deck, element_faces, read_calculix_dat
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.terms.pressure import cavity_volume

#: The cross-checked case: r/t = 2, 2 mm eighth mesh, neo-Hookean 30 kPa with K = 20 mu
#: (CalculiX's C3D10 does not lock there), 1 kPa, two 0.35 mm closure steps, friction 0.15.
ARGS = ["--r-over-t", "2", "--model", "neo-hookean", "--kappa-ratio", "20", "--pressure",
        "1kPa", "--mesh-size", "2", "--closure-mm", "0.7"]  # fmt: skip


@pytest.fixture(scope="module")
def deck(tmp_path_factory):
    out = tmp_path_factory.mktemp("inp") / "case"
    assert main(["export", "inp", *ARGS, "--out", str(out), "--quiet"]) == 0
    return out


def test_the_decks_are_well_formed_and_read_back(deck):
    """Both decks pass the keyword check; meshio reads the ABAQUS deck back with our
    mesh (10-node tetrahedra, the plate's R3D3); the node order is ABAQUS' (each
    mid-edge node on its edge) and every cavity triangle is a face of an element."""
    import meshio

    for name in ("calculix.inp", "abaqus.inp"):
        counts = check_deck(deck / name)
        assert counts["*STEP"] == 3 and counts["*CONTACT PAIR"] == 1 and counts["*DLOAD"] == 1
    spec = TypeI.from_ratios(r_over_t=2.0)
    mesh = mesh_particle(spec, 2.0, 0, 2, "eighth")
    back = meshio.read(deck / "abaqus.inp")
    assert len(back.cells_dict["tetra10"]) == len(mesh.tets)
    assert len(back.cells_dict["triangle"]) == 2 * 8 * 8
    assert np.allclose(back.points[: mesh.n_nodes], mesh.nodes)
    t, x = mesh.tets[:, ABAQUS_TET10], mesh.nodes
    for i, (a, b) in enumerate(((0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3))):
        off = np.linalg.norm(x[t[:, 4 + i]] - 0.5 * (x[t[:, a]] + x[t[:, b]]), axis=1)
        assert np.all(off < 0.25 * np.linalg.norm(x[t[:, a]] - x[t[:, b]], axis=1))
    elements, faces = element_faces(mesh, mesh.cavity_faces)
    assert len(elements) == len(mesh.cavity_faces) and set(faces) <= {1, 2, 3, 4}
    expected = json.loads((deck / "expected.json").read_text())
    assert expected["closures_mm"] == [0.0, 0.35, 0.7] and expected["plate_force_N"][0] == 0
    text = (deck / "abaqus.inp").read_text()
    assert "*ELEMENT, TYPE=C3D10H" in text and "*HYPERELASTIC, NEO HOOKE" in text


NO_CCX = "CalculiX (ccx) is not installed: apt-get install calculix-ccx (.ci/run does)"


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("ccx") is None, reason=NO_CCX)
def test_calculix_agrees_with_ours_on_the_exported_case(deck):
    """CalculiX runs the deck; the cavity volume after inflation and the plate forces at
    0.35 and 0.7 mm are compared with ours (expected.json). The two discretisations
    differ (ours P2-P0 mean dilatation, CalculiX's C3D10 with the dilatation at each
    point; penalty contact at face quadrature points against CalculiX's surface-to-
    surface contact), and they converge towards each other: measured volume -0.96%,
    forces +14.6% / +11.3% on this 2 mm mesh; -0.28%, +7% on a 1 mm mesh (the sphere
    inflation, without bending or contact, agrees to 3e-4). The tolerances are those
    differences with a margin: 1.5% on the volume, 20% on the forces, and the sign of
    the difference (CalculiX stiffer) is asserted so that a sign error would show."""
    result = subprocess.run(["ccx", "-i", "calculix"], cwd=deck, capture_output=True,
                            text=True, timeout=300)  # fmt: skip
    assert result.returncode == 0 and "Job finished" in result.stdout, result.stdout[-2000:]
    expected = json.loads((deck / "expected.json").read_text())
    mesh = mesh_particle(TypeI.from_ratios(r_over_t=2.0), 2.0, 0, 2, "eighth")
    u, rf = read_calculix_dat(deck / "calculix.dat", mesh.n_nodes,
                              expected["calculix_reference_node"])  # fmt: skip
    volume = 8 * cavity_volume(mesh).value(mesh.nodes + u)
    ours = expected["cavity_volume_after_inflation_mm3"]
    assert volume == pytest.approx(ours, rel=0.015)
    assert len(rf) == 3 and rf[0] == pytest.approx(0.0, abs=1e-9)  # out of reach inflating
    theirs = -4.0 * np.array(rf[1:])
    forces = np.array(expected["plate_force_N"][1:])
    assert np.all(theirs > forces) and np.all(theirs < 1.2 * forces)
