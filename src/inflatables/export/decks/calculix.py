"""The CalculiX deck (``ccx -i calculix`` runs it; C3D10, a C3D8 rigid plate) and its
answers read back from the ``.dat`` file (:func:`read_calculix_dat`).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ...core.mesh import Mesh
from .cards import PLATE_CELLS, DeckCase, shared_cards, step_cards


def write_calculix(path: Path, mesh: Mesh, case: DeckCase) -> None:
    """``path`` (``ccx -i NAME`` runs it): the CalculiX deck (module docstring)."""
    lines, ids = shared_cards(mesh, case, abaqus=False)
    Path(path).write_text("\n".join(lines + step_cards(case, ids, abaqus=False)) + "\n")


def read_calculix_dat(path: Path, n_nodes: int, ref: int) -> tuple[np.ndarray, list[float]]:
    """From a CalculiX .dat file of our deck: the displacements (n_nodes, 3) at the end
    of the inflation step and the reference node's RF_x (N) at the end of every step
    (the inflation's first, then one per closure)."""
    text = Path(path).read_text()
    header = re.compile(
        r"^\s*(displacements|forces) \(\w+,\w+,\w+\) for set (\w+) and time\s+(\S+)", re.M
    )
    found = list(header.finditer(text))
    u = None
    rf: list[float] = []
    for i, m in enumerate(found):
        end = found[i + 1].start() if i + 1 < len(found) else len(text)
        rows = []
        for line in text[m.end() : end].splitlines():
            parts = line.split()
            if len(parts) == 4:
                rows.append([int(parts[0])] + [float(v) for v in parts[1:]])
        t = float(m.group(3))  # total time: step k ends at k
        at_end = t >= 1.0 - 1e-9 and abs(t - round(t)) < 1e-9
        if m.group(1) == "displacements" and abs(t - 1.0) < 1e-9 and len(rows) >= n_nodes:
            arr = np.array(rows)
            u = np.zeros((n_nodes, 3))
            u[arr[:, 0].astype(int) - 1] = arr[:, 1:]
        if m.group(1) == "forces" and at_end:
            rf += [r[1] for r in rows if r[0] == ref]
    if u is None:
        raise ValueError(f"{path}: no displacements of the {n_nodes} particle nodes")
    return u, rf


def reference_node(mesh: Mesh) -> int:
    """The plate's reference node id in the CalculiX deck (after the particle's nodes and
    the plate's two layers of grid nodes)."""
    return int(mesh.n_nodes + 2 * (PLATE_CELLS + 1) ** 2 + 1)
