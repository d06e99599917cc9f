"""Studies: cache keys, resuming an interrupted study, swappable executors."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from inflatables.geometry.particles import TypeI
from inflatables.models.network import SpringModel
from inflatables.studies.runner import Case, run_study

HERE = Path(__file__).resolve().parent


def _must_not_run(*args, **kwargs):
    raise AssertionError("a case was computed that the cache holds")


def small_cases() -> list[Case]:
    """Four quick spring-network cases (2 mm mesh, 0 and 2 kPa; a few seconds each)."""
    return [
        Case(TypeI.from_ratios(r_over_t=rt), SpringModel(a=a), (0.0, 2.0), mesh_size=2.0,
             seed=1, label=f"r/t={rt} a={a}")
        for rt in (0.0, 1.0) for a in (0.0, 1.0)
    ]  # fmt: skip


def test_case_keys_cover_every_input():
    a, b = small_cases()[:2]
    assert a.key() != b.key() and a.key() == small_cases()[0].key()
    relabelled = Case(a.particle, a.model, a.pressures_kpa, a.mesh_size, a.seed, label="x")
    assert relabelled.key() == a.key()  # the label is not an input
    assert Case(a.particle, a.model, a.pressures_kpa, a.mesh_size, seed=2).key() != a.key()
    assert Case(a.particle, a.model, (0.0, 2.5), a.mesh_size, a.seed).key() != a.key()


@pytest.mark.slow
def test_killed_study_resumes_without_recomputing(tmp_path):
    """Terminate a study after its first case is stored, resume it: the stored cases are
    not recomputed (their files untouched) and the results equal an uninterrupted run."""
    cache = tmp_path / "cache"
    script = (
        f"import sys; sys.path.insert(0, {str(HERE)!r}); import test_study; "
        "from inflatables.studies.runner import run_study; "
        "run_study(test_study.small_cases(), sys.argv[1], jobs=1)"
    )
    proc = subprocess.Popen([sys.executable, "-c", script, str(cache)])
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None:
        if cache.exists() and len(list(cache.glob("*.json"))) >= 1:
            break
        time.sleep(0.05)
    proc.terminate()
    proc.wait(30)
    done = {p.name: p.stat().st_mtime_ns for p in cache.glob("*.json")}
    assert 1 <= len(done) < 4, f"{len(done)} cases finished before the kill"
    assert not list(cache.glob(".*.tmp"))  # nothing half-written is left as a result
    resumed = run_study(small_cases(), cache, jobs=1)
    for name, mtime in done.items():
        assert (cache / name).stat().st_mtime_ns == mtime  # reused, not recomputed
    assert len(list(cache.glob("*.json"))) == 4
    with ProcessPoolExecutor(2) as pool:  # any concurrent.futures executor (gmsh: processes)
        fresh = run_study(small_cases(), tmp_path / "fresh", executor=pool)
    for a, b in zip(resumed, fresh, strict=True):
        assert a.inputs == b.inputs
        assert np.allclose(a.stiffness, b.stiffness, rtol=1e-9)
        assert np.allclose(np.concatenate(a.forces), np.concatenate(b.forces), rtol=1e-9)
    start = time.perf_counter()
    with pytest.MonkeyPatch.context() as patch:  # a finished study computes nothing
        patch.setattr("inflatables.studies.runner.run_case", _must_not_run)
        again = run_study(small_cases(), cache, jobs=2)
    assert time.perf_counter() - start < 5.0  # read back at once (0.1 s idle, 5 s: loaded)
    assert [r.label for r in again] == [c.label for c in small_cases()]
    stored = json.loads((cache / f"{small_cases()[0].key()}.json").read_text())
    assert stored["inputs"]["version"] and stored["wall_time_s"] > 0


@pytest.mark.slow
def test_study_command_tabulates_caches_and_rerenders(tmp_path, monkeypatch, capsys):
    """`inflatables study` on a two-case study (registered for the test): tables, figures,
    and a second run served from the cache."""
    import csv

    from inflatables import studies
    from inflatables.cli import main

    monkeypatch.setitem(
        studies.STUDIES,
        "tiny",
        studies.Study("tiny", "tiny", lambda quick, trials: small_cases()[:2]),
    )
    out = tmp_path / "tiny"
    assert main(["study", "tiny", "--out", str(out), "--quiet"]) == 0
    with open(out / "summary.csv") as fh:
        summary = list(csv.DictReader(fh))
    assert [r["case"] for r in summary] == ["r/t=0.0 a=0.0", "r/t=0.0 a=1.0"]
    assert all(r["sign_dk_dp"] in "+-" and float(r["R_over_R0_at_p_max"]) > 1 for r in summary)
    assert (out / "k_over_k0.png").stat().st_size > 10_000 and (out / "radius.png").exists()
    assert len(list((tmp_path / "tiny.cache").glob("*.json"))) == 2
    start = time.perf_counter()
    monkeypatch.setattr("inflatables.studies.runner.run_case", _must_not_run)
    assert main(["study", "tiny", "--out", str(out), "--quiet"]) == 0
    assert time.perf_counter() - start < 15.0  # cached: only the tables and figures


@pytest.mark.slow
def test_type_ii_paper_study_has_every_labelled_particle():
    from inflatables.studies.type_ii_paper import TYPE_II_LABELS, type_ii_paper, type_ii_particle

    cases = type_ii_paper(quick=True)
    assert len(cases) == 2 * len(TYPE_II_LABELS) == 26
    assert type_ii_particle("A").radius == 20.0 and type_ii_particle("P").radius == 40.0
    assert type_ii_particle("K").thickness == 1.0 and type_ii_particle("M").thickness == 4.0
    assert np.isclose(type_ii_particle("L").thickness, 20 / 6.67)


@pytest.mark.slow
def test_a_case_without_result_is_reported_not_tabulated(tmp_path, monkeypatch, capsys):
    """A case whose minimiser cannot converge (iteration limit 1) is listed in failed.csv
    with its reason and exit code 3; the other case is tabulated."""
    import csv

    from inflatables import studies
    from inflatables.cli import main
    from inflatables.solvers import SolverOptions

    good = small_cases()[0]
    bad = Case(good.particle, good.model, good.pressures_kpa, good.mesh_size, good.seed,
               solver=SolverOptions(max_iterations=1), label="starved")  # fmt: skip
    monkeypatch.setitem(
        studies.STUDIES, "mixed", studies.Study("mixed", "mixed", lambda quick, trials: [good, bad])
    )
    out = tmp_path / "mixed"
    assert main(["study", "mixed", "--out", str(out), "--quiet"]) == 3
    assert "1 of 2 cases gave no result" in capsys.readouterr().err
    with open(out / "failed.csv") as fh:
        failed = list(csv.DictReader(fh))
    assert [r["case"] for r in failed] == ["starved"] and "max_iter" in failed[0]["error"]
    with open(out / "summary.csv") as fh:
        assert [r["case"] for r in csv.DictReader(fh)] == [good.label]


@pytest.mark.slow
def test_type_ii_report_with_measured_curves(tmp_path, monkeypatch):
    """`inflatables study type-ii-paper --experiments PATH` (one coarse case, registered
    for the test): report.html with Figs. 7 and 8 and the measured curve of the label
    drawn; a label key that disagrees with the study's ratios is named."""
    from inflatables import studies
    from inflatables.cli import main
    from inflatables.studies.type_ii_paper import type_ii_particle

    case = Case(type_ii_particle("A"), SpringModel(a=0.0), (0.0, 1.0), mesh_size=3.0,
                label="A springs")  # fmt: skip
    from dataclasses import replace

    monkeypatch.setitem(
        studies.STUDIES,
        "type-ii-paper",
        replace(studies.STUDIES["type-ii-paper"], cases=lambda quick, trials: [case]),
    )
    folder = tmp_path / "data" / "Experimental data" / "Type II particles"
    folder.mkdir(parents=True)
    (folder / "particle_label-key.txt").write_text("#label r/t Ra/t R/t H/t\nA 1.5 6 10 5\n")
    (folder / "mean_A.txt").write_text("#p R/R0 err k/k0 err\n0 1 0 1 0.01\n0.1 1.01 0.002 "
                                       "1.02 0.01\n0.2 1.03 0.003 1.05 0.02\n")  # fmt: skip
    out = tmp_path / "ii"
    args = ["study", "type-ii-paper", "--experiments", str(tmp_path / "data"), "--quiet"]
    assert main([*args, "--out", str(out)]) == 0
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 2 and "A springs" in page
    for name in ("fig7_k_over_k0", "fig8_radius"):
        assert (out / f"{name}.png").stat().st_size > 10_000 and (out / f"{name}.svg").exists()
    (folder / "particle_label-key.txt").write_text("A 1.0 6 10 5\n")
    assert main([*args, "--out", str(tmp_path / "bad")]) == 2
    assert not (tmp_path / "bad").exists()


