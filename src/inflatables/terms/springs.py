"""The paper's spring network (Eq. 4) on the edges of a tetrahedral mesh.

Each spring i between nodes with rest length l0 and stretch lambda = l / l0 stores

    U_i = (u_l / 2) [ a (lambda - 1)^2 + (1 - a) (sqrt(lambda) - 1/sqrt(lambda))^2 ]
        = (u_l / 2) (lambda - 1)^2 [ a + (1 - a) / lambda ],

so d^2U/dlambda^2 = u_l (a + (1 - a) / lambda^3) (Eq. 7): a = 1 is a linear spring,
a < 1 softens in tension. u_l is in N*mm (docs/errata.md, 1: the paper's "0.018 J" is
0.018 N*mm).

How springs are built from tetrahedra the paper leaves open, and it sets the modulus:

- ``"unique"``: one spring per unique mesh edge (E springs, about 1.5 per tetrahedron).
- ``"per-tet"``: one spring per ordered (tetrahedron, node pair), i.e. every edge of
  every tetrahedron counted twice, 12 springs per tetrahedron. This matches the paper's
  "116,000 springs" for ~10^4 tetrahedra and its Y ~ 180 kPa. It is the default.

Both are stored as unique edges with an integer multiplicity, which is exact: a spring
counted m times is one spring with energy scale m u_l. Strain statistics weight each
edge by its multiplicity, as if the duplicates were listed.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numba
import numpy as np

from ..core.hessian import BlockHessian, pair_hessian, pair_pattern
from ..core.mesh import Mesh

CONSTRUCTIONS = ("per-tet", "unique")
#: Paper value of the spring energy scale, N*mm.
U_L_DEFAULT = 0.018


@numba.njit(cache=True, fastmath=False)
def _value_and_gradient(x, i, j, rest, weight, u_l, a):
    grad = np.zeros_like(x)
    energy = 0.0
    for s in range(i.shape[0]):
        p, q = i[s], j[s]
        d0 = x[q, 0] - x[p, 0]
        d1 = x[q, 1] - x[p, 1]
        d2 = x[q, 2] - x[p, 2]
        length = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        lam = length / rest[s]
        st = lam - 1.0
        c = 0.5 * u_l * weight[s]
        # (sqrt(l) - 1/sqrt(l))^2 = (l - 1)^2 / l: no cancellation at small strain
        energy += c * st * st * (a + (1.0 - a) / lam)
        du = c * st * (2.0 * a + (1.0 - a) * (lam + 1.0) / (lam * lam))
        f = du / (rest[s] * length)
        grad[q, 0] += f * d0
        grad[q, 1] += f * d1
        grad[q, 2] += f * d2
        grad[p, 0] -= f * d0
        grad[p, 1] -= f * d1
        grad[p, 2] -= f * d2
    return energy, grad


def stretch_energy(lam: np.ndarray, a: float, u_l: float = 1.0):
    """U(lambda), dU/dlambda and d^2U/dlambda^2 of one spring (Eq. 4 and 7)."""
    st = lam - 1
    u = 0.5 * u_l * st**2 * (a + (1 - a) / lam)
    du = 0.5 * u_l * st * (2 * a + (1 - a) * (lam + 1) / lam**2)
    d2u = u_l * (a + (1 - a) / lam**3)
    return u, du, d2u


@dataclass(frozen=True, eq=False)
class SpringNetwork:
    """Energy of the spring network; build with :func:`spring_network`.

    Attributes: ``edges`` (E, 2), ``rest_lengths`` (E,) mm, ``multiplicity`` (E,) springs
    per edge, ``u_l`` N*mm, ``a`` softening parameter in [0, 1].
    """

    n_nodes: int
    edges: np.ndarray
    rest_lengths: np.ndarray
    multiplicity: np.ndarray
    u_l: float
    a: float
    construction: str

    @property
    def n_springs(self) -> int:
        """Number of springs as the paper would count them (duplicates included)."""
        return int(self.multiplicity.sum())

    def affine_modulus(self, volume: float) -> float:
        """Young's modulus (MPa) under affine strain of a solid of ``volume`` mm^3."""
        return affine_modulus(self, volume)

    def stretches(self, x: np.ndarray) -> np.ndarray:
        """Stretch lambda = l / l0 of every unique edge (E,)."""
        d = x[self.edges[:, 1]] - x[self.edges[:, 0]]
        return np.linalg.norm(d, axis=1) / self.rest_lengths

    def value(self, x: np.ndarray) -> float:
        return self.value_and_gradient(x)[0]

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        return _value_and_gradient(
            np.ascontiguousarray(x, dtype=float),
            self.edges[:, 0],
            self.edges[:, 1],
            self.rest_lengths,
            self.multiplicity,
            self.u_l,
            self.a,
        )

    def hessian(self, x: np.ndarray, definite: bool = False) -> BlockHessian:
        """Exact Hessian: K = U''/l0^2 n n^T + U'/(l0 l) (I - n n^T) per spring.

        ``definite=True`` clamps both coefficients at 0, giving the closest positive
        semi-definite spring blocks (a preconditioner, not the exact Hessian).
        """
        d = x[self.edges[:, 1]] - x[self.edges[:, 0]]
        length = np.linalg.norm(d, axis=1)
        n = d / length[:, None]
        lam = length / self.rest_lengths
        _, du, d2u = stretch_energy(lam, self.a, self.u_l)
        w = self.multiplicity
        axial = w * d2u / self.rest_lengths**2
        lateral = w * du / (self.rest_lengths * length)
        if definite:
            axial, lateral = np.maximum(axial, 0.0), np.maximum(lateral, 0.0)
        nn = n[:, :, None] * n[:, None, :]
        k = (axial - lateral)[:, None, None] * nn + lateral[:, None, None] * np.eye(3)
        return pair_hessian(self.n_nodes, self.edges[:, 0], self.edges[:, 1], k, self._pattern)

    @cached_property
    def _pattern(self) -> tuple[np.ndarray, np.ndarray]:
        return pair_pattern(self.edges[:, 0], self.edges[:, 1])


