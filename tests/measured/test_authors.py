"""Loading the authors' type I measurements and the agreement measures."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import REFERENCE
from inflatables.measured.authors import DataError, Measured, agreement, load_k_vs_p, load_type_i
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


def test_type_ii_formats(tmp_path):
    """The authors' type II layout: label key with trailing comments, mean_<L>.txt files
    whose commented-out data rows are comments."""
    from inflatables.measured.authors import load_type_ii

    folder = tmp_path / "Experimental data" / "Type II particles"
    folder.mkdir(parents=True)
    (folder / "particle_label-key.txt").write_text(
        "# label r/t Ra/t R/t H/t\nA 1.5 6 10 5\nN 1.5 6 10 5 #scale 1.25x\nK 3 12 20 10"
    )
    (folder / "mean_A.txt").write_text(
        "# p(psi) R/R0 err k/k0 err\n0 1 0 1 0\n#0.05 1.001 0 0.99 0\n0.1 1.01 0.002 1.05 0.01\n"
        "0.2 1.03 0.002 1.12 0.02"
    )
    (folder / "mean_N.txt").write_text("0 1 0 1 0\n0.1 1.02 0 0.97 0.01\n")
    key, curves = load_type_ii(tmp_path)
    assert key["N"].comment == "scale 1.25x" and key["K"].Ra_over_t == 12.0
    assert sorted(curves) == ["A", "N"]
    a = curves["A"]
    assert np.allclose(a.pressure_kpa, [0, 0.1 * PSI_IN_KPA, 0.2 * PSI_IN_KPA])
    assert np.allclose(a.k_over_k0, [1, 1.05, 1.12]) and np.allclose(a.radius_ratio[-1], 1.03)
    (folder / "mean_Z.txt").write_text("0 1 0 1 0\n")
    with pytest.raises(DataError, match="mean_Z.txt: label 'Z' is not in"):
        load_type_ii(tmp_path)
    (folder / "mean_Z.txt").unlink()
    (folder / "particle_label-key.txt").write_text("A 1.5 6 10 5\nA 1 6 10 5\n")
    with pytest.raises(DataError, match="line 2: label 'A' appears twice"):
        load_type_ii(tmp_path)


@pytest.mark.parametrize("r_over_t, fillet, sign", [(0.0, "0mm", -1), (2.0, "4mm", +1)])
def test_experiments_have_the_same_sign_of_dk_dp(r_over_t, fillet, sign):
    """The measured k(p) (../shared/reference) falls at r/t = 0 and rises at r/t = 2 by 0.4 psi,
    as the a = 0 network does in test_paper_physics_sign_of_dk_dp_for_a0."""
    from helpers import REFERENCE

    path = (REFERENCE / "Inflatable-particles" / "Experimental data" / "Type I particles"
            / f"k_vs_P_cylinder_fillet_{fillet}.txt")  # fmt: skip
    if not path.exists():
        pytest.skip(f"reference data not found at {path} (clone with ../shared beside it)")
    psi, k = np.loadtxt(path, comments="#", usecols=(0, 3), ndmin=2).T
    assert psi[0] == 0 and np.isclose(psi[-1], 1.0)
    at = int(np.argmin(np.abs(psi - 0.4)))
    assert sign * (k[at] / k[0] - 1) > 0.02


def test_measured_curves_load_from_an_analyze_summary(tmp_path):
    from inflatables.measured.authors import load_measured

    f = tmp_path / "summary.csv"
    f.write_text("pressure_psi,k_N_per_mm,k_std_N_per_mm\n0,0.14,0.002\n0.5,0.12,0.002\n")
    m = load_measured(f)
    assert np.allclose(m.pressure_kpa, [0.0, 3.4473786465841805])
    assert np.allclose(m.k, [0.14, 0.12]) and np.allclose(m.k_std, 0.002)
    f.write_text("p,k_N_per_mm\n0,0.14\n")
    with pytest.raises(DataError, match="pressure_kPa or pressure_psi"):
        load_measured(f)
    f.write_text("pressure_kPa,k_N_per_mm\n1,0.14\n2,0.1\n")
    with pytest.raises(DataError, match="first pressure must be 0"):
        load_measured(f)


def test_the_label_key_as_published_with_its_uncommented_header(tmp_path):
    """The real ``particle_label-key.txt`` starts with an uncommented header line (issue 29:
    it stopped ``study type-ii-paper`` at line 1), has tabs, trailing comments and no final
    newline; a non-numeric line after the data started is still an error."""
    from inflatables.measured.authors import load_label_key

    path = tmp_path / "particle_label-key.txt"
    path.write_text("Particle label, r/t, Ra/t, R/t, H/t\nA\t1.5\t6\t10\t5\n"
                    "N\t1.5\t6\t10\t5  \t\t#scale 1.25x")  # fmt: skip
    key = load_label_key(path)
    assert sorted(key) == ["A", "N"] and key["N"].comment == "scale 1.25x"
    assert key["A"].Ra_over_t == 6.0 and key["N"].h_over_t == 5.0
    path.write_text("Particle label, r/t, Ra/t, R/t, H/t\nA 1.5 6 10 5\nlabel r/t Ra/t R/t H/t\n")
    with pytest.raises(DataError, match="line 3: non-numeric ratio"):
        load_label_key(path)
    table = tmp_path / "k_vs_P_header.txt"
    table.write_text("pressure radius err stiffness err\n0 0 0 0.14 0.001\n0.1 0 0 0.13 0.001")
    assert np.allclose(load_k_vs_p(table).k, [0.14, 0.13])


def test_the_authors_files_load_as_published():
    """Every measured file of ../shared/reference as the authors publish them: the type I
    curves, the label key (uncommented header) and the six type II curves given to us."""
    from inflatables.measured.authors import load_type_ii

    root = REFERENCE / "Inflatable-particles"
    if not root.exists():
        pytest.skip(f"reference data not found at {root} (clone with ../shared beside it)")
    assert len(load_type_i(root)) == 4
    key, curves = load_type_ii(root)
    assert {"A", "C", "E", "G", "L", "N"} <= set(curves) and "K" in key
    assert key["N"].comment == "scale 1.25x" and key["L"].R_over_t == 6.67
    a = curves["A"]
    assert np.isclose(a.pressure_kpa[0], 0) and np.isclose(a.k_over_k0[0], 1.0)
    assert np.isclose(a.k_over_k0[2], 1.207933961)  # 0.4 psi, as the file gives it
