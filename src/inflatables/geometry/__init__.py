"""Geometry: the particles as frozen specs (:mod:`.particles`: type I and II, their ratios
and profiles), meshed by gmsh (:mod:`.meshing`: build, then convert), and the specimens
the models are verified against (:mod:`.specimens`)."""

from .particles import (
    CAVITY_CORNERS,
    GeometryError,
    RevolvedProfile,
    TypeI,
    TypeII,
    check_ratios,
    min_wall,
)

__all__ = ["CAVITY_CORNERS", "GeometryError", "RevolvedProfile", "TypeI", "TypeII",
           "check_ratios", "min_wall"]  # fmt: skip
