"""Nearly incompressible hyperelastic solids on tetrahedra (paper Eq. 1 and beyond).

The strain energy is split into an isochoric part W (a law of :mod:`inflatables.laws`,
a function of the isochoric invariants I1bar = J^(-2/3) I1, I2bar = J^(-4/3) I2 of
C = F^T F or of the isochoric principal stretches) and a volumetric part
U(theta) = K/2 (theta - 1)^2 evaluated on the element's mean dilatation

    theta_e = (1/V_e) int_e J dV,

so that the total is  Pi = sum_e [ int_e W dV + V_e U(theta_e) ]. This is the mean-
dilatation (P0 pressure, Simo-Taylor-Pister) formulation: on 10-node tetrahedra it is the
P2-P0 pair, which satisfies the inf-sup condition and does not lock as K / mu grows;
on 4-node tetrahedra it locks and is kept only for homogeneous tests. The bulk modulus
K (MPa) is a parameter: K = kappa_ratio * mu with the small-strain shear modulus mu.

The computation runs in stages, so that no kernel knows which law it serves:

1. kinematics at every quadrature point: the isochoric invariants (invariant laws) or
   the principal stretches and directions of Cbar (stretch laws);
2. the law (plain NumPy) evaluates W and its derivatives at all points at once;
3. the isochoric first Piola stress P = dW/dF (and the tangent dP/dF) at each point,
   by the chain rule of the law's form;
4. element assembly with the volumetric part, shared by every law.

For the Hessian, stages 3 and 4 are fused per element (the tangent of each point is
contracted with the shape gradients at once, never stored) and only the upper triangle
of each element's node pairs is formed (a ``half`` BlockHessian: its mirror is implied).
A law of I1bar alone (neo-Hookean, Yeoh: W_2 = 0) takes a kernel that never forms the
tangent (:func:`_i1_blocks`: outer products of F dN_a and F^-T dN_a). The kernels and
the kinematic stages run the elements in parallel threads (numba ``prange``).

Each element's energy may be scaled by a modulus factor s_e (``modulus_scale``: a seam
or a glued patch of :mod:`inflatables.fabrication`); its volumetric part then uses
K_e = s_e K, and ``bulk_modulus`` is per element.

Energies in N*mm, positions in mm. Kernels are numba-compiled loops over elements.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numba
import numpy as np

from ..elements import reference_gradients
from ..energy import BlockHessian
from ..materials import Material
from ..mesh import Mesh

# The compression sweeps fork worker processes after the Hessian kernel has run its
# threads; GNU OpenMP (numba's usual layer on Linux) aborts a forked child, so ask for a
# fork-safe layer (TBB, or numba's own workqueue) unless the user chose one.
if numba.config.THREADING_LAYER == "default":  # type: ignore[attr-defined]
    numba.config.THREADING_LAYER = "forksafe"  # type: ignore[attr-defined]

#: Relative gap of two eigenvalues of Cbar below which the divided difference of the
#: stretch laws' spectral derivative is replaced by the mean second derivative (the
#: trapezoid rule of its integral form; error O(gap^2), against round-off O(eps/gap)).
EIGEN_GAP = 1e-5


# -- stage 1: kinematics ---------------------------------------------------------------


@numba.njit(cache=True)
def _kinematics(f):
    """J, G = F^-T, I1, I2, C and B of a 3x3 deformation gradient."""
    j = (
        f[0, 0] * (f[1, 1] * f[2, 2] - f[1, 2] * f[2, 1])
        - f[0, 1] * (f[1, 0] * f[2, 2] - f[1, 2] * f[2, 0])
        + f[0, 2] * (f[1, 0] * f[2, 1] - f[1, 1] * f[2, 0])
    )
    g = np.empty((3, 3))  # cofactor / J = F^-T
    g[0, 0] = (f[1, 1] * f[2, 2] - f[1, 2] * f[2, 1]) / j
    g[0, 1] = (f[1, 2] * f[2, 0] - f[1, 0] * f[2, 2]) / j
    g[0, 2] = (f[1, 0] * f[2, 1] - f[1, 1] * f[2, 0]) / j
    g[1, 0] = (f[0, 2] * f[2, 1] - f[0, 1] * f[2, 2]) / j
    g[1, 1] = (f[0, 0] * f[2, 2] - f[0, 2] * f[2, 0]) / j
    g[1, 2] = (f[0, 1] * f[2, 0] - f[0, 0] * f[2, 1]) / j
    g[2, 0] = (f[0, 1] * f[1, 2] - f[0, 2] * f[1, 1]) / j
    g[2, 1] = (f[0, 2] * f[1, 0] - f[0, 0] * f[1, 2]) / j
    g[2, 2] = (f[0, 0] * f[1, 1] - f[0, 1] * f[1, 0]) / j
    c = f.T @ f
    b = f @ f.T
    i1 = c[0, 0] + c[1, 1] + c[2, 2]
    i2 = 0.5 * (i1 * i1 - np.sum(c * c))
    return j, g, i1, i2, c, b


@numba.njit(cache=True)
def _gradient_at(x, cells, dn, e, q, f):
    """F = sum_a x_a dN_a/dX at quadrature point q of element e, into ``f``."""
    f[:] = 0.0
    for a in range(dn.shape[2]):
        xa = x[cells[e, a]]
        for i in range(3):
            for jj in range(3):
                f[i, jj] += xa[i] * dn[e, q, a, jj]


@numba.njit(cache=True, parallel=True)
def _invariants(x, cells, dn):
    """I1bar, I2bar (M, Q) at every quadrature point (elements in parallel threads)."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    i1b, i2b = np.empty((n_cells, n_q)), np.empty((n_cells, n_q))
    for e in numba.prange(n_cells):
        f = np.empty((3, 3))
        for q in range(n_q):
            _gradient_at(x, cells, dn, e, q, f)
            j, _, i1, i2, _, _ = _kinematics(f)
            a = j ** (-2.0 / 3.0)
            i1b[e, q], i2b[e, q] = a * i1, a * a * i2
    return i1b, i2b


