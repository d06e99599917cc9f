"""The option library the commands share: numbers with their unit and range
(:func:`number`, :func:`positive`), the particle's, the model's and the fabrication's
options and what they make (:func:`particle_from_args`, :func:`model_from_args`,
:func:`fabrication_from_args`), and the refusal of options that do not apply to the
chosen particle, model or contact (:func:`refuse_inapplicable`).

Lengths are in mm and pressures carry a unit; material constants and moduli on the
command line are in kPa.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace

from ..experiment.simulate import PAPER_PRESSURES
from ..geometry.particles import GeometryError, TypeI, TypeII
from ..materials.files import PRESETS, MaterialFileError, find_material
from ..materials.laws import LAWS, get_law
from ..materials.material import Material
from ..models.contact import CONTACTS, FlatContact, RoughContact
from ..models.continuum import ContinuumModel
from ..models.fabrication import Fabrication
from ..models.network import DEFAULT_MODULUS, SpringModel
from ..solvers import METHODS
from ..terms.springs import CONSTRUCTIONS
from ..units import kpa_to_mpa, mpa_to_kpa

DEFAULT_PRESET = {"neo-hookean": "paper-neo-hookean", "yeoh": "ecoflex-0050-yeoh"}


def number(unit: str = "", low: float = -math.inf, high: float = math.inf,
           low_open: bool = False, high_open: bool = False, integer: bool = False,
           infinite: bool = False, what: str = ""):  # fmt: skip
    """An argparse type: a number in [low, high] (open ends as asked), with its unit;
    ``what`` it is goes into the error message."""

    def parse(text: str):
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r}: not {'an integer' if integer else 'a number'}") from None  # fmt: skip
        ok = (math.isfinite(value) or (infinite and value == math.inf)) and (
            (value > low if low_open else value >= low)
            and (value < high if high_open else value <= high)
        )
        if not ok:
            units = f" {unit}" if unit else ""
            if high == math.inf:
                allowed = f"must be {'>' if low_open else '>='} {low:g}{units}"
            else:
                lo, hi = "(" if low_open else "[", ")" if high_open else "]"
                allowed = f"allowed range {lo}{low:g}, {high:g}{hi}{units}"
            raise argparse.ArgumentTypeError(
                f"{text}{units}: {what + ', ' if what else ''}{allowed}"
            )
        return value

    return parse


def positive(unit: str = "", what: str = ""):
    """An argparse type: a number > 0, with its unit."""
    return number(unit, low=0.0, low_open=True, what=what)


def force_newtons(text: str) -> float:
    """An argparse type: a force >= 0 in N, with its unit (``0.1N``, ``100mN``; a bare
    number is N)."""
    t = text.strip()
    scale, body = 1.0, t
    if t.lower().endswith("mn"):
        scale, body = 1e-3, t[:-2]
    elif t.lower().endswith("n"):
        body = t[:-1]
    try:
        value = float(body) * scale
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: not a force (e.g. 0.1N or 100mN)") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"{text}: allowed range [0, inf) N")
    return value


#: Options that apply to one particle, model or contact only: option -> (scope, words).
SCOPED = {
    "Ra_over_t": ("II", "--particle II"),
    "pillar_fillet": ("II", "--particle II"),
    "a": ("springs", "--model springs"),
    "u_l": ("springs", "--model springs"),
    "modulus": ("springs", "--model springs"),
    "springs": ("springs", "--model springs"),
    "material": ("continuum", f"the continuum models (--model {', '.join(LAWS)})"),
    "constants": ("continuum", f"the continuum models (--model {', '.join(LAWS)})"),
    "kappa_ratio": ("continuum", f"the continuum models (--model {', '.join(LAWS)})"),
    "symmetry": ("continuum", f"the continuum models (--model {', '.join(LAWS)})"),
    "uncertainty": ("continuum", f"the continuum models (--model {', '.join(LAWS)})"),
    **{
        name: ("continuum", f"the continuum models (--model {', '.join(LAWS)})")
        for name in (
            "seam_width_mm",
            "seam_modulus_ratio",
            "inlet_radius_mm",
            "inlet_depth_mm",
            "inlet_modulus_ratio",
        )
    },  # fmt: skip
    "friction": ("flat", "flat plates (--contact flat; the continuum's default)"),
    "contact_stiffness": ("flat", "flat plates (--contact flat; the continuum's default)"),
}


def add_particle_args(p: argparse.ArgumentParser) -> None:
    """The particle's options (shared with ``calibrate``)."""
    g = p.add_argument_group("particle (lengths in mm)")
    g.add_argument("--particle", choices=["I", "II"], default="I",
                   help="I: hollow cylinder; II: disc with an annular cavity around a "
                   "central pillar (default I)")  # fmt: skip
    g.add_argument("--r-over-t", type=number(low=0.0), default=None,
                   help="outer fillet r/t (default 0 for I, 1.5 for II)")  # fmt: skip
    g.add_argument("--h-over-t", type=positive(), default=5.0,
                   help="height H/t (default 5)")  # fmt: skip
    g.add_argument("--R-over-t", dest="R_over_t", type=positive(), default=None,
                   help="radius R/t (default 5 for I, 10 for II)")  # fmt: skip
    g.add_argument("--Ra-over-t", dest="Ra_over_t", type=positive(), default=None,
                   help="type II: pillar radius Ra/t (default 6)")  # fmt: skip
    g.add_argument("--pillar-fillet", type=number("mm", low=0.0), default=None,
                   help="type II: corner radius where the pillar meets the walls, mm "
                   "(default r, capped to fit the cavity)")  # fmt: skip
    g.add_argument("--t", type=positive("mm"), default=2.0,
                   help="wall thickness t in mm (default 2)")  # fmt: skip
    g.add_argument(
        "--cavity-fillet",
        type=number("mm", low=0.0),
        default=None,
        help="cavity corner radius in mm (default: set by --cavity-corner)",
    )
    g.add_argument(
        "--cavity-corner",
        choices=["same-radius", "offset"],
        default="same-radius",
        help="cavity corner when --cavity-fillet is not given: same-radius (min(r, "
        "R - t, H/2 - t_cap); default) or offset (uniform wall, max(r - t, 0))",
    )
    g.add_argument(
        "--cap-thickness",
        type=positive("mm"),
        default=None,
        help="thickness of the flat top and bottom walls in mm (default t)",
    )
    g.add_argument("--fillet-aspect", type=number(low=0.2, high=5.0), default=None,
                   help="the outer fillet's axial / radial extent: a quarter ellipse r x "
                   "a r instead of a circular arc (default 1)")  # fmt: skip


