"""The Ogden law (N terms), added through the law registry alone: derivatives against finite
differences, the closed-form uniaxial stress, and the neo-Hookean special case."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import finite_difference_gradient, finite_difference_hessian, sampled_dofs
from inflatables.materials.homogeneous import uniaxial_nominal_stress
from inflatables.materials.laws import LAWS
from inflatables.materials.material import Material
from inflatables.solvers import newton_minimize
from inflatables.terms.hyperelastic import hyperelastic

#: Three terms with exponents of both signs (mu_i alpha_i > 0 each), MPa and -.
THREE_TERMS = (0.02, 1.5, 0.004, 5.0, -0.001, -2.0)


def ogden_uniaxial(constants, lam):
    """P = sum_i (2 mu_i / alpha_i) (l^(alpha_i - 1) - l^(-alpha_i/2 - 1)), incompressible."""
    return sum(2 * mu / a * (lam ** (a - 1) - lam ** (-a / 2 - 1))
               for mu, a in zip(constants[::2], constants[1::2], strict=True))  # fmt: skip


def test_ogden_is_registered_with_its_shear_modulus():
    law = LAWS["ogden"]
    assert law.kind == "stretches" and law.constant_names(4) == (
        "mu_1",
        "alpha_1",
        "mu_2",
        "alpha_2",
    )
    assert Material("ogden", THREE_TERMS).shear_modulus == pytest.approx(0.02 + 0.004 - 0.001)
    with pytest.raises(ValueError, match="groups of 2"):
        Material("ogden", (0.02, 1.5, 0.004))
    with pytest.raises(ValueError, match="non-zero"):
        Material("ogden", (0.02, 0.0))


@pytest.mark.slow
def test_ogden_gradient_and_hessian(p2_block, rng):
    term = hyperelastic(p2_block, Material("ogden", THREE_TERMS, kappa_ratio=10))
    x = p2_block.nodes * [1.1, 0.95, 1.02] + 0.01 * rng.standard_normal(p2_block.nodes.shape)
    dofs = sampled_dofs(rng, x, count=40)
    e, g = term.value_and_gradient(x)
    g_fd = finite_difference_gradient(term, x, dofs=dofs)
    assert np.abs(g.flat[dofs] - g_fd.flat[dofs]).max() < 1e-6 * np.abs(g).max()
    h = term.hessian(x).tocsr()
    assert abs(h - h.T).max() < 1e-12 * abs(h).max()
    h_fd = finite_difference_hessian(term, x, dofs=dofs)
    assert np.abs(h[:, dofs].toarray() - h_fd[:, dofs]).max() < 1e-6 * abs(h).max()


@pytest.mark.slow
def test_one_term_with_alpha_2_is_neo_hookean(p2_block, rng):
    """W = (mu/2)(I1bar - 3) either way: energy, gradient and Hessian agree to round-off,
    also at the undeformed state, where all three stretches are equal (forces relative to
    mu h^2 = 0.06 N, the force of a unit strain on a 1 mm element face)."""
    ogden = hyperelastic(p2_block, Material("ogden", (0.06, 2.0)))
    neo = hyperelastic(p2_block, Material("neo-hookean", (0.03,)))
    for x in (
        p2_block.nodes,
        p2_block.nodes * 1.05 + 0.01 * rng.standard_normal((len(p2_block.nodes), 3)),
    ):
        (e1, g1), (e2, g2) = ogden.value_and_gradient(x), neo.value_and_gradient(x)
        assert e1 == pytest.approx(e2, rel=1e-12, abs=1e-15)
        assert np.abs(g1 - g2).max() < 1e-12 * 0.06
        h1, h2 = ogden.hessian(x).toarray(), neo.hessian(x).toarray()
        assert np.abs(h1 - h2).max() < 1e-12 * np.abs(h2).max()


@pytest.mark.slow
def test_uniaxial_nominal_stress_matches_the_closed_form(p2_block):
    """Block [0, 2]^3 mm, symmetry planes held, top face stretched; lateral faces free."""
    material = Material("ogden", THREE_TERMS)
    term = hyperelastic(p2_block, material)
    X = p2_block.nodes
    top = np.abs(X[:, 2] - 2.0) < 1e-9
    fixed = np.abs(X) < 1e-9
    fixed[top, 2] = True
    for lam in (0.8, 1.5, 2.0):
        exact = ogden_uniaxial(THREE_TERMS, lam)
        assert uniaxial_nominal_stress(material, lam) == pytest.approx(exact, rel=1e-12)
        x = X * np.array([lam**-0.5, lam**-0.5, lam])
        result = newton_minimize(term, x, 1e-12, fixed=fixed).require()
        nominal = term.value_and_gradient(result.x)[1][top, 2].sum() / 2.0**2
        assert abs(nominal / exact - 1) < 2e-3  # K = 1000 mu: as for the invariant laws


def test_an_inverted_element_gives_nan_energy_not_an_error(p2_block):
    """A line-search trial may invert an element; the energy is then NaN (rejected by the
    line search), as for the invariant laws, rather than an exception from eigh."""
    term = hyperelastic(p2_block, Material("ogden", THREE_TERMS))
    x = p2_block.nodes.copy()
    x[p2_block.tets[0, 0]] = x[p2_block.tets[0, 1:4]].mean(axis=0) * 3.0  # fold one element
    energy, gradient = term.value_and_gradient(x)
    assert np.isnan(energy)
