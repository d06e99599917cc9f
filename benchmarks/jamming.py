"""Jamming of frictionless bidisperse discs on LAMMPS, against O'Hern, Silbert, Liu and
Nagel, PRE 68, 011306 (2003): a 50:50 mixture of diameters 1 and 1.4 with harmonic
repulsion jams at phi_J = 0.842 (their infinite-size value; finite N jams lower and
spreads), and above it p ~ dphi, G/B ~ dphi^0.5, z - z_iso ~ dphi^0.5 (z_iso = 4).

    .venv/bin/python benchmarks/jamming.py [--quick] [--n 256,512,1024] [--seeds 8]
        [--out results/jamming]

Per N and seed: :func:`inflatables.packing.jamming.find_jamming` (random discs at
phi = 0.80, affine compression / decompression steps with FIRE, bisection to 1e-5),
then :func:`~inflatables.packing.jamming.above_jamming` at dphi = 1e-4 ... 3e-2. The
exponents are fitted to the means over seeds (G is negative for some finite packings,
unstable to shear as prepared: Dagois-Bohy et al., PRL 109, 095703, 2012; means are
what O'Hern et al. report). ``--quick``: N = 256 and 6 seeds (about 1 min on 2 cores).
Its last line is ``phi_J = X +- Y`` (mean and standard deviation over every packing);
the exponents' errors are bootstrap standard errors over the seeds.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from inflatables.packing.discs import bidisperse
from inflatables.packing.jamming import Z_ISO, above_jamming, exponent, find_jamming

DPHIS = np.logspace(-4, -1.5, 6)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="N = 256, 6 seeds")
    parser.add_argument("--n", default="256,512,1024", help="system sizes")
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--out", default="results/jamming", help="folder for the plot")
    args = parser.parse_args()
    sizes = [256] if args.quick else [int(v) for v in args.n.split(",")]
    seeds = range(6 if args.quick else args.seeds)
    started = time.perf_counter()
    table: dict[int, dict] = {}
    every = []
    for n in sizes:
        phis, responses = [], []
        t0 = time.perf_counter()
        for seed in seeds:
            jammed = find_jamming(bidisperse(n, 0.80, 1.4, seed))
            phis.append(jammed.phi)
            responses.append(above_jamming(jammed, DPHIS))
        mean = _means(responses, np.arange(len(responses)))
        table[n] = {"phi": np.array(phis), **mean}
        every += phis
        fit = _fits(mean)
        err = _bootstrap(responses)
        print(f"N = {n:5d}: phi_J = {np.mean(phis):.4f} +- {np.std(phis):.4f} over "
              f"{len(phis)} seeds ({time.perf_counter() - t0:.0f} s); exponents p "
              f"{fit['p']:.2f} +- {err['p']:.2f} (1), G/B {fit['G/B']:.2f} +- {err['G/B']:.2f} "
              f"(0.5), z - 4 {fit['z']:.2f} +- {err['z']:.2f} (0.5)")  # fmt: skip
        print("  dphi      p          B        G        z      jammed (means over those)")
        for k, dphi in enumerate(DPHIS):
            print(f"  {dphi:.2e}  {mean['pressure'][k]:.3e}  {mean['bulk_modulus'][k]:.4f}  "
                  f"{mean['shear_modulus'][k]:+.5f}  {mean['z'][k]:.3f}  "
                  f"{mean['held'][k]}/{len(phis)}")  # fmt: skip
    _plot(table, Path(args.out))
    print(f"total {time.perf_counter() - started:.0f} s; plot {Path(args.out) / 'jamming.png'}")
    print(f"phi_J = {np.mean(every):.4f} +- {np.std(every):.4f}")


def _means(responses: list, seeds: np.ndarray) -> dict:
    """Means over the packings of ``seeds`` (indices, repeats allowed) jammed at each
    dphi (a relaxation near phi_J can rearrange one into an unjammed state: its own
    phi_J moved; counted apart in ``held``)."""
    picked = [responses[s] for s in seeds]
    held = np.array([[r.jammed for r in rs] for rs in picked])
    out = {key: np.array([np.mean([getattr(rs[k], key) for rs, h in
                                   zip(picked, held[:, k], strict=True) if h] or [np.nan])
                          for k in range(len(DPHIS))])
           for key in ("pressure", "bulk_modulus", "shear_modulus", "z")}  # fmt: skip
    out["held"] = held.sum(axis=0)
    return out


def _bootstrap(responses: list, draws: int = 400) -> dict:
    """The exponents' standard errors: their spread over ``draws`` resamplings of the
    seeds with replacement."""
    rng = np.random.default_rng(0)
    fits = []
    for _ in range(draws):
        mean = _means(responses, rng.integers(0, len(responses), len(responses)))
        g_over_b = mean["shear_modulus"] / mean["bulk_modulus"]
        finite = all(np.all(np.isfinite(mean[k])) for k in ("pressure", "bulk_modulus", "z"))
        if finite and np.sum(g_over_b > 0) >= 2:
            fits.append(_fits(mean))
    return {key: float(np.std([f[key] for f in fits])) for key in ("p", "G/B", "z")}


def _fits(mean: dict) -> dict:
    g_over_b = mean["shear_modulus"] / mean["bulk_modulus"]
    positive = g_over_b > 0
    return {"p": exponent(DPHIS, mean["pressure"]),
            "G/B": exponent(DPHIS[positive], g_over_b[positive]),
            "z": exponent(DPHIS, mean["z"] - Z_ISO)}  # fmt: skip


def _plot(table: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
    for n, row in table.items():
        g_over_b = row["shear_modulus"] / row["bulk_modulus"]
        axes[0].loglog(DPHIS, row["pressure"], "o-", label=f"N = {n}")
        ok = g_over_b > 0
        axes[1].loglog(DPHIS[ok], g_over_b[ok], "o-", label=f"N = {n}")
        axes[2].loglog(DPHIS, row["z"] - Z_ISO, "o-", label=f"N = {n}")
    for ax, slope, name in zip(axes, (1.0, 0.5, 0.5), ("p (eps / d^2)", "G / B", "z - z_iso"),
                               strict=True):  # fmt: skip
        ref = DPHIS[[0, -1]]
        ax.loglog(ref, 0.5 * (ref / ref[0]) ** slope * ax.get_lines()[0].get_ydata()[0], "k--",
                  lw=1, label=f"slope {slope:g}")  # fmt: skip
        ax.set_xlabel("phi - phi_J")
        ax.set_ylabel(name)
        ax.legend(fontsize=7)
    fig.suptitle("frictionless bidisperse discs (1 : 1.4), harmonic; O'Hern et al. 2003")
    fig.tight_layout()
    fig.savefig(out / "jamming.png", dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
