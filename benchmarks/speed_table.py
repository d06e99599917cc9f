"""The curves issue 12 times: one 11-pressure k(p) curve (0 to 1 psi) at the default 1 mm
mesh on 2 cores, for the continuum readings (the paper's neo-Hookean with its uniform
wall, the default Yeoh) at r/t = 0 and 2, and the spring network (r/t = 0, 180 kPa).

Prints the wall time and k of each; ``--save`` writes them, ``--compare`` prints the
largest relative change of k against a saved run (run the old code with
``PYTHONPATH=<old checkout>/src`` to get the baseline in the same way).

    .venv/bin/python benchmarks/speed_table.py [--jobs 2] [--only NAME] [--save F] [--compare F]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from inflatables import PRESETS, ContinuumModel, SpringModel, TypeI, simulate

PRESSURES = ",".join(f"{v:g}" for v in np.linspace(0, 1, 11)) + "psi"


def cases():
    nh = ContinuumModel(material=PRESETS["paper-neo-hookean"])
    for r_over_t in (0.0, 2.0):
        yield (
            f"continuum neo-Hookean (paper) r/t={r_over_t:g}",
            dict(particle=TypeI.from_ratios(r_over_t=r_over_t, cavity_corner="offset"), model=nh),
        )
        yield (
            f"continuum Yeoh (default) r/t={r_over_t:g}",
            dict(particle=TypeI.from_ratios(r_over_t=r_over_t), model=ContinuumModel()),
        )
    yield "springs r/t=0 (180 kPa)", dict(particle=TypeI.from_ratios(r_over_t=0.0),
                                          model=SpringModel(a=0.0))  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--only", default=None, help="run the cases whose name contains this")
    parser.add_argument("--save", default=None)
    parser.add_argument("--compare", default=None)
    args = parser.parse_args()
    simulate(particle=TypeI(), model=ContinuumModel(), pressures="0kPa", mesh_size=3.0,
             jobs=1)  # compile the kernels outside the timings  # fmt: skip
    out = {}
    for name, kw in cases():
        if args.only and args.only not in name:
            continue
        start = time.perf_counter()
        result = simulate(**kw, pressures=PRESSURES, mesh_size=1.0, jobs=args.jobs)
        wall = time.perf_counter() - start
        k = [float(v) for v in result.table()["k_N_per_mm"]]
        out[name] = {"wall_s": wall, "k": k}
        print(f"{name:40s} {wall:7.1f} s   k0 = {k[0]:.6f} N/mm, k(1 psi) = {k[-1]:.6f} N/mm",
              flush=True)  # fmt: skip
    if args.save:
        with open(args.save, "w") as fh:
            json.dump(out, fh, indent=1)
    if args.compare:
        with open(args.compare) as fh:
            before = json.load(fh)
        print(f"\n{'curve':40s} {'before':>9s} {'now':>9s} {'speed-up':>9s}  largest change of k")
        for name, now in out.items():
            if name not in before:
                continue
            a, b = np.array(before[name]["k"]), np.array(now["k"])
            rel = float(np.max(np.abs(a - b) / np.abs(a)))
            t0, t1 = before[name]["wall_s"], now["wall_s"]
            print(f"{name:40s} {t0:8.1f}s {t1:8.1f}s {t0 / t1:8.2f}x  {rel:.1e}")


if __name__ == "__main__":
    main()
