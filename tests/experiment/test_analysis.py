"""Measurements on states and curves: stiffness fits, strain statistics, size, sections."""

from __future__ import annotations

import numpy as np
import pytest

from inflatables.core.mesh import mirror_eighth
from inflatables.experiment.analysis import (
    fit_stiffness,
    fit_stiffness_after_threshold,
    particle_size,
    threshold_start,
    top_fraction_mean,
)
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI


def test_stiffness_fit():
    d = np.r_[0, 0.35, 0.7, 1.05, 1.4, 1.75, 2.0]
    f = 0.2 * d + 0.01 * d**2 + 0.003
    k, b = fit_stiffness(d, f, 2.0)
    assert np.isclose(k, np.polyfit(d, f, 1)[0]) and np.isclose(b, np.polyfit(d, f, 1)[1])
    k0, b0 = fit_stiffness(d, 0.2 * d, 2.0, through_origin=True)
    assert np.isclose(k0, 0.2) and b0 == 0.0
    assert np.isclose(fit_stiffness(d, f, 1.05)[0], np.polyfit(d[:4], f[:4], 1)[0])


def test_a_threshold_window_starts_where_the_force_reaches_it():
    # F = k d + c d^2 sampled at the protocol's closures: the threshold is reached at the
    # root d0 of c d^2 + k d = F_c, and a least-squares line over [d0, d0 + w] of a
    # parabola has the parabola's slope at the window's middle, k + 2 c (d0 + w / 2)
    k, c, w, fc = 0.12, 0.03, 2.0, 0.05
    d = np.r_[0.0, 0.35 * np.arange(1, 11)]
    f = k * d + c * d**2
    d0 = (-k + np.sqrt(k * k + 4 * c * fc)) / (2 * c)
    # PCHIP through samples 0.35 mm apart: within 0.1%
    assert np.isclose(threshold_start(d, f, fc), d0, rtol=1e-3)
    slope, intercept, start = fit_stiffness_after_threshold(d, f, w, fc)
    assert start == pytest.approx(d0, rel=1e-3)
    assert slope == pytest.approx(k + 2 * c * (d0 + w / 2), rel=1e-3)
    assert intercept == pytest.approx(fc - c * w * w / 6, abs=2e-4)  # N: the line at d0
    # threshold 0: the window from the first point, the same slope as a dense fit
    assert fit_stiffness_after_threshold(d, f, w, 0.0)[0] == pytest.approx(k + 2 * c * w / 2,
                                                                           rel=1e-4)
    # a convex curve read from a threshold is stiffer than from first contact
    assert slope > fit_stiffness(d, f, w)[0]


def test_a_threshold_the_curve_cannot_serve_is_named():
    d = np.r_[0.0, 0.35 * np.arange(1, 7), 2.2]
    f = 0.1 * d
    with pytest.raises(ValueError, match=r"contact_threshold = 1 N: the force reaches at most"):
        fit_stiffness_after_threshold(d, f, 2.0, 1.0)
    with pytest.raises(ValueError, match=r"past the closure of 2.2 mm; set the closure to at"):
        fit_stiffness_after_threshold(d, f, 2.0, 0.05)
    with pytest.raises(ValueError, match="must be >= 0"):
        fit_stiffness_after_threshold(d, f, 2.0, -0.1)


def test_top_fraction_counts_multiplicity():
    values = np.array([5.0, 4.0, 3.0, 2.0, 1.0])
    assert np.isclose(top_fraction_mean(values, 0.4), 4.5)
    # the 5 counted twice fills the top 2 of 6: mean 5
    assert np.isclose(top_fraction_mean(values, 2 / 6, weights=[2, 1, 1, 1, 1]), 5.0)
    assert np.isclose(top_fraction_mean(values, 0.5, weights=[2, 1, 1, 1, 1]), 14 / 3)


def test_particle_size_of_the_mesh(default_mesh):
    radius, height = particle_size(default_mesh.nodes, default_mesh.outer_faces)
    assert abs(radius - 10.0) < 2e-3 and abs(height - 10.0) < 1e-9


def test_plane_section_of_the_eighth_is_the_exact_cross_section():
    """y = 0 is a symmetry plane of the eighth: its cut is the quarter profile, whose area
    is R H/2 - (R - t)(H/2 - t) = 26 mm^2 for r/t = 0; a cut of the mirrored whole mesh
    through the same plane gives four times it."""
    from inflatables.experiment.analysis import plane_section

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
