"""Shared test helpers: the reference data folder, finite differences, and the eighth-vs-full
comparison of the continuum model. Tests import them as ``from helpers import ...``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from inflatables.geometry.meshing import mesh_particle

REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference"


def finite_difference_gradient(energy, x, h=1e-6, dofs=None):
    """Central differences of the energy; only ``dofs`` (flat indices) if given, else all."""
    g = np.zeros_like(x)
    for k in range(x.size) if dofs is None else dofs:
        xp, xm = x.copy(), x.copy()
        xp.flat[k] += h
        xm.flat[k] -= h
        g.flat[k] = (energy.value(xp) - energy.value(xm)) / (2 * h)
    return g


def finite_difference_hessian(energy, x, h=1e-6, dofs=None):
    """Columns of the Hessian by central differences of the gradient (``dofs`` only)."""
    n = x.size
    hess = np.zeros((n, n))
    for k in range(n) if dofs is None else dofs:
        xp, xm = x.copy(), x.copy()
        xp.flat[k] += h
        xm.flat[k] -= h
        hess[:, k] = (
            energy.value_and_gradient(xp)[1] - energy.value_and_gradient(xm)[1]
        ).ravel() / (2 * h)
    return hess


def sampled_dofs(rng, x, mask=None, count=60):
    """A reproducible random subset of flat DOF indices (restricted to ``mask`` nodes)."""
    nodes = np.arange(len(x)) if mask is None else np.flatnonzero(mask)
    picked = rng.choice(nodes, size=min(count, len(nodes)), replace=False)
    return (3 * picked[:, None] + np.arange(3)).ravel()


def eighth_and_full_k0(spec, mesh_size: float) -> tuple[float, float]:
    """k0 (N/mm) of the continuum model on an eighth mesh and on the same mesh mirrored
    whole, over one 0.35 mm compression step, each to |F| < 1e-10 N."""
    from inflatables.core.mesh import mirror_eighth
    from inflatables.experiment.curve import run_curve
    from inflatables.experiment.protocol import Protocol
    from inflatables.models.continuum import ContinuumModel
    from inflatables.solvers import SolverOptions

    eighth = mesh_particle(spec, mesh_size, order=2, symmetry="eighth")
    strain = 0.35 / (2 * spec.radius)
    protocol = Protocol((0.0,), max_strain=strain, fit_max_strain=strain)
    return tuple(
        run_curve(spec, ContinuumModel(symmetry=name), mesh, protocol,
                  SolverOptions(force_tol=1e-10), jobs=1).k0
        for name, mesh in (("eighth", eighth), ("full", mirror_eighth(eighth)))
    )  # fmt: skip
