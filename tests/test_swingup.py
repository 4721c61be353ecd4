"""Swing-up planning: small problems on each solver, the strategy, limits, failures."""

from __future__ import annotations

import numpy as np
import pytest

from drake_acrobot import AcrobotParams, ProblemError, SolverUnavailableError, default_params
from drake_acrobot import equations as eq
from drake_acrobot.params import DEFAULT_MESH_TOLERANCE
from drake_acrobot.simulate import integrate_rk4
from drake_acrobot.solvers import available_solvers, resolve_solver
from drake_acrobot.strategy import StageReport, equidistribute, knot_schedule, usable_workers
from drake_acrobot.swingup import (
    PLAIN,
    Strategy,
    SwingUpProblem,
    knot_integration_errors,
    plan_swingup,
    seed_guesses,
)

# A small problem every solver handles in a few seconds: 2 links, 11 knots, 4 s, |u| <= 10.
SMALL = SwingUpProblem(default_params(2), knots=11)
FAST = Strategy(seed_starts=3, mesh_tolerance=None)  # uniform knots: the strategy alone


@pytest.fixture(scope="module")
def small_plans():
    return {name: plan_swingup(SMALL, solver=name, strategy=FAST) for name in available_solvers()}


@pytest.mark.parametrize("name", ["snopt", "ipopt", "nlopt"])
def test_each_solver_solves_the_small_problem(small_plans, name):
    plan = small_plans[name]
    assert plan.success, plan.status
    assert plan.solver == name and plan.stages[-1].solver == name
    assert plan.boundary_error < 1e-6
    assert plan.torque_violation <= 1e-9
    assert plan.dynamics_error_midpoint < 1e-5
    assert np.max(np.abs(plan.u)) <= 10.0 + 1e-9
    assert plan.duration_s == pytest.approx(4.0)
    assert plan.knots == 11


def test_nlopt_from_a_warm_start_holds_constraints_to_1e6_where_asked_for_tighter():
    # SLSQP stalls at 1e-8 from the meshed 3-link knots (see NLOPT_WARM_CONSTRAINT_TOL).
    from pathlib import Path

    from drake_acrobot.solvers import NLOPT_WARM_CONSTRAINT_TOL, _options

    def constraint_tol(tolerance, warm_start):
        options = _options("nlopt", Path("unused.log"), 10, tolerance, warm_start)
        return options.options["NLopt"]["constraint_tol"]

    loose = NLOPT_WARM_CONSTRAINT_TOL
    assert constraint_tol(loose / 100, warm_start=False) == loose / 100  # cold: as asked
    for tight in (loose / 100, loose / 1000, loose / 10):
        assert constraint_tol(tight, warm_start=True) == loose
    assert constraint_tol(10 * loose, warm_start=True) == 10 * loose  # a looser request stands


def test_solvers_agree_on_the_cost_from_the_same_optimum(small_plans):
    # Every solver's final solve on the plant, started from the knots of one plan (an optimum
    # of the same transcription), ends within 1 % of that plan's cost.
    from drake_acrobot.swingup import _solve_on_plant
    from drake_acrobot.transcription import hermite_trajectories

    plan = small_plans["snopt"]
    guess = hermite_trajectories(SMALL.params, plan.t, plan.x, plan.u)
    for name in available_solvers():
        _, out, report = _solve_on_plant(SMALL, FAST, name, SMALL.knots, *guess, "final",
                                         FAST.max_iterations, None, warm_start=True)
        assert report.success, (name, report.status)
        assert abs(report.cost / plan.cost - 1) < 0.01, (name, report.cost, plan.cost)


def test_knot_integration_errors_converge_to_the_exact_segment_errors():
    # 20 RK4 substeps per segment (the default) already give each segment's mismatch to 1e-5
    # (relative) of a 400-step RK4 of the hand-derived f, on knots far from the dynamics.
    p = default_params(2)
    rng = np.random.default_rng(11)
    t = np.linspace(0.0, 2.0, 9)
    x, u = rng.normal(0, 1.5, (9, 4)), rng.uniform(-10, 10, (9, 1))
    errors = knot_integration_errors(p, t, x, u)
    for k in range(8):
        hold = lambda ti, k=k: u[k] + (ti - t[k]) / (t[k + 1] - t[k]) * (u[k + 1] - u[k])  # noqa: E731
        xs = integrate_rk4(lambda ti, xi, hold=hold: eq.dynamics(p, xi, hold(ti)), x[k],
                           np.linspace(t[k], t[k + 1], 401))
        assert errors[k] == pytest.approx(np.max(np.abs(xs[-1] - x[k + 1])), rel=1e-5)


def test_knot_integration_errors_equal_a_scalar_rk4_of_each_segment():
    # The batched integrator equals RK4 of the hand-derived f, one segment at a time.
    p = default_params(3)
    rng = np.random.default_rng(3)
    t = np.cumsum(np.r_[0.0, rng.uniform(0.05, 0.2, 6)])
    x, u = rng.normal(0, 1, (7, 6)), rng.normal(0, 3, (7, 2))
    errors = knot_integration_errors(p, t, x, u, substeps=10)
    for k in range(6):
        hold = lambda ti, k=k: u[k] + (ti - t[k]) / (t[k + 1] - t[k]) * (u[k + 1] - u[k])  # noqa: E731
        xs = integrate_rk4(lambda ti, xi, hold=hold: eq.dynamics(p, xi, hold(ti)), x[k],
                           np.linspace(t[k], t[k + 1], 11))
        assert errors[k] == pytest.approx(np.max(np.abs(xs[-1] - x[k + 1])), rel=1e-9, abs=1e-12)


