"""The study packing-inflation (quick): packings of r/t = 0 and 2 particles on LAMMPS."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from inflatables.cli import main
from inflatables.packing.engine import INSTALL, available


@pytest.mark.slow
@pytest.mark.skipif(not available(), reason=f"LAMMPS is not installed: {INSTALL}")
def test_packing_study_moduli_follow_the_particles_stiffness(tmp_path, capsys):
    """With linear contacts f = 2 k delta, a packing inflated uniformly at a fixed area
    fraction is the same packing scaled (R grows) with every contact k(p)/k(0) as stiff:
    its bulk modulus B(p)/B(0) is the particle's k/k0 (up to the FIRE path, 2%). The
    r/t = 0 particle softens and so does its packing; the r/t = 2 one stiffens."""
    out = tmp_path / "study"
    assert main(["study", "packing-inflation", "--quick", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "checkerboard" in printed
    with open(out / "packing_moduli.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    by = {(r["design"], r["configuration"]): float(r["bulk_modulus_kPa"]) for r in rows}
    assert len(by) == 8  # 2 designs x (2 uniform + stripe + checkerboard)
    for design, sign in (("r/t=0", -1), ("r/t=2", 1)):
        b0, b1 = by[(design, "uniform 0 kPa")], by[(design, "uniform 6.89 kPa")]
        assert np.sign(b1 - b0) == sign
    k = _k_ratios(out)
    for design in ("r/t=0", "r/t=2"):
        b = by[(design, "uniform 6.89 kPa")] / by[(design, "uniform 0 kPa")]
        assert b == pytest.approx(k[design], rel=0.02)
    for name in ("packing_bulk_modulus.png", "packing_patterns.png", "report.html"):
        assert (out / name).stat().st_size > 5_000
    assert (out / "packings" / "r_t=0" / "stripe" / "seed_0" / "in.packing").is_file()


def _k_ratios(out) -> dict:
    """k(1 psi)/k(0) per design from the study's report of its cases."""
    import json

    from inflatables.studies import STUDIES
    from inflatables.studies.runner import cached_results

    inputs = json.loads((out / "inputs.json").read_text())
    cache = inputs.get("cache")
    cases = STUDIES["packing-inflation"].cases(True, None)
    results = cached_results(cases, cache)
    return {c.label: r.table["k_N_per_mm"][-1] / r.table["k_N_per_mm"][0]
            for c, r in zip(cases, results, strict=True)}
