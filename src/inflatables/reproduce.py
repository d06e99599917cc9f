"""The paper's type I study as a list of cases, and its results as tidy tables.

The study (Pashine et al., Figs. 4-6), for the type I particle H = R = 10 mm, t = 2 mm
with r/t = 0, 0.5, 1, 2:

- ``neo-hookean``: the paper's ABAQUS model as written, neo-Hookean C10 = 30 kPa on the
  uniform-wall geometry (``cavity_corner="offset"``), friction 0.15 (Fig. 4A, C, D);
- ``yeoh``: the package's default reading (Ecoflex 00-50 Yeoh from the literature,
  cavity corner rounded with the outer radius), for comparison;
- ``springs a=1``, ``a=0.33``, ``a=0``: the spring network with the paper's u_l on the
  uniform-wall geometry, N_r mesh realisations each (Figs. 5, 6; the paper's N_r = 6);
- ``scaling``: the neo-Hookean model at r/t = 2 with t = 1, 1.5, 2, 2.5, 3, 4 mm and the
  ratios R/t = H/t = 5 fixed, the mesh size scaled with t (Fig. 4B). t = 2 mm is the
  r/t = 2 case of Fig. 4A; the others use every other pressure.

Pressures 0 to 1 psi (6.89 kPa) in 0.1 psi steps, 1 mm mesh (the scaling cases 1 mm x t
/ 2 mm); ``quick`` uses 0, 0.5, 1 psi, a 2 mm continuum mesh, t = 1, 2, 4 mm for the
scaling test and N_r = 2. Each spring trial is its own case (seed = trial index), so
trials run in parallel and are cached one by one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import TypeI
from .models.continuum import ContinuumModel
from .models.hyperelastic import PRESETS
from .models.network import SpringModel
from .study import Case
from .units import psi_to_kpa

R_OVER_T = (0.0, 0.5, 1.0, 2.0)
SPRING_A = (1.0, 0.33, 0.0)
SCALING_T = (1.0, 1.5, 2.0, 2.5, 3.0, 4.0)
#: The pressure of the paper's cross-sections and top-1% strain vs a (1 psi).
SECTION_KPA = float(psi_to_kpa(1.0))
#: The paper's geometry as written: walls of uniform thickness t.
PAPER_GEOMETRY = {"cavity_corner": "offset"}


@dataclass(frozen=True)
class PaperCase:
    """One case of the study with what it stands for in the figures."""

    group: str  # "stiffness" (Figs. 4A, 5, 6) or "scaling" (Fig. 4B)
    variant: str  # "neo-hookean", "yeoh", "springs a=0", ...
    r_over_t: float
    thickness: float  # mm
    trial: int
    case: Case


def variants() -> dict[str, tuple]:
    """variant name -> (model, TypeI geometry options)."""
    out = {
        "neo-hookean": (ContinuumModel(material=PRESETS["paper-neo-hookean"]), PAPER_GEOMETRY),
        "yeoh": (ContinuumModel(), {}),
    }
    for a in SPRING_A:
        out[f"springs a={a:g}"] = (SpringModel(a=a), PAPER_GEOMETRY)
    return out


def type_i_paper(quick: bool = False, trials: int | None = None) -> list[PaperCase]:
    """The cases of the paper's type I study (see the module docstring)."""
    psi = np.array([0.0, 0.5, 1.0]) if quick else np.linspace(0.0, 1.0, 11)
    pressures = tuple(float(p) for p in psi_to_kpa(psi))
    every_other = pressures if quick else pressures[::2]
    continuum_mesh, spring_mesh = (2.0 if quick else 1.0), 1.0
    n_r = trials if trials is not None else (2 if quick else 6)
    if not (isinstance(n_r, int) and n_r >= 1):
        raise ValueError(f"trials = {n_r!r}: must be an integer >= 1")
    out = []
    for name, (model, geometry) in variants().items():
        springs = name.startswith("springs")
        for rt in R_OVER_T:
            particle = TypeI.from_ratios(r_over_t=rt, thickness=2.0, **geometry)
            for trial in range(n_r if springs else 1):
                case = Case(
                    particle,
                    model,
                    pressures,
                    mesh_size=spring_mesh if springs else continuum_mesh,
                    seed=trial,
                    label=f"{name} r/t={rt:g}" + (f" #{trial}" if springs else ""),
                )
                out.append(PaperCase("stiffness", name, rt, 2.0, trial, case))
    model, geometry = variants()["neo-hookean"]
    for t in (1.0, 2.0, 4.0) if quick else SCALING_T:
        if t == 2.0:
            continue  # the r/t = 2 case of Fig. 4A
        particle = TypeI.from_ratios(r_over_t=2.0, thickness=t, **geometry)
        case = Case(
            particle,
            model,
            every_other,
            mesh_size=continuum_mesh * t / 2.0,
            label=f"scaling t={t:g}mm",
        )
        out.append(PaperCase("scaling", "neo-hookean", 2.0, t, 0, case))
    return out


