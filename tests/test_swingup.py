"""Swing-up planning: small problems on each solver, the strategy, limits, failures."""

from __future__ import annotations

import numpy as np
import pytest

from drake_acrobot import AcrobotParams, ProblemError, SolverUnavailableError, default_params
from drake_acrobot import equations as eq
from drake_acrobot.params import DEFAULT_MESH_TOLERANCE
from drake_acrobot.simulate import integrate_rk4
from drake_acrobot.solvers import available_solvers, resolve_solver
from drake_acrobot.strategy import equidistribute, knot_schedule, usable_workers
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


def test_all_three_free_solvers_ship_with_drake():
    assert set(available_solvers()) == {"snopt", "ipopt", "nlopt"}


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

    assert NLOPT_WARM_CONSTRAINT_TOL == 1e-6
    assert constraint_tol(1e-8, warm_start=False) == 1e-8
    assert constraint_tol(1e-8, warm_start=True) == 1e-6
    assert constraint_tol(1e-9, warm_start=True) == 1e-6
    assert constraint_tol(1e-7, warm_start=True) == 1e-6
    assert constraint_tol(1e-5, warm_start=True) == 1e-5  # a looser request stands


def test_solvers_agree_on_the_cost(small_plans):
    costs = [plan.cost for plan in small_plans.values()]
    assert max(costs) / min(costs) - 1 < 0.01, costs


def test_knot_integration_error_is_measured_independently(small_plans):
    # The reported figure equals a direct RK4 of the hand-derived f over each segment.
    plan = small_plans["snopt"]
    p = SMALL.params
    k = int(np.argmax(np.abs(np.diff(plan.x[:, 3]))))  # the fastest segment
    t = np.linspace(plan.t[k], plan.t[k + 1], 201)
    u = lambda ti: np.interp(ti, plan.t, plan.u[:, 0])  # noqa: E731 - first-order hold
    x = integrate_rk4(lambda ti, xi: eq.dynamics(p, xi, [u(ti)]), plan.x[k], t)
    assert plan.knot_integration_error >= np.max(np.abs(x[-1] - plan.x[k + 1])) - 1e-6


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
    # Hermite-Simpson converges: the independently integrated knots agree better with more knots.
    coarse = plan_swingup(SwingUpProblem(default_params(2), knots=41), solver="snopt",
                          strategy=Strategy(mesh_tolerance=None))
    fine = plan_swingup(SwingUpProblem(default_params(2), knots=81), solver="snopt",
                          strategy=Strategy(mesh_tolerance=None))
    assert coarse.success and fine.success
    assert fine.knot_integration_error < 0.5 * coarse.knot_integration_error
    assert fine.knot_integration_error_median < 1e-4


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
        # every start is carried as far as it gets; the final solve starts from the cheapest
        complete = [s for s in stages[:-1] if s.knots == 11 and s.stage == "refine" and s.success]
        assert complete and stages[-1].cost == pytest.approx(min(s.cost for s in complete),
                                                             rel=1e-6)
        assert {s.start for s in stages[:-1]} == {0, 1, 2}


def test_the_plan_does_not_depend_on_the_number_of_workers():
    one = plan_swingup(SMALL, solver="snopt", strategy=Strategy(seed_starts=3, workers=1))
    two = plan_swingup(SMALL, solver="snopt", strategy=Strategy(seed_starts=3, workers=2))
    assert one.success and two.success
    assert np.array_equal(one.x, two.x) and one.cost == two.cost
    assert [s.status for s in one.stages] == [s.status for s in two.stages]


