"""The registry of hyperelastic material laws: one small function per law.

A law is the isochoric strain energy W of a nearly incompressible solid (the volumetric
part is the element's, see :mod:`inflatables.terms.hyperelastic`). It is written in one
of two forms, and the kernels only ever see the numbers it returns:

- ``kind = "invariants"``: ``function(i1, i2, *constants)`` of the isochoric invariants
  I1bar, I2bar of C (arrays of one shape) returns :class:`InvariantDerivatives`: W and
  its first and second partial derivatives;
- ``kind = "stretches"``: W = sum_a w(lambda_a) over the isochoric principal stretches;
  ``function(stretch, *constants)`` of an array of stretches returns w, w' and w'' at
  each (:class:`StretchDerivatives`).

Constants are in the units the law declares (MPa for moduli, ``-`` for exponents). A law
whose parameter group repeats (Ogden's (mu_i, alpha_i) pairs) sets ``repeat=True`` and
takes any number of groups. The small-strain shear modulus is derived from the function
itself (:meth:`Law.shear_modulus`), never written twice.

Every other module of this folder is a law: it is imported when the package is, and
registers itself with :func:`register`: a new law is one new file here (and its test).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np


class InvariantDerivatives(NamedTuple):
    """W and its partial derivatives in (I1bar, I2bar); arrays or scalars (MPa)."""

    W: np.ndarray | float
    W1: np.ndarray | float
    W2: np.ndarray | float = 0.0
    W11: np.ndarray | float = 0.0
    W12: np.ndarray | float = 0.0
    W22: np.ndarray | float = 0.0


class StretchDerivatives(NamedTuple):
    """w(lambda), w'(lambda) and w''(lambda) at each stretch (MPa)."""

    w: np.ndarray
    dw: np.ndarray
    d2w: np.ndarray


@dataclass(frozen=True)
class Law:
    """A registered law.

    name : the law's name (the CLI's ``--model``).
    kind : ``"invariants"`` or ``"stretches"`` (see the module docstring).
    function : the law itself.
    parameters : names of its constants, in order (one group if ``repeat``).
    units : the unit of each parameter (``"MPa"`` or ``"-"``).
    repeat : whether the parameter group repeats (any number >= 1 of groups).
    formula : W in words, for help texts.
    validate : optional further check of the constants (raises ValueError).
    i1_series : for a law that is a polynomial of I1bar alone, W = sum_n c_n (I1bar - 3)^n:
        its coefficients (c_1, c_2, ...) in MPa for given constants, or None where these
        constants leave that form (Mooney-Rivlin with C01 != 0). The hyperelastic term
        then evaluates W inside its fused kernels (no separate invariants pass, no
        NumPy call per evaluation); ``function`` stays the definition, and a test
        checks that both agree.
    """

    name: str
    kind: Literal["invariants", "stretches"]
    function: Callable
    parameters: tuple[str, ...]
    units: tuple[str, ...]
    repeat: bool = False
    formula: str = ""
    validate: Callable[[tuple[float, ...]], None] | None = None
    i1_series: Callable[[tuple[float, ...]], tuple[float, ...] | None] | None = None

    def constant_names(self, count: int | None = None) -> tuple[str, ...]:
        """Names of the constants (``count`` of them for a repeating group)."""
        if not self.repeat:
            return self.parameters
        groups = max(1, (count or len(self.parameters)) // len(self.parameters))
        return tuple(f"{p}_{i + 1}" for i in range(groups) for p in self.parameters)

    def constant_units(self, count: int | None = None) -> tuple[str, ...]:
        n = len(self.constant_names(count))
        return tuple(self.units[i % len(self.units)] for i in range(n))

    def check(self, constants: tuple[float, ...]) -> None:
        """Raise ValueError unless ``constants`` fit this law (count, finite values)."""
        n, group = len(constants), len(self.parameters)
        ok = (n >= group and n % group == 0) if self.repeat else n == group
        if not ok:
            what = (
                f"groups of {group} ({', '.join(self.parameters)}), at least one"
                if self.repeat
                else f"{group} constant(s) ({', '.join(self.parameters)})"
            )
            raise ValueError(
                f"constants = {tuple(constants)!r}: the {self.name} law takes {what}, in "
                f"{', '.join(sorted(set(self.units)))}"
            )
        if not all(np.isfinite(c) for c in constants):
            raise ValueError(f"constants = {tuple(constants)!r}: must be finite")
        if self.validate is not None:
            self.validate(tuple(constants))

    def shear_modulus(self, constants: tuple[float, ...]) -> float:
        """Small-strain shear modulus mu (MPa), from the law's own derivatives.

        Invariant form: mu = 2 (W1 + W2) at I1bar = I2bar = 3. Stretch form: mu =
        (w''(1) + w'(1)) / 2, from the uniaxial tangent dP/dlambda = 3 mu at lambda = 1.
        """
        if self.kind == "invariants":
            d = self.function(3.0, 3.0, *constants)
            return float(2 * (d.W1 + d.W2))
        d = self.function(np.ones(1), *constants)
        return float((d.d2w[0] + d.dw[0]) / 2)

    def uniaxial_nominal_stress(self, constants: tuple[float, ...], stretch: float) -> float:
        """Incompressible uniaxial nominal stress at ``stretch`` (MPa), from the law.

        Invariant form: P = 2 (l - l^-2) (W1 + W2 / l) at I1 = l^2 + 2/l, I2 = 2l + l^-2.
        Stretch form: P = w'(l) - l^(-3/2) w'(l^(-1/2)) (lateral stretches l^(-1/2)).
        """
        lam = float(stretch)
        if self.kind == "invariants":
            d = self.function(lam**2 + 2 / lam, 2 * lam + lam**-2, *constants)
            return float(2 * (lam - lam**-2) * (d.W1 + d.W2 / lam))
        d = self.function(np.array([lam, lam**-0.5]), *constants)
        return float(d.dw[0] - lam**-1.5 * d.dw[1])


#: name -> Law; filled by the modules of this package.
LAWS: dict[str, Law] = {}


def register(law: Law) -> Law:
    """Add ``law`` to :data:`LAWS` (names are unique)."""
    if law.name in LAWS and LAWS[law.name] is not law:
        raise ValueError(f"a law named {law.name!r} is already registered")
    if law.kind not in ("invariants", "stretches"):
        raise ValueError(f"law {law.name!r}: kind must be 'invariants' or 'stretches'")
    if len(law.units) != len(law.parameters):
        raise ValueError(f"law {law.name!r}: one unit per parameter")
    LAWS[law.name] = law
    return law


def get_law(name: str) -> Law:
    """The registered law ``name``; ValueError naming the allowed values otherwise."""
    try:
        return LAWS[name]
    except KeyError:
        raise ValueError(f"law = {name!r}: allowed values are {', '.join(LAWS)}") from None
