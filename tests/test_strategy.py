"""The strategy's control flow, driven by scripted solver outcomes (never by hoping a real
solver fails or converges in so many iterations)."""

from __future__ import annotations

import multiprocessing
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np
import pytest

import drake_acrobot.strategy as strategy_module
import drake_acrobot.swingup as su
from drake_acrobot import AcrobotParams, ProblemError, default_params
from drake_acrobot.least_effort import LeastEffort
from drake_acrobot.stages import Final, Hop, Mesh, Refine, Seed, StageReport, Start, Warp
from drake_acrobot.strategy import (
    QUICK,
    RANK_RATIO,
    ByLinks,
    Strategy,
    _stage_name,
    initial_guess,
    knot_schedule,
    seed_guesses,
    worker_pool,
)
from drake_acrobot.swingup import SwingUpProblem, plan_swingup
from drake_acrobot.transcription import input_scale

PROBLEM = SwingUpProblem(default_params(2), knots=41, duration=4.0)
SCRIPTED = dict(mesh_tolerance=None, workers=1, windings=(0,),  # the flow alone, plain labels
                s_windings=(), line_windings=(), shoulder_starts=0, late_shoulders=(),
                late_elbows=(),
                duration_continuation=None, continuations=((None, 1.0),),
                pumping_starts=False, least_effort_starts=0)  # its solves are not scripted


class Script:
    """Replaces every solver call: ``rule(label, stage, knots, limited)`` gives its outcome, a
    cost, None (it fails) or "cap" (it stops at its iteration cap). The knots it returns carry
    the label's start number in x[:, 0] offsets, so that later stages can be traced."""

    def __init__(self, monkeypatch, rule, final=None):
        self.rule, self.final_rule, self.calls = rule, final or (lambda label: True), []
        self.limits = []  # (label, stage, the effort limits solved at)
        monkeypatch.setattr(strategy_module, "_solve", self.solve)
        monkeypatch.setattr(strategy_module, "_final", self.final)

    def solve(self, problem, knots, guess, solver, max_iterations, tolerance, stage, label,
              times=None, warm_start=False, input_factor=1.0, collocation="numpy"):
        limited = problem.params.limited
        self.calls.append((label, stage, knots, solver, max_iterations, limited))
        self.limits.append((label, stage, problem.params.torque_limit))
        outcome = self.rule(label, stage, knots, limited)
        ok = outcome not in (None, "cap")
        t = np.linspace(0.0, 4.0, knots) if times is None else np.asarray(times)
        x = np.full((knots, problem.params.n_states), outcome if ok else 0.0)  # its cost
        u = np.zeros((knots, problem.params.n_inputs))
        return StageReport(stage, label, knots, solver, "numpy", ok,
                           "kIterationLimit" if outcome == "cap" else "scripted",
                           outcome if ok else 1e9, 0.0, None, 0, (t, x, u))

    def final(self, problem, samples, stage, strategy, solver, label):
        ok = self.final_rule(label)
        self.calls.append((label, "final", len(samples[0]), solver, None, True))
        return StageReport("final", label, len(samples[0]), solver, "plant", ok, "scripted",
                           float(samples[1][0, 0]), 0.0, None, 0, samples)  # the knots' cost

    def labels(self, stage=None):
        return [c[0] for c in self.calls if stage is None or c[1] == stage]


def by_start(table, default=None):
    """A rule from {start number (1-based): {(stage, knots, limited): outcome}}."""
    def rule(label, stage, knots, limited):
        number = int(label.split()[1].rstrip(","))
        return table.get(number, {}).get((stage, knots, limited), default)
    return rule


def full_path(cost_limited, cost_free=100.0):
    """Every stage of the default path succeeds; the last, on the chain's own limits, costs
    ``cost_limited``."""
    return {("seed", 11, False): cost_free, ("refine", 21, False): cost_free,
            ("refine", 41, False): cost_free, ("refine", 41, True): cost_limited}


def test_every_start_runs_the_declared_path():
    strategy = Strategy()
    path = strategy.search_path(PROBLEM)
    assert path == (Seed(11, "ipopt", None, 1e-6, None), Refine(21, None, None, 1e-8, None),
                    Refine(41, None, None, 1e-8, None),
                    Refine(41, None, strategy_module.CONTINUATION_ITERATIONS, 1e-8, 1.0))
    assert strategy.rank_path() == (Mesh(0.01, 2, "ipopt"),)
    assert strategy.polish_path() == (Mesh(0.01, 8, "ipopt", True), Final(None, 1000, 1e-8))
    assert Strategy(mesh_restart=False).polish_path()[0] == Mesh(0.01, 8, "ipopt")
    assert not strategy.rank_path()[0].restart and strategy.densify_path(81)[-1].restart
    text = strategy.describe(PROBLEM)
    assert ("Seed(11, no limit) -> Refine(21, no limit) -> Refine(41, no limit) -> Refine(41)"
            in text)
    # a chain without effort limits has nothing to continue in
    free = SwingUpProblem(default_params(2, torque_limit=None), knots=41)
    assert [s.effort_scale for s in strategy.search_path(free)] == [1.0, 1.0, 1.0]


def test_paths_run_their_stages_in_order_and_stop_at_a_failure(monkeypatch):
    table = {1: full_path(60.0), 2: {**full_path(50.0), ("refine", 21, False): None}}
    script = Script(monkeypatch, by_start(table))
    plan = plan_swingup(PROBLEM, solver="snopt",
                        strategy=Strategy(seed_starts=2, local_rounds=0, **SCRIPTED))
    start1 = [c[1:4] + (c[5],) for c in script.calls if c[0] == "start 1"]
    assert start1 == [("seed", 11, "ipopt", False), ("refine", 21, "ipopt", False),
                      ("refine", 41, "ipopt", False), ("refine", 41, "ipopt", True),
                      ("final", 41, "snopt", True)]
    start2 = [c[1:3] for c in script.calls if c[0].startswith("start 2")]
    assert start2 == [("seed", 11), ("refine", 21)]  # ended at its failure
    assert plan.success and [o["found_by"] for o in plan.optima] == ["start 1"]


def test_the_cheapest_optimum_is_chosen_and_a_failed_final_falls_back(monkeypatch):
    table = {1: full_path(70.0), 2: full_path(50.0), 3: full_path(60.0)}
    script = Script(monkeypatch, by_start(table), final=lambda label: label != "start 2")
    plan = plan_swingup(PROBLEM, solver="snopt",
                        strategy=Strategy(seed_starts=3, local_rounds=0, **SCRIPTED))
    assert [c[0] for c in script.calls if c[1] == "final"] == ["start 2", "start 3"]
    assert plan.success and plan.cost == 60.0
    assert [o["found_by"] for o in plan.optima] == ["start 2", "start 3", "start 1"]
    assert [o["chosen"] for o in plan.optima] == [False, True, False]


def test_every_final_failing_fails_the_plan(monkeypatch):
    Script(monkeypatch, by_start({1: full_path(70.0)}), final=lambda label: False)
    plan = plan_swingup(PROBLEM, solver="snopt",
                        strategy=Strategy(seed_starts=1, local_rounds=0, **SCRIPTED))
    assert not plan.success and not any(o["chosen"] for o in plan.optima)


def test_no_complete_start_reports_the_furthest_as_failed(monkeypatch):
    table = {1: {("seed", 11, False): 10.0, ("refine", 21, False): 20.0},
             2: {("seed", 11, False): 10.0}}
    Script(monkeypatch, by_start(table))
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=2, retry_starts=0, local_rounds=0, **SCRIPTED))
    assert not plan.success and plan.status.startswith("no start reached 41 knots")
    assert "start 1, refine at 41 knots" in plan.status  # the furthest: start 1 got to 41
    assert plan.knots_meet_tolerance is None and plan.optima == ()


def test_the_retry_reruns_capped_seeds_with_a_longer_budget_and_new_starts(monkeypatch):
    def rule(label, stage, knots, limited):
        if "(retry)" not in label:
            return "cap" if label == "start 1" else None  # start 1's seed hit its cap
        return 40.0 if label == "start 3 (retry)" else None

    script = Script(monkeypatch, rule)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=2, seed_max_iterations=4, retry_starts=1, local_rounds=0,
        retry_at_limits=False, **SCRIPTED))
    seeds = [(c[0], c[4]) for c in script.calls if c[1] == "seed"]
    assert seeds == [("start 1", 4), ("start 2", 4), ("start 1 (retry)", 10),
                     ("start 3 (retry)", 10)]  # ceil(2.5 * 4)
    assert plan.success and plan.optima[0]["found_by"] == "start 3 (retry)"


def test_the_retry_also_solves_every_start_at_the_effort_limits(monkeypatch):
    def rule(label, stage, knots, limited):
        if "(retry)" not in label:  # the first round: every step to the limit fails
            return None if limited else 100.0
        return 40.0 if label == "start 2, at the limits (retry)" else None

    script = Script(monkeypatch, rule)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=2, seed_max_iterations=4, retry_starts=1, local_rounds=0, **SCRIPTED))
    seeds = [(c[0], c[4], c[5]) for c in script.calls if c[1] == "seed"]
    assert seeds == [("start 1", 4, False), ("start 2", 4, False),  # unlimited first
                     ("start 3 (retry)", 10, False),  # as before: a new start
                     # and every start, the first round's too, at the limits
                     ("start 1, at the limits (retry)", 10, True),
                     ("start 2, at the limits (retry)", 10, True),
                     ("start 3, at the limits (retry)", 10, True)]
    at_limits = [c for c in script.calls if "at the limits" in c[0]]
    assert at_limits and all(c[5] for c in at_limits)  # no stage of theirs drops the limits
    assert plan.success and plan.optima[0]["found_by"] == "start 2, at the limits (retry)"


PUMPED = [f"start {3 + k}, pumping {sign}, upright from {blend} T{turn}"  # seed_starts=2
          for k, (sign, blend, turn) in enumerate(
              (sign, blend, turn) for sign in ("+1", "-1") for blend in ("0.5", "0.75")
              for turn in ("", ", elbow +1 turn"))]
TWO_WAYS = dict(SCRIPTED, pumping_starts=None, continuations=((None, 1.0), (2.0, 1.0)))


