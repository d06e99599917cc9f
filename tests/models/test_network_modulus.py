"""The spring network as an elastic solid: measured E and nu on a block."""

from __future__ import annotations

import numpy as np
import pytest

from inflatables.geometry.specimens import mesh_block
from inflatables.models.network_modulus import network_block_test
from inflatables.terms.springs import affine_modulus, spring_network


def test_affine_modulus_is_ns_ul_over_6():
    mesh = mesh_block(10.0, 1.0)
    net = spring_network(mesh, a=1.0, u_l=0.018)
    n_s = net.n_springs / mesh.volume()
    assert np.isclose(affine_modulus(net, mesh.volume()), n_s * 0.018 / 6)
    assert net.n_springs == 12 * len(mesh.tets)  # per-tet: every tet edge twice


def test_block_modulus_of_the_paper_network():
    """Per-tet springs, u_l = 0.018 N mm, 1 mm mesh: close to the paper's Y = 180 kPa."""
    test = network_block_test("per-tet", 1.0)
    youngs_kpa = test.youngs_modulus * 0.018 * 1e3
    assert 150 < youngs_kpa < 200
    # a central-force network is a Cauchy solid: nu near 1/4 (non-affine relaxation lowers it)
    assert 0.20 < test.poisson_ratio < 0.26
    unique = network_block_test("unique", 1.0)
    assert 15 < unique.youngs_modulus * 0.018 * 1e3 < 30  # ~26 kPa (affine)


def test_block_modulus_scales_as_inverse_volume_per_spring():
    e1 = network_block_test("per-tet", 1.0).youngs_modulus
    e2 = network_block_test("per-tet", 2.0).youngs_modulus
    assert np.isclose(e1 / e2, 8.0, rtol=0.02)  # same mesh scaled by 2: n_s / 8


@pytest.mark.parametrize("a", [0.0, 1.0])
def test_modulus_does_not_depend_on_a_at_small_strain(a):
    from inflatables.models.network_modulus import uniaxial_block_test

    test = uniaxial_block_test(lambda m: spring_network(m, a=a, u_l=1.0), 6.0, 1.5)
    ref = uniaxial_block_test(lambda m: spring_network(m, a=1.0, u_l=1.0), 6.0, 1.5)
    assert np.isclose(test.youngs_modulus, ref.youngs_modulus, rtol=1e-3)
