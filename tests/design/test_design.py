"""Inverse design: targets, the design question, the search on a surrogate of a known
function, the scale-free protocol, and the command on the shipped atlas with the full
model's verification."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from inflatables.cli import main
from inflatables.design.atlas import load_atlas, shipped_atlas
from inflatables.design.problem import (
    MouldLimits,
    Problem,
    _log_interval,
    parse_fixes,
    scaled_protocol,
)
from inflatables.design.search import search
from inflatables.design.space import DesignSpace
from inflatables.design.surrogate import Surrogate
from inflatables.design.targets import QUANTITIES, DesignError, DesignTarget, parse_target
from inflatables.design.verify import design, verified_values, with_design
from inflatables.studies.result import CaseResult
from inflatables.units import psi_to_kpa

PSI = float(psi_to_kpa(1.0))


def test_targets_parse_every_form_with_units():
    t = parse_target("k_over_k0@1psi=1.3+-0.03")
    assert (t.quantity, t.low, t.high) == ("k_over_k0", pytest.approx(1.27), pytest.approx(1.33))
    assert t.pressure_kpa == pytest.approx(6.894757, rel=1e-6)
    assert t.key == "k_over_k0@1psi"
    r = parse_target("R_over_R0@0.4psi>=1.05")
    assert (r.low, r.high) == (1.05, math.inf) and r.met(1.06) and not r.met(1.04)
    k = parse_target("k0_N_per_mm=0.1:0.2")
    assert (k.pressure_kpa, k.low, k.high) == (None, 0.1, 0.2)
    assert parse_target("k_N_per_mm@3kPa<=0.5").high == 0.5
    assert k.miss(0.25) == pytest.approx(0.05) and k.miss(0.15) == 0.0
    assert parse_target("R_mm@6.894757kPa>=20").key == "R_mm@6.894757kPa"  # the user's unit


def test_two_bounds_on_one_quantity_are_one_target():
    """Issue 29: ``>=0.8`` and ``<=1.2`` on k/k0 at 1 psi (however the pressure is written)
    are the interval 0.8-1.2, one column; bounds that leave no value are refused."""
    from inflatables.design.targets import merge_targets

    both = merge_targets([parse_target("k_over_k0@1psi>=0.8"), parse_target("k0_N_per_mm=0.1:0.2"),
                          parse_target("k_over_k0@6.894757kPa<=1.2")])  # fmt: skip
    assert [t.key for t in both] == ["k_over_k0@1psi", "k0_N_per_mm"]
    assert (both[0].low, both[0].high) == (0.8, 1.2) and both[0].met(1.0)
    assert not both[0].met(1.25) and not both[0].met(0.75)
    assert both[0].text == "k_over_k0@1psi>=0.8 and k_over_k0@6.894757kPa<=1.2"
    assert len(merge_targets([parse_target("k_over_k0@1psi>=0.8"),
                              parse_target("k_over_k0@0.5psi<=1.2")])) == 2  # fmt: skip
    with pytest.raises(DesignError, match="contradict: no k_over_k0 meets both"):
        merge_targets([parse_target("k_over_k0@1psi>=1.3"), parse_target("k_over_k0@1psi<=1.2")])


@pytest.mark.parametrize("expr, message", [
    ("stiffness@1psi=1+-0.1", "unknown quantity 'stiffness'"),
    ("k_over_k0@1=1.3+-0.03", "needs a unit"),
    ("k_over_k0=1.3+-0.03", "needs a pressure"),
    ("k0_N_per_mm@1psi=0.1:0.2", "takes no @pressure"),
    ("k_over_k0@1psi=1.3", "give a tolerance"),
    ("k_over_k0@1psi=1.3+-0", "tolerance must be > 0"),
    ("k0_N_per_mm=0.2:0.1", "low < high"),
    ("k_over_k0@1psi=abc+-0.1", "'abc' is not a number"),
    ("k_over_k0 1.3", "expected QUANTITY"),
])  # fmt: skip
def test_a_bad_target_says_what_is_wrong(expr, message):
    with pytest.raises(DesignError, match=message):
        parse_target(expr)


def test_fixes_name_lengths_or_ratios_of_the_type():
    assert parse_fixes("R=20, H=10", "II") == {"R": 20.0, "H": 10.0}
    assert parse_fixes({"Ra_over_t": 6}, "II") == {"Ra_over_t": 6.0}
    with pytest.raises(DesignError, match="allowed for type I: t, R, H, r"):
        parse_fixes("Ra=3", "I")
    with pytest.raises(DesignError, match="give one of them"):
        parse_fixes("R=20,R_over_t=10", "I")
    with pytest.raises(DesignError, match="must be a finite length"):
        parse_fixes("t=0", "I")


def test_the_log_probability_of_an_interval_is_right_in_the_tails():
    from scipy.stats import norm

    mean = np.array([0.0, 0.0, 10.0, -10.0, 0.0])
    std = np.ones(5)
    low = np.array([-1.0, 2.0, -np.inf, 11.0, 30.0])
    high = np.array([1.0, 3.0, 0.0, np.inf, 31.0])
    got = _log_interval(mean, std, low, high)
    direct = np.log(norm.cdf(high[:2]) - norm.cdf(low[:2]))
    assert got[:2] == pytest.approx(direct, rel=1e-12)
    assert got[2] == pytest.approx(norm.logcdf(-10.0), rel=1e-10)  # far below: finite
    assert got[3] == pytest.approx(norm.logcdf(-21.0), rel=1e-10)
    assert np.isfinite(got[4]) and got[4] < -400


def _known_surrogate() -> Surrogate:
    """A type I surrogate of a known function: k/k0 at p rises with r/t and falls with R/t,
    R/R0 = 1 + 0.01 H/t p/psi, k0/t = 0.03 (R/t)/(H/t)^0.5."""
    space = DesignSpace("I", {"r_over_t": (0.0, 2.0), "R_over_t": (3.0, 8.0),
                              "H_over_t": (3.0, 8.0)})  # fmt: skip
    x = space.scaled(space.unit_sample(64, seed=1))
    p = [0.25 * PSI, 0.5 * PSI, 0.75 * PSI, PSI]
    values = {"k0_over_t": 0.03 * x[:, 1] / np.sqrt(x[:, 2]), "p_max": np.full(len(x), PSI)}
    for at in p:
        values[f"k_over_k0@{at:g}"] = 1 + (0.1 * x[:, 0] - 0.02 * x[:, 1]) * at / PSI
        values[f"R_over_R0@{at:g}"] = 1 + 0.01 * x[:, 2] * at / PSI
    info = {"particle": "I", "model": {}, "mesh_per_t": 1.0}
    return Surrogate(space.bounds, x, values, info).fit()


@pytest.fixture(scope="module")
def known_surrogate():
    return _known_surrogate()


@pytest.mark.parametrize("quantity", sorted(QUANTITIES))
def test_every_quantity_is_predicted_and_verified_as_it_is_defined(quantity, known_surrogate):
    """A quantity of QUANTITIES is predicted (from the known function) and measured by a
    verification (from a result of known numbers); one missing in either is an error."""
    s = known_surrogate
    at = PSI if QUANTITIES[quantity][0] else None
    target = parse_target(f"{quantity}{'@1psi' if at else ''}>=0")
    x, t = np.array([[1.0, 5.0, 4.0]]), np.array([2.0])  # r/t, R/t, H/t; t in mm
    k0t, kk0, rr0 = 0.03 * 5.0 / 2.0, 1 + 0.1 - 0.1, 1 + 0.04
    expected = {"k0_N_per_mm": k0t * 2.0, "k0_over_t_N_per_mm2": k0t, "k_over_k0": kk0,
                "R_over_R0": rr0, "k_N_per_mm": k0t * 2.0 * kk0, "R_mm": rr0 * 10.0}  # fmt: skip
    mean, _ = Problem(s, "I", [target]).predict(target, x, t)
    assert mean[0] == pytest.approx(expected[quantity], rel=2e-3)
    result = CaseResult(inputs={"particle": {"thickness_mm": 2.0}}, table={
        "pressure_kPa": [0.0, PSI], "k_N_per_mm": [0.3, 0.33], "radius_mm": [10.0, 10.4]})
    measured = {"k0_N_per_mm": 0.3, "k0_over_t_N_per_mm2": 0.15, "k_over_k0": 1.1,
                "R_over_R0": 1.04, "k_N_per_mm": 0.33, "R_mm": 10.4}  # fmt: skip
    problem = Problem(s, "I", [target])
    assert verified_values(problem, result)[target.key] == pytest.approx(measured[quantity])
    unknown = DesignTarget("k_squared", target.pressure_kpa, 0.0, math.inf, "k_squared>=0")
    with pytest.raises(ValueError, match="k_squared"):
        problem.predict(unknown, x, t)


def true_k_over_k0(ratios, p_kpa):
    return 1 + (0.1 * ratios["r_over_t"] - 0.02 * ratios["R_over_t"]) * p_kpa / PSI


def test_the_search_finds_designs_that_truly_meet_the_targets():
    s = _known_surrogate()
    targets = [parse_target("k_over_k0@1psi=1.1+-0.01"), parse_target("R_over_R0@1psi>=1.05"),
               parse_target("k0_N_per_mm=0.12:0.16")]  # fmt: skip
    found = search(Problem(s, "I", targets, fixes={"R": 12.0}), n=3)
    assert len(found) == 3
    for c in found:
        assert c.lengths()["R_mm"] == pytest.approx(12.0)  # the fix holds
        assert abs(true_k_over_k0(c.ratios, PSI) - 1.1) <= 0.012
        assert 1 + 0.01 * c.ratios["H_over_t"] >= 1.05 - 1e-3
        k0 = 0.03 * c.ratios["R_over_t"] / math.sqrt(c.ratios["H_over_t"]) * c.thickness
        assert 0.12 - 2e-3 <= k0 <= 0.16 + 2e-3
        assert 1.0 <= c.thickness <= 4.0
    assert found[0].log_probability >= found[-1].log_probability


@pytest.mark.slow
def test_an_unreachable_target_ranks_the_closest_design_first():
    s = _known_surrogate()  # k/k0 at 1 psi reaches at most 1 + 0.2 - 0.06 = 1.14
    problem = Problem(s, "I", [parse_target("k_over_k0@1psi=1.5+-0.01")])
    best = search(problem, n=1)[0]
    assert best.predicted["k_over_k0@1psi"] == pytest.approx(1.14, abs=0.01)
    assert not problem.targets[0].met(best.predicted["k_over_k0@1psi"])


@pytest.mark.slow
def test_fabrication_and_fixes_that_leave_no_wall_are_refused_with_the_ranges():
    s = _known_surrogate()
    target = [parse_target("k_over_k0@1psi=1.1+-0.01")]
    with pytest.raises(DesignError, match="no wall thickness t satisfies the walls 1-4 mm"):
        Problem(s, "I", target, fixes={"R": 50.0})  # R/t = 50/4 > 8 at the thickest wall
    with pytest.raises(DesignError, match="beyond the atlas's pressures"):
        Problem(s, "I", [parse_target("k_over_k0@2psi=1.1+-0.01")])
    with pytest.raises(DesignError, match="outside the atlas's"):
        Problem(s, "I", target, fixes={"r_over_t": 3.0})
    with pytest.raises(DesignError, match="min_wall <= max_wall"):
        MouldLimits(3.0, 2.0)
    problem = Problem(s, "I", target, fabrication=MouldLimits(min_fillet=3.0))
    for c in search(problem, n=2):
        assert c.ratios["r_over_t"] * c.thickness >= 3.0 - 1e-9


@pytest.mark.slow
def test_a_verified_design_joins_the_training_data():
    s = _known_surrogate()
    s.near_limit = {f"R_over_R0@{0.5 * PSI:g}": 0.01}
    table = {"pressure_kPa": [0.0, 0.25 * PSI, 0.5 * PSI, 0.75 * PSI, PSI],
             "k_N_per_mm": [0.2, 0.21, 0.22, 0.23, 0.24],
             "radius_mm": [10.0, 10.1, 10.2, 10.3, 10.4]}  # fmt: skip
    result = CaseResult(inputs={"particle": {"thickness_mm": 2.0}}, table=table)
    more = with_design(s, {"r_over_t": 1.0, "R_over_t": 5.0, "H_over_t": 5.0}, result)
    assert len(more.x) == len(s.x) + 1
    assert more.values["k0_over_t"][-1] == pytest.approx(0.1)
    assert more.values[f"k_over_k0@{PSI:g}"][-1] == pytest.approx(1.2)
    assert more.values[f"R_over_R0@{0.5 * PSI:g}"][-1] == pytest.approx(1.02)
    assert more.values["p_max"][-1] == pytest.approx(PSI)
    assert more.near_limit == s.near_limit  # the calibration stays with the fit


@pytest.mark.slow
def test_the_scaled_protocol_makes_the_atlas_scale_free():
    """k0/t, k/k0 and R/R0 of one shape at t = 1 mm and 2 mm (the atlas's protocol scaled
    with t: closure t, steps 0.175 t; meshes of size t): the same within the meshes'
    scatter (measured 0.2-0.4% on k0/t; under the fixed 2 mm closure it moves by 30%)."""
    from inflatables.models.continuum import ContinuumModel
    from inflatables.studies.runner import Case, run_case

    assert scaled_protocol(2.0) == ()
    out = {}
    for t in (1.0, 2.0):
        particle = DesignSpace("I", thickness=t).particle(
            {"r_over_t": 1.0, "R_over_t": 5.0, "H_over_t": 5.0}
        )
        case = Case(particle, ContinuumModel(), (0.0, 0.25 * PSI), mesh_size=t,
                    protocol=scaled_protocol(t))  # fmt: skip
        table = run_case(case)["table"]
        out[t] = (table["k_N_per_mm"][0] / t, table["k_over_k0"][1],
                  table["radius_mm"][1] / table["radius_mm"][0])  # fmt: skip
    assert out[1.0][0] == pytest.approx(out[2.0][0], rel=0.01)
    assert out[1.0][1] == pytest.approx(out[2.0][1], abs=0.003)
    assert out[1.0][2] == pytest.approx(out[2.0][2], abs=0.001)


def test_the_shipped_atlases_load():
    for kind in ("I", "II"):
        s = load_atlas(kind)
        assert (shipped_atlas(kind) / "atlas.csv").is_file()
        assert s.info["particle"] == kind and len(s.x) >= 40
        assert "k0_over_t" in s.quantities and f"k_over_k0@{PSI:g}" in s.quantities
    with pytest.raises(DesignError, match="made for type I particles, not type II"):
        load_atlas("II", shipped_atlas("I"))


@pytest.mark.slow
def test_design_verifies_on_the_shipped_atlas_and_writes_the_contract(tmp_path, capsys):
    """The command end to end: type I, k/k0 at 1 psi within 1.1 +- 0.02 and k0 in
    0.1-0.2 N/mm; the best candidate verified with the full model (at its own t) lands
    within the surrogate's 3 std and meets the targets."""
    out = tmp_path / "d"
    code = main(["design", "--particle", "I", "--target", "k_over_k0@1psi=1.1+-0.02",
                 "--target", "k0_N_per_mm=0.1:0.2", "--verify", "1", "--quiet",
                 "--out", str(out)])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    rows = list(csv.DictReader((out / "candidates.csv").open()))
    assert len(rows) == 5 and [r["rank"] for r in rows] == ["1", "2", "3", "4", "5"]
    for column in ("r_over_t", "R_over_t", "H_over_t", "t_mm", "R_mm", "H_mm", "r_mm",
                   "predicted:k_over_k0@1psi", "predicted_std:k0_N_per_mm",
                   "verified:k_over_k0@1psi", "meets_targets"):  # fmt: skip
        assert column in rows[0]
    best = rows[0]
    for q in ("k_over_k0@1psi", "k0_N_per_mm"):
        predicted, std = float(best[f"predicted:{q}"]), float(best[f"predicted_std:{q}"])
        assert abs(float(best[f"verified:{q}"]) - predicted) <= 3 * std
    assert best["meets_targets"] == "true" and rows[1]["verified:k0_N_per_mm"] == ""
    assert float(best["R_mm"]) == pytest.approx(float(best["R_over_t"]) * float(best["t_mm"]))
    page = (out / "report.html").read_text()
    assert "candidates.csv" in page and "data:image/png;base64" in page
    assert (out / "surrogate.json").is_file() and (out / "verifications.csv").is_file()


