"""How big a run will be, before it starts: nodes, DOFs, memory, equilibria and time.

The estimates are fits to measured runs (2 cores, this package's solvers; see
``tests/experiment/test_estimates.py`` for the check against real meshes):

- nodes ~ 0.85 V / h^3 + 1.46 (V / t) / h^2 for a solid of volume V (mm^3), wall t and
  mesh size h (the second term: the walls' surfaces); a 10-node eighth model has about
  as many nodes as the 4-node whole particle;
- peak memory ~ 150 MB + jobs x c_m n^(4/3) MB (the sparse Cholesky factor of a 3D mesh
  grows as n^(4/3)), c_m = 0.9e-3 for the spring network, 1.7e-3 for the continuum;
- time per equilibrium ~ c_t (n / 1000)^1.3 s on one core, c_t = 0.06 s for the network,
  0.5 s for the continuum; an equilibrium is one pressure of the inflation or one closure
  step of a compression, and the compressions run in ``jobs`` processes.

They are meant to be right within a factor of about 1.5, which is enough to say "minutes"
or "days", and to refuse (:func:`check`) a run that would not fit in memory or would solve
an absurd number of equilibria, unless the user insists.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from ..geometry.particles import TypeI, TypeII

#: Refuse runs whose estimated peak memory exceeds this fraction of the available memory.
MEMORY_FRACTION = 0.5
#: Refuse runs with more equilibria than this (a paper curve has 77).
MAX_EQUILIBRIA = 5000


@dataclass(frozen=True)
class Estimate:
    """The size of a run (memory in MB, time in s)."""

    nodes: int
    dofs: int
    equilibria: int
    memory_mb: float
    seconds: float
    #: Numba compiling the model's kernels first (the first run after installing), s
    compile_seconds: float = 0.0

    def text(self) -> str:
        compiling = (f", plus about {duration(self.compile_seconds)} to compile the kernels "
                     "(the first run after installing; later runs read them from Numba's "
                     "cache; `inflatables compile` does it once for every model)"
                     if self.compile_seconds else "")  # fmt: skip
        return (
            f"about {self.nodes} nodes ({self.dofs} DOFs), {self.equilibria} equilibria, "
            f"{self.memory_mb:.0f} MB of memory and {duration(self.seconds)} on this machine's "
            f"cores{compiling}"
        )


#: Numba compiling a model's kernels on a cold cache (s; the first run after installing,
#: measured on 2 cores: the 2 mm Yeoh curve 15.6-15.9 s cold against 7.5-7.6 s warm since
#: the kernels run in one thread, the springs quickstart 8.9-10.0 s against 7.1-8.4 s since
#: the cavity volume's kernel compiles in 0.6 s instead of 3), by element order (2:
#: continuum, 1: springs), and the kernel module whose cached index tells whether they are
#: compiled.
COMPILE = {2: (8.0, "terms/hyperelastic", "polynomial"), 1: (2.0, "terms", "springs")}


def compile_seconds(order: int) -> float:
    """The time Numba will take to compile the kernels of a model on ``order``-node
    elements before it runs: 0 where its cache holds them (``cache=True``: in the
    package's ``__pycache__``, the user's ``~/.cache/numba``, or ``NUMBA_CACHE_DIR``)."""
    from pathlib import Path

    seconds, folder, stem = COMPILE[order]
    pattern = f"{stem}.*.nbi"
    custom = os.environ.get("NUMBA_CACHE_DIR")
    if custom:
        places = [Path(custom)]
    else:
        places = [Path(__file__).parents[1] / folder / "__pycache__",
                  Path.home() / ".cache" / "numba"]  # fmt: skip
    for place in places:
        if place.is_dir() and next(place.rglob(pattern), None) is not None:
            return 0.0
    return seconds


def duration(seconds: float) -> str:
    """A rough duration in words."""
    if seconds < 90:
        return f"{max(seconds, 1):.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    if seconds < 2 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.0f} days"


def nodes(particle: TypeI | TypeII, mesh_size: float) -> int:
    """Estimated number of mesh nodes of ``particle`` at ``mesh_size`` (mm)."""
    volume = particle.solid_volume()
    h = float(mesh_size)
    return int(0.85 * volume / h**3 + 1.46 * volume / particle.thickness / h**2) + 1


def available_memory_mb() -> float:
    """Memory available to a new process (MB): MemAvailable on Linux, else the total."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20
    except (ValueError, OSError, AttributeError):
        return math.inf


def estimate(particle: TypeI | TypeII, order: int, mesh_size: float, pressures: int, closures: int,
             trials: int = 1, jobs: int = 1) -> Estimate:  # fmt: skip
    """The size of ``trials`` curves of ``pressures`` pressures with ``closures`` steps, for a
    model on ``order``-node elements (1: the spring network's 4-node tetrahedra, 2: the
    continuum's 10-node ones)."""
    n = nodes(particle, mesh_size)
    c_m, c_t = (1.7e-3, 0.5) if order == 2 else (0.9e-3, 0.06)
    parallel = max(1, min(jobs, pressures))
    equilibria = trials * pressures * (1 + closures)
    per = c_t * (n / 1000) ** 1.3
    seconds = trials * per * (pressures + pressures * closures / parallel)
    return Estimate(n, 3 * n, equilibria, 150 + parallel * c_m * n ** (4 / 3), seconds,
                    compile_seconds(order))  # fmt: skip


def estimate_case(case) -> Estimate:
    """The size of one study case (:class:`~inflatables.studies.runner.Case`), run on one core."""
    from .protocol import Protocol

    closures = Protocol((0.0,), **dict(case.protocol)).closures(case.particle.radius)
    return estimate(case.particle, case.model.mesh_options.order, case.mesh_size,
                    len(case.pressures_kpa), len(closures))  # fmt: skip


def check(est: Estimate, force: bool = False) -> None:
    """Raise ValueError (naming ``--force``) if the run is too big for this machine."""
    if force:
        return
    memory = available_memory_mb()
    if est.memory_mb > MEMORY_FRACTION * memory:
        raise ValueError(
            f"this run needs {est.text()}: more than half the memory available "
            f"({memory:.0f} MB); use a coarser --mesh-size, or --force to run it anyway"
        )
    if est.equilibria > MAX_EQUILIBRIA:
        raise ValueError(
            f"this run needs {est.text()}: more than {MAX_EQUILIBRIA} equilibria (check "
            "--step and --pressures), or --force to run it anyway"
        )
