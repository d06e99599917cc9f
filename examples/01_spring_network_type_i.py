"""Example 1: the paper's spring-network study of type I particles (Figs. 5 and 6).

For r/t = 0, 0.5, 1, 2 (H/t = R/t = 5, t = 2 mm) and softening a = 0, 0.33, 1, simulate
k(p) from 0 to 1 psi on N_r independent meshes, print k0, k/k0 and the top-1% spring
strain, and, when the authors' data are present (../shared/reference), the RMS
difference of k/k0 and the RMS relative error of k against the experiments:

    RMS(k/k0) = sqrt(mean_i (k_i/k0 - kE_i/kE0)^2),
    RMS_rel(k) = sqrt(mean_i ((k_i - kE_i) / kE_i)^2)   over the measured pressures.

    .venv/bin/python examples/01_spring_network_type_i.py [--trials 3] [--quick]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from inflatables import SpringModel, TypeI, simulate
from inflatables.units import psi_to_kpa

DATA = Path(__file__).resolve().parents[2] / "shared" / "reference" / "Inflatable-particles"
FILES = {0.0: "0mm", 0.5: "1mm", 1.0: "2mm", 2.0: "4mm"}  # r/t -> outer fillet in the name


def experiment(r_over_t: float):
    """Measured (p in kPa, k in N/mm, std) for a type I particle, or None if absent."""
    path = (
        DATA
        / "Experimental data"
        / "Type I particles"
        / (f"k_vs_P_cylinder_fillet_{FILES[r_over_t]}.txt")
    )
    if not path.exists():
        return None
    table = np.loadtxt(path, comments="#", ndmin=2)
    return psi_to_kpa(table[:, 0]), table[:, 3], table[:, 4]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=3)
    parser.add_argument(
        "--quick",
        action="store_true",
        help="smoke size: 2 mm mesh (modulus calibrated), 2 pressures",
    )
    args = parser.parse_args(argv)
    if args.quick:
        ratios, softenings, pressures, mesh_size, trials = (0.0, 2.0), (0.0,), "0,0.5psi", 2.0, 1
    else:
        ratios, softenings = (0.0, 0.5, 1.0, 2.0), (0.0, 0.33, 1.0)
        pressures, mesh_size, trials = "0:1:11psi", 1.0, args.trials
    print(
        f"{'a':>5} {'r/t':>4} {'k0 (N/mm)':>10} {'kE0':>7} {'k/k0 @max':>9} {'kE/kE0':>7} "
        f"{'top1%':>6} {'RMS k/k0':>8} {'RMS rel k':>9} {'time':>6}"
    )
    for a in softenings:
        for r_over_t in ratios:
            t0 = time.perf_counter()
            model = SpringModel(a=a, youngs_modulus=0.18 if args.quick else None)
            result = simulate(
                TypeI.from_ratios(r_over_t=r_over_t),
                model,
                pressures,
                trials=trials,
                mesh_size=mesh_size,
            )
            table = result.table()
            p, k, ratio = table["pressure_kPa"], table["k_N_per_mm"], table["k_over_k0"]
            data = experiment(r_over_t)
            line = f"{a:5.2f} {r_over_t:4.1f} {k[0]:10.4f} "
            if data is not None:
                pe, ke, _ = data
                ke_at = np.interp(p, pe, ke)
                rms_ratio = np.sqrt(np.mean((ratio - ke_at / ke[0]) ** 2))
                rms_rel = np.sqrt(np.mean(((k - ke_at) / ke_at) ** 2))
                line += (
                    f"{ke[0]:7.4f} {ratio[-1]:9.4f} {ke_at[-1] / ke[0]:7.4f} "
                    f"{table['top1_strain'][-1]:6.3f} {rms_ratio:8.4f} {rms_rel:9.3f}"
                )
            else:
                line += f"{'-':>7} {ratio[-1]:9.4f} {'-':>7} {table['top1_strain'][-1]:6.3f}"
            print(line + f" {time.perf_counter() - t0:5.0f}s", flush=True)


if __name__ == "__main__":
    main()
