"""The floor that CHOLMOD sets under a curve (issue 12): how much of one 11-pressure k(p)
curve is sparse linear algebra, and the shortest 2-core wall time that leaves.

Runs the speed table's curves (``benchmarks/speed_table.py``) one process at a time
(``jobs = 1``, so every call is timed in this process) with a timer around each numeric
factorisation and each back-solve (:class:`inflatables.solvers.linear.Cholesky`), and
prints per curve: the serial wall time, the factorisations and back-solves with their
seconds, their share of the curve, and ``floor``: those seconds over 2 cores, the wall
time the curve could not beat on 2 cores even if everything else cost nothing.

Why it matters for the spring network: between the rough plates its quasi-Newton path,
and so its k, turns on the last bit of each factor and back-solve (a gradient summed in
another order moved k at 1 psi by 1.5%, CHANGELOG "A curve about 1.25x faster"), so
those calls cannot be made cheaper without moving its numbers: its floor is a floor of
the curve as it is computed.

    .venv/bin/python benchmarks/linear_algebra_floor.py [--only NAME]
"""

from __future__ import annotations

import argparse
import time

from speed_table import PRESSURES, cases

from inflatables import ContinuumModel, TypeI, simulate
from inflatables.solvers import linear

SPENT = {"numeric": [0.0, 0], "solve": [0.0, 0]}


def _timed(name: str, method):
    def timed(*args, **kwargs):
        start = time.perf_counter()
        try:
            return method(*args, **kwargs)
        finally:
            SPENT[name][0] += time.perf_counter() - start
            SPENT[name][1] += 1

    return timed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default=None, help="run the cases whose name contains this")
    args = parser.parse_args()
    simulate(particle=TypeI(), model=ContinuumModel(), pressures="0kPa", mesh_size=3.0,
             jobs=1)  # compile the kernels outside the timings  # fmt: skip
    linear.Cholesky._numeric = _timed("numeric", linear.Cholesky._numeric)
    linear.Cholesky.solve = _timed("solve", linear.Cholesky.solve)
    print(f"{'curve':40s} {'serial':>8s} {'factorisations':>20s} {'back-solves':>20s} "
          f"{'share':>6s} {'floor':>7s}")  # fmt: skip
    for name, kw in cases():
        if args.only and args.only not in name:
            continue
        for entry in SPENT.values():
            entry[:] = [0.0, 0]
        start = time.perf_counter()
        simulate(**kw, pressures=PRESSURES, mesh_size=1.0, jobs=1)
        wall = time.perf_counter() - start
        (tn, nn), (ts, ns) = SPENT["numeric"], SPENT["solve"]
        print(f"{name:40s} {wall:7.1f}s {nn:6d} in {tn:7.2f} s {ns:6d} in {ts:7.2f} s "
              f"{(tn + ts) / wall:6.1%} {(tn + ts) / 2:6.2f}s", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
