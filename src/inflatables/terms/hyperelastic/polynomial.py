"""The fused kernels of a law that is a polynomial of I1bar alone (its ``i1_series``:
neo-Hookean, Yeoh): energy, gradient and Hessian blocks with the law evaluated at each
point inside the kernel, no tangent formed and no allocation per point
(:mod:`inflatables.terms.hyperelastic`)."""

from __future__ import annotations

import numba
import numpy as np

from .kinematics import gradient_at, i1_kinematics


@numba.njit(cache=True)
def power_terms(series, d):
    """W, W_1, W_11 of W = sum_n c_n d^n, d = I1bar - 3 (``series`` = c_1, c_2, ...)."""
    w, w1, w11 = 0.0, 0.0, 0.0
    power, lower = 1.0, 0.0  # d^(n-1), d^(n-2)
    for k in range(series.size):
        n = k + 1
        w += series[k] * power * d
        w1 += n * series[k] * power
        w11 += n * (n - 1) * series[k] * lower
        lower = power
        power *= d
    return w, w1, w11


@numba.njit(cache=True)
def i1_energy_gradient(x, cells, dn, wq, vol, scale, kappa, series, n_nodes):
    """As :func:`energy_gradient` for a polynomial of I1bar alone, with the law and the
    kinematics fused (P = W_1 J^(-2/3) (2 F - 2/3 I1 F^-T)); each element's gradient
    first, then one scatter of them all."""
    n_cells, n_q, n_nodes_e = dn.shape[0], dn.shape[1], dn.shape[2]
    energies, thetas = np.empty(n_cells), np.empty(n_cells)
    rates = np.empty((n_cells, n_nodes_e, 3))
    ges = np.empty((n_cells, n_nodes_e, 3))
    for e in range(n_cells):
        f, g = np.empty((3, 3)), np.empty((3, 3))
        ge, dtheta = ges[e], rates[e]
        ge[:] = 0.0
        dtheta[:] = 0.0
        energy, theta = 0.0, 0.0
        for q in range(n_q):
            gradient_at(x, cells, dn, e, q, f)
            j, i1 = i1_kinematics(f, g)
            a = j ** (-2.0 / 3.0)
            w, w1, _ = power_terms(series, a * i1 - 3.0)
            wiso = scale[e] * wq[e, q]
            energy += wiso * w
            theta += wq[e, q] * j / vol[e]
            cf = wiso * w1 * a * 2.0  # P = cf F + cg F^-T, times the point's weight
            cg = -wiso * w1 * a * (2.0 / 3.0) * i1
            for b in range(n_nodes_e):
                for i in range(3):
                    sf = 0.0
                    sg = 0.0
                    for jj in range(3):
                        sf += f[i, jj] * dn[e, q, b, jj]
                        sg += g[i, jj] * dn[e, q, b, jj]
                    ge[b, i] += cf * sf + cg * sg
                    dtheta[b, i] += wq[e, q] * j * sg / vol[e]
        thetas[e] = theta
        energies[e] = energy + vol[e] * 0.5 * kappa[e] * (theta - 1.0) ** 2
    grad = np.zeros((n_nodes, 3))
    for e in range(n_cells):
        du = vol[e] * kappa[e] * (thetas[e] - 1.0)
        for b in range(n_nodes_e):
            node = cells[e, b]
            for i in range(3):
                grad[node, i] += ges[e, b, i] + du * rates[e, b, i]
    return np.sum(energies), grad, thetas, rates


