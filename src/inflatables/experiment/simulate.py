"""The user-facing simulation: a particle, a model, pressures and N_r mesh trials.

:func:`simulate` meshes the particle once per trial (seeds ``seed, seed + 1, ...``),
runs the protocol on each mesh and returns a :class:`SimulationResult` holding every
curve and the per-pressure means and standard deviations over trials (the paper's
N_r independent runs). With ``out`` it also writes the result files
(:mod:`inflatables.output.files`).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from ..core.contracts import BuiltModel, ParticleModel
from ..core.mesh import Mesh
from ..geometry.meshing import mesh_particle
from ..geometry.particles import TypeI, TypeII
from ..models.network import SpringModel
from ..solvers import SolverOptions
from ..units import kpa_to_mpa, kpa_to_psi, mpa_to_kpa, parse_pressures
from ..version import __version__
from .curve import run_curve
from .protocol import Curve, Protocol

#: The paper's pressures: 0 to 1 psi in 0.1 psi steps.
PAPER_PRESSURES = "0:1:11psi"


def pressures_mpa(pressures) -> np.ndarray:
    """Pressures in MPa from a string with a unit ("0:1:11psi") or numbers in kPa."""
    if isinstance(pressures, str):
        return parse_pressures(pressures)
    values = np.asarray(pressures, dtype=float).ravel()
    if values.size == 0 or not np.all(np.isfinite(values)) or np.any(values < 0):
        raise ValueError("pressures: need finite pressures >= 0 kPa")
    return kpa_to_mpa(values)


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Everything a simulation produced. Pressures in MPa inside, kPa in :meth:`table`."""

    particle: TypeI | TypeII
    model: ParticleModel
    protocol: Protocol
    solver: SolverOptions
    mesh_size: float
    curves: tuple[Curve, ...]
    meshes: tuple[Mesh, ...] = field(repr=False)
    built: tuple[BuiltModel, ...] = field(repr=False)
    wall_time: float
    version: str = __version__

    @property
    def limit(self) -> dict | None:
        """Why the curves end before the requested pressures (``up_to_limit``), or None:
        ``{"message": ..., "held_kPa": ...}`` (``protocol.pressures`` are those held; only
        the first trial can stop at a limit, the later ones run to its pressures)."""
        return self.curves[0].limit if self.curves else None

    @property
    def pressures_kpa(self) -> np.ndarray:
        return mpa_to_kpa(np.asarray(self.protocol.pressures))

    def _per_trial(self, name: str) -> np.ndarray:
        return np.array([[getattr(r, name) for r in c.records] for c in self.curves])

    def table(self) -> dict[str, np.ndarray]:
        """Per-pressure means and standard deviations over trials (ddof = 1 if N_r > 1)."""
        k = self._per_trial("stiffness")
        ratio = k / k[:, :1]
        ddof = 1 if len(self.curves) > 1 else 0

        def mean_std(a):
            return a.mean(axis=0), a.std(axis=0, ddof=ddof)

        out = {"pressure_kPa": self.pressures_kpa, "pressure_psi": kpa_to_psi(self.pressures_kpa)}
        columns = (
            ("k_N_per_mm", "k_std_N_per_mm", k),
            ("k_over_k0", "k_over_k0_std", ratio),
            ("radius_mm", "radius_std_mm", self._per_trial("radius")),
            ("height_mm", "height_std_mm", self._per_trial("height")),
            ("cavity_volume_mm3", "cavity_volume_std_mm3", self._per_trial("cavity_volume")),
            ("top1_strain", "top1_strain_std", self._per_trial("top_strain")),
            (
                "top1_strain_by_volume",
                "top1_strain_by_volume_std",
                self._per_trial("top_strain_by_volume"),
            ),
        )
        for mean_name, std_name, values in columns:
            out[mean_name], out[std_name] = mean_std(values)
        out["trials"] = np.full(len(self.pressures_kpa), len(self.curves))
        return out

    def strain_sections(self) -> list[dict]:
        """lambda_1 - 1 on the plane y = 0 at the highest pressure, first trial.

        One dict per state, ``inflated`` and ``compressed`` (at the largest closure):
        ``polygons`` (each (k, 3), current coordinates in mm, of the modelled part),
        ``values`` (the element mean of the maximum principal nominal strain of the
        element each polygon cuts), ``pressure_kPa``, ``mirror`` (True when the model
        is an eighth, to be reflected in x and z for the whole section). The plane
        y = 0 holds the axis z and the compression direction x: perpendicular to the
        plates and to the particle's in-plane long axis y (the paper's Fig. 4C). Empty
        for the spring network (its strains live on springs, not elements).
        """
        from .analysis import plane_section

        mesh, record, built = self.meshes[0], self.curves[0].records[-1], self.built[0]
        out = []
        for state, x in (("inflated", record.inflated), ("compressed", record.compressed)):
            strains = built.strains(x)
            if strains.on != "elements":
                return []
            polygons, source = plane_section(mesh.nodes, x, mesh.tets, axis=1)
            out.append({
                "state": state, "polygons": polygons, "values": strains.values[source],
                "pressure_kPa": float(mpa_to_kpa(record.pressure)),
                "mirror": mesh.symmetry == "eighth",
            })  # fmt: skip
        return out

    def inputs(self) -> dict:
        """Every input and the provenance, as plain JSON-ready values."""
        return {
            "tool": "inflatables",
            "version": self.version,
            "particle": self.particle.describe(),
            "model": self.model.describe(),
            "protocol": {
                "pressures_kPa": list(map(float, self.pressures_kpa)),
                "pressures_psi": list(map(float, kpa_to_psi(self.pressures_kpa))),
                **self.protocol.describe(self.particle.radius),
            },
            "solver": self.solver.resolved(
                self.model.default_solver, self.model.default_force_tol
            ).describe(),
            "mesh_size_mm": self.mesh_size,
            "trials": [
                {
                    "seed": c.seed,
                    "mesh": c.mesh_counts,
                    "model": c.model_summary,
                    "wall_time_s": c.wall_time,
                    "solver_stats": c.solver_stats,
                }
                for c in self.curves
            ],
            "wall_time_s": self.wall_time,
        }


