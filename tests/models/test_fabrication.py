"""Fabrication features (the seam, the inlet patch): regions, checks and their effect."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inflatables.experiment.curve import run_curve
from inflatables.experiment.protocol import Protocol
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI, TypeII
from inflatables.materials.material import Material
from inflatables.models.continuum import ContinuumModel
from inflatables.models.fabrication import Fabrication
from inflatables.solvers import SolverOptions


@pytest.fixture(scope="module")
def eighth():
    spec = TypeI.from_ratios(r_over_t=1.0)
    return spec, mesh_particle(spec, 1.0, 0, 2, "eighth")


def _volumes(mesh):
    from inflatables.core.mesh import tet_signed_volumes

    return tet_signed_volumes(mesh.nodes, mesh.tets[:, :4])


def test_the_regions_have_the_volume_of_the_seam_and_the_patch(eighth):
    """sum_e (s_e - 1) V_e = (ratio - 1) x the region's silicone volume (Voigt mean of
    each element): the seam |z| < 0.5 mm through the side wall R - t < rho < R; the
    patch rho < 2 mm through the 2 mm cap. An eighth holds an eighth of each."""
    spec, mesh = eighth
    v = _volumes(mesh)
    seam = Fabrication(seam_width=1.0, seam_modulus_ratio=3.0).modulus_scale(
        spec, mesh.nodes, mesh.tets
    )
    wall = math.pi * (10**2 - 8**2) * 1.0 / 8
    assert np.sum((seam - 1) * v) == pytest.approx(2.0 * wall, rel=0.02)
    patch = Fabrication(inlet_radius=2.0).modulus_scale(spec, mesh.nodes, mesh.tets)
    disc = math.pi * 2.0**2 * 2.0 / 4  # the quarter disc, z > H/2 - cap
    assert np.sum((patch - 1) * v) == pytest.approx(9.0 * disc, rel=0.03)
    assert patch.min() == 1.0 and patch.max() == pytest.approx(10.0)
    assert Fabrication().modulus_scale(spec, mesh.nodes, mesh.tets) is None
    assert Fabrication(seam_width=1.0).modulus_scale(spec, mesh.nodes, mesh.tets) is None


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"seam_width": -1.0}, "seam_width = -1.0 mm: allowed a length >= 0 mm"),
        ({"seam_modulus_ratio": 0.0}, "seam_modulus_ratio = 0.0: allowed 0.001 <= ratio"),
        ({"inlet_modulus_ratio": math.inf}, "inlet_modulus_ratio = inf"),
        ({"inlet_depth": 0.0}, "inlet_depth = 0.0 mm"),
    ],
)
def test_impossible_features_are_refused_with_the_parameter_named(kwargs, words):
    with pytest.raises(ValueError, match=words):
        Fabrication(**kwargs)


def test_features_must_fit_the_particle():
    spec = TypeII()
    with pytest.raises(ValueError, match="seam_width = 10 mm: allowed 0 <= seam_width < H"):
        Fabrication(seam_width=10.0).check(spec)
    with pytest.raises(ValueError, match="inlet_radius = 20 mm: allowed .* < R = 20 mm"):
        Fabrication(inlet_radius=20.0).check(spec)
    with pytest.raises(ValueError, match="inlet_depth = 6 mm: allowed .* <= H/2 = 5 mm"):
        Fabrication(inlet_radius=2.0, inlet_depth=6.0).check(spec)


def test_the_ideal_particle_keeps_its_records_and_cache_keys():
    assert "fabrication" not in ContinuumModel().describe()
    fab = Fabrication(seam_width=1.0, seam_modulus_ratio=2.0)
    assert ContinuumModel(fabrication=fab).describe()["fabrication"] == {
        "seam_width": 1.0, "seam_modulus_ratio": 2.0
    }  # fmt: skip


@pytest.mark.slow
def test_a_stiff_seam_stiffens_the_particle_and_a_ratio_of_one_changes_nothing():
    """k0 of r/t = 1 (2 mm mesh, one 0.35 mm step, neo-Hookean 30 kPa): a seam of modulus
    ratio 1 is the ideal particle bit for bit; a 2 mm seam of ratio 4 around the equator,
    where the wall bends most, stiffens it (measured +14%); so, less, does a stiff patch
    on the caps (+10%)."""
    spec = TypeI.from_ratios(r_over_t=1.0)
    material = Material("neo-hookean", (0.03,))
    mesh = mesh_particle(spec, 2.0, 0, 2, "eighth")
    protocol = Protocol((0.0,), closure=0.35)

    def k0(fab):
        model = ContinuumModel(material=material, fabrication=fab)
        return run_curve(spec, model, mesh, protocol, SolverOptions(), jobs=1).stiffness[0]

    ideal = k0(Fabrication())
    assert k0(Fabrication(seam_width=2.0, seam_modulus_ratio=1.0)) == ideal
    seam = k0(Fabrication(seam_width=2.0, seam_modulus_ratio=4.0))
    patch = k0(Fabrication(inlet_radius=3.0, inlet_modulus_ratio=4.0))
    assert seam / ideal > 1.05
    assert 1.0 < patch / ideal < seam / ideal