@numba.njit(cache=True)
def i1_blocks(x, cells, dn, wq, vol, scale, kappa, series, e, sc, pa, pb, out):
    """The upper-triangle pair blocks (P, 3, 3) of element ``e`` for a polynomial of
    I1bar alone (neo-Hookean, Yeoh), without forming the tangent A_q.

    With f_a = F dN_a, g_a = F^-T dN_a and v_a = 2 f_a - 2/3 I1 g_a at each point, the
    isochoric block dN_a . A . dN_b of W(I1bar) is, by the chain rule of
    :func:`invariant_point`,

        J^(-4/3) W_11 v_a v_b^T + J^(-2/3) W_1 [ -4/3 (f_a g_b^T + g_a f_b^T)
        + 4/9 I1 g_a g_b^T + 2/3 I1 g_b g_a^T + 2 (dN_a . dN_b) I ],

    and the volumetric geometric term U' J (g_a g_b^T - g_b g_a^T) joins the g-g
    products. The f-f, f-g and g-g products are one symmetric 2x2 form Q in (f_a, g_a);
    rotated to its eigenvectors, (u_a, w_a) = R^T (f_a, g_a), they are two outer products
    l_1 u_a u_b^T + l_2 w_a w_b^T. Each pair and point then costs three outer products
    of 3-vectors (with g_b g_a^T) and a dot product: the same blocks as
    :func:`pair_blocks` to round-off. ``sc``: the scratch arrays of one thread."""
    f, g, un, wn, ul, wl, gn, gc, dtheta, jq, i1q, cdot = sc
    n_q, n_nodes = dn.shape[1], dn.shape[2]
    dtheta[:] = 0.0
    theta = 0.0
    for q in range(n_q):  # kinematics first: U'(theta) enters every point's coefficients
        gradient_at(x, cells, dn, e, q, f)
        j, i1 = i1_kinematics(f, g)
        jq[q], i1q[q] = j, i1
        theta += wq[e, q] * j / vol[e]
        for a in range(n_nodes):
            for i in range(3):
                sf = 0.0
                sg = 0.0
                for jj in range(3):
                    sf += f[i, jj] * dn[e, q, a, jj]
                    sg += g[i, jj] * dn[e, q, a, jj]
                un[q, a, i] = sf
                gn[q, a, i] = sg
                dtheta[a, i] += wq[e, q] * j * sg / vol[e]
    du = kappa[e] * (theta - 1.0)  # U'(theta); V_e of V_e U and 1/V_e of theta cancel
    for q in range(n_q):  # each point's coefficients, and (f_a, g_a) -> (u_a, w_a)
        i1 = i1q[q]
        aa = jq[q] ** (-2.0 / 3.0)
        _, w1, w11 = power_terms(series, aa * i1 - 3.0)
        wiso = scale[e] * wq[e, q]
        geo = du * wq[e, q] * jq[q]
        c1 = wiso * w1 * aa
        cv = wiso * w11 * aa * aa  # of v_a v_b^T
        tau = (2.0 / 3.0) * i1
        qff = 4.0 * cv
        qfg = -2.0 * tau * cv - (4.0 / 3.0) * c1
        qgg = tau * tau * cv + (4.0 / 9.0) * i1 * c1 + geo
        cgt = (2.0 / 3.0) * i1 * c1 - geo  # of g_b g_a^T
        cdot[q] = 2.0 * c1  # of (dN_a . dN_b) I
        mean, half = 0.5 * (qff + qgg), 0.5 * (qff - qgg)
        radius = np.sqrt(half * half + qfg * qfg)
        angle = 0.5 * np.arctan2(qfg, half)
        cs, sn = np.cos(angle), np.sin(angle)
        l1, l2 = mean + radius, mean - radius
        for a in range(n_nodes):
            for i in range(3):
                fa, ga = un[q, a, i], gn[q, a, i]
                u = cs * fa + sn * ga
                w = cs * ga - sn * fa
                un[q, a, i], wn[q, a, i] = u, w
                ul[q, a, i], wl[q, a, i] = l1 * u, l2 * w
                gc[q, a, i] = cgt * ga
    vk = vol[e] * kappa[e]
    for p in range(pa.shape[0]):
        a, b = pa[p], pb[p]
        for i in range(3):
            for k in range(3):
                out[p, i, k] = vk * dtheta[a, i] * dtheta[b, k]
        for q in range(n_q):
            dot = 0.0
            for jj in range(3):
                dot += dn[e, q, a, jj] * dn[e, q, b, jj]
            for i in range(3):
                ua, wa, gbi = ul[q, a, i], wl[q, a, i], gc[q, b, i]
                for k in range(3):
                    out[p, i, k] += ua * un[q, b, k] + wa * wn[q, b, k] + gbi * gn[q, a, k]
                out[p, i, i] += cdot[q] * dot


@numba.njit(cache=True)
def i1_hessian(x, cells, dn, wq, vol, scale, kappa, series, pa, pb, chunks):
    """Upper-triangle pair blocks (M, P, 3, 3) of a polynomial of I1bar alone."""
    n_cells, n_q, n_nodes = dn.shape[0], dn.shape[1], dn.shape[2]
    out = np.empty((n_cells, pa.shape[0], 3, 3))
    n_chunks = min(n_cells, chunks)
    for c in range(n_chunks):  # scratch once per chunk of elements
        sc = (np.empty((3, 3)), np.empty((3, 3)), np.empty((n_q, n_nodes, 3)),
              np.empty((n_q, n_nodes, 3)), np.empty((n_q, n_nodes, 3)),
              np.empty((n_q, n_nodes, 3)), np.empty((n_q, n_nodes, 3)),
              np.empty((n_q, n_nodes, 3)), np.empty((n_nodes, 3)), np.empty(n_q),
              np.empty(n_q), np.empty(n_q))  # fmt: skip
        for e in range(c * n_cells // n_chunks, (c + 1) * n_cells // n_chunks):
            i1_blocks(x, cells, dn, wq, vol, scale, kappa, series, e, sc, pa, pb, out[e])
    return out
