"""Fill (or extend) a design atlas: a space-filling sample of a particle type's ratios, each
design simulated with the default continuum reading, run on Dask.

By default the sweep runs on a local Dask cluster (one single-threaded worker process per
core); ``--scheduler ADDRESS`` runs the same sweep on an existing Dask cluster (start one
with ``dask scheduler`` and ``dask worker ADDRESS --nthreads 1`` on each machine, with this
package installed on every worker). Each design is cached (default: DIR.cache), so a
killed sweep resumes, and ``--n`` larger with the same ``--seed`` extends it.
``--adaptive M`` then adds M designs, a batch at a time, where the surrogate of the
results so far is least sure against the atlas's aims (:mod:`inflatables.design.adaptive`); the
picks depend only on the results, so a rerun of the same command takes them from the
cache and resumes. Writes
DIR/atlas.csv (one row per design and pressure: k in N/mm, k0/t in N/mm^2, k/k0, R in
mm, R/R0), DIR/outcomes.csv (one row per design: ok, limit, failed or infeasible, with
the reason) and DIR/sweep.json (what was swept, how, how long it took).
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import os
import sys
import time
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..design.adaptive import AIMS, select
from ..design.space import DEFAULT_BOUNDS, METHODS, DesignSpace, parse_bounds
from ..design.sweep import DEFAULT_PRESSURES_KPA, DesignSweep, atlas_rows, outcome_rows, run_sweep
from ..experiment.simulate import pressures_mpa
from ..models.continuum import ContinuumModel
from ..output.files import write_table
from ..output.folder import (
    OutputError,
    OutputWriteError,
    check_cache_folder,
    reserve,
    write_atomically,
)
from ..studies.runner import RESULTS_SCHEMA
from ..units import mpa_to_kpa
from ..version import __version__
from . import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
from .options import number

USAGE = "%(prog)s --particle I|II [--n N] [--scheduler ADDRESS] [options] --out DIR"
HELP = "fill or extend a design atlas: a sweep of particle designs on Dask"
#: The subfolder of a sweep's cache that keeps its surrogate fits (Surrogate.fit_cached)
#: and its adaptive candidate pool.
FITS = "fits"


def add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--particle", choices=("I", "II"), required=True, help="particle type")
    p.add_argument("--n", type=number(low=1, integer=True, what="the number of designs"),
                   default=16, help="designs in the sample (default 16)")  # fmt: skip
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running Dask scheduler (tcp://host:8786); default: a local "
                   "cluster on this machine's cores")  # fmt: skip
    p.add_argument("--workers", type=number(low=1, integer=True, what="workers"),
                   default=None, help="local cluster: worker processes (default: the cores)")
    p.add_argument("--bounds", default="", metavar="NAME=LO:HI,...",
                   help="bounds of the ratios, e.g. r_over_t=0:2,R_over_t=4:10 (defaults: "
                   + "; ".join(f"type {k}: " + ", ".join(f"{n}={lo:g}:{hi:g}"
                                                          for n, (lo, hi) in b.items())
                               for k, b in DEFAULT_BOUNDS.items()) + ")")  # fmt: skip
    p.add_argument("--thickness-mm", type=number("mm", low=0, low_open=True, what="t"),
                   default=2.0, help="the wall thickness t that sets the scale (mm)")
    p.add_argument("--pressures", default=None,
                   help="sweep pressures with a unit (default 0:1:5psi, 0 to 1 psi)")
    p.add_argument("--mesh-per-t", type=number(low=0.1, high=5, what="mesh size / t"),
                   default=1.0, help="mesh size as a multiple of t (default 1)")
    p.add_argument("--seed", type=int, default=0, help="the sample's seed")
    p.add_argument("--method", choices=METHODS, default="sobol", help="the sample's design")
    p.add_argument("--adaptive", type=number(low=0, integer=True, what="adaptive designs"),
                   default=0, metavar="M",
                   help="after the sample, M more designs where the surrogate is least sure "
                   "against the atlas's aims (inflatables.design.adaptive), in "
                   "batches")  # fmt: skip
    p.add_argument("--batch", type=number(low=1, integer=True, what="the batch"), default=16,
                   help="adaptive designs picked per round, before the surrogate is refitted "
                   "(default 16)")  # fmt: skip
    p.add_argument("--cache", default=None, help="cache folder (default: OUT.cache)")
    p.add_argument("--local", action="store_true",
                   help="run on a local process pool instead of Dask (same results)")
    p.add_argument("--cached-only", action="store_true",
                   help="compute nothing: write the atlas from the designs in the cache "
                   "(the others recorded as pending), e.g. while the sweep runs")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")


def _sweep(args: argparse.Namespace) -> DesignSweep:
    space = DesignSpace(args.particle, parse_bounds(args.bounds), args.thickness_mm)
    if args.pressures is None:
        pressures = DEFAULT_PRESSURES_KPA
    else:
        pressures = tuple(float(p) for p in mpa_to_kpa(pressures_mpa(args.pressures)))
        if pressures[0] != 0 or any(b <= a for a, b in zip(pressures[:-1], pressures[1:],
                                                             strict=True)):
            raise ValueError(f"--pressures {args.pressures}: must start at 0 and increase "
                             "(k/k0 needs k at p = 0)")  # fmt: skip
    return DesignSweep(space, args.n, ContinuumModel(), pressures, args.mesh_per_t, args.seed,
                 args.method)  # fmt: skip


def _fitted(sweep: DesignSweep, points, results, cache: Path):
    """The surrogate of the sweep's results so far (its fit kept in ``cache``/fits, so a
    resumed sweep re-derives its rounds without optimising again)."""
    from ..design.surrogate import Surrogate, design_quantities

    outcomes = outcome_rows(points, results)
    if sum(o in ("ok", "limit") for o in outcomes["outcome"]) < 3:
        raise ValueError("fewer than 3 designs have results: too few to fit a surrogate")
    data = design_quantities(points, results, sweep.space.names)
    return Surrogate(sweep.space.bounds, data["x"], data["values"]).fit_cached(cache / FITS)


def _pool(sweep: DesignSweep, cache: Path) -> np.ndarray:
    """The adaptive sampling's candidates (:meth:`DesignSpace.candidates`), kept in
    ``cache``/fits under a key of the space, the seed, the package version and the
    results schema: the feasibility check of 1024 type II points takes about 2 min."""
    space = sweep.space
    key = hashlib.sha256(json.dumps([space.kind, list(space.bounds.items()), space.thickness,
                                     sweep.seed + 1, __version__, RESULTS_SCHEMA]).encode())
    path = cache / FITS / f"pool-{key.hexdigest()[:24]}.npy"
    try:
        pool = np.load(path)
        if pool.ndim == 2 and pool.shape[1] == len(space.names):
            return pool
    except (OSError, ValueError):
        pass  # not there, or damaged: made again
    pool = space.candidates(seed=sweep.seed + 1)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = io.BytesIO()
    np.save(data, pool)
    write_atomically(path, data.getvalue())
    return pool


def _extend(
    sweep: DesignSweep, points, results, pool, m: int, cache: Path
) -> tuple[DesignSweep, dict]:
    """The sweep with ``m`` more designs from ``pool`` (ratios, (c, d)) where the
    surrogate of its results so far is least sure (:func:`inflatables.design.adaptive.select`),
    and what was picked. A pool point already in the sweep is not picked again."""
    surrogate = _fitted(sweep, points, results, cache)
    taken = {tuple(r) for r in sweep.extra}
    free = pool[np.array([tuple(r) not in taken for r in pool])]
    idx, scores = select(surrogate, free, m)
    rows = tuple(tuple(float(v) for v in free[i]) for i in idx)
    return replace(sweep, extra=sweep.extra + rows), {"designs": len(points), "scores": scores}


def _check_meshes(args: argparse.Namespace, sweep: DesignSweep, cases) -> None:
    """Refuse a mesh size no design can be meshed at; warn for one some designs cannot
    (those end ``failed``, with the reason, :func:`inflatables.studies.runner.run_case`)."""
    problems = [(c, c.mesh_problem()) for c in cases]
    refused = [(c, why) for c, why in problems if why is not None]
    if not refused:
        return
    mesh = sweep.mesh_per_t * sweep.space.thickness
    if len(refused) == len(cases):
        raise ValueError(
            f"--mesh-per-t {args.mesh_per_t:g}: no design can be meshed at {mesh:g} mm "
            f"({refused[0][0].label}: {refused[0][1]}); choose a smaller --mesh-per-t"
        )
    print(f"inflatables sweep: warning: --mesh-per-t {args.mesh_per_t:g}: {len(refused)} of "
          f"{len(cases)} designs cannot be meshed at {mesh:g} mm and will fail "
          f"({refused[0][0].label}: {refused[0][1]})", file=sys.stderr)  # fmt: skip


def _estimate(args: argparse.Namespace, cases, cache: Path) -> str:
    """What the sweep's sample will cost, said before it starts (the adaptive rounds
    come on top: each is ``--batch`` more designs)."""
    from ..experiment.estimates import compile_seconds, duration, estimate_case
    from ..studies.runner import in_cache

    cached = in_cache(cases, cache)
    todo = [c for c, done in zip(cases, cached, strict=True)
            if not done and c.mesh_problem() is None]  # fmt: skip
    workers = args.workers or os.cpu_count() or 1
    seconds = sum(estimate_case(c).seconds for c in todo) / min(workers, max(len(todo), 1))
    text = (f"sweep: {len(cases)} feasible designs, {sum(cached)} in the cache, {len(todo)} "
            f"to compute: about {duration(seconds)} on {workers} worker(s)")  # fmt: skip
    if args.adaptive:
        text += f", then up to {args.adaptive} adaptive designs in rounds of {args.batch}"
    compiling = compile_seconds(2)
    if compiling:
        text += (f"; each worker first compiles the kernels, about {duration(compiling)} (the "
                 "first run after installing)")  # fmt: skip
    return text + " (an estimate)"


def run(args: argparse.Namespace) -> int:
    prog = "inflatables sweep"
    start = time.perf_counter()
    try:
        sweep = _sweep(args)
        out = Path(args.out)
        cache = check_cache_folder(args.cache or out.with_name(out.name + ".cache"))
        cases = [c for c in sweep.cases() if c is not None]
        _check_meshes(args, sweep, cases)
        reservation = reserve(out, "sweep")
    except (ValueError, OutputError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not args.quiet:
        print(_estimate(args, cases, cache), file=sys.stderr)
    with reservation:
        from ..studies.runner import in_cache

        rounds: list[dict] = []
        seen: set[str] = set()
        cached = 0
        pool = None
        while True:
            new = [c for c in sweep.cases() if c is not None and c.key() not in seen]
            cached += sum(in_cache(new, cache))
            seen.update(c.key() for c in new)
            try:
                points, results = run_sweep(sweep, cache, args.scheduler, args.workers,
                                            progress=not args.quiet, local=args.local,
                                            cached_only=args.cached_only)  # fmt: skip
            except OSError as exc:  # a scheduler that cannot be reached
                print(f"{prog}: error: --scheduler {args.scheduler}: {exc}", file=sys.stderr)
                return EXIT_FAILED
            wanted = args.adaptive - len(sweep.extra)
            if wanted <= 0 or args.cached_only:
                break
            if pool is None:
                pool = _pool(sweep, cache)
            try:
                sweep, picked = _extend(sweep, points, results, pool, min(wanted, args.batch),
                                        cache)  # fmt: skip
            except ValueError as exc:  # too few designs with results to fit a surrogate
                print(f"{prog}: error: --adaptive: {exc}", file=sys.stderr)
                return EXIT_FAILED
            rounds.append(picked)
            if not args.quiet:
                print(f"adaptive round {len(rounds)}: {len(picked['scores'])} designs where "
                      f"the surrogate's std is {picked['scores'][0]:.2f} to "
                      f"{picked['scores'][-1]:.2f} times its aim", file=sys.stderr)  # fmt: skip
        outcomes = outcome_rows(points, results)
        counts = Counter(outcomes["outcome"])
        failures = Counter(
            r.split(":")[0][:60] for r, o in zip(outcomes["reason"], outcomes["outcome"],
                                                 strict=True) if o == "failed"
        )  # fmt: skip
        wall = time.perf_counter() - start
        feasible = sum(1 for r in results if r is not None)
        computed = 0 if args.cached_only else feasible - cached
        info = {
            "particle": args.particle,
            "bounds": sweep.space.bounds,
            "thickness_mm": sweep.space.thickness,
            "n": sweep.n,
            "seed": sweep.seed,
            "method": sweep.method,
            "pressures_kPa": list(sweep.pressures_kpa),
            "mesh_per_t": sweep.mesh_per_t,
            "adaptive": {"designs": [list(r) for r in sweep.extra], "batch": args.batch,
                         "aims": AIMS, "rounds": rounds},
            "model": sweep.model.describe(),
            "executor": args.scheduler or ("local processes" if args.local else
                                           "dask LocalCluster"),  # fmt: skip
            "outcomes": dict(counts),
            "computed": computed,
            "cached": cached,
            "failures_by_cause": dict(failures),
            "wall_time_s": wall,
            "version": __version__,
            "results_schema": RESULTS_SCHEMA,
        }

        atlas = atlas_rows(points, results)
        surrogate, errors = None, {}
        if sum(o in ("ok", "limit") for o in outcomes["outcome"]) >= 3:
            from ..design.surrogate import Surrogate, design_quantities

            data = design_quantities(points, results, sweep.space.names)
            surrogate = Surrogate(sweep.space.bounds, data["x"], data["values"], info)
            errors = surrogate.fit_cached(cache / FITS, folds=5).errors

        def write(tmp: Path) -> None:
            write_table(tmp / "atlas.csv", atlas)
            write_table(tmp / "outcomes.csv", outcomes)
            (tmp / "sweep.json").write_text(json.dumps(info, indent=2, default=str))
            if surrogate is not None:
                surrogate.save(tmp / "surrogate.json")
                rows = {"quantity": list(errors), **{k: [e[k] for e in errors.values()]
                        for k in ("rms", "max", "within_2_std", "designs")}}  # fmt: skip
                # the extra std at a design's last pressure held (Surrogate.near_limit)
                rows["near_limit_std"] = [surrogate.near_limit.get(q, "") for q in errors]
                write_table(tmp / "cross_validation.csv", rows)

        try:
            reservation.publish(write)
        except OutputWriteError as exc:
            print(f"{prog}: error: {exc}; the designs are cached in {cache}", file=sys.stderr)
            return EXIT_FAILED
    if not args.quiet:
        text = ", ".join(f"{counts[k]} {k}" for k in ("ok", "limit", "failed", "infeasible",
                                                      "pending") if k != "pending" or counts[k])
        print(f"wrote {out}/atlas.csv: {len(points)} designs ({text}) in {wall:.1f} s "
              f"({computed} computed, {cached} from the cache; "
              f"{60 * computed / max(wall, 1e-9):.1f} designs/min)")
    return EXIT_OK
