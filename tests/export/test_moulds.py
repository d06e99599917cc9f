"""Moulds for the two-halves process: closed parts, and the space they leave is a half."""

from __future__ import annotations

import json
import zipfile

import pytest

from inflatables.cli import main
from inflatables.export.moulds import MouldOptions, export_moulds, moulded_volume
from inflatables.geometry.particles import TypeI, TypeII

PARTS = {"mould_A_shell", "mould_A_core", "mould_B_sleeve_1", "mould_B_sleeve_2", "mould_B_base"}


@pytest.mark.parametrize(
    "spec",
    [
        pytest.param(TypeI.from_ratios(r_over_t=1.0), id="type I r/t=1"),
        pytest.param(TypeII(), id="type II A", marks=pytest.mark.slow),
    ],
)
def test_every_part_is_closed_and_the_mould_casts_a_half(tmp_path, spec):
    """Each part's STL is watertight and consistently wound (trimesh and our own check),
    encloses the OpenCASCADE solid's volume to its faceting, and its 3MF is a package a
    slicer reads (the model part with millimetre units). Without draft the space the
    closed mould A leaves is the half's volume (Pappus) to 1e-9; the default 1-degree draft
    adds less than 0.5%."""
    parts = export_moulds(spec, tmp_path)
    assert {p.name for p in parts} == PARTS
    for p in parts:
        assert p.watertight and p.crossings == 0, p.name
        assert p.volume_stl == pytest.approx(p.volume, rel=2e-3)
        with zipfile.ZipFile(p.threemf) as z:
            model = z.read("3D/3dmodel.model").decode()
        assert 'unit="millimeter"' in model and model.count("<triangle ") == p.triangles
    half = spec.solid_volume() / 2
    assert moulded_volume(spec, MouldOptions(draft=0.0)) == pytest.approx(half, rel=1e-9)
    drafted = moulded_volume(spec, MouldOptions())
    assert half <= drafted < 1.005 * half


@pytest.mark.slow
def test_export_moulds_writes_the_sheet_and_refuses_bad_options(tmp_path, capsys):
    out = tmp_path / "moulds"
    code = main(["export", "moulds", "--r-over-t", "1", "--pressures", "0,0.25psi",
                 "--mesh-size", "3", "--out", str(out), "--quiet"])  # fmt: skip
    assert code == 0
    names = {p.name for p in out.iterdir()}
    assert {f"{n}.stl" for n in PARTS} | {f"{n}.3mf" for n in PARTS} <= names
    assert {"parts.csv", "sheet.html", "inputs.json"} <= names
    sheet = (out / "sheet.html").read_text()
    assert "mL" in sheet and "g at 1.07 g/cm^3" in sheet and "Predicted k(p)" in sheet
    assert sheet.count("<img") == len(PARTS)  # a render of every part
    assert json.loads((out / "inputs.json").read_text())["options"]["draft"] == 1.0
    bad = tmp_path / "bad"
    assert main(["export", "moulds", "--draft-deg", "9", "--out", str(bad)]) == 2
    assert "--draft-deg" in capsys.readouterr().err and not bad.exists()


@pytest.mark.slow
def test_an_inlet_adds_a_top_shell_whose_pin_forms_the_bore(tmp_path):
    """With an inlet, the top half's shell carries a pin on the axis: through the cap
    for type I (pi r^2 t_cap more volume than the plain shell), down the pillar to the
    parting plane for type II (pi r^2 H/2)."""
    import math

    for spec, length in ((TypeI.from_ratios(r_over_t=1.0), 2.0), (TypeII(), 5.0)):
        parts = {p.name: p for p in export_moulds(spec, tmp_path / spec.kind,
                                                  MouldOptions(inlet_radius=1.0))}  # fmt: skip
        top, plain = parts["mould_A_shell_top"], parts["mould_A_shell"]
        assert top.watertight
        assert top.volume - plain.volume == pytest.approx(math.pi * length, rel=1e-6)


def test_crossing_triangles_are_found():
    """Two interpenetrating boxes in one mesh cross; one box, or two apart, do not."""
    import trimesh

    from inflatables.export.cad import self_intersections

    a = trimesh.creation.box((1, 1, 1))
    b = trimesh.creation.box((1, 1, 1))
    b.apply_translation((0.5, 0.3, 0.2))
    both = trimesh.util.concatenate([a, b])
    assert self_intersections(both.vertices, both.faces) > 0
    assert self_intersections(a.vertices, a.faces) == 0
    apart = trimesh.util.concatenate([a, b.apply_translation((3.0, 0.0, 0.0))])
    assert self_intersections(apart.vertices, apart.faces) == 0
