"""Energies: gradients and Hessians against finite differences, invariances, pressure load."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from helpers import finite_difference_gradient, finite_difference_hessian
from inflatables.core.energy import Total
from inflatables.terms.pressure import PressureLoad, cavity_volume
from inflatables.terms.rough_plates import rough_plates
from inflatables.terms.springs import spring_network, stretch_energy


def _deformed(mesh, rng, amplitude=0.15):
    return mesh.nodes * 1.05 + amplitude * rng.standard_normal(mesh.nodes.shape)


def _plates_in_contact(mesh, x, overlap=0.3):
    plates = rough_plates(mesh.n_nodes, diameter=0.9, u_p=0.09, half_extent=(20.0, 10.0))
    left, right = plates.touching(x)
    return plates.moved(left + overlap, right - overlap)


def _terms(mesh, x):
    return {
        "springs a=0 per-tet": spring_network(mesh, a=0.0),
        "springs a=0.33 unique": spring_network(mesh, a=0.33, construction="unique"),
        "springs a=1": spring_network(mesh, a=1.0),
        "pressure": PressureLoad(cavity_volume(mesh), 6.9e-3),
        "rough plates": _plates_in_contact(mesh, x),
    }


@pytest.mark.slow
@pytest.mark.parametrize(
    "name", ["springs a=0 per-tet", "springs a=0.33 unique", "springs a=1", "pressure",
             "rough plates"]
)  # fmt: skip
def test_gradient_and_hessian_match_finite_differences(coarse_mesh, rng, name):
    x = _deformed(coarse_mesh, rng)
    term = _terms(coarse_mesh, x)[name]
    e, g = term.value_and_gradient(x)
    assert np.isclose(e, term.value(x))
    g_fd = finite_difference_gradient(term, x)
    scale = np.abs(g_fd).max()
    assert scale > 0
    assert np.abs(g - g_fd).max() < 1e-6 * scale
    h = term.hessian(x).toarray()
    h_fd = finite_difference_hessian(term, x)
    assert np.abs(h - h.T).max() < 1e-12 * np.abs(h).max()
    assert np.abs(h - h_fd).max() < 1e-6 * np.abs(h_fd).max()


def test_rough_plates_have_contacts_in_the_gradient_test(coarse_mesh, rng):
    x = _deformed(coarse_mesh, rng)
    assert _plates_in_contact(coarse_mesh, x).n_contacts(x) > 10


def test_total_sums_terms(coarse_mesh, rng):
    x = _deformed(coarse_mesh, rng)
    terms = _terms(coarse_mesh, x)
    total = Total(tuple(terms.values()))
    e, g = total.value_and_gradient(x)
    assert np.isclose(e, sum(t.value(x) for t in terms.values()))
    assert np.allclose(g, sum(t.value_and_gradient(x)[1] for t in terms.values()))
    h = total.hessian(x).toarray()
    assert np.allclose(h, sum(t.hessian(x).toarray() for t in terms.values()))


@pytest.mark.slow
def test_definite_hessians_are_positive_semidefinite(coarse_mesh, rng):
    x = _deformed(coarse_mesh, rng, amplitude=0.3)
    for term in (spring_network(coarse_mesh, a=0.0), _plates_in_contact(coarse_mesh, x)):
        exact = np.linalg.eigvalsh(term.hessian(x).toarray())
        clamped = np.linalg.eigvalsh(term.hessian(x, definite=True).toarray())
        assert exact.min() < -1e-6 * exact.max()  # the test state has negative curvature
        assert clamped.min() > -1e-10 * clamped.max()


def test_spring_law_matches_paper_equations():
    lam = np.linspace(0.5, 2.0, 31)
    for a in (0.0, 0.33, 1.0):
        u, du, d2u = stretch_energy(lam, a, u_l=0.018)
        expected = 0.009 * (a * (lam - 1) ** 2 + (1 - a) * (np.sqrt(lam) - 1 / np.sqrt(lam)) ** 2)
        assert np.allclose(u, expected, rtol=1e-12)
        assert np.allclose(d2u, 0.018 * (a + (1 - a) / lam**3), rtol=1e-12)  # Eq. 7
        h = 1e-6
        assert np.allclose(
            du,
            (stretch_energy(lam + h, a, 0.018)[0] - stretch_energy(lam - h, a, 0.018)[0]) / (2 * h),
            rtol=1e-6,
        )


def test_energies_invariant_under_rigid_motion(coarse_mesh, rng):
    x = _deformed(coarse_mesh, rng)
    rot = Rotation.from_rotvec([0.4, -1.1, 0.7]).as_matrix()
    moved = x @ rot.T + np.array([3.0, -7.0, 11.0])
    for term in (
        spring_network(coarse_mesh, a=0.0),
        PressureLoad(cavity_volume(coarse_mesh), 5e-3),
    ):
        e0, g0 = term.value_and_gradient(x)
        e1, g1 = term.value_and_gradient(moved)
        assert np.isclose(e1, e0, rtol=1e-11, atol=1e-12)
        assert np.allclose(g1, g0 @ rot.T, atol=1e-10 * np.abs(g0).max())


def test_pressure_load_is_the_papers_split_and_balanced(coarse_mesh, rng):
    x = _deformed(coarse_mesh, rng)
    volume = cavity_volume(coarse_mesh)
    p = 6.894757e-3
    force = -PressureLoad(volume, p).value_and_gradient(x)[1]
    paper = volume.paper_forces(x, p)  # p A_f split evenly on each triangle's nodes
    assert np.abs(force - paper).max() < 1e-12 * np.abs(paper).max()
    # Closed cavity: zero net force and zero net torque.
    assert np.abs(force.sum(axis=0)).max() < 1e-12 * np.abs(force).sum()
    assert np.abs(np.cross(x, force).sum(axis=0)).max() < 1e-11 * np.abs(force).sum()


def test_cavity_volume_matches_analytic(paper_particle, coarse_mesh, default_mesh):
    exact = paper_particle.cavity_volume()
    assert np.isclose(exact, np.pi * 8**2 * 6)  # r/t = 0: a plain cylinder
    errors = []
    for mesh in (coarse_mesh, default_mesh):
        v = cavity_volume(mesh).value(mesh.nodes)
        h = mesh.info["mesh_size_mm"]
        # inscribed polyhedron: relative deficit ~ h^2 / (6 R_c^2) for the curved side
        assert 0 < (exact - v) / exact < h**2 / (6 * 8.0**2) * 1.5
        errors.append((exact - v) / exact)
    assert errors[1] < errors[0] / 2.5  # second-order convergence in h


@pytest.mark.slow
def test_cavity_volume_with_fillets_converges():
    from inflatables.geometry.meshing import mesh_particle
    from inflatables.geometry.particles import TypeI

    spec = TypeI(fillet_radius=4.0, cavity_corner="offset")  # cavity fillet 2 mm
    errors = [
        abs(cavity_volume(m).value(m.nodes) / spec.cavity_volume() - 1)
        for m in (mesh_particle(spec, h, 0) for h in (1.0, 0.5))
    ]
    assert errors[0] < 0.012 and errors[1] < errors[0] / 2.5
