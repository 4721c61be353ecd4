"""The drake-acrobot command line: outputs, exit codes, one-line errors."""

from __future__ import annotations

import csv
import json

import pytest
from matplotlib.image import imread

from drake_acrobot.cli import main


def run(capsys, *argv):
    try:
        code = main(list(argv))
    except SystemExit as exit_:  # argparse's own errors
        code = exit_.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("n", ["2", "3"])
def test_verify_json(capsys, n):
    code, out, _ = run(capsys, "verify", "--links", n, "--samples", "50", "--json")
    report = json.loads(out)
    assert code == 0 and report["passed"]
    assert max(report["worst"].values()) < 1e-10


def test_simulate_writes_files(capsys, tmp_path):
    out_dir = tmp_path / "run"
    code, out, _ = run(capsys, "simulate", "--links", "3", "--duration", "2", "--out", str(out_dir))
    assert code == 0
    assert json.loads(out)["energy_drift"] < 1e-6
    with open(out_dir / "trajectory.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["t", "q1", "q2", "q3", "v1", "v2", "v3"]
    assert len(rows) == 202 and float(rows[1][1]) == pytest.approx(1.0471975512)
    for name in ("passive.png", "frames.png"):
        assert imread(out_dir / name).shape[0] > 100
    assert json.loads((out_dir / "result.json").read_text())["params"]["n_links"] == 3
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize(
    "argv, words",
    [
        (["verify", "--links", "5"], "--links must be 2 or 3"),
        (["simulate", "--masses", "-1", "1", "--out", "X"], "masses[1] must be finite and > 0"),
        (["simulate", "--lengths", "1", "--out", "X"], "--lengths needs 2 values"),
        (["simulate", "--duration", "0", "--out", "X"], "duration must be"),
        (["simulate", "--q0", "1", "--out", "X"], "--q0 and --v0 need 2 values"),
        (["bogus"], "invalid choice"),
    ],
)
def test_bad_input_is_one_line_exit_2(capsys, tmp_path, argv, words):
    argv = [str(tmp_path / a) if a == "X" else a for a in argv]
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert words in err and len(err.strip().splitlines()) == 1, err
    assert not list(tmp_path.iterdir()), "bad input must not leave output behind"
