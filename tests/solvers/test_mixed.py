"""The element dilatations as condensed Newton unknowns: their derivatives against finite
differences, and the same equilibria as the Newton run on positions alone."""

from __future__ import annotations

import numpy as np

from inflatables import PRESETS, ContinuumModel, TypeI
from inflatables.core.energy import Total
from inflatables.geometry.meshing import mesh_particle
from inflatables.materials.material import Material
from inflatables.solvers import newton_minimize
from inflatables.solvers.linear import Cholesky
from inflatables.solvers.mixed import linearised_dilatation
from inflatables.terms.hyperelastic import hyperelastic
from inflatables.terms.pressure import PressureLoad, cavity_volume
from inflatables.units import PSI_IN_KPA


def test_dilatation_rates_and_curvature_match_finite_differences(p2_block, rng):
    term = hyperelastic(p2_block, Material("neo-hookean", (0.03,)))
    x = p2_block.nodes * [1.1, 0.95, 1.02] + 0.01 * rng.standard_normal(p2_block.nodes.shape)
    d = rng.standard_normal(x.shape)
    theta, rates = term.dilatations(x)
    h = 1e-6
    fd = (term.dilatations(x + h * d)[0] - term.dilatations(x - h * d)[0]) / (2 * h)
    linear = np.einsum("eai,eai->e", rates, d[term.cells])
    assert np.abs(fd - linear).max() < 1e-7 * np.abs(linear).max()
    assert np.allclose(linearised_dilatation(term, x, x + h * d), theta + h * linear, rtol=0,
                       atol=1e-13)  # fmt: skip
    # curvature: the derivative of sum_e w_e V_e theta_e's gradient along d
    w = rng.uniform(0.5, 2.0, len(theta))

    def gradient(y):
        r = term.dilatations(y)[1] * (w * term.volumes)[:, None, None]
        out = np.zeros_like(y)
        np.add.at(out, term.cells, r)
        return out

    fd_hd = (gradient(x + h * d) - gradient(x - h * d)) / (2 * h)
    hd = (term.dilatation_curvature(x, w).tocsr() @ d.ravel()).reshape(x.shape)
    assert np.abs(fd_hd - hd).max() < 1e-6 * np.abs(hd).max()


def test_condensed_newton_reaches_the_same_inflated_state():
    spec = TypeI.from_ratios(r_over_t=0.0)
    model = ContinuumModel(material=PRESETS["paper-neo-hookean"])
    mesh = mesh_particle(spec, 3.0, seed=0, order=2, symmetry="eighth")
    built = model.build(mesh, spec)
    energy = Total((built.elastic, PressureLoad(cavity_volume(mesh), 0.5 * PSI_IN_KPA * 1e-3)))
    tol = 1e-10 * built.force_scale
    plain = newton_minimize(energy, mesh.nodes, tol, fixed=built.fixed)
    mixed = newton_minimize(energy, mesh.nodes, tol, fixed=built.fixed, dilatation=built.elastic)
    assert plain.converged and mixed.converged
    volume = cavity_volume(mesh)
    assert abs(volume.value(mixed.x) / volume.value(plain.x) - 1) < 1e-9
    assert np.abs(mixed.x - plain.x).max() < 1e-7  # mm
    # from a nearby state, the factorisation in hand carries the next run by back-solves
    linear = Cholesky()
    first = newton_minimize(energy, mesh.nodes, tol, fixed=built.fixed, linear=linear,
                            dilatation=built.elastic)  # fmt: skip
    nudged = PressureLoad(cavity_volume(mesh), 0.5 * PSI_IN_KPA * 1e-3 * (1 + 1e-4))
    again = newton_minimize(Total((built.elastic, nudged)), first.x, tol, fixed=built.fixed,
                            linear=linear, dilatation=built.elastic, reuse_factor=True)  # fmt: skip
    assert again.converged and again.stats["reused"] >= 1
    assert again.stats["factorizations"] < again.iterations
