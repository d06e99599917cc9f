"""Benchmark: one type II k(p) curve with each model, on all local cores.

The type II model's cost and convergence: particle A of the authors' key (r/t = 1.5, Ra/t =
6, R/t = 10, H/t = 5, t = 2 mm: R = 20 mm, H = 10 mm), the continuum model (default Ecoflex
Yeoh reading) and the spring network (a = 0, calibrated to the same 87 kPa), the pressures
and mesh of the ``type-ii-paper`` study unless given. The compression sweeps of the
pressures run in ``--jobs`` processes (the CLI default). Prints wall time, CPU time, DOFs,
equilibria, Newton/quasi-Newton iterations and k/k0 per pressure.

    .venv/bin/python benchmarks/bench_type_ii.py [--label A] [--mesh-size 2]
        [--pressures 0:1:5psi] [--jobs 2] [--models continuum,springs]
"""

from __future__ import annotations

import argparse
import os
import resource
import time

from inflatables.experiment.simulate import simulate
from inflatables.models.continuum import ContinuumModel
from inflatables.models.network import SpringModel
from inflatables.solvers import SolverOptions
from inflatables.studies.type_ii_paper import FULL_MESH_MM, TYPE_II_LABELS, type_ii_particle


def cpu_seconds() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--label", default="A", choices=sorted(TYPE_II_LABELS))
    parser.add_argument("--mesh-size", type=float, default=None, help="mm (default: the study's)")
    parser.add_argument("--pressures", default="0:1:5psi")
    parser.add_argument("--jobs", type=int, default=os.cpu_count())
    parser.add_argument("--models", default="continuum,springs")
    args = parser.parse_args()
    particle = type_ii_particle(args.label)
    h = args.mesh_size or FULL_MESH_MM * TYPE_II_LABELS[args.label][4]
    continuum = ContinuumModel()
    models = {
        "continuum": (continuum, SolverOptions()),
        "springs": (
            SpringModel(a=0.0, youngs_modulus=continuum.material.youngs_modulus),
            SolverOptions(force_tol=1e-10),
        ),
    }
    print(f"type II particle {args.label}: {particle.describe()}")
    print(f"mesh {h:g} mm, pressures {args.pressures}, {args.jobs} jobs, {os.cpu_count()} cores")
    for name in args.models.split(","):
        model, solver = models[name]
        cpu0, t0 = cpu_seconds(), time.perf_counter()
        result = simulate(particle, model, args.pressures, mesh_size=h, solver=solver,
                          jobs=args.jobs)  # fmt: skip
        wall, cpu = time.perf_counter() - t0, cpu_seconds() - cpu0
        curve, table = result.curves[0], result.table()
        stats = curve.solver_stats
        dofs = 3 * curve.mesh_counts["nodes"]
        print(f"\n{name}: wall {wall:.1f} s, CPU {cpu:.1f} s, {dofs} DOFs "
              f"({curve.mesh_counts['nodes']} nodes, {curve.mesh_counts['tetrahedra']} tets), "
              f"{stats['equilibria']} equilibria, {stats['iterations']} iterations, "
              f"{wall / len(table['pressure_kPa']):.1f} s per pressure")  # fmt: skip
        print(f"  {'p kPa':>7s} {'k N/mm':>8s} {'k/k0':>7s} {'R mm':>7s}")
        for i, p in enumerate(table["pressure_kPa"]):
            print(f"  {p:7.3f} {table['k_N_per_mm'][i]:8.4f} {table['k_over_k0'][i]:7.4f} "
                  f"{table['radius_mm'][i]:7.3f}")  # fmt: skip


if __name__ == "__main__":
    main()
