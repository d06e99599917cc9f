"""The reference k(p) of the refactor rule: a change that is not meant to move numbers must
leave these identical (to 1e-8 relative; CONTRIBUTING.md).

Cases (0 / 0.5 / 1 psi unless stated): springs a = 0, r/t = 0 on a 2 mm mesh with the
modulus 180 kPa, on the 1 mm mesh with it (the README quickstart) and on the paper's 1 mm
mesh with its literal u_l and uniform wall; the
paper's neo-Hookean reading (C10 = 30 kPa, uniform wall) at r/t = 2 and the default Yeoh
reading at r/t = 0, both on the 2 mm eighth model; type II particle A with the continuum
model (2 mm, 0 / 0.25 / 0.5 psi). Each runs serially and with two compression jobs.

    .venv/bin/python benchmarks/reference_cases.py [--save FILE] [--compare FILE] [--jobs 1,2]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from inflatables import PRESETS, ContinuumModel, SpringModel, TypeI, TypeII, simulate

PSI = "0,0.5,1psi"


def cases():
    yield "springs a=0 r/t=0 2mm E=180kPa", dict(
        particle=TypeI.from_ratios(r_over_t=0.0), model=SpringModel(a=0.0, youngs_modulus=0.18),
        pressures=PSI, mesh_size=2.0)  # fmt: skip
    yield "springs a=0 r/t=0 1mm E=180kPa (the README quickstart)", dict(
        particle=TypeI.from_ratios(r_over_t=0.0), model=SpringModel(a=0.0), pressures=PSI,
        mesh_size=1.0)  # fmt: skip
    yield "springs a=0 r/t=0 1mm literal u_l", dict(
        particle=TypeI.from_ratios(r_over_t=0.0, cavity_corner="offset"),
        model=SpringModel(a=0.0, u_l=0.018), pressures=PSI, mesh_size=1.0)  # fmt: skip
    yield "neo-hookean literal r/t=2 2mm", dict(
        particle=TypeI.from_ratios(r_over_t=2.0, cavity_corner="offset"),
        model=ContinuumModel(material=PRESETS["paper-neo-hookean"]), pressures=PSI,
        mesh_size=2.0)  # fmt: skip
    yield "yeoh default r/t=0 2mm", dict(
        particle=TypeI.from_ratios(r_over_t=0.0), model=ContinuumModel(), pressures=PSI,
        mesh_size=2.0)  # fmt: skip
    a = TypeII.from_ratios(r_over_t=1.5, Ra_over_t=6, R_over_t=10, h_over_t=5, thickness=2.0)
    yield (
        "type II A continuum 2mm",
        dict(particle=a, model=ContinuumModel(), pressures="0,0.25,0.5psi", mesh_size=2.0),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", default="1,2", help="compression jobs to run each case with")
    parser.add_argument("--save", default=None, help="write the results to this JSON file")
    parser.add_argument("--compare", default=None, help="compare with a saved JSON file")
    args = parser.parse_args()
    out = {}
    for name, kw in cases():
        for jobs in (int(j) for j in args.jobs.split(",")):
            start = time.perf_counter()
            table = simulate(**kw, jobs=jobs).table()
            key = f"{name} jobs={jobs}"
            out[key] = {q: [float(v) for v in table[c]] for q, c in (
                ("k", "k_N_per_mm"), ("radius", "radius_mm"), ("volume", "cavity_volume_mm3"),
                ("top1", "top1_strain"))}  # fmt: skip
            out[key]["wall_s"] = time.perf_counter() - start
            print(f"{key:42s} k = " + ", ".join(f"{v:.10g}" for v in out[key]["k"])
                  + f" N/mm ({out[key]['wall_s']:.1f} s)", flush=True)  # fmt: skip
    if args.save:
        with open(args.save, "w") as fh:
            json.dump(out, fh, indent=1)
    if args.compare:
        with open(args.compare) as fh:
            before = json.load(fh)
        worst = 0.0
        for key, now in out.items():
            if key not in before:
                print(f"{key}: not in {args.compare}")
                continue
            for q in ("k", "radius", "volume", "top1"):
                a, b = np.array(before[key][q]), np.array(now[q])
                rel = float(np.max(np.abs(a - b) / np.abs(a))) if a.shape == b.shape else np.inf
                worst = max(worst, rel)
                if rel > 0:
                    print(f"{key:42s} {q:6s} largest relative change {rel:.2e}")
        print(f"largest relative change against {args.compare}: {worst:.2e}")
        sys.exit(0 if worst <= 1e-8 else 1)


if __name__ == "__main__":
    main()
