"""Particle specs: constructors, ratios, validation and analytic volumes."""

from __future__ import annotations

import math

import pytest

from inflatables.geometry.particles import GeometryError, RevolvedProfile, TypeI


def test_paper_defaults_and_ratios():
    spec = TypeI()
    assert (spec.height, spec.radius, spec.thickness, spec.fillet_radius) == (10, 10, 2, 0)
    same = TypeI.from_ratios(r_over_t=0.0, h_over_t=5, R_over_t=5, thickness=2.0)
    assert same == spec
    spec = TypeI.from_ratios(r_over_t=2.0)
    assert spec.fillet_radius == 4.0 and spec.cavity_radius_corner == 3.0  # same-radius
    assert spec.r_over_t == 2.0 and spec.h_over_t == 5.0 and spec.R_over_t == 5.0
    assert TypeI.from_ratios(r_over_t=0.5).cavity_radius_corner == 1.0  # same-radius: r
    offset = TypeI.from_ratios(r_over_t=0.5, cavity_corner="offset")
    assert offset.cavity_radius_corner == 0.0  # max(r - t, 0)
    assert TypeI(fillet_radius=4.0, cavity_fillet_radius=3.0).cavity_radius_corner == 3.0


def test_scaling_keeps_ratios():
    spec = TypeI.from_ratios(r_over_t=2.0).scaled(1.5)
    assert spec.thickness == 3.0 and spec.r_over_t == 2.0 and spec.height == 15.0


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"thickness": 10.0}, "thickness"),  # t >= R
        ({"thickness": 5.0, "radius": 20.0}, "thickness"),  # 2t >= H
        ({"fillet_radius": 5.5}, "fillet_radius"),  # r > H/2
        ({"height": -1.0}, "height"),
        ({"radius": 0.0}, "radius"),
        ({"thickness": float("nan")}, "thickness"),
        ({"fillet_radius": -0.1}, "fillet_radius"),
        ({"fillet_radius": 4.0, "cavity_fillet_radius": 3.5}, "cavity_fillet_radius"),
        ({"fillet_radius": 5.0, "cavity_fillet_radius": 0.0}, None),  # allowed: wall 0.76 mm
    ],
)
def test_impossible_geometry_is_rejected_with_the_parameter_named(kwargs, name):
    if name is None:
        TypeI(**kwargs)
        return
    with pytest.raises(GeometryError, match=name):
        TypeI(**kwargs)


def test_error_states_the_allowed_range():
    with pytest.raises(GeometryError, match=r"allowed 0 < t < 5 mm"):
        TypeI(thickness=12.0, radius=20.0)


def test_cavity_fillet_too_thin_a_wall_is_rejected():
    with pytest.raises(GeometryError, match="corner wall"):
        TypeI(fillet_radius=5.0, cavity_fillet_radius=0.0, thickness=1.0)  # pokes out
    with pytest.raises(GeometryError, match="corner wall"):
        TypeI(fillet_radius=5.0, cavity_fillet_radius=0.3, thickness=1.4)  # 0.03 mm wall


def test_revolved_profile_volume_by_pappus():
    # A torus-capped cylinder: check against direct integration of the profile.
    p = RevolvedProfile(0.0, 8.0, 3.0, outer_corner=2.0)
    n = 200_000
    z = (0.5 + __import__("numpy").arange(n)) / n * 6.0 - 3.0
    import numpy as np

    zz = np.abs(z)
    rho = np.where(zz <= 1.0, 8.0, 6.0 + np.sqrt(np.maximum(4.0 - (zz - 1.0) ** 2, 0)))
    direct = np.sum(np.pi * rho**2) * 6.0 / n
    assert math.isclose(p.volume(), direct, rel_tol=1e-6)
    assert math.isclose(RevolvedProfile(0, 8, 3).volume(), math.pi * 64 * 6)


def test_solid_volume():
    spec = TypeI()
    assert math.isclose(spec.solid_volume(), math.pi * (100 * 10 - 64 * 6))


def test_cap_thickness_and_cavity_corner_readings():
    """The two readings docs/readings.md studies: caps of their own thickness, and a cavity corner
    rounded with the outer fillet's radius (capped by the cavity's half-height)."""
    thin = TypeI(cap_thickness=1.0)
    assert math.isclose(thin.cavity_volume(), math.pi * 8**2 * 8)  # half-height 5 - 1 mm
    assert thin.scaled(2.0).cap == 2.0
    same = [TypeI.from_ratios(r_over_t=rt, cavity_corner="same-radius") for rt in (0, 0.5, 1, 2)]
    assert [s.cavity_radius_corner for s in same] == [0.0, 1.0, 2.0, 3.0]
    offset = TypeI.from_ratios(r_over_t=2.0, cavity_corner="offset")
    assert offset.cavity_radius_corner == 2.0  # r - t
    assert same[3].scaled(0.5).cavity_radius_corner == 1.5
    assert (
        same[2].cavity_volume()
        < TypeI.from_ratios(r_over_t=1.0, cavity_corner="offset").cavity_volume()
    )
    with pytest.raises(GeometryError, match="cap_thickness = 5 mm.*0 < cap_thickness < 5"):
        TypeI(cap_thickness=5.0)
    with pytest.raises(GeometryError, match="cavity_corner"):
        TypeI(cavity_corner="round")


def test_an_elliptic_fillet_has_the_volume_and_outline_of_its_ellipse():
    """fillet_aspect a: the outer corner is the quarter ellipse of semi-axes r (radial) and
    a r (axial); volume against direct integration, outline on the region's boundary."""
    import numpy as np

    p = RevolvedProfile(0.0, 8.0, 3.0, outer_corner=2.0, outer_corner_z=1.2)
    n = 200_000
    z = (0.5 + np.arange(n)) / n * 6.0 - 3.0
    zz = np.abs(z) - (3.0 - 1.2)  # height above the corner's centre
    rho = np.where(zz <= 0, 8.0, 6.0 + 2.0 * np.sqrt(np.maximum(1 - (zz / 1.2) ** 2, 0)))
    assert math.isclose(p.volume(), np.sum(np.pi * rho**2) * 6.0 / n, rel_tol=1e-6)
    out = p.outline()
    assert p.contains(out[:, 0], out[:, 1], tol=1e-9).all()
    assert not p.contains(out[:, 0] * 1.001 + 1e-3, out[:, 1] * 1.001).any()
    spec = TypeI.from_ratios(r_over_t=1.0, fillet_aspect=1.5)
    assert spec.outer_profile().outer_corner_axial == pytest.approx(3.0)
    assert spec.describe()["fillet_aspect"] == 1.5
    assert "fillet_aspect" not in TypeI.from_ratios(r_over_t=1.0).describe()  # keys kept
    assert spec.solid_volume() < TypeI.from_ratios(r_over_t=1.0).solid_volume()
    with pytest.raises(GeometryError, match=r"= 2: .*\(allowed fillet_aspect <= 1.25\)"):
        TypeI.from_ratios(r_over_t=2.0, fillet_aspect=2.0)
    with pytest.raises(GeometryError, match="0.2 <= fillet_aspect <= 5"):
        TypeI(fillet_aspect=0.1)
