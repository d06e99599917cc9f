"""Example 2: the continuum model of type I particles, and the sign of dk/dp.

A nearly incompressible hyperelastic solid (10-node tetrahedra, mean dilatation) between
flat Coulomb plates (mu = 0.15), on an eighth of the particle. Two readings of the paper:
its neo-Hookean W = C10 (I1bar - 3), C10 = 30 kPa, on a wall of uniform thickness, and the
package's default, the Ecoflex 00-50 Yeoh law W = C10 d + C20 d^2 + C30 d^3 (d = I1bar - 3;
14.5, 0.1, 0 kPa) with the cavity corner rounded like the outer one. The paper's finding:
dk/dp < 0 for sharp corners (r/t = 0), > 0 for round ones (r/t = 2).

``--quick`` (smoke size): the Yeoh reading only, a 2 mm mesh, 0 and 0.5 psi.

    .venv/bin/python examples/02_continuum_type_i.py [--quick]
"""

from __future__ import annotations

import argparse

from inflatables import PRESETS, ContinuumModel, TypeI, simulate

READINGS = {
    "paper neo-Hookean": (ContinuumModel(material=PRESETS["paper-neo-hookean"]),
                          {"cavity_corner": "offset"}),
    "Ecoflex Yeoh": (ContinuumModel(), {}),
}  # fmt: skip


def main(argv=None) -> dict:
    """Run the example; returns {(reading, r/t): results table}."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke size (see the docstring)")
    args = parser.parse_args(argv)
    readings = ["Ecoflex Yeoh"] if args.quick else list(READINGS)
    pressures, mesh_size = ("0,0.5psi", 2.0) if args.quick else ("0:1:6psi", 1.0)
    print(f"{'reading':18s} {'r/t':>4} {'k0 (N/mm)':>10} {'k/k0 @max':>9} {'dk/dp':>6}")
    tables = {}
    for name in readings:
        model, geometry = READINGS[name]
        for r_over_t in (0.0, 2.0):
            spec = TypeI.from_ratios(r_over_t=r_over_t, **geometry)
            table = tables[name, r_over_t] = simulate(spec, model, pressures,
                                                      mesh_size=mesh_size).table()  # fmt: skip
            ratio = table["k_over_k0"]
            print(f"{name:18s} {r_over_t:4.1f} {table['k_N_per_mm'][0]:10.4f} "
                  f"{ratio[-1]:9.4f} {'+' if ratio[1] > 1 else '-':>6}")  # fmt: skip
    return tables


if __name__ == "__main__":
    main()
