"""Closed-form homogeneous tests of the laws, and the stability check."""

from __future__ import annotations

import numpy as np
import pytest

from inflatables.materials.homogeneous import MODES, nominal_stress, stability, tangent
from inflatables.materials.laws import LAWS, get_law

LAMBDA = np.linspace(0.5, 3.0, 11)


@pytest.mark.parametrize(
    "mode, exponent", [("uniaxial", -2.0), ("planar", -3.0), ("equibiaxial", -5.0)]
)
def test_neo_hookean_closed_forms(mode, exponent):
    """Incompressible neo-Hookean: P = 2 C10 (lambda - lambda^e), e = -2, -3, -5."""
    c10 = 0.03
    expected = 2 * c10 * (LAMBDA - LAMBDA**exponent)
    assert np.allclose(nominal_stress("neo-hookean", (c10,), mode, LAMBDA), expected, rtol=1e-12)


def test_mooney_rivlin_uniaxial_closed_form():
    c10, c01 = 0.02, 0.005
    expected = 2 * (LAMBDA - LAMBDA**-2) * (c10 + c01 / LAMBDA)
    assert np.allclose(nominal_stress("mooney-rivlin", (c10, c01), "uniaxial", LAMBDA), expected)


CONSTANTS = {"neo-hookean": (0.03,), "mooney-rivlin": (0.02, 0.004),
             "yeoh": (0.0145, 0.0004, 0.00002), "ogden": (0.02, 2.5, 0.005, -1.5)}  # fmt: skip


@pytest.mark.parametrize("law", sorted(LAWS))
def test_uniaxial_agrees_with_the_law_s_own_formula(law):
    c = CONSTANTS[law]
    ours = nominal_stress(law, c, "uniaxial", LAMBDA)
    theirs = [get_law(law).uniaxial_nominal_stress(c, float(lam)) for lam in LAMBDA]
    assert np.allclose(ours, theirs, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("law", sorted(LAWS))
def test_small_strain_tangent_is_three_mu_in_uniaxial(law):
    """dP/dlambda at lambda = 1: 3 mu (uniaxial), 4 mu (planar), 6 mu (equibiaxial)."""
    c = CONSTANTS[law]
    mu = get_law(law).shear_modulus(c)
    for mode, factor in (("uniaxial", 3), ("planar", 4), ("equibiaxial", 6)):
        assert tangent(law, c, mode, np.array([1.0]))[0] == pytest.approx(factor * mu, rel=1e-6)


def test_one_term_ogden_with_alpha_2_is_neo_hookean():
    for mode in MODES:
        assert np.allclose(nominal_stress("ogden", (0.06, 2.0), mode, LAMBDA),
                           nominal_stress("neo-hookean", (0.03,), mode, LAMBDA))  # fmt: skip


def test_stability_of_a_stable_and_an_unstable_law():
    assert stability("neo-hookean", (0.03,), 5.0).stable
    c10, c20 = 0.015, -0.003
    check = stability("yeoh", (c10, c20, 0.0), 3.0)
    assert not check.stable and set(check.unstable) == set(MODES)
    # uniaxial: W1 = C10 + 2 C20 (I1 - 3) vanishes at I1 - 3 = C10 / (2 |C20|) = 2.5; the
    # tangent turns negative before that stretch (lambda^2 + 2/lambda - 3 = 2.5)
    lam = np.linspace(1, 3, 20001)
    zero = lam[np.argmin(np.abs(lam**2 + 2 / lam - 3 - c10 / (2 * -c20)))]
    low, high = check.limits["uniaxial"]
    assert 1.0 < high < zero and low > 1 / 3
    assert "UNSTABLE" in check.text()
    with pytest.raises(ValueError, match="max_stretch"):
        stability("yeoh", (c10, c20, 0.0), 0.5)


def test_bad_stretch_and_mode_are_named():
    with pytest.raises(ValueError, match="stretch"):
        nominal_stress("neo-hookean", (0.03,), "uniaxial", np.array([0.0]))
    with pytest.raises(ValueError, match="mode = 'shear'"):
        nominal_stress("neo-hookean", (0.03,), "shear", LAMBDA)
