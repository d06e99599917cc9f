"""Issue 33's first hypothesis: the testing machine finds "initial contact" by a force
threshold, and its 2 mm window starts there (an inflated particle's curved surface makes
first contact soft; a threshold skips more of it at higher p).

Runs the ten training particles (type I r/t = 0, 0.5, 1, 2; type II A, C, E, G, L, N;
default Yeoh reading, friction 0.15) once each at their measured pressures up to 1 psi
with the closure extended to ``--closure`` mm, and reads k from the same force curves for
every threshold (:func:`inflatables.experiment.analysis.fit_stiffness_after_threshold`;
threshold 0 is the window from the true first contact, read the same way). Then
leave-one-particle-out: for each particle, the threshold that minimises the mean
RMS(k/k0) over the other nine, and that particle's errors with it. Prints the table per
particle (RMS(k/k0), k0 ratio for type I, mean |d R/R0| for type II: the threshold does
not touch R) with the threshold off and with the left-out choice, and whether the
hypothesis lowers the left-out error.

    .venv/bin/python benchmarks/contact_threshold.py [--mesh-size 2] [--closure 3.5]
        [--thresholds 0,0.01,0.02,0.05,0.1,0.15,0.2] [--workers 2] [--save F] [--load F]
        [--data ../shared/reference/Inflatable-particles]

``--save`` keeps the force curves (JSON) so ``--load`` re-reads them with other
thresholds without simulating again. Only the six type II particles in the data folder
are read (the held-back six are not there and not looked for).
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from inflatables import ContinuumModel, TypeI
from inflatables.experiment.analysis import fit_stiffness_after_threshold
from inflatables.experiment.curve import run_curve
from inflatables.experiment.protocol import Protocol
from inflatables.geometry.meshing import mesh_particle
from inflatables.measured.authors import load_type_i, load_type_ii
from inflatables.studies.type_ii_paper import TYPE_II_LABELS, type_ii_particle
from inflatables.units import kpa_to_mpa, mpa_to_kpa, psi_to_kpa

TRAINING_II = ("A", "C", "E", "G", "L", "N")
TYPE_I_RATIOS = (0.0, 0.5, 1.0, 2.0)
MAX_KPA = float(psi_to_kpa(1.0)) * (1 + 1e-9)


def training(data: Path) -> list[dict]:
    """The ten training particles: name, measured pressures (kPa), k/k0, k0, R/R0."""
    out = []
    for rt, m in sorted(load_type_i(data).items()):
        if rt not in TYPE_I_RATIOS:
            continue
        use = m.pressure_kpa <= MAX_KPA
        k = m.k[use]
        out.append({"name": f"I r/t={rt:g}", "kind": "I", "r_over_t": rt,
                    "kpa": list(map(float, m.pressure_kpa[use])),
                    "k_over_k0": list(map(float, k / k[0])), "k0": float(k[0]),
                    "radius_ratio": None})  # fmt: skip
    _, curves = load_type_ii(data)
    for label in TRAINING_II:
        c = curves[label]
        use = c.pressure_kpa <= MAX_KPA
        out.append({"name": f"II {label}", "kind": "II", "label": label,
                    "kpa": list(map(float, c.pressure_kpa[use])),
                    "k_over_k0": list(map(float, c.k_over_k0[use])), "k0": None,
                    "radius_ratio": list(map(float, c.radius_ratio[use]))})  # fmt: skip
    return out


def simulate_one(job: tuple[dict, float, float]) -> dict:
    """One particle's force curves at its measured pressures (closure extended)."""
    part, mesh_size, closure = job
    model = ContinuumModel()
    if part["kind"] == "I":
        spec, h = TypeI.from_ratios(r_over_t=part["r_over_t"]), mesh_size
    else:
        spec = type_ii_particle(part["label"])
        h = mesh_size * TYPE_II_LABELS[part["label"]][4]
    mesh = mesh_particle(spec, h, 0, *model.mesh_options)
    pressures = tuple(float(kpa_to_mpa(p)) for p in part["kpa"])
    start = time.perf_counter()
    curve = run_curve(spec, model, mesh, Protocol(pressures, closure=closure, fit_closure=2.0),
                      jobs=1)  # fmt: skip
    return {**part, "seconds": time.perf_counter() - start,
            "pressures_kpa": [float(mpa_to_kpa(r.pressure)) for r in curve.records],
            "closures": [list(map(float, r.closures)) for r in curve.records],
            "forces": [list(map(float, r.forces)) for r in curve.records],
            "radius": [float(r.radius) for r in curve.records]}  # fmt: skip


