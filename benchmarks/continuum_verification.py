"""Continuum model against closed forms: uniaxial tension of each law, a thick sphere.

Prints the relative error of the nominal stress of a block [0, 2]^3 mm (10-node
tetrahedra, 1 mm, symmetry planes held, the top face stretched, K = 1000 mu) for each law
over the stretches the particles reach, and of the cavity pressure of a neo-Hookean
thick sphere (A = 5 mm, B = 10 mm) inflated to inner stretches up to 1.36.

    .venv/bin/python benchmarks/continuum_verification.py
"""

from __future__ import annotations

import numpy as np

from inflatables.core.energy import Total
from inflatables.geometry.specimens import mesh_block, mesh_spherical_shell, thick_sphere_pressure
from inflatables.materials.files import PRESETS
from inflatables.materials.homogeneous import uniaxial_nominal_stress
from inflatables.materials.material import Material
from inflatables.solvers import newton_minimize
from inflatables.terms.hyperelastic import hyperelastic
from inflatables.terms.pressure import PressureLoad, cavity_volume

LAWS = [
    PRESETS["paper-neo-hookean"],
    Material("mooney-rivlin", (0.02, 0.01)),
    PRESETS["ecoflex-0050-yeoh"],
    Material("yeoh", (0.0145, 0.002, 0.0001)),
]


def main() -> None:
    side = 2.0
    block = mesh_block(side, 1.0, order=2)
    X = block.nodes
    top = np.abs(X[:, 2] - side) < 1e-9
    fixed = np.abs(X) < 1e-9
    fixed[top, 2] = True
    stretches = (0.7, 0.8, 0.9, 1.2, 1.5, 2.0)
    print("uniaxial tension: relative error of the nominal stress at stretch")
    print("  law            constants (kPa)      " + "  ".join(f"{s:7g}" for s in stretches))
    for material in LAWS:
        term = hyperelastic(block, material)
        errors = []
        for lam in stretches:
            x = X * np.array([lam**-0.5, lam**-0.5, lam])
            res = newton_minimize(term, x, 1e-12, fixed=fixed).require()
            nominal = term.value_and_gradient(res.x)[1][top, 2].sum() / side**2
            errors.append(nominal / uniaxial_nominal_stress(material, lam) - 1)
        consts = ", ".join(f"{c * 1e3:g}" for c in material.constants)
        print(f"  {material.law:14s} {consts:20s} " + "  ".join(f"{e:+.1e}" for e in errors))
    inner, outer, mu = 5.0, 10.0, 0.06
    print("thick neo-Hookean sphere A = 5, B = 10 mm: relative error of the pressure")
    for h in (2.5, 1.25):
        mesh = mesh_spherical_shell(inner, outer, h, order=2)
        energy = hyperelastic(mesh, Material("neo-hookean", (mu / 2,)))
        volume = cavity_volume(mesh)
        hold = np.abs(mesh.nodes) < 1e-9
        x = mesh.nodes
        row = []
        for p in (0.01, 0.02, 0.03, 0.04):
            x = newton_minimize(Total((energy, PressureLoad(volume, p))), x, 1e-12, fixed=hold).x
            stretch = np.linalg.norm(x[mesh.cavity_nodes], axis=1).mean() / inner
            error = thick_sphere_pressure(stretch, inner, outer, mu) / p - 1
            row.append(f"a/A {stretch:.3f}: {error:+.1e}")
        print(f"  h = {h:g} mm ({mesh.n_nodes} nodes): " + ", ".join(row))


if __name__ == "__main__":
    main()
