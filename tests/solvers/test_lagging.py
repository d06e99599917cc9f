"""A lagged state that follows the iterate: the consistent step, and a frictional closure
solved in one Newton run that lands where the fixed-point passes land."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from inflatables.experiment.protocol import Protocol, SolverStats
from inflatables.experiment.setup import experiment
from inflatables.experiment.steps import compress, inflate
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.materials.files import PRESETS
from inflatables.models.continuum import ContinuumModel
from inflatables.solvers.lagging import KRYLOV_TOL, coupled_step, gmres_cycle
from inflatables.solvers.policies import Staggering
from inflatables.units import kpa_to_mpa


def test_the_coupled_step_solves_the_unsymmetric_system(rng):
    """(H + C) d = rhs from H's solver alone: H SPD, C unsymmetric of low rank (as the
    slipping points make it); held DOFs neither move nor pass the coupling on."""
    n = 60
    a = rng.standard_normal((n, n))
    h = a @ a.T + n * np.eye(n)
    u, v = rng.standard_normal((n, 4)), rng.standard_normal((n, 4))
    c = 0.3 * u @ v.T
    rhs = rng.standard_normal(n)
    factor = sla.cho_factor(h)

    def solve(b):
        return sla.cho_solve(factor, b)

    exact = np.linalg.solve(h + c, rhs)
    d = coupled_step(solve, sp.csr_array(c), rhs, solve(rhs), rtol=1e-12)
    assert np.allclose(d, exact, rtol=1e-8, atol=1e-12)
    # the default, inexact step: within its tolerance of the preconditioned residual
    d = coupled_step(solve, sp.csr_array(c), rhs, solve(rhs))
    residual = np.linalg.norm(d + solve(c @ d) - solve(rhs)) / np.linalg.norm(solve(rhs))
    assert residual <= KRYLOV_TOL
    assert np.linalg.norm(d - exact) < 0.1 * np.linalg.norm(solve(rhs) - exact)

    fixed = np.zeros(n, dtype=bool)
    fixed[:5] = True
    held = h.copy()
    held[fixed, :] = 0.0
    held[:, fixed] = 0.0
    held[fixed, fixed] = 1.0
    factor = sla.cho_factor(held)
    rhs[fixed] = 0.0
    d = coupled_step(solve, sp.csr_array(c), rhs, solve(rhs), fixed, rtol=1e-12)
    keep = ~fixed
    expected = np.linalg.solve((h + c)[np.ix_(keep, keep)], rhs[keep])
    assert np.allclose(d[keep], expected, rtol=1e-8, atol=1e-12)
    assert np.all(d[fixed] == 0.0)


def test_one_gmres_cycle_is_scipys_without_its_closing_residual(rng):
    """gmres_cycle takes SciPy's iterate (restart vectors, maxiter=1) with one product
    fewer: SciPy checks the true residual after the cycle, a back-solve here."""
    n = 80
    a = np.eye(n) + 0.2 * rng.standard_normal((n, 6)) @ rng.standard_normal((6, n))
    b = rng.standard_normal(n)
    x0 = b + 0.1 * rng.standard_normal(n)
    products = {"scipy": 0, "ours": 0}

    def counted(name):
        def matvec(v):
            products[name] += 1
            return a @ v

        return matvec

    for rtol in (1e-3, 1e-10):
        products.update(scipy=0, ours=0)

        operator = spla.LinearOperator((n, n), matvec=counted("scipy"), dtype=float)
        expected, _ = spla.gmres(operator, b, x0=x0, rtol=rtol, atol=0.0, restart=30,
                                 maxiter=1)  # fmt: skip
        got = gmres_cycle(counted("ours"), b, x0, rtol, 30)
        assert np.allclose(got, expected, rtol=1e-12, atol=1e-14)
        assert products["ours"] == products["scipy"] - 1
        assert np.linalg.norm(a @ got - b) <= 1.01 * rtol * np.linalg.norm(b)
    assert np.array_equal(gmres_cycle(counted("ours"), np.zeros(n), x0, 1e-3, 30), np.zeros(n))


@pytest.mark.slow
def test_a_frictional_closure_follows_its_lag_to_the_passes_answer():
    """One pressure's compression sweep of a type I particle (paper neo-Hookean, 2 mm
    mesh, mu = 0.15): with the slip limit following the iterate, every closure step is
    one Newton run. Its plate forces are those of fixed-point passes settled to a lag
    change of 1e-8 (to 1e-8; the default passes, settled to 1e-4, are 1.4e-6 off), with
    half the factorisations of the default passes."""
    spec = TypeI.from_ratios(r_over_t=0.0)
    model = ContinuumModel(material=PRESETS["paper-neo-hookean"])
    mesh = mesh_particle(spec, 2.0, 0, *model.mesh_options)
    protocol = Protocol(pressures=(0.0, float(kpa_to_mpa(3.447))))
    exp = experiment(spec, model, mesh, protocol)
    x = inflate(exp, exp.factoriser(), SolverStats(), lambda n: None)[-1]
    following = compress(exp, x.pressure, x.x)
    passes = compress(replace(exp, staggering=Staggering(coupled=False)), x.pressure, x.x)
    settled = Staggering(coupled=False, tolerance=1e-8, passes=60)
    tight = compress(replace(exp, staggering=settled), x.pressure, x.x)
    assert np.all(following.forces[1:] > 0)
    assert np.allclose(following.forces, tight.forces, rtol=1e-8, atol=0)
    assert np.allclose(passes.forces, tight.forces, rtol=1e-5, atol=0)
    assert following.stats.factorizations < 0.7 * passes.stats.factorizations
