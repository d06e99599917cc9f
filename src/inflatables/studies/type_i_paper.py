"""The study ``type-i-paper``: the paper's type I study (Figs. 4-6), its tables and report.

The study (Pashine et al., Figs. 4-6), for the type I particle H = R = 10 mm, t = 2 mm
with r/t = 0, 0.5, 1, 2:

- ``neo-hookean``: the paper's ABAQUS model as written, neo-Hookean C10 = 30 kPa on the
  uniform-wall geometry (``cavity_corner="offset"``), friction 0.15 (Fig. 4A, C, D);
- ``yeoh``: the package's default reading (Ecoflex 00-50 Yeoh from the literature,
  cavity corner rounded with the outer radius), for comparison;
- ``springs a=1``, ``a=0.33``, ``a=0``: the spring network with the paper's u_l on the
  uniform-wall geometry, N_r mesh realisations each (Figs. 5, 6; the paper's N_r = 6);
- ``scaling``: the neo-Hookean model at r/t = 2 with t = 1, 1.5, 2, 2.5, 3, 4 mm and the
  ratios R/t = H/t = 5 fixed, the mesh size scaled with t (Fig. 4B), closed to 10% of 2R
  (the closure scales with the particle; 2 mm at t = 2 mm). t = 2 mm is the r/t = 2 case
  of Fig. 4A; the others use every other pressure.

Pressures 0 to 1 psi (6.89 kPa) in 0.1 psi steps, 1 mm mesh (the scaling cases 1 mm x t
/ 2 mm); ``quick`` uses 0, 0.5, 1 psi, a 2 mm continuum mesh, t = 1, 2, 4 mm for the
scaling test and N_r = 2. Each spring trial is its own case (seed = trial index), so
trials run in parallel and are cached one by one.

It writes results.csv (per case and pressure), curves.csv (per model, r/t and t: mean and
s.d. over trials), the figures (PNG and SVG) and, with ``--experiments PATH`` (the root of
the authors' data repository, holding "Experimental data/"), the measurements in the
figures and agreement.csv (per model and r/t: RMS difference of k/k0, RMS relative error
of k, k0 ratio).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.contracts import ParticleModel
from ..geometry.particles import TypeI
from ..materials.files import PRESETS
from ..models.continuum import ContinuumModel
from ..models.network import SpringModel
from ..output.report import Section
from ..terms.springs import U_L_DEFAULT
from ..units import psi_to_kpa
from .paper import PAPER_GEOMETRY, R_OVER_T, SCALING_T, SPRING_A
from .registry import Study, StudyReport, StudyRun, register
from .result import CaseResult
from .runner import Case


@dataclass(frozen=True)
class PaperCase:
    """One case of the study with what it stands for in the figures (its tags)."""

    group: str  # "stiffness" (Figs. 4A, 5, 6) or "scaling" (Fig. 4B)
    variant: str  # "neo-hookean", "yeoh", "springs a=0", ...
    r_over_t: float
    thickness: float  # mm
    trial: int
    case: Case

    @classmethod
    def of(cls, case: Case) -> PaperCase:
        """The paper case a tagged case stands for."""
        tags = dict(case.tags)
        return cls(str(tags["group"]), str(tags["variant"]), float(tags["r_over_t"]),
                   float(tags["t_mm"]), int(tags["trial"]), case)  # fmt: skip


def _tagged(case: Case, group: str, variant: str, r_over_t: float, t: float,
            trial: int) -> PaperCase:  # fmt: skip
    tags = (("group", group), ("variant", variant), ("r_over_t", r_over_t), ("t_mm", t),
            ("trial", trial))  # fmt: skip
    from dataclasses import replace

    return PaperCase(group, variant, r_over_t, t, trial, replace(case, tags=tags))


def variants() -> dict[str, tuple[ParticleModel, dict]]:
    """variant name -> (model, TypeI geometry options)."""
    out: dict[str, tuple[ParticleModel, dict]] = {
        "neo-hookean": (ContinuumModel(material=PRESETS["paper-neo-hookean"]), PAPER_GEOMETRY),
        "yeoh": (ContinuumModel(), {}),
    }
    for a in SPRING_A:  # the paper's network as written: its literal u_l at the 1 mm mesh
        out[f"springs a={a:g}"] = (SpringModel(a=a, u_l=U_L_DEFAULT), PAPER_GEOMETRY)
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
                out.append(_tagged(case, "stiffness", name, rt, 2.0, trial))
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
            # a closure that scales with the particle (10% of 2R: 2 mm at t = 2 mm, the
            # experiments' travel), so that k ~ size can show; a fixed 2 mm would be 20%
            # of 2R at t = 1 mm and 5% at t = 4 mm
            protocol=(("max_strain", 0.1),),
            label=f"scaling t={t:g}mm",
        )
        out.append(_tagged(case, "scaling", "neo-hookean", 2.0, t, 0))
    return out


def curves(paper_cases: list[PaperCase], results: list[CaseResult]) -> dict[tuple, dict]:
    """Per (group, variant, r/t, t): the curve over pressures, mean and standard deviation
    over the trials that gave a result (ddof = 1 when there are several).

    Keys of each curve: pressure_kPa, k_N_per_mm, k_std_N_per_mm, k_over_k0,
    k_over_k0_std (of the per-trial k/k0), radius_mm, top1_strain, top1_strain_std,
    top1_strain_by_volume, trials, wall_time_s (sum over trials), and ``cases`` (the
    results). The scaling group's t = 2 mm curve is the stiffness group's r/t = 2 one.
    """
    groups: dict[tuple, list[CaseResult]] = {}
    for pc, r in zip(paper_cases, results, strict=True):
        if r.ok:
            groups.setdefault((pc.group, pc.variant, pc.r_over_t, pc.thickness), []).append(r)
    out = {}
    for key, rs in groups.items():
        n = min(len(r.pressures_kpa) for r in rs)  # trials share pressures
        tab = {
            c: np.array([r.column(c)[:n] for r in rs])
            for c in ("k_N_per_mm", "radius_mm", "top1_strain", "top1_strain_by_volume")
        }
        ratio = tab["k_N_per_mm"] / tab["k_N_per_mm"][:, :1]
        ddof = 1 if len(rs) > 1 else 0
        curve: dict[str, Any] = {"pressure_kPa": rs[0].pressures_kpa[:n]}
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
        curve["wall_time_s"] = float(sum(r.wall_time_s or 0.0 for r in rs))
        curve["cases"] = rs
        out[key] = curve
    two = out.get(("stiffness", "neo-hookean", 2.0, 2.0))
    if two is not None:
        out[("scaling", "neo-hookean", 2.0, 2.0)] = two
    return out


def agreement_table(curves_by_key: dict[tuple, dict], measured: dict) -> dict[str, list]:
    """Per model variant and r/t: RMS difference of k/k0 and RMS relative error of k
    against the measured curves (:func:`~inflatables.measured.authors.agreement`), and k0
    model / measured. A curve that stops short of the measured pressures (a limit point)
    gets NaN measures, not numbers over part of the range."""
    from ..measured.authors import agreement

    rows: dict[str, list] = {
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


def write(run: StudyRun) -> StudyReport:
    """results.csv, curves.csv, agreement.csv (with measurements) and Figs. 4-6."""
    from ..output.files import write_table
    from . import paper_figures as pf

    paper_cases = [PaperCase.of(c) for c in run.cases]
    measured, folder = run.measured, run.folder
    table = curves(paper_cases, run.results)
    write_table(folder / "results.csv", _results_rows(paper_cases, run.results))
    write_table(folder / "curves.csv", _curve_rows(table))
    agreement = agreement_table(table, measured) if measured else None
    if agreement:
        write_table(folder / "agreement.csv", agreement)
    figs = {
        "fig4a": pf.fig_stiffness(table, measured, folder / "fig4a_k_over_k0"),
        "fig4b": pf.fig_scaling(table, folder / "fig4b_scaling"),
        "fig4c": pf.fig_sections(table, "neo-hookean", folder / "fig4c_strain_sections"),
        "fig4c_yeoh": pf.fig_sections(table, "yeoh", folder / "fig4c_strain_sections_yeoh"),
        "fig4d": pf.fig_top_strain(table, folder / "fig4d_top1_strain"),
        "fig5": pf.fig_spring_strain(table, folder / "fig5_spring_top1_strain"),
        "fig6": pf.fig_springs(table, measured, folder / "fig6_springs_k_over_k0"),
        "k0": pf.fig_k0(table, measured, folder / "k0"),
    }
    printed = ""
    if agreement:
        lines = [f"{'model':14s} {'r/t':>4s} {'rms k/k0':>9s} {'rms rel k':>9s} {'k0/exp':>7s}"]
        for i, model in enumerate(agreement["model"]):
            lines.append(
                f"{model:14s} {agreement['r_over_t'][i]:4g} "
                f"{agreement['rms_k_over_k0'][i]:9.4f} {agreement['rms_rel_k'][i]:9.4f} "
                f"{agreement['k0_ratio'][i]:7.3f}"
            )
        printed = "\n".join(lines)
    return StudyReport(_sections(table, agreement, figs), printed)


def measurements(path: Path) -> dict:
    """The four measured type I curves (the authors' data repository at ``path``)."""
    from ..measured.authors import load_type_i

    return load_type_i(Path(path))


register(Study(
    "type-i-paper", "Type I particles: the paper's study reproduced",
    lambda quick, trials: [pc.case for pc in type_i_paper(quick, trials)],
    write=write, measurements=measurements, has_trials=True,
    description="the paper's type I study: neo-Hookean and Yeoh continuum, springs a = 1, "
    "0.33, 0 with N_r mesh realisations, scaling t = 1-4 mm (Figs. 4-6)",
))  # fmt: skip


def _sections(curves: dict, agreement: dict | None, figs: dict) -> list[Section]:
    def at_end(variant, rt):
        c = curves.get(("stiffness", variant, rt, 2.0))
        return f"{c['k_over_k0'][-1]:.3f}" if c is not None else "-"

    ends = "; ".join(
        f"{v}: " + ", ".join(f"r/t {rt:g} {at_end(v, rt)}" for rt in (0, 0.5, 1, 2))
        for v in ("neo-hookean", "yeoh", "springs a=0", "springs a=1")
    )
    sections = []
    if agreement:
        sections.append(Section(
            "Agreement with the type I experiments",
            "Per model and r/t, over the measured pressures (model interpolated linearly "
            "in p): RMS difference of k/k0, RMS relative error of k, and k0 model / measured.",
            tables=[("agreement.csv", agreement)],
        ))  # fmt: skip
    return sections + [
        Section("Fig. 4A: k/k0 vs p, continuum models", f"k/k0 at the highest pressure: {ends}.",
                figures=[(figs["fig4a"], "k/k0 vs p; colour r/t; open symbols model, solid "
                          "symbols and dashed lines the measurements.")]),
        Section("Fig. 4B: scaling at fixed ratios",
                figures=[(figs["fig4b"], "r/t = 2, R/t = H/t = 5 with t = 1 to 4 mm: k/k0 vs p "
                          "(left) and k0 / t (right), constant if k scales with size.")]),
        Section("Fig. 4C: lambda_1 - 1 on the central section",
                figures=[(figs["fig4c"], "neo-Hookean, at the highest pressure: inflated (top) "
                          "and compressed to the largest closure (bottom), mirrored from the "
                          "eighth model."),
                         (figs["fig4c_yeoh"], "the same for the default Yeoh reading.")]),
        Section("Fig. 4D: top-1% strain vs p",
                figures=[(figs["fig4d"], "mean of the largest 1% of element strains "
                          "<lambda_1> - 1 after inflation, neo-Hookean solid, Yeoh dashed.")]),
        Section("Fig. 5: spring-network strains",
                figures=[(figs["fig5"], "mean of the largest 1% of spring strains vs p for "
                          "a = 1, 0.33, 0, and vs a at 6.89 kPa (right); error bars s.d. over "
                          "N_r mesh realisations.")]),
        Section("Fig. 6: spring network vs experiments and the continuum",
                figures=[(figs["fig6"], "k/k0 vs p per r/t.")]),
        Section("k0", figures=[(figs["k0"], "stiffness at p = 0 vs r/t.")]),
    ]  # fmt: skip


def _results_rows(paper_cases, results):
    cols = (
        "pressure_kPa",
        "k_N_per_mm",
        "k_over_k0",
        "radius_mm",
        "height_mm",
        "top1_strain",
        "top1_strain_by_volume",
    )
    rows: dict[str, list] = {
        c: [] for c in ("case", "group", "model", "r_over_t", "t_mm", "trial", *cols)
    }
    for pc, r in zip(paper_cases, results, strict=True):
        if r.table is None or not r.ok:
            continue
        for i in range(len(r.table["pressure_kPa"])):
            for c, v in (
                ("case", r.label),
                ("group", pc.group),
                ("model", pc.variant),
                ("r_over_t", pc.r_over_t),
                ("t_mm", pc.thickness),
                ("trial", pc.trial),
            ):
                rows[c].append(v)
            for c in cols:
                rows[c].append(r.table[c][i])
    return rows


def _curve_rows(curves):
    cols = (
        "pressure_kPa",
        "k_N_per_mm",
        "k_std_N_per_mm",
        "k_over_k0",
        "k_over_k0_std",
        "radius_mm",
        "top1_strain",
        "top1_strain_std",
        "top1_strain_by_volume",
    )
    rows: dict[str, list] = {c: [] for c in ("group", "model", "r_over_t", "t_mm", "trials", *cols)}
    for (group, variant, rt, t), c in curves.items():
        for i in range(len(c["pressure_kPa"])):
            for col, v in (
                ("group", group),
                ("model", variant),
                ("r_over_t", rt),
                ("t_mm", t),
                ("trials", c["trials"]),
            ):
                rows[col].append(v)
            for col in cols:
                rows[col].append(float(np.asarray(c[col])[i]))
    return rows
