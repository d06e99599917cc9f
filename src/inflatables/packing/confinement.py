"""Is one contact law enough? A particle pressed by several rigid plates at once, in our
continuum model, against what independent contacts predict.

In a packing a particle is touched at three to six points. The packing's contact law
(:mod:`.contact_law`) is measured between two plates, and treats every contact of a
particle as if the others were not there. A hollow particle is not like that: pressed
at two opposite points it ovalises, and it bulges out between them; pressed at four
points at 90 degrees it cannot. :func:`confine` inflates one particle (the whole mesh,
no symmetry cut) and closes ``n`` frictionless plates at equal angles on it, each by
the same indentation delta from its first contact, and records each plate's force; the
same run with two plates on the same mesh gives the contact law f(delta) of that mesh,
so the comparison (:func:`predict`: independent contacts) carries no discretisation
error of its own.

What the contacts need (:class:`AngularCompliance`): the particle's contacts as one
linear elastic body, a local compliance of each contact plus a ring compliance
G(theta_k - theta_j) coupling every pair, fitted on 2 to 6 plates at equal angles at
each indentation (secants), and judged on plate sets it was not fitted on.
Lengths mm, pressures MPa, forces N.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..core.energy import Total
from ..core.mesh import mirror_eighth
from ..experiment.protocol import Protocol
from ..experiment.setup import experiment
from ..experiment.steps import extrapolate, inflate
from ..geometry.meshing import mesh_particle
from ..models.contact import FlatContact
from ..models.continuum import ContinuumModel
from ..solvers.policies import SolverStats, cut_increments
from ..terms.confining_plates import confining_plates
from ..terms.pressure import PressureLoad


@dataclass(frozen=True)
class Confinement:
    """One particle at ``pressure`` (MPa) between plates whose normals are at ``angles``
    (degrees from x).

    indentation : (D,) mm, each plate's travel from its first contact;
    forces : (D, plates) N, the force on each plate;
    radius : the inflated radius R(p) (mm); iterations : Newton iterations in all.
    """

    pressure: float
    angles: tuple[float, ...]
    indentation: np.ndarray
    forces: np.ndarray
    radius: float
    iterations: int

    @property
    def mean_force(self) -> np.ndarray:
        """(D,) N: the plates' mean force at each indentation."""
        return self.forces.mean(axis=1)


def plate_angles(plates) -> tuple[float, ...]:
    """The plates' normals (degrees from x) of a plate set: ``n`` (an int: n plates at
    equal angles, the first along x) or the angles themselves. The set must be its own
    mirror image in y = 0 (every angle's negative in it), which the solution uses."""
    if isinstance(plates, (int, np.integer)):
        if plates < 2:
            raise ValueError(f"plates = {plates!r}: at least 2")
        return tuple(360.0 * k / int(plates) for k in range(int(plates)))
    angles = tuple(float(a) % 360.0 for a in plates)
    if len(angles) < 2:
        raise ValueError(f"plates = {plates!r}: at least 2 angles (degrees)")
    key = {round(a, 9) % 360.0 for a in angles}
    if any(round(-a % 360.0, 9) % 360.0 not in key for a in angles):
        raise ValueError(f"plates = {plates!r}: the angles must be symmetric about 0 "
                         "(each angle's negative in the set)")  # fmt: skip
    return angles


def normals_of(angles) -> np.ndarray:
    """(P, 3) unit normals in the plane normal to the axis z at ``angles`` (degrees)."""
    a = np.radians(np.asarray(angles, dtype=float))
    return np.column_stack([np.cos(a), np.sin(a), np.zeros(len(a))])


