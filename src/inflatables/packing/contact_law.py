"""A particle's contact law from our own model: its radius R(p) and the force f(delta; p)
of one contact indented by delta, for the contacts of a packing.

The model's plate compression is two contacts in series (the particle between two
plates, each indenting it by c / 2): f(delta) = F(c = 2 delta), F the plate force at
closure c from first contact. Two particles i, j at pressures p_i, p_j touching with
overlap d = R_i + R_j - r are two such contacts in series, d = delta_i + delta_j with
f_i(delta_i) = f_j(delta_j) (:func:`in_series`). A particle scaled by s at the same
ratios has f_s(delta) = s^2 f(delta / s) and R_s = s R (the same strains at s times
the indentation, the same stresses on s^2 times the area: k is proportional to size,
:meth:`ContactLaw.scaled`). N, mm, MPa.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class ContactLaw:
    """f(delta; p) of one particle's contact, tabulated.

    pressures : (P,) MPa, increasing; radius : (P,) mm, R(p);
    indentation : (D,) mm, increasing from 0; force : (P, D) N, f at each (p, delta),
    f(0) = 0; source : what it was computed from.
    """

    pressures: np.ndarray
    radius: np.ndarray
    indentation: np.ndarray
    force: np.ndarray
    source: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        p, d, f = self.pressures, self.indentation, self.force
        if p.ndim != 1 or np.any(np.diff(p) <= 0):
            raise ValueError("pressures: increasing (MPa)")
        if d.ndim != 1 or d[0] != 0 or np.any(np.diff(d) <= 0):
            raise ValueError("indentation: increasing from 0 (mm)")
        if f.shape != (len(p), len(d)) or self.radius.shape != p.shape:
            raise ValueError(f"force: shape {(len(p), len(d))}; radius: one per pressure")

    def _weights(self, pressure: float) -> tuple[int, int, float]:
        p = self.pressures
        if not p[0] - 1e-12 <= pressure <= p[-1] + 1e-12:
            raise ValueError(f"pressure = {pressure * 1e3:g} kPa: allowed {p[0] * 1e3:g} "
                             f"to {p[-1] * 1e3:g} kPa (the law's table)")
        k = int(np.clip(np.searchsorted(p, pressure) - 1, 0, len(p) - 2)) if len(p) > 1 else 0
        if len(p) == 1:
            return 0, 0, 0.0
        w = (pressure - p[k]) / (p[k + 1] - p[k])
        return k, k + 1, float(np.clip(w, 0.0, 1.0))

    def radius_at(self, pressure: float) -> float:
        """R(p) (mm), linear between the tabulated pressures."""
        a, b, w = self._weights(pressure)
        return float((1 - w) * self.radius[a] + w * self.radius[b])

    def force_at(self, delta, pressure: float) -> np.ndarray:
        """f(delta; p) (N) for indentations ``delta`` (mm): linear in p between the table's
        pressures and in delta, continued beyond the table with its last slope; 0 for
        delta <= 0."""
        a, b, w = self._weights(pressure)
        row = (1 - w) * self.force[a] + w * self.force[b]
        delta = np.asarray(delta, dtype=float)
        d = self.indentation
        slope = (row[-1] - row[-2]) / (d[-1] - d[-2])
        inside = np.interp(np.minimum(delta, d[-1]), d, row)
        out = inside + slope * np.maximum(delta - d[-1], 0.0)
        return np.where(delta > 0, out, 0.0)

    def stiffness_at(self, pressure: float) -> float:
        """The plate stiffness k (N/mm) this law implies: F = k c with c = 2 delta, a
        least-squares line through the origin over the table."""
        d = self.indentation
        f = self.force_at(d, pressure)
        return float((2 * d) @ f / ((2 * d) @ (2 * d)))

    def scaled(self, s: float) -> ContactLaw:
        """The law of the same particle scaled by ``s`` (all lengths, height included):
        R s, f_s(delta) = s^2 f(delta / s), so that k_s = s k."""
        if not s > 0:
            raise ValueError(f"scale = {s!r}: must be > 0")
        return ContactLaw(self.pressures, self.radius * s, self.indentation * s,
                          self.force * s**2, {**self.source, "scaled": s})  # fmt: skip

    def describe(self) -> dict:
        return {"pressures_MPa": self.pressures.tolist(), "radius_mm": self.radius.tolist(),
                "indentation_mm": self.indentation.tolist(), "force_N": self.force.tolist(),
                "source": self.source}  # fmt: skip

    def save(self, path: Path) -> None:
        Path(path).write_text(json.dumps(self.describe(), indent=1))

    @classmethod
    def load(cls, path: Path) -> ContactLaw:
        """A law saved by :meth:`save`; ValueError naming the file if it is not one."""
        try:
            raw = json.loads(Path(path).read_text())
            return cls(np.array(raw["pressures_MPa"], dtype=float),
                       np.array(raw["radius_mm"], dtype=float),
                       np.array(raw["indentation_mm"], dtype=float),
                       np.array(raw["force_N"], dtype=float), raw.get("source", {}))  # fmt: skip
        except (OSError, KeyError, TypeError, json.JSONDecodeError) as exc:
            raise ValueError(f"{path}: not a contact law file ({exc})") from None


def from_simulation(result) -> ContactLaw:
    """The law of a :class:`~inflatables.experiment.simulate.SimulationResult`: the plate
    force F(c) of each pressure (mean over trials) at c = 2 delta; R(p) its radius."""
    curves = result.curves
    closures = np.asarray(curves[0].records[0].closures, dtype=float)
    forces = np.mean([[np.asarray(r.forces, dtype=float) for r in c.records] for c in curves],
                     axis=0)  # fmt: skip
    radius = np.mean([[r.radius for r in c.records] for c in curves], axis=0)
    pressures = np.asarray(result.protocol.pressures, dtype=float)
    source = {"particle": result.particle.describe(), "model": result.model.describe(),
              "mesh_size_mm": result.mesh_size, "trials": len(curves),
              "rule": "f(delta) = F(2 delta): the plate compression is two contacts in "
              "series"}  # fmt: skip
    return ContactLaw(pressures, radius, closures / 2.0, forces - forces[:, :1], source)


def from_stiffness(pressures, stiffness, radius, max_indentation: float) -> ContactLaw:
    """A linear law from measured k(p) (N/mm) and R(p) (mm) at ``pressures`` (MPa):
    f(delta) = 2 k delta (F = k c, c = 2 delta), up to ``max_indentation`` (mm)."""
    p = np.asarray(pressures, dtype=float)
    k = np.asarray(stiffness, dtype=float)
    d = np.linspace(0.0, float(max_indentation), 3)
    return ContactLaw(p, np.asarray(radius, dtype=float), d, 2.0 * k[:, None] * d[None, :],
                      {"rule": "measured k(p), R(p): f = 2 k delta"})  # fmt: skip


def linearised(law: ContactLaw) -> ContactLaw:
    """The linear law f = 2 k(p) delta of ``law``'s plate stiffness k(p) at each of its
    pressures (:meth:`ContactLaw.stiffness_at`), on the same indentations."""
    k = np.array([law.stiffness_at(p) for p in law.pressures])
    d = law.indentation
    return ContactLaw(law.pressures, law.radius, d, 2.0 * k[:, None] * d[None, :],
                      {**law.source, "linearised": "f = 2 k delta, k the least-squares "
                       "plate stiffness of the law"})  # fmt: skip


def in_series(law_i: ContactLaw, p_i: float, law_j: ContactLaw, p_j: float,
              overlaps) -> np.ndarray:  # fmt: skip
    """The force (N) between particles i and j (pressures p_i, p_j, MPa) at total
    overlaps d = R_i + R_j - r (mm): delta_i + delta_j = d with f_i(delta_i) =
    f_j(delta_j), found on a fine grid of forces (each f monotone in delta)."""
    d = np.asarray(overlaps, dtype=float)
    top = max(float(d.max()), 1e-12) if d.size else 1e-12
    grid = np.linspace(0.0, top, 4001)
    fi, fj = law_i.force_at(grid, p_i), law_j.force_at(grid, p_j)
    if np.any(np.diff(fi) < 0) or np.any(np.diff(fj) < 0):
        raise ValueError("a contact law whose force falls with indentation has no unique "
                         "series combination")  # fmt: skip
    forces = np.linspace(0.0, min(fi[-1], fj[-1]) if fi[-1] and fj[-1] else 0.0, 4001)
    total = np.interp(forces, fi, grid) + np.interp(forces, fj, grid)
    return np.where(d > 0, np.interp(d, total, forces), 0.0)


def law_for(particle, model, pressures, mesh_size: float = 2.0, cache: Path | None = None,
            jobs: int | None = None) -> ContactLaw:  # fmt: skip
    """The contact law of ``particle`` under ``model`` at ``pressures`` (MPa; 0 added),
    from a :func:`~inflatables.experiment.simulate.simulate` curve on a ``mesh_size`` mesh;
    cached in ``cache`` (a folder) as ``contact_law_<key>.json``, the key a hash of the
    particle, the model, the pressures, the mesh and the package version."""
    import hashlib

    from ..experiment.simulate import simulate
    from ..version import __version__

    p = sorted({0.0, *(float(v) for v in pressures)})
    key = hashlib.sha256(json.dumps([particle.describe(), model.describe(), p, mesh_size,
                                     __version__], sort_keys=True,
                                    default=str).encode()).hexdigest()[:16]  # fmt: skip
    path = Path(cache) / f"contact_law_{key}.json" if cache is not None else None
    if path is not None and path.is_file():
        return ContactLaw.load(path)
    law = from_simulation(simulate(particle, model, [v * 1e3 for v in p],
                                   mesh_size=mesh_size, jobs=jobs))  # fmt: skip
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        law.save(tmp)
        tmp.replace(path)
    return law
