"""Build it and check it elsewhere: ``inflatables export cad``.

``cad`` writes the particle the options describe (the same spec ``simulate`` meshes) as
DIR/particle.step (the exact OpenCASCADE solid, mm, editable in CAD) and
DIR/particle.stl (its triangulated surface, mm), with the inlet bore and, for type II,
the pillar channels as options (:mod:`inflatables.cad`); it checks the STEP solid's
volume against the spec's analytic one and the STL for watertightness and enclosed
volume, and writes DIR/cad.csv (the checks), DIR/render.png (an outside view and the
section y = 0) and DIR/inputs.json.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import __version__
from ..geometry import GeometryError
from ..io import write_table
from ..meshing import MeshingError
from ..output_folder import OutputError, OutputWriteError, reserve, write_marker
from . import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
from .simulate import add_particle_args, number, particle_from_args, positive

USAGE = "%(prog)s cad [particle options as simulate] --out DIR  (see --help)"
HELP = "the particle as CAD (STEP, STL)"


def add_args(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="what", required=True)
    cad = sub.add_parser("cad", help="the particle solid as STEP and STL (mm)",
                         description=__doc__, usage=USAGE)  # fmt: skip
    add_particle_args(cad)
    g = cad.add_argument_group("inlet and output")
    g.add_argument("--inlet-hole-mm", type=number("mm", low=0.0), default=0.0, metavar="MM",
                   help="radius of the bore for the inlet tube on the axis through the top "
                   "wall (type II: down the pillar to the mid-plane); default 0, none")  # fmt: skip
    g.add_argument("--channels", type=number(low=0, high=12, integer=True), default=0,
                   help="type II: radial channels in the mid-plane from the bore through "
                   "the pillar into the cavity (default 0)")  # fmt: skip
    g.add_argument("--channel-radius-mm", type=positive("mm"), default=None, metavar="MM",
                   help="type II: the channels' radius (default: the bore's)")  # fmt: skip
    g.add_argument("--stl-size-mm", type=positive("mm"), default=None, metavar="MM",
                   help="the STL's edge length (default min(t/2, 1 mm))")  # fmt: skip
    g.add_argument("--out", required=True, help="output folder")
    g.add_argument("--quiet", action="store_true", help="no table on stdout")


def run(args: argparse.Namespace) -> int:
    from ..cad import Inlet, export_cad, read_stl, render

    def fail(message: str, code: int) -> int:
        print(f"inflatables export {args.what}: error: {message}", file=sys.stderr)
        return code

    try:
        spec = particle_from_args(args)
        radius = args.channel_radius_mm
        radius = args.inlet_hole_mm if radius is None else radius
        inlet = Inlet(float(args.inlet_hole_mm), int(args.channels),
                      float(radius) if args.channels else 0.0)  # fmt: skip
        try:
            inlet.check(spec)
        except ValueError as exc:
            flags = {"inlet_radius": "--inlet-hole-mm", "channels": "--channels",
                     "channel_radius": "--channel-radius-mm"}  # fmt: skip
            name = str(exc).split(" = ")[0].split(":")[0]
            raise ValueError(f"{flags.get(name, name)}: {exc}") from None
        reservation = reserve(args.out)
    except (GeometryError, ValueError, OutputError) as exc:
        return fail(f"{exc}; nothing was written", EXIT_BAD_INPUT)
    result = None
    with reservation:

        def write(tmp: Path) -> None:
            nonlocal result
            result = export_cad(spec, tmp, inlet, args.stl_size_mm)
            render(read_stl(result.stl), tmp / "render.png",
                   title=f"type {spec.kind}: " + ", ".join(
                       f"{k} = {v:g}" for k, v in spec.describe().items()
                       if k.endswith("_over_t")))  # fmt: skip
            write_table(tmp / "cad.csv", {
                "file": ["particle.step", "particle.stl"],
                "volume_mm3": [result.volume_step, result.volume_stl],
                "expected_volume_mm3": [result.volume_expected] * 2,
                "relative_difference": [result.volume_step / result.volume_expected - 1,
                                        result.volume_stl / result.volume_expected - 1],
                "triangles": ["", result.triangles],
                "watertight": ["solid", result.watertight],
            })  # fmt: skip
            write_marker(tmp, {"tool": "inflatables", "version": __version__,
                               "command": "export cad", "particle": spec.describe(),
                               "inlet_hole_mm": inlet.inlet_radius,
                               "channels": inlet.channels,
                               "channel_radius_mm": inlet.channel_radius,
                               "units": "mm"})  # fmt: skip

        try:
            out = reservation.publish(write)
        except MeshingError as exc:
            return fail(f"{exc}; nothing was written", EXIT_FAILED)
        except OutputWriteError as exc:
            return fail(str(exc), EXIT_FAILED)
    assert result is not None
    if not args.quiet:
        rel = result.volume_step / result.volume_expected - 1
        print(f"particle.step: OpenCASCADE volume {result.volume_step:.3f} mm^3 (expected "
              f"{result.volume_expected:.3f} mm^3, {rel:+.1e})")  # fmt: skip
        print(f"particle.stl: {result.triangles} triangles, "
              f"{'watertight' if result.watertight else 'NOT watertight'}, enclosing "
              f"{result.volume_stl:.3f} mm^3 "
              f"({result.volume_stl / result.volume_step - 1:+.1e})")  # fmt: skip
        print(f"wrote {out}/ (particle.step, particle.stl, cad.csv, render.png, inputs.json)")
    return EXIT_OK
