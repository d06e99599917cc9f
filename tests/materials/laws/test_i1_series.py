"""A law's ``i1_series`` (the polynomial the fused kernels evaluate) is its function."""

from __future__ import annotations

import numpy as np
import pytest

from inflatables.materials.laws import LAWS

CONSTANTS = {"neo-hookean": (0.03,), "yeoh": (0.0145, 0.0007, 0.00005),
             "mooney-rivlin": (0.02, 0.0)}  # fmt: skip


@pytest.mark.parametrize("name", sorted(CONSTANTS))
def test_the_series_is_the_laws_w_and_its_derivatives(name):
    law = LAWS[name]
    assert law.i1_series is not None
    c = np.asarray(law.i1_series(CONSTANTS[name]))
    i1 = np.linspace(3.0, 9.0, 13)
    d = law.function(i1, np.full(i1.shape, 3.0), *CONSTANTS[name])
    n = np.arange(1, c.size + 1)
    delta = (i1 - 3.0)[:, None]
    w = (c * delta**n).sum(axis=1)
    w1 = (n * c * delta ** (n - 1)).sum(axis=1)
    w11 = (n * (n - 1) * c * np.where(n >= 2, delta ** np.maximum(n - 2, 0), 0.0)).sum(axis=1)
    assert np.allclose(w, d.W, rtol=1e-14, atol=1e-18)
    assert np.allclose(w1, d.W1, rtol=1e-14, atol=1e-18)
    assert np.allclose(w11, np.broadcast_to(d.W11, i1.shape), rtol=1e-14, atol=1e-18)
    assert np.all(np.asarray(d.W2) == 0)


def test_a_law_of_i2_has_no_series():
    assert LAWS["mooney-rivlin"].i1_series((0.02, 0.01)) is None
    assert LAWS["ogden"].i1_series is None
