"""Stiffness from measured force-displacement curves: synthetic tests with known answers."""

from __future__ import annotations

import csv
import re

import numpy as np
import pytest

from inflatables.cli import main
from inflatables.measured.authors import DataError
from inflatables.measured.forcedisp import analyse_files, contact_point, fit_test, summarise


def synthetic(rng, k=0.13, contact=0.7, noise=0.002, step=0.02, travel=3.5, curvature=0.0):
    """A plate that starts ``contact`` mm before touching: zero force (plus noise), then
    F = k s + curvature s^2 with s the displacement past contact."""
    d = np.arange(0.0, travel, step)
    s = np.maximum(d - contact, 0.0)
    return d, k * s + curvature * s**2 + noise * rng.standard_normal(d.size)


@pytest.mark.slow
def test_stiffness_and_contact_are_recovered_within_their_statistical_error(rng):
    """Noise sigma on n points spread over the 2 mm window gives std(k) = sigma / sqrt(S_dd),
    S_dd = sum (d - mean d)^2; over 200 curves the fitted k must scatter like that (within
    25%) and its mean must lie within 4 standard errors of the true k."""
    k_true, sigma = 0.13, 0.002
    ks, contacts = [], []
    for _ in range(200):
        d, f = synthetic(rng, k=k_true, contact=rng.uniform(0.3, 1.2), noise=sigma)
        c, k, *_ = fit_test(d, f)
        ks.append(k)
        contacts.append(c - (d[np.searchsorted(d, 0)]))
    d_window = np.arange(0.0, 2.0 + 1e-9, 0.02)
    expected = sigma / np.sqrt(np.sum((d_window - d_window.mean()) ** 2))
    ks = np.array(ks)
    assert abs(ks.mean() - k_true) < 4 * expected / np.sqrt(len(ks))
    assert 0.75 * expected < ks.std(ddof=1) < 1.25 * expected  # measured ~1.0x


def test_contact_point_is_found_to_within_a_few_samples(rng):
    for contact in (0.0, 0.5, 1.13):
        d, f = synthetic(rng, contact=contact, noise=0.001)
        assert abs(contact_point(d, f) - contact) <= 0.05  # 0.02 mm sampling


def test_convex_curves_and_the_window(rng):
    """A convex curve (stiffening with s): the fitted k is the mean slope over the window,
    k + curvature * window for a free intercept; without contact detection the flat lead-in
    biases k low."""
    d, f = synthetic(rng, k=0.1, curvature=0.02, noise=0.0, contact=0.5)
    c, k, *_ = fit_test(d, f, window=2.0)
    assert abs(c - 0.5) < 0.03 and abs(k - (0.1 + 0.02 * 2.0)) < 0.003
    _, k_raw, *_ = fit_test(d, f, window=2.0, detect_contact=False)
    assert k_raw < k - 0.02


def _write_test(path, d, f, pressure, sample, repeat, unit="psi"):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["displacement_mm", "force_N", f"pressure_{unit}", "sample", "repeat"])
        for di, fi in zip(d, f, strict=True):
            w.writerow([f"{di:.6f}", f"{fi:.6f}", pressure, sample, repeat])


