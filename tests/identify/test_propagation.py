"""The material's uncertainty carried into k(p): exact where k scales with the modulus."""

from __future__ import annotations

import numpy as np
import pytest

from inflatables import ContinuumModel, TypeI, simulate
from inflatables.identify.propagation import material_band
from inflatables.materials.files import Uncertainty
from inflatables.materials.material import Material


@pytest.fixture(scope="module")
def result():
    model = ContinuumModel(material=Material("neo-hookean", (0.03,)))
    return simulate(TypeI(), model, "0,0.25psi", mesh_size=3.0, protocol={"closure": 0.7})


@pytest.mark.slow
def test_first_order_band_at_zero_pressure_is_the_modulus_error(result):
    """At p = 0, k is proportional to C10: std(k0) = k0 std(C10) / C10."""
    band = material_band(result, Uncertainty(standard_errors=(0.003,)))
    k0 = result.curves[0].stiffness[0]
    assert band.kind == "standard error" and band.runs == 1
    assert band.k_high[0] - band.k[0] == pytest.approx(0.1 * k0, rel=1e-3)
    assert np.all(band.k_low <= band.k) and np.all(band.k <= band.k_high)
    assert band.radius_high[0] == pytest.approx(band.radius[0])  # no pressure, no growth


@pytest.mark.slow
def test_a_band_is_the_envelope_of_its_ends(result):
    band = material_band(result, Uncertainty(band={"C10": (0.03, 0.06)}))
    k0 = result.curves[0].stiffness[0]
    assert band.kind == "range" and band.runs == 1
    assert band.k_high[0] == pytest.approx(2 * k0, rel=1e-6) and band.k_low[0] == k0
    # a stiffer material grows less at the same pressure
    assert band.radius_low[1] < band.radius[1] == band.radius_high[1]


def test_no_uncertainty_is_an_error(result):
    with pytest.raises(ValueError, match="nothing to propagate"):
        material_band(result, Uncertainty())