def stiffness(run: dict, threshold: float) -> np.ndarray:
    """k (N/mm) at each pressure read with the threshold (NaN where the closure is short)."""
    ks = []
    for d, f in zip(run["closures"], run["forces"], strict=True):
        try:
            ks.append(fit_stiffness_after_threshold(np.array(d), np.array(f), 2.0, threshold)[0])
        except ValueError:
            ks.append(np.nan)
    return np.array(ks)


def errors(run: dict, threshold: float) -> dict:
    """RMS(k/k0) over the measured pressures above 0, the k0 ratio, mean |d R/R0|."""
    k = stiffness(run, threshold)
    measured = np.array(run["k_over_k0"])
    n = len(k)
    ratio = k / k[0]
    rms = float(np.sqrt(np.mean((ratio[1:] - measured[1:n]) ** 2)))
    k0 = float(k[0] / run["k0"]) if run["k0"] else None
    dr = None
    if run["radius_ratio"] is not None:
        r = np.array(run["radius"])
        dr = float(np.mean(np.abs(r[1:] / r[0] - np.array(run["radius_ratio"])[1:n])))
    bias = float(np.mean(ratio[1:] - measured[1:n]))
    return {"rms": rms, "k0": k0, "dR": dr, "bias": bias}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh-size", type=float, default=2.0, help="mm (type II: x scale)")
    parser.add_argument("--closure", type=float, default=3.5, help="mm")
    parser.add_argument("--thresholds", default="0,0.01,0.02,0.05,0.1,0.15,0.2", help="N")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--data", default="../shared/reference/Inflatable-particles")
    parser.add_argument("--save")
    parser.add_argument("--load")
    args = parser.parse_args()
    thresholds = [float(t) for t in args.thresholds.split(",")]
    if args.load:
        runs = json.loads(Path(args.load).read_text())
    else:
        parts = training(Path(args.data))
        jobs = [(p, args.mesh_size, args.closure) for p in parts]
        # the type II particles first: they take longest
        jobs.sort(key=lambda j: j[0]["kind"] != "II")
        with ProcessPoolExecutor(args.workers) as pool:
            runs = list(pool.map(simulate_one, jobs))
        if args.save:
            Path(args.save).write_text(json.dumps(runs))
    for run in runs:
        if "seconds" in run:
            print(f"{run['name']:10s} simulated in {run['seconds']:.0f} s", flush=True)
    table = {run["name"]: {t: errors(run, t) for t in thresholds} for run in runs}

    def objective(names: list[str], t: float) -> float:
        values = [table[n][t]["rms"] for n in names]
        return float(np.mean(values)) if np.all(np.isfinite(values)) else np.inf

    names = [run["name"] for run in runs]
    print(f"\nRMS(k/k0) by threshold (N), {args.mesh_size:g} mm mesh, closure {args.closure:g} mm:")
    print(f"{'particle':10s} " + " ".join(f"{t:>7g}" for t in thresholds))
    for n in names:
        print(f"{n:10s} " + " ".join(f"{table[n][t]['rms']:7.3f}" for t in thresholds))
    print(f"{'mean':10s} " + " ".join(f"{objective(names, t):7.3f}" for t in thresholds))
    print("\nleave one particle out (the threshold chosen on the other nine):")
    print(f"{'left out':10s} {'chosen':>7s} {'RMS off':>8s} {'RMS on':>7s} {'bias off':>8s} "
          f"{'bias on':>7s} {'k0 off':>7s} {'k0 on':>6s} {'|dR/R0|':>8s}")  # fmt: skip
    off_all, on_all = [], []
    for n in names:
        others = [m for m in names if m != n]
        chosen = min(thresholds, key=lambda t: objective(others, t))
        off, on = table[n][0.0], table[n][chosen]
        off_all.append(off["rms"])
        on_all.append(on["rms"])
        k0 = (f"{off['k0']:7.3f} {on['k0']:6.3f}" if off["k0"] is not None
              else f"{'-':>7s} {'-':>6s}")  # fmt: skip
        dr = f"{off['dR']:8.4f}" if off["dR"] is not None else f"{'-':>8s}"
        print(f"{n:10s} {chosen:7g} {off['rms']:8.3f} {on['rms']:7.3f} {off['bias']:+8.3f} "
              f"{on['bias']:+7.3f} {k0} {dr}")  # fmt: skip
    print(f"{'mean':10s} {'':7s} {np.mean(off_all):8.3f} {np.mean(on_all):7.3f}")
    verdict = "keeps" if np.mean(on_all) < np.mean(off_all) else "drops"
    print(f"\nthe left-out error {np.mean(off_all):.3f} -> {np.mean(on_all):.3f}: the hypothesis "
          f"{verdict} (kept only if it lowers the leave-one-particle-out error)")


if __name__ == "__main__":
    main()
