"""Nothing lost, nothing half-done: output folders never destroy a user's files, bad input is
one line and exit 2 before any work, and interrupts leave no folder, temporary or process."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from drake_acrobot.cli import main
from drake_acrobot.results import MARKER


def run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exit_:
        code = exit_.code
    out, err = capsys.readouterr()
    return code, out, err


def snapshot(folder: Path) -> dict:
    """Every file under ``folder`` and its bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def temporaries(folder: Path) -> list[str]:
    return [p.name for p in folder.rglob(".*") if ".tmp-" in p.name or p.name.endswith("-old")]


SIMULATE = ("simulate", "--duration", "0.5")


@pytest.fixture
def users_folder(tmp_path):
    folder = tmp_path / "existing"
    (folder / "sub").mkdir(parents=True)
    (folder / "keep.txt").write_text("mine")
    (folder / "sub" / "deep.txt").write_text("mine too")
    return folder


def test_a_users_folder_is_refused_and_survives(capsys, users_folder):
    before = snapshot(users_folder)
    code, _, err = run(capsys, *SIMULATE, "--out", users_folder)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "not an earlier drake-acrobot output" in err and "--force" in err
    assert "simulating" not in err  # refused before any work
    assert snapshot(users_folder) == before and not temporaries(users_folder.parent)


def test_force_writes_into_a_users_folder_and_keeps_its_files(capsys, users_folder):
    code, _, err = run(capsys, *SIMULATE, "--force", "--out", users_folder)
    assert code == 0, err
    assert (users_folder / "keep.txt").read_text() == "mine"
    assert (users_folder / "sub" / "deep.txt").read_text() == "mine too"
    assert (users_folder / "trajectory.csv").exists() and (users_folder / MARKER).exists()
    assert not temporaries(users_folder.parent)
    code, _, err = run(capsys, *SIMULATE, "--out", users_folder)  # still the user's folder
    assert code == 2 and "--force" in err


def test_the_folder_holding_the_current_one_is_refused(capsys, users_folder, monkeypatch):
    inner = users_folder / "sub"
    monkeypatch.chdir(inner)
    before = snapshot(users_folder)
    for out in (users_folder, ".", ".."):
        code, _, err = run(capsys, *SIMULATE, "--out", out)
        assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert snapshot(users_folder) == before and inner.is_dir()


def test_an_earlier_output_is_replaced_whole_by_a_successful_run(capsys, tmp_path):
    out = tmp_path / "run"
    assert run(capsys, *SIMULATE, "--out", out)[0] == 0
    first = json.loads((out / "result.json").read_text())["duration_s"]
    code, _, err = run(capsys, "simulate", "--duration", "0.7", "--out", out)
    assert code == 0, err
    assert json.loads((out / "result.json").read_text())["duration_s"] != first
    assert not temporaries(tmp_path)
    (out / "notes.txt").write_text("a note")  # now it holds a user's file too
    code, _, err = run(capsys, *SIMULATE, "--out", out)
    assert code == 2 and "notes.txt" in err and (out / "notes.txt").exists()


def test_an_empty_current_folder_is_written_into(capsys, tmp_path, monkeypatch):
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    code, _, err = run(capsys, *SIMULATE, "--out", ".")
    assert code == 0, err
    assert (here / "trajectory.csv").exists() and not temporaries(here)


def test_a_failed_solve_leaves_the_earlier_output_byte_identical(capsys, tmp_path):
    out = tmp_path / "prev"
    assert run(capsys, *SIMULATE, "--out", out)[0] == 0
    before = snapshot(out)
    code, _, err = run(capsys, "swingup", "--knots", "11", "--torque-limit", "0.05",
                       "--solver", "snopt", "--quick", "--no-animation", "--out", out)
    assert code == 3
    assert snapshot(out) == before
    failed = tmp_path / "prev.failed" / "result.json"
    assert str(failed) in err and "keeps its earlier files" in err
    assert json.loads(failed.read_text())["success"] is False
    assert not temporaries(tmp_path)


def test_a_failed_rename_leaves_no_temporaries(capsys, tmp_path, monkeypatch):
    import drake_acrobot.results as results

    def refuse(*_args):
        raise OSError(13, "Permission denied")

    monkeypatch.setattr(results.os, "rename", refuse)
    code, _, err = run(capsys, *SIMULATE, "--out", tmp_path / "new")
    assert code == 2 and err.strip().splitlines()[-1].startswith("drake-acrobot: error: cannot "
                                                                 "write")
    assert list(tmp_path.iterdir()) == []


def test_sigterm_during_export_leaves_no_folder_and_no_temporaries(capsys, tmp_path,
                                                                   monkeypatch):
    import drake_acrobot.render as render

    def terminated(*_args, **_kwargs):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler raises before this ends

    monkeypatch.setattr(render, "save_frame_strip", terminated)
    code, _, err = run(capsys, *SIMULATE, "--out", tmp_path / "t")
    assert code == 143 and "terminated" in err
    assert list(tmp_path.iterdir()) == []