def test_at_two_links_the_first_round_pumps_from_the_first_effort_continuation_only(
        monkeypatch):
    def rule(label, stage, knots, limited):  # start 1 and one pumping start complete
        return 40.0 if PUMPED[4] in label else 50.0 if label.split(",")[0] == "start 1" else None

    script = Script(monkeypatch, rule)
    strategy = Strategy(seed_starts=2, local_rounds=0, **TWO_WAYS)  # pumps by default
    assert strategy.pumps(PROBLEM) and strategy.pumping_continuations_for(PROBLEM) == 1
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=strategy)
    seeds = script.labels("seed")
    assert seeds == ["start 1", "start 2", *PUMPED,
                     "start 1, limits x2 -> x1", "start 2, limits x2 -> x1"]  # no retry
    assert plan.success and plan.optima[0]["found_by"] == PUMPED[4]
    assert "(the 8 pumping starts x 1)" in strategy.describe(PROBLEM)
    # set, they run more continuations; with more links, every one by default
    every = Script(monkeypatch, rule)
    plan_swingup(PROBLEM, solver="snopt", strategy=replace(strategy, pumping_continuations=2))
    assert [label for label in every.labels("seed") if "pumping" in label] == [
        *PUMPED, *(f"{label}, limits x2 -> x1" for label in PUMPED)]
    three = SwingUpProblem(default_params(3), knots=41)
    assert strategy.pumping_continuations_for(three) == len(strategy.continuations_for(three))
    assert strategy.skipped_pumping_paths(three, strategy.starts(three, 0, 40)) == []
    assert Strategy(pumping_continuations=ByLinks(2, 1)).pumping_continuations_for(
        three) == 1
    off = Script(monkeypatch, rule)
    plan_swingup(PROBLEM, solver="snopt", strategy=replace(strategy, pumping_starts=False))
    assert not any("pumping" in label for label in off.labels("seed"))
    for bad in (0, True, 1.5, ByLinks(1, 0)):
        with pytest.raises(ProblemError, match="pumping_continuations"):
            Strategy(pumping_continuations=bad)


def test_where_only_pumping_paths_of_fewer_continuations_complete_the_retry_runs(
        monkeypatch):
    def rule(label, stage, knots, limited):  # only one pumping start completes, any way
        return 40.0 if PUMPED[4] in label else None

    script = Script(monkeypatch, rule)
    strategy = Strategy(seed_starts=2, local_rounds=0, retry_starts=1, retry_rounds=2,
                        **TWO_WAYS)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=strategy)
    retried = [label for label in script.labels("seed") if "(retry)" in label]
    # the first retry round: its new start, the pumping starts from 2x the limits (the
    # continuation the first round left out), and the first round's starts at the limits
    assert retried[0] == "start 11 (retry)"
    assert [label for label in retried if "limits x2" in label] == [
        f"{label}, limits x2 -> x1 (retry)" for label in PUMPED]
    assert f"{PUMPED[4]}, at the limits (retry)" in retried
    assert not any("start 12" in label for label in retried)  # it completed: one round
    assert plan.success and plan.optima[0]["found_by"].startswith(PUMPED[4])
    # and where none completes, the first round's pumping optimum is still the plan
    alone = Script(monkeypatch, lambda label, stage, knots, limited:
                   40.0 if label == PUMPED[4] else None)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=strategy)
    assert any("start 12 (retry)" == label for label in alone.labels("seed"))  # both rounds
    assert plan.success and plan.optima[0]["found_by"] == PUMPED[4]


def test_the_triage_goes_on_past_pumping_paths_of_fewer_continuations(monkeypatch):
    def rule(label, stage, knots, limited):  # every pumping path is cheaper than start 2's
        if "limits" in label or label == "start 1":
            return None
        return 30.0 + int(label.split()[1].rstrip(",")) if "pumping" in label else 100.0

    script = Script(monkeypatch, rule)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=2, local_rounds=0, triage=4, **TWO_WAYS))
    # 4 pumping paths, 4 more, then start 2 on the problem's grid; no retry
    assert [c[0] for c in script.calls if c[1] == "refine" and c[2] == 41 and c[5]] == [
        *PUMPED[:4], *PUMPED[4:], "start 2"]
    assert not any("(retry)" in label for label in script.labels())
    assert plan.success and plan.optima[0]["found_by"] == PUMPED[0]


@pytest.mark.parametrize("problem, settings", [
    (SwingUpProblem(default_params(2, torque_limit=None), knots=41, duration=4.0), {}),
    (PROBLEM, dict(continuations=((1.0,),))),  # the paths are at the limits already
    (PROBLEM, dict(path=(Seed(11), Refine(41)))),  # declared: nothing to change
])
def test_where_paths_begin_at_the_limits_the_retry_reruns_only_capped_seeds(
        monkeypatch, problem, settings):
    def rule(label, stage, knots, limited):
        return "cap" if label == "start 1" else None

    script = Script(monkeypatch, rule)
    plan_swingup(problem, solver="snopt", strategy=Strategy(
        seed_starts=2, seed_max_iterations=4, retry_starts=1, local_rounds=0,
        **{**SCRIPTED, **settings}))
    assert script.labels("seed") == ["start 1", "start 2", "start 1 (retry)",
                                     "start 3 (retry)",  # then the later rounds' new starts:
                                     "start 4 (retry)", "start 5 (retry)"]  # no seed again


def test_retry_rounds_go_on_with_new_starts_until_one_completes(monkeypatch):
    def rule(label, stage, knots, limited):
        if label == "start 5, at the limits (retry)":
            return 40.0  # the third retry round's new start, at the limits, completes
        return None if limited else 100.0  # else every step to the limit fails

    script = Script(monkeypatch, rule)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=2, seed_max_iterations=4, retry_starts=1, retry_rounds=4, local_rounds=0,
        **SCRIPTED))
    assert script.labels("seed") == [
        "start 1", "start 2",
        "start 3 (retry)", "start 1, at the limits (retry)",  # round 1: as one retry was
        "start 2, at the limits (retry)", "start 3, at the limits (retry)",
        "start 4 (retry)", "start 4, at the limits (retry)",  # round 2: its own start only
        "start 5 (retry)", "start 5, at the limits (retry)"]  # round 3 completes: no round 4
    assert plan.success and plan.optima[0]["found_by"] == "start 5, at the limits (retry)"
    # one round only: as before the rounds, the search then gives up
    script = Script(monkeypatch, rule)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=2, seed_max_iterations=4, retry_starts=1, retry_rounds=1, local_rounds=0,
        **SCRIPTED))
    assert script.labels("seed")[-1] == "start 3, at the limits (retry)"
    assert not plan.success and plan.status.startswith("no start reached 41 knots")


def test_every_start_runs_once_per_effort_limit_continuation(monkeypatch):
    def rule(label, stage, knots, limited):
        if "x2" in label:  # from twice the limits, both complete; start 2's is cheaper
            return 40.0 if label.startswith("start 2,") else 60.0
        return None if limited else 100.0  # the step from no limit to the limits fails

    script = Script(monkeypatch, rule)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=2, retry_starts=0, local_rounds=0,
        **{**SCRIPTED, "continuations": ((None, 1.0), (2.0, 1.0))}))
    assert script.labels("seed") == ["start 1", "start 2", "start 1, limits x2 -> x1",
                                     "start 2, limits x2 -> x1"]
    limit = PROBLEM.params.torque_limit[0]
    path = [(stage, limits) for label, stage, limits in script.limits
            if label == "start 2, limits x2 -> x1"]
    assert path[0] == ("seed", (2 * limit,)) and path[-1] == ("refine", (limit,))
    assert [limits for label, stage, limits in script.limits
            if label == "start 1" and stage == "seed"] == [(None,)]  # the first: no limit
    assert plan.success and plan.optima[0]["found_by"] == "start 2, limits x2 -> x1"


def costs_at_21(table):
    """Full paths (:func:`full_path`, on the limits 50 + start) whose 21-knot solves cost
    ``table[start]``."""
    return {k: {**full_path(50.0 + k), ("refine", 21, False): c} for k, c in table.items()}


def test_triage_carries_on_only_the_cheapest_first_halves(monkeypatch):
    script = Script(monkeypatch, by_start(costs_at_21({1: 40.0, 2: 10.0, 3: 30.0, 4: 20.0})))
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=4, triage=2, local_rounds=0, **SCRIPTED))
    stages = [(c[0], c[1], c[2]) for c in script.calls if c[1] != "final"]
    on_41 = [label for label, stage, knots in stages if knots == 41]
    assert on_41 == ["start 2", "start 2", "start 4", "start 4"]  # no limit, then the limits
    first_41 = next(k for k, (_, _, knots) in enumerate(stages) if knots == 41)
    assert all(knots < 41 for _, _, knots in stages[:first_41])  # every first half first
    assert len(stages[:first_41]) == 8
    assert plan.success and [o["found_by"] for o in plan.optima] == ["start 2", "start 4"]
    off = Strategy(triage=0)
    assert off.split_path(PROBLEM, Start(1)) == (off.search_path(PROBLEM), ())
    three = SwingUpProblem(default_params(3), knots=41)
    assert Strategy().triage_for(PROBLEM) == 4 and Strategy().triage_for(three) == 8


def test_triage_goes_on_with_the_next_while_none_completes(monkeypatch):
    table = costs_at_21({1: 40.0, 2: 10.0, 3: 30.0, 4: 20.0})
    table[2][("refine", 41, True)] = None  # the cheapest first half fails on the limits
    table[4][("refine", 41, False)] = None
    script = Script(monkeypatch, by_start(table))
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=4, triage=1, local_rounds=0, retry_starts=0, **SCRIPTED))
    assert [c[0] for c in script.calls if c[2] == 41 and c[1] == "refine"] == [
        "start 2", "start 2", "start 4", "start 3", "start 3"]  # start 1 never goes on
    assert plan.success and [o["found_by"] for o in plan.optima] == ["start 3"]


def test_triage_keeps_its_count_in_every_effort_limit_continuation(monkeypatch):
    def rule(label, stage, knots, limited):
        number = int(label.split()[1].rstrip(","))
        return float(number if stage == "refine" and knots == 21 else 50 + number)

    script = Script(monkeypatch, rule)
    plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=3, triage=ByLinks(two=1, more=None), local_rounds=0,
        **{**SCRIPTED, "continuations": ((None, 1.0), (2.0, 1.0))}))
    assert sorted({c[0] for c in script.calls if c[2] == 41}) == [
        "start 1", "start 1, limits x2 -> x1"]


def test_a_chain_without_effort_limits_runs_each_start_once(monkeypatch):
    script = Script(monkeypatch, lambda label, stage, knots, limited: 40.0)
    free = SwingUpProblem(default_params(2, torque_limit=None), knots=41, duration=4.0)
    plan_swingup(free, solver="snopt", strategy=Strategy(
        seed_starts=2, local_rounds=0, **{**SCRIPTED, "continuations": ((None, 1.0), (2.0, 1.0))}))
    assert script.labels("seed") == ["start 1", "start 2"]


