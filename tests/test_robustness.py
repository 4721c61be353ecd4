"""The robustness protocol: its plant, its cases, its measurement and motor model, its scores,
and sweeps on Dask that resume and survive a lost worker."""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drake_acrobot import default_params
from drake_acrobot.chains import DFKI_C1_MODEL_1_0, dfki_acrobot
from drake_acrobot.dynamics import ChainDynamics
from drake_acrobot.robustness import (
    CRITERIA,
    Case,
    Protocol,
    Scales,
    TruePlant,
    model_parameters,
    perturbation_profile,
    protocol_cases,
    run_case,
    scores,
)
from drake_acrobot.sweep import read_store, run_sweep
from drake_acrobot.verify import random_params


@pytest.mark.parametrize("n", [2, 3])
def test_the_nominal_true_plant_is_the_chains_own_model(n):
    rng = np.random.default_rng(n)
    for _ in range(3):
        p = random_params(rng, n, point_masses=False)
        f, model = TruePlant.nominal(p).dynamics(), ChainDynamics(p)
        for _ in range(5):
            x, u = rng.normal(0, 2, 2 * n), rng.normal(0, 3, p.n_inputs)
            assert np.allclose(f(x, model.B @ u), model.dynamics(x, u), rtol=1e-10, atol=1e-10)


def test_the_true_plant_is_the_double_pendulum_projects_plant():
    # Its plant.py: inertias about the joints, b v + cf arctan(100 v) friction, and the motors'
    # rotor inertia M += Ir [[gr^2 + 1, -gr], [-gr, gr^2]] (gear ratio 6).
    d = DFKI_C1_MODEL_1_0
    (m1, m2), (l1, _), (r1, r2), (I1, I2), g = d["m"], d["l"], d["r"], d["I"], d["g"]
    Ir, gr, b, cf = 7e-5, 6.0, (0.03, -0.02), (0.1, -0.15)
    plant = TruePlant.nominal(dfki_acrobot())
    for name, value in (("Ir", Ir), ("b1", b[0]), ("b2", b[1]), ("cf1", cf[0]), ("cf2", cf[1])):
        plant = plant.varied(name, value)
    f = plant.dynamics()
    rng = np.random.default_rng(1)
    for _ in range(10):
        x, tau = rng.normal(0, 2, 4), rng.normal(0, 2, 2)
        q1, q2, v1, v2 = x
        c2, s2 = np.cos(q2), np.sin(q2)
        M = np.array([[I1 + I2 + m2 * l1**2 + 2 * m2 * l1 * r2 * c2 + gr**2 * Ir + Ir,
                       I2 + m2 * l1 * r2 * c2 - gr * Ir],
                      [I2 + m2 * l1 * r2 * c2 - gr * Ir, I2 + gr**2 * Ir]])
        C = np.array([[-2 * m2 * l1 * r2 * s2 * v2, -m2 * l1 * r2 * s2 * v2],
                      [m2 * l1 * r2 * s2 * v1, 0.0]])
        G = np.array([-m1 * g * r1 * np.sin(q1) - m2 * g * (l1 * np.sin(q1) + r2 * np.sin(q1 + q2)),
                      -m2 * g * r2 * np.sin(q1 + q2)])
        F = np.array(b) * x[2:] + np.array(cf) * np.arctan(100 * x[2:])
        want = np.linalg.solve(M, G + tau - C @ x[2:] - F)
        assert np.allclose(f(x, tau)[2:], want, rtol=1e-10, atol=1e-10)


def test_model_variations_follow_the_projects_semantics():
    nominal = TruePlant.nominal(dfki_acrobot())
    heavier = nominal.varied("m2", 1.2)
    assert heavier.masses[1] == pytest.approx(1.2 * nominal.masses[1])
    assert heavier.com == nominal.com and heavier.joint_inertias == nominal.joint_inertias
    moment = nominal.varied("m1r1", 0.8)
    assert moment.masses == nominal.masses and moment.com[0] == pytest.approx(0.8 * 0.2)
    assert nominal.varied("I2", 1.1).joint_inertias[1] == pytest.approx(1.1 * 0.05086984812807257)
    assert nominal.varied("b1", -0.1).damping == (-0.1, 0.0)  # added, of either sign
    assert nominal.varied("cf2", 0.2).coulomb == (0.0, 0.2)
    assert nominal.varied("Ir", 1e-4).rotor_inertia == 1e-4
    with pytest.raises(ValueError, match="unknown model parameter"):
        nominal.varied("x3", 1.0)


