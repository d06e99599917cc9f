"""Inverse finite-element fit: material constants (and geometry) from measured k(p).

A :class:`MeasuredParticle` is one measured particle: its geometry, the pressures (kPa) and the
measured k (N/mm) with their standard deviations. :func:`calibrate` fits the named
parameters so that the continuum model's k(p), run by the paper's protocol at the
measured pressures, meets the measured k of every target in the least-squares sense:

    min sum_i ((k_model(p_i) - k_i) / sigma_i)^2,

on k itself (not only k/k0), with sigma_i the measured standard deviation (or
``relative_sigma`` x k_i where none is given). The parameters may be the law's constants
(``C10``, ``C20``, ``mu_1``, ...), the particle's geometry fields (``cap_thickness``,
``thickness``, ``cavity_fillet_radius``, ``fillet_aspect``...; lengths in mm) and the
fabrication features of :mod:`inflatables.models.fabrication` (``seam_modulus_ratio``,
``seam_width``, ``inlet_modulus_ratio``...; their starting values from ``Setup.
fabrication``); each target's mesh is made once per geometry (same seed), so a fit of
material and fabrication parameters moves no node.

The solver is scipy's trust-region least squares with a forward-difference Jacobian whose
columns are separate forward runs, run in parallel (``jobs`` processes, forked): an
iteration costs one run per target for the residual and one per target and parameter for
the Jacobian. Steps are relative: 1e-3 for material constants and modulus ratios (k is
converged to far better than that), 2e-2 for geometry (the mesh is remade, which adds
noise of order 1e-3 to k) and for the fabrication's lengths (sampled per element).
Standard errors and correlations come from that Jacobian at the optimum:
cov = s^2 (J^T J)^-1 with s^2 = sum r^2 / (n - p) (s near 1 means the residual is the
measurement scatter; above it, model error). A forward run that cannot produce k (a
pressure the particle cannot hold at the trial constants) counts as k = 0 there: the
trust region rejects that step and shrinks (a fit that ends there is an error); any
other failure stops the fit with its reason.
"""

from __future__ import annotations

import math
import multiprocessing
import time
from collections.abc import Callable
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, fields, replace

import numpy as np
from scipy.optimize import least_squares

from .. import interrupts
from ..experiment.curve import run_curve
from ..experiment.protocol import Protocol, WarmStart
from ..experiment.schedule import worker_init
from ..geometry.particles import TypeI, TypeII
from ..materials.laws import get_law
from ..materials.material import Material
from ..models.contact import FlatContact
from ..models.continuum import ContinuumModel
from ..models.fabrication import Fabrication
from ..moved import renamed
from ..solvers import SolverOptions
from ..tasks import freeze, run_frozen
from ..units import kpa_to_mpa


class CalibrationError(RuntimeError):
    """A calibration that cannot go on (a forward run without a result), or one that ends
    too far from the measurements to be a result."""


#: The RMS relative error of the fitted k against the measured k beyond which a fit is not
#: a result (:func:`calibrate`). The worst honest fit we know is far inside: the Yeoh fit
#: to the type I r/t = 0 particle, whose shape the model cannot follow, ends with k0 11%
#: off and RMS(k/k0) 0.067.
MAX_MISFIT = 0.3


@dataclass(frozen=True, eq=False)
class MeasuredParticle:
    """One measured particle: geometry, pressures (kPa), k and its std (N/mm)."""

    particle: TypeI | TypeII
    pressures_kpa: np.ndarray
    k: np.ndarray
    k_std: np.ndarray
    label: str = ""


@dataclass(frozen=True)
class Setup:
    """What every forward run shares: the law and its starting constants (MPa / -), the
    model and protocol options, the mesh."""

    law: str
    constants: tuple[float, ...]
    kappa_ratio: float = 1000.0
    friction: float = 0.15
    mesh_size: float = 2.0
    seed: int = 0
    protocol: tuple[tuple[str, object], ...] = ()
    force_tol: float | None = None
    fabrication: Fabrication = Fabrication()

    def model(self, constants: tuple[float, ...]) -> ContinuumModel:
        material = Material(self.law, constants, kappa_ratio=self.kappa_ratio,
                            source="inflatables calibrate")  # fmt: skip
        return ContinuumModel(material=material, contact=FlatContact(friction=self.friction),
                              fabrication=self.fabrication)  # fmt: skip


