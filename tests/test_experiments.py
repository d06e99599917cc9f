"""Loading the authors' type I measurements and the agreement measures."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import REFERENCE
from inflatables.experiments import DataError, Measured, agreement, load_k_vs_p, load_type_i
from inflatables.units import PSI_IN_KPA

HEADER = "#pressure(psi), radius, err, stiffness (N/mm), error 2mm displacement\n"


def test_reference_type_i_data_load_in_kpa():
    root = REFERENCE / "Inflatable-particles"
    if not root.exists():
        pytest.skip(f"reference data not found at {root} (clone with ../shared beside it)")
    data = load_type_i(root)
    assert sorted(data) == [0.0, 0.5, 1.0, 2.0]
    m = data[0.0]
    assert np.isclose(m.pressure_kpa[-1], PSI_IN_KPA) and len(m.k) == 11
    assert np.isclose(m.k0, 0.140974757) and np.isclose(data[2.0].k_over_k0[-1], 1.2052, atol=1e-4)


@pytest.mark.parametrize(
    "body, words",
    [
        ("0 0 0 0.14 0.001\n0.1 0 0 x 0.002\n", "line 3: non-numeric"),
        ("0 0 0 0.14 0.001\n0.1 0 0 0.13\n", "line 3: expected 5 columns"),
        ("0 0 0 0.14 0.001\n0.2 0 0 0.13 0.001\n0.1 0 0 0.12 0.001\n", "increase strictly"),
        ("0 0 0 0.14 0.001\n0 0 0 0.13 0.001\n", "increase strictly"),
        ("0.1 0 0 0.14 0.001\n", "first pressure must be 0 psi"),
        ("", "no data rows"),
    ],
)
def test_malformed_files_name_the_file_and_line(tmp_path, body, words):
    path = tmp_path / "k_vs_P_bad.txt"
    path.write_text(HEADER + body)
    with pytest.raises(DataError, match=words) as info:
        load_k_vs_p(path)
    assert str(path) in str(info.value)


def test_missing_data_is_a_clear_error(tmp_path):
    with pytest.raises(DataError, match="not found"):
        load_type_i(tmp_path)


def test_agreement_measures():
    m = Measured(None, np.array([0.0, 1.0, 2.0]), np.array([1.0, 1.1, 1.2]), np.zeros(3))
    same = agreement([0.0, 2.0], [1.0, 1.2], m)  # linear interpolation hits 1.1 exactly
    assert same["rms_k_over_k0"] < 1e-12 and same["rms_rel_k"] < 1e-12
    double = agreement([0.0, 1.0, 2.0], [2.0, 2.2, 2.4], m)
    assert double["rms_k_over_k0"] < 1e-12 and np.isclose(double["rms_rel_k"], 1.0)
    assert np.isclose(double["k0_ratio"], 2.0)
    off = agreement([0.0, 1.0, 2.0], [1.0, 1.0, 1.0], m)
    assert np.isclose(off["rms_k_over_k0"], np.sqrt((0.1**2 + 0.2**2) / 3))
    with pytest.raises(ValueError, match="spans"):
        agreement([0.0, 1.0], [1.0, 1.0], m)
