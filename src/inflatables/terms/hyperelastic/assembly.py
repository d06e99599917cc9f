"""Stage 4 of the hyperelastic kernels, shared by every law: element assembly of the
energy and gradient with the volumetric part on the mean dilatation, the dilatations and
their curvature, and the upper-triangle node-pair blocks of an element's Hessian
(:mod:`inflatables.terms.hyperelastic`)."""

from __future__ import annotations

import numba
import numpy as np

from .kinematics import gradient_at, i1_kinematics


@numba.njit(cache=True)
def energy_gradient(cells, dn, wq, vol, scale, kappa, w, pp, jq, gq, n_nodes):
    """Energy and gradient (N, 3) from the isochoric W (M, Q), P, J and G at the points,
    each element's isochoric part times ``scale`` (M,) and its volumetric part with the
    bulk modulus ``kappa`` (M,); also the element dilatations theta (M,) and their rates
    d theta / d x_a (M, n, 3)."""
    n_cells, n_q, n_nodes_e = dn.shape[0], dn.shape[1], dn.shape[2]
    grad = np.zeros((n_nodes, 3))
    thetas, rates = np.empty(n_cells), np.empty((n_cells, n_nodes_e, 3))
    energy = 0.0
    ge = np.empty((n_nodes_e, 3))
    dtheta = np.empty((n_nodes_e, 3))
    for e in range(n_cells):
        ge[:] = 0.0
        dtheta[:] = 0.0
        theta = 0.0
        for q in range(n_q):
            p, j, g = pp[e, q], jq[e, q], gq[e, q]
            wiso = scale[e] * wq[e, q]
            energy += wiso * w[e, q]
            theta += wq[e, q] * j / vol[e]
            for a in range(n_nodes_e):
                for i in range(3):
                    sp = 0.0
                    sg = 0.0
                    for jj in range(3):
                        sp += p[i, jj] * dn[e, q, a, jj]
                        sg += g[i, jj] * dn[e, q, a, jj]
                    ge[a, i] += wiso * sp
                    dtheta[a, i] += wq[e, q] * j * sg / vol[e]
        thetas[e] = theta
        rates[e] = dtheta
        energy += vol[e] * 0.5 * kappa[e] * (theta - 1.0) ** 2
        du = vol[e] * kappa[e] * (theta - 1.0)
        for a in range(n_nodes_e):
            node = cells[e, a]
            for i in range(3):
                grad[node, i] += ge[a, i] + du * dtheta[a, i]
    return energy, grad, thetas, rates


@numba.njit(cache=True)
def dilatations(x, cells, dn, wq, vol):
    """theta_e = (1/V_e) sum_q w_q J_q (M,) and d theta_e / d x_a = (1/V_e) sum_q w_q J_q
    G_q dN_a (M, n, 3)."""
    n_cells, n_q, n_nodes = dn.shape[0], dn.shape[1], dn.shape[2]
    theta, rates = np.zeros(n_cells), np.zeros((n_cells, n_nodes, 3))
    for e in range(n_cells):
        f, g = np.empty((3, 3)), np.empty((3, 3))
        for q in range(n_q):
            gradient_at(x, cells, dn, e, q, f)
            j, _ = i1_kinematics(f, g)
            c = wq[e, q] * j / vol[e]
            theta[e] += c
            for a in range(n_nodes):
                for i in range(3):
                    s = 0.0
                    for jj in range(3):
                        s += g[i, jj] * dn[e, q, a, jj]
                    rates[e, a, i] += c * s
    return theta, rates