def add_fabrication_args(p: argparse.ArgumentParser) -> None:
    """The fabrication features of the continuum model (inflatables.models.fabrication)."""
    g = p.add_argument_group("fabrication (continuum model; all off by default)")
    g.add_argument("--seam-width-mm", type=number("mm", low=0.0), default=None, metavar="MM",
                   help="the glued joint of the two moulded halves: the band |z| < W/2 "
                   "(default 0, no seam)")  # fmt: skip
    g.add_argument("--seam-modulus-ratio", type=number(low=1e-3, high=1e3), default=None,
                   help="the seam's modulus / the silicone's (default 1)")  # fmt: skip
    g.add_argument("--inlet-radius-mm", type=number("mm", low=0.0), default=None,
                   metavar="MM", help="the inlet tube's adhesive patch on the top wall: "
                   "the disc rho < a (default 0, none; mirrored to the bottom wall by "
                   "the eighth model)")  # fmt: skip
    g.add_argument("--inlet-depth-mm", type=positive("mm"), default=None, metavar="MM",
                   help="the patch's depth below the top face (default the cap "
                   "thickness)")  # fmt: skip
    g.add_argument("--inlet-modulus-ratio", type=number(low=1e-3, high=1e3), default=None,
                   help="the patch's modulus / the silicone's (default 10, an assumption: "
                   "the paper gives no property of Silpoxy)")  # fmt: skip


#: Fabrication options -> the Fabrication fields they set.
FABRICATION = {"seam_width_mm": "seam_width", "seam_modulus_ratio": "seam_modulus_ratio",
               "inlet_radius_mm": "inlet_radius", "inlet_depth_mm": "inlet_depth",
               "inlet_modulus_ratio": "inlet_modulus_ratio"}  # fmt: skip


def fabrication_from_args(args: argparse.Namespace, particle) -> Fabrication:
    """The fabrication the options describe, checked against ``particle``; errors name
    the option."""
    given = {f: getattr(args, a) for a, f in FABRICATION.items() if getattr(args, a) is not None}
    try:
        fab = Fabrication(**given)
        fab.check(particle)
    except ValueError as exc:
        name = str(exc).split(" = ")[0]
        flag = next((a for a, f in FABRICATION.items() if f == name), None)
        if flag is None:
            raise
        raise ValueError(f"--{flag.replace('_', '-')}{str(exc)[len(name):].replace(' = ', ' ', 1)}"
                         ) from None  # fmt: skip
    return fab


