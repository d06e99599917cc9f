"""The output folder: checked before computing, one run at a time, the user's files kept,
stale temporaries cleaned, the umask's permissions, and a rescue when writing fails late."""

from __future__ import annotations

import csv
import errno
import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from inflatables.cli import main
from inflatables.output import folder as output_folder
from inflatables.output.folder import OutputError, reserve


def measured_test(folder: Path, k: float = 0.15) -> Path:
    """One synthetic force-displacement test file (contact at 0.5 mm of a 3 mm record)."""
    d = np.arange(0.0, 3.0 + 1e-9, 0.02)
    f = k * np.maximum(d - 0.5, 0.0) + 0.001 * np.random.default_rng(3).standard_normal(d.size)
    path = folder / "test.csv"
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["displacement_mm", "force_N", "pressure_kPa", "sample", "repeat"])
        writer.writerows([a, b, 0.0, 1, 1] for a, b in zip(d, f, strict=True))
    return path


def analyze(data: Path, out: Path) -> int:
    return main(["analyze", str(data), "--out", str(out), "--quiet"])


def test_an_output_under_a_file_is_refused_before_computing(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("a file")
    start = time.perf_counter()
    code = main(["simulate", "--out", str(tmp_path / "notes.txt" / "run"), "--quiet"])
    assert code == 2 and time.perf_counter() - start < 5  # before the mesh, not after
    err = capsys.readouterr().err
    assert "notes.txt is a file" in err
    assert sorted(os.listdir(tmp_path)) == ["notes.txt"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_location_is_refused_before_computing(tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        code = analyze(measured_test(tmp_path), locked / "out")
        assert code == 2 and "cannot write" in capsys.readouterr().err
    finally:
        locked.chmod(0o755)


def test_a_cache_that_is_a_file_is_bad_input(tmp_path, capsys):
    (tmp_path / "cache").write_text("not a folder")
    code = main(["study", "type-i-paper", "--quick", "--cache", str(tmp_path / "cache"),
                 "--out", str(tmp_path / "out"), "--quiet"])  # fmt: skip
    assert code == 2 and "--cache" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_a_rerun_keeps_the_users_files_and_replaces_ours(tmp_path):
    data, out = measured_test(tmp_path), tmp_path / "out"
    assert analyze(data, out) == 0
    (out / "my_notes.txt").write_text("mine")
    (out / "k_vs_p.png").unlink()  # ours; a re-run writes it again
    assert analyze(data, out) == 0
    assert (out / "my_notes.txt").read_text() == "mine" and (out / "k_vs_p.png").exists()
    assert not list(out.glob(".inflatables-*")) and not list(tmp_path.glob(".out.*"))


def _publish(out: Path, command: str, files: dict[str, str]) -> None:
    with reserve(out, command) as reservation:
        reservation.publish(lambda tmp: [(tmp / n).write_text(t) for n, t in files.items()])


def test_another_commands_outputs_are_never_replaced(tmp_path):
    """Issue 29: ``calibrate --out X`` then ``design --out X`` deleted material.json; now the
    second run is refused, naming the command and its files, and nothing is touched. A
    rerun of the same command replaces its own files (and keeps the user's)."""
    out = tmp_path / "X"
    _publish(out, "calibrate", {"material.json": "{}", "fit.csv": "a"})
    marker = json.loads((out / "inputs.json").read_text())
    assert marker["command"] == "calibrate" and marker["files"] == ["fit.csv", "material.json"]
    with pytest.raises(OutputError, match=r"`inflatables calibrate` \(fit.csv, material.json\)"
                       r".*`inflatables design`"):  # fmt: skip
        reserve(out, "design")
    assert sorted(p.name for p in out.iterdir()) == ["fit.csv", "inputs.json", "material.json"]
    (out / "notes.txt").write_text("mine")
    _publish(out, "calibrate", {"material.json": "{\"C10\": 1}"})
    assert (out / "material.json").read_text() == '{"C10": 1}' and not (out / "fit.csv").exists()
    assert (out / "notes.txt").read_text() == "mine"


def test_folders_written_before_outputs_were_signed_are_ours(tmp_path):
    """A sweep's atlas folder written without ``inputs.json`` (the shipped atlases) is the
    sweep's: ``sweep --out`` into it extends it (the atlases' README does this), and it is
    refused to any other command."""
    import shutil

    import inflatables

    shipped = Path(inflatables.__file__).parent / "design" / "atlases" / "I"
    atlas = tmp_path / "I"
    shutil.copytree(shipped, atlas)
    assert not (atlas / "inputs.json").exists()
    assert output_folder.owner(atlas) == "sweep"
    with pytest.raises(OutputError, match="`inflatables sweep`"):
        reserve(atlas, "design")
    _publish(atlas, "sweep", {"atlas.csv": "new"})
    assert (atlas / "atlas.csv").read_text() == "new" and (atlas / "surrogate.json").exists()
    assert json.loads((atlas / "inputs.json").read_text())["command"] == "sweep"


def test_a_folder_held_by_another_run_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    with reserve(out):  # another run holds it
        assert analyze(measured_test(tmp_path), out) == 2
        assert "another inflatables run" in capsys.readouterr().err
    assert analyze(measured_test(tmp_path), out) == 0  # released: now it may


@pytest.mark.slow
def test_two_processes_into_one_folder_one_is_refused(tmp_path):
    """Two real runs at once into the same --out: the second is refused (exit 2) while the
    first, a few seconds long, finishes and writes the folder."""
    out = tmp_path / "out"
    args = [sys.executable, "-m", "inflatables.cli", "simulate", "--mesh-size", "1",
            "--pressures", "0,0.2,0.4psi", "--no-vtu", "--quiet", "--out", str(out)]  # fmt: skip
    first = subprocess.Popen(args, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while not (tmp_path / ".out.lock").exists() and time.time() < deadline:
        time.sleep(0.05)
    second = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert first.wait(300) == 0
    assert second.returncode == 2 and "another inflatables run" in second.stderr
    assert (out / "results.csv").exists() and not (tmp_path / ".out.lock").exists()


def test_stale_temporaries_of_killed_runs_are_cleaned(tmp_path):
    out = tmp_path / "out"
    stale = tmp_path / ".out.inflatables-12345-abcd1234"  # a run killed while writing
    legacy = tmp_path / ".out.k2j3h4g5"  # the same from inflatables 0.1
    for folder in (stale, legacy):
        folder.mkdir()
        (folder / "results.csv").write_text("pressure_kPa\n0\n")
    foreign = tmp_path / ".out.notours1"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("not ours")
    assert analyze(measured_test(tmp_path), out) == 0
    assert not stale.exists() and not legacy.exists() and (foreign / "thesis.tex").exists()


def test_folders_are_created_with_the_umasks_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        assert analyze(measured_test(tmp_path), tmp_path / "out") == 0
    finally:
        os.umask(old)
    mode = stat.S_IMODE((tmp_path / "out").stat().st_mode)
    assert mode == 0o755, oct(mode)


def test_a_late_write_failure_keeps_the_results_and_says_where(tmp_path, monkeypatch, capsys):
    def disk_full(self, tmp):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(output_folder.Reservation, "_publish", disk_full)
    monkeypatch.setenv("TMPDIR", str(tmp_path))  # the rescue goes to the temporary folder
    monkeypatch.setattr(output_folder.tempfile, "tempdir", None)
    code = analyze(measured_test(tmp_path), tmp_path / "out")
    err = capsys.readouterr().err
    assert code == 3 and "No space left" in err and "written to" in err
    rescued = Path(err.split("written to ")[1].split(" instead")[0])
    assert (rescued / "summary.csv").exists() and (rescued / "tests.csv").exists()
    assert rescued.parent == tmp_path  # in the temporary folder (here the test's own)
    assert not (tmp_path / "out").exists()


def test_check_names_the_problem():
    with pytest.raises(OutputError, match="exists and is not a folder"):
        output_folder.check_output_folder(Path(__file__))


def _start_long_run(out: Path, env: dict | None = None, after: float = 3.0,
                    command: list[str] | None = None) -> subprocess.Popen:  # fmt: skip
    args = [sys.executable, "-m", "inflatables.cli", *(command or [
        "simulate", "--model", "yeoh", "--mesh-size", "2", "--pressures", "0:1:11psi",
        "--jobs", "2", "--no-vtu"]), "--quiet", "--out", str(out)]  # fmt: skip
    proc = subprocess.Popen(args, stderr=subprocess.PIPE, text=True,
                            env=None if env is None else {**os.environ, **env})  # fmt: skip
    lock = out.parent / f".{out.name}.lock"
    deadline = time.time() + 60
    while not lock.exists() and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(after)  # into the computation
    return proc


def _workers_of(out: Path) -> list[str]:
    found = subprocess.run(["pgrep", "-f", f"--out {out}"], capture_output=True, text=True)
    return found.stdout.split()


@pytest.mark.slow
@pytest.mark.parametrize("when", ["compiling", "inflating", "compressing"])
def test_sigterm_ends_a_run_cleanly(tmp_path, when):
    """A scheduler's SIGTERM (as Ctrl-C): exit 130 within seconds, the lock released,
    nothing written, no worker left computing. Also while Numba compiles the kernels (an
    empty cache: a fresh install's first run), where a handler that raised used to be
    swallowed by llvmlite, crash the process or hang it (the interrupts module)."""
    run = tmp_path / "run"
    run.mkdir()
    out = run / "out"
    cold = {"NUMBA_CACHE_DIR": str(tmp_path / "numba")} if when == "compiling" else None
    proc = _start_long_run(out, cold, after={"compiling": 2.0, "inflating": 0.3,
                                             "compressing": 8.0}[when])  # fmt: skip
    assert proc.poll() is None, "the run ended before the signal: make it longer"
    proc.send_signal(signal.SIGTERM)
    sent = time.time()
    assert proc.wait(90) == 130 and "interrupted" in proc.stderr.read()
    # within seconds on an idle machine (1-3 s measured, 8 s while Numba compiles); the
    # limits leave room for a loaded one (20.8 s was seen while compiling, issue 29)
    assert time.time() - sent < (60 if when == "compiling" else 30), "too long to stop"
    time.sleep(0.5)
    assert os.listdir(run) == [] and _workers_of(out) == []


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_an_export_of_moulds_stops_cleanly_on_a_signal(tmp_path, signum):
    """Issue 29: ``export moulds`` died at once on SIGTERM (exit 143, its lock and
    temporary folder left: gmsh had replaced the handlers) and took 25 s on SIGINT. Now it
    exits 130 within seconds and leaves nothing (0.3-0.8 s measured on an idle machine)."""
    run = tmp_path / "run"
    run.mkdir()
    out = run / "moulds"
    proc = _start_long_run(out, after=1.5, command=["export", "moulds", "--particle", "I"])
    assert proc.poll() is None, "the export ended before the signal"
    proc.send_signal(signum)
    sent = time.time()
    assert proc.wait(90) == 130 and "interrupted" in proc.stderr.read()
    assert time.time() - sent < 30, "too long to stop"
    assert os.listdir(run) == []


@pytest.mark.slow
def test_a_killed_run_leaves_no_workers_and_the_folder_usable(tmp_path):
    out = tmp_path / "out"
    proc = _start_long_run(out)
    proc.kill()
    proc.wait(60)
    time.sleep(1)
    assert _workers_of(out) == []  # the compression workers died with it
    assert analyze(measured_test(tmp_path), out) == 0  # its lock is not held by anyone
    assert not (tmp_path / ".out.lock").exists()
