"""Cross-validation on the type I data (issue 13, item 4): calibrate on one r/t, predict
the other three.

For each r/t in 0, 0.5, 1, 2: fit the named parameters (default the Yeoh C10, C20) to that
particle's measured k(p) (:func:`inflatables.inverse.calibrate`, 2 mm mesh, the
experiments' 2 mm closure, friction 0.15), then run the other three particles with the
fitted parameters (geometry parameters, such as cap_thickness, are taken as a property of
the fabrication, the same for every particle). Prints, per fitted-on and predicted r/t,
RMS(k/k0), the RMS relative error of k and the k0 ratio (docs/errata.md, 4), and the wall
time and forward runs of each calibration; ``--save F`` writes it all as JSON.

    .venv/bin/python benchmarks/cross_validation.py [--fit C10,C20] [--mesh-size 2] \
        [--data ../shared/reference/Inflatable-particles] [--only 0,2] [--save F]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from inflatables.experiments import agreement, load_type_i
from inflatables.geometry import TypeI
from inflatables.inverse import (
    Setup,
    Target,
    apply_parameters,
    calibrate,
    parameter_kinds,
    run_forward,
)
from inflatables.materials import PRESETS
from inflatables.protocol import _worker_init

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "reference" / "Inflatable-particles"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fit", default="C10,C20")
    parser.add_argument("--mesh-size", type=float, default=2.0)
    parser.add_argument("--data", default=str(DATA))
    parser.add_argument("--only", default=None, help="fit on these r/t only (comma list)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--save", default=None)
    args = parser.parse_args()
    measured = load_type_i(Path(args.data))
    start = PRESETS["ecoflex-0050-yeoh"]
    setup = Setup("yeoh", tuple(start.constants), mesh_size=args.mesh_size)
    fit = tuple(args.fit.split(","))
    targets = {
        rt: Target(TypeI.from_ratios(r_over_t=rt), m.pressure_kpa, m.k, m.k_std, f"r/t={rt:g}")
        for rt, m in measured.items()
    }
    only = [float(v) for v in args.only.split(",")] if args.only else list(targets)
    ctx = multiprocessing.get_context("fork")
    rows, saved = [], []
    with ProcessPoolExecutor(args.jobs, mp_context=ctx, initializer=_worker_init) as pool:
        for rt in only:
            t0 = time.perf_counter()
            cal = calibrate([targets[rt]], setup, fit, executor=pool, max_runs=80)
            wall = time.perf_counter() - t0
            shown = ", ".join(
                f"{n} = {v * 1e3 if u == 'MPa' else v:.4g} +- {s * 1e3 if u == 'MPa' else s:.2g}"
                f" {'kPa' if u == 'MPa' else u}"
                for n, v, s, u in zip(cal.names, cal.values, cal.standard_errors, cal.units,
                                      strict=True)
            )  # fmt: skip
            print(f"fitted on r/t = {rt:g}: {shown}; s = {cal.residual_std:.3g}; "
                  f"{cal.runs} runs, {wall:.0f} s", flush=True)  # fmt: skip
            others = [o for o in targets if o != rt]
            tasks = []
            for o in others:
                kinds = parameter_kinds("yeoh", 3, fit, targets[o].particle)
                constants, particle = apply_parameters(
                    setup, fit, kinds, cal.values, targets[o].particle
                )
                other = targets[o]
                moved = Target(particle, other.pressures_kpa, other.k, other.k_std)
                tasks.append((setup, constants, moved))
            predicted = dict(zip(others, pool.map(run_forward, tasks), strict=True))
            predicted[rt] = cal.k_fitted[0]
            for o in targets:
                a = agreement(measured[o].pressure_kpa, predicted[o], measured[o])
                rows.append((rt, o, a))
                print(f"   {'fitted' if o == rt else 'predicted'} r/t = {o:g}: RMS(k/k0) "
                      f"{a['rms_k_over_k0']:.4f}, RMS rel k {a['rms_rel_k']:.4f}, "
                      f"k0 ratio {a['k0_ratio']:.3f}", flush=True)  # fmt: skip
            saved.append({"fitted_on": rt, "names": list(cal.names),
                          "values": list(cal.values), "standard_errors": list(cal.standard_errors),
                          "correlation": np.asarray(cal.correlation).tolist(),
                          "residual_std": cal.residual_std, "runs": cal.runs, "wall_time_s": wall,
                          "k": {str(o): list(map(float, predicted[o])) for o in targets},
                          "agreement": {str(o): a for f, o, a in rows if f == rt}})  # fmt: skip
    print(f"\nfit {args.fit} (Yeoh), mesh {args.mesh_size:g} mm")
    print(f"{'fitted on':>9} {'r/t':>5} {'RMS k/k0':>9} {'RMS rel k':>9} {'k0 ratio':>8}")
    for rt, o, a in rows:
        mark = "*" if o == rt else " "
        print(f"{rt:9g} {o:5g}{mark} {a['rms_k_over_k0']:9.4f} {a['rms_rel_k']:9.4f} "
              f"{a['k0_ratio']:8.3f}")  # fmt: skip
    print("(* the particle fitted on)")
    if args.save:
        Path(args.save).write_text(json.dumps(saved, indent=1))


if __name__ == "__main__":
    main()
