"""Solver policies: the FIRE fallback of a stalled (quasi-)Newton equilibrium."""

from __future__ import annotations

import pytest

from inflatables.experiment.curve import run_curve
from inflatables.experiment.protocol import Protocol
from inflatables.models.network import SpringModel
from inflatables.solvers import SolverOptions


@pytest.mark.slow
def test_a_stalled_quasi_newton_equilibrium_is_finished_by_fire(paper_particle, coarse_mesh,
                                                                monkeypatch):  # fmt: skip
    """The quasi-Newton stall on the rough lattice ("no descent step"): the protocol finishes
    that equilibrium with FIRE and goes on; k equals the unstalled run's within the force
    tolerance's effect, and the fallback is counted."""
    from dataclasses import replace

    from inflatables.solvers import policies as proto

    model = SpringModel(a=0.0, u_l=0.018 * 8)
    args = (paper_particle, model, coarse_mesh, Protocol((0.0,)), SolverOptions(force_tol=1e-9))
    plain = run_curve(*args)
    real, calls = proto.minimize, []

    def stall_third_call(energy, x0, method, *a, **kw):
        calls.append(method)
        result = real(energy, x0, method, *a, **kw)
        if len(calls) == 3:  # the second compression step, after its quasi-Newton run
            return replace(result, converged=False, max_force=1.0, message="no descent step "
                           "found along the Newton direction of the exact or the projected "
                           "Hessian", x=x0)  # fmt: skip
        return result

    monkeypatch.setattr(proto, "minimize", stall_third_call)
    curve = run_curve(*args, jobs=1)
    assert calls[:4] == ["quasi-newton"] * 3 + ["fire"]
    assert curve.solver_stats["fallbacks"] == 1 and curve.solver_stats["fallback_fire_steps"] > 0
    assert curve.stiffness[0] == pytest.approx(plain.stiffness[0], rel=1e-6)
