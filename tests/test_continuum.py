"""The continuum model: hyperelastic laws, quadratic pressure, frictional plates, symmetry."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import (
    eighth_and_full_k0,
    finite_difference_gradient,
    finite_difference_hessian,
    sampled_dofs,
)
from inflatables.energy import Total
from inflatables.geometry import TypeI
from inflatables.materials import Material
from inflatables.mesh import mirror_eighth
from inflatables.meshing import mesh_particle
from inflatables.models.contact import FlatContact
from inflatables.models.continuum import ContinuumModel
from inflatables.protocol import Protocol, run_curve
from inflatables.solvers import SolverOptions, newton_minimize
from inflatables.terms.flat_plates import flat_plates
from inflatables.terms.hyperelastic import hyperelastic
from inflatables.terms.pressure import PressureLoad, cavity_volume
from inflatables.verification import (
    mesh_block,
    mesh_spherical_shell,
    thick_sphere_pressure,
    uniaxial_nominal_stress,
)

LAWS = [
    Material("neo-hookean", (0.03,)),
    Material("mooney-rivlin", (0.02, 0.01)),
    Material("yeoh", (0.0145, 0.0001, 0.00005)),
]


@pytest.fixture(scope="module")
def p2_block():
    return mesh_block(2.0, 1.0, order=2)


@pytest.mark.parametrize("material", LAWS, ids=lambda m: m.law)
def test_hyperelastic_gradient_and_hessian(p2_block, rng, material):
    term = hyperelastic(p2_block, Material(material.law, material.constants, kappa_ratio=10))
    x = p2_block.nodes * [1.1, 0.95, 1.02] + 0.01 * rng.standard_normal(p2_block.nodes.shape)
    dofs = sampled_dofs(rng, x, count=40)
    e, g = term.value_and_gradient(x)
    g_fd = finite_difference_gradient(term, x, dofs=dofs)
    assert np.abs(g.flat[dofs] - g_fd.flat[dofs]).max() < 1e-6 * np.abs(g).max()
    h = term.hessian(x).tocsr()
    assert abs(h - h.T).max() < 1e-12 * abs(h).max()
    h_fd = finite_difference_hessian(term, x, dofs=dofs)
    assert np.abs(h[:, dofs].toarray() - h_fd[:, dofs]).max() < 1e-6 * abs(h).max()


@pytest.mark.parametrize("material", LAWS, ids=lambda m: m.law)
def test_uniaxial_nominal_stress_matches_the_closed_form(p2_block, material):
    """Block [0, 2]^3 mm, symmetry planes held, top face stretched; lateral faces free."""
    side = 2.0
    term = hyperelastic(p2_block, material)
    X = p2_block.nodes
    top = np.abs(X[:, 2] - side) < 1e-9
    fixed = np.abs(X) < 1e-9
    fixed[top, 2] = True
    for lam in (0.8, 1.5, 2.0):
        x = X * np.array([lam**-0.5, lam**-0.5, lam])
        result = newton_minimize(term, x, 1e-12, fixed=fixed).require()
        nominal = term.value_and_gradient(result.x)[1][top, 2].sum() / side**2
        exact = uniaxial_nominal_stress(material, lam)  # incompressible uniaxial tension
        assert abs(nominal / exact - 1) < 2e-3  # K = 1000 mu: measured 3e-4 to 1e-3


def test_thick_sphere_inflation_matches_the_closed_form():
    inner, outer, mu = 5.0, 10.0, 0.06
    mesh = mesh_spherical_shell(inner, outer, 2.5, order=2)
    energy = hyperelastic(mesh, Material("neo-hookean", (mu / 2,)))
    volume = cavity_volume(mesh)
    fixed = np.abs(mesh.nodes) < 1e-9
    x = mesh.nodes
    for p in (0.01, 0.03, 0.04):  # inner stretch up to 1.36
        x = newton_minimize(Total((energy, PressureLoad(volume, p))), x, 1e-12, fixed=fixed).x
        stretch = np.linalg.norm(x[mesh.cavity_nodes], axis=1).mean() / inner
        assert abs(thick_sphere_pressure(stretch, inner, outer, mu) / p - 1) < 2e-3


def test_quadratic_cavity_volume_and_its_derivatives(rng):
    spec = TypeI.from_ratios(r_over_t=2.0)
    eighth = mesh_particle(spec, 1.0, order=2, symmetry="eighth")
    v = cavity_volume(eighth)
    assert abs(8 * v.value(eighth.nodes) / spec.cavity_volume() - 1) < 3e-5  # curved faces
    coarse = mesh_particle(spec, 2.0, order=2, symmetry="eighth")
    v = cavity_volume(coarse)
    x = coarse.nodes + 0.05 * rng.standard_normal(coarse.nodes.shape)
    g = v.value_and_gradient(x)[1]
    assert np.abs(g - finite_difference_gradient(v, x)).max() < 1e-6 * np.abs(g).max()
    h = v.hessian(x).toarray()
    assert np.abs(h - finite_difference_hessian(v, x)).max() < 1e-6 * np.abs(h).max()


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


def test_eighth_and_mirrored_full_model_give_the_same_k():
    eighth, full = eighth_and_full_k0(TypeI.from_ratios(r_over_t=2.0), 2.0)
    assert np.isclose(eighth, full, rtol=1e-6)


def test_continuum_options_are_validated():
    with pytest.raises(ValueError, match="law"):
        Material("no-such-law", (0.03,))
    with pytest.raises(ValueError, match="constant"):
        Material("yeoh", (0.03,))
    with pytest.raises(ValueError, match="shear modulus"):
        Material("mooney-rivlin", (0.01, -0.02))
    with pytest.raises(ValueError, match="friction"):
        ContinuumModel(contact=FlatContact(friction=-1.0))
    with pytest.raises(ValueError, match="needs a mesh"):
        ContinuumModel().build(mesh_particle(TypeI(), 2.0), TypeI())


def test_plane_section_of_the_eighth_is_the_exact_cross_section():
    """y = 0 is a symmetry plane of the eighth: its cut is the quarter profile, whose area
    is R H/2 - (R - t)(H/2 - t) = 26 mm^2 for r/t = 0; a cut of the mirrored whole mesh
    through the same plane gives four times it."""
    from inflatables.analysis import plane_section

    spec = TypeI()
    eighth = mesh_particle(spec, 2.0, order=2, symmetry="eighth")

    def area(polygons):  # shoelace formula in the x-z plane
        return sum(0.5 * abs(np.dot(q[:, 0], np.roll(q[:, 2], -1)) -
                             np.dot(q[:, 2], np.roll(q[:, 0], -1))) for q in polygons)  # fmt: skip

    polys, source = plane_section(eighth.nodes, eighth.nodes, eighth.tets, axis=1)
    assert np.isclose(area(polys), 26.0, rtol=1e-9)
    assert len(np.unique(source)) == len(source)
    full = mirror_eighth(eighth)
    polys, _ = plane_section(full.nodes, full.nodes, full.tets, axis=1)
    assert np.isclose(area(polys), 104.0, rtol=1e-9)  # each plane face taken once
    moved = full.nodes + np.array([0.0, 0.0, 3.0])  # current positions are what is drawn
    polys_moved, _ = plane_section(full.nodes, moved, full.tets, axis=1)
    assert np.allclose(np.concatenate(polys_moved)[:, 2] - np.concatenate(polys)[:, 2], 3.0)


def test_limit_point_is_recognised_from_the_pressure_volume_path():
    """A thin neo-Hookean balloon, p = 2 mu (t/R)(1/l - 1/l^7), has its pressure maximum at
    l = 7^(1/6) = 1.383: approaching it, dp/dV -> 0 and the diagnosis says limit point;
    far from it, it does not."""
    from inflatables.protocol import _limit_diagnosis

    lam = np.linspace(1.0, 1.37, 12)
    p = 2 * 0.03 * 0.1 * (1 / lam - lam**-7)
    v = 4 / 3 * np.pi * (10 * lam) ** 3
    assert "a limit point" in _limit_diagnosis(list(zip(p, v, strict=True)))
    early = _limit_diagnosis(list(zip(p[:3], v[:3], strict=True)))  # slope still 69%
    assert "not a limit point" in early
    assert "Too few" in _limit_diagnosis([(0.0, 1.0), (0.1, 2.0)])


def test_compression_increments_are_cut_when_they_do_not_converge():
    """With Newton limited to 6 iterations per pass, some 0.35 mm closures fail and are
    halved; the curve completes and k agrees with the uncut run to 1e-4 (the friction path
    is finer, so not exactly)."""
    spec = TypeI.from_ratios(r_over_t=2.0)
    model = ContinuumModel()
    mesh = mesh_particle(spec, 2.0, 0, *model.mesh_options)
    protocol = Protocol((0.0,))
    plain = run_curve(spec, model, mesh, protocol, SolverOptions(), jobs=1)
    cut = run_curve(spec, model, mesh, protocol, SolverOptions(max_iterations=6), jobs=1)
    assert plain.solver_stats["cuts"] == 0 and cut.solver_stats["cuts"] >= 1  # measured 3
    assert np.isclose(cut.k0, plain.k0, rtol=1e-4)  # measured 8e-6
    assert len(cut.records[0].forces) == len(plain.records[0].forces)  # protocol closures only
