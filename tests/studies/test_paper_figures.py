"""The paper's figures drawn from results of known values (no simulation): the curves the
type I study averages, and every figure saved as PNG and SVG with what it plots."""

from __future__ import annotations

import numpy as np
import pytest

from inflatables.studies import paper_figures as pf
from inflatables.studies.result import CaseResult
from inflatables.studies.type_i_paper import curves, type_i_paper


def _stiffening(rt: float) -> float:
    """The synthetic k/k0 slope (1/kPa) of a case at r/t."""
    return 0.01 * (1.0 + rt)


def _result(pc) -> CaseResult:
    p = np.asarray(pc.case.pressures_kpa)
    k0 = 0.1 * (1.0 + pc.r_over_t) * pc.thickness * (1.0 + 0.01 * pc.trial)
    table = {
        "pressure_kPa": list(p),
        "k_N_per_mm": list(k0 * (1.0 + _stiffening(pc.r_over_t) * p)),
        "radius_mm": list(10.0 + 0.1 * p),
        "top1_strain": list(0.02 * p),
        "top1_strain_by_volume": list(0.02 * p),
    }
    return CaseResult(inputs=pc.case.inputs(), label=pc.case.label, table=table,
                      wall_time_s=1.0)  # fmt: skip


@pytest.fixture(scope="module")
def table():
    cases = type_i_paper(quick=True)
    return curves(cases, [_result(pc) for pc in cases])


def test_the_curves_average_the_trials_and_normalise_by_k0(table):
    for (_group, _variant, rt, t), curve in table.items():
        p = curve["pressure_kPa"]
        assert curve["k_over_k0"] == pytest.approx(1.0 + _stiffening(rt) * p, rel=1e-12)
        assert curve["k_over_k0_std"] == pytest.approx(0.0, abs=1e-12)  # trials scale k0 only
        trials = [0.1 * (1 + rt) * t * (1 + 0.01 * i) for i in range(curve["trials"])]
        assert curve["k_N_per_mm"][0] == pytest.approx(np.mean(trials), rel=1e-12)
    # the scaling group's t = 2 mm curve is the stiffness group's r/t = 2 one
    two = table[("stiffness", "neo-hookean", 2.0, 2.0)]
    assert table[("scaling", "neo-hookean", 2.0, 2.0)] is two


def test_every_type_i_figure_is_saved_as_png_and_svg_with_its_curves(table, tmp_path):
    drawn = {
        "fig4a": pf.fig_stiffness(table, None, tmp_path / "fig4a"),
        "fig4b": pf.fig_scaling(table, tmp_path / "fig4b"),
        "fig4d": pf.fig_top_strain(table, tmp_path / "fig4d"),
        "fig5": pf.fig_spring_strain(table, tmp_path / "fig5"),
        "fig6": pf.fig_springs(table, None, tmp_path / "fig6"),
        "k0": pf.fig_k0(table, None, tmp_path / "k0"),
    }
    for name, png in drawn.items():
        assert png.suffix == ".png" and png.stat().st_size > 10_000, name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert png.with_suffix(".svg").read_text().lstrip().startswith("<?xml"), name
    svg = drawn["fig4a"].with_suffix(".svg").read_text()
    for rt in (0.0, 0.5, 1.0, 2.0):
        assert f"r/t = {rt:g} model" in svg  # one legend entry per r/t
    # no strain sections in these results: Fig. 4C is not drawn, and says so by None
    assert pf.fig_sections(table, "neo-hookean", tmp_path / "fig4c") is None
    assert not (tmp_path / "fig4c.png").exists()


def test_the_type_ii_figure_draws_each_label_in_its_panel(tmp_path):
    p = [0.0, 3.45, 6.89]
    results = [
        CaseResult(label=f"{label} {model}", table={
            "pressure_kPa": p, "k_N_per_mm": [0.2, 0.25, 0.3], "radius_mm": [20.0, 20.5, 21.0],
        })
        for label in ("A", "L") for model in ("yeoh", "springs")
    ]  # fmt: skip
    png = pf.fig_type_ii(results, None, "radius_ratio", tmp_path / "fig8")
    svg = png.with_suffix(".svg").read_text()
    assert png.exists() and "R(p) / R" in svg
    for name in ("A yeoh", "A springs", "L yeoh", "L springs"):
        assert name in svg
