"""Example 1: the paper's spring-network study of type I particles (Figs. 5 and 6).

For r/t = 0, 0.5, 1, 2 (H/t = R/t = 5, t = 2 mm) and softening a = 0, 0.33, 1, simulate
k(p) from 0 to 1 psi on N_r independent meshes with the paper's network (literal
u_l = 0.018 N mm at its 1 mm mesh), print k0, k/k0 and the top-1% spring strain, and, when
the authors' data are present (../shared/reference), the RMS difference of k/k0 and the
RMS relative error of k against the experiments:

    RMS(k/k0) = sqrt(mean_i (k_i/k0 - kE_i/kE0)^2),
    RMS_rel(k) = sqrt(mean_i ((k_i - kE_i) / kE_i)^2)   over the measured pressures.

``--quick`` (smoke size): a = 0, r/t = 0 and 2, a 2 mm mesh with the network's modulus
at the paper's 180 kPa, 0 and 0.5 psi.

    .venv/bin/python examples/01_spring_network_type_i.py [--trials 3] [--quick]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from inflatables import SpringModel, TypeI, simulate
from inflatables.measured.authors import DataError, agreement, load_type_i

DATA = Path(__file__).resolve().parents[2] / "shared" / "reference" / "Inflatable-particles"


def main(argv=None) -> dict:
    """Run the example; returns {(a, r/t): results table} (kPa, N/mm, mm)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="smoke size (see the docstring)")
    args = parser.parse_args(argv)
    if args.quick:
        ratios, softenings, pressures, mesh_size, trials = (0.0, 2.0), (0.0,), "0,0.5psi", 2.0, 1
    else:
        ratios, softenings = (0.0, 0.5, 1.0, 2.0), (0.0, 0.33, 1.0)
        pressures, mesh_size, trials = "0:1:11psi", 1.0, args.trials
    try:
        measured = load_type_i(DATA)
    except DataError:
        measured = {}
    print(
        f"{'a':>5} {'r/t':>4} {'k0 (N/mm)':>10} {'kE0':>7} {'k/k0 @max':>9} {'kE/kE0':>7} "
        f"{'top1%':>6} {'RMS k/k0':>8} {'RMS rel k':>9} {'time':>6}"
    )
    tables = {}
    for a in softenings:
        for r_over_t in ratios:
            t0 = time.perf_counter()
            model = SpringModel(a=a) if args.quick else SpringModel(a=a, u_l=0.018)
            result = simulate(TypeI.from_ratios(r_over_t=r_over_t), model, pressures,
                              trials=trials, mesh_size=mesh_size)  # fmt: skip
            table = tables[a, r_over_t] = result.table()
            p, k, ratio = table["pressure_kPa"], table["k_N_per_mm"], table["k_over_k0"]
            line = f"{a:5.2f} {r_over_t:4.1f} {k[0]:10.4f} "
            m = measured.get(r_over_t)
            if m is not None and p[-1] >= m.pressure_kpa[-1] * (1 - 1e-9):
                score = agreement(p, k, m)
                at_end = np.interp(p[-1], m.pressure_kpa, m.k_over_k0)
                line += (f"{m.k0:7.4f} {ratio[-1]:9.4f} {at_end:7.4f} "
                         f"{table['top1_strain'][-1]:6.3f} {score['rms_k_over_k0']:8.4f} "
                         f"{score['rms_rel_k']:9.3f}")  # fmt: skip
            else:
                line += f"{'-':>7} {ratio[-1]:9.4f} {'-':>7} {table['top1_strain'][-1]:6.3f}"
            print(line + f" {time.perf_counter() - t0:5.0f}s", flush=True)
    return tables


if __name__ == "__main__":
    main()
