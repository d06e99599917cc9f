"""Yeoh: W = C10 (I1bar - 3) + C20 (I1bar - 3)^2 + C30 (I1bar - 3)^3, mu = 2 C10."""

from __future__ import annotations

from .registry import InvariantDerivatives, Law, register


def yeoh(i1, i2, C10, C20, C30):
    d = i1 - 3.0
    return InvariantDerivatives(
        W=C10 * d + C20 * d * d + C30 * d * d * d,
        W1=C10 + 2.0 * C20 * d + 3.0 * C30 * d * d,
        W11=2.0 * C20 + 6.0 * C30 * d,
    )


register(Law("yeoh", "invariants", yeoh, ("C10", "C20", "C30"), ("MPa", "MPa", "MPa"),
             formula="W = C10 (I1bar - 3) + C20 (I1bar - 3)^2 + C30 (I1bar - 3)^3",
             i1_series=tuple))  # fmt: skip
