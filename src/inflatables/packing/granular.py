"""Packings of our particles on LAMMPS: a layer of parallel particles between periodic
walls, each a disc of radius R(p) whose contacts follow its contact law
(:mod:`.contact_law`, as LAMMPS pair tables: :mod:`.tables`).

:func:`write_inputs` writes everything LAMMPS needs to run a protocol as a plain input
script (``in.packing``, ``packing.data``, ``contacts.table``: a user runs the same
files larger with ``mpirun -np N lmp -in in.packing``); :func:`run_inputs` runs them
through LAMMPS' Python module, in this process or under ``mpiexec -n N``;
:func:`read_response` reads back what the script printed. The ``compress`` protocol:
FIRE relaxation at the start fraction, then affine compression steps, relaxing after
each, with the stress and, at each step, a small simple shear each way (the shear
modulus from its stress). Lengths mm, forces N; the 2d stress is a force per length
(N/mm), the stress on the layer that over the particles' height H (MPa).
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .contact_law import in_series
from .discs import Discs
from .tables import Kind, write_pair_tables


@dataclass(frozen=True)
class Packing:
    """N particles: their kinds (law, pressure, scale), which kind each is, and the discs
    (positions, diameters 2 R of their kind) in the periodic box."""

    kinds: tuple[Kind, ...]
    kind_of: np.ndarray
    discs: Discs

    @property
    def n(self) -> int:
        return len(self.kind_of)

    def contact_forces(self, discs: Discs | None = None) -> tuple[np.ndarray, np.ndarray,
                                                                    np.ndarray]:  # fmt: skip
        """The contacts of ``discs`` (default this packing's): (i, j, force N), each
        pair's force from the two contact laws in series at its overlap."""
        discs = discs or self.discs
        i, j, overlap = discs.separations()
        force = np.zeros(len(i))
        for a in range(len(self.kinds)):
            for b in range(len(self.kinds)):
                on = (self.kind_of[i] == a) & (self.kind_of[j] == b)
                if on.any():
                    ka, kb = self.kinds[a], self.kinds[b]
                    force[on] = in_series(ka.scaled_law(), ka.pressure, kb.scaled_law(),
                                          kb.pressure, overlap[on])  # fmt: skip
        return i, j, force


def random_packing(kinds: list[Kind], kind_of, phi: float, seed: int = 0) -> Packing:
    """Particles of ``kinds`` (``kind_of``: an index per particle) at random positions in
    the square box that gives area fraction ``phi``."""
    kind_of = np.asarray(kind_of, dtype=int)
    if kind_of.min() < 0 or kind_of.max() >= len(kinds):
        raise ValueError("kind_of: an index into kinds for every particle")
    d = np.array([2.0 * kinds[k].radius for k in kind_of])
    box = float(np.sqrt(np.pi * np.sum(d**2) / 4.0 / phi))
    rng = np.random.default_rng(seed)
    return Packing(tuple(kinds), kind_of, Discs(rng.uniform(0, box, (len(d), 2)), d, box))


@dataclass(frozen=True)
class Compress:
    """The compression protocol: area fraction from ``start`` to ``end`` in ``steps``
    equal steps of ln(phi); at each, a shear of +-``shear`` (strain) for G."""

    start: float = 0.80
    end: float = 0.90
    steps: int = 10
    shear: float = 1e-4
    force_tolerance: float = 1e-10  # N: FIRE's stop on the force vector's norm
    max_iterations: int = 100_000
    friction: float = 0.0  # Coulomb mu between particles (> 0: damped dynamics, linear laws)

    def __post_init__(self) -> None:
        if not 0.3 < self.start < self.end < 1.0:
            raise ValueError(f"phi {self.start}:{self.end}: allowed 0.3 < start < end < 1")
        if not (isinstance(self.steps, int) and 1 <= self.steps <= 1000):
            raise ValueError(f"steps = {self.steps!r}: allowed 1 to 1000")
        if not 0 < self.shear < 0.01:
            raise ValueError(f"shear = {self.shear!r}: allowed 0 < shear < 0.01")
        _check_friction(self.friction)


@dataclass(frozen=True)
class Inflate:
    """The inflation protocol: compress to area fraction ``phi`` (at the particles'
    pressures before) in ``compress_steps`` steps from ``start``, then at that fixed box
    take every particle from its pressure before to ``after`` (MPa, one per particle) in
    ``stages`` equal steps of pressure, relaxing after each. With ``compress_steps`` = 0
    the box is set at ``phi`` directly (:func:`jam`: raise p until the packing jams)."""

    phi: float
    after: np.ndarray
    stages: int = 5
    start: float = 0.80
    compress_steps: int = 5
    shear: float = 1e-4
    force_tolerance: float = 1e-10
    max_iterations: int = 100_000
    friction: float = 0.0

    def __post_init__(self) -> None:
        if not 0.3 < self.phi < 1.0:
            raise ValueError(f"phi = {self.phi!r}: allowed 0.3 < phi < 1")
        if self.compress_steps and not 0.3 < self.start < self.phi:
            raise ValueError(f"start = {self.start!r}: allowed 0.3 < start < phi = {self.phi}")
        if not (isinstance(self.stages, int) and 1 <= self.stages <= 100):
            raise ValueError(f"stages = {self.stages!r}: allowed 1 to 100")
        if not np.all(np.asarray(self.after) >= 0):
            raise ValueError("after: pressures >= 0 MPa")
        _check_friction(self.friction)


def _check_friction(mu: float) -> None:
    if not (np.isfinite(mu) and 0 <= mu <= 10):
        raise ValueError(f"friction = {mu!r}: allowed 0 <= mu <= 10")


#: Frictional packings relax by damped dynamics (LAMMPS' minimisers need an energy, and
#: Coulomb friction has none) until the kinetic energy per particle is below RELAXED_KE
#: (N mm, with unit masses), in chunks of RELAX_CHUNK steps, at most RELAX_CHUNKS of them;
#: a relaxation that does not settle stops the run with an error.
RELAXED_KE, RELAX_CHUNK, RELAX_CHUNKS = 1e-16, 1000, 500


def contact_stiffness(kind: Kind) -> float:
    """A kind's linear contact stiffness 2 k (N/mm, f = 2 k delta) at its pressure; a
    ValueError if its law is not linear (the granular pair style is Hooke's)."""
    law = kind.scaled_law()
    d = law.indentation
    f = law.force_at(d, kind.pressure)
    c = float(f[-1] / d[-1])
    if not np.allclose(f, c * d, rtol=1e-9, atol=1e-12 * max(abs(c), 1e-300)):
        raise ValueError("friction needs linear contact laws f = 2 k delta (LAMMPS' granular "
                         "pair style is Hooke's): use the law's linear fit "
                         "(contact_law.linearised)")  # fmt: skip
    return c


def _frictional(kinds: list[Kind], mu: float) -> tuple[list[str], list[str]]:
    """The granular pair style of ``kinds`` (Hooke normal springs of the two contacts in
    series, a tangential spring as stiff, Coulomb ``mu``; each kind's diameter 2 R) and
    the damped dynamics that relax it: (pair lines, dynamics lines)."""
    c = [contact_stiffness(k) for k in kinds]
    lines = ["pair_style granular",
             *[f"set type {i + 1} diameter {2 * k.radius:.12g}" for i, k in enumerate(kinds)],
             "set group all mass 1.0"]
    top = 0.0
    for i in range(len(kinds)):
        for j in range(i, len(kinds)):
            k = c[i] * c[j] / (c[i] + c[j])
            top = max(top, k)
            lines.append(f"pair_coeff {i + 1} {j + 1} hooke {k:.12g} 0.0 tangential "
                         f"linear_history {k:.12g} 1.0 {mu:.12g}")  # fmt: skip
    period = 2 * np.pi * np.sqrt(0.5 / top)  # a pair of unit masses on the stiffest spring
    dynamics = ["comm_modify vel yes", "unfix flat", "fix move all nve/sphere disc",
                f"fix drag all viscous {0.5 * np.sqrt(top):.6g}", "fix flat all enforce2d",
                f"timestep {period / 50:.6g}"]  # fmt: skip
    return lines, dynamics


def jam(phi: float, end_pressure: float, n: int, stages: int = 10, **options) -> Inflate:
    """Inflation-driven jamming: the box fixed at ``phi`` (at the start pressures), every
    particle raised to ``end_pressure`` (MPa) in ``stages`` steps."""
    return Inflate(phi, np.full(n, float(end_pressure)), stages, compress_steps=0, **options)


def _kinds_at(packing: Packing, before: np.ndarray, after: np.ndarray, t: float
              ) -> tuple[list[Kind], np.ndarray]:  # fmt: skip
    """The kinds of the packing at the fraction ``t`` of the way from ``before`` to
    ``after`` (per particle), typed by (before, after, scale) so that the types stay."""
    scale = np.array([packing.kinds[k].scale for k in packing.kind_of])
    keys = list(dict.fromkeys(zip(before.tolist(), after.tolist(), scale.tolist(), strict=True)))
    law = packing.kinds[0].law
    kinds = [Kind(law, b + t * (a - b), s) for b, a, s in keys]
    index = {key: i for i, key in enumerate(keys)}
    kind_of = np.array([index[key] for key in zip(before.tolist(), after.tolist(),
                                                  scale.tolist(), strict=True)])  # fmt: skip
    return kinds, kind_of


def write_inputs(folder: Path, packing: Packing, protocol: Compress | Inflate,
                 points: int = 2000) -> dict[str, Path]:  # fmt: skip
    """``in.packing``, ``packing.data`` and the tables (``contacts.table``; an inflation
    one per stage, ``contacts_<s>.table``) in ``folder``: the protocol as a plain LAMMPS
    script (units: mm, N; LAMMPS' lj style, dimensionless), every step printed to
    ``response.txt`` (step, t (the inflation's fraction), phi, p, the shear stress at
    +-shear, FIRE's step count) and dumped (``state_<step>.txt``)."""
    from .discs import write_data

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    before = np.array([packing.kinds[k].pressure for k in packing.kind_of])
    inflating = isinstance(protocol, Inflate)
    after = np.asarray(protocol.after, dtype=float) if isinstance(protocol, Inflate) else before
    if after.shape != before.shape:
        raise ValueError(f"after: one pressure per particle ({len(before)})")
    kinds, kind_of = _kinds_at(packing, before, after, 0.0)
    if isinstance(protocol, Inflate) and not protocol.compress_steps:
        first = protocol.phi
    else:
        first = protocol.start
    start = packing.discs.scaled_to(first)
    frictional = protocol.friction > 0
    write_data(folder / "packing.data", start, types=kind_of + 1, n_types=len(kinds),
               sphere=frictional)  # fmt: skip
    coeffs = write_pair_tables(folder / "contacts.table", kinds, points)
    radii = [k.radius for k in kinds]
    soft = [f"pair_coeff {a + 1} {b + 1} 1.0 {radii[a] + radii[b]:.12g}"
            for a in range(len(radii)) for b in range(a, len(radii))]  # fmt: skip
    fire = (f"minimize 0.0 {protocol.force_tolerance:.3g} {protocol.max_iterations} "
            f"{10 * protocol.max_iterations}")  # fmt: skip
    relaxations = iter(range(1, 10**9))

    def relax() -> str:
        """FIRE, or (with friction) damped dynamics until the packing is at rest."""
        if not frictional:
            return fire
        r = next(relaxations)
        return "\n".join([
            f"variable r{r} loop {RELAX_CHUNKS}", f"label relax_{r}", f"run {RELAX_CHUNK} post no",
            f'if "$(ke) < {RELAXED_KE:.3g}" then "jump SELF rested_{r}"', f"next r{r}",
            f"jump SELF relax_{r}",
            f'print "not at rest after {RELAX_CHUNKS * RELAX_CHUNK} steps: kinetic energy $(ke)"',
            'print "${packing_not_at_rest}"',  # an undefined variable: LAMMPS stops here
            f"label rested_{r}", f"variable r{r} delete"])  # fmt: skip
    g = protocol.shear
    lines = [
        f"# inflatables packing: {'inflate' if inflating else 'compress'} (written by "
        "inflatables.packing.granular)",
        "# units: mm, N (LAMMPS lj style, dimensionless); 2d stress in N/mm",
        "units lj", "dimension 2", "boundary p p p",
        f"atom_style {'sphere' if frictional else 'atomic'}",
        "atom_modify map array", "read_data packing.data",
        *(["set group all mass 1.0"] if frictional else []),
        "# random positions overlap deeply: relax them first with a soft harmonic repulsion",
        "pair_style harmonic/cut", *soft,
        f"neighbor {0.1 * float(start.diameters.min()):.6g} bin", "fix flat all enforce2d",
        "min_style fire", "timestep 0.01", "thermo 1000",
        f"minimize 0.0 1e-8 {protocol.max_iterations} {10 * protocol.max_iterations}",
        "# then the particles' own contact laws",
        *(sum(_frictional(kinds, protocol.friction), []) if frictional
          else [f"pair_style table linear {points}", *coeffs]),
        "neigh_modify every 1 delay 0 check yes",
        "compute stress all pressure NULL virial",
        "variable p equal c_stress", "variable sxy equal -c_stress[4]",
        f"thermo_style custom step pe {'ke ' if frictional else ''}c_stress c_stress[4]",
        "print \"step t phi pressure_N_per_mm shear_stress_plus shear_stress_minus "
        "iterations\" file response.txt screen no",
    ]  # fmt: skip

    def measure(step: int, t: float, area: float) -> list[str]:
        return [relax(), "variable it equal step", "variable p0 equal $p",
                f"variable phi0 equal $({area:.12g}/(lx*ly))",
                f"write_dump all custom state_{step}.txt id type x y modify sort id",
                f"change_box all xy delta $({g:.6g}*lx) remap units box", relax(),
                "variable sp equal ${sxy}",
                f"change_box all xy delta $(-2*{g:.6g}*lx) remap units box", relax(),
                "variable sm equal ${sxy}",
                f"change_box all xy delta $({g:.6g}*lx) remap units box", relax(),
                f"print \"{step} {t:.6g} ${{phi0}} ${{p0}} ${{sp}} ${{sm}} ${{it}}\" append "
                "response.txt screen no"]  # fmt: skip

    area = float(np.pi * np.sum(start.diameters**2) / 4.0)  # the particles' area, mm^2
    steps = protocol.steps if isinstance(protocol, Compress) else protocol.compress_steps
    end = protocol.end if isinstance(protocol, Compress) else protocol.phi
    files = {"input": folder / "in.packing", "data": folder / "packing.data",
             "table": folder / "contacts.table"}  # fmt: skip
    step = 0
    lines += [f"# step {step}: relaxed at phi = {first:g}", *measure(step, 0.0, area)]
    if steps:
        scale = float(np.exp(-0.5 * np.log(end / first) / steps))
        for _ in range(steps):
            step += 1
            lines += [f"# step {step}: compressed",
                      f"change_box all x scale {scale:.16g} y scale {scale:.16g} remap "
                      "units box", *measure(step, 0.0, area)]  # fmt: skip
    if isinstance(protocol, Inflate):
        for s in range(1, protocol.stages + 1):
            t = s / protocol.stages
            stage, _ = _kinds_at(packing, before, after, t)
            table = folder / f"contacts_{s}.table"
            if not frictional:
                files[f"table_{s}"] = table
            stage_area = float(np.pi * sum(stage[k].radius ** 2 for k in kind_of))
            step += 1
            lines += [f"# step {step}: the pressures {100 * t:.0f}% of the way to after",
                      *(_frictional(stage, protocol.friction)[0][1:] if frictional
                        else write_pair_tables(table, stage, points)),
                      *measure(step, t, stage_area)]  # fmt: skip
    (folder / "in.packing").write_text("\n".join(lines) + "\n")
    return files


RUNNER = """
import sys
from inflatables.packing.engine import open_lammps
lmp = open_lammps()
lmp.file(sys.argv[1])
lmp.close()
"""


def run_inputs(folder: Path, mpi: int = 1, timeout: float = 3600.0) -> None:
    """Run ``folder/in.packing`` (cwd ``folder``): in this process (``mpi`` = 1) or
    under ``mpiexec -n mpi`` with this Python. RuntimeError with LAMMPS' last words if
    it fails."""
    folder = Path(folder)
    if mpi == 1:
        import os

        from .engine import open_lammps

        here = Path.cwd()
        lmp = open_lammps(folder / "log.lammps")
        try:
            os.chdir(folder)
            lmp.file("in.packing")
        except Exception as exc:
            raise RuntimeError(f"LAMMPS failed on {folder / 'in.packing'}: {exc}"
                               f"{_explained(str(exc))}") from None  # fmt: skip
        finally:
            os.chdir(here)
            lmp.close()
        return
    mpiexec = Path(sys.prefix) / "bin" / "mpiexec"
    done = subprocess.run([str(mpiexec if mpiexec.is_file() else "mpiexec"), "-n", str(mpi),
                           sys.executable, "-c", RUNNER, "in.packing"], cwd=folder,
                          capture_output=True, text=True, timeout=timeout)  # fmt: skip
    if done.returncode != 0:
        said = (done.stderr or done.stdout)[-1500:]
        raise RuntimeError(f"LAMMPS under mpiexec -n {mpi} failed: {said}"
                           f"{_explained(said)}")  # fmt: skip


def _explained(said: str) -> str:
    """What a LAMMPS error means for a packing, where we know."""
    if "packing_not_at_rest" in said:
        return (f"; a frictional relaxation did not come to rest in {RELAX_CHUNKS * RELAX_CHUNK}"
                " steps (kinetic energy per particle above "
                f"{RELAXED_KE:g} N mm): no result (the log says how far it got)")
    if "table inner cutoff" in said:
        return ("; two particles overlap by more than the contact laws' table reaches (twice "
                "their largest tabulated indentations): the packing is too dense for the "
                "laws (allowed: a lower phi, or a smaller inflation at a fixed box)")
    return ""


@dataclass(frozen=True)
class Response:
    """What the compress script printed, per step: area fraction phi, the 2d pressure
    (N/mm), the shear modulus G (N/mm, from the +- shear), the bulk modulus B = phi dp/dphi
    (N/mm, centred differences along the path), FIRE iterations."""

    phi: np.ndarray
    pressure: np.ndarray
    shear_modulus: np.ndarray
    bulk_modulus: np.ndarray  # along the compression steps; nan at the inflation's
    iterations: np.ndarray
    inflation: np.ndarray  # t: 0 while compressing, the fraction of the way to "after"


def read_response(folder: Path, shear: float) -> Response:
    """``folder/response.txt`` as a :class:`Response` (``shear``: the probe strain)."""
    rows = np.loadtxt(Path(folder) / "response.txt", skiprows=1, ndmin=2)
    t, phi, p, sp, sm, it = (rows[:, k] for k in range(1, 7))
    g = (sp - sm) / (2 * shear)
    compress = t == 0
    b = np.full_like(p, np.nan)
    if compress.sum() > 1:
        b[compress] = phi[compress] * np.gradient(p[compress], phi[compress])
    return Response(phi, p, g, b, np.diff(np.r_[0, it]), t)


def read_state(folder: Path, step: int, packing: Packing) -> Discs:
    """The positions LAMMPS dumped at ``step`` (``state_<step>.txt``) as discs."""
    path = Path(folder) / f"state_{step}.txt"
    lines = path.read_text().splitlines()
    box = [float(v) for v in lines[5].split()[:2]]
    tilt_line = lines[4]
    xy = float(lines[5].split()[2]) if "xy" in tilt_line else 0.0
    data = np.loadtxt(lines[9:], ndmin=2)
    order = np.argsort(data[:, 0])
    x = data[order][:, 2:4]
    ylo = float(lines[6].split()[0])
    L = box[1] - box[0]
    return Discs(x - np.array([box[0], ylo]), packing.discs.diameters, L, xy / L)
