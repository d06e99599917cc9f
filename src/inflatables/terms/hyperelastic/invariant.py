"""Stage 3 for the laws of the isochoric invariants (I1bar, I2bar): the first Piola stress
and its tangent at a point by the chain rule, the fields at every point, and the Hessian
blocks of each element fused with stage 4 (:mod:`inflatables.terms.hyperelastic`)."""

from __future__ import annotations

import numba
import numpy as np

from .assembly import pair_blocks
from .kinematics import gradient_at, kinematics


@numba.njit(cache=True)
def invariant_point(f, w1, w2, w11, w12, w22, tangent):
    """P = dW/dF (3x3) and, if asked, dP/dF (3,3,3,3) of W(I1bar, I2bar); J and G."""
    j, g, i1, i2, cc, b = kinematics(f)
    a = j ** (-2.0 / 3.0)
    bb = a * a
    h = 2.0 * (i1 * f - f @ cc)  # dI2/dF
    d1 = a * (2.0 * f - (2.0 / 3.0) * i1 * g)  # dI1bar/dF
    d2 = bb * (h - (4.0 / 3.0) * i2 * g)  # dI2bar/dF
    p = w1 * d1 + w2 * d2
    tan = np.zeros((3, 3, 3, 3))
    if tangent:
        for i in range(3):
            for jj in range(3):
                for k in range(3):
                    for ll in range(3):
                        dik = 1.0 if i == k else 0.0
                        djl = 1.0 if jj == ll else 0.0
                        gg = g[i, ll] * g[k, jj]
                        s1 = (
                            -(4.0 / 3.0) * a * (g[k, ll] * f[i, jj] + f[k, ll] * g[i, jj])
                            + (4.0 / 9.0) * a * i1 * g[k, ll] * g[i, jj]
                            + 2.0 * a * dik * djl
                            + (2.0 / 3.0) * a * i1 * gg
                        )
                        tan[i, jj, k, ll] = (
                            w11 * d1[i, jj] * d1[k, ll]
                            + w22 * d2[i, jj] * d2[k, ll]
                            + w12 * (d1[i, jj] * d2[k, ll] + d2[i, jj] * d1[k, ll])
                            + w1 * s1
                        )
                        if w2 != 0.0:
                            dh = 2.0 * (
                                2.0 * f[k, ll] * f[i, jj]
                                + i1 * dik * djl
                                - dik * cc[ll, jj]
                                - f[i, ll] * f[k, jj]
                                - b[i, k] * djl
                            )
                            s2 = -(4.0 / 3.0) * bb * g[k, ll] * (
                                h[i, jj] - (4.0 / 3.0) * i2 * g[i, jj]
                            ) + bb * (dh - (4.0 / 3.0) * (h[k, ll] * g[i, jj] - i2 * gg))
                            tan[i, jj, k, ll] += w2 * s2
    return p, tan, j, g


@numba.njit(cache=True)
def invariant_fields(x, cells, dn, w1, w2, w11, w12, w22):
    """P (M, Q, 3, 3), J (M, Q), G (M, Q, 3, 3) of a law of the invariants."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    pp = np.empty((n_cells, n_q, 3, 3))
    jj, gg = np.empty((n_cells, n_q)), np.empty((n_cells, n_q, 3, 3))
    for e in range(n_cells):
        f = np.empty((3, 3))
        for q in range(n_q):
            gradient_at(x, cells, dn, e, q, f)
            p, _, j, g = invariant_point(
                f, w1[e, q], w2[e, q], w11[e, q], w12[e, q], w22[e, q], False
            )
            pp[e, q], jj[e, q], gg[e, q] = p, j, g
    return pp, jj, gg


@numba.njit(cache=True)
def invariant_hessian(x, cells, dn, wq, vol, scale, kappa, w1, w2, w11, w12, w22, pa, pb, chunks):
    """Upper-triangle pair blocks (M, P, 3, 3) of a law of the invariants."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    out = np.empty((n_cells, pa.shape[0], 3, 3))
    n_chunks = min(n_cells, chunks)
    for c in range(n_chunks):  # scratch once per chunk of elements
        f = np.empty((3, 3))
        tan = np.empty((n_q, 3, 3, 3, 3))
        jv = np.empty(n_q)
        gq = np.empty((n_q, 3, 3))
        for e in range(c * n_cells // n_chunks, (c + 1) * n_cells // n_chunks):
            for q in range(n_q):
                gradient_at(x, cells, dn, e, q, f)
                _, t, j, g = invariant_point(
                    f, w1[e, q], w2[e, q], w11[e, q], w12[e, q], w22[e, q], True
                )
                tan[q], jv[q], gq[q] = t, j, g
            pair_blocks(dn, wq, vol, scale, kappa, e, tan, jv, gq, pa, pb, out[e])
    return out
