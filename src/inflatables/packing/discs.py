"""Disc packings in a periodic square box: positions, diameters, packing fraction, the
contact network (which pairs overlap), rattlers, and the LAMMPS data file.

Lengths in units of the small disc's diameter (the jamming benchmarks' units) or in mm
(packings of our particles): nothing here depends on the unit.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Discs:
    """N discs in the periodic box [0, L) x [0, L) (its shear ``tilt`` = xy / L).

    positions : (N, 2); diameters : (N,); box : L; tilt : the box's shear, xy = tilt L.
    """

    positions: np.ndarray
    diameters: np.ndarray
    box: float
    tilt: float = 0.0

    def __post_init__(self) -> None:
        if self.positions.ndim != 2 or self.positions.shape[1] != 2:
            raise ValueError(f"positions: shape (N, 2), not {self.positions.shape}")
        if self.diameters.shape != (len(self.positions),):
            raise ValueError("diameters: one per disc")
        if not (np.all(self.diameters > 0) and self.box > 0):
            raise ValueError("diameters and box must be > 0")

    @property
    def n(self) -> int:
        return len(self.diameters)

    @property
    def packing_fraction(self) -> float:
        """phi = sum(pi d^2 / 4) / L^2."""
        return float(np.pi * np.sum(self.diameters**2) / 4.0 / self.box**2)

    def scaled_to(self, phi: float) -> Discs:
        """The same discs in a box rescaled (affinely, positions with it) to fraction phi."""
        if not 0 < phi < 1:
            raise ValueError(f"phi = {phi!r}: allowed 0 < phi < 1")
        s = np.sqrt(self.packing_fraction / phi)
        return replace(self, positions=self.positions * s, box=self.box * s)

    def separations(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every pair (i < j) closer than the sum of their radii: (i, j, overlap
        delta_ij = (d_i + d_j) / 2 - r_ij > 0), under the periodic (sheared) box."""
        i, j, delta, _ = self.contact_vectors()
        return i, j, delta

    def contact_vectors(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`separations` with each pair's centre-to-centre vector r_j - r_i (P, 2)
        under the periodic (sheared) box."""
        x, d, L = self.positions, self.diameters, self.box
        i, j = np.triu_indices(self.n, 1)
        dr = x[j] - x[i]
        # minimum image in the sheared box: y first (it carries the tilt), then x
        shift_y = np.round(dr[:, 1] / L)
        dr[:, 0] -= shift_y * self.tilt * L
        dr[:, 1] -= shift_y * L
        dr[:, 0] -= np.round(dr[:, 0] / L) * L
        r = np.hypot(dr[:, 0], dr[:, 1])
        delta = 0.5 * (d[i] + d[j]) - r
        touch = delta > 0
        return i[touch], j[touch], delta[touch], dr[touch]

    def contacts(self, rattlers: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """The contact pairs (i, j), without those of rattlers unless ``rattlers``: a disc
        with fewer than d + 1 = 3 contacts cannot be in mechanical equilibrium under
        repulsion, and is removed, repeatedly (O'Hern et al. 2003, section II)."""
        i, j, _ = self.separations()
        if rattlers:
            return i, j
        keep = np.ones(self.n, dtype=bool)
        while True:
            on = keep[i] & keep[j]
            z = np.bincount(i[on], minlength=self.n) + np.bincount(j[on], minlength=self.n)
            drop = keep & (z < 3)
            if not drop.any():
                return i[on], j[on]
            keep &= ~drop

    def coordination(self) -> tuple[float, int]:
        """The mean contact number z of the non-rattlers, and how many rattlers."""
        i, j = self.contacts()
        members = np.unique(np.concatenate([i, j]))
        if len(members) == 0:
            return 0.0, self.n
        return 2.0 * len(i) / len(members), self.n - len(members)


def bidisperse(n: int, phi: float, ratio: float = 1.4, seed: int = 0) -> Discs:
    """``n`` discs, half of diameter 1 and half of ``ratio`` (O'Hern et al. 2003: 1.4),
    at uniformly random positions in the box that gives packing fraction ``phi``."""
    if n < 2 or n % 2:
        raise ValueError(f"n = {n!r}: an even number >= 2 (a 50:50 mixture)")
    if not ratio >= 1:
        raise ValueError(f"ratio = {ratio!r}: allowed >= 1")
    d = np.where(np.arange(n) < n // 2, 1.0, float(ratio))
    box = float(np.sqrt(np.pi * np.sum(d**2) / 4.0 / phi))
    rng = np.random.default_rng(seed)
    return Discs(rng.uniform(0.0, box, size=(n, 2)), d, box)


def write_data(path: Path, discs: Discs, types=None, n_types: int | None = None,
               sphere: bool = False) -> None:  # fmt: skip
    """A LAMMPS data file (atom_style atomic, 2d; ``types`` one per disc, from 1, default
    one type per diameter): the box as a prism (xy = tilt L) so that it can be sheared.
    ``sphere``: atom_style sphere (each disc's diameter, density 1) for the granular
    pair styles."""
    sizes = np.unique(discs.diameters)
    if types is None:
        types = np.searchsorted(sizes, discs.diameters) + 1
        n_types = len(sizes)
        title = ("inflatables disc packing (diameters by type: "
                 + ", ".join(f"{k + 1}: {s:.12g}" for k, s in enumerate(sizes)) + ")")
    else:
        types = np.asarray(types, dtype=int)
        n_types = int(n_types or types.max())
        title = "inflatables packing (types: the particle kinds)"
    L = discs.box
    lines = [title, "",
             f"{discs.n} atoms", f"{n_types} atom types", "",
             f"0 {L:.16g} xlo xhi", f"0 {L:.16g} ylo yhi", "-0.5 0.5 zlo zhi",
             f"{discs.tilt * L:.16g} 0 0 xy xz yz", ""]  # fmt: skip
    if sphere:
        lines += ["Atoms # sphere", ""]
        lines += [f"{a + 1} {t} {d:.16g} 1 {p[0]:.16g} {p[1]:.16g} 0"
                  for a, (t, d, p) in enumerate(zip(types, discs.diameters, discs.positions,
                                                    strict=True))]  # fmt: skip
    else:
        lines += ["Masses", ""] + [f"{k + 1} 1" for k in range(n_types)]
        lines += ["", "Atoms # atomic", ""]
        lines += [f"{a + 1} {t} {p[0]:.16g} {p[1]:.16g} 0"
                  for a, (t, p) in enumerate(zip(types, discs.positions, strict=True))]  # fmt: skip
    Path(path).write_text("\n".join(lines) + "\n")
