"""The inverse FE fit recovers the constants that made its data."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from inflatables.geometry.particles import TypeI
from inflatables.identify.inverse import (
    MeasuredParticle,
    Setup,
    apply_parameters,
    calibrate,
    check_identifiable,
    forward,
    parameter_kinds,
)
from inflatables.models.fabrication import Fabrication

PARTICLE = TypeI.from_ratios(r_over_t=0.0)
#: Small and quick: a 3 mm mesh, a 0.7 mm closure (two steps), two pressures.
SETUP = Setup("neo-hookean", (0.030,), mesh_size=3.0, protocol=(("closure", 0.7),))
PRESSURES = np.array([0.0, 1.724])  # kPa (0, 0.25 psi)


@pytest.mark.slow
def test_forward_runs_started_warm_fit_what_cold_ones_fit():
    """Issue 31: the Jacobian's columns and the trial points start from a nearby run's
    states (WarmStart); the fit and its k are those of cold starts within 1e-6."""
    truth = forward(SETUP, (0.036,), MeasuredParticle(PARTICLE, PRESSURES, np.ones(2), np.zeros(2)))
    target = MeasuredParticle(PARTICLE, PRESSURES, truth, 0.01 * truth, label="synthetic")
    warm = calibrate([target], SETUP, ("C10",), jobs=1, max_runs=20)
    cold = calibrate([target], SETUP, ("C10",), jobs=1, max_runs=20, warm_start=False)
    assert warm.runs == cold.runs
    assert warm.values[0] == pytest.approx(cold.values[0], rel=1e-6)
    assert np.allclose(warm.k_fitted[0], cold.k_fitted[0], rtol=1e-6, atol=0)


@pytest.mark.slow
def test_k0_scales_with_the_modulus_and_the_fit_finds_it():
    """Synthetic data from C10 = 36 kPa; the fit starts from 30 kPa and must return 36 kPa
    within its (tiny) standard error. At p = 0 k is proportional to the modulus exactly."""
    truth = forward(SETUP, (0.036,), MeasuredParticle(PARTICLE, PRESSURES, np.ones(2), np.zeros(2)))
    start = forward(SETUP, (0.030,), MeasuredParticle(PARTICLE, PRESSURES, np.ones(2), np.zeros(2)))
    assert truth[0] / start[0] == pytest.approx(1.2, rel=1e-6)
    target = MeasuredParticle(PARTICLE, PRESSURES, truth, 0.01 * truth, label="synthetic")
    result = calibrate([target], SETUP, ("C10",), jobs=1, max_runs=20)
    assert result.values[0] == pytest.approx(0.036, rel=1e-4)
    assert result.standard_errors[0] < 1e-4 * 0.036
    assert np.allclose(result.k_fitted[0], truth, rtol=1e-4)
    assert result.material.constants[0] == pytest.approx(0.036, rel=1e-4)
    assert 2 <= result.runs <= 20


def test_parameters_are_named_and_checked():
    assert parameter_kinds("yeoh", 3, ("C10", "cap_thickness"), PARTICLE) == [
        ("material", "MPa"), ("geometry", "mm")
    ]  # fmt: skip
    assert parameter_kinds("yeoh", 3, ("fillet_aspect", "seam_modulus_ratio", "seam_width"),
                           PARTICLE) == [("geometry", "-"), ("fabrication", "-"),
                                         ("fabrication", "mm")]  # fmt: skip
    with pytest.raises(ValueError, match="neither a constant.*nor a fabrication parameter"):
        parameter_kinds("yeoh", 3, ("C01",), PARTICLE)
    kinds = parameter_kinds("neo-hookean", 1, ("seam_modulus_ratio",), PARTICLE)
    with pytest.raises(ValueError, match="seam_modulus_ratio needs a seam"):
        check_identifiable(SETUP, ("seam_modulus_ratio",), kinds)
    kinds = parameter_kinds("neo-hookean", 1, ("inlet_radius",), PARTICLE)
    with pytest.raises(ValueError, match="inlet_radius with a modulus ratio of 1"):
        check_identifiable(replace(SETUP, fabrication=Fabrication(inlet_modulus_ratio=1.0)),
                           ("inlet_radius",), kinds)  # fmt: skip
    names = ("C10", "seam_modulus_ratio", "cap_thickness")
    constants, particle, setup = apply_parameters(
        SETUP, names, parameter_kinds("neo-hookean", 1, names, PARTICLE), (0.04, 2.0, 1.5),
        PARTICLE,
    )  # fmt: skip
    assert constants == (0.04,) and particle.cap == 1.5
    assert setup.fabrication.seam_modulus_ratio == 2.0 and SETUP.fabrication == Fabrication()
    with pytest.raises(ValueError, match="need more points"):
        calibrate([MeasuredParticle(PARTICLE, np.array([0.0]), np.array([0.1]), np.array([0.0]))],
                  SETUP, ("C10",), jobs=1)  # fmt: skip


@pytest.mark.slow
def test_a_fit_out_of_runs_is_an_error_not_a_result():
    from inflatables.identify.inverse import CalibrationError

    target = MeasuredParticle(PARTICLE, PRESSURES, np.array([0.2, 0.15]), np.array([0.001, 0.001]))
    with pytest.raises(CalibrationError, match="max_runs = 2"):
        calibrate([target], SETUP, ("C10",), jobs=1, max_runs=2)


@pytest.mark.slow
def test_a_fit_that_does_not_reach_the_data_is_an_error_with_its_misfit():
    """Issue 29: a fit that ends far from the data (here k(p) rising by half, which no C10
    can give: C10 scales k at every pressure alike) is an error naming the misfit, not a
    material. The same fit with a looser limit is a result whose misfit is reported."""
    from inflatables.identify.inverse import CalibrationError

    truth = forward(SETUP, (0.036,), MeasuredParticle(PARTICLE, PRESSURES, np.ones(2), np.zeros(2)))
    target = MeasuredParticle(PARTICLE, PRESSURES, truth * [1.0, 1.5], 0.01 * truth)
    with pytest.raises(CalibrationError, match=r"does not reach the measurements.*RMS relative "
                       r"error of k of 2\d%"):  # fmt: skip
        calibrate([target], SETUP, ("C10",), jobs=1, max_runs=20, max_misfit=0.1)
    result = calibrate([target], SETUP, ("C10",), jobs=1, max_runs=20, max_misfit=0.5)
    assert 0.18 < result.relative_misfit < 0.21


@pytest.mark.slow
def test_a_fabrication_parameter_is_fitted_like_a_constant():
    """Synthetic k(p) of a particle with a 3 mm seam of modulus ratio 2.5 (C10 known):
    the fit of seam_modulus_ratio from 1.5 returns 2.5, and the fitted setup carries it."""
    setup = replace(SETUP, fabrication=Fabrication(seam_width=3.0, seam_modulus_ratio=2.5))
    probe = MeasuredParticle(PARTICLE, PRESSURES, np.ones(2), np.zeros(2))
    truth = forward(setup, (0.030,), probe)
    assert truth[0] / forward(SETUP, (0.030,), probe)[0] > 1.03  # the seam shows in k0
    start = replace(SETUP, fabrication=Fabrication(seam_width=3.0, seam_modulus_ratio=1.5))
    target = MeasuredParticle(PARTICLE, PRESSURES, truth, 0.01 * truth, label="synthetic")
    result = calibrate([target], start, ("seam_modulus_ratio",), jobs=1, max_runs=16)
    assert result.values[0] == pytest.approx(2.5, rel=2e-3)
    assert result.units == ("-",)
    assert result.fabrication.seam_modulus_ratio == pytest.approx(2.5, rel=2e-3)


@pytest.mark.slow
def test_a_trial_point_that_balloons_is_a_rejected_step_not_the_end():
    """A forward run whose particle cannot hold a measured pressure returns NaN (the
    fit counts it as k = 0 there: a large cost its trust region steps back from); used
    directly, forward says why."""
    from inflatables.identify.inverse import NotHeld, run_forward

    soft = MeasuredParticle(PARTICLE, np.array([0.0, 40.0]), np.ones(2), np.zeros(2), label="soft")
    k = run_forward((SETUP, (0.003,), soft))
    assert k.shape == (2,) and np.isnan(k).all()
    with pytest.raises(NotHeld, match="cannot be held"):
        forward(SETUP, (0.003,), soft)
