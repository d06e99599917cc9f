"""Type II particles: geometry, meshes, symmetry reduction and the command line."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from helpers import eighth_and_full_k0
from inflatables.cli import main
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import GeometryError, TypeII
from inflatables.terms.pressure import cavity_volume

#: The authors' label key (r/t, Ra/t, R/t, H/t) for three of the particles.
A, G, M = (1.5, 6, 10, 5), (0.1, 6, 10, 5), (0.75, 3, 5, 2.5)


def particle(ratios, **kw) -> TypeII:
    rt, rat, Rt, ht = ratios
    return TypeII.from_ratios(r_over_t=rt, Ra_over_t=rat, R_over_t=Rt, h_over_t=ht,
                              thickness=20.0 / Rt, **kw)  # fmt: skip


@pytest.mark.slow
def test_label_key_particles_have_the_paper_size():
    for ratios in (A, G, M):
        p = particle(ratios)
        assert (p.radius, p.height) == (20.0, 10.0)  # R = 20 mm, H = 10 mm for all
    a = particle(A)
    assert (a.thickness, a.pillar_radius, a.fillet_radius) == (2.0, 12.0, 3.0)
    assert a.scaled(1.25).radius == 25.0 and a.scaled(1.25).Ra_over_t == 6.0


@pytest.mark.slow
def test_cavity_volume_matches_the_analytic_ring():
    """Pappus for the ring Ra < rho < R - t, |z| < H/2 - t with its four rounded corners
    (A: a stadium, corners 3 mm filling the 6 mm ring): the 10-node mesh of the eighth
    holds it to 0.04% (A, G) and 0.5% (M: a 2 mm tall cavity), the 4-node whole mesh
    converges at second order."""
    for ratios, tol in ((A, 4e-4), (G, 4e-4), (M, 6e-3)):  # M: 2 mm elements, 2 mm cavity
        p = particle(ratios)
        m = mesh_particle(p, 2.0, 0, order=2, symmetry="eighth")
        assert abs(8 * cavity_volume(m).value(m.nodes) / p.cavity_volume() - 1) < tol
    p = particle(G)
    ring = math.pi * (18**2 - 12**2) * 6  # sharp-cornered ring, minus the 0.2 mm fillets
    assert 0 < ring - p.cavity_volume() < 0.01 * ring
    p, errors = particle(A), []
    for h in (2.0, 1.0):
        m = mesh_particle(p, h, 0)
        errors.append(abs(cavity_volume(m).value(m.nodes) / p.cavity_volume() - 1))
    assert errors[1] < errors[0] / 2.5  # measured 4.5e-2 -> 1.3e-2 (second order)


@pytest.mark.slow
def test_eighth_and_mirrored_full_model_give_the_same_k():
    eighth, full = eighth_and_full_k0(particle(A), 4.0)  # coarse: the same mesh twice
    assert np.isclose(eighth, full, rtol=1e-6)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"pillar_radius": 18.0}, "pillar_radius Ra = 18 mm.*Ra < R - t = 18 mm"),
        ({"pillar_radius": 0.0}, "pillar_radius Ra"),
        ({"thickness": 5.0}, "cap thickness = 5 mm.*2 x 5 < H = 10"),
        ({"fillet_radius": 6.0}, "fillet_radius r = 6 mm.*\\[0, 5\\]"),
        ({"pillar_fillet_radius": 3.5}, "pillar_fillet_radius = 3.5 mm.*\\[0, 3\\]"),
        ({"cavity_fillet_radius": 3.0, "pillar_fillet_radius": 3.0, "pillar_radius": 13.0},
         "must fit the ring width R - t - Ra = 5 mm"),
        ({"cavity_corner": "round"}, "cavity_corner"),
    ],
)  # fmt: skip
def test_bad_type_ii_geometry_names_the_parameter(kwargs, words):
    with pytest.raises(GeometryError, match=words):
        TypeII(**kwargs)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["neo-hookean", "springs"])
def test_type_ii_from_the_command_line(tmp_path, model):
    out = tmp_path / model
    code = main(["simulate", "--particle", "II", "--r-over-t", "1.5", "--Ra-over-t", "6",
                 "--R-over-t", "10", "--h-over-t", "5", "--t", "2", "--model", model,
                 "--pressures", "0,0.4psi", "--mesh-size", "2", "--no-vtu", "--quiet",
                 "--out", str(out)])  # fmt: skip
    assert code == 0
    with open(out / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert float(rows[0]["radius_mm"]) == pytest.approx(20.0, abs=0.01)  # outer radius R(p)
    assert float(rows[1]["radius_mm"]) > 20.0 and float(rows[1]["k_over_k0"]) > 1.0  # stiffens


def test_type_ii_options_are_checked(tmp_path, capsys):
    code = main(["simulate", "--particle", "I", "--Ra-over-t", "6", "--out", str(tmp_path / "x")])
    assert code == 2 and "--particle II only" in capsys.readouterr().err
    code = main(
        ["simulate", "--particle", "II", "--Ra-over-t", "9.5", "--out", str(tmp_path / "y")]
    )
    err = capsys.readouterr().err  # names the option as typed, and the allowed range
    assert code == 2 and "--Ra-over-t 9.5" in err and "Ra/t < R/t - 1 = 9" in err


@pytest.mark.slow
def test_small_fillets_on_coarse_quadratic_meshes_are_remeshed_valid():
    """Particle F (1 mm cavity fillets) at 2 mm gave inverted curved tetrahedra and G
    (0.2 mm fillets) at 1 mm a detached surface triangle; both are remeshed the careful way."""
    from inflatables.core.elements import reference_gradients
    from inflatables.studies.type_ii_paper import type_ii_particle

    for label, h in (("F", 2.0), ("G", 1.0)):
        spec = type_ii_particle(label)
        mesh = mesh_particle(spec, h, 0, order=2, symmetry="eighth")
        _, weights = reference_gradients(mesh.nodes, mesh.tets, 2)
        assert np.all(weights > 0)
        assert abs(8 * cavity_volume(mesh).value(mesh.nodes) / spec.cavity_volume() - 1) < 5e-3