def test_local_search_retimes_the_cheapest_and_keeps_a_cheaper_find(monkeypatch):
    table = {1: full_path(70.0), 2: full_path(80.0), 3: full_path(300.0)}

    def rule(label, stage, knots, limited):
        if "warped" in label:  # start 2 retimed earlier lands in a cheaper optimum
            return 55.0 if label == "start 2 warped -0.3 x 1" else 90.0
        return by_start(table)(label, stage, knots, limited)

    script = Script(monkeypatch, rule)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=3, local_rounds=3, local_optima=2, local_lineages=False,
        warps=((-0.3, 1), (0.3, 1)), **SCRIPTED))
    warped = [c[0] for c in script.calls if "warped" in c[0] and c[1] == "refine"]
    round1 = ["start 1 warped -0.3 x 1", "start 1 warped +0.3 x 1",
              "start 2 warped -0.3 x 1", "start 2 warped +0.3 x 1"]
    assert warped[:4] == round1  # the two cheapest; start 3 was not promising (> 2 x)
    # round 2 retimes the optima not retimed yet, cheapest first, and finds nothing cheaper:
    assert warped[4:6] == ["start 2 warped -0.3 x 1 warped -0.3 x 1",
                           "start 2 warped -0.3 x 1 warped +0.3 x 1"]
    assert len(warped) == 8 and plan.cost == 55.0
    assert plan.optima[0]["found_by"] == "start 2 warped -0.3 x 1"
    assert all(c[2] == 41 and c[5] for c in script.calls if "warped" in c[0])


@pytest.mark.parametrize("rounds, warped", [(ByLinks(two=1, more=0), 4),
                                             (ByLinks(two=0, more=3), 0)])
def test_local_rounds_by_links_run_the_chains_own(monkeypatch, rounds, warped):
    table = {1: full_path(70.0), 2: full_path(80.0)}
    script = Script(monkeypatch, lambda label, stage, knots, limited: 90.0 if "warped" in label
                    else by_start(table)(label, stage, knots, limited))
    plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=2, local_rounds=rounds, local_optima=2, warps=((-0.3, 1), (0.3, 1)),
        **SCRIPTED))
    # one round of 2 optima x 2 retimings at 2 links, none where only longer chains search
    assert len([c for c in script.calls if "warped" in c[0] and c[1] == "refine"]) == warped


def test_local_search_by_lineage_takes_one_origin_per_start():
    from types import SimpleNamespace

    from drake_acrobot.strategy import Candidate, lineage, local_origins

    def optimum(label, cost, order):
        return Candidate(label, order, (SimpleNamespace(cost=cost),))

    optima = [optimum("start 2 warped -0.3 x 1", 50.0, 3), optimum("start 2", 60.0, 1),
              optimum("start 2 warped +0.3 x 1", 61.0, 4), optimum("start 5", 70.0, 2),
              optimum("start 7, elbow +1 turn hop 3", 80.0, 5)]
    assert lineage("start 7, elbow +1 turn hop 3 warped +0.3 x 2") == "start 7, elbow +1 turn"
    retimed = {"start 2"}
    assert [c.label for c in local_origins(optima, retimed, 3, False)] == [
        "start 2 warped -0.3 x 1", "start 2 warped +0.3 x 1", "start 5"]
    assert [c.label for c in local_origins(optima, retimed, 3, True)] == [
        "start 2 warped -0.3 x 1", "start 5", "start 7, elbow +1 turn hop 3"]
    assert local_origins(optima, set(), 1, True)[0].label == "start 2 warped -0.3 x 1"
    assert local_origins(optima, set(), 0, True) == []  # local_optima=0: no origin
    # the ranking mesh's places, too, go round the lineages (within RANK_RATIO of the cheapest)
    from drake_acrobot.strategy import _promising
    assert [c.label for c in _promising(optima, 3, lineages=False)] == [
        "start 2 warped -0.3 x 1", "start 2", "start 2 warped +0.3 x 1"]
    assert [c.label for c in _promising(optima, 3, lineages=True)] == [
        "start 2 warped -0.3 x 1", "start 5", "start 7, elbow +1 turn hop 3"]
    assert [c.label for c in _promising(optima, 9, lineages=True)][3:] == [
        "start 2", "start 2 warped +0.3 x 1"]


def test_each_lineage_descends_while_it_gets_cheaper(monkeypatch):
    # start 1 is cheapest but its retimings gain nothing; start 2 is dear, but its retimings
    # descend (100 -> 70 -> 50): followed by lineage, lost to the global rule
    table = {1: full_path(60.0), 2: full_path(100.0)}
    costs = {"start 1": 59.9, "start 2": 70.0, "start 2 warped -0.3 x 1": 50.0}

    def rule(label, stage, knots, limited):
        if "warped" in label:
            origin, _, amount = label.rpartition(" warped ")
            return costs.get(origin, 99.0) if amount == "-0.3 x 1" else 99.0
        return by_start(table)(label, stage, knots, limited)

    def plan(lineages):
        Script(monkeypatch, rule)
        return plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
            seed_starts=2, local_rounds=3, local_optima=2, warps=((-0.3, 1), (0.3, 1)),
            local_lineages=lineages, **SCRIPTED))

    assert plan(False).cost == 59.9  # round 1 found nothing 1 % cheaper than 60: it stopped
    followed = plan(True)
    assert followed.cost == 50.0
    assert followed.optima[0]["found_by"] == "start 2 warped -0.3 x 1 warped -0.3 x 1"


def test_by_default_a_dear_third_start_is_retimed_too(monkeypatch):
    # random 20 at seeds 1-2 (docs/benchmarks.md, stop 59): the start whose retimings descend
    # to the best known is only the third cheapest; the two cheapest alone never reach it
    table = {1: full_path(60.0), 2: full_path(61.0), 3: full_path(100.0)}

    def rule(label, stage, knots, limited):
        if "warped" in label:
            return 50.0 if label.startswith("start 3 warped") else 99.0
        return by_start(table)(label, stage, knots, limited)

    def plan(**settings):
        Script(monkeypatch, rule)
        return plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
            seed_starts=3, warps=((-0.3, 1), (0.3, 1)), **settings, **SCRIPTED))

    assert plan(local_optima=2, local_lineages=False).cost == 60.0  # the rule before stop 59
    followed = plan()
    assert followed.cost == 50.0
    assert followed.optima[0]["found_by"].startswith("start 3 warped")


FREE = SwingUpProblem(default_params(2), knots=41, duration=None, min_duration=2.0,
                      max_duration=6.0)


def _two_searches(monkeypatch, costs, misses=None):
    """``search`` and ``_polish`` scripted by the variant's ``hold_longest``: ``costs[held]``
    is its plan's cost (None: it plans nothing), on knots that obey the model (``misses``:
    {cost: worst segment error} of those that do not). Returns the list of the variants
    searched."""
    searched = []

    def search(problem, strategy, refiner, pool, progress):
        searched.append(strategy.hold_longest)
        return strategy_module.SearchResult((), (), budget_rounds=1)

    def polish(problem, strategy, name, refiner, found, progress):
        cost, held = costs.get(strategy.hold_longest, 50.0), strategy.hold_longest is True
        t = np.linspace(0.0, 6.0, 41)
        report = StageReport("final", f"start {1 + held}", 41, "snopt", "plant",
                             cost is not None, "scripted", cost or 1e9, 0.0, None, 0,
                             (t, np.full((41, 4), cost or 0.0), np.zeros((41, 1))))
        optima = ({"cost": cost or 1e9, "found_by": f"start {1 + held}",
                   "chosen": cost is not None},)
        return problem, su._answer(report), (report,), optima, (), None

    monkeypatch.setattr(su, "search", search)
    monkeypatch.setattr(su, "_polish", polish)
    monkeypatch.setattr(su, "knot_integration_errors", lambda params, t, x, u: np.full(
        len(t) - 1, (misses or {}).get(x[0, 0], 1e-4)))
    return searched


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # scripted knots: no trajectory
@pytest.mark.parametrize("costs", [{False: 38.0, True: 27.0}, {False: 27.0, True: 38.0},
                                   {False: None, True: 38.0}])
def test_a_free_duration_keeps_the_cheaper_plan_of_its_two_searches(monkeypatch, costs):
    searched = _two_searches(monkeypatch, costs)
    plan = plan_swingup(FREE, solver="snopt", strategy=Strategy(workers=1))
    held = min((c, h) for h, c in costs.items() if c is not None)[1]
    assert searched == [False, True]  # free throughout, then the longest held
    assert plan.success and plan.cost == costs[held]
    assert [o["cost"] for o in plan.optima] == sorted(c or 1e9 for c in costs.values())
    assert [o["found_by"] for o in plan.optima if o["chosen"]] == [
        "start 2, longest T held" if held else "start 1"]
    assert len(plan.stages) == 2  # both searches' reports, counted in its work
    planned = ["nothing" if c is None else f"{c:g}" for c in costs.values()]
    assert any(f"planned {planned[0]}, with the longest starts held at 6 s until their last "
               f"stage {planned[1]}; the {'held' if held else 'free'} search's plan is kept"
               in n for n in plan.notes)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # scripted knots: no trajectory
def test_of_two_free_duration_plans_one_whose_knots_miss_the_tolerance_loses(monkeypatch):
    _two_searches(monkeypatch, {False: 27.0, True: 38.0}, misses={27.0: 0.05})
    plan = plan_swingup(FREE, solver="snopt", strategy=Strategy(workers=1))
    assert plan.success and plan.cost == 38.0 and plan.knots_meet_tolerance


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # scripted knots: no trajectory
def test_one_search_where_the_hold_is_one_way_or_the_duration_fixed(monkeypatch):
    searched = _two_searches(monkeypatch, {False: 38.0, True: 27.0})
    assert plan_swingup(FREE, solver="snopt", strategy=Strategy(
        workers=1, hold_longest=True)).cost == 27.0
    assert plan_swingup(FREE, solver="snopt", strategy=Strategy(
        workers=1, hold_longest=False)).cost == 38.0
    assert plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(workers=1)).cost == 50.0
    assert searched == [True, False, None]


