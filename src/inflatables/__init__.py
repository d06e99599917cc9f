"""inflatables: size and stiffness of inflatable soft particles vs inflation pressure.

Units inside the package: N, mm, MPa (energies in N*mm, stiffness in N/mm).
"""

__version__ = "0.6.1"

from .energy import Total  # noqa: E402
from .geometry import GeometryError, TypeI, TypeII  # noqa: E402
from .materials import PRESETS, Material  # noqa: E402
from .mesh import Mesh  # noqa: E402
from .meshing import MeshingError, mesh_particle  # noqa: E402
from .models.contact import FlatContact, RoughContact  # noqa: E402
from .models.continuum import ContinuumModel  # noqa: E402
from .models.network import SpringModel  # noqa: E402
from .protocol import PressureLimitError, Protocol, run_curve  # noqa: E402
from .simulation import SimulationResult, simulate  # noqa: E402
from .solvers import ConvergenceError, SolverOptions, minimize  # noqa: E402
from .terms.pressure import PressureLoad, cavity_volume  # noqa: E402
from .terms.rough_plates import rough_plates  # noqa: E402
from .terms.springs import spring_network  # noqa: E402

__all__ = [
    "PRESETS",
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
