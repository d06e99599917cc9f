"""Measurements on states and curves: stiffness fits, strain statistics, particle size.

Nothing here runs a simulation; functions take positions, stretches or force curves.
"""

from __future__ import annotations

import numpy as np


def fit_stiffness(
    displacement: np.ndarray,
    force: np.ndarray,
    max_displacement: float,
    through_origin: bool = False,
) -> tuple[float, float]:
    """Least-squares slope k (N/mm) of force (N) vs plate displacement (mm).

    Points with ``displacement <= max_displacement`` (mm, plus 1e-9 for round-off) are
    used. With ``through_origin=False`` (default) the line F = k d + b has a free
    intercept; otherwise F = k d. Returns ``(k, b)``.
    """
    d = np.asarray(displacement, dtype=float)
    f = np.asarray(force, dtype=float)
    use = d <= max_displacement + 1e-9
    if use.sum() < 2:
        raise ValueError(
            f"fit window up to {max_displacement:g} mm holds {int(use.sum())} point(s); "
            "at least 2 are needed"
        )
    d, f = d[use], f[use]
    if through_origin:
        return float(d @ f / (d @ d)), 0.0
    slope, intercept = np.polyfit(d, f, 1)
    return float(slope), float(intercept)


#: Spacing (mm) of the dense resampling of a simulated force curve that a threshold fit
#: uses (a testing machine records every few micrometres).
THRESHOLD_SPACING = 0.005


def threshold_start(displacement: np.ndarray, force: np.ndarray, threshold: float) -> float:
    """The displacement (mm) where the force first reaches ``threshold`` (N), on the
    monotone cubic (PCHIP) interpolant of the curve; ValueError if it never does."""
    from scipy.interpolate import PchipInterpolator

    d = np.asarray(displacement, dtype=float)
    f = np.asarray(force, dtype=float)
    reached = np.flatnonzero(f >= threshold)
    if reached.size == 0:
        raise ValueError(
            f"contact_threshold = {threshold:g} N: the force reaches at most {f.max():.3g} N "
            f"over the closure of {d[-1]:g} mm; allowed range [0, {f.max():.3g}) N, or a "
            "longer closure"
        )
    j = int(reached[0])
    if j == 0:
        return float(d[0])
    curve = PchipInterpolator(d, f)
    fine = np.linspace(d[j - 1], d[j], 201)
    values = curve(fine)
    i = int(np.flatnonzero(values >= threshold)[0])
    if i == 0:
        return float(fine[0])
    # linear between the two fine samples that bracket the threshold
    w = (threshold - values[i - 1]) / (values[i] - values[i - 1])
    return float(fine[i - 1] + w * (fine[i] - fine[i - 1]))


def fit_stiffness_after_threshold(
    displacement: np.ndarray,
    force: np.ndarray,
    window: float,
    threshold: float,
    through_origin: bool = False,
) -> tuple[float, float, float]:
    """k (N/mm) as a testing machine that starts its window at a force threshold reads it.

    The window is ``[d0, d0 + window]`` (mm), d0 where the force first reaches
    ``threshold`` (N, :func:`threshold_start`); k is the least-squares slope of the
    curve's monotone cubic interpolant sampled every :data:`THRESHOLD_SPACING` mm over
    it (as a dense record would be), with a free intercept unless ``through_origin``
    (then through (d0, F(d0))). Returns ``(k, b, d0)``, b the intercept at d = d0 (N).
    ValueError where the simulated closure ends before ``d0 + window``.
    """
    from scipy.interpolate import PchipInterpolator

    d = np.asarray(displacement, dtype=float)
    f = np.asarray(force, dtype=float)
    if not (threshold >= 0):
        raise ValueError(f"contact_threshold = {threshold!r} N: must be >= 0")
    d0 = threshold_start(d, f, threshold)
    end = d0 + window
    if end > d[-1] + 1e-9:
        raise ValueError(
            f"contact_threshold = {threshold:g} N: the force reaches it at {d0:.3g} mm, so "
            f"the {window:g} mm window ends at {end:.3g} mm, past the closure of {d[-1]:g} mm; "
            f"set the closure to at least {end:.3g} mm (the fit window stays {window:g} mm)"
        )
    n = max(int(round(window / THRESHOLD_SPACING)), 2) + 1
    s = np.linspace(d0, min(end, d[-1]), n)
    g = PchipInterpolator(d, f)(s)
    if through_origin:
        u = s - d0
        return float(u @ (g - g[0]) / (u @ u)), float(g[0]), d0
    slope, intercept = np.polyfit(s - d0, g, 1)
    return float(slope), float(intercept), d0


