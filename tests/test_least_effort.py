"""The least effort limits found for a swing-up: what a failed plan tells its user."""

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

import drake_acrobot.least_effort as le
import drake_acrobot.strategy as strategy_module
import drake_acrobot.swingup as su
from drake_acrobot.errors import ProblemError
from drake_acrobot.least_effort import LeastEffort, least_effort, least_effort_program
from drake_acrobot.params import AcrobotParams, default_params
from drake_acrobot.stages import StageReport, Start
from drake_acrobot.strategy import ByLinks, InProcess, Strategy, _guess_of
from drake_acrobot.swingup import SwingUpProblem, plan_swingup


def _check_plan(problem, least: LeastEffort) -> None:
    """What a LeastEffort guarantees on any machine: its knots are a swing-up of the
    problem's duration on its grid (boundary states, the collocation defects within the
    tolerance solved to) and every limited input within ``scale`` times its limit, the
    scale being the plan's own peak over the limit."""
    t, x, u = least.samples
    assert t[-1] == pytest.approx(problem.duration)
    assert np.allclose(x[0], problem.x_start, atol=1e-9)
    assert np.allclose(x[-1], problem.x_goal, atol=1e-9)
    program, _ = least_effort_program(problem, problem.knots, 1.0)
    z = np.concatenate([x.ravel(), u.ravel()])
    assert np.max(np.abs(program.defects(z))) <= 1e-5
    limits = problem.params.effort_limits
    assert least.scale == pytest.approx(np.max(np.abs(u)) / limits[0], rel=1e-12)
    assert least.peaks[0] == pytest.approx(least.scale * limits[0], rel=1e-12)
    assert least.reports and {r.stage for r in least.reports} == {"least-effort"}


def test_a_limit_far_below_any_swing_up_is_reported_above_one():
    # Swinging the note's chain up in 4 s needs several N*m (CasADi's best of 24 starts of
    # the pure least-peak problem: 4.87 N*m on 49 knots); at 0.5 N*m no plan can be within.
    weak = AcrobotParams(masses=(1.0, 1.0), lengths=(1.0, 1.0), torque_limit=0.5)
    problem = SwingUpProblem(weak, knots=21)
    least = least_effort(problem, starts=2)
    assert least is not None
    _check_plan(problem, least)
    assert least.scale > 1.0
    assert "times the chain's, above them" in least.describe(problem)
    assert f"{least.peaks[0]:.3g} N*m" in least.describe(problem)


def test_the_least_found_is_the_cheapest_peak_of_every_converged_solve():
    problem = SwingUpProblem(default_params(2), knots=21)
    least = least_effort(problem, starts=2)
    assert least is not None
    _check_plan(problem, least)
    limit = problem.params.effort_limits[0]
    found = [np.max(np.abs(r.samples[2])) / limit for r in least.reports if r.success]
    assert least.scale == pytest.approx(min(found), rel=1e-12)
    assert least.to_dict()["scale"] == least.scale


def test_a_chain_without_effort_limits_has_no_least_effort_limits():
    with pytest.raises(ProblemError, match="effort limits"):
        least_effort(SwingUpProblem(AcrobotParams(), knots=11), starts=1)


def test_with_an_accuracy_the_least_found_is_refined_on_finer_knots():
    # On 11 knots in 4 s the least found misses the model by radians; with an accuracy asked
    # it is re-solved on 21, then 41 knots, until its segments obey the model to it.
    problem = SwingUpProblem(default_params(2), knots=11)
    least = least_effort(problem, starts=1, accuracy=0.01)
    assert least is not None
    knots = len(least.samples[0])
    finer = [r.knots for r in least.reports if r.knots > 11]
    assert finer == [21, 41][:len(finer)] and knots in (11, *finer)
    refined_all = least.reports[-1].success and knots == 41
    assert least.worst_segment_error <= 0.01 or refined_all or not least.reports[-1].success
    _check_plan(replace(problem, knots=knots), least)
    assert least.to_dict()["knots"] == knots
    assert f"on {knots} uniform knots" in least.describe(problem)
    coarse = least_effort(problem, starts=1)  # no accuracy asked: the problem's knots only
    assert len(coarse.samples[0]) == 11 and {r.knots for r in coarse.reports} == {11}
    capped = least_effort(problem, starts=1, accuracy=0.01, max_knots=21)
    assert max(r.knots for r in capped.reports) <= 21


