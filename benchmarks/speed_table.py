"""The curves issue 12 times: one 11-pressure k(p) curve (0 to 1 psi) at the default 1 mm
mesh on 2 cores, for the continuum readings (the paper's neo-Hookean with its uniform
wall, the default Yeoh) at r/t = 0 and 2, and the spring network (r/t = 0, 180 kPa).

Prints the wall time and k of each, and the solver's work per equilibrium: Newton (or
quasi-Newton) iterations and factorisations, over the inflation and the closure steps
together (issue 31's targets: <= 4 and <= 2). ``--save`` writes them, ``--compare``
prints the largest relative change of k against a saved run (run the old code with
``PYTHONPATH=<old checkout>/src`` to get the baseline in the same way). ``--cold`` also
times the first run after installing: the README's continuum command in a fresh process
on an empty Numba cache (``NUMBA_CACHE_DIR``) against the same command on the cache it
filled, and the first run after ``inflatables compile`` on an empty cache (issue 31's
target: within 3 s).

    .venv/bin/python benchmarks/speed_table.py [--jobs 2] [--only NAME] [--cold]
        [--save F] [--compare F]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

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


COLD_COMMAND = ["simulate", "--model", "yeoh", "--mesh-size", "2", "--pressures", "0,0.5psi",
                "--no-vtu", "--jobs", "1", "--quiet"]  # fmt: skip


def cold_start(repeats: int = 2) -> dict:
    """Wall times (s) of the continuum command in a fresh process: on an empty Numba cache
    (``cold``) and on the cache that run filled (``warm``), and the first run after
    ``inflatables compile`` on an empty cache (``compiled``, the README's way; the compile
    itself in ``compile``), ``repeats`` of each."""
    out: dict[str, list[float]] = {"cold": [], "warm": [], "compile": [], "compiled": []}

    def timed(args: list[str], env: dict) -> float:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "inflatables", *args], env=env, check=True)
        return time.perf_counter() - start

    for _ in range(repeats):
        for first in ("cold", "compile"):
            root = Path(tempfile.mkdtemp(prefix="inflatables-cold-"))
            try:
                env = {**os.environ, "NUMBA_CACHE_DIR": str(root / "numba")}
                if first == "compile":
                    out["compile"].append(timed(["compile", "--quiet"], env))
                runs = ("cold", "warm") if first == "cold" else ("compiled",)
                for kind in runs:
                    out[kind].append(timed([*COLD_COMMAND, "--out", str(root / kind)], env))
            finally:
                shutil.rmtree(root, ignore_errors=True)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--only", default=None, help="run the cases whose name contains this")
    parser.add_argument("--save", default=None)
    parser.add_argument("--compare", default=None)
    parser.add_argument("--cold", action="store_true", help="also time a cold first run")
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
        stats = [c.solver_stats for c in result.curves]
        equilibria = sum(st["equilibria"] for st in stats)
        per = {key: sum(st[key] for st in stats) / equilibria
               for key in ("iterations", "factorizations")}  # fmt: skip
        out[name] = {"wall_s": wall, "k": k, "equilibria": equilibria,
                     "iterations_per_equilibrium": per["iterations"],
                     "factorizations_per_equilibrium": per["factorizations"]}  # fmt: skip
        print(f"{name:40s} {wall:7.1f} s   k0 = {k[0]:.6f} N/mm, k(1 psi) = {k[-1]:.6f} N/mm; "
              f"{equilibria} equilibria, {per['iterations']:.1f} iterations and "
              f"{per['factorizations']:.1f} factorisations each", flush=True)  # fmt: skip
    if args.cold:
        times = cold_start()
        out["cold start"] = times
        cold, warm = np.median(times["cold"]), np.median(times["warm"])
        compiled = np.median(times["compiled"])
        print(f"{'first run (empty Numba cache)':40s} {cold:7.1f} s against {warm:.1f} s on the "
              f"cache it filled: {cold - warm:+.1f} s ({' '.join(COLD_COMMAND)})")
        print(f"{'first run after inflatables compile':40s} {compiled:7.1f} s against "
              f"{warm:.1f} s: {compiled - warm:+.1f} s (the compile: "
              f"{np.median(times['compile']):.1f} s, once)")
    if args.save:
        with open(args.save, "w") as fh:
            json.dump(out, fh, indent=1)
    if args.compare:
        with open(args.compare) as fh:
            before = json.load(fh)
        print(f"\n{'curve':40s} {'before':>9s} {'now':>9s} {'speed-up':>9s}  largest change of k")
        for name, now in out.items():
            if name not in before or "k" not in now:
                continue
            a, b = np.array(before[name]["k"]), np.array(now["k"])
            rel = float(np.max(np.abs(a - b) / np.abs(a)))
            t0, t1 = before[name]["wall_s"], now["wall_s"]
            print(f"{name:40s} {t0:8.1f}s {t1:8.1f}s {t0 / t1:8.2f}x  {rel:.1e}")


if __name__ == "__main__":
    main()
