"""Minimisers: exact solutions, agreement between methods, honest non-convergence."""

from __future__ import annotations

import numpy as np
import pytest

from inflatables.core.energy import Total
from inflatables.core.hessian import BlockHessian
from inflatables.experiment.analysis import rigid_align
from inflatables.models.network import SpringModel
from inflatables.solvers import (
    Cholesky,
    ConvergenceError,
    dof_permutation,
    fire_minimize,
    minimize,
    newton_minimize,
    quasi_newton_minimize,
)
from inflatables.solvers.linear import NotPositiveDefinite, fill_reducing_ordering
from inflatables.solvers.result import max_node_force
from inflatables.terms.pressure import PressureLoad, cavity_volume


class Quadratic:
    """E = 1/2 (x - c)^T A (x - c) + 1/4 sum (x - c)^4 on N nodes, A SPD block-diagonal."""

    def __init__(self, n, rng):
        q = rng.standard_normal((n, 3, 3))
        self.a = q @ np.swapaxes(q, 1, 2) + 0.5 * np.eye(3)
        self.c = rng.standard_normal((n, 3))
        self.n = n

    def value(self, x):
        return self.value_and_gradient(x)[0]

    def value_and_gradient(self, x):
        d = x - self.c
        ad = np.einsum("nij,nj->ni", self.a, d)
        return 0.5 * np.sum(d * ad) + 0.25 * np.sum(d**4), ad + d**3

    def hessian(self, x, definite=False):
        d = x - self.c
        k = self.a + np.einsum("ni,ij->nij", 3 * d**2, np.eye(3))
        idx = np.arange(self.n)
        return BlockHessian(self.n, idx, idx, k)


@pytest.mark.parametrize("method", ["quasi-newton", "newton", "fire"])
def test_minimisers_find_the_exact_minimum(method, rng):
    energy = Quadratic(40, rng)
    result = minimize(energy, np.zeros((40, 3)), method, force_tol=1e-12)
    assert result.converged and result.max_force < 1e-12
    assert np.abs(result.x - energy.c).max() < 1e-11


def test_iteration_limit_is_reported_not_hidden(rng):
    energy = Quadratic(40, rng)
    for result in (
        fire_minimize(energy, np.zeros((40, 3)), 1e-12, max_steps=5),
        newton_minimize(energy, np.zeros((40, 3)), 1e-12, max_iter=1),
        quasi_newton_minimize(energy, np.zeros((40, 3)), 1e-12, max_iter=1),
    ):
        assert not result.converged
        with pytest.raises(ConvergenceError, match="did not converge"):
            result.require()


class Runaway:
    """E = sum |x|^2 / 2 - x^4 / 4 per coordinate: unbounded below past |x| = 1."""

    def value(self, x):
        return float(np.sum(0.5 * x**2 - 0.25 * x**4))

    def value_and_gradient(self, x):
        return self.value(x), x - x**3

    def hessian(self, x, definite=False):
        idx = np.arange(len(x))
        return BlockHessian(len(x), idx, idx, np.einsum("ni,ij->nij", 1 - 3 * x**2, np.eye(3)))


def test_fire_stops_a_runaway_before_it_overflows():
    """Past the barrier the energy falls without bound (a pressure past a limit point):
    FIRE reports a divergence, with the last finite state, and no numpy overflow."""
    import warnings

    x0 = np.full((4, 3), 1.2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow would raise here
        result = fire_minimize(Runaway(), x0, 1e-10, max_steps=100_000)
    assert not result.converged and "diverged" in result.message
    assert np.all(np.isfinite(result.x)) and np.abs(result.x - x0).max() <= 10 * 1.0
    assert result.iterations < 100_000
    with pytest.raises(ConvergenceError):
        result.require()


def test_quasi_newton_reports_a_network_past_its_limit_point_as_diverged(
    paper_particle, coarse_mesh
):
    """Past its limit point a spring network balloons: the largest force grows without
    end. The run says so within a few iterations instead of stalling for STALL of them;
    below the limit the same network converges."""
    from inflatables.solvers.quasi_newton import STALL

    built = SpringModel(a=0.0, youngs_modulus=0.18).build(coarse_mesh, paper_particle)
    volume = cavity_volume(coarse_mesh)
    for pressure, holds in ((3.4e-3, True), (0.05, False)):  # MPa
        energy = Total((built.elastic, PressureLoad(volume, pressure)))
        result = quasi_newton_minimize(energy, coarse_mesh.nodes.copy(), 1e-10)
        assert result.converged is holds
        if not holds:
            assert result.message.startswith("diverged") and result.iterations < STALL / 10
            assert result.max_force > 1e4 * max_node_force(
                energy.value_and_gradient(coarse_mesh.nodes)[1]
            )


def test_cholesky_reports_indefinite_matrices():
    idx = np.arange(2)
    blocks = np.array([np.eye(3), -np.eye(3)])
    with pytest.raises(NotPositiveDefinite):
        Cholesky().factor_shifted(BlockHessian(2, idx, idx, blocks), 1e-8)


@pytest.fixture(scope="module")
def inflation_problem(paper_particle, coarse_mesh):
    built = SpringModel(a=0.0, youngs_modulus=0.18).build(coarse_mesh, paper_particle)
    energy = Total((built.elastic, PressureLoad(cavity_volume(coarse_mesh), 3.4e-3)))
    return built, energy


def test_fire_newton_and_quasi_newton_reach_the_same_inflated_state(coarse_mesh, inflation_problem):
    built, energy = inflation_problem
    tol = 1e-12 * built.force_scale
    perm = dof_permutation(fill_reducing_ordering(coarse_mesh.nodes, coarse_mesh.edges))
    states = {}
    for method in ("fire", "newton", "quasi-newton"):
        result = minimize(
            energy, coarse_mesh.nodes, method, tol, linear=Cholesky(perm), max_step=0.5
        )
        assert result.converged and result.max_force < tol, method
        states[method] = rigid_align(result.x, coarse_mesh.nodes)
    for method in ("newton", "quasi-newton"):
        assert np.abs(states[method] - states["fire"]).max() < 1e-8  # mm


@pytest.mark.slow
def test_methods_agree_on_a_compression_step_from_the_same_start(paper_particle, default_mesh):
    """At the paper's resolution all three land on FIRE's state (within 0.5%).

    On coarse meshes (d_s = 0.75 <l0> of 1.5 mm) the rough lattice has neighbouring minima
    a Newton step can reach and FIRE does not; the protocol is meant for <l0> ~ 1 mm.
    """
    built = SpringModel(a=0.0).build(default_mesh, paper_particle)
    energy = Total((built.elastic, PressureLoad(cavity_volume(default_mesh), 3.4e-3)))
    tol = 1e-12 * built.force_scale
    start = rigid_align(
        quasi_newton_minimize(energy, default_mesh.nodes, tol, max_step=0.5).x,
        default_mesh.nodes,
    )
    left, right = built.contact.touching(start)
    plates = built.contact.moved(left + 0.175, right - 0.175)
    problem = Total((*energy.terms, plates))
    forces, states = {}, {}
    for method in ("fire", "newton", "quasi-newton"):
        result = minimize(problem, start, method, tol, max_step=0.5)
        assert result.converged and result.max_force < tol, method
        forces[method] = plates.plate_forces(result.x)
        states[method] = result.x
        assert np.isclose(*forces[method], rtol=1e-9)  # both plates feel the same force
    for method in ("newton", "quasi-newton"):
        assert np.isclose(forces[method][0], forces["fire"][0], rtol=1e-6)
        assert np.abs(states[method] - states["fire"]).max() < 1e-6  # mm
