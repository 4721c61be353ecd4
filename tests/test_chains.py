"""Chains a user brings: read exactly from their URDF (or refused), simulated and planned as
Drake would on the file itself."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_acrobot import AcrobotParams, acrobot_urdf
from drake_acrobot.chains import drake_acrobot_urdf_path, shipped_urdf_path
from drake_acrobot.cli import main
from drake_acrobot.plant import load_acrobot


def run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exit_:
        code = exit_.code
    out, err = capsys.readouterr()
    return code, out, err


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in row] for row in rows[1:]])


def drake_on_the_file(path, x0, duration):
    """Drake's own simulation of the file's plant, no actuation, RK3 at 1e-12."""
    plant = load_acrobot(urdf_path=path).plant
    simulator = Simulator(plant)
    context = simulator.get_mutable_context()
    plant.SetPositionsAndVelocities(context, x0)
    if plant.num_actuators():
        plant.get_actuation_input_port().FixValue(context, np.zeros(plant.num_actuators()))
    simulator.get_mutable_integrator().set_target_accuracy(1e-12)
    simulator.AdvanceTo(duration)
    return plant.GetPositionsAndVelocities(context)


DAMPED = AcrobotParams(masses=(0.7, 1.3, 0.4), lengths=(0.6, 0.9, 0.5), com=(0.3, -0.1, 0.45),
                       inertias=(0.02, 0.05, 0.01), damping=(0.5, 0.05, 0.2), axes=(1, -1, 1),
                       actuated_joints=(2, 3), torque_limit=(5.0, 10.0))


@pytest.fixture(scope="module")
def damped_urdf(tmp_path_factory):
    path = tmp_path_factory.mktemp("chains") / "damped.urdf"
    path.write_text(acrobot_urdf(DAMPED))
    return path


@pytest.mark.parametrize("which", ["drake", "damped", "dfki_acrobot", "chain_5link"])
def test_an_accepted_urdf_simulates_as_drake_does_on_the_file(capsys, tmp_path, damped_urdf,
                                                              which):
    path = {"drake": drake_acrobot_urdf_path(), "damped": damped_urdf}.get(which)
    path = path or shipped_urdf_path(which)
    n = load_acrobot(urdf_path=path).n_links
    q0 = np.r_[np.pi / 3, 0.2 * np.ones(n - 1)]
    code, _, _ = run(capsys, "simulate", "--urdf", path, "--q0", *q0, "--duration", 3,
                     "--out", tmp_path / "o")
    assert code == 0
    _, rows = read_csv(tmp_path / "o" / "trajectory.csv")
    assert rows[-1, 0] == pytest.approx(3.0)
    want = drake_on_the_file(path, np.r_[q0, np.zeros(n)], 3.0)
    assert np.max(np.abs(rows[-1, 1:] - want)) < 1e-5  # the CSV's 10 digits, 3 s of chaos
    result = json.loads((tmp_path / "o" / "result.json").read_text())
    assert result["energy_drift_relative"] < 1e-6  # damping's share accounted for


def _hermite_simpson_defects(path, t, x, u):
    """|xdot_c - f(x_c, u_c)| of every segment, f from Drake's plant of the file itself."""
    model = load_acrobot(urdf_path=path)
    plant, context = model.plant, model.plant.CreateDefaultContext()

    def f(xi, ui):
        plant.SetPositionsAndVelocities(context, xi)
        plant.get_actuation_input_port().FixValue(context, ui)
        return plant.EvalTimeDerivatives(context).CopyToVector()

    fk = np.array([f(xi, ui) for xi, ui in zip(x, u, strict=True)])
    worst = []
    for k in range(len(t) - 1):
        h = t[k + 1] - t[k]
        xc = 0.5 * (x[k] + x[k + 1]) + h / 8 * (fk[k] - fk[k + 1])
        xdc = 1.5 / h * (x[k + 1] - x[k]) - 0.25 * (fk[k] + fk[k + 1])
        worst.append(np.max(np.abs(xdc - f(xc, 0.5 * (u[k] + u[k + 1])))))
    return np.array(worst)


