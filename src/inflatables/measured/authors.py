"""The authors' measured k(p), R(p) for type I and II particles and the agreement measures.

The data repository (github.com/nidhipashine/Inflatable-particles) holds, under
``Experimental data/Type I particles/``, one file per outer fillet radius,
``k_vs_P_cylinder_fillet_<r>mm.txt`` for r = 0, 1, 2, 4 mm (H = R = 10 mm, t = 2 mm, so
r/t = 0, 0.5, 1, 2): whitespace-separated columns pressure (psi), radius, its error
(both unmeasured, zero), k (N/mm) and its standard deviation over 3 samples x 3 repeats,
with ``#`` comment lines. :func:`load_type_i` returns them with pressures in kPa.

Type II (``Experimental data/Type II particles/``): ``mean_<L>.txt`` per particle label L
(columns pressure in psi, R(p)/R, its error, k/k0, its error; ``#`` lines, commented-out
data rows included, are comments) and ``particle_label-key.txt`` (label, r/t, Ra/t, R/t,
H/t, with trailing ``#`` comments such as ``#scale 1.25x``): :func:`load_label_key`,
:func:`load_type_ii_curve` and :func:`load_type_ii`.

:func:`agreement` is docs/errata.md, 4, made explicit: the RMS difference of k/k0 and the
RMS relative error of k between a model curve and a measured one, over the measured
pressures (the model interpolated linearly in p where it was not run at them).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..units import psi_to_kpa

TYPE_I_FOLDER = Path("Experimental data") / "Type I particles"
TYPE_II_FOLDER = Path("Experimental data") / "Type II particles"
#: r/t of the type I particles and the fillet radius (mm) in their file names.
TYPE_I_FILLETS = {0.0: 0, 0.5: 1, 1.0: 2, 2.0: 4}


class DataError(ValueError):
    """A missing or malformed experimental data file (the message names file and line)."""


#: The compressive stiffness (N/mm) a silicone particle of this kind can have: the paper's
#: particles measure 0.06-0.2 N/mm, the shipped atlases span about 0.02-1 N/mm at
#: t = 2 mm, and a silicone ten times stiffer than Ecoflex 00-50 in a particle twice the
#: size stays below 10 N/mm. A k outside is a unit mistake far more often than a particle
#: (forces in mN read as N give 1000 times the stiffness).
PLAUSIBLE_STIFFNESS = (1e-3, 20.0)


def implausible_stiffness(k, what: str = "k") -> str | None:
    """A warning if any of ``k`` (N/mm) is outside :data:`PLAUSIBLE_STIFFNESS`, else None."""
    values = np.atleast_1d(np.asarray(k, dtype=float))
    low, high = PLAUSIBLE_STIFFNESS
    bad = values[~((values >= low) & (values <= high))]
    if bad.size == 0:
        return None
    shown = ", ".join(f"{v:.4g}" for v in bad[:3]) + (", ..." if bad.size > 3 else "")
    return (
        f"{what} = {shown} N/mm is outside {low:g}-{high:g} N/mm, the range of silicone "
        "particles of this kind: are the forces in N and the displacements in mm? (forces "
        "in mN read as N give 1000 times the stiffness)"
    )


@dataclass(frozen=True, eq=False)
class Measured:
    """One measured k(p) curve (pressures in kPa, k in N/mm)."""

    source: Path
    pressure_kpa: np.ndarray
    k: np.ndarray
    k_std: np.ndarray

    @property
    def k0(self) -> float:
        return float(self.k[0])

    @property
    def k_over_k0(self) -> np.ndarray:
        return self.k / self.k[0]


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _rows(path: Path):
    """(line number, fields, comment) of the data lines of a text file, as the authors
    publish them: ``#`` starts a comment (whole-line comments, commented-out data rows,
    trailing comments such as ``#scale 1.25x``), fields are separated by whitespace or
    commas, the last line may lack its newline, and the first line that is not a comment
    may be an uncommented header (``Particle label, r/t, Ra/t, R/t, H/t``): a line with no
    number in it, before any data row, is skipped as one. A line without numbers after
    the data has started is kept, to be reported as malformed."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: file not found")
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise DataError(f"{path}: not a text file") from None
    started = False
    for number, line in enumerate(text.splitlines(), start=1):
        body, _, comment = line.partition("#")
        fields = body.replace(",", " ").split()
        if not fields:
            continue
        if not started and not any(_is_number(f) for f in fields):
            started = True  # the header line (only the first line may be one)
            continue
        started = True
        yield number, fields, comment.strip()