def _failing_search(problem):
    """A search whose only start ends short of the grid (scripted)."""
    t = np.linspace(0.0, problem.duration, 11)
    x = np.zeros((11, problem.params.n_states))
    u = np.zeros((11, problem.params.n_inputs))
    report = StageReport("seed", "start 1", 11, "ipopt", "numpy", False, "kIterationLimit",
                         float("nan"), 0.1, 30, 40, samples=(t, x, u))
    return SimpleNamespace(reports=(report,), candidates=(), budget_rounds=0)


@pytest.mark.parametrize("scripted", ["found", "none", "off"])
def test_a_failed_plan_states_the_least_effort_limits(monkeypatch, scripted):
    problem = SwingUpProblem(default_params(2), knots=11)
    call = StageReport("least-effort", "start 1", 11, "ipopt", "numpy", True, "scripted",
                       1.0, 0.5, 25, 30)
    found = LeastEffort(1.5, (15.0,), "start 1", reports=(call,))
    asked = []

    def fake_least(problem, **kwargs):
        asked.append(kwargs)  # "found": the line's round above the limits, the next none
        return found if scripted == "found" and len(asked) == 1 else None

    monkeypatch.setattr(su, "search", lambda problem, *args: _failing_search(problem))
    monkeypatch.setattr(su, "least_effort", fake_least)
    strategy = Strategy(workers=1, least_effort_starts=0 if scripted == "off" else 4,
                        collocation="auto")
    plan = plan_swingup(problem, solver="snopt", strategy=strategy)
    assert not plan.success and plan.status.startswith("no start reached 11 knots")
    if scripted == "off":
        assert asked == [] and plan.least_effort is None
        assert "least effort" not in plan.status
    elif scripted == "none":
        line, others = strategy.least_effort_rounds(problem)
        assert [a["starts"] for a in asked] == [line, others] and plan.least_effort is None
        assert line == [*(Start(j) for j in range(4)),
                        *(Start(0, a, mode=2, perturbed=False) for a in (2.0, -2.0))]
        assert asked[0]["collocation"] == "auto"  # the strategy's own
        count = len(line) + len(others)
        assert plan.status.endswith("no swing-up was found with any effort limits either "
                                    f"(least-effort solves from {count} starts)")
    else:
        assert len(asked) == 2 and plan.least_effort == found
        assert plan.status.endswith(found.describe(problem))
        assert "1.5 times the chain's, above them (|u1| <= 15 N*m; start 1" in plan.status
        assert plan.stages[-1] is call and plan.work["ipopt_iterations"] == 30 + 25


def test_the_least_effort_program_states_its_defects_as_asked():
    problem = SwingUpProblem(default_params(2), knots=11)
    assert least_effort_program(problem, 11, 1.0)[0].collocation == "numpy"
    assert least_effort_program(problem, 11, 1.0, "auto")[0].collocation == "acrobot"


def test_strategy_refuses_a_negative_number_of_least_effort_starts():
    with pytest.raises(ProblemError, match="least_effort_starts"):
        Strategy(least_effort_starts=-1)


def test_a_swing_up_within_the_limits_is_planned_where_the_search_found_none(monkeypatch):
    # The search fails (scripted); the least effort limits found on the note's chain at
    # 50 N*m are within them (its least-effort solves peak at 5-11 N*m), so the plan goes on
    # from that swing-up: re-solved for least effort at the limits, ranked, polished, solved
    # on the plant.
    strong = AcrobotParams(masses=(1.0, 1.0), lengths=(1.0, 1.0), torque_limit=50.0)
    problem = SwingUpProblem(strong, knots=21)
    monkeypatch.setattr(su, "search", lambda problem, *args: _failing_search(problem))
    plan = plan_swingup(problem, solver="snopt", strategy=Strategy(workers=1,
                                                                   least_effort_starts=2))
    assert plan.least_effort is not None and plan.least_effort.scale <= 1.0
    assert plan.success, plan.status
    assert plan.notes[0].startswith("the search found no plan; the plan is re-solved on 21 "
                                    "knots from a swing-up found within")
    assert plan.boundary_error < 1e-6 and plan.torque_violation == 0.0
    assert plan.stages[-1].stage == "final" and plan.stages[-1].model == "plant"
    assert [o["chosen"] for o in plan.optima] == [True]
    assert plan.optima[0]["found_by"].startswith("least effort limits x")


