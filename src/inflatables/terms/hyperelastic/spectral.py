"""Stage 3 for the laws of the isochoric principal stretches (Ogden): the stress and the
tangent at a point from the spectral derivatives (divided differences of the
eigenvalues, replaced below :data:`EIGEN_GAP` by their mean), the fields at every point
and the Hessian blocks of each element (:mod:`inflatables.terms.hyperelastic`)."""

from __future__ import annotations

import numba
import numpy as np

from .assembly import pair_blocks
from .kinematics import gradient_at, kinematics

#: Relative gap of two eigenvalues of Cbar below which the divided difference of the
#: stretch laws' spectral derivative is replaced by the mean second derivative (the
#: trapezoid rule of its integral form; error O(gap^2), against round-off O(eps/gap)).
EIGEN_GAP = 1e-5


@numba.njit(cache=True)
def spectral_point(f, lam, vec, dw, d2w, gap, tangent):
    """P and dP/dF of W = sum_a w(lambda_a) (isochoric principal stretches); J and G.

    With Psi(Cbar) = sum_a psi(e_a), e_a = lambda_a^2, psi' = w'/(2 lambda) and
    T = dPsi/dCbar = sum_a psi'(e_a) n_a n_a^T: P = J^(-2/3) (2 F T - 2/3 (T : C) F^-T).
    The tangent is the derivative of that expression along each unit dF, with
    dT = Q (D o Q^T dCbar Q) Q^T, D_ab the divided differences of psi' (Daleckii-Krein;
    mean psi'' when the gap of e_a, e_b is below ``gap``).
    """
    j, g, _, _, c, _ = kinematics(f)
    a = j ** (-2.0 / 3.0)
    e = np.empty(3)
    d1 = np.empty(3)
    d2 = np.empty(3)
    for k in range(3):
        e[k] = lam[k] * lam[k]
        d1[k] = dw[k] / (2.0 * lam[k])
        d2[k] = (d2w[k] - dw[k] / lam[k]) / (4.0 * e[k])
    t = np.zeros((3, 3))
    for k in range(3):
        for i in range(3):
            for m in range(3):
                t[i, m] += d1[k] * vec[i, k] * vec[m, k]
    tau = np.sum(t * c)
    ft = f @ t
    base = 2.0 * ft - (2.0 / 3.0) * tau * g
    p = a * base
    tan = np.zeros((3, 3, 3, 3))
    if not tangent:
        return p, tan, j, g
    dd = np.empty((3, 3))
    for r in range(3):
        for s in range(3):
            if r == s:
                dd[r, s] = d2[r]
            elif abs(e[r] - e[s]) > gap * max(e[r], e[s]):
                dd[r, s] = (d1[r] - d1[s]) / (e[r] - e[s])
            else:
                dd[r, s] = 0.5 * (d2[r] + d2[s])
    dc = np.empty((3, 3))
    for k in range(3):
        for ll in range(3):
            gdf = g[k, ll]
            for i in range(3):
                for m in range(3):
                    dc[i, m] = (f[k, m] if i == ll else 0.0) + (f[k, i] if m == ll else 0.0)
            dcbar = a * (dc - (2.0 / 3.0) * gdf * c)
            rot = vec.T @ dcbar @ vec
            dt = vec @ (dd * rot) @ vec.T
            dtau = np.sum(dt * c) + np.sum(t * dc)
            fdt = f @ dt
            for i in range(3):
                for m in range(3):
                    dfdt = t[ll, m] if i == k else 0.0  # (dF T)_im with dF = E_kl
                    dg = -g[i, ll] * g[k, m]
                    tan[i, m, k, ll] = -(2.0 / 3.0) * a * gdf * base[i, m] + a * (
                        2.0 * dfdt + 2.0 * fdt[i, m]
                        - (2.0 / 3.0) * (dtau * g[i, m] + tau * dg)
                    )  # fmt: skip
    return p, tan, j, g


@numba.njit(cache=True)
def spectral_fields(x, cells, dn, lam, vec, dw, d2w, gap):
    """As :func:`invariant_fields`, for a law of the principal stretches."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    pp = np.empty((n_cells, n_q, 3, 3))
    jj, gg = np.empty((n_cells, n_q)), np.empty((n_cells, n_q, 3, 3))
    for e in range(n_cells):
        f = np.empty((3, 3))
        for q in range(n_q):
            gradient_at(x, cells, dn, e, q, f)
            p, _, j, g = spectral_point(f, lam[e, q], vec[e, q], dw[e, q], d2w[e, q], gap, False)
            pp[e, q], jj[e, q], gg[e, q] = p, j, g
    return pp, jj, gg


@numba.njit(cache=True)
def spectral_hessian(x, cells, dn, wq, vol, scale, kappa, lam, vec, dw, d2w, gap, pa, pb, chunks):
    """Upper-triangle pair blocks (M, P, 3, 3) of a law of the principal stretches."""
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
                _, t, j, g = spectral_point(f, lam[e, q], vec[e, q], dw[e, q], d2w[e, q], gap, True)
                tan[q], jv[q], gq[q] = t, j, g
            pair_blocks(dn, wq, vol, scale, kappa, e, tan, jv, gq, pa, pb, out[e])
    return out
