"""A plan whose knots miss the model by more than ``Strategy.reject_miss`` is a failure."""

from types import SimpleNamespace

import numpy as np
import pytest

import drake_acrobot.swingup as su
from drake_acrobot.accuracy import knot_integration_errors
from drake_acrobot.errors import ProblemError
from drake_acrobot.least_effort import LeastEffort
from drake_acrobot.params import DEFAULT_REJECT_MISS, default_params
from drake_acrobot.stages import StageReport
from drake_acrobot.strategy import Strategy
from drake_acrobot.swingup import SwingUpProblem, plan_swingup

PROBLEM = SwingUpProblem(default_params(2), knots=11)


def _report(x: np.ndarray) -> StageReport:
    """A converged final solve (scripted) whose knots are ``x`` with no input."""
    t = np.linspace(0.0, PROBLEM.duration, len(x))
    u = np.zeros((len(x), PROBLEM.params.n_inputs))
    return StageReport("final", "start 1", len(x), "snopt", "plant", True, "kSolutionFound",
                       0.0, 0.1, None, 40, samples=(t, x, u))


def _line() -> np.ndarray:
    """Knots from hanging straight to upright, unpowered: a chain cannot do that, and each
    segment misses its next knot by far more than a radian."""
    return np.linspace(PROBLEM.x_start, PROBLEM.x_goal, PROBLEM.knots)


def _at_rest() -> np.ndarray:
    """Knots hanging at rest, unpowered: a trajectory of the model to round-off."""
    return np.zeros((PROBLEM.knots, PROBLEM.params.n_states))


def test_knots_that_obey_the_model_are_kept():
    answer = su._answer(_report(_at_rest()))
    kept, rejected = su._rejected(PROBLEM, Strategy(), answer)
    assert not rejected and kept.success and kept.status == answer.status
    assert all(a is b for a, b in zip((kept.t, kept.x, kept.u), (answer.t, answer.x, answer.u),
                                      strict=True))  # the same knots...
    assert np.max(kept.segment_errors) < 1e-9  # ...and what they were measured to miss


def test_knots_that_miss_by_more_than_the_bound_fail_and_say_by_how_much():
    x = _line()
    t, _, u = _report(x).samples
    errors = knot_integration_errors(PROBLEM.params, t, x, u)
    assert np.max(errors) > DEFAULT_REJECT_MISS
    answer, rejected = su._rejected(PROBLEM, Strategy(), su._answer(_report(x)))
    assert rejected and not answer.success
    assert answer.status.startswith("no swing-up whose knots obey the model was found: "
                                    f"segment {int(np.argmax(errors)) + 1} of the best plan's "
                                    f"{PROBLEM.knots - 1}")
    assert f"misses its next knot by {np.max(errors):.3g}" in answer.status
    assert np.array_equal(answer.x, x)  # the knots are kept, for the user to see


@pytest.mark.parametrize("strategy", [Strategy(reject_miss=None),
                                      Strategy(mesh_tolerance=None)])
def test_no_bound_or_no_tolerance_keeps_any_plan(strategy):
    answer = su._answer(_report(_line()))
    kept, rejected = su._rejected(PROBLEM, strategy, answer)
    assert kept is answer and not rejected


def test_a_failed_answer_is_left_as_it_is():
    report = _report(_line())
    answer = su._answer(report, status="scripted failure", success=False)
    kept, rejected = su._rejected(PROBLEM, Strategy(), answer)
    assert kept is answer and not rejected


@pytest.mark.parametrize("bad", [0.0, -1.0, float("inf"), float("nan"), True, "1"])
def test_strategy_refuses_a_bound_that_is_not_a_positive_number(bad):
    with pytest.raises(ProblemError, match="reject_miss"):
        Strategy(reject_miss=bad)


@pytest.mark.parametrize("bound", [DEFAULT_REJECT_MISS, None])
def test_a_plan_of_knots_that_miss_fails_and_states_its_least_effort_limits(monkeypatch,
                                                                            bound):
    # The search and its polish (scripted) end on knots no chain can follow; the plan fails,
    # keeps its optima, and says how far off its limits are (least effort, scripted: none).
    final = _report(_line())
    optimum = {"cost": 1.0, "found_by": "start 1", "chosen": True}
    asked = []
    monkeypatch.setattr(su, "search", lambda problem, *args: SimpleNamespace(
        reports=(), candidates=(), budget_rounds=0))
    monkeypatch.setattr(su, "_polish", lambda problem, *args: (
        problem, su._answer(final), (final,), (optimum,), (), None))
    monkeypatch.setattr(su, "least_effort", lambda problem, **kwargs: asked.append(
        (problem.knots, kwargs)))
    plan = plan_swingup(PROBLEM, solver="snopt",
                        strategy=Strategy(workers=1, reject_miss=bound))
    if bound is None:  # kept, with its miss for the user to see
        assert plan.success and plan.knots_meet_tolerance is False and asked == []
        return
    assert not plan.success and plan.optima == (optimum,) and plan.knots == 11
    assert plan.status.startswith("no swing-up whose knots obey the model was found")
    count = sum(len(kwargs["starts"]) for _, kwargs in asked)  # the line's, then the rest
    assert count > Strategy().least_effort_starts
    assert plan.status.endswith("no swing-up was found with any effort limits either "
                                f"(least-effort solves from {count} starts)")
    assert [knots for knots, _ in asked] == [41, 41]  # four times the segments: su._finer
    assert asked[0][1]["accuracy"] == Strategy().mesh_tolerance


def test_a_swing_up_found_on_finer_knots_is_planned_there_and_checked_again(monkeypatch):
    # The polish's knots miss (scripted); the least effort limits on four times the segments
    # are within the limits (scripted), so the plan goes on there; what it plans is checked
    # against the model again (scripted: it misses too, and fails).
    final = _report(_line())
    within = LeastEffort(0.5, (5.0,), "start 1", samples=final.samples)
    went_on = []

    def from_least(problem, looked, *args):
        went_on.append((problem.knots, looked.knots))
        return looked, su._answer(final), (final,), (), ("re-solved",)

    monkeypatch.setattr(su, "search", lambda problem, *args: SimpleNamespace(
        reports=(), candidates=(), budget_rounds=0))
    monkeypatch.setattr(su, "_polish", lambda problem, *args: (
        problem, su._answer(final), (final,), ({"cost": 1.0},), (), None))
    monkeypatch.setattr(su, "least_effort", lambda problem, **kwargs: within)
    monkeypatch.setattr(su, "_from_least_effort", from_least)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(workers=1))
    assert went_on == [(11, 41)] and plan.problem.knots == 41
    assert not plan.success and plan.least_effort is within
    assert plan.status.startswith("no swing-up whose knots obey the model was found")


def test_finer_knots_are_four_times_the_segments_at_most_max_knots():
    assert su._finer(PROBLEM).knots == 41
    assert su._finer(SwingUpProblem(default_params(2))).knots == 193
    assert su._finer(SwingUpProblem(default_params(2), knots=201)).knots == su.MAX_KNOTS
    assert su._finer(SwingUpProblem(default_params(2), knots=su.MAX_KNOTS)).knots == su.MAX_KNOTS
