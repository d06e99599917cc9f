"""`inflatables reproduce --quick`: the paper's type I study end to end, its report, the
physics it must show, and the re-render from the cache."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from helpers import REFERENCE
from inflatables.cli import main
from inflatables.studies.type_i_paper import R_OVER_T, type_i_paper

DATA = REFERENCE / "Inflatable-particles"
FIGURES = ("fig4a_k_over_k0", "fig4b_scaling", "fig4c_strain_sections",
           "fig4c_strain_sections_yeoh", "fig4d_top1_strain", "fig5_spring_top1_strain",
           "fig6_springs_k_over_k0", "k0")  # fmt: skip


def read_csv(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """One quick run (about 2 minutes on 2 cores), with the measurements when present."""
    root = tmp_path_factory.mktemp("reproduce")
    args = ["reproduce", "--quick", "--jobs", "2", "--quiet", "--out", str(root / "out")]
    if DATA.exists():
        args += ["--experiments", str(DATA)]
    assert main(args) == 0
    return root


def test_study_has_the_papers_cases():
    cases = type_i_paper(quick=False)
    variants = {(pc.variant, pc.r_over_t) for pc in cases if pc.group == "stiffness"}
    assert len(variants) == 5 * 4  # NH, Yeoh, springs a = 1, 0.33, 0; four r/t
    springs = [pc for pc in cases if pc.variant == "springs a=0" and pc.r_over_t == 0]
    assert [pc.case.seed for pc in springs] == list(range(6))  # the paper's N_r = 6
    scaling = sorted(pc.thickness for pc in cases if pc.group == "scaling")
    assert scaling == [1.0, 1.5, 2.5, 3.0, 4.0]  # t = 2 mm is the r/t = 2 case of Fig. 4A
    assert len({pc.case.key() for pc in cases}) == len(cases)


@pytest.mark.slow
def test_report_figures_and_tables_are_written(quick_run):
    out = quick_run / "out"
    for name in FIGURES:
        assert (out / f"{name}.png").stat().st_size > 10_000
        assert (out / f"{name}.svg").stat().st_size > 10_000
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") == len(FIGURES)  # self-contained
    assert "inflatables 0." in page and "wall time" in page
    cases = read_csv(out / "cases.csv")
    assert len(cases) == len(type_i_paper(quick=True))
    assert all(c["result"] == "ok" and float(c["wall_time_s"]) > 0 for c in cases)
    assert read_csv(out / "failed.csv") == []


@pytest.mark.slow
def test_quick_physics(quick_run):
    """The regression value of k0 (neo-Hookean, r/t = 0, 2 mm mesh: 0.3024 N/mm, the 2 mm
    row of the convergence table in docs/model.md), the signs of dk/dp the paper reports,
    and k proportional to size at fixed ratios."""
    rows = read_csv(quick_run / "out" / "curves.csv")

    def curve(group, model, rt, t=2.0):
        sel = [r for r in rows if (r["group"], r["model"]) == (group, model)
               and float(r["r_over_t"]) == rt and float(r["t_mm"]) == t]  # fmt: skip
        return {k: np.array([float(r[k]) for r in sel]) for k in ("pressure_kPa", "k_N_per_mm",
                                                                   "k_over_k0")}  # fmt: skip

    nh0 = curve("stiffness", "neo-hookean", 0.0)
    assert nh0["k_N_per_mm"][0] == pytest.approx(0.3024, rel=0.01)
    assert nh0["k_over_k0"][-1] < 0.9  # r/t = 0 softens
    assert curve("stiffness", "neo-hookean", 2.0)["k_over_k0"][-1] > 1.1  # r/t = 2 stiffens
    assert curve("stiffness", "springs a=1", 2.0)["k_over_k0"][-1] > 1.1
    k0_per_t, end = [], []
    for t in (1.0, 2.0, 4.0):
        c = curve("scaling", "neo-hookean", 2.0, t)
        k0_per_t.append(c["k_N_per_mm"][0] / t)
        end.append(c["k_over_k0"][-1])
    assert np.ptp(k0_per_t) / np.mean(k0_per_t) < 0.03
    assert np.ptp(end) < 0.01


@pytest.mark.slow
def test_agreement_table(quick_run):
    if not DATA.exists():
        pytest.skip(f"reference data not found at {DATA} (clone with ../shared beside it)")
    rows = read_csv(quick_run / "out" / "agreement.csv")
    assert {"model", "r_over_t", "rms_k_over_k0", "rms_rel_k"} <= set(rows[0])
    assert {(r["model"], float(r["r_over_t"])) for r in rows} == {
        (m, rt) for m in ("neo-hookean", "yeoh", "springs a=1", "springs a=0.33", "springs a=0")
        for rt in R_OVER_T
    }  # fmt: skip
    by = {(r["model"], float(r["r_over_t"])): r for r in rows}
    # the paper's neo-Hookean C10 = 30 kPa is about twice as stiff as the particles at
    # r/t = 0 (docs/readings.md); the Ecoflex Yeoh reading is within 10%
    assert float(by["neo-hookean", 0.0]["k0_ratio"]) == pytest.approx(2.15, rel=0.05)
    assert float(by["yeoh", 0.0]["k0_ratio"]) == pytest.approx(1.0, abs=0.1)
    assert all(0 < float(r["rms_k_over_k0"]) < 0.2 for r in rows)


@pytest.mark.slow
def test_rerender_reads_every_case_from_the_cache(quick_run):
    out = quick_run / "again"
    args = ["reproduce", "--quick", "--jobs", "2", "--quiet", "--out", str(out),
            "--cache", str(quick_run / "out.cache")]  # fmt: skip
    assert main(args) == 0  # no --experiments: no agreement table, the rest as before
    marker = json.loads((out / "inputs.json").read_text())
    assert all(marker["cached"]) and len(marker["cached"]) == len(type_i_paper(quick=True))
    assert not (out / "agreement.csv").exists()
    assert "not given" in (out / "report.html").read_text()
    assert read_csv(out / "curves.csv") == read_csv(quick_run / "out" / "curves.csv")


def test_bad_experiments_folder_is_named(tmp_path, capsys):
    code = main(["reproduce", "--quick", "--experiments", str(tmp_path / "nowhere"),
                 "--out", str(tmp_path / "out")])  # fmt: skip
    assert code == 2 and "nowhere" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_agreement_of_a_curve_cut_short_is_nan_not_partial():
    from pathlib import Path

    from inflatables.measured.authors import Measured
    from inflatables.studies.type_i_paper import agreement_table

    p = np.linspace(0, 6.894757, 11)
    measured = {0.0: Measured(Path("m.txt"), p, 0.14 - 0.002 * p, np.full(11, 0.002))}
    whole = {"pressure_kPa": p, "k_N_per_mm": 0.28 - 0.004 * p, "trials": 1}
    short = {**whole, "pressure_kPa": p[:6], "k_N_per_mm": whole["k_N_per_mm"][:6]}
    rows = agreement_table({("stiffness", "a", 0.0, 2.0): whole,
                            ("stiffness", "b", 0.0, 2.0): short}, measured)  # fmt: skip
    assert rows["model"] == ["a", "b"]
    assert rows["rms_k_over_k0"][0] == pytest.approx(0.0, abs=1e-12)  # same k/k0 exactly
    assert rows["rms_rel_k"][0] == pytest.approx(1.0) and rows["k0_ratio"][1] == pytest.approx(2.0)
    assert np.isnan(rows["rms_k_over_k0"][1]) and np.isnan(rows["rms_rel_k"][1])
