"""Wall time of each packing protocol on LAMMPS against N, on 1 and 2 MPI ranks.

    .venv/bin/python benchmarks/packing_protocols.py [--n 100,1000,10000] [--ranks 1,2]

Type I particles (r/t = 0) with the linear law of a measured-like k(p), R(p) (0.146
N/mm, 10 mm at 0; 0.120 N/mm, 10.69 mm at 1 psi: our default model's), a 50:50 mixture
with the particle scaled by 1.4, from random positions:

- compress: phi 0.84 to 0.88 in 4 steps (``--compress-steps``: 0.01 each), B and G at
  each (a relaxation with 3 shear probes at each of the 5 fractions);
- inflate: compressed from 0.78 to 0.80 in 2 steps at 0 psi, then every particle to 1
  psi in 2 stages (phi 0.91 at the end);
- jam: the box at phi = 0.80 (at 0 psi), every particle to 1 psi in 4 stages.

Prints per protocol, N and ranks the LAMMPS wall time (writing the files and running
them; no pictures) and the last step's 2d pressure, which the 2-rank run must repeat.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from inflatables.packing import granular
from inflatables.packing.contact_law import from_stiffness
from inflatables.packing.granular import Compress, Inflate, jam, random_packing
from inflatables.packing.tables import Kind
from inflatables.units import psi_to_kpa


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", default="100,1000,10000")
    parser.add_argument("--ranks", default="1,2")
    parser.add_argument("--compress-steps", type=int, default=4,
                        help="compression steps of the compress protocol (default 4)")
    args = parser.parse_args()
    p1 = float(psi_to_kpa(1.0)) * 1e-3
    law = from_stiffness([0.0, p1], [0.146, 0.120], [10.0, 10.69], max_indentation=1.0)
    print("protocol     N  ranks  wall (s)  ms/particle   p_last (N/mm)")
    for n in (int(v) for v in args.n.split(",")):
        kinds = [Kind(law, 0.0, 1.0), Kind(law, 0.0, 1.4)]
        kind_of = np.arange(n) % 2
        packing = random_packing(kinds, kind_of, 0.84, seed=0)
        protocols = {"compress": Compress(0.84, 0.84 + 0.01 * args.compress_steps,
                                          args.compress_steps),
                     "inflate": Inflate(0.80, np.full(n, p1), 2, start=0.78, compress_steps=2),
                     "jam": jam(0.80, p1, n, 4)}  # fmt: skip
        for name, protocol in protocols.items():
            first = None
            for ranks in (int(v) for v in args.ranks.split(",")):
                with tempfile.TemporaryDirectory() as tmp:
                    t = time.perf_counter()
                    granular.write_inputs(Path(tmp), packing, protocol)
                    granular.run_inputs(Path(tmp), mpi=ranks, timeout=7200)
                    wall = time.perf_counter() - t
                    p = granular.read_response(Path(tmp), protocol.shear).pressure[-1]
                diff = ""
                if first is None:
                    first = p
                else:
                    diff = f"  (vs 1 rank: {abs(p - first) / max(abs(first), 1e-300):.1e})"
                print(f"{name:9s} {n:6d}  {ranks:4d}  {wall:8.1f}  {1e3 * wall / n:12.2f}  "
                      f"{p:12.5g}{diff}", flush=True)


if __name__ == "__main__":
    main()
