"""Design maps of an atlas: the surrogate's k/k0 - 1 (the sign and size of dk/dp), k0/t,
R/R0 at the highest pressure and the pressure held, over every pair of ratios, with their
uncertainty and the paper's particles marked, as an interactive page (DIR/maps.html,
offline: plotly's JavaScript embedded)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..design.atlas import atlas_warning, load_atlas
from ..design.targets import DesignError
from ..output.folder import OutputError, OutputWriteError, reserve
from . import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
from .options import number

USAGE = "%(prog)s --particle I|II [--atlas DIR] --out DIR"
HELP = "interactive design maps of an atlas (HTML)"


def add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--particle", choices=("I", "II"), required=True, help="particle type")
    p.add_argument("--atlas", default=None, metavar="DIR",
                   help="an atlas folder made by `inflatables sweep` (default: the shipped one)")
    p.add_argument("--grid", type=number(low=5, high=200, integer=True, what="grid points"),
                   default=41, help="grid points along each ratio (default 41)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quiet", action="store_true", help="no summary")


def run(args: argparse.Namespace) -> int:
    prog = "inflatables maps"
    start = time.perf_counter()
    try:
        surrogate = load_atlas(args.particle, None if args.atlas is None else Path(args.atlas))
        out = Path(args.out)
        reservation = reserve(out, "maps")
    except (DesignError, OutputError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    warning = atlas_warning(surrogate, None if args.atlas is None else Path(args.atlas))
    if warning:
        print(f"{prog}: warning: {warning}", file=sys.stderr)
    from ..design.maps import write_maps

    count = [0]

    def write(tmp: Path) -> None:
        count[0] = write_maps(tmp / "maps.html", surrogate, args.particle, args.grid)

    with reservation:
        try:
            reservation.publish(write)
        except OutputWriteError as exc:
            print(f"{prog}: error: {exc}", file=sys.stderr)
            return EXIT_FAILED
    if not args.quiet:
        print(f"wrote {out}/maps.html: {count[0]} maps of the type {args.particle} atlas "
              f"in {time.perf_counter() - start:.1f} s")  # fmt: skip
    return EXIT_OK