def read_table(path: Path, n_columns: int) -> np.ndarray:
    """Rows of at least ``n_columns`` numbers from a ``#``-commented text file."""
    rows = []
    for number, fields, _ in _rows(path):
        if len(fields) < n_columns:
            raise DataError(
                f"{path}, line {number}: expected {n_columns} columns, found {len(fields)}"
            )
        try:
            rows.append([float(v) for v in fields[:n_columns]])
        except ValueError:
            raise DataError(
                f"{path}, line {number}: non-numeric value in {' '.join(fields)!r}"
            ) from None
    if not rows:
        raise DataError(f"{path}: no data rows")
    return np.array(rows)


def _check_pressures(path: Path, psi: np.ndarray) -> None:
    bad = np.flatnonzero(np.diff(psi) <= 0)
    if bad.size:
        raise DataError(
            f"{path}: pressures must increase strictly; data row {bad[0] + 2} "
            f"({psi[bad[0] + 1]:g} psi) follows {psi[bad[0]]:g} psi"
        )
    if psi[0] != 0:
        raise DataError(f"{path}: the first pressure must be 0 psi (k0), got {psi[0]:g} psi")


def load_k_vs_p(path: Path) -> Measured:
    """One ``k_vs_P_*.txt`` file: pressures must start at 0 and increase strictly."""
    table = read_table(path, 5)
    psi = table[:, 0]
    _check_pressures(path, psi)
    if np.any(table[:, 3] <= 0):
        raise DataError(f"{path}: stiffness k must be > 0 N/mm")
    return Measured(Path(path), psi_to_kpa(psi), table[:, 3], table[:, 4])


def load_measured(path: Path) -> Measured:
    """A measured k(p) curve: one of the authors' ``k_vs_P_*.txt`` files, or a CSV with a
    header (``inflatables analyze``'s summary.csv): ``pressure_kPa`` (or
    ``pressure_psi``), ``k_N_per_mm`` and optionally ``k_std_N_per_mm``."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: file not found")
    try:
        first = path.read_text().lstrip().splitlines()[0] if path.stat().st_size else ""
    except UnicodeDecodeError:
        raise DataError(f"{path}: not a text file") from None
    if "k_N_per_mm" not in first:
        return load_k_vs_p(path)
    import csv

    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise DataError(f"{path}: no data rows")
    names = set(rows[0])
    unit = "kPa" if "pressure_kPa" in names else "psi" if "pressure_psi" in names else None
    if unit is None:
        raise DataError(f"{path}: needs a pressure_kPa or pressure_psi column")
    try:
        p = np.array([float(r[f"pressure_{unit}"]) for r in rows])
        k = np.array([float(r["k_N_per_mm"]) for r in rows])
        std = np.array([float(r.get("k_std_N_per_mm") or 0.0) for r in rows])
    except (TypeError, ValueError):
        raise DataError(f"{path}: non-numeric pressure, k or k_std value") from None
    psi = p if unit == "psi" else p / psi_to_kpa(1.0)
    _check_pressures(path, np.round(psi, 12))
    if np.any(~(k > 0)):
        raise DataError(f"{path}: stiffness k must be > 0 N/mm")
    return Measured(path, psi_to_kpa(psi) if unit == "psi" else p, k, np.nan_to_num(std))


def load_type_i(root: Path) -> dict[float, Measured]:
    """The four type I curves keyed by r/t, from the data repository at ``root``."""
    folder = Path(root) / TYPE_I_FOLDER
    if not folder.is_dir():
        raise DataError(f"{folder}: not found (expected the authors' data repository at {root})")
    return {
        rt: load_k_vs_p(folder / f"k_vs_P_cylinder_fillet_{mm}mm.txt")
        for rt, mm in TYPE_I_FILLETS.items()
    }


@dataclass(frozen=True)
class LabelKey:
    """One type II particle of the authors' label key (ratios to the wall thickness t)."""

    label: str
    r_over_t: float
    Ra_over_t: float  # noqa: N815 - the paper's symbol
    R_over_t: float  # noqa: N815
    h_over_t: float
    comment: str = ""


