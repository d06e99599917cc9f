"""Material files: a law, its constants with their units, where they come from and how
uncertain they are, as JSON a user can read, edit and cite.

The presets (:data:`PRESETS`) are such files (``presets/*.json`` in the
package); ``inflatables material fit`` writes one; ``inflatables simulate --material``
takes a preset name or a path to one. The format (``"format": "inflatables-material/1"``)::

    {
      "format": "inflatables-material/1",
      "name": "ecoflex-0050-yeoh",
      "law": "yeoh",
      "constants": {"C10": {"value": 14.5, "unit": "kPa"}, ...},
      "kappa_ratio": 1000,
      "source": "where the constants come from (cite what was read)",
      "uncertainty": {
        "standard_errors": {"C10": {"value": 0.3, "unit": "kPa"}, ...},   # and/or
        "correlation": [[1.0, -0.9, ...], ...],                           # a fit's
        "band": {"C10": {"low": 14.5, "high": 30.0, "unit": "kPa"}},      # a range
        "note": "what the numbers mean"
      },
      "fit": {...}   # optional: what a fit reports (data, RMS per load case, stability)
    }

Moduli may be given in Pa, kPa, MPa or psi (stored internally in MPa), exponents with unit
``"-"``. A constant the law does not take, a missing one, a unit that does not fit the
parameter, or a band that does not contain the value is refused with a message naming
the file and the entry.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..units import to_mpa
from .laws import get_law
from .material import Material

FORMAT = "inflatables-material/1"


def read_text(path: Path, what: str, error: type[ValueError]) -> str:
    """The text of ``path``; ``error`` naming ``what`` and the file if it is missing or
    unreadable."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise error(f"{what} {path}: not found") from None
    except OSError as exc:
        raise error(f"{what} {path}: cannot be read ({exc.strerror})") from None


class MaterialFileError(ValueError):
    """A material file that cannot be read (missing, malformed, inconsistent)."""


@dataclass(frozen=True)
class Uncertainty:
    """How uncertain a material's constants are (MPa for moduli, ``-`` for exponents).

    standard_errors : one per constant (None: not known).
    correlation : their correlation matrix (None: not known; independent if the
        standard errors are given alone).
    band : (low, high) per constant name, a range between published values.
    note : what they mean, in words.
    """

    standard_errors: tuple[float, ...] | None = None
    correlation: tuple[tuple[float, ...], ...] | None = None
    band: dict[str, tuple[float, float]] = field(default_factory=dict)
    note: str = ""

    def covariance(self) -> np.ndarray | None:
        """The covariance matrix of the constants (None if no standard errors)."""
        if self.standard_errors is None:
            return None
        se = np.asarray(self.standard_errors, dtype=float)
        corr = np.eye(se.size) if self.correlation is None else np.asarray(self.correlation)
        return corr * np.outer(se, se)


@dataclass(frozen=True)
class MaterialFile:
    """A material as a file holds it: the :class:`Material` and what comes with it."""

    name: str
    material: Material
    uncertainty: Uncertainty = field(default_factory=Uncertainty)
    fit: dict | None = None
    path: Path | None = None


def _display_unit(unit: str) -> str:
    return "kPa" if unit == "MPa" else unit


def _value(entry, unit: str, where: str) -> float:
    """A constant from ``{"value": v, "unit": u}`` (or a bare number in the law's unit)."""
    if isinstance(entry, int | float) and not isinstance(entry, bool):
        value, given = float(entry), unit
    elif isinstance(entry, dict) and "value" in entry:
        value, given = entry["value"], str(entry.get("unit", unit))
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise MaterialFileError(f"{where}: value {value!r} is not a number")
    else:
        raise MaterialFileError(f'{where}: expected {{"value": number, "unit": ...}}')
    if unit == "-":
        if given not in ("-", ""):
            raise MaterialFileError(f'{where}: unit {given!r}; this constant is plain ("-")')
        out = float(value)
    else:
        try:
            out = to_mpa(float(value), given)
        except ValueError as exc:
            raise MaterialFileError(f"{where}: {exc}") from None
    if not math.isfinite(out):
        raise MaterialFileError(f"{where}: {value!r} is not finite")
    return out


