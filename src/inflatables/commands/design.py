"""Find the particle to build: targets on k(p) and R(p) searched on a design atlas, the best
candidates verified with the full continuum model.

Targets: ``--target EXPR`` (repeat it) or a TOML file (``--targets-file``) with the same
keys as the options: ``particle = "II"``, ``targets = ["k_over_k0@1psi=1.3+-0.03", ...]``,
``fix = {R = 20, H = 10}``, ``bounds = {r_over_t = [0, 2]}``, ``verify = 2``. EXPR is a
quantity (k0_N_per_mm, k0_over_t_N_per_mm2, k_over_k0@P, R_over_R0@P, k_N_per_mm@P,
R_mm@P; P with its unit, kPa or psi) and ``=V+-TOL``, ``=LO:HI``, ``>=V`` or ``<=V``.
``--fix`` names lengths in mm (t, R, H, r, Ra) or ratios (``Ra_over_t=6``).

The atlas is the one shipped with the package for the particle type (the default
continuum reading at t = 2 mm, 0 to 1 psi) unless ``--atlas DIR`` names one made by
``inflatables sweep``. Its quantities are scale-free under the experiments' protocol
scaled with the wall (closure t, steps 0.175 t; 2 mm and 0.35 mm at t = 2 mm), so a
design's k0 is (k0/t) t; the verifications compress by that protocol too. Writes
DIR/candidates.csv (best first: ratios, lengths in mm, per target the surrogate's
prediction and std and the full model's value, ``meets_targets`` judged on the verified
values), DIR/verifications.csv (every full-model run, each round), DIR/surrogate.json
(the atlas's surrogate with the verified designs added) and DIR/report.html.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from ..design.atlas import atlas_warning, load_atlas, shipped_atlas
from ..design.problem import MouldLimits, Problem, parse_fixes
from ..design.space import parse_bounds
from ..design.targets import QUANTITIES, DesignError, parse_target
from ..design.verify import design, predicted_meets
from ..output.files import write_table
from ..output.folder import OutputError, OutputWriteError, check_cache_folder, reserve
from ..version import __version__
from . import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, EXIT_UNMET
from .options import number

USAGE = ("%(prog)s --particle I|II --target EXPR [--target EXPR ...] [--fix NAME=VALUE,...] "
         "[--bounds NAME=LO:HI,...] [--verify N] --out DIR")  # fmt: skip
HELP = "find the particle to build for targets on k(p) and R(p), on a design atlas"


def add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--particle", choices=("I", "II"), default=None,
                   help="particle type (or `particle` in the targets file)")  # fmt: skip
    p.add_argument("--target", action="append", default=[], metavar="EXPR",
                   help="a target, e.g. k_over_k0@1psi=1.3+-0.03, R_over_R0@0.4psi>=1.05, "
                   "k0_N_per_mm=0.1:0.2 (repeat for several)")  # fmt: skip
    p.add_argument("--targets-file", default=None, metavar="TOML",
                   help="targets, fixes, bounds and particle in a TOML file")
    p.add_argument("--fix", default="", metavar="NAME=VALUE,...",
                   help="fixed lengths in mm (t, R, H, r, Ra) or ratios (Ra_over_t=6)")
    p.add_argument("--bounds", default="", metavar="NAME=LO:HI,...",
                   help="narrower bounds of the ratios (or of t in mm) than the atlas's")
    p.add_argument("--min-wall-mm", type=number("mm", low=0, low_open=True, what="min wall"),
                   default=1.0, help="thinnest wall that can be moulded (default 1 mm)")
    p.add_argument("--max-wall-mm", type=number("mm", low=0, low_open=True, what="max wall"),
                   default=4.0, help="thickest wall considered (default 4 mm)")
    p.add_argument("--min-fillet-mm", type=number("mm", low=0, what="min fillet"),
                   default=0.0, help="smallest outer fillet r (default 0: sharp corners)")
    p.add_argument("--verify", type=number(low=0, integer=True, what="candidates to verify"),
                   default=None, help="candidates verified with the full model (default 2)")
    p.add_argument("--rounds", type=number(low=1, high=10, integer=True, what="rounds"),
                   default=3, help="search-verify rounds at most (default 3)")
    p.add_argument("--candidates", type=number(low=1, high=50, integer=True,
                                               what="candidates"),
                   default=5, help="candidates listed (default 5)")  # fmt: skip
    p.add_argument("--atlas", default=None, metavar="DIR",
                   help="an atlas folder made by `inflatables sweep` (default: the shipped one)")
    p.add_argument("--jobs", type=number(low=1, integer=True, what="jobs"), default=1,
                   help="processes for the verifications (default 1)")
    p.add_argument("--cache", default=None, help="cache of the verifications (default: "
                   "OUT.cache)")  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="the search's seed")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress or summary")


def _from_file(args: argparse.Namespace) -> dict:
    if args.targets_file is None:
        return {}
    import tomllib

    path = Path(args.targets_file)
    try:
        data = tomllib.loads(path.read_text())
    except OSError as exc:
        raise DesignError(f"--targets-file {path}: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(f"--targets-file {path}: not valid TOML ({exc})") from None
    allowed = {"particle", "targets", "fix", "bounds", "verify"}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise DesignError(f"--targets-file {path}: unknown keys {', '.join(unknown)}; "
                          f"allowed {', '.join(sorted(allowed))}")  # fmt: skip
    if "targets" in data and not (isinstance(data["targets"], list)
                                  and all(isinstance(t, str) for t in data["targets"])):
        raise DesignError(f"--targets-file {path}: targets must be a list of strings")
    return data


def problem_from_args(args: argparse.Namespace):
    """The design problem and the options the command line and targets file give."""
    data = _from_file(args)
    kind = args.particle or data.get("particle")
    if kind not in ("I", "II"):
        raise DesignError("--particle I or II (or particle = \"I\" in the targets file)")
    targets = [parse_target(t) for t in [*data.get("targets", []), *args.target]]
    if not targets:
        raise DesignError("no targets: give --target EXPR (or targets in --targets-file)")
    fixes = parse_fixes(data.get("fix", {}), kind)
    fixes.update(parse_fixes(args.fix, kind))
    bounds = {k: (float(v[0]), float(v[1])) for k, v in data.get("bounds", {}).items()}
    try:
        bounds.update(parse_bounds(args.bounds))
    except ValueError as exc:
        raise DesignError(str(exc)) from None
    fab = MouldLimits(args.min_wall_mm, args.max_wall_mm, args.min_fillet_mm)
    surrogate = load_atlas(kind, None if args.atlas is None else Path(args.atlas))
    problem = Problem(surrogate, kind, targets, fixes, bounds, fab)
    verify = args.verify if args.verify is not None else int(data.get("verify", 2))
    return problem, verify


def candidate_rows(problem: Problem, candidates) -> dict:
    """candidates.csv: one row per candidate, best first (the interface contract)."""
    names = problem.surrogate.names
    lengths = ["t_mm", "R_mm", "H_mm", "r_mm"] + (["Ra_mm"] if "Ra_over_t" in names else [])
    rows: dict[str, list] = {"rank": [], **{n: [] for n in names}, **{k: [] for k in lengths}}
    for t in problem.targets:
        for prefix in ("predicted", "predicted_std", "verified"):
            rows[f"{prefix}:{t.key}"] = []
    rows.update({"predicted_meets_targets": [], "meets_targets": [], "log_probability": [],
                 "round": [], "verification_s": []})  # fmt: skip
    for rank, c in enumerate(candidates, 1):
        rows["rank"].append(rank)
        for n in names:
            rows[n].append(c.ratios[n])
        for key, value in c.lengths().items():
            rows[key].append(value)
        for t in problem.targets:
            rows[f"predicted:{t.key}"].append(c.predicted[t.key])
            rows[f"predicted_std:{t.key}"].append(c.predicted_std[t.key])
            rows[f"verified:{t.key}"].append(c.verified.get(t.key, "") if c.verified else "")
        rows["predicted_meets_targets"].append(str(predicted_meets(problem, c)).lower())
        rows["meets_targets"].append(
            "" if not c.verified else
            str(all(t.met(c.verified[t.key]) for t in problem.targets)).lower())  # fmt: skip
        rows["log_probability"].append(c.log_probability)
        rows["round"].append(c.round)
        wall = None if c.verification is None else c.verification.wall_time_s
        rows["verification_s"].append("" if wall is None else wall)
    return rows


def _describe(problem: Problem, c) -> str:
    lengths = ", ".join(f"{k[:-3]} = {v:.3g} mm" for k, v in c.lengths().items())
    parts = []
    for t in problem.targets:
        unit = f" {QUANTITIES[t.quantity][1]}".rstrip()  # "" for a ratio
        text = f"{t.key} {c.predicted[t.key]:.4g} +- {c.predicted_std[t.key]:.2g}{unit}"
        if c.verified:
            text += f" (full model {c.verified[t.key]:.4g}{unit})"
        parts.append(text)
    return f"{lengths}: " + "; ".join(parts)


def run(args: argparse.Namespace) -> int:
    prog = "inflatables design"
    start = time.perf_counter()
    try:
        problem, verify = problem_from_args(args)
        out = Path(args.out)
        cache = check_cache_folder(args.cache or out.with_name(out.name + ".cache"))
        reservation = reserve(out, "design")
    except (DesignError, ValueError, OutputError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    warning = atlas_warning(problem.surrogate, None if args.atlas is None else Path(args.atlas))
    if warning:
        print(f"{prog}: warning: {warning}", file=sys.stderr)
    with reservation:
        try:
            result = design(problem, verify=verify, rounds=args.rounds, n=args.candidates,
                            cache=cache, jobs=args.jobs, seed=args.seed,
                            progress=not args.quiet)  # fmt: skip
        except DesignError as exc:
            print(f"{prog}: error: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        wall = time.perf_counter() - start
        rows = candidate_rows(problem, result.candidates)
        checked = candidate_rows(problem, result.verifications)
        info = {
            "particle": problem.kind,
            "targets": [t.text for t in problem.targets],
            "atlas": str(args.atlas or shipped_atlas(problem.kind)),
            "atlas_designs": len(problem.surrogate.x),
            "atlas_warning": warning,
            "rounds": result.rounds,
            "reachable": result.reachable,
            "search_time_s": result.search_time_s,
            "verify_time_s": result.verify_time_s,
            "wall_time_s": wall,
            "version": __version__,
        }

        def write(tmp: Path) -> None:
            from ..design.report import write_design_report

            write_table(tmp / "candidates.csv", rows)
            if result.verifications:
                write_table(tmp / "verifications.csv", checked)
            result.surrogate.save(tmp / "surrogate.json")
            (tmp / "design.json").write_text(json.dumps(info, indent=2))
            write_design_report(tmp, problem, result, info, rows,
                                checked if result.verifications else {})  # fmt: skip

        try:
            reservation.publish(write)
        except OutputWriteError as exc:
            print(f"{prog}: error: {exc}", file=sys.stderr)
            return EXIT_FAILED
    verified_none = bool(result.verifications) and not any(
        all(t.met(c.verified[t.key]) for t in problem.targets) for c in result.verifications)
    if not args.quiet:
        for rank, c in enumerate(result.candidates[: max(verify, 3)], 1):
            print(f"{rank}. {_describe(problem, c)}")
        for line in result.rounds:
            print(line)
        print(f"wrote {out}/candidates.csv and report.html in {wall:.1f} s (search "
              f"{result.search_time_s:.1f} s, verification {result.verify_time_s:.1f} s)")
    if not result.reachable:
        print(f"{prog}: no particle within the bounds meets every target by the atlas; "
              f"{out}/candidates.csv lists the closest ones (predicted_meets_targets = false); "
              f"exit code {EXIT_UNMET}", file=sys.stderr)  # fmt: skip
        return EXIT_UNMET
    if verified_none:
        print(f"{prog}: the atlas predicted candidates that meet the targets, but none that "
              f"the full model verified does (meets_targets = false in {out}/candidates.csv); "
              f"exit code {EXIT_UNMET}", file=sys.stderr)  # fmt: skip
        return EXIT_UNMET
    return EXIT_OK
