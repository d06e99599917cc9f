"""Flat frictional plates: derivatives, and Coulomb friction that sticks, then slips."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import finite_difference_gradient, finite_difference_hessian, sampled_dofs
from inflatables.terms.flat_plates import flat_plates


@pytest.mark.parametrize("mu", [0.0, 0.15, np.inf])
def test_flat_plate_contact_and_friction_derivatives(p2_block, rng, mu):
    plates = flat_plates(p2_block, normal_stiffness=5.0, mu=mu)
    x = p2_block.nodes + 0.01 * rng.standard_normal(p2_block.nodes.shape)
    plates = plates.moved(-0.05, 1.9).with_anchors(x)
    x = x + np.array([0.0, 0.03, -0.02]) + 0.01 * rng.standard_normal(x.shape)
    plates = plates.relagged(x)  # in contact with a tangential offset: some stick, some slip
    assert plates.n_contacts(x) > 5
    near = x[:, 0] > 1.6  # nodes of faces touching the right plate
    dofs = sampled_dofs(rng, x, near, count=40)
    e, g = plates.value_and_gradient(x)
    g_fd = finite_difference_gradient(plates, x, dofs=dofs)
    assert np.abs(g.flat[dofs] - g_fd.flat[dofs]).max() < 1e-6 * np.abs(g).max()
    h = plates.hessian(x).tocsr()
    h_fd = finite_difference_hessian(plates, x, dofs=dofs)
    assert np.abs(h[:, dofs].toarray() - h_fd[:, dofs]).max() < 1e-5 * abs(h).max()


def test_coulomb_friction_sticks_then_slips_with_history(p2_block):
    """A block pressed on the right plate and dragged along y: the tangential force grows
    as k_t s while k_t s < mu p, then stays at mu N; the anchors then follow."""
    mu, k = 0.3, 5.0
    x0 = p2_block.nodes.copy()
    plates = flat_plates(p2_block, normal_stiffness=k, mu=mu).moved(-10.0, 1.99)
    plates = plates.with_anchors(x0).relagged(x0)
    normal = plates.plate_forces(x0)[0]
    assert normal > 0
    forces = []
    for shift in (1e-4, 2e-3, 5e-3, 1e-2):
        x = x0 + [0.0, shift, 0.0]
        ty = plates.value_and_gradient(x)[1][:, 1].sum()
        forces.append(ty)
    assert np.isclose(forces[0], k * 1e-4 * np.sum(plates.weights[plates.lag_pressure > 0]))
    assert np.isclose(forces[-1], mu * normal, rtol=1e-9)  # full slip: Coulomb
    assert forces[2] <= mu * normal * (1 + 1e-12)
    slid = plates.committed(x0 + [0.0, 1e-2, 0.0])
    # after the step the slipping points dragged their anchors: going back releases force
    back = slid.value_and_gradient(x0 + [0.0, 1e-2 - 1e-4, 0.0])[1][:, 1].sum()
    assert 0 < back < forces[-1]


@pytest.mark.slow
def test_the_lag_coupling_completes_the_tangent_of_the_following_friction(p2_block, rng):
    """With the slip limit taken at x itself (relagged(x)), the gradient's derivative is
    the lagged Hessian plus lag_coupling: checked against central differences of
    x -> gradient of the plates relagged at x, in contact with many points slipping."""
    plates = flat_plates(p2_block, normal_stiffness=5.0, mu=0.3)
    x = p2_block.nodes + 0.01 * rng.standard_normal(p2_block.nodes.shape)
    plates = plates.moved(-0.05, 1.9).with_anchors(x)
    x = x + np.array([0.0, 0.03, -0.02]) + 0.01 * rng.standard_normal(x.shape)
    at = plates.relagged(x)
    coupling = at.lag_coupling(x)
    assert coupling is not None and coupling.nnz > 0
    tangent = (at.hessian(x).tocsr() + coupling).toarray()
    assert np.abs(tangent - tangent.T).max() > 1e-3 * np.abs(tangent).max()  # unsymmetric
    near = np.flatnonzero((x[:, 0] > 1.6).repeat(3))
    h = 1e-7
    worst = 0.0
    for dof in rng.choice(near, 30, replace=False):
        step = np.zeros(x.size)
        step[dof] = h
        step = step.reshape(x.shape)
        g_plus = plates.relagged(x + step).value_and_gradient(x + step)[1].ravel()
        g_minus = plates.relagged(x - step).value_and_gradient(x - step)[1].ravel()
        column = (g_plus - g_minus) / (2 * h)
        worst = max(worst, np.abs(column - tangent[:, dof]).max())
    assert worst < 1e-5 * np.abs(tangent).max()
    # without the coupling the lagged Hessian alone misses the normal-tangential terms
    lagged_only = at.hessian(x).tocsr().toarray()
    assert np.abs(lagged_only - tangent).max() > 1e-2 * np.abs(tangent).max()


def test_no_coupling_without_slip_or_friction(p2_block):
    x = p2_block.nodes.copy()
    for mu in (0.0, np.inf):
        plates = flat_plates(p2_block, normal_stiffness=5.0, mu=mu).moved(-10.0, 1.99)
        plates = plates.with_anchors(x).relagged(x)
        assert plates.lag_coupling(x) is None  # frictionless, or sticking everywhere
    plates = flat_plates(p2_block, normal_stiffness=5.0, mu=0.3).moved(-10.0, 1.99)
    plates = plates.with_anchors(x).relagged(x)
    assert plates.lag_coupling(x) is None  # pressed, not dragged: every point sticks
