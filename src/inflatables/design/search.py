"""The search of a design problem (:func:`search`): the designs that maximise the
probability, under the surrogate's Gaussian predictive distributions, that every target
is met (and that the particle holds the highest target pressure), the targets treated
as independent: scipy's differential evolution over the free variables' box for the
best design, then a dense Sobol sample of the box polished locally (L-BFGS-B) for the
distinct runners-up.
"""

from __future__ import annotations

import numpy as np

from .problem import Candidate, Problem
from .targets import DesignError

INFEASIBLE = 1e30  # the search's objective where a design makes no particle


def search(problem: Problem, n: int = 5, seed: int = 0, round_: int = 1) -> list[Candidate]:
    """The ``n`` best distinct designs, best first (module docstring): differential
    evolution for the best, a Sobol sample of 4096 points polished locally for the
    runners-up (distinct: at least 0.1 apart in the unit cube of the free ratios; the same
    shape at another t is the same design)."""
    from threadpoolctl import threadpool_limits

    # the GPs' small triangular solves: BLAS threads only cost (15x on a busy 2-core box)
    with threadpool_limits(1, user_api="blas"):
        return _search(problem, n, seed, round_)


def _search(problem: Problem, n: int, seed: int, round_: int) -> list[Candidate]:
    from scipy.optimize import differential_evolution, minimize
    from scipy.stats import qmc

    d = len(problem.free)
    if d == 0:
        return [problem.candidate(np.zeros((1, 0)), round_)]

    def objective(u):
        value = -problem.log_probability(np.atleast_2d(u))
        return np.where(np.isfinite(value), np.minimum(value, 0.1 * INFEASIBLE), INFEASIBLE)

    def vectorised(u_t):  # differential_evolution's vectorized layout: (d, S)
        return objective(u_t.T)

    best = differential_evolution(vectorised, [(0.0, 1.0)] * d, seed=seed, maxiter=200,
                                  popsize=20, tol=1e-8, polish=False, vectorized=True,
                                  updating="deferred")  # fmt: skip
    starts = qmc.Sobol(d, scramble=True, seed=seed).random_base2(12)
    values = objective(starts)
    shape = [i for i, name in enumerate(problem.free) if name != "t"] or list(range(d))

    def distinct(u, others):  # apart in shape: a design scaled is the same design
        return all(np.linalg.norm(u[shape] - v[shape]) >= 0.1 for v in others)

    chosen = [np.asarray(best.x)]
    for i in np.argsort(values):
        if len(chosen) >= 2 * n or values[i] >= INFEASIBLE:
            break
        if distinct(starts[i], chosen):
            chosen.append(starts[i])
    step = 1e-6

    def value_and_gradient(u):  # one batch per iteration: u and its d steps
        ahead = np.minimum(u + step, 1.0)  # a forward step that stays in the box,
        forward = ahead > u  # or at its upper bound a backward one
        points = np.tile(u, (d, 1))
        np.fill_diagonal(points, np.where(forward, ahead, u - step))
        f = objective(np.vstack([u, points]))
        return float(f[0]), (f[1:] - f[0]) / np.where(forward, ahead - u, -step)

    polished = []
    for u0 in chosen:
        res = minimize(value_and_gradient, u0, jac=True, method="L-BFGS-B",
                       bounds=[(0.0, 1.0)] * d, options={"maxiter": 200})  # fmt: skip
        u = res.x if res.fun <= float(objective(u0)[0]) else u0
        polished.append((float(objective(u)[0]), u))
    polished.sort(key=lambda item: item[0])
    out: list[np.ndarray] = []
    for value, u in polished:
        if value >= INFEASIBLE or not distinct(u, out):
            continue
        if problem.feasible(*problem.decode(u[None, :]), full=True)[0]:
            out.append(u)
        if len(out) == n:
            break
    if not out:
        raise DesignError("no design within the bounds and fabrication limits makes a "
                          "particle: widen --bounds or the walls")  # fmt: skip
    return [problem.candidate(u[None, :], round_) for u in out]