def add_model_args(p: argparse.ArgumentParser) -> None:
    """The model's, the protocol's and the output's options."""
    g = p.add_argument_group("model")
    g.add_argument(
        "--model",
        choices=["springs", *LAWS],
        default=None,
        help="springs: the paper's spring network (Eq. 4; default, or the law of "
        f"--material); {', '.join(LAWS)}: the continuum model (10-node tetrahedra)",
    )
    g.add_argument(
        "--a",
        type=number(low=0.0, high=1.0, what="the softening parameter a"),
        default=None,
        help="springs: softening a in [0, 1] (default 0)",
    )
    g.add_argument(
        "--modulus",
        type=positive("kPa"),
        default=None,
        metavar="KPA",
        help="springs: the network's small-strain Young's modulus in kPa, u_l "
        f"calibrated to it on every mesh (default {mpa_to_kpa(DEFAULT_MODULUS):g}, "
        "the paper's Y)",
    )
    g.add_argument(
        "--u-l",
        type=positive("N mm"),
        default=None,
        help="springs: take u_l (N mm) literally instead, e.g. the paper's 0.018; "
        "the modulus then falls as mesh-size^-3",
    )
    g.add_argument(
        "--springs",
        choices=CONSTRUCTIONS,
        default=None,
        help="springs: construction (default per-tet: 12 per tetrahedron)",
    )
    g.add_argument("--material", default=None, metavar="PRESET|FILE",
                   help=f"continuum: a material preset ({', '.join(sorted(PRESETS))}) or a "
                   "material file (inflatables material fit writes one); --model defaults "
                   "to its law (default preset paper-neo-hookean for neo-hookean, "
                   "ecoflex-0050-yeoh for yeoh)")  # fmt: skip
    g.add_argument(
        "--constants",
        default=None,
        metavar="KPA,...",
        help="continuum: law constants, moduli in kPa, exponents plain: C10 | "
        "C10,C01 | C10,C20,C30 | mu_1,alpha_1,... (ogden)",
    )
    g.add_argument(
        "--kappa-ratio",
        type=positive(),
        default=None,
        help="continuum: bulk / shear modulus (default 1000)",
    )
    g.add_argument(
        "--symmetry",
        choices=["eighth", "full"],
        default=None,
        help="continuum: simulate an eighth (default) or the full particle",
    )
    g.add_argument("--contact", choices=sorted(CONTACTS), default=None,
                   help="plates: rough (the paper's sphere lattice; default for springs) or "
                   "flat (frictional planes; default for the continuum)")  # fmt: skip
    g.add_argument(
        "--friction",
        type=number(low=0.0, infinite=True),
        default=None,
        help="flat plates: friction mu (default 0.15; 0 frictionless, inf stick)",
    )
    g.add_argument(
        "--contact-stiffness",
        type=positive(),
        default=None,
        help="flat plates: penalty in units of E / mesh size (default 100)",
    )
    g = p.add_argument_group("protocol and numerics")
    g.add_argument("--pressures", default=PAPER_PRESSURES,
                   help="comma list or start:stop:count with a unit, kPa or psi; run in "
                   f"increasing order, 0 added if missing (default {PAPER_PRESSURES})")  # fmt: skip
    g.add_argument(
        "--trials",
        type=number(low=1, integer=True),
        default=1,
        help="mesh realisations N_r (default 1)",
    )
    g.add_argument(
        "--seed", type=number(low=0, integer=True), default=0, help="first mesh seed (default 0)"
    )
    g.add_argument(
        "--mesh-size",
        type=positive("mm"),
        default=1.0,
        help="edge length in mm (default 1)",
    )
    g.add_argument(
        "--step",
        type=positive("mm"),
        default=0.35,
        help="plate closure step in mm (default 0.35)",
    )
    closure = g.add_mutually_exclusive_group()
    closure.add_argument(
        "--closure-mm",
        type=positive("mm"),
        default=None,
        metavar="MM",
        help="total plate closure from the first contact in mm (default 2, the "
        "experiments' maximum plate displacement); also the fit window unless set below",
    )
    closure.add_argument(
        "--max-strain",
        type=number(low=0.0, high=0.5, low_open=True),
        default=None,
        help="total closure as a fraction of 2R instead (the paper's '10%%' is 0.10)",
    )
    fit = g.add_mutually_exclusive_group()
    fit.add_argument(
        "--fit-closure-mm",
        type=positive("mm"),
        default=None,
        metavar="MM",
        help="fit window in mm (default: the whole closure)",
    )
    fit.add_argument(
        "--fit-max-strain",
        type=number(low=0.0, high=0.5, low_open=True),
        default=None,
        help="fit window as closure / 2R (default: the whole closure)",
    )
    g.add_argument(
        "--contact-threshold",
        type=force_newtons,
        default=None,
        metavar="FORCE",
        help="start the fit window where the force reaches FORCE (N or mN, e.g. 0.1N), as "
        "a tester that detects contact by a threshold (default: at the true first contact; "
        "needs --fit-closure-mm and a longer --closure-mm)",
    )
    g.add_argument(
        "--moving",
        choices=["both", "one"],
        default="both",
        help="plates that move: both by half the closure (default), or one by all of it as "
        "in the materials tester (the same forces; needs --symmetry full)",
    )
    g.add_argument("--fit-through-origin", action="store_true", help="fit F = k d")
    g.add_argument(
        "--solver",
        choices=METHODS,
        default=None,
        help="minimiser (default: quasi-newton for springs, newton for continuum)",
    )
    g.add_argument(
        "--force-tol",
        type=number(low=0.0, high=1.0, low_open=True, high_open=True),
        default=None,
        help="force tolerance in units of the model's force scale "
        "(springs: u_l/<l0>, default 1e-12; continuum: mu h^2, 1e-10)",
    )
    g.add_argument(
        "--jobs",
        type=number(low=1, integer=True),
        default=None,
        help="processes per mesh (default: cores, at most 4)",
    )
    g.add_argument(
        "--force",
        action="store_true",
        help="run even if the estimate says it is too big for this machine",
    )
    g = p.add_argument_group("output")
    g.add_argument("--out", required=True, help="output folder (a re-run replaces the files "
                   "of the previous run and keeps the others)")  # fmt: skip
    g.add_argument("--no-vtu", action="store_true", help="skip the ParaView files")
    g.add_argument("--uncertainty", action="store_true", default=None,
                   help="continuum: also run the material's uncertainty into k(p) and R(p) "
                   "(first order through a fitted material's covariance, or the range of a "
                   "preset's band): uncertainty.csv and k_band.png")  # fmt: skip
    g.add_argument("--quiet", action="store_true", help="no progress bar, estimate or table")


