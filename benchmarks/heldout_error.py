"""The atlas surrogates' errors on designs none of them was trained on (issue 14).

k-fold cross-validation over an atlas measures the surrogate on its own kind of points:
over an evenly filled (Sobol) atlas it estimates the error over the design space, but
over an atlas with designs added where the surrogate was unsure (``inflatables sweep
--adaptive``) it weighs those hard places more. A held-out atlas, a sweep with another
seed, compares atlases fairly: each surrogate predicts the held-out designs and the
printed figure is its RMS error per quantity (k0/t relative), with the fraction of the
designs within 2 predicted standard deviations.

    inflatables sweep --particle I --n 64 --seed 7 --out HELD
    .venv/bin/python benchmarks/heldout_error.py HELD ATLAS [ATLAS ...] [--also HELD2 ...]

``--also`` pools the designs of more held-out sweeps (other seeds) with HELD's.
``--by-margin`` splits each pressure's error between the designs that hold the next sweep
pressure too and those for which it is the last pressure held (within one step of their
ballooning limit, where k/k0 and R/R0 change fastest).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from inflatables.design.space import RATIOS
from inflatables.design.surrogate import Surrogate, design_quantities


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


def held_out(folders: list[Path]) -> dict:
    """The designs with results of held-out sweeps, pooled: ratios (n, d) and values."""
    parts = []
    for folder in folders:
        atlas, outcomes = _table(folder / "atlas.csv"), _table(folder / "outcomes.csv")
        names = RATIOS["II" if "Ra_over_t" in atlas else "I"]
        parts.append(design_quantities(atlas, outcomes, names))
    if any(set(p["values"]) != set(parts[0]["values"]) for p in parts):
        raise SystemExit("the held-out sweeps differ in their pressures or particle type")
    return {"x": np.vstack([p["x"] for p in parts]),
            "values": {q: np.concatenate([p["values"][q] for p in parts])
                       for q in parts[0]["values"]}}  # fmt: skip


def scores(surrogate: Surrogate, held: dict) -> dict[str, dict]:
    """Per quantity (p_max aside), the surrogate's errors on the held-out designs that
    hold it: RMS and largest (k0/t relative), the fraction within 2 predicted std."""
    out = {}
    top = max(surrogate.pressures)
    for q in surrogate.quantities:
        y = held["values"].get(q)
        if q == "p_max" or y is None or not np.isfinite(y).any():
            continue
        ok = np.isfinite(y)
        mean, std = surrogate.predict(q, held["x"][ok])
        if q == "k0_over_t":
            err, std = mean / y[ok] - 1.0, std / mean
        else:
            err = mean - y[ok]
        out[q] = {"rms": float(np.sqrt(np.mean(err**2))), "max": float(np.abs(err).max()),
                  "within_2_std": float(np.mean(np.abs(err) <= 2 * std)),
                  "designs": int(ok.sum())}  # fmt: skip
        if "@" in q and float(q.split("@")[1]) < top:  # split: holding the next pressure?
            beyond = held["values"]["p_max"][ok] > float(q.split("@")[1]) * (1 + 1e-9)
            for name, part in (("margin", beyond), ("last", ~beyond)):
                out[q][name] = (float(np.sqrt(np.mean(err[part] ** 2))) if part.any()
                                else float("nan"), int(part.sum()))  # fmt: skip
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("heldout", type=Path, help="the held-out atlas folder (sweep output)")
    parser.add_argument("atlases", type=Path, nargs="+", help="atlas folders to compare")
    parser.add_argument("--also", type=Path, nargs="+", default=[],
                        help="more held-out atlas folders whose designs are pooled")  # fmt: skip
    parser.add_argument("--by-margin", action="store_true",
                        help="split each pressure's error: designs that hold the next sweep "
                             "pressure, and those at the last pressure they hold")  # fmt: skip
    args = parser.parse_args()
    held = held_out([args.heldout, *args.also])
    print(f"held-out {', '.join(map(str, [args.heldout, *args.also]))}: {len(held['x'])} "
          "designs with results; RMS error (k0/t relative) [fraction within 2 std]")  # fmt: skip
    for folder in args.atlases:
        s = Surrogate.load(folder / "surrogate.json")
        print(f"{str(folder):40s} trained on {len(s.x)} designs")
        for q, e in scores(s, held).items():
            line = (f"   {q:22s} {e['rms']:9.4f} [{e['within_2_std']:.2f}] max {e['max']:.4f} "
                    f"n={e['designs']}")  # fmt: skip
            if args.by_margin and "margin" in e:
                (rm, nm), (rl, nl) = e["margin"], e["last"]
                line += f"   holding the next: {rm:.4f} (n={nm}), at the last: {rl:.4f} (n={nl})"
            print(line)
        print()

if __name__ == "__main__":
    main()
