"""The dimensionless design space of each particle type, and space-filling samples of it.

A design is a point of the paper's ratios at a fixed length scale t (the wall thickness,
mm): type I (r/t, R/t, H/t), type II (r/t, Ra/t, R/t, H/t). k0 scales with t and
k/k0, R/R0 do not (at fixed ratios the shape is the same; the studies' scaling series
checks it), so a sweep fixes t and varies the ratios. Samples are scrambled Sobol points
(or a Latin hypercube) of the bounds' box from :mod:`scipy.stats.qmc`; a Sobol sample of
n points is the first n of any longer one with the same seed, so a sweep extends by
asking for more. A point of the box that is not a particle (r/t > H/t / 2, Ra/t >= R/t
- 1, ...) stays in the sample as an infeasible outcome with the geometry's reason.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import qmc

from ..geometry.particles import GeometryError, TypeI, TypeII

#: The ratios of each particle type, in the order of the sample's columns.
RATIOS = {"I": ("r_over_t", "R_over_t", "H_over_t"),
          "II": ("r_over_t", "Ra_over_t", "R_over_t", "H_over_t")}  # fmt: skip

#: Default bounds: around the paper's particles (type I: r/t 0-2, R/t = H/t = 5; type II:
#: the labels' r/t 0.5-3, Ra/t 2-12, R/t 6.7-20, H/t 5) with room on each side, within
#: what moulds cast (walls of t, fillets up to the cap's half height).
DEFAULT_BOUNDS = {
    "I": {"r_over_t": (0.0, 2.5), "R_over_t": (3.0, 8.0), "H_over_t": (3.0, 8.0)},
    "II": {"r_over_t": (0.0, 2.5), "Ra_over_t": (1.0, 12.0), "R_over_t": (6.0, 20.0),
           "H_over_t": (3.0, 8.0)},
}  # fmt: skip

METHODS = ("sobol", "lhs")


@dataclass(frozen=True)
class DesignPoint:
    """One sampled design: its ratios, the particle they make at ``thickness`` (mm), or
    why they make none."""

    index: int
    ratios: dict[str, float]
    thickness: float
    particle: TypeI | TypeII | None
    infeasible: str = ""


@dataclass(frozen=True)
class DesignSpace:
    """The box of ratios a sweep samples (``bounds``: name -> (low, high)) for particle
    ``kind`` ("I" or "II") at wall thickness ``thickness`` (mm)."""

    kind: str
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    thickness: float = 2.0

    def __post_init__(self) -> None:
        if self.kind not in RATIOS:
            raise ValueError(f"particle {self.kind!r}: allowed I or II")
        bounds = {**DEFAULT_BOUNDS[self.kind], **self.bounds}
        unknown = sorted(set(bounds) - set(RATIOS[self.kind]))
        if unknown:
            raise ValueError(f"bounds: {', '.join(unknown)} is not a ratio of a type "
                             f"{self.kind} particle ({', '.join(RATIOS[self.kind])})")  # fmt: skip
        for name, (low, high) in bounds.items():
            if not (np.isfinite(low) and np.isfinite(high) and 0 <= low <= high):
                raise ValueError(f"bounds: {name} = {low:g}:{high:g}: allowed 0 <= low <= high")
        if not (np.isfinite(self.thickness) and self.thickness > 0):
            raise ValueError(f"thickness t = {self.thickness!r} mm: must be > 0")
        object.__setattr__(self, "bounds", {n: tuple(map(float, bounds[n]))
                                            for n in RATIOS[self.kind]})  # fmt: skip

    @property
    def names(self) -> tuple[str, ...]:
        return RATIOS[self.kind]

    def unit_sample(self, n: int, seed: int = 0, method: str = "sobol") -> np.ndarray:
        """``n`` points (n, d) in the unit cube: scrambled Sobol (a prefix of any longer
        sample with this seed) or a Latin hypercube."""
        if not (isinstance(n, int) and n >= 1):
            raise ValueError(f"n = {n!r}: the number of designs must be an integer >= 1")
        d = len(self.names)
        if method == "sobol":
            sampler = qmc.Sobol(d, scramble=True, seed=seed)
            m = int(np.ceil(np.log2(n)))
            return sampler.random_base2(m)[:n]
        if method == "lhs":
            return qmc.LatinHypercube(d, seed=seed).random(n)
        raise ValueError(f"method {method!r}: allowed {', '.join(METHODS)}")

    def scaled(self, unit: np.ndarray) -> np.ndarray:
        """Unit-cube points (n, d) mapped onto the bounds' box."""
        low = np.array([self.bounds[n][0] for n in self.names])
        high = np.array([self.bounds[n][1] for n in self.names])
        return low + np.asarray(unit) * (high - low)

    def particle(self, ratios: dict[str, float]) -> TypeI | TypeII:
        """The particle of these ratios at the space's thickness (GeometryError if none).
        Remembered (the particles are immutable): a type II geometry check costs 0.1-0.2 s,
        and a sweep lists its designs again each adaptive round."""
        made = _particle(self.kind, float(self.thickness),
                         tuple(float(ratios[n]) for n in RATIOS[self.kind]))  # fmt: skip
        if isinstance(made, str):
            raise GeometryError(made)
        return made

    def ratios(self, row) -> dict[str, float]:
        """The ratios of one row of ratio values (in the order of :attr:`names`)."""
        return dict(zip(self.names, map(float, row), strict=True))

    def point(self, index: int, ratios: dict[str, float]) -> DesignPoint:
        """The design ``index`` of these ratios, with its particle or the reason it is none."""
        try:
            return DesignPoint(index, ratios, self.thickness, self.particle(ratios))
        except GeometryError as exc:
            return DesignPoint(index, ratios, self.thickness, None, str(exc))

    def sample(self, n: int, seed: int = 0, method: str = "sobol") -> list[DesignPoint]:
        """``n`` designs, each with its particle or the reason it is none."""
        rows = self.scaled(self.unit_sample(n, seed, method))
        return [self.point(i, self.ratios(row)) for i, row in enumerate(rows)]

    def candidates(self, n: int = 1024, seed: int = 1) -> np.ndarray:
        """``n`` Sobol points of the box (ratios, (m, d)), the feasible ones only: the pool
        adaptive sampling picks from (:mod:`inflatables.design.adaptive`)."""
        rows = self.scaled(self.unit_sample(n, seed, "sobol"))
        keep = [self.point(0, self.ratios(r)).particle is not None for r in rows]
        return rows[np.asarray(keep, dtype=bool)]


