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

from ..experiment.curve import run_curve
from ..materials.files import Uncertainty
from ..studies.result import CaseResult


@dataclass(frozen=True, eq=False)
class Band:
    """k (N/mm), R (mm), k/k0 and R/R0 at each pressure (kPa) with their band from the
    material.

    kind : ``"standard error"`` (low = value - std, high = value + std) or ``"range"``.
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
    k_over_k0_low: np.ndarray
    k_over_k0_high: np.ndarray
    radius_ratio_low: np.ndarray
    radius_ratio_high: np.ndarray

    def table(self) -> dict[str, np.ndarray]:
        return {
            "pressure_kPa": self.pressure_kpa,
            "k_N_per_mm": self.k,
            "k_low_N_per_mm": self.k_low,
            "k_high_N_per_mm": self.k_high,
            "radius_mm": self.radius,
            "radius_low_mm": self.radius_low,
            "radius_high_mm": self.radius_high,
            "k_over_k0_low": self.k_over_k0_low,
            "k_over_k0_high": self.k_over_k0_high,
            "R_over_R0_low": self.radius_ratio_low,
            "R_over_R0_high": self.radius_ratio_high,
        }


@dataclass(frozen=True, eq=False)
class Plan:
    """The runs a material's uncertainty needs: each run's constants, what it moved
    (constant ``index`` by ``step``, or to the band's end) and the covariance (first
    order) or None (a range)."""

    kind: str
    constants: tuple[tuple[float, ...], ...]
    index: tuple[int, ...]
    step: tuple[float, ...]
    covariance: np.ndarray | None
    note: str


def plan(material, uncertainty: Uncertainty) -> Plan:
    """The runs of ``material``'s ``uncertainty`` (see the module docstring); ValueError
    where it gives nothing to propagate."""
    names = material.definition.constant_names(len(material.constants))
    theta = np.asarray(material.constants, dtype=float)
    runs, index, step = [], [], []
    cov = uncertainty.covariance()
    if cov is not None and np.any(np.diag(cov) > 0):
        for j in range(len(theta)):
            if cov[j, j] > 0:
                h = 1e-3 * max(abs(theta[j]), np.sqrt(cov[j, j]))
                shifted = theta.copy()
                shifted[j] += h
                runs.append(tuple(map(float, shifted)))
                index.append(j)
                step.append(h)
        return Plan("standard error", tuple(runs), tuple(index), tuple(step), cov,
                    "+-1 standard deviation, first-order propagation of the constants' "
                    "covariance")  # fmt: skip
    if uncertainty.band:
        for name, (lo, hi) in uncertainty.band.items():
            j = names.index(name)
            for end in (lo, hi):
                if end == theta[j]:
                    continue
                shifted = theta.copy()
                shifted[j] = end
                runs.append(tuple(map(float, shifted)))
                index.append(j)
                step.append(float(end - theta[j]))
        return Plan("range", tuple(runs), tuple(index), tuple(step), None,
                    "envelope of the runs at each end of each constant's band (a range "
                    "between published values, not a confidence interval)")  # fmt: skip
    raise ValueError(
        "uncertainty: the material gives neither standard errors nor a band; nothing to propagate"
    )


def band_from_runs(
    runs_plan: Plan,
    pressure_kpa: np.ndarray,
    k0: np.ndarray,
    r0: np.ndarray,
    runs: list[tuple[np.ndarray, np.ndarray]],
) -> Band:
    """The band from the nominal k0 (N/mm), R0 (mm) and the plan's runs (k, R), each at
    the same pressures (a run that held fewer pressures shortens the band to them)."""
    n = min([k0.size, *(k.size for k, _ in runs)])
    p = np.asarray(pressure_kpa, dtype=float)[:n]
    nominal = {"k": k0[:n], "r": r0[:n]}
    nominal["kr"], nominal["rr"] = nominal["k"] / nominal["k"][0], nominal["r"] / nominal["r"][0]

    def quantities(k, r):
        k, r = np.asarray(k, dtype=float)[:n], np.asarray(r, dtype=float)[:n]
        return {"k": k, "r": r, "kr": k / k[0], "rr": r / r[0]}

    shifted = [quantities(k, r) for k, r in runs]
    lo: dict[str, np.ndarray] = {}
    hi: dict[str, np.ndarray] = {}
    for q, mid in nominal.items():
        if runs_plan.covariance is not None:
            m = len(runs_plan.covariance)
            jac = np.zeros((n, m))
            for s, j, h in zip(shifted, runs_plan.index, runs_plan.step, strict=True):
                jac[:, j] = (s[q] - mid) / h
            std = np.sqrt(np.maximum(np.einsum("pi,ij,pj->p", jac, runs_plan.covariance, jac), 0))
            lo[q], hi[q] = mid - std, mid + std
        else:
            stack = np.array([mid, *(s[q] for s in shifted)])
            lo[q], hi[q] = stack.min(axis=0), stack.max(axis=0)
    return Band(runs_plan.kind, p, nominal["k"], lo["k"], hi["k"], nominal["r"], lo["r"], hi["r"],
                len(runs), runs_plan.note, lo["kr"], hi["kr"], lo["rr"], hi["rr"])  # fmt: skip


def material_band(result, uncertainty: Uncertainty, jobs: int | None = None) -> Band:
    """The band of ``result`` (a :class:`~inflatables.experiment.simulate.SimulationResult` of a
    continuum model) from ``uncertainty`` (see the module docstring)."""
    model = result.model
    material = model.material
    if material is None:
        raise ValueError("uncertainty: only a continuum model's material carries one")
    curve0 = result.curves[0]
    k0 = np.asarray(curve0.stiffness, dtype=float)
    r0 = np.array([rec.radius for rec in curve0.records])
    runs_plan = plan(material, uncertainty)
    runs = []
    for constants in runs_plan.constants:
        m = replace(model, material=replace(material, constants=constants))
        c = run_curve(result.particle, m, result.meshes[0], result.protocol, result.solver,
                      jobs=jobs)  # fmt: skip
        runs.append((np.asarray(c.stiffness, dtype=float),
                     np.array([rec.radius for rec in c.records])))  # fmt: skip
    return band_from_runs(runs_plan, result.pressures_kpa, k0, r0, runs)


# -- a study's cases with the material's band ----------------------------------------------


def with_material(case, material):
    """``case`` (a :class:`~inflatables.studies.runner.Case`) with ``material`` in its continuum
    model; a case of another model (the spring network) is returned as it is."""
    model = case.model
    if model.material is None:
        return case
    return replace(case, model=replace(model, material=material))


def band_cases(case, runs_plan: Plan) -> list:
    """The cases of ``runs_plan`` for one continuum ``case``: the same particle, mesh,
    protocol and solver with each run's constants (cached as any case; labelled
    ``LABEL [band i/n: NAME = VALUE]``). Empty for a case without a material."""
    model = case.model
    material = model.material
    if material is None:
        return []
    names = material.definition.constant_names(len(material.constants))
    units = material.definition.constant_units(len(material.constants))
    out = []
    for i, (constants, j) in enumerate(zip(runs_plan.constants, runs_plan.index, strict=True)):
        value = constants[j] * 1e3 if units[j] == "MPa" else constants[j]
        unit = " kPa" if units[j] == "MPa" else ""
        n = len(runs_plan.constants)
        label = f"{case.label} [band {i + 1}/{n}: {names[j]} = {value:.5g}{unit}]"
        moved = replace(model, material=replace(material, constants=constants))
        out.append(replace(case, model=moved, label=label))
    return out


def band_of_results(runs_plan: Plan, nominal: CaseResult, runs: list[CaseResult]) -> Band:
    """The band of a study case from its result and its band cases' results."""
    return band_from_runs(runs_plan, nominal.pressures_kpa, nominal.stiffness, nominal.radius,
                          [(r.stiffness, r.radius) for r in runs])  # fmt: skip
