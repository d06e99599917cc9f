"""What the sweeps of one curve share, built once: the model on its mesh, the protocol,
the cavity volume, the equilibrium policy, the closures and the fill-reducing ordering
(:class:`Experiment`, made by :func:`experiment`), and the factorisers a sweep starts from.

It is plain data: a curve's compression sweeps may run in forked processes, which
inherit it once (:mod:`inflatables.experiment.schedule`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.contracts import BuiltModel, ParticleModel, ParticleSpec
from ..core.mesh import Mesh
from ..solvers import (
    Cholesky,
    SolverOptions,
    dof_permutation,
)
from ..solvers.linear import fill_reducing_ordering
from ..solvers.policies import Equilibrium, Staggering
from ..terms.pressure import CavityVolume, QuadraticCavityVolume, cavity_volume
from .protocol import Protocol, WarmStart


@dataclass(frozen=True, eq=False)
class Experiment:
    """What every sweep of one curve shares. Plain data: the compression sweeps may run in
    other processes, which inherit it when they are forked (:class:`Compressions`).

    solve : the equilibrium policy (method, force tolerance in N, FIRE fallback).
    closures : plate closures of the compression steps (mm).
    ordering : fill-reducing node ordering of the mesh, for the linear solvers.
    warm : where the equilibria start (the states of a nearby problem's curve), or None.
    """

    particle: ParticleSpec
    mesh: Mesh
    built: BuiltModel
    protocol: Protocol
    volume: CavityVolume | QuadraticCavityVolume
    solve: Equilibrium
    closures: np.ndarray
    ordering: np.ndarray
    staggering: Staggering = Staggering()
    warm: WarmStart | None = None

    def factoriser(self) -> Cholesky:
        """A fresh sparse Cholesky with the mesh's ordering. Between smooth plates the held
        DOFs leave its pattern; between rough ones they stay as identity rows: on the
        corrugated lattice a last-bit change of a factor can select another local
        minimum (up to 2.6% in the spring network's k on the type II study), so that
        path is kept as its results were computed."""
        return Cholesky(dof_permutation(self.ordering), drop_held=self.built.contact.smooth)

    def sweep_factoriser(self) -> Cholesky:
        """The factoriser of a compression sweep: this process's last one if it was made for
        the same ordering, its numeric state dropped (:meth:`Cholesky.forget`), so that
        the sweeps a process runs on one mesh share the sparsity pattern and the symbolic
        analysis and each still starts as on a fresh factoriser."""
        key = self.ordering.tobytes()
        kept = _SWEEP_FACTORISER.get(key)
        if kept is None:
            _SWEEP_FACTORISER.clear()
            kept = _SWEEP_FACTORISER[key] = self.factoriser()
        kept.forget()
        return kept


#: The last sweep factoriser of this process, by the ordering it was made for.
_SWEEP_FACTORISER: dict[bytes, Cholesky] = {}


ONE_PLATE_MIRRORED = (
    "moving = 'one': this model is cut by the symmetry plane x = 0 and simulates one plate; "
    "it can only close both (the same equilibrium, translated); use the full model "
    "(symmetry 'full') to move one plate"
)


def experiment(
    spec: ParticleSpec,
    model: ParticleModel,
    mesh: Mesh,
    protocol: Protocol,
    solver: SolverOptions | None = None,
    built: BuiltModel | None = None,
    warm: WarmStart | None = None,
) -> Experiment:
    """What the sweeps of one curve share: the model built on ``mesh`` (unless ``built``),
    the equilibrium policy from ``solver`` and the model's defaults, the closures
    (``warm``: where the equilibria start, :class:`WarmStart`)."""
    built = built if built is not None else model.build(mesh, spec)
    protocol.fit_window(spec.radius)  # the closure against the particle's size
    if protocol.moving == "one" and built.contact.touching(mesh.nodes)[0] is None:
        raise ValueError(ONE_PLATE_MIRRORED)
    solver = (solver or SolverOptions()).resolved(model.default_solver, model.default_force_tol)
    assert solver.method is not None and solver.force_tol is not None
    solve = Equilibrium(
        solver.method, solver.force_tol * built.force_scale, max_time=solver.max_time,
        max_iterations=solver.max_iterations, max_step=solver.max_step * mesh.mean_edge_length(),
        fixed=built.fixed, dilatation=built.dilatation,
    )  # fmt: skip
    return Experiment(spec, mesh, built, protocol, cavity_volume(mesh), solve,
                      protocol.closures(spec.radius),
                      fill_reducing_ordering(mesh.nodes, mesh.coupled_pairs),
                      warm=warm)  # fmt: skip
