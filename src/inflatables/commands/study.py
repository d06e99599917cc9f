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
import sys
import time
from pathlib import Path

from .. import __version__
from ..experiments import DataError
from ..io import write_table
from ..output_folder import (
    OutputError,
    OutputWriteError,
    check_cache_folder,
    reserve,
    write_marker,
)
from ..studies import STUDIES, Study, StudyRun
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
    p.add_argument("--jobs", type=int, default=1,
                   help="cases run in parallel (default 1: one at a time, each using the "
                        "cores for its compression sweeps)")  # fmt: skip
    p.add_argument("--cache", default=None, help="cache folder (default: OUT.cache)")
    p.add_argument(
        "--retry-failed",
        action="store_true",
        help="recompute the cases cached as failures (the results stay cached)",
    )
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
             f"--jobs {args.jobs}", f"--trials {args.trials}" if args.trials else ""]  # fmt: skip
    return " ".join(w for w in words if w)


def run_named(study: Study, args: argparse.Namespace, prog: str) -> int:
    """Run ``study`` with the options of :func:`add_run_args`; the exit code."""
    from ..study import in_cache, run_study

    start = time.perf_counter()
    try:
        if args.jobs < 1:
            raise ValueError(f"--jobs {args.jobs}: must be >= 1")
        if args.trials is not None and (args.trials < 1 or not study.has_trials):
            raise ValueError(
                f"--trials {args.trials}: "
                + ("must be >= 1" if study.has_trials else f"the study {study.name} has no trials")
            )
        measured = study.measurements(Path(args.experiments)) if args.experiments else None
        cases = study.cases(args.quick, args.trials)
        out = Path(args.out)
        cache = check_cache_folder(args.cache or out.with_name(out.name + ".cache"))
        reservation = reserve(out)
    except (ValueError, OutputError, DataError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    with reservation:
        cached = in_cache(cases, cache, args.retry_failed)
        if not args.quiet:
            _print_estimate(cases, cached, args.jobs)
        try:
            results = run_study(cases, cache, jobs=args.jobs, progress=not args.quiet,
                                retry_failed=args.retry_failed)  # fmt: skip
        except Exception as exc:  # an unexpected error: report it, keep the finished cases
            print(f"{prog}: error: {exc}; finished cases are cached in {cache}",
                  file=sys.stderr)  # fmt: skip
            return EXIT_FAILED
        failed = [r for r in results if "failed" in r]
        report = None

        def write(tmp: Path) -> None:
            nonlocal report
            run = StudyRun(tmp, cases, results, cached, measured, args.quick, args.trials)
            report = study.write(run)
            _write_common(tmp, study, args, run, report, cache, start)

        try:
            reservation.publish(write)
        except OutputWriteError as exc:
            print(f"{prog}: error: {exc}; the cases are cached in {cache}", file=sys.stderr)
            return EXIT_FAILED
    assert report is not None
    if not args.quiet:
        if report.printed:
            print(report.printed)
        print(
            f"wrote {out}/report.html ({len(cases)} cases: {sum(cached)} from the cache, "
            f"{len(cases) - sum(cached)} computed) in {time.perf_counter() - start:.1f} s"
        )
    if failed:
        print(f"{prog}: {len(failed)} of {len(cases)} cases gave no result (listed in "
              "failed.csv and the report):", file=sys.stderr)  # fmt: skip
        for r in failed:
            print(f"  {r['label']}: {r['failed'][:300]}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _print_estimate(cases, cached: list[bool], jobs: int) -> None:
    """The study's cost before it runs: cases to compute and the time they take."""
    from ..estimates import duration, estimate_case

    todo = [c for c, hit in zip(cases, cached, strict=True) if not hit]
    seconds = sum(estimate_case(c).seconds for c in todo) / max(1, min(jobs, len(todo) or 1))
    print(f"estimate: {len(cases)} cases, {len(todo)} to compute ({len(cases) - len(todo)} "
          f"cached), about {duration(seconds)} with --jobs {jobs}", file=sys.stderr)  # fmt: skip


def _write_common(tmp: Path, study: Study, args, run: StudyRun, report, cache: Path,
                  start: float) -> None:  # fmt: skip
    from ..report import Section, write_report
    from ..studies import case_rows

    cases_table = case_rows(run.cases, run.results, run.cached)
    write_table(tmp / "cases.csv", cases_table)
    failed = [r for r in run.results if "failed" in r]
    failures = {"case": [r["label"] for r in failed], "error": [r["failed"] for r in failed]}
    write_table(tmp / "failed.csv", failures)
    wall = time.perf_counter() - start
    provenance = {
        "tool": f"inflatables {__version__}",
        "command": command_line(study.name, args),
        "cases": f"{len(run.results)} ({sum(run.cached)} from the cache {cache}, "
        f"{len(run.results) - sum(run.cached)} computed, {len(failed)} without a result)",
        "wall time of this run": f"{wall:.1f} s",
        "sum of the case wall times": f"{sum(r['wall_time_s'] for r in run.results):.1f} s",
        "experiments": args.experiments or "not given (no measurements to compare with)",
    }
    sections = ([Section("Cases without a result", tables=[("failed.csv", failures)])]
                if failed else [])  # fmt: skip
    sections += report.sections + [
        Section("Cases", "Inputs, wall time (one process each) and whether each case was "
                "computed in this run or read from the cache.", tables=[("cases.csv", cases_table)])
    ]  # fmt: skip
    write_report(tmp / "report.html", study.title, provenance, sections)
    write_marker(tmp, {
        "tool": "inflatables", "version": __version__, "command": "study", "study": study.name,
        "quick": args.quick, "trials": args.trials, "experiments": args.experiments,
        "cache": str(cache), "cases": [r["inputs"] for r in run.results],
        "case_wall_time_s": [r["wall_time_s"] for r in run.results], "cached": run.cached,
        "wall_time_s": wall,
    })  # fmt: skip


def run(args: argparse.Namespace) -> int:
    return run_named(STUDIES[args.name], args, "inflatables study")
