"""The drake-acrobot command line: outputs, exit codes, one-line errors."""

from __future__ import annotations

import csv
import json

import numpy as np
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
    assert max(report["model"].values()) < 1e-10
    assert max(report["note_equations"].values()) < 1e-10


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
        (["verify", "--links", "11"], "--links must be from 2 to 10"),
        (["simulate", "--masses", "-1", "1", "--out", "X"], "masses[1] must be > 0"),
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


@pytest.fixture(scope="module")
def swingup_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("swingup") / "run"
    code = main(["swingup", "--links", "2", "--knots", "21", "--solver", "snopt", "--quick",
                 "--out", str(out)])  # 11 knots at 4 s are too few for a swing-up of the model
    assert code == 0
    return out


def test_swingup_writes_every_file(swingup_dir):
    names = {p.name for p in swingup_dir.iterdir()}
    expected = {"result.json", "trajectory.csv", "trajectory_dense.csv", "angles.png",
                "speeds.png", "torques.png", "energy.png", "frames.png", "animation.gif",
                "meshcat.html"}
    assert expected <= names
    for png in ("angles", "speeds", "torques", "energy", "frames"):
        image = imread(swingup_dir / f"{png}.png")
        assert image.shape[0] > 100 and image.std() > 0.01  # not blank
    from PIL import Image

    with Image.open(swingup_dir / "animation.gif") as gif:
        assert gif.n_frames > 50
    html = (swingup_dir / "meshcat.html").read_text()
    assert "<html" in html.lower() and len(html) > 10_000


def test_swingup_result_json_fields(swingup_dir):
    result = json.loads((swingup_dir / "result.json").read_text())
    for key in ("params", "problem", "solver", "status", "success", "cost", "duration_s", "knots",
                "solve_time_s", "iterations", "evaluations", "boundary_error", "dynamics_error_max",
                "knot_integration_error", "knot_tolerance", "knots_meet_tolerance",
                "replay_final_error", "replay_drift_time_s"):
        assert key in result, key
    assert result["knot_tolerance"] == 0.01  # the default mesh refinement
    assert result["knots_meet_tolerance"] is (result["knot_integration_error"] <= 0.01)
    assert result["success"] is True and result["solver"] == "snopt"
    assert result["knots"] in (21, 41)  # 41: Strategy.densify, where 21 miss the tolerance
    assert result["params"]["masses_kg"] == [1.0, 1.0]
    assert result["params"]["torque_limit_Nm"] == [10.0]
    assert result["boundary_error"] < 1e-6
    assert result["strategy"].startswith(  # --quick's, as it ran
        "6 starts x 2 effort-limit continuations x [Seed(11")
    assert not any("time budget" in note for note in result["notes"])
    calls = [s for s in result["stages"] if s["within_tolerance"] is None]  # not mesh summaries
    assert result["work"]["solver_calls"] == len(calls) >= 1
    assert result["work"]["ipopt_iterations"] == sum(s["iterations"] or 0 for s in calls) > 0
    assert result["work"]["solver_time_s"] == pytest.approx(sum(s["solve_time_s"] for s in calls))


def test_swingup_csvs(swingup_dir):
    with open(swingup_dir / "trajectory.csv") as f:
        rows = list(csv.reader(f))
    knots = json.loads((swingup_dir / "result.json").read_text())["knots"]
    assert rows[0] == ["t", "q1", "q2", "v1", "v2", "u2"] and len(rows) == knots + 1
    last = [float(v) for v in rows[-1]]
    assert last[0] == pytest.approx(4.0) and last[1] == pytest.approx(3.14159265, abs=1e-6)
    with open(swingup_dir / "trajectory_dense.csv") as f:
        dense = list(csv.reader(f))
    assert len(dense) == 4002 and float(dense[2][0]) == pytest.approx(0.001)