def _children(pid: int) -> set[int]:
    """Every live descendant of ``pid``, from /proc."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parents[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigterm_to_the_main_process_stops_every_worker(tmp_path):
    # The workers must not outlive it (orphaned to PID 1, computing on).
    command = [sys.executable, "-m", "drake_acrobot.cli", "swingup", "--links", "3",
               "--workers", "2", "--no-animation", "--out", str(tmp_path / "s")]
    process = subprocess.Popen(command, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    lines = []
    for line in process.stderr:  # wait until the starts are being solved
        lines.append(line)
        if "seed:" in line:
            break
    workers = _children(process.pid)
    process.send_signal(signal.SIGTERM)
    rest = process.communicate(timeout=60)[1]
    assert process.returncode == 143, "".join(lines) + rest
    assert "terminated" in rest and "Traceback" not in rest
    deadline = time.monotonic() + 10
    while any(_alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [p for p in workers if _alive(p)]
    assert not (tmp_path / "s").exists() and not temporaries(tmp_path)


LONG = "x" * 300


@pytest.mark.parametrize("argv, words", [
    (["verify", "--seed", "-1"], "seed must be an integer >= 0"),
    (["verify", "--samples", "100000000"], "samples must be an integer from 1 to 20000"),
    ([*SIMULATE, "--out", ""], "--out must name a folder"),
    ([*SIMULATE, "--out", LONG], "cannot write --out"),
    ([*SIMULATE, "--masses", "1e-300", "1", "--out", "o"], "masses[1] = 1e-300 is outside"),
    ([*SIMULATE, "--masses", "1e300", "1", "--out", "o"], "masses[1] = 1e+300 is outside"),
    ([*SIMULATE, "--lengths", "1e-200", "1", "--out", "o"], "lengths[1] = 1e-200 is outside"),
    ([*SIMULATE, "--lengths", "1e200", "1", "--out", "o"], "lengths[1] = 1e+200 is outside"),
    ([*SIMULATE, "--gravity", "1e300", "--out", "o"], "gravity = 1e+300 is outside"),
    (["simulate", "--duration", "1e9", "--out", "o"], "duration must be at most 1000 s"),
    ([*SIMULATE, "--sample-dt", "1e-9", "--out", "o"], "at most 1e+06 are kept"),
    (["simulate", "--duration", "10", "--sample-dt", "100", "--out", "o"],
     "leaves fewer than 10 samples"),
    ([*SIMULATE, "--v0", "1e6", "0", "--out", "o"], "outside the supported range"),
    ([*SIMULATE, "--q0", "1e300", "0", "--out", "o"], "outside the supported range"),
    ([*SIMULATE, "--q0", "nan", "0", "--out", "o"], "finite angles"),
    ([*SIMULATE, "--accuracy", "2", "--out", "o"], "accuracy must be from 1e-14 to 0.01"),
    ([*SIMULATE, "--torque-limit", "3", "--out", "o"], "--torque-limit has nothing to act on"),
    ([*SIMULATE, "--urdf", "/bin/ls", "--out", "o"], "not a text (UTF-8) file"),
    (["analyze", "--lengths", "1e200", "1"], "outside the supported range"),
    (["swingup", "--knots", "10000", "--out", "o"], "knots must be an integer from 3 to 401"),
    (["swingup", "--duration", "1e6", "--out", "o"], "duration must be at most 60"),
    (["swingup", "--track", "--extra-time", "1e9", "--out", "o"], "--extra-time must be from 0"),
    (["swingup", "--extra-time", "5", "--out", "o"], "add --track"),
    (["swingup", "--upright-tolerance", "0.1", "--out", "o"], "add --track"),
    (["swingup", "--track", "--upright-tolerance", "inf", "--out", "o"],
     "--upright-tolerance must be > 0 and at most pi"),
    (["swingup", "--duration-weight", "5", "--out", "o"], "duration_weight prices a free"),
])
def test_bad_input_is_one_line_and_exit_2_before_any_work(capsys, tmp_path, monkeypatch, argv,
                                                          words):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, *argv)
    assert code == 2, err
    assert words in err and len(err.strip().splitlines()) == 1, err
    assert "simulating" not in err and "planning" not in err
    assert list(tmp_path.iterdir()) == [], "bad input must leave nothing behind"


def test_an_out_that_is_a_file_and_an_unwritable_folder_fail_before_any_work(capsys, tmp_path,
                                                                            monkeypatch):
    import drake_acrobot.results as results

    afile = tmp_path / "afile.txt"
    afile.write_text("x")
    code, _, err = run(capsys, "simulate", "--q0", "nan", "0", "--out", afile)
    assert code == 2 and "simulating" not in err
    code, _, err = run(capsys, *SIMULATE, "--out", afile)
    assert code == 2 and "exists and is not a folder" in err and "simulating" not in err

    def read_only(*_args, **_kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(results.tempfile, "mkdtemp", read_only)  # (root ignores chmod)
    code, _, err = run(capsys, "swingup", "--out", tmp_path / "ro" / "x")
    assert code == 2 and "cannot write --out" in err and "planning" not in err


def test_an_unreadable_urdf_is_one_line(capsys, tmp_path, monkeypatch):
    path = tmp_path / "a.urdf"
    path.write_text("<robot/>")
    original = Path.read_text

    def unreadable(self, *args, **kwargs):
        if self == path:
            raise PermissionError(13, "Permission denied")
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Path, "read_text", unreadable)
    code, _, err = run(capsys, "analyze", "--urdf", path)
    assert code == 2 and "cannot read the URDF" in err and len(err.strip().splitlines()) == 1


def test_zero_gravity_prints_valid_json_and_solver_names_take_any_case(capsys, tmp_path):
    code, out, _ = run(capsys, *SIMULATE, "--gravity", "0", "--out", tmp_path / "g")
    assert code == 0 and json.loads(out)["energy_drift"] is not None
    code, out, err = run(capsys, "swingup", "--knots", "11", "--solver", "SNOPT",
                         "--mesh-tolerance", "none", "--no-animation", "--out", tmp_path / "s")
    assert code == 0, err and json.loads(out)["solver"] == "snopt"