@numba.njit(cache=True)
def dilatation_curvature(x, cells, dn, wq, weights, pa, pb):
    """Upper-triangle pair blocks (M, P, 3, 3) of weights_e d2(V_e theta_e)/dx dx =
    weights_e sum_q w_q J_q (g_a g_b^T - g_b g_a^T)_{ik}, g_a = G_q dN_a."""
    n_cells, n_q, n_nodes = dn.shape[0], dn.shape[1], dn.shape[2]
    out = np.zeros((n_cells, pa.shape[0], 3, 3))
    for e in range(n_cells):
        if weights[e] == 0.0:
            continue
        f, g = np.empty((3, 3)), np.empty((3, 3))
        gn = np.empty((n_nodes, 3))
        for q in range(n_q):
            gradient_at(x, cells, dn, e, q, f)
            j, _ = i1_kinematics(f, g)
            c = weights[e] * wq[e, q] * j
            for a in range(n_nodes):
                for i in range(3):
                    s = 0.0
                    for jj in range(3):
                        s += g[i, jj] * dn[e, q, a, jj]
                    gn[a, i] = s
            for p in range(pa.shape[0]):  # each block is antisymmetric: three entries
                a, b = pa[p], pb[p]
                o01 = c * (gn[a, 0] * gn[b, 1] - gn[b, 0] * gn[a, 1])
                o02 = c * (gn[a, 0] * gn[b, 2] - gn[b, 0] * gn[a, 2])
                o12 = c * (gn[a, 1] * gn[b, 2] - gn[b, 1] * gn[a, 2])
                out[e, p, 0, 1] += o01
                out[e, p, 1, 0] -= o01
                out[e, p, 0, 2] += o02
                out[e, p, 2, 0] -= o02
                out[e, p, 1, 2] += o12
                out[e, p, 2, 1] -= o12
    return out


@numba.njit(cache=True)
def pair_blocks(dn, wq, vol, scale, kappa, e, tan, jv, gq, pa, pb, out):
    """The upper-triangle node-pair blocks (P, 3, 3) of element ``e`` into ``out``, from
    the isochoric tangents ``tan`` (Q, 3, 3, 3, 3), J (Q,) and G (Q, 3, 3) at its points
    (s_e = ``scale[e]``, K_e = ``kappa[e]``):

        s_e sum_q w_q dN_a . A_q . dN_b  +  V_e K_e dtheta_a dtheta_b^T
        + U'(theta_e) sum_q w_q J_q (g_a g_b^T - g_b g_a^T),

    contracted in stages (dN_a . A first: n 81 products, then P 27) instead of the P 81
    of the naive four-index sum. Law-agnostic: every law form ends here."""
    n_q, n_nodes = dn.shape[1], dn.shape[2]
    n_pairs = pa.shape[0]
    half = np.empty((n_nodes, 3, 3, 3))  # dN_a,j A_ijkl
    gn = np.empty((n_q, n_nodes, 3))
    dtheta = np.zeros((n_nodes, 3))
    out[:] = 0.0
    theta = 0.0
    for q in range(n_q):
        w = wq[e, q]
        j, g = jv[q], gq[q]
        theta += w * j / vol[e]
        for a in range(n_nodes):
            for i in range(3):
                s = 0.0
                for jj in range(3):
                    s += g[i, jj] * dn[e, q, a, jj]
                gn[q, a, i] = s
                dtheta[a, i] += w * j * s / vol[e]
        t = tan[q]
        wiso = scale[e] * w
        for a in range(n_nodes):
            for i in range(3):
                for k in range(3):
                    for ll in range(3):
                        s = 0.0
                        for jj in range(3):
                            s += dn[e, q, a, jj] * t[i, jj, k, ll]
                        half[a, i, k, ll] = wiso * s
        for p in range(n_pairs):
            a, b = pa[p], pb[p]
            for i in range(3):
                for k in range(3):
                    s = 0.0
                    for ll in range(3):
                        s += half[a, i, k, ll] * dn[e, q, b, ll]
                    out[p, i, k] += s
    du = kappa[e] * (theta - 1.0)  # U'(theta); V_e of V_e U and 1/V_e of theta cancel
    vk = vol[e] * kappa[e]
    for p in range(n_pairs):
        a, b = pa[p], pb[p]
        for i in range(3):
            for k in range(3):
                s = vk * dtheta[a, i] * dtheta[b, k]
                for q in range(n_q):
                    s += (
                        du
                        * wq[e, q]
                        * jv[q]
                        * (gn[q, a, i] * gn[q, b, k] - gn[q, b, i] * gn[q, a, k])
                    )
                out[p, i, k] += s
