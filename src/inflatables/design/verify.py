"""Design end to end (:func:`design`): search, verify the best candidates with the full
continuum model at their own t (compressed by the scaled protocol), and where a
verification misses the prediction (by more than twice the surrogate's standard
deviation, or a target the prediction met and the full model does not), add that design
to the surrogate's training data and search again, a few rounds.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..studies.result import CaseResult
from .atlas import atlas_model
from .problem import Candidate, Problem, scaled_protocol
from .search import search
from .space import DesignSpace
from .surrogate import Surrogate, design_row


def verification_case(problem: Problem, candidate: Candidate):
    """The full model's case of a candidate: its particle at its own t, the atlas's
    model, pressures (with the targets' own) and mesh (a multiple of t), compressed by
    the scaled protocol."""
    from ..studies.runner import Case

    info = problem.surrogate.info
    pressures = [float(p) for p in info.get("pressures_kPa", [0.0, *problem.pressures])]
    for target in problem.targets:  # the targets' own pressures, where the atlas has none
        at = target.pressure_kpa
        if at is not None and not np.isclose(pressures, at, rtol=1e-5).any():
            pressures.append(at)
    pressures.sort()
    space = DesignSpace(problem.kind, thickness=candidate.thickness)
    particle = space.particle(candidate.ratios)
    t = candidate.thickness
    return Case(particle, atlas_model(problem.surrogate), tuple(pressures),
                mesh_size=float(info.get("mesh_per_t", 1.0)) * t,
                protocol=scaled_protocol(t), label=f"candidate t = {t:.3g} mm")  # fmt: skip


def verified_values(problem: Problem, result: CaseResult) -> dict[str, float]:
    """Each target's quantity from a full-model result (NaN where it holds no result)."""
    out = {t.key: math.nan for t in problem.targets}
    if not result.ok:
        return out
    p, k, radius, t = result.pressures_kpa, result.stiffness, result.radius, result.thickness
    for target in problem.targets:
        q, at = target.quantity, target.pressure_kpa
        if at is None:
            j = 0
        else:
            i = np.flatnonzero(np.isclose(p, at, rtol=1e-5, atol=1e-12))
            if i.size == 0:
                continue  # not held
            j = int(i[0])
        measured = {"k0_N_per_mm": k[0], "k0_over_t_N_per_mm2": k[0] / t,
                    "k_over_k0": k[j] / k[0], "R_over_R0": radius[j] / radius[0],
                    "k_N_per_mm": k[j], "R_mm": radius[j]}  # fmt: skip
        if q not in measured:
            raise ValueError(f"quantity {q!r}: a verification does not measure it (add it to "
                             "verify.verified_values beside targets.QUANTITIES)")  # fmt: skip
        out[target.key] = float(measured[q])
    return out


def with_design(surrogate: Surrogate, ratios: dict[str, float],
                result: CaseResult) -> Surrogate:  # fmt: skip
    """The surrogate with one more training design (a verification's full-model result,
    its row by :func:`~inflatables.design.surrogate.design_row`), refitted with its
    hyperparameters and its near-limit calibration kept."""
    if not result.ok:
        return surrogate
    built = design_row(result)
    row = {q: built.get(q, math.nan) for q in surrogate.quantities}
    x = np.vstack([surrogate.x, [[ratios[n] for n in surrogate.names]]])
    values = {q: np.append(v, row[q]) for q, v in surrogate.values.items()}
    return Surrogate(dict(surrogate.bounds), x, values, dict(surrogate.info),
                     dict(surrogate.thetas), surrogate.recipe,
                     near_limit=dict(surrogate.near_limit))  # fmt: skip


@dataclass
class DesignResult:
    """The ranked candidates (last round's search, best first), every full-model run
    (``verifications``: candidate, round), the surrogate as refined, and the timings."""

    candidates: list[Candidate]
    verifications: list[Candidate]
    surrogate: Surrogate
    rounds: list[str]
    search_time_s: float
    verify_time_s: float
    reachable: bool  # whether the best candidate's prediction meets every target


def predicted_meets(problem: Problem, candidate: Candidate) -> bool:
    return all(t.met(candidate.predicted[t.key]) for t in problem.targets)


def design(problem: Problem, verify: int = 2, rounds: int = 3, n: int = 5,
           cache: Path | None = None, jobs: int = 1, seed: int = 0,
           progress: bool = False) -> DesignResult:  # fmt: skip
    """Search, verify the ``verify`` best with the full model, and where a verification
    misses the prediction (by more than twice the surrogate's std, or a target the
    prediction met and the full model does not), add it to the surrogate and search
    again, at most ``rounds`` rounds (module docstring)."""
    import tempfile

    from ..studies.runner import run_study

    log: list[str] = []
    verifications: list[Candidate] = []
    search_time = verify_time = 0.0
    candidates: list[Candidate] = []
    for round_ in range(1, max(rounds, 1) + 1):
        start = time.perf_counter()
        candidates = search(problem, n, seed, round_)
        search_time += time.perf_counter() - start
        if verify <= 0:
            log.append(f"round {round_}: searched the atlas ({len(candidates)} candidates); "
                       "not verified")  # fmt: skip
            break
        start = time.perf_counter()
        chosen = candidates[:verify]
        cases = [verification_case(problem, c) for c in chosen]
        with tempfile.TemporaryDirectory() as scratch:
            results = run_study(cases, Path(cache or scratch), jobs=jobs, progress=progress)
        verify_time += time.perf_counter() - start
        missed = []
        for c, result in zip(chosen, results, strict=True):
            c.verification = result
            c.verified = verified_values(problem, result)
            verifications.append(c)
            # a miss: off by more than 2 std (a NaN: not held), or a prediction that met a
            # target the full model does not
            off = [t.key for t in problem.targets
                   if not abs(c.verified[t.key] - c.predicted[t.key])
                   <= 2 * c.predicted_std[t.key]
                   or (t.met(c.predicted[t.key]) and not t.met(c.verified[t.key]))]
            if off:
                missed.append((c, off))
        met = sum(all(t.met(c.verified[t.key]) for t in problem.targets) for c in chosen)
        log.append(f"round {round_}: verified {len(chosen)} candidates with the full model "
                   f"({met} meet the targets); {len(missed)} missed the surrogate's "
                   "prediction (by more than 2 std, or a target it said was met)"
                   + (" on " + "; ".join(", ".join(o) for _, o in missed) if missed else ""))
        if not missed or round_ == rounds:
            break
        for c, _ in missed:
            assert c.verification is not None
            problem.surrogate = with_design(problem.surrogate, c.ratios, c.verification)
        log.append(f"round {round_}: added {len(missed)} verified designs to the surrogate "
                   f"({len(problem.surrogate.x)} designs) and searched again")
    done = {(tuple(c.ratios.values()), c.thickness): c for c in verifications}
    for c in candidates:  # a candidate verified in an earlier round keeps its verification
        seen = done.get((tuple(c.ratios.values()), c.thickness))
        if seen is not None and not c.verified:
            c.verified, c.verification = seen.verified, seen.verification
    reachable = bool(candidates) and predicted_meets(problem, candidates[0])
    return DesignResult(candidates, verifications, problem.surrogate, log, search_time,
                        verify_time, reachable)  # fmt: skip
