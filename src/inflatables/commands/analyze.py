"""Fit the compressive stiffness k of measured force-displacement curves, per pressure.

Each CSV file is one test (one sample, one repeat, one pressure) with the columns
displacement_mm, force_N, pressure_kPa (or pressure_psi), sample, repeat. The contact
point is detected (hinge fit) and k is the least-squares slope over the window past it
(default 2 mm, as the paper). Writes DIR/tests.csv (one row per test), DIR/summary.csv
(mean and standard deviation over samples x repeats per pressure, k/k0) and
DIR/k_vs_p.png.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..measured.authors import DataError, implausible_stiffness
from ..measured.forcedisp import analyse_files, summarise
from ..output.files import write_table
from ..output.folder import OutputError, OutputWriteError, reserve, write_marker
from ..version import __version__
from . import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK

USAGE = "%(prog)s CSV_OR_DIR [...] --out DIR [options]  (see --help)"
HELP = "fit k(p) from measured force-displacement curves (one CSV per test)"


def add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("paths", nargs="+", help="test CSV files, or folders of them (*.csv)")
    p.add_argument("--window", type=float, default=2.0,
                   help="fit window past contact in mm (default 2)")  # fmt: skip
    p.add_argument("--no-contact-detection", action="store_true",
                   help="fit from displacement 0, not from the detected contact")  # fmt: skip
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quiet", action="store_true", help="no table on stdout")


def _files(paths) -> list[Path]:
    files = []
    for path in map(Path, paths):
        if path.is_dir():
            found = sorted(path.glob("*.csv"))
            if not found:
                raise DataError(f"{path}: folder holds no .csv files")
            files += found
        elif path.exists():
            files.append(path)
        else:
            raise DataError(f"{path}: file not found")
    return files


def run(args: argparse.Namespace) -> int:
    from ..output.plots import plot_stiffness

    start = time.perf_counter()
    try:
        if not (args.window > 0):
            raise ValueError(f"--window {args.window!r} mm: must be > 0 mm")
        files = _files(args.paths)
        reservation = reserve(args.out, "analyze")
    except (DataError, ValueError, OutputError) as exc:
        print(f"inflatables analyze: error: {exc}; no results were written", file=sys.stderr)
        return EXIT_BAD_INPUT
    with reservation:
        try:
            fits = analyse_files(files, args.window, not args.no_contact_detection)
            summary = summarise(fits)
        except (DataError, ValueError) as exc:
            print(f"inflatables analyze: error: {exc}; no results were written",
                  file=sys.stderr)  # fmt: skip
            return EXIT_BAD_INPUT
        tests = {
            "file": [f.source for f in fits],
            "pressure_kPa": [f.pressure_kpa for f in fits],
            "sample": [f.sample for f in fits],
            "repeat": [f.repeat for f in fits],
            "contact_mm": [f.contact_mm for f in fits],
            "k_N_per_mm": [f.stiffness for f in fits],
            "intercept_N": [f.intercept for f in fits],
            "points": [f.points for f in fits],
            "rms_residual_N": [f.residual for f in fits],
        }

        def write(tmp: Path) -> None:
            write_table(tmp / "tests.csv", tests)
            write_table(tmp / "summary.csv", summary)
            if "k_over_k0" in summary:
                plot_stiffness(
                    {**summary, "trials": summary["tests"]}, tmp / "k_vs_p.png",
                    title=f"measured: {len(fits)} tests, fit window {args.window:g} mm past "
                    "contact", errors="tests",
                )  # fmt: skip
            write_marker(tmp, {"tool": "inflatables", "version": __version__,
                               "command": "analyze", "test_files": tests["file"],
                               "window_mm": args.window,
                               "contact_detection": not args.no_contact_detection,
                               "wall_time_s": time.perf_counter() - start})  # fmt: skip

        try:
            out = reservation.publish(write)
        except OutputWriteError as exc:
            print(f"inflatables analyze: error: {exc}", file=sys.stderr)
            return EXIT_FAILED
    warning = implausible_stiffness(summary["k_N_per_mm"], "the measured k")
    if warning:
        print(f"inflatables analyze: warning: {warning}", file=sys.stderr)
    if not args.quiet:
        print("  p (kPa)  tests   k (N/mm)    std (N/mm)")
        for p, n, k, s in zip(summary["pressure_kPa"], summary["tests"], summary["k_N_per_mm"],
                              summary["k_std_N_per_mm"], strict=True):  # fmt: skip
            print(f"  {p:7.3f}  {n:5d}   {k:8.4f}    {s:8.4f}")
        print(f"wrote {out}/ (tests.csv, summary.csv, k_vs_p.png, inputs.json)")
    return EXIT_OK
