"""The studies' registry: :class:`Study`, what a study's writer gets and returns, the
tables and figures most studies write, and :func:`register`.

A :class:`Study` says which cases it runs (:attr:`Study.cases`, with a quick variant),
how to read the measurements it is compared with (:attr:`Study.measurements`) and what
it writes from the results (:attr:`Study.write`: tables, figures and the report's
sections). ``inflatables study NAME`` runs any registered study through the cache
(:func:`~inflatables.studies.runner.run_study`) and writes what every study shares
(cases.csv, failed.csv, report.html, inputs.json).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..output.report import Section
from .result import CaseResult
from .runner import Case


@dataclass(frozen=True, eq=False)
class StudyRun:
    """What a study's writer receives: the cases, their results (in order; a failed case
    has a ``failed`` message instead of a table), whether each came from the cache, the
    measurements (or None), the options it ran with and the folder to write into."""

    folder: Path
    cases: list[Case]
    results: list[CaseResult]
    cached: list[bool]
    measured: Any
    quick: bool = False
    trials: int | None = None

    @property
    def ok(self) -> list[tuple[Case, CaseResult]]:
        return [(c, r) for c, r in zip(self.cases, self.results, strict=True) if r.ok]


@dataclass(frozen=True, eq=False)
class StudyReport:
    """What a study's writer returns: the report's sections and a text table for stdout."""

    sections: list[Section] = field(default_factory=list)
    printed: str = ""


# -- what most studies write ---------------------------------------------------------------


def add_radius_ratio(results: list[CaseResult]) -> list[CaseResult]:
    """``results`` (a result reads R(p)/R(0) as ``column("radius_ratio")`` since 0.7; this
    stored it in each table, and is kept for a release)."""
    return results


def result_rows(pairs: list[tuple[Case, CaseResult]]) -> tuple[dict, dict]:
    """``results.csv`` (one row per case and pressure) and ``summary.csv`` (per case: the
    sign of dk/dp at the first pressure above 0, k/k0 and R/R0 at the highest pressure
    held) of the cases with a result."""
    rows: dict[str, list] = {k: [] for k in ("case", "pressure_kPa", "k_N_per_mm", "k_over_k0",
                                             "radius_mm", "R_over_R0", "height_mm",
                                             "top1_strain_by_volume")}  # fmt: skip
    summary: dict[str, list] = {k: [] for k in ("case", "sign_dk_dp", "p_max_kPa", "k0_N_per_mm",
                                                "k_over_k0_at_p_max", "R_over_R0_at_p_max",
                                                "limit", "wall_time_s")}  # fmt: skip
    for _, r in pairs:
        t = r.table
        assert t is not None  # the cases with a result
        radius = np.asarray(t["radius_mm"])
        for i, p in enumerate(t["pressure_kPa"]):
            rows["case"].append(r.label)
            rows["pressure_kPa"].append(p)
            rows["k_N_per_mm"].append(t["k_N_per_mm"][i])
            rows["k_over_k0"].append(t["k_over_k0"][i])
            rows["radius_mm"].append(t["radius_mm"][i])
            rows["R_over_R0"].append(radius[i] / radius[0])
            rows["height_mm"].append(t["height_mm"][i])
            rows["top1_strain_by_volume"].append(t["top1_strain_by_volume"][i])
        ratio = t["k_over_k0"]
        summary["case"].append(r.label)
        summary["sign_dk_dp"].append("+" if len(ratio) > 1 and ratio[1] > 1 else "-")
        summary["p_max_kPa"].append(t["pressure_kPa"][-1])
        summary["k0_N_per_mm"].append(t["k_N_per_mm"][0])
        summary["k_over_k0_at_p_max"].append(ratio[-1])
        summary["R_over_R0_at_p_max"].append(radius[-1] / radius[0])
        summary["limit"].append("limit point" if r.limit else "")
        summary["wall_time_s"].append(r.wall_time_s)
    return rows, summary


def case_rows(cases: list[Case], results: list[CaseResult], cached: list[bool]) -> dict:
    """``cases.csv``: per case its label, tags, model, mesh, pressures, outcome, wall time,
    whether it came from the cache, and its key."""
    tag_names = list(dict.fromkeys(name for c in cases for name, _ in c.tags))
    rows: dict[str, list] = {k: [] for k in ("case", *tag_names, "model", "mesh_size_mm",
                                             "seed", "pressures", "p_max_kPa", "result",
                                             "wall_time_s", "source", "key", "limit")}  # fmt: skip
    for case, r, hit in zip(cases, results, cached, strict=True):
        rows["case"].append(r.label)
        for name in tag_names:
            rows[name].append(case.tag(name, ""))
        rows["model"].append(case.model.label())
        rows["mesh_size_mm"].append(r.inputs["mesh_size_mm"])
        rows["seed"].append(r.inputs["seed"])
        rows["pressures"].append(len(r.inputs["pressures_kPa"]))
        rows["p_max_kPa"].append(max(r.inputs["pressures_kPa"]))
        rows["result"].append("ok" if r.failed is None else "failed: " + r.failed[:200])
        rows["wall_time_s"].append(r.wall_time_s)
        rows["source"].append("cache" if hit else "computed")
        rows["key"].append(case.key())
        rows["limit"].append((r.limit or {}).get("message", "")[:200])
    return rows


def summary_text(summary: dict) -> str:
    """The summary table as text (per case: dk/dp, p_max, k/k0 and R/R0 there)."""
    lines = [f"{'case':14s} {'dk/dp':>6s} {'p_max kPa':>9s} {'k/k0':>7s} {'R/R0':>7s}"]
    for i, label in enumerate(summary["case"]):
        k, radius = summary["k_over_k0_at_p_max"][i], summary["R_over_R0_at_p_max"][i]
        lines.append(f"{label:14s} {summary['sign_dk_dp'][i]:>6s} "
                     f"{summary['p_max_kPa'][i]:9.3f} {k:7.3f} {radius:7.3f}")  # fmt: skip
    return "\n".join(lines)


def write_summary(run: StudyRun, figures: list | None = None) -> StudyReport:
    """``results.csv``, ``summary.csv``, ``k_over_k0.png`` and ``radius.png`` (one curve
    per case), and the report's summary and figures (``figures``: (PNG, caption) pairs to
    show instead of the two plots)."""
    from ..output.files import write_table
    from ..output.plots import plot_study

    pairs = run.ok
    rows, summary = result_rows(pairs)
    write_table(run.folder / "results.csv", rows)
    write_table(run.folder / "summary.csv", summary)
    results = [r for _, r in pairs]
    plot_study(results, run.folder / "k_over_k0.png", "k_over_k0", "k / k0")
    plot_study(results, run.folder / "radius.png", "radius_ratio", "R(p) / R")
    shown = figures or [(run.folder / "k_over_k0.png", "k/k0 vs p."),
                        (run.folder / "radius.png", "R(p)/R vs p.")]  # fmt: skip
    sections = [
        Section("Summary", "Per case: the sign of dk/dp at the first pressure above 0, and "
                "k/k0 and R/R0 at the highest pressure held (a particle that balloons earlier "
                "keeps the pressures it holds: 'limit').", tables=[("summary.csv", summary)]),
        Section("Figures", figures=shown),
    ]  # fmt: skip
    return StudyReport(sections, summary_text(summary))


def _no_measurements(path: Path) -> None:
    raise ValueError("--experiments: this study has no measurements to compare with")


@dataclass(frozen=True, eq=False)
class Study:
    """A registered study.

    name : the name ``inflatables study NAME`` takes.
    title : the report's title.
    cases : ``cases(quick, trials)`` -> the cases (``trials``: N_r mesh realisations
        where the study has them, else None).
    write : ``write(run)`` -> :class:`StudyReport`; writes the study's tables and figures
        into ``run.folder`` (default :func:`write_summary`).
    measurements : ``measurements(path)`` reads the data of ``--experiments PATH``.
    has_trials : whether the study takes ``--trials``.
    description : what it runs, in a few words (for ``--help``).
    """

    name: str
    title: str
    cases: Callable[[bool, int | None], list[Case]]
    write: Callable[[StudyRun], StudyReport] = write_summary
    measurements: Callable[[Path], object] = _no_measurements
    has_trials: bool = False
    description: str = ""


#: name -> Study; filled by the modules of this package.
STUDIES: dict[str, Study] = {}


def register(study: Study) -> Study:
    if study.name in STUDIES and STUDIES[study.name] is not study:
        raise ValueError(f"a study named {study.name!r} is already registered")
    STUDIES[study.name] = study
    return study
