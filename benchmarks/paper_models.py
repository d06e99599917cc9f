"""Our continuum model against the authors' ABAQUS outputs (issue 32; docs/paper_models.md).

The paper's neo-Hookean (C10 = 30 kPa, K = 1000 mu) on the type I particle at r/t = 0,
0.5, 1, 2 under named geometry readings, at the pressures of the authors'
``Simulation_Data_Type_I_Particle/ABAQUS/k_vs_P_all_fillet_radii.txt``. Prints, per
reading and r/t: k0 against ABAQUS's, the RMS of k/k0 - k/k0(ABAQUS), and the top-1%
strain at the highest pressure with two measures, element means after inflation counted
per element: lambda_1 - 1 (the package's ``top_strain``) and lambda_1^2 - 1 (the largest
eigenvalue of C minus 1: the paper's lambda are eigenvalues of C), against ABAQUS's
``TopStrain_vs_P_all_fillet_radii.txt``.

    .venv/bin/python benchmarks/paper_models.py [--readings literal,caps-1.15]
        [--mesh-size 2] [--reference ../shared/reference/Inflatable-particles]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from inflatables import PRESETS, ContinuumModel, TypeI, simulate
from inflatables.experiment.analysis import principal_stretches, top_fraction_mean
from inflatables.measured.authors import read_table
from inflatables.units import PSI_IN_KPA

ROOT = Path(__file__).resolve().parents[1]
RATIOS = (0.0, 0.5, 1.0, 2.0)  # the files' fillets 0, 1, 2, 4 mm at t = 2 mm

#: name -> the TypeI fields of the reading (on top of the ratios)
READINGS = {
    "literal": {"cavity_corner": "offset"},
    "same-radius": {"cavity_corner": "same-radius"},
    "caps-1.5": {"cavity_corner": "same-radius", "cap_thickness": 1.5},
    "caps-1.25": {"cavity_corner": "same-radius", "cap_thickness": 1.25},
    "caps-1.15": {"cavity_corner": "same-radius", "cap_thickness": 1.15},
    "caps-1.1": {"cavity_corner": "same-radius", "cap_thickness": 1.1},
}


def top_strains(result) -> tuple[float, float]:
    """Top-1% of lambda_1 - 1 and of lambda_1^2 - 1 at the highest pressure (element means
    of the quadrature points, after inflation, each element counted once)."""
    curve, built = result.curves[0], result.built[0]
    x = curve.records[-1].inflated
    lam = principal_stretches(x, built.elastic.cells, built.elastic.dn)[..., 0]  # (M, Q)
    w = built.elastic.wq
    ones = np.ones(len(lam))
    fraction = result.protocol.top_fraction
    stretch = top_fraction_mean((lam * w).sum(axis=1) / w.sum(axis=1) - 1.0, fraction, ones)
    green = top_fraction_mean((lam**2 * w).sum(axis=1) / w.sum(axis=1) - 1.0, fraction, ones)
    return float(stretch), float(green)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--readings", default="literal,caps-1.15",
                        help=f"comma separated, of {', '.join(READINGS)}")  # fmt: skip
    parser.add_argument("--mesh-size", type=float, default=2.0)
    parser.add_argument("--reference", default=str(ROOT.parent / "shared" / "reference" /
                                                   "Inflatable-particles"))  # fmt: skip
    args = parser.parse_args()
    folder = Path(args.reference) / "Simulation_Data_Type_I_Particle" / "ABAQUS"
    k_ref = read_table(folder / "k_vs_P_all_fillet_radii.txt", 5)
    top_ref = read_table(folder / "TopStrain_vs_P_all_fillet_radii.txt", 5)
    psi = k_ref[:, 0]
    at_top = int(np.argmin(np.abs(top_ref[:, 0] - psi[-1])))
    model = ContinuumModel(material=PRESETS["paper-neo-hookean"])
    shown = ", ".join(f"{p:g}" for p in psi)
    print(f"paper neo-Hookean, {args.mesh_size:g} mm mesh, pressures {shown} psi; top-1% at "
          f"{top_ref[at_top, 0]:g} psi")  # fmt: skip
    print(f"{'reading':12s} {'r/t':>4s} {'k0 (N/mm)':>10s} {'/ABAQUS':>8s} {'RMS k/k0':>9s} "
          f"{'top l-1':>8s} {'top l^2-1':>9s} {'ABAQUS':>7s} {'s':>6s}")  # fmt: skip
    for name in args.readings.split(","):
        fields = READINGS[name]
        for column, r_over_t in enumerate(RATIOS, start=1):
            start = time.perf_counter()
            spec = TypeI.from_ratios(r_over_t=r_over_t, **fields)
            result = simulate(spec, model, list(psi * PSI_IN_KPA), mesh_size=args.mesh_size,
                              jobs=2)  # fmt: skip
            k = np.asarray(result.table()["k_N_per_mm"], dtype=float)
            theirs = k_ref[:, column]
            rms = float(np.sqrt(np.mean((k / k[0] - theirs / theirs[0]) ** 2)))
            stretch, green = top_strains(result)
            print(f"{name:12s} {r_over_t:4g} {k[0]:10.4f} {k[0] / theirs[0]:8.2f} {rms:9.3f} "
                  f"{stretch:8.3f} {green:9.3f} {top_ref[at_top, column]:7.3f} "
                  f"{time.perf_counter() - start:6.1f}", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