@pytest.mark.slow
def test_retry_failed_recomputes_only_the_cached_failures(tmp_path):
    from inflatables.solvers import SolverOptions
    from inflatables.studies.runner import in_cache

    good = small_cases()[0]
    bad = Case(good.particle, good.model, good.pressures_kpa, good.mesh_size, good.seed,
               solver=SolverOptions(max_iterations=1), label="starved")  # fmt: skip
    cache = tmp_path / "cache"
    first = run_study([good, bad], cache)
    assert first[0].failed is None and first[1].failed is not None
    paths = [cache / f"{c.key()}.json" for c in (good, bad)]
    mtimes = [p.stat().st_mtime_ns for p in paths]
    assert in_cache([good, bad], cache) == [True, True]
    assert in_cache([good, bad], cache, retry_failed=True) == [True, False]
    run_study([good, bad], cache)  # failures are cached: nothing recomputed
    assert [p.stat().st_mtime_ns for p in paths] == mtimes
    again = run_study([good, bad], cache, retry_failed=True)
    assert paths[0].stat().st_mtime_ns == mtimes[0] and paths[1].stat().st_mtime_ns > mtimes[1]
    assert again[0] == first[0] and again[1].failed is not None


@pytest.mark.slow
def test_a_study_says_what_it_will_compute_and_how_long(tmp_path, monkeypatch, capsys):
    from inflatables import studies
    from inflatables.cli import main

    monkeypatch.setitem(
        studies.STUDIES,
        "tiny",
        studies.Study("tiny", "tiny", lambda quick, trials: small_cases()[:2]),
    )
    assert main(["study", "tiny", "--out", str(tmp_path / "tiny")]) == 0
    err = capsys.readouterr().err
    assert "estimate: 2 cases, 2 to compute (0 cached), about" in err
    assert main(["study", "tiny", "--out", str(tmp_path / "tiny")]) == 0
    assert "2 cases, 0 to compute (2 cached)" in capsys.readouterr().err


