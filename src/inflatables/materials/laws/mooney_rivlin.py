"""Mooney-Rivlin: W = C10 (I1bar - 3) + C01 (I2bar - 3), mu = 2 (C10 + C01)."""

from __future__ import annotations

from .registry import InvariantDerivatives, Law, register


def mooney_rivlin(i1, i2, C10, C01):
    return InvariantDerivatives(W=C10 * (i1 - 3.0) + C01 * (i2 - 3.0), W1=C10, W2=C01)


def _i1_series(constants):
    """C01 = 0 leaves a neo-Hookean law: W = C10 (I1bar - 3)."""
    c10, c01 = constants
    return (c10,) if c01 == 0 else None


register(Law("mooney-rivlin", "invariants", mooney_rivlin, ("C10", "C01"), ("MPa", "MPa"),
             formula="W = C10 (I1bar - 3) + C01 (I2bar - 3)",
             i1_series=_i1_series))  # fmt: skip
