"""A case's result as the study cache holds it, typed (:class:`CaseResult`).

:func:`~inflatables.studies.runner.run_case` returns its result as plain JSON-ready data
(what a worker sends back and the cache stores, ``to_json``); everything that reads a
result, a study's tables and figures, a design sweep's atlas, a design's verification,
the propagation of a material's uncertainty, reads it as a :class:`CaseResult`, by
attribute. Units: pressures kPa, stiffness N/mm, lengths mm, forces N, times s.

Until 0.8 a result also answers the dictionary access of 0.6 (``r["table"]``, ``"failed"
in r``, ``r.get("limit")``), with a DeprecationWarning.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, fields

import numpy as np

#: the keys of a result's JSON, in the order run_case writes them
KEYS = ("inputs", "label", "table", "forces", "closures_mm", "mesh", "model", "limit",
        "sections", "failed", "pending", "wall_time_s", "host_pid")  # fmt: skip


@dataclass(frozen=True)
class CaseResult:
    """One case's result.

    inputs : every input that determines it (:meth:`Case.inputs`); label : its name.
    failed : why it has no result (no numbers then), or None; pending : a design of a
        sweep not computed yet (``cached_only``), or None.
    table : the simulation's table, one entry per pressure held (``pressure_kPa``,
        ``k_N_per_mm``, ``k_over_k0``, ``radius_mm``, ``height_mm``, strains, ...).
    forces, closures_mm : each pressure's plate forces (N) at its closures (mm).
    mesh, model : the mesh's counts and the built model's summary.
    limit : why the curve ends before the requested pressures (``message``,
        ``held_kPa``), or None.
    sections : the strain cross-sections at the highest pressure (continuum).
    wall_time_s : the time it took; host_pid : the process that computed it.
    extra : keys a result of another version holds that this one does not know.
    """

    inputs: dict = field(default_factory=dict)
    label: str = ""
    table: dict[str, list] | None = None
    forces: list | None = None
    closures_mm: list | None = None
    mesh: dict | None = None
    model: dict | None = None
    limit: dict | None = None
    sections: list | None = None
    failed: str | None = None
    pending: str | None = None
    wall_time_s: float | None = None
    host_pid: int | None = None
    extra: dict = field(default_factory=dict, repr=False)

    # -- JSON -----------------------------------------------------------------------------
    @classmethod
    def from_json(cls, data: dict) -> CaseResult:
        known = {f.name for f in fields(cls)} - {"extra"}
        return cls(**{k: v for k, v in data.items() if k in known},
                   extra={k: v for k, v in data.items() if k not in known})  # fmt: skip

    def to_json(self) -> dict:
        """The JSON the cache holds (the keys a result has, in run_case's order)."""
        out = {k: getattr(self, k) for k in KEYS if getattr(self, k) is not None
               or (k == "limit" and self.table is not None)}  # fmt: skip
        return {**out, **self.extra}

    # -- what it says ---------------------------------------------------------------------
    @property
    def ok(self) -> bool:
        """Whether it holds numbers (not failed, not pending)."""
        return self.failed is None and self.pending is None and self.table is not None

    @property
    def outcome(self) -> str:
        """``ok``, ``limit`` (it holds the pressures below a limit point), ``failed`` or
        ``pending``."""
        if self.failed is not None:
            return "failed"
        if self.pending is not None:
            return "pending"
        return "limit" if self.limit else "ok"

    @property
    def reason(self) -> str:
        """Why it is not a full result: the failure, the pending note or the limit's
        message ('' for a full result)."""
        return self.failed or self.pending or (self.limit or {}).get("message", "")

    def column(self, name: str) -> np.ndarray:
        """A column of the table as floats: ``pressure_kPa``, ``k_N_per_mm``,
        ``radius_mm``, ..., and ``radius_ratio`` (R(p)/R(0)). KeyError if it holds no
        table (a failure) or no such column."""
        if self.table is None:
            raise KeyError(f"{self.label or 'the case'}: no table ({self.reason})")
        if name == "radius_ratio" and name not in self.table:
            radius = np.asarray(self.table["radius_mm"], dtype=float)
            return radius / radius[0]
        return np.asarray(self.table[name], dtype=float)

    @property
    def pressures_kpa(self) -> np.ndarray:
        return self.column("pressure_kPa")

    @property
    def stiffness(self) -> np.ndarray:
        """k (N/mm) at each pressure held."""
        return self.column("k_N_per_mm")

    @property
    def radius(self) -> np.ndarray:
        """R (mm) at each pressure held."""
        return self.column("radius_mm")

    @property
    def thickness(self) -> float:
        """The particle's wall t (mm)."""
        return float(self.inputs["particle"]["thickness_mm"])

    # -- the dictionary of 0.6 (deprecated) -------------------------------------------------
    def _warn(self) -> None:
        warnings.warn("a case result is a CaseResult since inflatables 0.7: read it by "
                      "attribute (r.table, r.failed, ...); the dictionary access is removed "
                      "in 0.8", DeprecationWarning, stacklevel=3)  # fmt: skip

    def __getitem__(self, key: str):
        self._warn()
        return self.to_json()[key]

    def __contains__(self, key: str) -> bool:
        self._warn()
        return key in self.to_json()

    def get(self, key: str, default=None):
        self._warn()
        return self.to_json().get(key, default)