def refuse_inapplicable(args: argparse.Namespace, scopes: set[str]) -> None:
    """ValueError naming every option given that does not apply to ``scopes``."""
    for name, (scope, words) in SCOPED.items():
        if getattr(args, name) is not None and scope not in scopes:
            flag = "--" + name.replace("_", "-")
            raise ValueError(f"{flag} applies to {words} only")
    if args.u_l is not None and args.modulus is not None:
        raise ValueError("--u-l and --modulus: give one (u_l literally, or the modulus it is "
                         "calibrated to), not both")  # fmt: skip


#: What the particle's error messages call a quantity -> the option that sets it.
FLAGS = {
    "r/t": "r_over_t", "H/t": "h_over_t", "R/t": "R_over_t", "Ra/t": "Ra_over_t",
    "fillet_radius r": "r_over_t", "height H": "h_over_t", "radius R": "R_over_t",
    "pillar_radius Ra": "Ra_over_t", "thickness t": "t", "cap_thickness": "cap_thickness",
    "cap thickness": "cap_thickness", "cavity_fillet_radius + pillar_fillet_radius":
    "cavity_fillet", "cavity_fillet_radius": "cavity_fillet",
    "pillar_fillet_radius": "pillar_fillet", "cavity_corner": "cavity_corner",
    "fillet_aspect": "fillet_aspect",
}  # fmt: skip


def particle_from_args(args: argparse.Namespace):
    """The particle the options describe (lengths in mm); errors name the option."""
    common = dict(
        h_over_t=args.h_over_t, thickness=args.t, cavity_fillet_radius=args.cavity_fillet,
        cap_thickness=args.cap_thickness, cavity_corner=args.cavity_corner,
        fillet_aspect=1.0 if args.fillet_aspect is None else args.fillet_aspect,
    )  # fmt: skip
    try:
        if args.particle == "I":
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
    except GeometryError as exc:
        quantity = str(exc).split(" = ")[0]
        name = FLAGS.get(quantity)
        if name is None:
            raise
        value = getattr(args, name)
        typed = "" if value is None else f" {value:g}" if isinstance(value, float) else f" {value}"
        raise GeometryError(f"--{name.replace('_', '-')}{typed}: {exc}") from None


