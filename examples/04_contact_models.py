"""Example 4: contact is a parameter of the model: the same network between two plates.

The spring network (a = 0, modulus 180 kPa) of the r/t = 0 type I particle is compressed
between the paper's rough plates (square lattices of spheres, d_s = 0.75 <l0>, Eq. 5) and
between flat plates with Coulomb friction mu (a penalty k_n = 100 E / h). Friction 0.15
nearly sticks; the rough lattice loads later (the surface nodes first sink into the gaps
between its spheres, d_s (1 - 1/sqrt 2) deep), which lowers its k0.

``--quick`` (smoke size): a 2 mm mesh.

    .venv/bin/python examples/04_contact_models.py [--quick]
"""

from __future__ import annotations

import argparse

from inflatables import FlatContact, RoughContact, SpringModel, TypeI, simulate

CONTACTS = {
    "rough lattice": RoughContact(),
    "flat, mu = 0.15": FlatContact(friction=0.15),
    "flat, sticking": FlatContact(friction=float("inf")),
}


def main(argv=None) -> dict:
    """Run the example; returns {contact: k0 (N/mm)}."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke size (see the docstring)")
    args = parser.parse_args(argv)
    particle = TypeI.from_ratios(r_over_t=0.0)
    k0 = {}
    for name, contact in CONTACTS.items():
        result = simulate(particle, SpringModel(a=0.0, contact=contact), "0kPa",
                          mesh_size=2.0 if args.quick else 1.0, jobs=1)  # fmt: skip
        k0[name] = float(result.table()["k_N_per_mm"][0])
        print(f"{name:16s} k0 = {k0[name]:.4f} N/mm")
    return k0


if __name__ == "__main__":
    main()
