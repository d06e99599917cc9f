"""Issue 33's first two hypotheses, fitted and judged leave-one-particle-out: the testing
machine finds "initial contact" by a force threshold F and its 2 mm window starts there
(an inflated particle's curved surface makes first contact soft; a threshold skips more
of it at higher p), and the silicone is softer than the literature Yeoh fit by a factor s
(every constant, and with them K and the contact penalty, times s).

Runs the ten training particles (type I r/t = 0, 0.5, 1, 2; type II A, C, E, G, L, N;
default Yeoh reading, friction 0.15) once each on a pressure grid (0 to ``--max-psi`` in
``--psi-step``, up to the pressure each holds) with the closure extended to
``--closure`` mm. Both hypotheses are then read from the same curves exactly: scaling
every modulus by s scales every force by s at the pressure p / s (the same displacements;
the penalty is a multiple of E), so

    k(p; s C, F) = s k(p / s; C, F / s),   R(p; s C) = R(p / s; C),

with k read from the threshold (:func:`inflatables.experiment.analysis.
fit_stiffness_after_threshold`; F = 0 is the window from the true first contact, read the
same way) and interpolated in p (monotone cubic over the grid). For each particle left
out, (s, F) minimise the mean error over the other nine, RMS(k/k0) + |k0 ratio - 1|
(type I) + 4 mean |d R/R0| (type II; ``--weights``), each hypothesis alone and both
together; the table gives the left-out particle's errors with them and whether each
lowers the left-out error.

    .venv/bin/python benchmarks/contact_threshold.py [--mesh-size 2] [--closure 5]
        [--max-psi 2] [--psi-step 0.1] [--workers 2] [--save F] [--load F]
        [--data ../shared/reference/Inflatable-particles]

``--save`` keeps the force curves (JSON) so ``--load`` re-reads them without simulating.
Only the six type II particles in the data folder are read (the held-back six are not
there and not looked for).
"""

from __future__ import annotations

import argparse
import dataclasses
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
from inflatables.solvers import ConvergenceError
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


def simulate_one(job: tuple[dict, float, float, np.ndarray, float]) -> dict:
    """One particle's force curves on the pressure grid (psi; closure extended), its walls
    and caps ``wall`` times as thick as drawn (the outer size, fillet and pillar kept)."""
    part, mesh_size, closure, grid, wall = job
    model = ContinuumModel()
    if part["kind"] == "I":
        spec, h = TypeI.from_ratios(r_over_t=part["r_over_t"]), mesh_size
    else:
        spec = type_ii_particle(part["label"])
        h = mesh_size * TYPE_II_LABELS[part["label"]][4]
    if wall != 1.0:
        spec = dataclasses.replace(spec, thickness=wall * spec.thickness)
    mesh = mesh_particle(spec, h, 0, *model.mesh_options)
    pressures = tuple(float(kpa_to_mpa(p)) for p in psi_to_kpa(grid))
    start = time.perf_counter()
    shorter = [c for c in (4.0, 3.0, 2.5, 2.2) if c < closure]
    while True:  # a particle that buckles at a long closure is closed less far
        try:
            curve = run_curve(spec, model, mesh,
                              Protocol(pressures, closure=closure, fit_closure=2.0), jobs=1,
                              up_to_limit=True)  # fmt: skip
            break
        except ConvergenceError as exc:
            if not shorter:
                return {**part, "wall": wall, "failed": str(exc)}
            print(f"{part['name']}: {exc}; closing to {shorter[0]:g} mm instead", flush=True)
            closure = shorter.pop(0)
    return {**part, "wall": wall, "closure": closure, "seconds": time.perf_counter() - start,
            "pressures_kpa": [float(mpa_to_kpa(r.pressure)) for r in curve.records],
            "closures": [list(map(float, r.closures)) for r in curve.records],
            "forces": [list(map(float, r.forces)) for r in curve.records],
            "radius": [float(r.radius) for r in curve.records]}  # fmt: skip


def stiffness(run: dict, threshold: float) -> np.ndarray:
    """k (N/mm) on the run's pressure grid read from the threshold (NaN where the
    closure cannot hold the window after it)."""
    ks = []
    for d, f in zip(run["closures"], run["forces"], strict=True):
        try:
            ks.append(fit_stiffness_after_threshold(np.array(d), np.array(f), 2.0, threshold)[0])
        except ValueError:
            ks.append(np.nan)
    return np.array(ks)