def test_the_protocol_has_the_projects_cases_for_its_acrobot():
    p = dfki_acrobot()
    assert Scales.of(p) == Scales(1.0, 1.0, pytest.approx(1.0))
    assert model_parameters(p) == ["Ir", "m1r1", "I1", "b1", "cf1", "m2r2", "I2", "m2", "b2",
                                   "cf2"]
    cases = protocol_cases(p)
    count = {c: sum(k.criterion == c for k in cases) for c in CRITERIA}
    assert count == {"model": 210, "measurement_noise": 210, "u_noise": 210,
                     "u_responsiveness": 21, "delay": 21, "perturbation": 50}
    assert len({c.key for c in cases}) == len(cases)
    values = {c.name: [] for c in cases}
    for c in cases:
        values[c.name].append(c.value)
    assert np.allclose(values["Ir"], np.linspace(0, 1e-4, 21) * Scales.of(p).inertia)
    assert np.allclose(values["b1"], np.linspace(-0.1, 0.1, 21))
    assert np.allclose(values["m2"], np.linspace(0.75, 1.25, 21))
    assert np.allclose(values["k"], np.linspace(0.1, 2.0, 21))
    assert np.allclose(values["delay"], np.linspace(0, 0.04, 21))
    noise = [c for c in cases if c.criterion == "u_noise"]
    assert sorted({c.value for c in noise}) == pytest.approx(np.linspace(0, 1.1, 21))
    assert protocol_cases(p) == cases  # seeded: the same cases every time
    with pytest.raises(ValueError, match="unknown criterion"):
        protocol_cases(p, criteria=["wind"])


def test_perturbations_are_three_pulses_per_joint_a_second_apart():
    profile = perturbation_profile(2, 5000, 0.002, 10.0, seed=3, scales=Scales())
    assert profile.shape == (5000, 2)
    peaks = []
    for j in range(2):
        column = np.abs(profile[:, j])
        assert 0.5 - 1e-9 <= column.max() <= 5.0 + 1e-9
        peaks.append(column)
    assert not np.allclose(profile, perturbation_profile(2, 5000, 0.002, 10.0, 4, Scales()))


class Recorder:
    """Commands a constant torque and records what it was shown."""

    def __init__(self, u):
        self.u, self.seen = np.asarray(u, dtype=float), []

    def reset(self):
        self.seen = []

    def __call__(self, t, x):
        self.seen.append(np.array(x))
        return self.u


SHORT = Protocol(t_final=0.2)


def test_the_delayed_measurement_is_the_state_of_that_many_steps_before():
    p = dfki_acrobot()
    case = Case("delay", "delay", 0.01, 0)  # 5 steps of 2 ms
    out = run_case(p, Recorder([1.0]), case, SHORT, trace=True)
    x, seen = out["x"], out["measured"]
    assert np.allclose(seen[10], x[10 - 5]) and np.allclose(seen[3], x[0])


def test_the_motor_responds_by_the_protocols_law_and_clips_at_its_limit():
    p = dfki_acrobot()
    out = run_case(p, Recorder([4.0]), Case("u_responsiveness", "k", 0.5, 0), SHORT, trace=True)
    applied = out["applied"][:, 0]
    assert np.allclose(applied[:4], 4.0 * (1 - 0.5 ** np.arange(1, 5)))
    out = run_case(p, Recorder([9.0]), Case("u_responsiveness", "k", 1.0, 0), SHORT, trace=True)
    assert np.allclose(out["applied"], 6.0)  # the elbow's limit
    noisy = run_case(p, Recorder([0.0]), Case("measurement_noise", "sigma", 0.3, 0, 0, 5), SHORT,
                     trace=True)
    e = noisy["measured"] - noisy["x"][:-1]
    assert np.allclose(e[:, :2], 0.0) and 0.2 < np.std(e[:, 2:]) < 0.4  # speeds only


def test_success_is_the_final_state_within_the_tolerances():
    p = dfki_acrobot()
    out = run_case(p, Recorder([0.0]), Case("delay", "delay", 0.0, 0), SHORT)
    assert out["success"] is False and abs(out["final_error"][0]) == pytest.approx(np.pi)