def spring_network(
    mesh: Mesh,
    a: float = 0.0,
    u_l: float = U_L_DEFAULT,
    construction: str = "per-tet",
) -> SpringNetwork:
    """Springs on the edges of ``mesh`` at their rest lengths (the undeformed mesh).

    Parameters
    ----------
    a : softening parameter of Eq. 4, 0 <= a <= 1 (0: strongest softening).
    u_l : spring energy scale, N*mm, > 0.
    construction : ``"per-tet"`` (12 springs per tetrahedron, default) or ``"unique"``.
    """
    if not (np.isfinite(a) and 0.0 <= a <= 1.0):
        raise ValueError(f"a = {a!r}: the softening parameter must lie in [0, 1]")
    if not (np.isfinite(u_l) and u_l > 0):
        raise ValueError(f"u_l = {u_l!r} N*mm: must be > 0")
    if construction not in CONSTRUCTIONS:
        raise ValueError(
            f"construction = {construction!r}: allowed values are {', '.join(CONSTRUCTIONS)}"
        )
    edges = mesh.edges
    rest = np.linalg.norm(mesh.nodes[edges[:, 1]] - mesh.nodes[edges[:, 0]], axis=1)
    if construction == "per-tet":
        mult = 2.0 * mesh.edge_tet_counts
    else:
        mult = np.ones(len(edges))
    return SpringNetwork(
        n_nodes=mesh.n_nodes,
        edges=np.ascontiguousarray(edges),
        rest_lengths=rest,
        multiplicity=mult.astype(float),
        u_l=float(u_l),
        a=float(a),
        construction=construction,
    )


def affine_modulus(network: SpringNetwork, volume: float) -> float:
    """Young's modulus (MPa) of the network under a uniform (affine) small strain.

    The Born sum C_ijkl = (u_l / V) sum_s m_s n_i n_j n_k n_l of a central-force network
    is fully symmetric, so its isotropic part has Lame constants lambda = mu =
    u_l n_s / 15, hence E = n_s u_l / 6 and nu = 1/4, with n_s = (sum_s m_s) / V the
    spring number density (mm^-3) and ``volume`` V in mm^3. Non-affine relaxation makes
    the real modulus smaller: measure it with :mod:`inflatables.models.network_modulus`.
    """
    return network.u_l * network.n_springs / volume / 6.0