def confine(
    particle,
    pressure: float,
    plates=(2, 3, 4),
    indentation: float = 1.0,
    steps: int = 4,
    mesh_size: float = 2.0,
    model: ContinuumModel | None = None,
    seed: int = 0,
) -> dict:
    """Each plate set of ``plates`` (:func:`plate_angles`: a number of plates at equal
    angles, or a tuple of angles in degrees) closed on ``particle`` inflated to
    ``pressure`` (MPa): every plate travels ``indentation`` (mm) from its first contact,
    in ``steps`` equal steps; the particle is free to slide along x (a set that is not
    symmetric about x = 0 loads its plates unequally). Returns {set: Confinement}.

    ``model``: a continuum model (default the package's); it is run on the whole mesh
    (the mirrored eighth, so that the mirror planes y = 0 and z = 0 hold the
    particle's free rigid motions) with frictionless plates whatever its symmetry and
    contact (the plates' penalty is its flat contact's, k_n = contact_stiffness E / h).
    """
    model = model or ContinuumModel()
    if not isinstance(model, ContinuumModel):
        raise ValueError("confine: a continuum model (the spring network has no such plates)")
    if not (np.isfinite(indentation) and indentation > 0):
        raise ValueError(f"indentation = {indentation!r} mm: must be > 0 mm")
    if not (isinstance(steps, int) and steps >= 1):
        raise ValueError(f"steps = {steps!r}: an integer >= 1")
    sets = {key: plate_angles(key) for key in plates}
    contact = model.contact if isinstance(model.contact, FlatContact) else FlatContact()
    model = replace(model, symmetry="full", contact=replace(contact, friction=0.0))
    mesh = mirror_eighth(mesh_particle(particle, mesh_size, seed, model.order, "eighth"))
    built = model.build(mesh, particle)
    ramp = tuple(np.linspace(0.0, pressure, 3)) if pressure > 0 else (0.0,)
    exp = experiment(particle, model, mesh, Protocol(pressures=ramp), built=built)
    # frictionless plates hold neither the axis nor the turn about it: the mirror planes
    # z = 0 and y = 0 of every plate set here hold u_z and u_y there, which leaves only
    # the equilibria the plates define
    tol = 1e-9 * float(np.abs(mesh.nodes).max())
    held = np.zeros(mesh.nodes.shape, dtype=bool)
    held[:, 1] = np.abs(mesh.nodes[:, 1]) < tol
    held[:, 2] = np.abs(mesh.nodes[:, 2]) < tol
    exp = replace(exp, solve=replace(exp.solve, fixed=held))
    stats = SolverStats()
    linear = exp.factoriser()
    x_p = inflate(exp, linear, stats, tick=lambda n: None)[-1].x
    load = PressureLoad(exp.volume, pressure)
    radius = built.size(x_p)[0]
    deltas = np.linspace(0.0, indentation, steps + 1)
    # the flat contact's penalty (FlatContact.build)
    k_n = contact.contact_stiffness * model.material.youngs_modulus / built.mesh_size
    out = {}
    for key, angles in sets.items():
        term = confining_plates(mesh, k_n, normals_of(angles))
        c0 = term.touching(x_p)
        history = [(0.0, x_p)]
        before = stats.iterations

        def close(delta: float, key=key, term=term, c0=c0, history=history):
            start = extrapolate(history, delta)
            res = exp.solve(Total((built.elastic, load, term.moved(c0 - delta))), start,
                            f"plates {key} at {delta:.3g} mm, {pressure * 1e3:.4g} kPa",
                            linear=linear, predicted_from=history[-1][1])  # fmt: skip
            stats.add(res)
            history.append((delta, res.x))
            return res

        forces = [np.zeros(len(angles))]
        for delta in deltas[1:]:
            cut_increments(close, history[-1][0], float(delta))
            forces.append(term.moved(c0 - delta).plate_forces(history[-1][1]))
        out[key] = Confinement(float(pressure), angles, deltas, np.array(forces), radius,
                               stats.iterations - before)  # fmt: skip
    return out


