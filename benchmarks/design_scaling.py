"""Is the design space scale-free? (issue 14, item 1: "check that on a few points").

At fixed ratios a particle of wall thickness t is the same shape at every t, so with a
closure that scales with the particle, k0 / t, k/k0 and R/R0 should not depend on t. The
experiments' protocol (the default) closes by 2 mm whatever the size, which is a larger
strain for a smaller particle. This runs a few designs at t = 1, 2 and 4 mm (mesh = t,
the sweep's default) under three protocols: the default, a closure of 5% of 2R
(``max_strain=0.05``, steps still 0.35 mm), and the experiments' protocol scaled with t
(closure t, steps 0.175 t: ``inflatables.design.scaled_protocol``, what the atlas and
the design command use), and prints k0/t, k/k0 and R/R0 at the highest pressure.

    .venv/bin/python benchmarks/design_scaling.py [--pressure-psi 0.5]
"""

from __future__ import annotations

import argparse

from inflatables import ContinuumModel, TypeI, simulate
from inflatables.design.problem import scaled_protocol
from inflatables.units import psi_to_kpa

DESIGNS = ({"r_over_t": 1.0, "R_over_t": 5.0, "h_over_t": 5.0},
           {"r_over_t": 0.5, "R_over_t": 4.0, "h_over_t": 6.5})  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pressure-psi", type=float, default=0.5)
    args = parser.parse_args()
    p = float(psi_to_kpa(args.pressure_psi))
    print(f"{'design':32s} {'protocol':14s} {'t (mm)':>6s} {'k0/t (N/mm^2)':>14s} "
          f"{'k/k0':>8s} {'R/R0':>8s}")  # fmt: skip
    for ratios in DESIGNS:
        for name in ("2 mm closure", "5% of 2R", "scaled with t"):
            rows = []
            for t in (1.0, 2.0, 4.0):
                protocol = {"2 mm closure": {}, "5% of 2R": {"max_strain": 0.05},
                            "scaled with t": dict(scaled_protocol(t))}[name]  # fmt: skip
                particle = TypeI.from_ratios(**ratios, thickness=t)
                res = simulate(particle, ContinuumModel(), [0.0, p], mesh_size=t,
                               protocol=protocol, jobs=2)  # fmt: skip
                tab = res.table()
                k, radius = tab["k_N_per_mm"], tab["radius_mm"]
                rows.append((t, k[0] / t, k[-1] / k[0], radius[-1] / radius[0]))
            label = ", ".join(f"{k}={v:g}" for k, v in ratios.items())
            for t, k0t, kr, rr in rows:
                print(f"{label:32s} {name:14s} {t:6g} {k0t:14.5f} {kr:8.4f} {rr:8.4f}")
            spread = [max(r[i] for r in rows) / min(r[i] for r in rows) - 1 for i in (1, 2, 3)]
            print(f"{'':32s} {'':14s} {'spread':>6s} {spread[0]:14.2%} {spread[1]:8.2%} "
                  f"{spread[2]:8.2%}")  # fmt: skip


if __name__ == "__main__":
    main()
