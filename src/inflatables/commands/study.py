"""Run a named study (a list of simulation cases), cached, in parallel, and report it.

Each case's result is cached under a key of all its inputs and the results schema
(default cache: DIR.cache beside the output folder), so an interrupted study resumes and
a finished one re-renders at once. Every study writes DIR/cases.csv (inputs, wall time,
computed or cached), DIR/failed.csv (cases that gave no result, with the reason: they are
never tabulated), DIR/report.html (self-contained: tables and figures) and
DIR/inputs.json, plus its own tables and figures. With --experiments PATH (the root of
the authors' data repository) the measurements are drawn and compared. The exit code is
3 if any case failed.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from ..measured.authors import DataError
from ..output.files import write_table
from ..output.folder import OutputError, OutputWriteError, check_cache_folder, reserve, write_marker
from ..studies.registry import STUDIES, Study, StudyRun
from ..studies.result import CaseResult
from ..version import __version__
from . import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK

USAGE = "%(prog)s NAME [options] --out DIR  (see --help)"
HELP = "run a named study of many cases (cached, parallel): " + ", ".join(STUDIES)


def add_run_args(p: argparse.ArgumentParser) -> None:
    """The options of every study: --quick, --experiments, --trials, --jobs, --cache,
    --retry-failed, --out, --quiet."""
    p.add_argument("--quick", action="store_true", help="the study's reduced variant")
    p.add_argument(
        "--experiments",
        metavar="PATH",
        default=None,
        help="root of the authors' data repository (holds 'Experimental data/')",
    )
    p.add_argument("--trials", type=int, default=None,
                   help="N_r mesh realisations, for studies that have them")  # fmt: skip
    p.add_argument("--jobs", type=jobs_arg, default="auto",
                   help="cases run in parallel, each on one core (default auto: one per core "
                        "when the study has more cases than one; 1: one at a time, each "
                        "using the cores for its compression sweeps)")  # fmt: skip
    p.add_argument("--cache", default=None, help="cache folder (default: OUT.cache)")
    p.add_argument(
        "--retry-failed",
        action="store_true",
        help="recompute the cases cached as failures (the results stay cached)",
    )
    p.add_argument("--material", default=None, metavar="PRESET|FILE",
                   help="run the study's continuum cases with this material (a preset or a "
                   "material file: material fit, calibrate); the spring networks keep "
                   "theirs")  # fmt: skip
    p.add_argument("--uncertainty", action="store_true",
                   help="with --material: also run its uncertainty into every continuum "
                   "case's k(p) and R(p) (first order through a fitted file's covariance, "
                   "or the envelope of a preset's band; the extra cases are cached as "
                   "any): uncertainty.csv and k_band.png")  # fmt: skip
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar or table")


def add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "name",
        choices=sorted(STUDIES),
        help="the study: "
        + "; ".join(
            f"{name}: {s.description}" for name, s in sorted(STUDIES.items()) if s.description
        ),
    )
    add_run_args(p)


def command_line(name: str, args: argparse.Namespace) -> str:
    """The command that reproduces this run."""
    words = [f"inflatables study {name}", "--quick" if args.quick else "",
             f"--experiments {args.experiments}" if args.experiments else "",
             f"--jobs {args.jobs}", f"--trials {args.trials}" if args.trials else "",
             f"--material {args.material}" if getattr(args, "material", None) else "",
             "--uncertainty" if getattr(args, "uncertainty", False) else ""]  # fmt: skip
    return " ".join(w for w in words if w)


def run_named(study: Study, args: argparse.Namespace, prog: str) -> int:
    """Run ``study`` with the options of :func:`add_run_args`; the exit code."""
    from ..studies.runner import in_cache, run_study

    start = time.perf_counter()
    try:
        if args.trials is not None and (args.trials < 1 or not study.has_trials):
            raise ValueError(
                f"--trials {args.trials}: "
                + ("must be >= 1" if study.has_trials else f"the study {study.name} has no trials")
            )
        measured = study.measurements(Path(args.experiments)) if args.experiments else None
        cases = study.cases(args.quick, args.trials)
        cases, bands = _with_material(cases, args)
        out = Path(args.out)
        cache = check_cache_folder(args.cache or out.with_name(out.name + ".cache"))
        reservation = reserve(out, "study")
    except (ValueError, OutputError, DataError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    every = cases + [c for _, extra in bands.values() for c in extra]
    with reservation:
        cached = in_cache(every, cache, args.retry_failed)
        todo = [c for c, hit in zip(every, cached, strict=True) if not hit]
        jobs = resolve_jobs(args.jobs, todo)
        if not args.quiet:
            _print_estimate(todo, len(every), jobs)
        try:
            results = run_study(every, cache, jobs=jobs, progress=not args.quiet,
                                retry_failed=args.retry_failed)  # fmt: skip
        except Exception as exc:  # an unexpected error: report it, keep the finished cases
            print(f"{prog}: error: {exc}; finished cases are cached in {cache}",
                  file=sys.stderr)  # fmt: skip
            return EXIT_FAILED
        failed = [r for r in results if r.failed is not None]
        found = _bands(cases, results, bands)
        report = None

        def write(tmp: Path) -> None:
            nonlocal report
            n = len(cases)
            run = StudyRun(tmp, cases, results[:n], cached[:n], measured, args.quick,
                           args.trials)  # fmt: skip
            report = study.write(run)
            everything = StudyRun(tmp, every, results, cached, measured, args.quick, args.trials)
            _write_common(tmp, study, args, everything, report, cache, start, found)

        try:
            reservation.publish(write)
        except OutputWriteError as exc:
            print(f"{prog}: error: {exc}; the cases are cached in {cache}", file=sys.stderr)
            return EXIT_FAILED
    assert report is not None
    if not args.quiet:
        if report.printed:
            print(report.printed)
        if found:
            print(_band_text(found))
        print(
            f"wrote {out}/report.html ({len(every)} cases: {sum(cached)} from the cache, "
            f"{len(every) - sum(cached)} computed) in {time.perf_counter() - start:.1f} s"
        )
    if failed:
        print(f"{prog}: {len(failed)} of {len(every)} cases gave no result (listed in "
              "failed.csv and the report):", file=sys.stderr)  # fmt: skip
        for r in failed:
            print(f"  {r.label}: {(r.failed or '')[:300]}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def jobs_arg(text: str) -> int | str:
    """``--jobs``: ``auto`` or an integer >= 1."""
    if text == "auto":
        return text
    try:
        jobs = int(text)
    except ValueError:
        jobs = 0
    if jobs < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: must be auto or an integer >= 1")
    return jobs


def resolve_jobs(jobs: int | str, todo: list) -> int:
    """The case workers for ``--jobs``: ``auto`` is one per core, at most one per case to
    compute and as many as half the available memory holds (1 when that is one: the
    case then uses the cores for its sweeps).

    Why cases in parallel: a case on one core wastes nothing, while a case's sweeps in
    parallel wait for its meshing and its inflation and for its last sweep (the paper's
    type I study: 661 s one case at a time, 574 s two at a time on 2 cores, the same
    numbers).
    """
    if jobs != "auto":
        return int(jobs)
    from ..experiment.estimates import MEMORY_FRACTION, available_memory_mb, estimate_case

    largest = max((estimate_case(c).memory_mb for c in todo), default=1.0)
    fits = int(MEMORY_FRACTION * available_memory_mb() // max(largest, 1.0))
    return max(1, min(os.cpu_count() or 1, len(todo), fits))


def _print_estimate(todo: list, n_cases: int, jobs: int) -> None:
    """The study's cost before it runs: cases to compute and the time they take."""
    from ..experiment.estimates import duration, estimate_case

    seconds = sum(estimate_case(c).seconds for c in todo) / max(1, min(jobs, len(todo) or 1))
    print(f"estimate: {n_cases} cases, {len(todo)} to compute ({n_cases - len(todo)} "
          f"cached), about {duration(seconds)} with --jobs {jobs}", file=sys.stderr)  # fmt: skip


