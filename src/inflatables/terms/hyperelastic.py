"""Nearly incompressible hyperelastic solids on tetrahedra (paper Eq. 1 and beyond).

The strain energy is split into an isochoric part W (a law of :mod:`inflatables.materials.laws`,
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
A law that is a polynomial of I1bar alone (its ``i1_series``: neo-Hookean, Yeoh, the
paper's and the default reading) skips the stages: its coefficients go into fused
kernels that evaluate the law at each point themselves (:func:`_i1_energy_gradient`;
:func:`_i1_blocks`, which never forms the tangent: outer products of F dN_a and
F^-T dN_a), with no intermediate arrays and no allocation per point. The kernels and the
kinematic stages run the elements in parallel threads (numba ``prange``).

Each element's energy may be scaled by a modulus factor s_e (``modulus_scale``: a seam
or a glued patch of :mod:`inflatables.models.fabrication`); its volumetric part then uses
K_e = s_e K, and ``bulk_modulus`` is per element.

Energies in N*mm, positions in mm. Kernels are numba-compiled loops over elements.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numba
import numpy as np

from ..core.elements import reference_gradients
from ..core.hessian import BlockHessian
from ..core.mesh import Mesh
from ..materials.material import Material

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
def _i1_kinematics(f, g):
    """J and I1 of a deformation gradient ``f``; G = F^-T into ``g`` (no allocation)."""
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
    i1 = 0.0
    for i in range(3):
        for jj in range(3):
            i1 += f[i, jj] * f[i, jj]
    return j, i1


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
        f, g = np.empty((3, 3)), np.empty((3, 3))
        for q in range(n_q):
            _gradient_at(x, cells, dn, e, q, f)
            j, _ = _i1_kinematics(f, g)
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
        if weights[e] == 0.0:
            continue
        f, g = np.empty((3, 3)), np.empty((3, 3))
        gn = np.empty((n_nodes, 3))
        for q in range(n_q):
            _gradient_at(x, cells, dn, e, q, f)
            j, _ = _i1_kinematics(f, g)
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
def _series(series, d):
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


@numba.njit(cache=True, parallel=True)
def _i1_energy_gradient(x, cells, dn, wq, vol, scale, kappa, series, n_nodes):
    """As :func:`_energy_gradient` for a polynomial of I1bar alone, with the law and the
    kinematics fused (P = W_1 J^(-2/3) (2 F - 2/3 I1 F^-T)); elements in parallel threads,
    then one serial scatter of their gradients."""
    n_cells, n_q, n_nodes_e = dn.shape[0], dn.shape[1], dn.shape[2]
    energies, thetas = np.empty(n_cells), np.empty(n_cells)
    rates = np.empty((n_cells, n_nodes_e, 3))
    ges = np.empty((n_cells, n_nodes_e, 3))
    for e in numba.prange(n_cells):
        f, g = np.empty((3, 3)), np.empty((3, 3))
        ge, dtheta = ges[e], rates[e]
        ge[:] = 0.0
        dtheta[:] = 0.0
        energy, theta = 0.0, 0.0
        for q in range(n_q):
            _gradient_at(x, cells, dn, e, q, f)
            j, i1 = _i1_kinematics(f, g)
            a = j ** (-2.0 / 3.0)
            w, w1, _ = _series(series, a * i1 - 3.0)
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
def _i1_blocks(x, cells, dn, wq, vol, scale, kappa, series, e, sc, pa, pb, out):
    """The upper-triangle pair blocks (P, 3, 3) of element ``e`` for a polynomial of
    I1bar alone (neo-Hookean, Yeoh), without forming the tangent A_q.

    With f_a = F dN_a, g_a = F^-T dN_a and v_a = 2 f_a - 2/3 I1 g_a at each point, the
    isochoric block dN_a . A . dN_b of W(I1bar) is, by the chain rule of
    :func:`_invariant_point`,

        J^(-4/3) W_11 v_a v_b^T + J^(-2/3) W_1 [ -4/3 (f_a g_b^T + g_a f_b^T)
        + 4/9 I1 g_a g_b^T + 2/3 I1 g_b g_a^T + 2 (dN_a . dN_b) I ],

    and the volumetric geometric term U' J (g_a g_b^T - g_b g_a^T) joins the g-g
    products. The f-f, f-g and g-g products are one symmetric 2x2 form Q in (f_a, g_a);
    rotated to its eigenvectors, (u_a, w_a) = R^T (f_a, g_a), they are two outer products
    l_1 u_a u_b^T + l_2 w_a w_b^T. Each pair and point then costs three outer products
    of 3-vectors (with g_b g_a^T) and a dot product: the same blocks as
    :func:`_pair_blocks` to round-off. ``sc``: the scratch arrays of one thread."""
    f, g, un, wn, ul, wl, gn, gc, dtheta, jq, i1q, cdot = sc
    n_q, n_nodes = dn.shape[1], dn.shape[2]
    dtheta[:] = 0.0
    theta = 0.0
    for q in range(n_q):  # kinematics first: U'(theta) enters every point's coefficients
        _gradient_at(x, cells, dn, e, q, f)
        j, i1 = _i1_kinematics(f, g)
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
        _, w1, w11 = _series(series, aa * i1 - 3.0)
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


@numba.njit(cache=True, parallel=True)
def _i1_hessian(x, cells, dn, wq, vol, scale, kappa, series, pa, pb, chunks):
    """Upper-triangle pair blocks (M, P, 3, 3) of a polynomial of I1bar alone."""
    n_cells, n_q, n_nodes = dn.shape[0], dn.shape[1], dn.shape[2]
    out = np.empty((n_cells, pa.shape[0], 3, 3))
    n_chunks = min(n_cells, chunks)
    for c in numba.prange(n_chunks):  # scratch once per chunk of elements
        sc = (np.empty((3, 3)), np.empty((3, 3)), np.empty((n_q, n_nodes, 3)),
              np.empty((n_q, n_nodes, 3)), np.empty((n_q, n_nodes, 3)),
              np.empty((n_q, n_nodes, 3)), np.empty((n_q, n_nodes, 3)),
              np.empty((n_q, n_nodes, 3)), np.empty((n_nodes, 3)), np.empty(n_q),
              np.empty(n_q), np.empty(n_q))  # fmt: skip
        for e in range(c * n_cells // n_chunks, (c + 1) * n_cells // n_chunks):
            _i1_blocks(x, cells, dn, wq, vol, scale, kappa, series, e, sc, pa, pb, out[e])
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
    #: a polynomial of I1bar alone (the law's ``i1_series``: neo-Hookean, Yeoh) by its own
    #: fused kernels (the law evaluated inside them; no tangent formed for the Hessian;
    #: False: the general stages, for comparisons)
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

    @cached_property
    def _series(self) -> np.ndarray | None:
        """The coefficients c_n of W = sum_n c_n (I1bar - 3)^n (MPa), or None."""
        law = self.material.definition
        if not self.i1_kernel or law.i1_series is None:
            return None
        series = law.i1_series(tuple(self.material.constants))
        return None if series is None else np.ascontiguousarray(series, dtype=float)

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
        if self._series is not None:
            energy, grad, theta, rates = _i1_energy_gradient(
                np.ascontiguousarray(x, dtype=float), self.cells, self.dn, self.wq,
                self.volumes, *self._element_moduli, self._series, self.n_nodes,
            )  # fmt: skip
            self._last["dilatations"] = (x, x.copy(), theta, rates)
            return float(energy), grad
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
        if self._series is not None:  # a polynomial of I1bar alone
            blocks = _i1_hessian(*args, self._series, pa, pb, chunks)
        elif law.kind == "invariants":
            i1, i2 = _invariants(x, self.cells, self.dn)
            d = law.function(i1, i2, *c)
            w1, w2, w11, w12, w22 = (_points(v, i1.shape) for v in d[1:])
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