def _scripted_stages(monkeypatch, costs):
    """Replace the solver calls by ``costs[(start, knots)]`` (None: the stage fails)."""
    import drake_acrobot.strategy as strategy_module
    from drake_acrobot.strategy import StageReport

    calls = []

    def fake(problem, strategy, start, knots, samples, seeder, refiner):
        calls.append((start, knots))
        cost = costs[(start, knots)]
        report = StageReport("seed" if samples is None else "refine", start, knots, "snopt",
                             "numpy", cost is not None, "scripted", cost or 0.0, 0.0, None, 0)
        return report, (np.zeros(knots), np.zeros((knots, 4)), np.zeros((knots, 1)))

    monkeypatch.setattr(strategy_module, "run_stage", fake)
    return strategy_module.run_paths, calls


def test_dear_paths_wait_and_go_on_only_if_the_others_fail(monkeypatch):
    problem = SwingUpProblem(default_params(2), knots=41)
    costs = {(j, 11): 50.0 for j in range(3)}
    costs.update({(0, 21): 10.0, (1, 21): 14.0, (2, 21): 16.0})  # start 3: over 1.5 x 10
    run_paths, calls = _scripted_stages(monkeypatch, {**costs, (0, 41): 9.0, (1, 41): 13.0})
    paths = run_paths(problem, Strategy(seed_starts=3, workers=1), "ipopt", "snopt")
    assert [p.complete for p in paths] == [True, True, False]
    assert (2, 41) not in calls and paths[2].stages[-1].knots == 21
    calls.clear()
    run_paths, calls = _scripted_stages(monkeypatch, {**costs, (0, 41): None, (1, 41): None,
                                                      (2, 41): 15.0})
    paths = run_paths(problem, Strategy(seed_starts=3, workers=1), "ipopt", "snopt")
    assert [p.complete for p in paths] == [False, False, True]
    assert calls[-3:] == [(0, 41), (1, 41), (2, 41)]  # the held start went on last


def _logged_stages(monkeypatch, tmp_path, costs, slow):
    """:func:`_scripted_stages` whose stages log when they begin and end (to a file, so worker
    processes log too) and whose stage ``slow`` (start, knots) takes 0.5 s. Returns
    (run_paths, the log file, a function reading {(start, knots, "begin"|"end"): time})."""
    import time as time_module

    import drake_acrobot.strategy as strategy_module

    run_paths, _ = _scripted_stages(monkeypatch, costs)
    fake, log = strategy_module.run_stage, tmp_path / "log"

    def logged(problem, strategy, start, knots, *rest):
        with open(log, "a") as out:
            out.write(f"{start} {knots} begin {time_module.monotonic()}\n")
        if (start, knots) == slow:
            time_module.sleep(0.5)
        result = fake(problem, strategy, start, knots, *rest)
        with open(log, "a") as out:
            out.write(f"{start} {knots} end {time_module.monotonic()}\n")
        return result

    def times():
        return {(int(j), int(k), what): float(t)
                for j, k, what, t in (line.split() for line in log.read_text().splitlines())}

    monkeypatch.setattr(strategy_module, "run_stage", logged)
    return run_paths, log, times


def test_stages_run_ahead_on_idle_workers_change_no_path(monkeypatch, tmp_path):
    # Start 2's 21-knot stage is slow, so an idle worker runs start 1's 41-knot stage (and
    # maybe held start 3's) early; the paths must be those of one process, stage for stage.
    problem = SwingUpProblem(default_params(2), knots=41)
    costs = {(j, 11): 50.0 for j in range(3)}
    costs.update({(0, 21): 10.0, (1, 21): 14.0, (2, 21): 16.0, (0, 41): 9.0, (1, 41): None,
                  (2, 41): 8.0})
    run_paths, log, times = _logged_stages(monkeypatch, tmp_path, costs, slow=(1, 21))
    one = run_paths(problem, Strategy(seed_starts=3, workers=1), "ipopt", "snopt")
    log.unlink()
    two = run_paths(problem, Strategy(seed_starts=3, workers=2), "ipopt", "snopt")
    assert [(p.stages, p.complete) for p in two] == [(p.stages, p.complete) for p in one]
    assert [p.complete for p in two] == [True, False, False]  # start 3 held at 21 knots
    assert two[2].stages[-1].knots == 21
    if usable_workers(Strategy(workers=2)) == 2:
        assert times()[(0, 41, "begin")] < times()[(1, 21, "end")]  # ran ahead


