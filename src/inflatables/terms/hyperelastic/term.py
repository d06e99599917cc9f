"""The hyperelastic energy term (:class:`Hyperelastic`): the stages of
:mod:`inflatables.terms.hyperelastic` composed for a law, its energy, gradient and Hessian."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numba
import numpy as np

from ...core.elements import reference_gradients
from ...core.hessian import BlockHessian
from ...core.mesh import Mesh
from ...materials.material import Material
from . import assembly, invariant, kinematics, polynomial, spectral


def _points(value, shape) -> np.ndarray:
    """A law's output (array or scalar) as a contiguous float array of the point shape."""
    return np.ascontiguousarray(np.broadcast_to(np.asarray(value, dtype=float), shape))


@dataclass(frozen=True)
class LawPoints:
    """Stages 1 and 2 at every quadrature point (M, Q): the kinematics a law's form needs
    and the law's energy W and derivatives there.

    ``kind`` "invariants": ``kinematics`` (I1bar, I2bar), ``derivatives`` (W1, W2, W11,
    W12, W22), MPa; "stretches": ``kinematics`` (stretches (M, Q, 3), directions
    (M, Q, 3, 3)), ``derivatives`` (dW/dlam, d2W/dlam2), MPa. ``energy``: W (MPa).
    """

    kind: str
    kinematics: tuple[np.ndarray, ...]
    derivatives: tuple[np.ndarray, ...]
    energy: np.ndarray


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

    def law_points(self, x: np.ndarray) -> LawPoints:
        """Stages 1 and 2: the kinematics of the law's form at every point and the law
        (plain NumPy) evaluated there at once; the energy and the Hessian both start here."""
        x = np.ascontiguousarray(x, dtype=float)
        law, c = self.material.definition, tuple(self.material.constants)
        if law.kind == "invariants":
            i1, i2 = kinematics.invariants(x, self.cells, self.dn)
            d = law.function(i1, i2, *c)
            derivatives = tuple(_points(v, i1.shape) for v in d[1:])
            return LawPoints(law.kind, (i1, i2), derivatives, _points(d.W, i1.shape))
        lam, vec = kinematics.principal(x, self.cells, self.dn)
        d = law.function(lam, *c)
        derivatives = (_points(d.dw, lam.shape), _points(d.d2w, lam.shape))
        return LawPoints(law.kind, (lam, vec), derivatives, _points(d.w, lam.shape).sum(axis=-1))

    def _fields(self, x: np.ndarray):
        """Stages 1-3 without the tangent: W (M, Q), P, J, G at every point."""
        x = np.ascontiguousarray(x, dtype=float)
        at = self.law_points(x)
        if at.kind == "invariants":
            pp, jq, gq = invariant.invariant_fields(x, self.cells, self.dn, *at.derivatives)
        else:
            (lam, vec), (dw, d2w) = at.kinematics, at.derivatives
            pp, jq, gq = spectral.spectral_fields(x, self.cells, self.dn, lam, vec, dw, d2w,
                                                  spectral.EIGEN_GAP)  # fmt: skip
        return at.energy, pp, jq, gq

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
        return assembly.dilatations(x, self.cells, self.dn, self.wq, self.volumes)

    def dilatation_curvature(self, x: np.ndarray, weights: np.ndarray) -> BlockHessian:
        """Blocks of sum_e weights_e V_e d2 theta_e / dx dx (weights in MPa, blocks N/mm)."""
        x = np.ascontiguousarray(x, dtype=float)
        weights = np.ascontiguousarray(weights, dtype=float)
        pa, pb, rows, cols = self._pairs
        blocks = assembly.dilatation_curvature(x, self.cells, self.dn, self.wq, weights, pa, pb)
        return BlockHessian(self.n_nodes, rows, cols, blocks.reshape(-1, 3, 3), half=True,
                            fixed_pattern=True)  # fmt: skip

    def value(self, x: np.ndarray) -> float:
        return self.value_and_gradient(x)[0]

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        if self._series is not None:
            energy, grad, theta, rates = polynomial.i1_energy_gradient(
                np.ascontiguousarray(x, dtype=float), self.cells, self.dn, self.wq,
                self.volumes, *self._element_moduli, self._series, self.n_nodes,
            )  # fmt: skip
            self._last["dilatations"] = (x, x.copy(), theta, rates)
            return float(energy), grad
        w, pp, jq, gq = self._fields(x)
        energy, grad, theta, rates = assembly.energy_gradient(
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
        args = (x, self.cells, self.dn, self.wq, self.volumes, *self._element_moduli)
        chunks = 4 * numba.get_num_threads()  # scratch arrays are made once per chunk
        if self._series is not None:  # a polynomial of I1bar alone: the law in the kernel
            blocks = polynomial.i1_hessian(*args, self._series, pa, pb, chunks)
        else:
            at = self.law_points(x)
            if at.kind == "invariants":
                w1, w2, w11, w12, w22 = at.derivatives
                blocks = invariant.invariant_hessian(*args, w1, w2, w11, w12, w22, pa, pb, chunks)
            else:
                (lam, vec), (dw, d2w) = at.kinematics, at.derivatives
                blocks = spectral.spectral_hessian(*args, lam, vec, dw, d2w, spectral.EIGEN_GAP,
                                                   pa, pb, chunks)  # fmt: skip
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
