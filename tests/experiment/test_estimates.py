"""Estimates of a run's size before it starts: right within a factor of 1.5 on real meshes."""

from __future__ import annotations

import pytest

from inflatables.experiment.estimates import Estimate, check, estimate, nodes
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.studies.type_ii_paper import type_ii_paper, type_ii_particle


@pytest.mark.parametrize(
    "spec, mesh_size",
    [(TypeI.from_ratios(r_over_t=0.0), 2.0), (TypeI.from_ratios(r_over_t=2.0), 1.0),
     (type_ii_particle("A"), 3.0), (type_ii_particle("P"), 3.0)],
)  # fmt: skip
def test_node_count_is_estimated_within_a_factor_of_1_5(spec, mesh_size):
    real = mesh_particle(spec, mesh_size).n_nodes
    assert 1 / 1.5 < nodes(spec, mesh_size) / real < 1.5


def test_limits_name_force_and_force_lifts_them():
    big = Estimate(nodes=10**7, dofs=3 * 10**7, equilibria=77, memory_mb=1e9, seconds=1e6)
    with pytest.raises(ValueError, match="--force"):
        check(big)
    check(big, force=True)
    many = Estimate(nodes=600, dofs=1800, equilibria=220011, memory_mb=160, seconds=3000)
    with pytest.raises(ValueError, match="220011 equilibria"):
        check(many)


@pytest.mark.slow
def test_the_paper_curve_is_minutes_and_the_quick_type_ii_study_a_few():
    spec = TypeI.from_ratios(r_over_t=0.0)
    curve = estimate(spec, order=2, mesh_size=1.0, pressures=11, closures=6, jobs=2)
    assert 60 < curve.seconds < 600  # measured 246 s on 2 cores
    from inflatables.experiment.estimates import estimate_case

    quick = sum(estimate_case(c).seconds for c in type_ii_paper(quick=True))
    assert quick / 2 < 300  # --jobs 2: a few minutes (measured 4 min with --jobs 1)


def test_the_estimate_says_when_the_kernels_must_be_compiled_first(tmp_path, monkeypatch):
    """Issue 29: the first run after installing said 3 s and took 15 s (Numba compiling).
    On an empty cache the estimate adds the compile time and says why; on a cache that
    holds the model's kernels it adds nothing."""
    from inflatables.experiment.estimates import COMPILE, compile_seconds, estimate
    from inflatables.geometry.particles import TypeI

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert compile_seconds(2) == COMPILE[2][0] and compile_seconds(1) == COMPILE[1][0]
    text = estimate(TypeI(), 2, 2.0, 3, 6).text()
    assert "plus about 8 s to compile the kernels (the first run after installing" in text
    kept = tmp_path / "terms_0123"
    kept.mkdir()
    (kept / "polynomial.i1_hessian-70.py311.nbi").write_bytes(b"")
    assert compile_seconds(2) == 0.0 and compile_seconds(1) == COMPILE[1][0]
    assert "compile" not in estimate(TypeI(), 2, 2.0, 3, 6).text()
