"""Neo-Hookean: W = C10 (I1bar - 3), mu = 2 C10 (paper Eq. 1 with C1 = C10)."""

from __future__ import annotations

from .registry import InvariantDerivatives, Law, register


def neo_hookean(i1, i2, C10):
    return InvariantDerivatives(W=C10 * (i1 - 3.0), W1=C10)


register(Law("neo-hookean", "invariants", neo_hookean, ("C10",), ("MPa",),
             formula="W = C10 (I1bar - 3)", i1_series=tuple))  # fmt: skip
