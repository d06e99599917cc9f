"""``inflatables packing``: a compressed packing of our particles on LAMMPS, its files,
the same answer over two MPI ranks, and bad input refused before anything runs."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from inflatables.cli import main
from inflatables.packing.engine import INSTALL, available

needs_lammps = pytest.mark.skipif(not available(), reason=f"LAMMPS is not installed: {INSTALL}")


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.slow
@needs_lammps
def test_a_compressed_packing_jams_and_writes_its_files(tmp_path, capsys):
    """30 type I particles (springs law, 0.5 psi, 1 : 1.4) compressed from phi 0.80 to
    0.90 in 4 steps: the pressure rises from zero once jammed, the contacts' forces
    balance the pressure (the virial: p = sum r_ij f_ij / (2 A), to 1%), and the same
    run on two MPI ranks gives the same response (1e-6)."""
    out = tmp_path / "packing"
    args = ["packing", "--n", "30", "--pressures", "0.5psi", "--steps", "4", "--out"]
    assert main([*args, str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"response.csv", "packing.csv", "contacts.csv", "packing.png", "compression.gif",
            "in.packing", "packing.data", "contacts.table", "law.json"} <= names
    response = _rows(out / "response.csv")
    p = np.array([float(r["pressure_N_per_mm"]) for r in response])
    assert abs(p[0]) < 1e-9 and p[-1] > 1e-4 and np.all(np.diff(p) >= -1e-9)
    particles = _rows(out / "packing.csv")
    contacts = _rows(out / "contacts.csv")
    x = np.array([[float(r["x_mm"]), float(r["y_mm"])] for r in particles])
    radius = np.array([float(r["radius_mm"]) for r in particles])
    phi = float(response[-1]["phi"])
    box = np.sqrt(np.pi * np.sum(radius**2) / phi)
    virial = 0.0
    for c in contacts:
        i, j = int(c["i"]), int(c["j"])
        dr = x[j] - x[i]
        dr -= np.round(dr / box) * box
        virial += np.linalg.norm(dr) * float(c["force_N"])
    assert virial / (2 * box**2) == pytest.approx(p[-1], rel=0.01)
    # the same on two MPI ranks (the contact law now comes from the cache)
    two = tmp_path / "packing2"
    assert main([*args, str(two), "--mpi", "2", "--cache", str(out) + ".cache"]) == 0
    p2 = np.array([float(r["pressure_N_per_mm"]) for r in _rows(two / "response.csv")])
    assert np.allclose(p2, p, rtol=1e-6, atol=1e-12)


@needs_lammps
def test_bad_packing_input_is_refused_naming_the_option(tmp_path, capsys):
    pattern = tmp_path / "pattern.csv"
    pattern.write_text("particle,pressure_kPa\n0,1\n")
    for bad, flag in ((["--phi", "0.9:0.8"], "--phi"), (["--friction", "11"], "--friction"),
                      (["--pattern", str(pattern)], "--pattern"),
                      (["--pressures", "0,1psi"], "--pressures"),
                      (["--inflate-to", "1psi"], "--inflate-to"),
                      (["--protocol", "jam", "--phi", "0.8:0.9"], "--phi"),
                      (["--protocol", "inflate"], "--protocol inflate")):  # fmt: skip
        out = tmp_path / "bad"
        assert main(["packing", "--n", "4", *bad, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert flag in err and "allowed" in err or "one pressure" in err, err
        assert not out.exists()


@pytest.mark.slow
@needs_lammps
def test_inflating_a_packing_raises_its_pressure_and_jamming_by_inflation(tmp_path):
    """Inflate: 30 particles compressed to phi 0.88 at 0 kPa, then taken to 0.5 psi at
    that box: the particles grow (phi with their radii rises) and the pressure with them.
    Jam: the box fixed at phi 0.81, every particle raised to 1 psi: unjammed (p = 0) at
    the start, jammed (p > 0) at the end."""
    out = tmp_path / "inflate"
    assert main(["packing", "--n", "30", "--protocol", "inflate", "--phi", "0.80:0.88",
                 "--steps", "2", "--inflate-to", "0.5psi", "--stages", "2", "--out",
                 str(out), "--quiet"]) == 0  # fmt: skip
    rows = _rows(out / "response.csv")
    t = np.array([float(r["inflation_t"]) for r in rows])
    phi = np.array([float(r["phi"]) for r in rows])
    p = np.array([float(r["pressure_N_per_mm"]) for r in rows])
    assert list(t) == [0, 0, 0, 0.5, 1.0] and np.all(np.diff(phi[2:]) > 0)
    assert p[-1] > p[2] > 0
    jam = tmp_path / "jam"
    assert main(["packing", "--n", "30", "--protocol", "jam", "--phi", "0.81",
                 "--inflate-to", "1psi", "--stages", "3", "--out", str(jam), "--quiet",
                 "--cache", str(out) + ".cache"]) == 0  # fmt: skip
    p = np.array([float(r["pressure_N_per_mm"]) for r in _rows(jam / "response.csv")])
    assert abs(p[0]) < 1e-9 and p[-1] > 1e-6


@pytest.mark.slow
@needs_lammps
def test_an_ensemble_over_seeds_on_dask_gives_means_and_standard_errors(tmp_path, capsys):
    """Three seeds on a local Dask cluster: the first seed's files are the single run's
    (the same response to 1e-9), the others' in seeds/seed_<s>/, and ensemble.csv is
    their mean and standard error (std / sqrt(3)) per step."""
    args = ["packing", "--n", "30", "--pressures", "0.5psi", "--steps", "3"]
    single = tmp_path / "single"
    assert main([*args, "--out", str(single)]) == 0
    out = tmp_path / "ensemble"
    cache = str(single) + ".cache"
    assert main([*args, "--seeds", "3", "--workers", "2", "--cache", cache,
                 "--out", str(out)]) == 0  # fmt: skip
    assert "3 seeds (0..2)" in capsys.readouterr().out
    first = np.array([float(r["pressure_N_per_mm"]) for r in _rows(out / "response.csv")])
    alone = np.array([float(r["pressure_N_per_mm"]) for r in _rows(single / "response.csv")])
    assert np.allclose(first, alone, rtol=1e-9, atol=1e-15)
    seeds = [first] + [np.loadtxt(out / "seeds" / f"seed_{s}" / "response.txt", skiprows=1,
                                  ndmin=2)[:, 3] for s in (1, 2)]  # fmt: skip
    assert not np.allclose(seeds[1], seeds[0])  # independent starts
    rows = _rows(out / "ensemble.csv")
    height = 10.0  # mm, the default type I particle
    mean = np.array([float(r["stress_kPa_mean"]) for r in rows]) * height / 1e3
    error = np.array([float(r["stress_kPa_error"]) for r in rows]) * height / 1e3
    assert np.allclose(mean, np.mean(seeds, axis=0), rtol=1e-6, atol=1e-12)
    assert np.allclose(error, np.std(seeds, axis=0, ddof=1) / np.sqrt(3), rtol=1e-6,
                       atol=1e-12)  # fmt: skip
    assert (out / "ensemble.png").stat().st_size > 10_000


@pytest.mark.slow
@needs_lammps
def test_friction_jams_a_packing_looser_and_stiffer(tmp_path):
    """The same 40 particles (springs law, 0.5 psi) compressed from phi 0.80 to 0.88 with
    mu = 0 and mu = 0.5 (granular Hooke contacts of the law's linear fit, damped
    dynamics): frictional discs jam at a lower area fraction (2d bidisperse: phi_J from
    0.84 down towards 0.78 as mu grows; Papanikolaou, O'Hern, Shattuck, PRL 110, 198002,
    2013), so at every step they carry at least the frictionless pressure, and resist
    shear."""
    args = ["packing", "--n", "40", "--pressures", "0.5psi", "--steps", "4", "--quiet"]
    assert main([*args, "--out", str(tmp_path / "mu0")]) == 0
    cache = str(tmp_path / "mu0") + ".cache"
    assert main([*args, "--friction", "0.5", "--cache", cache,
                 "--out", str(tmp_path / "mu05")]) == 0  # fmt: skip
    rows = {mu: _rows(tmp_path / mu / "response.csv") for mu in ("mu0", "mu05")}
    p = {mu: np.array([float(r["pressure_N_per_mm"]) for r in rows[mu]]) for mu in rows}
    g = {mu: np.array([float(r["shear_modulus_N_per_mm"]) for r in rows[mu]]) for mu in rows}
    first = {mu: int(np.argmax(p[mu] > 1e-9)) for mu in p}
    assert first["mu05"] < first["mu0"]  # jammed at a lower phi
    assert np.all(p["mu05"][1:] >= p["mu0"][1:])
    assert np.all(g["mu05"][first["mu05"]:] > 0)
    script = (tmp_path / "mu05" / "in.packing").read_text()
    assert "pair_style granular" in script and "tangential linear_history" in script
