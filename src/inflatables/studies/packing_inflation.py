"""The study ``packing-inflation``: what inflation programs in a granular material of
our particles.

Two type I particles of the paper (H = R = 10 mm, t = 2 mm): r/t = 0, which softens as
it inflates, and r/t = 2, which stiffens (default continuum reading, 2 mm eighth model,
0 to 1 psi in 0.25 psi steps; the cases are the ``fillet-sweep`` study's, so they share
its cache). Each particle's contact law is the linear law of its own k(p) and R(p)
(:func:`~inflatables.packing.contact_law.from_stiffness`: f = 2 k delta); a packing of
``N`` of them (a 50:50 mixture of the particle and the same scaled by 1.4) on LAMMPS is
compressed from phi = 0.84 to 0.88 in 4 steps, over ``SEEDS`` random starts on Dask
(:mod:`inflatables.packing.ensemble`):

- **uniform inflation**: every particle at each pressure; the bulk modulus B = dp /
  d ln(phi) (a line through the steps), the shear modulus G (the steps' mean) and the
  stress at phi = 0.88, against the particle's own k/k0;
- **patterns**: half of the particles at 1 psi and half at 0, as a stripe (x < L/2 of
  the random start) or a checkerboard (4 x 4 cells): B and G against the two uniform
  packings, the stiffness contrast inflation programs.

Moduli are the 2d ones (N/mm) over the particles' height H: kPa. ``--quick``: 0 and 1
psi only, 40 particles, 2 seeds.
"""

from __future__ import annotations

import numpy as np

from ..geometry.particles import TypeI
from ..models.continuum import ContinuumModel
from ..output.report import Section
from ..units import psi_to_kpa
from .registry import Study, StudyReport, StudyRun, register
from .runner import Case

#: Particles per packing, seeds per configuration (full, quick).
N, SEEDS = (200, 40), (4, 2)
#: The compression: phi from START to END in STEPS steps.
START, END, STEPS = 0.84, 0.88, 4
DISPERSITY = 1.4


def packing_cases(quick: bool = False) -> list[Case]:
    psi = (0.0, 1.0) if quick else (0.0, 0.25, 0.5, 0.75, 1.0)
    pressures = tuple(float(p) for p in psi_to_kpa(psi))
    return [
        Case(TypeI.from_ratios(r_over_t=float(rt)), ContinuumModel(), pressures, mesh_size=2.0,
             label=f"r/t={rt:g}", tags=(("r_over_t", float(rt)),))
        for rt in (0.0, 2.0)
    ]  # fmt: skip


