"""Adaptive sampling: the batch's variance updates are the GP's own, and the picks go where
the surrogate knows least."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor

from inflatables.design.adaptive import _columns, select
from inflatables.design.space import DesignSpace
from inflatables.design.surrogate import Surrogate


def _surrogate(x: np.ndarray) -> Surrogate:
    """k/k0 at 6.9 kPa, R/R0 and k0/t of a smooth made-up response on designs ``x``."""
    space = DesignSpace("I")
    values = {
        "k0_over_t": 0.02 * np.exp(0.3 * x[:, 1] - 0.1 * x[:, 2]),
        "k_over_k0@6.9": 1.0 + 0.05 * np.sin(2.5 * x[:, 0]) * np.cos(0.8 * x[:, 1]),
        "R_over_R0@6.9": 1.02 + 0.004 * x[:, 1] + 0.003 * np.sin(x[:, 2]),
        "p_max": np.full(len(x), 6.9),
    }
    return Surrogate(space.bounds, x, values).fit()


def test_the_batch_variance_equals_the_gp_refitted_with_the_picks():
    """After each pick the candidates' variance is what the GP, refitted on the designs and
    the picks with its hyperparameters kept, predicts (the values do not matter)."""
    space = DesignSpace("I")
    x = space.scaled(space.unit_sample(24, seed=2))
    s = _surrogate(x)
    pool = space.candidates(64, seed=5)
    columns = _columns(s, pool)
    picks = [3, 40, 17]
    for j in picks:
        for c in columns:
            c.pick(j)
    for c in columns:
        gp = s._model(c.quantity)
        noise = float(gp.kernel_.k2.noise_level)
        train = np.vstack([gp.X_train_, c.units[picks]])
        refit = GaussianProcessRegressor(gp.kernel_, optimizer=None, alpha=gp.alpha)
        refit.fit(train, np.zeros(len(train)))
        _, std = refit.predict(c.units, return_std=True)
        prior = float(gp.kernel_.k1.diag(c.units[:1])[0])
        assert c.diag == pytest.approx(std**2 - noise, rel=1e-6, abs=1e-9 * prior)
        assert np.all(c.diag[picks] < 2 * noise)  # a pick is now known to the noise


def test_the_picks_fill_the_part_of_the_space_without_designs():
    """Designs only where r/t < 1.25 (half the box): the first picks lie in the empty
    half, no pick repeats, and the scores fall as the batch fills it."""
    space = DesignSpace("I")
    x = space.scaled(space.unit_sample(64, seed=2))
    x = x[x[:, 0] < 1.25]
    s = _surrogate(x)
    pool = space.candidates(512, seed=5)
    idx, scores = select(s, pool, 8)
    assert len(set(idx)) == 8
    assert np.all(pool[idx[:4], 0] > 1.25)
    assert scores[0] > scores[-1] and scores == sorted(scores, reverse=True)
    with pytest.raises(ValueError, match="m = -1"):
        select(s, pool, -1)


@pytest.mark.slow
def test_a_quantity_at_a_pressure_the_candidate_cannot_hold_does_not_count():
    """Where the surrogate of the highest pressure held says a design balloons before
    6.9 kPa, its R/R0 there is no reason to pick it."""
    space = DesignSpace("I")
    x = space.scaled(space.unit_sample(32, seed=2))
    s = _surrogate(x)
    s.values["p_max"] = np.where(x[:, 1] > 5.5, 3.4, 6.9)  # wide particles balloon
    s.values["R_over_R0@6.9"][x[:, 1] > 5.5] = np.nan
    s.values["k_over_k0@6.9"][x[:, 1] > 5.5] = np.nan
    s.values["R_over_R0@3.4"] = 1.01 + 0.002 * x[:, 1]  # every design holds 3.4 kPa
    s = Surrogate(s.bounds, s.x, s.values).fit()
    pool = space.candidates(256, seed=5)
    columns = {c.quantity: c for c in _columns(s, pool)}
    weight = columns["R_over_R0@6.9"].weight
    assert weight[pool[:, 1] > 6.5].max() < 0.05 and weight[pool[:, 1] < 4.5].min() > 0.95
    assert columns["R_over_R0@3.4"].weight.min() > 0.95
