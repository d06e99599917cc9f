"""gmsh meshes: counts, tags, orientation, seeds, errors."""

from __future__ import annotations

import numpy as np
import pytest

from inflatables.core.mesh import boundary_faces
from inflatables.geometry.meshing import MeshingError, mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.geometry.specimens import mesh_block


def test_default_mesh_counts(default_mesh):
    c = default_mesh.counts()
    # measured with gmsh 4.11-4.15: ~3000 nodes, 11000 tetrahedra, 16700 unique edges at 1 mm
    assert 2800 < c["nodes"] < 3300
    assert 10000 < c["tetrahedra"] < 12500
    assert 15500 < c["unique_edges"] < 18000
    assert c["cavity_triangles"] > 1000
    assert 0.9 < default_mesh.mean_edge_length() < 1.4


def test_surfaces_are_tagged_and_oriented(default_mesh, paper_particle):
    m = default_mesh
    assert np.all(m.tet_volumes > 0)
    # Outer normals point away from the particle: the outer surface encloses everything.
    x = m.nodes
    f = m.outer_faces
    enclosed = np.einsum("ij,ij->", x[f[:, 0]], np.cross(x[f[:, 1]], x[f[:, 2]])) / 6
    f = m.cavity_faces
    cavity = np.einsum("ij,ij->", x[f[:, 0]], np.cross(x[f[:, 1]], x[f[:, 2]])) / 6
    assert cavity > 0 and enclosed > 0
    assert np.isclose(enclosed - cavity, m.volume(), rtol=1e-10)
    assert np.isclose(m.volume(), paper_particle.solid_volume(), rtol=0.01)
    # cavity nodes lie on the cavity surface, outer nodes on the outer surface
    rho = np.hypot(x[:, 0], x[:, 1])
    c = m.cavity_nodes
    assert np.all((np.abs(rho[c] - 8) < 1e-6) | (np.abs(np.abs(x[c, 2]) - 3) < 1e-6))
    o = m.outer_nodes
    assert np.all((np.abs(rho[o] - 10) < 1e-6) | (np.abs(np.abs(x[o, 2]) - 5) < 1e-6))
    assert len(boundary_faces(m.tets, m.n_nodes)) == len(m.cavity_faces) + len(m.outer_faces)


def test_seed_gives_reproducible_independent_meshes(paper_particle, coarse_mesh):
    again = mesh_particle(paper_particle, mesh_size=2.0, seed=0)
    assert np.array_equal(again.nodes, coarse_mesh.nodes)
    assert np.array_equal(again.tets, coarse_mesh.tets)
    other = mesh_particle(paper_particle, mesh_size=2.0, seed=1)
    assert other.n_nodes != coarse_mesh.n_nodes or not np.allclose(other.nodes, coarse_mesh.nodes)


@pytest.mark.parametrize("r_over_t", [0.5, 1.0, 2.0, 2.5])
def test_filleted_particles_mesh(r_over_t):
    spec = TypeI.from_ratios(r_over_t=r_over_t)
    m = mesh_particle(spec, mesh_size=2.0)
    m.check()
    assert np.isclose(m.volume(), spec.solid_volume(), rtol=0.03)


def test_bad_mesh_options_are_named(paper_particle):
    with pytest.raises(ValueError, match="mesh_size"):
        mesh_particle(paper_particle, mesh_size=0.0)
    with pytest.raises(ValueError, match="mesh_size"):
        mesh_particle(paper_particle, mesh_size=50.0)
    with pytest.raises(ValueError, match="seed"):
        mesh_particle(paper_particle, seed=-1)


def test_gmsh_failure_becomes_meshing_error(monkeypatch, paper_particle):
    import gmsh

    def broken(*_args, **_kwargs):
        raise Exception("simulated gmsh failure")

    monkeypatch.setattr(gmsh.model.mesh, "generate", broken)
    with pytest.raises(MeshingError, match="simulated gmsh failure"):
        mesh_particle(paper_particle, mesh_size=2.0)
    assert not gmsh.isInitialized()


def test_block_mesh():
    m = mesh_block(4.0, 1.0)
    assert np.isclose(m.volume(), 64.0)
    assert len(m.cavity_faces) == 0


@pytest.mark.parametrize("aspect", [0.6, 1.5])
def test_an_elliptic_fillet_is_meshed_on_its_ellipse(aspect):
    """fillet_aspect: every node of the outer surface (10-node, curved) lies on the
    quarter-ellipse outline (to the outline's sampling, 1e-3 mm), and the mesh has the
    profile's volume."""
    from scipy.spatial import cKDTree

    spec = TypeI.from_ratios(r_over_t=1.0 if aspect > 1 else 2.0, fillet_aspect=aspect)
    m = mesh_particle(spec, mesh_size=1.5, order=2, symmetry="eighth")
    x = m.nodes[m.outer_nodes]
    profile = spec.outer_profile()
    gap, _ = cKDTree(profile.outline(20_000)).query(np.c_[np.hypot(x[:, 0], x[:, 1]), x[:, 2]])
    assert gap.max() < 1e-3
    assert np.isclose(8 * m.volume(), spec.solid_volume(), rtol=0.01)


def test_a_crash_while_meshing_becomes_a_meshing_error_and_the_process_lives():
    """gmsh can abort the process (a C++ exception in its high-order optimiser); meshing
    runs in a forked child, so the abort is a MeshingError with its last words."""
    import os

    from inflatables.geometry.meshing import MeshingError, apart

    def crash():
        os.write(2, b"terminate called: Failed to reach critical value (a test)\n")
        os.abort()

    with pytest.raises(MeshingError, match=r"aborted while meshing \(signal 6\).*critical value"):
        apart(crash)
    assert apart(lambda x: x + 1, 41) == 42
    with pytest.raises(ValueError, match="sent back"):
        apart(lambda: (_ for _ in ()).throw(ValueError("sent back")))
