"""Quasi-Newton minimiser: L-BFGS on top of a sparse Cholesky factor of the Hessian.

The base matrix is the exact sparse Hessian with its negative spring and contact
curvatures clamped (``energy.hessian(x, definite=True)``) plus a shift of 1e-8 of its
mean diagonal (which keeps a free particle's rigid-body modes harmless), factorised
once at the start. Each iteration applies the L-BFGS two-loop recursion with that
factor as the initial inverse Hessian, so the search direction is the Newton direction
of the base matrix corrected by the last ``memory`` secant pairs, and takes an Armijo
backtracking step. When progress stalls (the largest force has not fallen 1000-fold
within ``refresh_after`` iterations) the base is refactorised at the current point.

On a compressed type I particle this reaches the paper's 1e-12 u_l/<l0> in about 45
iterations and one factorisation, against Newton's 6-20 iterations with two or three
factorisations each (the contact Hessian is indefinite away from equilibrium), and it
lands on the same state as FIRE from the same start.
"""

from __future__ import annotations

import time

import numba
import numpy as np

from ..core.contracts import EnergyTerm
from .linear import Cholesky, NotPositiveDefinite
from .linesearch import backtrack, step_cap
from .result import MinimizeResult, max_node_force, stop_reason

#: Iterations without halving the largest force after which the run gives up (a pressure
#: past a spring network's limit point: the network balloons, the energy falls without
#: end and the run used to spend its whole max_iter = 5000 iterations, 15-20 s, on it).
STALL = 1000
#: A run whose largest force grows past this multiple of its starting value has diverged.
#: Past its limit point a spring network balloons and its force grows without end: in
#: the type II study the failing runs passed 1e4 times their start (median 126, at most 861
#: iterations; the stall rule stopped them only after 960-1129), while the converging
#: runs peaked at 317 times theirs. Which runs fail does not change (the study's results
#: are identical); they fail sooner.
DIVERGED = 1e4


@numba.njit(cache=True)
def _first_loop(q, s_hist, y_hist, rho, order, alphas):
    for k in range(order.size - 1, -1, -1):
        i = order[k]
        a = rho[i] * np.dot(s_hist[i], q)
        alphas[i] = a
        q -= a * y_hist[i]


@numba.njit(cache=True)
def _second_loop(r, s_hist, y_hist, rho, order, alphas):
    for k in range(order.size):
        i = order[k]
        b = rho[i] * np.dot(y_hist[i], r)
        r += (alphas[i] - b) * s_hist[i]


class _Indefinite(Exception):
    """The projected Hessian stays indefinite under any reasonable shift."""


class SecantMemory:
    """Ring buffer of secant pairs (s, y) with rho = 1 / (y . s).

    Pass the same memory to consecutive minimisations of similar problems (the steps of
    a compression sweep): the pairs of the previous equilibrium still describe the
    Hessian and save about 10% of the iterations.
    """

    def __init__(self, size: int, n: int):
        self.s = np.zeros((size, n))
        self.y = np.zeros((size, n))
        self.rho = np.zeros(size)
        self.alphas = np.zeros(size)
        self.count = 0
        self.size = size

    def clear(self) -> None:
        self.count = 0

    def push(self, s: np.ndarray, y: np.ndarray) -> None:
        sy = float(s @ y)
        if sy <= 1e-12 * np.linalg.norm(s) * np.linalg.norm(y):
            return  # curvature condition fails (non-convex region): skip the pair
        i = self.count % self.size
        self.s[i], self.y[i], self.rho[i] = s, y, 1.0 / sy
        self.count += 1

    def direction(self, g: np.ndarray, solve) -> np.ndarray:
        """-H g with the L-BFGS inverse built on ``solve`` (the base inverse)."""
        n_pairs = min(self.count, self.size)
        order = (np.arange(self.count - n_pairs, self.count) % self.size).astype(np.int64)
        q = g.copy()
        _first_loop(q, self.s, self.y, self.rho, order, self.alphas)
        r = solve(q)
        _second_loop(r, self.s, self.y, self.rho, order, self.alphas)
        return -r


