"""Fit a hyperelastic law to homogeneous test data (uniaxial, planar, equibiaxial).

**Data** (:func:`read_test_data`): CSV files, one row per point, with

- a stretch column: ``stretch`` (-), or ``strain`` / ``engineering_strain`` (-, stretch =
  1 + strain), or ``strain_percent``;
- a nominal (engineering) stress column whose header carries its unit:
  ``nominal_stress_kPa`` (or ``_Pa``, ``_MPa``, ``_psi``; ``stress (kPa)`` also reads);
- the load case: a ``mode`` column (``uniaxial``, ``planar``, ``equibiaxial``), or the
  mode given with the file (``uniaxial=FILE`` on the command line).

Lines starting with ``#`` are comments. A point at stretch 1 is kept (its stress is a
measured offset).

**Fit** (:func:`fit_material`): least squares of the nominal stress over every point of
every load case (``weighting="absolute"``, residuals in MPa; or ``"relative"``, each
residual divided by the measured stress, as ABAQUS' default), on the constants named in
``fit`` (the others held at ``fixed``, default 0). The invariant laws are linear in their
constants, so the optimum is unique; Ogden's exponents make it nonlinear, so it starts
from several exponent sets (Ogden's own 1972 set 1.3, 5, -2 and simpler ones) and keeps
the best. The standard errors are the usual ones of nonlinear least squares:
cov = s^2 (J^T J)^-1 with s^2 = sum r^2 / (n - p) and J the residuals' Jacobian at the
optimum. The fitted law is checked for Drucker stability
(:func:`~inflatables.materials.homogeneous.stability`) up to ``max_stretch``.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from ..units import to_mpa
from .files import MaterialFile, Uncertainty, read_text
from .homogeneous import MODES, Stability, nominal_stress, stability
from .laws import get_law
from .material import Material


class TestDataError(ValueError):
    """Test data that cannot be read (missing file, malformed column, unknown unit)."""

    __test__ = False  # not a pytest class


@dataclass(frozen=True, eq=False)
class TestData:
    """One load case's points: stretches (-) and nominal stresses (MPa)."""

    __test__ = False  # not a pytest class

    mode: str
    stretch: np.ndarray
    stress: np.ndarray
    source: str = ""


_STRESS = re.compile(
    r"^(?:nominal[ _]?|engineering[ _]?)?stress[ _]*[\[(]?\s*(pa|kpa|mpa|psi)\s*[\])]?$"
)


def _stretch_column(header: list[str]) -> tuple[int, str]:
    for i, name in enumerate(header):
        key = name.strip().lower()
        if key in ("stretch", "lambda"):
            return i, "stretch"
        if key in ("strain", "engineering_strain", "nominal_strain"):
            return i, "strain"
        if key in ("strain_percent", "strain_%", "strain (%)", "strain [%]"):
            return i, "percent"
    raise TestDataError(
        "no stretch column: name one 'stretch' (-), 'strain' (-) or 'strain_percent'"
    )


def _stress_column(header: list[str]) -> tuple[int, str]:
    for i, name in enumerate(header):
        m = _STRESS.match(name.strip().lower())
        if m:
            return i, m.group(1)
    raise TestDataError(
        "no stress column with a unit: name it e.g. 'nominal_stress_kPa' (units Pa, kPa, MPa, psi)"
    )


