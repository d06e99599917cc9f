"""Contact is a parameter of every model: the spring network between flat frictional plates,
the continuum between the rough sphere lattice, and the lattice on an eighth model."""

from __future__ import annotations

import numpy as np
import pytest

from inflatables.core.mesh import mirror_eighth
from inflatables.experiment.curve import run_curve
from inflatables.experiment.protocol import Protocol
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.models.contact import FlatContact, RoughContact
from inflatables.models.continuum import ContinuumModel
from inflatables.models.network import SpringModel

K0_ONLY = Protocol((0.0,))


def k0(model, spec, mesh) -> float:
    return run_curve(spec, model, mesh, K0_ONLY, jobs=1).k0


def test_rough_lattice_on_an_eighth_is_an_eighth_of_the_whole(rng):
    """With each node weighted by its share of the whole particle and the left plate the
    mirror image, the eighth's lattice energy is exactly 1/8 of the whole particle's at a
    mirror-symmetric state, and its plate force 1/4 of the whole plate's."""
    spec = TypeI.from_ratios(r_over_t=1.0)
    eighth = mesh_particle(spec, 2.0, 0, order=2, symmetry="eighth")
    whole, source, signs = mirror_eighth(eighth, with_map=True)
    model = ContinuumModel(contact=RoughContact())
    part = model.build(eighth, spec).contact
    full = ContinuumModel(contact=RoughContact(), symmetry="full").build(whole, spec).contact
    x8 = eighth.nodes * [1.02, 0.99, 0.97]
    x8 = x8 + 0.02 * rng.standard_normal(x8.shape) * (np.abs(eighth.nodes) > 1e-9)
    x = x8[source] * signs  # the same state, mirrored
    _, right = part.touching(x8)
    left_full, right_full = full.touching(x)
    assert right_full == pytest.approx(right, rel=1e-12) and left_full == pytest.approx(-right)
    part, full = part.moved(None, right - 0.4), full.moved(0.4 - right, right - 0.4)
    assert part.n_contacts(x8) > 10
    assert 8 * part.value(x8) == pytest.approx(full.value(x), rel=1e-12)
    assert 4 * part.plate_forces(x8)[0] == pytest.approx(full.plate_forces(x)[0], rel=1e-12)
    assert full.plate_forces(x)[1] == pytest.approx(full.plate_forces(x)[0], rel=1e-12)


@pytest.mark.slow
def test_spring_network_between_flat_frictional_plates():
    """The network (2 mm mesh, E = 180 kPa) compressed by flat plates with Coulomb
    friction: mu = 0.15 nearly sticks (k0 within 5% of mu = inf; measured 0.314 and
    0.322 N/mm), and both load from the first step, where the rough lattice's spheres
    let the surface nodes nestle into its gaps first (no force at 0.35 mm)."""
    spec = TypeI.from_ratios(r_over_t=0.0)
    mesh = mesh_particle(spec, 2.0, 0)
    curves = {
        name: run_curve(spec, SpringModel(a=0.0, youngs_modulus=0.18, contact=c), mesh, K0_ONLY,
                        jobs=1)
        for name, c in (("0.15", FlatContact(0.15)), ("inf", FlatContact(np.inf)),
                        ("rough", RoughContact()))
    }  # fmt: skip
    sticking, coulomb = curves["inf"].k0, curves["0.15"].k0
    assert 0.95 * sticking < coulomb < sticking
    assert 0.25 < coulomb < 0.4  # N/mm
    assert curves["0.15"].records[0].forces[1] > 0.05 and curves["rough"].records[0].forces[1] == 0


@pytest.mark.slow
def test_rough_lattice_approaches_flat_plates_as_the_mesh_is_refined():
    """The lattice's spheres (d_s = 0.75 <l0>) leave gaps of depth d_s (1 - 1/sqrt 2) that
    the surface sinks into before it bears load: k0 on the lattice is 41% below that on
    sticking flat plates at a 2 mm mesh and 20% below at the paper's 1 mm (the deficit
    shrinks with the corrugation); for the continuum on an eighth model, 14% at 2 mm."""
    spec = TypeI.from_ratios(r_over_t=0.0)
    deficit = {}
    for h in (2.0, 1.0):
        mesh = mesh_particle(spec, h, 0)
        rough, flat = (k0(SpringModel(a=0.0, youngs_modulus=0.18, contact=c), spec, mesh)
                       for c in (RoughContact(), FlatContact(np.inf)))  # fmt: skip
        deficit[h] = 1 - rough / flat
    assert deficit[2.0] == pytest.approx(0.41, abs=0.05)
    assert deficit[1.0] == pytest.approx(0.20, abs=0.05)
    eighth = mesh_particle(spec, 2.0, 0, order=2, symmetry="eighth")
    rough = k0(ContinuumModel(contact=RoughContact()), spec, eighth)
    flat = k0(ContinuumModel(contact=FlatContact(0.0)), spec, eighth)
    assert 1 - rough / flat == pytest.approx(0.15, abs=0.05)  # measured 0.123 and 0.144 N/mm