@numba.njit(cache=True, parallel=True)
def _principal(x, cells, dn):
    """Isochoric principal stretches (M, Q, 3) and the eigenvectors of Cbar (M, Q, 3, 3),
    as columns. An inverted point (J <= 0) gets NaN stretches, so that its energy is NaN
    and a line search rejects the step, as with the invariant laws."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    lam, vec = np.empty((n_cells, n_q, 3)), np.empty((n_cells, n_q, 3, 3))
    for e in numba.prange(n_cells):
        f = np.empty((3, 3))
        for q in range(n_q):
            _gradient_at(x, cells, dn, e, q, f)
            j, _, _, _, c, _ = _kinematics(f)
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


# -- stage 3: stress and tangent of each form --------------------------------------------


@numba.njit(cache=True)
def _invariant_point(f, w1, w2, w11, w12, w22, tangent):
    """P = dW/dF (3x3) and, if asked, dP/dF (3,3,3,3) of W(I1bar, I2bar); J and G."""
    j, g, i1, i2, cc, b = _kinematics(f)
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


@numba.njit(cache=True, parallel=True)
def _invariant_fields(x, cells, dn, w1, w2, w11, w12, w22):
    """P (M, Q, 3, 3), J (M, Q), G (M, Q, 3, 3) of a law of the invariants."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    pp = np.empty((n_cells, n_q, 3, 3))
    jj, gg = np.empty((n_cells, n_q)), np.empty((n_cells, n_q, 3, 3))
    for e in numba.prange(n_cells):
        f = np.empty((3, 3))
        for q in range(n_q):
            _gradient_at(x, cells, dn, e, q, f)
            p, _, j, g = _invariant_point(
                f, w1[e, q], w2[e, q], w11[e, q], w12[e, q], w22[e, q], False
            )
            pp[e, q], jj[e, q], gg[e, q] = p, j, g
    return pp, jj, gg


