"""Where a curve's Newton iterations and factorisations go (issue 31's targets: <= 4 and
<= 2 per equilibrium): every minimisation of one curve (11 pressures, 0 to 1 psi, one
process), grouped as the inflation, the first closure step of each sweep and the later
ones, with the steps that reused a factorisation and the factorisations that found the
matrix indefinite (a shift and a refactorisation).

    .venv/bin/python benchmarks/iterations.py [--model yeoh|paper-nh] [--r-over-t 0]
        [--mesh-size 2] [--steps N]

The minimiser is wrapped to record each call (a measurement: the numbers are those of
``simulate``'s curve on the same mesh, serial).
"""

from __future__ import annotations

import argparse
import collections

import numpy as np

from inflatables import PRESETS, ContinuumModel, TypeI
from inflatables.experiment.curve import run_curve
from inflatables.experiment.protocol import Protocol
from inflatables.geometry.meshing import mesh_particle
from inflatables.solvers import policies
from inflatables.units import kpa_to_mpa, psi_to_kpa


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", choices=("yeoh", "paper-nh"), default="yeoh")
    parser.add_argument("--r-over-t", type=float, default=0.0)
    parser.add_argument("--mesh-size", type=float, default=2.0, help="mm")
    parser.add_argument("--steps", type=int, default=12, help="minimisations to list")
    args = parser.parse_args()
    if args.model == "yeoh":
        spec, model = TypeI.from_ratios(r_over_t=args.r_over_t), ContinuumModel()
    else:
        spec = TypeI.from_ratios(r_over_t=args.r_over_t, cavity_corner="offset")
        model = ContinuumModel(material=PRESETS["paper-neo-hookean"])
    mesh = mesh_particle(spec, args.mesh_size, 0, *model.mesh_options)
    log = []
    call = policies.Equilibrium.__call__

    def recorded(self, energy, x0, what, **options):
        result = call(self, energy, x0, what, **options)
        log.append((what, result.iterations, result.stats))
        return result

    policies.Equilibrium.__call__ = recorded  # type: ignore[method-assign]
    pressures = tuple(float(kpa_to_mpa(p)) for p in psi_to_kpa(np.linspace(0, 1, 11)))
    curve = run_curve(spec, model, mesh, Protocol(pressures), jobs=1)
    policies.Equilibrium.__call__ = call  # type: ignore[method-assign]
    first = f"compression by {curve.records[0].closures[1]:.3g} mm"
    groups: dict[str, list[dict]] = collections.defaultdict(list)
    for what, iterations, stats in log:
        if what.startswith("inflation"):
            kind = "inflation"
        else:
            kind = "closure step 1" if what.startswith(first) else "closure steps 2-"
        groups[kind].append({"iterations": iterations, **stats})
    st = curve.solver_stats
    print(f"{args.model} r/t = {args.r_over_t:g}, {args.mesh_size:g} mm mesh "
          f"({mesh.n_nodes} nodes): {st['equilibria']} equilibria, {len(log)} minimisations; "
          f"per equilibrium {st['iterations'] / st['equilibria']:.1f} iterations, "
          f"{st['factorizations'] / st['equilibria']:.1f} factorisations")  # fmt: skip
    print(f"{'':18s} {'solves':>6s} {'iterations':>10s} {'factorised':>10s} {'reused':>7s} "
          f"{'indefinite':>10s}   (per solve)")  # fmt: skip
    for kind, rows in groups.items():
        n = len(rows)

        def mean(key: str, rows: list[dict] = rows, n: int = n) -> float:
            return sum(r.get(key, 0) for r in rows) / n

        print(f"{kind:18s} {n:6d} {mean('iterations'):10.1f} {mean('factorizations'):10.1f} "
              f"{mean('reused'):7.1f} {mean('shifted'):10.1f}")  # fmt: skip
    print(f"\nthe first {args.steps} minimisations after the inflation:")
    for what, iterations, stats in log[len(pressures):len(pressures) + args.steps]:
        print(f"  {what:40s} {iterations:3d} iterations, {stats.get('factorizations', 0):3d} "
              f"factorisations ({stats.get('shifted', 0)} indefinite), "
              f"{stats.get('reused', 0)} reused")  # fmt: skip


if __name__ == "__main__":
    main()