@dataclass(frozen=True, eq=False)
class Calibration:
    """The fitted parameters (MPa for moduli, mm for lengths, - otherwise) and what the fit
    reports."""

    names: tuple[str, ...]
    units: tuple[str, ...]
    initial: tuple[float, ...]
    values: tuple[float, ...]
    standard_errors: tuple[float, ...]
    correlation: np.ndarray
    material: Material
    particles: tuple[TypeI | TypeII, ...]
    fabrication: Fabrication
    k_initial: tuple[np.ndarray, ...]
    k_fitted: tuple[np.ndarray, ...]
    residual_std: float  # s (in units of sigma)
    relative_misfit: float  # RMS of (k_fit - k_meas) / k_meas over every measured point
    runs: int
    iterations: int
    wall_time: float
    message: str

    def covariance(self) -> np.ndarray:
        se = np.asarray(self.standard_errors)
        return self.correlation * np.outer(se, se)


#: Parameters without a unit (the rest of the geometry and fabrication is in mm).
RATIOS = ("fillet_aspect", "seam_modulus_ratio", "inlet_modulus_ratio")


def parameter_kinds(law: str, count: int, names: tuple[str, ...], particle: TypeI | TypeII):
    """Each name's kind (``"material"``, ``"geometry"`` or ``"fabrication"``) and unit;
    ValueError naming the allowed names otherwise."""
    definition = get_law(law)
    constants = definition.constant_names(count)
    units = definition.constant_units(count)
    geometry = [f.name for f in fields(particle) if f.type in ("float", "float | None")]
    fabrication = [f.name for f in fields(Fabrication)]
    out = []
    for n in names:
        if n in constants:
            out.append(("material", units[constants.index(n)]))
        elif n in geometry:
            out.append(("geometry", "-" if n in RATIOS else "mm"))
        elif n in fabrication:
            out.append(("fabrication", "-" if n in RATIOS else "mm"))
        else:
            raise ValueError(
                f"fit: {n!r} is neither a constant of the {law} law ({', '.join(constants)}), "
                f"a geometry parameter ({', '.join(geometry)}) nor a fabrication parameter "
                f"({', '.join(fabrication)})"
            )
    if len(set(names)) != len(names) or not names:
        raise ValueError(f"fit: {', '.join(names)!r}: name each parameter once")
    return out


def apply_parameters(setup: Setup, names, kinds, values, particle):
    """The law's constants, the particle and the setup (its fabrication) with the
    parameters ``names`` set to ``values`` (``kinds`` from :func:`parameter_kinds`)."""
    constants = list(setup.constants)
    cnames = get_law(setup.law).constant_names(len(constants))
    changed: dict[str, dict[str, float]] = {"geometry": {}, "fabrication": {}}
    for n, (kind, _), v in zip(names, kinds, values, strict=True):
        if kind == "material":
            constants[cnames.index(n)] = float(v)
        else:
            changed[kind][n] = float(v)
    if changed["geometry"]:
        particle = replace(particle, **changed["geometry"])
    if changed["fabrication"]:
        setup = replace(setup, fabrication=replace(setup.fabrication, **changed["fabrication"]))
    return tuple(constants), particle, setup


def starting_value(setup: Setup, name: str, kind: str, particle: TypeI | TypeII) -> float:
    """Where a fit of parameter ``name`` starts: the setup's constant or fabrication, or
    the particle's field (a cap or inlet depth left at None: the cap thickness)."""
    if kind == "material":
        cnames = get_law(setup.law).constant_names(len(setup.constants))
        return float(setup.constants[cnames.index(name)])
    v = getattr(particle if kind == "geometry" else setup.fabrication, name)
    return float(v if v is not None else particle.cap)


def check_identifiable(setup: Setup, names, kinds) -> None:
    """ValueError for a fabrication ratio whose region is off (k would not depend on it)."""
    fab = setup.fabrication
    for n, (kind, _) in zip(names, kinds, strict=True):
        if kind != "fabrication":
            continue
        if n.startswith("seam") and fab.seam_width == 0 and "seam_width" not in names:
            raise ValueError(f"fit: {n} needs a seam: give seam_width > 0 mm")
        if n.startswith("inlet") and fab.inlet_radius == 0 and "inlet_radius" not in names:
            raise ValueError(f"fit: {n} needs an inlet patch: give inlet_radius > 0 mm")
        if n.endswith("_width") or n.endswith("_radius"):
            ratio = fab.seam_modulus_ratio if n.startswith("seam") else fab.inlet_modulus_ratio
            if ratio == 1.0 and n.split("_")[0] + "_modulus_ratio" not in names:
                raise ValueError(f"fit: {n} with a modulus ratio of 1 changes nothing")


def forward(setup: Setup, constants: tuple[float, ...], target: MeasuredParticle) -> np.ndarray:
    """k (N/mm) of the continuum model at the target's pressures (one forward run, one
    process); CalibrationError if the run gives no result."""
    return forward_states(setup, constants, target)[0]


