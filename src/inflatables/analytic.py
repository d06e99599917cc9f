"""Closed-form solutions the continuum model is verified against (MPa, mm).

- :func:`uniaxial_nominal_stress`: incompressible uniaxial tension of each law,
  P = 2 (l - l^-2) (W1 + W2 / l) with W1 = dW/dI1, W2 = dW/dI2 at I1 = l^2 + 2/l.
- :func:`thick_sphere_pressure`: inflation of an incompressible neo-Hookean thick sphere
  (inner radius A, outer B) to the inner stretch a/A,
  p = int_a^b 2 mu (l^2 - l^-4) dr / r with l = r / (r^3 - a^3 + A^3)^(1/3).
"""

from __future__ import annotations

from scipy.integrate import quad

from .models.hyperelastic import Material


def uniaxial_nominal_stress(material: Material, stretch: float) -> float:
    """Nominal (first Piola) stress along the stretch, MPa."""
    c, lam = material.constants, stretch
    i1 = lam**2 + 2 / lam
    if material.law == "yeoh":
        w1, w2 = c[0] + 2 * c[1] * (i1 - 3) + 3 * c[2] * (i1 - 3) ** 2, 0.0
    elif material.law == "mooney-rivlin":
        w1, w2 = c[0], c[1]
    else:
        w1, w2 = c[0], 0.0
    return 2 * (lam - lam**-2) * (w1 + w2 / lam)


def thick_sphere_pressure(stretch: float, inner: float, outer: float, mu: float) -> float:
    """Cavity pressure (MPa) of a neo-Hookean thick sphere at inner stretch a/A."""
    a = stretch * inner
    c = a**3 - inner**3
    b = (outer**3 + c) ** (1 / 3)

    def lam(r):
        return r / (r**3 - c) ** (1 / 3)

    return quad(lambda r: 2 * mu * (lam(r) ** 2 - lam(r) ** -4) / r, a, b, epsrel=1e-12)[0]
