"""Design sweeps: the design space's samples, and a real Dask LocalCluster against local
processes on a tiny sweep (the same results), through the CLI too."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from inflatables.cli import main
from inflatables.design.space import DesignSpace, parse_bounds
from inflatables.design.sweep import DesignSweep, atlas_rows, outcome_rows, run_sweep
from inflatables.experiment.simulate import pressures_mpa
from inflatables.models.continuum import ContinuumModel
from inflatables.units import mpa_to_kpa


def test_a_sobol_sample_fills_the_bounds_and_extends_as_a_prefix():
    space = DesignSpace("II", {"r_over_t": (0.5, 2.0)}, thickness=1.5)
    assert space.names == ("r_over_t", "Ra_over_t", "R_over_t", "H_over_t")
    short, long = (space.scaled(space.unit_sample(n, seed=3)) for n in (10, 32))
    assert np.array_equal(short, long[:10])
    assert short[:, 0].min() >= 0.5 and short[:, 0].max() <= 2.0
    lhs = space.scaled(space.unit_sample(8, seed=3, method="lhs"))
    # a Latin hypercube puts one point in each eighth of every ratio's range
    bins = np.floor((lhs[:, 2] - 6.0) / (14.0 / 8)).astype(int)
    assert sorted(bins) == list(range(8))


def test_a_point_that_is_no_particle_is_kept_as_infeasible_with_the_reason():
    space = DesignSpace("II", {"Ra_over_t": (10.0, 12.0), "R_over_t": (6.0, 8.0)})
    points = space.sample(4)
    assert all(p.particle is None for p in points)
    assert all("Ra/t" in p.infeasible and "allowed" in p.infeasible for p in points)
    rows = outcome_rows(points, [None] * 4)
    assert rows["outcome"] == ["infeasible"] * 4


def test_bounds_errors_name_the_ratio_and_the_range():
    with pytest.raises(ValueError, match="Ra_over_t is not a ratio of a type I"):
        DesignSpace("I", {"Ra_over_t": (1.0, 2.0)})
    with pytest.raises(ValueError, match="allowed 0 <= low <= high"):
        DesignSpace("I", {"r_over_t": (2.0, 1.0)})
    with pytest.raises(ValueError, match="NAME=LOW:HIGH"):
        parse_bounds("r_over_t=1")
    assert parse_bounds("r_over_t=0:2, R_over_t=4:10") == {"r_over_t": (0.0, 2.0),
                                                          "R_over_t": (4.0, 10.0)}  # fmt: skip


# fillets of 1-2 mm: gmsh's high-order untangling, which a fillet much smaller than the
# elements needs, does not place the curved nodes the same way in every process (up to
# 6e-4 mm measured), so the identity below is asked of meshes made without it
TINY = dict(bounds="r_over_t=0.5:1,R_over_t=4:6,H_over_t=4:6", pressures="0,0.25psi")


def _tiny_sweep() -> DesignSweep:
    space = DesignSpace("I", parse_bounds(TINY["bounds"]), thickness=2.0)
    pressures = tuple(float(p) for p in mpa_to_kpa(pressures_mpa(TINY["pressures"])))
    return DesignSweep(space, 2, ContinuumModel(), pressures, mesh_per_t=1.5)


@pytest.mark.slow
def test_a_tiny_sweep_on_a_local_cluster_equals_local_processes(tmp_path, capsys):
    out = tmp_path / "atlas"
    argv = ["sweep", "--particle", "I", "--n", "2", "--workers", "2", "--bounds",
            TINY["bounds"], "--pressures", TINY["pressures"], "--mesh-per-t", "1.5",
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 0  # a real dask.distributed LocalCluster with 2 workers
    info = json.loads((out / "sweep.json").read_text())
    assert info["executor"] == "dask LocalCluster" and info["computed"] == 2
    assert info["outcomes"] == {"ok": 2}
    with open(out / "atlas.csv") as fh:
        atlas = list(csv.DictReader(fh))
    assert len(atlas) == 4 and {r["design"] for r in atlas} == {"0", "1"}
    assert all(float(r["k_N_per_mm"]) > 0 for r in atlas)
    # the same sweep on local processes, computed afresh: the same numbers, bit for bit
    points, results = run_sweep(_tiny_sweep(), tmp_path / "local.cache", workers=2, local=True)
    assert [r.table for r in results] == [
        json.loads((tmp_path / "atlas.cache" / f"{c.key()}.json").read_text())["table"]
        for c in _tiny_sweep().cases() if c is not None]  # fmt: skip
    local = atlas_rows(points, results)
    assert [float(r["k_N_per_mm"]) for r in atlas] == pytest.approx(local["k_N_per_mm"],
                                                                    rel=1e-9)  # fmt: skip
    # resumed: everything from the cache, nothing computed, no cluster started
    capsys.readouterr()
    again = argv[:-1] + [str(tmp_path / "again"), "--cache", str(tmp_path / "atlas.cache")]
    import inflatables.design.sweep

    def no_cluster(*args, **kwargs):
        raise AssertionError("a cluster was started with nothing to compute")

    with pytest.MonkeyPatch.context() as m:
        m.setattr(inflatables.design.sweep, "dask_client", no_cluster)
        assert main(again) == 0
    assert "0 computed, 2 from the cache" in capsys.readouterr().out
    assert main(["sweep", "--particle", "III", "--out", str(tmp_path / "x")]) == 2
    assert main(["sweep", "--particle", "I", "--bounds", "r_over_t=1", "--out",
                 str(tmp_path / "bad")]) == 2  # fmt: skip
    assert not (tmp_path / "bad").exists()


@pytest.mark.slow
def test_the_surrogate_learns_a_smooth_function_and_says_how_well(tmp_path):
    from inflatables.design.surrogate import Surrogate

    space = DesignSpace("I")
    x = space.scaled(space.unit_sample(48, seed=1))
    u = space.scaled(space.unit_sample(64, seed=1))[48:]  # held-out designs
    def k_ratio(x):
        return 1.0 + 0.05 * x[:, 0] - 0.002 * (x[:, 1] - 5.0) ** 2

    def k0(x):
        return 0.02 * np.exp(0.3 * x[:, 1] - 0.1 * x[:, 2])

    values = {"k_over_k0@6.9": k_ratio(x), "k0_over_t": k0(x)}
    s = Surrogate(space.bounds, x, values, {"material": "test"}).fit()
    mean, std = s.predict("k_over_k0@6.9", u)
    assert np.abs(mean - k_ratio(u)).max() < 5e-3 and np.all(std < 0.02)
    mean, _ = s.predict("k0_over_t", u)
    assert np.abs(mean / k0(u) - 1).max() < 0.02
    cv = s.cross_validate(folds=4)
    assert cv["k_over_k0@6.9"]["rms"] < 3e-3 and cv["k0_over_t"]["rms"] < 0.01
    assert cv["k0_over_t"]["designs"] == 48
    s.save(tmp_path / "s.json")
    again = Surrogate.load(tmp_path / "s.json")
    assert np.array_equal(again.predict("k0_over_t", u)[0], s.predict("k0_over_t", u)[0])
    assert again.info == {"material": "test"}
    (tmp_path / "bad.json").write_text("{}")
    with pytest.raises(ValueError, match="cannot read the surrogate"):
        Surrogate.load(tmp_path / "bad.json")


@pytest.mark.slow
def test_a_kept_fit_gives_the_same_predictions_without_optimising(tmp_path, monkeypatch):
    """fit_cached: the first call fits and keeps the hyperparameters and k-fold errors
    under the data's fingerprint; the same data again reads them (the same predictions
    to the bit, no optimiser run); other data, or a damaged file, is fitted anew."""
    from inflatables.design.surrogate import Surrogate

    space = DesignSpace("I")
    x = space.scaled(space.unit_sample(24, seed=1))
    values = {"k_over_k0@6.9": 1.0 + 0.05 * x[:, 0] - 0.01 * x[:, 1],
              "k0_over_t": 0.02 * np.exp(0.3 * x[:, 1])}  # fmt: skip
    u = space.scaled(space.unit_sample(32, seed=1))[24:]
    first = Surrogate(space.bounds, x, values).fit_cached(tmp_path, folds=3)
    assert len(list(tmp_path.glob("*.json"))) == 1
    assert first.errors == Surrogate(space.bounds, x, values).fit().cross_validate(3)

    def no_fit(self):
        raise AssertionError("fitted again")

    with monkeypatch.context() as m:
        m.setattr(Surrogate, "fit", no_fit)
        again = Surrogate(space.bounds, x.copy(), {q: v.copy() for q, v in values.items()}
                          ).fit_cached(tmp_path, folds=3)  # fmt: skip
        for q in values:
            assert np.array_equal(again.predict(q, u)[0], first.predict(q, u)[0])
            assert np.array_equal(again.predict(q, u)[1], first.predict(q, u)[1])
        assert again.errors == first.errors
        moved = dict(values, k0_over_t=values["k0_over_t"] * (1 + 1e-15))
        assert Surrogate(space.bounds, x, moved).fingerprint() != first.fingerprint()
        with pytest.raises(AssertionError, match="fitted again"):
            Surrogate(space.bounds, x, moved).fit_cached(tmp_path)
    (tmp_path / f"{first.fingerprint()}.json").write_text("{not json")
    mended = Surrogate(space.bounds, x, values).fit_cached(tmp_path)
    assert mended.thetas == first.thetas
    assert json.loads((tmp_path / f"{first.fingerprint()}.json").read_text())["thetas"]


def test_recipe_2_sees_the_pillar_as_a_fraction_of_its_room_and_k_ratios_in_logs(tmp_path):
    """Type II inputs: Ra/t becomes (Ra/t) / (R/t - 1), in (0, 1); k/k0 is regressed on
    its log (a positive mean, a std that scales with it). A format-1 file (recipe 1:
    ratios as they are, k/k0 plain) loads as what it was fitted with."""
    import json

    from inflatables.design.surrogate import Surrogate

    space = DesignSpace("II")
    x = np.array([[1.0, 4.5, 10.0, 5.0], [0.5, 2.0, 6.0, 4.0], [2.0, 11.0, 20.0, 7.0]])
    values = {"k_over_k0@3.4": np.array([1.1, 0.9, 1.3]), "k0_over_t": np.array([.05, .04, .06])}
    s = Surrogate(space.bounds, x, values, {})
    u = s.unit(x)
    assert np.allclose(u[:, 1], x[:, 1] / (x[:, 2] - 1.0))
    assert np.allclose(u[:, 2], (x[:, 2] - 6.0) / 14.0)
    assert np.allclose(Surrogate(space.bounds, x, values, {}, recipe=1).unit(x)[:, 1],
                       (x[:, 1] - 1.0) / 11.0)  # fmt: skip
    s.fit()
    mean, std = s.predict("k_over_k0@3.4", x)
    assert np.allclose(mean, values["k_over_k0@3.4"], rtol=1e-3) and np.all(mean > 0)
    # a format-1 file: recipe 1 on loading, the predictions of a recipe-1 fit
    old = Surrogate(space.bounds, x, values, {}, recipe=1).fit()
    old.save(tmp_path / "old.json")
    data = json.loads((tmp_path / "old.json").read_text())
    data["format"] = "inflatables-surrogate-1"
    del data["recipe"]
    (tmp_path / "old.json").write_text(json.dumps(data))
    again = Surrogate.load(tmp_path / "old.json")
    assert again.recipe == 1
    probe = x + 0.1
    assert np.array_equal(again.predict("k_over_k0@3.4", probe)[0],
                          old.predict("k_over_k0@3.4", probe)[0])  # fmt: skip
    with pytest.raises(ValueError, match="recipe 7"):
        Surrogate(space.bounds, x, values, {}, recipe=7)


def test_an_atlas_from_the_cache_alone_records_the_rest_as_pending(tmp_path):
    """--cached-only computes nothing: the designs not in the cache are pending, with the
    reason; a cached one is read back as it is."""
    from inflatables.studies.runner import Case

    sweep = _tiny_sweep()
    cases = [c for c in sweep.cases() if c is not None]
    stored = {"inputs": cases[0].inputs(), "table": {"pressure_kPa": [0.0]}, "cached": 1}
    (tmp_path / f"{Case.key(cases[0])}.json").write_text(json.dumps(stored))
    points, results = run_sweep(sweep, tmp_path, cached_only=True)
    rows = outcome_rows(points, results)
    feasible = [o for o in rows["outcome"] if o != "infeasible"]
    assert feasible[0] == "ok" and set(feasible[1:]) == {"pending"}
    assert all("not computed yet" in r for r, o in zip(rows["reason"], rows["outcome"],
                                                       strict=True) if o == "pending")
    assert len(list(tmp_path.iterdir())) == 1  # nothing computed, nothing added


@pytest.mark.slow
def test_an_adaptive_sweep_adds_designs_where_the_surrogate_is_unsure_and_resumes(
    tmp_path, capsys
):
    """--adaptive 2 --batch 1: two rounds, each one design picked from the surrogate of the
    results so far, simulated, recorded in sweep.json; a rerun computes nothing."""
    out = tmp_path / "atlas"
    argv = ["sweep", "--particle", "I", "--n", "4", "--local", "--workers", "2", "--bounds",
            TINY["bounds"], "--pressures", TINY["pressures"], "--mesh-per-t", "1.5",
            "--adaptive", "2", "--batch", "1", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "adaptive round 1: 1 designs" in err and "adaptive round 2: 1 designs" in err
    info = json.loads((out / "sweep.json").read_text())
    extra = info["adaptive"]["designs"]
    assert len(extra) == 2 and len(info["adaptive"]["rounds"]) == 2
    assert info["computed"] == 6 and sum(info["outcomes"].values()) == 6
    space = DesignSpace("I", parse_bounds(TINY["bounds"]))
    for row in extra:  # picked inside the bounds, none a design of the sample
        assert all(space.bounds[n][0] <= v <= space.bounds[n][1]
                   for n, v in zip(space.names, row, strict=True))  # fmt: skip
    with open(out / "outcomes.csv") as fh:
        designs = list(csv.DictReader(fh))
    assert [d["design"] for d in designs] == ["0", "1", "2", "3", "4", "5"]
    assert [float(designs[4][n]) for n in space.names] == pytest.approx(extra[0], rel=1e-9)
    capsys.readouterr()
    fits = tmp_path / "atlas.cache" / "fits"  # two rounds' fits and the atlas's, the pool
    assert len(list(fits.glob("*.json"))) == 3 and len(list(fits.glob("pool-*.npy"))) == 1
    again = argv[:-1] + [str(tmp_path / "again"), "--cache", str(tmp_path / "atlas.cache")]
    from inflatables.design.surrogate import Surrogate

    def no_fit(self):
        raise AssertionError("a resumed sweep redid what its cache keeps")

    with pytest.MonkeyPatch.context() as m:  # the rounds are re-derived from the kept fits
        m.setattr(Surrogate, "fit", no_fit)
        m.setattr(DesignSpace, "candidates", no_fit)
        assert main(again) == 0
    assert "0 computed, 6 from the cache" in capsys.readouterr().out
    assert (tmp_path / "again" / "cross_validation.csv").read_text() == (
        out / "cross_validation.csv").read_text()  # fmt: skip
    assert json.loads((tmp_path / "again" / "sweep.json").read_text())["adaptive"][
        "designs"] == extra  # fmt: skip


def _ballooning_surrogate(n: int = 120):
    """A type I surrogate of sweep pressures 1-4 kPa whose designs hold up to a limit
    p_lim = 1.5 + 3 u0 (u: the unit cube), smooth quantities plus a scatter of std 0.05
    at each design's last pressure (where a real particle changes fastest)."""
    from inflatables.design.surrogate import Surrogate

    space = DesignSpace("I")
    unit = space.unit_sample(n, seed=3)
    x = space.scaled(unit)
    limit = 1.5 + 3.0 * unit[:, 0]
    pressures = [1.0, 2.0, 3.0, 4.0]
    p_max = np.array([max([p for p in pressures if p <= v], default=0.0) for v in limit])
    rng = np.random.default_rng(5)
    values = {"k0_over_t": 0.02 + 0.01 * unit[:, 1], "p_max": p_max}
    for p in pressures:
        last = p_max == p
        y = 1.0 + 0.1 * p * unit[:, 1] + np.where(last, 0.05 * rng.standard_normal(n), 0.0)
        values[f"R_over_R0@{p:g}"] = np.where(p_max >= p, y, np.nan)
    return Surrogate(space.bounds, x, values, {"material": "test"}), space