@pytest.mark.slow
def test_a_surrogate_that_misses_is_corrected_in_a_second_round(tmp_path):
    """A surrogate told k/k0 is 0.08 higher everywhere than it is: its candidate's
    verification misses by more than 2 std, joins the training data, and the second
    round's search uses it."""
    s = load_atlas("I")
    lied = {q: v + 0.08 if q.startswith("k_over_k0") else v for q, v in s.values.items()}
    wrong = Surrogate(s.bounds, s.x, lied, s.info, s.thetas, s.recipe)
    problem = Problem(wrong, "I", [parse_target("k_over_k0@1psi=1.1+-0.01")],
                      fixes={"t": 2.0, "H_over_t": 5.0})  # fmt: skip
    result = design(problem, verify=1, rounds=2, n=2, cache=tmp_path / "cache")
    assert "1 missed the surrogate's prediction" in result.rounds[0]
    assert "added 1 verified designs" in result.rounds[1]
    assert len(result.surrogate.x) == len(s.x) + 1
    assert [c.round for c in result.verifications] == [1, 2]


def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "d"
    assert main(["design", "--particle", "II", "--target", "k_over_k0@1psi=1.3",
                 "--out", str(out)]) == 2  # fmt: skip
    assert "give a tolerance" in capsys.readouterr().err
    assert main(["design", "--particle", "II", "--out", str(out)]) == 2
    assert "no targets" in capsys.readouterr().err
    bad = tmp_path / "t.toml"
    bad.write_text('targets = ["k0_N_per_mm=0.1:0.2"]\nfixes = {R = 20}\n')
    assert main(["design", "--particle", "II", "--targets-file", str(bad), "--out",
                 str(out)]) == 2  # fmt: skip
    assert "unknown keys fixes" in capsys.readouterr().err
    assert not out.exists() and list(tmp_path.iterdir()) == [bad]


