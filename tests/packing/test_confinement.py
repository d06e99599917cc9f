"""Several plates on one particle: the two-plate run is the package's compression; four
plates at 90 degrees press a hollow particle harder than four independent contacts; the
angular compliance fitted on equal sets predicts an unequal one."""

from __future__ import annotations

import numpy as np
import pytest

from inflatables.geometry.particles import TypeI
from inflatables.models.contact import FlatContact
from inflatables.models.continuum import ContinuumModel
from inflatables.packing.confinement import angular_compliance, confine, plate_angles, predict


def test_plate_sets_are_checked():
    assert plate_angles(4) == (0.0, 90.0, 180.0, 270.0)
    assert plate_angles((0, 135, 225)) == (0.0, 135.0, 225.0)
    with pytest.raises(ValueError, match="symmetric about 0"):
        plate_angles((0, 100, 240))
    with pytest.raises(ValueError, match="at least 2"):
        plate_angles(1)
    with pytest.raises(ValueError, match="indentation"):
        confine(TypeI(), 0.0, indentation=-1.0)


@pytest.mark.slow
def test_confinement_two_plates_match_the_compression_and_four_stiffen():
    spec = TypeI()
    out = confine(spec, 0.0, plates=(2, 3, 4, 5, 6, (0, 135, 225)), indentation=1.0,
                  steps=2, mesh_size=3.0)  # fmt: skip
    # the two-plate run on the mirrored eighth is the package's frictionless compression
    # on that eighth, closure c = 2 delta: the same discretisation, to the solver's tolerance
    from inflatables.experiment.simulate import simulate

    curve = simulate(spec, ContinuumModel(contact=FlatContact(friction=0.0)), [0.0],
                     mesh_size=3.0, protocol={"step": 1.0, "closure": 2.0},
                     jobs=1).curves[0].records[0]  # fmt: skip
    assert np.allclose(out[2].forces[1:, 0], np.asarray(curve.forces)[1:], rtol=1e-5)
    assert np.allclose(out[2].forces[:, 0], out[2].forces[:, 1], rtol=1e-6)
    # four plates: equal forces, each well above one contact's (the ring cannot ovalise)
    four = out[4].forces[-1]
    assert np.ptp(four) < 0.01 * four.mean()
    ratio = four.mean() / out[2].forces[-1].mean()
    assert 1.2 < ratio < 1.8, ratio
    # the unequal set (0, 135, 225) balances along x: F_0 = 2 cos(45) F_135
    f = out[(0, 135, 225)].forces[-1]
    assert np.isclose(f[0], 2 * np.cos(np.pi / 4) * f[1], rtol=2e-3)
    law = predict(out[2], (0, 135, 225), 1.0)
    assert np.isclose(law[0], 2 * np.cos(np.pi / 4) * law[1], rtol=1e-6)
    assert np.abs(law - f).max() > 0.1 * f.max()  # independent contacts: over 10% off
    # the angular compliance fitted on the equal sets reproduces them exactly and
    # predicts the unequal set it was not fitted on to 5% of its largest force
    body = angular_compliance(out)
    for n in (2, 3, 4, 5, 6):
        assert np.allclose(body.forces(out[n].angles, 1.0), out[n].mean_force[-1], rtol=1e-9)
    assert np.abs(body.forces((0, 135, 225), 1.0) - f).max() < 0.05 * f.max()