def test_a_free_duration_is_held_at_the_longest_until_the_last_stage(monkeypatch):
    free = SwingUpProblem(default_params(2), knots=41, duration=None, min_duration=2.0,
                          max_duration=6.0)
    strategy = Strategy(hold_longest=True, continuations=((None, 1.0),))
    longest, middle = strategy.starts(free, 0, 1)[0], strategy.starts(free, 2, 1)[0]
    assert (longest.duration, middle.duration) == (6.0, 4.0)
    held = strategy.search_path(free, longest)
    assert [s.hold_duration for s in held] == [True] * 3 + [False]  # 11, 21, 41; at the limit
    assert "T held" in _stage_name(held[0])
    assert not any(s.hold_duration for s in strategy.search_path(free, middle))
    assert not any(s.hold_duration
                   for s in Strategy(hold_longest=False).search_path(free, longest))
    default = Strategy()  # 2 links: "both", one search each way; more: held
    unheld, holding = default.hold_variants(free)
    assert (default.hold_rule(free), unheld.hold_longest, holding.hold_longest) == (
        "both", False, True)
    assert not any(s.hold_duration for s in unheld.search_path(free, longest))
    path = holding.search_path(free, longest)
    assert [s.hold_duration for s in path] == [True] * (len(path) - 1) + [False]
    assert default.hold_variants(PROBLEM) == (default,)  # a fixed duration: one search
    assert strategy.hold_variants(free) == (strategy,)
    assert [v.budget_s for v in Strategy(budget_s=10.0).hold_variants(free)] == [5.0, 5.0]
    three = SwingUpProblem(default_params(3), duration=None, min_duration=2.0, max_duration=6.0)
    assert default.hold_variants(three) == (default,)
    assert default.holds_duration(three, Start(0, duration=6.0))
    assert "all of it twice, the longest starts' duration free and held" in default.describe(
        free)
    assert "starts' duration held until their last stage" in default.describe(three)
    assert "held" not in default.describe(PROBLEM)
    for bad in ("yes", 1):
        with pytest.raises(ProblemError, match="hold_longest must be None, True, False or"):
            Strategy(hold_longest=bad)
    assert not any(s.hold_duration for s in strategy.search_path(PROBLEM, Start(0)))
    durations = []

    def solve(problem, knots, guess, solver, *args, **kwargs):
        durations.append(problem.duration)
        t = np.linspace(0.0, problem.duration or 5.0, knots)
        x = np.zeros((knots, 4))
        return StageReport("refine", "x", knots, solver, "numpy", True, "scripted", 1.0, 0.0,
                           None, 0, (t, x, np.zeros((knots, 1))))

    monkeypatch.setattr(strategy_module, "_solve", solve)
    strategy_module.run_path(free, longest, held, strategy, "ipopt")
    assert durations == [6.0, 6.0, 6.0, None]  # held at the start's, then free


def _scripted_mesh(monkeypatch, meets):
    """The mesh scripted: its knots meet the tolerance on a grid of ``knots`` iff
    ``meets(knots)`` (:func:`_scripted_mesh_by`, whatever their cost)."""
    _scripted_mesh_by(monkeypatch, lambda knots, cost: meets(knots))


DENSE = dict(seed_starts=2, local_rounds=0, workers=1, windings=(0,), s_windings=(),
             line_windings=(),
             shoulder_starts=0, late_shoulders=(), late_elbows=(), duration_continuation=None,
             continuations=((None, 1.0),), pumping_starts=False,
             reject_miss=None)  # the scripted knots are no trajectory of the model


@pytest.mark.parametrize("dense_meets", [True, False])
def test_knots_that_miss_everywhere_are_planned_on_twice_the_segments(monkeypatch,
                                                                      dense_meets):
    script = Script(monkeypatch, lambda label, stage, knots, limited:  # two optima
                    50.0 + int(label.split()[1].rstrip(",")))
    _scripted_mesh(monkeypatch, lambda knots: dense_meets and knots == 81)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(**DENSE))
    dense = [c for c in script.calls if c[2] == 81]
    assert dense[0][1] == "refine" and dense[0][5]  # resampled at the chain's own limits
    if dense_meets:
        assert plan.knots == 81 and plan.problem.knots == 81
        assert [c[2] for c in script.calls if c[1] == "final"] == [81]
        assert any("on 81, twice the segments" in n for n in plan.notes)
    else:  # every optimum tried on 81 knots too, then the plan keeps the problem's
        assert len(plan.optima) == 2 and len(dense) == 2
        assert plan.knots == 41 and plan.problem.knots == 41
        assert any("nor on 81 (Strategy.densify)" in n for n in plan.notes)


def test_densify_off_keeps_the_problem_knots(monkeypatch):
    script = Script(monkeypatch, lambda label, stage, knots, limited: 50.0)
    _scripted_mesh(monkeypatch, lambda knots: False)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(**DENSE, densify=False))
    assert plan.knots == 41 and not any(c[2] == 81 for c in script.calls)
    assert not any("Strategy.densify" in n for n in plan.notes)
    assert Strategy(densify=False).densify_path(81) == ()
    with pytest.raises(ProblemError, match="densify"):
        Strategy(densify=1)
    with pytest.raises(ProblemError, match="mesh_restart"):
        Strategy(mesh_restart="yes")


def test_only_promising_optima_are_ranked(monkeypatch):
    # ranking mesh scripted: an optimum's ranked cost is its uniform cost minus 1
    table = {j: full_path(cost) for j, cost in enumerate((50.0, 90.0, 99.0, 101.0, 400.0), 1)}
    Script(monkeypatch, by_start(table))
    ranked = []

    def mesh(problem, samples, stage, strategy, label):
        ranked.append(label)
        cost = next(v for (s, k, lim), v in table[int(label.split()[1])].items() if lim)
        return [StageReport("mesh", label, 41, "ipopt", "numpy", True, "kept the knots", cost - 1,
                            0.0, None, 0, samples, within_tolerance=True)]

    monkeypatch.setattr(strategy_module, "_mesh", mesh)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=5, rank_candidates=3, local_rounds=0, workers=1, windings=(0,),
        duration_continuation=None, reject_miss=None))  # scripted knots: no trajectory
    assert RANK_RATIO == 2.0
    assert ranked[:3] == ["start 1", "start 2", "start 3"]  # <= 2 x 50, at most 3
    assert [o["found_by"] for o in plan.optima] == ["start 1", "start 2", "start 3"]
    assert plan.optima[0]["cost"] == 49.0 and plan.optima[0]["uniform_cost"] == 50.0


@pytest.mark.parametrize("how", ["one process", "two workers", "a caller's executor"])
def test_the_plan_depends_on_the_starts_alone(monkeypatch, how):
    table = {1: full_path(70.0), 2: full_path(50.0), 3: full_path(60.0), 4: full_path(50.0)}
    Script(monkeypatch, by_start(table))
    # the script lives in this process's memory: only a forked worker inherits it (with an
    # idle thread left by an earlier test, e.g. Dask's, the pool would use a forkserver)
    monkeypatch.setattr(strategy_module, "_context", lambda: multiprocessing.get_context("fork"))
    strategy = Strategy(seed_starts=4, local_rounds=0, mesh_tolerance=None, windings=(0,),
                        duration_continuation=None, workers=2 if how == "two workers" else 1)
    kwargs = {}
    if how == "a caller's executor":
        kwargs["executor"] = ThreadPoolExecutor(2)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=strategy, **kwargs)
    # start 2 and 4 tie at 50: the earlier start wins, whatever finished first
    assert [o["found_by"] for o in plan.optima] == ["start 2", "start 3", "start 1"]
    assert plan.optima[0]["chosen"] and plan.cost == 50.0


def test_workers_fork_only_while_no_other_thread_runs():
    """A forked child gets the calling thread alone, and any lock another thread held stays
    locked in it: with another thread running, workers start from a forkserver."""
    assert strategy_module._context().get_start_method() in ("fork", "forkserver")
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        assert strategy_module._context().get_start_method() == "forkserver"
    finally:
        stop.set()
        other.join()


def test_a_callers_executor_is_used_and_left_running():
    submitted = []

    class Counting(strategy_module.InProcess):
        def submit(self, fn, /, *args, **kwargs):
            submitted.append(fn)
            return super().submit(fn, *args, **kwargs)

    executor = Counting()
    with worker_pool(Strategy(workers=2), executor) as pool:
        assert pool is executor
        assert pool.submit(len, [1, 2]).result() == 2
    assert submitted == [len]


def test_quick_is_a_smaller_strategy():
    def paths(strategy, problem):
        return len(strategy.with_continuations(problem, strategy.starts(
            problem, 0, strategy.starts_for(problem))))

    three = SwingUpProblem(default_params(3), knots=41)
    assert paths(QUICK, PROBLEM) == 12 and paths(Strategy(), PROBLEM) == 15 * 3 + 8
    assert QUICK.continuations_for(PROBLEM) == ((None, 1.0), (3.0, 1.0))
    assert paths(QUICK, three) < paths(Strategy(), three)
    assert QUICK.continuations_for(three) == ((None, 1.0),)  # longer chains: from no limit
    assert QUICK.local_rounds_for(PROBLEM) == 2 and QUICK.local_rounds_for(three) == 0
    assert "local search 0 round(s)" in QUICK.describe(three)


def test_continuations_by_links_pick_the_chains_own():
    two, more = ((2.0, 1.0),), ((None, 1.0), (3.0, 1.0))
    strategy = Strategy(continuations=ByLinks(two, more))
    three = SwingUpProblem(default_params(3), knots=41)
    assert strategy.continuations_for(PROBLEM) == two
    assert strategy.continuations_for(three) == more
    # None for one length keeps that length's default rule
    assert Strategy(continuations=ByLinks(None, more)).continuations_for(PROBLEM) == \
        Strategy().continuations_for(PROBLEM)
    assert Strategy(continuations=ByLinks(two, None)).continuations_for(three) == \
        Strategy().continuations_for(three)
    labels = [s.label for s in strategy.with_continuations(three, [Strategy().starts(
        three, 0, 1)[0]])]
    assert len(labels) == 2 and len(set(labels)) == 2


@pytest.mark.parametrize("kwargs, words", [
    (dict(workers=0), "workers"), (dict(seed_starts=0), "seed_starts"),
    (dict(seed_starts=True), "seed_starts"),
    (dict(seed_knots=2), "seed_knots"), (dict(refine_max_iterations=0), "refine_max_iterations"),
    (dict(mesh_tolerance=0.0), "mesh_tolerance"), (dict(mesh_tolerance=float("nan")),
                                                   "mesh_tolerance"),
    (dict(mesh_rounds=0), "mesh_rounds"), (dict(retry_starts=-1), "retry_starts"),
    (dict(retry_rounds=0), "retry_rounds"),
    (dict(retry_at_limits=1), "retry_at_limits"), (dict(pumping_starts="yes"), "pumping_starts"),
    (dict(local_lineages=0), "local_lineages"),
    (dict(refiner="cplex"), "refiner"), (dict(continuations=((None, 2.0),)), "ending with 1.0"),
    (dict(continuations=((0.5, 1.0),)), "continuations"), (dict(continuations=()), "continu"),
    (dict(continuations=(None, 1.0)), "tuples of effort scales"),
    (dict(continuations=((None, 1.0), (None, 1.0))), "differ"), (dict(windings=()), "windings"),
    (dict(continuations=ByLinks(((None, 1.0),), ((None, 2.0),))), "ending with 1.0"),
    (dict(continuations=ByLinks([(None, 1.0)], None)), "tuples of effort scales"),
    (dict(local_rounds=ByLinks(2, -1)), "local_rounds"),
    (dict(local_rounds=ByLinks(None, 0)), "local_rounds"),
    (dict(windings=(0, True)), "windings"), (dict(seed_starts=2.0), "seed_starts"),
    (dict(elbow_windings=(1.5,)), "elbow_windings"), (dict(s_windings=(0,)), "s_windings"),
    (dict(s_windings=(float("nan"),)), "s_windings"), (dict(s_windings=(True,)), "s_windings"),
    (dict(hops=-1), "hops"), (dict(hop_batch=0), "hop_batch"), (dict(hop_sigmas=()), "hop_sigmas"),
    (dict(hop_sigmas=(0.3, -1.0)), "hop_sigmas"),
    (dict(path=(Refine(21),)), "a Seed followed by"), (dict(local_rounds=-1), "local_rounds"),
    (dict(budget_s=0.0), "budget_s"), (dict(budget_s=-5), "budget_s"),
    (dict(budget_s=float("inf")), "budget_s"), (dict(budget_s=True), "budget_s"),
    (dict(budget_s="60"), "budget_s"), (dict(budget_starts=0), "budget_starts"),
    (dict(direct_starts=-1), "direct_starts"), (dict(direct_starts=2.0), "direct_starts"),
    (dict(direct_starts=True), "direct_starts"),
    (dict(triage=-1), "triage"), (dict(triage=True), "triage"), (dict(triage=2.0), "triage"),
    (dict(triage=ByLinks(4, -1)), "triage"),
    (dict(shoulder_starts=-1), "shoulder_starts"), (dict(shoulder_starts=True), "shoulder_st"),
    (dict(shoulder_starts=1.5), "shoulder_starts"),
    (dict(shoulder_starts=ByLinks(3, -2)), "shoulder_starts"),
    (dict(late_shoulders=(1.0,)), "late_shoulders"), (dict(late_shoulders=(-0.1,)), "late_sh"),
    (dict(late_shoulders=0.3), "late_shoulders"), (dict(late_shoulders=(True,)), "late_sh"),
    (dict(late_shoulders=ByLinks((0.2,), (2.0,))), "late_shoulders"),
    (dict(late_elbows=(0.5,)), "late_elbows"), (dict(late_elbows=((1.0, 1),)), "late_elb"),
    (dict(late_elbows=((0.5, 0),)), "late_elbows"), (dict(late_elbows=((0.5, True),)), "late_e"),
    (dict(late_elbows=((0.5, 1, 2),)), "late_elbows"),
    (dict(late_elbows=ByLinks(((0.5, 1),), ((-1.0, 1),))), "late_elbows"),
])
def test_bad_strategies(kwargs, words):
    with pytest.raises(ProblemError, match=words):
        Strategy(**kwargs)