def test_a_stage_run_ahead_that_fails_is_dropped_if_not_needed(monkeypatch, tmp_path):
    # While start 2's slow 41-knot stage runs, the idle worker runs held start 3's early; it
    # raises (no scripted cost), but start 3 is never needed, so the run goes on.
    problem = SwingUpProblem(default_params(2), knots=41)
    costs = {(j, 11): 50.0 for j in range(3)}
    costs.update({(0, 21): 10.0, (1, 21): 11.0, (2, 21): 30.0, (0, 41): 9.0, (1, 41): 8.0})
    run_paths, log, times = _logged_stages(monkeypatch, tmp_path, costs, slow=(1, 41))
    one = run_paths(problem, Strategy(seed_starts=3, workers=1), "ipopt", "snopt")
    log.unlink()
    two = run_paths(problem, Strategy(seed_starts=3, workers=2), "ipopt", "snopt")
    assert [(p.stages, p.complete) for p in two] == [(p.stages, p.complete) for p in one]
    assert [p.complete for p in two] == [True, True, False]
    if usable_workers(Strategy(workers=2)) == 2:
        assert (2, 41, "begin") in times()  # it did run, and failed


def test_a_seed_that_succeeded_is_refined_before_the_next_seed_starts(monkeypatch, tmp_path):
    # Every successful seed is refined next (none is held back), so a free worker refines
    # start 2 before seeding start 3 while start 1's slow seed still runs; same paths.
    problem = SwingUpProblem(default_params(2), knots=21)
    costs = {**{(j, 11): 50.0 for j in range(4)}, **{(j, 21): 10.0 + j for j in range(4)}}
    run_paths, log, times = _logged_stages(monkeypatch, tmp_path, costs, slow=(0, 11))
    one = run_paths(problem, Strategy(seed_starts=4, workers=1), "ipopt", "snopt")
    log.unlink()
    two = run_paths(problem, Strategy(seed_starts=4, workers=2), "ipopt", "snopt")
    assert [(p.stages, p.complete) for p in two] == [(p.stages, p.complete) for p in one]
    if usable_workers(Strategy(workers=2)) == 2:
        assert times()[(1, 21, "begin")] < times()[(2, 11, "begin")]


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


def test_refinements_by_snopt_for_two_links_and_ipopt_for_more():
    two, three = (SwingUpProblem(default_params(n)) for n in (2, 3))
    every = ["snopt", "ipopt", "nlopt"]
    assert Strategy().refiner_for(two, every, "nlopt") == "snopt"
    assert Strategy().refiner_for(three, every, "nlopt") == "ipopt"
    assert Strategy(refiner="ipopt").refiner_for(two, every, "nlopt") == "ipopt"
    assert Strategy().refiner_for(three, ["snopt", "nlopt"], "snopt") == "snopt"  # no IPOPT
    plan = plan_swingup(SwingUpProblem(default_params(3), knots=11), solver="snopt",
                        strategy=FAST)
    assert {s.solver for s in plan.stages if s.stage == "refine"} == {"ipopt"}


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


def test_speed_and_angle_bounds_hold(small_plans):
    # Unbounded, the small plan swings the elbow past 2.7 rad; bound it at 2.5 rad, 12 rad/s.
    assert np.max(np.abs(small_plans["snopt"].x[:, 1])) > 2.5
    problem = SwingUpProblem(default_params(2), knots=11, angle_bound=2.5, speed_bound=12.0)
    plan = plan_swingup(problem, solver="snopt", strategy=FAST)
    assert plan.success, plan.status
    assert np.max(np.abs(plan.x[:, 1])) <= 2.5 + 1e-6
    assert np.max(np.abs(plan.x[:, 2:])) <= 12.0 + 1e-6
    # (no cost comparison: both are local optima, and the bounded one can be the cheaper)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(knots=2), "knots must be an integer >= 3"),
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