def _with_material(cases, args) -> tuple[list, dict]:
    """The cases with ``--material`` in their continuum models, and with
    ``--uncertainty`` the band cases of each: index -> (plan, band cases)."""
    from ..identify.propagation import band_cases, plan, with_material
    from ..materials.files import MaterialFileError, find_material

    material = getattr(args, "material", None)
    if getattr(args, "uncertainty", False) and material is None:
        raise ValueError("--uncertainty: give --material PRESET|FILE, the material whose "
                         "uncertainty to propagate")  # fmt: skip
    if material is None:
        return cases, {}
    try:
        entry = find_material(material)
    except MaterialFileError as exc:
        raise ValueError(f"--material {material}: {exc}") from None
    cases = [with_material(c, entry.material) for c in cases]
    if not any(c.model.material is not None for c in cases):
        raise ValueError(f"--material {material}: this study has no continuum case")
    if not args.uncertainty:
        return cases, {}
    try:
        runs_plan = plan(entry.material, entry.uncertainty)
    except ValueError as exc:
        raise ValueError(f"--uncertainty: --material {material}: {exc}") from None
    bands = {}
    for i, c in enumerate(cases):
        extra = band_cases(c, runs_plan)
        if extra:
            bands[i] = (runs_plan, extra)
    return cases, bands


