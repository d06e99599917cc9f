"""inflatables: size and stiffness of inflatable soft particles vs inflation pressure.

Units inside the package: N, mm, MPa (energies in N*mm, stiffness in N/mm). The package
is one folder per workflow over a small core (docs/architecture.md); the names here are
its public API. The module paths of 0.6 (``inflatables.experiment.protocol``, ...) still import,
with a DeprecationWarning, until 0.8 (:mod:`inflatables.moved`).
"""

import warnings as _warnings

from . import moved as _moved
from .core.energy import Total
from .core.mesh import Mesh
from .experiment.curve import run_curve
from .experiment.protocol import PressureLimitError, Protocol
from .experiment.simulate import SimulationResult
from .experiment.simulate import simulate as _simulate
from .geometry.meshing import MeshingError, mesh_particle
from .geometry.particles import GeometryError, TypeI, TypeII
from .materials.files import PRESETS
from .materials.material import Material
from .models.contact import FlatContact, RoughContact
from .models.continuum import ContinuumModel
from .models.network import SpringModel
from .solvers import ConvergenceError, SolverOptions, minimize
from .terms.pressure import PressureLoad, cavity_volume
from .terms.rough_plates import rough_plates
from .terms.springs import spring_network
from .version import __version__

_moved.install()


def simulate(*args, out=None, write_vtu: bool = True, **kwargs) -> SimulationResult:
    """:func:`inflatables.experiment.simulate.simulate` (its parameters and result).

    ``out`` and ``write_vtu`` are deprecated (0.7; removed in 0.8): ``simulate`` computes
    and returns, and :func:`inflatables.output.files.write_results` writes. Given, the
    folder is still checked and locked before the computation and published after it.
    """
    if out is None:
        return _simulate(*args, **kwargs)
    from .output.files import write_result_files
    from .output.folder import reserve

    _warnings.warn(
        "simulate(out=...) is deprecated since inflatables 0.7 (removed in 0.8): call "
        "inflatables.output.files.write_results(result, out) on its result",
        DeprecationWarning,
        stacklevel=2,
    )
    with reserve(out, "simulate") as reservation:
        result = _simulate(*args, **kwargs)
        reservation.publish(lambda folder: write_result_files(result, folder, write_vtu))
    return result


__all__ = [
    "PRESETS",
    "__version__",
    "ContinuumModel",
    "ConvergenceError",
    "FlatContact",
    "GeometryError",
    "Material",
    "Mesh",
    "MeshingError",
    "PressureLimitError",
    "PressureLoad",
    "Protocol",
    "RoughContact",
    "SimulationResult",
    "SolverOptions",
    "SpringModel",
    "Total",
    "TypeI",
    "TypeII",
    "cavity_volume",
    "mesh_particle",
    "minimize",
    "rough_plates",
    "run_curve",
    "simulate",
    "spring_network",
]
