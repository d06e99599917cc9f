"""Cross-validation on the type I data (issue 13, item 4): calibrate on one r/t, predict
the other three.

For each r/t in 0, 0.5, 1, 2: fit the named parameters (default the Yeoh C10, C20) to that
particle's measured k(p) (:func:`inflatables.identify.inverse.calibrate`, 2 mm mesh, the
experiments' 2 mm closure, friction 0.15), then run the other three particles with the
fitted parameters (geometry parameters, such as cap_thickness, are taken as a property of
the fabrication, the same for every particle). Prints, per fitted-on and predicted r/t,
RMS(k/k0), the RMS relative error of k and the k0 ratio (docs/errata.md, 4), and the wall
time and forward runs of each calibration; ``--save F`` writes it all as JSON.
``--figure F.png`` also runs the sensitivities of the predicted particles (one more run per
parameter and particle) and draws, per fitted-on r/t, the measured k/k0 of all four with
the predictions and their +-1 standard deviation band from the calibration's covariance
(first order).

    .venv/bin/python benchmarks/cross_validation.py [--fit C10,C20] [--mesh-size 2] \
        [--data ../shared/reference/Inflatable-particles] [--only 0,2] [--save F] \
        [--figure F.png] [--seam-width-mm W --fit C10,C20,seam_modulus_ratio]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from inflatables.experiment.schedule import worker_init
from inflatables.geometry.particles import TypeI
from inflatables.identify.inverse import (
    CalibrationError,
    MeasuredParticle,
    Setup,
    apply_parameters,
    calibrate,
    parameter_kinds,
    run_forward,
)
from inflatables.materials.files import PRESETS
from inflatables.measured.authors import agreement, load_type_i
from inflatables.models.fabrication import Fabrication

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
    parser.add_argument("--figure", default=None)
    parser.add_argument("--max-runs", type=int, default=80)
    parser.add_argument("--verbose", action="store_true", help="print every forward run")
    parser.add_argument(
        "--seam-width-mm",
        type=float,
        default=0.0,
        help="a seam of this width (fit seam_modulus_ratio to use it)",
    )
    args = parser.parse_args()
    measured = load_type_i(Path(args.data))
    start = PRESETS["ecoflex-0050-yeoh"]
    setup = Setup("yeoh", tuple(start.constants), mesh_size=args.mesh_size,
                  fabrication=Fabrication(seam_width=args.seam_width_mm))  # fmt: skip
    fit = tuple(args.fit.split(","))
    targets = {
        rt: MeasuredParticle(TypeI.from_ratios(r_over_t=rt), m.pressure_kpa, m.k, m.k_std,
                             f"r/t={rt:g}")
        for rt, m in measured.items()
    }
    only = [float(v) for v in args.only.split(",")] if args.only else list(targets)
    ctx = multiprocessing.get_context("fork")
    rows, saved = [], []
    with ProcessPoolExecutor(args.jobs, mp_context=ctx, initializer=worker_init) as pool:
        for rt in only:
            t0 = time.perf_counter()
            try:
                cal = calibrate([targets[rt]], setup, fit, executor=pool,
                                max_runs=args.max_runs,
                                progress=(lambda line: print("   ", line, flush=True))
                                if args.verbose else None)  # fmt: skip
            except CalibrationError as exc:  # a row without a result; the others go on
                print(f"fitted on r/t = {rt:g}: no result after "
                      f"{time.perf_counter() - t0:.0f} s: {exc}", flush=True)  # fmt: skip
                continue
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
                constants, particle, run_setup = apply_parameters(
                    setup, fit, kinds, cal.values, targets[o].particle
                )
                other = targets[o]
                moved = MeasuredParticle(particle, other.pressures_kpa, other.k, other.k_std)
                tasks.append((run_setup, constants, moved))
            predicted = dict(zip(others, pool.map(run_forward, tasks), strict=True))
            predicted[rt] = cal.k_fitted[0]
            bands = {}
            if args.figure:
                bands = _bands(pool, setup, fit, cal, {o: targets[o] for o in others}, predicted)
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
                          "agreement": {str(o): a for f, o, a in rows if f == rt},
                          "k_over_k0_std": {str(o): list(map(float, b))
                                            for o, b in bands.items()}})  # fmt: skip
    print(f"\nfit {args.fit} (Yeoh), mesh {args.mesh_size:g} mm")
    print(f"{'fitted on':>9} {'r/t':>5} {'RMS k/k0':>9} {'RMS rel k':>9} {'k0 ratio':>8}")
    for rt, o, a in rows:
        mark = "*" if o == rt else " "
        print(f"{rt:9g} {o:5g}{mark} {a['rms_k_over_k0']:9.4f} {a['rms_rel_k']:9.4f} "
              f"{a['k0_ratio']:8.3f}")  # fmt: skip
    print("(* the particle fitted on)")
    if args.save:
        Path(args.save).write_text(json.dumps(saved, indent=1))
    if args.figure:
        _figure(saved, measured, args, Path(args.figure))


def _bands(pool, setup, fit, cal, others, predicted):
    """std of k/k0 (first order) of each predicted particle from the fit's covariance."""
    cov = cal.covariance()
    steps = [1e-3 * abs(v) if u != "mm" and n != "fillet_aspect" else 2e-2 * abs(v)
             for n, v, u in zip(cal.names, cal.values, cal.units, strict=True)]  # fmt: skip
    tasks, keys = [], []
    for o, t in others.items():
        kinds = parameter_kinds("yeoh", 3, fit, t.particle)
        for j, h in enumerate(steps):
            values = list(cal.values)
            values[j] += h
            constants, particle, run_setup = apply_parameters(setup, fit, kinds, values,
                                                              t.particle)  # fmt: skip
            tasks.append((run_setup, constants,
                          MeasuredParticle(particle, t.pressures_kpa, t.k, t.k_std)))  # fmt: skip
            keys.append((o, j))
    runs = dict(zip(keys, pool.map(run_forward, tasks), strict=True))
    out = {}
    for o in others:
        k = predicted[o]
        ratio = k / k[0]
        jac = np.column_stack([(runs[(o, j)] / runs[(o, j)][0] - ratio) / h
                               for j, h in enumerate(steps)])  # fmt: skip
        out[o] = np.sqrt(np.maximum(np.einsum("pi,ij,pj->p", jac, cov, jac), 0.0))
    return out


