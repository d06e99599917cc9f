"""Design maps: the atlas's surrogate over every pair of a particle type's ratios, as an
interactive HTML page (plotly; its JavaScript embedded, so the page works offline).

One map per pair of ratios (r/t x R/t, r/t x Ra/t, ...), the other ratios held at the
paper's reference particle (type I: R/t = H/t = 5, r/t = 1; type II: label A, r/t = 1.5,
Ra/t = 6, R/t = 10, H/t = 5). A menu on each map picks the quantity:

- k/k0 - 1 at the atlas's highest pressure: the sign and size of dk/dp (diverging
  colours, white where k does not change);
- k0/t (N/mm^2);
- R/R0 at the highest pressure;
- the highest pressure held (kPa), from the limit points;

and the surrogate's standard deviation of each (the uncertainty). Hovering shows the
value with its standard deviation. Designs the ratios' rules forbid are blank; the paper's
particles are marked (filled: on the map's slice, open: off it, projected).
"""

from __future__ import annotations

import html
import itertools
from pathlib import Path

import numpy as np

from ..geometry.particles import GeometryError, check_ratios
from .surrogate import Surrogate

#: The other ratios' values on each map: the paper's reference particle of each type.
REFERENCE = {
    "I": {"r_over_t": 1.0, "R_over_t": 5.0, "H_over_t": 5.0},
    "II": {"r_over_t": 1.5, "Ra_over_t": 6.0, "R_over_t": 10.0, "H_over_t": 5.0},
}
LABELS = {"r_over_t": "r/t", "R_over_t": "R/t", "H_over_t": "H/t", "Ra_over_t": "Ra/t"}


def paper_particles(kind: str) -> dict[str, dict[str, float]]:
    """The paper's particles of a type by label, as ratios."""
    if kind == "I":
        return {f"r/t = {rt:g}": {"r_over_t": rt, "R_over_t": 5.0, "H_over_t": 5.0}
                for rt in (0.0, 0.5, 1.0, 2.0)}  # fmt: skip
    from ..studies.type_ii_paper import TYPE_II_LABELS

    out: dict[str, dict[str, float]] = {}
    for label, (rt, rat, Rt, ht, _) in TYPE_II_LABELS.items():
        ratios = {"r_over_t": rt, "Ra_over_t": rat, "R_over_t": Rt, "H_over_t": ht}
        if ratios not in out.values():  # N, O, P: A scaled
            out[label] = ratios
    return out


def _quantities(surrogate: Surrogate) -> dict[str, tuple[str, str]]:
    """Map quantity -> (surrogate quantity, title)."""
    top = max(surrogate.pressures)
    return {
        "dk": (f"k_over_k0@{top:g}", f"k/k0 - 1 at {top:.3g} kPa (sign and size of dk/dp)"),
        "k0": ("k0_over_t", "k0/t (N/mm^2)"),
        "R": (f"R_over_R0@{top:g}", f"R/R0 at {top:.3g} kPa"),
        "pmax": ("p_max", "highest pressure held (kPa)"),
    }


def map_grid(surrogate: Surrogate, kind: str, a: str, b: str, n: int = 41) -> dict:
    """The grid of one map: axes, feasibility, and per quantity mean and std (n x n)."""
    xa = np.linspace(*surrogate.bounds[a], n)
    xb = np.linspace(*surrogate.bounds[b], n)
    ga, gb = np.meshgrid(xa, xb)  # rows: b, columns: a
    x = np.empty((ga.size, len(surrogate.names)))
    for j, name in enumerate(surrogate.names):
        x[:, j] = ga.ravel() if name == a else gb.ravel() if name == b else REFERENCE[kind][name]
    feasible = np.ones(ga.size, dtype=bool)
    for i in range(ga.size):  # the ratios' rules (the corner wall is not drawn)
        ratios = dict(zip(surrogate.names, map(float, x[i]), strict=True))
        try:
            check_ratios(ratios["r_over_t"], ratios["H_over_t"], ratios["R_over_t"],
                         ratios.get("Ra_over_t"))  # fmt: skip
        except (GeometryError, ValueError):
            feasible[i] = False
    values: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    out = {"a": xa, "b": xb, "feasible": feasible.reshape(ga.shape), "values": values}
    for key, (q, _) in _quantities(surrogate).items():
        mean, std = surrogate.predict(q, x)
        if key == "dk":
            mean = mean - 1.0
        mean = np.where(feasible, mean, np.nan).reshape(ga.shape)
        std = np.where(feasible, std, np.nan).reshape(ga.shape)
        values[key] = (mean, std)
    return out