def _at(grid: np.ndarray, values: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Monotone cubic interpolation in p; NaN outside the grid or past a NaN."""
    from scipy.interpolate import PchipInterpolator

    good = np.isfinite(values)
    last = int(np.argmin(good)) if not good.all() else len(values)
    if last < 2:
        return np.full(np.shape(p), np.nan)
    g, v = grid[:last], values[:last]
    out = PchipInterpolator(g, v, extrapolate=False)(p)
    return np.where((p >= g[0]) & (p <= g[-1] * (1 + 1e-12)), out, np.nan)


def predicted(run: dict, scale: float, threshold: float) -> dict:
    """k0 (N/mm), k/k0 and R/R0 at the measured pressures for the material scaled by
    ``scale`` and the threshold ``threshold`` (N)."""
    grid = np.array(run["pressures_kpa"])
    p = np.array(run["kpa"]) / scale
    k = scale * _at(grid, stiffness(run, threshold / scale), p)
    r = _at(grid, np.array(run["radius"]), p)
    return {"k0": k[0], "k_over_k0": k / k[0], "radius_ratio": r / r[0]}


def errors(run: dict, scale: float, threshold: float) -> dict:
    """RMS(k/k0) over the measured pressures above 0, the k0 ratio (type I), the mean
    |d R/R0| (type II) and the mean k/k0 error (its sign: the bias)."""
    m = predicted(run, scale, threshold)
    measured = np.array(run["k_over_k0"])
    diff = m["k_over_k0"][1:] - measured[1:]
    out = {"rms": float(np.sqrt(np.mean(diff**2))), "bias": float(np.mean(diff)),
           "k0": float(m["k0"] / run["k0"]) if run["k0"] else None, "dR": None,
           # whether k/k0 - 1 at the highest measured pressure has the measured sign
           "sign": bool(np.sign(m["k_over_k0"][-1] - 1) == np.sign(measured[-1] - 1))}  # fmt: skip
    if run["radius_ratio"] is not None:
        measured_r = np.array(run["radius_ratio"])[1:]
        out["dR"] = float(np.mean(np.abs(m["radius_ratio"][1:] - measured_r)))
    return out


def score(e: dict, weights: tuple[float, float]) -> float:
    """The fitted objective of one particle (NaN-safe: inf where it cannot be read)."""
    value = e["rms"]
    if e["k0"] is not None:
        value += weights[0] * abs(e["k0"] - 1.0)
    if e["dR"] is not None:
        value += weights[1] * e["dR"]
    return value if np.isfinite(value) else np.inf


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh-size", type=float, default=2.0, help="mm (type II: x scale)")
    parser.add_argument("--closure", type=float, default=5.0, help="mm")
    parser.add_argument("--max-psi", type=float, default=2.0)
    parser.add_argument("--psi-step", type=float, default=0.1)
    parser.add_argument("--thresholds", default="0,0.01,0.02,0.03,0.05,0.07,0.1,0.15,0.2",
                        help="N")  # fmt: skip
    parser.add_argument("--scales", default="0.5,0.6,0.7,0.8,0.9,1.0,1.1,1.2")
    parser.add_argument("--weights", default="1,4", help="of |k0 ratio - 1| and mean |dR/R0|")
    parser.add_argument("--wall-factor", type=float, default=1.0,
                        help="walls and caps this many times as thick as drawn")  # fmt: skip
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--data", default="../shared/reference/Inflatable-particles")
    parser.add_argument("--save")
    parser.add_argument("--load")
    args = parser.parse_args()
    thresholds = [float(t) for t in args.thresholds.split(",")]
    scales = [float(t) for t in args.scales.split(",")]
    weights = tuple(float(w) for w in args.weights.split(","))
    assert len(weights) == 2
    if args.load:
        runs = [run for f in args.load.split(",") for run in json.loads(Path(f).read_text())]
    else:
        grid = np.arange(0.0, args.max_psi + 1e-9, args.psi_step)
        parts = training(Path(args.data))
        jobs = [(p, args.mesh_size, args.closure, grid, args.wall_factor) for p in parts]
        jobs.sort(key=lambda j: j[0]["kind"] != "II")  # the type II particles take longest
        with ProcessPoolExecutor(args.workers) as pool:
            runs = list(pool.map(simulate_one, jobs))
        if args.save:
            Path(args.save).write_text(json.dumps(runs))
    failed = [run for run in runs if "failed" in run]
    for run in failed:
        print(f"{run['name']} (wall x{run['wall']:g}) left out: {run['failed']}")
    if failed:
        names_failed = {run["name"] for run in failed}
        runs = [run for run in runs if run["name"] not in names_failed]
    for run in runs:
        run.setdefault("wall", 1.0)
        held = max(run["pressures_kpa"]) / float(psi_to_kpa(1.0))
        print(f"{run['name']:10s} wall x{run['wall']:g} simulated in {run.get('seconds', 0):.0f} "
              f"s, held up to {held:.2f} psi", flush=True)  # fmt: skip
    walls = sorted({run["wall"] for run in runs})
    names = list(dict.fromkeys(run["name"] for run in runs))
    if any(len([r for r in runs if r["wall"] == w]) != len(names) for w in walls):
        raise SystemExit("every wall factor needs a run of every particle")
    table = {(run["name"], run["wall"], s, t): errors(run, s, t)
             for run in runs for s in scales for t in thresholds}  # fmt: skip

    def entry(n: str, w1: float, w2: float, s: float, t1: float, t2: float) -> dict:
        """The errors of particle n with the walls and the threshold of its type (w1, t1
        for type I, w2, t2 for type II) and the material scale s."""
        one = n.startswith("I ")
        return table[n, w1 if one else w2, s, t1 if one else t2]

    def objective(names: list[str], *parameters: float) -> float:
        return float(np.mean([score(entry(n, *parameters), weights) for n in names]))

    families = {
        "neither": [(1.0, 1.0, 1.0, 0.0, 0.0)],
        "threshold": [(1.0, 1.0, 1.0, t, t) for t in thresholds],
        "threshold by type": [(1.0, 1.0, 1.0, a, b) for a in thresholds for b in thresholds],
        "softer": [(1.0, 1.0, s, 0.0, 0.0) for s in scales],
        "softer and threshold": [(1.0, 1.0, s, t, t) for s in scales for t in thresholds],
    }
    if len(walls) > 1:
        families["thinner walls"] = [(w, w, 1.0, 0.0, 0.0) for w in walls]
        families["thinner walls by type"] = [(a, b, 1.0, 0.0, 0.0) for a in walls for b in walls]
        families["thinner walls and threshold by type"] = [
            (w, w, 1.0, a, b) for w in walls for a in thresholds for b in thresholds]  # fmt: skip
        families["thinner walls and threshold, both by type"] = [
            (wa, wb, 1.0, a, b) for wa in walls for wb in walls for a in thresholds
            for b in thresholds]  # fmt: skip
    print(f"\nall ten, {args.mesh_size:g} mm mesh, closure {args.closure:g} mm: mean score "
          f"(RMS k/k0 + {weights[0]:g} |k0 - 1| + {weights[1]:g} |dR/R0|) by scale s (rows) "
          "and threshold F (N, columns)")  # fmt: skip
    print(f"{'s':>5s} " + " ".join(f"{t:>7g}" for t in thresholds))
    for s in scales:
        print(f"{s:5g} " + " ".join(f"{objective(names, 1.0, 1.0, s, t, t):7.3f}"
                                    for t in thresholds))  # fmt: skip
    for family, grid_ in families.items():
        print(f"\nleave one particle out, {family}:")
        print(f"{'left out':10s} {'wall':>5s} {'s':>5s} {'F (N)':>6s} {'RMS k/k0':>8s} "
              f"{'bias':>7s} {'k0':>6s} {'|dR/R0|':>8s} {'score':>6s}")  # fmt: skip
        scores, typ1, typ2 = [], [], []
        for n in names:
            others = [m for m in names if m != n]
            w1, w2, s, t1, t2 = min(grid_, key=lambda st, others=others: objective(others, *st))
            e = entry(n, w1, w2, s, t1, t2)
            (typ1 if n.startswith("I ") else typ2).append(e)
            scores.append(score(e, weights))
            k0 = f"{e['k0']:6.3f}" if e["k0"] is not None else f"{'-':>6s}"
            dr = f"{e['dR']:8.4f}" if e["dR"] is not None else f"{'-':>8s}"
            t, w = (t1, w1) if n.startswith("I ") else (t2, w2)
            print(f"{n:10s} {w:5g} {s:5g} {t:6g} {e['rms']:8.3f} {e['bias']:+7.3f} {k0} {dr} "
                  f"{scores[-1]:6.3f}")  # fmt: skip
        rms = np.mean([e["rms"] for e in typ1 + typ2])
        print(f"{'mean':10s} {'':5s} {'':5s} {'':6s} {rms:8.3f} "
              f"{'':7s} {'':6s} {'':8s} {np.mean(scores):6.3f}   type I RMS "
              f"{np.mean([e['rms'] for e in typ1]):.3f}, k0 within "
              f"{max(abs(e['k0'] - 1) for e in typ1):.0%}; type II RMS "
              f"{np.mean([e['rms'] for e in typ2]):.3f}, |dR/R0| "
              f"{np.mean([e['dR'] for e in typ2]):.4f}; sign of k/k0 - 1 at the last "
              f"pressure right on {sum(e['sign'] for e in typ1 + typ2)} of "
              f"{len(names)}")  # fmt: skip


if __name__ == "__main__":
    main()
