"""How the atlas surrogate's errors fall with the number of designs (issue 14).

For each particle type's shipped atlas, the surrogate is refitted (maximum likelihood)
on the first n designs of the sweep's Sobol sequence (the order the sweep ran them) and
its 5-fold cross-validated errors are printed per quantity: relative RMS for k0/t, RMS
for k/k0 and R/R0 at the sweep's pressures, and the fraction of held-out designs within
2 predicted standard deviations.

    .venv/bin/python benchmarks/surrogate_learning_curve.py [--particle I II] [--atlas DIR]
        [--recipe 1 2]

``--recipe``: the surrogate recipes to compare (:mod:`inflatables.design.surrogate`; default the
current one). ``--heldout DIR [DIR ...]``: score each surrogate on the designs of held-out
sweeps (``atlases/heldout``; ``benchmarks/heldout_error.py``) instead of by 5-fold CV, a
fair comparison when the atlas's later designs are adaptive ones; ``--sizes`` gives the
numbers of designs to try.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from heldout_error import held_out, scores

from inflatables.design.atlas import load_atlas
from inflatables.design.surrogate import RECIPE, Surrogate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--particle", nargs="+", default=["I", "II"])
    parser.add_argument("--atlas", default=None, help="an atlas folder (one particle type)")
    parser.add_argument("--steps", type=int, default=5, help="numbers of designs tried")
    parser.add_argument("--sizes", type=int, nargs="+", default=None,
                        help="numbers of designs tried (default: --steps of them, evenly)")
    parser.add_argument("--recipe", type=int, nargs="+", default=[RECIPE])
    parser.add_argument("--heldout", type=Path, nargs="+", default=None,
                        help="held-out sweep folders to score on instead of 5-fold CV")
    args = parser.parse_args()
    held = None if args.heldout is None else held_out(args.heldout)
    for kind, recipe in ((k, r) for k in args.particle for r in args.recipe):
        full = load_atlas(kind, None if args.atlas is None else Path(args.atlas))
        if held is not None and held["x"].shape[1] != len(full.names):
            print(f"type {kind}: the held-out designs are of the other particle type; skipped")
            continue
        total = len(full.x)
        sizes = sorted({int(v) for v in np.linspace(16, total, args.steps)}
                       if args.sizes is None else {min(n, total) for n in args.sizes})
        quantities = [q for q in full.quantities if q != "p_max"]
        how = "5-fold CV" if held is None else f"on {len(held['x'])} held-out designs"
        print(f"type {kind} atlas: {total} designs with results; surrogate recipe {recipe}; "
              f"{how}, RMS (k0/t relative) [fraction within 2 std]")
        print(f"{'designs':>8s} " + " ".join(f"{q:>22s}" for q in quantities))
        # n: the held-out designs that hold the quantity's pressure
        for n in sizes:
            sub = Surrogate(full.bounds, full.x[:n], {q: v[:n] for q, v in full.values.items()},
                            full.info, recipe=recipe).fit()  # fmt: skip
            cv = sub.cross_validate() if held is None else scores(sub, held)
            cells = []
            for q in quantities:
                if q not in cv:
                    cells.append(f"{'-':>22s}")
                    continue
                e = cv[q]
                value = f"{e['rms']:.2%}" if q == "k0_over_t" else f"{e['rms']:.4f}"
                cell = f"{value} [{e['within_2_std']:.2f}] n={e['designs']}"
                cells.append(f"{cell:>22s}")
            print(f"{n:8d} " + " ".join(cells))


if __name__ == "__main__":
    main()
