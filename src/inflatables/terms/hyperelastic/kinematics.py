"""Stage 1 of the hyperelastic kernels: the kinematics at every quadrature point (F, J,
the isochoric invariants or the principal stretches and directions of Cbar, the shape
gradients on the current configuration), numba-compiled loops over elements
(:mod:`inflatables.terms.hyperelastic`)."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def inverse_transpose(f, g):
    """J of a 3x3 deformation gradient ``f``, and G = F^-T (cofactor / J) into ``g``."""
    c00 = f[1, 1] * f[2, 2] - f[1, 2] * f[2, 1]
    c01 = f[1, 2] * f[2, 0] - f[1, 0] * f[2, 2]
    c02 = f[1, 0] * f[2, 1] - f[1, 1] * f[2, 0]
    j = f[0, 0] * c00 + f[0, 1] * c01 + f[0, 2] * c02
    g[0, 0], g[0, 1], g[0, 2] = c00 / j, c01 / j, c02 / j
    g[1, 0] = (f[0, 2] * f[2, 1] - f[0, 1] * f[2, 2]) / j
    g[1, 1] = (f[0, 0] * f[2, 2] - f[0, 2] * f[2, 0]) / j
    g[1, 2] = (f[0, 1] * f[2, 0] - f[0, 0] * f[2, 1]) / j
    g[2, 0] = (f[0, 1] * f[1, 2] - f[0, 2] * f[1, 1]) / j
    g[2, 1] = (f[0, 2] * f[1, 0] - f[0, 0] * f[1, 2]) / j
    g[2, 2] = (f[0, 0] * f[1, 1] - f[0, 1] * f[1, 0]) / j
    return j


@numba.njit(cache=True)
def kinematics(f):
    """J, G = F^-T, I1, I2, C and B of a 3x3 deformation gradient."""
    g = np.empty((3, 3))
    j = inverse_transpose(f, g)
    c = f.T @ f
    b = f @ f.T
    i1 = c[0, 0] + c[1, 1] + c[2, 2]
    i2 = 0.5 * (i1 * i1 - np.sum(c * c))
    return j, g, i1, i2, c, b


@numba.njit(cache=True)
def i1_kinematics(f, g):
    """J and I1 of a deformation gradient ``f``; G = F^-T into ``g`` (no allocation)."""
    j = inverse_transpose(f, g)
    i1 = 0.0
    for i in range(3):
        for jj in range(3):
            i1 += f[i, jj] * f[i, jj]
    return j, i1


@numba.njit(cache=True)
def gradient_at(x, cells, dn, e, q, f):
    """F = sum_a x_a dN_a/dX at quadrature point q of element e, into ``f``."""
    f[:] = 0.0
    for a in range(dn.shape[2]):
        xa = x[cells[e, a]]
        for i in range(3):
            for jj in range(3):
                f[i, jj] += xa[i] * dn[e, q, a, jj]


@numba.njit(cache=True)
def invariants(x, cells, dn):
    """I1bar, I2bar (M, Q) at every quadrature point."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    i1b, i2b = np.empty((n_cells, n_q)), np.empty((n_cells, n_q))
    for e in range(n_cells):
        f = np.empty((3, 3))
        for q in range(n_q):
            gradient_at(x, cells, dn, e, q, f)
            j, _, i1, i2, _, _ = kinematics(f)
            a = j ** (-2.0 / 3.0)
            i1b[e, q], i2b[e, q] = a * i1, a * a * i2
    return i1b, i2b


@numba.njit(cache=True)
def principal(x, cells, dn):
    """Isochoric principal stretches (M, Q, 3) and the eigenvectors of Cbar (M, Q, 3, 3),
    as columns. An inverted point (J <= 0) gets NaN stretches, so that its energy is NaN
    and a line search rejects the step, as with the invariant laws."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    lam, vec = np.empty((n_cells, n_q, 3)), np.empty((n_cells, n_q, 3, 3))
    for e in range(n_cells):
        f = np.empty((3, 3))
        for q in range(n_q):
            gradient_at(x, cells, dn, e, q, f)
            j, _, _, _, c, _ = kinematics(f)
            cbar = j ** (-2.0 / 3.0) * c
            if not (j > 0.0 and np.all(np.isfinite(cbar))):
                lam[e, q] = np.nan
                vec[e, q] = np.eye(3)
                continue
            values, vectors = np.linalg.eigh(cbar)
            for k in range(3):
                lam[e, q, k] = np.sqrt(values[k])
            vec[e, q] = vectors
    return lam, vec
