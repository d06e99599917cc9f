"""Material laws from test data: ``inflatables material fit``.

``fit`` fits a law (neo-hookean, mooney-rivlin, yeoh, ogden) to homogeneous test data
(uniaxial, planar / pure shear, equibiaxial: nominal stress vs stretch, CSV with the
stress unit in its header; :mod:`inflatables.materials.fit`), reports the constants with
their standard errors, the fit per load case and the law's stability (positive tangent
in all three load cases up to --max-stretch, as ABAQUS' "evaluate"), and writes
DIR/material.json (a material file ``simulate --material DIR/material.json`` takes),
DIR/fit.csv (parameter, value, standard error, unit), DIR/fit_cases.csv and DIR/fit.png.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from ..materials.files import write_material
from ..materials.fit import (
    TestData,
    TestDataError,
    data_warnings,
    fit_material,
    fit_problems,
    read_test_data,
)
from ..materials.homogeneous import MODES, nominal_stress
from ..materials.laws import LAWS, get_law
from ..output.files import write_table
from ..output.folder import OutputError, OutputWriteError, reserve, write_marker
from ..units import to_mpa
from ..version import __version__
from . import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
from .options import number, positive

USAGE = "%(prog)s fit [MODE=]CSV [...] --law LAW --out DIR [options]  (see --help)"
FIT_USAGE = "%(prog)s [MODE=]CSV [...] --law LAW --out DIR [options]  (see --help)"
HELP = "fit a material law to uniaxial / planar / equibiaxial test data"


def add_args(p: argparse.ArgumentParser) -> None:
    # the subcommand's usage line starts from this one's program name, not its usage line
    sub = p.add_subparsers(dest="action", required=True, prog=p.prog, metavar="fit")
    f = sub.add_parser("fit", help="fit a law to test data", description=__doc__,
                       usage=FIT_USAGE)  # fmt: skip
    f.add_argument("data", nargs="+", metavar="[MODE=]CSV",
                   help=f"test data files; MODE ({'|'.join(MODES)}) for a file without a "
                   "'mode' column")  # fmt: skip
    f.add_argument("--law", choices=list(LAWS), required=True, help="the law to fit")
    f.add_argument(
        "--fit",
        default=None,
        metavar="NAMES",
        help="constants to fit, comma separated (default: all), e.g. C10,C20",
    )
    f.add_argument("--fix", default=None, metavar="NAME=VALUE,...",
                   help="values of constants not fitted (moduli in kPa; default 0)")  # fmt: skip
    f.add_argument("--terms", type=number(low=1, high=3, integer=True), default=1,
                   help="ogden: number of terms (default 1)")  # fmt: skip
    f.add_argument("--weighting", choices=["absolute", "relative"], default="absolute",
                   help="least squares on the stress (absolute, default) or on the stress "
                   "relative to the measured one")  # fmt: skip
    f.add_argument("--max-stretch", type=number(low=1.0, low_open=True), default=3.0,
                   help="stability check from 1/MAX to MAX (default 3)")  # fmt: skip
    f.add_argument(
        "--kappa-ratio",
        type=positive(),
        default=1000.0,
        help="bulk / shear modulus written to the material file (default 1000)",
    )
    f.add_argument("--name", default=None, help="material name (default: the output folder's)")
    f.add_argument(
        "--source",
        default=None,
        help="where the data come from (written to the file; default: the files)",
    )
    f.add_argument("--out", required=True, help="output folder")
    f.add_argument("--quiet", action="store_true", help="no table on stdout")


def _data(items: list[str]) -> list[TestData]:
    data = []
    for item in items:
        prefix, sep, path = item.partition("=")
        mode: str | None = prefix
        if not sep or prefix not in MODES:
            mode, path = None, item
        data += read_test_data(Path(path), mode)
    return data


def _fixed(text: str | None, law: str) -> dict[str, float]:
    if not text:
        return {}
    definition = get_law(law)
    out = {}
    for part in text.split(","):
        name, sep, value = part.partition("=")
        name = name.strip()
        try:
            number_ = float(value)
        except ValueError:
            raise ValueError(f"--fix {text}: expected NAME=VALUE pairs (moduli in kPa)") from None
        names = definition.constant_names(len(definition.parameters))
        if not sep or name not in names:
            raise ValueError(f"--fix {text}: the {law} law's constants are {', '.join(names)}")
        unit = definition.constant_units(len(names))[names.index(name)]
        out[name] = to_mpa(number_, "kPa") if unit == "MPa" else number_
    return out


def run(args: argparse.Namespace) -> int:
    start = time.perf_counter()
    try:
        data = _data(args.data)
        fit_names = None if args.fit is None else tuple(n.strip() for n in args.fit.split(","))
        fixed = _fixed(args.fix, args.law)
        reservation = reserve(args.out, "material fit")
    except (TestDataError, ValueError, OutputError) as exc:
        print(f"inflatables material fit: error: {exc}; nothing was written", file=sys.stderr)
        return EXIT_BAD_INPUT
    with reservation:
        try:
            result = fit_material(args.law, data, fit_names, fixed, args.terms, args.weighting,
                                  args.max_stretch)  # fmt: skip
        except ValueError as exc:
            print(f"inflatables material fit: error: {exc}; nothing was written",
                  file=sys.stderr)  # fmt: skip
            return EXIT_BAD_INPUT
        for warning in data_warnings(data):
            print(f"inflatables material fit: warning: {warning}", file=sys.stderr)
        refusals, cautions = fit_problems(result)
        if refusals:
            print(f"inflatables material fit: error: {'; '.join(refusals)}; nothing was "
                  "written", file=sys.stderr)  # fmt: skip
            return EXIT_FAILED
        for caution in cautions:
            print(f"inflatables material fit: warning: {caution}", file=sys.stderr)
        name = args.name or Path(args.out).resolve().name
        sources = sorted({d.source for d in data})
        source = args.source or f"inflatables material fit of {', '.join(sources)}"
        entry = result.as_file(name, source, args.kappa_ratio)
        shown = [1e3 if u == "MPa" else 1.0 for u in result.units]
        values = [v * f for v, f in zip(result.constants, shown, strict=True)]
        errors = [s * f for s, f in zip(result.standard_errors, shown, strict=True)]
        shown_units = ["kPa" if u == "MPa" else u for u in result.units]
        table = {
            "parameter": list(result.names),
            "value": values,
            "standard_error": errors,
            "unit": shown_units,
            "fitted": list(result.fitted),
        }
        cases = {
            "mode": [c.mode for c in result.cases],
            "points": [c.points for c in result.cases],
            "stretch_min": [c.stretch_range[0] for c in result.cases],
            "stretch_max": [c.stretch_range[1] for c in result.cases],
            "rms_error_kPa": [c.rms_error * 1e3 for c in result.cases],
            "relative_rms_error": [c.relative_rms_error for c in result.cases],
            "r_squared": [c.r_squared for c in result.cases],
        }

        def write(tmp: Path) -> None:
            from ..output.plots import plot_material_fit

            write_material(tmp / "material.json", entry)
            write_table(tmp / "fit.csv", table)
            write_table(tmp / "fit_cases.csv", cases)
            curves = {}
            for d in data:
                lam = np.linspace(min(1.0, float(d.stretch.min())), float(d.stretch.max()), 200)
                model = nominal_stress(args.law, result.constants, d.mode, lam)
                key = d.mode if d.mode not in curves else f"{d.mode} ({Path(d.source).name})"
                curves[key] = (d.stretch, d.stress * 1e3, lam, model * 1e3)
            plot_material_fit(curves, tmp / "fit.png",
                              title=f"{args.law} fit: {result.stability.text()}")  # fmt: skip
            write_marker(tmp, {"tool": "inflatables", "version": __version__,
                               "command": "material fit", "data": sources, "law": args.law,
                               "fit": [n for n, f in zip(result.names, result.fitted,
                                                         strict=True) if f],
                               "weighting": args.weighting, "terms": args.terms,
                               "max_stretch": args.max_stretch,
                               "wall_time_s": time.perf_counter() - start})  # fmt: skip

        try:
            out = reservation.publish(write)
        except OutputWriteError as exc:
            print(f"inflatables material fit: error: {exc}", file=sys.stderr)
            return EXIT_FAILED
    if not args.quiet:
        points = sum(c.points for c in result.cases)
        modes = ", ".join(c.mode for c in result.cases)
        print(f"{args.law} fit to {points} points ({modes}; {args.weighting} residuals):")
        print(f"  {'constant':<10} {'value':>12} {'std. error':>12}  unit")
        for i, n in enumerate(result.names):
            held = "" if result.fitted[i] else "  (held)"
            print(f"  {n:<10} {values[i]:12.5g} {errors[i]:12.3g}  {shown_units[i]}{held}")
        print(f"  {'mode':<12} {'points':>6} {'stretch':>13} {'RMS (kPa)':>10} {'R^2':>9}")
        for c in result.cases:
            print(
                f"  {c.mode:<12} {c.points:6d} {c.stretch_range[0]:6.3g}-"
                f"{c.stretch_range[1]:<6.3g} {c.rms_error * 1e3:10.4g} {c.r_squared:9.6f}"
            )
        print(f"  stability: {result.stability.text()}")
        print(f"wrote {out}/ (material.json, fit.csv, fit_cases.csv, fit.png, inputs.json)")
    if not result.stability.stable:
        print(f"inflatables material fit: warning: the fitted law is {result.stability.text()}",
              file=sys.stderr)  # fmt: skip
    return EXIT_OK
