"""What a design must meet: targets on k(p) and R(p) (:class:`DesignTarget`), parsed from
the command line's ``QUANTITY[@PRESSURE]=V+-TOL | =LO:HI | >=V | <=V`` and merged (two
bounds on one quantity at one pressure are their intersection).

Quantities a target can name (``q``, ``q@P`` with P and a unit):

- ``k0_N_per_mm`` (N/mm) and ``k0_over_t_N_per_mm2`` (N/mm^2): k at p = 0;
- ``k_over_k0@P`` and ``R_over_R0@P``: k/k0 and R/R0 at P (the atlas's pressures, or
  linearly between the two that bracket P);
- ``k_N_per_mm@P`` (N/mm) and ``R_mm@P`` (mm): the same as dimensional values.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..moved import renamed
from ..units import psi_to_kpa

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


_PRESSURE_UNITS = {"kpa": 1.0, "psi": float(psi_to_kpa(1.0)), "mpa": 1000.0, "pa": 1e-3}


_TARGET = re.compile(
    r"^\s*(?P<q>[A-Za-z0-9_]+)\s*(?:@\s*(?P<p>[-+0-9.eE]+)\s*(?P<u>[A-Za-z]*))?\s*"
    r"(?P<op>>=|<=|=)\s*(?P<rhs>.+?)\s*$"
)


@dataclass(frozen=True)
class DesignTarget:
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

    def same_quantity(self, other: DesignTarget) -> bool:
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


def parse_target(expr: str) -> DesignTarget:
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
    return DesignTarget(q, pressure, low, high, expr.strip(), label)


def merge_targets(targets: Sequence[DesignTarget]) -> list[DesignTarget]:
    """One target per quantity and pressure: two bounds on one quantity
    (``k_over_k0@1psi>=0.8`` and ``k_over_k0@1psi<=1.2``) become their intersection, in
    the place of the first; DesignError if they leave no value."""
    merged: list[DesignTarget] = []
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


#: the names of 0.6 (deprecated, removed in 0.8)
__getattr__ = renamed(__name__, {"Target": "DesignTarget"})
