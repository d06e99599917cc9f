"""Is one contact law enough? Type I particles pressed by several frictionless plates at
once in the continuum model, against independent contacts (the packing's two-plate
contact law) and against the angular compliance fitted on equal plate sets.

    .venv/bin/python benchmarks/confinement.py [--quick] [--mesh-size 2] [--out results/confinement]

For each particle (r/t = 0 softening, r/t = 2 stiffening) and pressure (0 and 1 psi):
:func:`inflatables.packing.confinement.confine` with 2 to 6 plates at equal angles
(the fit of :class:`~inflatables.packing.confinement.AngularCompliance`) and two
unequal sets it is not fitted on, (0, 135, 225) and (0, 60, 180, 300) degrees, each
plate travelling 0.25 to 1 mm from first contact. The error of a prediction is its
largest plate-force error over the set's largest force. ``--quick``: r/t = 0 at 0 psi
only (about 3 min on 2 cores). Writes ``confinement.png`` and ``confinement.csv``.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np

from inflatables.geometry.particles import TypeI
from inflatables.packing.confinement import angular_compliance, confine, predict
from inflatables.units import psi_to_kpa

EQUAL = (2, 3, 4, 5, 6)
HELD_OUT = ((0, 135, 225), (0, 60, 180, 300))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="r/t = 0 at 0 psi only")
    parser.add_argument("--mesh-size", type=float, default=2.0, help="mm")
    parser.add_argument("--out", default="results/confinement", help="folder")
    args = parser.parse_args()
    cases = [(0.0, 0.0)] if args.quick else [(rt, p) for rt in (0.0, 2.0) for p in (0.0, 1.0)]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, runs = [], {}
    started = time.perf_counter()
    for rt, psi in cases:
        t0 = time.perf_counter()
        p = float(psi_to_kpa(psi)) / 1e3
        res = confine(TypeI(fillet_radius=2.0 * rt), p, plates=EQUAL + HELD_OUT,
                      indentation=1.0, steps=4, mesh_size=args.mesh_size)  # fmt: skip
        body = angular_compliance(res)
        runs[(rt, psi)] = (res, body)
        print(f"r/t = {rt:g}, p = {psi:g} psi: R = {res[2].radius:.3f} mm, "
              f"{time.perf_counter() - t0:.0f} s")
        for n in EQUAL[1:]:
            ratio = res[n].mean_force[1:] / res[2].mean_force[1:]
            print(f"  {n} plates at equal angles: force / one contact's = "
                  + " ".join(f"{v:.3f}" for v in ratio))
        for key in HELD_OUT:
            c = res[key]
            for i, travel in enumerate(c.indentation[1:], start=1):
                fe = c.forces[i]
                law, fit = predict(res[2], c.angles, travel), body.forces(c.angles, travel)
                e_law = float(np.abs(law - fe).max() / fe.max())
                e_fit = float(np.abs(fit - fe).max() / fe.max())
                rows.append({"r_over_t": rt, "pressure_psi": psi, "plates_deg": str(key),
                             "travel_mm": travel, "continuum_N": " ".join(f"{v:.4f}" for v in fe),
                             "contact_law_N": " ".join(f"{v:.4f}" for v in law),
                             "angular_compliance_N": " ".join(f"{v:.4f}" for v in fit),
                             "error_contact_law": e_law,
                             "error_angular_compliance": e_fit})  # fmt: skip
                print(f"  {str(key):18s} travel {travel:.2f} mm: continuum "
                      f"{np.array2string(fe, precision=4)} N; contact law error "
                      f"{100 * e_law:5.1f}%, angular compliance {100 * e_fit:4.1f}%")
    with open(out / "confinement.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    _plot(runs, out / "confinement.png")
    worst_law = max(r["error_contact_law"] for r in rows)
    worst_fit = max(r["error_angular_compliance"] for r in rows)
    print(f"wrote {out / 'confinement.png'}, {out / 'confinement.csv'} "
          f"({time.perf_counter() - started:.0f} s)")
    print(f"held-out plate sets: largest error contact law {100 * worst_law:.1f}%, "
          f"angular compliance {100 * worst_fit:.1f}%")


def _plot(runs: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(runs), len(HELD_OUT) + 1, figsize=(12, 3.2 * len(runs)),
                             squeeze=False)  # fmt: skip
    for row, ((rt, psi), (res, body)) in enumerate(runs.items()):
        ax = axes[row, 0]
        for n in EQUAL:
            ax.plot(res[n].indentation, res[n].mean_force, "o-", ms=3, label=f"{n} plates")
        ax.set_title(f"r/t = {rt:g}, {psi:g} psi: equal sets (fitted)", fontsize=8)
        ax.set(xlabel="travel (mm)", ylabel="force per plate (N)")
        ax.legend(fontsize=7)
        for col, key in enumerate(HELD_OUT, start=1):
            ax = axes[row, col]
            c = res[key]
            d = c.indentation
            for k, angle in enumerate(c.angles):
                color = f"C{k}"
                ax.plot(d, c.forces[:, k], "o", color=color, label=f"{angle:g} deg continuum")
                ax.plot(d, [predict(res[2], c.angles, t)[k] if t else 0 for t in d], ":",
                        color=color)  # fmt: skip
                ax.plot(d, [body.forces(c.angles, t)[k] if t else 0 for t in d], "-",
                        color=color)  # fmt: skip
            ax.set_title(f"{key} deg, held out\n(dots: law; lines: compliance)", fontsize=8)
            ax.set(xlabel="travel (mm)", ylabel="plate force (N)")
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