@functools.lru_cache(maxsize=8192)
def _particle(kind: str, t: float, values: tuple[float, ...]) -> TypeI | TypeII | str:
    """The particle of ratio ``values`` (in the order of ``RATIOS[kind]``) at thickness
    ``t`` (mm), or the geometry's reason it is none."""
    ratios = dict(zip(RATIOS[kind], values, strict=True))
    try:
        if kind == "I":
            return TypeI.from_ratios(r_over_t=ratios["r_over_t"], h_over_t=ratios["H_over_t"],
                                     R_over_t=ratios["R_over_t"], thickness=t)  # fmt: skip
        return TypeII.from_ratios(r_over_t=ratios["r_over_t"], Ra_over_t=ratios["Ra_over_t"],
                                  R_over_t=ratios["R_over_t"], h_over_t=ratios["H_over_t"],
                                  thickness=t)  # fmt: skip
    except GeometryError as exc:
        return str(exc)


def parse_bounds(text: str) -> dict[str, tuple[float, float]]:
    """``"r_over_t=0:2,R_over_t=4:10"`` -> {name: (low, high)} (ValueError naming the item)."""
    out: dict[str, tuple[float, float]] = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        name, sep, span = item.partition("=")
        low, colon, high = span.partition(":")
        try:
            if not (sep and colon):
                raise ValueError
            out[name.strip()] = (float(low), float(high))
        except ValueError:
            raise ValueError(f"--bounds {item!r}: expected NAME=LOW:HIGH, e.g. "
                             "r_over_t=0:2") from None  # fmt: skip
    return out
