"""Newton's method on the exact sparse Hessian, with a shift and a backtracking line search.

Each iteration solves ``(H + mu I) d = -g`` with a sparse Cholesky factorisation. The
shift ``mu`` starts at a tiny fraction of the mean diagonal, which makes the rigid-body
modes of a free particle (zero eigenvalues) harmless, and grows tenfold whenever the
factorisation finds the matrix indefinite (a saddle, a buckling wall, a node sliding
over a plate sphere), so that every step is a descent direction; after a successful
iteration it shrinks again and Newton's quadratic convergence returns. The step length
comes from an Armijo backtracking search on the energy, except in the last iterations
where energy differences fall below round-off: a step is then accepted when it lowers
the largest nodal force. An optional cap on the largest nodal displacement per step
keeps the iteration on the branch it starts from when the energy is non-smooth (the
sphere-lattice contact of rough plates).

Given the element dilatations of a mean-dilatation solid (``dilatation``), the iteration
is the condensed three-field (u, theta, p) Newton of :mod:`inflatables.solvers.mixed`:
the dilatations are carried as unknowns, the tangent uses their pressure, and steps are
judged by the l1 merit function of that constrained problem. Converged states are the
same equilibria.

A factorisation is reused while it is valid: with ``reuse_factor`` the first step tries
the factorisation the solver already holds (a back-solve: a friction pass, the next
closure step), and after a step that cut the largest force tenfold (the quadratic
regime) the next step does the same. A reused step is kept only when a full step cuts
the largest force by ``CHORD`` at least; otherwise the iteration refactorises.

Convergence, as for FIRE, is every free node's force magnitude below ``force_tol``.
"""

from __future__ import annotations

import time

import numpy as np

from ..core.contracts import EnergyTerm, MeanDilatation
from ..core.hessian import BlockHessian
from .lagging import Lagging, coupled_step
from .linear import Cholesky, NotPositiveDefinite
from .linesearch import backtrack, backtrack_merit, step_cap
from .mixed import CondensedDilatation
from .result import MinimizeResult, max_node_force, stop_reason

#: Iterations without halving the largest force after which Newton gives up.
STALL = 25
#: A step with a reused factorisation is kept if it cuts the largest force by this factor.
CHORD = 0.25
#: A fresh step that cuts the largest force by this factor lets the next step reuse it.
QUADRATIC = 0.1


