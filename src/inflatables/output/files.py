"""Result files: CSV tables, the JSON of inputs, the k/k0 plot and ParaView files.

A run writes, in its output folder:

- ``results.csv``            one row per pressure: means and standard deviations over trials
- ``force_displacement.csv`` plate force vs closure for every trial and pressure
- ``inputs.json``            every input, the package version, mesh counts, timings
- ``k_over_k0.png``          k/k0 vs p with error bars (standard deviations)
- ``strain_section*.png``   continuum: lambda_1 - 1 on the plane y = 0 (inflated, compressed)
- ``vtu/``                   inflated and compressed states of the first trial
  (tetrahedra with displacement, plus the spring network with its stretches) and
  ``states.pvd``, a ParaView collection indexed by pressure.

The folder is checked before the run, locked while it lasts, and written whole or not at
all (:mod:`inflatables.output.folder`): a re-run replaces the files of the previous run and
keeps the ones you put there.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..units import mpa_to_kpa
from .folder import reserve, write_marker

if TYPE_CHECKING:
    from ..experiment.simulate import SimulationResult


def write_table(path: Path, table: Mapping[str, Any]) -> None:
    """Write columns (sequences of equal length) as a CSV with a header row."""
    names = list(table)
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(names)
        for row in zip(*(np.asarray(table[n]) for n in names), strict=True):
            writer.writerow(
                [f"{v:.10g}" if isinstance(v, (float, np.floating)) else v for v in row]
            )


def _force_rows(result):
    for trial, curve in enumerate(result.curves):
        for record in curve.records:
            for d, f, f2 in zip(
                record.closures, record.forces, record.forces_other_plate, strict=True
            ):
                yield (trial, curve.seed, mpa_to_kpa(record.pressure), d, f, f2, record.stiffness)


def write_states_vtu(result: SimulationResult, folder: Path) -> None:
    """ParaView files of the first trial's inflated and compressed states.

    Tetrahedra carry the displacement (points) and the model's fields
    (:meth:`~inflatables.core.contracts.BuiltModel.fields`: for the continuum model the
    element-mean maximum principal strain <lambda_1> - 1, for the spring network each
    node's largest spring strain); a model with springs adds a file of line cells with
    each spring's strain. A model cut by symmetry is written whole (mirrored), as the
    particle looks.
    """
    import meshio

    from ..core.mesh import mirror_eighth

    mesh, curve, built = result.meshes[0], result.curves[0], result.built[0]
    folder.mkdir()
    cell_type = "tetra10" if mesh.order == 2 else "tetra"
    if mesh.symmetry == "eighth":
        shown, source, signs = mirror_eighth(mesh, with_map=True)
    else:
        shown, source, signs = mesh, np.arange(mesh.n_nodes), np.ones(mesh.nodes.shape)
    copies = len(shown.tets) // len(mesh.tets)
    entries = []
    for i, record in enumerate(curve.records):
        p_kpa = float(mpa_to_kpa(record.pressure))
        for state, x in (("inflated", record.inflated), ("compressed", record.compressed)):
            name = f"{state}_{i:02d}_{p_kpa:.3f}kPa"
            fields = built.fields(x)
            x_shown = x[source] * signs
            point_data = {"displacement_mm": x_shown - shown.nodes}
            point_data.update({k: v[source] for k, v in fields.point_data.items()})
            cell_data = {k: [np.tile(v, copies)] for k, v in fields.cell_data.items()}
            if fields.lines is not None:
                meshio.write(
                    folder / f"{name}_springs.vtu",
                    meshio.Mesh(x, [("line", fields.lines)],
                                cell_data={k: [v] for k, v in (fields.line_data or {}).items()}),
                )  # fmt: skip
            meshio.write(
                folder / f"{name}.vtu",
                meshio.Mesh(x_shown, [(cell_type, shown.tets)], point_data=point_data,
                            cell_data=cell_data),
            )  # fmt: skip
            entries.append((p_kpa, state, f"{name}.vtu"))
    parts = "\n".join(
        f'    <DataSet timestep="{p:.6g}" part="{0 if s == "inflated" else 1}" file="{f}"/>'
        for p, s, f in entries
    )
    (folder / "states.pvd").write_text(
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
        f"  <Collection>\n{parts}\n  </Collection>\n</VTKFile>\n"
    )


def write_results(result: SimulationResult, out: str | Path, write_vtu: bool = True) -> Path:
    """Write every output of ``result`` into the folder ``out`` (checked, locked and
    published as :mod:`inflatables.output.folder` says); returns the folder."""
    with reserve(out, "simulate") as reservation:
        return reservation.publish(lambda folder: write_result_files(result, folder, write_vtu))


def write_result_files(result: SimulationResult, tmp: Path, write_vtu: bool = True) -> None:
    """Every output of ``result`` into the (new, empty) folder ``tmp``."""
    from .plots import plot_stiffness

    table = result.table()
    write_table(tmp / "results.csv", table)
    with open(tmp / "force_displacement.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(
            ["trial", "seed", "pressure_kPa", "closure_mm", "force_N",
             "force_other_plate_N", "k_N_per_mm"]
        )  # fmt: skip
        for row in _force_rows(result):
            writer.writerow([row[0], row[1], *(f"{v:.10g}" for v in row[2:])])
    plot_stiffness(table, tmp / "k_over_k0.png", title=_title(result))
    write_strain_sections(result, tmp)
    if write_vtu:
        write_states_vtu(result, tmp / "vtu")
    write_marker(tmp, result.inputs())


def write_strain_sections(result: SimulationResult, folder: Path) -> None:
    """``strain_section.png`` (inflated) and ``strain_section_compressed.png`` at the
    highest pressure: lambda_1 - 1 on the plane y = 0 of the first trial (continuum only;
    see :meth:`~inflatables.experiment.simulate.SimulationResult.strain_sections`)."""
    from .plots import plot_section

    for section in result.strain_sections():
        state = section["state"]
        name = "strain_section.png" if state == "inflated" else "strain_section_compressed.png"
        what = "inflated" if state == "inflated" else "inflated and compressed"
        plot_section(
            section["polygons"], section["values"], folder / name, axes=(0, 2),
            mirror=(section["mirror"],) * 2,
            title=f"{_title(result)}\n{what} at p = {section['pressure_kPa']:.3g} kPa; "
            "section y = 0 (plates normal to x)",
        )  # fmt: skip


def _title(result) -> str:
    spec = result.particle
    return (
        f"type {spec.kind}, r/t = {spec.r_over_t:g}, H/t = {spec.h_over_t:g}, "
        f"R/t = {spec.R_over_t:g}"
        + (f", Ra/t = {spec.Ra_over_t:g}" if spec.kind == "II" else "")
        + f"; {result.model.label()}; N_r = {len(result.curves)}"
    )
