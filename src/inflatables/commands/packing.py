"""A packing of inflatable particles on LAMMPS: a layer of N parallel particles (type I
cylinders, or type II discs on edge, compressed across their axis as in the plate
tests) in a periodic box, each a disc whose radius R(p) and contact force f(delta; p)
come from our own model of the particle at its pressure (computed once per design and
cached). The compress protocol relaxes the packing (FIRE) and compresses it in steps,
measuring the 2d pressure, the bulk and the shear modulus at each (response.csv), the
final positions and contact forces (packing.csv, contacts.csv), a picture of the force
chains (packing.png) and an animation of the compression (compression.gif). The LAMMPS
input, data and table files are written too, so the same run goes larger on a cluster
(``mpirun -np N lmp -in in.packing``). Lengths mm, forces N, pressures kPa (psi where
given so); the 2d stress is N/mm, and over the particles' height H it is kPa.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from ..geometry.particles import GeometryError
from ..output.folder import OutputError, OutputWriteError, check_cache_folder, reserve
from . import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
from .options import add_particle_args, number, particle_from_args, positive

USAGE = "%(prog)s [particle options as simulate] [--pressures P | --pattern FILE] --out DIR"
HELP = "a packing of the particles on LAMMPS: compress it, read its moduli"

PROTOCOLS = ("compress", "inflate", "jam")


def add_args(p: argparse.ArgumentParser) -> None:
    add_particle_args(p)
    g = p.add_argument_group("model of each particle (its contact law)")
    g.add_argument("--model", default="springs",
                   choices=["springs", "neo-hookean", "mooney-rivlin", "yeoh", "ogden"],
                   help="the particle model the contact law comes from (default springs: "
                   "fast; a continuum law for the hyperelastic model)")  # fmt: skip
    g.add_argument("--material", default=None, metavar="PRESET|FILE",
                   help="a material preset or file for a continuum model")  # fmt: skip
    g.add_argument("--mesh-size", type=positive("mm"), default=2.0,
                   help="the particle model's mesh in mm (default 2)")  # fmt: skip
    g.add_argument("--cache", default=None, help="folder for the contact laws "
                   "(default OUT.cache)")  # fmt: skip
    g = p.add_argument_group("packing")
    g.add_argument("--n", type=number(low=2, integer=True), default=100,
                   help="particles (default 100)")  # fmt: skip
    g.add_argument("--dispersity", type=number(low=1.0, high=3.0), default=1.4,
                   help="a 50:50 mixture of the particle and one scaled by this factor "
                   "(default 1.4, which does not crystallise; 1: all equal)")  # fmt: skip
    g.add_argument("--pressures", default=None,
                   help="every particle's inflation pressure, with a unit (default 0kPa)")
    g.add_argument("--pattern", default=None, metavar="FILE",
                   help="a CSV with a pressure per particle: columns particle (0..N-1) and "
                   "pressure_kPa")  # fmt: skip
    g.add_argument("--friction", type=number(low=0.0, high=10.0), default=0.0,
                   help="Coulomb friction mu between particles (default 0: FIRE on the "
                   "tabulated laws; > 0: LAMMPS' granular Hooke contacts of each law's "
                   "linear fit, relaxed by damped dynamics)")  # fmt: skip
    g.add_argument("--protocol", choices=PROTOCOLS, default="compress",
                   help="compress: from START to END; inflate: compress to END, then take "
                   "the particles to --inflate-to or --inflate-pattern at that box; jam: "
                   "the box fixed at --phi, every particle raised to --inflate-to")
    g.add_argument("--phi", default=None, metavar="START:END",
                   help="area fraction: the compression's range (default 0.80:0.90; jam: "
                   "one value, the fixed box at the start pressures, default 0.80)")
    g.add_argument("--steps", type=number(low=1, high=1000, integer=True), default=None,
                   help="compression steps (default 10; inflate 5)")  # fmt: skip
    g.add_argument("--inflate-to", default=None, metavar="P",
                   help="inflate, jam: every particle's pressure after, with a unit")
    g.add_argument("--inflate-pattern", default=None, metavar="FILE",
                   help="inflate: a pressure per particle after (CSV as --pattern)")
    g.add_argument("--stages", type=number(low=1, high=100, integer=True), default=None,
                   help="inflate, jam: pressure steps (default 5; jam 10)")  # fmt: skip
    g.add_argument("--mpi", type=number(low=1, high=1024, integer=True), default=1,
                   help="LAMMPS ranks (mpiexec -n N; default 1: in this process)")
    g.add_argument("--seed", type=number(low=0, integer=True), default=0,
                   help="the random positions' seed")  # fmt: skip
    g.add_argument("--seeds", type=number(low=1, high=1000, integer=True), default=1,
                   help="an ensemble: this many packings, seeds SEED, SEED+1, ..., run on "
                   "Dask; ensemble.csv and ensemble.png give the means over seeds with "
                   "their standard errors (default 1)")  # fmt: skip
    g.add_argument("--workers", type=number(low=1, high=1024, integer=True), default=None,
                   help="Dask workers of a local cluster for --seeds (default: one per "
                   "core, at most one per seed)")  # fmt: skip
    g.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="the Dask scheduler of a cluster for --seeds (e.g. "
                   "tcp://10.0.0.5:8786; default a local cluster)")  # fmt: skip
    g.add_argument("--out", required=True, help="output folder")
    g.add_argument("--quiet", action="store_true", help="no table on stdout")


def _fail(message: str, code: int) -> int:
    print(f"inflatables packing: error: {message}", file=sys.stderr)
    return code


def _pattern(path: str, n: int, flag: str) -> np.ndarray:
    """A pressure per particle (MPa) from a CSV with columns particle and pressure_kPa."""
    import csv

    try:
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
        index = [int(r["particle"]) for r in rows]
        values = [float(r["pressure_kPa"]) for r in rows]
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise ValueError(f"{flag} {path}: a CSV with columns particle and pressure_kPa, a "
                         f"row per particle ({exc})") from None  # fmt: skip
    if sorted(index) != list(range(n)):
        raise ValueError(f"{flag} {path}: particles 0..{n - 1}, each once (allowed for "
                         f"--n {n})")  # fmt: skip
    if not all(np.isfinite(v) and v >= 0 for v in values):
        raise ValueError(f"{flag} {path}: pressures >= 0 kPa")
    out = np.zeros(n)
    out[index] = np.asarray(values) * 1e-3
    return out


def _uniform(text: str, n: int, flag: str) -> np.ndarray:
    from ..experiment.simulate import pressures_mpa

    try:
        values = pressures_mpa(text)
    except ValueError as exc:
        raise ValueError(f"{flag} {text}: {exc}") from None
    if len(values) != 1:
        raise ValueError(f"{flag} {text}: one pressure for every particle, with a unit "
                         "(a pressure per particle: a pattern file)")  # fmt: skip
    return np.full(n, float(values[0]))


def _pressures(args, n: int) -> np.ndarray:
    """Each particle's pressure (MPa) from --pressures or --pattern."""
    if args.pattern and args.pressures:
        raise ValueError("--pattern and --pressures: give one (allowed: either)")
    if args.pattern:
        return _pattern(args.pattern, n, "--pattern")
    return _uniform(args.pressures or "0kPa", n, "--pressures")


