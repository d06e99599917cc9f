"""The results schema guards the study cache (CONTRIBUTING.md): a case computed under another
schema is recomputed, and results that move without a bump of the schema fail here."""

from __future__ import annotations

import numpy as np
import pytest

from inflatables.geometry.particles import TypeI
from inflatables.models.continuum import ContinuumModel
from inflatables.models.network import SpringModel
from inflatables.studies import runner as study
from inflatables.studies.runner import Case, in_cache, run_study

#: k (N/mm) at 0 and 2 kPa of REFERENCE_CASES under each results schema. When a change
#: moves them, bump RESULTS_SCHEMA, add the new values here and a line to CHANGELOG.md.
RECORDED = {
    1: {
        "springs": [0.042735632283244396, 0.030134822304284676],
        "continuum": [0.07322157314155801, 0.07848208844831595],
    },
    2: {  # the network's modulus is 180 kPa on every mesh by default (was u_l = 0.018 N mm)
        "springs": [0.2142384733149474, 0.18712610391745138],
        "continuum": [0.07322157314155801, 0.07848208844831595],
    },
    3: {  # the condensed three-field Newton and the glue-free linear algebra: the same
        # equilibria to the force tolerance (continuum k moved by 2.4e-11 and 1.4e-10)
        "springs": [0.21423847331500168, 0.18712610391751983],
        "continuum": [0.07322157314332825, 0.07848208845903092],
    },
    4: {  # the experiments' protocol: 2 mm of plate travel for every particle (type I
        # unchanged: 2 mm is its 10% of 2R; the type II discs closed to 4 mm before)
        "springs": [0.21423847331500168, 0.18712610391751983],
        "continuum": [0.07322157314332825, 0.07848208845903092],
    },
    5: {  # friction's slip limit follows the Newton iterate (one run per closure step, the
        # consistent tangent): the lag settled exactly, not to 1e-4 (continuum -3.5e-8)
        "springs": [0.21423847331500168, 0.18712610391751983],
        "continuum": [0.07322157055704191, 0.07848208557528467],
    },
}
REFERENCE_CASES = {
    "springs": Case(TypeI.from_ratios(r_over_t=0.0), SpringModel(a=0.0), (0.0, 2.0),
                    mesh_size=2.0, seed=1),
    "continuum": Case(TypeI.from_ratios(r_over_t=2.0), ContinuumModel(), (0.0, 2.0),
                      mesh_size=2.0),
}  # fmt: skip


@pytest.mark.slow
def test_recorded_results_belong_to_the_current_schema(tmp_path):
    assert study.RESULTS_SCHEMA in RECORDED, (
        f"RESULTS_SCHEMA = {study.RESULTS_SCHEMA} has no recorded values: record them"
    )
    results = run_study(list(REFERENCE_CASES.values()), tmp_path / "cache", jobs=1)
    for name, result in zip(REFERENCE_CASES, results, strict=True):
        k = result.table["k_N_per_mm"]
        assert np.allclose(k, RECORDED[study.RESULTS_SCHEMA][name], rtol=1e-9, atol=0), (
            f"{name}: k = {k} N/mm moved from the values recorded for results schema "
            f"{study.RESULTS_SCHEMA}: bump RESULTS_SCHEMA (CONTRIBUTING.md)"
        )


@pytest.mark.slow
def test_a_case_under_another_schema_is_recomputed_not_served(tmp_path, monkeypatch):
    case = REFERENCE_CASES["springs"]
    cache = tmp_path / "cache"
    first = run_study([case], cache)[0]
    old = cache / f"{case.key()}.json"
    stamp = old.stat().st_mtime_ns
    monkeypatch.setattr(study, "RESULTS_SCHEMA", study.RESULTS_SCHEMA + 1)
    assert not (cache / f"{case.key()}.json").exists()
    assert in_cache([case], cache) == [False]
    second = run_study([case], cache)[0]
    assert second.inputs["results_schema"] == first.inputs["results_schema"] + 1
    assert len(list(cache.glob("*.json"))) == 2 and old.stat().st_mtime_ns == stamp
    assert second.table["k_N_per_mm"] == pytest.approx(first.table["k_N_per_mm"])