@dataclass(frozen=True, eq=False)
class MeasuredTypeII:
    """One type II particle's mean curves (pressures in kPa; ratios to p = 0)."""

    source: Path
    pressure_kpa: np.ndarray
    radius_ratio: np.ndarray
    radius_ratio_err: np.ndarray
    k_over_k0: np.ndarray
    k_over_k0_err: np.ndarray


def load_label_key(path: Path) -> dict[str, LabelKey]:
    """``particle_label-key.txt``: label, r/t, Ra/t, R/t, H/t per line, ``#`` comments."""
    out = {}
    for number, fields, comment in _rows(path):
        if len(fields) < 5:
            raise DataError(f"{path}, line {number}: expected 5 columns, found {len(fields)}")
        label = fields[0]
        try:
            values = [float(v) for v in fields[1:5]]
        except ValueError:
            raise DataError(
                f"{path}, line {number}: non-numeric ratio in {' '.join(fields)!r}"
            ) from None
        if not all(np.isfinite(values)) or min(values) < 0:
            raise DataError(f"{path}, line {number}: ratios must be finite and >= 0")
        if label in out:
            raise DataError(f"{path}, line {number}: label {label!r} appears twice")
        out[label] = LabelKey(label, values[0], values[1], values[2], values[3], comment)
    if not out:
        raise DataError(f"{path}: no data rows")
    return out


def load_type_ii_curve(path: Path) -> MeasuredTypeII:
    """One ``mean_<L>.txt``: pressure (psi), R/R0, error, k/k0, error."""
    table = read_table(path, 5)
    _check_pressures(path, table[:, 0])
    return MeasuredTypeII(Path(path), psi_to_kpa(table[:, 0]), *table[:, 1:5].T)


def load_type_ii(root: Path) -> tuple[dict[str, LabelKey], dict[str, MeasuredTypeII]]:
    """The label key and every ``mean_<L>.txt`` of the data repository at ``root``."""
    folder = Path(root) / TYPE_II_FOLDER
    if not folder.is_dir():
        raise DataError(f"{folder}: not found (expected the authors' data repository at {root})")
    key = load_label_key(folder / "particle_label-key.txt")
    curves = {}
    for path in sorted(folder.glob("mean_*.txt")):
        label = path.stem.removeprefix("mean_")
        if label not in key:
            raise DataError(
                f"{path}: label {label!r} is not in {folder / 'particle_label-key.txt'}"
            )
        curves[label] = load_type_ii_curve(path)
    return key, curves


def agreement(pressure_kpa, k, measured: Measured) -> dict[str, float]:
    """RMS of k/k0 differences and RMS relative error of k over the measured pressures.

    The model curve (``pressure_kpa`` increasing from 0, ``k`` in N/mm) must span the
    measured pressures; it is interpolated linearly in p between the pressures it was run at.
    """
    p, k = np.asarray(pressure_kpa, dtype=float), np.asarray(k, dtype=float)
    if p[0] != 0 or p[-1] < measured.pressure_kpa[-1] * (1 - 1e-9):
        raise ValueError(
            f"the model curve spans {p[0]:g}..{p[-1]:g} kPa; the measurements need "
            f"0..{measured.pressure_kpa[-1]:.4g} kPa"
        )
    model = np.interp(measured.pressure_kpa, p, k)
    ratio = model / k[0]
    return {
        "rms_k_over_k0": float(np.sqrt(np.mean((ratio - measured.k_over_k0) ** 2))),
        "rms_rel_k": float(np.sqrt(np.mean(((model - measured.k) / measured.k) ** 2))),
        "k0_ratio": float(k[0] / measured.k0),
    }