def _bands(cases, results: list[CaseResult], bands: dict) -> dict:
    """label -> Band of every case whose run and band runs all have a result."""
    from ..identify.propagation import band_of_results

    out = {}
    start = len(cases)
    for i, (runs_plan, extra) in bands.items():
        runs = results[start : start + len(extra)]
        start += len(extra)
        if results[i].failed is not None or any(r.failed is not None for r in runs):
            continue  # listed in failed.csv
        out[results[i].label] = band_of_results(runs_plan, results[i], runs)
    return out


def _band_rows(found: dict) -> dict:
    """uncertainty.csv: per case and pressure, k, k/k0 and R/R0 with their band."""
    rows: dict[str, list] = {"case": []}
    for label, band in found.items():
        table = band.table()
        n = len(table["pressure_kPa"])
        rows["case"] += [label] * n
        for name, values in table.items():
            rows.setdefault(name, []).extend(float(v) for v in values)
    return rows


def _band_text(found: dict) -> str:
    lines = [f"material band ({next(iter(found.values())).note}):",
             f"  {'case':24s} {'p_max kPa':>9s} {'k/k0':>7s} {'low':>7s} {'high':>7s}"]  # fmt: skip
    for label, b in found.items():
        lines.append(f"  {label:24s} {b.pressure_kpa[-1]:9.3f} {b.k[-1] / b.k[0]:7.3f} "
                     f"{b.k_over_k0_low[-1]:7.3f} {b.k_over_k0_high[-1]:7.3f}")  # fmt: skip
    return "\n".join(lines)


def _write_common(tmp: Path, study: Study, args, run: StudyRun, report, cache: Path,
                  start: float, found: dict | None = None) -> None:  # fmt: skip
    from ..output.report import Section, write_report
    from ..studies.registry import case_rows

    cases_table = case_rows(run.cases, run.results, run.cached)
    write_table(tmp / "cases.csv", cases_table)
    failed = [r for r in run.results if r.failed is not None]
    failures = {"case": [r.label for r in failed], "error": [r.failed for r in failed]}
    write_table(tmp / "failed.csv", failures)
    wall = time.perf_counter() - start
    provenance = {
        "tool": f"inflatables {__version__}",
        "command": command_line(study.name, args),
        "cases": f"{len(run.results)} ({sum(run.cached)} from the cache {cache}, "
        f"{len(run.results) - sum(run.cached)} computed, {len(failed)} without a result)",
        "wall time of this run": f"{wall:.1f} s",
        "sum of the case wall times": f"{sum(r.wall_time_s or 0.0 for r in run.results):.1f} s",
        "experiments": args.experiments or "not given (no measurements to compare with)",
    }
    sections = ([Section("Cases without a result", tables=[("failed.csv", failures)])]
                if failed else [])  # fmt: skip
    sections += report.sections
    if found:
        from ..output.plots import plot_study_bands

        band_table = _band_rows(found)
        write_table(tmp / "uncertainty.csv", band_table)
        plot_study_bands(found, tmp / "k_band.png", title=f"material {args.material}")
        note = next(iter(found.values())).note
        sections.append(Section(
            "The material's uncertainty",
            f"Each continuum case with the material {args.material}: {note}. The extra "
            "runs are cases of their own (in cases.csv, labelled [band ...]).",
            tables=[("uncertainty.csv", band_table)],
            figures=[(tmp / "k_band.png", "k/k0 and R/R0 vs p with the material's band.")],
        ))  # fmt: skip
    sections += [
        Section("Cases", "Inputs, wall time (one process each) and whether each case was "
                "computed in this run or read from the cache.", tables=[("cases.csv", cases_table)])
    ]  # fmt: skip
    write_report(tmp / "report.html", study.title, provenance, sections)
    write_marker(tmp, {
        "tool": "inflatables", "version": __version__, "command": "study", "study": study.name,
        "quick": args.quick, "trials": args.trials, "experiments": args.experiments,
        "material": getattr(args, "material", None),
        "uncertainty": bool(getattr(args, "uncertainty", False)),
        "cache": str(cache), "cases": [r.inputs for r in run.results],
        "case_wall_time_s": [r.wall_time_s for r in run.results], "cached": run.cached,
        "wall_time_s": wall,
    })  # fmt: skip


def run(args: argparse.Namespace) -> int:
    return run_named(STUDIES[args.name], args, "inflatables study")
