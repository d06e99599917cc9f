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
import scipy.sparse.linalg as spla

from ..contracts import EnergyTerm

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

    n = step.size
    operator = spla.LinearOperator((n, n), matvec=lambda v: v + solve(c(v)), dtype=float)
    out, _info = spla.gmres(operator, step, x0=step, rtol=rtol, atol=0.0,
                            restart=KRYLOV_MAXITER, maxiter=1)  # fmt: skip
    return np.asarray(out)


class FollowingLag:
    """``Total(terms + (term relagged at x,))``: ``term`` a lagged term that knows its
    coupling (``relagged(x)``, ``lag_coupling(x)``), the others fixed."""

    def __init__(self, terms: tuple[EnergyTerm, ...], term):
        self.terms, self.term = tuple(terms), term

    def settled(self, x: np.ndarray):
        """The lagged term with its state taken at ``x``."""
        return self.term.relagged(x)

    def at(self, x: np.ndarray) -> EnergyTerm:
        from ..energy import Total

        return Total((*self.terms, self.settled(x)))

    def coupling(self, x: np.ndarray):
        return self.settled(x).lag_coupling(x)

    def follow(self, x, energy, e, g):
        """Only the lagged term changes: its old value and gradient at ``x`` are swapped
        for the new ones (the other terms are not evaluated again). ``energy`` is one
        :meth:`at` or :meth:`follow` returned (its last term the lagged one)."""
        from ..energy import Total

        old = energy.terms[-1]
        term = self.settled(x)
        e_old, g_old = old.value_and_gradient(x)
        e_term, g_term = term.value_and_gradient(x)
        return Total((*self.terms, term)), e - e_old + e_term, g - g_old + g_term