def test_knots_satisfy_the_dynamics_better_on_finer_grids():
    # Hermite-Simpson converges: the same optimum, re-solved on twice the knots (warm-started
    # from the coarse plan), has knots that obey the dynamics better when integrated alone.
    from drake_acrobot.solvers import solve_program
    from drake_acrobot.transcription import HermiteSimpson

    coarse = plan_swingup(SwingUpProblem(default_params(2), knots=41), solver="snopt",
                          strategy=Strategy(mesh_tolerance=None))
    assert coarse.success, coarse.status
    fine = HermiteSimpson(SwingUpProblem(default_params(2), knots=81), 81)
    fine.set_initial_trajectory(coarse.x_trajectory, coarse.u_trajectory)
    out = solve_program(fine.prog, "snopt", max_iterations=500, warm_start=True)
    assert out.success, out.status
    errors = knot_integration_errors(coarse.problem.params, *fine.samples(out.result))
    assert np.max(errors) < 0.5 * coarse.knot_integration_error
    assert np.median(errors) < 0.5 * coarse.knot_integration_error_median


def test_infeasible_torque_limit_reports_failure():
    weak = AcrobotParams(masses=(1.0, 1.0), lengths=(1.0, 1.0), torque_limit=0.05)
    plan = plan_swingup(SwingUpProblem(weak, knots=11), solver="snopt",
                        strategy=Strategy(seed_starts=2, seed_max_iterations=30,
                                          max_iterations=50))
    assert not plan.success and plan.knots_meet_tolerance is None
    assert plan.status.startswith("no start reached 11 knots")
    assert plan.stages[-1].stage != "final"  # nothing to hand to the plant


def test_numpy_stages_then_a_final_solve_on_the_plant(small_plans):
    for plan in small_plans.values():
        stages = plan.stages
        assert stages[-1].stage == "final" and stages[-1].model == "plant"
        assert all(s.model == "numpy" for s in stages[:-1])
        assert {s.start for s in stages if s.stage == "seed"} >= {0, 1, 2}  # every start seeded
        # the final solve starts from a complete path's optimum and stays at its cost (within
        # the solvers' optimality tolerances, 1e-4 relative at most)
        complete = [s.cost for s in stages[:-1]
                    if s.knots == 11 and s.stage == "refine" and s.success]
        assert min(abs(stages[-1].cost / c - 1) for c in complete) < 1e-3


def test_a_plan_on_two_worker_processes_is_a_valid_plan():
    plan = plan_swingup(SMALL, solver="snopt", strategy=Strategy(seed_starts=3, workers=2))
    assert plan.success, plan.status
    assert plan.boundary_error < 1e-6 and plan.torque_violation <= 1e-9
    assert plan.dynamics_error_midpoint < 1e-5


def _scripted_stages(monkeypatch, costs):
    """Replace the solver calls by ``costs[(start, knots)]``: a cost, None (the stage fails) or
    "cap" (the stage fails at its iteration cap); a list gives one of those per call, in turn.
    Returns (run_paths, calls): each call is (start, knots, the seed's iteration cap or the
    refiner)."""
    import drake_acrobot.strategy as strategy_module
    from drake_acrobot.strategy import StageReport

    calls = []

    def fake(problem, strategy, start, knots, samples, seeder, refiner):
        seeding = samples is None
        calls.append((start, knots, strategy.seed_iterations_for(problem) if seeding
                      else refiner))
        cost = costs[(start, knots)]
        if isinstance(cost, list):
            cost = cost.pop(0)
        ok = cost not in (None, "cap")
        report = StageReport("seed" if seeding else "refine", start, knots,
                             seeder if seeding else refiner, "numpy", ok,
                             "kIterationLimit" if cost == "cap" else "scripted",
                             cost if ok else 0.0, 0.0, None, 0)
        nx = problem.params.n_states
        x = np.full((knots, nx), float(start))  # the knots name their start
        return report, (np.linspace(0.0, 4.0, knots), x, np.zeros((knots, problem.params.n_inputs)))

    monkeypatch.setattr(strategy_module, "run_stage", fake)
    return strategy_module.run_paths, calls


class _FakeResult:
    def __init__(self, cost):
        self.cost = cost

    def get_optimal_cost(self):
        return self.cost


