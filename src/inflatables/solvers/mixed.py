"""The element dilatations as condensed Newton unknowns (the three-field u, theta, p update).

A mean-dilatation solid stores sum_e V_e U(theta_e(x)), U = K/2 (theta - 1)^2, on the
element dilatation theta_e(x) = (1/V_e) int_e J dV. A Newton iteration on x alone takes
U'(theta_e(x)) as the element pressure of its tangent; after a large step theta_e(x) is
off by the step's second-order terms and K amplifies that error into a pressure far from
the physical one, so the next tangent is often indefinite and the energy rejects full
steps (K = 1000 mu: 20 iterations and 13 failed factorisations for an inflation step that
needs 5).

The Hu-Washizu (three-field) form carries the dilatation theta_bar_e and the pressure
p_e as unknowns: min over (x, theta_bar) of sum_e int_e W + V_e U(theta_bar_e) subject
to theta_e(x) = theta_bar_e, with p_e the multiplier. Both are element-local, so they
are condensed out of the Newton system exactly; with U quadratic the condensed system
is the x-only one with two differences:

- the geometric term of the tangent uses p_bar_e = U'(theta_bar_e) instead of
  U'(theta_e(x)), i.e. H = H(x) + sum_e (p_bar_e - U'(theta_e(x))) V_e d2 theta_e;
- after a step d of length alpha, theta_bar_e = theta_e + alpha (d theta_e/dx) . d (the
  linearised dilatation), not theta_e(x + alpha d).

The right-hand side is the same gradient (with U quadratic the condensed residual equals
the x-only one), so a converged state, where theta_bar = theta(x), is the same
equilibrium. Steps are globalised with the l1 merit function of this equality-
constrained problem (a standard SQP merit, Nocedal & Wright Sec. 15.4):

    phi = E(x) - sum_e V_e U(theta_e(x)) + sum_e V_e U(theta_bar_e)
          + sum_e nu_e V_e |theta_e(x) - theta_bar_e|,   nu_e = 2 |p_e| of the step,

which full Newton steps decrease where the energy of x alone does not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.contracts import MeanDilatation
from ..core.hessian import BlockHessian


@dataclass
class CondensedDilatation:
    """The carried dilatations theta_bar (M,) of a Newton run and theta(x), d theta/dx at
    its current iterate x."""

    field: MeanDilatation
    theta: np.ndarray  # theta_e(x), M
    rates: np.ndarray  # d theta_e / d x_a, (M, n, 3), 1/mm
    carried: np.ndarray  # theta_bar_e, M

    @classmethod
    def at(
        cls, field: MeanDilatation, x: np.ndarray, carried: np.ndarray | None = None
    ) -> CondensedDilatation:
        """Start at ``x`` with theta_bar = ``carried`` (None: theta(x), consistent)."""
        theta, rates = field.dilatations(x)
        start = theta.copy() if carried is None else np.array(carried, dtype=float)
        return cls(field, theta, rates, start)

    def correction(self, x: np.ndarray) -> BlockHessian | None:
        """sum_e (p_bar_e - U'(theta_e(x))) V_e d2 theta_e: what turns the x-only Hessian
        into the condensed one (None while theta_bar = theta(x))."""
        weights = self.field.bulk_modulus * (self.carried - self.theta)
        if not np.any(weights):
            return None
        return self.field.dilatation_curvature(x, weights)

    def linearised(self, d: np.ndarray) -> np.ndarray:
        """(d theta_e / dx) . d (M,) for a step d (N, 3)."""
        return np.einsum("eai,eai->e", self.rates, d[self.field.cells])

    def _volumetric(self, theta: np.ndarray) -> float:
        k = self.field.bulk_modulus
        return float(np.sum(self.field.volumes * 0.5 * k * (theta - 1.0) ** 2))

    def merit(self, energy: float, theta: np.ndarray, carried: np.ndarray, nu: np.ndarray) -> float:
        """phi (N*mm) of an iterate with energy E(x), theta(x) and theta_bar (module doc)."""
        gap = np.sum(nu * self.field.volumes * np.abs(theta - carried))
        return energy - self._volumetric(theta) + self._volumetric(carried) + float(gap)

    def weights(self, step: np.ndarray) -> np.ndarray:
        """nu_e (MPa): twice the element pressure a full step implies (plus a floor of
        1e-9 K, so that an element at zero pressure still counts its gap)."""
        k = self.field.bulk_modulus
        return 2.0 * np.abs(k * (self.theta + step - 1.0)) + 1e-9 * k


def linearised_dilatation(field: MeanDilatation, x: np.ndarray, x_new: np.ndarray) -> np.ndarray:
    """theta(x) + (d theta / dx)(x) . (x_new - x) (M,): the dilatations to carry into a
    Newton run that starts from a predictor ``x_new`` of the equilibrium ``x``.

    theta(x_new) itself is off by the predictor's second-order terms, which K turns into
    element pressures far from the physical ones (an indefinite first tangent); the
    linearised value is what a three-field update would carry."""
    theta, rates = field.dilatations(x)
    return theta + np.einsum("eai,eai->e", rates, (x_new - x)[field.cells])