def quasi_newton_minimize(
    energy: EnergyTerm,
    x0: np.ndarray,
    force_tol: float,
    max_iter: int = 5000,
    max_time: float = np.inf,
    linear: Cholesky | None = None,
    memory: int = 50,
    refresh_after: int = 60,
    shift: float = 1e-8,
    max_step: float = np.inf,
    secants: SecantMemory | None = None,
    exact_after: float | None = 1e-2,
    reuse_base: bool = False,
    fixed: np.ndarray | None = None,
) -> MinimizeResult:
    """Minimise ``energy`` from ``x0`` (N, 3) until max node force < ``force_tol`` (N).

    ``max_step`` caps the largest nodal displacement of one iteration (mm). It matters:
    the base matrix is nearly singular along the sliding modes of a particle between
    rough plates, and an uncapped step can throw the particle past the inflation
    barrier, where -p V makes the energy fall without bound.

    ``exact_after``: once the largest force has fallen by this factor the base is
    refactorised once with the exact Hessian, which near a stable equilibrium is
    positive definite; the tail of the convergence then becomes superlinear (this
    halved the iterations of a compression sweep). If the exact Hessian is still
    indefinite the projected base is kept.

    ``reuse_base=True`` starts from the factorisation already held by ``linear`` (for
    example the exact Hessian near the previous step's equilibrium) instead of
    factorising at ``x0``. ``secants`` carries the L-BFGS pairs from one call to the next.
    ``fixed`` is an optional (N, 3) boolean mask of DOFs held at their initial value.
    """
    run = _QuasiNewton(
        energy,
        linear or Cholesky(),
        shift,
        secants if secants is not None else SecantMemory(memory, np.size(x0)),
        fixed,
    )
    start = time.perf_counter()
    x = np.array(x0, dtype=float)
    e, g = run.evaluate(x)
    fmax = max_node_force(g)
    it, message = 0, "converged"
    try:
        if fmax >= force_tol and np.isfinite(fmax) and not (reuse_base and run.linear.has_factor):
            run.refresh(x, forget=secants is None)
        since_refresh, f_at_refresh = 0, fmax
        f_start, exact_tried = fmax, exact_after is None
        best, since_best = fmax, 0
        while fmax >= force_tol:
            reason = stop_reason(fmax, it, max_iter, start, max_time, "max_iter")
            if reason:
                message = reason
                break
            if since_best >= STALL:
                message = (f"stagnated: the largest force has not halved in {STALL} "
                           f"iterations (at {fmax:.3e} N: past a limit point?)")  # fmt: skip
                break
            if fmax > DIVERGED * f_start:
                message = (f"diverged: the largest force grew from {f_start:.3e} to "
                           f"{fmax:.3e} N (past a limit point?)")  # fmt: skip
                break
            if since_refresh >= refresh_after and fmax > 1e-3 * f_at_refresh:
                run.refresh(x)  # progress stalled: a fresh base at the current point
                since_refresh, f_at_refresh = 0, fmax
            if not exact_tried and exact_after is not None and fmax < exact_after * f_start:
                exact_tried = True
                run.stats["exact_base"] = run.try_exact(x)
            it += 1
            since_refresh += 1
            found = run.step(x, e, g, fmax, max_step)
            if found is None:
                # Stalled: rebuild the base at x, first from the exact Hessian (one exact
                # Newton step from here usually finishes the job), then the projected one.
                if since_refresh == 1 and run.base == "projected":
                    message = (
                        "no descent step found along the Newton direction of the "
                        "exact or the projected Hessian"
                    )
                    break
                if since_refresh == 1:
                    run.refresh(x)
                else:
                    run.try_exact(x)
                since_refresh, f_at_refresh = 0, fmax
                continue
            x_new, e_new, g_new, f_new = found
            run.memory.push((x_new - x).ravel(), (g_new - g).ravel())
            x, e, g, fmax = x_new, e_new, g_new, f_new
            if fmax < 0.5 * best:
                best, since_best = fmax, 0
            else:
                since_best += 1
    except _Indefinite:
        message = (
            "the Hessian is indefinite even with a shift of 1e3 times its diagonal: "
            "no minimum nearby (a pressure past the limit point?)"
        )
    return MinimizeResult(
        x=x,
        energy=e,
        max_force=fmax,
        force_tol=force_tol,
        iterations=it,
        converged=bool(fmax < force_tol),
        wall_time=time.perf_counter() - start,
        method="quasi-newton",
        message=message if not fmax < force_tol else "converged",
        stats=run.stats,
    )


