"""The material's uncertainty carried into k(p) and R(p).

A material file says how uncertain its constants are (:class:`~inflatables.
material_files.Uncertainty`) in one of two ways, and each is propagated as what it is:

- **standard errors and correlations** (a fit: ``material fit``, ``calibrate``): first
  order. One forward run per constant with a non-zero error, at theta_j + h_j (h_j =
  1e-3 |theta_j|), gives the sensitivities J = d(k, R)/d theta by forward differences;
  then var k(p) = diag(J cov J^T) and the band is k +- 1 standard deviation;
- **a band** [low, high] per constant (a preset: the range between published values):
  no statistics are implied, so none are made up. The curve is run at each end of each
  band (the other constants at their values) and the band is the envelope of those runs
  and the nominal one: a range, not a confidence interval.

Both run on the result's first mesh with its protocol and solver, so the band is the
material's alone (mesh realisations give their own scatter, ``trials``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .material_files import Uncertainty
from .protocol import run_curve


@dataclass(frozen=True, eq=False)
class Band:
    """k (N/mm) and R (mm) at each pressure (kPa) with their band from the material.

    kind : ``"standard error"`` (k_low = k - std, k_high = k + std) or ``"range"``.
    """

    kind: str
    pressure_kpa: np.ndarray
    k: np.ndarray
    k_low: np.ndarray
    k_high: np.ndarray
    radius: np.ndarray
    radius_low: np.ndarray
    radius_high: np.ndarray
    runs: int
    note: str

    def table(self) -> dict[str, np.ndarray]:
        return {
            "pressure_kPa": self.pressure_kpa,
            "k_N_per_mm": self.k,
            "k_low_N_per_mm": self.k_low,
            "k_high_N_per_mm": self.k_high,
            "radius_mm": self.radius,
            "radius_low_mm": self.radius_low,
            "radius_high_mm": self.radius_high,
        }


def material_band(result, uncertainty: Uncertainty, jobs: int | None = None) -> Band:
    """The band of ``result`` (a :class:`~inflatables.simulation.SimulationResult` of a
    continuum model) from ``uncertainty`` (see the module docstring)."""
    model = result.model
    material = getattr(model, "material", None)
    if material is None:
        raise ValueError("uncertainty: only a continuum model's material carries one")
    curve0 = result.curves[0]
    k0 = np.asarray(curve0.stiffness, dtype=float)
    r0 = np.array([rec.radius for rec in curve0.records])
    names = material.definition.constant_names(len(material.constants))
    theta = np.asarray(material.constants, dtype=float)

    def run(constants: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = replace(model, material=replace(material, constants=tuple(map(float, constants))))
        c = run_curve(result.particle, m, result.meshes[0], result.protocol, result.solver,
                      jobs=jobs)  # fmt: skip
        return np.asarray(c.stiffness, dtype=float), np.array([rec.radius for rec in c.records])

    cov = uncertainty.covariance()
    if cov is not None and np.any(np.diag(cov) > 0):
        active = [j for j in range(len(theta)) if cov[j, j] > 0]
        jk, jr = np.zeros((k0.size, len(theta))), np.zeros((r0.size, len(theta)))
        for j in active:
            h = 1e-3 * max(abs(theta[j]), np.sqrt(cov[j, j]))
            shifted = theta.copy()
            shifted[j] += h
            k, r = run(shifted)
            jk[:, j], jr[:, j] = (k - k0) / h, (r - r0) / h
        k_std = np.sqrt(np.maximum(np.einsum("pi,ij,pj->p", jk, cov, jk), 0.0))
        r_std = np.sqrt(np.maximum(np.einsum("pi,ij,pj->p", jr, cov, jr), 0.0))
        return Band("standard error", result.pressures_kpa, k0, k0 - k_std, k0 + k_std, r0,
                    r0 - r_std, r0 + r_std, len(active),
                    "+-1 standard deviation, first-order propagation of the constants' "
                    "covariance")  # fmt: skip
    if uncertainty.band:
        ks, rs = [k0], [r0]
        for name, (lo, hi) in uncertainty.band.items():
            j = names.index(name)
            for end in (lo, hi):
                if end == theta[j]:
                    continue
                shifted = theta.copy()
                shifted[j] = end
                k, r = run(shifted)
                ks.append(k)
                rs.append(r)
        K, R = np.array(ks), np.array(rs)
        return Band("range", result.pressures_kpa, k0, K.min(0), K.max(0), r0, R.min(0),
                    R.max(0), len(ks) - 1,
                    "envelope of the runs at each end of each constant's band (a range "
                    "between published values, not a confidence interval)")  # fmt: skip
    raise ValueError(
        "uncertainty: the material gives neither standard errors nor a band; nothing to propagate"
    )