def test_swingup_mesh_tolerance_none_keeps_uniform_knots_and_a_miss_warns(capsys, tmp_path):
    out = tmp_path / "uniform"
    code, _, err = run(capsys, "swingup", "--knots", "11", "--mesh-tolerance", "none",
                       "--solver", "snopt", "--quick", "--no-animation", "--out", str(out))
    assert code == 0 and "warning" not in err
    result = json.loads((out / "result.json").read_text())
    assert result["knot_tolerance"] is None and result["knots_meet_tolerance"] is None
    with open(out / "trajectory.csv") as f:
        t = np.array([float(row[0]) for row in list(csv.reader(f))[1:]])
    assert np.allclose(np.diff(t), 0.4)
    code, _, err = run(capsys, "swingup", "--knots", "11", "--mesh-tolerance", "1e-9",
                       "--reject-miss", "none", "--solver", "snopt", "--quick",
                       "--no-animation", "--out", str(tmp_path / "tight"))
    assert code == 0 and "misses its next knot" in err  # a plan, but told it is not that good


def test_swingup_whose_knots_miss_by_more_than_reject_miss_fails(capsys, tmp_path):
    out = tmp_path / "rejected"
    code, _, err = run(capsys, "swingup", "--knots", "11", "--mesh-tolerance", "1e-9",
                       "--reject-miss", "1e-9", "--solver", "snopt", "--quick",
                       "--no-animation", "--out", str(out))
    assert code == 3 and "no swing-up whose knots obey the model was found" in err
    result = json.loads((out / "result.json").read_text())
    assert result["success"] is False and result["knot_integration_error"] > 1e-9


@pytest.mark.parametrize("bad", ["0", "-1", "inf", "nan"])
def test_swingup_refuses_a_reject_miss_that_is_not_positive(capsys, tmp_path, bad):
    out = tmp_path / "never"
    code, _, err = run(capsys, "swingup", f"--reject-miss={bad}", "--out", str(out))
    assert code == 2 and "reject_miss" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_swingup_failure_writes_only_the_result(capsys, tmp_path):
    out = tmp_path / "weak"
    code, _, err = run(capsys, "swingup", "--knots", "11", "--torque-limit", "0.05",
                       "--solver", "snopt", "--quick", "--no-animation", "--out", str(out))
    assert code == 3
    assert "swing-up failed" in err.strip().splitlines()[-1]
    assert sorted(p.name for p in out.iterdir()) == [".drake-acrobot.json", "result.json"]
    result = json.loads((out / "result.json").read_text())
    assert result["success"] is False and result["status"] != "kSolutionFound"
    # It says how far off the limit is: 0.05 N*m is far below what any swing-up needs.
    assert result["least_effort"]["scale"] > 1.0
    assert "least effort limits at which a swing-up" in err and "above them" in err


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--knots", "2"], "knots must be an integer from 3 to 401"),
        (["--duration", "0"], "duration must be finite and > 0"),
        (["--min-duration", "5", "--max-duration", "3"], "exceeds max_duration"),
        (["--duration", "4", "--min-duration", "3", "--max-duration", "5"], "not both"),
        (["--solver", "gurobi"], "invalid choice: 'gurobi'"),
        (["--torque-limit", "-1"], "torque_limit must be finite and > 0"),
        (["--masses", "1", "0"], "masses[2] must be > 0"),
        (["--links", "3", "--lengths", "1", "1"], "--lengths needs 3 values"),
        (["--mesh-tolerance", "0"], "mesh_tolerance must be None or finite and > 0"),
        (["--mesh-tolerance", "tight"], "--mesh-tolerance must be a number or 'none'"),
        (["--workers", "0"], "workers must be None or an integer from 1 to 64"),
        (["--hops", "-1"], "hops must be an integer >= 0"),
        (["--starts", "0"], "--starts must be an integer >= 1, got 0"),
        (["--direct-starts", "-2"], "--direct-starts must be an integer >= 0, got -2"),
        (["--budget", "0"], "--budget must be a number of seconds > 0, got 0"),
        (["--budget", "nan"], "--budget must be a number of seconds > 0, got nan"),
        (["--budget", "soon"], "invalid float value: 'soon'"),
    ],
)
def test_swingup_bad_arguments_fail_before_solving(capsys, tmp_path, argv, words):
    code, _, err = run(capsys, "swingup", *argv, "--out", str(tmp_path / "x"))
    assert code == 2
    assert words in err and len(err.strip().splitlines()) == 1, err
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("argv, starts, hops, budget, direct", [
    ([], None, 0, None, 0), (["--quick"], 6, 0, None, 0),
    (["--starts", "20", "--hops", "4", "--budget", "90"], 20, 4, 90.0, 0),
    (["--quick", "--starts", "3", "--budget", "2.5", "--direct-starts", "8"], 3, 0, 2.5, 8)])