def _after(args, n: int) -> np.ndarray | None:
    """The pressures after (MPa) for inflate and jam; None for compress."""
    given = [f for f, v in (("--inflate-to", args.inflate_to),
                            ("--inflate-pattern", args.inflate_pattern)) if v]  # fmt: skip
    if args.protocol == "compress":
        if given or args.stages:
            raise ValueError(f"{(given or ['--stages'])[0]}: allowed with --protocol inflate "
                             "or jam")  # fmt: skip
        return None
    if len(given) != 1 or (args.protocol == "jam" and args.inflate_pattern):
        allowed = "--inflate-to" if args.protocol == "jam" else "--inflate-to or --inflate-pattern"
        raise ValueError(f"--protocol {args.protocol}: give the pressures after (allowed: "
                         f"{allowed}, one of them)")  # fmt: skip
    if args.inflate_pattern:
        return _pattern(args.inflate_pattern, n, "--inflate-pattern")
    return _uniform(args.inflate_to, n, "--inflate-to")


def _phi(text: str | None, protocol: str) -> tuple[float, float]:
    """(start, end) of --phi; jam: (phi, phi)."""
    if protocol == "jam":
        try:
            value = float(text) if text else 0.80
        except ValueError:
            raise ValueError(f"--phi {text}: one area fraction for jam (allowed 0.3 < phi < 1, "
                             "e.g. 0.80)") from None
        if not 0.3 < value < 1.0:
            raise ValueError(f"--phi {text}: allowed 0.3 < phi < 1")
        return value, value
    text = text or "0.80:0.90"
    try:
        start, end = (float(v) for v in text.split(":"))
    except ValueError:
        raise ValueError(f"--phi {text}: START:END, e.g. 0.80:0.90") from None
    if not 0.3 < start < end < 1.0:
        raise ValueError(f"--phi {text}: allowed 0.3 < START < END < 1")
    return start, end