def test_guesses_are_deterministic_and_independent_of_how_many_run():
    a = initial_guess(PROBLEM, Start(3, 1), 11)
    b = initial_guess(PROBLEM, Start(3, 1), 11)
    assert np.allclose(a.value(1.3), b.value(1.3))
    assert np.allclose(seed_guesses(PROBLEM, 11, 4)[3].value(1.0),
                       seed_guesses(PROBLEM, 11, 6)[3].value(1.0))
    line = initial_guess(PROBLEM, Start(0), 11)
    assert np.allclose(line.value(2.0).ravel()[:2], [np.pi / 2, 0.0])
    wound = initial_guess(PROBLEM, Start(0, 1), 11)  # the elbow a turn out and back
    assert np.isclose(wound.value(2.0).ravel()[1], 2 * np.pi)
    for guess in (a, line, wound):  # every guess joins the boundary angles
        assert np.allclose(guess.value(0.0).ravel()[:2], 0.0)
        assert np.allclose(guess.value(4.0).ravel()[:2], [np.pi, 0.0])


def test_direct_starts_solve_their_own_draws_at_once_on_the_problem_grid(monkeypatch):
    # the first round runs them once each (no effort-limit continuation), after the others
    def rule(label, stage, knots, limited):
        return {"direct 2": 30.0, "start 1": 50.0}.get(label)

    script = Script(monkeypatch, rule)
    strategy = Strategy(seed_starts=2, direct_starts=3, local_rounds=0,
                        **dict(SCRIPTED, continuations=((None, 1.0), (2.0, 1.0))))
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=strategy)
    seeds = [c for c in script.calls if c[1] == "seed"]
    assert [c[0] for c in seeds] == ["start 1", "start 2", "start 1, limits x2 -> x1",
                                     "start 2, limits x2 -> x1", "direct 1", "direct 2",
                                     "direct 3"]
    direct = [c for c in seeds if c[0].startswith("direct")]
    assert all(c[2] == PROBLEM.knots and c[4] == strategy_module.DIRECT_MAX_ITERATIONS and c[5]
               for c in direct)  # the problem's grid, capped, at the chain's limits
    assert not any(c[1] == "refine" for c in script.calls if c[0].startswith("direct"))
    assert plan.success and plan.optima[0]["found_by"] == "direct 2"  # ranked with the rest
    assert "3 direct starts x [Seed(41)]" in strategy.describe(PROBLEM)
    assert "direct" not in replace(strategy, direct_starts=0).describe(PROBLEM)
    # their draws are a stream of their own: the other starts' guesses do not change
    mine = initial_guess(PROBLEM, Start(2, at_limits=True, direct=True), 11,
                         (0, strategy_module.DIRECT_STREAM))
    theirs = initial_guess(PROBLEM, Start(2), 11, 0)
    assert not np.allclose(mine.value(1.0), theirs.value(1.0))
    assert np.allclose(mine.value(0.0).ravel()[:2], 0.0)
    assert np.allclose(mine.value(4.0).ravel()[:2], [np.pi, 0.0])


def test_direct_starts_add_optima_without_taking_the_other_starts_places(monkeypatch):
    # one ranking place and one origin a round: shared, the dearer start 1 would lose both
    def rule(label, stage, knots, limited):
        if label.startswith("direct 1"):
            return 44.0 if "warped" in label else 45.0
        return {"start 1": 50.0}.get(label, 40.0 if label.startswith("start 1 warped") else None)

    settings = dict(SCRIPTED, rank_candidates=1, local_optima=1, local_rounds=1)
    for direct in (0, 2):
        Script(monkeypatch, rule)
        plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
            seed_starts=1, direct_starts=direct, **settings))
        assert plan.success and plan.optima[0]["cost"] == 40.0
        assert plan.optima[0]["found_by"].startswith("start 1 warped")
    found = [o["found_by"] for o in plan.optima]
    assert "direct 1" in found and any(f.startswith("direct 1 warped") for f in found)


def test_a_warp_retimes_the_knots_but_keeps_their_ends():
    warp = Warp("start 1", 0.3, 1)
    t = np.linspace(0.0, 4.0, 9)
    tau, rate = warp.apply(t)
    assert tau[0] == 0.0 and tau[-1] == pytest.approx(4.0) and np.all(np.diff(tau) > 0)
    assert tau[4] == pytest.approx(2.0 + 0.3 * 4 / np.pi)  # the middle happens later
    assert np.allclose(np.gradient(tau, t)[1:-1], rate[1:-1], atol=0.05)


def test_knot_schedule():
    assert knot_schedule(11, 41) == [11, 21, 41]
    assert knot_schedule(11, 81) == [11, 21, 41, 81]
    assert knot_schedule(11, 30) == [11, 21, 30]
    assert knot_schedule(11, 11) == [11]
    assert knot_schedule(11, 7) == [7]


def test_every_other_pair_of_starts_leaves_a_fixed_duration_free_at_first():
    starts = Strategy().starts(PROBLEM, 0, 8)
    assert [s.free for s in starts] == [False, False, True, True] * 2
    free = Strategy().search_path(PROBLEM, starts[2])
    assert [s.free_duration for s in free] == [(0.5, 1.0)] * 3 + [None]
    assert all(s.free_duration is None for s in Strategy().search_path(PROBLEM, starts[0]))


def test_a_free_duration_spreads_the_starts_over_its_interval():
    free = SwingUpProblem(default_params(2), knots=41, duration=None, min_duration=2.0,
                          max_duration=6.0)
    starts = Strategy().starts(free, 0, 8)
    assert {s.duration for s in starts} == {6.0, 4.0} and starts[0].duration == 6.0
    assert {s.winding for s in starts[:6]} == {0, 1}
    assert [(s.winding, s.mode, s.duration) for s in starts[6:]] == [(1.5, 2, 4.0),
                                                                    (-1.5, 2, 4.0)]


def test_longer_chains_wind_every_further_elbow_both_ways():
    three = SwingUpProblem(default_params(3), knots=41)
    strategy = Strategy()
    # the first elbow's starts: 6 for 2 links, 10 for more (Strategy.first_elbow_starts);
    # the pumping starts (sign patterns x 2 blends x 2 windings: 8 for 2 links, 16 for more)
    # plus, for 2 links, the two S-shaped ones (Strategy.s_windings_for) and the three
    # shoulder starts (Strategy.shoulder_starts_for) and the two late ones
    # (Strategy.late_shoulders_for) and the late elbow one (Strategy.late_elbows_for) and
    # the unperturbed winding (Strategy.line_windings_for)
    assert strategy.starts_for(PROBLEM) == 15 + 8 and strategy.starts_for(three) == 15 + 16
    assert strategy.starts_for(SwingUpProblem(default_params(4), knots=41)) == 18 + 16
    assert Strategy(seed_starts=3, pumping_starts=False).starts_for(three) == 8
    assert Strategy(pumping_starts=True).starts_for(PROBLEM) == 15 + 8
    # every chain retimes one optimum from each of three starts, more links also rank more;
    # the quick strategy retimes the two cheapest (at 2 links; it has no local search beyond)
    assert [(s.rank_candidates_for(p), s.local_optima_for(p), s.follows_lineages(p))
            for s in (strategy, Strategy(rank_candidates=5, local_optima=1,
                                         local_lineages=False), QUICK)
            for p in (PROBLEM, three)] == [(4, 3, True), (8, 3, True), (5, 1, False),
                                           (5, 1, False), (2, 2, False), (2, 2, False)]
    # three effort-limit continuations for 2 links, the first only for more
    assert strategy.continuations_for(PROBLEM) == ((None, 1.0), (2.0, 1.0), (3.0, 1.0))
    assert strategy.continuations_for(three) == ((None, 1.0),)
    assert Strategy(continuations=((3.0, 1.0),)).continuations_for(three) == ((3.0, 1.0),)
    starts = strategy.starts(three, 0, 15)
    # the first ten are a 2-link chain's: the first elbow, windings (0, 1); then the late
    # elbow start (the last elbow, Strategy.late_elbows_for)
    assert [(s.joint, s.winding, s.free) for s in starts[:10]] == [
        (1, w, f) for (w, f) in [(0, False), (1, False), (0, True), (1, True)] * 2
        + [(0, False), (1, False)]]
    assert (starts[10].joint, starts[10].winding, starts[10].onset) == (2, 1.5, 0.5)
    assert [(s.joint, s.winding, s.free) for s in starts[11:]] == [
        (2, 1, False), (2, -1, False), (2, 1, True), (2, -1, True)]
    assert "joint 3 -1 turn" in starts[12].label
    guess = initial_guess(three, starts[12], 11)
    line = initial_guess(three, replace(starts[12], winding=0), 11)  # the same perturbation
    assert np.isclose(guess.value(2.0).ravel()[2] - line.value(2.0).ravel()[2], -2 * np.pi)
    assert np.allclose(guess.value(2.0).ravel()[:2], line.value(2.0).ravel()[:2])
    # the retry round goes on with the first elbow's starts
    assert [s.joint for s in strategy.starts(three, 31, 3)] == [1, 1, 1]
    assert {(s.joint, s.winding) for s in strategy.starts(PROBLEM, 0, 10)} == {
        (1, 0), (1, 1), (1, 1.5), (1, -1.5), (0, 1)}
    assert [s.joint for s in strategy.starts(PROBLEM, 14, 2)] == [1, 1]  # and the retry
    assert Strategy(s_windings=(2.0,)).starts_for(three) == 32  # S-starts where set


