"""Inverse design on the atlas: from targets on k(p) and R(p) to the particle to build.

The atlas (:mod:`inflatables.design.sweep`, :mod:`inflatables.design.surrogate`) holds one Gaussian
process per dimensionless quantity of a particle type, fitted at the reference wall
t_ref = 2 mm compressed by the experiments' protocol (2 mm of closure in 0.35 mm steps).
That protocol scaled with the wall (closure t, steps 0.175 t: :func:`scaled_protocol`)
makes every quantity of the atlas scale-free: k0 = (k0/t) t, and k/k0, R/R0 and the
pressures held the same at any t (measured: k0/t within 0.4%, k/k0 within 0.004 over
t = 1-3.5 mm; under a fixed 2 mm closure k0/t moves by 30%). A design is then a point of
the ratios and t; its predicted k(p) and R(p) those of the surrogate, and its
verification the full continuum model at its own t, compressed by the scaled protocol.

The search (:func:`search`) maximises the probability, under the surrogate's Gaussian
predictive distributions, that every target is met (and that the particle holds the
highest target pressure), treating the targets as independent: scipy's differential
evolution over the free variables' box for the best design, then a dense Sobol sample of
the box polished locally (L-BFGS-B) for the distinct runners-up. :func:`design` verifies
the best candidates with the full model and, where a verification misses the prediction
(by more than twice the surrogate's standard deviation, or a target the prediction met
and the full model does not), adds that design to the surrogate's training
data and searches again (a few rounds).

Quantities a target can name (``q``, ``q@P`` with P and a unit):

- ``k0_N_per_mm`` (N/mm) and ``k0_over_t_N_per_mm2`` (N/mm^2): k at p = 0;
- ``k_over_k0@P`` and ``R_over_R0@P``: k/k0 and R/R0 at P (the atlas's pressures, or
  linearly between the two that bracket P);
- ``k_N_per_mm@P`` (N/mm) and ``R_mm@P`` (mm): the same as dimensional values.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..moved import renamed
from ..studies.result import CaseResult
from .space import RATIOS, DesignSpace, GeometryError
from .surrogate import Surrogate
from .targets import DesignError, DesignTarget, merge_targets

#: The atlas's reference wall (mm) and the experiments' protocol there (mm).
T_REF = 2.0


CLOSURE_PER_T = 2.0 / T_REF


STEP_PER_T = 0.35 / T_REF


#: Lengths a ``--fix`` may name (mm) and the ratio each sets.
LENGTHS = {"R": "R_over_t", "H": "H_over_t", "r": "r_over_t", "Ra": "Ra_over_t"}


def scaled_protocol(thickness: float) -> tuple[tuple[str, float], ...]:
    """Protocol overrides of the atlas's protocol at wall ``thickness`` (mm): closure t and
    steps 0.175 t (none at t = t_ref, where they are the experiments' defaults, so that
    the atlas's own cases keep their cache keys)."""
    if math.isclose(thickness, T_REF, rel_tol=1e-12):
        return ()
    return (("closure", CLOSURE_PER_T * thickness), ("step", STEP_PER_T * thickness))


@dataclass(frozen=True)
class MouldLimits:
    """What can be moulded: the wall t in [min_wall, max_wall] (mm) and an outer fillet
    r of at least ``min_fillet`` (mm; 0: sharp corners allowed)."""

    min_wall: float = 1.0
    max_wall: float = 4.0
    min_fillet: float = 0.0

    def __post_init__(self):
        if not (0 < self.min_wall <= self.max_wall and np.isfinite(self.max_wall)):
            raise DesignError(f"walls {self.min_wall:g}:{self.max_wall:g} mm: allowed "
                              "0 < min_wall <= max_wall")  # fmt: skip
        if not (np.isfinite(self.min_fillet) and self.min_fillet >= 0):
            raise DesignError(f"min_fillet = {self.min_fillet!r} mm: must be >= 0 mm")


def parse_fixes(text: str | dict, kind: str) -> dict[str, float]:
    """``R=20,H=10`` (lengths in mm: t, R, H, r, Ra) or ratios (``Ra_over_t=6``)."""
    items = text.items() if isinstance(text, dict) else (
        item.split("=", 1) for item in str(text).split(",") if item.strip())  # fmt: skip
    allowed = ("t", *(n for n, r in LENGTHS.items() if r in RATIOS[kind]), *RATIOS[kind])
    out: dict[str, float] = {}
    for item in items:
        if len(item) != 2:
            raise DesignError(f"--fix {text}: expected NAME=VALUE,...")
        name, value = str(item[0]).strip(), item[1]
        if name not in allowed:
            raise DesignError(f"--fix {name}: allowed for type {kind}: {', '.join(allowed)}")
        try:
            v = float(value)
        except ValueError:
            raise DesignError(f"--fix {name}={value}: not a number") from None
        if not (np.isfinite(v) and v >= 0) or (name == "t" and v <= 0):
            raise DesignError(f"--fix {name}={value}: must be a finite length or ratio "
                              f"{'> 0' if name == 't' else '>= 0'}")  # fmt: skip
        out[name] = v
    for length, ratio in LENGTHS.items():
        if length in out and ratio in out:
            raise DesignError(f"--fix {length} and {ratio}: give one of them")
    return out


@dataclass
class Candidate:
    """A design: its ratios and t (mm), the surrogate's mean and std of each target's
    quantity, and the log-probability that all targets are met."""

    ratios: dict[str, float]
    thickness: float
    predicted: dict[str, float]
    predicted_std: dict[str, float]
    log_probability: float
    verified: dict[str, float] = field(default_factory=dict)
    verification: CaseResult | None = None  # the full model's result (a study case's)
    round: int = 1

    def lengths(self) -> dict[str, float]:
        t = self.thickness
        out = {"t_mm": t}
        for length, ratio in LENGTHS.items():
            if ratio in self.ratios:
                out[f"{length}_mm"] = self.ratios[ratio] * t
        return out


class Problem:
    """The design question on a surrogate: targets, fixes, bounds and fabrication, as a
    function of the free variables scaled to the unit cube."""

    def __init__(self, surrogate: Surrogate, kind: str, targets: Sequence[DesignTarget],
                 fixes: dict[str, float] | None = None,
                 bounds: dict[str, tuple[float, float]] | None = None,
                 fabrication: MouldLimits | None = None):  # fmt: skip
        if not targets:
            raise DesignError("no targets: give at least one --target")
        self.surrogate, self.kind, self.targets = surrogate, kind, merge_targets(targets)
        self.fab = fabrication or MouldLimits()
        fixes = dict(fixes or {})
        self.pressures = surrogate.pressures
        self.step = (np.diff([0.0, *self.pressures]).max() if self.pressures else 0.0)
        for t in self.targets:
            if t.pressure_kpa is not None and not (
                    self.pressures and t.pressure_kpa <= self.pressures[-1] * (1 + 1e-9)):
                top = self.pressures[-1] if self.pressures else 0.0
                raise DesignError(f"target {t.text!r}: {t.pressure_kpa:.4g} kPa is beyond the "
                                  f"atlas's pressures (0 to {top:.4g} kPa)")  # fmt: skip
        box = {n: tuple(surrogate.bounds[n]) for n in RATIOS[kind]}
        for name, (lo, hi) in (bounds or {}).items():
            if name not in box and name != "t":
                raise DesignError(f"--bounds {name}: allowed {', '.join(('t', *box))}")
            if not lo <= hi:
                raise DesignError(f"--bounds {name}={lo:g}:{hi:g}: needs low <= high")
            if name == "t":
                continue
            alo, ahi = surrogate.bounds[name]
            if hi < alo or lo > ahi:
                raise DesignError(f"--bounds {name}={lo:g}:{hi:g} lies outside the atlas's "
                                  f"{alo:g}:{ahi:g}")  # fmt: skip
            box[name] = (max(lo, alo), min(hi, ahi))
        t_lo, t_hi = self.fab.min_wall, self.fab.max_wall
        if bounds and "t" in bounds:
            t_lo, t_hi = max(t_lo, bounds["t"][0]), min(t_hi, bounds["t"][1])
        self.fixed_ratios = {n: fixes[n] for n in RATIOS[kind] if n in fixes}
        self.fixed_lengths = {LENGTHS[n]: v for n, v in fixes.items() if n in LENGTHS}
        if "t" in fixes:
            if not self.fab.min_wall <= fixes["t"] <= self.fab.max_wall:
                raise DesignError(
                    f"--fix t={fixes['t']:g}: a {fixes['t']:g} mm wall is outside the walls "
                    f"that can be moulded, {self.fab.min_wall:g} to {self.fab.max_wall:g} mm "
                    "(--min-wall-mm, --max-wall-mm)"
                )
            t_lo = t_hi = fixes["t"]
        for ratio, length in self.fixed_lengths.items():  # ratio = length / t in the box
            lo, hi = box[ratio]
            t_lo = max(t_lo, length / hi if hi > 0 else math.inf)
            t_hi = min(t_hi, length / lo if lo > 0 else math.inf)
        for ratio, value in self.fixed_ratios.items():
            lo, hi = box[ratio]
            if not lo <= value <= hi:
                raise DesignError(f"--fix {ratio}={value:g}: outside the atlas's "
                                  f"{lo:g}:{hi:g}")  # fmt: skip
        if not t_lo <= t_hi * (1 + 1e-12):
            raise DesignError(
                f"no wall thickness t satisfies the walls {self.fab.min_wall:g}-"
                f"{self.fab.max_wall:g} mm, the bounds and the fixed lengths "
                + ", ".join(f"{n} = {v:g} mm" for n, v in fixes.items() if n in LENGTHS)
                + " within the atlas's ratios (" + ", ".join(
                    f"{r} {box[r][0]:g}:{box[r][1]:g}" for r in self.fixed_lengths) + ")"
            )  # fmt: skip
        self.t_range = (t_lo, t_hi)
        self.box = box
        self.free = [n for n in RATIOS[kind]
                     if n not in self.fixed_ratios and n not in self.fixed_lengths]
        if t_hi > t_lo:
            self.free.append("t")

    # -- the variables ----------------------------------------------------------------------
    def decode(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Unit-cube points (m, d_free) -> ratios (m, d) in the surrogate's order, t (m,)."""
        u = np.atleast_2d(u)
        m = u.shape[0]
        col = {n: u[:, i] for i, n in enumerate(self.free)}
        t_lo, t_hi = self.t_range
        t = t_lo + col["t"] * (t_hi - t_lo) if "t" in col else np.full(m, t_lo)
        x = np.empty((m, len(self.surrogate.names)))
        for j, n in enumerate(self.surrogate.names):
            if n in self.fixed_ratios:
                x[:, j] = self.fixed_ratios[n]
            elif n in self.fixed_lengths:
                x[:, j] = self.fixed_lengths[n] / t
            else:
                lo, hi = self.box[n]
                x[:, j] = lo + col[n] * (hi - lo)
        return x, t

    def feasible(self, x: np.ndarray, t: np.ndarray, full: bool = False) -> np.ndarray:
        """Which designs can be moulded and make a particle: by the ratios' rules
        (``geometry.check_ratios``, microseconds), or with ``full`` by building the
        particle (which also measures the corner wall between the fillets: 0.1-0.8 s a
        type II design, so the search checks it on its final candidates only)."""
        from ..geometry.particles import check_ratios

        names = self.surrogate.names
        space = DesignSpace(self.kind)
        ok = np.ones(len(t), dtype=bool)
        for i in range(len(t)):
            ratios = dict(zip(names, map(float, x[i]), strict=True))
            if ratios["r_over_t"] * t[i] < self.fab.min_fillet * (1 - 1e-12):
                ok[i] = False
                continue
            try:
                if full:
                    space.particle(ratios)
                else:
                    check_ratios(ratios["r_over_t"], ratios["H_over_t"], ratios["R_over_t"],
                                 ratios.get("Ra_over_t"))  # fmt: skip
            except (GeometryError, ValueError):
                ok[i] = False
        return ok

    # -- the surrogate's view ---------------------------------------------------------------
    def _at(self, quantity: str, pressure: float | None, x: np.ndarray):
        """Mean and std of an atlas quantity at ``pressure`` (kPa), interpolated linearly
        between the two atlas pressures that bracket it (its std likewise)."""
        assert pressure is not None, "a quantity at a pressure"
        ps = self.pressures
        j = int(np.searchsorted(ps, pressure - 1e-5 * ps[-1]))  # keys: 6 digits
        hi = ps[min(j, len(ps) - 1)]
        m_hi, s_hi = self.surrogate.predict(f"{quantity}@{hi:g}", x)
        if abs(hi - pressure) <= 1e-5 * ps[-1]:
            return m_hi, s_hi
        lo = ps[j - 1] if j > 0 else 0.0
        if j > 0:
            m_lo, s_lo = self.surrogate.predict(f"{quantity}@{lo:g}", x)
        else:  # below the first pressure: from k/k0 = R/R0 = 1 at p = 0
            m_lo, s_lo = np.ones(len(x)), np.zeros(len(x))
        w = (pressure - lo) / (hi - lo)
        return (1 - w) * m_lo + w * m_hi, (1 - w) * s_lo + w * s_hi

    def predict(self, target: DesignTarget, x: np.ndarray, t: np.ndarray):
        """Mean and standard deviation of ``target``'s quantity at the designs (x, t)."""
        q = target.quantity
        if q in ("k0_N_per_mm", "k0_over_t_N_per_mm2", "k_N_per_mm"):
            k0t, k0t_s = self.surrogate.predict("k0_over_t", x)
            if q == "k0_over_t_N_per_mm2":
                return k0t, k0t_s
            if q == "k0_N_per_mm":
                return k0t * t, k0t_s * t
            r, r_s = self._at("k_over_k0", target.pressure_kpa, x)
            mean = k0t * t * r
            return mean, np.abs(mean) * np.hypot(k0t_s / k0t, r_s / np.where(r != 0, r, 1))
        if q not in ("k_over_k0", "R_over_R0", "R_mm"):
            raise ValueError(f"quantity {q!r}: the problem has no prediction of it (add it to "
                             "Problem.predict beside its entry in targets.QUANTITIES)")  # fmt: skip
        base = "k_over_k0" if q == "k_over_k0" else "R_over_R0"
        mean, std = self._at(base, target.pressure_kpa, x)
        if q == "R_mm":
            radius = x[:, self.surrogate.names.index("R_over_t")] * t
            return mean * radius, std * radius
        return mean, std

    def log_probability(self, u: np.ndarray) -> np.ndarray:
        """log P(every target met and the highest target pressure held) at unit-cube
        points (m, d_free); -inf where the design is infeasible."""
        from scipy.special import log_ndtr

        x, t = self.decode(u)
        total = np.zeros(len(t))
        for target in self.targets:
            mean, std = self.predict(target, x, t)
            total += _log_interval(mean, np.maximum(std, 1e-9 * (np.abs(mean) + 1e-12)),
                                   target.low, target.high)  # fmt: skip
        top = max((tg.pressure_kpa or 0.0) for tg in self.targets)
        if top > 0:  # holds the highest target pressure: p_max above the step below it
            mean, std = self.surrogate.predict("p_max", x)
            total += log_ndtr((mean - (top - 0.5 * self.step)) / np.maximum(std, 1e-9))
        total[~self.feasible(x, t)] = -np.inf
        return total

    def candidate(self, u: np.ndarray, round_: int = 1) -> Candidate:
        x, t = self.decode(u)
        pred, std = {}, {}
        for target in self.targets:
            m, s = self.predict(target, x, t)
            pred[target.key], std[target.key] = float(m[0]), float(s[0])
        return Candidate(dict(zip(self.surrogate.names, map(float, x[0]), strict=True)),
                         float(t[0]), pred, std, float(self.log_probability(u)[0]),
                         round=round_)  # fmt: skip


def _log_interval(mean, std, low, high):
    """log P(low <= N(mean, std^2) <= high), accurate in the far tails."""
    from scipy.special import log_ndtr

    a = (low - mean) / std
    b = (high - mean) / std
    flip = a > 0  # both bounds above the mean: use the mirror image, where it is accurate
    a, b = np.where(flip, -b, a), np.where(flip, -a, b)
    la, lb = log_ndtr(a), log_ndtr(b)
    with np.errstate(divide="ignore", invalid="ignore"):
        return lb + np.log1p(-np.exp(np.minimum(la - lb, 0.0)))


#: the names of 0.6 (deprecated, removed in 0.8)
__getattr__ = renamed(__name__, {"Fabrication": "MouldLimits"})
