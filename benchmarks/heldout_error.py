"""The atlas surrogates' errors on designs none of them was trained on (issue 14).

k-fold cross-validation over an atlas measures the surrogate on its own kind of points:
over an evenly filled (Sobol) atlas it estimates the error over the design space, but
over an atlas with designs added where the surrogate was unsure (``inflatables sweep
--adaptive``) it weighs those hard places more. A held-out atlas, a sweep with another
seed, compares atlases fairly: each surrogate predicts the held-out designs and the
printed figure is its RMS error per quantity (k0/t relative), with the fraction of the
designs within 2 predicted standard deviations.

    inflatables sweep --particle I --n 64 --seed 7 --out HELD
    .venv/bin/python benchmarks/heldout_error.py HELD ATLAS [ATLAS ...]
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from inflatables.designspace import RATIOS
from inflatables.surrogate import Surrogate, design_quantities


def _table(path: Path) -> dict[str, list]:
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    out: dict[str, list] = {k: [r[k] for r in rows] for k in rows[0]}
    for k, v in out.items():
        try:
            out[k] = [float(x) if x != "" else float("nan") for x in v]
        except ValueError:
            pass  # a text column (outcome, reason)
    out["design"] = [int(d) for d in out["design"]]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("heldout", type=Path, help="the held-out atlas folder (sweep output)")
    parser.add_argument("atlases", type=Path, nargs="+", help="atlas folders to compare")
    args = parser.parse_args()
    atlas, outcomes = _table(args.heldout / "atlas.csv"), _table(args.heldout / "outcomes.csv")
    names = RATIOS["II" if "Ra_over_t" in atlas else "I"]
    held = design_quantities(atlas, outcomes, names)
    print(f"held-out atlas {args.heldout}: {len(held['x'])} designs with results; RMS error "
          "(k0/t relative) [fraction within 2 std]")  # fmt: skip
    for folder in args.atlases:
        s = Surrogate.load(folder / "surrogate.json")
        print(f"{str(folder):40s} trained on {len(s.x)} designs")
        for q in s.quantities:
            y = held["values"].get(q)
            if q == "p_max" or y is None or not np.isfinite(y).any():
                continue
            ok = np.isfinite(y)
            mean, std = s.predict(q, held["x"][ok])
            if q == "k0_over_t":
                err, std = mean / y[ok] - 1.0, std / mean
            else:
                err = mean - y[ok]
            rms = float(np.sqrt(np.mean(err**2)))
            inside = float(np.mean(np.abs(err) <= 2 * std))
            print(f"   {q:22s} {rms:9.4f} [{inside:.2f}] max {np.abs(err).max():.4f} "
                  f"n={ok.sum()}")
        print()


if __name__ == "__main__":
    main()