class _QuasiNewton:
    """State of one quasi-Newton run: the energy, the factorised base and the memory."""

    def __init__(
        self, energy: EnergyTerm, linear: Cholesky, shift: float, memory: SecantMemory, fixed=None
    ):
        self.energy, self.linear, self.shift, self.memory = energy, linear, shift, memory
        mask = None if fixed is None else np.asarray(fixed, dtype=bool)
        self.fixed, self.flat_fixed = mask, None if mask is None else mask.ravel()
        self.base = "projected"
        self.stats = {"factorizations": 0, "evaluations": 1, "refreshes": 0, "t_factor": 0.0}

    def evaluate(self, x: np.ndarray):
        e, g = self.energy.value_and_gradient(x)
        return e, (g if self.fixed is None else np.where(self.fixed, 0.0, g))

    def refresh(self, at: np.ndarray, forget: bool = True) -> None:
        """Factorise the projected Hessian at ``at`` plus the smallest working shift."""
        t0 = time.perf_counter()
        h = self.energy.hessian(at, definite=True)
        # Start near the shift that worked last time on this matrix family: failed
        # factorisations cost as much as successful ones.
        mu = max(self.shift, self.linear.shift_hint / 10)
        while True:
            self.stats["factorizations"] += 1
            try:
                self.linear.factor_shifted(h, mu, self.flat_fixed)
                self.linear.shift_hint = mu
                break
            except NotPositiveDefinite:
                mu *= 10.0  # the pressure term can still make the base indefinite
                if mu > 1e3:
                    raise _Indefinite from None
        if forget:
            self.memory.clear()
        self.base = "projected"
        self.stats["refreshes"] += 1
        self.stats["t_factor"] += time.perf_counter() - t0

    def try_exact(self, at: np.ndarray) -> bool:
        """Factorise the exact Hessian at ``at``; fall back to the projected one."""
        t0 = time.perf_counter()
        self.stats["factorizations"] += 1
        try:
            self.linear.factor_shifted(self.energy.hessian(at), 1e-12, self.flat_fixed)
        except NotPositiveDefinite:
            self.stats["t_factor"] += time.perf_counter() - t0
            self.refresh(at, forget=False)
            return False
        self.memory.clear()  # older pairs describe the Hessian far from here
        self.base = "exact"
        self.stats["refreshes"] += 1
        self.stats["t_factor"] += time.perf_counter() - t0
        return True

    def step(self, x, e, g, fmax, max_step):
        """One L-BFGS step with line search; None if no acceptable step was found."""
        gv = g.ravel()
        d = self.memory.direction(gv, self.linear.solve)
        slope = float(gv @ d)
        if not slope < 0:
            self.memory.clear()
            d = -self.linear.solve(gv)
            slope = float(gv @ d)
        found = backtrack(
            self.energy, x, e, fmax, d.reshape(x.shape), slope, self.fixed,
            alpha=step_cap(d, max_step),
        )  # fmt: skip
        if found is None and self.memory.count:
            self.memory.clear()  # retry with the plain base direction
            d = -self.linear.solve(gv)
            found = backtrack(
                self.energy, x, e, fmax, d.reshape(x.shape), float(gv @ d), self.fixed,
                alpha=step_cap(d, max_step),
            )  # fmt: skip
        if found is None:
            return None
        x_new, e_new, g_new, f_new, evals = found
        self.stats["evaluations"] += evals
        return x_new, e_new, g_new, f_new