def _scripted_plant(monkeypatch, success):
    """Replace the final solve on the plant: ``success[start]`` says whether the final solve
    from start ``start``'s knots succeeds (it keeps their cost, 1.0 + start). Returns the
    starts the final solves were handed, in order."""
    import drake_acrobot.swingup as swingup
    from drake_acrobot.solvers import SolveOutcome
    from drake_acrobot.strategy import StageReport
    from drake_acrobot.transcription import hermite_trajectories

    handed = []

    class Program:
        def __init__(self, problem, x_traj, u_traj):
            t = np.linspace(0.0, 4.0, problem.knots)
            self.t, self.x = t, np.array([x_traj.value(ti).ravel() for ti in t])
            self.u, self.params = np.zeros((len(t), problem.params.n_inputs)), problem.params

        def samples(self, _result):
            return self.t, self.x, self.u

        def reconstruct(self, _result):
            return hermite_trajectories(self.params, self.t, self.x, self.u)

    def fake(problem, strategy, name, knots, x_traj, u_traj, stage, *_args, **_kwargs):
        start = int(round(x_traj.value(0.0)[0, 0]))
        handed.append(start)
        ok = success[start]
        out = SolveOutcome(_FakeResult(1.0 + start), ok, "scripted" if ok else "failed", None, 0)
        report = StageReport(stage, None, knots, name, "plant", ok, out.status, 1.0 + start,
                             0.0, None, 0)
        return Program(problem, x_traj, u_traj), out, report

    monkeypatch.setattr(swingup, "_solve_on_plant", fake)
    return handed


SCRIPTED = dict(mesh_tolerance=None, workers=1)  # scripted plans: no mesh stage, one process


def test_the_final_solve_starts_from_the_cheapest_path_and_falls_back_to_the_next(monkeypatch):
    costs = {**{(j, 11): 50.0 for j in range(3)},
             **{(0, 21): 30.0, (1, 21): 10.0, (2, 21): 20.0}}
    _scripted_stages(monkeypatch, costs)
    problem = SwingUpProblem(default_params(2), knots=21)
    handed = _scripted_plant(monkeypatch, {0: True, 1: True, 2: True})
    plan = plan_swingup(problem, solver="snopt", strategy=Strategy(seed_starts=3, **SCRIPTED))
    assert plan.success and handed == [1] and plan.cost == 2.0
    handed = _scripted_plant(monkeypatch, {0: True, 1: False, 2: True})
    plan = plan_swingup(problem, solver="snopt", strategy=Strategy(seed_starts=3, **SCRIPTED))
    assert plan.success and handed == [1, 2] and plan.cost == 3.0  # the next cheapest
    handed = _scripted_plant(monkeypatch, {0: False, 1: False, 2: False})
    plan = plan_swingup(problem, solver="snopt", strategy=Strategy(seed_starts=3, **SCRIPTED))
    assert not plan.success and handed == [1, 2, 0]  # every complete path tried, then failed


@pytest.mark.parametrize("workers", [1, 2])
def test_the_paths_depend_on_the_starts_alone(monkeypatch, workers):
    # Scripted stages: the same paths, stage for stage, in one process and on two workers.
    problem = SwingUpProblem(default_params(2), knots=41)
    costs = {(j, 11): 50.0 for j in range(4)}
    costs.update({(0, 21): 10.0, (1, 21): None, (2, 21): 16.0, (3, 21): 11.0,
                  (0, 41): None, (2, 41): 8.0, (3, 41): 9.0})
    run_paths, _ = _scripted_stages(monkeypatch, costs)
    one = run_paths(problem, Strategy(seed_starts=4, workers=1), "ipopt", "snopt")
    other = run_paths(problem, Strategy(seed_starts=4, workers=workers), "ipopt", "snopt")
    assert [(p.stages, p.complete) for p in other] == [(p.stages, p.complete) for p in one]
    assert [p.complete for p in one] == [False, False, False, True]  # start 3 held at 21 knots


def test_dear_paths_wait_and_go_on_only_if_the_others_fail(monkeypatch):
    problem = SwingUpProblem(default_params(2), knots=41)
    costs = {(j, 11): 50.0 for j in range(3)}
    costs.update({(0, 21): 10.0, (1, 21): 14.0, (2, 21): 16.0})  # start 3: over 1.5 x 10
    run_paths, calls = _scripted_stages(monkeypatch, {**costs, (0, 41): 9.0, (1, 41): 13.0})
    paths = run_paths(problem, Strategy(seed_starts=3, workers=1), "ipopt", "snopt")
    assert [p.complete for p in paths] == [True, True, False]
    assert (2, 41) not in [c[:2] for c in calls] and paths[2].stages[-1].knots == 21
    calls.clear()
    run_paths, calls = _scripted_stages(monkeypatch, {**costs, (0, 41): None, (1, 41): None,
                                                      (2, 41): 15.0})
    paths = run_paths(problem, Strategy(seed_starts=3, workers=1), "ipopt", "snopt")
    assert [p.complete for p in paths] == [False, False, True]
    assert [c[:2] for c in calls[-3:]] == [(0, 41), (1, 41), (2, 41)]  # the held one went last


def _slow_stages(monkeypatch, costs, slow):
    """:func:`_scripted_stages` whose stage ``slow`` (start, knots) takes 0.5 s, so that an idle
    worker has time to run other stages early. Whether it does depends on the machine's load;
    the tests assert only what must hold either way. Returns run_paths."""
    import time as time_module

    import drake_acrobot.strategy as strategy_module

    run_paths, _ = _scripted_stages(monkeypatch, costs)
    fake = strategy_module.run_stage

    def slowed(problem, strategy, start, knots, *rest):
        if (start, knots) == slow:
            time_module.sleep(0.5)
        return fake(problem, strategy, start, knots, *rest)

    monkeypatch.setattr(strategy_module, "run_stage", slowed)
    return run_paths


