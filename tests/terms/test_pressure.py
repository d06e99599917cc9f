"""The cavity volume of curved (6-node) faces and its derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import finite_difference_gradient, finite_difference_hessian
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.terms.pressure import cavity_volume


@pytest.mark.slow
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
    assert np.isclose(v.value(x), v.value_and_gradient(x)[0], rtol=1e-14)


def test_flat_cavity_volume_gradient_is_the_vectorised_formula_to_the_bit(rng):
    """The linear faces' kernel sums as np.cross and np.bincount do (faces' a, then b,
    then c corners): the spring network's path between rough plates can turn on the
    last bit, so the kernel must not change it. Also against finite differences."""
    spec = TypeI.from_ratios(r_over_t=0.0)
    mesh = mesh_particle(spec, 2.0, order=1, symmetry="eighth")
    v = cavity_volume(mesh)
    x = mesh.nodes + 0.05 * rng.standard_normal(mesh.nodes.shape)
    a, b, c = (x[v.faces[:, i]] for i in range(3))
    vectors = np.concatenate([np.cross(b, c), np.cross(c, a), np.cross(a, b)]) / 6.0
    idx = v.faces.T.ravel()
    expected = np.stack([np.bincount(idx, weights=vectors[:, k], minlength=len(x))
                         for k in range(3)], axis=1)  # fmt: skip
    value, grad = v.value_and_gradient(x)
    assert np.array_equal(grad, expected)
    assert value == v.value(x) == float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0)
    assert abs(8 * v.value(mesh.nodes) / spec.cavity_volume() - 1) < 0.02  # flat facets
    assert np.abs(grad - finite_difference_gradient(v, x)).max() < 1e-6 * np.abs(grad).max()