def _patterns(n: int, seed: int) -> dict[str, np.ndarray]:
    """Which particles are inflated (bool, N) in each pattern, from their place in the
    random start of ``seed`` (positions as fractions of the box)."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(0, 1, (n, 2))  # random_packing's draw, over the box side
    cells = np.floor(4 * u).astype(int)
    return {"stripe": u[:, 0] < 0.5, "checkerboard": (cells[:, 0] + cells[:, 1]) % 2 == 0}


def write_packing(run: StudyRun) -> StudyReport:
    from ..output.files import write_table
    from ..packing.contact_law import from_stiffness
    from ..packing.ensemble import mean_and_error, run_jobs, write_files
    from ..packing.granular import Compress, read_response
    from ..packing.tables import Kind

    n, seeds = (N[1], SEEDS[1]) if run.quick else (N[0], SEEDS[0])
    protocol = Compress(START, END, STEPS)
    scale = np.where(np.arange(n) % 2 == 0, 1.0, DISPERSITY)
    jobs, labels = [], []
    for case, result in run.ok:
        t = result.table
        assert t is not None
        p = np.asarray(t["pressure_kPa"], dtype=float) * 1e-3
        law = from_stiffness(p, t["k_N_per_mm"], t["radius_mm"], max_indentation=1.0)
        kinds = tuple(Kind(law, float(v), float(s)) for v in p for s in (1.0, DISPERSITY))

        # each configuration: the pressure index of every particle, given the seed
        top = len(p) - 1
        configs = [(f"uniform {v * 1e3:.3g} kPa", lambda s, i=i: np.full(n, i))
                   for i, v in enumerate(p)]  # fmt: skip
        configs += [(name, lambda s, name=name, top=top: np.where(_patterns(n, s)[name], top, 0))
                    for name in ("stripe", "checkerboard")]  # fmt: skip
        for name, level in configs:
            for seed in range(seeds):
                kind_of = 2 * level(seed) + (scale != 1.0)  # kinds: (pressure, scale) pairs
                jobs.append((kinds, kind_of, START, seed, protocol, 1))
                labels.append((case.label, name, seed))
    files = run_jobs(jobs) if jobs else []
    responses: dict[tuple[str, str], list] = {}
    height = {case.label: float(case.particle.height) for case, _ in run.ok}
    for (design, name, seed), got in zip(labels, files, strict=True):
        folder = run.folder / "packings" / design.replace("/", "_") / name.replace(" ", "_")
        write_files(folder / f"seed_{seed}", got)
        responses.setdefault((design, name), []).append(
            read_response(folder / f"seed_{seed}", protocol.shear))
    columns = ("design", "configuration", "seeds", "phi", "stress_kPa", "stress_kPa_error",
               "bulk_modulus_kPa", "bulk_modulus_kPa_error", "shear_modulus_kPa",
               "shear_modulus_kPa_error")  # fmt: skip
    rows: dict[str, list] = {k: [] for k in columns}
    for (design, name), rs in responses.items():
        kpa = 1e3 / height[design]
        rows["design"].append(design)
        rows["configuration"].append(name)
        rows["seeds"].append(len(rs))
        rows["phi"].append(float(np.mean([r.phi[-1] for r in rs])))
        per_seed = {"stress_kPa": [r.pressure[-1] * kpa for r in rs],
                    "bulk_modulus_kPa": [_bulk(r) * kpa for r in rs],
                    "shear_modulus_kPa": [float(np.mean(r.shear_modulus)) * kpa for r in rs]}
        for col, values in per_seed.items():
            mean, error = mean_and_error(values)
            rows[col].append(float(mean))
            rows[col + "_error"].append(float(error))
    write_table(run.folder / "packing_moduli.csv", rows)
    figures = _figures(run, rows)
    text = [f"{'design':8s} {'configuration':20s} {'B (kPa)':>16s} {'G (kPa)':>16s}"]
    for i in range(len(rows["design"])):
        b, be = rows["bulk_modulus_kPa"][i], rows["bulk_modulus_kPa_error"][i]
        g, ge = rows["shear_modulus_kPa"][i], rows["shear_modulus_kPa_error"][i]
        text.append(f"{rows['design'][i]:8s} {rows['configuration'][i]:20s} "
                    f"{b:8.3g} +- {be:<6.2g} {g:8.3g} +- {ge:<6.2g}")  # fmt: skip
    sections = [
        Section("Packings of the particles", (
            f"{n} particles per packing (50:50 with the particle scaled by {DISPERSITY}), "
            f"compressed from phi = {START} to {END} in {STEPS} steps on LAMMPS, {seeds} "
            f"seeds per configuration. B = dp / d ln(phi), the slope of a line through "
            "the steps, G the mean of the steps' shear moduli, the stress at the last step "
            f"(phi = {END}); mean +- standard error over seeds. Each particle's contact law "
            "is the linear law of its own k(p), R(p) (f = 2 k delta)."),
            tables=[("packing_moduli.csv", rows)]),
        Section("Figures", figures=figures),
    ]  # fmt: skip
    return StudyReport(sections, "\n".join(text))


def _bulk(response) -> float:
    """B (N/mm) of one seed's compression: the slope of the 2d pressure against ln(phi),
    a least-squares line through every step (steady where a finite difference between
    two steps would carry each rearrangement)."""
    return float(np.polyfit(np.log(response.phi), response.pressure, 1)[0])


def _figures(run: StudyRun, rows: dict) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    design = np.array(rows["design"])
    config = np.array(rows["configuration"])
    b, be = np.array(rows["bulk_modulus_kPa"]), np.array(rows["bulk_modulus_kPa_error"])
    g, ge = np.array(rows["shear_modulus_kPa"]), np.array(rows["shear_modulus_kPa_error"])
    st, se = np.array(rows["stress_kPa"]), np.array(rows["stress_kPa_error"])
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for k, (case, result) in enumerate(run.ok):
        t = result.table
        assert t is not None
        on = (design == case.label) & np.char.startswith(config.astype(str), "uniform")
        p = np.asarray(t["pressure_kPa"], dtype=float)
        ax.errorbar(p, b[on] / b[on][0], yerr=be[on] / b[on][0], fmt="o-", color=f"C{k}",
                    capsize=2, label=f"{case.label}: packing B / B(0)")  # fmt: skip
        ax.errorbar(p, st[on] / st[on][0], yerr=se[on] / st[on][0], fmt="s:", color=f"C{k}",
                    capsize=2, label=f"{case.label}: stress at phi = {END} / at 0")  # fmt: skip
        ax.plot(p, t["k_over_k0"], "--", color=f"C{k}", label=f"{case.label}: particle k / k0")
    ax.set(xlabel="inflation pressure, every particle (kPa)", ylabel="ratio to p = 0",
           title="Bulk modulus against uniform inflation")  # fmt: skip
    ax.legend(fontsize=7)
    fig.tight_layout()
    uniform = run.folder / "packing_bulk_modulus.png"
    fig.savefig(uniform, dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, values, errors, name in ((axes[0], b, be, "bulk modulus B"),
                                     (axes[1], g, ge, "shear modulus G")):  # fmt: skip
        for k, (case, _) in enumerate(run.ok):
            on = design == case.label
            names = list(config[on])
            order = [names[0], names[-3], "stripe", "checkerboard"]  # 0, top uniform, patterns
            idx = [names.index(o) for o in order]
            x = np.arange(4) + 0.38 * k
            ax.bar(x, values[on][idx], 0.36, yerr=errors[on][idx], capsize=2, color=f"C{k}",
                   label=case.label)  # fmt: skip
        ax.set_xticks(np.arange(4) + 0.19, ["all 0", "all 1 psi", "stripe", "checker"])
        ax.set(ylabel=f"{name} (kPa)", title=f"{name}: half the particles inflated")
        ax.legend(fontsize=7)
    fig.tight_layout()
    patterns = run.folder / "packing_patterns.png"
    fig.savefig(patterns, dpi=120)
    plt.close(fig)
    return [(uniform, "The packing's bulk modulus against uniform inflation, with each "
             "particle's own k/k0 (dashed)."),
            (patterns, "B and G with half the particles at 1 psi (a stripe, a checkerboard) "
             "against the packings all at 0 and all at 1 psi.")]  # fmt: skip


register(Study(
    "packing-inflation", "Packings of type I particles: the moduli that inflation programs",
    lambda quick, trials: packing_cases(quick), write=write_packing,
    description="packings of r/t = 0 and 2 particles on LAMMPS: B against uniform inflation, "
    "a stripe and a checkerboard",
))  # fmt: skip
