"""Simulate k(p), R(p) and H(p) of a particle and write tables, a plot and ParaView files.

Lengths are in mm and pressures carry a unit: --pressures 0,0.5,1psi or 0:6.89:11kPa.
Material constants and moduli on the command line are in kPa. Options that do not apply
to the chosen particle, model or contact are refused, not ignored. The run's size is
estimated before meshing and a run too big for the machine is refused unless --force.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..experiment.estimates import check, estimate
from ..experiment.protocol import PressureLimitError, Protocol
from ..experiment.simulate import pressures_mpa, simulate
from ..geometry.meshing import MeshingError
from ..geometry.particles import GeometryError
from ..moved import forwarded
from ..output.folder import OutputError, OutputWriteError, reserve
from ..solvers import ConvergenceError, SolverOptions
from ..units import kpa_to_psi
from . import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
from .options import (
    TYPED,
    add_fabrication_args,
    add_model_args,
    add_particle_args,
    material_uncertainty,
    model_from_args,
    particle_from_args,
    refuse_inapplicable,
    resolve_model,
)

USAGE = "%(prog)s [options] --out DIR  (see --help)"


HELP = "simulate one particle over a range of inflation pressures"


def add_args(p: argparse.ArgumentParser) -> None:
    add_particle_args(p)
    add_model_args(p)
    add_fabrication_args(p)


def _describe(result, args) -> None:
    spec, model = result.particle, result.model
    curve = result.curves[0]
    counts = curve.mesh_counts
    pillar = f", Ra = {spec.pillar_radius:g} mm" if spec.kind == "II" else ""
    print(f"type {spec.kind} particle: H = {spec.height:g} mm, R = {spec.radius:g} mm, "
          f"t = {spec.thickness:g} mm, r = {spec.fillet_radius:g} mm{pillar}; "
          f"{model.label()}; {len(result.curves)} trial(s)")  # fmt: skip
    print(f"mesh (seed {args.seed}): {counts['nodes']} nodes, {counts['tetrahedra']} "
          f"tetrahedra, {counts['cavity_triangles']} cavity triangles")  # fmt: skip
    print(curve.model_line)
    t = result.table()
    print(f"{'p (kPa)':>9} {'p (psi)':>8} {'k (N/mm)':>10} {'k/k0':>7} {'R (mm)':>8} "
          f"{'H (mm)':>8} {'V (mm^3)':>9} {'top1%':>7}")  # fmt: skip
    for i in range(len(t["pressure_kPa"])):
        print(f"{t['pressure_kPa'][i]:9.3f} {kpa_to_psi(t['pressure_kPa'][i]):8.3f} "
              f"{t['k_N_per_mm'][i]:10.4f} {t['k_over_k0'][i]:7.4f} "
              f"{t['radius_mm'][i]:8.3f} {t['height_mm'][i]:8.3f} "
              f"{t['cavity_volume_mm3'][i]:9.1f} {t['top1_strain'][i]:7.4f}")  # fmt: skip


def _fail(message: str, code: int) -> int:
    name = message.split(" = ", 1)[0]
    if name in TYPED:  # name the option as typed, not the parameter behind it
        message = f"{TYPED[name]}{message[len(name) :].replace(' = ', ' ', 1)}"
    print(f"inflatables simulate: error: {message}", file=sys.stderr)
    return code


def run(args: argparse.Namespace) -> int:
    try:
        resolve_model(args)
        spec = particle_from_args(args)
        springs = args.model == "springs"
        contact = args.contact or ("rough" if springs else "flat")
        refuse_inapplicable(args, {spec.kind, "springs" if springs else "continuum", contact})
        model = model_from_args(args, spec)
        uncertainty = material_uncertainty(args) if args.uncertainty else None
        pressures = pressures_mpa(args.pressures)
        solver = SolverOptions(method=args.solver, force_tol=args.force_tol)
        protocol = {
            "step": args.step,
            "closure": args.closure_mm,
            "max_strain": args.max_strain,
            "fit_closure": args.fit_closure_mm,
            "fit_max_strain": args.fit_max_strain,
            "fit_through_origin": args.fit_through_origin,
            "contact_threshold": args.contact_threshold,
            "moving": args.moving,
        }
        protocol = {k: v for k, v in protocol.items() if v is not None}
        closures = Protocol((0.0,), **protocol).closures(spec.radius)
        jobs = args.jobs or min(os.cpu_count() or 1, 4)
        size = estimate(spec, model.mesh_options.order, args.mesh_size,
                        len(set(pressures) | {0.0}), len(closures), args.trials, jobs)  # fmt: skip
        check(size, args.force)
        reservation = reserve(args.out, "simulate")
    except (GeometryError, ValueError, OutputError) as exc:
        return _fail(str(exc), EXIT_BAD_INPUT)
    if not args.quiet:
        print(f"estimate: {size.text()}", file=sys.stderr)
    with reservation:
        try:
            result = simulate(
                spec, model, args.pressures, trials=args.trials, seed=args.seed,
                mesh_size=args.mesh_size, solver=solver, protocol=protocol,
                progress=not args.quiet, jobs=args.jobs,
            )  # fmt: skip
        except (GeometryError, ValueError) as exc:
            return _fail(str(exc), EXIT_BAD_INPUT)
        except (PressureLimitError, ConvergenceError, MeshingError) as exc:
            return _fail(f"{exc}; no results were written", EXIT_FAILED)
        band = None
        if args.uncertainty:
            from ..identify.propagation import material_band

            assert uncertainty is not None
            try:
                band = material_band(result, uncertainty, jobs=args.jobs)
            except ValueError as exc:
                return _fail(f"--uncertainty: {exc}; no results were written", EXIT_BAD_INPUT)
            except (PressureLimitError, ConvergenceError) as exc:
                return _fail(f"--uncertainty: a run within the material's band gave no "
                             f"result: {exc}; no results were written", EXIT_FAILED)  # fmt: skip
        from ..output.files import write_result_files

        def write(folder: Path) -> None:
            if band is not None:
                from ..output.files import write_table
                from ..output.plots import plot_band

                write_table(folder / "uncertainty.csv", band.table())
                plot_band(band, folder / "k_band.png", title=f"{model.label()}: {band.note}")
            write_result_files(result, folder, not args.no_vtu)

        try:
            out = reservation.publish(write)
        except OutputWriteError as exc:
            return _fail(str(exc), EXIT_FAILED)
    if not args.quiet:
        _describe(result, args)
        sections = ", strain_section*.png" if result.strain_sections() else ""
        kept = (
            f"; your files {', '.join(reservation.kept)} were renamed" if reservation.kept else ""
        )
        if band is not None:
            print(f"material band ({band.note}; {band.runs} more runs):")
            for p, k, lo, hi in zip(band.pressure_kpa, band.k, band.k_low, band.k_high,
                                    strict=True):  # fmt: skip
                print(f"  {p:8.3f} kPa  k = {k:.4f} N/mm  [{lo:.4f}, {hi:.4f}] N/mm")
        extra = ", uncertainty.csv, k_band.png" if band is not None else ""
        print(f"wrote {out}/ (results.csv, force_displacement.csv, inputs.json, "
              f"k_over_k0.png{sections}{extra}{', vtu/' if not args.no_vtu else ''}) in "
              f"{result.wall_time:.1f} s{kept or ''}")  # fmt: skip
    return EXIT_OK


#: the option library moved to commands/options.py in 0.7 (the old place: until 0.8)
__getattr__ = forwarded(__name__, "inflatables.commands.options", (
    "DEFAULT_PRESET", "number", "positive", "SCOPED", "add_particle_args",
    "add_fabrication_args", "FABRICATION", "fabrication_from_args", "add_model_args",
    "refuse_inapplicable", "FLAGS", "particle_from_args", "contact_from_args",
    "constants_from_args", "model_from_args", "TYPED", "material_uncertainty",
    "resolve_model"))
