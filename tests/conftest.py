"""Shared tiny fixtures: coarse meshes and a random generator (helpers: ``helpers.py``)."""

from __future__ import annotations

import os

import numpy as np
import pytest

from inflatables import threads
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.geometry.specimens import mesh_block

if os.environ.get("PYTEST_XDIST_WORKER"):
    # ``pytest -n auto`` runs one test process per core: each computes on one thread, as
    # the package's own pools do (inflatables.threads), or OpenBLAS's idle threads spin
    # on the cores the other test processes compute on.
    threads.single_threaded()


@pytest.fixture(scope="session")
def paper_particle() -> TypeI:
    return TypeI()


@pytest.fixture(scope="session")
def coarse_mesh(paper_particle):
    """r/t = 0 particle at mesh size 2 mm (about 660 nodes)."""
    return mesh_particle(paper_particle, mesh_size=2.0, seed=0)


@pytest.fixture(scope="session")
def default_mesh(paper_particle):
    """The paper's resolution: mesh size 1 mm (about 3000 nodes)."""
    return mesh_particle(paper_particle, mesh_size=1.0, seed=0)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def p2_block():
    """A 2 mm cube of 10-node tetrahedra (1 mm mesh), for material and contact tests."""
    return mesh_block(2.0, 1.0, order=2)
