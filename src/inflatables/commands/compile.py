"""Compile the Numba kernels into their cache, once after installing: ``inflatables
compile``. The kernels are compiled on first use and kept in Numba's cache (beside the
package's sources, or the user's cache where those are read-only; ``NUMBA_CACHE_DIR``
overrides), so the first run after installing is slower than later ones by the compile
time (about 8 s for the continuum model, 2 s for the spring network on 2 cores). This
command pays that once: it runs a tiny curve of every model and law family on a coarse
mesh (the continuum model with a polynomial, an invariant and a stretch-based law, the
spring network, both plates) and the CAD check, so that every kernel a run uses is
compiled with the argument types that run passes. The README's first command runs it.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable

import numpy as np

from . import EXIT_FAILED, EXIT_OK

USAGE = "%(prog)s [--quiet]"
HELP = "compile the Numba kernels into their cache (once, after installing)"


def _curves() -> list[tuple[str, Callable[[], object]]]:
    """What is run, by label: a tiny curve of each model and law family."""
    from ..experiment.simulate import simulate
    from ..geometry.particles import TypeI
    from ..materials.material import Material
    from ..models.contact import FlatContact, RoughContact
    from ..models.continuum import ContinuumModel
    from ..models.network import SpringModel

    spec = TypeI.from_ratios(r_over_t=0.0)
    protocol = {"closure": 0.7}  # two closure steps: the predictor's path too
    pressures = "0,0.25psi"

    def curve(model, mesh_size: float = 3.0):
        return lambda: simulate(spec, model, pressures, mesh_size=mesh_size, protocol=protocol,
                                jobs=1)  # fmt: skip

    def law(name: str, constants: tuple[float, ...]):
        return ContinuumModel(material=Material(name, constants, kappa_ratio=1000.0))

    return [
        ("continuum, Yeoh (polynomial laws), flat plates", curve(ContinuumModel())),
        ("continuum, Mooney-Rivlin (invariant laws)", curve(law("mooney-rivlin", (0.02, 0.01)))),
        ("continuum, Ogden (stretch-based laws)", curve(law("ogden", (0.06, 2.0)))),
        ("continuum, rough plates", curve(ContinuumModel(contact=RoughContact()))),
        ("spring network, rough plates", curve(SpringModel(a=0.0), 2.0)),
        ("spring network, flat plates", curve(SpringModel(a=0.0, contact=FlatContact()), 2.0)),
    ]


def _cad_check() -> None:
    from ..export.cad import self_intersections

    nodes = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    self_intersections(nodes, np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]))


def compile_kernels(progress: Callable[[str, float], None] | None = None) -> float:
    """Run everything that compiles a kernel (:func:`_curves`, the CAD check); returns the
    wall time (s). ``progress(label, seconds)`` after each."""
    start = time.perf_counter()
    for label, run in [*_curves(), ("CAD self-intersection check", _cad_check)]:
        t = time.perf_counter()
        run()
        if progress is not None:
            progress(label, time.perf_counter() - t)
    return time.perf_counter() - start


def add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quiet", action="store_true", help="no progress")


def run(args: argparse.Namespace) -> int:
    def said(label: str, seconds: float) -> None:
        if not args.quiet:
            print(f"  {label}: {seconds:.1f} s", file=sys.stderr, flush=True)

    if not args.quiet:
        print("inflatables compile: compiling the kernels into Numba's cache (once after "
              "installing; about 45 s)", file=sys.stderr)  # fmt: skip
    try:
        seconds = compile_kernels(said)
    except Exception as exc:  # a kernel that does not compile is a broken install
        print(f"inflatables compile: error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_FAILED
    if not args.quiet:
        from ..experiment.estimates import compile_seconds

        left = compile_seconds(2) + compile_seconds(1)
        state = "cached" if left == 0 else f"NOT all cached ({left:.0f} s still to compile)"
        print(f"compiled in {seconds:.1f} s; the kernels are {state}")
    return EXIT_OK
