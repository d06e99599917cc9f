"""Particle specifications: frozen dataclasses with validation, ratios and analytic volumes.

A type I particle (paper Sec. II A) is a closed hollow cylinder: height ``H`` along the
axis z, outer radius ``R``, wall thickness ``t`` and an outer corner (fillet) radius ``r``
where the flat end meets the side wall. All lengths are in mm.

The paper does not say how the cavity corner is shaped (docs/errata.md, 5). The cavity is
a cylinder of radius ``R - t`` and height ``H - 2t``; by default its corner is rounded
with the outer fillet's radius, ``min(r, R - t, H/2 - t)`` (``cavity_corner =
"same-radius"``, a mould core filleted like the mould), the reading that best reproduces
the measured k(p) (docs/readings.md). The uniform-wall
reading, the inward offset with corner ``max(r - t, 0)``, is ``cavity_corner =
"offset"``; ``cavity_fillet_radius`` sets any radius, and ``cap_thickness`` end caps
thicker or thinner than the side wall.

Both the solid and the cavity are solids of revolution of a rounded rectangle in the
(rho, z) half-plane, described by :class:`RevolvedProfile`; the mesher only needs those.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np


class GeometryError(ValueError):
    """An impossible or degenerate particle geometry; the message names the parameter."""


@dataclass(frozen=True)
class RevolvedProfile:
    """A rounded rectangle in the (rho, z) half-plane, revolved about the z axis.

    The region is ``rho_inner <= rho <= rho_outer``, ``|z| <= half_height`` (mm). The two
    corners at ``rho_outer`` are rounded with radius ``outer_corner``; the two at
    ``rho_inner`` with ``inner_corner`` (only meaningful when ``rho_inner > 0``). With
    ``outer_corner_z`` the outer corners are quarter ellipses instead, of radial semi-axis
    ``outer_corner`` and axial semi-axis ``outer_corner_z`` (a fillet that is not a
    perfect arc).
    """

    rho_inner: float
    rho_outer: float
    half_height: float
    outer_corner: float = 0.0
    inner_corner: float = 0.0
    outer_corner_z: float | None = None

    @property
    def outer_corner_axial(self) -> float:
        """The outer corners' extent along z (mm): ``outer_corner_z`` or the radius."""
        return self.outer_corner if self.outer_corner_z is None else self.outer_corner_z

    def area_moment(self) -> tuple[float, float]:
        """Area (mm^2) and first moment about the axis, int rho dA (mm^3), of the region."""
        width = self.rho_outer - self.rho_inner
        area = width * 2 * self.half_height
        moment = 0.5 * (self.rho_outer**2 - self.rho_inner**2) * 2 * self.half_height
        # Each rounded corner removes a rectangle c x cz minus a quarter ellipse (area
        # c cz (1 - pi/4)); the quarter ellipse's centroid is 4c / (3 pi) from its centre.
        for c, cz, sign in ((self.outer_corner, self.outer_corner_axial, +1.0),
                            (self.inner_corner, self.inner_corner, -1.0)):  # fmt: skip
            if c <= 0:
                continue
            edge = self.rho_outer if sign > 0 else self.rho_inner
            square_centroid = edge - sign * c / 2
            disc_centroid = edge - sign * c + sign * 4 * c / (3 * math.pi)
            piece_area = c * cz * (1 - math.pi / 4)
            piece_moment = c * cz * square_centroid - math.pi * c * cz / 4 * disc_centroid
            area -= 2 * piece_area
            moment -= 2 * piece_moment
        return area, moment

    def volume(self) -> float:
        """Volume of the solid of revolution (mm^3), by Pappus' theorem."""
        return 2 * math.pi * self.area_moment()[1]

    def outline(self, n: int = 2000) -> np.ndarray:
        """Dense (rho, z) samples (K, 2) of the outline without the axis, ``n`` per side."""
        ri, ro, h = self.rho_inner, self.rho_outer, self.half_height
        co, ci = self.outer_corner, (self.inner_corner if ri > 0 else 0.0)
        coz = self.outer_corner_axial
        s = np.linspace(0, 1, n)
        pieces = [
            np.c_[ri + ci + s * (ro - co - ri - ci), -h + 0 * s],
            np.c_[ri + ci + s * (ro - co - ri - ci), h + 0 * s],
            np.c_[ro + 0 * s, -h + coz + s * (2 * h - 2 * coz)],
        ]
        if ri > 0:  # on the axis (rho = 0) there is no surface
            pieces.append(np.c_[ri + 0 * s, -h + ci + s * (2 * h - 2 * ci)])
        phi = s * math.pi / 2
        for c, cz, cx, sx in ((co, coz, ro - co, +1), (ci, ci, ri + ci, -1)):
            if c > 0:
                for sz in (+1, -1):
                    pieces.append(
                        np.c_[cx + sx * c * np.cos(phi), sz * (h - cz + cz * np.sin(phi))]
                    )
        return np.concatenate(pieces)

    def contains(self, rho: np.ndarray, z: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Whether points (rho, z) lie in the region (boundary included, within ``tol``)."""
        ri, ro, h = self.rho_inner, self.rho_outer, self.half_height
        az = np.abs(z)
        inside = (rho >= ri - tol) & (rho <= ro + tol) & (az <= h + tol)
        ci = self.inner_corner if ri > 0 else 0.0
        for c, cz, cx, beyond in (
            (self.outer_corner, self.outer_corner_axial, ro - self.outer_corner,
             rho > ro - self.outer_corner),
            (ci, ci, ri + ci, rho < ri + ci),
        ):  # fmt: skip
            if c > 0:
                corner = beyond & (az > h - cz)
                # the ellipse's normalised radius, in lengths of the larger semi-axis
                dist = np.hypot((rho - cx) / c, (az - (h - cz)) / cz) * max(c, cz)
                inside &= ~corner | (dist <= max(c, cz) + tol)
        return inside


def min_wall(outer: RevolvedProfile, cavity: RevolvedProfile) -> float:
    """Smallest wall thickness (mm) between cavity and outer outlines; < 0 if they cross."""
    from scipy.spatial import cKDTree

    points = cavity.outline()
    gap, _ = cKDTree(outer.outline()).query(points)
    if not np.all(outer.contains(points[:, 0], points[:, 1])):
        return -float(gap.max())
    return float(gap.min())


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise GeometryError(f"{name} = {value!r} mm: must be a finite length > 0 mm")


def check_ratios(
    r_over_t: float,
    h_over_t: float,
    R_over_t: float,  # noqa: N803
    Ra_over_t: float | None = None,
    two_caps: bool = True,
) -> None:  # noqa: N803
    """The paper's dimensionless ratios must describe a particle; GeometryError naming the
    ratio (and what it must satisfy) otherwise. Lengths are checked again by the specs."""
    for name, value, low in (("r/t", r_over_t, None), ("H/t", h_over_t, 0.0),
                             ("R/t", R_over_t, 0.0), ("Ra/t", Ra_over_t, 0.0)):  # fmt: skip
        if name == "Ra/t" and value is None:
            continue
        if not (isinstance(value, (int, float)) and math.isfinite(value)):
            raise GeometryError(f"{name} = {value!r}: must be a finite number")
        if (low is None and value < 0) or (low is not None and value <= low):
            raise GeometryError(
                f"{name} = {value:g}: allowed {name} {'>= 0' if low is None else '> 0'}"
            )
    if R_over_t <= 1:
        raise GeometryError(
            f"R/t = {R_over_t:g}: allowed R/t > 1 (the wall must be thinner than the radius)"
        )
    if two_caps and h_over_t <= 2:
        raise GeometryError(f"H/t = {h_over_t:g}: allowed H/t > 2 (two end caps of thickness t)")
    if r_over_t > min(h_over_t / 2, R_over_t):
        raise GeometryError(
            f"r/t = {r_over_t:g}: allowed 0 <= r/t <= min(H/t / 2, R/t) = "
            f"{min(h_over_t / 2, R_over_t):g}"
        )
    if Ra_over_t is not None and Ra_over_t >= R_over_t - 1:
        raise GeometryError(
            f"Ra/t = {Ra_over_t:g}: allowed 0 < Ra/t < R/t - 1 = {R_over_t - 1:g} (the "
            "annular cavity)"
        )


#: Readings of the cavity corner (see :class:`TypeI`).
CAVITY_CORNERS = ("offset", "same-radius")


class _Cylinder:
    """What type I and type II share: a cylinder of height H, radius R, wall thickness t
    and outer fillet r, with caps of thickness ``cap`` and a revolved cavity."""

    # Fields of the dataclasses that derive from this (lengths in mm).
    height: float
    radius: float
    thickness: float
    fillet_radius: float
    cap_thickness: float | None
    cavity_corner: str
    fillet_aspect: float

    def cavity_profile(self) -> RevolvedProfile:
        raise NotImplementedError

    def _check_cylinder(self) -> None:
        """The checks common to both types (the caps' own check stays with each type)."""
        H, R, t, r = self.height, self.radius, self.thickness, self.fillet_radius
        _positive("height H", H)
        _positive("radius R", R)
        _positive("thickness t", t)
        if not (math.isfinite(r) and r >= 0):
            raise GeometryError(f"fillet_radius r = {r!r} mm: must be >= 0 mm")
        if t >= R:
            raise GeometryError(
                f"thickness t = {t:g} mm: must be < radius R = {R:g} mm (allowed 0 < t < R)"
            )
        if self.cavity_corner not in CAVITY_CORNERS:
            raise GeometryError(
                f"cavity_corner = {self.cavity_corner!r}: allowed values are "
                f"{', '.join(CAVITY_CORNERS)}"
            )
        if self.cap_thickness is not None:
            _positive("cap_thickness", self.cap_thickness)

    def _check_fillet(self) -> None:
        H, R, r = self.height, self.radius, self.fillet_radius
        if r > H / 2 or r > R:
            raise GeometryError(
                f"fillet_radius r = {r:g} mm: must lie in [0, min(H/2, R)] = "
                f"[0, {min(H / 2, R):g}] mm"
            )
        a = self.fillet_aspect
        if not (isinstance(a, (int, float)) and math.isfinite(a) and 0.2 <= a <= 5):
            raise GeometryError(f"fillet_aspect = {a!r}: allowed 0.2 <= fillet_aspect <= 5")
        if a * r > H / 2:
            raise GeometryError(
                f"fillet_aspect = {a:g}: the fillet's axial extent a r = {a * r:g} mm must be "
                f"<= H/2 = {H / 2:g} mm (allowed fillet_aspect <= {H / 2 / r:g})"
            )

    @property
    def cap(self) -> float:
        """The end caps' thickness actually used (mm)."""
        return self.thickness if self.cap_thickness is None else float(self.cap_thickness)

    @property
    def r_over_t(self) -> float:
        return self.fillet_radius / self.thickness

    @property
    def h_over_t(self) -> float:
        return self.height / self.thickness

    @property
    def R_over_t(self) -> float:  # noqa: N802 - the paper's symbol
        return self.radius / self.thickness

    def outer_profile(self) -> RevolvedProfile:
        """The solid's outline (before removing the cavity)."""
        a = self.fillet_aspect
        axial = None if a == 1.0 else a * self.fillet_radius
        return RevolvedProfile(0.0, self.radius, self.height / 2, self.fillet_radius,
                               outer_corner_z=axial)  # fmt: skip

    def _fillet_describe(self) -> dict[str, float]:
        """The fillet's aspect where it is not a circular arc (records keep their keys)."""
        return {} if self.fillet_aspect == 1.0 else {"fillet_aspect": self.fillet_aspect}

    def cavity_volume(self) -> float:
        """Analytic cavity volume (mm^3) of the undeformed particle (Pappus)."""
        return self.cavity_profile().volume()

    def solid_volume(self) -> float:
        """Analytic volume of silicone (mm^3)."""
        return self.outer_profile().volume() - self.cavity_volume()


@dataclass(frozen=True)
class TypeI(_Cylinder):
    """A type I particle: a hollow cylinder with filleted outer corners (lengths in mm).

    Parameters
    ----------
    height : H, along the cylinder axis z (paper: 10 mm).
    radius : R, outer radius (paper: 10 mm).
    thickness : t, wall thickness of the side wall (and of the end caps unless
        ``cap_thickness`` is given; paper: 2 mm).
    fillet_radius : r, outer corner radius, ``0 <= r <= min(H/2, R)``.
    cavity_fillet_radius : corner radius of the cavity (mm); ``None``: set by
        ``cavity_corner``.
    cavity_corner : how the cavity corner follows r when ``cavity_fillet_radius`` is None:
        ``"same-radius"`` (default), the cavity corner rounded with the outer fillet's
        radius r as far as the cavity allows, ``min(r, R - t, H/2 - t_cap)`` (a mould core
        filleted with the same tool; the corner wall is thicker than t); ``"offset"``, the
        uniform-wall reading ``max(r - t, 0)`` (the cavity is the inward offset).
    cap_thickness : thickness of the flat top and bottom walls; ``None`` means t (the
        paper's single "wall thickness"). A reading of docs/readings.md: the particles are
        moulded as two halves, and the paper never states the caps' thickness.
    fillet_aspect : the outer fillet's axial over radial extent (default 1, a circular
        arc of radius r): a quarter ellipse of semi-axes r (radial) and a r (axial),
        a fillet that is not a perfect arc (a printed mould's corner); 0.2 <= a <= 5,
        a r <= H/2. The cavity corner stays a circular arc.
    """

    height: float = 10.0
    radius: float = 10.0
    thickness: float = 2.0
    fillet_radius: float = 0.0
    cavity_fillet_radius: float | None = field(default=None)
    cap_thickness: float | None = field(default=None)
    cavity_corner: str = "same-radius"
    fillet_aspect: float = 1.0

    kind = "I"
    #: a type I particle has no pillar (the contract's ``pillar_radius``; type II's, mm)
    pillar_radius = None

    def __post_init__(self) -> None:
        self._check_cylinder()
        H, R, t, r = self.height, self.radius, self.thickness, self.fillet_radius
        tc = self.cap
        name, symbol = (
            ("thickness t", "t") if self.cap_thickness is None else ("cap_thickness",) * 2
        )
        if 2 * tc >= H:
            raise GeometryError(
                f"{name} = {tc:g} mm: the two end caps need 2 x {tc:g} < H = {H:g} mm "
                f"(allowed 0 < {symbol} < {H / 2:g} mm)"
            )
        self._check_fillet()
        rc = self.cavity_radius_corner
        limit = min(R - t, H / 2 - tc)
        if not (math.isfinite(rc) and 0 <= rc <= limit):
            raise GeometryError(
                f"cavity_fillet_radius = {rc!r} mm: must lie in [0, min(R - t, H/2 - t_cap)] = "
                f"[0, {limit:g}] mm"
            )
        if r > min(t, tc) and (rc < r - t or tc != t or self.fillet_aspect != 1.0):
            wall = min_wall(self.outer_profile(), self.cavity_profile())
            if wall < 0.1 * min(t, tc):
                raise GeometryError(
                    f"cavity_fillet_radius = {rc:g} mm does not fit inside the outer fillet "
                    f"r = {r:g} mm: the corner wall would be only {wall:.3g} mm thick "
                    f"(< t/10); use a cavity fillet >= {r - t:g} mm"
                )

    # -- constructors -----------------------------------------------------------------
    @classmethod
    def from_ratios(
        cls,
        r_over_t: float = 0.0,
        h_over_t: float = 5.0,
        R_over_t: float = 5.0,  # noqa: N803 - the paper's symbol
        thickness: float = 2.0,
        **kwargs,
    ) -> TypeI:
        """Build from the paper's dimensionless ratios and the length scale ``thickness`` (mm)."""
        _positive("thickness t", thickness)
        check_ratios(r_over_t, h_over_t, R_over_t, two_caps=kwargs.get("cap_thickness") is None)
        return cls(
            height=h_over_t * thickness,
            radius=R_over_t * thickness,
            thickness=thickness,
            fillet_radius=r_over_t * thickness,
            **kwargs,
        )

    def scaled(self, factor: float) -> TypeI:
        """The same shape with every length multiplied by ``factor``."""
        _positive("scale factor", factor)
        rc = None if self.cavity_fillet_radius is None else self.cavity_fillet_radius * factor
        cap = None if self.cap_thickness is None else self.cap_thickness * factor
        return replace(
            self,
            height=self.height * factor,
            radius=self.radius * factor,
            thickness=self.thickness * factor,
            fillet_radius=self.fillet_radius * factor,
            cavity_fillet_radius=rc,
            cap_thickness=cap,
        )

    # -- derived quantities -------------------------------------------------------------
    @property
    def cavity_radius_corner(self) -> float:
        """The cavity corner radius actually used (mm)."""
        if self.cavity_fillet_radius is not None:
            return float(self.cavity_fillet_radius)
        if self.cavity_corner == "same-radius":
            return min(self.fillet_radius, self.radius - self.thickness, self.height / 2 - self.cap)
        return max(self.fillet_radius - self.thickness, 0.0)

    def cavity_profile(self) -> RevolvedProfile:
        """The cavity: radius R - t, half-height H/2 - t_cap."""
        return RevolvedProfile(
            0.0,
            self.radius - self.thickness,
            self.height / 2 - self.cap,
            self.cavity_radius_corner,
        )

    def describe(self) -> dict[str, float | str]:
        """Plain dictionary of the spec for JSON records (lengths in mm)."""
        return {
            "particle": self.kind,
            "height_mm": self.height,
            "radius_mm": self.radius,
            "thickness_mm": self.thickness,
            "fillet_radius_mm": self.fillet_radius,
            "cavity_fillet_radius_mm": self.cavity_radius_corner,
            "cap_thickness_mm": self.cap,
            "cavity_corner": self.cavity_corner,
            "r_over_t": self.r_over_t,
            "h_over_t": self.h_over_t,
            "R_over_t": self.R_over_t,
            **self._fillet_describe(),
        }


@dataclass(frozen=True)
class TypeII(_Cylinder):
    """A type II particle: a disc with an annular cavity around a central pillar (mm).

    The solid is a cylinder of radius R and height H with outer corners filleted by r.
    The cavity is the ring ``Ra < rho < R - t``, ``|z| < H/2 - t_cap``: the pillar of
    radius Ra joins the top and bottom walls (thickness ``t_cap``, default t), the outer
    wall has thickness t. The cavity's outer corners (at rho = R - t) follow
    ``cavity_corner`` as for type I (``"same-radius"``: min(r, H/2 - t_cap, half the ring
    width); ``"offset"``: max(r - t, 0)); its inner corners, where the pillar meets the
    walls, are rounded by ``pillar_fillet_radius`` (default: r, capped the same way, the
    "fillets of radius r" of the cavity's corners). The inlet channels in the pillar are
    too small to model. The paper's particles: H = 10 mm, R = 20 mm, 6 <= Ra <= 12 mm,
    1 < t < 4 mm, 0.1 < r < 3 mm.
    """

    height: float = 10.0
    radius: float = 20.0
    thickness: float = 2.0
    fillet_radius: float = 3.0
    pillar_radius: float = 12.0
    cavity_fillet_radius: float | None = field(default=None)
    pillar_fillet_radius: float | None = field(default=None)
    cap_thickness: float | None = field(default=None)
    cavity_corner: str = "same-radius"
    fillet_aspect: float = 1.0  # the outer fillet's axial / radial extent, as type I

    kind = "II"

    def __post_init__(self) -> None:
        self._check_cylinder()
        H, R, t, r = self.height, self.radius, self.thickness, self.fillet_radius
        ra = self.pillar_radius
        _positive("pillar_radius Ra", ra)
        if ra >= R - t:
            raise GeometryError(
                f"pillar_radius Ra = {ra:g} mm: the cavity Ra < rho < R - t needs Ra < R - t "
                f"= {R - t:g} mm (allowed 0 < Ra < {R - t:g} mm)"
            )
        tc = self.cap
        if 2 * tc >= H:
            raise GeometryError(
                f"cap thickness = {tc:g} mm: the two walls need 2 x {tc:g} < H = {H:g} mm "
                f"(allowed 0 < t < {H / 2:g} mm)"
            )
        self._check_fillet()
        width, half = R - t - ra, H / 2 - tc
        co, ci = self.cavity_radius_corner, self.pillar_radius_corner
        for name, c in (("cavity_fillet_radius", co), ("pillar_fillet_radius", ci)):
            if not (math.isfinite(c) and 0 <= c <= half):
                raise GeometryError(
                    f"{name} = {c!r} mm: must lie in [0, H/2 - t_cap] = [0, {half:g}] mm"
                )
        if co + ci > width + 1e-12:
            raise GeometryError(
                f"cavity_fillet_radius + pillar_fillet_radius = {co + ci:g} mm: the two cavity "
                f"corners must fit the ring width R - t - Ra = {width:g} mm"
            )
        if r > 0:
            wall = min_wall(self.outer_profile(), self.cavity_profile())
            if wall < 0.1 * min(t, tc):
                raise GeometryError(
                    f"cavity_fillet_radius = {co:g} mm does not fit inside the outer fillet "
                    f"r = {r:g} mm: the corner wall would be only {wall:.3g} mm thick (< t/10)"
                )

    @classmethod
    def from_ratios(
        cls,
        r_over_t: float = 1.5,
        Ra_over_t: float = 6.0,  # noqa: N803 - the paper's symbols
        R_over_t: float = 10.0,  # noqa: N803
        h_over_t: float = 5.0,
        thickness: float = 2.0,
        **kwargs,
    ) -> TypeII:
        """Build from the authors' label-key ratios and the length scale ``thickness`` (mm)."""
        _positive("thickness t", thickness)
        check_ratios(r_over_t, h_over_t, R_over_t, Ra_over_t,
                     two_caps=kwargs.get("cap_thickness") is None)  # fmt: skip
        return cls(
            height=h_over_t * thickness, radius=R_over_t * thickness, thickness=thickness,
            fillet_radius=r_over_t * thickness, pillar_radius=Ra_over_t * thickness, **kwargs,
        )  # fmt: skip

    def scaled(self, factor: float) -> TypeII:
        """The same shape with every length multiplied by ``factor``."""
        _positive("scale factor", factor)

        def s(v):
            return None if v is None else v * factor

        return replace(
            self, height=self.height * factor, radius=self.radius * factor,
            thickness=self.thickness * factor, fillet_radius=self.fillet_radius * factor,
            pillar_radius=self.pillar_radius * factor,
            cavity_fillet_radius=s(self.cavity_fillet_radius),
            pillar_fillet_radius=s(self.pillar_fillet_radius), cap_thickness=s(self.cap_thickness),
        )  # fmt: skip

    def _corner_limit(self) -> float:
        return min(
            self.height / 2 - self.cap, (self.radius - self.thickness - self.pillar_radius) / 2
        )

    @property
    def cavity_radius_corner(self) -> float:
        """Radius (mm) of the cavity's outer corners, at rho = R - t."""
        if self.cavity_fillet_radius is not None:
            return float(self.cavity_fillet_radius)
        if self.cavity_corner == "same-radius":
            return min(self.fillet_radius, self._corner_limit())
        return max(self.fillet_radius - self.thickness, 0.0)

    @property
    def pillar_radius_corner(self) -> float:
        """Radius (mm) of the cavity's inner corners, where the pillar meets the walls."""
        if self.pillar_fillet_radius is not None:
            return float(self.pillar_fillet_radius)
        return min(self.fillet_radius, self._corner_limit())

    @property
    def Ra_over_t(self) -> float:  # noqa: N802 - the paper's symbol
        return self.pillar_radius / self.thickness

    def cavity_profile(self) -> RevolvedProfile:
        """The annular cavity: Ra < rho < R - t, |z| < H/2 - t_cap."""
        return RevolvedProfile(
            self.pillar_radius, self.radius - self.thickness, self.height / 2 - self.cap,
            self.cavity_radius_corner, self.pillar_radius_corner,
        )  # fmt: skip

    def describe(self) -> dict[str, float | str]:
        return {
            "particle": self.kind, "height_mm": self.height, "radius_mm": self.radius,
            "thickness_mm": self.thickness, "fillet_radius_mm": self.fillet_radius,
            "pillar_radius_mm": self.pillar_radius,
            "cavity_fillet_radius_mm": self.cavity_radius_corner,
            "pillar_fillet_radius_mm": self.pillar_radius_corner, "cap_thickness_mm": self.cap,
            "cavity_corner": self.cavity_corner, "r_over_t": self.r_over_t,
            "Ra_over_t": self.Ra_over_t, "R_over_t": self.R_over_t, "h_over_t": self.h_over_t,
            **self._fillet_describe(),
        }  # fmt: skip