def read_test_data(path: str | Path, mode: str | None = None) -> list[TestData]:
    """The load cases in one CSV file (see the module docstring); ``mode`` for a file
    without a ``mode`` column. TestDataError naming the file and line otherwise."""
    p = Path(path)
    text = read_text(p, "test data", TestDataError)
    rows = [r for r in csv.reader(line for line in text.splitlines() if not line.startswith("#"))]
    rows = [r for r in rows if any(c.strip() for c in r)]
    if len(rows) < 2:
        raise TestDataError(f"test data {p}: needs a header and at least one row")
    header = rows[0]
    try:
        i_stretch, kind = _stretch_column(header)
        i_stress, unit = _stress_column(header)
    except TestDataError as exc:
        raise TestDataError(f"test data {p}: {exc} (header: {', '.join(header)})") from None
    lower = [h.strip().lower() for h in header]
    i_mode = lower.index("mode") if "mode" in lower else None
    if mode is not None and mode not in MODES:
        raise TestDataError(
            f"test data {p}: mode = {mode!r}: allowed values are {', '.join(MODES)}"
        )
    if i_mode is None and mode is None:
        raise TestDataError(
            f"test data {p}: no 'mode' column; give the load case with the file "
            f"({'|'.join(MODES)}=FILE)"
        )
    cases: dict[str, tuple[list[float], list[float]]] = {}
    for line, row in enumerate(rows[1:], start=2):
        try:
            raw_stretch, raw_stress = float(row[i_stretch]), float(row[i_stress])
        except (IndexError, ValueError):
            raise TestDataError(f"test data {p}, row {line}: expected numbers, got {row}") from None
        case = mode if i_mode is None else row[i_mode].strip().lower()
        if case not in MODES:
            raise TestDataError(
                f"test data {p}, row {line}: mode = {case!r}: allowed values are {', '.join(MODES)}"
            )
        lam = {"stretch": raw_stretch, "strain": 1 + raw_stretch,
               "percent": 1 + raw_stretch / 100}[kind]  # fmt: skip
        if not (math.isfinite(lam) and lam > 0) or not math.isfinite(raw_stress):
            raise TestDataError(
                f"test data {p}, row {line}: stretch {lam!r} must be > 0 and the stress finite"
            )
        cases.setdefault(case, ([], []))
        cases[case][0].append(lam)
        cases[case][1].append(to_mpa(raw_stress, unit))
    return [TestData(m, np.array(s), np.array(f), str(p)) for m, (s, f) in cases.items()]


@dataclass(frozen=True, eq=False)
class CaseFit:
    """How the fitted law meets one load case (stresses in MPa)."""

    mode: str
    points: int
    stretch_range: tuple[float, float]
    rms_error: float  # MPa
    relative_rms_error: float  # RMS of (model - data) / max |data|
    r_squared: float


@dataclass(frozen=True, eq=False)
class MaterialFit:
    """A fitted law: constants (MPa / -), their standard errors and correlations, the fit
    per load case and the stability check."""

    law: str
    names: tuple[str, ...]
    units: tuple[str, ...]
    constants: tuple[float, ...]
    fitted: tuple[bool, ...]
    standard_errors: tuple[float, ...]  # 0 for a held constant; inf if not identifiable
    correlation: np.ndarray
    cases: tuple[CaseFit, ...]
    residual_std: float  # s, in MPa (absolute) or relative units
    weighting: str
    stability: Stability
    evaluations: int

    def material(self, kappa_ratio: float = 1000.0, source: str = "") -> Material:
        return Material(self.law, self.constants, kappa_ratio=kappa_ratio, source=source)

    def uncertainty(self) -> Uncertainty:
        return Uncertainty(
            standard_errors=tuple(0.0 if not math.isfinite(s) else s for s in self.standard_errors),
            correlation=tuple(tuple(map(float, r)) for r in np.nan_to_num(self.correlation)),
            note=(
                "standard errors and correlations of the least-squares fit (cov = s^2 "
                f"(J^T J)^-1, {self.weighting} stress residuals); held constants have 0"
            ),
        )

    def report(self) -> dict:
        """What the fit reports, as plain data (stresses in kPa)."""
        return {
            "weighting": self.weighting,
            "fitted": [n for n, f in zip(self.names, self.fitted, strict=True) if f],
            "residual_std": self.residual_std * (1e3 if self.weighting == "absolute" else 1),
            "residual_std_unit": "kPa" if self.weighting == "absolute" else "-",
            "cases": [
                {"mode": c.mode, "points": c.points, "stretch_min": c.stretch_range[0],
                 "stretch_max": c.stretch_range[1], "rms_error_kPa": c.rms_error * 1e3,
                 "relative_rms_error": c.relative_rms_error, "r_squared": c.r_squared}
                for c in self.cases
            ],  # fmt: skip
            "stability": {"max_stretch": self.stability.max_stretch,
                          "stable": self.stability.stable, "text": self.stability.text()},
            "evaluations": self.evaluations,
        }  # fmt: skip

    def as_file(self, name: str, source: str, kappa_ratio: float = 1000.0) -> MaterialFile:
        return MaterialFile(name, self.material(kappa_ratio, source), self.uncertainty(),
                            fit=self.report())  # fmt: skip


