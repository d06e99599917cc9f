"""Benchmark: one full k(p) curve of a type I particle with FIRE, Newton and quasi-Newton.

The spring network's speed: r/t = 0, a = 0, the paper's mesh (1 mm), 11 pressures 0..1 psi, every
equilibrium to |F| < 1e-12 u_l/<l0>. All methods run in this process on the same mesh;
the script prints iterations, wall time, the speed ratios against FIRE, peak memory,
where the time goes, and whether each method lands on FIRE's k(p) (within 0.5%).

    .venv/bin/python benchmarks/bench_curve.py [--methods fire,newton,quasi-newton]
        [--pressures 11] [--mesh-size 1.0] [--jobs 1]
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from inflatables.experiment.curve import run_curve
from inflatables.experiment.protocol import Protocol
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.models.network import SpringModel
from inflatables.solvers import SolverOptions
from inflatables.units import PSI_IN_KPA


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def profile(spec, model, mesh, protocol, method) -> None:
    """Where the time goes: the biggest internal-time entries of a profiled run."""
    import cProfile
    import pstats

    prof = cProfile.Profile()
    prof.enable()
    run_curve(spec, model, mesh, protocol, SolverOptions(method=method), jobs=1)
    prof.disable()
    st = pstats.Stats(prof)
    total = sum(v[2] for v in st.stats.values())
    rows = sorted(st.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:10]
    print(f"  where the time goes (profiled run, {total:.1f} s of internal time):")
    for (file, line, name), (_, calls, tottime, _, _) in rows:
        where = f"{file.rsplit('/', 1)[-1]}:{name}" if line else name
        print(f"    {100 * tottime / total:5.1f}%  {tottime:6.2f} s  {calls:7d} calls  {where}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--methods", default="fire,newton,quasi-newton")
    parser.add_argument("--pressures", type=int, default=11)
    parser.add_argument("--mesh-size", type=float, default=1.0)
    parser.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="processes for the compression sweeps (the CLI default is "
        "the number of cores, at most 4)",
    )
    parser.add_argument(
        "--profile", default="quasi-newton", help="method to profile once more (empty: none)"
    )
    args = parser.parse_args()

    spec = TypeI()
    t0 = time.perf_counter()
    mesh = mesh_particle(spec, args.mesh_size, seed=0)
    t_mesh = time.perf_counter() - t0
    protocol = Protocol(tuple(np.linspace(0, PSI_IN_KPA * 1e-3, args.pressures)))
    model = SpringModel(a=0.0)
    print(
        f"mesh: {mesh.counts()}, <l0> = {mesh.mean_edge_length():.3f} mm, "
        f"gmsh {t_mesh:.2f} s; {args.pressures} pressures x "
        f"{1 + len(protocol.closures(spec.radius))} equilibria"
    )
    run_curve(spec, model, mesh, Protocol((0.0,)), SolverOptions())  # JIT and block test
    curves = {}
    for method in args.methods.split(","):
        start = time.perf_counter()
        curve = run_curve(spec, model, mesh, protocol, SolverOptions(method=method), jobs=args.jobs)
        wall = time.perf_counter() - start
        curves[method] = (curve, wall)
        s = curve.solver_stats
        per_eq = np.array([it for r in curve.records for it in r.iterations])
        print(
            f"\n{method}: {wall:.1f} s wall, {s['equilibria']} equilibria, "
            f"{s['iterations']} iterations (median {np.median(per_eq):.0f}, max "
            f"{per_eq.max()} per equilibrium), largest final force {s['max_force_N']:.2e} N "
            f"(tolerance {s['force_tol_N']:.2e} N), peak RSS so far {peak_rss_mb():.0f} MB"
        )
        print(
            f"  time in minimisers {s['time_s']:.1f} s; k0 = {curve.k0:.4f} N/mm, "
            f"k/k0 at 1 psi = {curve.stiffness[-1] / curve.k0:.4f}"
        )
        timed = {k: s[k] for k in ("t_factor", "t_solve", "t_hessian") if k in s}
        print(
            f"  factorisations {s.get('factorizations', 0)}, energy+gradient evaluations "
            f"{s.get('evaluations', '-')}, "
            + ", ".join(f"{k[2:]} {v:.1f} s" for k, v in timed.items())
        )
        if args.profile and method == args.profile:
            profile(spec, model, mesh, protocol, method)
    if "quasi-newton" in curves and args.jobs == 1:
        start = time.perf_counter()
        run_curve(spec, model, mesh, protocol, SolverOptions(), jobs=2)
        wall = time.perf_counter() - start
        print(
            f"\nquasi-newton with the compression sweeps in 2 processes (2 cores): "
            f"{wall:.1f} s wall"
        )
    if "fire" in curves:
        fire_curve, fire_wall = curves["fire"]
        for method, (curve, wall) in curves.items():
            if method == "fire":
                continue
            dev = np.abs(curve.stiffness / fire_curve.stiffness - 1).max()
            print(
                f"\n{method}/FIRE speed ratio: {fire_wall / wall:.1f}x faster; largest k "
                f"difference from FIRE over the curve: {100 * dev:.3f}% "
                f"({'same state' if dev < 0.005 else 'DIFFERENT STATE'} at the 0.5% level)"
            )


if __name__ == "__main__":
    main()