def test_scores_follow_the_protocol():
    rows = ([{"criterion": "model", "index": i, "success": i < 3} for i in range(4)]
            + [{"criterion": "u_noise", "index": i // 3, "success": s}
               for i, s in enumerate([True, True, False, True, False, False])])
    out = scores(rows, ("model", "u_noise"))
    assert out["criteria"]["model"]["score"] == 0.75
    assert out["criteria"]["u_noise"]["score"] == 0.5  # level 0: 2 of 3, level 1: 1 of 3
    assert out["overall"] == pytest.approx(0.625)


# ---------------------------------------------------------------------------- sweeps
def square(case):
    return {"key": case.key, "value": case.value ** 2}


def dies_once(marker: str, case):
    """Kills its own worker process the first time it meets case 2 (a lost worker)."""
    if case.index == 2 and not os.path.exists(marker):
        Path(marker).write_text("the worker died here")
        os._exit(1)
    return square(case)


CASES = [Case("delay", "delay", float(i), i) for i in range(6)]


def test_a_sweep_keeps_each_result_and_resumes_where_it_stopped(tmp_path):
    store = tmp_path / "cases.jsonl"
    done = run_sweep(CASES[:3], square, store=store, workers=0, progress=False)
    assert [r["value"] for r in done] == [0.0, 1.0, 4.0]
    ran = []

    def counting(case):
        ran.append(case.key)
        return square(case)

    results = run_sweep(CASES, counting, store=store, workers=0, progress=False)
    assert ran == [c.key for c in CASES[3:]]  # only the missing ones
    assert [r["value"] for r in results] == [float(i * i) for i in range(6)]
    assert len(store.read_text().splitlines()) == 6
    with open(store, "a") as torn:
        torn.write('{"key": "half a lin')  # a crash mid-write
    assert len(read_store(store)) == 6


def test_a_worker_lost_mid_sweep_has_its_case_rerun_and_counted_once(tmp_path):
    store, marker = tmp_path / "cases.jsonl", str(tmp_path / "died")
    results = run_sweep(CASES, dies_once, store=store, workers=2, progress=False,
                        shared=(marker,))
    assert os.path.exists(marker)  # a worker did die, mid-case
    assert [r["value"] for r in results] == [float(i * i) for i in range(6)]
    keys = [json.loads(line)["key"] for line in store.read_text().splitlines()]
    assert sorted(keys) == sorted(c.key for c in CASES)  # every case, each once


def test_the_same_sweep_on_one_and_two_dask_workers_scores_the_same(tmp_path):
    from drake_acrobot.controllers import make_controller
    from drake_acrobot.robustness import case_task
    from drake_acrobot.swingup import QUICK, SwingUpProblem, plan_swingup

    p = default_params(2)
    protocol = Protocol(values=2, repetitions=2, perturbations=2, t_final=6.0)
    plan = plan_swingup(SwingUpProblem(p), strategy=QUICK)
    law = make_controller("tvlqr", p, dt=protocol.dt, plan=plan)
    cases = protocol_cases(p, protocol)
    one = run_sweep(cases, case_task, store=tmp_path / "one.jsonl", workers=1, progress=False,
                    shared=(p, law, protocol))
    two = run_sweep(cases, case_task, store=tmp_path / "two.jsonl", workers=2, progress=False,
                    shared=(p, law, protocol))
    assert scores(one) == scores(two)
    assert [r["success"] for r in one] == [r["success"] for r in two]


def test_the_robustness_command_writes_scores_and_pictures_and_resumes(capsys, tmp_path):
    from drake_acrobot.cli import main

    out = tmp_path / "rb"
    argv = ["robustness", "--links", "2", "--controller", "tvlqr", "--values", "2",
            "--repetitions", "1", "--perturbations", "1", "--workers", "0", "--quick",
            "--out", str(out)]
    assert main(argv) == 0
    first = json.loads(capsys.readouterr().out)
    data = json.loads((out / "scores.json").read_text())
    assert set(data["criteria"]) == set(CRITERIA) and 0 <= data["overall"] <= 1
    assert data["overall"] == pytest.approx(np.mean([v["score"] for v in
                                                     data["criteria"].values()]))
    assert len(data["cases"]) == len((out / "cases.csv").read_text().splitlines()) - 1
    for png in ("scores.png", "criteria.png"):
        assert (out / png).stat().st_size > 10_000
    assert main(argv) == 0  # the same command again: every case is kept already
    again = json.loads(capsys.readouterr().out)
    assert again["resumed"] is True and again["overall"] == first["overall"]
    other = argv[:4] + ["mpc"] + argv[5:]
    assert main(other) == 2  # a sweep of another controller: refused
    assert "holds a sweep of another" in capsys.readouterr().err


def test_the_energy_controller_holds_the_elbow_straight_by_feedback_linearization():
    from drake_acrobot.controllers import energy_shaping_for

    params = dfki_acrobot()
    law = energy_shaping_for(params)
    law.k_e, law.difference = 0.0, False  # the partial feedback linearization alone
    law.limits = np.array([1e6])
    rng = np.random.default_rng(3)
    dynamics = ChainDynamics(params)
    for _ in range(5):
        x = np.r_[rng.uniform(-0.5, 0.5, 2), rng.uniform(-1, 1, 2)]  # far from upright
        law.reset()
        u = law(0.0, x)
        vdot2 = dynamics.dynamics(x, u)[3]
        assert vdot2 == pytest.approx(-law.k_p * x[1] - law.k_d * x[3], rel=1e-9, abs=1e-9)


def test_the_energy_controller_sees_speeds_only_through_the_measured_angles():
    from drake_acrobot.controllers import energy_shaping_for

    law = energy_shaping_for(dfki_acrobot())
    angles = [np.array([0.3, -0.2]), np.array([0.31, -0.21])]
    outputs = []
    for speeds in (np.zeros(2), np.array([5.0, -7.0])):  # the same angles, other speeds
        law.reset()
        law(0.0, np.r_[angles[0], 0.0, 0.0])
        outputs.append(law(0.002, np.r_[angles[1], speeds]))
    assert outputs[0] == pytest.approx(outputs[1], abs=0)


def test_the_energy_controller_swings_the_dfki_acrobot_up_and_balances_it():
    from drake_acrobot.controllers import make_controller

    params = dfki_acrobot()
    law = make_controller("energy", params, dt=0.002)
    nominal = Case("model", "Ir", 0.0, 0, 0, 0)
    out = run_case(params, law, nominal, Protocol(), trace=True)
    assert out["success"], out["final_error"]
    assert np.max(np.abs(out["applied"])) <= 6.0
    error = np.abs((out["x"][:, 0] - np.pi + np.pi) % (2 * np.pi) - np.pi)
    assert np.all(error[-500:] < 0.01)  # upright for the last second, not passing through


@pytest.mark.parametrize("name", ["energy", "adaptive-energy"])
@pytest.mark.parametrize("argv", [["--links", "3"], ["--links", "2", "--actuated", "1"]])
def test_the_energy_controllers_refuse_other_chains_before_any_work(capsys, tmp_path, argv,
                                                                    name):
    from drake_acrobot.cli import main

    out = tmp_path / "rb"
    assert main(["robustness", *argv, "--controller", name, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{name} controller is for 2-link acrobots" in err and len(err.splitlines()) == 1
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_the_replanning_controller_reports_each_solve_against_its_period():
    from drake_acrobot.controllers import Replanning, make_controller

    params = dfki_acrobot()
    law = make_controller("mpc", params, dt=0.002)
    assert isinstance(law, Replanning) and law.period == pytest.approx(0.05)
    protocol = Protocol(t_final=0.2)
    nominal = Case("model", "Ir", 0.0, 0, 0, 0)
    for _ in range(2):  # a second case counts its own solves only
        out = run_case(params, law, nominal, protocol)
        assert out["solves"] == 4 and out["control_period_s"] == law.period  # t = 0, .05, .1, .15
        assert 0.0 < out["solve_median_s"] <= out["solve_max_s"]
        assert 0 <= out["solves_over_period"] <= out["solves"]
        assert out["solves_failed"] + out["solves_rejected"] <= out["solves"]
    summary = scores([out, {**out, "solve_max_s": 1.0, "solves_over_period": 4}], ["model"])
    assert summary["solves"] == {"control_period_s": law.period, "count": 8,
                                 "median_of_case_medians_s": out["solve_median_s"],
                                 "max_s": 1.0, "over_period": out["solves_over_period"] + 4,
                                 "failed": 2 * out["solves_failed"],
                                 "rejected": 2 * out["solves_rejected"]}
    assert "solves" not in scores([{k: v for k, v in out.items() if "solve" not in k}], ["model"])
    unchecked = replace(law, accept=None)
    out = run_case(params, unchecked, nominal, protocol)
    assert out["solves_rejected"] == 0 and out["solves_failed"] < out["solves"]  # solved, used


def test_a_replan_that_misses_the_dynamics_is_not_tracked():
    from drake_acrobot.controllers import make_controller

    params = dfki_acrobot()
    law = make_controller("mpc", params, dt=0.002)
    strict = replace(law, accept=0.0)  # no plan's knots integrate exactly: every one rejected
    strict.reset()
    rng = np.random.default_rng(3)
    for t in (0.0, 0.05, 0.1):
        x = law.tracking.x0[round(t / 0.002)] + rng.normal(0.0, 0.05, 4)
        np.testing.assert_array_equal(strict(t, x), law.tracking(t, x))
    record = strict.solve_record()
    assert record["solves"] == 3
    assert record["solves_rejected"] + record["solves_failed"] == 3


def test_every_planned_controller_lands_the_dfki_acrobot_on_its_nominal_model():
    # (a 20 ms speed filter once made a tracking controller fall even here)
    from drake_acrobot.controllers import PLANNED, make_controller
    from drake_acrobot.strategy import QUICK
    from drake_acrobot.swingup import SwingUpProblem, plan_swingup

    params = dfki_acrobot()
    plan = plan_swingup(SwingUpProblem(params), strategy=QUICK)
    assert plan.success, plan.status
    nominal = Case("model", "Ir", 0.0, 0, 0, 0)
    for name in PLANNED:
        out = run_case(params, make_controller(name, params, dt=0.002, plan=plan), nominal)
        assert out["success"], (name, out["final_error"])
