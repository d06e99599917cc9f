"""Adaptive sampling: the designs an atlas should simulate next, where its surrogate is unsure.

A Sobol sample fills the design space evenly, but the surrogate's error is not even: it is
largest near the ballooning boundary (R/R0 and k/k0 steep in the ratios) and in corners
(large fillets, a pillar that fills the ring). :func:`select` picks a batch of designs
from a dense pool of feasible candidates, one at a time, each where the surrogate's
predictive standard deviation, measured against the accuracy the atlas aims at
(:data:`AIMS`), is largest, given the designs already picked. A Gaussian process's
predictive variance does not depend on the values observed, only on where, so the effect
of a picked design on the others is exact before it is simulated: after picking s the
posterior covariance is

    Sigma'(c, c') = Sigma(c, c') - Sigma(c, s) Sigma(s, c') / (Sigma(s, s) + noise),

a pivoted Cholesky update over the candidates (one column per pick, O(candidates x
designs) each), with the fitted hyperparameters kept.

A quantity at pressure P counts at a candidate in proportion to the probability that the
design holds P (from the surrogate of the highest pressure held): a design predicted to
balloon before P has no R/R0 at P to be unsure of, and one near its limit does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import solve_triangular
from scipy.special import ndtr

from .surrogate import Surrogate

#: The accuracy the atlas aims at per quantity (issue 14): k0/t relative, the others
#: absolute. A candidate's score is the largest ratio of a predictive std to its aim.
AIMS = {"k0_over_t": 0.05, "k_over_k0": 0.02, "R_over_R0": 0.005}


@dataclass
class _Column:
    """One quantity's posterior over the candidates: the prior cross-covariance pieces,
    the variance and the pivoted-Cholesky columns of the picks so far."""

    quantity: str
    v: np.ndarray  # (n, m): L^-1 k(X, C), X the training designs, C the candidates
    diag: np.ndarray  # (m,) posterior variance (latent, normalised units)
    scale: np.ndarray  # (m,) std -> the quantity's units, over the aim
    weight: np.ndarray  # (m,) probability that the candidate holds the quantity's pressure
    noise: float
    kernel: Any  # the fitted kernel without its white noise
    units: np.ndarray  # (m, d) the candidates' regression inputs
    picks: list[np.ndarray]

    def score(self) -> np.ndarray:
        return self.weight * self.scale * np.sqrt(np.maximum(self.diag, 0.0))

    def pick(self, j: int) -> None:
        """Condition on a (not yet simulated) observation at candidate ``j``."""
        prior = self.kernel(self.units, self.units[j : j + 1])[:, 0] - self.v.T @ self.v[:, j]
        col = prior - sum((u * u[j] for u in self.picks), np.zeros_like(prior))
        u = col / math.sqrt(max(col[j], 0.0) + self.noise)
        self.picks.append(u)
        self.diag = self.diag - u * u


def _columns(surrogate: Surrogate, candidates: np.ndarray) -> list[_Column]:
    units = surrogate.unit(candidates)
    holds = _holding(surrogate, candidates)
    out = []
    for q in surrogate.quantities:
        base = q.split("@")[0]
        if base not in AIMS or np.isfinite(surrogate.values[q]).sum() < 2:
            continue
        gp = surrogate._model(q)
        latent, noise = gp.kernel_.k1, float(gp.kernel_.k2.noise_level)
        train = gp.X_train_
        v = solve_triangular(gp.L_, latent(train, units), lower=True)
        diag = latent.diag(units) - np.einsum("ij,ij->j", v, v)
        y_std = float(np.atleast_1d(gp._y_train_std)[0])
        if surrogate._logarithmic(q) and base != "k0_over_t":
            # the std of the log times the median, over an absolute aim
            scale = y_std * np.exp(gp.predict(units)) / AIMS[base]
        else:  # an absolute std over an absolute aim, or k0/t's log std over its relative one
            scale = np.full(len(units), y_std / AIMS[base])
        weight = holds(float(q.split("@")[1])) if "@" in q else np.ones(len(units))
        out.append(_Column(q, v, diag, scale, weight, noise, latent, units, []))
    return out


def _holding(surrogate: Surrogate, candidates: np.ndarray):
    """p -> the probability (m,) that each candidate holds pressure p (kPa), from the
    surrogate of the highest pressure held (half a sweep step of slack: it is a step
    function of the sweep's pressures)."""
    step = surrogate.step
    if "p_max" not in surrogate.quantities or np.isfinite(surrogate.values["p_max"]).sum() < 2:
        return lambda p: np.ones(len(candidates))
    mean, std = surrogate.predict("p_max", candidates)

    def probability(p: float) -> np.ndarray:
        return ndtr((mean - p + 0.5 * step) / np.maximum(std, 1e-12))

    return probability


def select(surrogate: Surrogate, candidates: np.ndarray, m: int) -> tuple[list[int], list[float]]:
    """Indices of ``m`` of the ``candidates`` (ratios, (c, d)) to simulate next, best first,
    and the score each had when picked (the largest predictive std over its aim, given
    the picks before it; 1 means at the aim)."""
    if m < 0:
        raise ValueError(f"m = {m}: the number of designs to pick must be >= 0")
    columns = _columns(surrogate, np.asarray(candidates, dtype=float))
    if not columns:
        raise ValueError("the surrogate has no quantity to sample for (k0_over_t, "
                         "k_over_k0@P or R_over_R0@P with 2 designs or more)")  # fmt: skip
    picked: list[int] = []
    scores: list[float] = []
    for _ in range(min(m, len(candidates))):
        score = np.max([c.score() for c in columns], axis=0)
        score[picked] = -np.inf
        j = int(np.argmax(score))
        picked.append(j)
        scores.append(float(score[j]))
        for c in columns:
            c.pick(j)
    return picked, scores
