"""Nearly incompressible hyperelastic solids on tetrahedra (paper Eq. 1 and beyond).

The strain energy is split into an isochoric part W (a law of :mod:`inflatables.materials.laws`,
a function of the isochoric invariants I1bar = J^(-2/3) I1, I2bar = J^(-4/3) I2 of
C = F^T F or of the isochoric principal stretches) and a volumetric part
U(theta) = K/2 (theta - 1)^2 evaluated on the element's mean dilatation

    theta_e = (1/V_e) int_e J dV,

so that the total is  Pi = sum_e [ int_e W dV + V_e U(theta_e) ]. This is the mean-
dilatation (P0 pressure, Simo-Taylor-Pister) formulation: on 10-node tetrahedra it is the
P2-P0 pair, which satisfies the inf-sup condition and does not lock as K / mu grows;
on 4-node tetrahedra it locks and is kept only for homogeneous tests. The bulk modulus
K (MPa) is a parameter: K = kappa_ratio * mu with the small-strain shear modulus mu.

The computation runs in stages, so that no kernel knows which law it serves:

1. kinematics at every quadrature point: the isochoric invariants (invariant laws) or
   the principal stretches and directions of Cbar (stretch laws);
2. the law (plain NumPy) evaluates W and its derivatives at all points at once;
3. the isochoric first Piola stress P = dW/dF (and the tangent dP/dF) at each point,
   by the chain rule of the law's form;
4. element assembly with the volumetric part, shared by every law.

For the Hessian, stages 3 and 4 are fused per element (the tangent of each point is
contracted with the shape gradients at once, never stored) and only the upper triangle
of each element's node pairs is formed (a ``half`` BlockHessian: its mirror is implied).
A law that is a polynomial of I1bar alone (its ``i1_series``: neo-Hookean, Yeoh, the
paper's and the default reading) skips the stages: its coefficients go into fused
kernels that evaluate the law at each point themselves (:func:`.polynomial.i1_energy_gradient`;
:func:`.polynomial.i1_blocks`, which never forms the tangent: outer products of F dN_a and
F^-T dN_a), with no intermediate arrays and no allocation per point. The kernels loop
over the elements in one thread: a curve's sweeps run in parallel processes instead
(:mod:`inflatables.experiment.schedule`), and numba's ``parallel=True`` cost 8 s of the
first run's compiling for no gain (the 1 mm Yeoh curve with ``--jobs 1`` on 2 cores:
52.0-52.4 s in one thread, 59.1-63.6 s with ``prange``, every k the same to the bit).

Each element's energy may be scaled by a modulus factor s_e (``modulus_scale``: a seam
or a glued patch of :mod:`inflatables.models.fabrication`); its volumetric part then uses
K_e = s_e K, and ``bulk_modulus`` is per element.

Energies in N*mm, positions in mm. Kernels are numba-compiled loops over elements, one
module per stage or family:

- :mod:`.kinematics`: stage 1 (F, J, the invariants, the principal stretches);
- :mod:`.invariant` and :mod:`.spectral`: stage 3 of each form, and their fused Hessians;
- :mod:`.assembly`: stage 4, shared by every law (and the dilatations);
- :mod:`.polynomial`: the fused kernels of a polynomial of I1bar;
- :mod:`.term`: :class:`Hyperelastic`, which composes them for a law (stage 2, the law at
  every point, in :meth:`Hyperelastic.law_points`, for the energy and the Hessian alike).
"""

from __future__ import annotations

import numba

# The compression sweeps fork worker processes after the Hessian kernel has run its
# threads; GNU OpenMP (numba's usual layer on Linux) aborts a forked child, so ask for a
# fork-safe layer (TBB, or numba's own workqueue) unless the user chose one.
if numba.config.THREADING_LAYER == "default":  # type: ignore[attr-defined]
    numba.config.THREADING_LAYER = "forksafe"  # type: ignore[attr-defined]

from .spectral import EIGEN_GAP  # noqa: E402
from .term import Hyperelastic, hyperelastic  # noqa: E402

__all__ = ["EIGEN_GAP", "Hyperelastic", "hyperelastic"]
