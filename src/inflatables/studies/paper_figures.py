"""The paper's figures: type I (Figs. 4-6) from the tables of
:mod:`inflatables.studies.type_i_paper` (its variables: :mod:`inflatables.studies.paper`),
type II (Figs. 7, 8) from a study's results.

Conventions as in the paper: k/k0 against p in kPa (psi on the top axis), one colour per
r/t, error bars one standard deviation (over N_r mesh realisations for the spring network,
over 3 samples x 3 repeats for the measurements), model open symbols with solid lines,
measurements solid symbols with dashed lines. Each figure is saved as PNG and SVG; each
function returns the PNG path. Nothing is computed here beyond normalisation.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..units import kpa_to_psi, psi_to_kpa  # noqa: E402
from .paper import R_OVER_T, SCALING_T, SECTION_KPA, SPRING_A  # noqa: E402
from .result import CaseResult  # noqa: E402

COLORS = {rt: plt.cm.viridis(i / (len(R_OVER_T) - 0.6)) for i, rt in enumerate(R_OVER_T)}
SPRING_STYLE = {1.0: ("tab:blue", "^"), 0.33: ("m", "D"), 0.0: ("tab:green", "<")}
SCALING_MARKERS = dict(zip(SCALING_T, ("^", "s", "o", "D", "<", "p"), strict=True))
VARIANT_TITLES = {
    "neo-hookean": "neo-Hookean C10 = 30 kPa, uniform wall (the paper's model)",
    "yeoh": "Ecoflex 00-50 Yeoh, cavity fillet = r (default reading)",
}


def _save(fig, path: Path) -> Path:
    path = Path(path).with_suffix(".png")
    fig.savefig(path, dpi=150)
    fig.savefig(path.with_suffix(".svg"))
    plt.close(fig)
    return path


def _pressure_axis(ax, ylabel: str) -> None:
    ax.set_xlabel("inflation pressure p (kPa)")
    ax.set_ylabel(ylabel)
    top = ax.secondary_xaxis("top", functions=(kpa_to_psi, psi_to_kpa))
    top.set_xlabel("p (psi)", fontsize=8)
    top.tick_params(labelsize=7)


def _measured(ax, m, color, label=None, **kw) -> None:
    ax.errorbar(
        m.pressure_kpa,
        m.k_over_k0,
        yerr=m.k_std / m.k0,
        color=color,
        marker="o",
        ls="--",
        ms=4,
        capsize=2,
        label=label,
        **kw,
    )


def _model(ax, curve, color, marker="o", ls="-", label=None, errors=True) -> None:
    yerr = curve["k_over_k0_std"] if errors and curve["trials"] > 1 else None
    ax.errorbar(
        curve["pressure_kPa"],
        curve["k_over_k0"],
        yerr=yerr,
        color=color,
        marker=marker,
        mfc="white",
        ls=ls,
        ms=5,
        capsize=2,
        label=label,
    )


def fig_stiffness(curves: dict, measured: dict | None, path: Path) -> Path:
    """Fig. 4A: k/k0 vs p of the continuum models (one panel each) and the measurements."""
    names = [v for v in VARIANT_TITLES if any(k[:2] == ("stiffness", v) for k in curves)]
    fig, axes = plt.subplots(
        1,
        len(names),
        figsize=(5.2 * len(names), 4.2),
        squeeze=False,
        constrained_layout=True,
        sharey=True,
    )
    for ax, name in zip(axes[0], names, strict=True):
        for rt in R_OVER_T:
            curve = curves.get(("stiffness", name, rt, 2.0))
            if curve is not None:
                _model(ax, curve, COLORS[rt], label=f"r/t = {rt:g} model")
            if measured and rt in measured:
                _measured(ax, measured[rt], COLORS[rt], label=f"r/t = {rt:g} measured")
        ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
        _pressure_axis(ax, "k / k0")
        ax.set_title(VARIANT_TITLES[name], fontsize=9)
        ax.legend(fontsize=7, ncol=2)
    fig.suptitle(
        "Type I, H = R = 10 mm, t = 2 mm: open symbols model, solid symbols "
        "measured (error bars: s.d. over 3 samples x 3 repeats)",
        fontsize=9,
    )
    return _save(fig, path)


def fig_scaling(curves: dict, path: Path) -> Path:
    """Fig. 4B: k/k0 vs p at r/t = 2, R/t = H/t = 5 for several t; and k0 / t vs t."""
    fig, (ax, ax_k) = plt.subplots(
        1, 2, figsize=(9.5, 4.0), constrained_layout=True, gridspec_kw={"width_ratios": [1.6, 1]}
    )
    ts, k0 = [], []
    for t in SCALING_T:
        curve = curves.get(("scaling", "neo-hookean", 2.0, t))
        if curve is None:
            continue
        ax.plot(
            curve["pressure_kPa"],
            curve["k_over_k0"],
            marker=SCALING_MARKERS[t],
            mfc="white",
            color=plt.cm.plasma(SCALING_T.index(t) / len(SCALING_T)),
            label=f"t = {t:g} mm",
        )
        ts.append(t)
        k0.append(curve["k_N_per_mm"][0])
    ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
    _pressure_axis(ax, "k / k0")
    ax.set_title("neo-Hookean, r/t = 2, R/t = H/t = 5, mesh size x t / 2 mm", fontsize=9)
    ax.legend(fontsize=8)
    thickness, k_zero = np.array(ts), np.array(k0)
    ax_k.plot(thickness, k_zero / thickness, "ko-", mfc="white")
    if len(thickness):
        ax_k.set_ylim(0, 1.3 * max(k_zero / thickness))
    ax_k.set_xlabel("wall thickness t (mm)")
    ax_k.set_ylabel("k0 / t (N/mm$^2$)")
    ax_k.set_title("k proportional to size: k0 / t constant", fontsize=9)
    return _save(fig, path)


def fig_sections(curves: dict, variant: str, path: Path) -> Path | None:
    """Fig. 4C: lambda_1 - 1 on the section y = 0 at the highest pressure, inflated (top
    row) and compressed to the largest closure (bottom row), one column per r/t, one scale."""
    from matplotlib.collections import PolyCollection

    sections = {}
    for rt in R_OVER_T:
        curve = curves.get(("stiffness", variant, rt, 2.0))
        if curve is not None and curve["cases"][0].sections:
            sections[rt] = curve["cases"][0].sections
    if not sections:
        return None
    values = np.concatenate([s["values"] for secs in sections.values() for s in secs])
    vmax = float(np.percentile(values, 99.9)) if values.size else 1.0
    fig, axes = plt.subplots(
        2, len(sections), figsize=(3.3 * len(sections), 6.2), constrained_layout=True, squeeze=False
    )
    coll = None
    for col, (rt, secs) in enumerate(sections.items()):
        for row, sec in enumerate(secs[:2]):
            verts, vals = [], []
            for sx in (1, -1) if sec["mirror"] else (1,):
                for sz in (1, -1) if sec["mirror"] else (1,):
                    for poly, v in zip(sec["polygons"], sec["values"], strict=True):
                        q = np.asarray(poly)
                        verts.append(np.c_[sx * q[:, 0], sz * q[:, 2]])
                        vals.append(v)
            ax = axes[row, col]
            coll = PolyCollection(
                verts,
                array=np.asarray(vals),
                cmap="viridis",
                clim=(0, vmax),
                edgecolors="face",
                linewidths=0.2,
            )
            ax.add_collection(coll)
            ax.autoscale_view()
            ax.set_aspect("equal")
            ax.set_title(
                f"r/t = {rt:g}, {sec['state']}\np = {sec['pressure_kPa']:.3g} kPa, "
                f"max {max(sec['values']):.2f}",
                fontsize=8,
            )
            ax.set_xlabel("x (mm)", fontsize=8)
            ax.set_ylabel("z (mm)", fontsize=8)
            ax.tick_params(labelsize=7)
    assert coll is not None
    fig.colorbar(
        coll, ax=axes, shrink=0.7, label="maximum principal strain $\\lambda_1 - 1$ (element mean)"
    )
    fig.suptitle(
        f"{VARIANT_TITLES.get(variant, variant)}: section y = 0 through the centre, "
        "perpendicular to the plates (normal x) and the long axis y",
        fontsize=9,
    )
    return _save(fig, path)


def fig_top_strain(curves: dict, path: Path) -> Path:
    """Fig. 4D: mean of the top 1% of <lambda_1> - 1 vs p, continuum models."""
    fig, ax = plt.subplots(figsize=(6.0, 4.2), constrained_layout=True)
    for name, ls, marker in (("neo-hookean", "-", "o"), ("yeoh", "--", "s")):
        for rt in R_OVER_T:
            curve = curves.get(("stiffness", name, rt, 2.0))
            if curve is not None:
                ax.plot(
                    curve["pressure_kPa"],
                    curve["top1_strain"],
                    color=COLORS[rt],
                    ls=ls,
                    marker=marker,
                    mfc="white",
                    ms=4,
                    label=f"r/t = {rt:g}, {name}",
                )
    _pressure_axis(ax, "top 1% of $\\langle\\lambda_1\\rangle - 1$ (inflated)")
    ax.set_title("largest 1% of element strains after inflation", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    return _save(fig, path)


def fig_spring_strain(curves: dict, path: Path) -> Path:
    """Fig. 5A-B: top-1% spring strain vs p for each a; Fig. 5C: vs a at 6.89 kPa."""
    fig, axes = plt.subplots(
        1, len(SPRING_A) + 1, figsize=(4.0 * (len(SPRING_A) + 1), 3.9), constrained_layout=True
    )
    at_p: dict[float, list] = {rt: [] for rt in R_OVER_T}
    for ax, a in zip(axes, SPRING_A, strict=False):
        for rt in R_OVER_T:
            curve = curves.get(("stiffness", f"springs a={a:g}", rt, 2.0))
            if curve is None:
                continue
            p = curve["pressure_kPa"]
            ax.errorbar(
                p,
                curve["top1_strain"],
                yerr=curve["top1_strain_std"],
                color=COLORS[rt],
                marker="o",
                ms=4,
                capsize=2,
                label=f"r/t = {rt:g}",
            )
            i = int(np.argmin(np.abs(p - SECTION_KPA)))
            if abs(p[i] - SECTION_KPA) < 1e-6:
                at_p[rt].append((a, curve["top1_strain"][i], curve["top1_strain_std"][i]))
        ax.axvline(SECTION_KPA, color="0.5", ls="--", lw=0.8)
        _pressure_axis(ax, "top 1% of $\\langle\\lambda_i\\rangle - 1$")
        ax.set_title(f"spring network, a = {a:g}", fontsize=9)
        ax.legend(fontsize=7)
    ax = axes[-1]
    for rt, rows in at_p.items():
        if rows:
            a, s, e = np.array(sorted(rows)).T
            ax.errorbar(
                a, s, yerr=e, color=COLORS[rt], marker="o", capsize=2, label=f"r/t = {rt:g}"
            )
    ax.set_xlabel("softening parameter a")
    ax.set_ylabel("top 1% of $\\langle\\lambda_i\\rangle - 1$")
    ax.set_title(f"at p = {SECTION_KPA:.2f} kPa", fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    return _save(fig, path)


def fig_springs(curves: dict, measured: dict | None, path: Path) -> Path:
    """Fig. 6: k/k0 vs p, one panel per r/t: springs a = 1, 0.33, 0, measurements,
    neo-Hookean (and the default Yeoh reading)."""
    fig, axes = plt.subplots(
        1, len(R_OVER_T), figsize=(4.0 * len(R_OVER_T), 4.0), constrained_layout=True
    )
    for ax, rt in zip(axes, R_OVER_T, strict=True):
        for a in SPRING_A:
            curve = curves.get(("stiffness", f"springs a={a:g}", rt, 2.0))
            if curve is not None:
                color, marker = SPRING_STYLE[a]
                _model(ax, curve, color, marker=marker, label=f"springs a = {a:g}")
        if measured and rt in measured:
            _measured(ax, measured[rt], "k", label="measured", mfc="k")
        for name, ls, color in (("neo-hookean", "-.", "k"), ("yeoh", ":", "0.5")):
            curve = curves.get(("stiffness", name, rt, 2.0))
            if curve is not None:
                _model(ax, curve, color, ls=ls, label=name)
        ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
        _pressure_axis(ax, "k / k0")
        ax.set_title(f"r/t = {rt:g}", fontsize=10)
        ax.legend(fontsize=7)
    n = max((c["trials"] for k, c in curves.items() if k[1].startswith("springs")), default=0)
    fig.suptitle(
        f"error bars: s.d. over N_r = {n} mesh realisations (springs) and over 3 "
        "samples x 3 repeats (measured)",
        fontsize=9,
    )
    return _save(fig, path)


def fig_k0(curves: dict, measured: dict | None, path: Path) -> Path:
    """k0 (N/mm) vs r/t for every model variant and the measurements."""
    fig, ax = plt.subplots(figsize=(6.0, 4.0), constrained_layout=True)
    names = sorted({k[1] for k in curves if k[0] == "stiffness"})
    for i, name in enumerate(names):
        pts = [
            (rt, c["k_N_per_mm"][0], c["k_std_N_per_mm"][0])
            for (g, v, rt, _), c in curves.items()
            if g == "stiffness" and v == name
        ]
        rt, k0, err = np.array(sorted(pts)).T
        ax.errorbar(
            rt + 0.03 * (i - len(names) / 2),
            k0,
            yerr=err,
            marker="os^D<"[i % 5],
            mfc="white",
            capsize=2,
            label=name,
        )
    if measured:
        rts = sorted(measured)
        ax.errorbar(
            rts,
            [measured[r].k0 for r in rts],
            yerr=[measured[r].k_std[0] for r in rts],
            color="k",
            marker="o",
            ls="--",
            capsize=2,
            label="measured",
        )
    ax.set_xlabel("r / t")
    ax.set_ylabel("k0 at p = 0 (N/mm)")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7)
    ax.set_title("stiffness of the uninflated particle", fontsize=9)
    return _save(fig, path)


#: The panels of the paper's Fig. 7 (and Fig. 8) for the type II labels.
TYPE_II_PANELS = (
    (
        "(A) scaled at r/t = 1.5 (A, N, O, P); r/t = 1, 0.5, 0.1 (E, F, G)",
        ("A", "N", "O", "P", "E", "F", "G"),
    ),
    ("(B) Ra/t = 6, 5, 4, 3 at r/t = 1.5 (A-D); r/t = 1 (E, L)", ("A", "B", "C", "D", "E", "L")),
    ("(C) all four ratios varied (K, L, M; A for reference)", ("A", "K", "L", "M")),
)


def fig_type_ii(results: list[CaseResult], measured: dict | None, column: str,
                path: Path) -> Path:  # fmt: skip
    """Figs. 7 (``column="k_over_k0"``) and 8 (``"radius_ratio"``, R(p)/R): one panel per
    group of labels, continuum solid with open symbols, springs dashed, measured solid
    symbols with dotted lines and their error bars."""
    labels = sorted({r.label.partition(" ")[0] for r in results} | set(measured or {}))
    colors = {lab: plt.cm.tab20(i % 20) for i, lab in enumerate(labels)}
    fig, axes = plt.subplots(
        1,
        len(TYPE_II_PANELS),
        figsize=(5.0 * len(TYPE_II_PANELS), 4.3),
        constrained_layout=True,
    )
    for ax, (title, group) in zip(axes, TYPE_II_PANELS, strict=True):
        for r in results:
            label, _, model = r.label.partition(" ")
            if label not in group:
                continue
            y = r.column(column)
            springs = model == "springs"
            ax.plot(
                r.pressures_kpa,
                y,
                color=colors[label],
                ls="--" if springs else "-",
                marker="^" if springs else "o",
                mfc="white",
                ms=4,
                label=f"{label} {model}",
            )
        for label in group:
            m = (measured or {}).get(label)
            if m is not None:
                y, err = (
                    (m.k_over_k0, m.k_over_k0_err)
                    if column == "k_over_k0"
                    else (m.radius_ratio, m.radius_ratio_err)
                )
                ax.errorbar(
                    m.pressure_kpa,
                    y,
                    yerr=err,
                    color=colors[label],
                    marker="o",
                    ls=":",
                    ms=4,
                    capsize=2,
                    label=f"{label} measured",
                )
        ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
        _pressure_axis(ax, "k / k0" if column == "k_over_k0" else "R(p) / R")
        ax.set_title(title, fontsize=8)
        ax.legend(fontsize=6, ncol=2)
    fig.suptitle(
        "Type II: continuum (default Yeoh reading) solid, spring network (a = 0) "
        "dashed" + (", measured dotted (error bars s.d.)" if measured else ""),
        fontsize=9,
    )
    return _save(fig, path)
