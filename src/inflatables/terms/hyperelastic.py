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

Energies in N*mm, positions in mm. Kernels are numba-compiled loops over elements.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from ..elements import reference_gradients
from ..energy import BlockHessian
from ..materials import Material
from ..mesh import Mesh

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


@numba.njit(cache=True)
def _invariants(x, cells, dn):
    """I1bar, I2bar (M, Q) at every quadrature point."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    i1b, i2b = np.empty((n_cells, n_q)), np.empty((n_cells, n_q))
    f = np.empty((3, 3))
    for e in range(n_cells):
        for q in range(n_q):
            _gradient_at(x, cells, dn, e, q, f)
            j, _, i1, i2, _, _ = _kinematics(f)
            a = j ** (-2.0 / 3.0)
            i1b[e, q], i2b[e, q] = a * i1, a * a * i2
    return i1b, i2b


@numba.njit(cache=True)
def _principal(x, cells, dn):
    """Isochoric principal stretches (M, Q, 3) and the eigenvectors of Cbar (M, Q, 3, 3),
    as columns. An inverted point (J <= 0) gets NaN stretches, so that its energy is NaN
    and a line search rejects the step, as with the invariant laws."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    lam, vec = np.empty((n_cells, n_q, 3)), np.empty((n_cells, n_q, 3, 3))
    f = np.empty((3, 3))
    for e in range(n_cells):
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


