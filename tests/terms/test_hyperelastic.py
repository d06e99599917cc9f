"""Hyperelastic terms: derivatives against finite differences, closed forms of each law."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from helpers import finite_difference_gradient, finite_difference_hessian, sampled_dofs
from inflatables.core.energy import Total
from inflatables.geometry.specimens import mesh_spherical_shell, thick_sphere_pressure
from inflatables.materials.homogeneous import uniaxial_nominal_stress
from inflatables.materials.material import Material
from inflatables.solvers import newton_minimize
from inflatables.terms.hyperelastic import hyperelastic
from inflatables.terms.pressure import PressureLoad, cavity_volume

MATERIALS = [
    Material("neo-hookean", (0.03,)),
    Material("mooney-rivlin", (0.02, 0.01)),
    Material("yeoh", (0.0145, 0.0001, 0.00005)),
]
# Each law's kernel compiles on first use (seconds): Mooney-Rivlin's checks run with the slow ones.
LAWS = [
    pytest.param(m, id=m.law, marks=[pytest.mark.slow] if m.law == "mooney-rivlin" else [])
    for m in MATERIALS
]


@pytest.mark.parametrize("material", LAWS)
def test_hyperelastic_gradient_and_hessian(p2_block, rng, material):
    term = hyperelastic(p2_block, Material(material.law, material.constants, kappa_ratio=10))
    x = p2_block.nodes * [1.1, 0.95, 1.02] + 0.01 * rng.standard_normal(p2_block.nodes.shape)
    dofs = sampled_dofs(rng, x, count=40)
    e, g = term.value_and_gradient(x)
    g_fd = finite_difference_gradient(term, x, dofs=dofs)
    assert np.abs(g.flat[dofs] - g_fd.flat[dofs]).max() < 1e-6 * np.abs(g).max()
    h = term.hessian(x).tocsr()
    assert abs(h - h.T).max() < 1e-12 * abs(h).max()
    h_fd = finite_difference_hessian(term, x, dofs=dofs)
    assert np.abs(h[:, dofs].toarray() - h_fd[:, dofs]).max() < 1e-6 * abs(h).max()


@pytest.mark.parametrize("material", LAWS)
def test_uniaxial_nominal_stress_matches_the_closed_form(p2_block, material):
    """Block [0, 2]^3 mm, symmetry planes held, top face stretched; lateral faces free."""
    side = 2.0
    term = hyperelastic(p2_block, material)
    X = p2_block.nodes
    top = np.abs(X[:, 2] - side) < 1e-9
    fixed = np.abs(X) < 1e-9
    fixed[top, 2] = True
    for lam in (0.8, 1.5, 2.0):
        x = X * np.array([lam**-0.5, lam**-0.5, lam])
        result = newton_minimize(term, x, 1e-12, fixed=fixed).require()
        nominal = term.value_and_gradient(result.x)[1][top, 2].sum() / side**2
        exact = uniaxial_nominal_stress(material, lam)  # incompressible uniaxial tension
        assert abs(nominal / exact - 1) < 2e-3  # K = 1000 mu: measured 3e-4 to 1e-3


def test_thick_sphere_inflation_matches_the_closed_form():
    inner, outer, mu = 5.0, 10.0, 0.06
    mesh = mesh_spherical_shell(inner, outer, 2.5, order=2)
    energy = hyperelastic(mesh, Material("neo-hookean", (mu / 2,)))
    volume = cavity_volume(mesh)
    fixed = np.abs(mesh.nodes) < 1e-9
    x = mesh.nodes
    for p in (0.01, 0.03, 0.04):  # inner stretch up to 1.36
        x = newton_minimize(Total((energy, PressureLoad(volume, p))), x, 1e-12, fixed=fixed).x
        stretch = np.linalg.norm(x[mesh.cavity_nodes], axis=1).mean() / inner
        assert abs(thick_sphere_pressure(stretch, inner, outer, mu) / p - 1) < 2e-3


@pytest.mark.slow
@pytest.mark.parametrize(
    "material",
    [MATERIALS[2], Material("ogden", (0.02, 2.0, 0.005, -1.5))],
    ids=lambda m: m.law,
)
def test_a_heterogeneous_modulus_keeps_gradient_and_hessian_exact(p2_block, rng, material):
    """Per-element moduli (a seam, a patch): the derivatives still match finite
    differences, and the volumetric part uses K_e = s_e K."""
    material = Material(material.law, material.constants, kappa_ratio=10)
    scale = rng.uniform(0.5, 3.0, p2_block.tets.shape[0])
    term = hyperelastic(p2_block, material, modulus_scale=scale)
    assert np.allclose(term.bulk_modulus, scale * material.bulk_modulus)
    x = p2_block.nodes * [1.1, 0.95, 1.02] + 0.01 * rng.standard_normal(p2_block.nodes.shape)
    dofs = sampled_dofs(rng, x, count=40)
    _, g = term.value_and_gradient(x)
    g_fd = finite_difference_gradient(term, x, dofs=dofs)
    assert np.abs(g.flat[dofs] - g_fd.flat[dofs]).max() < 1e-6 * np.abs(g).max()
    h = term.hessian(x).tocsr()
    h_fd = finite_difference_hessian(term, x, dofs=dofs)
    assert np.abs(h[:, dofs].toarray() - h_fd[:, dofs]).max() < 1e-6 * abs(h).max()


def test_a_uniform_modulus_scale_scales_energy_gradient_and_hessian(p2_block, rng):
    """s_e = 2.5 everywhere is the material with every modulus x 2.5; s_e = 1 is the
    homogeneous term, bit for bit."""
    material = MATERIALS[1]
    x = p2_block.nodes * [1.05, 0.97, 1.01] + 0.01 * rng.standard_normal(p2_block.nodes.shape)
    plain = hyperelastic(p2_block, material)
    ones = hyperelastic(p2_block, material, modulus_scale=np.ones(p2_block.tets.shape[0]))
    scaled = hyperelastic(p2_block, material, modulus_scale=np.full(p2_block.tets.shape[0], 2.5))
    e0, g0 = plain.value_and_gradient(x)
    e1, g1 = ones.value_and_gradient(x)
    e2, g2 = scaled.value_and_gradient(x)
    assert e1 == e0 and np.array_equal(g1, g0)
    assert np.array_equal(ones.hessian(x).tocsr().toarray(), plain.hessian(x).tocsr().toarray())
    assert e2 == pytest.approx(2.5 * e0, rel=1e-13)
    assert np.allclose(g2, 2.5 * g0, rtol=1e-12, atol=1e-14 * np.abs(g0).max())
    h0, h2 = plain.hessian(x).tocsr(), scaled.hessian(x).tocsr()
    assert abs(h2 - 2.5 * h0).max() < 1e-12 * abs(h2).max()
    with pytest.raises(ValueError, match="modulus_scale"):
        hyperelastic(p2_block, material, modulus_scale=np.zeros(p2_block.tets.shape[0]))


@pytest.mark.parametrize("material", MATERIALS[::2], ids=lambda m: m.law)
def test_the_i1_kernel_gives_the_general_kernels_blocks(p2_block, rng, material):
    """Laws of I1bar alone (neo-Hookean, Yeoh) take their own Hessian kernel (no tangent
    formed); its blocks are the general kernel's to round-off, heterogeneous moduli too."""
    scale = rng.uniform(0.5, 2.0, p2_block.tets.shape[0])
    fast = hyperelastic(p2_block, material, modulus_scale=scale)
    general = replace(fast, i1_kernel=False)
    x = p2_block.nodes * [1.1, 0.95, 1.02] + 0.005 * rng.standard_normal(p2_block.nodes.shape)
    b_fast, b_general = fast.hessian(x).blocks, general.hessian(x).blocks
    assert np.abs(b_fast - b_general).max() < 1e-13 * np.abs(b_general).max()
    (e_fast, g_fast), (e_general, g_general) = (t.value_and_gradient(x) for t in (fast, general))
    assert e_fast == pytest.approx(e_general, rel=1e-13)
    assert np.abs(g_fast - g_general).max() < 1e-13 * np.abs(g_general).max()
    for t in (fast, general):  # the fused kernels' dilatations are the general ones
        t.value_and_gradient(x)
    assert np.allclose(fast.dilatations(x)[1], general.dilatations(x)[1], rtol=1e-13, atol=0)


@pytest.mark.parametrize("material", MATERIALS[::2], ids=lambda m: m.law)
def test_an_inverted_element_has_no_energy_in_either_kernel(p2_block, material):
    """J < 0 at a point: the energy is NaN (a line search rejects the step), fused or not."""
    fast = hyperelastic(p2_block, material)
    x = p2_block.nodes.copy()
    x[p2_block.tets[0, 0]] = x[p2_block.tets[0, 1:4]].mean(axis=0) * 2 - x[p2_block.tets[0, 0]]
    for term in (fast, replace(fast, i1_kernel=False)):
        assert np.isnan(term.value_and_gradient(x)[0])
