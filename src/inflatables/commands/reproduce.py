"""The paper's type I study (Figs. 4-6), the short name of ``inflatables study
type-i-paper``: the neo-Hookean model for r/t = 0, 0.5, 1, 2 (and the package's default
Yeoh reading), the scaling test at r/t = 2 with t = 1 to 4 mm, the lambda_1 - 1
cross-sections and top-1% strains at 6.89 kPa, and the spring network with a = 1, 0.33, 0
and N_r mesh realisations. Writes report.html, results.csv, curves.csv, cases.csv,
failed.csv, the figures and, with --experiments PATH, agreement.csv.
"""

from __future__ import annotations

import argparse

from ..studies.registry import STUDIES
from .study import add_run_args, run_named

USAGE = "%(prog)s [options] --out DIR  (see --help)"
HELP = "run the paper's type I study (Figs. 4-6) and write report.html"


def add_args(p: argparse.ArgumentParser) -> None:
    add_run_args(p)


def run(args: argparse.Namespace) -> int:
    return run_named(STUDIES["type-i-paper"], args, "inflatables reproduce")
