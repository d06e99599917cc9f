"""Design maps: the grids, the paper's finding on them, and the page in a real headless
browser (Chromium from Debian's packages; skipped where it is not installed)."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from inflatables.cli import main
from inflatables.design.atlas import load_atlas
from inflatables.design.maps import REFERENCE, map_grid, paper_particles

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def test_the_type_i_map_says_where_dk_dp_changes_sign_as_the_paper_does():
    """Type I at R/t = H/t = 5: k falls with p at r/t = 0 and rises at r/t = 2, with the
    sign changing between r/t = 0.3 and 1.2 (the paper: negative for r/t below about
    0.5-0.8)."""
    s = load_atlas("I")
    grid = map_grid(s, "I", "r_over_t", "R_over_t", n=26)
    mean, std = grid["values"]["dk"]
    row = int(np.argmin(np.abs(grid["b"] - REFERENCE["I"]["R_over_t"])))
    dk = mean[row]
    rt = grid["a"]
    assert dk[0] < 0 < dk[np.argmin(np.abs(rt - 2.0))]
    crossing = rt[np.flatnonzero(np.diff(np.sign(dk)))[0]]
    assert 0.3 <= crossing <= 1.2
    assert np.all(std[np.isfinite(std)] > 0)


def test_infeasible_ratios_are_blank_and_the_paper_particles_are_listed():
    s = load_atlas("II")
    grid = map_grid(s, "II", "r_over_t", "H_over_t", n=21)
    mean, _ = grid["values"]["k0"]
    assert (~grid["feasible"]).any() and np.isnan(mean[~grid["feasible"]]).all()
    assert np.isfinite(mean[grid["feasible"]]).all()
    labels = paper_particles("II")
    assert "A" in labels and "N" not in labels  # N, O, P are A scaled: one point


@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (apt-get install "
                    "chromium): the page is not checked in a browser")  # fmt: skip
def test_the_maps_page_loads_and_draws_every_map_in_chromium(tmp_path):
    out = tmp_path / "maps"
    assert main(["maps", "--particle", "I", "--grid", "15", "--quiet", "--out", str(out)]) == 0
    page = out / "maps.html"
    assert "cdn.plot.ly" not in page.read_text()[:20000]  # works offline: the JS embedded
    run = subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr",
         "--virtual-time-budget=20000", "--dump-dom", page.as_uri()],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    dom = run.stdout
    assert run.returncode == 0, run.stderr[-2000:]
    assert dom.count('class="plot-container plotly"') == 3  # one per pair of ratios
    assert dom.count('class="hm"') >= 3  # the heatmaps were drawn
    assert "r/t" in dom and "paper's particles" in dom
    assert "Uncaught" not in run.stderr, run.stderr[-2000:]