def predict(reference: Confinement, angles, travel: float) -> np.ndarray:
    """The forces (N) on plates at ``angles`` (degrees), each moved by ``travel`` (mm)
    from first contact, that independent contacts predict: the particle slides along x
    by u until the forces balance, plate k indenting it by travel + n_k,x u, each
    contact's force f(delta) from the two-plate run ``reference`` (the packing's
    contact law, on the same mesh)."""
    normals = normals_of(angles)
    d, f2 = reference.indentation, reference.mean_force
    slope = (f2[-1] - f2[-2]) / (d[-1] - d[-2])

    def forces(u: float) -> np.ndarray:
        delta = travel + normals[:, 0] * u
        touching = delta > 0
        return np.where(touching, np.interp(delta, d, f2)
                        + slope * np.maximum(delta - d[-1], 0), 0.0)  # fmt: skip

    def balance(u: float) -> float:
        return float(forces(u) @ normals[:, 0])

    lo, hi = -2 * travel, 2 * travel  # the plates' x force grows as it slides to +x
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if balance(mid) > 0 else (mid, hi)
    return forces(0.5 * (lo + hi))


#: The smooth part of the angular compliance keeps the modes cos(m phi), m in MODES (m = 1
#: is a rigid translation, solved for by the balance).
MODES = (0, 2, 3, 4)


@dataclass(frozen=True)
class AngularCompliance:
    """A particle's contacts as one linear (secant) elastic body: plate k at angle
    theta_k indents it by delta_k = c F_k + sum_j G(theta_k - theta_j) F_j + n_k . u,
    with c the local compliance of a contact (its flattening, which no other contact
    feels), G(phi) = sum_m g_m cos(m phi) over :data:`MODES` the ring's (the ovalising
    a contact drives, and the bulging it causes elsewhere) and u the particle's
    translation. Fitted at each indentation on the sets of 2 to 6 plates at equal angles,
    for which delta / F = c + n sum_{m = 0 mod n} g_m. pressure MPa; indentation (D,) mm;
    local (D,) and modes (D, len(MODES)) mm/N, secants at each indentation."""

    pressure: float
    indentation: np.ndarray
    local: np.ndarray
    modes: np.ndarray

    def forces(self, angles, travel: float) -> np.ndarray:
        """The forces (N) on plates at ``angles`` (degrees) each moved by ``travel`` (mm)
        from first contact: the linear system with the balance along x, the secants at
        the indentation ``travel`` (linear between the table's); a plate the solution
        pulls on (F < 0) leaves contact and the rest is solved again."""
        theta = np.radians(np.asarray(angles, dtype=float))
        d = self.indentation[1:]
        c = float(np.interp(travel, d, self.local[1:]))
        g = [float(np.interp(travel, d, self.modes[1:, i])) for i in range(len(MODES))]
        on = np.ones(len(theta), dtype=bool)
        while True:
            t = theta[on]
            phi = t[:, None] - t[None, :]
            k = c * np.eye(len(t)) + sum(gm * np.cos(m * phi) for m, gm in zip(MODES, g,
                                                                                 strict=True))
            nx = np.cos(t)
            system = np.block([[k, -nx[:, None]], [nx[None, :], np.zeros((1, 1))]])
            rhs = np.r_[np.full(len(t), travel), 0.0]
            f = np.linalg.solve(system, rhs)[:-1]
            if np.all(f >= 0) or on.sum() <= 2:
                out = np.zeros(len(theta))
                out[on] = np.maximum(f, 0.0)
                return out
            on[np.flatnonzero(on)[np.argmin(f)]] = False


def angular_compliance(result: dict) -> AngularCompliance:
    """Fit :class:`AngularCompliance` to a :func:`confine` result with the sets 2 to 6
    plates at equal angles (five sets: five unknowns c, g_0, g_2, g_3, g_4)."""
    ns = (2, 3, 4, 5, 6)
    if any(n not in result for n in ns):
        raise ValueError("angular_compliance: the result needs the sets 2, 3, 4, 5 and 6")
    a = np.array([[1.0] + [float(n) if m % n == 0 else 0.0 for m in MODES] for n in ns])
    delta = result[2].indentation
    local, modes = np.zeros(len(delta)), np.zeros((len(delta), len(MODES)))
    for i in range(1, len(delta)):
        s = np.array([delta[i] / result[n].mean_force[i] for n in ns])
        sol = np.linalg.solve(a, s)
        local[i], modes[i] = sol[0], sol[1:]
    return AngularCompliance(result[2].pressure, delta, local, modes)
