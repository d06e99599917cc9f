"""The module paths of inflatables 0.6, kept for one release (0.7) as deprecated aliases.

In 0.7 the top level was regrouped into one folder per workflow (docs/architecture.md).
``import inflatables.protocol`` and ``from inflatables.protocol import run_curve`` still
work, with a DeprecationWarning naming the new module; they will be removed in 0.8. An
alias module reads every name from the new modules it lists (the first that has it), so
a name that moved with its module is found where it went.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings

#: old module -> the new modules its names now live in (first match wins)
MOVED: dict[str, tuple[str, ...]] = {
    "inflatables.mesh": ("inflatables.core.mesh",),
    "inflatables.elements": ("inflatables.core.elements",),
    "inflatables.energy": ("inflatables.core.energy", "inflatables.core.hessian"),
    "inflatables.contracts": ("inflatables.core.contracts",),
    "inflatables.meshing": ("inflatables.geometry.meshing",),
    "inflatables.verification": ("inflatables.geometry.specimens",
                                 "inflatables.materials.homogeneous"),
    "inflatables.laws": ("inflatables.materials.laws",),
    "inflatables.material_files": ("inflatables.materials.files",),
    "inflatables.homogeneous": ("inflatables.materials.homogeneous",),
    "inflatables.material_fit": ("inflatables.materials.fit",),
    "inflatables.fabrication": ("inflatables.models.fabrication",),
    "inflatables.calibration": ("inflatables.models.network_modulus",),
    "inflatables.protocol": ("inflatables.experiment.protocol", "inflatables.experiment.setup",
                             "inflatables.experiment.steps", "inflatables.experiment.schedule",
                             "inflatables.experiment.curve"),
    "inflatables.analysis": ("inflatables.experiment.analysis",),
    "inflatables.simulation": ("inflatables.experiment.simulate",),
    "inflatables.estimates": ("inflatables.experiment.estimates",),
    "inflatables.experiments": ("inflatables.measured.authors",),
    "inflatables.forcedisp": ("inflatables.measured.forcedisp",),
    "inflatables.inverse": ("inflatables.identify.inverse",),
    "inflatables.propagation": ("inflatables.identify.propagation",),
    "inflatables.study": ("inflatables.studies.runner",),
    "inflatables.paper_figures": ("inflatables.studies.paper_figures",),
    "inflatables.designspace": ("inflatables.design.space",),
    "inflatables.sweep": ("inflatables.design.sweep",),
    "inflatables.surrogate": ("inflatables.design.surrogate",),
    "inflatables.adaptive": ("inflatables.design.adaptive",),
    "inflatables.design_maps": ("inflatables.design.maps",),
    "inflatables.design_report": ("inflatables.design.report",),
    "inflatables.cad": ("inflatables.export.cad",),
    "inflatables.moulds": ("inflatables.export.moulds",),
    "inflatables.decks": ("inflatables.export.decks",),
    "inflatables.output_folder": ("inflatables.output.folder",),
    "inflatables.io": ("inflatables.output.files", "inflatables.materials.files"),
    "inflatables.plots": ("inflatables.output.plots",),
    "inflatables.report": ("inflatables.output.report",),
}
#: old submodule prefixes that moved whole (``inflatables.laws.yeoh``)
MOVED_PACKAGES = {"inflatables.laws.": "inflatables.materials.laws."}


class _Alias(types.ModuleType):
    """A module whose names are read from the new modules it stands for."""

    def __init__(self, name: str, targets: tuple[str, ...]):
        super().__init__(name, f"Deprecated alias of {', '.join(targets)} (inflatables 0.7).")
        self.__targets = targets

    def __getattr__(self, attr: str):
        if attr.startswith("__"):
            raise AttributeError(attr)
        for target in self.__targets:
            module = importlib.import_module(target)
            if hasattr(module, attr):
                return getattr(module, attr)
        raise AttributeError(f"module {self.__name__!r} (moved to "
                             f"{', '.join(self.__targets)}) has no attribute {attr!r}")

    def __dir__(self):
        names: set[str] = set()
        for target in self.__targets:
            names |= set(dir(importlib.import_module(target)))
        return sorted(names)


class _Loader(importlib.abc.Loader):
    def __init__(self, targets: tuple[str, ...]):
        self.targets = targets

    def create_module(self, spec):
        module = _Alias(spec.name, self.targets)
        if spec.name + "." in MOVED_PACKAGES:  # an old package: its submodules import too
            module.__path__ = []
        return module

    def exec_module(self, module) -> None:
        warnings.warn(
            f"{module.__name__} moved to {', '.join(self.targets)} in inflatables 0.7; the "
            "old path is removed in 0.8",
            DeprecationWarning,
            stacklevel=2,
        )


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname, path=None, target=None):
        targets = MOVED.get(fullname)
        if targets is None:
            for old, new in MOVED_PACKAGES.items():
                if fullname.startswith(old):
                    targets = (new + fullname[len(old):],)
                    break
        if targets is None:
            return None
        return importlib.util.spec_from_loader(fullname, _Loader(targets))


def install() -> None:
    """Put the finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.append(_Finder())


def renamed(module: str, names: dict[str, str]):
    """A module ``__getattr__`` for names renamed in 0.7 (``{"Sweep": "CompressionSweep"}``):
    the old name gives the new object, with a DeprecationWarning (removed in 0.8)."""

    def module_getattr(name: str):
        new = names.get(name)
        if new is None:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        warnings.warn(
            f"{module}.{name} is {module}.{new} since inflatables 0.7 (the old name is "
            "removed in 0.8)",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(sys.modules[module], new)

    return module_getattr


def forwarded(module: str, new_module: str, names: tuple[str, ...]):
    """A module ``__getattr__`` for names that moved to ``new_module`` in 0.7: the old
    place gives the object, with a DeprecationWarning (removed in 0.8)."""

    def module_getattr(name: str):
        if name not in names:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        warnings.warn(
            f"{module}.{name} moved to {new_module} in inflatables 0.7 (the old place is "
            "removed in 0.8)",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(importlib.import_module(new_module), name)

    return module_getattr
