"""How much k depends on the fit window and on fitting through the origin.

Reads ``force_displacement.csv`` of an ``inflatables simulate`` run and refits k at each
pressure four ways: free intercept or through the origin, over closures up to 2 mm (our
default: the experiments' "slope up to 2 mm") or up to 1.75 mm (the window of a CalculiX
model of the same particle, docs/model.md).

    .venv/bin/python benchmarks/fit_window.py RESULTS_DIR [RESULTS_DIR ...]
"""

from __future__ import annotations

import csv
import sys
from collections import defaultdict

import numpy as np

from inflatables.experiment.analysis import fit_stiffness


def main(folders) -> None:
    for folder in folders:
        rows = defaultdict(list)
        with open(f"{folder}/force_displacement.csv") as fh:
            for r in csv.DictReader(fh):
                if r["trial"] == "0":
                    rows[float(r["pressure_kPa"])].append(
                        (float(r["closure_mm"]), float(r["force_N"]))
                    )
        print(f"{folder}: k (N/mm) by fit")
        print("  p (kPa)  free 0-2   origin 0-2   free 0-1.75   origin 0-1.75   secant 2 mm")
        for p, pts in sorted(rows.items()):
            d, f = np.array(pts).T
            ks = [fit_stiffness(d, f, w, o)[0] for o in (False, True) for w in (2.0, 1.75)]
            free2, free175, orig2, orig175 = ks
            print(f"  {p:7.3f}  {free2:8.4f}   {orig2:8.4f}     {free175:8.4f}      "
                  f"{orig175:8.4f}       {f[-1] / d[-1]:8.4f}")  # fmt: skip
            print(
                f"           ratios to free 0-2: origin {orig2 / free2:.3f}, 0-1.75 "
                f"{free175 / free2:.3f}, origin 0-1.75 {orig175 / free2:.3f}"
            )


if __name__ == "__main__":
    main(sys.argv[1:])