def curves(paper_cases: list[PaperCase], results: list[dict]) -> dict[tuple, dict]:
    """Per (group, variant, r/t, t): the curve over pressures, mean and standard deviation
    over the trials that gave a result (ddof = 1 when there are several).

    Keys of each curve: pressure_kPa, k_N_per_mm, k_std_N_per_mm, k_over_k0,
    k_over_k0_std (of the per-trial k/k0), radius_mm, top1_strain, top1_strain_std,
    top1_strain_by_volume, trials, wall_time_s (sum over trials), and ``cases`` (the
    results). The scaling group's t = 2 mm curve is the stiffness group's r/t = 2 one.
    """
    groups: dict[tuple, list[dict]] = {}
    for pc, r in zip(paper_cases, results, strict=True):
        if "failed" not in r:
            groups.setdefault((pc.group, pc.variant, pc.r_over_t, pc.thickness), []).append(r)
    out = {}
    for key, rs in groups.items():
        n = min(len(r["table"]["pressure_kPa"]) for r in rs)  # trials share pressures
        tab = {
            c: np.array([r["table"][c][:n] for r in rs])
            for c in ("k_N_per_mm", "radius_mm", "top1_strain", "top1_strain_by_volume")
        }
        ratio = tab["k_N_per_mm"] / tab["k_N_per_mm"][:, :1]
        ddof = 1 if len(rs) > 1 else 0
        curve = {"pressure_kPa": np.asarray(rs[0]["table"]["pressure_kPa"][:n])}
        for name, values in (
            ("k_N_per_mm", tab["k_N_per_mm"]),
            ("k_over_k0", ratio),
            ("top1_strain", tab["top1_strain"]),
        ):
            curve[name] = values.mean(axis=0)
            std_name = "k_std_N_per_mm" if name == "k_N_per_mm" else f"{name}_std"
            curve[std_name] = values.std(axis=0, ddof=ddof)
        curve["radius_mm"] = tab["radius_mm"].mean(axis=0)
        curve["top1_strain_by_volume"] = tab["top1_strain_by_volume"].mean(axis=0)
        curve["trials"] = len(rs)
        curve["wall_time_s"] = float(sum(r["wall_time_s"] for r in rs))
        curve["cases"] = rs
        out[key] = curve
    two = out.get(("stiffness", "neo-hookean", 2.0, 2.0))
    if two is not None:
        out[("scaling", "neo-hookean", 2.0, 2.0)] = two
    return out


def agreement_table(curves_by_key: dict[tuple, dict], measured: dict) -> dict[str, list]:
    """Per model variant and r/t: RMS difference of k/k0 and RMS relative error of k
    against the measured curves (:func:`~inflatables.experiments.agreement`), and k0
    model / measured. A curve that stops short of the measured pressures (a limit point)
    gets NaN measures, not numbers over part of the range."""
    from .experiments import agreement

    rows = {
        c: []
        for c in (
            "model",
            "r_over_t",
            "rms_k_over_k0",
            "rms_rel_k",
            "k0_N_per_mm",
            "k0_measured_N_per_mm",
            "k0_ratio",
            "trials",
        )
    }
    for (group, variant, rt, _), curve in curves_by_key.items():
        if group != "stiffness" or rt not in measured:
            continue
        m = measured[rt]
        try:
            a = agreement(curve["pressure_kPa"], curve["k_N_per_mm"], m)
        except ValueError:  # the model curve stops short of the measured pressures
            nan = float("nan")
            a = {"rms_k_over_k0": nan, "rms_rel_k": nan, "k0_ratio": curve["k_N_per_mm"][0] / m.k0}
        for col, value in (
            ("model", variant),
            ("r_over_t", rt),
            ("rms_k_over_k0", a["rms_k_over_k0"]),
            ("rms_rel_k", a["rms_rel_k"]),
            ("k0_N_per_mm", curve["k_N_per_mm"][0]),
            ("k0_measured_N_per_mm", m.k0),
            ("k0_ratio", a["k0_ratio"]),
            ("trials", curve["trials"]),
        ):
            rows[col].append(value)
    return rows
