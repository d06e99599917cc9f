"""What the commands that run many cases share (``study``, ``reproduce``): the options
for running, the cache beside the output folder, and the report of failed cases."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_run_args(p: argparse.ArgumentParser) -> None:
    """--jobs, --cache, --retry-failed, --out, --quiet."""
    p.add_argument("--jobs", type=int, default=1, help="cases run in parallel (default 1)")
    p.add_argument("--cache", default=None, help="cache folder (default: OUT.cache)")
    p.add_argument(
        "--retry-failed",
        action="store_true",
        help="recompute the cases cached as failures (the results stay cached)",
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar or table")


def run_cases(prog: str, cases, args: argparse.Namespace, out: Path):
    """Run ``cases`` through the cache (default OUT.cache); returns (results, cached,
    cache), ``cached[i]`` telling whether case i came from the cache, or None after
    printing an unexpected error (the finished cases stay cached)."""
    from ..study import in_cache, run_study

    cache = Path(args.cache) if args.cache else out.with_name(out.name + ".cache")
    cached = in_cache(cases, cache, args.retry_failed)
    try:
        results = run_study(
            cases, cache, jobs=args.jobs, progress=not args.quiet, retry_failed=args.retry_failed
        )
    except Exception as exc:  # an unexpected error: report it, keep the finished cases
        print(f"{prog}: error: {exc}; finished cases are cached in {cache}", file=sys.stderr)
        return None
    return results, cached, cache


def report_failures(prog: str, failed: list[dict], total: int, where: str) -> None:
    """Name every case without a result on stderr (``where``: the file that lists them)."""
    print(f"{prog}: {len(failed)} of {total} cases gave no result (listed in {where}):",
          file=sys.stderr)  # fmt: skip
    for r in failed:
        print(f"  {r['label']}: {r['failed'][:300]}", file=sys.stderr)
