"""The command line, in process: outputs, re-runs, errors and exit codes."""

from __future__ import annotations

import csv
import json
import re
import shlex
import time
from pathlib import Path

import numpy as np
import pytest

from inflatables.cli import main

ROOT = Path(__file__).resolve().parents[2]
COARSE = ["--mesh-size", "2", "--modulus", "180", "--quiet"]


def _read_csv(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "run"
    code = main(["simulate", "--r-over-t", "0", "--pressures", "0,0.2,0.4psi", "--out",
                 str(out), *COARSE])  # fmt: skip
    assert code == 0
    return out


@pytest.mark.slow
def test_simulate_writes_every_output(run_dir):
    names = {p.name for p in run_dir.iterdir()}
    assert {"results.csv", "force_displacement.csv", "inputs.json", "k_over_k0.png", "vtu"} <= names
    rows = _read_csv(run_dir / "results.csv")
    assert len(rows) == 3
    for column in (
        "pressure_kPa",
        "k_N_per_mm",
        "k_std_N_per_mm",
        "k_over_k0",
        "radius_mm",
        "height_mm",
        "cavity_volume_mm3",
        "top1_strain",
    ):
        assert column in rows[0]
    assert np.isclose(float(rows[2]["pressure_kPa"]), 0.4 * 6.894757, rtol=1e-6)
    assert float(rows[0]["k_over_k0"]) == 1.0
    assert float(rows[2]["height_mm"]) > float(rows[0]["height_mm"])  # the caps bulge
    inputs = json.loads((run_dir / "inputs.json").read_text())
    assert inputs["tool"] == "inflatables" and inputs["version"]
    assert inputs["model"]["a"] == 0.0 and inputs["particle"]["r_over_t"] == 0.0
    assert inputs["trials"][0]["mesh"]["nodes"] > 100
    forces = _read_csv(run_dir / "force_displacement.csv")
    assert len(forces) == 3 * 7  # 3 pressures x (contact + 6 steps)
    vtu = sorted(p.name for p in (run_dir / "vtu").iterdir())
    assert "states.pvd" in vtu and sum(n.endswith("_springs.vtu") for n in vtu) == 6


def test_vtu_files_are_readable(run_dir):
    import meshio

    m = meshio.read(run_dir / "vtu" / "inflated_02_2.758kPa.vtu")
    assert "displacement_mm" in m.point_data and m.cells[0].type == "tetra"
    s = meshio.read(run_dir / "vtu" / "inflated_02_2.758kPa_springs.vtu")
    assert s.cell_data["spring_strain"][0].max() > 0.01


def test_rerun_replaces_the_folder(run_dir):
    """A re-run replaces what the previous run wrote (its vtu/ is gone with --no-vtu) and
    keeps what the user put there (their notes survive)."""
    (run_dir / "notes.txt").write_text("the user's own notes")
    code = main(["simulate", "--pressures", "0,0.2psi", "--out", str(run_dir), "--no-vtu",
                 *COARSE])  # fmt: skip
    assert code == 0
    assert (run_dir / "notes.txt").read_text() == "the user's own notes"
    assert not (run_dir / "vtu").exists()
    assert len(_read_csv(run_dir / "results.csv")) == 2


def test_bad_geometry_exits_2_and_names_the_parameter(tmp_path, capsys):
    code = main(["simulate", "--h-over-t", "1.5", "--out", str(tmp_path / "x"), *COARSE])
    assert code == 2
    err = capsys.readouterr().err
    assert "thickness" in err and "allowed" in err
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize(
    "args, words",
    [
        (["--pressures", "0,1bar"], "unit"),
        (["--pressures", "0,-1kPa"], ">= 0"),
        (["--a", "2"], "softening"),
        (["--mesh-size", "0"], "--mesh-size"),
        (["--trials", "0"], "trials"),
    ],
)
def test_bad_options_exit_2(tmp_path, capsys, args, words):
    code = main(["simulate", *COARSE, *args, "--out", str(tmp_path / "x")])
    assert code == 2
    assert words in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_foreign_folder_is_not_overwritten(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("precious")
    code = main(["simulate", "--out", str(tmp_path), *COARSE])
    assert code == 2 and "not written by inflatables" in capsys.readouterr().err
    assert (tmp_path / "notes.txt").read_text() == "precious"


@pytest.mark.slow
def test_pressure_the_particle_cannot_hold_exits_3_and_writes_nothing(tmp_path, capsys):
    # one spring per unique edge with the paper's literal u_l on a 2 mm mesh: Y ~ 3 kPa
    code = main(["simulate", "--springs", "unique", "--u-l", "0.018", "--mesh-size", "2",
                 "--pressures", "0,1psi", "--quiet", "--out", str(tmp_path / "x")])  # fmt: skip
    assert code == 3
    err = capsys.readouterr().err
    assert "cannot be held" in err and "no results were written" in err
    assert not (tmp_path / "x").exists()
    assert not list(tmp_path.iterdir())  # no half-written temporary folder either


@pytest.mark.slow
def test_readme_opens_with_the_two_commands(tmp_path):
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```[a-z]*\n(.*?)```", text, re.S).group(1).strip().splitlines()
    assert len(block) == 2
    setup_and_run, setup_and_test = block
    assert ".venv" in setup_and_run and "inflatables simulate" in setup_and_run
    assert ".venv" in setup_and_test and "pytest" in setup_and_test
    ci = (ROOT / ".ci" / "run").read_text()
    assert "README.md" in ci  # CI runs the README's test command
    # the main job itself, as the README runs it, into a temporary folder
    args = shlex.split(setup_and_run.split("inflatables simulate", 1)[1])
    out_at = args.index("--out")
    args[out_at + 1] = str(tmp_path / "quickstart")
    assert main(["simulate", *args, "--quiet"]) == 0
    assert (tmp_path / "quickstart" / "k_over_k0.png").exists()


@pytest.mark.slow
def test_continuum_model_from_the_command_line(tmp_path):
    import meshio

    out = tmp_path / "nh"
    code = main(["simulate", "--model", "neo-hookean", "--r-over-t", "2", "--mesh-size", "2",
                 "--pressures", "0,0.5psi", "--quiet", "--out", str(out)])  # fmt: skip
    assert code == 0
    rows = _read_csv(out / "results.csv")
    assert float(rows[1]["k_over_k0"]) > 1.0  # r/t = 2 stiffens (CalculiX: 1.09 at 1 psi)
    inputs = json.loads((out / "inputs.json").read_text())
    assert inputs["model"]["model"] == "neo-hookean"
    assert inputs["trials"][0]["model"]["symmetry"] == "eighth"
    m = meshio.read(out / "vtu" / "inflated_01_3.447kPa.vtu")
    assert m.cells[0].type == "tetra10" and "max_principal_strain" in m.cell_data
    assert np.isclose(m.points[:, 0].min(), -m.points[:, 0].max())  # written whole
    for name in ("strain_section.png", "strain_section_compressed.png"):
        assert (out / name).stat().st_size > 10_000  # looked at: lambda_1 - 1 on y = 0
    assert float(rows[1]["top1_strain_by_volume"]) <= float(rows[1]["top1_strain"]) + 1e-12


@pytest.mark.parametrize(
    "args, words",
    [
        (["--model", "mooney-rivlin"], "--constants"),
        (["--model", "yeoh", "--constants", "30"], "3 constant"),
        (["--model", "neo-hookean", "--material", "ecoflex-0050-yeoh"], "yeoh law"),
        (["--model", "neo-hookean", "--friction", "-1"], "friction"),
    ],
)
def test_bad_continuum_options_exit_2(tmp_path, capsys, args, words):
    code = main(["simulate", *args, "--mesh-size", "2", "--out", str(tmp_path / "x")])
    assert code == 2
    assert words in capsys.readouterr().err


def test_inputs_record_what_ran_with_units(run_dir):
    """inputs.json: the resolved solver (not null), no unit-less keys, the pressures in kPa
    and psi (no null placeholder), the network's u_l and modulus with their units."""
    inputs = json.loads((run_dir / "inputs.json").read_text())
    assert "pressures" not in inputs["protocol"]
    psi = np.array(inputs["protocol"]["pressures_kPa"]) / 6.894757293168361
    assert inputs["protocol"]["pressures_psi"] == pytest.approx(psi) and psi[1] > 0
    assert inputs["protocol"]["step_mm"] == 0.35
    assert inputs["solver"]["method"] == "quasi-newton"
    assert inputs["solver"]["force_tol_in_force_scale"] == 1e-12
    assert {"max_time_s", "max_step_in_mean_rest_length"} <= set(inputs["solver"])
    assert inputs["model"]["youngs_modulus_MPa"] == 0.18 and inputs["model"]["u_l_Nmm"] is None
    assert inputs["trials"][0]["model"]["u_l_Nmm"] > 0  # the calibrated value

    def keys(node):
        if isinstance(node, dict):
            for k, v in node.items():
                yield k
                yield from keys(v)
        elif isinstance(node, list):
            for v in node:
                yield from keys(v)

    for bare in ("u_l", "youngs_modulus", "max_time", "max_step", "step", "pressures"):
        assert bare not in set(keys(inputs)), bare


def test_one_mesh_realisation_promises_no_error_bars(run_dir):
    from inflatables.output.plots import error_bar_caption

    assert error_bar_caption(1, "mesh realisation") == "no error bars: one mesh realisation"
    assert "over 3 mesh realisations" in error_bar_caption(3, "mesh realisation")


@pytest.mark.parametrize(
    "args, flag",
    [
        (["--model", "yeoh", "--a", "0.5"], "--a"),
        (["--model", "yeoh", "--modulus", "100"], "--modulus"),
        (["--model", "neo-hookean", "--springs", "unique"], "--springs"),
        (["--constants", "30"], "--constants"),
        (["--kappa-ratio", "300"], "--kappa-ratio"),
        (["--symmetry", "full"], "--symmetry"),
        (["--friction", "0.3"], "--friction"),
        (["--model", "yeoh", "--contact", "rough", "--contact-stiffness", "30"],
         "--contact-stiffness"),
        (["--u-l", "0.018", "--modulus", "180"], "--u-l and --modulus"),
        (["--seam-width-mm", "1"], "--seam-width-mm"),
        (["--inlet-modulus-ratio", "5"], "--inlet-modulus-ratio"),
    ],
)  # fmt: skip
def test_options_that_do_not_apply_are_refused(tmp_path, capsys, args, flag):
    code = main(["simulate", *args, "--mesh-size", "2", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2 and flag in err and ("applies to" in err or "not both" in err), err
    assert not (tmp_path / "x").exists() and not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    "args, words",
    [
        (["--R-over-t", "-5"], ["--R-over-t", "-5", "> 0"]),
        (["--R-over-t", "0.8"], ["--R-over-t 0.8", "R/t > 1"]),
        (["--modulus", "-5"], ["--modulus", "-5 kPa", "> 0 kPa"]),
        (["--t", "0"], ["--t", "0 mm"]),
        (["--particle", "II", "--r-over-t", "3.5"], ["--r-over-t 3.5", "r/t <="]),
        (["--cap-thickness", "6"], ["--cap-thickness 6", "allowed"]),
        (["--r-over-t", "2", "--fillet-aspect", "2"],
         ["--fillet-aspect 2", "allowed fillet_aspect <= 1.25"]),
        (["--fillet-aspect", "9"], ["--fillet-aspect", "9", "allowed range [0.2, 5]"]),
        (["--model", "yeoh", "--seam-width-mm", "12"],
         ["--seam-width-mm 12 mm", "allowed 0 <= seam_width < H = 10 mm"]),
        (["--model", "yeoh", "--seam-modulus-ratio", "0"], ["--seam-modulus-ratio", "0"]),
        (["--model", "yeoh", "--inlet-radius-mm", "10"],
         ["--inlet-radius-mm 10 mm", "< R = 10 mm"]),
    ],
)  # fmt: skip
def test_errors_name_the_options_as_typed(tmp_path, capsys, args, words):
    code = main(["simulate", *args, "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2 and all(w in err for w in words), err
    assert "radius R =" not in err and "youngs_modulus" not in err


@pytest.mark.slow
def test_the_network_holds_what_a_user_tries_first_on_a_coarse_mesh(tmp_path):
    """``--mesh-size 2`` with the default network: its modulus stays the paper's 180 kPa
    (u_l recalibrated) and the particle holds 0.5 psi; the paper's literal u_l
    (``--u-l 0.018``) is 36 kPa on that mesh, as inputs.json reports."""
    assert main(["simulate", "--mesh-size", "2", "--pressures", "0,0.5psi", "--no-vtu",
                 "--quiet", "--out", str(tmp_path / "default")]) == 0  # fmt: skip
    model = json.loads((tmp_path / "default" / "inputs.json").read_text())["trials"][0]["model"]
    assert model["effective_modulus_kPa"] == pytest.approx(180.0, rel=1e-9)
    assert main(["simulate", "--mesh-size", "2", "--u-l", "0.018", "--pressures", "0kPa",
                 "--no-vtu", "--quiet", "--out", str(tmp_path / "literal")]) == 0  # fmt: skip
    model = json.loads((tmp_path / "literal" / "inputs.json").read_text())["trials"][0]["model"]
    assert model["u_l_Nmm"] == 0.018 and model["effective_modulus_kPa"] == pytest.approx(36, abs=2)


@pytest.mark.parametrize(
    "args, words",
    [
        (["--mesh-size", "0.05"], ["MB of memory", "--force"]),
        (["--mesh-size", "2", "--step", "1e-4"], ["220011 equilibria", "--step", "--force"]),
    ],
)
def test_runs_too_big_for_the_machine_are_refused_with_the_estimate(tmp_path, capsys, args,
                                                                     words):  # fmt: skip
    start = time.perf_counter()
    assert main(["simulate", *args, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert time.perf_counter() - start < 5 and all(w in err for w in words), err
    assert not list(tmp_path.iterdir())
