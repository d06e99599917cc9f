"""The cavity volume of curved (6-node) faces and its derivatives."""

from __future__ import annotations

import numpy as np

from helpers import finite_difference_gradient, finite_difference_hessian
from inflatables.geometry import TypeI
from inflatables.meshing import mesh_particle
from inflatables.terms.pressure import cavity_volume


def test_quadratic_cavity_volume_and_its_derivatives(rng):
    spec = TypeI.from_ratios(r_over_t=2.0)
    eighth = mesh_particle(spec, 1.0, order=2, symmetry="eighth")
    v = cavity_volume(eighth)
    assert abs(8 * v.value(eighth.nodes) / spec.cavity_volume() - 1) < 3e-5  # curved faces
    coarse = mesh_particle(spec, 2.0, order=2, symmetry="eighth")
    v = cavity_volume(coarse)
    x = coarse.nodes + 0.05 * rng.standard_normal(coarse.nodes.shape)
    g = v.value_and_gradient(x)[1]
    assert np.abs(g - finite_difference_gradient(v, x)).max() < 1e-6 * np.abs(g).max()
    h = v.hessian(x).toarray()
    assert np.abs(h - finite_difference_hessian(v, x)).max() < 1e-6 * np.abs(h).max()
