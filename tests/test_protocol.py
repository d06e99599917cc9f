"""The compression protocol: closures, fits, scaling invariance, the paper's physics."""

from __future__ import annotations

import numpy as np
import pytest

from inflatables.analysis import fit_stiffness, particle_size, top_fraction_mean
from inflatables.geometry import TypeI
from inflatables.meshing import mesh_particle
from inflatables.models.network import SpringModel
from inflatables.protocol import PressureLimitError, Protocol, run_curve
from inflatables.solvers import SolverOptions
from inflatables.units import PSI_IN_KPA


def test_closures_follow_the_paper():
    closures = Protocol((0.0,)).closures(radius=10.0)
    assert np.allclose(closures, [0.35, 0.70, 1.05, 1.40, 1.75, 2.0])  # 10% of 2R = 2 mm


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"pressures": (0.0, -1e-3)}, "pressures"),
        ({"pressures": (1e-3, 2e-3)}, "start at 0"),
        ({"pressures": (0.0, 2e-3, 1e-3)}, "increase"),
        ({"pressures": (0.0,), "step": 0.0}, "step"),
        ({"pressures": (0.0,), "max_strain": 0.8}, "max_strain"),
        ({"pressures": (0.0,), "fit_max_strain": 0.2}, "fit_max_strain"),
    ],
)
def test_bad_protocol_options_are_named(kwargs, name):
    with pytest.raises(ValueError, match=name):
        Protocol(**kwargs)


def test_bad_solver_and_model_options_are_named():
    with pytest.raises(ValueError, match="solver"):
        SolverOptions(method="lbfgs")
    with pytest.raises(ValueError, match="a = 1.5"):
        SpringModel(a=1.5)
    with pytest.raises(ValueError, match="construction"):
        SpringModel(construction="per-edge")
    with pytest.raises(ValueError, match="u_l"):
        SpringModel(u_l=-1.0)


def test_stiffness_fit():
    d = np.r_[0, 0.35, 0.7, 1.05, 1.4, 1.75, 2.0]
    f = 0.2 * d + 0.01 * d**2 + 0.003
    k, b = fit_stiffness(d, f, 2.0)
    assert np.isclose(k, np.polyfit(d, f, 1)[0]) and np.isclose(b, np.polyfit(d, f, 1)[1])
    k0, b0 = fit_stiffness(d, 0.2 * d, 2.0, through_origin=True)
    assert np.isclose(k0, 0.2) and b0 == 0.0
    assert np.isclose(fit_stiffness(d, f, 1.05)[0], np.polyfit(d[:4], f[:4], 1)[0])


def test_top_fraction_counts_multiplicity():
    values = np.array([5.0, 4.0, 3.0, 2.0, 1.0])
    assert np.isclose(top_fraction_mean(values, 0.4), 4.5)
    # the 5 counted twice fills the top 2 of 6: mean 5
    assert np.isclose(top_fraction_mean(values, 2 / 6, weights=[2, 1, 1, 1, 1]), 5.0)
    assert np.isclose(top_fraction_mean(values, 0.5, weights=[2, 1, 1, 1, 1]), 14 / 3)


def test_particle_size_of_the_mesh(default_mesh):
    radius, height = particle_size(default_mesh.nodes, default_mesh.outer_faces)
    assert abs(radius - 10.0) < 2e-3 and abs(height - 10.0) < 1e-9


def test_k_is_proportional_to_size_at_fixed_ratios(paper_particle, coarse_mesh):
    """Same mesh scaled by s, fixed modulus (u_l ~ s^3), plate step ~ s: k(s) = s k(1)."""
    pressures = (0.0, 2.0e-3)
    curves = []
    for s in (1.0, 1.5):
        model = SpringModel(a=0.0, u_l=0.018 * 8 * s**3)  # 8: coarse mesh holds 2 kPa
        curves.append(
            run_curve(
                paper_particle.scaled(s),
                model,
                coarse_mesh.scaled(s),
                Protocol(pressures, step=0.35 * s),
            )
        )
    assert np.allclose(curves[1].stiffness / curves[0].stiffness, 1.5, rtol=1e-6)
    r0 = [r.radius for r in curves[0].records]
    r1 = [r.radius for r in curves[1].records]
    assert np.allclose(np.array(r1) / r0, 1.5, rtol=1e-9)


def test_pressure_beyond_the_limit_is_an_error(paper_particle, coarse_mesh):
    # one spring per unique edge on a 2 mm mesh: Y ~ 3 kPa, cannot hold 1 psi
    model = SpringModel(a=0.0, construction="unique")
    with pytest.raises(PressureLimitError, match="cannot be held"):
        run_curve(
            paper_particle,
            model,
            coarse_mesh,
            Protocol((0.0, PSI_IN_KPA * 1e-3)),
            SolverOptions(max_time=20),
        )


@pytest.mark.slow
@pytest.mark.parametrize("r_over_t, sign", [(0.0, -1), (2.0, +1)])
def test_paper_physics_sign_of_dk_dp_for_a0(r_over_t, sign):
    """a = 0: k falls with p at r/t = 0 and rises at r/t = 2 (paper Fig. 6, Sec. III B)."""
    spec = TypeI.from_ratios(r_over_t=r_over_t)
    mesh = mesh_particle(spec, 1.0, 0)
    curve = run_curve(spec, SpringModel(a=0.0), mesh, Protocol((0.0, 0.4 * PSI_IN_KPA * 1e-3)))
    change = curve.stiffness[1] / curve.k0 - 1
    assert sign * change > 0.02  # measured: -0.087 at r/t = 0, +0.049 at r/t = 2
    assert 0.1 < curve.k0 < 0.4  # N/mm


@pytest.mark.parametrize("r_over_t, fillet, sign", [(0.0, "0mm", -1), (2.0, "4mm", +1)])
def test_experiments_have_the_same_sign_of_dk_dp(r_over_t, fillet, sign):
    """The measured k(p) (../shared/reference) falls at r/t = 0 and rises at r/t = 2 by 0.4 psi,
    as the a = 0 network does in test_paper_physics_sign_of_dk_dp_for_a0."""
    from conftest import REFERENCE

    path = (REFERENCE / "Inflatable-particles" / "Experimental data" / "Type I particles"
            / f"k_vs_P_cylinder_fillet_{fillet}.txt")  # fmt: skip
    if not path.exists():
        pytest.skip(f"reference data not found at {path} (clone with ../shared beside it)")
    psi, k = np.loadtxt(path, comments="#", usecols=(0, 3), ndmin=2).T
    assert psi[0] == 0 and np.isclose(psi[-1], 1.0)
    at = int(np.argmin(np.abs(psi - 0.4)))
    assert sign * (k[at] / k[0] - 1) > 0.02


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