def _figure(surrogate: Surrogate, kind: str, a: str, b: str, n: int):
    import plotly.graph_objects as go

    grid = map_grid(surrogate, kind, a, b, n)
    titles = _quantities(surrogate)
    traces, buttons = [], []
    keys = list(titles)
    for key in keys:
        mean, std = grid["values"][key]
        text = np.vectorize(lambda m, s: "" if not np.isfinite(m) else f"{m:.4g} +- {s:.2g}")(
            mean, std)  # fmt: skip
        diverging = key == "dk"
        limit = float(np.nanmax(np.abs(mean))) if diverging and np.isfinite(mean).any() else None
        common = dict(x=grid["a"], y=grid["b"], text=text, hoverongaps=False,
                      hovertemplate=f"{LABELS[a]} %{{x:.3g}}, {LABELS[b]} %{{y:.3g}}: "
                      "%{text}<extra></extra>")  # fmt: skip
        traces.append(go.Heatmap(z=mean, colorscale="RdBu" if diverging else "Viridis",
                                 zmid=0.0 if diverging else None,
                                 zmin=-limit if limit else None, zmax=limit,
                                 colorbar={"title": key}, name=titles[key][1],
                                 visible=key == keys[0], **common))  # fmt: skip
        traces.append(go.Heatmap(z=std, colorscale="Greys", colorbar={"title": "std"},
                                 name=f"std of {titles[key][1]}", visible=False,
                                 **common))  # fmt: skip
    on_slice: list[tuple[str, float, float]] = []
    off_slice: list[tuple[str, float, float]] = []
    for label, ratios in paper_particles(kind).items():
        others = [n for n in surrogate.names if n not in (a, b)]
        exact = all(abs(ratios[o] - REFERENCE[kind][o]) < 1e-9 for o in others)
        (on_slice if exact else off_slice).append((label, ratios[a], ratios[b]))
    markers = []
    for points, symbol, name in ((on_slice, "circle", "paper's particles (on this slice)"),
                                 (off_slice, "circle-open", "paper's particles (elsewhere)")):
        if points:
            markers.append(go.Scatter(
                x=[p[1] for p in points], y=[p[2] for p in points], mode="markers+text",
                text=[p[0] for p in points], textposition="top center", name=name,
                marker={"symbol": symbol, "size": 10, "color": "black",
                        "line": {"width": 2, "color": "black"}}))  # fmt: skip
    n_heat = len(traces)
    for i, key in enumerate(keys):
        for j, what in enumerate(("", "std of ")):
            visible = [k == 2 * i + j for k in range(n_heat)] + [True] * len(markers)
            buttons.append({"label": f"{what}{titles[key][1]}", "method": "update",
                            "args": [{"visible": visible},
                                     {"title": f"{what}{titles[key][1]}"}]})  # fmt: skip
    fig = go.Figure(traces + markers)
    held = ", ".join(f"{LABELS[o]} = {REFERENCE[kind][o]:g}" for o in surrogate.names
                     if o not in (a, b))  # fmt: skip
    fig.update_layout(
        title=titles[keys[0]][1], width=760, height=560,
        xaxis_title=LABELS[a], yaxis_title=f"{LABELS[b]}   ({held})",
        updatemenus=[{"buttons": buttons, "x": 0.0, "y": 1.16, "xanchor": "left"}],
        legend={"orientation": "h", "y": -0.18}, margin={"t": 110},
    )  # fmt: skip
    return fig


def write_maps(path: Path, surrogate: Surrogate, kind: str, n: int = 41) -> int:
    """Write the page (one map per pair of ratios); return the number of maps."""
    pairs = list(itertools.combinations(surrogate.names, 2))
    parts = []
    for i, (a, b) in enumerate(pairs):
        fig = _figure(surrogate, kind, a, b, n)
        parts.append(fig.to_html(full_html=False, include_plotlyjs=(i == 0),
                                 div_id=f"map-{a}-{b}"))  # fmt: skip
    info = surrogate.info
    head = (f"type {kind} atlas: {len(surrogate.x)} designs, t = "
            f"{info.get('thickness_mm', '?')} mm, version {info.get('version', '?')}; "
            "each map holds the other ratios at the paper's reference particle; pick the "
            "quantity (or its standard deviation) in the menu, hover for values")
    page = ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>inflatables design "
            f"maps: type {kind}</title></head><body style='font-family:sans-serif'>"
            f"<h1>Design maps: type {kind}</h1><p>{html.escape(head)}</p>"
            + "\n".join(parts) + "</body></html>")  # fmt: skip
    Path(path).write_text(page)
    return len(pairs)