@numba.njit(cache=True)
def _spectral_point(f, lam, vec, dw, d2w, gap, tangent):
    """P and dP/dF of W = sum_a w(lambda_a) (isochoric principal stretches); J and G.

    With Psi(Cbar) = sum_a psi(e_a), e_a = lambda_a^2, psi' = w'/(2 lambda) and
    T = dPsi/dCbar = sum_a psi'(e_a) n_a n_a^T: P = J^(-2/3) (2 F T - 2/3 (T : C) F^-T).
    The tangent is the derivative of that expression along each unit dF, with
    dT = Q (D o Q^T dCbar Q) Q^T, D_ab the divided differences of psi' (Daleckii-Krein;
    mean psi'' when the gap of e_a, e_b is below ``gap``).
    """
    j, g, _, _, c, _ = _kinematics(f)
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


@numba.njit(cache=True, parallel=True)
def _spectral_fields(x, cells, dn, lam, vec, dw, d2w, gap):
    """As :func:`_invariant_fields`, for a law of the principal stretches."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    pp = np.empty((n_cells, n_q, 3, 3))
    jj, gg = np.empty((n_cells, n_q)), np.empty((n_cells, n_q, 3, 3))
    for e in numba.prange(n_cells):
        f = np.empty((3, 3))
        for q in range(n_q):
            _gradient_at(x, cells, dn, e, q, f)
            p, _, j, g = _spectral_point(f, lam[e, q], vec[e, q], dw[e, q], d2w[e, q], gap, False)
            pp[e, q], jj[e, q], gg[e, q] = p, j, g
    return pp, jj, gg


# -- stage 4: element assembly with the mean dilatation ---------------------------------


@numba.njit(cache=True)
def _energy_gradient(cells, dn, wq, vol, scale, kappa, w, pp, jq, gq, n_nodes):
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


@numba.njit(cache=True, parallel=True)
def _dilatations(x, cells, dn, wq, vol):
    """theta_e = (1/V_e) sum_q w_q J_q (M,) and d theta_e / d x_a = (1/V_e) sum_q w_q J_q
    G_q dN_a (M, n, 3)."""
    n_cells, n_q, n_nodes = dn.shape[0], dn.shape[1], dn.shape[2]
    theta, rates = np.zeros(n_cells), np.zeros((n_cells, n_nodes, 3))
    for e in numba.prange(n_cells):
        f = np.empty((3, 3))
        for q in range(n_q):
            _gradient_at(x, cells, dn, e, q, f)
            j, g, _, _, _, _ = _kinematics(f)
            c = wq[e, q] * j / vol[e]
            theta[e] += c
            for a in range(n_nodes):
                for i in range(3):
                    s = 0.0
                    for jj in range(3):
                        s += g[i, jj] * dn[e, q, a, jj]
                    rates[e, a, i] += c * s
    return theta, rates


@numba.njit(cache=True, parallel=True)
def _dilatation_curvature(x, cells, dn, wq, weights, pa, pb):
    """Upper-triangle pair blocks (M, P, 3, 3) of weights_e d2(V_e theta_e)/dx dx =
    weights_e sum_q w_q J_q (g_a g_b^T - g_b g_a^T)_{ik}, g_a = G_q dN_a."""
    n_cells, n_q, n_nodes = dn.shape[0], dn.shape[1], dn.shape[2]
    out = np.zeros((n_cells, pa.shape[0], 3, 3))
    for e in numba.prange(n_cells):
        f = np.empty((3, 3))
        gn = np.empty((n_nodes, 3))
        if weights[e] == 0.0:
            continue
        for q in range(n_q):
            _gradient_at(x, cells, dn, e, q, f)
            j, g, _, _, _, _ = _kinematics(f)
            c = weights[e] * wq[e, q] * j
            for a in range(n_nodes):
                for i in range(3):
                    s = 0.0
                    for jj in range(3):
                        s += g[i, jj] * dn[e, q, a, jj]
                    gn[a, i] = s
            for p in range(pa.shape[0]):
                a, b = pa[p], pb[p]
                for i in range(3):
                    for k in range(3):
                        out[e, p, i, k] += c * (gn[a, i] * gn[b, k] - gn[b, i] * gn[a, k])
    return out


# -- stages 3 + 4 for the Hessian, fused per element ----------------------------------------


@numba.njit(cache=True)
def _pair_blocks(dn, wq, vol, scale, kappa, e, tan, jv, gq, pa, pb, out):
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


@numba.njit(cache=True, parallel=True)
def _invariant_hessian(x, cells, dn, wq, vol, scale, kappa, w1, w2, w11, w12, w22, pa, pb, chunks):
    """Upper-triangle pair blocks (M, P, 3, 3) of a law of the invariants."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    out = np.empty((n_cells, pa.shape[0], 3, 3))
    n_chunks = min(n_cells, chunks)
    for c in numba.prange(n_chunks):  # scratch once per chunk of elements
        f = np.empty((3, 3))
        tan = np.empty((n_q, 3, 3, 3, 3))
        jv = np.empty(n_q)
        gq = np.empty((n_q, 3, 3))
        for e in range(c * n_cells // n_chunks, (c + 1) * n_cells // n_chunks):
            for q in range(n_q):
                _gradient_at(x, cells, dn, e, q, f)
                _, t, j, g = _invariant_point(
                    f, w1[e, q], w2[e, q], w11[e, q], w12[e, q], w22[e, q], True
                )
                tan[q], jv[q], gq[q] = t, j, g
            _pair_blocks(dn, wq, vol, scale, kappa, e, tan, jv, gq, pa, pb, out[e])
    return out


@numba.njit(cache=True)
def _i1_blocks(x, cells, dn, wq, vol, scale, kappa, w1, w11, e, f, fn, gn, vn, pa, pb, out):
    """The upper-triangle pair blocks (P, 3, 3) of element ``e`` for a law of I1bar alone
    (neo-Hookean, Yeoh: W_2 = W_12 = W_22 = 0), without forming the tangent A_q.

    With f_a = F dN_a, g_a = F^-T dN_a and v_a = 2 f_a - 2/3 I1 g_a at each point, the
    isochoric block dN_a . A . dN_b of W(I1bar) is, by the chain rule of
    :func:`_invariant_point`,

        J^(-4/3) W_11 v_a v_b^T + J^(-2/3) W_1 [ -4/3 (f_a g_b^T + g_a f_b^T)
        + 4/9 I1 g_a g_b^T + 2/3 I1 g_b g_a^T + 2 (dN_a . dN_b) I ],

    five outer products of 3-vectors per pair and point (the volumetric geometric term
    U' J (g_a g_b^T - g_b g_a^T) joins the two g-g products, so the kinematics of every
    point come first): the same blocks as :func:`_pair_blocks` to round-off."""
    n_q, n_nodes = dn.shape[1], dn.shape[2]
    dtheta = np.zeros((n_nodes, 3))
    theta = 0.0
    jq = np.empty(n_q)
    i1q = np.empty(n_q)
    for q in range(n_q):  # kinematics first: U'(theta) enters every point's coefficients
        _gradient_at(x, cells, dn, e, q, f)
        j, g, i1, _, _, _ = _kinematics(f)
        jq[q], i1q[q] = j, i1
        theta += wq[e, q] * j / vol[e]
        for a in range(n_nodes):
            for i in range(3):
                sf = 0.0
                sg = 0.0
                for jj in range(3):
                    sf += f[i, jj] * dn[e, q, a, jj]
                    sg += g[i, jj] * dn[e, q, a, jj]
                fn[q, a, i] = sf
                gn[q, a, i] = sg
                vn[q, a, i] = 2.0 * sf - (2.0 / 3.0) * i1 * sg
                dtheta[a, i] += wq[e, q] * j * sg / vol[e]
    du = kappa[e] * (theta - 1.0)  # U'(theta); V_e of V_e U and 1/V_e of theta cancel
    vk = vol[e] * kappa[e]
    for p in range(pa.shape[0]):
        a, b = pa[p], pb[p]
        for i in range(3):
            for k in range(3):
                out[p, i, k] = vk * dtheta[a, i] * dtheta[b, k]
    for q in range(n_q):
        aa = jq[q] ** (-2.0 / 3.0)
        wiso = scale[e] * wq[e, q]
        geo = du * wq[e, q] * jq[q]
        c1 = wiso * w1[e, q] * aa
        c_v = wiso * w11[e, q] * aa * aa  # of v_a v_b^T
        c_fg = -(4.0 / 3.0) * c1  # of f_a g_b^T + g_a f_b^T
        c_gg = (4.0 / 9.0) * i1q[q] * c1 + geo  # of g_a g_b^T
        c_gt = (2.0 / 3.0) * i1q[q] * c1 - geo  # of g_b g_a^T
        c_dot = 2.0 * c1  # of (dN_a . dN_b) I
        for p in range(pa.shape[0]):
            a, b = pa[p], pb[p]
            dot = 0.0
            for jj in range(3):
                dot += dn[e, q, a, jj] * dn[e, q, b, jj]
            for i in range(3):
                va, fa, ga, gbi = vn[q, a, i], fn[q, a, i], gn[q, a, i], gn[q, b, i]
                for k in range(3):
                    out[p, i, k] += (
                        c_v * va * vn[q, b, k]
                        + c_fg * (fa * gn[q, b, k] + ga * fn[q, b, k])
                        + c_gg * ga * gn[q, b, k]
                        + c_gt * gbi * gn[q, a, k]
                    )
                out[p, i, i] += c_dot * dot


@numba.njit(cache=True, parallel=True)
def _i1_hessian(x, cells, dn, wq, vol, scale, kappa, w1, w11, pa, pb, chunks):
    """Upper-triangle pair blocks (M, P, 3, 3) of a law of I1bar alone."""
    n_cells, n_q, n_nodes = dn.shape[0], dn.shape[1], dn.shape[2]
    out = np.empty((n_cells, pa.shape[0], 3, 3))
    n_chunks = min(n_cells, chunks)
    for c in numba.prange(n_chunks):  # scratch once per chunk of elements
        f = np.empty((3, 3))
        fn = np.empty((n_q, n_nodes, 3))
        gn = np.empty((n_q, n_nodes, 3))
        vn = np.empty((n_q, n_nodes, 3))
        for e in range(c * n_cells // n_chunks, (c + 1) * n_cells // n_chunks):
            _i1_blocks(x, cells, dn, wq, vol, scale, kappa, w1, w11, e, f, fn, gn, vn, pa,
                       pb, out[e])  # fmt: skip
    return out


@numba.njit(cache=True, parallel=True)
def _spectral_hessian(x, cells, dn, wq, vol, scale, kappa, lam, vec, dw, d2w, gap, pa, pb, chunks):
    """Upper-triangle pair blocks (M, P, 3, 3) of a law of the principal stretches."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    out = np.empty((n_cells, pa.shape[0], 3, 3))
    n_chunks = min(n_cells, chunks)
    for c in numba.prange(n_chunks):  # scratch once per chunk of elements
        f = np.empty((3, 3))
        tan = np.empty((n_q, 3, 3, 3, 3))
        jv = np.empty(n_q)
        gq = np.empty((n_q, 3, 3))
        for e in range(c * n_cells // n_chunks, (c + 1) * n_cells // n_chunks):
            for q in range(n_q):
                _gradient_at(x, cells, dn, e, q, f)
                _, t, j, g = _spectral_point(
                    f, lam[e, q], vec[e, q], dw[e, q], d2w[e, q], gap, True
                )
                tan[q], jv[q], gq[q] = t, j, g
            _pair_blocks(dn, wq, vol, scale, kappa, e, tan, jv, gq, pa, pb, out[e])
    return out


def _points(value, shape) -> np.ndarray:
    """A law's output (array or scalar) as a contiguous float array of the point shape."""
    return np.ascontiguousarray(np.broadcast_to(np.asarray(value, dtype=float), shape))


@dataclass(frozen=True, eq=False)
class Hyperelastic:
    """Energy of a hyperelastic body on tetrahedra ``cells`` (M, 4 or 10); see module doc."""

    n_nodes: int
    cells: np.ndarray
    dn: np.ndarray  # (M, Q, n, 3) dN/dX
    wq: np.ndarray  # (M, Q) quadrature weights x det J0, mm^3
    volumes: np.ndarray  # (M,) reference volumes, mm^3
    material: Material
    #: each element's modulus relative to the material's (M,), or None (all 1): the
    #: element's whole energy, isochoric and volumetric (K_e = s_e K), is s_e times the
    #: material's, a heterogeneous silicone (a seam, a glued patch) of one law
    modulus_scale: np.ndarray | None = None
    #: the Hessian of a law of I1bar alone (W_2 = 0) by its own kernel (no tangent formed;
    #: False: the general kernel, for comparisons)
    i1_kernel: bool = True
    #: the dilatations of the last gradient evaluation (a cache keyed by its x)
    _last: dict = field(default_factory=dict, init=False, repr=False)

    def _fields(self, x: np.ndarray):
        """Stages 1-3 without the tangent: W (M, Q), P, J, G at every point."""
        x = np.ascontiguousarray(x, dtype=float)
        law, c = self.material.definition, tuple(self.material.constants)
        if law.kind == "invariants":
            i1, i2 = _invariants(x, self.cells, self.dn)
            d = law.function(i1, i2, *c)
            w1, w2, w11, w12, w22 = (_points(v, i1.shape) for v in d[1:])
            pp, jq, gq = _invariant_fields(x, self.cells, self.dn, w1, w2, w11, w12, w22)
            return _points(d.W, i1.shape), pp, jq, gq
        lam, vec = _principal(x, self.cells, self.dn)
        d = law.function(lam, *c)
        dw, d2w = _points(d.dw, lam.shape), _points(d.d2w, lam.shape)
        pp, jq, gq = _spectral_fields(x, self.cells, self.dn, lam, vec, dw, d2w, EIGEN_GAP)
        return _points(d.w, lam.shape).sum(axis=-1), pp, jq, gq

    def __post_init__(self) -> None:
        s = self.modulus_scale
        if s is not None:
            s = np.ascontiguousarray(s, dtype=float)
            if s.shape != self.volumes.shape or not np.all(np.isfinite(s) & (s > 0)):
                raise ValueError(
                    f"modulus_scale: one finite factor > 0 per element ({self.volumes.size}) "
                    f"expected, got shape {s.shape}"
                )
            object.__setattr__(self, "modulus_scale", s)

    @cached_property
    def _element_moduli(self) -> tuple[np.ndarray, np.ndarray]:
        """(s_e, K_e) per element, as the kernels take them."""
        s = self.modulus_scale
        s = np.ones(self.volumes.shape) if s is None else s
        return s, np.ascontiguousarray(s * self.material.bulk_modulus)

    @property
    def bulk_modulus(self) -> float | np.ndarray:
        """K (MPa) of the volumetric energy V_e K/2 (theta_e - 1)^2: one value, or one
        per element (M,) where ``modulus_scale`` is set."""
        if self.modulus_scale is None:
            return self.material.bulk_modulus
        return self._element_moduli[1]

    def dilatations(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Element mean dilatations theta_e (M,) and d theta_e / d x_a (M, n, 3), 1/mm
        (those of the last gradient evaluation if it was at this x)."""
        last = self._last.get("dilatations")
        if last is not None and last[0] is x and np.array_equal(last[1], x):
            return last[2], last[3]
        x = np.ascontiguousarray(x, dtype=float)
        return _dilatations(x, self.cells, self.dn, self.wq, self.volumes)

    def dilatation_curvature(self, x: np.ndarray, weights: np.ndarray) -> BlockHessian:
        """Blocks of sum_e weights_e V_e d2 theta_e / dx dx (weights in MPa, blocks N/mm)."""
        x = np.ascontiguousarray(x, dtype=float)
        weights = np.ascontiguousarray(weights, dtype=float)
        pa, pb, rows, cols = self._pairs
        blocks = _dilatation_curvature(x, self.cells, self.dn, self.wq, weights, pa, pb)
        return BlockHessian(self.n_nodes, rows, cols, blocks.reshape(-1, 3, 3), half=True,
                            fixed_pattern=True)  # fmt: skip

    def value(self, x: np.ndarray) -> float:
        return self.value_and_gradient(x)[0]

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        w, pp, jq, gq = self._fields(x)
        energy, grad, theta, rates = _energy_gradient(
            self.cells, self.dn, self.wq, self.volumes, *self._element_moduli, w, pp, jq,
            gq, self.n_nodes,
        )  # fmt: skip
        self._last["dilatations"] = (x, x.copy(), theta, rates)
        return energy, grad

    @cached_property
    def _pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Element node pairs a <= b (P,) and their global (rows, cols) (M * P,), fixed."""
        pa, pb = (np.ascontiguousarray(v) for v in np.triu_indices(self.cells.shape[1]))
        rows = np.ascontiguousarray(self.cells[:, pa].ravel())
        cols = np.ascontiguousarray(self.cells[:, pb].ravel())
        return pa, pb, rows, cols

    def hessian(self, x: np.ndarray, definite: bool = False) -> BlockHessian:
        """Exact Hessian, as the upper triangle of each element's node pairs (``half``;
        ``definite`` is ignored: no cheap projection is implemented)."""
        x = np.ascontiguousarray(x, dtype=float)
        pa, pb, rows, cols = self._pairs
        law, c = self.material.definition, tuple(self.material.constants)
        args = (x, self.cells, self.dn, self.wq, self.volumes, *self._element_moduli)
        chunks = 4 * numba.get_num_threads()  # scratch arrays are made once per chunk
        if law.kind == "invariants":
            i1, i2 = _invariants(x, self.cells, self.dn)
            d = law.function(i1, i2, *c)
            w1, w2, w11, w12, w22 = (_points(v, i1.shape) for v in d[1:])
            if self.i1_kernel and not (np.any(w2) or np.any(w12) or np.any(w22)):
                blocks = _i1_hessian(*args, w1, w11, pa, pb, chunks)  # W(I1bar) alone
            else:
                blocks = _invariant_hessian(*args, w1, w2, w11, w12, w22, pa, pb, chunks)
        else:
            lam, vec = _principal(x, self.cells, self.dn)
            d = law.function(lam, *c)
            dw, d2w = _points(d.dw, lam.shape), _points(d.d2w, lam.shape)
            blocks = _spectral_hessian(*args, lam, vec, dw, d2w, EIGEN_GAP, pa, pb, chunks)
        return BlockHessian(self.n_nodes, rows, cols, blocks.reshape(-1, 3, 3), half=True,
                            fixed_pattern=True)  # fmt: skip


def hyperelastic(
    mesh: Mesh,
    material: Material,
    degree: int | None = None,
    modulus_scale: np.ndarray | None = None,
) -> Hyperelastic:
    """The hyperelastic energy of ``mesh`` (4- or 10-node tetrahedra) for ``material``,
    each element's moduli times ``modulus_scale`` (M,) where given."""
    cells = np.ascontiguousarray(mesh.tets)
    degree = degree if degree is not None else (2 if cells.shape[1] == 10 else 1)
    dn, wq = reference_gradients(mesh.nodes, cells, degree)
    return Hyperelastic(mesh.n_nodes, cells, np.ascontiguousarray(dn), wq, wq.sum(axis=1),
                        material, modulus_scale)  # fmt: skip
