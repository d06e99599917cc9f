"""The continuum model: the symmetry reduction and its options."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import eighth_and_full_k0
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.materials.material import Material
from inflatables.models.contact import FlatContact
from inflatables.models.continuum import ContinuumModel


@pytest.mark.slow
def test_eighth_and_mirrored_full_model_give_the_same_k():
    eighth, full = eighth_and_full_k0(TypeI.from_ratios(r_over_t=2.0), 2.0)
    assert np.isclose(eighth, full, rtol=1e-6)


def test_continuum_options_are_validated():
    with pytest.raises(ValueError, match="law"):
        Material("no-such-law", (0.03,))
    with pytest.raises(ValueError, match="constant"):
        Material("yeoh", (0.03,))
    with pytest.raises(ValueError, match="shear modulus"):
        Material("mooney-rivlin", (0.01, -0.02))
    with pytest.raises(ValueError, match="friction"):
        ContinuumModel(contact=FlatContact(friction=-1.0))
    with pytest.raises(ValueError, match="needs a mesh"):
        ContinuumModel().build(mesh_particle(TypeI(), 2.0), TypeI())