@pytest.mark.slow
def test_a_study_with_a_fitted_material_reports_its_band(tmp_path, monkeypatch, capsys):
    """`inflatables study NAME --material FILE --uncertainty`: the continuum case runs
    with the file's material and one more cached case per fitted constant; k0 is
    proportional to C10, so a 10% standard error on C10 is a 10% band on k0 (first
    order), and k/k0 at 0 is 1 with no band. The spring network keeps its own."""
    import csv

    from inflatables import studies
    from inflatables.cli import main
    from inflatables.materials.files import MaterialFile, Uncertainty, write_material
    from inflatables.materials.material import Material
    from inflatables.models.continuum import ContinuumModel

    continuum = Case(TypeI.from_ratios(r_over_t=0.0), ContinuumModel(), (0.0, 1.724),
                     mesh_size=3.0, protocol=(("closure", 0.7),),
                     label="rt0 continuum")  # fmt: skip
    monkeypatch.setitem(
        studies.STUDIES, "banded",
        studies.Study("banded", "banded", lambda quick, trials: [continuum, small_cases()[0]]),
    )  # fmt: skip
    material = tmp_path / "fitted.json"
    write_material(material, MaterialFile("fitted", Material("neo-hookean", (0.03,)),
                                          Uncertainty(standard_errors=(0.003,))))  # fmt: skip
    out = tmp_path / "banded"
    code = main(["study", "banded", "--material", str(material), "--uncertainty",
                 "--out", str(out), "--quiet"])  # fmt: skip
    assert code == 0
    with open(out / "uncertainty.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["case"] for r in rows} == {"rt0 continuum"}
    k, high = float(rows[0]["k_N_per_mm"]), float(rows[0]["k_high_N_per_mm"])
    assert high / k - 1 == pytest.approx(0.1, rel=1e-3)
    assert float(rows[0]["k_over_k0_high"]) == pytest.approx(1.0, abs=1e-12)
    assert float(rows[1]["k_over_k0_low"]) < float(rows[1]["k_over_k0_high"])
    with open(out / "cases.csv") as fh:
        cases = list(csv.DictReader(fh))
    assert [c["case"] for c in cases] == [
        "rt0 continuum", "r/t=0.0 a=0.0", "rt0 continuum [band 1/1: C10 = 30.03 kPa]"
    ]  # fmt: skip
    inputs = json.loads((out / "inputs.json").read_text())
    assert inputs["cases"][0]["model"]["material"]["law"] == "neo-hookean"
    assert inputs["cases"][1]["model"]["model"].startswith("springs")
    assert (out / "k_band.png").stat().st_size > 10_000
    assert "first-order propagation of the constants" in (out / "report.html").read_text()
    assert main(["study", "banded", "--uncertainty", "--out", str(tmp_path / "x")]) == 2
    assert "--uncertainty: give --material" in capsys.readouterr().err


class _RecordingPool(ProcessPoolExecutor):
    """A process pool that notes the label of each case in the order it is submitted."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.submitted: list[str] = []

    def submit(self, fn, task, *args, **kwargs):
        _, (case,) = pickle.loads(task)  # handed out frozen (inflatables.tasks)
        self.submitted.append(case.label)
        return super().submit(fn, task, *args, **kwargs)


@pytest.mark.slow
def test_an_executor_gets_the_longest_cases_first(tmp_path):
    """The cases go to the workers longest first (by their estimate), so the last to end
    are short; the results come back in the study's order."""
    from inflatables.experiment.estimates import estimate_case

    a = small_cases()[0]
    cases = [Case(a.particle, a.model, a.pressures_kpa, mesh_size=h, seed=1, label=f"h={h}")
             for h in (3.0, 2.0, 2.5)]  # fmt: skip
    seconds = [estimate_case(c).seconds for c in cases]
    assert seconds[1] > seconds[2] > seconds[0]  # a finer mesh is a longer case
    with _RecordingPool(2) as pool:
        results = run_study(cases, tmp_path / "cache", executor=pool)
    assert pool.submitted == ["h=2.0", "h=2.5", "h=3.0"]
    assert [r.label for r in results] == ["h=3.0", "h=2.0", "h=2.5"]


def test_jobs_auto_is_one_worker_per_core_up_to_one_per_case(monkeypatch):
    import argparse

    from inflatables.commands.study import jobs_arg, resolve_jobs

    monkeypatch.setattr("os.cpu_count", lambda: 4)
    cases = small_cases()
    assert resolve_jobs("auto", cases) == 4
    assert resolve_jobs("auto", cases[:3]) == 3
    assert resolve_jobs("auto", cases[:1]) == 1  # one case: its sweeps use the cores
    assert resolve_jobs("auto", []) == 1
    assert resolve_jobs(2, cases) == 2
    monkeypatch.setattr("inflatables.experiment.estimates.available_memory_mb", lambda: 800.0)
    assert resolve_jobs("auto", cases) == 2  # half of 800 MB holds two of these cases
    assert jobs_arg("auto") == "auto" and jobs_arg("3") == 3
    for bad in ("0", "-1", "two"):
        with pytest.raises(argparse.ArgumentTypeError, match="auto or an integer >= 1"):
            jobs_arg(bad)
