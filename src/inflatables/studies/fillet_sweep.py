"""The study ``fillet-sweep``: where does dk/dp change sign as the corners round?

The type I particle of the paper (H = R = 10 mm, t = 2 mm) with the outer fillet r/t from
0 to 2 in steps of 0.25, the default continuum reading (Ecoflex 00-50 Yeoh, the cavity
corner rounded with r), 0 to 1 psi in 0.25 psi steps on a 2 mm eighth model. The paper
puts the sign change of dk/dp near r/t ~ 0.5; the summary table gives the sign and k/k0
at 1 psi per r/t. ``--quick``: r/t = 0 and 2, 0 and 0.5 psi.
"""

from __future__ import annotations

import numpy as np

from ..geometry.particles import TypeI
from ..models.continuum import ContinuumModel
from ..units import psi_to_kpa
from .registry import Study, register
from .runner import Case


def fillet_sweep(quick: bool = False) -> list[Case]:
    ratios = (0.0, 2.0) if quick else tuple(np.arange(0.0, 2.001, 0.25))
    psi = (0.0, 0.5) if quick else (0.0, 0.25, 0.5, 0.75, 1.0)
    pressures = tuple(float(p) for p in psi_to_kpa(psi))
    return [
        Case(TypeI.from_ratios(r_over_t=float(rt)), ContinuumModel(), pressures, mesh_size=2.0,
             label=f"r/t={rt:g}", tags=(("r_over_t", float(rt)),))
        for rt in ratios
    ]  # fmt: skip


register(Study(
    "fillet-sweep", "Type I particles: the sign of dk/dp against the fillet r/t",
    lambda quick, trials: fillet_sweep(quick),
    description="type I, r/t = 0 to 2, default continuum reading: where dk/dp changes sign",
))  # fmt: skip
