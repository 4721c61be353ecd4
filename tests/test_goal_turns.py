"""Goals whose elbows end whole revolutions round (``SwingUpProblem.goal_turns``), and the
search for the cheapest of them (``plan_cheapest_goal``)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np
import pytest

from drake_acrobot import ProblemError, default_params
from drake_acrobot import swingup as su
from drake_acrobot.cli import main
from drake_acrobot.control import wrap_state_error
from drake_acrobot.swingup import (
    QUICK,
    SwingUpProblem,
    goal_choices,
    goal_label,
    plan_cheapest_goal,
    plan_swingup,
)


def test_the_goal_takes_the_elbows_turns():
    problem = SwingUpProblem(default_params(3), goal_turns=(0, -1))
    assert np.allclose(problem.x_goal, [np.pi, 0.0, -2 * np.pi, 0, 0, 0])
    assert problem.to_dict()["goal_turns"] == [0, -1]
    # every goal is the same upright pose at rest
    assert np.allclose(wrap_state_error(problem.x_goal, SwingUpProblem(
        default_params(3)).x_goal, 3), 0.0)
    assert SwingUpProblem(default_params(2)).to_dict()["goal_turns"] == [0]
    assert SwingUpProblem(default_params(3)) == SwingUpProblem(default_params(3), goal_turns=(0, 0))
    assert np.allclose(SwingUpProblem(default_params(2)).x_goal, [np.pi, 0, 0, 0])


@pytest.mark.parametrize("kwargs, words", [
    (dict(goal_turns=(1, 0)), "needs 1 value(s), one per elbow of the 2-link chain, got 2"),
    (dict(goal_turns=(0.5,)), "q2's must be a whole number of revolutions"),
    (dict(goal_turns=(True,)), "q2's must be a whole number of revolutions"),
    (dict(goal_turns=(4,)), "from -3 to 3, got 4"),
    (dict(goal_turns=1), "goal_turns must be a tuple"),
    (dict(goal_turns=(-1,), angle_bound=3.0), "q2's goal -6.283 rad lies outside angle_bound 3"),
])
def test_bad_goal_turns_are_refused(kwargs, words):
    with pytest.raises(ProblemError) as err:
        SwingUpProblem(default_params(2), **kwargs)
    assert words in str(err.value)


def test_goal_choices_are_every_combination_fewest_turns_first():
    two = goal_choices(SwingUpProblem(default_params(2)))
    assert [p.goal_turns for p in two] == [(0,), (-1,), (1,)]
    three = goal_choices(SwingUpProblem(default_params(3)))
    assert len(three) == 9 and three[0].goal_turns == (0, 0)
    assert sorted(p.goal_turns for p in three) == sorted(
        (a, b) for a in (-1, 0, 1) for b in (-1, 0, 1))
    assert [sum(map(abs, p.goal_turns)) for p in three] == sorted(
        sum(map(abs, p.goal_turns)) for p in three)
    bounded = goal_choices(SwingUpProblem(default_params(2), angle_bound=3.0))
    assert [p.goal_turns for p in bounded] == [(0,)]
    with pytest.raises(ProblemError, match="no goal with elbow turns"):
        goal_choices(SwingUpProblem(default_params(2), angle_bound=3.0), turns=(1,))
    with pytest.raises(ProblemError, match="whole revolutions"):
        goal_choices(SwingUpProblem(default_params(2)), turns=(0.5,))
    assert goal_label(three[0]) == "q2 = 0, q3 = 0"
    assert goal_label(SwingUpProblem(default_params(2), goal_turns=(-1,))) == "q2 = -2 pi"
    assert goal_label(SwingUpProblem(default_params(2), goal_turns=(2,))) == "q2 = 4 pi"


@dataclass(frozen=True)
class _Plan:
    """What plan_cheapest_goal reads of a plan."""

    problem: SwingUpProblem
    success: bool
    cost: float
    knots_meet_tolerance: bool | None
    solve_time_s: float = 1.0
    notes: tuple = field(default=())
    work: dict = field(default_factory=lambda: {"solver_calls": 2, "ipopt_iterations": 30,
                                                "solver_time_s": 1.5})


@pytest.mark.parametrize("outcomes, chosen", [
    # by goal (0, -1, +1): (success, cost, knots meet their tolerance)
    ({0: (True, 54.0, True), -1: (True, 48.4, True), 1: (True, 52.4, True)}, -1),
    ({0: (True, 54.0, True), -1: (True, 48.4, False), 1: (True, 52.4, True)}, 1),
    ({0: (False, np.nan, None), -1: (True, 60.0, True), 1: (False, np.nan, None)}, -1),
    ({0: (False, np.nan, None), -1: (False, np.nan, None), 1: (False, np.nan, None)}, 0),
])
def test_the_cheapest_goal_is_chosen_from_scripted_plans(monkeypatch, outcomes, chosen):
    asked = []

    def scripted(problem, **_kwargs):
        asked.append(problem.goal_turns)
        success, cost, meets = outcomes[problem.goal_turns[0]]
        return _Plan(problem, success, cost, meets, notes=("own note",))

    monkeypatch.setattr(su, "plan_swingup", scripted)
    plan = plan_cheapest_goal(SwingUpProblem(default_params(2)))
    assert asked == [(0,), (-1,), (1,)]
    assert plan.problem.goal_turns == (chosen,)
    assert plan.work == {"solver_calls": 6, "ipopt_iterations": 90, "solver_time_s": 4.5}
    assert plan.notes[0] == "own note" and plan.notes[-1].startswith("goal search over 3 goal")
    assert plan.notes[-1].count("(chosen)") == 1
    assert f"{goal_label(plan.problem)}: " in plan.notes[-1].split("(chosen)")[0]
    note = plan.notes[-1]
    for turns, (success, cost, meets) in outcomes.items():
        label = goal_label(SwingUpProblem(default_params(2), goal_turns=(turns,)))
        entry = f"{label}: no plan" if not success else f"{label}: {cost:.4g}" + (
            " (knots miss their tolerance)" if meets is False else "")
        assert entry in note


def test_a_plan_to_a_turned_goal_ends_there_and_obeys_the_dynamics():
    problem = SwingUpProblem(default_params(2), goal_turns=(-1,))
    plan = plan_swingup(problem, solver="snopt", strategy=QUICK)
    assert plan.success, plan.status
    assert np.allclose(plan.x[-1], [np.pi, -2 * np.pi, 0.0, 0.0], atol=1e-6)
    assert plan.boundary_error < 1e-6 and np.max(np.abs(plan.u)) <= 10.0 + 1e-9
    assert plan.knots_meet_tolerance, plan.knot_integration_error


def _cli(capsys, *argv):
    try:
        code = main(list(argv))
    except SystemExit as exit_:
        code = exit_.code
    return code, *capsys.readouterr()


@pytest.mark.parametrize("argv, words", [
    (["--goal-turns", "1", "0"], "needs 1 value(s), one per elbow"),
    (["--goal-turns", "half"], "--goal-turns takes whole revolutions"),
    (["--goal-turns", "-1", "--angle-bound", "3"], "lies outside angle_bound"),
    (["--goal-turns", "any", "1"], "--goal-turns takes whole revolutions"),
])
def test_bad_goal_turns_exit_2_before_any_work(capsys, tmp_path, argv, words):
    out = tmp_path / "out"
    code, _, err = _cli(capsys, "swingup", "--links", "2", "--out", str(out), *argv)
    assert code == 2 and words in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_the_cli_searches_the_goals_and_says_which_it_took(capsys, tmp_path, monkeypatch):
    from drake_acrobot import pipeline
    from drake_acrobot.simulate import compare_to_plan

    searched = []

    def scripted(problem, *, turns, **kwargs):  # the search's outcome: the goal q2 = 2 pi
        searched.append(turns)
        return plan_swingup(SwingUpProblem(problem.params, goal_turns=(1,)),
                            solver=kwargs["solver"], strategy=kwargs["strategy"])

    goals = []

    def compare(sim, x_plan, x_goal, t_end):
        goals.append(np.asarray(x_goal))
        return compare_to_plan(sim, x_plan, x_goal, t_end)

    monkeypatch.setattr(pipeline, "plan_cheapest_goal", scripted)
    monkeypatch.setattr(pipeline, "compare_to_plan", compare)
    out = tmp_path / "out"
    code, stdout, _ = _cli(capsys, "swingup", "--links", "2", "--quick", "--goal-turns", "any",
                           "--out", str(out), "--no-animation")
    assert code == 0 and searched == [(-1, 0, 1)]
    assert json.loads(stdout.strip().splitlines()[-1])["goal_turns"] == [1]
    result = json.loads((out / "result.json").read_text())
    assert result["problem"]["goal_turns"] == [1]
    assert np.allclose(result["problem"]["x_goal"], [np.pi, 2 * np.pi, 0, 0])
    assert len(goals) == 1 and np.allclose(goals[0], [np.pi, 2 * np.pi, 0, 0])  # the goal taken


@pytest.mark.parametrize("n", [2, 3, 5])
def test_every_chain_is_mirror_symmetric_so_q1_minus_pi_needs_no_search(n):
    # plan_cheapest_goal searches q1 = pi only: f(-x, -u) = -f(x, u) makes the mirror image
    # of any plan (q -> -q, u -> -u) a plan to the mirrored goal at the same effort.
    from drake_acrobot.dynamics import ChainDynamics
    from drake_acrobot.verify import random_params

    rng = np.random.default_rng(n)
    for _ in range(5):
        params = random_params(rng, n, point_masses=False)
        f = ChainDynamics(params).dynamics
        x = rng.normal(0.0, 2.0, 2 * n)
        u = rng.normal(0.0, 3.0, params.n_inputs)
        assert np.allclose(f(-x, -u), -f(x, u), rtol=1e-12, atol=1e-9)
