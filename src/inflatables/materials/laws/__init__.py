"""Hyperelastic material laws, one small function per file, in one registry
(:mod:`inflatables.materials.laws.registry`): every other module of this folder is a law,
imported here, and registers itself.
"""

import importlib
import pkgutil

from .registry import (
    LAWS,
    InvariantDerivatives,
    Law,
    StretchDerivatives,
    get_law,
    register,
)

__all__ = ["LAWS", "InvariantDerivatives", "Law", "StretchDerivatives", "get_law", "register"]

for _module in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    if _module.name != "registry":
        importlib.import_module(f"{__name__}.{_module.name}")
