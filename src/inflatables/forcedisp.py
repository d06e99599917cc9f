"""Stiffness from measured force-displacement curves, as the paper's experiments do it.

A test is one compression of one sample at one pressure: displacement (mm) and force (N)
as the plate advances, usually starting before contact. :func:`contact_point` finds where
the force starts to rise by fitting the hinge F = b + k s + c s^2, s = max(d - d_c, 0)
(flat before contact, a parabola after, since contact curves stiffen) over the first
``window`` mm past each candidate d_c, and keeping the d_c with the smallest mean squared
residual. :func:`fit_test` then fits k (N/mm) by
least squares with a free intercept over the points with d_c <= d <= d_c + window
(default 2 mm: the paper's "slope up to 2 mm"). :func:`summarise` gives the mean and the
standard deviation (ddof = 1) over samples x repeats at each pressure.

:func:`read_test_csv` reads a CSV per test with the columns ``displacement_mm``,
``force_N``, ``pressure_kPa`` or ``pressure_psi``, ``sample`` and ``repeat`` (the last
three constant within a file); malformed files raise :class:`~inflatables.experiments.
DataError` naming the file and line.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .experiments import DataError
from .units import psi_to_kpa

#: Fewest points a fit window must hold.
MIN_POINTS = 5


@dataclass(frozen=True)
class TestFit:
    """One test's result (N, mm, kPa)."""

    source: str
    pressure_kpa: float
    sample: str
    repeat: str
    contact_mm: float
    stiffness: float
    intercept: float
    points: int
    residual: float  # RMS residual of the linear fit (N)


def _line(d: np.ndarray, f: np.ndarray) -> tuple[float, float, float]:
    """Least-squares slope, intercept and mean squared residual of f against d."""
    a = np.c_[d, np.ones_like(d)]
    coef, *_ = np.linalg.lstsq(a, f, rcond=None)
    r = f - a @ coef
    return float(coef[0]), float(coef[1]), float(r @ r / len(f))


def contact_point(d: np.ndarray, f: np.ndarray, window: float = 2.0) -> float:
    """Displacement (mm) where the force starts to rise (hinge fit, see module doc).

    If the curve has no flat part (the test started in contact) this is its first point.
    """
    best, best_c = np.inf, float(d[0])
    for c in d:
        use = d <= c + window
        if np.count_nonzero(d[use] > c) < MIN_POINTS:
            break
        hinge = np.maximum(d[use] - c, 0.0)
        a = np.c_[hinge, hinge**2, np.ones_like(hinge)]
        coef, *_ = np.linalg.lstsq(a, f[use], rcond=None)
        r = f[use] - a @ coef
        msr = float(r @ r) / len(r)
        if msr < best:
            best, best_c = msr, float(c)
    return best_c


def fit_test(
    d: np.ndarray, f: np.ndarray, window: float = 2.0, detect_contact: bool = True
) -> tuple[float, float, float, int, float]:
    """(contact d_c, k, intercept, points, RMS residual) of one test; d in mm, f in N."""
    d, f = np.asarray(d, dtype=float), np.asarray(f, dtype=float)
    if not (window > 0):
        raise ValueError(f"window = {window!r} mm: must be > 0 mm")
    c = contact_point(d, f, window) if detect_contact else 0.0
    use = (d >= c - 1e-12) & (d <= c + window + 1e-12)
    if np.count_nonzero(use) < MIN_POINTS:
        raise ValueError(
            f"the fit window {c:.3g}..{c + window:.3g} mm holds {np.count_nonzero(use)} "
            f"points; at least {MIN_POINTS} are needed"
        )
    k, b, msr = _line(d[use] - c, f[use])
    return c, k, b, int(np.count_nonzero(use)), float(np.sqrt(msr))


def read_test_csv(path: Path) -> dict:
    """One test's columns and metadata from a CSV file (see the module doc)."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: file not found")
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        columns = reader.fieldnames or []
        units = [c for c in ("pressure_kPa", "pressure_psi") if c in columns]
        missing = [
            c for c in ("displacement_mm", "force_N", "sample", "repeat") if c not in columns
        ]
        if not units:
            missing.append("pressure_kPa or pressure_psi")
        if missing:
            raise DataError(f"{path}, line 1: missing column(s) {', '.join(missing)}")
        d, f, meta = [], [], None
        for row in reader:
            line = reader.line_num
            try:
                d.append(float(row["displacement_mm"]))
                f.append(float(row["force_N"]))
                p = float(row[units[0]])
            except (TypeError, ValueError):
                raise DataError(f"{path}, line {line}: non-numeric value in {row}") from None
            if not (np.isfinite(d[-1]) and np.isfinite(f[-1]) and np.isfinite(p) and p >= 0):
                raise DataError(f"{path}, line {line}: values must be finite, pressure >= 0")
            this = (p, row["sample"], row["repeat"])
            if meta is None:
                meta = this
            elif this != meta:
                raise DataError(
                    f"{path}, line {line}: pressure, sample and repeat must be constant in a "
                    f"test file (got {this} after {meta})"
                )
    if meta is None:
        raise DataError(f"{path}: no data rows")
    displacement = np.array(d)
    if np.any(np.diff(displacement) <= 0):
        line = int(np.flatnonzero(np.diff(displacement) <= 0)[0]) + 3
        raise DataError(f"{path}, line {line}: displacement must increase strictly")
    pressure = meta[0] if units[0] == "pressure_kPa" else float(psi_to_kpa(meta[0]))
    return {"d": displacement, "f": np.array(f), "pressure_kpa": pressure, "sample": meta[1],
            "repeat": meta[2]}  # fmt: skip


def analyse_files(paths, window: float = 2.0, detect_contact: bool = True) -> list[TestFit]:
    """Fit every test file; a file whose fit fails raises an error naming it."""
    fits = []
    for path in paths:
        test = read_test_csv(path)
        try:
            c, k, b, n, res = fit_test(test["d"], test["f"], window, detect_contact)
        except ValueError as exc:
            raise DataError(f"{path}: {exc}") from None
        fits.append(TestFit(str(path), test["pressure_kpa"], test["sample"], test["repeat"],
                            c, k, b, n, res))  # fmt: skip
    seen: dict[tuple, str] = {}
    for fit in fits:
        key = (round(fit.pressure_kpa, 9), fit.sample, fit.repeat)
        if key in seen:
            raise DataError(
                f"{fit.source}: duplicate test (pressure {fit.pressure_kpa:g} kPa, sample "
                f"{fit.sample}, repeat {fit.repeat}) already in {seen[key]}"
            )
        seen[key] = fit.source
    return fits


def summarise(fits: list[TestFit]) -> dict[str, np.ndarray]:
    """Per pressure (kPa, increasing): mean k, its standard deviation (ddof = 1), k/k0 and
    the number of tests (samples x repeats)."""
    pressures = np.unique([round(fit.pressure_kpa, 9) for fit in fits])
    means, stds, count = [], [], []
    for p in pressures:
        k = np.array([fit.stiffness for fit in fits if round(fit.pressure_kpa, 9) == p])
        means.append(k.mean())
        stds.append(k.std(ddof=1) if len(k) > 1 else 0.0)
        count.append(len(k))
    mean, std = np.array(means), np.array(stds)
    out = {"pressure_kPa": pressures, "k_N_per_mm": mean, "k_std_N_per_mm": std,
           "tests": np.array(count)}  # fmt: skip
    if pressures[0] == 0:
        out["k_over_k0"] = mean / mean[0]
        out["k_over_k0_std"] = std / mean[0]
    return out