def contact_from_args(args: argparse.Namespace, default: str):
    """The plates the options describe (``default``: the model's own)."""
    if (args.contact or default) == "flat":
        return FlatContact(
            friction=0.15 if args.friction is None else args.friction,
            contact_stiffness=100.0 if args.contact_stiffness is None else args.contact_stiffness,
        )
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
        shown = ", ".join(f"{n} ({'kPa' if u == 'MPa' else u})" for n, u in zip(
            names, units, strict=True))  # fmt: skip
        what = "groups of" if definition.repeat else ""
        raise ValueError(
            f"--constants {text}: the {law} law takes {what} {len(names)} constant(s) {shown}"
        )
    pairs = zip(values, units, strict=True)
    return tuple(float(kpa_to_mpa(v)) if u == "MPa" else v for v, u in pairs)


def model_from_args(args: argparse.Namespace, particle=None):
    """The model the options describe (moduli and constants given in kPa), with the
    fabrication checked against ``particle`` where given."""
    if args.model == "springs":
        return SpringModel(
            a=0.0 if args.a is None else args.a, u_l=args.u_l,
            construction=args.springs or "per-tet",
            youngs_modulus=None if args.modulus is None else float(kpa_to_mpa(args.modulus)),
            contact=contact_from_args(args, "rough"),
        )  # fmt: skip
    kappa = 1000.0 if args.kappa_ratio is None else args.kappa_ratio
    material_constants: tuple[float, ...] = ()
    if args.constants is not None and args.material is not None:
        raise ValueError("--material and --constants: give one (a preset or file, or the "
                         "constants in kPa)")  # fmt: skip
    try:
        if args.constants is not None:
            material_constants = constants_from_args(args.constants, args.model)
            material = Material(args.model, material_constants, kappa_ratio=kappa)
        else:
            preset = args.material or DEFAULT_PRESET.get(args.model)
            if preset is None:
                raise ValueError(f"--model {args.model}: no preset; give --constants in kPa "
                                 "or --material FILE")  # fmt: skip
            try:
                found = find_material(preset).material
            except MaterialFileError as exc:
                raise ValueError(f"--material {preset}: {exc}") from None
            kappa = found.kappa_ratio if args.kappa_ratio is None else kappa
            material = replace(found, kappa_ratio=kappa)
            if material.law != args.model:
                raise ValueError(f"--material {preset} is a {material.law} law, not {args.model}")
    except ValueError as exc:
        text = str(exc)
        if text.startswith("--"):
            raise
        # the law's own check is in MPa: say it in the units the constants were typed in
        if "shear modulus" in text:
            mu = float(mpa_to_kpa(get_law(args.model).shear_modulus(material_constants)))
            text = f"the small-strain shear modulus is {mu:g} kPa; it must be > 0"
        else:
            text = text.split(": ", 1)[-1]
        raise ValueError(f"--constants {args.constants}: {text}") from None
    fabrication = (fabrication_from_args(args, particle) if particle is not None
                   else Fabrication())  # fmt: skip
    return ContinuumModel(material=material, contact=contact_from_args(args, "flat"),
                          symmetry=args.symmetry or "eighth",
                          fabrication=fabrication)  # fmt: skip


#: Parameters whose names the library's messages start with -> the options that set them.
TYPED = {"mesh_size": "--mesh-size", "fit_max_strain": "--fit-max-strain",
         "closure": "--closure-mm", "fit_closure": "--fit-closure-mm", "moving": "--moving",
         "contact_threshold": "--contact-threshold",
         "max_strain": "--max-strain", "step": "--step", "trials": "--trials",
         "seed": "--seed", "force_tol": "--force-tol", "solver": "--solver"}  # fmt: skip


def material_uncertainty(args: argparse.Namespace):
    """The uncertainty of the material ``--material`` (or the law's preset) names."""
    if args.constants is not None:
        raise ValueError("--uncertainty: constants typed with --constants carry no "
                         "uncertainty; give a material file (material fit, calibrate)")  # fmt: skip
    preset = args.material or DEFAULT_PRESET.get(args.model)
    if preset is None:
        raise ValueError(f"--uncertainty: --model {args.model} has no preset; give --material")
    return find_material(preset).uncertainty


def resolve_model(args: argparse.Namespace) -> None:
    """``--model`` left out: the law of ``--material`` if given, else springs."""
    if args.model is not None:
        return
    if args.material is not None:
        try:
            args.model = find_material(args.material).material.law
        except MaterialFileError as exc:
            raise ValueError(f"--material {args.material}: {exc}") from None
    else:
        args.model = "springs"
