"""FIRE, the fast inertial relaxation engine (Bitzek et al., PRL 97, 170201 (2006)).

Velocity-Verlet molecular dynamics with unit node masses, in which the velocity is
mixed towards the force direction while the power F.v stays positive and zeroed when it
turns negative. Defaults are the paper's: N_min = 5, f_inc = 1.1, f_dec = 0.5,
alpha_start = 0.1, f_alpha = 0.99, dt_max = 10 dt_MD. The time scale comes from the
largest stiffness: dt_MD = 0.1 / omega_max with omega_max^2 the largest Hessian
eigenvalue at the start (power iteration), so the method needs no user time step.
With dt_max = 1/omega_max FIRE relaxed a compressed type I particle in 4,000 steps;
at 2/omega_max (velocity Verlet's stability limit) it reset continually and needed
more than 60,000.

The minimiser is an ``(init, step)`` pair over a frozen :class:`FireState`, as in
JAX-MD; :func:`fire_minimize` owns the loop and stops when every free node's force
magnitude is below ``force_tol``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..core.contracts import EnergyTerm
from .result import MinimizeResult, max_node_force, stop_reason

#: Largest travel of a node, in units of the body's size, before FIRE calls it a runaway.
RUNAWAY = 10.0


@dataclass(frozen=True)
class FireParams:
    n_min: int = 5
    f_inc: float = 1.1
    f_dec: float = 0.5
    alpha_start: float = 0.1
    f_alpha: float = 0.99
    dt_md: float | None = None  # None: 0.1 / omega_max
    dt_max_factor: float = 10.0


@dataclass(frozen=True, eq=False)
class FireState:
    x: np.ndarray
    v: np.ndarray
    force: np.ndarray
    energy: float
    dt: float
    alpha: float
    n_pos: int


def largest_eigenvalue(
    energy: EnergyTerm, x: np.ndarray, iterations: int = 30, seed: int = 0
) -> float:
    """Power-iteration estimate (x 1.05) of the Hessian's largest eigenvalue (N/mm)."""
    h = energy.hessian(x).tocsr()
    v = np.random.default_rng(seed).standard_normal(h.shape[0])
    lam = 0.0
    for _ in range(iterations):
        w = h @ v
        lam = float(np.linalg.norm(w))
        if lam == 0:
            break
        v = w / lam
    return 1.05 * lam


def fire_init(energy: EnergyTerm, x: np.ndarray, params: FireParams, fixed=None) -> FireState:
    e, g = energy.value_and_gradient(x)
    force = -g if fixed is None else np.where(fixed, 0.0, -g)
    dt = params.dt_md
    if dt is None:
        dt = 0.1 / float(np.sqrt(largest_eigenvalue(energy, x)))
    return FireState(x.copy(), np.zeros_like(x), force, e, dt, params.alpha_start, 0)


def fire_step(
    energy: EnergyTerm, state: FireState, params: FireParams, dt_max: float, fixed=None
) -> FireState:
    """One FIRE update (mixing, time-step control, then one velocity-Verlet step)."""
    v, f = state.v, state.force
    dt, alpha, n_pos = state.dt, state.alpha, state.n_pos
    power = float(np.vdot(f, v))
    if power > 0:
        fnorm = float(np.linalg.norm(f))
        v = (1 - alpha) * v + alpha * np.linalg.norm(v) / max(fnorm, 1e-300) * f
        if n_pos > params.n_min:
            dt = min(dt * params.f_inc, dt_max)
            alpha *= params.f_alpha
        n_pos += 1
    else:
        v = np.zeros_like(v)
        dt *= params.f_dec
        alpha = params.alpha_start
        n_pos = 0
    v = v + 0.5 * dt * f
    x = state.x + dt * v
    e, g = energy.value_and_gradient(x)
    force = -g if fixed is None else np.where(fixed, 0.0, -g)
    v = v + 0.5 * dt * force
    return FireState(x, v, force, e, dt, alpha, n_pos)


def fire_minimize(
    energy: EnergyTerm,
    x0: np.ndarray,
    force_tol: float,
    max_steps: int = 200_000,
    max_time: float = np.inf,
    params: FireParams = FireParams(),
    fixed: np.ndarray | None = None,
) -> MinimizeResult:
    """Minimise ``energy`` from ``x0`` with FIRE until max node force < ``force_tol`` (N).

    ``fixed`` is an optional (N, 3) boolean mask of DOFs held at their initial value.
    The result has ``converged=False`` if ``max_steps`` or ``max_time`` (s) ran out.
    """
    start = time.perf_counter()
    x0 = np.array(x0, dtype=float)
    state = fire_init(energy, x0, params, fixed)
    dt_max = params.dt_max_factor * state.dt
    steps, message = 0, "converged"
    fmax = max_node_force(state.force)
    # A runaway (an energy unbounded below, e.g. a pressure past a limit point) is
    # stopped before it overflows: no node may travel more than RUNAWAY x the body's size
    # (lengths in mm; a body smaller than 1 mm counts as 1 mm).
    size = float(np.ptp(x0, axis=0).max()) if x0.size else 0.0
    reach = RUNAWAY * max(size, 1.0)
    previous, diverged = state, False
    while fmax >= force_tol:
        reason = stop_reason(fmax, steps, max_steps, start, max_time, "max_steps")
        if reason:
            message = reason
            break
        state = fire_step(energy, state, params, dt_max, fixed)
        steps += 1
        fmax = max_node_force(state.force)
        travel = float(np.abs(state.x - x0).max())
        if not (np.isfinite(fmax) and np.isfinite(state.energy) and travel <= reach):
            message = (
                f"diverged after {steps} steps: "
                + ("a node travelled more than "
                   f"{RUNAWAY:g} x the body's size" if np.isfinite(travel) else "non-finite state")
                + " (an energy unbounded below: a pressure past a limit point?)"
            )  # fmt: skip
            state, fmax, diverged = previous, max_node_force(previous.force), True
            break
        previous = state
    return MinimizeResult(
        x=state.x,
        energy=state.energy,
        max_force=fmax,
        force_tol=force_tol,
        iterations=steps,
        converged=fmax < force_tol and not diverged,
        wall_time=time.perf_counter() - start,
        method="fire",
        message="converged" if fmax < force_tol and not diverged else message,
        stats={"dt_final": state.dt},
    )
