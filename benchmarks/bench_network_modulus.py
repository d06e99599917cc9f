"""The spring network as an elastic solid: E and nu measured on blocks.

A central-force network under small strain should behave as an isotropic solid with
Poisson's ratio near 1/4. For each spring construction and mesh size this prints the
modulus per unit u_l, the modulus at the paper's u_l = 0.018 N mm, the affine estimate
n_s u_l / 6 and nu, and checks that a (the softening parameter) does not matter at small
strain and that a bigger block gives the same numbers.

    .venv/bin/python benchmarks/bench_network_modulus.py
"""

from __future__ import annotations

import time

from inflatables.models.network_modulus import uniaxial_block_test
from inflatables.terms.springs import spring_network


def main() -> None:
    print(
        f"{'springs':>8} {'a':>4} {'h (mm)':>6} {'block':>6} {'nodes':>6} {'E (kPa)':>8} "
        f"{'affine':>8} {'ratio':>6} {'nu':>6} {'time':>6}"
    )
    for construction in ("per-tet", "unique"):
        for a, h, side in (
            (1.0, 1.0, 10.0),
            (0.0, 1.0, 10.0),
            (1.0, 1.0, 15.0),
            (1.0, 0.5, 5.0),
            (1.0, 2.0, 20.0),
        ):
            t0 = time.perf_counter()
            test = uniaxial_block_test(
                lambda m, a=a, c=construction: spring_network(m, a=a, u_l=0.018, construction=c),
                side=side, mesh_size=h,
            )  # fmt: skip
            print(
                f"{construction:>8} {a:4.1f} {h:6.2f} {side:6.1f} {test.n_nodes:6d} "
                f"{test.youngs_modulus * 1e3:8.1f} {test.affine_modulus * 1e3:8.1f} "
                f"{test.youngs_modulus / test.affine_modulus:6.3f} {test.poisson_ratio:6.3f} "
                f"{time.perf_counter() - t0:5.1f}s"
            )


if __name__ == "__main__":
    main()
