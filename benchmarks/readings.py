"""Which reading of the paper's continuum model reproduces the type I experiments?

The study of docs/readings.md. A *reading* fixes what the paper leaves open or states loosely: the
material law and constants, the cavity corner (uniform wall or a cavity fillet equal to
the outer one), the cap thickness, the friction coefficient. Each reading is run for the
four measured particles (r/t = 0, 0.5, 1, 2) and compared with ../shared/reference:
k0 against the measured k0, the RMS difference of k/k0 and the RMS relative error of k
over the measured pressures (the model interpolated linearly between its pressures).

A reading marked ``calibrate`` scales its material constants so that k0 at r/t = 0
matches the experiment (k0 is exactly proportional to the constants at p = 0: every
stiffness of the model, the contact penalty included, scales with E); the other three
r/t are then predictions. Results are cached per (reading, r/t, mesh, pressures) as JSON
in ``--out``, so the script resumes after an interruption.

    .venv/bin/python benchmarks/readings.py [--readings A,B] [--mesh-size 1.0]
        [--pressures 0:1:11psi] [--out benchmarks/out/readings] [--worker 0/2]
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from inflatables.experiment.curve import run_curve
from inflatables.experiment.protocol import PressureLimitError, Protocol
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.materials.files import PRESETS
from inflatables.materials.material import Material
from inflatables.measured.authors import agreement, load_type_i
from inflatables.models.contact import FlatContact
from inflatables.models.continuum import ContinuumModel
from inflatables.solvers import SolverOptions
from inflatables.units import kpa_to_psi, mpa_to_kpa, parse_pressures

DATA = Path(__file__).resolve().parents[2] / "shared" / "reference" / "Inflatable-particles"
NH30 = PRESETS["paper-neo-hookean"]
YEOH = PRESETS["ecoflex-0050-yeoh"]


@dataclass(frozen=True)
class Reading:
    description: str
    material: Material
    friction: float = 0.15
    geometry: dict = field(default_factory=dict)  # TypeI keywords besides the ratios
    calibrate: bool = False  # scale the constants to the measured k0 at r/t = 0


SAME, OFFSET = {"cavity_corner": "same-radius"}, {"cavity_corner": "offset"}
READINGS = {
    "literal": Reading("paper as written: NH C10 = 30 kPa, uniform wall", NH30, geometry=OFFSET),
    "nh30-same-radius": Reading("NH C10 = 30 kPa, cavity fillet = r", NH30, geometry=SAME),
    "yeoh": Reading(
        "Ecoflex 00-50 Yeoh (literature, E = 87 kPa), uniform wall", YEOH, geometry=OFFSET
    ),
    "yeoh-same-radius": Reading("Ecoflex 00-50 Yeoh, cavity fillet = r", YEOH, geometry=SAME),
    "yeoh-same-radius-stick": Reading(
        "Ecoflex 00-50 Yeoh, cavity fillet = r, sticking plates", YEOH, np.inf, SAME
    ),
    "nh-cal": Reading(
        "NH, C10 calibrated on k0 at r/t = 0, uniform wall", NH30, geometry=OFFSET, calibrate=True
    ),
    "nh-cal-same-radius": Reading(
        "NH, C10 calibrated on k0 at r/t = 0, cavity fillet = r",
        NH30,
        geometry=SAME,
        calibrate=True,
    ),  # fmt: skip
    "mr0.25-cal-same-radius": Reading(
        "Mooney-Rivlin C01 = (C10 + C01)/4, calibrated at r/t = 0, cavity fillet = r",
        Material("mooney-rivlin", (0.0225, 0.0075)),
        geometry=SAME,
        calibrate=True,
    ),  # fmt: skip
}
for _cap in (2.5, 3.0):  # thicker end caps (the paper gives one "wall thickness")
    READINGS[f"yeoh-cal-cap{_cap:g}-same-radius-stick"] = Reading(
        f"Ecoflex Yeoh calibrated at r/t = 0, caps {_cap:g} mm, cavity fillet = r, sticking",
        YEOH, np.inf, {**SAME, "cap_thickness": _cap}, calibrate=True,
    )  # fmt: skip


def run_case(material: Material, friction: float, spec: TypeI, h: float, pressures) -> dict:
    model = ContinuumModel(material=material, contact=FlatContact(friction=friction))
    mesh = mesh_particle(spec, h, 0, *model.mesh_options)
    start = time.perf_counter()
    try:
        curve = run_curve(spec, model, mesh, Protocol(tuple(pressures)), SolverOptions(), jobs=1)
    except PressureLimitError as exc:
        return {"failed": str(exc), "wall_s": time.perf_counter() - start}
    return {
        "pressure_kPa": list(mpa_to_kpa(curve.pressures)),
        "k": list(curve.stiffness),
        "radius_mm": [r.radius for r in curve.records],
        "top1": [r.top_strain for r in curve.records],
        "top1_by_volume": [r.top_strain_by_volume for r in curve.records],
        "wall_s": curve.wall_time,
        "dofs": curve.model_summary["dofs"],
    }


def cached(path: Path, compute, *args) -> dict:
    """``compute(*args)``, stored as JSON at ``path`` (written atomically) and reused."""
    if path.exists():
        return json.loads(path.read_text())
    out = compute(*args)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(out))
    tmp.replace(path)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--readings", default=",".join(READINGS))
    parser.add_argument("--mesh-size", type=float, default=1.0)
    parser.add_argument("--pressures", default="0:1:11psi")
    parser.add_argument("--out", default="benchmarks/out/readings")
    parser.add_argument("--worker", default="0/1", help="i/n: run every n-th case from i")
    parser.add_argument("--ratios", default="0,0.5,1,2", help="r/t values to run")
    args = parser.parse_args()
    measured = load_type_i(DATA)
    pressures = parse_pressures(args.pressures)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tag = f"h{args.mesh_size:g}_n{len(pressures)}_p{mpa_to_kpa(pressures[-1]):.4g}"
    wi, wn = (int(v) for v in args.worker.split("/"))
    names = args.readings.split(",")
    ratios = [float(v) for v in args.ratios.split(",")]
    cases = [(name, rt) for name in names for rt in ratios]
    rows = []
    for index, (name, rt) in enumerate(cases):
        reading = READINGS[name]
        material, friction = reading.material, reading.friction
        spec = TypeI.from_ratios(r_over_t=rt, thickness=2.0, **reading.geometry)
        if reading.calibrate:  # k0 at r/t = 0 of the uncalibrated material, p = 0 only
            spec0 = TypeI.from_ratios(r_over_t=0.0, thickness=2.0, **reading.geometry)
            base = cached(
                out / f"k0_{tag.split('_')[0]}_{name}.json",
                run_case, material, friction, spec0, args.mesh_size, [0.0],
            )  # fmt: skip
            factor = measured[0.0].k0 / base["k"][0]
            material = replace(material, constants=tuple(c * factor for c in material.constants))
        path = out / f"{name}_rt{rt:g}_{tag}.json"
        if index % wn != wi and not path.exists():
            continue
        t0 = time.perf_counter()
        res = cached(path, run_case, material, friction, spec, args.mesh_size, pressures)
        if index % wn == wi:
            print(f"{name} r/t={rt:g}: {time.perf_counter() - t0:.0f} s", flush=True)
        rows.append((name, rt, material, res))
    if wn > 1:
        return
    print(f"\nmesh {args.mesh_size:g} mm (eighth, P2/P0), pressures {args.pressures}; "
          "experiments from ../shared/reference")  # fmt: skip
    print(
        f"{'reading':24s} {'r/t':>4s} {'C10 kPa':>7s} {'k0 N/mm':>7s} {'k0/exp':>6s} "
        f"{'k1/k0':>6s} {'exp':>6s} {'k/k0@1':>6s} {'exp':>6s} {'rms k/k0':>8s} "
        f"{'rms rel k':>9s} {'top1%':>6s} {'by vol':>6s} {'wall s':>6s}"
    )
    for name, rt, material, res in rows:
        m = measured[rt]
        c10 = material.constants[0] * 1e3
        if "failed" in res:
            print(f"{name:24s} {rt:4g} {c10:7.2f}  FAILED: {res['failed'][:90]}")
            continue
        a = agreement(res["pressure_kPa"], res["k"], m)
        p, k = np.asarray(res["pressure_kPa"]), np.asarray(res["k"])
        at = float(np.interp(m.pressure_kpa[-1], p, k)) / k[0]
        first = float(np.interp(m.pressure_kpa[1], p, k)) / k[0]  # dk/dp sign at small p
        print(
            f"{name:24s} {rt:4g} {c10:7.2f} {k[0]:7.4f} {a['k0_ratio']:6.3f} {first:6.3f} "
            f"{m.k_over_k0[1]:6.3f} {at:6.3f} {m.k_over_k0[-1]:6.3f} {a['rms_k_over_k0']:8.4f} "
            f"{a['rms_rel_k']:9.4f} {res['top1'][-1]:6.3f} {res['top1_by_volume'][-1]:6.3f} "
            f"{res['wall_s']:6.0f}"
        )
    print(
        f"k1/k0: at the first measured pressure ({kpa_to_psi(m.pressure_kpa[1]):g} psi); "
        f"k/k0@1 and top-1% strain (lambda_1 - 1, nominal, per element / by volume): at "
        f"{kpa_to_psi(m.pressure_kpa[-1]):g} psi"
    )


if __name__ == "__main__":
    main()