def test_stages_run_ahead_on_idle_workers_change_no_path(monkeypatch):
    # Start 2's 21-knot stage is slow, so an idle worker runs start 1's 41-knot stage (and
    # maybe held start 3's) early; the paths must be those of one process, stage for stage.
    problem = SwingUpProblem(default_params(2), knots=41)
    costs = {(j, 11): 50.0 for j in range(3)}
    costs.update({(0, 21): 10.0, (1, 21): 14.0, (2, 21): 16.0, (0, 41): 9.0, (1, 41): None,
                  (2, 41): 8.0})
    run_paths = _slow_stages(monkeypatch, costs, slow=(1, 21))
    one = run_paths(problem, Strategy(seed_starts=3, workers=1), "ipopt", "snopt")
    two = run_paths(problem, Strategy(seed_starts=3, workers=2), "ipopt", "snopt")
    assert [(p.stages, p.complete) for p in two] == [(p.stages, p.complete) for p in one]
    assert [p.complete for p in two] == [True, False, False]  # start 3 held at 21 knots
    assert two[2].stages[-1].knots == 21


def test_a_stage_run_ahead_that_fails_is_dropped_if_not_needed(monkeypatch):
    # While start 2's slow 41-knot stage runs, the idle worker runs held start 3's early; it
    # raises (no scripted cost), but start 3 is never needed, so the run goes on.
    problem = SwingUpProblem(default_params(2), knots=41)
    costs = {(j, 11): 50.0 for j in range(3)}
    costs.update({(0, 21): 10.0, (1, 21): 11.0, (2, 21): 30.0, (0, 41): 9.0, (1, 41): 8.0})
    run_paths = _slow_stages(monkeypatch, costs, slow=(1, 41))
    one = run_paths(problem, Strategy(seed_starts=3, workers=1), "ipopt", "snopt")
    two = run_paths(problem, Strategy(seed_starts=3, workers=2), "ipopt", "snopt")
    assert [(p.stages, p.complete) for p in two] == [(p.stages, p.complete) for p in one]
    assert [p.complete for p in two] == [True, True, False]


def test_a_seed_that_succeeded_is_refined_before_the_next_seed_starts():
    # Every successful seed's refinement is certain to be needed (none is held back), so
    # while seeds run it is submitted before the next seed: the order of submissions.
    from drake_acrobot.strategy import _Run

    run = _Run(SwingUpProblem(default_params(2), knots=21), Strategy(seed_starts=4), "ipopt",
               "snopt", [11, 21], pool=None, workers=2, say=None, paths={})
    report = lambda ok: (StageReport("seed", 0, 11, "ipopt", "numpy", ok, "", 1.0, 0.0, None, 0),  # noqa: E731
                         None)
    run.done = {(0, 0): report(True), (1, 0): report(False), (2, 0): report(True)}
    seeds = [(j, 0) for j in range(4)]
    assert run._sure(seeds) == [(0, 1), (2, 1)]  # refinements of the seeds that succeeded
    assert run._sure([(0, 1), (2, 1)]) == []  # after the seeds: nothing is certain


def _scripted_polish(samples, say):
    if say is not None:
        say(f"polishing {len(samples[0])} knots")
    return ("polished", len(samples[0]))


@pytest.mark.parametrize("workers", [1, 2])
def test_the_cheapest_complete_path_is_polished_and_its_progress_shown(monkeypatch, workers):
    problem = SwingUpProblem(default_params(2), knots=41)
    costs = {(j, 11): 50.0 for j in range(3)}
    costs.update({(0, 21): 10.0, (1, 21): 11.0, (2, 21): 30.0, (0, 41): 9.0, (1, 41): 8.0})
    run_paths, _ = _scripted_stages(monkeypatch, costs)
    lines = []
    paths = run_paths(problem, Strategy(seed_starts=3, workers=workers), "ipopt", "snopt",
                      lines.append, polish=_scripted_polish)
    assert [p.polished for p in paths] == [None, ("polished", 41), None]  # start 2: cost 8
    assert lines.count("polishing 41 knots") == 1
    assert lines.index("polishing 41 knots") > max(i for i, line in enumerate(lines)
                                                   if "41 knots" in line and "refine" in line)


def test_workers_fall_back_to_one_process_where_forking_is_unsafe(monkeypatch):
    import threading

    assert usable_workers(Strategy(workers=1)) == 1
    assert usable_workers(Strategy(workers=8, seed_starts=3)) <= 3
    monkeypatch.setattr(threading, "active_count", lambda: 2)  # e.g. a Meshcat server thread
    assert usable_workers(Strategy(workers=2)) == 1


