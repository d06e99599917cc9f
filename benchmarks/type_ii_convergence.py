"""Mesh convergence of the type II continuum results: k0 and k/k0 at a few pressures for
several labels at the study's mesh (2 mm x scale) and finer ones.

Cases run through the study cache (``--cache``), ``--jobs`` at a time, so an interrupted
run resumes. Prints, per label and mesh size, k0 and k/k0 at each pressure, and the
differences against the finest mesh.

    .venv/bin/python benchmarks/type_ii_convergence.py [--labels A,F,G,K,M]
        [--meshes 2,1.5] [--pressures 0,0.25,0.5,0.75] [--jobs 2] [--cache DIR]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from inflatables.models.continuum import ContinuumModel
from inflatables.studies.runner import Case, run_study
from inflatables.studies.type_ii_paper import TYPE_II_LABELS, type_ii_particle
from inflatables.units import psi_to_kpa


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--labels", default="A,F,G,K,M")
    parser.add_argument("--meshes", default="2,1.5", help="mesh sizes (mm) of the unscaled labels")
    parser.add_argument("--pressures", default="0,0.25,0.5,0.75", help="psi")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--cache", default="results/type_ii_convergence.cache")
    args = parser.parse_args()
    labels = args.labels.split(",")
    meshes = [float(h) for h in args.meshes.split(",")]
    pressures = tuple(float(p) for p in psi_to_kpa(np.array(args.pressures.split(","), float)))
    model = ContinuumModel()
    cases = [
        Case(type_ii_particle(lab), model, pressures, mesh_size=h * TYPE_II_LABELS[lab][4],
             label=f"{lab} h={h:g}")
        for lab in labels for h in meshes
    ]  # fmt: skip
    start = time.perf_counter()
    results = run_study(cases, Path(args.cache), jobs=args.jobs, progress=True)
    print(f"{len(cases)} cases in {time.perf_counter() - start:.0f} s (cached ones excluded)")
    psi = ", ".join(args.pressures.split(","))
    print(f"\nk/k0 at p = {psi} psi; k0 in N/mm; d = difference to the finest mesh")
    by = {(c.label.split()[0], c.mesh_size): r for c, r in zip(cases, results, strict=True)}
    for lab in labels:
        finest = by[lab, meshes[-1] * TYPE_II_LABELS[lab][4]]
        for h in meshes:
            r = by[lab, h * TYPE_II_LABELS[lab][4]]
            if not (r.ok and finest.ok):
                print(f"{lab} h = {h:g} mm: no result ({(r.failed or finest.failed)[:200]})")
                continue
            t, f = r.table, finest.table
            n = min(len(t["k_over_k0"]), len(f["k_over_k0"]))
            ratio = ", ".join(f"{v:.4f}" for v in t["k_over_k0"])
            d_k0 = t["k_N_per_mm"][0] / f["k_N_per_mm"][0] - 1
            d = np.max(np.abs(np.subtract(t["k_over_k0"][:n], f["k_over_k0"][:n])))
            print(f"{lab} h = {h * TYPE_II_LABELS[lab][4]:4.2f} mm  {r['mesh']['nodes']:6d} nodes  "
                  f"k0 {t['k_N_per_mm'][0]:.4f} (d {100 * d_k0:+.1f}%)  k/k0 [{ratio}]  "
                  f"max |d k/k0| {d:.4f}  {r['wall_time_s']:.0f} s")  # fmt: skip


if __name__ == "__main__":
    main()