def simulate(
    particle: TypeI | TypeII | None = None,
    model: ParticleModel | None = None,
    pressures: str | Sequence[float] | np.ndarray = PAPER_PRESSURES,
    trials: int = 1,
    seed: int = 0,
    mesh_size: float = 1.0,
    solver: SolverOptions | None = None,
    protocol: dict | None = None,
    progress: bool = False,
    jobs: int | None = None,
    up_to_limit: bool = False,
) -> SimulationResult:
    """Simulate k(p), R(p), H(p) and the strain statistics of a particle.

    It computes and returns the result; writing it is the caller's
    (:func:`inflatables.output.files.write_results`, or the ``simulate`` command, which
    reserves its folder before computing and publishes it after).

    Parameters
    ----------
    particle : the particle (default: the paper's type I with r/t = 0).
    model : a :class:`~inflatables.core.contracts.ParticleModel`: :class:`SpringModel`
        (default: a = 0, paper parameters) or
        :class:`~inflatables.models.continuum.ContinuumModel` (hyperelastic solid).
    pressures : ``"0:1:11psi"``-style string with a unit, or numbers in kPa. A zero
        pressure is added in front if missing (k0 is measured at p = 0).
    trials : N_r, the number of independent mesh realisations (seeds seed, seed+1...).
    mesh_size : target tetrahedron edge length (mm).
    solver : minimiser options (:class:`~inflatables.experiment.setup.SolverOptions`).
    protocol : overrides of :class:`~inflatables.experiment.protocol.Protocol` fields other than
        the pressures (``step``, ``closure`` in mm or ``max_strain``, ``fit_closure``,
        ``moving``, ...; default: the experiments' 2 mm).
    progress : show a progress bar on stderr.
    jobs : processes for the compression sweeps of one mesh (None: min(cores, 4)).
    up_to_limit : a pressure the particle cannot hold ends the curves at the highest
        pressure held (at least two: 0 and one more) instead of raising
        :class:`~inflatables.experiment.protocol.PressureLimitError`; the result's ``limit`` says
        why, and the later trials run to the pressures the first one held.
    """
    particle = particle or TypeI()
    model = model or SpringModel()
    solver = solver or SolverOptions()
    if not (isinstance(trials, int) and trials >= 1):
        raise ValueError(f"trials = {trials!r}: must be an integer >= 1")
    p = pressures_mpa(pressures)
    p = np.unique(np.r_[0.0, p]) if p.min() > 0 else np.unique(p)
    proto = Protocol(pressures=tuple(map(float, p)), **(protocol or {}))
    proto.fit_window(particle.radius)  # the closure against this particle's size, up front
    start = time.perf_counter()
    bar = _progress_bar(progress, trials * len(p) * (1 + len(proto.closures(particle.radius))))
    curves, meshes, built = [], [], []
    try:
        for trial in range(trials):
            mesh = mesh_particle(particle, mesh_size, seed + trial, *model.mesh_options)
            built.append(model.build(mesh, particle))
            curve = run_curve(particle, model, mesh, proto, solver,
                              progress=bar.update if bar else None, jobs=jobs,
                              built=built[-1], up_to_limit=up_to_limit and trial == 0)  # fmt: skip
            if curve.limit is not None:
                proto = replace(proto, pressures=tuple(map(float, curve.pressures)))
            curves.append(curve)
            meshes.append(mesh)
    finally:
        if bar:
            bar.close()
    result = SimulationResult(
        particle=particle,
        model=model,
        protocol=proto,
        solver=solver,
        mesh_size=float(mesh_size),
        curves=tuple(curves),
        meshes=tuple(meshes),
        built=tuple(built),
        wall_time=time.perf_counter() - start,
    )
    return result


def _progress_bar(enabled: bool, total: int):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="equilibria", desc="simulate", leave=False)
