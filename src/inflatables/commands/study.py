"""Run a named study (a list of simulation cases), cached, in parallel, and tabulate it.

Each case's result is cached under a key of all its inputs and the package version
(default cache: DIR.cache beside the output folder), so an interrupted study resumes and
a finished one re-renders at once. Writes DIR/results.csv (one row per case and
pressure), DIR/summary.csv (per case: the sign of dk/dp at the first pressure, k/k0 and
R/R0 at the highest pressure held), DIR/failed.csv (cases that gave no result, with the
reason: they are never tabulated), DIR/k_over_k0.png and DIR/radius.png, and
DIR/report.html (self-contained: the tables, the wall time of each case and, for
type-ii-paper, the paper's Figs. 7 and 8 as fig7_k_over_k0.png/.svg and
fig8_radius.png/.svg). With --experiments PATH (the root of the authors' data
repository) the measured type II curves are drawn too. The exit code is 3 if any case
failed.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from .. import __version__
from ..io import OutputError, check_output_folder, staged_folder, write_marker, write_table
from ..studies import STUDIES
from .cases import add_run_args, report_failures, run_cases

HELP = "run a named study of many cases (cached, parallel): " + ", ".join(STUDIES)


def add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", choices=sorted(STUDIES), help="the study")
    p.add_argument("--quick", action="store_true", help="coarse mesh, three pressures")
    p.add_argument(
        "--experiments",
        metavar="PATH",
        default=None,
        help="root of the authors' data repository (type II curves in the figures)",
    )
    add_run_args(p)


def run(args: argparse.Namespace) -> int:
    from ..cli import EXIT_BAD_INPUT, EXIT_FAILED
    from ..experiments import DataError
    from ..plots import plot_study

    start = time.perf_counter()
    try:
        if args.jobs < 1:
            raise ValueError(f"--jobs {args.jobs}: must be >= 1")
        out = check_output_folder(args.out)
        measured = _measured(args.experiments) if args.experiments else None
    except (ValueError, OutputError, DataError) as exc:
        print(f"inflatables study: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    cases = STUDIES[args.name](quick=args.quick)
    ran = run_cases("inflatables study", cases, args, out)
    if ran is None:
        return EXIT_FAILED
    results, cached, cache = ran
    failed = [r for r in results if "failed" in r]
    results = [r for r in results if "failed" not in r]
    rows, summary = _tables(results)
    with staged_folder(out) as tmp:
        write_table(tmp / "results.csv", rows)
        write_table(tmp / "summary.csv", summary)
        write_table(tmp / "failed.csv", {"case": [r["label"] for r in failed],
                                         "error": [r["failed"] for r in failed]})  # fmt: skip
        plot_study(results, tmp / "k_over_k0.png", "k_over_k0", "k / k0")
        plot_study(results, tmp / "radius.png", "radius_ratio", "R(p) / R")
        _report(tmp, args, results, failed, summary, cached, cache, measured, start)
        write_marker(tmp, {"tool": "inflatables", "version": __version__, "command": "study",
                           "study": args.name, "quick": args.quick, "cache": str(cache),
                           "cases": [r["inputs"] for r in results],
                           "case_wall_time_s": [r["wall_time_s"] for r in results],
                           "wall_time_s": time.perf_counter() - start})  # fmt: skip
    if not args.quiet:
        print(f"{'case':14s} {'dk/dp':>6s} {'p_max kPa':>9s} {'k/k0':>7s} {'R/R0':>7s}")
        for i, label in enumerate(summary["case"]):
            k, radius = summary["k_over_k0_at_p_max"][i], summary["R_over_R0_at_p_max"][i]
            print(f"{label:14s} {summary['sign_dk_dp'][i]:>6s} {summary['p_max_kPa'][i]:9.3f} "
                  f"{k:7.3f} {radius:7.3f}")  # fmt: skip
        print(f"wrote {out}/ (report.html, results.csv, summary.csv, failed.csv, figures) "
              f"in {time.perf_counter() - start:.1f} s")  # fmt: skip
    if failed:
        report_failures("inflatables study", failed, len(cases), "failed.csv")
        return EXIT_FAILED
    return 0


def _measured(path):
    """The measured type II curves by label; the label key must agree with the study's."""
    from ..experiments import DataError, load_type_ii
    from ..studies import TYPE_II_LABELS

    key, curves = load_type_ii(Path(path))
    for label, k in key.items():
        ours = TYPE_II_LABELS.get(label)
        if ours and not np.allclose(ours[:4], (k.r_over_t, k.Ra_over_t, k.R_over_t, k.h_over_t),
                                    rtol=1e-3):  # fmt: skip
            raise DataError(f"{path}: label {label} has ratios {k} in the data, {ours[:4]} here")
    return curves


