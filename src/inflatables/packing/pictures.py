"""Pictures of a packing: the particles coloured by pressure and the force chains (a line
between the centres of every contact, its width proportional to the force), and an
animation of a protocol's states (GIF)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _axes(ax, packing, discs, forces=None) -> None:
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle

    pressures = np.array([packing.kinds[k].pressure for k in packing.kind_of]) * 1e3
    L = discs.box
    circles, colours = [], []
    for (x, y), d, p in zip(discs.positions, discs.diameters, pressures, strict=True):
        for dx in (-L, 0, L):
            for dy in (-L, 0, L):
                if -d < x + dx < L + d and -d < y + dy < L + d:
                    circles.append(Circle((x + dx, y + dy), d / 2))
                    colours.append(p)
    patches = PatchCollection(circles, cmap="Blues", edgecolor="0.4", linewidth=0.3)
    patches.set_array(np.asarray(colours))
    top = max(float(pressures.max()), 1e-9)
    patches.set_clim(0.0, 1.6 * top)  # the highest pressure mid-blue: chains stand out
    ax.add_collection(patches)
    if forces is not None:
        i, j, f = forces
        if len(i):
            a, b = discs.positions[i], discs.positions[j]
            dr = b - a
            dr -= np.round(dr / L) * L
            segments = np.stack([a, a + dr], axis=1)
            width = 0.3 + 3.0 * f / max(float(f.max()), 1e-30)
            ax.add_collection(LineCollection(list(segments), linewidths=width, colors="#c0392b"))
    ax.set_xlim(0, L)
    ax.set_ylim(0, L)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")


def draw_packing(path: Path, packing, discs, forces, title: str) -> None:
    """``path`` (PNG): the packing and its force chains."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 6))
    _axes(ax, packing, discs, forces)
    ax.set_title(f"{title}\nred: contact forces (width by force); blue: pressure", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def animate(path: Path, packing, states, fps: int = 3) -> None:
    """``path`` (GIF): one frame per state, with its force chains."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    fig, ax = plt.subplots(figsize=(4.5, 4.5))

    def frame(k: int):
        ax.clear()
        discs = states[k]
        _axes(ax, packing, discs, packing.contact_forces(discs))
        ax.set_title(f"step {k}: phi = {discs.packing_fraction:.3f}", fontsize=9)
        return []

    anim = FuncAnimation(fig, frame, frames=len(states), blit=False)
    anim.save(str(path), writer=PillowWriter(fps=fps))
    plt.close(fig)


def draw_ensemble(path: Path, stats, height: float) -> None:
    """``path`` (PNG): the ensemble's stress, B and G (kPa) per protocol step against the
    mean area fraction, with standard-error bars (:class:`~.ensemble.EnsembleStats`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kpa = 1e3 / height
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    phi = stats.mean["phi"]
    for ax, (key, label) in zip(axes, (("pressure_N_per_mm", "stress p/H (kPa)"),
                                       ("bulk_modulus_N_per_mm", "bulk modulus B (kPa)"),
                                       ("shear_modulus_N_per_mm", "shear modulus G (kPa)")),
                                strict=True):  # fmt: skip
        inflating = stats.inflation > 0
        for on, style, name in ((~inflating, "o-", "compression"),
                                (inflating, "s--", "inflation")):  # fmt: skip
            if on.any() and np.isfinite(stats.mean[key][on]).any():
                ax.errorbar(phi[on], stats.mean[key][on] * kpa, yerr=stats.error[key][on] * kpa,
                            fmt=style, ms=3, capsize=2, label=name)  # fmt: skip
        ax.set(xlabel="area fraction phi (mean)", ylabel=label)
        ax.legend(fontsize=7)
    fig.suptitle(f"{stats.seeds} seeds: mean +- standard error", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