@numba.njit(cache=True)
def _invariant_fields(x, cells, dn, w1, w2, w11, w12, w22, tangent):
    """P (M, Q, 3, 3), dP/dF (M, Q, 3, 3, 3, 3) if ``tangent``, J (M, Q), G (M, Q, 3, 3)."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    pp = np.empty((n_cells, n_q, 3, 3))
    tt = np.empty((n_cells, n_q, 3, 3, 3, 3) if tangent else (0, 0, 3, 3, 3, 3))
    jj, gg = np.empty((n_cells, n_q)), np.empty((n_cells, n_q, 3, 3))
    f = np.empty((3, 3))
    for e in range(n_cells):
        for q in range(n_q):
            _gradient_at(x, cells, dn, e, q, f)
            p, tan, j, g = _invariant_point(
                f, w1[e, q], w2[e, q], w11[e, q], w12[e, q], w22[e, q], tangent
            )
            pp[e, q], jj[e, q], gg[e, q] = p, j, g
            if tangent:
                tt[e, q] = tan
    return pp, tt, jj, gg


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


@numba.njit(cache=True)
def _spectral_fields(x, cells, dn, lam, vec, dw, d2w, gap, tangent):
    """As :func:`_invariant_fields`, for a law of the principal stretches."""
    n_cells, n_q = dn.shape[0], dn.shape[1]
    pp = np.empty((n_cells, n_q, 3, 3))
    tt = np.empty((n_cells, n_q, 3, 3, 3, 3) if tangent else (0, 0, 3, 3, 3, 3))
    jj, gg = np.empty((n_cells, n_q)), np.empty((n_cells, n_q, 3, 3))
    f = np.empty((3, 3))
    for e in range(n_cells):
        for q in range(n_q):
            _gradient_at(x, cells, dn, e, q, f)
            p, tan, j, g = _spectral_point(
                f, lam[e, q], vec[e, q], dw[e, q], d2w[e, q], gap, tangent
            )
            pp[e, q], jj[e, q], gg[e, q] = p, j, g
            if tangent:
                tt[e, q] = tan
    return pp, tt, jj, gg


# -- stage 4: element assembly with the mean dilatation ---------------------------------


@numba.njit(cache=True)
def _energy_gradient(cells, dn, wq, vol, kappa, w, pp, jq, gq, n_nodes):
    """Energy and gradient (N, 3) from the isochoric W (M, Q), P, J and G at the points."""
    n_cells, n_q, n_nodes_e = dn.shape[0], dn.shape[1], dn.shape[2]
    grad = np.zeros((n_nodes, 3))
    energy = 0.0
    ge = np.empty((n_nodes_e, 3))
    dtheta = np.empty((n_nodes_e, 3))
    for e in range(n_cells):
        ge[:] = 0.0
        dtheta[:] = 0.0
        theta = 0.0
        for q in range(n_q):
            p, j, g = pp[e, q], jq[e, q], gq[e, q]
            energy += wq[e, q] * w[e, q]
            theta += wq[e, q] * j / vol[e]
            for a in range(n_nodes_e):
                for i in range(3):
                    sp = 0.0
                    sg = 0.0
                    for jj in range(3):
                        sp += p[i, jj] * dn[e, q, a, jj]
                        sg += g[i, jj] * dn[e, q, a, jj]
                    ge[a, i] += wq[e, q] * sp
                    dtheta[a, i] += wq[e, q] * j * sg / vol[e]
        energy += vol[e] * 0.5 * kappa * (theta - 1.0) ** 2
        du = vol[e] * kappa * (theta - 1.0)
        for a in range(n_nodes_e):
            node = cells[e, a]
            for i in range(3):
                grad[node, i] += ge[a, i] + du * dtheta[a, i]
    return energy, grad


@numba.njit(cache=True)
def _hessian_blocks(dn, wq, vol, kappa, tt, jq, gq):
    """Element blocks (M, n, n, 3, 3): isochoric tangent + V_e U'' dtheta dtheta^T
    + V_e U' d2theta, with d2J/dF dF = J (G x G - G o G) giving J (g_a g_b^T - g_b g_a^T)."""
    n_cells, n_q, n_nodes = dn.shape[0], dn.shape[1], dn.shape[2]
    out = np.zeros((n_cells, n_nodes, n_nodes, 3, 3))
    dtheta = np.empty((n_nodes, 3))
    gn = np.empty((n_q, n_nodes, 3))  # g_a = G dN_a at each point
    jv = np.empty(n_q)
    for e in range(n_cells):
        dtheta[:] = 0.0
        theta = 0.0
        for q in range(n_q):
            tan, j, g = tt[e, q], jq[e, q], gq[e, q]
            jv[q] = j
            theta += wq[e, q] * j / vol[e]
            for a in range(n_nodes):
                for i in range(3):
                    s = 0.0
                    for jj in range(3):
                        s += g[i, jj] * dn[e, q, a, jj]
                    gn[q, a, i] = s
                    dtheta[a, i] += wq[e, q] * j * s / vol[e]
            for a in range(n_nodes):
                for b in range(n_nodes):
                    for i in range(3):
                        for k in range(3):
                            s = 0.0
                            for jj in range(3):
                                for ll in range(3):
                                    s += dn[e, q, a, jj] * tan[i, jj, k, ll] * dn[e, q, b, ll]
                            out[e, a, b, i, k] += wq[e, q] * s
        du = kappa * (theta - 1.0)  # U'(theta); V_e of V_e U and 1/V_e of theta cancel
        for a in range(n_nodes):
            for b in range(n_nodes):
                for i in range(3):
                    for k in range(3):
                        s = vol[e] * kappa * dtheta[a, i] * dtheta[b, k]
                        for q in range(n_q):
                            s += (
                                du
                                * wq[e, q]
                                * jv[q]
                                * (gn[q, a, i] * gn[q, b, k] - gn[q, b, i] * gn[q, a, k])
                            )
                        out[e, a, b, i, k] += s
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

    def _fields(self, x: np.ndarray, tangent: bool):
        """Stages 1-3: W (M, Q), P, dP/dF (if ``tangent``), J, G at every point."""
        x = np.ascontiguousarray(x, dtype=float)
        law, c = self.material.definition, tuple(self.material.constants)
        if law.kind == "invariants":
            i1, i2 = _invariants(x, self.cells, self.dn)
            d = law.function(i1, i2, *c)
            w1, w2, w11, w12, w22 = (_points(v, i1.shape) for v in d[1:])
            pp, tt, jq, gq = _invariant_fields(
                x, self.cells, self.dn, w1, w2, w11, w12, w22, tangent
            )
            return _points(d.W, i1.shape), pp, tt, jq, gq
        lam, vec = _principal(x, self.cells, self.dn)
        d = law.function(lam, *c)
        dw, d2w = _points(d.dw, lam.shape), _points(d.d2w, lam.shape)
        pp, tt, jq, gq = _spectral_fields(
            x, self.cells, self.dn, lam, vec, dw, d2w, EIGEN_GAP, tangent
        )
        return _points(d.w, lam.shape).sum(axis=-1), pp, tt, jq, gq

    def value(self, x: np.ndarray) -> float:
        return self.value_and_gradient(x)[0]

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        w, pp, _, jq, gq = self._fields(x, False)
        return _energy_gradient(
            self.cells, self.dn, self.wq, self.volumes, self.material.bulk_modulus, w, pp, jq,
            gq, self.n_nodes,
        )  # fmt: skip

    def hessian(self, x: np.ndarray, definite: bool = False) -> BlockHessian:
        """Exact Hessian (``definite`` is ignored: no cheap projection is implemented)."""
        _, _, tt, jq, gq = self._fields(x, True)
        blocks = _hessian_blocks(self.dn, self.wq, self.volumes, self.material.bulk_modulus,
                                 tt, jq, gq)  # fmt: skip
        m, n = self.cells.shape
        rows = np.repeat(self.cells, n, axis=1).ravel()
        cols = np.tile(self.cells, (1, n)).ravel()
        return BlockHessian(self.n_nodes, rows, cols, blocks.reshape(m * n * n, 3, 3))


def hyperelastic(mesh: Mesh, material: Material, degree: int | None = None) -> Hyperelastic:
    """The hyperelastic energy of ``mesh`` (4- or 10-node tetrahedra) for ``material``."""
    cells = np.ascontiguousarray(mesh.tets)
    degree = degree if degree is not None else (2 if cells.shape[1] == 10 else 1)
    dn, wq = reference_gradients(mesh.nodes, cells, degree)
    return Hyperelastic(mesh.n_nodes, cells, np.ascontiguousarray(dn), wq, wq.sum(axis=1), material)
