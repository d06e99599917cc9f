"""Fit material constants (and geometry) to a particle's measured k(p): the inverse FE fit.

The continuum model is run by the experiments' protocol at the measured pressures and its
k(p) fitted to the measured k by least squares on k itself, weighted by the measured
standard deviation (:mod:`inflatables.identify.inverse`). --fit names the parameters: the law's
constants (C10, C20, ... ; moduli in kPa on output) and the particle's geometry fields
(cap_thickness, thickness, cavity_fillet_radius; mm). --experiments takes one of the
authors' type I files (k_vs_P_*.txt: pressure in psi, k and its std in N/mm) or an
`analyze` summary.csv. Writes DIR/material.json (a material file `simulate --material`
takes, with the standard errors and correlations of its constants), DIR/calibration.csv
(parameter, value, standard error, unit), DIR/curves.csv (measured, initial and fitted
k per pressure) and DIR/calibration.png.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from ..geometry.particles import GeometryError
from ..identify.inverse import (
    MAX_MISFIT,
    CalibrationError,
    MeasuredParticle,
    Setup,
    calibrate,
    check_identifiable,
    parameter_kinds,
)
from ..materials.files import (
    MaterialFile,
    MaterialFileError,
    Uncertainty,
    find_material,
    write_material,
)
from ..materials.laws import LAWS
from ..measured.authors import DataError, implausible_stiffness, load_measured
from ..output.files import write_table
from ..output.folder import OutputError, OutputWriteError, reserve, write_marker
from ..version import __version__
from . import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
from .options import (
    DEFAULT_PRESET,
    add_fabrication_args,
    add_particle_args,
    fabrication_from_args,
    number,
    particle_from_args,
    positive,
)

USAGE = "%(prog)s --experiments FILE --law LAW --fit NAMES --out DIR [particle options]"
HELP = "fit material constants (and geometry) to a particle's measured k(p)"


def add_args(p: argparse.ArgumentParser) -> None:
    add_particle_args(p)
    add_fabrication_args(p)
    g = p.add_argument_group("calibration")
    g.add_argument(
        "--experiments",
        required=True,
        metavar="FILE",
        help="measured k(p): an authors' k_vs_P_*.txt file or an analyze summary.csv",
    )
    g.add_argument("--law", choices=list(LAWS), default="yeoh", help="the law (default yeoh)")
    g.add_argument(
        "--fit",
        required=True,
        metavar="NAMES",
        help="parameters to fit, comma separated, e.g. C10,C20 or C10,cap_thickness",
    )
    g.add_argument("--material", default=None, metavar="PRESET|FILE",
                   help="starting constants (default: the law's preset; required for "
                   "mooney-rivlin and ogden)")  # fmt: skip
    g.add_argument("--kappa-ratio", type=positive(), default=None,
                   help="bulk / shear modulus (default: the material's, 1000)")  # fmt: skip
    g.add_argument("--friction", type=number(low=0.0, infinite=True), default=0.15,
                   help="flat plates: friction mu (default 0.15)")  # fmt: skip
    g.add_argument("--mesh-size", type=positive("mm"), default=2.0,
                   help="edge length in mm (default 2: a forward run in about 30 s)")  # fmt: skip
    g.add_argument("--seed", type=number(low=0, integer=True), default=0, help="mesh seed")
    g.add_argument("--closure-mm", type=positive("mm"), default=None,
                   help="total plate closure in mm (default 2, the experiments')")  # fmt: skip
    g.add_argument(
        "--relative-sigma",
        type=number(low=0.0, high=1.0, low_open=True, high_open=True),
        default=0.02,
        help="sigma / k where the data give no standard deviation (default 0.02)",
    )
    g.add_argument("--max-runs", type=number(low=2, integer=True), default=60,
                   help="forward runs before giving up (default 60)")  # fmt: skip
    g.add_argument("--max-misfit", type=number(low=0.0, low_open=True), default=100 * MAX_MISFIT,
                   metavar="PERCENT",
                   help="the largest RMS relative error of the fitted k against the measured "
                   f"k that is a result, in %% (default {100 * MAX_MISFIT:g}%%); a fit that "
                   "ends further away is an error (exit 3) and writes nothing")  # fmt: skip
    g.add_argument("--jobs", type=number(low=1, integer=True), default=2,
                   help="processes for the forward runs (default 2)")  # fmt: skip
    g.add_argument("--out", required=True, help="output folder")
    g.add_argument("--quiet", action="store_true", help="no progress or table")


def _shown(value: float, unit: str) -> tuple[float, str]:
    return (value * 1e3, "kPa") if unit == "MPa" else (value, unit)


def run(args: argparse.Namespace) -> int:
    start = time.perf_counter()

    def fail(message: str, code: int) -> int:
        print(f"inflatables calibrate: error: {message}", file=sys.stderr)
        return code

    try:
        particle = particle_from_args(args)
        measured = load_measured(Path(args.experiments))
        preset = args.material or DEFAULT_PRESET.get(args.law)
        if preset is None:
            raise ValueError(f"--law {args.law}: no preset; give the starting --material FILE")
        try:
            start_material = find_material(preset).material
        except MaterialFileError as exc:
            raise ValueError(f"--material {preset}: {exc}") from None
        if start_material.law != args.law:
            raise ValueError(f"--material {preset} is a {start_material.law} law, not {args.law}")
        fit = tuple(n.strip() for n in args.fit.split(",") if n.strip())
        protocol = () if args.closure_mm is None else (("closure", args.closure_mm),)
        setup = Setup(args.law, tuple(start_material.constants),
                      kappa_ratio=args.kappa_ratio or start_material.kappa_ratio,
                      friction=args.friction, mesh_size=args.mesh_size, seed=args.seed,
                      protocol=protocol,
                      fabrication=fabrication_from_args(args, particle))  # fmt: skip
        target = MeasuredParticle(particle, measured.pressure_kpa, measured.k, measured.k_std,
                        label=Path(args.experiments).name)  # fmt: skip
        check_identifiable(setup, fit, parameter_kinds(args.law, len(setup.constants), fit,
                                                       particle))  # fmt: skip
        reservation = reserve(args.out, "calibrate")
    except (GeometryError, DataError, ValueError, OutputError) as exc:
        return fail(f"{exc}; nothing was written", EXIT_BAD_INPUT)
    warning = implausible_stiffness(measured.k, f"the measured k of {args.experiments}")
    if warning:
        print(f"inflatables calibrate: warning: {warning}", file=sys.stderr)
    if not args.quiet:
        geometry = any(kind == "geometry" for kind, _ in
                       parameter_kinds(args.law, len(setup.constants), fit, particle))  # fmt: skip
        print(_estimate(args, particle, len(measured.k), len(fit), warm=not geometry),
              file=sys.stderr)  # fmt: skip
    progress = None if args.quiet else (lambda line: print(line, file=sys.stderr, flush=True))
    with reservation:
        try:
            result = calibrate([target], setup, fit, args.relative_sigma, args.jobs,
                               args.max_runs, progress=progress,
                               max_misfit=args.max_misfit / 100)  # fmt: skip
        except ValueError as exc:
            return fail(f"{exc}; nothing was written", EXIT_BAD_INPUT)
        except CalibrationError as exc:
            return fail(f"{exc}; nothing was written", EXIT_FAILED)
        names = list(result.names)
        shown = [_shown(v, u) for v, u in zip(result.values, result.units, strict=True)]
        errors = [_shown(s, u)[0] for s, u in zip(result.standard_errors, result.units,
                                                  strict=True)]  # fmt: skip
        table = {"parameter": names, "value": [v for v, _ in shown], "standard_error": errors,
                 "unit": [u for _, u in shown],
                 "initial": [_shown(v, u)[0] for v, u in zip(result.initial, result.units,
                                                             strict=True)]}  # fmt: skip
        curves = {"pressure_kPa": measured.pressure_kpa, "k_measured_N_per_mm": measured.k,
                  "k_std_N_per_mm": measured.k_std, "k_initial_N_per_mm": result.k_initial[0],
                  "k_fitted_N_per_mm": result.k_fitted[0]}  # fmt: skip
        entry = MaterialFile(
            Path(args.out).resolve().name,
            result.material,
            _material_uncertainty(result, setup),
            fit=_report(result, args),
        )

        def write(tmp: Path) -> None:
            from ..output.plots import plot_calibration

            write_material(tmp / "material.json", entry)
            write_table(tmp / "calibration.csv", table)
            write_table(tmp / "curves.csv", curves)
            plot_calibration(curves, tmp / "calibration.png",
                             title=f"{args.law} fit of {', '.join(names)} to "
                             f"{Path(args.experiments).name}")  # fmt: skip
            write_marker(
                tmp,
                {
                    "tool": "inflatables",
                    "version": __version__,
                    "command": "calibrate",
                    "experiments": str(args.experiments),
                    "particle": particle.describe(),
                    "fabrication": result.fabrication.describe(),
                    "law": args.law,
                    "fit": names,
                    "mesh_size_mm": args.mesh_size,
                    "friction": args.friction,
                    "runs": result.runs,
                    "wall_time_s": time.perf_counter() - start,
                },
            )

        try:
            out = reservation.publish(write)
        except OutputWriteError as exc:
            return fail(str(exc), EXIT_FAILED)
    if not args.quiet:
        print(f"{args.law} calibration on {Path(args.experiments).name}: {result.runs} forward "
              f"runs, {result.wall_time:.0f} s; s = {result.residual_std:.3g} (RMS residual "
              "in measurement standard deviations)")  # fmt: skip
        print(f"  {'parameter':<16} {'value':>11} {'std. error':>11}  unit")
        for i, n in enumerate(names):
            print(f"  {n:<16} {shown[i][0]:11.5g} {errors[i]:11.3g}  {shown[i][1]}")
        if len(names) > 1:
            print("  correlation: " + np.array2string(result.correlation, precision=3))
        print(f"  {'p (kPa)':>8} {'k meas':>9} {'k fit':>9}  (N/mm)")
        for p, km, kf in zip(measured.pressure_kpa, measured.k, result.k_fitted[0], strict=True):
            print(f"  {p:8.3f} {km:9.4f} {kf:9.4f}")
        print(f"wrote {out}/ (material.json, calibration.csv, curves.csv, calibration.png, "
              "inputs.json)")  # fmt: skip
    return EXIT_OK


#: A forward run started warm against a cold one (issue 31: the Yeoh type I curve 1.9 s
#: against 5.7 s; calibrate on the authors' 0 mm particle 60.5 s against 101 s).
WARM_FRACTION = 0.35


def _estimate(args: argparse.Namespace, particle, pressures: int, parameters: int,
              warm: bool = True) -> str:  # fmt: skip
    """What the fit will cost, said before it starts: a forward run's time (the estimate
    of :mod:`inflatables.experiment.estimates`) times the runs of a typical fit, 3 to 6
    trust-region iterations of one run plus one per parameter (the Jacobian's columns),
    ``--jobs`` at a time, every run after the first started warm unless the geometry is
    fitted (:data:`WARM_FRACTION` of a cold one); at most ``--max-runs``."""
    from ..experiment.estimates import duration, estimate
    from ..experiment.protocol import Protocol

    closures = Protocol((0.0,), **({} if args.closure_mm is None else
                                   {"closure": args.closure_mm})).closures(particle.radius)
    run = estimate(particle, 2, args.mesh_size, pressures, len(closures))
    warm_run = run.seconds * (WARM_FRACTION if warm else 1.0)
    per_iteration = math.ceil((1 + parameters) / args.jobs) * warm_run
    low = run.seconds + 3 * per_iteration - warm_run  # the first run is cold
    high = min(low + 3 * per_iteration, run.seconds + args.max_runs * warm_run)
    text = (f"calibrate: a forward run takes about {duration(run.seconds)} ({pressures} "
            f"pressures, {run.nodes} nodes); a fit of {parameters} parameter(s) runs "
            f"{1 + parameters} a trust-region iteration, {args.jobs} at a time: about "
            f"{duration(low)} to {duration(high)} for 3-6 iterations (at most "
            f"{args.max_runs} runs, --max-runs)")  # fmt: skip
    if run.compile_seconds:
        text += f", plus about {duration(run.compile_seconds)} to compile the kernels first"
    return text + " (an estimate)"


def _material_uncertainty(result, setup: Setup) -> Uncertainty:
    """Standard errors and correlations of the law's constants (0 for those not fitted)."""
    from ..materials.laws import get_law

    cnames = get_law(setup.law).constant_names(len(setup.constants))
    index = {n: i for i, n in enumerate(result.names)}
    se = [result.standard_errors[index[n]] if n in index else 0.0 for n in cnames]
    corr = np.eye(len(cnames))
    for a, na in enumerate(cnames):
        for b, nb in enumerate(cnames):
            if na in index and nb in index:
                corr[a, b] = float(np.nan_to_num(result.correlation[index[na], index[nb]]))
    return Uncertainty(tuple(map(float, se)), tuple(map(tuple, corr)),
                       note="standard errors and correlations of an inverse FE fit to measured "
                       "k(p) (cov = s^2 (J^T J)^-1); constants not fitted have 0")  # fmt: skip


def _report(result, args) -> dict:
    return {"method": "inverse FE fit to k(p)", "experiments": str(args.experiments),
            "fitted": list(result.names),
            "values": {n: _shown(v, u)[0] for n, v, u in zip(result.names, result.values,
                                                             result.units, strict=True)},
            "units": {n: _shown(0.0, u)[1] for n, u in zip(result.names, result.units,
                                                          strict=True)},
            "residual_std_in_sigma": result.residual_std, "forward_runs": result.runs,
            "wall_time_s": result.wall_time, "mesh_size_mm": args.mesh_size,
            "message": result.message}  # fmt: skip
