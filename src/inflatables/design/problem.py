"""Inverse design on the atlas: from targets on k(p) and R(p) to the particle to build.

The atlas (:mod:`inflatables.sweep`, :mod:`inflatables.surrogate`) holds one Gaussian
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
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..units import psi_to_kpa
from .space import RATIOS, DesignSpace, GeometryError
from .surrogate import Surrogate

#: The atlas's reference wall (mm) and the experiments' protocol there (mm).
T_REF = 2.0
CLOSURE_PER_T = 2.0 / T_REF
STEP_PER_T = 0.35 / T_REF

#: Lengths a ``--fix`` may name (mm) and the ratio each sets.
LENGTHS = {"R": "R_over_t", "H": "H_over_t", "r": "r_over_t", "Ra": "Ra_over_t"}

QUANTITIES = {  # name -> (needs a pressure, unit)
    "k0_N_per_mm": (False, "N/mm"),
    "k0_over_t_N_per_mm2": (False, "N/mm^2"),
    "k_over_k0": (True, ""),
    "R_over_R0": (True, ""),
    "k_N_per_mm": (True, "N/mm"),
    "R_mm": (True, "mm"),
}


class DesignError(ValueError):
    """Targets, fixes or bounds that make no design question (the message says which)."""


def scaled_protocol(thickness: float) -> tuple[tuple[str, float], ...]:
    """Protocol overrides of the atlas's protocol at wall ``thickness`` (mm): closure t and
    steps 0.175 t (none at t = t_ref, where they are the experiments' defaults, so that
    the atlas's own cases keep their cache keys)."""
    if math.isclose(thickness, T_REF, rel_tol=1e-12):
        return ()
    return (("closure", CLOSURE_PER_T * thickness), ("step", STEP_PER_T * thickness))


# -- targets ----------------------------------------------------------------------------------

_PRESSURE_UNITS = {"kpa": 1.0, "psi": float(psi_to_kpa(1.0)), "mpa": 1000.0, "pa": 1e-3}
_TARGET = re.compile(
    r"^\s*(?P<q>[A-Za-z0-9_]+)\s*(?:@\s*(?P<p>[-+0-9.eE]+)\s*(?P<u>[A-Za-z]*))?\s*"
    r"(?P<op>>=|<=|=)\s*(?P<rhs>.+?)\s*$"
)


@dataclass(frozen=True)
class Target:
    """One target: ``quantity`` (at ``pressure_kpa`` where it needs one) in [low, high]
    (``low`` = -inf or ``high`` = inf for a one-sided target)."""

    quantity: str
    pressure_kpa: float | None
    low: float
    high: float
    text: str
    #: the pressure as the user wrote it (``1psi``), for the column names; None: in kPa
    pressure_text: str | None = None

    @property
    def key(self) -> str:
        """The column name, in the user's unit: ``k_over_k0@1psi``, ``k0_N_per_mm``
        (``k_over_k0@6.895kPa`` where no text is kept)."""
        if self.pressure_kpa is None:
            return self.quantity
        return f"{self.quantity}@{self.pressure_text or f'{self.pressure_kpa:.4g}kPa'}"

    def same_quantity(self, other: Target) -> bool:
        """The same quantity at the same pressure (however its unit was written: to 1e-6,
        the digits a pressure is written with)."""
        if self.quantity != other.quantity:
            return False
        if self.pressure_kpa is None or other.pressure_kpa is None:
            return self.pressure_kpa is None and other.pressure_kpa is None
        return math.isclose(self.pressure_kpa, other.pressure_kpa, rel_tol=1e-6)

    def met(self, value: float) -> bool:
        return bool(np.isfinite(value) and self.low <= value <= self.high)

    def miss(self, value: float) -> float:
        """How far ``value`` lies outside the target's interval (0 inside)."""
        return float(max(self.low - value, value - self.high, 0.0))


def _number(text: str, expr: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise DesignError(f"target {expr!r}: {text!r} is not a number") from None
    if not np.isfinite(value):
        raise DesignError(f"target {expr!r}: {text!r} is not a finite number")
    return value


def parse_target(expr: str) -> Target:
    """``k_over_k0@1psi=1.3+-0.03``, ``R_over_R0@0.4psi>=1.05``, ``k0_N_per_mm=0.1:0.2``:
    a quantity (:data:`QUANTITIES`), ``@`` a pressure with its unit (kPa, psi, MPa, Pa)
    where the quantity needs one, then ``=value+-tolerance``, ``=low:high``,
    ``>=value`` or ``<=value``."""
    m = _TARGET.match(expr)
    if m is None:
        raise DesignError(
            f"target {expr!r}: expected QUANTITY[@PRESSURE UNIT](=V+-TOL | =LO:HI | >=V | "
            "<=V), e.g. k_over_k0@1psi=1.3+-0.03"
        )
    q, op, rhs = m["q"], m["op"], m["rhs"]
    if q not in QUANTITIES:
        raise DesignError(f"target {expr!r}: unknown quantity {q!r}; allowed "
                          f"{', '.join(QUANTITIES)}")  # fmt: skip
    needs, _ = QUANTITIES[q]
    pressure = None
    if m["p"] is not None:
        if not needs:
            raise DesignError(f"target {expr!r}: {q} is at p = 0; it takes no @pressure")
        unit = m["u"].lower()
        if unit not in _PRESSURE_UNITS:
            raise DesignError(f"target {expr!r}: the pressure needs a unit (kPa, psi, MPa "
                              "or Pa), e.g. @1psi")  # fmt: skip
        pressure = _number(m["p"], expr) * _PRESSURE_UNITS[unit]
        if pressure <= 0:
            raise DesignError(f"target {expr!r}: the pressure must be > 0 kPa")
    elif needs:
        raise DesignError(f"target {expr!r}: {q} needs a pressure, e.g. {q}@1psi")
    if op == ">=":
        low, high = _number(rhs, expr), math.inf
    elif op == "<=":
        low, high = -math.inf, _number(rhs, expr)
    elif ":" in rhs:
        lo, hi = (_number(v, expr) for v in rhs.split(":", 1))
        if not lo < hi:
            raise DesignError(f"target {expr!r}: the range needs low < high")
        low, high = lo, hi
    else:
        parts = re.split(r"\+-|\+/-|±", rhs)
        if len(parts) != 2:
            raise DesignError(f"target {expr!r}: give a tolerance (=V+-TOL) or a range "
                              "(=LO:HI)")  # fmt: skip
        value, tol = (_number(v, expr) for v in parts)
        if not tol > 0:
            raise DesignError(f"target {expr!r}: the tolerance must be > 0")
        low, high = value - tol, value + tol
    label = None if m["p"] is None else f"{m['p']}{m['u']}"
    return Target(q, pressure, low, high, expr.strip(), label)


def merge_targets(targets: Sequence[Target]) -> list[Target]:
    """One target per quantity and pressure: two bounds on one quantity
    (``k_over_k0@1psi>=0.8`` and ``k_over_k0@1psi<=1.2``) become their intersection, in
    the place of the first; DesignError if they leave no value."""
    merged: list[Target] = []
    for t in targets:
        for i, kept in enumerate(merged):
            if kept.same_quantity(t):
                low, high = max(kept.low, t.low), min(kept.high, t.high)
                if not low <= high:
                    raise DesignError(
                        f"targets {kept.text!r} and {t.text!r} contradict: no {t.quantity} "
                        "meets both"
                    )
                merged[i] = replace(kept, low=low, high=high, text=f"{kept.text} and {t.text}")
                break
        else:
            merged.append(t)
    return merged


# -- the design question ----------------------------------------------------------------------


@dataclass(frozen=True)
class Fabrication:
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
    verification: dict | None = None  # the full model's result (a study case's)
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

    def __init__(self, surrogate: Surrogate, kind: str, targets: Sequence[Target],
                 fixes: dict[str, float] | None = None,
                 bounds: dict[str, tuple[float, float]] | None = None,
                 fabrication: Fabrication | None = None):  # fmt: skip
        if not targets:
            raise DesignError("no targets: give at least one --target")
        self.surrogate, self.kind, self.targets = surrogate, kind, merge_targets(targets)
        self.fab = fabrication or Fabrication()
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

    def predict(self, target: Target, x: np.ndarray, t: np.ndarray):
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


INFEASIBLE = 1e30  # the search's objective where a design makes no particle


def search(problem: Problem, n: int = 5, seed: int = 0, round_: int = 1) -> list[Candidate]:
    """The ``n`` best distinct designs, best first (module docstring): differential
    evolution for the best, a Sobol sample of 4096 points polished locally for the
    runners-up (distinct: at least 0.1 apart in the unit cube of the free ratios; the same
    shape at another t is the same design)."""
    from threadpoolctl import threadpool_limits

    # the GPs' small triangular solves: BLAS threads only cost (15x on a busy 2-core box)
    with threadpool_limits(1, user_api="blas"):
        return _search(problem, n, seed, round_)


def _search(problem: Problem, n: int, seed: int, round_: int) -> list[Candidate]:
    from scipy.optimize import differential_evolution, minimize
    from scipy.stats import qmc

    d = len(problem.free)
    if d == 0:
        return [problem.candidate(np.zeros((1, 0)), round_)]

    def objective(u):
        value = -problem.log_probability(np.atleast_2d(u))
        return np.where(np.isfinite(value), np.minimum(value, 0.1 * INFEASIBLE), INFEASIBLE)

    def vectorised(u_t):  # differential_evolution's vectorized layout: (d, S)
        return objective(u_t.T)

    best = differential_evolution(vectorised, [(0.0, 1.0)] * d, seed=seed, maxiter=200,
                                  popsize=20, tol=1e-8, polish=False, vectorized=True,
                                  updating="deferred")  # fmt: skip
    starts = qmc.Sobol(d, scramble=True, seed=seed).random_base2(12)
    values = objective(starts)
    shape = [i for i, name in enumerate(problem.free) if name != "t"] or list(range(d))

    def distinct(u, others):  # apart in shape: a design scaled is the same design
        return all(np.linalg.norm(u[shape] - v[shape]) >= 0.1 for v in others)

    chosen = [np.asarray(best.x)]
    for i in np.argsort(values):
        if len(chosen) >= 2 * n or values[i] >= INFEASIBLE:
            break
        if distinct(starts[i], chosen):
            chosen.append(starts[i])
    step = 1e-6

    def value_and_gradient(u):  # one batch per iteration: u and its d steps
        ahead = np.minimum(u + step, 1.0)  # a forward step that stays in the box,
        forward = ahead > u  # or at its upper bound a backward one
        points = np.tile(u, (d, 1))
        np.fill_diagonal(points, np.where(forward, ahead, u - step))
        f = objective(np.vstack([u, points]))
        return float(f[0]), (f[1:] - f[0]) / np.where(forward, ahead - u, -step)

    polished = []
    for u0 in chosen:
        res = minimize(value_and_gradient, u0, jac=True, method="L-BFGS-B",
                       bounds=[(0.0, 1.0)] * d, options={"maxiter": 200})  # fmt: skip
        u = res.x if res.fun <= float(objective(u0)[0]) else u0
        polished.append((float(objective(u)[0]), u))
    polished.sort(key=lambda item: item[0])
    out: list[np.ndarray] = []
    for value, u in polished:
        if value >= INFEASIBLE or not distinct(u, out):
            continue
        if problem.feasible(*problem.decode(u[None, :]), full=True)[0]:
            out.append(u)
        if len(out) == n:
            break
    if not out:
        raise DesignError("no design within the bounds and fabrication limits makes a "
                          "particle: widen --bounds or the walls")  # fmt: skip
    return [problem.candidate(u[None, :], round_) for u in out]


# -- the atlas and the full model ---------------------------------------------------------------


def shipped_atlas(kind: str) -> Path:
    """The folder of the atlas shipped with the package for particle type ``kind``."""
    from importlib.resources import files

    if kind not in RATIOS:
        raise DesignError(f"particle {kind!r}: allowed I or II")
    return Path(str(files("inflatables.design") / "atlases" / kind))


def load_atlas(kind: str, folder: Path | None = None) -> Surrogate:
    """The surrogate of an atlas folder (``inflatables sweep``'s output; default: the
    shipped one), checked to be of particle type ``kind``."""
    folder = shipped_atlas(kind) if folder is None else Path(folder)
    path = folder / "surrogate.json"
    if not path.is_file():
        raise DesignError(f"atlas {folder}: no surrogate.json (make one with "
                          f"`inflatables sweep --particle {kind} --out {folder}`)")  # fmt: skip
    try:
        surrogate = Surrogate.load(path)
    except ValueError as exc:
        raise DesignError(f"atlas {folder}: {exc}") from None
    found = surrogate.info.get("particle")
    if found != kind:
        raise DesignError(f"atlas {folder}: made for type {found} particles, not type {kind}")
    surrogate.error_floor = _cross_validated_error(folder, surrogate)
    return surrogate


#: An atlas of fewer designs than this is too small to trust (:func:`atlas_warning`); the
#: shipped ones hold 384 (type I) and 468 (type II).
MIN_ATLAS_DESIGNS = 32


def _cross_validated_error(folder: Path, surrogate: Surrogate) -> dict[str, float]:
    """The atlas's k-fold RMS error per quantity: its ``cross_validation.csv`` (written
    by ``inflatables sweep``), or measured now for an atlas without one (5-fold; seconds
    for an atlas small enough to need it, skipped above 128 designs)."""
    import csv

    path = folder / "cross_validation.csv"
    if path.is_file():
        try:
            with open(path, newline="") as fh:
                rows = list(csv.DictReader(fh))
            out = {r["quantity"]: float(r["rms"]) for r in rows}
        except (OSError, KeyError, TypeError, ValueError):
            raise DesignError(f"atlas {folder}: cross_validation.csv is not readable") from None
        if not all(math.isfinite(v) and v >= 0 for v in out.values()):
            raise DesignError(f"atlas {folder}: cross_validation.csv holds an RMS error that "
                              "is not a finite number >= 0")  # fmt: skip
        return out
    if len(surrogate.x) > 128:
        return {}
    return {q: e["rms"] for q, e in surrogate.cross_validate(5).items()}


def atlas_warning(surrogate: Surrogate, folder: Path | None = None) -> str | None:
    """A warning for an atlas too small to trust (fewer than :data:`MIN_ATLAS_DESIGNS`
    designs), naming its largest cross-validated error of k/k0; None otherwise."""
    n = len(surrogate.x)
    if n >= MIN_ATLAS_DESIGNS:
        return None
    where = f"atlas {folder}" if folder is not None else "the atlas"
    ratios = {q: e for q, e in surrogate.error_floor.items() if q.startswith("k_over_k0@")}
    worst = max(ratios.items(), key=lambda item: item[1], default=None)
    said = (f"; its cross-validated RMS error of {worst[0]} kPa is {worst[1]:.3g}, and "
            "every band is widened to at least that error" if worst else "")
    return (f"{where} holds only {n} designs, too few to trust (at least "
            f"{MIN_ATLAS_DESIGNS}; the shipped atlases hold 384 and 468){said}; sweep more "
            "designs (inflatables sweep --n)")


def atlas_model(surrogate: Surrogate):
    """The particle model the atlas was made with (the verification's model)."""
    import json

    from ..models.continuum import ContinuumModel

    model = ContinuumModel()
    described = json.loads(json.dumps(model.describe(), default=str))
    if surrogate.info.get("model") != described:
        raise DesignError("the atlas was made with a model other than the default continuum "
                          "reading; verification needs the same model (sweep again with "
                          "this version)")  # fmt: skip
    return model


def verification_case(problem: Problem, candidate: Candidate):
    """The full model's case of a candidate: its particle at its own t, the atlas's
    model, pressures (with the targets' own) and mesh (a multiple of t), compressed by
    the scaled protocol."""
    from ..studies.runner import Case

    info = problem.surrogate.info
    pressures = [float(p) for p in info.get("pressures_kPa", [0.0, *problem.pressures])]
    for target in problem.targets:  # the targets' own pressures, where the atlas has none
        at = target.pressure_kpa
        if at is not None and not np.isclose(pressures, at, rtol=1e-5).any():
            pressures.append(at)
    pressures.sort()
    space = DesignSpace(problem.kind, thickness=candidate.thickness)
    particle = space.particle(candidate.ratios)
    t = candidate.thickness
    return Case(particle, atlas_model(problem.surrogate), tuple(pressures),
                mesh_size=float(info.get("mesh_per_t", 1.0)) * t,
                protocol=scaled_protocol(t), label=f"candidate t = {t:.3g} mm")  # fmt: skip


def _curve(result: dict):
    """A full-model result's p (kPa), k (N/mm), R (mm) and its wall t (mm), or None where
    it holds no result."""
    table = result.get("table") if "failed" not in result else None
    if not table:
        return None
    p, k, radius = (np.asarray(table[c], dtype=float)
                    for c in ("pressure_kPa", "k_N_per_mm", "radius_mm"))  # fmt: skip
    return p, k, radius, float(result["inputs"]["particle"]["thickness_mm"])


def verified_values(problem: Problem, result: dict) -> dict[str, float]:
    """Each target's quantity from a full-model result (NaN where it holds no result)."""
    out = {t.key: math.nan for t in problem.targets}
    curve = _curve(result)
    if curve is None:
        return out
    p, k, radius, t = curve
    for target in problem.targets:
        q, at = target.quantity, target.pressure_kpa
        if at is None:
            out[target.key] = float(k[0] if q == "k0_N_per_mm" else k[0] / t)
            continue
        i = np.flatnonzero(np.isclose(p, at, rtol=1e-5, atol=1e-12))
        if i.size == 0:
            continue  # not held
        j = int(i[0])
        out[target.key] = float({"k_over_k0": k[j] / k[0], "R_over_R0": radius[j] / radius[0],
                                 "k_N_per_mm": k[j], "R_mm": radius[j]}[q])  # fmt: skip
    return out


def with_design(surrogate: Surrogate, ratios: dict[str, float], result: dict) -> Surrogate:
    """The surrogate with one more training design (a verification's full-model result),
    refitted with its hyperparameters and its near-limit calibration kept."""
    curve = _curve(result)
    if curve is None:
        return surrogate
    p, k, radius, t = curve
    row = {q: math.nan for q in surrogate.quantities}
    row["k0_over_t"] = float(k[0] / t)
    row["p_max"] = float(p.max())
    for q in surrogate.quantities:
        if "@" not in q:
            continue
        base, at = q.split("@")
        i = np.flatnonzero(np.isclose(p, float(at), rtol=1e-5))  # keys: 6 digits
        if i.size:
            j = int(i[0])
            row[q] = float(k[j] / k[0] if base == "k_over_k0" else radius[j] / radius[0])
    x = np.vstack([surrogate.x, [[ratios[n] for n in surrogate.names]]])
    values = {q: np.append(v, row[q]) for q, v in surrogate.values.items()}
    return Surrogate(dict(surrogate.bounds), x, values, dict(surrogate.info),
                     dict(surrogate.thetas), surrogate.recipe,
                     near_limit=dict(surrogate.near_limit))  # fmt: skip


@dataclass
class DesignResult:
    """The ranked candidates (last round's search, best first), every full-model run
    (``verifications``: candidate, round), the surrogate as refined, and the timings."""

    candidates: list[Candidate]
    verifications: list[Candidate]
    surrogate: Surrogate
    rounds: list[str]
    search_time_s: float
    verify_time_s: float
    reachable: bool  # whether the best candidate's prediction meets every target


def predicted_meets(problem: Problem, candidate: Candidate) -> bool:
    return all(t.met(candidate.predicted[t.key]) for t in problem.targets)


def design(problem: Problem, verify: int = 2, rounds: int = 3, n: int = 5,
           cache: Path | None = None, jobs: int = 1, seed: int = 0,
           progress: bool = False) -> DesignResult:  # fmt: skip
    """Search, verify the ``verify`` best with the full model, and where a verification
    misses the prediction (by more than twice the surrogate's std, or a target the
    prediction met and the full model does not), add it to the surrogate and search
    again, at most ``rounds`` rounds (module docstring)."""
    import tempfile

    from ..studies.runner import run_study

    log: list[str] = []
    verifications: list[Candidate] = []
    search_time = verify_time = 0.0
    candidates: list[Candidate] = []
    for round_ in range(1, max(rounds, 1) + 1):
        start = time.perf_counter()
        candidates = search(problem, n, seed, round_)
        search_time += time.perf_counter() - start
        if verify <= 0:
            log.append(f"round {round_}: searched the atlas ({len(candidates)} candidates); "
                       "not verified")  # fmt: skip
            break
        start = time.perf_counter()
        chosen = candidates[:verify]
        cases = [verification_case(problem, c) for c in chosen]
        with tempfile.TemporaryDirectory() as scratch:
            results = run_study(cases, Path(cache or scratch), jobs=jobs, progress=progress)
        verify_time += time.perf_counter() - start
        missed = []
        for c, result in zip(chosen, results, strict=True):
            c.verification = result
            c.verified = verified_values(problem, result)
            verifications.append(c)
            # a miss: off by more than 2 std (a NaN: not held), or a prediction that met a
            # target the full model does not
            off = [t.key for t in problem.targets
                   if not abs(c.verified[t.key] - c.predicted[t.key])
                   <= 2 * c.predicted_std[t.key]
                   or (t.met(c.predicted[t.key]) and not t.met(c.verified[t.key]))]
            if off:
                missed.append((c, off))
        met = sum(all(t.met(c.verified[t.key]) for t in problem.targets) for c in chosen)
        log.append(f"round {round_}: verified {len(chosen)} candidates with the full model "
                   f"({met} meet the targets); {len(missed)} missed the surrogate's "
                   "prediction (by more than 2 std, or a target it said was met)"
                   + (" on " + "; ".join(", ".join(o) for _, o in missed) if missed else ""))
        if not missed or round_ == rounds:
            break
        for c, _ in missed:
            problem.surrogate = with_design(problem.surrogate, c.ratios, c.verification or {})
        log.append(f"round {round_}: added {len(missed)} verified designs to the surrogate "
                   f"({len(problem.surrogate.x)} designs) and searched again")
    done = {(tuple(c.ratios.values()), c.thickness): c for c in verifications}
    for c in candidates:  # a candidate verified in an earlier round keeps its verification
        seen = done.get((tuple(c.ratios.values()), c.thickness))
        if seen is not None and not c.verified:
            c.verified, c.verification = seen.verified, seen.verification
    reachable = bool(candidates) and predicted_meets(problem, candidates[0])
    return DesignResult(candidates, verifications, problem.surrogate, log, search_time,
                        verify_time, reachable)  # fmt: skip
