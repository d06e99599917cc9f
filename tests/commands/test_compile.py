"""``inflatables compile`` (issue 31: no cold start): after it, a run compiles nothing."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

#: A tiny continuum and springs run after the compile, then every kernel of the package
#: asked whether it was compiled here (a cache miss) or loaded from the cache.
PROBE = """
import importlib, pkgutil, numba, inflatables
from inflatables import ContinuumModel, SpringModel, TypeI, simulate
from inflatables.materials.material import Material
spec = TypeI.from_ratios(r_over_t=1.0)
for model in (ContinuumModel(), ContinuumModel(material=Material("ogden", (0.06, 2.0))),
              SpringModel(a=0.0)):
    simulate(spec, model, "0,0.5psi", mesh_size=2.5, jobs=1, protocol={"closure": 1.05})
misses = {}
for info in pkgutil.walk_packages(inflatables.__path__, "inflatables."):
    if info.name.endswith(("__main__", ".moved")) or ".commands" in info.name:
        continue
    module = importlib.import_module(info.name)
    for name, f in vars(module).items():
        if isinstance(f, numba.core.registry.CPUDispatcher) and f.__module__ == info.name:
            missed = sum(f.stats.cache_misses.values())
            if missed:
                misses[f"{info.name}.{name}"] = missed
print("MISSES", misses)
"""


@pytest.mark.slow
def test_after_compile_a_run_loads_every_kernel_from_the_cache(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    done = subprocess.run([sys.executable, "-m", "inflatables", "compile"], env=env,
                          capture_output=True, text=True, timeout=600)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "the kernels are cached" in done.stdout
    probe = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True,
                           text=True, timeout=600)  # fmt: skip
    assert probe.returncode == 0, probe.stderr
    assert "MISSES {}" in probe.stdout, probe.stdout


def test_compile_says_what_it_does(capsys):
    from inflatables.cli import main

    assert main(["compile", "--help"]) == 0
    assert "once after installing" in capsys.readouterr().out.replace("\n", " ")
