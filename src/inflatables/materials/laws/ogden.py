"""Ogden (N terms) on the isochoric principal stretches (Ogden 1972, in ABAQUS' form):

    W = sum_i (2 mu_i / alpha_i^2) (lambda_1^alpha_i + lambda_2^alpha_i + lambda_3^alpha_i - 3),

constants (mu_1, alpha_1, ..., mu_N, alpha_N), mu_i in MPa, alpha_i dimensionless and
non-zero; the small-strain shear modulus is sum_i mu_i (mu_i alpha_i > 0 for every term
keeps each term stable). alpha = 2 with one term is the neo-Hookean law, C10 = mu / 2.
"""

from __future__ import annotations

import numpy as np

from .registry import Law, StretchDerivatives, register


def ogden(stretch, *constants):
    lam = np.asarray(stretch, dtype=float)
    w, dw, d2w = np.zeros_like(lam), np.zeros_like(lam), np.zeros_like(lam)
    for mu, alpha in zip(constants[::2], constants[1::2], strict=True):
        power = lam**alpha
        scale = 2.0 * mu / alpha**2
        w += scale * (power - 1.0)
        dw += scale * alpha * power / lam
        d2w += scale * alpha * (alpha - 1.0) * power / lam**2
    return StretchDerivatives(w, dw, d2w)


def _nonzero_exponents(constants) -> None:
    if any(alpha == 0 for alpha in constants[1::2]):
        raise ValueError(f"constants = {constants!r}: the ogden exponents alpha_i must be non-zero")


register(Law("ogden", "stretches", ogden, ("mu", "alpha"), ("MPa", "-"), repeat=True,
             formula="W = sum_i 2 mu_i / alpha_i^2 (lambda_1^alpha_i + lambda_2^alpha_i "
             "+ lambda_3^alpha_i - 3)", validate=_nonzero_exponents))  # fmt: skip
