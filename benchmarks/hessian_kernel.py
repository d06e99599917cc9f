"""The continuum Hessian kernel (issue 12, item 4): time per call, old against new.

Builds the default 1 mm eighth model of a type I particle (r/t = 0: 8176 DOFs, 10-node
tetrahedra), takes an inflated-and-compressed-looking state (the reference positions
stretched by 5%, so that no element is at rest), and times ``Hyperelastic.hessian`` with
the general invariant kernel (the tangent A_q formed at every point, then contracted)
against the kernel of a law of I1bar alone (neo-Hookean, Yeoh: no tangent formed), in the
same process, interleaved, median of ``--repeat`` calls each, on the threads numba has
(``--threads``). Also checks that both give the same blocks (to round-off) and times the
Mooney-Rivlin law, which keeps the general kernel.

    .venv/bin/python benchmarks/hessian_kernel.py [--mesh-size 1] [--repeat 15] [--threads 2]
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace

import numba
import numpy as np

from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.materials.files import PRESETS
from inflatables.materials.material import Material
from inflatables.terms.hyperelastic import hyperelastic


def _interleaved(first, second, x, repeat: int) -> tuple[float, float]:
    """Median wall times (ms) of ``first(x)`` and ``second(x)``, called in turn."""
    times: tuple[list[float], list[float]] = ([], [])
    for _ in range(repeat):
        for call, out in zip((first, second), times, strict=True):
            t0 = time.perf_counter()
            call(x)
            out.append(time.perf_counter() - t0)
    return statistics.median(times[0]) * 1e3, statistics.median(times[1]) * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--mesh-size", type=float, default=1.0)
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--threads", type=int, default=None)
    args = parser.parse_args()
    if args.threads:
        numba.set_num_threads(args.threads)
    spec = TypeI.from_ratios(r_over_t=0.0)
    mesh = mesh_particle(spec, args.mesh_size, 0, 2, "eighth")
    x = mesh.nodes * np.array([1.05, 0.97, 1.02])
    print(f"mesh {args.mesh_size:g} mm eighth: {mesh.n_nodes} nodes, {mesh.tets.shape[0]} "
          f"10-node tetrahedra; {numba.get_num_threads()} numba threads")  # fmt: skip
    materials = {"neo-hookean (paper)": PRESETS["paper-neo-hookean"],
                 "yeoh (default)": PRESETS["ecoflex-0050-yeoh"],
                 "mooney-rivlin": Material("mooney-rivlin", (0.02, 0.005))}  # fmt: skip
    print(f"{'law':22s} {'general (ms)':>13s} {'I1 kernel (ms)':>15s} {'speed-up':>9s} "
          f"{'max rel. diff':>13s}")  # fmt: skip
    gradients = {}
    for name, material in materials.items():
        fast = hyperelastic(mesh, material)
        general = replace(fast, i1_kernel=False)
        b_fast, b_general = fast.hessian(x).blocks, general.hessian(x).blocks  # compile
        diff = float(np.abs(b_fast - b_general).max() / np.abs(b_general).max())
        tg, tf = _interleaved(general.hessian, fast.hessian, x, args.repeat)
        print(f"{name:22s} {tg:13.1f} {tf:15.1f} {tg / tf:8.2f}x {diff:13.1e}")
        gradients[name] = (fast, general)
    print("\nenergy and gradient (value_and_gradient):")
    print(f"{'law':22s} {'general (ms)':>13s} {'I1 kernel (ms)':>15s} {'speed-up':>9s} "
          f"{'max rel. diff':>13s}")  # fmt: skip
    for name, (fast, general) in gradients.items():
        (e_f, g_f), (e_g, g_g) = fast.value_and_gradient(x), general.value_and_gradient(x)
        diff = max(abs(e_f - e_g) / abs(e_g), float(np.abs(g_f - g_g).max() / np.abs(g_g).max()))
        tg, tf = _interleaved(general.value_and_gradient, fast.value_and_gradient, x,
                              args.repeat)  # fmt: skip
        print(f"{name:22s} {tg:13.1f} {tf:15.1f} {tg / tf:8.2f}x {diff:13.1e}")


if __name__ == "__main__":
    main()