@pytest.mark.parametrize("kwargs, words", [
    (dict(workers=0), "workers"), (dict(seed_starts=0), "seed_starts"),
    (dict(seed_knots=2), "seed_knots"), (dict(refine_max_iterations=0), "refine_max_iterations"),
    (dict(mesh_tolerance=0.0), "mesh_tolerance"), (dict(mesh_tolerance=float("nan")),
                                                   "mesh_tolerance"),
    (dict(mesh_rounds=0), "mesh_rounds"), (dict(retry_starts=-1), "retry_starts"),
    (dict(refiner="cplex"), "refiner"),
])
def test_bad_strategies(kwargs, words):
    with pytest.raises(ProblemError, match=words):
        Strategy(**kwargs)


def test_refinements_by_snopt_for_two_links_and_ipopt_for_more(monkeypatch):
    two, three = (SwingUpProblem(default_params(n)) for n in (2, 3))
    every = ["snopt", "ipopt", "nlopt"]
    assert Strategy().refiner_for(two, every, "nlopt") == "snopt"
    assert Strategy().refiner_for(three, every, "nlopt") == "ipopt"
    assert Strategy(refiner="ipopt").refiner_for(two, every, "nlopt") == "ipopt"
    assert Strategy().refiner_for(three, ["snopt", "nlopt"], "snopt") == "snopt"  # no IPOPT
    # plan_swingup hands that refiner to every refinement (scripted stages)
    _, calls = _scripted_stages(monkeypatch, {(0, 11): 5.0, (0, 21): 4.0})
    _scripted_plant(monkeypatch, {0: True})
    for n, refiner in ((2, "snopt"), (3, "ipopt")):
        calls.clear()
        plan = plan_swingup(SwingUpProblem(default_params(n), knots=21), solver="snopt",
                            strategy=Strategy(seed_starts=1, **SCRIPTED))
        assert plan.success and calls[1] == (0, 21, refiner)
        assert [s.solver for s in plan.stages if s.stage == "refine"] == [refiner]


def test_plain_strategy_is_one_solve_from_the_straight_line():
    plan = plan_swingup(SMALL, solver="snopt", strategy=PLAIN)
    assert [s.stage for s in plan.stages] == ["plain"]


def test_free_duration_stays_in_bounds():
    problem = SwingUpProblem(default_params(2), knots=11, duration=None, min_duration=3.0,
                             max_duration=5.0, duration_weight=1.0)
    plan = plan_swingup(problem, solver="snopt", strategy=FAST)
    assert plan.success, plan.status
    assert 3.0 - 1e-6 <= plan.duration_s <= 5.0 + 1e-6
    assert np.allclose(np.diff(plan.t), plan.t[1] - plan.t[0])


def _bounds_on(prog, variables):
    """(lower, upper) bounds that ``prog``'s bounding boxes put on each of ``variables``."""
    ids = {v.get_id(): i for i, v in enumerate(variables)}
    lower, upper = np.full(len(ids), -np.inf), np.full(len(ids), np.inf)
    for binding in prog.bounding_box_constraints():
        c = binding.evaluator()
        for v, lo, hi in zip(binding.variables(), c.lower_bound(), c.upper_bound(), strict=True):
            if v.get_id() in ids:
                i = ids[v.get_id()]
                lower[i], upper[i] = max(lower[i], lo), min(upper[i], hi)
    return lower, upper


def test_speed_and_angle_bounds_are_on_every_knot_of_both_transcriptions():
    from drake_acrobot.plant import load_acrobot
    from drake_acrobot.swingup import _build
    from drake_acrobot.transcription import HermiteSimpson

    problem = SwingUpProblem(default_params(3), knots=7, angle_bound=2.5, speed_bound=12.0)
    want_lo = np.r_[-np.inf, -2.5, -2.5, -12.0, -12.0, -12.0]
    ours = HermiteSimpson(problem, 7)
    plant = load_acrobot(params=problem.params).plant
    dircol, prog = _build(problem, 7, plant, plant.CreateDefaultContext(),
                          plant.get_actuation_input_port().get_index())
    for k in range(1, 6):  # the inner knots (the ends are fixed states)
        for program, x in ((ours.prog, ours.X[k]), (prog, dircol.state(k))):
            lower, upper = _bounds_on(program, x)
            assert np.array_equal(lower, want_lo) and np.array_equal(upper, -want_lo)


def test_speed_and_angle_bounds_hold():
    problem = SwingUpProblem(default_params(2), knots=11, angle_bound=2.5, speed_bound=12.0)
    plan = plan_swingup(problem, solver="snopt", strategy=FAST)
    assert plan.success, plan.status
    assert np.max(np.abs(plan.x[:, 1])) <= 2.5 + 1e-6
    assert np.max(np.abs(plan.x[:, 2:])) <= 12.0 + 1e-6
    assert plan.boundary_error < 1e-6 and plan.dynamics_error_midpoint < 1e-5


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(knots=2), "knots must be an integer from 3 to 401"),
        (dict(duration=0.0), "duration must be finite and > 0"),
        (dict(duration=-1.0), "duration must be finite and > 0"),
        (dict(duration=None, min_duration=5.0, max_duration=3.0), "exceeds max_duration"),
        (dict(duration=None, min_duration=5.0), "needs both"),
        (dict(duration=4.0, max_duration=5.0), "not both"),
        (dict(speed_bound=0.0), "speed_bound"),
    ],
)
def test_bad_problems(kwargs, words):
    with pytest.raises(ProblemError, match=words):
        SwingUpProblem(default_params(2), **kwargs)