def forward_states(
    setup: Setup, constants: tuple[float, ...], target: MeasuredParticle,
    warm: WarmStart | None = None,
) -> tuple[np.ndarray, WarmStart]:  # fmt: skip
    """:func:`forward`, started from ``warm`` (the states of a nearby run on the same
    mesh, :class:`~inflatables.experiment.protocol.WarmStart`), with the states this run
    reached (a warm start for the next)."""
    from ..experiment.protocol import PressureLimitError
    from ..geometry.meshing import MeshingError
    from ..solvers import ConvergenceError

    model = setup.model(constants)
    p = np.asarray(kpa_to_mpa(target.pressures_kpa), dtype=float)
    protocol = Protocol(tuple(map(float, p)), **dict(setup.protocol))  # type: ignore[arg-type]
    try:
        mesh = _mesh(target.particle, setup.mesh_size, setup.seed, model)
        curve = run_curve(target.particle, model, mesh, protocol,
                          SolverOptions(force_tol=setup.force_tol), jobs=1, warm=warm,
                          keep_states=True)  # fmt: skip
    except (PressureLimitError, ConvergenceError, MeshingError) as exc:
        shown = ", ".join(f"{c:.6g}" for c in constants)
        kind = NotHeld if isinstance(exc, PressureLimitError) else CalibrationError
        raise kind(
            f"{target.label or 'target'}: the forward run at constants ({shown}) MPa and "
            f"{target.particle.describe()} gave no result: {exc}"
        ) from None
    return np.asarray(curve.stiffness, dtype=float), WarmStart.from_curve(curve)


_MESHES: dict = {}


def _mesh(particle, mesh_size, seed, model):
    from ..geometry.meshing import mesh_particle

    key = (repr(particle), mesh_size, seed, tuple(model.mesh_options))
    if key not in _MESHES:
        if len(_MESHES) > 16:
            _MESHES.clear()
        _MESHES[key] = mesh_particle(particle, mesh_size, seed, *model.mesh_options)
    return _MESHES[key]


class NotHeld(CalibrationError):
    """A forward run whose particle cannot hold a measured pressure at the trial
    parameters (it balloons: a limit point)."""


def run_forward(task):
    """:func:`forward` of a (setup, constants, target) task (for executors); a run that
    cannot hold a measured pressure gives NaN for every k (the fit's trial point is
    then rejected, see :func:`calibrate`)."""
    setup, constants, target = task
    try:
        return forward(setup, constants, target)
    except NotHeld:
        return np.full(len(target.pressures_kpa), np.nan)


def run_forward_warm(task) -> tuple[np.ndarray, WarmStart | None]:
    """:func:`forward_states` of a (setup, constants, target, warm start) task: k and the
    states reached (NaN and None where a measured pressure cannot be held)."""
    setup, constants, target, warm = task
    try:
        return forward_states(setup, constants, target, warm)
    except NotHeld:
        return np.full(len(target.pressures_kpa), np.nan), None


