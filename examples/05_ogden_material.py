"""Example 5: a material of your own: a two-term Ogden law against the Ecoflex Yeoh preset.

W = sum_i 2 mu_i / alpha_i^2 (lambda_1^alpha_i + lambda_2^alpha_i + lambda_3^alpha_i - 3),
here mu = (29, 0.5) kPa, alpha = (2, -2): the neo-Hookean term of C10 = 14.5 kPa plus a
small Mooney-like one. Its incompressible uniaxial nominal stress,
P = sum_i (2 mu_i / alpha_i) (l^(alpha_i - 1) - l^(-alpha_i/2 - 1)), from the law
registry, next to the Yeoh preset's; then a meshed block in uniaxial tension, whose
reaction force reproduces the closed form, and (not in ``--quick``) k(p) of the r/t = 0
type I particle made of it.

    .venv/bin/python examples/05_ogden_material.py [--quick]
"""

from __future__ import annotations

import argparse

import numpy as np

from inflatables import PRESETS, ContinuumModel, Material, TypeI, simulate
from inflatables.geometry.specimens import mesh_block
from inflatables.materials.homogeneous import uniaxial_nominal_stress
from inflatables.solvers import newton_minimize
from inflatables.terms.hyperelastic import hyperelastic
from inflatables.units import mpa_to_kpa

OGDEN = Material("ogden", (0.029, 2.0, 0.0005, -2.0), source="example 5")


def block_stress(material: Material, stretch: float) -> float:
    """Nominal stress (MPa) of a 2 mm block of 10-node tetrahedra stretched along z."""
    block = mesh_block(2.0, 1.0, order=2)
    term = hyperelastic(block, material)
    top = np.abs(block.nodes[:, 2] - 2.0) < 1e-9
    fixed = np.abs(block.nodes) < 1e-9
    fixed[top, 2] = True
    x = block.nodes * np.array([stretch**-0.5, stretch**-0.5, stretch])
    x = newton_minimize(term, x, 1e-12, fixed=fixed).require().x
    return float(term.value_and_gradient(x)[1][top, 2].sum() / 4.0)


def main(argv=None) -> dict:
    """Run the example; returns the stresses (kPa) and, unless quick, the k(p) table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="closed forms and the block only")
    args = parser.parse_args(argv)
    print(f"shear modulus: Ogden {mpa_to_kpa(OGDEN.shear_modulus):.2f} kPa, Yeoh preset "
          f"{mpa_to_kpa(PRESETS['ecoflex-0050-yeoh'].shear_modulus):.2f} kPa")  # fmt: skip
    print(f"{'stretch':>7} {'Ogden P (kPa)':>14} {'Yeoh P (kPa)':>13}")
    stretches = (0.8, 1.5, 2.0, 3.0)
    closed = {lam: float(mpa_to_kpa(uniaxial_nominal_stress(OGDEN, lam))) for lam in stretches}
    for lam in stretches:
        yeoh = float(mpa_to_kpa(uniaxial_nominal_stress(PRESETS["ecoflex-0050-yeoh"], lam)))
        print(f"{lam:7.2f} {closed[lam]:14.3f} {yeoh:13.3f}")
    block = float(mpa_to_kpa(block_stress(OGDEN, 1.5)))
    print(f"block at stretch 1.5: {block:.3f} kPa (closed form {closed[1.5]:.3f} kPa)")
    out = {"closed_form_kPa": closed, "block_kPa_at_1.5": block}
    if not args.quick:
        out["table"] = simulate(TypeI.from_ratios(r_over_t=0.0), ContinuumModel(material=OGDEN),
                                "0:1:6psi", mesh_size=1.0).table()  # fmt: skip
        print("k/k0:", np.round(out["table"]["k_over_k0"], 4))
    return out


if __name__ == "__main__":
    main()
