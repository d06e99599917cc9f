"""The numbered examples, each run at smoke size and held to one number, as scikit-fem does."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_example_01_runs_at_smoke_size(capsys):
    _load("01_spring_network_type_i").main(["--quick"])
    out = capsys.readouterr().out
    assert out.count("\n") == 3  # header + r/t = 0 and 2


@pytest.mark.slow
def test_example_01_spring_network_k0():
    tables = _load("01_spring_network_type_i").main(["--quick"])
    assert tables[0.0, 0.0]["k_N_per_mm"][0] == pytest.approx(0.18832, rel=1e-4)
    assert tables[0.0, 0.0]["k_over_k0"][-1] < 1 < tables[0.0, 2.0]["k_over_k0"][-1]


@pytest.mark.slow
def test_example_02_continuum_signs_of_dk_dp():
    tables = _load("02_continuum_type_i").main(["--quick"])
    sharp, round_ = tables["Ecoflex Yeoh", 0.0], tables["Ecoflex Yeoh", 2.0]
    assert sharp["k_N_per_mm"][0] == pytest.approx(0.14621, rel=1e-4)
    assert sharp["k_over_k0"][1] < 1 < round_["k_over_k0"][1]


@pytest.mark.slow
def test_example_03_type_ii_stiffens_and_grows():
    table = _load("03_type_ii_particle").main(["--quick"])
    # closed by 2 mm, the experiments (1.1010 when it closed by 10% of 2R, 4 mm)
    assert table["k_over_k0"][1] == pytest.approx(1.0648, abs=1e-3)
    assert table["radius_mm"][1] / table["radius_mm"][0] == pytest.approx(1.0045, abs=2e-4)


@pytest.mark.slow
def test_example_04_the_lattice_loads_later_than_flat_plates():
    k0 = _load("04_contact_models").main(["--quick"])
    assert k0["rough lattice"] == pytest.approx(0.18832, rel=1e-4)
    assert k0["flat, mu = 0.15"] / k0["flat, sticking"] == pytest.approx(0.9755, abs=0.005)


@pytest.mark.slow
def test_example_05_ogden_block_matches_its_closed_form():
    out = _load("05_ogden_material").main(["--quick"])
    assert out["block_kPa_at_1.5"] == pytest.approx(out["closed_form_kPa"][1.5], rel=2e-3)
