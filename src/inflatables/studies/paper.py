"""The paper's type I particles and the variables its study and figures share.

Pashine et al., Figs. 4-6: the type I particle H = R = 10 mm, t = 2 mm with the outer
fillet r/t below, the spring network's a, the scaling test's wall thickness t (mm), and
the pressure of the cross-sections and top-1% strain (kPa).
"""

from __future__ import annotations

from ..units import psi_to_kpa

R_OVER_T = (0.0, 0.5, 1.0, 2.0)
SPRING_A = (1.0, 0.33, 0.0)
SCALING_T = (1.0, 1.5, 2.0, 2.5, 3.0, 4.0)
#: The pressure of the paper's cross-sections and top-1% strain vs a (1 psi).
SECTION_KPA = float(psi_to_kpa(1.0))
#: The paper's geometry as written: walls of uniform thickness t.
PAPER_GEOMETRY = {"cavity_corner": "offset"}
