"""A whole k(p) curve in CalculiX against ours (issue 15): the exported decks run.

For each pressure, ``inflatables.export.decks.write_decks`` writes the continuum case (the
eighth model, our material with D1 = 2/K, the plate with our penalty and friction, the
experiments' 2 mm of closure in 0.35 mm steps) with our own answers, CalculiX runs it
(``ccx -i calculix``), and both k are fitted the same way (least squares with an
intercept over the closures). Prints per pressure: the cavity volume after inflation,
k, and the wall time of each solver (ours: the export's own run of the model, one
process; CalculiX: ccx's wall time).

    .venv/bin/python benchmarks/calculix_curve.py [--r-over-t 2] [--mesh-size 2] \\
        [--kappa-ratio 20] [--pressures 0,0.25,0.5psi] [--friction 0.15]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from inflatables.commands.export import deck_run
from inflatables.experiment.analysis import fit_stiffness
from inflatables.experiment.simulate import pressures_mpa
from inflatables.export.decks import read_calculix_dat, write_decks
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.materials.material import Material
from inflatables.models.contact import FlatContact
from inflatables.models.continuum import ContinuumModel
from inflatables.terms.pressure import cavity_volume


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--r-over-t", type=float, default=2.0)
    parser.add_argument("--mesh-size", type=float, default=2.0)
    parser.add_argument("--kappa-ratio", type=float, default=20.0)
    parser.add_argument("--pressures", default="0,0.25,0.5psi")
    parser.add_argument("--friction", type=float, default=0.15)
    args = parser.parse_args()
    if shutil.which("ccx") is None:
        raise SystemExit("CalculiX (ccx) is not installed: apt-get install calculix-ccx")
    spec = TypeI.from_ratios(r_over_t=args.r_over_t)
    model = ContinuumModel(material=Material("neo-hookean", (0.03,), kappa_ratio=args.kappa_ratio),
                           contact=FlatContact(friction=args.friction))  # fmt: skip
    mesh = mesh_particle(spec, args.mesh_size, 0, 2, "eighth")
    volume = cavity_volume(mesh)
    print(f"type I r/t = {args.r_over_t:g}, neo-Hookean C10 = 30 kPa, K = {args.kappa_ratio:g} "
          f"mu, friction {args.friction:g}, {args.mesh_size:g} mm eighth mesh "
          f"({mesh.n_nodes} nodes); closures 0-2 mm in 0.35 mm steps")  # fmt: skip
    print(f"{'p (kPa)':>8} {'V ours':>9} {'V ccx':>9} {'dV':>8} {'k ours':>8} {'k ccx':>8} "
          f"{'dk':>7} {'t ours':>7} {'t ccx':>7}")  # fmt: skip
    rows = []
    for p in pressures_mpa(args.pressures):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            ours = write_decks(deck_run(spec, model, float(p), args.mesh_size), Path(tmp))
            t_ours = time.perf_counter() - t0
            t0 = time.perf_counter()
            run = subprocess.run(["ccx", "-i", "calculix"], cwd=tmp, capture_output=True,
                                 text=True)  # fmt: skip
            t_ccx = time.perf_counter() - t0
            if run.returncode != 0 or "Job finished" not in run.stdout:
                print(f"{p * 1e3:8.3f}  CalculiX did not finish: {run.stdout[-300:]}")
                continue
            u, rf = read_calculix_dat(Path(tmp) / "calculix.dat", mesh.n_nodes,
                                      ours["calculix_reference_node"])  # fmt: skip
        closures = np.array(ours["closures_mm"])
        forces = np.concatenate([[0.0], -4.0 * np.array(rf[1:])])
        k_ccx = fit_stiffness(closures, forces, float(closures.max()))[0]
        v_ccx = 8 * volume.value(mesh.nodes + u)
        v, k = ours["cavity_volume_after_inflation_mm3"], ours["stiffness_N_per_mm"]
        rows.append({"pressure_kPa": p * 1e3, "V_ours": v, "V_ccx": v_ccx, "k_ours": k,
                     "k_ccx": k_ccx, "t_ours_s": t_ours, "t_ccx_s": t_ccx,
                     "forces_ours": ours["plate_force_N"], "forces_ccx": list(forces)})
        print(f"{p * 1e3:8.3f} {v:9.2f} {v_ccx:9.2f} {v_ccx / v - 1:+8.2%} {k:8.4f} {k_ccx:8.4f} "
              f"{k_ccx / k - 1:+7.1%} {t_ours:6.1f}s {t_ccx:6.1f}s", flush=True)  # fmt: skip
    if len(rows) > 1:
        ko, kc = rows[0]["k_ours"], rows[0]["k_ccx"]
        print("k/k0: ours " + ", ".join(f"{r['k_ours'] / ko:.4f}" for r in rows)
              + "; CalculiX " + ", ".join(f"{r['k_ccx'] / kc:.4f}" for r in rows))
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
