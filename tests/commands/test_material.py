"""``inflatables material fit`` and ``simulate --material FILE``, in process."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from inflatables.cli import main
from inflatables.materials.files import read_material
from inflatables.materials.homogeneous import nominal_stress

TRUE = (0.015, 0.0005, 0.00002)  # Yeoh, MPa


@pytest.fixture(scope="module")
def data_file(tmp_path_factory):
    rng = np.random.default_rng(7)
    path = tmp_path_factory.mktemp("data") / "silicone.csv"
    lines = ["# synthetic Yeoh C10 = 15, C20 = 0.5, C30 = 0.02 kPa; noise 0.2 kPa",
             "mode,stretch,nominal_stress_kPa"]  # fmt: skip
    for mode, top in (("uniaxial", 4.0), ("planar", 3.0), ("equibiaxial", 2.5)):
        lam = np.linspace(1.05, top, 20)
        stress = nominal_stress("yeoh", TRUE, mode, lam) * 1e3 + rng.normal(0, 0.2, lam.size)
        lines += [f"{mode},{a:.6f},{b:.6f}" for a, b in zip(lam, stress, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.slow
def test_material_fit_writes_a_material_file_simulate_takes(tmp_path, data_file, capsys):
    out = tmp_path / "fit"
    assert main(["material", "fit", str(data_file), "--law", "yeoh", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "C10" in printed and "kPa" in printed and "stable" in printed
    for name in ("material.json", "fit.csv", "fit_cases.csv", "fit.png", "inputs.json"):
        assert (out / name).exists(), name
    with open(out / "fit.csv") as fh:
        rows = {r["parameter"]: r for r in csv.DictReader(fh)}
    for name, true in zip(("C10", "C20", "C30"), TRUE, strict=True):
        value, se = float(rows[name]["value"]), float(rows[name]["standard_error"])
        assert rows[name]["unit"] == "kPa" and abs(value - 1e3 * true) < 3 * se
    entry = read_material(out / "material.json")
    assert entry.material.law == "yeoh" and entry.uncertainty.standard_errors is not None
    assert json.loads((out / "material.json").read_text())["fit"]["stability"]["stable"]
    # simulate takes the file; --model follows its law
    sim = tmp_path / "sim"
    code = main(["simulate", "--material", str(out / "material.json"), "--mesh-size", "3",
                 "--pressures", "0kPa", "--quiet", "--no-vtu", "--out", str(sim)])  # fmt: skip
    assert code == 0
    inputs = json.loads((sim / "inputs.json").read_text())
    assert inputs["model"]["model"] == "yeoh"
    assert inputs["model"]["material"]["constants"] == pytest.approx(entry.material.constants)


@pytest.mark.slow
def test_ogden_fit_and_held_constants(tmp_path, data_file):
    out = tmp_path / "ogden"
    assert main(["material", "fit", str(data_file), "--law", "ogden", "--terms", "2",
                 "--out", str(out), "--quiet"]) == 0  # fmt: skip
    assert read_material(out / "material.json").material.constants.__len__() == 4
    held = tmp_path / "held"
    assert main(["material", "fit", str(data_file), "--law", "yeoh", "--fit", "C10,C20",
                 "--fix", "C30=0", "--out", str(held), "--quiet"]) == 0  # fmt: skip
    assert read_material(held / "material.json").material.constants[2] == 0.0


@pytest.mark.parametrize(
    "files, args, words",
    [
        ([], ["--fit", "C40"], "C40"),
        ([], ["--fix", "C30"], "--fix"),
        (["uniaxial=missing.csv"], [], "not found"),
    ],
)
def test_bad_material_fit_input_exits_2_and_writes_nothing(tmp_path, data_file, capsys, files,
                                                          args, words):  # fmt: skip
    out = tmp_path / "x"
    code = main(["material", "fit", str(data_file), *files, "--law", "yeoh", *args, "--out",
                 str(out)])  # fmt: skip
    assert code == 2
    assert words in capsys.readouterr().err
    assert not out.exists()


def test_simulate_refuses_a_bad_material(tmp_path, capsys):
    bad = tmp_path / "m.json"
    bad.write_text('{"format": "inflatables-material/1", "law": "yeoh", "constants": {}}')
    assert main(["simulate", "--material", str(bad), "--out", str(tmp_path / "x")]) == 2
    assert "constants" in capsys.readouterr().err
    assert main(["simulate", "--material", "paper-neo-hookean", "--constants", "30",
                 "--out", str(tmp_path / "x")]) == 2  # fmt: skip
    assert "give one" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_calibrate_writes_the_contracted_files(tmp_path, capsys):
    """`calibrate` on an analyze-style summary.csv: material.json, calibration.csv."""
    data = tmp_path / "summary.csv"
    data.write_text("pressure_kPa,k_N_per_mm,k_std_N_per_mm\n0,0.05,0.001\n1.724,0.047,0.001\n")
    out = tmp_path / "cal"
    code = main(["calibrate", "--particle", "I", "--r-over-t", "0", "--experiments", str(data),
                 "--law", "neo-hookean", "--fit", "C10", "--mesh-size", "3", "--closure-mm",
                 "0.7", "--jobs", "1", "--out", str(out)])  # fmt: skip
    assert code == 0
    printed = capsys.readouterr().out
    assert "forward runs" in printed and "kPa" in printed
    with open(out / "calibration.csv") as fh:
        (row,) = list(csv.DictReader(fh))
    assert row["parameter"] == "C10" and row["unit"] == "kPa" and float(row["value"]) > 0
    entry = read_material(out / "material.json")
    assert entry.material.law == "neo-hookean"
    assert entry.material.constants[0] == pytest.approx(float(row["value"]) * 1e-3)
    assert entry.uncertainty.standard_errors[0] == pytest.approx(
        float(row["standard_error"]) * 1e-3)  # fmt: skip
    for name in ("curves.csv", "calibration.png", "inputs.json"):
        assert (out / name).exists()


@pytest.mark.parametrize(
    "args, words",
    [
        (["--fit", "C01"], "neither a constant"),
        (["--fit", "C10", "--experiments", "missing.txt"], "file not found"),
        (["--fit", "C10", "--law", "ogden"], "no preset"),
    ],
)
def test_bad_calibrate_input_exits_2_and_writes_nothing(tmp_path, capsys, args, words):
    data = tmp_path / "summary.csv"
    data.write_text("pressure_kPa,k_N_per_mm\n0,0.05\n1.724,0.047\n")
    out = tmp_path / "x"
    code = main(["calibrate", "--experiments", str(data), *args, "--out", str(out)])
    assert code == 2
    assert words in capsys.readouterr().err
    assert not out.exists()
