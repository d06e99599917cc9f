"""Plates at any normals: derivatives, forces, first contact, and the two flat plates."""

from __future__ import annotations

import numpy as np

from helpers import finite_difference_gradient, finite_difference_hessian, sampled_dofs
from inflatables.packing.confinement import normals_of
from inflatables.terms.confining_plates import confining_plates
from inflatables.terms.flat_plates import flat_plates


def test_confining_plate_derivatives_and_forces(p2_block, rng):
    """Three plates at 120 degrees cut into a block: gradient and Hessian against central
    differences; the plates' forces are the gradient's resultant along each normal."""
    plates = confining_plates(p2_block, 5.0, normals_of((0.0, 120.0, 240.0)))
    x = p2_block.nodes - 1.0 + 0.01 * rng.standard_normal(p2_block.nodes.shape)
    plates = plates.moved(plates.touching(x) - 0.15)
    assert np.all(plates.plate_forces(x) > 0)
    dofs = sampled_dofs(rng, x, count=60)
    e, g = plates.value_and_gradient(x)
    assert np.isclose(e, plates.value(x))
    g_fd = finite_difference_gradient(plates, x, dofs=dofs)
    assert np.abs(g.flat[dofs] - g_fd.flat[dofs]).max() < 1e-6 * np.abs(g).max()
    h = plates.hessian(x).tocsr()
    h_fd = finite_difference_hessian(plates, x, dofs=dofs)
    assert np.abs(h[:, dofs].toarray() - h_fd[:, dofs]).max() < 1e-5 * abs(h).max()
    # a plate is pushed by what crosses it: the total force on the solid is -sum F_i n_i
    assert np.allclose(g.sum(axis=0), plates.plate_forces(x) @ plates.normals, atol=1e-12)


def test_two_opposite_plates_are_the_flat_plates(p2_block, rng):
    """Normals +-x at offsets (1.9, 0.05) store the energy of flat plates at x = 1.9 and
    x = -0.05, with the same gradient and plate forces."""
    x = p2_block.nodes + 0.01 * rng.standard_normal(p2_block.nodes.shape)
    flat = flat_plates(p2_block, 5.0, mu=0.0).moved(-0.05, 1.9)
    ours = confining_plates(p2_block, 5.0, normals_of((0.0, 180.0))).moved([1.9, 0.05])
    assert np.isclose(ours.value(x), flat.value(x), rtol=1e-12)
    assert np.allclose(ours.value_and_gradient(x)[1], flat.value_and_gradient(x)[1],
                       rtol=1e-12, atol=1e-14)  # fmt: skip
    assert np.allclose(ours.plate_forces(x), flat.plate_forces(x), rtol=1e-12)
    untouched = confining_plates(p2_block, 5.0, normals_of((0.0, 180.0)))
    assert np.allclose(untouched.touching(p2_block.nodes), [2.0, 0.0], atol=1e-12)
