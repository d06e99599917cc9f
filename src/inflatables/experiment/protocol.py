"""The paper's experiment on one mesh: inflate, touch, close, fit, record.

At each pressure p (increasing from 0):

1. **inflate** the free particle from the previous inflated state to equilibrium at p
   (energy U_elastic - p V); record R(p), H(p), V(p) and the top 1% of strains;
2. **touch**: place the two plates at first contact with the inflated particle;
3. **close** them (both by half the closure, or one by all of it: the same equilibrium
   up to a rigid translation) in steps of 0.35 mm up to the total closure, by default the
   experiments' 2 mm of plate travel from the first contact ("The maximum displacement
   is 2 mm", Methods; 10% of 2R for the type I particles, 5% for the type II discs; a
   fraction of 2R instead with ``max_strain``), minimising at fixed p after each step,
   and record the normal force on one plate;
4. **fit** k (N/mm) by least squares over the closures in the fit window (default: all
   of them), and **record** everything measured at p.

Every equilibrium must reach the force tolerance; otherwise the curve stops with an
error (:class:`PressureLimitError` if the inflation itself fails), never with a number.

This module holds the protocol (:class:`Protocol`) and what it records
(:class:`PressureRecord`, :class:`Curve`, and the states a step hands on:
:class:`Inflated`, :class:`CompressionSweep`). What a curve's sweeps share is
:mod:`~inflatables.experiment.setup`, the two steps :mod:`~inflatables.experiment.steps`,
their schedule over processes :mod:`~inflatables.experiment.schedule`, and a whole curve
:mod:`~inflatables.experiment.curve`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..moved import renamed
from ..solvers.policies import SolverStats
from ..units import mpa_to_kpa


class PressureLimitError(RuntimeError):
    """The particle cannot be held in equilibrium at a requested pressure.

    ``held_kpa`` is the highest requested pressure that was held (kPa).
    """

    def __init__(self, message: str, held_kpa: float = 0.0):
        super().__init__(message)
        self.held_kpa = held_kpa


#: The experiments' plate travel (mm): "The maximum displacement is 2 mm" (paper, Methods).
EXPERIMENT_CLOSURE = 2.0


#: Ways of moving the plates (see :class:`Protocol`).
MOVING = ("both", "one")


@dataclass(frozen=True)
class Protocol:
    """Compression protocol (lengths in mm, pressures in MPa).

    pressures : increasing, starting at 0 (k0 is the stiffness at p = 0).
    step : plate closure per step (paper 0.35 mm).
    closure : total plate closure (mm), counted from the first contact. The default
        (``closure`` and ``max_strain`` both None) is the experiments' protocol,
        :data:`EXPERIMENT_CLOSURE` = 2 mm whatever the particle's size (10% of 2R for
        the 20 mm type I particles, 5% for the 40 mm type II discs).
    max_strain : total closure as a fraction of the undeformed diameter 2R instead
        (docs/errata.md, 6: the paper's "10%"); give ``closure`` or ``max_strain``.
    fit_closure, fit_max_strain : the fit window in mm or as a fraction of 2R (at most
        the total closure; default: the whole closure).
    fit_through_origin : fit F = k d instead of F = k d + b.
    contact_threshold : N; 0 (default) starts the fit window at the true first contact.
        Above 0 the window starts where the force reaches it, as a testing machine that
        detects contact by a force threshold does (issue 33's first hypothesis; the
        closure must then exceed the fit window by the travel to reach the threshold:
        :func:`~inflatables.experiment.analysis.fit_stiffness_after_threshold`).
    top_fraction : fraction of largest strains averaged for the "top 1%" (0.01).
    moving : ``"both"`` plates close symmetrically by half the closure each, or ``"one"``
        moves by the whole closure and the other stays, as in the materials tester.
        For plates that are planes (flat or rough) the two are the same equilibrium up to
        a rigid translation of everything along the compression axis, so the forces are
        the same (shown in the tests); a model cut by the symmetry plane x = 0 can only
        close both.
    """

    pressures: tuple[float, ...]
    step: float = 0.35
    closure: float | None = None
    max_strain: float | None = None
    fit_closure: float | None = None
    fit_max_strain: float | None = None
    fit_through_origin: bool = False
    contact_threshold: float = 0.0
    top_fraction: float = 0.01
    moving: str = "both"

    def __post_init__(self) -> None:
        p = np.asarray(self.pressures, dtype=float)
        if p.size == 0 or not np.all(np.isfinite(p)) or np.any(p < 0):
            raise ValueError("pressures: need at least one finite pressure >= 0")
        if p[0] != 0 or np.any(np.diff(p) <= 0):
            raise ValueError(
                "pressures: must start at 0 and increase strictly (k/k0 needs k at p = 0); "
                f"got {', '.join(f'{v:g}' for v in mpa_to_kpa(p))} kPa"
            )
        if not (0 < self.step):
            raise ValueError(f"step = {self.step!r} mm: must be > 0 mm")
        for name, mm in (("closure", self.closure), ("fit_closure", self.fit_closure)):
            if mm is not None and not (np.isfinite(mm) and mm > 0):
                raise ValueError(f"{name} = {mm!r} mm: must be > 0 mm")
        for name, ratio in (("max_strain", self.max_strain),
                            ("fit_max_strain", self.fit_max_strain)):  # fmt: skip
            if ratio is not None and not (0 < ratio <= 0.5):
                raise ValueError(f"{name} = {ratio!r}: allowed range (0, 0.5]")
        if self.closure is not None and self.max_strain is not None:
            raise ValueError(
                f"closure = {self.closure!r} mm and max_strain = {self.max_strain!r}: give one "
                "of them (the total closure in mm, or as a fraction of 2R)"
            )
        if self.fit_closure is not None and self.fit_max_strain is not None:
            raise ValueError(
                f"fit_closure = {self.fit_closure!r} mm and fit_max_strain = "
                f"{self.fit_max_strain!r}: give one of them"
            )
        if self.fit_max_strain is not None and self.max_strain is not None:
            if self.fit_max_strain > self.max_strain:
                raise ValueError(
                    f"fit_max_strain = {self.fit_max_strain!r}: allowed range (0, max_strain = "
                    f"{self.max_strain}]"
                )
        if self.fit_closure is not None and self.closure is not None:
            if self.fit_closure > self.closure:
                raise ValueError(
                    f"fit_closure = {self.fit_closure!r} mm: allowed range (0, closure = "
                    f"{self.closure} mm]"
                )
        if not (np.isfinite(self.contact_threshold) and self.contact_threshold >= 0):
            raise ValueError(
                f"contact_threshold = {self.contact_threshold!r} N: allowed range [0, inf) N"
            )
        if self.contact_threshold > 0 and self.fit_closure is None and self.fit_max_strain is None:
            raise ValueError(
                f"contact_threshold = {self.contact_threshold:g} N: give the fit window "
                "(fit_closure, e.g. 2 mm) and a longer closure (e.g. 3 mm): the window starts "
                "where the force reaches the threshold and must end within the closure"
            )
        if not (0 < self.top_fraction <= 1):
            raise ValueError(f"top_fraction = {self.top_fraction!r}: allowed range (0, 1]")
        if self.moving not in MOVING:
            raise ValueError(f"moving = {self.moving!r}: allowed values are {', '.join(MOVING)}")

    def total_closure(self, radius: float) -> float:
        """The total plate closure (mm) for a particle of undeformed radius ``radius`` (mm);
        ValueError if it exceeds R (a closure of half the diameter)."""
        if self.max_strain is not None:
            return float(self.max_strain * 2 * radius)
        total = EXPERIMENT_CLOSURE if self.closure is None else float(self.closure)
        if total > radius:
            what = "closure" if self.closure is not None else "closure (default, the experiments')"
            raise ValueError(
                f"{what} = {total:g} mm: allowed range (0, {radius:g} mm] for this particle "
                f"(at most half its diameter 2R = {2 * radius:g} mm); set the closure in mm "
                "or max_strain"
            )
        return total

    def fit_window(self, radius: float) -> float:
        """The largest closure (mm) the stiffness fit uses (at most the total closure)."""
        total = self.total_closure(radius)
        if self.fit_closure is not None:
            window = float(self.fit_closure)
        elif self.fit_max_strain is not None:
            window = float(self.fit_max_strain * 2 * radius)
        else:
            return total
        if window > total * (1 + 1e-12):
            name = "fit_closure" if self.fit_closure is not None else "fit_max_strain"
            value = self.fit_closure if self.fit_closure is not None else self.fit_max_strain
            raise ValueError(
                f"{name} = {value!r}: the fit window ({window:g} mm) exceeds the total "
                f"closure ({total:g} mm)"
            )
        return window

    def closures(self, radius: float) -> np.ndarray:
        """Plate closures (mm) of the compression steps, the last one exactly the total."""
        total = self.total_closure(radius)
        n = math.ceil(total / self.step - 1e-9)
        return np.minimum(self.step * np.arange(1, n + 1), total)

    def describe(self, radius: float) -> dict:
        """The protocol as plain data, with the closures it implies for radius R (mm)."""
        return {
            "step_mm": self.step,
            "closure_mm": self.total_closure(radius),
            "closure_option_mm": self.closure,
            "max_strain_of_diameter": self.max_strain,
            "fit_window_mm": self.fit_window(radius),
            "fit_closure_option_mm": self.fit_closure,
            "fit_max_strain_of_diameter": self.fit_max_strain,
            "fit_through_origin": self.fit_through_origin,
            "contact_threshold_N": self.contact_threshold,
            "top_fraction": self.top_fraction,
            "moving": self.moving,
            "closures_mm": list(map(float, self.closures(radius))),
        }


@dataclass(frozen=True, eq=False)
class PressureRecord:
    """Everything measured at one pressure (N, mm, MPa)."""

    pressure: float
    stiffness: float
    intercept: float
    radius: float
    height: float
    cavity_volume: float
    top_strain: float  # mean of the largest fraction of strains, each counted as listed
    top_strain_by_volume: float  # the same weighted by volume (continuum; springs: as listed)
    closures: np.ndarray
    forces: np.ndarray
    forces_other_plate: np.ndarray
    iterations: tuple[int, ...]
    inflated: np.ndarray = field(repr=False)
    compressed: np.ndarray = field(repr=False)
    #: the state at each of the protocol's closures (mm), kept where the curve was asked to
    #: keep them (``run_curve(keep_states=True)``: a warm start for a nearby problem,
    #: :class:`WarmStart`); empty otherwise
    closed_states: tuple[np.ndarray, ...] = field(default=(), repr=False)


@dataclass(frozen=True, eq=False)
class Curve:
    """k(p) and the other records of one mesh realisation."""

    seed: int
    mesh_counts: dict
    model_summary: dict
    model_line: str
    records: tuple[PressureRecord, ...]
    wall_time: float
    solver_stats: dict
    #: Why the curve ends before the requested pressures (``up_to_limit``):
    #: ``{"message": ..., "held_kPa": ...}``, or None.
    limit: dict | None = None

    @property
    def pressures(self) -> np.ndarray:
        return np.array([r.pressure for r in self.records])

    @property
    def stiffness(self) -> np.ndarray:
        return np.array([r.stiffness for r in self.records])

    @property
    def k0(self) -> float:
        return self.records[0].stiffness


@dataclass(frozen=True, eq=False)
class Inflated:
    """The equilibrium at one pressure (MPa) and the minimiser's iterations to reach it."""

    pressure: float
    x: np.ndarray
    iterations: int


@dataclass(frozen=True, eq=False)
class CompressionSweep:
    """One compression sweep: plate forces (N) at closures 0, c_1, ... (force on the right
    plate, ``others`` on the left), the iterations of each closure step, the last state,
    and the cost."""

    forces: np.ndarray
    others: np.ndarray
    iterations: list[int]
    x: np.ndarray
    stats: SolverStats
    states: tuple[np.ndarray, ...] = ()  # the state at each closure (mm)


@dataclass(frozen=True, eq=False)
class WarmStart:
    """Where the equilibria of a curve start: the states (mm) a curve of a nearby problem
    reached on the same mesh (the same particle and mesh with other material constants or
    a fabrication ratio: the Jacobian of an inverse fit, its next trial point). Each
    inflation to one of ``pressures`` (MPa) starts from ``inflated[i]``, each of the
    protocol's closures at that pressure from ``closed[i][step]``, instead of the
    predictor from this curve's own last equilibria; the answer is the same equilibrium
    (to the force tolerance), found in fewer iterations. Pressures and closures it does
    not hold start as without it; so do rough plates, whose lattice can select another
    local minimum from another start."""

    pressures: tuple[float, ...]
    inflated: tuple[np.ndarray, ...] = field(repr=False)
    closed: tuple[tuple[np.ndarray, ...], ...] = field(repr=False)

    @classmethod
    def from_curve(cls, curve: Curve) -> WarmStart:
        """The states of ``curve``, which must have kept them (``keep_states=True``)."""
        if any(not r.closed_states for r in curve.records):
            raise ValueError("curve: its states were not kept (run_curve(keep_states=True))")
        return cls(tuple(float(r.pressure) for r in curve.records),
                   tuple(r.inflated for r in curve.records),
                   tuple(r.closed_states for r in curve.records))  # fmt: skip

    def _index(self, pressure: float) -> int | None:
        for i, p in enumerate(self.pressures):
            if math.isclose(p, pressure, rel_tol=1e-12, abs_tol=1e-15):
                return i
        return None

    def inflated_at(self, pressure: float, shape: tuple[int, ...]) -> np.ndarray | None:
        """The inflated state to start from at ``pressure`` (MPa), or None."""
        i = self._index(pressure)
        if i is None or self.inflated[i].shape != shape:
            return None
        return self.inflated[i]

    def closed_at(self, pressure: float, step: int, shape: tuple[int, ...]) -> np.ndarray | None:
        """The state to start closure step ``step`` at ``pressure`` (MPa) from, or None."""
        i = self._index(pressure)
        if i is None or step >= len(self.closed[i]) or self.closed[i][step].shape != shape:
            return None
        return self.closed[i][step]


#: the names of 0.6 (deprecated, removed in 0.8)
__getattr__ = renamed(__name__, {"Sweep": "CompressionSweep"})
