"""Material files: presets, round trips, and what a malformed file is told."""

from __future__ import annotations

import json

import numpy as np
import pytest

from inflatables.materials.files import (
    FORMAT,
    PRESETS,
    MaterialFile,
    MaterialFileError,
    Uncertainty,
    find_material,
    read_material,
    write_material,
)
from inflatables.materials.material import Material


def test_presets_are_files_with_a_source_and_a_band():
    assert PRESETS["paper-neo-hookean"].constants == (0.03,)
    assert PRESETS["ecoflex-0050-yeoh"].constants == (0.0145, 0.0001, 0.0)
    for name in PRESETS:
        entry = find_material(name)
        assert entry.material == PRESETS[name]
        assert entry.material.source and entry.uncertainty.note
        assert entry.uncertainty.band["C10"] == (0.0145, 0.03)  # the factor 2 we read


def test_a_material_file_reads_back_what_was_written(tmp_path):
    material = Material("ogden", (0.02, 2.5, 0.004, -1.5), kappa_ratio=500.0, source="test")
    unc = Uncertainty((0.001, 0.1, 0.0005, 0.05),
                      tuple(map(tuple, np.eye(4) * 0.5 + 0.5)), note="made up")  # fmt: skip
    path = write_material(tmp_path / "m.json", MaterialFile("m", material, unc, fit={"a": 1}))
    back = read_material(path)
    assert back.material == material
    assert np.allclose(back.uncertainty.standard_errors, unc.standard_errors)
    assert np.allclose(back.uncertainty.covariance(), unc.covariance())
    assert back.fit == {"a": 1}
    data = json.loads(path.read_text())
    assert data["constants"]["mu_1"] == {"value": 20.0, "unit": "kPa"}  # moduli in kPa
    assert data["constants"]["alpha_1"] == {"value": 2.5, "unit": "-"}


GOOD = {"format": FORMAT, "law": "neo-hookean", "constants": {"C10": {"value": 30, "unit": "kPa"}}}


@pytest.mark.parametrize(
    "change, match",
    [
        ({"format": "x"}, "format"),
        ({"law": "hooke"}, "law = 'hooke'"),
        ({"constants": {"C01": 1.0}}, "takes C10"),
        ({"constants": {"C10": {"value": 30, "unit": "GPa"}}}, "unknown pressure unit"),
        ({"constants": {"C10": {"value": -30, "unit": "kPa"}}}, "shear modulus"),
        ({"uncertainty": {"band": {"C10": {"low": 40, "high": 50}}}}, "does not contain"),
        ({"uncertainty": {"standard_errors": {"C10": -1}}}, ">= 0"),
    ],
)
def test_malformed_material_files_are_refused(tmp_path, change, match):
    f = tmp_path / "bad.json"
    f.write_text(json.dumps({**GOOD, **change}))
    with pytest.raises(MaterialFileError, match=match):
        read_material(f)


def test_unreadable_material_files_are_named(tmp_path):
    f = tmp_path / "bad.json"
    f.write_text("{not json")
    with pytest.raises(MaterialFileError, match="not valid JSON"):
        read_material(f)
    with pytest.raises(MaterialFileError, match="neither a preset"):
        find_material(tmp_path / "missing.json")
    exponent = {"format": FORMAT, "law": "ogden",
                "constants": {"mu_1": {"value": 30, "unit": "kPa"},
                              "alpha_1": {"value": 2, "unit": "kPa"}}}  # fmt: skip
    f.write_text(json.dumps(exponent))
    with pytest.raises(MaterialFileError, match="plain"):
        read_material(f)
