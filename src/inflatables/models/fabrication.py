"""How the particles were made, as model parameters: hypotheses the data can test.

The paper's particles (Methods, Particle Fabrication) are moulded as a top and a bottom
half in 3D-printed PLA moulds; "a silicone tube is attached to the top part of the
particle using Silpoxy, which serves as an air inlet"; the cured halves "are glued using
a thin layer of uncured EcoFlex 50 and pressed in place". The ideal particle of
:mod:`inflatables.geometry` has none of that. :class:`Fabrication` adds two of those
features to the continuum model as regions whose modulus differs from the silicone's
(both off by default):

- **the seam**: the glued joint of the two halves, the band ``|z| < seam_width / 2``
  around the mid-plane, through every wall it crosses (the side wall of type I; the
  outer wall and the pillar of type II), with modulus ``seam_modulus_ratio`` x the
  silicone's. Cured uncured Ecoflex is the same rubber (ratio 1, the null hypothesis);
  a poorly mixed or thick glue layer is softer or stiffer. A bead of glue that thickens
  the wall outside is not modelled; it would show here as a ratio above 1.
- **the inlet patch**: the tube and its Silpoxy on the top wall, the disc ``rho <
  inlet_radius`` through the depth ``inlet_depth`` below the top face (default: the cap
  thickness, the whole wall), with modulus ``inlet_modulus_ratio`` x the silicone's.
  The paper gives no property of Silpoxy; the default ratio 10 is an assumption (a
  cured silicone adhesive much harder than a Shore 00-50 rubber), to be fitted or set.
  The eighth model mirrors every field in z = 0, so there the patch is on both end
  walls (twice the effect of one patch, to first order); the full model
  (``symmetry="full"``) has it on the top only.

Each element gets the modulus of the Voigt mean over its volume: s_e = 1 + (ratio - 1)
phi_e, with phi_e the element's volume fraction inside the region (from a fixed lattice
of 364 points in the element). A region narrower than the mesh is smeared over the elements
it cuts, with the right total stiffness in uniform strain; resolve it (mesh size <=
seam width) where its bending matters.

Cap and wall thickness tolerances are geometry (``thickness``, ``cap_thickness``), and a
fillet that is not a perfect arc is the outer fillet's ``fillet_aspect`` (an elliptic
corner, :mod:`inflatables.geometry`); all of them, and these, are parameters that
``inflatables calibrate`` can fit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ..core.contracts import ParticleSpec

#: Points of the barycentric lattice that samples each element's volume fraction
#: (per edge; 12 gives 364 points: a region's volume to about 1% on a 1 mm mesh).
LATTICE = 12
#: Elements sampled at once (bounds the scratch memory to about 100 MB).
CHUNK = 10_000


@dataclass(frozen=True)
class Fabrication:
    """Fabrication features of the continuum model (lengths in mm, ratios to the
    silicone's moduli); see the module docstring. Defaults: none."""

    seam_width: float = 0.0
    seam_modulus_ratio: float = 1.0
    inlet_radius: float = 0.0
    inlet_depth: float | None = None
    inlet_modulus_ratio: float = 10.0

    def __post_init__(self) -> None:
        for name in ("seam_width", "inlet_radius"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} = {v!r} mm: allowed a length >= 0 mm (0: off)")
        for name in ("seam_modulus_ratio", "inlet_modulus_ratio"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 1e-3 <= v <= 1e3):
                raise ValueError(f"{name} = {v!r}: allowed 0.001 <= ratio <= 1000")
        d = self.inlet_depth
        if d is not None and not (isinstance(d, (int, float)) and math.isfinite(d) and d > 0):
            raise ValueError(f"inlet_depth = {d!r} mm: allowed a length > 0 mm (None: the cap)")

    @property
    def active(self) -> bool:
        """Whether any feature changes the model (a zero width or a ratio of 1 does not)."""
        seam = self.seam_width > 0 and self.seam_modulus_ratio != 1.0
        inlet = self.inlet_radius > 0 and self.inlet_modulus_ratio != 1.0
        return seam or inlet

    def describe(self) -> dict:
        """The non-default fields (an empty dict for the ideal particle)."""
        default = Fabrication()
        return {f.name: getattr(self, f.name) for f in fields(self)
                if getattr(self, f.name) != getattr(default, f.name)}  # fmt: skip

    def summary_line(self) -> str:
        """ ", seam 1 mm x 2, inlet patch r 2 mm x 10" (empty when nothing is on)."""
        out = ""
        if self.seam_width > 0 and self.seam_modulus_ratio != 1.0:
            out += f", seam {self.seam_width:g} mm x {self.seam_modulus_ratio:g} modulus"
        if self.inlet_radius > 0 and self.inlet_modulus_ratio != 1.0:
            depth = "cap" if self.inlet_depth is None else f"{self.inlet_depth:g} mm"
            out += (f", inlet patch radius {self.inlet_radius:g} mm, depth {depth} x "
                    f"{self.inlet_modulus_ratio:g} modulus")  # fmt: skip
        return out

    def check(self, particle: ParticleSpec) -> None:
        """ValueError naming the parameter unless the features fit ``particle``."""
        h = particle.height
        if self.seam_width >= h:
            raise ValueError(
                f"seam_width = {self.seam_width:g} mm: allowed 0 <= seam_width < H = {h:g} mm"
            )
        if self.inlet_radius >= particle.radius:
            raise ValueError(
                f"inlet_radius = {self.inlet_radius:g} mm: allowed 0 <= inlet_radius < R = "
                f"{particle.radius:g} mm"
            )
        if self.inlet_depth is not None and self.inlet_depth > h / 2:
            raise ValueError(
                f"inlet_depth = {self.inlet_depth:g} mm: allowed 0 < inlet_depth <= H/2 = "
                f"{h / 2:g} mm"
            )

    def modulus_scale(self, particle: ParticleSpec, nodes: np.ndarray, cells: np.ndarray):
        """Each element's modulus over the silicone's (M,), or None when nothing is on."""
        self.check(particle)
        if not self.active:
            return None
        scale = np.ones(cells.shape[0])
        depth = self.inlet_depth if self.inlet_depth is not None else float(particle.cap)
        for start in range(0, cells.shape[0], CHUNK):
            points = _lattice_points(nodes, cells[start : start + CHUNK, :4])  # (m, L, 3)
            rho = np.hypot(points[..., 0], points[..., 1])
            z = points[..., 2]
            part = scale[start : start + CHUNK]
            if self.seam_width > 0:
                phi = (np.abs(z) < self.seam_width / 2).mean(axis=1)
                part += (self.seam_modulus_ratio - 1.0) * phi
            if self.inlet_radius > 0:
                inside = (rho < self.inlet_radius) & (z > particle.height / 2 - depth)
                part += (self.inlet_modulus_ratio - 1.0) * inside.mean(axis=1)
        return scale


def _lattice_points(nodes: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Points (M, L, 3) of a uniform barycentric lattice strictly inside each tetrahedron
    (its corners' straight geometry; 364 points for LATTICE = 12)."""
    n = LATTICE
    ijk = np.array([(i, j, k) for i in range(n) for j in range(n - i) for k in range(n - i - j)])
    bary = np.c_[ijk, n - 1 - ijk.sum(axis=1)] + 0.25  # inside, off the faces
    bary = bary / bary.sum(axis=1, keepdims=True)
    return np.einsum("lc,mci->mli", bary, nodes[corners])