def _model(args, spec):
    """The particle model from --model and --material (as simulate builds it)."""
    from .simulate import add_args as simulate_args

    parser = argparse.ArgumentParser()
    simulate_args(parser)
    argv = ["--model", args.model, "--out", "unused"]
    if args.material:
        argv += ["--material", args.material]
    sim = parser.parse_args(argv)
    from .options import model_from_args, resolve_model

    resolve_model(sim)
    return model_from_args(sim, spec)


def run(args: argparse.Namespace) -> int:
    from ..packing.engine import LammpsMissing, available

    try:
        spec = particle_from_args(args)
        model = _model(args, spec)
        pressures = _pressures(args, int(args.n))
        phi = _phi(args.phi, args.protocol)
        after = _after(args, int(args.n))
        if not available():
            raise LammpsMissing("LAMMPS is not installed: pip install lammps mpich")
        out = Path(args.out)
        cache = check_cache_folder(args.cache or out.with_name(out.name + ".cache"))
        reservation = reserve(args.out, "packing")  # last: it takes the folder's lock
    except (GeometryError, ValueError, OutputError) as exc:
        return _fail(f"{exc}; nothing was written", EXIT_BAD_INPUT)
    except LammpsMissing as exc:
        return _fail(f"{exc}; nothing was written", EXIT_FAILED)
    from ..packing.contact_law import law_for
    from ..packing.granular import Compress, Inflate, jam, random_packing
    from ..packing.tables import Kind

    stages = int(args.stages or (10 if args.protocol == "jam" else 5))
    wanted = set(pressures.tolist())
    if after is not None:  # the law tabulated at every stage's pressures (at most 11)
        fractions = np.linspace(0.0, 1.0, min(stages, 10) + 1)
        wanted |= set(np.unique(np.outer(1 - fractions, pressures)
                                + np.outer(fractions, after)).tolist())  # fmt: skip
    levels = sorted(wanted)
    try:
        law = law_for(spec, model, levels, args.mesh_size, cache)
    except Exception as exc:  # a run that did not converge is not a contact law
        return _fail(f"the particle model did not give a contact law: {exc}", EXIT_FAILED)
    if args.friction > 0:  # the granular pair style is Hooke's: the law's linear fit
        from ..packing.contact_law import linearised

        law = linearised(law)
    scales = np.where(np.arange(args.n) % 2 == 0, 1.0, float(args.dispersity))
    kinds: list[Kind] = []
    kind_of = np.zeros(args.n, dtype=int)
    for i, (p, s) in enumerate(zip(pressures, scales, strict=True)):
        key = next((k for k, kind in enumerate(kinds)
                    if kind.pressure == p and kind.scale == s), None)  # fmt: skip
        if key is None:
            kinds.append(Kind(law, float(p), float(s)))
            key = len(kinds) - 1
        kind_of[i] = key
    protocol: Compress | Inflate
    if args.protocol == "compress":
        protocol = Compress(phi[0], phi[1], int(args.steps or 10), friction=args.friction)
    elif after is None:
        raise AssertionError("inflate and jam have their pressures after")
    elif args.protocol == "inflate":
        protocol = Inflate(phi[1], after, stages, start=phi[0],
                           compress_steps=int(args.steps or 5), friction=args.friction)  # fmt: skip
    else:
        protocol = jam(phi[0], float(after[0]), int(args.n), stages, friction=args.friction)
    packing = random_packing(kinds, kind_of, phi[0], int(args.seed))
    summary: dict = {}
    with reservation:

        def write(tmp: Path) -> None:
            summary.update(_write(tmp, args, spec, law, packing, protocol, pressures, phi[0]))

        try:
            out = reservation.publish(write)
        except ValueError as exc:
            return _fail(f"{exc}; nothing was written", EXIT_BAD_INPUT)
        except (RuntimeError, OutputWriteError) as exc:
            return _fail(f"{exc}; nothing was written", EXIT_FAILED)
    if not args.quiet:
        print(summary["table"])
        more = ", ensemble.csv, ensemble.png, seeds/" if int(args.seeds) > 1 else ""
        print(f"wrote {out}/ (response.csv, packing.csv, contacts.csv, packing.png, "
              f"compression.gif, in.packing, packing.data, contacts.table, law.json{more})")
    return EXIT_OK