def test_swingup_search_options_reach_the_strategy(monkeypatch, capsys, tmp_path, argv, starts,
                                                   hops, budget, direct):
    import drake_acrobot.pipeline as pipeline
    from drake_acrobot.errors import AcrobotError

    seen = {}

    def scripted(problem, *, strategy, **kwargs):
        seen["strategy"] = strategy
        raise AcrobotError("scripted stop")

    monkeypatch.setattr(pipeline, "run_swingup", scripted)
    code, _, err = run(capsys, "swingup", *argv, "--out", str(tmp_path / "x"))
    assert code == 2 and "scripted stop" in err
    assert seen["strategy"].seed_starts == starts and seen["strategy"].hops == hops
    assert seen["strategy"].budget_s == budget and seen["strategy"].direct_starts == direct


@pytest.mark.parametrize("n", ["2", "3"])
def test_analyze_json(capsys, n):
    code, out, _ = run(capsys, "analyze", "--links", n, "--json")
    data = json.loads(out)
    upright, hanging = data["equilibria"]
    assert code == 0 and upright["equilibrium"] == "upright"
    assert upright["controllability_rank"] == upright["state_dimension"] == 2 * int(n)
    assert len(upright["singular_values"]) == 2 * int(n)
    assert len(upright["unstable_eigenvalues"]) == int(n) and not hanging["unstable_eigenvalues"]


def test_swingup_track_lands_and_open_loop_drifts(capsys, tmp_path):
    out = tmp_path / "track"
    code, stdout, _ = run(capsys, "swingup", "--knots", "21", "--solver", "snopt", "--track",
                          "--quick", "--no-animation", "--out", str(out))
    summary = json.loads(stdout)
    assert code == 0
    assert summary["closed_loop_final_error"] < 1e-2
    assert summary["closed_loop_settle_time_s"] is not None
    assert summary["replay_final_error"] > 0.1  # the open-loop replay drifts off
    result = json.loads((out / "result.json").read_text())
    assert result["replay_closed_loop"]["peak_torque_Nm"] <= 10.0 + 1e-9


def test_simulate_from_a_urdf_file(capsys, tmp_path):
    from drake_acrobot.chains import shipped_urdf_path

    out = tmp_path / "u"
    code, stdout, _ = run(capsys, "simulate", "--urdf", str(shipped_urdf_path(3)), "--duration",
                          "1", "--out", str(out))
    assert code == 0
    assert json.loads((out / "result.json").read_text())["params"]["n_links"] == 3


@pytest.mark.parametrize(
    "text, words",
    [
        ("<robot name='x'><link name='a'>", "malformed URDF"),
        ("", "the URDF is empty"),
    ],
)
def test_broken_urdf_is_one_line_exit_2(capsys, tmp_path, text, words):
    path = tmp_path / "broken.urdf"
    path.write_text(text)
    code, _, err = run(capsys, "simulate", "--urdf", str(path), "--out", str(tmp_path / "o"))
    assert code == 2 and words in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "o").exists()


def test_urdf_and_masses_conflict(capsys, tmp_path):
    from drake_acrobot.chains import shipped_urdf_path

    code, _, err = run(capsys, "simulate", "--urdf", str(shipped_urdf_path(2)), "--masses", "1",
                       "2", "--out", str(tmp_path / "o"))
    assert code == 2 and "drop --masses" in err
    code, _, err = run(capsys, "analyze", "--urdf", str(shipped_urdf_path(2)), "--links", "3")
    assert code == 2 and "has 2 links" in err