def test_s_windings_wind_the_elbow_one_way_then_the_other_from_the_straight_line():
    starts = Strategy(shoulder_starts=0, late_shoulders=(), late_elbows=(),
                      line_windings=()).starts(PROBLEM, 0, 10)
    s_starts = [s for s in starts if s.mode == 2]
    assert [(s.index, s.winding, s.perturbed, s.free) for s in s_starts] == [
        (6, 1.5, False, True), (7, -1.5, False, True)]  # pair 3: the duration continuation
    assert "elbow +1.5 S turn, unperturbed" in s_starts[0].label
    assert [s.index for s in starts[8:]] == [8, 9] and all(s.perturbed for s in starts[8:])
    line = initial_guess(PROBLEM, Start(0), 21)  # knots at every quarter of T
    guess = initial_guess(PROBLEM, s_starts[1], 21)
    T = PROBLEM.nominal_duration
    for t, turn in ((0.0, 0.0), (T / 4, -1.5), (T / 2, 0.0), (3 * T / 4, 1.5), (T, 0.0)):
        x, x_line = guess.value(t).ravel(), line.value(t).ravel()
        assert np.isclose(x[1] - x_line[1], 2 * np.pi * turn, atol=1e-9)
        assert np.isclose(x[0], x_line[0])  # the shoulder as the straight line's
    assert np.isclose(guess.value(0.0).ravel()[3] - line.value(0.0).ravel()[3],
                      -2 * np.pi * 1.5 * 2 * np.pi / T)  # the elbow speed its derivative


def test_shoulder_starts_turn_the_first_link_alone_round_the_others_keep_their_line():
    strategy = Strategy(shoulder_starts=3, late_shoulders=(), late_elbows=(),
                        pumping_starts=False, line_windings=())
    starts = strategy.starts(PROBLEM, 0, strategy.starts_for(PROBLEM))
    assert strategy.starts_for(PROBLEM) == 8 + 3 and len(starts) == 11
    shoulders = [s for s in starts if s.counter]
    # after the first elbow's and the S-shaped starts; the first unperturbed; the first and
    # every other one after it with the duration continuation
    assert [(s.index, s.joint, s.winding, s.perturbed, s.free) for s in shoulders] == [
        (8, 0, 1, False, True), (9, 0, 1, True, False), (10, 0, 1, True, True)]
    assert "shoulder +1 turn, the elbow against it, unperturbed" in shoulders[0].label
    T = PROBLEM.nominal_duration
    line = initial_guess(PROBLEM, Start(0), 21)  # knots at every quarter of T
    guess = initial_guess(PROBLEM, shoulders[0], 21)
    for t in (0.0, T / 4, T / 2, T):
        x, x_line = guess.value(t).ravel(), line.value(t).ravel()
        turn = 2 * np.pi * np.sin(np.pi * t / T)
        assert np.allclose(x[:2] - x_line[:2], [turn, -turn], atol=1e-9)
        assert np.isclose(x[0] + x[1], x_line[0] + x_line[1])  # the last link's line
    speed = 2 * np.pi * np.pi / T  # at t = 0, the derivative of the turn
    assert np.allclose(guess.value(0.0).ravel()[2:] - line.value(0.0).ravel()[2:],
                       [speed, -speed])
    # a perturbed one: the same perturbation as its index's, turned alike
    plain = initial_guess(PROBLEM, replace(shoulders[1], winding=0), 11).value(T / 2).ravel()
    turned = initial_guess(PROBLEM, shoulders[1], 11).value(T / 2).ravel()
    assert np.allclose(turned[:2] - plain[:2], [2 * np.pi, -2 * np.pi])
    # with more links, the links beyond the second keep their angles too; the budget's
    # starts, which turn other elbows in turn, leave the shoulder starts as they are
    three = SwingUpProblem(default_params(3), knots=41)
    shoulder = strategy.shoulder_start(three, 10, 0)
    x = initial_guess(three, shoulder, 11).value(2.0).ravel()
    x_line = initial_guess(three, Start(0), 11).value(2.0).ravel()
    assert np.allclose(x[:3] - x_line[:3], [2 * np.pi, -2 * np.pi, 0.0])
    assert Strategy(shoulder_starts=ByLinks(3, 1)).starts_for(three) == 31 + 1
    budget = [s for s in Strategy(shoulder_starts=ByLinks(0, 2), pumping_starts=False)
              .budget_starts_at(three, 0, 14 + 2) if s.counter]
    assert [(s.joint, s.winding) for s in budget] == [(0, 1), (0, 1)]
    # a free duration's: at the middle of its interval, then at its longest
    free = SwingUpProblem(default_params(2), duration=None, min_duration=2.0, max_duration=6.0)
    assert [(s.duration, s.free) for s in strategy.starts(free, 8, 3)] == [
        (4.0, False), (6.0, False), (4.0, False)]
    # by default three for 2 links, none for more
    assert Strategy().shoulder_starts_for(PROBLEM) == 3
    assert Strategy().shoulder_starts_for(three) == 0


def test_late_shoulder_starts_swing_first_and_turn_the_first_link_round_after():
    strategy = Strategy(pumping_starts=False)
    starts = strategy.starts(PROBLEM, 0, strategy.starts_for(PROBLEM))
    late = [s for s in starts if s.onset and s.counter]
    # after the shoulder starts, unperturbed, with the duration continuation
    assert [(s.index, s.joint, s.winding, s.counter, s.perturbed, s.free, s.onset)
            for s in late] == [(11, 0, 1, True, False, True, 0.2),
                               (12, 0, 1, True, False, True, 0.35)]
    assert "shoulder +1 turn, the elbow against it, from 0.35 T, unperturbed" in late[1].label
    T = PROBLEM.nominal_duration
    line = initial_guess(PROBLEM, Start(0), 41)  # knots every T / 40
    guess = initial_guess(PROBLEM, late[1], 41)
    for t in np.linspace(0.0, 0.35 * T, 8)[:-1]:  # before the onset: the straight line
        assert np.allclose(guess.value(t).ravel(), line.value(t).ravel(), atol=1e-9)
    assert np.allclose(guess.value(0.35 * T).ravel()[:2], line.value(0.35 * T).ravel()[:2])
    for s in (0.5, 0.675, 0.9, 1.0):  # after it, a revolution out and back over [0.35 T, T]
        x, x_line = guess.value(s * T).ravel(), line.value(s * T).ravel()
        turn = 2 * np.pi * np.sin(np.pi * (s - 0.35) / 0.65)
        assert np.allclose(x[:2] - x_line[:2], [turn, -turn], atol=1e-9)
    rate = 2 * np.pi * np.pi / (0.65 * T) * np.cos(np.pi * (0.5 - 0.35) / 0.65)
    assert np.allclose(guess.value(0.5 * T).ravel()[2:] - line.value(0.5 * T).ravel()[2:],
                       [rate, -rate])  # the speeds the turn's derivative
    # none with more links (stop 50 measured two only); set, per chain length
    three = SwingUpProblem(default_params(3), knots=41)
    assert Strategy().late_shoulders_for(three) == () and Strategy().starts_for(three) == 31
    assert Strategy(late_shoulders=ByLinks((), (0.5,))).starts_for(three) == 32
    assert Strategy(late_shoulders=()).starts_for(PROBLEM) == 13 + 8
    assert QUICK.late_shoulders_for(PROBLEM) == ()


def test_late_elbow_start_swings_first_and_turns_the_elbow_round_after():
    strategy = Strategy(pumping_starts=False)
    starts = strategy.starts(PROBLEM, 0, strategy.starts_for(PROBLEM))
    late = [s for s in starts if s.onset and not s.counter]
    # after the late shoulder starts, unperturbed, at the fixed duration
    assert [(s.index, s.joint, s.winding, s.perturbed, s.free, s.onset) for s in late] == [
        (13, 1, 1, False, False, 0.5)]
    assert "elbow +1 turn, from 0.5 T, unperturbed" in late[0].label
    T = PROBLEM.nominal_duration
    line = initial_guess(PROBLEM, Start(0), 41)
    guess = initial_guess(PROBLEM, late[0], 41)
    for t in np.linspace(0.0, 0.5 * T, 6):  # up to the onset: the straight line
        assert np.allclose(guess.value(t).ravel()[:2], line.value(t).ravel()[:2], atol=1e-9)
    for s in (0.6, 0.75, 0.9, 1.0):  # the elbow alone a revolution out and back after it
        x, x_line = guess.value(s * T).ravel(), line.value(s * T).ravel()
        turn = 2 * np.pi * np.sin(np.pi * (s - 0.5) / 0.5)
        assert np.allclose(x[:2] - x_line[:2], [0.0, turn], atol=1e-9)
    # a free duration's at its longest, fixed; none with more links; set per chain length
    free = SwingUpProblem(default_params(2), duration=None, min_duration=2.0, max_duration=6.0)
    assert [(s.duration, s.free) for s in strategy.starts(free, 13, 1)] == [(6.0, False)]
    three = SwingUpProblem(default_params(3), knots=41)
    four = SwingUpProblem(default_params(4), knots=41)
    assert Strategy().late_elbows_for(three) == ((0.5, 1.5),)
    assert Strategy().late_elbows_for(four) == ()  # measured dearer there (stop 51)
    assert Strategy(late_elbows=ByLinks(None, ((0.4, 2),))).late_elbows_for(four) == ((0.4, 2),)
    assert Strategy(late_elbows=()).starts_for(PROBLEM) == 14 + 8
    assert Strategy(late_elbows=ByLinks((), ((0.3, 1), (0.6, -1)))).starts_for(three) == 32
    # with more links, the last elbow 1.5 revolutions, the others on the straight line; the
    # time budget's re-winding of every elbow in turn leaves it as it is
    start = Strategy().late_elbow_start(three, 10, 0.5, 1.5)
    x = initial_guess(three, start, 41).value(0.75 * T).ravel()
    x_line = initial_guess(three, Start(0), 41).value(0.75 * T).ravel()
    assert np.allclose(x[:3] - x_line[:3], [0.0, 0.0, 3 * np.pi], atol=1e-9)
    budget = [s for s in Strategy().budget_starts_at(three, 0, 31) if s.onset]
    assert [(s.index, s.joint, s.winding) for s in budget] == [(10, 2, 1.5)]
    assert QUICK.late_elbows_for(PROBLEM) == ()