#: Ogden starting exponents per number of terms (the first: Ogden's 1972 Treloar set).
_OGDEN_STARTS: dict[int, list[tuple[float, ...]]] = {
    1: [(2.0,), (4.0,), (1.3,)],
    2: [(1.3, 5.0), (2.0, -2.0), (4.0, -2.0)],
    3: [(1.3, 5.0, -2.0), (2.0, 4.0, -2.0)],
}


def fit_material(
    law: str,
    data: list[TestData],
    fit: tuple[str, ...] | None = None,
    fixed: dict[str, float] | None = None,
    terms: int = 1,
    weighting: str = "absolute",
    max_stretch: float = 3.0,
) -> MaterialFit:
    """Least-squares fit of ``law`` to ``data`` (see the module docstring).

    fit : names of the constants to fit (None: all of them).
    fixed : values (MPa / -) of the constants not fitted (default 0).
    terms : number of Ogden terms (mu_i, alpha_i); ignored for the other laws.
    weighting : ``"absolute"`` (MPa residuals) or ``"relative"`` (to the measured stress).
    max_stretch : the stability check's range [1/max_stretch, max_stretch].
    """
    definition = get_law(law)
    if weighting not in ("absolute", "relative"):
        raise ValueError(f"weighting = {weighting!r}: allowed values are absolute, relative")
    if not data:
        raise ValueError("data: no test data given")
    if definition.repeat:
        if not (isinstance(terms, int) and 1 <= terms <= 3):
            raise ValueError(f"terms = {terms!r}: allowed range 1 to 3 Ogden terms")
        count = terms * len(definition.parameters)
    else:
        count = len(definition.parameters)
    names = definition.constant_names(count)
    units = definition.constant_units(count)
    chosen = tuple(names) if fit is None else tuple(fit)
    unknown = [n for n in chosen if n not in names]
    if unknown or not chosen:
        raise ValueError(
            f"fit = {','.join(chosen)!r}: the {law} law's constants are {', '.join(names)}"
        )
    held = dict(fixed or {})
    for n in held:
        if n not in names or n in chosen:
            raise ValueError(f"fixed: {n!r} is not a held constant of the {law} law")
    mask = tuple(n in chosen for n in names)
    stretch = np.concatenate([d.stretch for d in data])
    measured = np.concatenate([d.stress for d in data])
    n_points = stretch.size
    if n_points <= len(chosen):
        raise ValueError(
            f"data: {n_points} point(s) for {len(chosen)} constant(s); need more points than "
            "constants"
        )
    scale = np.ones(n_points)
    if weighting == "relative":
        floor = 1e-3 * float(np.max(np.abs(measured)))
        scale = np.maximum(np.abs(measured), floor)

    def full(p: np.ndarray) -> tuple[float, ...]:
        values, it = [], iter(p)
        for n, free in zip(names, mask, strict=True):
            values.append(float(next(it)) if free else float(held.get(n, 0.0)))
        return tuple(values)

    def model(p: np.ndarray) -> np.ndarray:
        c = full(p)
        return np.concatenate([nominal_stress(definition, c, d.mode, d.stretch) for d in data])

    def residuals(p: np.ndarray) -> np.ndarray:
        try:
            out = (model(p) - measured) / scale
        except (ValueError, FloatingPointError, ZeroDivisionError):
            return np.full(n_points, 1e10)
        return np.where(np.isfinite(out), out, 1e10)

    mu0 = _small_strain_guess(data)
    starts = []
    if definition.repeat:
        for alphas in _OGDEN_STARTS[terms]:
            guess = {}
            for i, a in enumerate(alphas, start=1):
                guess[f"mu_{i}"] = mu0 / terms * np.sign(a)
                guess[f"alpha_{i}"] = a
            starts.append(np.array([guess[n] for n in chosen]))
    else:
        guess = {n: 0.0 for n in names}
        first = names[0]
        guess[first] = mu0 / 2.0  # C10 = mu / 2 for every invariant law here
        starts.append(np.array([guess[n] for n in chosen]))
    best, evaluations = None, 0
    with np.errstate(all="ignore"):
        for x0 in starts:
            res = least_squares(residuals, x0, method="lm", x_scale="jac", xtol=1e-14,
                                ftol=1e-14, gtol=1e-14, max_nfev=20000)  # fmt: skip
            evaluations += int(res.nfev)
            if best is None or res.cost < best.cost:
                best = res
    assert best is not None
    p = best.x
    constants = full(p)
    try:
        definition.check(constants)
    except ValueError as exc:
        raise ValueError(f"the fitted constants are not a valid {law} law: {exc}") from None
    r = residuals(p)
    dof = n_points - len(chosen)
    s2 = float(r @ r) / dof
    jac = np.asarray(best.jac)
    try:
        cov_free = s2 * np.linalg.inv(jac.T @ jac)
        if not np.all(np.isfinite(cov_free)):
            raise np.linalg.LinAlgError
    except np.linalg.LinAlgError:
        cov_free = np.full((len(chosen), len(chosen)), np.inf)
    se_free = np.sqrt(np.abs(np.diag(cov_free)))
    with np.errstate(all="ignore"):
        corr_free = cov_free / np.outer(se_free, se_free)
    se, corr = np.zeros(count), np.eye(count)
    index = [i for i, f in enumerate(mask) if f]
    se[index] = se_free
    corr[np.ix_(index, index)] = corr_free
    fitted_stress = model(p)
    cases = []
    offset = 0
    for d in data:
        size = d.stretch.size
        f, m = fitted_stress[offset : offset + size], d.stress
        offset += size
        err = f - m
        ss = float(np.sum((m - m.mean()) ** 2))
        cases.append(CaseFit(
            d.mode, size, (float(d.stretch.min()), float(d.stretch.max())),
            float(np.sqrt(np.mean(err**2))),
            float(np.sqrt(np.mean(err**2)) / max(float(np.max(np.abs(m))), 1e-300)),
            float(1 - np.sum(err**2) / ss) if ss > 0 else float("nan"),
        ))  # fmt: skip
    return MaterialFit(
        law=law, names=tuple(names), units=tuple(units), constants=constants, fitted=mask,
        standard_errors=tuple(map(float, se)), correlation=corr, cases=tuple(cases),
        residual_std=math.sqrt(s2), weighting=weighting,
        stability=stability(definition, constants, max_stretch), evaluations=evaluations,
    )  # fmt: skip