@pytest.mark.slow
def test_near_their_limit_designs_get_the_error_bar_they_need(tmp_path, monkeypatch):
    """calibrate_near_limit measures the extra scatter at a design's last pressure from
    out-of-fold residuals (here 0.05 by construction), and predict adds it to designs
    likely at their last pressure only (the mean unchanged, the top pressure untouched);
    the calibration is saved with the surrogate and kept by fit_cached."""
    from inflatables.design.surrogate import Surrogate

    s, space = _ballooning_surrogate()
    s.fit()
    near = space.scaled(np.array([[0.2, 0.5, 0.5]]))  # p_lim 2.1: 2 kPa is its last
    far = space.scaled(np.array([[0.95, 0.5, 0.5]]))  # p_lim 4.35: holds every pressure
    before = {q: (s.predict(q, near), s.predict(q, far)) for q in ("R_over_R0@2",
                                                                   "R_over_R0@4")}
    extra = s.calibrate_near_limit()
    assert 0.025 < extra["R_over_R0@2"] < 0.1 and "R_over_R0@4" not in extra
    assert s.last_probability(2.0, near)[0] > 0.5 and s.last_probability(2.0, far)[0] < 0.05
    m_near, sd_near = s.predict("R_over_R0@2", near)
    m_far, sd_far = s.predict("R_over_R0@2", far)
    assert np.array_equal(m_near, before["R_over_R0@2"][0][0])
    assert np.array_equal(m_far, before["R_over_R0@2"][1][0])
    assert sd_near[0] > 1.3 * before["R_over_R0@2"][0][1][0]
    assert sd_near[0] ** 2 == pytest.approx(before["R_over_R0@2"][0][1][0] ** 2
                                            + s.last_probability(2.0, near)[0]
                                            * extra["R_over_R0@2"] ** 2)  # fmt: skip
    assert sd_far[0] == pytest.approx(before["R_over_R0@2"][1][1][0], rel=0.05)
    assert np.array_equal(s.predict("R_over_R0@4", near)[1], before["R_over_R0@4"][0][1])
    s.save(tmp_path / "s.json")
    assert Surrogate.load(tmp_path / "s.json").near_limit == s.near_limit
    # fit_cached keeps it with the k-fold errors: the second call calibrates nothing
    first, _ = _ballooning_surrogate()
    first.fit_cached(tmp_path / "fits", folds=5)
    assert first.near_limit == pytest.approx(extra)
    with monkeypatch.context() as m:
        m.setattr(Surrogate, "calibrate_near_limit", lambda self, folds=5: 1 / 0)
        again, _ = _ballooning_surrogate()
        assert again.fit_cached(tmp_path / "fits", folds=5).near_limit == first.near_limit


def test_a_design_that_cannot_be_meshed_fails_with_why_and_a_mesh_none_can_take_is_refused(
    tmp_path, capsys
):  # fmt: skip
    """Issue 29: ``--mesh-per-t 2`` raised "mesh_size = 4 mm: too coarse" from a worker, a
    traceback on every rerun. A case whose mesh its particle cannot take is a ``failed``
    outcome with the reason (nothing run); a mesh no design of the sweep can take is
    refused before anything starts."""
    from inflatables.geometry.particles import TypeI
    from inflatables.studies.runner import Case, run_case

    flat = TypeI.from_ratios(r_over_t=0.0, h_over_t=3.0)  # H = 6 mm: at most 3 mm
    result = run_case(Case(flat, ContinuumModel(), (0.0, 3.0), mesh_size=4.0))
    assert result["failed"].startswith("cannot be meshed: mesh_size = 4 mm: too coarse")
    assert "table" not in result
    out = tmp_path / "S"
    code = main(["sweep", "--particle", "I", "--n", "4", "--mesh-per-t", "5", "--pressures",
                 "0,0.5psi", "--out", str(out)])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "--mesh-per-t 5: no design can be meshed at 10 mm" in err
    assert not out.exists()
