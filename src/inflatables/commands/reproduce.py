"""Run the paper's type I study (Figs. 4-6) and write a report: the neo-Hookean model for
r/t = 0, 0.5, 1, 2 (and the package's default Yeoh reading), the scaling test at r/t = 2
with t = 1 to 4 mm, the lambda_1 - 1 cross-sections and top-1% strains at 6.89 kPa, and the
spring network with a = 1, 0.33, 0 and N_r mesh realisations.

Every case is cached (default DIR.cache), so a killed run resumes and a finished one
re-renders at once. Writes DIR/report.html (self-contained), the figures (PNG and SVG),
results.csv (per case and pressure), curves.csv (per model, r/t and t: mean and s.d. over
trials), cases.csv (inputs, wall time, cached or computed), failed.csv and, with
--experiments PATH (the root of the authors' data repository, holding
"Experimental data/"), the measurements in the figures and agreement.csv (per model and
r/t: RMS difference of k/k0, RMS relative error of k, k0 ratio). Exit code 3 if a case
gave no result (the report lists it).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from .. import __version__
from ..io import OutputError, check_output_folder, staged_folder, write_marker, write_table
from .cases import add_run_args, report_failures, run_cases

HELP = "run the paper's type I study (Figs. 4-6) and write report.html"


def add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--quick",
        action="store_true",
        help="reduced run: 2 mm continuum mesh, 0/0.5/1 psi, t = 1, 2, 4 mm, N_r = 2",
    )
    p.add_argument(
        "--experiments",
        metavar="PATH",
        default=None,
        help="root of the authors' data repository (holds 'Experimental data/')",
    )
    p.add_argument(
        "--trials",
        type=int,
        default=None,
        help="N_r mesh realisations of the spring network (default 6, quick 2)",
    )
    add_run_args(p)


def run(args: argparse.Namespace) -> int:
    from ..cli import EXIT_BAD_INPUT, EXIT_FAILED
    from ..experiments import DataError, load_type_i
    from ..reproduce import type_i_paper

    start = time.perf_counter()
    try:
        if args.jobs < 1:
            raise ValueError(f"--jobs {args.jobs}: must be >= 1")
        if args.trials is not None and args.trials < 1:
            raise ValueError(f"--trials {args.trials}: must be >= 1")
        out = check_output_folder(args.out)
        measured = load_type_i(Path(args.experiments)) if args.experiments else None
        paper_cases = type_i_paper(quick=args.quick, trials=args.trials)
    except (ValueError, OutputError, DataError) as exc:
        print(f"inflatables reproduce: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    cases = [pc.case for pc in paper_cases]
    ran = run_cases("inflatables reproduce", cases, args, out)
    if ran is None:
        return EXIT_FAILED
    results, cached, cache = ran
    failed = [r for r in results if "failed" in r]
    with staged_folder(out) as tmp:
        agreement = _write(tmp, args, paper_cases, results, cached, measured, cache, start)
    wall = time.perf_counter() - start
    if not args.quiet:
        if agreement:
            print(f"{'model':14s} {'r/t':>4s} {'rms k/k0':>9s} {'rms rel k':>9s} {'k0/exp':>7s}")
            for i, model in enumerate(agreement["model"]):
                print(
                    f"{model:14s} {agreement['r_over_t'][i]:4g} "
                    f"{agreement['rms_k_over_k0'][i]:9.4f} {agreement['rms_rel_k'][i]:9.4f} "
                    f"{agreement['k0_ratio'][i]:7.3f}"
                )
        print(
            f"wrote {out}/report.html ({len(cases)} cases: {sum(cached)} from the cache, "
            f"{len(cases) - sum(cached)} computed) in {wall:.1f} s"
        )
    if failed:
        report_failures("inflatables reproduce", failed, len(cases), "failed.csv and the report")
        return EXIT_FAILED
    return 0


def _write(tmp, args, paper_cases, results, cached, measured, cache, start):
    from .. import paper_figures as pf
    from ..report import write_report
    from ..reproduce import agreement_table
    from ..reproduce import curves as collect

    curves = collect(paper_cases, results)
    write_table(tmp / "results.csv", _results_rows(paper_cases, results))
    write_table(tmp / "curves.csv", _curve_rows(curves))
    cases_table = _case_rows(paper_cases, results, cached)
    write_table(tmp / "cases.csv", cases_table)
    failed = [r for r in results if "failed" in r]
    write_table(
        tmp / "failed.csv",
        {"case": [r["label"] for r in failed], "error": [r["failed"] for r in failed]},
    )
    agreement = agreement_table(curves, measured) if measured else None
    if agreement:
        write_table(tmp / "agreement.csv", agreement)
    figs = {
        "fig4a": pf.fig_stiffness(curves, measured, tmp / "fig4a_k_over_k0"),
        "fig4b": pf.fig_scaling(curves, tmp / "fig4b_scaling"),
        "fig4c": pf.fig_sections(curves, "neo-hookean", tmp / "fig4c_strain_sections"),
        "fig4c_yeoh": pf.fig_sections(curves, "yeoh", tmp / "fig4c_strain_sections_yeoh"),
        "fig4d": pf.fig_top_strain(curves, tmp / "fig4d_top1_strain"),
        "fig5": pf.fig_spring_strain(curves, tmp / "fig5_spring_top1_strain"),
        "fig6": pf.fig_springs(curves, measured, tmp / "fig6_springs_k_over_k0"),
        "k0": pf.fig_k0(curves, measured, tmp / "k0"),
    }
    wall = time.perf_counter() - start
    provenance = {
        "tool": f"inflatables {__version__}",
        "command": "inflatables reproduce"
        + (" --quick" if args.quick else "")
        + (f" --experiments {args.experiments}" if args.experiments else "")
        + f" --jobs {args.jobs}"
        + (f" --trials {args.trials}" if args.trials else ""),
        "cases": f"{len(results)} ({sum(cached)} from the cache {cache}, "
        f"{len(results) - sum(cached)} computed, {len(failed)} without a result)",
        "wall time of this run": f"{wall:.1f} s",
        "sum of the case wall times": f"{sum(r['wall_time_s'] for r in results):.1f} s",
        "experiments": args.experiments or "not given (no measurements, no agreement table)",
    }
    sections = _sections(curves, agreement, figs, cases_table, failed, measured)
    write_report(
        tmp / "report.html", "Type I particles: the paper's study reproduced", provenance, sections
    )
    write_marker(
        tmp,
        {
            "tool": "inflatables",
            "version": __version__,
            "command": "reproduce",
            "quick": args.quick,
            "experiments": args.experiments,
            "cache": str(cache),
            "cases": [r["inputs"] for r in results],
            "case_wall_time_s": [r["wall_time_s"] for r in results],
            "cached": cached,
            "wall_time_s": wall,
        },
    )
    return agreement


def _sections(curves, agreement, figs, cases_table, failed, measured):
    from ..report import Section

    def at_end(variant, rt):
        c = curves.get(("stiffness", variant, rt, 2.0))
        return f"{c['k_over_k0'][-1]:.3f}" if c is not None else "-"

    ends = "; ".join(
        f"{v}: " + ", ".join(f"r/t {rt:g} {at_end(v, rt)}" for rt in (0, 0.5, 1, 2))
        for v in ("neo-hookean", "yeoh", "springs a=0", "springs a=1")
    )
    sections = []
    if agreement:
        sections.append(
            Section(
                "Agreement with the type I experiments",
                "Per model and r/t, over the measured pressures (model interpolated linearly "
                "in p): RMS difference of k/k0, RMS relative error of k, and k0 model / measured.",
                tables=[("agreement.csv", agreement)],
            )
        )
    sections += [
        Section(
            "Fig. 4A: k/k0 vs p, continuum models",
            f"k/k0 at the highest pressure: {ends}.",
            figures=[
                (
                    figs["fig4a"],
                    "k/k0 vs p; colour r/t; open symbols model, solid "
                    "symbols and dashed lines the measurements.",
                )
            ],
        ),
        Section(
            "Fig. 4B: scaling at fixed ratios",
            figures=[
                (
                    figs["fig4b"],
                    "r/t = 2, R/t = H/t = 5 with t = 1 to 4 mm: k/k0 vs p "
                    "(left) and k0 / t (right), constant if k scales with size.",
                )
            ],
        ),
        Section(
            "Fig. 4C: lambda_1 - 1 on the central section",
            figures=[
                (
                    figs["fig4c"],
                    "neo-Hookean, at the highest pressure: inflated (top) "
                    "and compressed to the largest closure (bottom), mirrored from the "
                    "eighth model.",
                ),
                (figs["fig4c_yeoh"], "the same for the default Yeoh reading."),
            ],
        ),
        Section(
            "Fig. 4D: top-1% strain vs p",
            figures=[
                (
                    figs["fig4d"],
                    "mean of the largest 1% of element strains "
                    "<lambda_1> - 1 after inflation, neo-Hookean solid, Yeoh dashed.",
                )
            ],
        ),
        Section(
            "Fig. 5: spring-network strains",
            figures=[
                (
                    figs["fig5"],
                    "mean of the largest 1% of spring strains vs p for "
                    "a = 1, 0.33, 0, and vs a at 6.89 kPa (right); error bars s.d. over "
                    "N_r mesh realisations.",
                )
            ],
        ),
        Section(
            "Fig. 6: spring network vs experiments and the continuum",
            figures=[(figs["fig6"], "k/k0 vs p per r/t.")],
        ),
        Section("k0", figures=[(figs["k0"], "stiffness at p = 0 vs r/t.")]),
        Section(
            "Cases",
            "Inputs, wall time (one process each) and whether each case was "
            "computed in this run or read from the cache.",
            tables=[("cases.csv", cases_table)],
        ),
    ]
    if failed:
        sections.insert(
            0,
            Section(
                "Cases without a result",
                tables=[
                    (
                        "failed.csv",
                        {
                            "case": [r["label"] for r in failed],
                            "error": [r["failed"] for r in failed],
                        },
                    )
                ],
            ),
        )
    return sections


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
    rows = {c: [] for c in ("case", "group", "model", "r_over_t", "t_mm", "trial", *cols)}
    for pc, r in zip(paper_cases, results, strict=True):
        if "failed" in r:
            continue
        for i in range(len(r["table"]["pressure_kPa"])):
            for c, v in (
                ("case", r["label"]),
                ("group", pc.group),
                ("model", pc.variant),
                ("r_over_t", pc.r_over_t),
                ("t_mm", pc.thickness),
                ("trial", pc.trial),
            ):
                rows[c].append(v)
            for c in cols:
                rows[c].append(r["table"][c][i])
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
    rows = {c: [] for c in ("group", "model", "r_over_t", "t_mm", "trials", *cols)}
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


def _case_rows(paper_cases, results, cached):
    rows = {
        c: []
        for c in (
            "case",
            "model",
            "law_or_a",
            "r_over_t",
            "t_mm",
            "mesh_size_mm",
            "seed",
            "pressures",
            "p_max_kPa",
            "result",
            "wall_time_s",
            "source",
            "key",
        )
    }
    for pc, r, hit in zip(paper_cases, results, cached, strict=True):
        model = r["inputs"]["model"]
        law = model.get("material", {}).get("law") if "material" in model else f"a={model.get('a')}"
        for col, v in (
            ("case", r["label"]),
            ("model", pc.variant),
            ("law_or_a", law),
            ("r_over_t", pc.r_over_t),
            ("t_mm", pc.thickness),
            ("mesh_size_mm", r["inputs"]["mesh_size_mm"]),
            ("seed", r["inputs"]["seed"]),
            ("pressures", len(r["inputs"]["pressures_kPa"])),
            ("p_max_kPa", max(r["inputs"]["pressures_kPa"])),
            ("result", "failed" if "failed" in r else "ok"),
            ("wall_time_s", r["wall_time_s"]),
            ("source", "cache" if hit else "computed"),
            ("key", pc.case.key()),
        ):
            rows[col].append(v)
    return rows