def test_swingup_of_drakes_own_acrobot(capsys, tmp_path):
    path = drake_acrobot_urdf_path()
    out = tmp_path / "drake"
    code, stdout, err = run(capsys, "swingup", "--urdf", path, "--torque-limit", 8,
                            "--quick", "--no-animation", "--out", out)
    assert code == 0, err
    assert "--torque-limit 8.0 overrides" in err  # the file has no effort limit; said so
    header, rows = read_csv(out / "trajectory.csv")
    assert header == ["t", "q1", "q2", "v1", "v2", "u2"]
    t, x, u = rows[:, 0], rows[:, 1:5], rows[:, 5:]
    assert np.max(np.abs(u)) <= 8.0 + 1e-9
    assert np.max(_hermite_simpson_defects(path, t, x, u)) < 1e-4  # CSV digits
    result = json.loads(stdout)
    assert result["success"] and result["boundary_error"] < 1e-6
    params = json.loads((out / "result.json").read_text())["params"]
    assert params["damping_N_m_s_per_rad"] == [0.1, 0.1] and params["axes_y"] == [1, 1]


def test_per_joint_effort_limits_from_the_file_hold(capsys, tmp_path, damped_urdf):
    code, _, err = run(capsys, "swingup", "--urdf", damped_urdf, "--knots", 21, "--duration", 3,
                       "--mesh-tolerance", "none", "--no-animation", "--out", tmp_path / "p")
    assert code in (0, 3), err  # planned, or the solve failed and says so
    result = json.loads((tmp_path / "p" / "result.json").read_text())
    assert result["params"]["torque_limit_Nm"] == [5.0, 10.0]
    if code == 0:
        _, rows = read_csv(tmp_path / "p" / "trajectory.csv")
        assert np.max(np.abs(rows[:, 7])) <= 5.0 + 1e-9 and np.max(np.abs(rows[:, 8])) <= 10 + 1e-9
        assert "overrides" not in err


@pytest.mark.parametrize("quick", [pytest.param(False, marks=pytest.mark.slow), True])
def test_swingup_of_four_links(capsys, tmp_path, quick):
    out = tmp_path / "four"
    code, stdout, err = run(capsys, "swingup", "--links", 4, "--no-animation", "--out", out,
                            *(["--quick"] if quick else []))
    assert code == 0, err
    result = json.loads(stdout)
    assert result["knots"] == 81 and result["knot_integration_error"] <= 0.01
    header, rows = read_csv(out / "trajectory.csv")
    assert header[-3:] == ["u2", "u3", "u4"] and np.max(np.abs(rows[:, -3:])) <= 10 + 1e-9


@pytest.mark.parametrize("argv", [["--links", 4], ["--links", 6],
                                  ["--urdf", drake_acrobot_urdf_path()],
                                  ["--urdf", shipped_urdf_path("dfki_acrobot")]])
def test_verify_any_chain(capsys, argv):
    code, out, _ = run(capsys, "verify", *argv, "--samples", 30, "--json")
    report = json.loads(out)
    assert code == 0 and report["passed"] and max(report["model"].values()) < 1e-10


def test_analyze_applies_actuated_over_the_file_and_says_so(capsys):
    code, out, err = run(capsys, "analyze", "--urdf", shipped_urdf_path(2), "--actuated", 1,
                         "--json")
    assert code == 0 and "--actuated 1 overrides" in err
    data = json.loads(out)
    assert data["params"]["actuated_joints"] == [1]  # a pendubot now
    assert data["equilibria"][0]["controllable"]


def test_a_passive_urdf_simulates_but_does_not_plan(capsys, tmp_path):
    text = acrobot_urdf(AcrobotParams(actuated_joints=()))
    path = tmp_path / "passive.urdf"
    path.write_text(text)
    code, _, _ = run(capsys, "simulate", "--urdf", path, "--duration", 1, "--out", tmp_path / "s")
    assert code == 0
    code, _, err = run(capsys, "swingup", "--urdf", path, "--out", tmp_path / "w")
    assert code == 2 and "no actuated joint" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "w").exists()


def test_the_shipped_dfki_urdf_is_recognized_as_the_dfki_acrobot():
    # read back through Drake, its inertias differ from dfki_acrobot() in the last bits
    from dataclasses import replace

    from drake_acrobot.chains import dfki_acrobot, is_dfki_acrobot
    from drake_acrobot.plant import read_chain

    read = read_chain(load_acrobot(urdf_path=shipped_urdf_path("dfki_acrobot")))
    assert is_dfki_acrobot(read) and is_dfki_acrobot(dfki_acrobot())
    nominal = dfki_acrobot()
    assert not is_dfki_acrobot(replace(nominal, masses=(nominal.masses[0], 0.63)))
    assert not is_dfki_acrobot(replace(nominal, torque_limit=5.0))
    assert not is_dfki_acrobot(AcrobotParams())