def parse_material(data: dict, where: str = "material file") -> MaterialFile:
    """A :class:`MaterialFile` from the file's JSON object (see the module docstring)."""
    if not isinstance(data, dict):
        raise MaterialFileError(f"{where}: expected a JSON object")
    if data.get("format") != FORMAT:
        raise MaterialFileError(f"{where}: format = {data.get('format')!r}; expected {FORMAT!r}")
    try:
        law = get_law(str(data.get("law")))
    except ValueError as exc:
        raise MaterialFileError(f"{where}: {exc}") from None
    constants = data.get("constants")
    if not isinstance(constants, dict) or not constants:
        raise MaterialFileError(f"{where}: 'constants' must be an object of name: value")
    names = law.constant_names(len(constants))
    units = law.constant_units(len(constants))
    if set(constants) != set(names):
        raise MaterialFileError(
            f"{where}: constants {', '.join(constants)}; the {law.name} law takes "
            f"{', '.join(names)}"
        )
    pairs = zip(names, units, strict=True)
    values = tuple(_value(constants[n], u, f"{where}: constants.{n}") for n, u in pairs)
    kappa = data.get("kappa_ratio", 1000.0)
    try:
        material = Material(law.name, values, kappa_ratio=float(kappa),
                            source=str(data.get("source", "")))  # fmt: skip
    except (TypeError, ValueError) as exc:
        raise MaterialFileError(f"{where}: {exc}") from None
    return MaterialFile(
        name=str(data.get("name", "")),
        material=material,
        uncertainty=_parse_uncertainty(data.get("uncertainty", {}), names, units, values, where),
        fit=data.get("fit"),
    )


def _parse_uncertainty(data, names, units, values, where: str) -> Uncertainty:
    if not isinstance(data, dict):
        raise MaterialFileError(f"{where}: 'uncertainty' must be an object")
    se = None
    if "standard_errors" in data:
        given = data["standard_errors"]
        if not isinstance(given, dict) or set(given) != set(names):
            raise MaterialFileError(
                f"{where}: uncertainty.standard_errors needs one entry per constant "
                f"({', '.join(names)})"
            )
        se = tuple(
            _value(given[n], u, f"{where}: uncertainty.standard_errors.{n}")
            for n, u in zip(names, units, strict=True)
        )
        if any(not (s >= 0) for s in se):
            raise MaterialFileError(f"{where}: uncertainty.standard_errors must be >= 0")
    corr = None
    if data.get("correlation") is not None:
        c = np.asarray(data["correlation"], dtype=float)
        if c.shape != (len(names), len(names)) or not np.allclose(c, c.T, atol=1e-9):
            raise MaterialFileError(
                f"{where}: uncertainty.correlation must be a symmetric {len(names)} x "
                f"{len(names)} matrix"
            )
        corr = tuple(tuple(map(float, row)) for row in c)
    band: dict[str, tuple[float, float]] = {}
    for n, entry in (data.get("band") or {}).items():
        if n not in names:
            raise MaterialFileError(f"{where}: uncertainty.band.{n}: not a constant of the law")
        if not isinstance(entry, dict) or not {"low", "high"} <= set(entry):
            raise MaterialFileError(f"{where}: uncertainty.band.{n}: needs low and high")
        unit = units[names.index(n)]
        lo = _value({"value": entry["low"], "unit": entry.get("unit", unit)}, unit,
                    f"{where}: uncertainty.band.{n}.low")  # fmt: skip
        hi = _value({"value": entry["high"], "unit": entry.get("unit", unit)}, unit,
                    f"{where}: uncertainty.band.{n}.high")  # fmt: skip
        value = values[names.index(n)]
        if not (lo <= value <= hi):
            raise MaterialFileError(
                f"{where}: uncertainty.band.{n}: [{entry['low']}, {entry['high']}] does not "
                "contain the constant's value"
            )
        band[n] = (lo, hi)
    return Uncertainty(se, corr, band, str(data.get("note", "")))