def test_a_failed_re_solve_from_the_least_effort_limits_says_so(monkeypatch):
    problem = SwingUpProblem(default_params(2), knots=11)
    within = LeastEffort(0.5, (5.0,), "start 1", samples=_failing_search(problem).reports[0]
                         .samples)
    refused = StageReport("refine", "x", 11, "ipopt", "numpy", False, "kIterationLimit",
                          float("nan"), 0.1, 100, 120)
    monkeypatch.setattr(su, "search", lambda problem, *args: _failing_search(problem))
    monkeypatch.setattr(su, "least_effort", lambda problem, **kwargs: within)
    monkeypatch.setattr(su, "run_path", lambda *args, **kwargs: (refused,))
    plan = plan_swingup(problem, solver="snopt", strategy=Strategy(workers=1))
    assert not plan.success and plan.least_effort is within
    assert "0.5 times the chain's, within them" in plan.status
    assert plan.status.endswith("re-solving that swing-up for least effort at the limits "
                                "failed: " + refused.describe())
    assert plan.stages[-1] is refused


def test_the_least_effort_rounds_are_the_line_then_the_first_rounds_other_shapes():
    problem = SwingUpProblem(default_params(2), knots=11)
    strategy = Strategy(least_effort_starts=3, line_windings=())
    line, others = strategy.least_effort_rounds(problem)
    assert Strategy(least_effort_starts=3).least_effort_rounds(problem) == [line, others]
    wide = [Start(0, 2.0, mode=2, perturbed=False), Start(0, -2.0, mode=2, perturbed=False)]
    assert line == [Start(0), Start(1), Start(2), *wide]
    guesses = [_guess_of(s) for s in line + others]
    assert len(set(guesses)) == len(guesses)  # no guess solved twice
    first_round = {_guess_of(s) for s in strategy.starts(problem, 0, strategy.starts_for(
        problem)) if s.pump is None}
    assert set(guesses) == first_round | {_guess_of(s) for s in line}
    assert not any(s.free or s.pump is not None for s in others)
    assert replace(strategy, least_effort_families=False).least_effort_rounds(
        problem) == [line]
    assert replace(strategy, least_effort_starts=0).least_effort_rounds(problem) == []
    with pytest.raises(ProblemError, match="least_effort_families"):
        Strategy(least_effort_families=1)


def test_the_line_round_has_the_wider_s_turns_by_chain_length():
    two = SwingUpProblem(default_params(2), knots=11)
    three = SwingUpProblem(default_params(3), knots=11)
    strategy = Strategy(least_effort_starts=2)
    assert strategy.least_effort_s_windings_for(two) == (2.0, -2.0)
    assert strategy.least_effort_s_windings_for(three) == ()
    assert strategy.least_effort_rounds(three)[0] == [Start(0), Start(1)]
    line = strategy.least_effort_rounds(two)[0]
    assert [(s.winding, s.mode, s.perturbed, s.joint) for s in line[2:]] == [
        (2.0, 2, False, 1), (-2.0, 2, False, 1)]
    assert line[2].label == "start 1, elbow +2 S turn"
    assert replace(strategy, least_effort_s_windings=()).least_effort_rounds(two)[0] == [
        Start(0), Start(1)]
    both = replace(strategy, least_effort_s_windings=ByLinks((), (2.5,)))
    assert both.least_effort_rounds(two)[0] == [Start(0), Start(1)]
    assert both.least_effort_rounds(three)[0][2] == Start(0, 2.5, mode=2, perturbed=False)
    for bad in ((0.0,), (math.inf,), ("2",), 2.0, ByLinks((2.0,), (math.nan,))):
        with pytest.raises(ProblemError, match="least_effort_s_windings"):
            Strategy(least_effort_s_windings=bad)