def _write(tmp: Path, args, spec, law, packing, protocol, pressures, start: float) -> dict:
    from ..output.files import write_table
    from ..output.folder import write_marker
    from ..packing.granular import read_response, read_state, run_inputs, write_inputs
    from ..version import __version__

    seeds = [int(args.seed) + k for k in range(int(args.seeds))]
    if len(seeds) == 1:
        write_inputs(tmp, packing, protocol)
        run_inputs(tmp, mpi=int(args.mpi))
    else:
        from ..packing.ensemble import run_ensemble, write_files

        ran = run_ensemble(packing.kinds, packing.kind_of, start, seeds, protocol,
                           int(args.mpi), args.scheduler, args.workers)  # fmt: skip
        write_files(tmp, ran[seeds[0]])  # the first seed is the packing shown
        for seed in seeds[1:]:
            write_files(tmp / "seeds" / f"seed_{seed}", ran[seed])
    response = read_response(tmp, protocol.shear)
    height = float(spec.height)
    write_table(tmp / "response.csv", {
        "step": np.arange(len(response.phi)), "inflation_t": response.inflation,
        "phi": response.phi,
        "pressure_N_per_mm": response.pressure, "stress_kPa": response.pressure / height * 1e3,
        "bulk_modulus_N_per_mm": response.bulk_modulus,
        "shear_modulus_N_per_mm": response.shear_modulus,
        "bulk_modulus_kPa": response.bulk_modulus / height * 1e3,
        "shear_modulus_kPa": response.shear_modulus / height * 1e3,
        "fire_iterations": response.iterations})  # fmt: skip
    states = [read_state(tmp, k, packing) for k in range(len(response.phi))]
    final = states[-1]
    i, j, force = packing.contact_forces(final)
    _, _, overlap = final.separations()
    radius = final.diameters / 2
    write_table(tmp / "packing.csv", {
        "particle": np.arange(packing.n), "x_mm": final.positions[:, 0],
        "y_mm": final.positions[:, 1], "radius_mm": radius,
        "pressure_kPa": pressures * 1e3, "scale": [packing.kinds[k].scale for k in packing.kind_of],
        "kind": packing.kind_of})  # fmt: skip
    write_table(tmp / "contacts.csv", {"i": i, "j": j, "overlap_mm": overlap,
                                       "force_N": force})  # fmt: skip
    law.save(tmp / "law.json")
    from ..packing.pictures import animate, draw_packing

    draw_packing(tmp / "packing.png", packing, final, (i, j, force),
                 f"phi = {final.packing_fraction:.3f}, p = {response.pressure[-1]:.3g} N/mm")
    animate(tmp / "compression.gif", packing, states)
    write_marker(tmp, {"tool": "inflatables", "version": __version__, "command": "packing",
                       "particle": spec.describe(), "n": int(args.n),
                       "dispersity": float(args.dispersity), "protocol": args.protocol,
                       "phi": args.phi, "steps": args.steps, "stages": args.stages,
                       "inflate_to": args.inflate_to, "mpi": int(args.mpi), "seed": int(args.seed),
                       "seeds": int(args.seeds), "friction": float(args.friction),
                       "pressures_kPa": sorted(set((pressures * 1e3).tolist()))})  # fmt: skip
    (tmp / "law_source.json").write_text(json.dumps(law.source, indent=1, default=str))
    if len(seeds) > 1:
        return {"table": _ensemble(tmp, seeds, protocol.shear, height)}
    lines = ["step  t     phi     p (N/mm)    stress (kPa)  B (kPa)    G (kPa)"]
    for k in range(len(response.phi)):
        lines.append(f"{k:4d}  {response.inflation[k]:4.2f}  {response.phi[k]:.4f}  "
                     f"{response.pressure[k]:10.4g}  "
                     f"{response.pressure[k] / height * 1e3:10.4g}  "
                     f"{response.bulk_modulus[k] / height * 1e3:9.4g}  "
                     f"{response.shear_modulus[k] / height * 1e3:9.4g}")  # fmt: skip
    return {"table": "\n".join(lines)}