def test_mesh_refinement_brings_the_segment_errors_down():
    problem = SwingUpProblem(default_params(2), knots=21)
    uniform = plan_swingup(problem, solver="snopt", strategy=FAST)
    meshed = plan_swingup(problem, solver="snopt",
                          strategy=Strategy(seed_starts=3, mesh_tolerance=1e-2, mesh_rounds=3))
    assert uniform.success and meshed.success, meshed.status
    assert uniform.knot_tolerance is None and uniform.knots_meet_tolerance is None
    assert meshed.knot_integration_error < 0.2 * uniform.knot_integration_error
    assert not np.allclose(np.diff(meshed.t), np.diff(meshed.t)[0])  # non-uniform knots
    assert meshed.t[0] == 0.0 and meshed.t[-1] == pytest.approx(4.0)
    assert 1 <= sum(s.stage == "mesh" for s in meshed.stages) <= 3
    assert all(s.solver == "ipopt" for s in meshed.stages if s.stage == "mesh")
    assert meshed.stages[-1].stage == "final" and meshed.boundary_error < 1e-6
    assert meshed.dynamics_error_midpoint < 1e-5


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
    problem = SwingUpProblem(default_params(2), knots=21, duration=None, min_duration=3.0,
                             max_duration=5.0)
    uniform = plan_swingup(problem, solver="snopt", strategy=FAST)
    meshed = plan_swingup(problem, solver="snopt",
                          strategy=Strategy(seed_starts=3, mesh_rounds=3))
    assert uniform.success and meshed.success, meshed.status
    assert meshed.duration_s == pytest.approx(uniform.duration_s, rel=1e-9)  # held
    assert 3.0 - 1e-6 <= meshed.duration_s <= 5.0 + 1e-6
    assert not np.allclose(np.diff(meshed.t), np.diff(meshed.t)[0])
    assert meshed.knot_integration_error < uniform.knot_integration_error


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
    import logging

    before = list(logging.getLogger("drake").filters)
    with caplog.at_level(logging.WARNING):
        plan = plan_swingup(SMALL, solver="ipopt",
                            strategy=Strategy(seed_starts=1, seed_max_iterations=3, workers=1))
    assert "kIterationLimit" in plan.status  # the status tells it ...
    assert not any("maximum iteration limit" in r.getMessage() for r in caplog.records)
    assert logging.getLogger("drake").filters == before  # ... and the filter is gone after


def test_more_starts_are_tried_before_giving_up():
    # The straight line alone (start 1) does not get there on the small problem; the retry does.
    alone = plan_swingup(SMALL, solver="snopt", strategy=Strategy(seed_starts=1, retry_starts=0))
    assert not alone.success and "may be infeasible" in alone.status
    retried = plan_swingup(SMALL, solver="snopt",
                           strategy=Strategy(seed_starts=1, retry_starts=3))
    assert retried.success, retried.status
    assert {s.start for s in retried.stages if s.start is not None} == {0, 1, 2, 3}
    # the extra starts are the same guesses a larger first round would use
    assert seed_guesses(SMALL, 11, 4)[3].value(1.0).tolist() == \
        seed_guesses(SMALL, 11, 6)[3].value(1.0).tolist()


def test_retry_reruns_capped_seeds_with_a_longer_budget():
    plan = plan_swingup(SMALL, solver="snopt", strategy=Strategy(
        seed_starts=2, seed_max_iterations=4, retry_starts=1, workers=1))
    seeds = [(s.start, s.iterations) for s in plan.stages if s.stage == "seed"]
    assert seeds[:2] == [(0, 4), (1, 4)]  # both cut by the cap ...
    assert [start for start, _ in seeds[2:]] == [0, 1, 2]  # ... so tried again, with start 3
    assert max(it for _, it in seeds[2:]) == 10  # ceil(2.5 * 4)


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
