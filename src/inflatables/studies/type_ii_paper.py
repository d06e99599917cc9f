"""The study ``type-ii-paper``: the paper's type II particles (Figs. 7 and 8).

The type II particles of the authors' label key (label: r/t, Ra/t, R/t, H/t; from
``particle_label-key.txt`` of their data repository), each with the continuum model
(the default reading: Ecoflex 00-50 Yeoh) and the
spring network (a = 0, u_l calibrated to the same small-strain modulus, 87 kPa). The
unscaled particles have R = 20 mm and H = 10 mm, so t = 20 mm / (R/t); N, O and P are A
scaled by 1.25, 1.5 and 2. Pressures 0 to 2.75 psi (the measurements reach 0.7 to 2.75
psi) in 0.25 psi steps; a particle that balloons earlier keeps the pressures it holds.
The mesh size is ``FULL_MESH_MM`` = 2 mm times the scale (one 10-node element through the
2 mm walls of A-G; ``benchmarks/type_ii_convergence.py`` compares A at 1.5 mm), so every
label costs about one type I curve at 1 mm. ``quick`` is a smoke test of the whole study
in a few minutes: ``QUICK_MESH_MM`` = 3 mm times the scale and 0 and 0.25 psi (too coarse
for numbers). The report draws Figs. 7 and 8 and, with ``--experiments``, the measured
curves.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..geometry.particles import TypeII
from ..models.continuum import ContinuumModel
from ..models.network import SpringModel
from ..solvers import SolverOptions
from ..units import psi_to_kpa
from .registry import Study, StudyReport, StudyRun, register, write_summary
from .runner import Case

#: Mesh size (mm) of the unscaled particles in ``type-ii-paper``.
FULL_MESH_MM = 2.0
#: The same for ``--quick``, a smoke test of the whole study (a few minutes on 2 cores; too
#: coarse for numbers: one 10-node element through walls of 1 to 4 mm).
QUICK_MESH_MM = 3.0
#: label: (r/t, Ra/t, R/t, H/t, scale)
TYPE_II_LABELS = {
    "A": (1.5, 6, 10, 5, 1.0),
    "B": (1.5, 5, 10, 5, 1.0),
    "C": (1.5, 4, 10, 5, 1.0),
    "D": (1.5, 3, 10, 5, 1.0),
    "E": (1.0, 6, 10, 5, 1.0),
    "F": (0.5, 6, 10, 5, 1.0),
    "G": (0.1, 6, 10, 5, 1.0),
    "K": (3.0, 12, 20, 10, 1.0),
    "L": (1.0, 4, 6.67, 3.335, 1.0),
    "M": (0.75, 3, 5, 2.5, 1.0),
    "N": (1.5, 6, 10, 5, 1.25),
    "O": (1.5, 6, 10, 5, 1.5),
    "P": (1.5, 6, 10, 5, 2.0),
}


def type_ii_particle(label: str) -> TypeII:
    """The particle of a label (lengths in mm: R = 20 mm x scale, t = R / (R/t))."""
    rt, rat, Rt, ht, scale = TYPE_II_LABELS[label]
    return TypeII.from_ratios(
        r_over_t=rt, Ra_over_t=rat, R_over_t=Rt, h_over_t=ht, thickness=20.0 * scale / Rt
    )


def type_ii_paper(quick: bool = False) -> list[Case]:
    psi = np.array([0.0, 0.25]) if quick else np.arange(0.0, 2.751, 0.25)
    pressures = tuple(float(p) for p in psi_to_kpa(psi))
    mesh = QUICK_MESH_MM if quick else FULL_MESH_MM
    continuum = ContinuumModel()
    # The network is calibrated to the same small-strain modulus as the continuum's
    # material (u_l from E, so the result does not depend on the mesh size).
    springs = SpringModel(a=0.0, youngs_modulus=continuum.material.youngs_modulus)
    # The network's force tolerance is 1e-10 u_l/<l0> (the paper's 1e-12 sits at the
    # round-off floor of the larger particles: N, O, P stalled at 3e-14 N).
    models = (
        ("continuum", continuum, SolverOptions()),
        ("springs", springs, SolverOptions(force_tol=1e-10)),
    )
    return [
        Case(type_ii_particle(label), model, pressures, mesh_size=mesh * TYPE_II_LABELS[label][4],
             solver=solver, label=f"{label} {name}")
        for label in TYPE_II_LABELS for name, model, solver in models
    ]  # fmt: skip


def measurements(path: Path) -> dict:
    """The measured type II curves by label; the data's label key must agree with ours."""
    from ..measured.authors import DataError, load_type_ii

    key, curves = load_type_ii(Path(path))
    for label, k in key.items():
        ours = TYPE_II_LABELS.get(label)
        if ours and not np.allclose(ours[:4], (k.r_over_t, k.Ra_over_t, k.R_over_t, k.h_over_t),
                                    rtol=1e-3):  # fmt: skip
            raise DataError(f"{path}: label {label} has ratios {k} in the data, {ours[:4]} here")
    return curves


def write(run: StudyRun) -> StudyReport:
    """The summary tables, and Figs. 7 and 8 (with the measured curves where given)."""
    from .paper_figures import fig_type_ii

    results = [r for _, r in run.ok]
    figures = [
        (fig_type_ii(results, run.measured, "k_over_k0", run.folder / "fig7_k_over_k0"),
         "k/k0 vs p, grouped as the paper's Fig. 7."),
        (fig_type_ii(results, run.measured, "radius_ratio", run.folder / "fig8_radius"),
         "R(p)/R vs p (outer radius), grouped as the paper's Fig. 8 (Appendix A)."),
    ]  # fmt: skip
    return write_summary(run, figures)


register(Study(
    "type-ii-paper", "Study type-ii-paper", lambda quick, trials: type_ii_paper(quick),
    write=write, measurements=measurements,
    description="the 13 labelled type II particles with the continuum model and the spring "
    "network (Figs. 7 and 8)",
))  # fmt: skip
