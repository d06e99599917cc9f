"""The particle as CAD: the STEP solid is the meshed spec, the STL a closed surface."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from inflatables.cli import main
from inflatables.export.cad import (
    Inlet,
    enclosed_volume,
    export_cad,
    is_watertight,
    read_stl,
    section,
)
from inflatables.geometry.meshing import gmsh_session
from inflatables.geometry.particles import TypeI, TypeII


def _step_volume(path) -> float:
    """The volume of the solids a STEP file holds, read back by OpenCASCADE."""
    with gmsh_session() as gmsh:
        gmsh.model.add("read")
        shapes = gmsh.model.occ.importShapes(str(path))
        gmsh.model.occ.synchronize()
        return sum(gmsh.model.occ.getMass(d, t) for d, t in shapes if d == 3)


@pytest.mark.parametrize(
    "spec",
    [
        pytest.param(TypeI.from_ratios(r_over_t=1.0), id="type I r/t=1"),
        pytest.param(TypeII(), id="type II A", marks=pytest.mark.slow),
    ],
)
def test_the_step_solid_is_the_spec_and_the_stl_closes_it(tmp_path, spec):
    """The STEP file read back holds the spec's analytic volume (Pappus) to 1e-9; the STL
    is watertight and consistently oriented, and encloses that volume to its faceting
    (0.2% at the default edge length)."""
    out = export_cad(spec, tmp_path)
    assert _step_volume(out.step) == pytest.approx(spec.solid_volume(), rel=1e-9)
    triangles = read_stl(out.stl)
    assert is_watertight(triangles) and out.watertight
    assert enclosed_volume(triangles) == pytest.approx(spec.solid_volume(), rel=2e-3)
    assert not is_watertight(triangles[1:])  # a missing triangle is seen


@pytest.mark.slow
def test_the_inlet_bore_and_the_pillar_channels_remove_their_volume(tmp_path):
    """Type I: the bore through the cap removes pi r^2 t_cap exactly. Type II: the bore
    to the mid-plane and four channels remove their cylinders (overlaps aside, 1e-3);
    the section y = 0 shows the bore reaching the mid-plane and the channels the
    cavity."""
    spec = TypeI.from_ratios(r_over_t=1.0)
    one = export_cad(spec, tmp_path / "I", Inlet(1.0))
    assert one.volume_step == pytest.approx(spec.solid_volume() - math.pi * 2.0, rel=1e-12)
    disc = TypeII()
    inlet = Inlet(1.0, 4, 0.75)
    two = export_cad(disc, tmp_path / "II", inlet)
    assert two.volume_step == pytest.approx(disc.solid_volume() - inlet.volume(disc), rel=1e-3)
    assert two.watertight
    segments = section(read_stl(two.stl))
    x, z = segments[..., 0], segments[..., 1]
    bore_wall = np.all(np.abs(np.abs(x) - 1.0) < 2e-2, axis=1) & np.all(z > 0.7, axis=1)
    assert z[bore_wall].min() == pytest.approx(0.75, abs=0.05)  # down to the channel
    assert z[bore_wall].max() == pytest.approx(5.0, abs=1e-3)  # from the top face
    for wall in (0.75, -0.75):  # the channel's walls run through the pillar at x = 6 mm
        flat = np.all(np.abs(z - wall) < 2e-2, axis=1)
        assert np.any(flat & (x.min(axis=1) <= 6.0) & (x.max(axis=1) >= 6.0))
    with pytest.raises(ValueError, match="only a type II"):
        Inlet(1.0, 2, 0.5).check(spec)
    with pytest.raises(ValueError, match=r"inlet_radius = 7 mm: .* Ra/2 = 6 mm"):
        Inlet(7.0).check(disc)
    with pytest.raises(ValueError, match="channel_radius = 4 mm"):
        Inlet(1.0, 2, 4.0).check(disc)
    with pytest.raises(
        ValueError,
        match=r"channels = 0: a type II inlet .* allowed 1 <= "
        "channels <= 12",
    ):  # fmt: skip  (issue 29: a bore that reaches nothing)
        Inlet(1.0).check(disc)
    Inlet(1.0).check(disc, blind=True)  # a mould's pin: the channels are bored afterwards


@pytest.mark.slow
def test_export_cad_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "cad"
    code = main(["export", "cad", "--particle", "II", "--inlet-hole-mm", "1", "--channels", "2",
                 "--out", str(out), "--quiet"])  # fmt: skip
    assert code == 0
    assert {p.name for p in out.iterdir()} >= {"particle.step", "particle.stl", "cad.csv",
                                               "render.png", "inputs.json"}  # fmt: skip
    inputs = json.loads((out / "inputs.json").read_text())
    assert inputs["particle"]["Ra_over_t"] == 6 and inputs["channel_radius_mm"] == 1.0
    assert (out / "render.png").stat().st_size > 20_000
    bad = tmp_path / "bad"
    assert main(["export", "cad", "--inlet-hole-mm", "5", "--out", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "--inlet-hole-mm" in err and "allowed" in err and not bad.exists()
