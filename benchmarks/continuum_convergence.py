"""Convergence of the continuum model's k in the mesh, the bulk modulus and the contact penalty.

The evidence (docs/model.md) that the numbers do not depend on the discretisation parameters:

- mesh: k0 and k at 1 psi for r/t = 0 and 2 at three (or more) mesh sizes, with the
  top-1% strain at 1 psi counted per element and weighted by element volume;
- bulk modulus K = 300, 1000, 3000 mu (the paper's material is incompressible);
- contact penalty k_n = 30, 100, 300 E/h.

Each line prints the wall time of the curve and the number of DOFs; the times are the
speed figure (CalculiX took 2-5 minutes per pressure on about 6500 DOFs).

    .venv/bin/python benchmarks/continuum_convergence.py [--sizes 2,1.5,1]
        [--study mesh,bulk,contact]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

from inflatables.experiment.curve import run_curve
from inflatables.experiment.protocol import Protocol
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.materials.files import PRESETS
from inflatables.models.contact import FlatContact
from inflatables.models.continuum import ContinuumModel
from inflatables.solvers import SolverOptions
from inflatables.units import PSI_IN_KPA

ONE_PSI = PSI_IN_KPA * 1e-3  # MPa


def run(rt: float, h: float, model: ContinuumModel, jobs: int) -> str:
    spec = TypeI.from_ratios(r_over_t=rt, cavity_corner="offset")  # the paper's literal reading
    mesh = mesh_particle(spec, h, 0, *model.mesh_options)
    start = time.perf_counter()
    c = run_curve(spec, model, mesh, Protocol((0.0, ONE_PSI)), SolverOptions(), jobs=jobs)
    wall = time.perf_counter() - start
    r = c.records[1]
    return (
        f"r/t {rt:g}  h {h:4g} mm  {c.model_summary['dofs']:6d} DOFs  k0 {c.k0:.4f} N/mm  "
        f"k(1 psi) {r.stiffness:.4f} N/mm  k/k0 {r.stiffness / c.k0:.4f}  "
        f"top1% {r.top_strain:.4f} (by volume {r.top_strain_by_volume:.4f})  "
        f"{wall:6.1f} s ({wall / 2:.1f} s per pressure)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="2,1.5,1")
    parser.add_argument("--study", default="mesh,bulk,contact")
    parser.add_argument("--size", type=float, default=1.5, help="mesh for the bulk/contact studies")
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args()
    studies = args.study.split(",")
    base = ContinuumModel(material=PRESETS["paper-neo-hookean"], contact=FlatContact(0.15))
    if "mesh" in studies:
        print("mesh convergence (NH C10 = 30 kPa, K = 1000 mu, k_n = 100 E/h, mu = 0.15)")
        for rt in (0.0, 2.0):
            for h in (float(v) for v in args.sizes.split(",")):
                print("  " + run(rt, h, base, args.jobs), flush=True)
    if "bulk" in studies:
        print(f"bulk modulus (h = {args.size:g} mm)")
        for ratio in (300.0, 1000.0, 3000.0):
            material = replace(PRESETS["paper-neo-hookean"], kappa_ratio=ratio)
            line = run(0.0, args.size, replace(base, material=material), args.jobs)
            print(f"  K/mu {ratio:6g}: " + line, flush=True)
    if "contact" in studies:
        print(f"contact penalty (h = {args.size:g} mm)")
        for kn in (30.0, 100.0, 300.0):
            line = run(
                0.0,
                args.size,
                replace(base, contact=FlatContact(0.15, contact_stiffness=kn)),
                args.jobs,
            )
            print(f"  k_n {kn:5g} E/h: " + line, flush=True)


if __name__ == "__main__":
    main()