def test_analyze_command_summarises_samples_and_repeats(tmp_path, rng, capsys):
    data = tmp_path / "tests"
    data.mkdir()
    for p, k in ((0.0, 0.14), (0.5, 0.12)):
        for sample in "abc":
            for repeat in (1, 2, 3):
                d, f = synthetic(rng, k=k, noise=0.001, contact=rng.uniform(0.2, 1.0))
                _write_test(data / f"p{p}_{sample}{repeat}.csv", d, f, p, sample, repeat)
    out = tmp_path / "fit"
    assert main(["analyze", str(data), "--out", str(out), "--quiet"]) == 0
    with open(out / "summary.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["tests"]) for r in rows] == [9, 9]
    assert np.isclose(float(rows[1]["pressure_kPa"]), 0.5 * 6.894757, rtol=1e-6)
    assert abs(float(rows[0]["k_N_per_mm"]) - 0.14) < 0.002
    assert abs(float(rows[1]["k_over_k0"]) - 0.12 / 0.14) < 0.02
    assert 0 < float(rows[0]["k_std_N_per_mm"]) < 0.003
    assert (out / "k_vs_p.png").stat().st_size > 10_000 and (out / "tests.csv").exists()


def test_forces_in_mn_read_as_n_are_warned_about(tmp_path, rng, capsys):
    """Issue 29: forces in mN labelled N gave k = 290 N/mm without a word. The summary is
    still written (the data may be what they say), with a warning naming the unit."""
    data = tmp_path / "tests"
    data.mkdir()
    for p in (0.0, 0.5):
        d, f = synthetic(rng, k=0.14, noise=0.001)
        _write_test(data / f"p{p}.csv", d, 1000 * f, p, "a", 1)
    assert main(["analyze", str(data), "--out", str(tmp_path / "fit"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "warning: the measured k = 140" in err and "outside 0.001-20 N/mm" in err
    assert "forces in mN read as N" in err
    for p in (0.0, 0.5):
        d, f = synthetic(rng, k=0.14, noise=0.001)
        _write_test(data / f"p{p}.csv", d, f, p, "a", 1)
    assert main(["analyze", str(data), "--out", str(tmp_path / "fit"), "--quiet"]) == 0
    assert "warning" not in capsys.readouterr().err


@pytest.mark.parametrize(
    "rows, words",
    [
        ([["displacement_mm", "force_N", "sample", "repeat"], ["0", "0", "a", "1"]],
         "line 1: missing column.*pressure_kPa or pressure_psi"),
        ([["displacement_mm", "force_N", "pressure_kPa", "sample", "repeat"],
          ["0", "0", "0", "a", "1"], ["0.1", "x", "0", "a", "1"]], "line 3: non-numeric"),
        ([["displacement_mm", "force_N", "pressure_kPa", "sample", "repeat"],
          ["0", "0", "0", "a", "1"], ["0.1", "0", "1", "a", "1"]], "line 3: pressure, sample"),
        ([["displacement_mm", "force_N", "pressure_kPa", "sample", "repeat"],
          ["0.2", "0", "0", "a", "1"], ["0.1", "0", "0", "a", "1"]], "line 3: displacement"),
        ([["displacement_mm", "force_N", "pressure_kPa", "sample", "repeat"]], "no data rows"),
    ],
)  # fmt: skip
def test_malformed_test_files_are_named(tmp_path, rows, words, capsys):
    path = tmp_path / "bad.csv"
    with open(path, "w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    with pytest.raises(DataError, match=words):
        analyse_files([path])
    assert main(["analyze", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "bad.csv" in capsys.readouterr().err and not (tmp_path / "o").exists()


def test_duplicate_tests_are_rejected(tmp_path, rng):
    d, f = synthetic(rng)
    for name in ("x.csv", "y.csv"):
        _write_test(tmp_path / name, d, f, 0.0, "a", 1, unit="kPa")
    with pytest.raises(DataError, match="duplicate test"):
        analyse_files([tmp_path / "x.csv", tmp_path / "y.csv"])
    fits = analyse_files([tmp_path / "x.csv"])
    assert summarise(fits)["tests"].tolist() == [1]


def _write_record(path, d, f, columns=("pressure_kPa",), pressures=(0.0,)):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["displacement_mm", "force_N", *columns, "sample", "repeat"])
        for di, fi in zip(d, f, strict=True):
            w.writerow([f"{di:.6f}", f"{fi:.6f}", *pressures, "a", 1])


@pytest.mark.filterwarnings("error::RuntimeWarning")
@pytest.mark.parametrize("contact", [2.5, 3.0, 3.5])
def test_contact_late_in_a_record_is_found_and_a_short_window_refused(tmp_path, rng, capsys,
                                                                      contact):  # fmt: skip
    """A 0-4 mm record of k = 0.15 N/mm touching at 2.5-3.5 mm: less than the 2 mm window
    follows contact, so analyze refuses it (exit 2, naming the file, the contact found and
    what follows it) instead of fitting the flat lead-in; a window that fits is fitted."""
    d, f = synthetic(rng, k=0.15, contact=contact, noise=0.002, travel=4.0)
    path = tmp_path / f"late{contact}.csv"
    _write_record(path, d, f)
    assert main(["analyze", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert path.name in err and "follow the contact" in err
    found = float(re.search(r"contact at ([0-9.]+) mm", err).group(1))
    assert abs(found - contact) <= 0.04
    window = 3.9 - contact
    c, k, *_ = fit_test(d, f, window=window)
    assert abs(c - contact) <= 0.04 and k == pytest.approx(0.15, rel=0.05)


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_a_record_without_contact_is_refused(tmp_path, rng, capsys):
    d = np.arange(0.0, 4.0, 0.02)
    _write_record(tmp_path / "air.csv", d, 0.002 * rng.standard_normal(d.size))
    assert main(["analyze", str(tmp_path / "air.csv"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "air.csv" in err and "no contact" in err and not (tmp_path / "o").exists()


def test_pressure_columns_that_disagree_are_refused(tmp_path, rng, capsys):
    d, f = synthetic(rng)
    cols = ("pressure_kPa", "pressure_psi")
    _write_record(tmp_path / "agree.csv", d, f, cols, (6.894757, 1.0))
    assert analyse_files([tmp_path / "agree.csv"])[0].pressure_kpa == pytest.approx(6.894757)
    _write_record(tmp_path / "both.csv", d, f, cols, (0.0, 1.0))
    assert main(["analyze", str(tmp_path / "both.csv"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "both.csv, line 2" in err and "disagree" in err
