"""Fitting laws to homogeneous test data: recovery of known constants, data errors."""

from __future__ import annotations

import numpy as np
import pytest

from inflatables.materials.fit import TestData, TestDataError, fit_material, read_test_data
from inflatables.materials.homogeneous import nominal_stress

TRUE_YEOH = (0.015, 0.0005, 0.00002)  # MPa
RANGES = {"uniaxial": 4.0, "planar": 3.0, "equibiaxial": 2.5}


def synthetic(law, constants, noise=0.0, seed=1, points=25):
    rng = np.random.default_rng(seed)
    data = []
    for mode, top in RANGES.items():
        lam = np.linspace(1.05, top, points)
        stress = nominal_stress(law, constants, mode, lam) + rng.normal(0, noise, lam.size)
        data.append(TestData(mode, lam, stress))
    return data


def test_noisy_yeoh_data_give_back_the_constants_within_their_standard_errors():
    fit = fit_material("yeoh", synthetic("yeoh", TRUE_YEOH, noise=2e-4))
    z = (np.array(fit.constants) - TRUE_YEOH) / np.array(fit.standard_errors)
    assert np.all(np.abs(z) < 3), z
    assert fit.residual_std == pytest.approx(2e-4, rel=0.25)  # s estimates the noise
    assert fit.stability.stable and len(fit.cases) == 3
    assert all(c.r_squared > 0.9999 for c in fit.cases)
    # the correlation matrix is one on the diagonal and within [-1, 1]
    assert np.allclose(np.diag(fit.correlation), 1) and np.all(np.abs(fit.correlation) <= 1 + 1e-12)


def test_noise_free_data_are_fitted_exactly():
    fit = fit_material("neo-hookean", synthetic("neo-hookean", (0.03,)))
    assert fit.constants[0] == pytest.approx(0.03, rel=1e-10)
    ogden = fit_material("ogden", synthetic("ogden", (0.025, 3.0)), terms=1)
    assert np.allclose(ogden.constants, (0.025, 3.0), rtol=1e-6)


def test_held_constants_stay_and_have_no_error():
    fit = fit_material("yeoh", synthetic("yeoh", TRUE_YEOH, noise=2e-4), fit=("C10", "C20"),
                       fixed={"C30": 0.0})  # fmt: skip
    assert fit.constants[2] == 0.0 and fit.standard_errors[2] == 0.0
    assert fit.fitted == (True, True, False)


def test_bad_fit_requests_are_named():
    data = synthetic("yeoh", TRUE_YEOH)
    with pytest.raises(ValueError, match="C40"):
        fit_material("yeoh", data, fit=("C40",))
    with pytest.raises(ValueError, match="weighting"):
        fit_material("yeoh", data, weighting="log")
    with pytest.raises(ValueError, match="terms"):
        fit_material("ogden", data, terms=5)
    with pytest.raises(ValueError, match="more points than"):
        fit_material("yeoh", [TestData("uniaxial", np.array([1.1, 1.2]), np.array([1.0, 2.0]))])


def test_csv_units_and_columns(tmp_path):
    f = tmp_path / "uni.csv"
    f.write_text("# a comment\nstrain_percent,nominal_stress_psi\n10,1.0\n50,2.0\n")
    (case,) = read_test_data(f, mode="uniaxial")
    assert case.mode == "uniaxial"
    assert np.allclose(case.stretch, [1.1, 1.5])
    assert np.allclose(case.stress, [6.894757293168361e-3, 2 * 6.894757293168361e-3])
    g = tmp_path / "all.csv"
    g.write_text("mode,stretch,stress (kPa)\nuniaxial,1.5,10\nplanar,1.5,12\n")
    cases = {c.mode: c for c in read_test_data(g)}
    assert set(cases) == {"uniaxial", "planar"} and cases["planar"].stress[0] == 0.012


@pytest.mark.parametrize(
    "text, match",
    [
        ("stretch,stress\n1.1,2\n", "stress column with a unit"),
        ("elongation,stress_kPa\n1.1,2\n", "no stretch column"),
        ("mode,stretch,stress_kPa\nshear,1.1,2\n", "mode = 'shear'"),
        ("mode,stretch,stress_kPa\nuniaxial,abc,2\n", "row 2: expected numbers"),
        ("stretch,stress_kPa\n1.1,2\n", "no 'mode' column"),
        ("mode,stretch,stress_kPa\nuniaxial,-1,2\n", "must be > 0"),
    ],
)
def test_malformed_test_data_are_refused(tmp_path, text, match):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(TestDataError, match=match):
        read_test_data(f)
    with pytest.raises(TestDataError, match="not found"):
        read_test_data(tmp_path / "missing.csv")


def test_a_fit_worse_than_a_constant_is_not_a_result_and_an_offset_is_flagged():
    """Issue 29: stress falling from 60 kPa at stretch 1 was fitted with R^2 = -1.67 and
    called stable. Now the offset at stretch 1 is flagged before the fit and R^2 < 0 is an
    error; clean data give neither."""
    from inflatables.materials.fit import data_warnings, fit_problems

    lam = np.linspace(1.0, 3.0, 15)
    falling = TestData("uniaxial", lam, (60.0 - 20.0 * (lam - 1.0)) * 1e-3, "falling.csv")
    (warning,) = data_warnings([falling])
    assert "falling.csv (uniaxial): the stress at stretch 1 is 60 kPa, 100% of the largest" \
        in warning
    errors, _ = fit_problems(fit_material("yeoh", [falling]))
    assert len(errors) == 1 and "worse than a constant stress" in errors[0]
    assert "R^2 = -1." in errors[0]
    clean = synthetic("yeoh", (0.0145, 0.0001, 0.0))
    assert data_warnings(clean) == []
    assert fit_problems(fit_material("yeoh", clean)) == ([], [])