def _figure(saved, measured, args, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(saved), figsize=(3.6 * len(saved), 3.6), sharey=True,
                             constrained_layout=True, squeeze=False)  # fmt: skip
    colors = {0.0: "C0", 0.5: "C1", 1.0: "C2", 2.0: "C3"}
    for ax, entry in zip(axes[0], saved, strict=True):
        rt = entry["fitted_on"]
        for o, m in measured.items():
            c = colors.get(o, "k")
            ax.errorbar(m.pressure_kpa, m.k_over_k0, yerr=m.k_std / m.k0, fmt="o", ms=3,
                        color=c, capsize=2)  # fmt: skip
            k = np.array(entry["k"][str(o)])
            ratio = k / k[0]
            if o == rt:
                ax.plot(m.pressure_kpa, ratio, "--", color=c, label=f"r/t={o:g} (fitted)")
            else:
                ax.plot(m.pressure_kpa, ratio, "-", color=c, label=f"r/t={o:g} (predicted)")
                std = np.array(entry.get("k_over_k0_std", {}).get(str(o), np.zeros_like(k)))
                ax.fill_between(m.pressure_kpa, ratio - std, ratio + std, color=c, alpha=0.25,
                                lw=0)  # fmt: skip
        ax.set_title(f"fitted on r/t = {rt:g} ({args.fit})", fontsize=9)
        ax.set_xlabel("p (kPa)")
        ax.legend(fontsize=7)
    axes[0][0].set_ylabel("k / k0")
    fig.suptitle("points: measured (3 samples x 3 repeats, +-1 std.); lines: model; bands: "
                 "+-1 std. propagated from the fit's covariance", fontsize=8)  # fmt: skip
    fig.savefig(path, dpi=150)
    plt.close(fig)


if __name__ == "__main__":
    main()