def test_basin_hopping_shakes_the_cheapest_and_follows_a_cheaper_landing(monkeypatch):
    table = {1: full_path(70.0), 2: full_path(80.0)}

    def rule(label, stage, knots, limited):
        if label == "start 1 hop 1":
            return 60.0  # the second hop lands in a cheaper basin
        if "hop" in label or "warped" in label:
            return 90.0
        return by_start(table)(label, stage, knots, limited)

    script = Script(monkeypatch, rule)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=2, local_rounds=0, hops=4, hop_batch=2, warps=((0.3, 1),), **SCRIPTED))
    refined = [c[0] for c in script.calls if c[1] == "refine" and ("hop" in c[0]
                                                                  or "warped" in c[0])]
    assert refined == ["start 1 hop 0", "start 1 hop 1",  # from the cheapest start
                       "start 1 hop 1 warped +0.3 x 1",  # the new basin, retimed once
                       "start 1 hop 1 hop 2", "start 1 hop 1 hop 3"]  # then shaken itself
    assert plan.cost == 60.0 and plan.optima[0]["found_by"] == "start 1 hop 1"
    # no hops by default
    script = Script(monkeypatch, rule)
    plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(seed_starts=2, local_rounds=0,
                                                            **SCRIPTED))
    assert not any("hop" in label for label in script.labels())


def scripted_clock(monkeypatch, *readings):
    """The time budget's clock reads ``readings`` in turn (the search's start first), then
    the last one for ever."""
    calls = []

    def now():
        calls.append(None)
        return readings[min(len(calls), len(readings)) - 1]

    monkeypatch.setattr(strategy_module, "_now", now)


def test_a_time_budget_runs_rounds_of_new_starts_and_hops_until_it_is_spent(monkeypatch):
    def rule(label, stage, knots, limited):
        if label == "start 4":
            return 60.0  # the first budget round's second start: a cheaper basin
        if "hop" in label or "warped" in label:
            return 90.0
        return by_start({1: full_path(70.0), 2: full_path(80.0), 3: full_path(95.0)})(
            label, stage, knots, limited)

    budget = Strategy(seed_starts=2, retry_starts=0, local_rounds=0, budget_s=100.0,
                      budget_starts=2, hop_batch=1, warps=((0.3, 1),), **SCRIPTED)
    scripted_clock(monkeypatch, 0.0, 10.0, 50.0, 150.0)  # two rounds begin under 100 s
    script = Script(monkeypatch, rule)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=budget)
    assert script.labels("seed") == [f"start {j}" for j in range(1, 7)]  # 2, then 2 + 2
    assert [c[0] for c in script.calls if c[1] == "refine" and len(c[0].split()) > 2] == [
        "start 4 warped +0.3 x 1",  # the round's new cheapest, retimed
        "start 4 hop 0", "start 4 hop 1"]  # a hop per round from the cheapest
    assert plan.cost == 60.0 and plan.optima[0]["found_by"] == "start 4"
    assert any(note.startswith("the time budget of 100 s ran 2 round(s)") for note in plan.notes)
    assert "while under 100 s, rounds of 2 new starts and 1 hop(s)" in plan.strategy
    # a budget spent by the search itself runs no round; no budget, no round
    for strategy, readings in ((budget, (0.0, 100.0)), (replace(budget, budget_s=None), (0.0,))):
        scripted_clock(monkeypatch, *readings)
        script = Script(monkeypatch, rule)
        plan = plan_swingup(PROBLEM, solver="snopt", strategy=strategy)
        assert script.labels("seed") == ["start 1", "start 2"] and plan.cost == 70.0
        assert ("ran 0 round(s)" in " ".join(plan.notes)) is (strategy.budget_s is not None)


def test_a_time_budget_goes_on_starting_where_no_start_completed(monkeypatch):
    table = {3: full_path(75.0)}  # only the budget's first start completes
    scripted_clock(monkeypatch, 0.0, 1.0, 99.0)
    script = Script(monkeypatch, by_start(table))
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        seed_starts=2, retry_starts=0, local_rounds=0, budget_s=5.0, budget_starts=1,
        hop_batch=1, **SCRIPTED))
    assert script.labels("seed") == ["start 1", "start 2", "start 3"]
    assert plan.success and plan.cost == 75.0 and plan.optima[0]["found_by"] == "start 3"


def test_the_time_budget_starts_turn_every_elbow():
    strategy = Strategy()
    # two links: the first elbow's starts, as the first round's
    assert strategy.budget_starts_at(PROBLEM, 16, 4) == strategy.starts(PROBLEM, 16, 4)
    three = SwingUpProblem(default_params(3), knots=41)
    starts = strategy.budget_starts_at(three, 24, 4)
    assert [(s.index, s.joint, s.winding) for s in starts] == [
        (24, 1, 0), (25, 2, 1), (26, 1, 1), (27, 2, -1)]
    assert [s.free for s in starts] == [s.free for s in strategy.starts(three, 24, 4)]


def test_a_hop_shakes_the_angles_smoothly_and_keeps_the_ends():
    t = np.linspace(0.0, 4.0, 41)
    x = np.zeros((41, 4))
    a = Hop("start 1", 3, 0.5).apply(t, x, 2, seed=0)
    assert np.allclose(a, Hop("start 1", 3, 0.5).apply(t, x, 2, seed=0))  # deterministic
    assert not np.allclose(a, Hop("start 1", 4, 0.5).apply(t, x, 2, seed=0))
    assert np.allclose(Hop("start 1", 3, 1.0).apply(t, x, 2, seed=0), 2 * a)
    assert np.allclose(a[[0, -1], :2], 0.0) and np.ptp(a[:, :2]) > 0.1
    assert np.allclose(np.gradient(a[:, :2], t, axis=0)[1:-1], a[1:-1, 2:], atol=0.05)
    assert np.allclose(x, 0.0)  # the knots given are left alone


@pytest.mark.parametrize("scale_inputs", [True, False])
def test_a_chain_whose_inputs_outweigh_its_states_is_solved_with_them_scaled(
        monkeypatch, scale_inputs):
    """The strategy's solves of a light, short chain build the transcription with its inputs
    scaled by input_scale (unless scale_inputs is off); the note's chain's unscaled."""
    built = []

    class Stop(Exception):
        pass

    def record(problem, knots, times=None, scale=None, collocation="numpy"):
        built.append(scale)
        raise Stop

    monkeypatch.setattr(strategy_module, "HermiteSimpson", record)
    light = AcrobotParams(masses=(0.52, 0.63), lengths=(0.2, 0.3), com=(0.2, 0.26),
                          inertias=(0.011, 0.01), torque_limit=6.0)
    for params in (light, default_params(2)):  # a seed stage, as a path runs it
        problem = SwingUpProblem(params, knots=49, duration=2.0)
        with pytest.raises(Stop):
            strategy_module._seed(problem, Start(1), Seed(11), Strategy(scale_inputs=scale_inputs),
                                  "start 1")
    factor = input_scale(light, 49, 2.0)
    if scale_inputs:
        np.testing.assert_array_equal(built[0], [1, 1, 1, 1, factor])
    else:
        assert built[0] is None
    assert built[1] is None
    # The strategy as run says so, for the light chain only and only with scale_inputs.
    strategy = Strategy(scale_inputs=scale_inputs)
    said = strategy.describe(SwingUpProblem(light, knots=49, duration=2.0))
    assert (f"the inputs scaled by {factor:.3g} on the NumPy transcription" in said) == scale_inputs
    assert "scaled" not in strategy.describe(SwingUpProblem(default_params(2), knots=49))


def _scripted_mesh_by(monkeypatch, meets):
    """The mesh scripted: its knots (cost x[0, 0]) meet the tolerance iff
    ``meets(knots, cost)``."""
    def mesh(problem, samples, stage, strategy, label):
        knots, cost = len(samples[0]), float(samples[1][0, 0])
        ok = meets(knots, cost)
        status = "kept the knots" + ("" if ok else " (over the tolerance 0.01)")
        return [StageReport("mesh", label, knots, "ipopt", "numpy", True, status, cost, 0.0,
                            None, 0, samples, within_tolerance=ok)]
    monkeypatch.setattr(strategy_module, "_mesh", mesh)


BEYOND = dict(DENSE, seed_starts=4, polish_candidates=1)


def _dear_when_dense(label, stage, knots, limited):
    """Four optima, 50 + the start's number (1-4) on the problem's 41 knots; on 81 start 1's
    costs 501, the others' 80 + it."""
    number = int(label.split()[1].rstrip(","))
    return (501.0 if number == 1 else 80.0 + number) if knots == 81 else 50.0 + number


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # scripted knots: no trajectory
@pytest.mark.parametrize("beyond", [True, False])
def test_a_dear_densified_plan_loses_to_the_next_optimum_that_meets(monkeypatch, beyond):
    # the cheapest optimum (51) misses on 41 knots and meets on 81 at 501; the next (52)
    # meets on 41: the plan is the cheaper of the two, not the first found
    Script(monkeypatch, _dear_when_dense)
    _scripted_mesh_by(monkeypatch, lambda knots, cost: knots == 81 or cost == 52.0)
    plan = plan_swingup(PROBLEM, solver="snopt",
                        strategy=Strategy(**BEYOND, polish_beyond=beyond))
    assert [o["cost"] for o in plan.optima] == [51.0, 52.0, 53.0, 54.0]
    assert plan.success
    if beyond:
        assert plan.cost == 52.0 and plan.knots == 41
        assert any("Strategy.polish_beyond" in n for n in plan.notes)
    else:  # the old rule: the first polished optimum densified, however dear
        assert plan.cost == 501.0 and plan.knots == 81
        assert any("on 81, twice the segments" in n for n in plan.notes)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # scripted knots: no trajectory
@pytest.mark.parametrize("beyond", [True, False])
def test_every_miss_is_densified_and_the_cheapest_kept(monkeypatch, beyond):
    # nothing meets on 41 knots; on 81 start 1's optimum costs 501, 9.8 times its ranked 51
    # (not what the ranking said, DENSE_TRUST): with polish_beyond start 2 is polished too
    # (polish_candidates more: one) and densified, 82
    script = Script(monkeypatch, _dear_when_dense)
    _scripted_mesh_by(monkeypatch, lambda knots, cost: knots == 81)
    plan = plan_swingup(PROBLEM, solver="snopt",
                        strategy=Strategy(**BEYOND, polish_beyond=beyond))
    dense = sorted({c[0].split(",")[0] for c in script.calls if c[2] == 81})
    assert plan.success and plan.knots == 81
    assert (plan.cost, dense) == ((82.0, ["start 1", "start 2"]) if beyond
                                  else (501.0, ["start 1"]))


