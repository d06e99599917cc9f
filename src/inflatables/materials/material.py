"""Materials of the continuum model: a law from :mod:`inflatables.materials.laws`, its constants and
the bulk-modulus ratio, plus the named presets (material files shipped with the package,
each with its source and uncertainty band).

Constants are in the law's units (MPa for moduli, ``-`` for exponents); the CLI reads
moduli in kPa (:mod:`inflatables.units`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .laws import Law, get_law


@dataclass(frozen=True)
class Material:
    """A hyperelastic law with its constants and the bulk-modulus ratio K / mu.

    ``constants``: in the order of the law's parameters, e.g. (C10,) for neo-Hookean,
    (C10, C01) for Mooney-Rivlin, (C10, C20, C30) for Yeoh (MPa). ``kappa_ratio`` = K / mu
    (default 1000, i.e. nu = 0.4995).
    """

    law: str = "neo-hookean"
    constants: tuple[float, ...] = (0.03,)
    kappa_ratio: float = 1000.0
    source: str = ""

    def __post_init__(self) -> None:
        get_law(self.law).check(tuple(self.constants))
        if not self.shear_modulus > 0:
            raise ValueError(
                f"constants = {self.constants!r} MPa: the small-strain shear modulus "
                f"mu = {self.shear_modulus:g} MPa must be > 0"
            )
        if not (np.isfinite(self.kappa_ratio) and self.kappa_ratio > 0):
            raise ValueError(f"kappa_ratio = {self.kappa_ratio!r}: K / mu must be > 0")

    @property
    def definition(self) -> Law:
        """The registered law."""
        return get_law(self.law)

    @property
    def shear_modulus(self) -> float:
        """Small-strain shear modulus mu (MPa), derived from the law."""
        return self.definition.shear_modulus(tuple(self.constants))

    @property
    def bulk_modulus(self) -> float:
        return self.kappa_ratio * self.shear_modulus

    @property
    def youngs_modulus(self) -> float:
        """Small-strain Young's modulus 9 K mu / (3 K + mu) (MPa); 3 mu if incompressible."""
        k, mu = self.bulk_modulus, self.shear_modulus
        return 9 * k * mu / (3 * k + mu)