def _shown(value: float) -> str:
    """A stress or modulus (kPa) as printed: round-off below 1e-9 kPa shown as 0."""
    return "0" if abs(value) < 1e-9 else f"{value:.4g}"


def _ensemble(tmp: Path, seeds: list[int], shear: float, height: float) -> str:
    """ensemble.csv and ensemble.png from every seed's response; the table printed."""
    from ..output.files import write_table
    from ..packing.ensemble import ensemble_stats
    from ..packing.granular import read_response
    from ..packing.pictures import draw_ensemble

    folders = [tmp] + [tmp / "seeds" / f"seed_{s}" for s in seeds[1:]]
    stats = ensemble_stats([read_response(f, shear) for f in folders])
    m, e = stats.mean, stats.error
    kpa = 1e3 / height
    write_table(tmp / "ensemble.csv", {
        "step": np.arange(len(stats.inflation)), "inflation_t": stats.inflation,
        "seeds": np.full(len(stats.inflation), stats.seeds),
        "phi_mean": m["phi"], "phi_error": e["phi"],
        "stress_kPa_mean": m["pressure_N_per_mm"] * kpa,
        "stress_kPa_error": e["pressure_N_per_mm"] * kpa,
        "bulk_modulus_kPa_mean": m["bulk_modulus_N_per_mm"] * kpa,
        "bulk_modulus_kPa_error": e["bulk_modulus_N_per_mm"] * kpa,
        "shear_modulus_kPa_mean": m["shear_modulus_N_per_mm"] * kpa,
        "shear_modulus_kPa_error": e["shear_modulus_N_per_mm"] * kpa})  # fmt: skip
    draw_ensemble(tmp / "ensemble.png", stats, height)
    lines = [f"{stats.seeds} seeds ({seeds[0]}..{seeds[-1]}), mean +- standard error",
             "step  t     phi              stress (kPa)         B (kPa)              "
             "G (kPa)"]  # fmt: skip
    for k in range(len(stats.inflation)):
        lines.append(
            f"{k:4d}  {stats.inflation[k]:4.2f}  {m['phi'][k]:.4f} +- {e['phi'][k]:.4f}  "
            + "  ".join(f"{_shown(m[q][k] * kpa):>8s} +- {_shown(e[q][k] * kpa):<8s}"
                        for q in ("pressure_N_per_mm", "bulk_modulus_N_per_mm",
                                  "shear_modulus_N_per_mm")))  # fmt: skip
    return "\n".join(lines)