def _report(tmp, args, results, failed, summary, cached, cache, measured, start):
    from ..paper_figures import fig_type_ii
    from ..report import Section, write_report

    figures = []
    if args.name == "type-ii-paper":
        figures = [
            (fig_type_ii(results, measured, "k_over_k0", tmp / "fig7_k_over_k0"),
             "k/k0 vs p, grouped as the paper's Fig. 7."),
            (fig_type_ii(results, measured, "radius_ratio", tmp / "fig8_radius"),
             "R(p)/R vs p (outer radius), grouped as the paper's Fig. 8 (Appendix A)."),
        ]  # fmt: skip
    cases = {
        "case": [r["label"] for r in results + failed],
        "result": ["ok"] * len(results) + ["failed: " + r["failed"][:200] for r in failed],
        "wall_time_s": [r["wall_time_s"] for r in results + failed],
        "mesh_size_mm": [r["inputs"]["mesh_size_mm"] for r in results + failed],
        "limit": [(r.get("limit") or {}).get("message", "")[:200] for r in results]
        + [""] * len(failed),
    }
    provenance = {
        "tool": f"inflatables {__version__}",
        "command": f"inflatables study {args.name}" + (" --quick" if args.quick else "")
        + (f" --experiments {args.experiments}" if args.experiments else "")
        + f" --jobs {args.jobs}",
        "cases": f"{len(cached)} ({sum(cached)} from the cache {cache}, "
                 f"{len(cached) - sum(cached)} computed, {len(failed)} without a result)",
        "wall time of this run": f"{time.perf_counter() - start:.1f} s",
        "experiments": args.experiments or "not given",
    }  # fmt: skip
    sections = [
        Section("Summary", "Per case: the sign of dk/dp at the first pressure above 0, and "
                "k/k0 and R/R0 at the highest pressure held (a particle that balloons earlier "
                "keeps the pressures it holds: 'limit').", tables=[("summary.csv", summary)]),
        Section("Figures", figures=figures or [(tmp / "k_over_k0.png", "k/k0 vs p."),
                                               (tmp / "radius.png", "R(p)/R vs p.")]),
        Section("Cases", "Wall time of each case (one process each).",
                tables=[("cases", cases)]),
    ]  # fmt: skip
    write_report(tmp / "report.html", f"Study {args.name}", provenance, sections)


def _tables(results):
    rows = {k: [] for k in ("case", "pressure_kPa", "k_N_per_mm", "k_over_k0", "radius_mm",
                            "R_over_R0", "height_mm", "top1_strain_by_volume")}  # fmt: skip
    summary = {k: [] for k in ("case", "sign_dk_dp", "p_max_kPa", "k0_N_per_mm",
                               "k_over_k0_at_p_max", "R_over_R0_at_p_max", "limit",
                               "wall_time_s")}  # fmt: skip
    for r in results:
        t = r["table"]
        radius = np.asarray(t["radius_mm"])
        r["table"]["radius_ratio"] = list(radius / radius[0])
        for i, p in enumerate(t["pressure_kPa"]):
            rows["case"].append(r["label"])
            rows["pressure_kPa"].append(p)
            rows["k_N_per_mm"].append(t["k_N_per_mm"][i])
            rows["k_over_k0"].append(t["k_over_k0"][i])
            rows["radius_mm"].append(t["radius_mm"][i])
            rows["R_over_R0"].append(radius[i] / radius[0])
            rows["height_mm"].append(t["height_mm"][i])
            rows["top1_strain_by_volume"].append(t["top1_strain_by_volume"][i])
        ratio = t["k_over_k0"]
        summary["case"].append(r["label"])
        summary["sign_dk_dp"].append("+" if len(ratio) > 1 and ratio[1] > 1 else "-")
        summary["p_max_kPa"].append(t["pressure_kPa"][-1])
        summary["k0_N_per_mm"].append(t["k_N_per_mm"][0])
        summary["k_over_k0_at_p_max"].append(ratio[-1])
        summary["R_over_R0_at_p_max"].append(radius[-1] / radius[0])
        summary["limit"].append("limit point" if r.get("limit") else "")
        summary["wall_time_s"].append(r["wall_time_s"])
    return rows, summary
