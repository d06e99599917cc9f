"""An energy with a lagged state that follows the iterate, and its consistent Newton step.

Some energies depend on a state taken from an earlier solution: Coulomb friction's slip
limit mu p_n on the normal pressure p_n, for one. Fixed-point passes (minimise with the
state frozen, take it from the solution, repeat) converge linearly, and each pass is a
Newton solve of its own. Instead the state can follow the iterate: iteration k
minimises along a step of the energy with the state taken at x_k, and the step solves
the linearisation of the whole residual,

    (H + C) d = -g,   C = (d g / d state) (d state / d x),

with H the frozen-state Hessian (factorised as usual) and C the coupling (Coulomb's is
unsymmetric and of low rank: the slipping contact points). With the factorisation of H
the system is solved by GMRES on (I + H^-1 C) d = H^-1 (-g): one back-solve per Krylov
iteration, no other factorisation. The run ends where the state equals the one x
implies, the fixed point of the passes.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
from scipy.linalg.lapack import dlartg

from ..core.contracts import EnergyTerm

#: GMRES relative tolerance on the preconditioned system (an inexact Newton step: on a
#: 1 mm closure sweep 1e-3 takes the 64 iterations of 1e-10 in 4.3 s instead of 6.3 s;
#: 1e-2 takes 72, 0.3 takes 94), and its iteration cap.
KRYLOV_TOL = 1e-3
KRYLOV_MAXITER = 30


class Lagging(Protocol):
    """An energy whose lagged state is taken at the iterate."""

    def at(self, x: np.ndarray) -> EnergyTerm:
        """The energy with its lagged state taken at ``x``."""
        ...

    def coupling(self, x: np.ndarray):
        """(d gradient / d state)(d state / d x) at ``x`` as a sparse (3N, 3N) matrix, or
        None where it vanishes."""
        ...

    def follow(
        self, x: np.ndarray, energy: EnergyTerm, e: float, g: np.ndarray
    ) -> tuple[EnergyTerm, float, np.ndarray]:
        """The energy with its state taken at ``x`` and its value and gradient there,
        given ``energy`` (the state taken elsewhere) and its value ``e`` and gradient
        ``g`` at ``x``."""
        ...


def coupled_step(
    solve: Callable[[np.ndarray], np.ndarray],
    coupling,
    rhs: np.ndarray,
    step: np.ndarray,
    fixed: np.ndarray | None = None,
    rtol: float = KRYLOV_TOL,
) -> np.ndarray:
    """The solution d of (H + C) d = rhs, given ``solve`` (H^-1) and ``step`` = H^-1 rhs.

    GMRES on the left-preconditioned system (I + H^-1 C) d = H^-1 rhs, started from
    ``step``, to ``rtol``. Held DOFs (``fixed``, flat mask) are neither moved nor
    moving."""
    if fixed is not None and fixed.any():
        keep = (~fixed).astype(float)

        def c(v: np.ndarray) -> np.ndarray:
            return keep * (coupling @ (keep * v))
    else:

        def c(v: np.ndarray) -> np.ndarray:
            return coupling @ v

    return gmres_cycle(lambda v: v + solve(c(v)), step, step, rtol, KRYLOV_MAXITER)


def gmres_cycle(
    matvec: Callable[[np.ndarray], np.ndarray], b: np.ndarray, x0: np.ndarray, rtol: float,
    restart: int,
) -> np.ndarray:  # fmt: skip
    """One cycle of GMRES for A x = b from ``x0``: at most ``restart`` Krylov vectors,
    stopped when the least-squares residual falls to ``rtol`` |b|.

    The iterate of ``scipy.sparse.linalg.gmres(A, b, x0=x0, rtol=rtol, atol=0,
    restart=restart, maxiter=1)`` (modified Gram-Schmidt, Givens rotations), without the
    true residual SciPy computes after the cycle and this caller does not use: here each
    product with A costs a back-solve.
    """
    bnorm = float(np.linalg.norm(b))
    x = np.array(x0, dtype=float)
    if bnorm == 0.0:
        return np.array(b, dtype=float)
    tol = rtol * bnorm
    r = b - matvec(x) if x.any() else np.array(b, dtype=float)
    rnorm = float(np.linalg.norm(r))
    if rnorm < tol:
        return x
    restart = min(restart, x.size)
    v = np.empty((restart + 1, x.size))
    h = np.zeros((restart, restart + 1))
    givens = np.zeros((restart, 2))
    rhs = np.zeros(restart + 1)
    v[0] = r / rnorm
    rhs[0] = rnorm
    eps = np.finfo(float).eps
    col = 0
    for col in range(restart):
        w = matvec(v[col])
        h0 = np.linalg.norm(w)
        for k in range(col + 1):
            h[col, k] = v[k] @ w
            w -= h[col, k] * v[k]
        h1 = np.linalg.norm(w)
        h[col, col + 1] = h1
        v[col + 1] = w
        breakdown = h1 <= eps * h0
        if breakdown:
            h[col, col + 1] = 0.0
        else:
            v[col + 1] *= 1.0 / h1
        for k in range(col):
            cos, sin = givens[k]
            n0, n1 = h[col, k], h[col, k + 1]
            h[col, k], h[col, k + 1] = cos * n0 + sin * n1, -sin * n0 + cos * n1
        cos, sin, mag = dlartg(h[col, col], h[col, col + 1])
        givens[col] = cos, sin
        h[col, col], h[col, col + 1] = mag, 0.0
        rhs[col], rhs[col + 1] = cos * rhs[col], -sin * rhs[col]
        if abs(rhs[col + 1]) <= tol or breakdown:
            break
    if h[col, col] == 0:
        rhs[col] = 0.0
    y = rhs[: col + 1].copy()
    for k in range(col, 0, -1):
        if y[k] != 0:
            y[k] /= h[k, k]
            y[:k] -= y[k] * h[k, :k]
    if y[0] != 0:
        y[0] /= h[0, 0]
    return x + y @ v[: col + 1]


class FollowingLag:
    """``Total(terms + (term relagged at x,))``: ``term`` a lagged term that knows its
    coupling (``relagged(x)``, ``lag_coupling(x)``), the others fixed."""

    def __init__(self, terms: tuple[EnergyTerm, ...], term):
        self.terms, self.term = tuple(terms), term

    def settled(self, x: np.ndarray):
        """The lagged term with its state taken at ``x``."""
        return self.term.relagged(x)

    def at(self, x: np.ndarray) -> EnergyTerm:
        from ..core.energy import Total

        return Total((*self.terms, self.settled(x)))

    def coupling(self, x: np.ndarray):
        return self.settled(x).lag_coupling(x)

    def follow(self, x, energy, e, g):
        """Only the lagged term changes: its old value and gradient at ``x`` are swapped
        for the new ones (the other terms are not evaluated again). ``energy`` is one
        :meth:`at` or :meth:`follow` returned (its last term the lagged one)."""
        from ..core.energy import Total

        old = energy.terms[-1]
        term = self.settled(x)
        e_old, g_old = old.value_and_gradient(x)
        e_term, g_term = term.value_and_gradient(x)
        return Total((*self.terms, term)), e - e_old + e_term, g - g_old + g_term