def test_unknown_solver():
    with pytest.raises(SolverUnavailableError, match="unknown solver 'gurobi'"):
        resolve_solver("gurobi")
    with pytest.raises(SolverUnavailableError):
        plan_swingup(SMALL, solver="knitro")
    assert resolve_solver("AUTO") == "snopt"


def test_equidistribute_moves_knots_to_where_the_error_is():
    t = np.linspace(0.0, 4.0, 11)
    errors = np.full(10, 1e-8)
    errors[6] = 1e-2
    new = equidistribute(t, errors)
    assert new[0] == 0.0 and new[-1] == 4.0 and len(new) == 11
    assert np.all(np.diff(new) > 0)
    assert np.sum((new > t[6]) & (new < t[7])) >= 3  # one segment of 10 gets 3+ new knots
    smallest = np.argmin(np.diff(new))
    assert t[6] - 1e-12 <= new[smallest] and new[smallest + 1] <= t[7] + 1e-12
    assert np.allclose(equidistribute(t, np.full(10, 1e-3)), t)  # even errors: no change


def test_mesh_refinement_keeps_the_best_mesh_and_reports_it():
    # The mesh stage starts from the uniform grid's optimum and keeps the mesh with the smallest
    # worst segment error, so it never ends worse than the uniform plan (up to the final
    # solve's own small moves); each round is one IPOPT solve, or two (a retry half as far).
    problem = SwingUpProblem(default_params(2), knots=21)
    uniform = plan_swingup(problem, solver="snopt", strategy=FAST)
    meshed = plan_swingup(problem, solver="snopt",
                          strategy=Strategy(seed_starts=3, mesh_tolerance=1e-2, mesh_rounds=3))
    assert uniform.success and meshed.success, meshed.status
    assert uniform.knot_tolerance is None and uniform.knots_meet_tolerance is None
    assert meshed.knot_tolerance == 1e-2
    assert meshed.knots_meet_tolerance == (meshed.knot_integration_error <= 1e-2)
    assert meshed.knot_integration_error <= 1.001 * uniform.knot_integration_error + 1e-6
    mesh_stages = [s for s in meshed.stages if s.stage == "mesh"]
    assert len(mesh_stages) <= 2 * 3 and all(s.solver == "ipopt" for s in mesh_stages)
    if uniform.knot_integration_error > 1e-2:
        assert mesh_stages  # the uniform grid missed the tolerance, so the knots were moved
    assert meshed.t[0] == 0.0 and meshed.t[-1] == pytest.approx(4.0)
    assert np.all(np.diff(meshed.t) > 0)
    assert meshed.stages[-1].stage == "final" and meshed.boundary_error < 1e-6
    assert meshed.dynamics_error_midpoint < 1e-5


def test_a_mesh_move_that_fails_is_retried_half_as_far_then_the_rounds_end(monkeypatch):
    import drake_acrobot.swingup as swingup

    problem = SwingUpProblem(default_params(2), knots=5)
    t = np.linspace(0.0, 4.0, 5)
    samples = (t, np.zeros((5, 4)), np.zeros((5, 1)))
    monkeypatch.setattr(swingup, "knot_integration_errors",
                        lambda _p, t, _x, _u: np.r_[1.0, np.full(len(t) - 2, 1e-3)])
    asked = []

    def scripted(_problem, _strategy, _solver, current, times, _progress):
        asked.append(np.array(times))
        ok = len(asked) == 1  # the first move succeeds, then every move fails
        report = StageReport("mesh", None, 5, "ipopt", "numpy", ok, "scripted", 0.0, 0.0,
                             None, 0)
        errors = np.r_[0.5, np.full(3, 1e-3)] if ok else np.array([np.inf])
        return report, (np.array(times), current[1], current[2]), errors

    monkeypatch.setattr(swingup, "_mesh_solve", scripted)
    kept, times, reports = swingup._refine_mesh(problem, Strategy(mesh_rounds=5), "ipopt",
                                                samples, None)
    assert len(reports) == 3 and [r.success for r in reports] == [True, False, False]
    moved = swingup.equidistribute(asked[0], np.r_[0.5, np.full(3, 1e-3)])
    assert np.allclose(asked[2], 0.5 * (asked[0] + moved))  # the retry goes half as far
    assert times is not None and np.array_equal(times, asked[0])  # the better mesh is kept


@pytest.mark.parametrize("solver", ["snopt", "ipopt"])
def test_default_plan_knots_satisfy_the_dynamics(solver):
    # The default 2-link problem (41 knots) with the default strategy: every segment,
    # integrated on its own, lands within the default tolerance of the next knot.
    plan = plan_swingup(SwingUpProblem(default_params(2)), solver=solver)
    assert plan.success, plan.status
    assert plan.knot_tolerance == DEFAULT_MESH_TOLERANCE and plan.knots_meet_tolerance
    segments = knot_integration_errors(plan.problem.params, plan.t, plan.x, plan.u)
    assert np.max(segments) <= DEFAULT_MESH_TOLERANCE
    assert plan.boundary_error < 1e-6 and np.max(np.abs(plan.u)) <= 10.0 + 1e-9
    assert plan.stages[-1].stage == "final" and plan.stages[-1].solver == solver


