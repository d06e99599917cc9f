"""The package's layout: no import circle anywhere in ``src/`` (every import counted: at
module level, inside functions and under ``TYPE_CHECKING``; a package that discovers its
modules with ``importlib`` counts as importing each), no private name imported across
modules, and the 0.6 module paths still importing, with a warning, for one release."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"


def modules(src: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every module under ``src``."""
    out = {}
    for path in src.rglob("*.py"):
        parts = path.relative_to(src).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph(src: Path) -> dict[str, set[str]]:
    """module -> the modules of ``src`` it imports (each import statement anywhere in the
    file, resolved to the deepest module it names; a package whose ``__init__`` walks
    its folder with ``pkgutil`` imports every module there)."""
    found = modules(src)
    graph: dict[str, set[str]] = {m: set() for m in found}
    for module, path in found.items():
        is_package = path.name == "__init__.py"
        text = path.read_text()
        for node in ast.walk(ast.parse(text)):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(module, is_package, node)
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in found else base
                           for a in node.names]  # fmt: skip
            for target in targets:
                while target and target not in found and "." in target:
                    target = target.rsplit(".", 1)[0]
                if target in found and target != module:
                    graph[module].add(target)
        if is_package and "pkgutil.iter_modules" in text:  # discovery: imports its folder
            graph[module] |= {m for m in found if m.rsplit(".", 1)[0] == module}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(graph)))
    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_circle_in_the_package():
    graph = import_graph(SRC)
    assert len(graph) > 100 and "inflatables.experiment.steps" in graph
    found = cycles(graph)
    assert found == [], "import circles: " + "; ".join(" <-> ".join(c) for c in found)


@pytest.mark.slow
def test_the_check_finds_a_circle_added_on_purpose(tmp_path):
    """The checker itself: a copy of the package with one import added that closes a
    circle (the mesh importing the simulation, which imports the mesh) is refused, and so
    is a registry whose law modules import their package back."""
    import shutil

    copy = tmp_path / "src"
    shutil.copytree(SRC / "inflatables", copy / "inflatables",
                    ignore=shutil.ignore_patterns("__pycache__"))  # fmt: skip
    mesh = copy / "inflatables" / "core" / "mesh.py"
    mesh.write_text(mesh.read_text() + "\n\ndef _late():\n"
                    "    from ..experiment.simulate import simulate  # noqa: F401\n")
    (circle,) = cycles(import_graph(copy))
    assert "inflatables.core.mesh" in circle and "inflatables.experiment.simulate" in circle
    law = copy / "inflatables" / "materials" / "laws" / "yeoh.py"
    law.write_text(law.read_text().replace("from .registry import", "from . import"))
    assert any("inflatables.materials.laws.yeoh" in c for c in cycles(import_graph(copy)))


def test_no_private_name_is_imported_across_modules():
    offenders = []
    for module, path in modules(SRC).items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.level or "inflatables" in
                                                      (node.module or "")):  # fmt: skip
                offenders += [f"{module}: {a.name}" for a in node.names
                              if a.name.startswith("_") and not a.name.startswith("__")]
    assert offenders == []


@pytest.mark.parametrize("old, name, new", [
    ("inflatables.protocol", "run_curve", "inflatables.experiment.curve"),
    ("inflatables.protocol", "Compressions", "inflatables.experiment.schedule"),
    ("inflatables.simulation", "simulate", "inflatables.experiment.simulate"),
    ("inflatables.study", "run_study", "inflatables.studies.runner"),
    ("inflatables.laws.yeoh", "yeoh", "inflatables.materials.laws.yeoh"),
    ("inflatables.decks", "read_calculix_dat", "inflatables.export.decks"),
])  # fmt: skip
def test_the_old_module_paths_import_with_a_warning(old, name, new):
    """``inflatables.protocol`` held run_curve and Compressions: both are found where they
    went (the alias reads every module the old one was split into)."""
    sys.modules.pop(old, None)
    parent = old.rsplit(".", 1)[0]
    if parent != "inflatables":  # an old package: imported first, its own warning apart
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            importlib.import_module(parent)
    with pytest.warns(DeprecationWarning, match=f"{old} moved to"):
        module = importlib.import_module(old)
    assert getattr(module, name) is getattr(importlib.import_module(new), name)


def test_renamed_classes_keep_their_old_names_for_a_release():
    from inflatables.design import sweep, targets
    from inflatables.experiment import protocol
    from inflatables.identify import inverse

    for module, old, new in ((protocol, "Sweep", "CompressionSweep"),
                             (sweep, "Sweep", "DesignSweep"),
                             (targets, "Target", "DesignTarget"),
                             (inverse, "Target", "MeasuredParticle")):  # fmt: skip
        with pytest.warns(DeprecationWarning, match=f"{old} is .*{new}"):
            assert getattr(module, old) is getattr(module, new)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        import inflatables  # the package itself imports nothing deprecated

        assert inflatables.TypeI and inflatables.run_curve


@pytest.mark.slow
def test_the_package_imports_in_a_fresh_interpreter_without_a_warning():
    run = subprocess.run([sys.executable, "-W", "error", "-c", "import inflatables.cli"],
                         capture_output=True, text=True)  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
