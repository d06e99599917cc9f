"""Homogeneous tests of an incompressible hyperelastic law, in closed form.

The three load cases of a materials tester (ASTM D412 strips, pure-shear strips, bubble
or biaxial tests), each a principal stretch lambda along the loading direction:

- ``uniaxial``: stretches (lambda, lambda^-1/2, lambda^-1/2);
- ``planar`` (pure shear): (lambda, 1, 1/lambda), the width held;
- ``equibiaxial``: (lambda, lambda, lambda^-2).

With the faces normal to the last stretch free of traction, the Cauchy stress along the
loading direction is sigma_1 - sigma_f with, for the invariant form of a law,
sigma_i = 2 (lambda_i^2 W1 - lambda_i^-2 W2) - p, and for the stretch form
sigma_i = lambda_i w'(lambda_i) - p. The nominal (engineering) stress, force per
undeformed area, is P = sigma_1 / lambda. The laws are those of :mod:`inflatables.materials.laws`
(their isochoric invariants equal the full ones here: J = 1). Stresses in MPa.

:func:`stability` is the check ABAQUS' "evaluate" makes (Drucker stability of the three
load cases): the tangent dP/dlambda of every case must stay positive for stretches from
1 / ``max_stretch`` (compression; for the equibiaxial case lambda^-2 is then the
uniaxial compression stretch) to ``max_stretch``. A fitted law can fail it outside the
range of its data (a Yeoh or Ogden fit with a negative term), which makes a simulation
meet a material instability rather than a particle's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .laws import Law, get_law
from .material import Material

#: The load cases (see the module docstring).
MODES = ("uniaxial", "planar", "equibiaxial")


def stretches(mode: str, stretch: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The principal stretches (loading, held/lateral, free) of load case ``mode``."""
    lam = np.asarray(stretch, dtype=float)
    if mode == "uniaxial":
        return lam, lam**-0.5, lam**-0.5
    if mode == "planar":
        return lam, np.ones_like(lam), 1.0 / lam
    if mode == "equibiaxial":
        return lam, lam, lam**-2.0
    raise ValueError(f"mode = {mode!r}: allowed values are {', '.join(MODES)}")


def nominal_stress(
    law: str | Law, constants: tuple[float, ...], mode: str, stretch: np.ndarray
) -> np.ndarray:
    """Nominal stress P (MPa) along the loading direction at each ``stretch`` (-)."""
    definition = get_law(law) if isinstance(law, str) else law
    lam = np.asarray(stretch, dtype=float)
    if np.any(~np.isfinite(lam)) or np.any(lam <= 0):
        raise ValueError("stretch: must be finite and > 0")
    l1, l2, l3 = stretches(mode, lam)
    if definition.kind == "invariants":
        i1 = l1**2 + l2**2 + l3**2
        i2 = (l1 * l2) ** 2 + (l2 * l3) ** 2 + (l3 * l1) ** 2
        d = definition.function(i1, i2, *constants)
        w1 = np.broadcast_to(np.asarray(d.W1, dtype=float), lam.shape)
        w2 = np.broadcast_to(np.asarray(d.W2, dtype=float), lam.shape)
        sigma = 2.0 * ((l1**2 - l3**2) * w1 - (l1**-2.0 - l3**-2.0) * w2)
    else:
        d1 = definition.function(l1, *constants)
        d3 = definition.function(l3, *constants)
        sigma = l1 * d1.dw - l3 * d3.dw
    return np.asarray(sigma / lam, dtype=float)


def tangent(
    law: str | Law, constants: tuple[float, ...], mode: str, stretch: np.ndarray
) -> np.ndarray:
    """dP/dlambda (MPa) at each stretch, by a central difference of the closed form
    (relative step 1e-6: about 1e-9 relative error, ample for a sign)."""
    lam = np.asarray(stretch, dtype=float)
    h = 1e-6 * lam
    up = nominal_stress(law, constants, mode, lam + h)
    down = nominal_stress(law, constants, mode, lam - h)
    return np.asarray((up - down) / (2 * h))


@dataclass(frozen=True)
class Stability:
    """Outcome of :func:`stability`: per load case, the stretch interval around 1 in
    which dP/dlambda > 0 (``limits``), searched within [1/max_stretch, max_stretch]."""

    max_stretch: float
    limits: dict[str, tuple[float, float]]  # mode -> (lowest, highest) stable stretch

    @property
    def unstable(self) -> dict[str, tuple[float, float]]:
        """The load cases whose stable interval ends inside the searched range."""
        lo, hi = 1.0 / self.max_stretch, self.max_stretch
        return {
            m: (a, b) for m, (a, b) in self.limits.items()
            if a > lo * (1 + 1e-9) or b < hi * (1 - 1e-9)
        }  # fmt: skip

    @property
    def stable(self) -> bool:
        return not self.unstable

    def text(self) -> str:
        span = f"stretches {1 / self.max_stretch:.3g} to {self.max_stretch:g}"
        if self.stable:
            return f"stable (dP/dlambda > 0 in uniaxial, planar and equibiaxial, {span})"
        where = "; ".join(
            f"{mode} only from lambda = {lo:.3g} to {hi:.3g}"
            for mode, (lo, hi) in self.unstable.items()
        )
        return f"UNSTABLE within {span}: dP/dlambda > 0 {where}"


def stability(
    law: str | Law, constants: tuple[float, ...], max_stretch: float = 3.0, points: int = 400
) -> Stability:
    """Drucker stability of the three load cases for stretches in [1/max_stretch,
    max_stretch] (see the module docstring), on ``points`` stretches per side of 1."""
    if not (np.isfinite(max_stretch) and max_stretch > 1):
        raise ValueError(f"max_stretch = {max_stretch!r}: must be > 1")
    up = np.geomspace(1.0, max_stretch, points + 1)[1:]
    down = 1.0 / up
    limits = {}
    for mode in MODES:
        ends = []
        for side in (down, up):
            bad = np.flatnonzero(~(tangent(law, constants, mode, side) > 0))
            # the last stable stretch before the first unstable one (1 if none is stable)
            ends.append(side[-1] if bad.size == 0 else (side[bad[0] - 1] if bad[0] else 1.0))
        limits[mode] = (float(ends[0]), float(ends[1]))
    return Stability(float(max_stretch), limits)


def uniaxial_nominal_stress(material: Material, stretch: float) -> float:
    """Nominal (first Piola) stress along the stretch of incompressible uniaxial tension
    (MPa), from the material's law."""
    return material.definition.uniaxial_nominal_stress(tuple(material.constants), stretch)