@pytest.mark.parametrize("solver", ["snopt", pytest.param("ipopt", marks=pytest.mark.slow),
                                    pytest.param("nlopt", marks=pytest.mark.slow)])
def test_default_3link_plan_knots_satisfy_the_dynamics(solver):
    problem = SwingUpProblem(default_params(3))
    assert problem.knots == 81  # the 3-link default: 41 knots cannot resolve its elbows
    plan = plan_swingup(problem, solver=solver)
    assert plan.success, plan.status
    assert plan.knots_meet_tolerance, plan.knot_integration_error
    assert plan.boundary_error < 1e-6 and np.max(np.abs(plan.u)) <= 10.0 + 1e-9


def test_default_knots_follow_the_link_count():
    assert SwingUpProblem(default_params(2)).knots == 41
    assert SwingUpProblem(default_params(3)).knots == 81
    assert SwingUpProblem(default_params(3), knots=21).knots == 21


def test_a_missed_tolerance_is_reported_not_hidden():
    plan = plan_swingup(SMALL, solver="snopt",
                        strategy=Strategy(seed_starts=3, mesh_tolerance=1e-6, mesh_rounds=1))
    assert plan.success, plan.status  # the plan solves its transcription...
    assert plan.knot_integration_error > 1e-6 and plan.knots_meet_tolerance is False  # ...but


def test_mesh_refinement_holds_a_free_duration():
    from drake_acrobot.swingup import _refine_mesh

    problem = SwingUpProblem(default_params(2), knots=21, duration=None, min_duration=3.0,
                             max_duration=5.0)
    uniform = plan_swingup(problem, solver="snopt", strategy=FAST)
    assert uniform.success, uniform.status
    kept, times, reports = _refine_mesh(problem, Strategy(mesh_rounds=2), "ipopt",
                                        (uniform.t, uniform.x, uniform.u), None)
    assert kept[0][-1] == uniform.t[-1]  # the uniform grid's duration, held
    assert times is None or (times[0] == 0.0 and times[-1] == uniform.t[-1])
    meshed = plan_swingup(problem, solver="snopt", strategy=Strategy(seed_starts=3, mesh_rounds=2))
    assert meshed.success, meshed.status
    assert 3.0 - 1e-6 <= meshed.duration_s <= 5.0 + 1e-6


def test_knot_schedule():
    assert knot_schedule(11, 41) == [11, 21, 41]
    assert knot_schedule(11, 81) == [11, 21, 41, 81]
    assert knot_schedule(11, 30) == [11, 21, 30]
    assert knot_schedule(11, 11) == [11]
    assert knot_schedule(11, 7) == [7]


def test_seed_guesses_are_deterministic_and_start_with_the_straight_line():
    a = seed_guesses(SMALL, 11, 4)
    b = seed_guesses(SMALL, 11, 4)
    assert len(a) == 4
    for ga, gb in zip(a, b, strict=True):
        assert np.allclose(ga.value(1.3), gb.value(1.3))
    assert np.allclose(a[0].value(2.0).ravel()[:2], [np.pi / 2, 0.0])
    for guess in a:  # every guess joins the boundary angles
        assert np.allclose(guess.value(0.0).ravel()[:2], 0.0)
        assert np.allclose(guess.value(4.0).ravel()[:2], [np.pi, 0.0])


def test_a_nan_solution_is_a_failure_not_a_crash(monkeypatch):
    # NLopt can end on NaN (measured: plain DirectCollocation, 21 knots); the plant then refuses
    # to reconstruct the trajectories. The result must say "failed", not raise.
    import drake_acrobot.swingup as swingup
    from drake_acrobot.solvers import SolveOutcome, solve_program

    def nan_solver(prog, name, **_kwargs):
        result = solve_program(prog, "snopt", max_iterations=1).result
        result.set_x_val(np.full(prog.num_vars(), np.nan))
        return SolveOutcome(result, True, "kSolutionFound", None, 1)

    monkeypatch.setattr(swingup, "solve_program", nan_solver)
    plan = plan_swingup(SMALL, solver="nlopt", strategy=PLAIN)
    assert not plan.success and "non-finite" in plan.status
    assert np.isnan(plan.cost)


def test_quadratic_effort_cost_equals_the_stock_running_cost():
    # Same trapezoid integral of u^T u: Drake's symbolic AddRunningCost vs our quadratics.
    from drake_acrobot.plant import load_acrobot
    from drake_acrobot.swingup import _build

    plant = load_acrobot(params=SMALL.params).plant
    args = (SMALL, 11, plant, plant.CreateDefaultContext(),
            plant.get_actuation_input_port().get_index())
    _, stock = _build(*args, quadratic_cost=False)
    _, quad = _build(*args, quadratic_cost=True)
    assert not stock.quadratic_costs() and len(quad.quadratic_costs()) == 11
    rng = np.random.default_rng(5)
    z = rng.normal(size=stock.num_vars())
    z[[stock.FindDecisionVariableIndex(v) for v in stock.decision_variables()
       if v.get_name().startswith("h")]] = 0.4  # the fixed time steps
    names = [v.get_name() for v in stock.decision_variables()]
    assert names == [v.get_name() for v in quad.decision_variables()]
    total = lambda prog: sum(b.evaluator().Eval(z[[prog.FindDecisionVariableIndex(v)  # noqa: E731
                                                   for v in b.variables()]])[0]
                             for b in prog.GetAllCosts())
    assert total(quad) == pytest.approx(total(stock), rel=1e-12)