@pytest.mark.parametrize("line_scale", [0.9, 1.5, None])
def test_the_first_rounds_shapes_are_tried_only_where_the_line_finds_none_within(
        monkeypatch, line_scale):
    # The search fails (scripted); the line's least-effort round ends within the limits
    # (0.9: the plan goes on from it), above them or nowhere (the other shapes are tried
    # too, and their 1.2 is the least found).
    problem = SwingUpProblem(default_params(2), knots=11)
    strategy = Strategy(workers=1, least_effort_starts=2)
    line, others = strategy.least_effort_rounds(problem)
    asked = []

    def fake_least(problem, **kwargs):
        asked.append(kwargs["starts"])
        scale = line_scale if kwargs["starts"] == line else 1.2
        if scale is None:
            return None
        call = StageReport("least-effort", kwargs["starts"][0].label, 11, "ipopt", "numpy",
                           True, "scripted", 1.0, 0.5, 25, 30)
        return LeastEffort(scale, (10.0 * scale,), call.start, reports=(call,))

    monkeypatch.setattr(su, "search", lambda problem, *args: _failing_search(problem))
    monkeypatch.setattr(su, "least_effort", fake_least)
    monkeypatch.setattr(su, "_from_least_effort", lambda problem, looked, strategy, name,
                        refiner, least, failed, stages, progress: (problem, failed, stages,
                                                                   (), ()))
    plan = plan_swingup(problem, solver="snopt", strategy=strategy)
    assert asked == ([line] if line_scale == 0.9 else [line, others])
    least = plan.least_effort
    assert least.scale == (0.9 if line_scale == 0.9 else 1.2)
    assert [r.start for r in least.reports] == [s[0].label for s in asked][
        (line_scale is None):]  # every round's solves that found a swing-up
    assert plan.work["ipopt_iterations"] == 30 + 25 * len(least.reports)  # search's 30


def _scripted_path(scales):
    """least_effort_path stand-in: a start's solves peaking at ``scales`` x the limit of 10
    N*m (None: a failed solve), on the knots of the straight line."""
    def path(problem, start, *args):
        t = np.linspace(0.0, problem.duration, problem.knots)
        x = np.linspace(problem.x_start, problem.x_goal, problem.knots)
        out = []
        for scale in scales[start.index]:
            u = np.full((problem.knots, 1), np.nan if scale is None else 10.0 * scale)
            out.append(StageReport("least-effort", start.label, problem.knots, "ipopt",
                                   "numpy", scale is not None, "scripted", 1.0, 0.1, 5, 6,
                                   samples=(t, x, u)))
            if scale is None:
                break
        return tuple(out)
    return path


def test_the_least_found_does_not_depend_on_which_start_ends_first(monkeypatch):
    # Starts 1 and 2 reach the same least peak (scripted); whatever order their tasks end
    # in, the earlier start's is the least found, and the reports keep the starts' order.
    problem = SwingUpProblem(default_params(2), knots=11)
    scales = {0: (3.0, 2.0), 1: (1.5, 0.8), 2: (0.8, None), 3: (None,)}
    monkeypatch.setattr(le, "least_effort_path", _scripted_path(scales))
    monkeypatch.setattr(strategy_module, "as_completed", lambda futures: reversed(list(
        futures)))  # the tasks end last first
    lines = []
    for executor in (None, InProcess()):
        least = least_effort(problem, starts=4, executor=executor, progress=lines.append)
        assert least.scale == pytest.approx(0.8) and least.start == "start 2"
        assert [r.start for r in least.reports] == ["start 1"] * 2 + ["start 2"] * 2 + [
            "start 3"] * 2 + ["start 4"]
    assert len(lines) == 2 * 7
    assert "start 4" in lines[0] and "start 3" in lines[1]  # told as each path ends