def calibrate(
    targets: list[MeasuredParticle],
    setup: Setup,
    fit: tuple[str, ...],
    relative_sigma: float = 0.02,
    jobs: int = 2,
    max_runs: int = 60,
    tolerance: float = 1e-3,
    executor: Executor | None = None,
    progress: Callable[[str], None] | None = None,
    max_misfit: float = MAX_MISFIT,
    warm_start: bool = True,
) -> Calibration:
    """Fit the parameters ``fit`` to the targets (see the module docstring).

    relative_sigma : sigma_i / k_i where a target gives no standard deviation.
    jobs : processes for the forward runs (ignored with ``executor``).
    max_runs : forward runs (all targets together) before the fit gives up.
    tolerance : relative change of the parameters and of the cost that ends the fit
        (1e-3: the measured k scatter by about 1.5%, far more than that moves k).
    max_misfit : the largest RMS relative error of the fitted k against the measured k
        that is a result; a fit that ends further from the data than that (it cannot
        reach them: a unit mistake, a particle the model cannot be) raises
        :class:`CalibrationError` with the misfit, and nothing is returned.
    warm_start : start each forward run's equilibria from the states of a run nearby
        (:class:`~inflatables.experiment.protocol.WarmStart`): a Jacobian's columns from
        the point they differentiate at, a trial point from the last point the Jacobian
        was taken at. The same equilibria to the force tolerance (k within 1e-11
        relative on the type I Yeoh curve), in about a third of the Newton iterations;
        not where the geometry is fitted (the mesh is remade).
    """
    if not (0 < max_misfit):
        raise ValueError(f"max_misfit = {max_misfit!r}: must be > 0 (a fraction, 0.3 = 30%)")
    start = time.perf_counter()
    if not targets:
        raise ValueError("targets: no measured particle given")
    if not (0 < relative_sigma < 1):
        raise ValueError(f"relative_sigma = {relative_sigma!r}: allowed range (0, 1)")
    kinds = [parameter_kinds(setup.law, len(setup.constants), fit, t.particle) for t in targets]
    kinds0 = kinds[0]
    names = tuple(fit)
    check_identifiable(setup, names, kinds0)
    units = tuple(u for _, u in kinds0)
    x0 = np.array([starting_value(setup, n, k, targets[0].particle)
                   for n, (k, _) in zip(names, kinds0, strict=True)])  # fmt: skip
    scale = np.array([abs(v) if v != 0 else (1e-3 if k == "material" else 1.0)
                      for v, (k, _) in zip(x0, kinds0, strict=True)])  # fmt: skip
    fine = [k == "material" or (k == "fabrication" and u == "-") for k, u in kinds0]
    steps = np.where(fine, 1e-3, 2e-2) * scale
    k_meas = np.concatenate([t.k for t in targets])
    sigma = np.concatenate([
        np.where(t.k_std > 0, t.k_std, relative_sigma * t.k) for t in targets
    ])  # fmt: skip
    n_points = k_meas.size
    if n_points <= len(names):
        raise ValueError(f"{n_points} measured k for {len(names)} parameters: need more points")
    for t in targets:  # meshed here once, so that forked workers inherit the meshes
        _mesh(t.particle, setup.mesh_size, setup.seed, setup.model(setup.constants))
    own = executor is None and jobs > 1
    if own:
        ctx = multiprocessing.get_context("fork")
        executor = ProcessPoolExecutor(jobs, mp_context=ctx, initializer=worker_init)
    cache: dict[bytes, np.ndarray] = {}
    #: the states each recent point's runs reached, one per target (warm starts)
    reached: dict[bytes, list[WarmStart | None]] = {}
    warm_ok = warm_start and all(k != "geometry" for kd in kinds for k, _ in kd)
    anchor: list[bytes | None] = [None]  # the point the Jacobian was last taken at
    runs = 0

    def tasks_for(x: np.ndarray, warms: list[WarmStart | None]):
        out = []
        for t, kd, warm in zip(targets, kinds, warms, strict=True):
            constants, particle, run_setup = apply_parameters(setup, names, kd, x, t.particle)
            out.append((run_setup, constants, replace(t, particle=particle), warm))
        return out

    def evaluate(points: list[np.ndarray], start_from: bytes | None = None) -> list[np.ndarray]:
        nonlocal runs
        todo = [x for x in points if x.tobytes() not in cache]
        none: list[WarmStart | None] = [None] * len(targets)
        warms = reached.get(start_from, none) if warm_ok and start_from is not None else none
        tasks = [task for x in todo for task in tasks_for(x, warms)]
        if tasks:
            if executor is not None:  # waits that see Ctrl-C and SIGTERM (interrupts)
                # each run pickled here as it is handed out (inflatables.tasks)
                futures = [executor.submit(run_frozen, freeze(run_forward_warm, t))
                           for t in tasks]  # fmt: skip
                list(interrupts.as_completed(futures))
                results = [f.result() for f in futures]
            else:
                results = [run_forward_warm(t) for t in tasks]
            runs += len(tasks)
            for i, x in enumerate(todo):
                chunk = results[i * len(targets) : (i + 1) * len(targets)]
                cache[x.tobytes()] = np.concatenate([k for k, _ in chunk])
                if warm_ok:
                    reached[x.tobytes()] = [w for _, w in chunk]
            for key in list(reached)[:-8]:  # the last few points' states are enough
                if key != anchor[0]:
                    del reached[key]
        return [cache[x.tobytes()] for x in points]

    def residuals(x: np.ndarray) -> np.ndarray:
        if runs >= max_runs:
            raise CalibrationError(f"no convergence within max_runs = {max_runs} forward runs")
        (k,) = evaluate([np.asarray(x, dtype=float)], anchor[0])
        # A trial point where a particle cannot hold a measured pressure (k = NaN) counts
        # as one that holds no stiffness (k = 0): a large, finite cost, so the trust
        # region rejects the step and shrinks instead of the fit ending there.
        r = (np.nan_to_num(k, nan=0.0) - k_meas) / sigma
        if progress is not None:
            shown = ", ".join(f"{n} = {_shown(v, u)}" for n, v, u in zip(names, x, units,
                                                                        strict=True))  # fmt: skip
            progress(f"run {runs}: {shown}: RMS (k - k_meas) / sigma = "
                     f"{math.sqrt(float(r @ r) / r.size):.4g}")  # fmt: skip
        return r

    def jacobian(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        shifted = [x + np.eye(len(x))[j] * steps[j] for j in range(len(x))]
        (base,) = evaluate([x], anchor[0])  # computed already (least_squares' fun(x))
        anchor[0] = x.tobytes()  # its columns, then the next trial point, start from x
        ks = evaluate(shifted, anchor[0])
        if any(np.isnan(v).any() for v in (base, *ks)):
            raise CalibrationError(
                "the Jacobian's forward runs cannot hold a measured pressure near "
                f"{', '.join(f'{v:.6g}' for v in x)}: the fit is at a limit point"
            )
        return np.column_stack([(kj - base) / (steps[j] * sigma) for j, kj in enumerate(ks)])

    lower = np.array([1e-9 if (k == "material" and u == "MPa" and n in ("C10", "mu_1"))
                      else (1e-3 if k != "material" else -np.inf)
                      for n, (k, u) in zip(names, kinds0, strict=True)])  # fmt: skip
    try:
        res = least_squares(residuals, x0, jac=jacobian, method="trf", x_scale=scale,
                            bounds=(lower, np.full(len(x0), np.inf)), xtol=tolerance,
                            ftol=tolerance, gtol=1e-10, max_nfev=max_runs)  # fmt: skip
        if res.status <= 0:  # the evaluation budget ran out: not a result
            raise CalibrationError(
                f"no convergence within max_runs = {max_runs} forward runs ({res.message})"
            )
        jac = jacobian(res.x)  # evaluated already where the fit ended (cached)
        k_fit, k_start = evaluate([res.x, x0])
    except BaseException:
        if own and isinstance(executor, ProcessPoolExecutor):  # stop the runs going on
            interrupts.stop_workers(executor)
        raise
    finally:
        if own and executor is not None:
            executor.shutdown()
    if np.isnan(k_fit).any():
        raise CalibrationError("the fit ended where a particle cannot hold a measured pressure")
    misfit = float(np.sqrt(np.mean(((k_fit - k_meas) / k_meas) ** 2)))
    if not misfit <= max_misfit:
        worst = int(np.argmax(np.abs(k_fit - k_meas) / k_meas))
        shown = ", ".join(f"{n} = {_shown(v, u)}" for n, v, u in zip(names, res.x, units,
                                                                    strict=True))  # fmt: skip
        raise CalibrationError(
            f"the fit does not reach the measurements: it ends at {shown} with k = "
            f"{k_fit[worst]:.4g} N/mm where {k_meas[worst]:.4g} N/mm was measured, an RMS "
            f"relative error of k of {misfit:.0%} (at most {max_misfit:.0%} is a result, "
            "--max-misfit); check the units of the measurements (forces in N, displacements "
            "in mm) and that the particle's geometry is the measured one"
        )
    r = (k_fit - k_meas) / sigma
    dof = n_points - len(names)
    s2 = float(r @ r) / dof
    try:
        cov = s2 * np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        cov = np.full((len(names), len(names)), np.inf)
    se = np.sqrt(np.abs(np.diag(cov)))
    with np.errstate(all="ignore"):
        corr = cov / np.outer(se, se)
    constants, _, fitted_setup = apply_parameters(setup, names, kinds0, res.x,
                                                  targets[0].particle)  # fmt: skip
    particles = tuple(apply_parameters(setup, names, kd, res.x, t.particle)[1]
                      for t, kd in zip(targets, kinds, strict=True))  # fmt: skip
    split = np.cumsum([t.k.size for t in targets])[:-1]
    return Calibration(
        names=names, units=units, initial=tuple(map(float, x0)), values=tuple(map(float, res.x)),
        standard_errors=tuple(map(float, se)), correlation=corr,
        material=setup.model(constants).material, particles=particles,
        fabrication=fitted_setup.fabrication,
        k_initial=tuple(np.split(k_start, split)), k_fitted=tuple(np.split(k_fit, split)),
        residual_std=math.sqrt(s2), relative_misfit=misfit, runs=runs, iterations=int(res.nfev),
        wall_time=time.perf_counter() - start, message=str(res.message),
    )  # fmt: skip


def _shown(value: float, unit: str) -> str:
    return f"{value * 1e3:.5g} kPa" if unit == "MPa" else f"{value:.5g} {unit}"


#: the names of 0.6 (deprecated, removed in 0.8)
__getattr__ = renamed(__name__, {"Target": "MeasuredParticle"})
