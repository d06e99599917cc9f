"""Three designs from targets (issue 14): stiffening, softening, and "grows 10% but k stays
within 5%", each searched on the shipped atlas and its two best verified with the full
model. Prints each command's wall time without verification (a fresh process: imports,
atlas loading and the search) and with it, the best candidates with the surrogate's
prediction and the full model's value, and the time of each verification (one curve).

    .venv/bin/python benchmarks/design_examples.py [--verify 2] [--only NAME]
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DESIGNS = {
    "stiffening (type II, the issue's example)": [
        "--particle", "II", "--target", "k_over_k0@1psi=1.3+-0.03",
        "--target", "R_over_R0@1psi>=1.08", "--target", "k0_N_per_mm=0.1:0.2",
        "--fix", "R=20,H=10"],
    "softening (type I)": [
        "--particle", "I", "--target", "k_over_k0@1psi=0.7+-0.03",
        "--target", "k0_N_per_mm=0.05:0.15"],
    "grows 10%, k within 5% (type I)": [
        "--particle", "I", "--target", "R_over_R0@1psi>=1.1",
        "--target", "k_over_k0@0.5psi=1+-0.05", "--target", "k_over_k0@1psi=1+-0.05"],
}  # fmt: skip


def _run(args: list[str]) -> tuple[float, str]:
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "inflatables.cli", "design", *args],
                          capture_output=True, text=True)  # fmt: skip
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"design {' '.join(args)} failed:\n{done.stderr}")
    return wall, done.stdout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--verify", type=int, default=2)
    parser.add_argument("--only", default=None, help="a word of one design's name")
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args()
    for name, targets in DESIGNS.items():
        if args.only and args.only not in name:
            continue
        with tempfile.TemporaryDirectory() as tmp:
            fast, _ = _run([*targets, "--verify", "0", "--quiet", "--out", f"{tmp}/fast"])
            out = Path(tmp) / "verified"
            wall, text = _run([*targets, "--verify", str(args.verify), "--jobs",
                               str(args.jobs), "--out", str(out)])  # fmt: skip
            rows = list(csv.DictReader((out / "candidates.csv").open()))
        print(f"== {name}: {' '.join(targets)}")
        print(f"   without verification {fast:.1f} s (fresh process); with {args.verify} "
              f"verified {wall:.1f} s")
        for line in text.splitlines():
            if line.startswith("round"):
                print(f"   {line}")
        for r in rows[: args.verify]:
            lengths = ", ".join(f"{k[:-3]} {float(r[k]):.3g}" for k in
                                ("t_mm", "R_mm", "H_mm", "r_mm", "Ra_mm") if k in r)
            print(f"   #{r['rank']} ({lengths} mm): meets the targets: {r['meets_targets']}; "
                  f"verification {float(r['verification_s'] or 'nan'):.1f} s")
            for key in r:
                if key.startswith("predicted:"):
                    q = key.split(":", 1)[1]
                    print(f"      {q:28s} predicted {float(r[key]):.4g} +- "
                          f"{float(r['predicted_std:' + q]):.2g}, full model "
                          f"{float(r['verified:' + q] or 'nan'):.4g}")  # fmt: skip


if __name__ == "__main__":
    main()
