"""Linearization, controllability, LQR balance and TVLQR tracking."""

from __future__ import annotations

import numpy as np
import pytest

from drake_acrobot import AcrobotParams, ProblemError, default_params
from drake_acrobot.control import (
    analyze_equilibrium,
    controllability_matrix,
    design_balance,
    design_tracking,
    linearize_plant,
    simulate_closed_loop,
    upright_report,
    upright_state,
    wrap_state_error,
)
from drake_acrobot.simulate import replay_open_loop
from drake_acrobot.swingup import QUICK, SwingUpProblem, plan_swingup
from drake_acrobot.verify import random_params


@pytest.mark.parametrize("n", [2, 3])
def test_upright_is_controllable_and_unstable(n):
    a = analyze_equilibrium(default_params(n), "upright")
    assert a.rank == a.state_dimension == 2 * n and a.controllable
    assert len(a.unstable) == n  # one saddle pair per link
    assert a.linearization_mismatch < 1e-6  # plant's Linearize vs hand-derived f
    assert 0 < a.min_over_max < 1


@pytest.mark.parametrize("n", [2, 3])
def test_hanging_is_marginally_stable(n):
    a = analyze_equilibrium(default_params(n), "hanging")
    assert len(a.unstable) == 0 and np.allclose(a.eigenvalues.real, 0, atol=1e-6)


@pytest.mark.parametrize("n", [2, 3])
def test_upright_controllable_for_random_parameters(n):
    rng = np.random.default_rng(7)
    for _ in range(5):
        base = random_params(rng, n)
        assert analyze_equilibrium(base, "upright").controllable


def test_controllability_matrix_stacks_the_powers_of_A():
    p = default_params(3)
    A, B = linearize_plant(p, upright_state(p))
    want = np.hstack([np.linalg.matrix_power(A, k) @ B for k in range(6)])
    assert np.allclose(controllability_matrix(A, B), want, rtol=1e-12, atol=1e-9)
    assert np.linalg.matrix_rank(controllability_matrix(A, B)) == 6


def test_removing_actuators_drops_the_rank():
    # Without gravity the upright linearization is a double integrator on the actuated joints only.
    flat = AcrobotParams(masses=(1, 1, 1), lengths=(1, 1, 1), gravity=0.0, actuated_joints=(3,))
    assert analyze_equilibrium(flat, "upright").rank == 2
    flat2 = AcrobotParams(masses=(1, 1, 1), lengths=(1, 1, 1), gravity=0.0)
    assert analyze_equilibrium(flat2, "upright").rank == 4


def test_wrap_state_error():
    e = wrap_state_error([-np.pi, 2 * np.pi + 0.1, 0.0, 1.0], [np.pi, 0, 0, 0], 2)
    assert np.allclose(e, [0.0, 0.1, 0.0, 1.0])


def test_lqr_catches_and_holds_near_upright():
    p = default_params(2)
    balance = design_balance(p)
    # With |u| <= 10 N*m the LQR's basin is small (measured: +-0.03 rad on q1, q2 caught,
    # +-0.05 rad not); start inside it.
    x0 = upright_state(p) + np.array([0.02, -0.02, 0.0, 0.0])
    sim = simulate_closed_loop(p, lambda t, x: balance(x), x0=x0, duration=5.0)
    report = upright_report(sim, p.torque_limit)
    assert report.final_error < 1e-3 and report.upright
    assert report.peak_torque <= 10.0 + 1e-9


def test_lqr_saturates_at_the_limit():
    p = default_params(2)
    balance = design_balance(p)
    u = balance(upright_state(p) + np.array([0.5, 0.5, 2.0, 2.0]))
    assert np.all(np.abs(u) <= 10.0) and np.isclose(abs(u[0]), 10.0)


def test_bad_weights():
    with pytest.raises(ProblemError, match="R must be"):
        design_balance(default_params(2), R=np.zeros((1, 1)))
    with pytest.raises(ProblemError, match="Q must be"):
        design_balance(default_params(2), Q=np.eye(3))
    with pytest.raises(ProblemError, match="unknown equilibrium"):
        analyze_equilibrium(default_params(2), "sideways")


@pytest.fixture(scope="module")
def plan_and_tracker():
    p = default_params(2)
    plan = plan_swingup(SwingUpProblem(p, knots=21), solver="snopt", strategy=QUICK)
    assert plan.success
    return plan, design_tracking(p, plan)


def test_tvlqr_lands_the_plan_and_open_loop_does_not(plan_and_tracker):
    plan, tracker = plan_and_tracker
    p = plan.problem.params
    T = plan.duration_s
    closed = simulate_closed_loop(p, tracker, x0=plan.x[0], duration=T + 5.0)
    report = upright_report(closed, p.torque_limit)
    assert report.final_error < 1e-2 and report.upright and report.settle_time_s < T + 5.0
    assert report.peak_torque <= 10.0 + 1e-9
    opened = replay_open_loop(p, u_trajectory=plan.u_trajectory, x0=plan.x[0], duration=T + 5.0)
    assert not upright_report(opened, p.torque_limit).upright


@pytest.mark.parametrize(
    "masses, lengths, dq, noise",
    [((1.02, 0.98), (1.0, 1.0), 0.0, 0.0), ((1.0, 1.0), (1.0, 1.0), 0.02, 0.0),
     ((1.0, 1.0), (1.0, 1.0), 0.0, 0.05)],
)
def test_tvlqr_survives_small_model_errors(plan_and_tracker, masses, lengths, dq, noise):
    # A small seeded set; the full 10 % / 0.05 rad sweep is benchmarks/robustness.py.
    plan, tracker = plan_and_tracker
    true = AcrobotParams(masses=masses, lengths=lengths, torque_limit=10.0)
    x0 = plan.x[0] + np.array([dq, -dq, 0.0, 0.0])
    closed = simulate_closed_loop(true, tracker, x0=x0, duration=plan.duration_s + 5.0,
                                  torque_noise=noise, seed=1)
    assert upright_report(closed, 10.0, tolerance=5e-2).upright