def newton_minimize(
    energy: EnergyTerm,
    x0: np.ndarray,
    force_tol: float,
    max_iter: int = 200,
    max_time: float = np.inf,
    fixed: np.ndarray | None = None,
    linear: Cholesky | None = None,
    max_step: float = np.inf,
    armijo: float = 1e-4,
    dilatation: MeanDilatation | None = None,
    reuse_factor: bool = False,
    carried: np.ndarray | None = None,
    lagging: Lagging | None = None,
) -> MinimizeResult:
    """Minimise ``energy`` from ``x0`` (N, 3) until max node force < ``force_tol`` (N).

    Parameters
    ----------
    fixed : optional (N, 3) boolean mask of DOFs held at their initial value.
    linear : a :class:`Cholesky` to reuse (its ordering and symbolic analysis).
    max_step : cap on the largest nodal displacement of one step (mm).
    dilatation : element dilatations to carry as condensed unknowns (module doc).
    reuse_factor : try ``linear``'s current factorisation for the first step.
    carried : the dilatations (M,) to start from (None: those of ``x0``; a predictor
        passes :func:`~inflatables.solvers.mixed.linearised_dilatation`).
    lagging : an energy whose lagged state follows the iterate (:mod:`.lagging`): each
        iteration takes the lag at its iterate and steps with the consistent tangent,
        so the run converges to the state where the lag equals what x implies
        (``energy`` is then ignored: ``lagging.at(x0)`` is used).
    """
    start = time.perf_counter()
    linear = linear or Cholesky()
    x = np.array(x0, dtype=float)
    if lagging is not None:
        energy = lagging.at(x)
    flat_fixed = None if fixed is None else np.asarray(fixed, dtype=bool).ravel()
    e, g = energy.value_and_gradient(x)
    if fixed is not None:
        g = np.where(fixed, 0.0, g)
    fmax = max_node_force(g)
    cond = None if dilatation is None else CondensedDilatation.at(dilatation, x, carried)
    mu_rel = 0.0
    stats = {"factorizations": 0, "evaluations": 1, "shifted": 0, "t_hessian": 0.0,
             "t_solve": 0.0, "reused": 0}  # fmt: skip
    it, message = 0, "converged"
    best, since_best = fmax, 0
    reuse = reuse_factor and linear.has_factor

    coupling = None  # the lag's coupling at the current iterate (set once per iteration)

    def direction(rhs: np.ndarray) -> np.ndarray:
        """The Newton step for ``rhs`` with the factorisation in hand (and the lag's
        coupling, when the lag follows the iterate)."""
        step = linear.solve(rhs)
        if coupling is not None:
            step = coupled_step(linear.solve, coupling, rhs, step, flat_fixed)
            stats["coupled"] = stats.get("coupled", 0) + 1
        return step

    def search(step: np.ndarray, alpha: float):
        """A line search along ``step``: the merit (condensed) or the energy."""
        d = step.reshape(x.shape)
        if cond is not None:
            return backtrack_merit(energy, cond, x, e, fmax, d, fixed, alpha)
        slope = float(g.ravel() @ step)
        if not slope < 0:  # only possible without a definiteness certificate
            return None
        return backtrack(energy, x, e, fmax, d, slope, fixed, armijo, alpha)

    while fmax >= force_tol:
        if since_best >= STALL:
            message = (
                f"stagnated: the largest force has not halved in {STALL} iterations "
                f"(at {fmax:.3e} N: a nearly singular Hessian, or a tolerance below round-off)"
            )
            break
        reason = stop_reason(fmax, it, max_iter, start, max_time, "max_iter")
        if reason:
            message = reason
            break
        it += 1
        rhs = -g.ravel()
        if lagging is not None:
            coupling = lagging.coupling(x)
        found = None
        if reuse:  # a back-solve with the factorisation in hand, kept only if it works
            t0 = time.perf_counter()
            step = direction(rhs)
            stats["t_solve"] += time.perf_counter() - t0
            d = step.reshape(x.shape)
            if step_cap(d, max_step) == 1.0:
                found = search(step, 1.0)
                if found is not None:
                    stats["evaluations"] += found[4]
                    if found[3] <= CHORD * fmax:
                        stats["reused"] += 1
                    else:
                        found = None
        fresh = found is None
        if fresh:
            t0 = time.perf_counter()
            blocks = energy.hessian(x)
            if cond is not None:
                extra = cond.correction(x)
                if extra is not None:
                    blocks = BlockHessian.concatenate([blocks, extra])
            stats["t_hessian"] += time.perf_counter() - t0
            mu_rel = max(mu_rel / 100.0, 1e-12)
            for _attempt in range(40):
                t0 = time.perf_counter()
                try:
                    linear.factor_shifted(blocks, mu_rel, flat_fixed)
                    stats["factorizations"] += 1
                except NotPositiveDefinite:
                    stats["factorizations"] += 1
                    stats["shifted"] += 1
                    # Jump to the shift that last cured an indefinite matrix (a compression
                    # step's first iterations need about the same one each time).
                    hint = linear.shift_hint / 10 if mu_rel < linear.shift_hint / 10 else 0.0
                    mu_rel = max(10 * mu_rel, 1e-8, hint)
                    stats["t_solve"] += time.perf_counter() - t0
                    continue
                if _attempt > 0:
                    linear.shift_hint = mu_rel
                step = direction(rhs)
                stats["t_solve"] += time.perf_counter() - t0
                found = search(step, step_cap(step.reshape(x.shape), max_step))
                if found is not None:
                    stats["evaluations"] += found[4]
                    break
                mu_rel = max(10 * mu_rel, 1e-8)  # line search failed: shorten via the shift
            if found is None:
                message = "no descent step found (line search failed at every shift)"
                break
        assert found is not None
        x_new, e_new, g_new, f_new = found[:4]
        if cond is not None:
            cond.theta, cond.rates, cond.carried = found[5:8]
        if lagging is not None:  # the lag follows the new iterate
            energy, e_new, g_new = lagging.follow(x_new, energy, e_new, g_new)
            if fixed is not None:
                g_new = np.where(fixed, 0.0, g_new)
            f_new = max_node_force(g_new)
        reuse = f_new <= (CHORD if not fresh else QUADRATIC) * fmax
        x, e, g, fmax = x_new, e_new, g_new, f_new
        if fmax < 0.5 * best:
            best, since_best = fmax, 0
        else:
            since_best += 1
    return MinimizeResult(
        x=x,
        energy=e,
        max_force=fmax,
        force_tol=force_tol,
        iterations=it,
        converged=fmax < force_tol,
        wall_time=time.perf_counter() - start,
        method="newton",
        message=message if fmax >= force_tol else "converged",
        stats=stats,
    )