def test_capped_ipopt_solves_do_not_log_drakes_iteration_warning(caplog):
    # Rosenbrock's valley from (-1.2, 1): no solver is at (1, 1) after 2 iterations.
    import logging

    from pydrake.solvers import MathematicalProgram

    from drake_acrobot.solvers import solve_program

    prog = MathematicalProgram()
    z = prog.NewContinuousVariables(2, "z")
    prog.AddCost(100 * (z[1] - z[0] ** 2) ** 2 + (1 - z[0]) ** 2)
    prog.SetInitialGuess(z, [-1.2, 1.0])
    before = list(logging.getLogger("drake").filters)
    with caplog.at_level(logging.WARNING):
        out = solve_program(prog, "ipopt", max_iterations=2)
    assert not out.success and out.status == "kIterationLimit"  # the status tells it ...
    assert not any("maximum iteration limit" in r.getMessage() for r in caplog.records)
    assert logging.getLogger("drake").filters == before  # ... and the filter is gone after


def test_more_starts_are_tried_before_giving_up(monkeypatch):
    # Scripted: start 1 fails; without a retry the plan fails, with one a later start succeeds.
    problem = SwingUpProblem(default_params(2), knots=21)
    costs = {(0, 11): None, (1, 11): None, (2, 11): 40.0, (2, 21): 30.0, (3, 11): 20.0,
             (3, 21): 25.0}
    _, calls = _scripted_stages(monkeypatch, costs)
    handed = _scripted_plant(monkeypatch, {2: True, 3: True})
    alone = plan_swingup(problem, solver="snopt",
                         strategy=Strategy(seed_starts=1, retry_starts=0, **SCRIPTED))
    assert not alone.success and "may be infeasible" in alone.status and handed == []
    assert [c[:2] for c in calls] == [(0, 11)]
    calls.clear()
    retried = plan_swingup(problem, solver="snopt",
                           strategy=Strategy(seed_starts=1, retry_starts=3, **SCRIPTED))
    assert retried.success, retried.status
    assert {s.start for s in retried.stages if s.start is not None} == {0, 1, 2, 3}
    assert handed == [3]  # the cheapest complete path of both rounds
    # the extra starts are the same guesses a larger first round would use
    assert seed_guesses(SMALL, 11, 4)[3].value(1.0).tolist() == \
        seed_guesses(SMALL, 11, 6)[3].value(1.0).tolist()


def test_retry_reruns_capped_seeds_with_a_longer_budget(monkeypatch):
    # Scripted: both first-round seeds stop at their cap of 4 iterations; the retry runs them
    # again with 2.5 times the cap (10), and one new start.
    problem = SwingUpProblem(default_params(2), knots=11)  # 11 knots: seed, then refine on 11
    _, calls = _scripted_stages(monkeypatch, {(0, 11): ["cap", None], (1, 11): ["cap", 5.0, 5.0],
                                              (2, 11): [None]})
    _scripted_plant(monkeypatch, {0: True, 1: True, 2: True})
    plan = plan_swingup(problem, solver="snopt", strategy=Strategy(
        seed_starts=2, seed_max_iterations=4, retry_starts=1, **SCRIPTED))
    assert plan.success
    seeds = [(start, cap) for start, knots, cap in calls if isinstance(cap, int)]
    assert seeds[:2] == [(0, 4), (1, 4)]  # both cut by the cap ...
    assert seeds[2:] == [(0, 10), (1, 10), (2, 10)]  # ... so tried again, with start 3


def test_no_workers_off_linux(monkeypatch):
    import sys

    monkeypatch.setattr(sys, "platform", "darwin")
    assert usable_workers(Strategy(workers=2)) == 1


def _sleep_deaf_to_sigterm(marker):
    import signal
    import time as time_module

    signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGTERM])
    marker.write_text("SIGTERM blocked")
    time_module.sleep(60)


def test_stopping_the_pool_kills_a_worker_that_ignores_sigterm(tmp_path):
    # Pool.terminate alone would wait for this worker for the whole minute (and, had the
    # stage ended, for ever: it would then wait on the task queue that terminate holds).
    import multiprocessing
    import time as time_module

    from drake_acrobot.strategy import POOL_STOP_GRACE_S, stop_pool

    marker = tmp_path / "started"
    pool = multiprocessing.get_context("fork").Pool(2)
    workers = list(pool._pool)
    pool.apply_async(_sleep_deaf_to_sigterm, (marker,))
    deadline = time_module.monotonic() + 10
    while not marker.exists() and time_module.monotonic() < deadline:
        time_module.sleep(0.01)
    assert marker.exists()
    begin = time_module.monotonic()
    stop_pool(pool)
    assert time_module.monotonic() - begin < POOL_STOP_GRACE_S + 5
    assert not any(w.is_alive() for w in workers)
