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
three constant within a file); malformed files raise :class:`~inflatables.measured.authors.
DataError` naming the file and line.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..units import psi_to_kpa
from .authors import DataError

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


def _hinge(d: np.ndarray, f: np.ndarray, window: float) -> tuple[float, float, float]:
    """Best hinge fit of the whole record: (d_c, the fitted rise from d_c to the end of the
    record in N, the RMS residual in N)."""
    best, best_c, rise = np.inf, float(d[0]), 0.0
    for c in d:
        if np.count_nonzero((d > c) & (d <= c + window + 1e-12)) < MIN_POINTS:
            break
        hinge = np.maximum(d - c, 0.0)
        a = np.c_[hinge, hinge**2, np.ones_like(hinge)]
        coef, *_ = np.linalg.lstsq(a, f, rcond=None)
        r = f - a @ coef
        msr = float(r @ r) / len(r)
        if msr < best:
            s = float(d[-1] - c)
            best, best_c, rise = msr, float(c), float(coef[0] * s + coef[1] * s * s)
    return best_c, rise, float(np.sqrt(best)) if np.isfinite(best) else 0.0


def contact_point(d: np.ndarray, f: np.ndarray, window: float = 2.0) -> float:
    """Displacement (mm) where the force starts to rise (hinge fit, see module doc).

    Each candidate d_c (a sample with at least ``MIN_POINTS`` samples in the ``window`` mm
    after it) is scored by the hinge model fitted to the *whole* record, so that a
    candidate whose window holds only the flat lead-in cannot win by fitting nothing. If
    the curve has no flat part (the test started in contact) this is its first point.
    """
    return _hinge(np.asarray(d, dtype=float), np.asarray(f, dtype=float), window)[0]


#: The force must rise by this many times its noise over the fit window to count as contact.
CONTACT_SIGNAL = 10.0


def fit_test(
    d: np.ndarray, f: np.ndarray, window: float = 2.0, detect_contact: bool = True
) -> tuple[float, float, float, int, float]:
    """(contact d_c, k, intercept, points, RMS residual) of one test; d in mm, f in N.

    Raises ValueError when the record cannot give k: fewer than ``window`` mm of it follow
    the contact (a shorter window would bias k on a convex curve: choose it explicitly),
    too few points, or no contact (the force does not rise above its noise).
    """
    d, f = np.asarray(d, dtype=float), np.asarray(f, dtype=float)
    if not (window > 0):
        raise ValueError(f"window = {window!r} mm: must be > 0 mm")
    if detect_contact:
        c, rise, noise = _hinge(d, f, window)
        if not rise > CONTACT_SIGNAL * noise:
            raise ValueError(
                f"no contact: the force does not rise above its noise (the best fit rises by "
                f"{rise:.3g} N, the noise is {noise:.2g} N rms); the plate does not seem to "
                "load the sample"
            )
    else:
        c = 0.0
    spacing = float(np.median(np.diff(d))) if len(d) > 1 else 0.0
    follows = float(d[-1] - c)
    if follows < window - spacing:
        raise ValueError(
            f"only {follows:.3g} mm of the record follow the contact at {c:.3g} mm, less than "
            f"the {window:g} mm fit window: give a smaller --window (or a longer test)"
        )
    use = (d >= c - 1e-12) & (d <= c + window + 1e-12)
    if np.count_nonzero(use) < MIN_POINTS:
        raise ValueError(
            f"the fit window {c:.3g}..{c + window:.3g} mm holds {np.count_nonzero(use)} "
            f"points; at least {MIN_POINTS} are needed"
        )
    k, b, msr = _line(d[use] - c, f[use])
    noise = float(np.sqrt(msr))
    if not (k > 0 and k * window > CONTACT_SIGNAL * noise):
        raise ValueError(
            f"no contact: past {c:.3g} mm the force rises by {k * window:.3g} N over the "
            f"{window:g} mm window, not more than {CONTACT_SIGNAL:g} times its noise "
            f"({noise:.2g} N rms); the plate does not seem to load the sample"
        )
    return c, k, b, int(np.count_nonzero(use)), noise


def read_test_csv(path: Path) -> dict:
    """One test's columns and metadata from a CSV file (see the module doc)."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: file not found")
    try:
        return _read_test_csv(path)
    except UnicodeDecodeError:
        raise DataError(f"{path}: not a text (CSV) file") from None
    except csv.Error as exc:
        raise DataError(f"{path}: not a CSV file ({exc})") from None


def _read_test_csv(path: Path) -> dict:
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
                other = float(row["pressure_psi"]) if len(units) == 2 else None
            except (TypeError, ValueError):
                raise DataError(f"{path}, line {line}: non-numeric value in {row}") from None
            if other is not None and not np.isclose(float(psi_to_kpa(other)), p, rtol=1e-3,
                                                    atol=1e-3):  # fmt: skip
                raise DataError(
                    f"{path}, line {line}: pressure_kPa = {p:g} and pressure_psi = {other:g} "
                    f"({float(psi_to_kpa(other)):.4g} kPa) disagree; keep one pressure column"
                )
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
