"""Simulate k(p), R(p) and H(p) of a particle and write tables, a plot and ParaView files.

Lengths are in mm and pressures carry a unit: --pressures 0,0.5,1psi or 0:6.89:11kPa.
Material constants and moduli on the command line are in kPa.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

from ..geometry import GeometryError, TypeI, TypeII
from ..io import OutputError, check_output_folder
from ..laws import LAWS, get_law
from ..materials import PRESETS, Material
from ..meshing import MeshingError
from ..models.contact import CONTACTS, FlatContact, RoughContact
from ..models.continuum import ContinuumModel
from ..models.network import SpringModel
from ..protocol import PressureLimitError
from ..simulation import PAPER_PRESSURES, simulate
from ..solvers import METHODS, ConvergenceError, SolverOptions
from ..terms.springs import CONSTRUCTIONS
from ..units import kpa_to_mpa, kpa_to_psi, parse_pressures

HELP = "simulate one particle over a range of inflation pressures"
DEFAULT_PRESET = {"neo-hookean": "paper-neo-hookean", "yeoh": "ecoflex-0050-yeoh"}


def add_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("particle (lengths in mm)")
    g.add_argument("--particle", choices=["I", "II"], default="I",
                   help="I: hollow cylinder; II: disc with an annular cavity around a "
                   "central pillar (default I)")  # fmt: skip
    g.add_argument("--r-over-t", type=float, default=None,
                   help="outer fillet r/t (default 0 for I, 1.5 for II)")  # fmt: skip
    g.add_argument("--h-over-t", type=float, default=5.0, help="height H/t (default 5)")
    g.add_argument("--R-over-t", dest="R_over_t", type=float, default=None,
                   help="radius R/t (default 5 for I, 10 for II)")  # fmt: skip
    g.add_argument("--Ra-over-t", dest="Ra_over_t", type=float, default=None,
                   help="type II: pillar radius Ra/t (default 6)")  # fmt: skip
    g.add_argument("--pillar-fillet", type=float, default=None,
                   help="type II: corner radius where the pillar meets the walls, mm "
                   "(default r, capped to fit the cavity)")  # fmt: skip
    g.add_argument("--t", type=float, default=2.0, help="wall thickness t in mm (default 2)")
    g.add_argument(
        "--cavity-fillet",
        type=float,
        default=None,
        help="cavity corner radius in mm (default: set by --cavity-corner)",
    )
    g.add_argument(
        "--cavity-corner",
        choices=["same-radius", "offset"],
        default="same-radius",
        help="cavity corner when --cavity-fillet is not given: same-radius (min(r, R - t, "
        "H/2 - t_cap); default) or offset (uniform wall, max(r - t, 0))",
    )
    g.add_argument(
        "--cap-thickness",
        type=float,
        default=None,
        help="thickness of the flat top and bottom walls in mm (default t)",
    )
    g = p.add_argument_group("model")
    g.add_argument("--model", choices=["springs", *LAWS], default="springs",
                   help="springs: the paper's spring network (Eq. 4); neo-hookean, "
                   "mooney-rivlin, yeoh: the continuum model (10-node tetrahedra, flat "
                   "frictional plates)")  # fmt: skip
    g.add_argument("--a", type=float, default=0.0, help="springs: softening a in [0, 1]")
    g.add_argument(
        "--u-l",
        type=float,
        default=0.018,
        help="springs: energy u_l in N*mm (default 0.018, the paper's value)",
    )
    g.add_argument("--modulus", type=float, default=None, metavar="KPA",
                   help="springs: calibrate u_l so the network's small-strain Young's "
                   "modulus is this value in kPa (overrides --u-l)")  # fmt: skip
    g.add_argument(
        "--springs",
        choices=CONSTRUCTIONS,
        default="per-tet",
        help="springs: construction (default per-tet: 12 per tetrahedron)",
    )
    g.add_argument("--material", choices=sorted(PRESETS), default=None,
                   help="continuum: material preset (default paper-neo-hookean for "
                   "neo-hookean, ecoflex-0050-yeoh for yeoh)")  # fmt: skip
    g.add_argument(
        "--constants",
        default=None,
        metavar="KPA,...",
        help="continuum: law constants in kPa, C10 | C10,C01 | C10,C20,C30",
    )
    g.add_argument(
        "--kappa-ratio",
        type=float,
        default=1000.0,
        help="continuum: bulk / shear modulus (default 1000)",
    )
    g.add_argument("--contact", choices=sorted(CONTACTS), default=None,
                   help="plates: rough (the paper's sphere lattice; default for springs) or "
                   "flat (frictional planes; default for the continuum)")  # fmt: skip
    g.add_argument(
        "--friction",
        type=float,
        default=0.15,
        help="flat plates: friction mu (default 0.15; 0 frictionless, inf stick)",
    )
    g.add_argument(
        "--contact-stiffness",
        type=float,
        default=100.0,
        help="flat plates: penalty in units of E / mesh size (default 100)",
    )
    g.add_argument(
        "--symmetry",
        choices=["eighth", "full"],
        default="eighth",
        help="continuum: simulate an eighth (default) or the full particle",
    )
    g = p.add_argument_group("protocol and numerics")
    g.add_argument("--pressures", default=PAPER_PRESSURES,
                   help="comma list or start:stop:count with a unit, kPa or psi "
                   f"(default {PAPER_PRESSURES})")  # fmt: skip
    g.add_argument("--trials", type=int, default=1, help="mesh realisations N_r (default 1)")
    g.add_argument("--seed", type=int, default=0, help="first mesh seed (default 0)")
    g.add_argument("--mesh-size", type=float, default=1.0, help="edge length in mm (default 1)")
    g.add_argument("--step", type=float, default=0.35, help="plate closure step in mm")
    g.add_argument(
        "--max-strain", type=float, default=0.10, help="total closure / 2R (default 0.10)"
    )
    g.add_argument(
        "--fit-max-strain",
        type=float,
        default=None,
        help="fit window as closure / 2R (default: --max-strain)",
    )
    g.add_argument("--fit-through-origin", action="store_true", help="fit F = k d")
    g.add_argument(
        "--solver",
        choices=METHODS,
        default=None,
        help="minimiser (default: quasi-newton for springs, newton for continuum)",
    )
    g.add_argument("--force-tol", type=float, default=None,
                   help="force tolerance in units of the model's force scale "
                   "(springs: u_l/<l0>, default 1e-12; continuum: mu h^2, 1e-10)")  # fmt: skip
    g.add_argument(
        "--jobs", type=int, default=None, help="processes per mesh (default: cores, at most 4)"
    )
    g = p.add_argument_group("output")
    g.add_argument(
        "--out",
        required=True,
        help="output folder (replaced if it holds an earlier inflatables run)",
    )
    g.add_argument("--no-vtu", action="store_true", help="skip the ParaView files")
    g.add_argument("--quiet", action="store_true", help="no progress bar or table")


def particle_from_args(args: argparse.Namespace):
    """The particle the options describe (lengths in mm)."""
    common = dict(
        h_over_t=args.h_over_t, thickness=args.t, cavity_fillet_radius=args.cavity_fillet,
        cap_thickness=args.cap_thickness, cavity_corner=args.cavity_corner,
    )  # fmt: skip
    if args.particle == "I":
        if args.Ra_over_t is not None or args.pillar_fillet is not None:
            raise ValueError("--Ra-over-t and --pillar-fillet apply to --particle II only")
        return TypeI.from_ratios(
            r_over_t=0.0 if args.r_over_t is None else args.r_over_t,
            R_over_t=5.0 if args.R_over_t is None else args.R_over_t, **common,
        )  # fmt: skip
    return TypeII.from_ratios(
        r_over_t=1.5 if args.r_over_t is None else args.r_over_t,
        Ra_over_t=6.0 if args.Ra_over_t is None else args.Ra_over_t,
        R_over_t=10.0 if args.R_over_t is None else args.R_over_t,
        pillar_fillet_radius=args.pillar_fillet, **common,
    )  # fmt: skip


def contact_from_args(args: argparse.Namespace, default: str):
    """The plates the options describe (``default``: the model's own)."""
    name = args.contact or default
    if name == "flat":
        return FlatContact(friction=args.friction, contact_stiffness=args.contact_stiffness)
    return RoughContact()


def constants_from_args(text: str, law: str) -> tuple[float, ...]:
    """``--constants`` in the law's units, moduli given in kPa, returned in MPa."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"--constants {text!r}: expected numbers (moduli in kPa)") from None
    definition = get_law(law)
    names, units = definition.constant_names(len(values)), definition.constant_units(len(values))
    if len(names) != len(values) or (definition.repeat and len(values) % len(units)):
        shown = ", ".join(
            f"{n} ({'kPa' if u == 'MPa' else u})" for n, u in zip(names, units, strict=True)
        )
        what = "groups of" if definition.repeat else ""
        raise ValueError(
            f"--constants {text}: the {law} law takes {what} {len(names)} constant(s) {shown}"
        )
    return tuple(
        float(kpa_to_mpa(v)) if u == "MPa" else v for v, u in zip(values, units, strict=True)
    )


def model_from_args(args: argparse.Namespace):
    """The model the options describe (moduli and constants given in kPa)."""
    if args.model == "springs":
        return SpringModel(
            a=args.a, u_l=args.u_l, construction=args.springs,
            youngs_modulus=None if args.modulus is None else float(kpa_to_mpa(args.modulus)),
            contact=contact_from_args(args, "rough"),
        )  # fmt: skip
    if args.constants is not None:
        material = Material(
            args.model, constants_from_args(args.constants, args.model),
            kappa_ratio=args.kappa_ratio,
        )  # fmt: skip
    else:
        preset = args.material or DEFAULT_PRESET.get(args.model)
        if preset is None:
            raise ValueError(f"--model {args.model}: no preset; give --constants in kPa")
        material = replace(PRESETS[preset], kappa_ratio=args.kappa_ratio)
        if material.law != args.model:
            raise ValueError(f"--material {preset} is a {material.law} law, not {args.model}")
    return ContinuumModel(
        material=material, contact=contact_from_args(args, "flat"), symmetry=args.symmetry
    )


def _fail(message: str, code: int) -> int:
    print(f"inflatables simulate: error: {message}", file=sys.stderr)
    return code


def _describe(result, args) -> None:
    spec, model = result.particle, result.model
    curve = result.curves[0]
    counts = curve.mesh_counts
    pillar = f", Ra = {spec.pillar_radius:g} mm" if spec.kind == "II" else ""
    print(f"type {spec.kind} particle: H = {spec.height:g} mm, R = {spec.radius:g} mm, "
          f"t = {spec.thickness:g} mm, r = {spec.fillet_radius:g} mm{pillar}; "
          f"{model.label()}; {len(result.curves)} trial(s)")  # fmt: skip
    print(f"mesh (seed {args.seed}): {counts['nodes']} nodes, {counts['tetrahedra']} "
          f"tetrahedra, {counts['cavity_triangles']} cavity triangles")  # fmt: skip
    print(curve.model_line)
    t = result.table()
    print(f"{'p (kPa)':>9} {'p (psi)':>8} {'k (N/mm)':>10} {'k/k0':>7} {'R (mm)':>8} "
          f"{'H (mm)':>8} {'V (mm^3)':>9} {'top1%':>7}")  # fmt: skip
    for i in range(len(t["pressure_kPa"])):
        print(f"{t['pressure_kPa'][i]:9.3f} {kpa_to_psi(t['pressure_kPa'][i]):8.3f} "
              f"{t['k_N_per_mm'][i]:10.4f} {t['k_over_k0'][i]:7.4f} "
              f"{t['radius_mm'][i]:8.3f} {t['height_mm'][i]:8.3f} "
              f"{t['cavity_volume_mm3'][i]:9.1f} {t['top1_strain'][i]:7.4f}")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    from . import EXIT_BAD_INPUT, EXIT_FAILED

    try:
        spec = particle_from_args(args)
        model = model_from_args(args)
        parse_pressures(args.pressures)  # checked here; simulate() reads the text itself
        solver = SolverOptions(method=args.solver, force_tol=args.force_tol)
        protocol = {
            "step": args.step,
            "max_strain": args.max_strain,
            "fit_max_strain": args.fit_max_strain or args.max_strain,
            "fit_through_origin": args.fit_through_origin,
        }
        out = check_output_folder(args.out)
    except (GeometryError, ValueError, OutputError) as exc:
        return _fail(str(exc), EXIT_BAD_INPUT)
    try:
        result = simulate(
            spec, model, args.pressures, trials=args.trials, seed=args.seed,
            mesh_size=args.mesh_size, solver=solver, protocol=protocol, out=out,
            progress=not args.quiet, jobs=args.jobs, write_vtu=not args.no_vtu,
        )  # fmt: skip
    except (GeometryError, ValueError, OutputError) as exc:
        return _fail(str(exc), EXIT_BAD_INPUT)
    except (PressureLimitError, ConvergenceError, MeshingError) as exc:
        return _fail(f"{exc}; no results were written", EXIT_FAILED)
    if not args.quiet:
        _describe(result, args)
        sections = ", strain_section*.png" if result.strain_sections() else ""
        print(f"wrote {out}/ (results.csv, force_displacement.csv, inputs.json, "
              f"k_over_k0.png{sections}{', vtu/' if not args.no_vtu else ''}) in "
              f"{result.wall_time:.1f} s")  # fmt: skip
    return 0
