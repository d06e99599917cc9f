"""Backtracking line search shared by the Newton-type minimisers."""

from __future__ import annotations

import numpy as np

from ..core.contracts import EnergyTerm
from .mixed import CondensedDilatation
from .result import max_node_force

NOISE = 1e-10


def _evaluate(energy: EnergyTerm, x: np.ndarray, fixed) -> tuple[float, np.ndarray, float]:
    """Energy, gradient (held DOFs zeroed) and largest nodal force at a trial point."""
    e, g = energy.value_and_gradient(x)
    if fixed is not None:
        g = np.where(fixed, 0.0, g)
    return e, g, max_node_force(g)


def backtrack(
    energy: EnergyTerm, x, e, fmax, d, slope, fixed=None, armijo=1e-4, alpha=1.0, min_alpha=1e-8
):
    """Armijo backtracking along ``d`` from ``x`` (energy ``e``, largest force ``fmax``).

    ``slope`` is g . d < 0. Near convergence energy differences drop below round-off;
    a step whose energy change is within round-off is then accepted when it lowers the
    largest nodal force. The round-off band is 1e-10 |E|: the total energy sums
    thousands of terms, and changes of 4e-13 |E| were measured at machine-level forces.
    Returns ``(x, e, g, fmax, evaluations)`` or ``None`` if no step length down to
    ``min_alpha`` is acceptable.
    """
    evaluations = 0
    while alpha >= min_alpha:
        x_new = x + alpha * d
        e_new, g_new, f_new = _evaluate(energy, x_new, fixed)
        evaluations += 1
        noise = NOISE * max(abs(e), abs(e_new), 1e-300)
        if np.isfinite(e_new) and (
            e_new <= e + armijo * alpha * slope or (abs(e_new - e) <= noise and f_new < fmax)
        ):
            return x_new, e_new, g_new, f_new, evaluations
        alpha *= 0.5
    return None


def backtrack_merit(
    energy: EnergyTerm, cond: CondensedDilatation, x, e, fmax, d, fixed=None, alpha=1.0,
    min_alpha=1e-8,
):  # fmt: skip
    """Backtracking along a condensed three-field step ``d`` on the l1 merit function of
    :mod:`inflatables.solvers.mixed` (``cond`` holds theta_bar and theta(x) at ``x``).

    A step is accepted when it lowers the merit, or changes it within round-off and lowers
    the largest nodal force. Returns ``(x, e, g, fmax, evaluations, theta, rates,
    theta_bar)`` or None.
    """
    step = cond.linearised(d)
    nu = cond.weights(step)
    phi0 = cond.merit(e, cond.theta, cond.carried, nu)
    evaluations = 0
    while alpha >= min_alpha:
        x_new = x + alpha * d
        e_new, g_new, f_new = _evaluate(energy, x_new, fixed)
        evaluations += 1
        if np.isfinite(e_new):
            theta, rates = cond.field.dilatations(x_new)
            carried = cond.theta + alpha * step
            phi = cond.merit(e_new, theta, carried, nu)
            noise = NOISE * max(abs(phi0), abs(phi), 1e-300)
            if phi < phi0 or (abs(phi - phi0) <= noise and f_new < fmax):
                return x_new, e_new, g_new, f_new, evaluations, theta, rates, carried
        alpha *= 0.5
    return None


def step_cap(d: np.ndarray, max_step: float) -> float:
    """Initial step length (<= 1) so that no node moves more than ``max_step`` (mm)."""
    d = d.reshape(-1, 3)
    longest = float(np.sqrt(np.max(np.einsum("ij,ij->i", d, d))))
    return min(1.0, max_step / longest) if longest > 0 else 1.0