@pytest.mark.slow
def test_a_targets_file_gives_the_question(tmp_path, capsys):
    spec = tmp_path / "targets.toml"
    spec.write_text('particle = "II"\ntargets = ["k0_N_per_mm=0.05:0.1", '
                    '"R_over_R0@0.5psi>=1.0"]\nfix = {R = 24}\nverify = 0\n')  # fmt: skip
    out = tmp_path / "d"
    assert main(["design", "--targets-file", str(spec), "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "candidates.csv").open()))
    assert all(float(r["R_mm"]) == pytest.approx(24.0) for r in rows)
    assert "Ra_mm" in rows[0] and rows[0]["verified:k0_N_per_mm"] == ""
    assert "searched the atlas" in capsys.readouterr().out


@pytest.mark.slow
def test_a_fixed_wall_outside_what_can_be_moulded_is_refused():
    """Issue 29: ``--fix t=0.1`` kept a 0.1 mm wall below the 1 mm minimum silently."""
    s = _known_surrogate()
    targets = [parse_target("k0_N_per_mm=0.01:0.2")]
    with pytest.raises(DesignError, match=r"--fix t=0.1: a 0.1 mm wall is outside the walls "
                       r"that can be moulded, 1 to 4 mm \(--min-wall-mm"):  # fmt: skip
        Problem(s, "I", targets, parse_fixes("t=0.1", "I"))
    with pytest.raises(DesignError, match="--fix t=5"):
        Problem(s, "I", targets, parse_fixes("t=5", "I"))
    thin = Problem(s, "I", targets, parse_fixes("t=0.1", "I"), fabrication=MouldLimits(0.05))
    assert thin.t_range == (0.1, 0.1)


def test_design_with_two_bounds_on_one_quantity_writes_one_column(tmp_path, capsys):
    """Issue 29: a traceback in write_table (two columns of one name); now one target."""
    out = tmp_path / "d"
    code = main(
        [
            "design",
            "--particle",
            "I",
            "--target",
            "k_over_k0@1psi>=0.8",
            "--target",
            "k_over_k0@1psi<=1.2",
            "--verify",
            "0",
            "--quiet",
            "--out",
            str(out),
        ]
    )
    assert code == 0, capsys.readouterr().err
    header = (out / "candidates.csv").read_text().splitlines()[0].split(",")
    assert header.count("predicted:k_over_k0@1psi") == 1
    rows = list(csv.DictReader((out / "candidates.csv").open()))
    assert all(0.8 <= float(r["predicted:k_over_k0@1psi"]) <= 1.2 for r in rows[:1])


@pytest.mark.parametrize("corrupt, words", [
    (lambda d: d["x"].pop(), "values for .* designs \\(out of step\\)"),
    (lambda d: d["values"]["k0_over_t"].__setitem__(3, None), "k0_over_t: design 3 has no value"),
    (lambda d: d["values"][next(q for q in d["values"] if q.startswith("k_over_k0@"))]
     .__setitem__(5, 1e30), "design 5 has 1e\\+30, outside the range 0 < k_over_k0 < 100"),
    (lambda d: d["x"][2].__setitem__(0, None), "design 2: its ratios are not finite"),
])  # fmt: skip
def test_a_corrupt_atlas_is_a_named_error(tmp_path, corrupt, words):
    """Issue 29: an atlas whose x and values are out of step raised an IndexError; one
    with NaN or 1e30 values predicted k/k0 = 0.22 (clean: 0.80) silently."""
    import json
    import shutil

    atlas = tmp_path / "atlas"
    shutil.copytree(shipped_atlas("I"), atlas)
    data = json.loads((atlas / "surrogate.json").read_text())
    corrupt(data)
    (atlas / "surrogate.json").write_text(json.dumps(data))
    with pytest.raises(DesignError, match=f"atlas {atlas}: .*{words}"):
        load_atlas("I", atlas)


@pytest.mark.slow
def test_an_atlas_band_is_never_narrower_than_its_cross_validated_error():
    """Issue 29: a 4-design atlas gave +-0.025 where its own cross-validation measured 0.28.
    The shipped atlas's std of k/k0 at 1 psi is at least its k-fold RMS error everywhere;
    a surrogate without that floor predicts the same means."""
    from inflatables.design.atlas import atlas_warning

    s = load_atlas("I")
    q = next(q for q in s.quantities if q.startswith("k_over_k0@6.89"))
    floor = s.error_floor[q]
    assert 0.02 < floor < 0.05  # the shipped type I atlas: 0.032
    x = s.x[:50]
    mean, std = s.predict(q, x)
    assert np.all(std >= floor)
    bare = Surrogate(s.bounds, s.x, s.values, s.info, s.thetas, s.recipe,
                     near_limit=s.near_limit)  # fmt: skip
    mean0, std0 = bare.predict(q, x)
    assert np.array_equal(mean, mean0) and np.all(std >= std0) and np.any(std0 < floor)
    k0, k0_std = s.predict("k0_over_t", x)
    assert np.all(k0_std >= s.error_floor["k0_over_t"] * k0 * (1 - 1e-12))  # relative
    assert atlas_warning(s) is None
    few = _known_surrogate()
    few = Surrogate(few.bounds, few.x[:5], {k: v[:5] for k, v in few.values.items()},
                    few.info).fit()  # fmt: skip
    few.error_floor = {q: e["rms"] for q, e in few.cross_validate(5).items()}
    text = atlas_warning(few)
    assert text is not None and "holds only 5 designs, too few to trust" in text
    assert "every band is widened to at least that error" in text


@pytest.mark.slow
def test_design_exits_4_when_no_design_meets_the_targets(tmp_path, capsys):
    """Issue 29: an impossible target printed "closest reachable" and exited 0."""
    out = tmp_path / "d"
    code = main(["design", "--particle", "I", "--target", "k_over_k0@1psi=5+-0.01",
                 "--verify", "0", "--quiet", "--out", str(out)])  # fmt: skip
    assert code == 4
    assert "no particle within the bounds meets every target" in capsys.readouterr().err
    rows = list(csv.DictReader((out / "candidates.csv").open()))
    assert rows and all(r["predicted_meets_targets"] == "false" for r in rows)