def test_polish_beyond_skips_optima_whose_knots_are_no_trajectory(monkeypatch):
    # the next optimum (52) misses the model by 5 rad on its ranking knots (over reject_miss):
    # it is not polished; the one after it (53, 0.5 rad) is, and meets the tolerance
    Script(monkeypatch, _dear_when_dense)
    _scripted_mesh_by(monkeypatch, lambda knots, cost: cost == 53.0)
    monkeypatch.setattr(su, "knot_integration_errors", lambda params, t, x, u: np.full(
        len(t) - 1, 5.0 if x[0, 0] == 52.0 else 0.5))
    plan = plan_swingup(PROBLEM, solver="snopt",
                        strategy=Strategy(**dict(BEYOND, reject_miss=1.0)))
    assert plan.success and plan.cost == 53.0 and plan.knots == 41
    assert [o["worst_segment_error"] for o in plan.optima] == [0.5, 5.0, 0.5, 0.5]
    with pytest.raises(ProblemError, match="polish_beyond"):
        Strategy(polish_beyond="yes")


def _beyond_no_trajectory(monkeypatch, least_cost):
    """The polish scripted past cheaper optima that are no trajectory: start 1's optimum (51)
    and start 2's (52) miss the model by 5 rad (over reject_miss 1), the others by 0.5, and
    only start 3's (53) meets the tolerance; the least effort route (scripted) finds a
    swing-up within the limits, planned at ``least_cost`` (None: it fails) with knots that
    obey the model. Returns the list the route's calls are logged in."""
    Script(monkeypatch, _dear_when_dense)
    _scripted_mesh_by(monkeypatch, lambda knots, cost: cost == 53.0)
    monkeypatch.setattr(su, "knot_integration_errors", lambda params, t, x, u: np.full(
        len(t) - 1, {51.0: 5.0, 52.0: 5.0, least_cost: 1e-4}.get(x[0, 0], 0.5)))
    calls = []
    K = 4 * PROBLEM.knots - 3
    t, u = np.linspace(0.0, 4.0, K), np.zeros((K, 1))
    found = (t, np.full((K, 4), least_cost or 0.0), u)
    within = LeastEffort(0.7, (7.0,), "start 4", samples=found)

    def least(problem, **kwargs):
        calls.append(("least", problem.knots))
        return within

    def from_least(problem, looked, strategy, name, refiner, least, failed, stages, progress):
        calls.append(("from", problem.knots, looked.knots))
        report = StageReport("final", "least", K, "snopt", "plant", least_cost is not None,
                             "scripted", least_cost or 1e9, 0.0, None, 0, found)
        optimum = {"cost": least_cost, "found_by": "least effort", "chosen": True}
        return looked, su._answer(report), (*stages, report), (optimum,), ("re-solved",)

    monkeypatch.setattr(su, "least_effort", least)
    monkeypatch.setattr(su, "_from_least_effort", from_least)
    return calls


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # scripted knots: no trajectory
@pytest.mark.parametrize("route", [True, False])
def test_a_plan_past_optima_that_are_no_trajectory_loses_to_a_cheaper_least_effort_plan(
        monkeypatch, route):
    # the plan from beyond (53) passed optima missing by 5 rad, which the rule without
    # polish_beyond rejected and went to the least effort limits: that route runs too (on
    # four times the segments) and its plan, 40, is kept, with both routes' optima
    calls = _beyond_no_trajectory(monkeypatch, 40.0)
    measured, errors = [], su.knot_integration_errors

    def counted(params, t, x, u):
        measured.append(x[0, 0])
        return errors(params, t, x, u)

    monkeypatch.setattr(su, "knot_integration_errors", counted)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
        **dict(BEYOND, reject_miss=1.0, least_effort_beyond=route)))
    assert plan.success
    if not route:
        assert plan.cost == 53.0 and calls == [] and plan.least_effort is None
        return
    assert calls == [("least", 161), ("from", 41, 161)]
    assert measured.count(40.0) == 1  # the kept knots integrated once: judged and reported
    assert plan.cost == 40.0 and plan.knots == 161 and plan.least_effort is not None
    assert [o["cost"] for o in plan.optima] == [51.0, 52.0, 53.0, 54.0, 40.0]
    assert [o["chosen"] for o in plan.optima] == [False] * 4 + [True]
    assert any("least effort route planned 40, kept" in n for n in plan.notes)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # scripted knots: no trajectory
@pytest.mark.parametrize("least_cost", [60.0, None])
def test_a_plan_past_optima_that_are_no_trajectory_is_kept_where_least_effort_is_dearer(
        monkeypatch, least_cost):
    # the least effort route plans dearer (60) or fails: the plan from beyond is kept
    calls = _beyond_no_trajectory(monkeypatch, least_cost)
    plan = plan_swingup(PROBLEM, solver="snopt",
                        strategy=Strategy(**dict(BEYOND, reject_miss=1.0)))
    assert calls == [("least", 161), ("from", 41, 161)]
    assert plan.success and plan.cost == 53.0 and plan.knots == 41
    assert plan.least_effort is None
    assert [o["chosen"] for o in plan.optima] == [False, False, True, False, False]
    said = "planned 60" if least_cost else "planned nothing"
    assert any(said + ", so the plan from beyond is kept" in n for n in plan.notes)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # scripted knots: no trajectory
def test_a_plan_past_optima_that_only_miss_the_tolerance_runs_no_least_effort(monkeypatch):
    # the polished optimum passed (51) misses by 0.9 only (under reject_miss 1): not the
    # case the least effort route is for, so it is not run
    calls = _beyond_no_trajectory(monkeypatch, 40.0)
    monkeypatch.setattr(su, "knot_integration_errors", lambda params, t, x, u: np.full(
        len(t) - 1, {51.0: 0.9, 52.0: 5.0}.get(x[0, 0], 0.5)))
    plan = plan_swingup(PROBLEM, solver="snopt",
                        strategy=Strategy(**dict(BEYOND, reject_miss=1.0)))
    assert plan.success and plan.cost == 53.0 and calls == []
    with pytest.raises(ProblemError, match="least_effort_beyond"):
        Strategy(least_effort_beyond=1)


def test_densify_stops_at_optima_dearer_than_the_cheapest_plan(monkeypatch):
    # nothing meets on 41 knots; densified, start 1's optimum costs 501 and start 2's 52.5:
    # starts 3 and 4 (53, 54 after the ranking mesh) cannot be cheaper, so are not densified
    script = Script(monkeypatch, lambda label, stage, knots, limited: (
        {1: 501.0, 2: 52.5}.get(int(label.split()[1].rstrip(",")), 90.0) if knots == 81
        else 50.0 + int(label.split()[1].rstrip(","))))
    _scripted_mesh_by(monkeypatch, lambda knots, cost: knots == 81)
    plan = plan_swingup(PROBLEM, solver="snopt",
                        strategy=Strategy(**dict(BEYOND, polish_candidates=2)))
    dense = sorted({c[0].split(",")[0] for c in script.calls if c[2] == 81})
    polished = sorted({c[0].split(",")[0] for c in script.calls if c[1] == "final"})
    assert plan.success and plan.knots == 81 and plan.cost == 52.5
    assert dense == ["start 1", "start 2"] and polished == ["start 2"]


def test_line_windings_turn_the_elbow_out_and_back_from_the_straight_line_unperturbed():
    strategy = Strategy()
    starts = strategy.starts(PROBLEM, 0, strategy.starts_for(PROBLEM))
    last = starts[-1]  # after every other start of the first round
    assert (last.index, last.winding, last.mode, last.perturbed, last.free, last.joint) == (
        14 + 8, 1.0, 1, False, True, 1)  # a fixed duration: with the duration continuation
    assert "elbow +1 turn, unperturbed" in last.label
    line = initial_guess(PROBLEM, Start(0), 21)
    guess = initial_guess(PROBLEM, last, 21)
    T = PROBLEM.nominal_duration
    for t, turn in ((0.0, 0.0), (T / 2, 1.0), (T, 0.0)):
        x, x_line = guess.value(t).ravel(), line.value(t).ravel()
        assert np.isclose(x[1] - x_line[1], 2 * np.pi * turn, atol=1e-9)
        assert np.isclose(x[0], x_line[0])
    free = SwingUpProblem(default_params(2), duration=None, min_duration=2.0, max_duration=6.0)
    last = strategy.starts(free, 0, strategy.starts_for(free))[-1]
    assert (last.duration, last.free, last.perturbed) == (6.0, False, False)  # the longest
    # none with more links (unmeasured there), set per chain length; retry starts after it
    three = SwingUpProblem(default_params(3), knots=41)
    assert strategy.line_windings_for(three) == () and QUICK.line_windings_for(PROBLEM) == ()
    assert Strategy(line_windings=ByLinks((), (1.0, -1.0))).starts_for(three) == 33
    assert Strategy(line_windings=()).starts_for(PROBLEM) == 14 + 8
    retry = strategy.starts(PROBLEM, strategy.retry_first(PROBLEM, 0), 2)
    assert [s.index for s in retry] == [23, 24] and all(s.perturbed for s in retry)
    for bad in ((0.0,), (float("inf"),), 1.0, ByLinks((1.0,), ("x",))):
        with pytest.raises(ProblemError, match="line_windings"):
            Strategy(line_windings=bad)


def test_a_densified_plan_near_its_ranked_cost_ends_the_polish(monkeypatch):
    # start 1's optimum (51) meets only on 81 knots, at 60 (within DENSE_TRUST of 51): no
    # other optimum is polished or densified
    script = Script(monkeypatch, lambda label, stage, knots, limited: (
        60.0 if knots == 81 else 50.0 + int(label.split()[1].rstrip(","))))
    _scripted_mesh_by(monkeypatch, lambda knots, cost: knots == 81)
    plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(**BEYOND))
    meshed = sorted({c[0].split(",")[0] for c in script.calls
                     if c[1] == "refine" and c[2] == 81})
    assert plan.success and plan.knots == 81 and plan.cost == 60.0
    assert meshed == ["start 1"] and su.DENSE_TRUST * 51.0 >= 60.0


def test_polish_beyond_leaves_the_fallback_where_nothing_meets(monkeypatch):
    # nothing meets the tolerance on either grid: the plan is the closest of the first
    # polished (start 1's, missing by 3), not a further optimum that misses by less (0.5),
    # so that reject_miss judges what it judged without polish_beyond
    Script(monkeypatch, _dear_when_dense)
    _scripted_mesh_by(monkeypatch, lambda knots, cost: False)
    monkeypatch.setattr(su, "knot_integration_errors", lambda params, t, x, u: np.full(
        len(t) - 1, 3.0 if x[0, 0] == 51.0 else 0.5))
    for beyond in (True, False):
        plan = plan_swingup(PROBLEM, solver="snopt", strategy=Strategy(
            **dict(BEYOND, reject_miss=10.0, polish_beyond=beyond)))
        assert plan.success and plan.cost == 51.0 and plan.knots == 41
        assert any("nor on 81 (Strategy.densify)" in n for n in plan.notes)