#: R^2 of a load case below which the fit is worth a warning; below 0 the law is worse
#: than a constant stress and the fit is not a result (:func:`fit_problems`).
POOR_R_SQUARED = 0.9
#: |stress| at stretch 1 above this fraction of the largest |stress| is flagged.
OFFSET_FRACTION = 0.05


def data_warnings(data: list[TestData]) -> list[str]:
    """What looks wrong in test data before any fit: a stress at stretch 1 (an unloaded
    specimen carries none) above :data:`OFFSET_FRACTION` of the largest stress."""
    out = []
    for d in data:
        at_rest = np.abs(d.stretch - 1.0) < 1e-9
        peak = float(np.max(np.abs(d.stress)))
        if at_rest.any() and peak > 0:
            offset = float(np.max(np.abs(d.stress[at_rest])))
            if offset > OFFSET_FRACTION * peak:
                out.append(
                    f"{d.source or 'test data'} ({d.mode}): the stress at stretch 1 is "
                    f"{offset * 1e3:.4g} kPa, {offset / peak:.0%} of the largest; an unloaded "
                    "specimen carries none (an offset, a preload, or stretch and stress "
                    "columns in other units than their headers say?)"
                )
    return out


def fit_problems(result: MaterialFit) -> tuple[list[str], list[str]]:
    """(errors, warnings) about a fit's quality: a load case with R^2 < 0 (the law is
    worse than a constant stress there: not a result), or below :data:`POOR_R_SQUARED`."""
    errors, warnings = [], []
    for c in result.cases:
        text = (f"the {result.law} fit to the {c.mode} data has R^2 = {c.r_squared:.3g} "
                f"(RMS error {c.rms_error * 1e3:.4g} kPa)")  # fmt: skip
        if c.r_squared < 0:
            errors.append(text + ": worse than a constant stress; the law cannot follow "
                          "these data (do they rise with stretch, in the unit the header "
                          "says?)")  # fmt: skip
        elif c.r_squared < POOR_R_SQUARED:
            warnings.append(text + f", below {POOR_R_SQUARED:g}: a poor fit")
    return errors, warnings


def _small_strain_guess(data: list[TestData]) -> float:
    """A shear modulus (MPa) to start from: the neo-Hookean one fitted to all points."""
    g = np.concatenate([nominal_stress("neo-hookean", (0.5,), d.mode, d.stretch) for d in data])
    f = np.concatenate([d.stress for d in data])
    mu = float(g @ f / max(float(g @ g), 1e-300))
    return mu if mu > 0 else 0.1
