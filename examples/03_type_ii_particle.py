"""Example 3: a type II particle, a disc with an annular cavity around a central pillar.

Particle A of the authors' key: r/t = 1.5, Ra/t = 6, R/t = 10, H/t = 5 with t = 2 mm (R =
20 mm, H = 10 mm, pillar Ra = 12 mm); the cavity is the ring Ra < rho < R - t. Its outer
radius R(p) and its stiffness k(p) with the continuum model (the default Ecoflex Yeoh
reading). The pillar ties the caps together: the disc stiffens as it is inflated.

``--quick`` (smoke size): a 3 mm mesh, 0 and 0.25 psi.

    .venv/bin/python examples/03_type_ii_particle.py [--quick]
"""

from __future__ import annotations

import argparse

from inflatables import ContinuumModel, TypeII, simulate


def main(argv=None) -> dict:
    """Run the example; returns the results table (kPa, N/mm, mm)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke size (see the docstring)")
    args = parser.parse_args(argv)
    particle = TypeII.from_ratios(r_over_t=1.5, Ra_over_t=6, R_over_t=10, h_over_t=5,
                                  thickness=2.0)  # fmt: skip
    pressures, mesh_size = ("0,0.25psi", 3.0) if args.quick else ("0:2:9psi", 2.0)
    table = simulate(particle, ContinuumModel(), pressures, mesh_size=mesh_size).table()
    print(f"{'p (kPa)':>8} {'R (mm)':>8} {'R/R0':>7} {'k (N/mm)':>9} {'k/k0':>7}")
    for p, r, k, ratio in zip(table["pressure_kPa"], table["radius_mm"], table["k_N_per_mm"],
                              table["k_over_k0"], strict=True):  # fmt: skip
        print(f"{p:8.3f} {r:8.3f} {r / table['radius_mm'][0]:7.4f} {k:9.4f} {ratio:7.4f}")
    return table


if __name__ == "__main__":
    main()
