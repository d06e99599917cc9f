"""Figures. Nothing is computed here: plots take finished tables."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..units import kpa_to_psi, psi_to_kpa  # noqa: E402

if TYPE_CHECKING:
    from ..studies.result import CaseResult


def _pressure_axis(ax) -> None:
    """The pressure axis: kPa below, psi on top."""
    ax.set_xlabel("inflation pressure p (kPa)")
    top = ax.secondary_xaxis("top", functions=(kpa_to_psi, psi_to_kpa))
    top.set_xlabel("p (psi)")


def error_bar_caption(n: int, what: str) -> str:
    """What the error bars of ``n`` repeats (mesh realisations or tests) stand for."""
    if n < 2:
        return f"no error bars: one {what}"
    at_least = "at least " if what == "test" else ""
    return f"error bars: standard deviation over {at_least}{n} {what}s"


def plot_stiffness(
    table: dict[str, np.ndarray], path: Path, title: str = "", errors: str = "mesh realisation"
) -> None:
    """k/k0 vs p (kPa, psi on the top axis) with standard-deviation error bars, and k(p)."""
    p = np.asarray(table["pressure_kPa"])
    fig, (ax, ax_k) = plt.subplots(1, 2, figsize=(9, 3.8), constrained_layout=True)
    ax.errorbar(p, table["k_over_k0"], yerr=table["k_over_k0_std"], marker="o", capsize=3)
    ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
    _pressure_axis(ax)
    ax.set_ylabel("k / k0")
    ax_k.errorbar(
        p, table["k_N_per_mm"], yerr=table["k_std_N_per_mm"], marker="s", capsize=3, color="C1"
    )
    ax_k.set_xlabel("inflation pressure p (kPa)")
    ax_k.set_ylabel("compressive stiffness k (N/mm)")
    n = int(np.asarray(table.get("trials", [1])).min())
    what = "mesh realisation" if errors == "mesh realisation" else "test"
    bars = (
        f"no error bars: one {what}"
        if n < 2
        else f"error bars: standard deviation over "
        f"{'at least ' if what == 'test' else ''}{n} {what}s"
    )
    fig.suptitle((title + "\n" if title else "") + bars, fontsize=9)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_section(
    polygons, values, path: Path, axes=(0, 2), mirror=(False, False), title: str = "",
    label: str = "maximum principal strain  $\\lambda_1 - 1$ (nominal)",
) -> None:  # fmt: skip
    """Filled polygons of a cross-section (mm) coloured by ``values``.

    ``axes`` picks the in-plane coordinates (default x horizontal, z vertical);
    ``mirror`` reflects the polygons in each of them too, to show a whole particle from a
    symmetry-reduced model.
    """
    from matplotlib.collections import PolyCollection

    verts, vals = [], []
    for sx in (1, -1) if mirror[0] else (1,):
        for sy in (1, -1) if mirror[1] else (1,):
            for poly, v in zip(polygons, values, strict=True):
                verts.append(np.c_[sx * poly[:, axes[0]], sy * poly[:, axes[1]]])
                vals.append(v)
    fig, ax = plt.subplots(figsize=(6.4, 4.0), constrained_layout=True)
    coll = PolyCollection(verts, array=np.asarray(vals), cmap="viridis", edgecolors="face",
                          linewidths=0.2)  # fmt: skip
    ax.add_collection(coll)
    ax.autoscale_view()
    ax.set_aspect("equal")
    names = "xyz"
    ax.set_xlabel(f"{names[axes[0]]} (mm)")
    ax.set_ylabel(f"{names[axes[1]]} (mm)")
    fig.colorbar(coll, ax=ax, label=label, shrink=0.85)
    if title:
        ax.set_title(title, fontsize=9)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_study(results: list[CaseResult], path: Path, column: str, label: str) -> None:
    """One curve per case of a study: ``column`` of each case's table vs p (kPa)."""
    fig, ax = plt.subplots(figsize=(7.5, 4.5), constrained_layout=True)
    styles: dict[str, tuple] = {}
    only_springs = all(r.label.endswith(" springs") for r in results)
    for r in results:
        name, _, model = r.label.partition(" ")
        color = styles.setdefault(name, plt.cm.tab20(len(styles) % 20))
        ax.plot(r.pressures_kpa, r.column(column), marker="o", ms=3, color=color,
                ls="-" if model != "springs" else "--",
                label=name if model != "springs" or only_springs else None)  # fmt: skip
    ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
    _pressure_axis(ax)
    ax.set_ylabel(label)
    ax.legend(ncol=2, fontsize=7, title="solid: continuum, dashed: springs", title_fontsize=7)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_material_fit(
    curves: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
    path: Path,
    title: str = "",
) -> None:
    """Measured nominal stress (points) and the fitted law (line) per load case, in kPa.

    ``curves``: mode -> (measured stretch, measured stress, model stretch, model stress),
    stresses in kPa."""
    fig, ax = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
    for i, (mode, (lam, stress, lam_fit, stress_fit)) in enumerate(curves.items()):
        ax.plot(lam, stress, "o", ms=4, mfc="none", color=f"C{i}", label=f"{mode} (data)")
        ax.plot(lam_fit, stress_fit, "-", color=f"C{i}", label=f"{mode} (fit)")
    ax.axhline(0.0, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("stretch lambda (-)")
    ax.set_ylabel("nominal stress (kPa)")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_calibration(curves: dict[str, np.ndarray], path: Path, title: str = "") -> None:
    """Measured k(p) with its standard deviation, and the model before and after the fit."""
    p = np.asarray(curves["pressure_kPa"])
    fig, ax = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
    ax.errorbar(p, curves["k_measured_N_per_mm"], yerr=curves["k_std_N_per_mm"], fmt="o",
                color="k", capsize=3, label="measured")  # fmt: skip
    ax.plot(p, curves["k_initial_N_per_mm"], "--", color="0.5", label="model, start")
    ax.plot(p, curves["k_fitted_N_per_mm"], "-", color="C3", label="model, fitted")
    _pressure_axis(ax)
    ax.set_ylabel("compressive stiffness k (N/mm)")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_band(band, path: Path, title: str = "") -> None:
    """k(p) and R(p) with the material's band (shaded), pressures in kPa (psi on top)."""
    p = np.asarray(band.pressure_kpa)
    fig, (ax, ax_r) = plt.subplots(1, 2, figsize=(9, 3.8), constrained_layout=True)
    label = "+-1 std. (material)" if band.kind == "standard error" else "range (material)"
    for a, mid, lo, hi, name, color in (
        (ax, band.k, band.k_low, band.k_high, "compressive stiffness k (N/mm)", "C0"),
        (ax_r, band.radius, band.radius_low, band.radius_high, "radius R (mm)", "C1"),
    ):
        a.fill_between(p, lo, hi, color=color, alpha=0.25, lw=0, label=label)
        a.plot(p, mid, "o-", color=color, ms=4, label="nominal")
        _pressure_axis(a)
        a.set_ylabel(name)
        a.legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_study_bands(bands: dict, path: Path, title: str = "") -> None:
    """k/k0 and R/R0 vs p of a study's cases with the material's band (shaded), one
    colour per case (``bands``: label -> :class:`~inflatables.identify.propagation.Band`)."""
    fig, (ax, ax_r) = plt.subplots(1, 2, figsize=(10, 4.2), constrained_layout=True)
    for i, (label, band) in enumerate(bands.items()):
        color = plt.cm.tab20(i % 20)
        p = np.asarray(band.pressure_kpa)
        for a, mid, lo, hi in (
            (ax, band.k / band.k[0], band.k_over_k0_low, band.k_over_k0_high),
            (ax_r, band.radius / band.radius[0], band.radius_ratio_low, band.radius_ratio_high),
        ):
            a.fill_between(p, lo, hi, color=color, alpha=0.25, lw=0)
            a.plot(p, mid, "o-", ms=3, color=color, label=label)
    for a, name in ((ax, "k / k0"), (ax_r, "R(p) / R")):
        a.axhline(1.0, color="0.6", lw=0.8, ls=":")
        _pressure_axis(a)
        a.set_ylabel(name)
    ax.legend(ncol=2, fontsize=7)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_design(curves: list[dict], targets: list[tuple[str, float | None, float, float]],
                path: Path) -> None:  # fmt: skip
    """Candidates' k/k0(p) and R/R0(p): the surrogate's mean with a band of 2 std (lines)
    and the full model's values (markers); the targets as bars at their pressures.
    ``curves``: dicts with label, p (kPa), and per quantity mean, std, verified (arrays);
    ``targets``: (quantity, pressure kPa, low, high)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for ax, q, label in zip(axes, ("k_over_k0", "R_over_R0"), ("k / k0", "R / R0"),
                            strict=True):  # fmt: skip
        for i, c in enumerate(curves):
            p, mean, std = c["p"], c[q]["mean"], c[q]["std"]
            ax.plot(p, mean, color=f"C{i}", label=c["label"])
            ax.fill_between(p, mean - 2 * std, mean + 2 * std, color=f"C{i}", alpha=0.2, lw=0)
            v = c[q].get("verified")
            if v is not None:
                ax.plot(p, v, "o", color=f"C{i}", mfc="none")
        for quantity, at, low, high in targets:
            if quantity == q:
                lo = low if np.isfinite(low) else ax.get_ylim()[0]
                hi = high if np.isfinite(high) else ax.get_ylim()[1]
                ax.plot([at, at], [lo, hi], color="k", lw=3, alpha=0.5)
        ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
        _pressure_axis(ax)
        ax.set_ylabel(label)
    axes[0].legend(fontsize=7)
    fig.suptitle("lines: the atlas's surrogate (band: 2 std); circles: the full model; "
                 "black bars: the targets", fontsize=9)  # fmt: skip
    fig.savefig(path, dpi=150)
    plt.close(fig)
