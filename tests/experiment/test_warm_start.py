"""A curve started from a nearby problem's states (issue 31: the inverse fit's Jacobian
columns and trial points): the same equilibria to the force tolerance, fewer iterations."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from inflatables.experiment.curve import run_curve
from inflatables.experiment.protocol import Protocol, WarmStart
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.materials.material import Material
from inflatables.models.contact import FlatContact
from inflatables.models.continuum import ContinuumModel

SPEC = TypeI.from_ratios(r_over_t=0.0)
PROTOCOL = Protocol((0.0, 0.0017237, 0.0034474), closure=0.7)  # 0, 0.25, 0.5 psi; 2 steps


def model(c10: float) -> ContinuumModel:
    return ContinuumModel(material=Material("yeoh", (c10, 0.00125, 0.0), kappa_ratio=1000.0),
                          contact=FlatContact(friction=0.15))  # fmt: skip


@pytest.fixture(scope="module")
def mesh():
    return mesh_particle(SPEC, 3.0, 0, *model(0.0285).mesh_options)


@pytest.fixture(scope="module")
def nearby(mesh):
    """The curve at C10 = 28.5 kPa (its states kept) and the cold curve 0.1% stiffer."""
    base = run_curve(SPEC, model(0.0285), mesh, PROTOCOL, jobs=1, keep_states=True)
    cold = run_curve(SPEC, model(0.0285 * 1.001), mesh, PROTOCOL, jobs=1)
    return base, cold


def test_a_warm_started_curve_reaches_the_same_k_in_fewer_iterations(mesh, nearby):
    base, cold = nearby
    warm = run_curve(SPEC, model(0.0285 * 1.001), mesh, PROTOCOL, jobs=1,
                     warm=WarmStart.from_curve(base))  # fmt: skip
    change = np.max(np.abs(warm.stiffness - cold.stiffness) / cold.stiffness)
    moved = np.max(np.abs(base.stiffness - cold.stiffness) / cold.stiffness)
    assert change < 1e-8 and moved > 1e-4  # the perturbation shows, the start does not
    assert warm.solver_stats["equilibria"] == cold.solver_stats["equilibria"]
    assert warm.solver_stats["iterations"] < 0.7 * cold.solver_stats["iterations"]
    # run in two processes (the forked sweeps inherit the warm start): the same k
    two = run_curve(SPEC, model(0.0285 * 1.001), mesh, PROTOCOL, jobs=2,
                    warm=WarmStart.from_curve(base))  # fmt: skip
    assert np.array_equal(two.stiffness, warm.stiffness)


def test_a_warm_start_holds_only_what_it_kept(mesh, nearby):
    base, cold = nearby
    with pytest.raises(ValueError, match="keep_states=True"):
        WarmStart.from_curve(cold)
    warm = WarmStart.from_curve(base)
    assert len(warm.closed[1]) == 2 and warm.closed[1][0].shape == mesh.nodes.shape
    assert warm.inflated_at(0.0017237, mesh.nodes.shape) is warm.inflated[1]
    assert warm.inflated_at(0.005, mesh.nodes.shape) is None  # a pressure it did not reach
    assert warm.closed_at(0.0017237, 5, mesh.nodes.shape) is None  # nor a closure
    assert warm.closed_at(0.0017237, 0, (3, 3)) is None  # another mesh
    # a warm start for other pressures changes nothing
    other = replace(warm, pressures=tuple(p + 1.0 for p in warm.pressures))
    again = run_curve(SPEC, model(0.0285 * 1.001), mesh, PROTOCOL, jobs=1, warm=other)
    assert np.array_equal(again.stiffness, cold.stiffness)


def test_a_warm_start_that_fails_is_tried_once_then_solved_without_it(mesh, nearby):
    """A warm state the solver cannot start from (here: not a number) costs one failed
    attempt; the step is then solved as without a warm start (not cut: a cut closure
    changes friction's path, and k by 2e-4 here)."""
    base, cold = nearby
    warm = WarmStart.from_curve(base)
    broken = replace(warm, inflated=tuple(np.full_like(x, np.nan) for x in warm.inflated),
                     closed=tuple(tuple(np.full_like(x, np.nan) for x in c)
                                  for c in warm.closed))  # fmt: skip
    again = run_curve(SPEC, model(0.0285 * 1.001), mesh, PROTOCOL, jobs=1, warm=broken)
    assert again.solver_stats["cuts"] == 0
    assert np.allclose(again.stiffness, cold.stiffness, rtol=1e-8, atol=0)
