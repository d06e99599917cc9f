"""The fillet-sweep study, added to the registry by one file: its quick run finds k falling
with p for sharp corners and rising for round ones, as the paper reports."""

from __future__ import annotations

import csv

import pytest

from inflatables.cli import main
from inflatables.studies.fillet_sweep import fillet_sweep
from inflatables.studies.registry import STUDIES


def test_the_study_is_registered_with_its_cases():
    assert "fillet-sweep" in STUDIES
    assert [c.tag("r_over_t") for c in fillet_sweep()] == [0.25 * i for i in range(9)]


@pytest.mark.slow
def test_quick_sweep_changes_the_sign_of_dk_dp(tmp_path):
    out = tmp_path / "sweep"
    assert main(["study", "fillet-sweep", "--quick", "--jobs", "2", "--quiet",
                 "--out", str(out)]) == 0  # fmt: skip
    with open(out / "summary.csv") as fh:
        rows = {r["case"]: r for r in csv.DictReader(fh)}
    assert rows["r/t=0"]["sign_dk_dp"] == "-" and rows["r/t=2"]["sign_dk_dp"] == "+"
    sharp, round_ = (float(rows[f"r/t={rt}"]["k_over_k0_at_p_max"]) for rt in (0, 2))
    assert sharp < 0.9 and round_ > 1.05  # measured 0.779 and 1.125 at 0.5 psi