def top_fraction_mean(values: np.ndarray, fraction: float = 0.01, weights=None) -> float:
    """Mean of the largest ``fraction`` of ``values``, each counted ``weights`` times.

    With weights (e.g. springs listed several times), the top set is filled by
    descending value until it holds ``fraction`` of the total weight; the boundary item
    contributes the part of its weight that fits.
    """
    if not 0 < fraction <= 1:
        raise ValueError(f"fraction = {fraction!r}: must lie in (0, 1]")
    v = np.asarray(values, dtype=float)
    w = np.ones_like(v) if weights is None else np.asarray(weights, dtype=float)
    order = np.argsort(v)[::-1]
    v, w = v[order], w[order]
    target = fraction * w.sum()
    cum = np.cumsum(w)
    take = np.minimum(w, np.maximum(target - (cum - w), 0.0))
    return float(np.sum(take * v) / np.sum(take))


def particle_size(x: np.ndarray, outer_faces: np.ndarray) -> tuple[float, float]:
    """Radius R and height H (mm) of a particle from its outer surface triangles.

    R is the largest distance of an outer node from the axis, taken parallel to z
    through the area-weighted centroid of the outer surface (node centroids are biased
    by uneven node density); it is what a side-view silhouette measures. H is the
    extent of the outer surface along z.
    """
    a, b, c = (x[outer_faces[:, i]] for i in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    centre = (area[:, None] * (a + b + c) / 3).sum(axis=0) / area.sum()
    p = x[np.unique(outer_faces)]
    radius = float(np.max(np.hypot(p[:, 0] - centre[0], p[:, 1] - centre[1])))
    height = float(p[:, 2].max() - p[:, 2].min())
    return radius, height


def rigid_align(x: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Move ``x`` (N, 3) rigidly onto ``reference`` in the least-squares sense (Kabsch).

    Returns R x + t with the rotation R and translation t minimising
    sum_i |R x_i + t - reference_i|^2. The shape (all distances) is unchanged.
    """
    cx, cr = x.mean(axis=0), reference.mean(axis=0)
    u, _, vt = np.linalg.svd((x - cx).T @ (reference - cr))
    d = np.sign(np.linalg.det(u @ vt))
    rot = (u @ np.diag([1.0, 1.0, d]) @ vt).T
    return (x - cx) @ rot.T + cr


def principal_stretches(x: np.ndarray, cells: np.ndarray, dn: np.ndarray) -> np.ndarray:
    """Principal stretches (M, Q, 3), descending, at the quadrature points of tetrahedra.

    ``dn`` (M, Q, n, 3) holds the reference shape-function gradients; the stretches are
    the square roots of the eigenvalues of C = F^T F.
    """
    f = np.einsum("mai,mqaj->mqij", x[cells], dn)
    c = np.einsum("mqki,mqkj->mqij", f, f)
    return np.sqrt(np.maximum(np.linalg.eigvalsh(c), 0.0))[..., ::-1]


def plane_section(
    reference: np.ndarray, current: np.ndarray, tets: np.ndarray, axis: int = 1, eps: float = 1e-9
) -> tuple[list[np.ndarray], np.ndarray]:
    """Cut of tetrahedra by the reference plane ``X[axis] = 0`` (mm).

    Each tetrahedron (corner nodes only) that the plane crosses gives a triangle or a
    quadrilateral: the points where its edges cross the plane, placed in the *current*
    configuration by interpolating along the edges. A face lying in the plane (a
    symmetry plane, or a conforming cut) is taken once, from the tetrahedron on the
    positive side. Returns the polygons (each (k, 3), in order around the polygon) and
    the index of the tetrahedron each came from.
    """
    corners = tets[:, :4]
    s = reference[corners][..., axis]  # (M, 4) signed distances
    scale = eps * max(float(np.abs(reference).max()), 1.0)
    on = np.abs(s) <= scale
    pos, neg = (s > scale).sum(axis=1), (s < -scale).sum(axis=1)
    crossing = (pos > 0) & (neg > 0)
    face = (on.sum(axis=1) == 3) & (pos == 1)
    polygons, source = [], []
    pairs = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
    for m in np.flatnonzero(crossing | face):
        pts = [current[corners[m, a]] for a in range(4) if on[m, a]]
        for a, b in pairs:
            sa, sb = s[m, a], s[m, b]
            if (sa > scale and sb < -scale) or (sa < -scale and sb > scale):
                w = sa / (sa - sb)
                pts.append((1 - w) * current[corners[m, a]] + w * current[corners[m, b]])
        if len(pts) < 3:
            continue
        p = np.array(pts)
        inplane = [i for i in range(3) if i != axis]
        c = p[:, inplane].mean(axis=0)
        angle = np.arctan2(p[:, inplane[1]] - c[1], p[:, inplane[0]] - c[0])
        polygons.append(p[np.argsort(angle)])
        source.append(m)
    return polygons, np.array(source, dtype=int)