def read_material(path: str | os.PathLike) -> MaterialFile:
    """Read a material file; :class:`MaterialFileError` naming the file if it cannot."""
    p = Path(path)
    text = read_text(p, "material file", MaterialFileError)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MaterialFileError(
            f"material file {p}: not valid JSON (line {exc.lineno}: {exc.msg})"
        ) from None
    parsed = parse_material(data, f"material file {p}")
    return MaterialFile(parsed.name or p.stem, parsed.material, parsed.uncertainty, parsed.fit, p)


def material_data(entry: MaterialFile) -> dict:
    """The JSON object of a material file (moduli in kPa)."""
    m = entry.material
    law = m.definition
    names = law.constant_names(len(m.constants))
    units = law.constant_units(len(m.constants))

    def shown(value: float, unit: str) -> dict:
        return {"value": float(value) * (1e3 if unit == "MPa" else 1.0),
                "unit": _display_unit(unit)}  # fmt: skip

    data: dict = {
        "format": FORMAT,
        "name": entry.name,
        "law": m.law,
        "constants": {n: shown(v, u) for n, v, u in zip(names, m.constants, units, strict=True)},
        "kappa_ratio": m.kappa_ratio,
        "shear_modulus": shown(m.shear_modulus, "MPa"),
        "source": m.source,
    }
    u = entry.uncertainty
    unc: dict = {}
    if u.standard_errors is not None:
        unc["standard_errors"] = {
            n: shown(s, un) for n, s, un in zip(names, u.standard_errors, units, strict=True)
        }
    if u.correlation is not None:
        unc["correlation"] = [list(row) for row in u.correlation]
    if u.band:
        unc["band"] = {}
        for n, (lo, hi) in u.band.items():
            un = units[names.index(n)]
            f = 1e3 if un == "MPa" else 1.0
            unc["band"][n] = {"low": lo * f, "high": hi * f, "unit": _display_unit(un)}
    if u.note:
        unc["note"] = u.note
    data["uncertainty"] = unc
    if entry.fit is not None:
        data["fit"] = entry.fit
    return data


def write_material(path: str | os.PathLike, entry: MaterialFile) -> Path:
    """Write a material file (whole or not at all: a temporary file, then renamed)."""
    p = Path(path)
    text = json.dumps(material_data(entry), indent=2) + "\n"
    parse_material(json.loads(text), f"material file {p}")  # it must read back
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p


#: The folder of the shipped presets (one material file each).
PRESET_FOLDER = Path(__file__).with_name("presets")


def preset_names() -> list[str]:
    return sorted(p.stem for p in PRESET_FOLDER.glob("*.json"))


def find_material(name_or_path: str | os.PathLike) -> MaterialFile:
    """A preset by name (``paper-neo-hookean``), or a material file by path."""
    text = str(name_or_path)
    preset = PRESET_FOLDER / f"{text}.json"
    if "/" not in text and "\\" not in text and preset.is_file():
        return read_material(preset)
    p = Path(text)
    if p.is_file():
        return read_material(p)
    raise MaterialFileError(
        f"material {text!r}: neither a preset ({', '.join(preset_names())}) nor a material "
        "file (write one with 'inflatables material fit')"
    )


def _load_presets() -> dict[str, Material]:
    """The material files shipped in ``presets/`` (one JSON file each, with its source and
    uncertainty band), by name."""
    return {p.stem: read_material(p).material for p in sorted(PRESET_FOLDER.glob("*.json"))}


#: Named presets (files in ``materials/presets``): ``paper-neo-hookean`` (the paper's
#: C1 = 30 kPa, Y = 6 C1 = 180 kPa) and ``ecoflex-0050-yeoh`` (the SOROTOKI Ecoflex 00-50
#: Yeoh preset), each with its source and uncertainty band.
PRESETS: dict[str, Material] = _load_presets()
