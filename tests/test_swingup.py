"""Swing-up planning: small problems on each solver, the strategy, limits, failures."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from drake_acrobot import AcrobotParams, ProblemError, SolverUnavailableError, default_params
from drake_acrobot import equations as eq
from drake_acrobot.params import DEFAULT_MESH_TOLERANCE
from drake_acrobot.simulate import integrate_rk4
from drake_acrobot.solvers import available_solvers, resolve_solver
from drake_acrobot.stages import StageReport, work_of
from drake_acrobot.strategy import equidistribute, usable_workers
from drake_acrobot.swingup import (
    PLAIN,
    QUICK,
    Strategy,
    SwingUpProblem,
    knot_integration_errors,
    plan_swingup,
)

# A small problem every solver handles in a few seconds: 2 links, 11 knots, 4 s, |u| <= 10.
SMALL = SwingUpProblem(default_params(2), knots=11)
FAST = Strategy(seed_starts=4, s_windings=(), line_windings=(), shoulder_starts=0,  # no search
                late_shoulders=(), late_elbows=(), pumping_starts=False, mesh_tolerance=None,
                local_rounds=0)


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
    from drake_acrobot.dircol import solve_on_plant
    from drake_acrobot.transcription import hermite_trajectories

    plan = small_plans["snopt"]
    guess = hermite_trajectories(SMALL.params, plan.t, plan.x, plan.u)
    for name in available_solvers():
        report = solve_on_plant(SMALL, name, *guess, warm_start=True).report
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


def test_transcription_stages_then_a_final_solve_on_the_plant(small_plans):
    for plan in small_plans.values():
        stages = plan.stages
        assert stages[-1].stage == "final" and stages[-1].model == "plant"
        # the default states the defects by the NumPy blocks (Strategy.collocation)
        assert all(s.model == "numpy" for s in stages[:-1])
        assert len({s.start for s in stages if s.stage == "seed"}) == (
            FAST.seed_starts * len(FAST.continuations_for(plan.problem)))  # once per continuation
        # the final solve starts from a complete path's optimum and stays at its cost (within
        # the solvers' optimality tolerances, 1e-4 relative at most)
        complete = [s.cost for s in stages[:-1]
                    if s.knots == 11 and s.stage == "refine" and s.success]
        assert min(abs(stages[-1].cost / c - 1) for c in complete) < 1e-3


def test_a_plan_with_the_defects_in_cpp_is_a_valid_plan_on_the_plant():
    """``collocation="auto"``: the note's chain is Drake's AcrobotPlant, so every search stage
    states its defects by DirectCollocationConstraint; the final solve is on the plant."""
    plan = plan_swingup(SMALL, solver="ipopt", strategy=replace(FAST, collocation="auto"))
    assert plan.success, plan.status
    assert {s.model for s in plan.stages[:-1]} == {"acrobot"}
    assert plan.stages[-1].model == "plant"
    assert plan.boundary_error < 1e-6 and plan.torque_violation <= 1e-9
    assert plan.dynamics_error_midpoint < 1e-5
    assert "DirectCollocationConstraint" in replace(FAST, collocation="auto").describe(SMALL)
    assert "DirectCollocationConstraint" not in FAST.describe(SMALL)


def test_a_plan_on_two_worker_processes_is_a_valid_plan():
    # 21 knots: on SMALL's 11 a segment misses the model by radians (Strategy.reject_miss)
    plan = plan_swingup(replace(SMALL, knots=21), solver="snopt",
                        strategy=replace(QUICK, workers=2))
    assert plan.success, plan.status
    assert plan.boundary_error < 1e-6 and plan.torque_violation <= 1e-9
    assert plan.dynamics_error_midpoint < 1e-5


def test_refinements_by_ipopt_unless_asked_otherwise():
    two, three = (SwingUpProblem(default_params(n)) for n in (2, 3))
    every = ["snopt", "ipopt", "nlopt"]
    assert Strategy().refiner_for(two, every, "nlopt") == "ipopt"
    assert Strategy().refiner_for(three, every, "nlopt") == "ipopt"
    assert Strategy(refiner="snopt").refiner_for(two, every, "nlopt") == "snopt"
    assert Strategy().refiner_for(three, ["snopt", "nlopt"], "snopt") == "snopt"  # no IPOPT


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


def test_a_weighted_free_duration_is_planned_and_priced_where_stages_hold_it():
    # the mesh and the held starts solve at a fixed duration, where the weight is a constant:
    # it is left out there (a ProblemError before) and put back in each stage's cost
    from drake_acrobot.accuracy import effort_integral

    problem = SwingUpProblem(default_params(2), knots=21, duration=None, min_duration=3.0,
                             max_duration=5.0, duration_weight=1.0)
    plan = plan_swingup(problem, solver="snopt", strategy=replace(
        FAST, mesh_tolerance=0.05, mesh_rounds=2, rank_mesh_rounds=1, hold_longest=True))
    assert plan.success, plan.status
    assert 3.0 - 1e-6 <= plan.duration_s <= 5.0 + 1e-6
    assert plan.cost == pytest.approx(plan.effort + plan.duration_s, rel=1e-6)
    held = [r for r in plan.stages if r.success and r.knots == 21 and r.stage != "mesh"]
    assert held and all(r.cost == pytest.approx(
        effort_integral(r.samples[0], r.samples[2]) + r.samples[0][-1], rel=1e-9) for r in held)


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
    from drake_acrobot.dircol import build as _build
    from drake_acrobot.plant import load_acrobot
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


def test_the_mesh_keeps_the_best_knots_it_finds():
    # The mesh stage starts from a uniform grid's optimum and keeps the knots with the
    # smallest worst segment error, so it never ends worse than that optimum; each move is one
    # IPOPT solve, or two (a retry half as far).
    from drake_acrobot.stages import Mesh
    from drake_acrobot.strategy import run_path

    problem = SwingUpProblem(default_params(2), knots=21)
    uniform = plan_swingup(problem, solver="snopt", strategy=FAST)
    assert uniform.success, uniform.status
    assert uniform.knot_tolerance is None and uniform.knots_meet_tolerance is None
    reports = run_path(problem, ((uniform.t, uniform.x, uniform.u), None, "plan"),
                       (Mesh(1e-2, 3, "ipopt"),), FAST, "ipopt")
    kept = reports[-1]
    assert kept.stage == "mesh" and kept.success and kept.status.startswith("kept the knots")
    t, x, u = kept.samples
    assert np.max(knot_integration_errors(problem.params, t, x, u)) <= \
        uniform.knot_integration_error + 1e-9
    moves = reports[:-1]
    assert len(moves) <= 2 * 3 and all(r.solver == "ipopt" for r in moves)
    if uniform.knot_integration_error > 1e-2:
        assert moves  # the uniform grid missed the tolerance, so the knots were moved
    assert t[0] == 0.0 and t[-1] == pytest.approx(4.0) and np.all(np.diff(t) > 0)


@pytest.mark.parametrize("restart, cheaper_u, restarts", [(True, 2.0, True),
                                                         (False, 2.0, False),
                                                         (True, 2.99, False)])
def test_a_mesh_restarts_from_a_cheaper_move_where_its_rounds_end_over_the_tolerance(
        monkeypatch, restart, cheaper_u, restarts):
    # Scripted: the start (knots 0, effort 36) misses; move 1 (knots 1) halves the error;
    # move 2 (knots 2) is cheaper but less accurate; moves from knots 2 meet the tolerance.
    import drake_acrobot.strategy as strategy_module
    from drake_acrobot.stages import RESTART_GAIN, Mesh

    problem = SwingUpProblem(default_params(2), knots=5)
    t = np.linspace(0.0, 4.0, 5)

    def knots(mark, u):
        x = np.zeros((5, 4))
        x[0, 0] = mark
        return (t, x, np.full((5, 1), u))

    worst = {0: 0.5, 1: 0.2, 2: 0.3, 3: 0.005}
    monkeypatch.setattr(strategy_module, "knot_integration_errors",
                        lambda _p, _t, x, _u: np.r_[worst[int(x[0, 0])], np.zeros(3)])
    began = []

    def scripted(_problem, _strategy, _stage, current, times, label):
        began.append(int(current[1][0, 0]))
        mark = min(len(began), 3)  # moves 1, 2, then (from knots 2) 3
        out = knots(mark, 3.0 if mark == 1 else cheaper_u)
        report = StageReport("mesh", label, 5, "ipopt", "numpy", True, "scripted", 0.0, 0.0,
                             None, 0, out)
        return report, out, np.r_[worst[mark], np.zeros(3)]

    monkeypatch.setattr(strategy_module, "_mesh_move", scripted)
    reports = strategy_module._mesh(problem, knots(0, 3.0), Mesh(0.01, 2, "ipopt", restart),
                                    Strategy(), "x")
    kept = reports[-1]
    assert 3.0**2 * 4.0 * (1 - RESTART_GAIN) > cheaper_u**2 * 4.0 or not restarts
    if restarts:  # once more from move 2's knots, which then meet the tolerance
        assert began == [0, 1, 2] and kept.within_tolerance is True
        assert int(kept.samples[1][0, 0]) == 3 and kept.cost == pytest.approx(16.0)
        assert "Mesh.restart" in kept.status
    else:  # the knots of the smallest error are kept, over the tolerance, and it says so
        assert began == [0, 1] and kept.within_tolerance is False
        assert int(kept.samples[1][0, 0]) == 1 and kept.cost == pytest.approx(36.0)
        assert "over the tolerance" in kept.status


def test_a_mesh_move_that_fails_is_retried_half_as_far_then_the_rounds_end(monkeypatch):
    import drake_acrobot.strategy as strategy_module
    from drake_acrobot.stages import Mesh

    problem = SwingUpProblem(default_params(2), knots=5)
    t = np.linspace(0.0, 4.0, 5)
    samples = (t, np.zeros((5, 4)), np.zeros((5, 1)))
    monkeypatch.setattr(strategy_module, "knot_integration_errors",
                        lambda _p, t, _x, _u: np.r_[1.0, np.full(len(t) - 2, 1e-3)])
    asked = []

    def scripted(_problem, _strategy, _stage, current, times, label):
        asked.append(np.array(times))
        ok = len(asked) == 1  # the first move succeeds, then every move fails
        report = StageReport("mesh", label, 5, "ipopt", "numpy", ok, "scripted", 0.0, 0.0,
                             None, 0, (np.array(times), current[1], current[2]))
        errors = np.r_[0.5, np.full(3, 1e-3)] if ok else np.array([np.inf])
        return report, report.samples, errors

    monkeypatch.setattr(strategy_module, "_mesh_move", scripted)
    reports = strategy_module._mesh(problem, samples, Mesh(0.01, 5, "ipopt"), Strategy(), "x")
    assert [r.success for r in reports[:-1]] == [True, False, False]
    moved = equidistribute(asked[0], np.r_[0.5, np.full(3, 1e-3)])
    assert np.allclose(asked[2], 0.5 * (asked[0] + moved))  # the retry goes half as far
    assert np.array_equal(reports[-1].samples[0], asked[0])  # the better knots are kept
    assert "over the tolerance" in reports[-1].status  # 0.5 > 0.01: said so
    assert reports[-1].within_tolerance is False
    saved = reports[-1].to_dict()  # as result.json's stages list it
    assert saved["within_tolerance"] is False and "samples" not in saved
    assert reports[0].to_dict()["within_tolerance"] is None  # a move's own report


def test_work_counts_solver_calls_not_a_mesh_stages_own_summary():
    def call(stage, solver, iterations, seconds, within=None):
        return StageReport(stage, "x", 5, solver, "numpy", True, "scripted", 1.0, seconds,
                           iterations, 3, within_tolerance=within)

    reports = [call("seed", "ipopt", 30, 0.5), call("refine", "ipopt", 20, 0.25),
               call("mesh", "ipopt", 40, 1.0), call("mesh", "ipopt", None, 1.0, within=True),
               call("final", "snopt", None, 0.125)]
    assert work_of(reports) == {"solver_calls": 4, "ipopt_iterations": 90,
                                "solver_time_s": 1.875}
    assert work_of([]) == {"solver_calls": 0, "ipopt_iterations": 0, "solver_time_s": 0.0}


def test_default_plan_knots_satisfy_the_dynamics():
    # The default 2-link problem (49 knots) with the default strategy: every segment,
    # integrated on its own, lands within the default tolerance of the next knot.
    solver = "snopt"
    plan = plan_swingup(SwingUpProblem(default_params(2)), solver=solver)
    assert plan.success, plan.status
    assert plan.knot_tolerance == DEFAULT_MESH_TOLERANCE and plan.knots_meet_tolerance
    segments = knot_integration_errors(plan.problem.params, plan.t, plan.x, plan.u)
    assert np.max(segments) <= DEFAULT_MESH_TOLERANCE
    assert plan.boundary_error < 1e-6 and np.max(np.abs(plan.u)) <= 10.0 + 1e-9
    assert plan.stages[-1].stage == "final" and plan.stages[-1].solver == solver


def test_a_quick_3link_plan_knots_satisfy_the_dynamics():
    problem = SwingUpProblem(default_params(3))
    assert problem.knots == 81  # the 3-link default: 41 knots cannot resolve its elbows
    plan = plan_swingup(problem, solver="snopt", strategy=QUICK)
    assert plan.success, plan.status
    assert plan.knots_meet_tolerance, plan.knot_integration_error
    assert plan.boundary_error < 1e-6 and np.max(np.abs(plan.u)) <= 10.0 + 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("limit", [5.0, 6.0, 7.0])
def test_the_note_chain_plans_at_tight_effort_limits(limit):
    # The issue found no plan at all at 4 s with 5, 6 or 7 N*m: the default strategy plans
    # each within its limit, its knots within the tolerance.
    params = replace(default_params(2), torque_limit=limit)
    plan = plan_swingup(SwingUpProblem(params))
    assert plan.success, plan.status
    assert plan.knots_meet_tolerance, plan.knot_integration_error
    assert plan.boundary_error < 1e-6 and np.max(np.abs(plan.u)) <= limit + 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("solver", ["snopt", "nlopt"])
def test_default_3link_plan_knots_satisfy_the_dynamics(solver):
    plan = plan_swingup(SwingUpProblem(default_params(3)), solver=solver)
    assert plan.success, plan.status
    assert plan.knots_meet_tolerance, plan.knot_integration_error
    assert plan.boundary_error < 1e-6 and np.max(np.abs(plan.u)) <= 10.0 + 1e-9


def test_default_knots_follow_the_link_count_and_the_duration():
    assert SwingUpProblem(default_params(2)).knots == 49
    assert SwingUpProblem(default_params(2), duration=6.0).knots == 73
    assert SwingUpProblem(default_params(2), duration=None, min_duration=2.0,
                          max_duration=6.0).knots == 73  # the longest it may take
    assert SwingUpProblem(default_params(3)).knots == 81
    assert SwingUpProblem(default_params(3), knots=21).knots == 21


def test_a_missed_tolerance_is_reported_not_hidden():
    plan = plan_swingup(SMALL, solver="snopt", strategy=Strategy(
        seed_starts=3, mesh_tolerance=1e-6, mesh_rounds=1, local_rounds=0, reject_miss=None))
    assert plan.success, plan.status  # the plan solves its transcription...
    assert plan.knot_integration_error > 1e-6 and plan.knots_meet_tolerance is False  # ...but


def test_the_mesh_holds_a_free_duration():
    from drake_acrobot.stages import Mesh
    from drake_acrobot.strategy import run_path

    problem = SwingUpProblem(default_params(2), knots=21, duration=None, min_duration=3.0,
                             max_duration=5.0)
    uniform = plan_swingup(problem, solver="snopt", strategy=FAST)
    assert uniform.success, uniform.status
    kept = run_path(problem, ((uniform.t, uniform.x, uniform.u), None, "plan"),
                    (Mesh(1e-2, 2, "ipopt"),), FAST, "ipopt")[-1]
    # the uniform grid's duration, held (to the rounding of the moved knots' steps)
    assert kept.samples[0][-1] == pytest.approx(uniform.t[-1], rel=1e-12)
    meshed = plan_swingup(problem, solver="snopt", strategy=QUICK)
    assert meshed.success, meshed.status
    assert 3.0 - 1e-6 <= meshed.duration_s <= 5.0 + 1e-6


def test_a_nan_solution_is_a_failure_not_a_crash(monkeypatch):
    # NLopt can end on NaN (measured: plain DirectCollocation, 21 knots); the plant then refuses
    # to reconstruct the trajectories. The result must say "failed", not raise.
    import drake_acrobot.dircol as dircol
    from drake_acrobot.solvers import SolveOutcome, solve_program

    def nan_solver(prog, name, **_kwargs):
        result = solve_program(prog, "snopt", max_iterations=1).result
        result.set_x_val(np.full(prog.num_vars(), np.nan))
        return SolveOutcome(result, True, "kSolutionFound", None, 1)

    monkeypatch.setattr(dircol, "solve_program", nan_solver)
    plan = plan_swingup(SMALL, solver="nlopt", strategy=PLAIN)
    assert not plan.success and "non-finite" in plan.status
    assert np.isnan(plan.cost)


@pytest.mark.parametrize("free", [False, True])
def test_the_effort_cost_is_the_exact_integral_over_the_first_order_hold(free):
    # The plant's program and the NumPy transcription state the same cost: the exact integral
    # of u^T u with u linear between knots; the stock AddRunningCost is its trapezoid rule.
    from drake_acrobot.dircol import build
    from drake_acrobot.plant import load_acrobot
    from drake_acrobot.swingup import effort_integral
    from drake_acrobot.transcription import HermiteSimpson

    problem = SMALL if not free else SwingUpProblem(default_params(2), knots=11, duration=None,
                                                    min_duration=2.0, max_duration=6.0)
    plant = load_acrobot(params=problem.params).plant
    args = (problem, 11, plant, plant.CreateDefaultContext(),
            plant.get_actuation_input_port().get_index())
    dircol, ours = build(*args, quadratic_cost=True)
    _, stock = build(*args, quadratic_cost=False)
    rng = np.random.default_rng(5)
    z = rng.normal(size=ours.num_vars())
    h = 0.4
    steps = [ours.FindDecisionVariableIndex(dircol.time_step(k)[0]) for k in range(10)]
    z[steps] = h
    u = np.array([z[ours.FindDecisionVariableIndex(dircol.input(k)[0])] for k in range(11)])
    t = h * np.arange(11)

    def total(prog):
        return sum(b.evaluator().Eval(z[[prog.FindDecisionVariableIndex(v)
                                         for v in b.variables()]])[0] for b in prog.GetAllCosts())

    assert total(ours) == pytest.approx(effort_integral(t, u[:, None]), rel=1e-12)
    trapezoid = float(np.sum(h / 2 * (u[:-1] ** 2 + u[1:] ** 2)))
    assert total(stock) == pytest.approx(trapezoid, rel=1e-12)
    program = HermiteSimpson(problem, 11)
    zn = np.zeros(program.prog.num_vars())
    zn[[program.prog.FindDecisionVariableIndex(v) for v in program.U.ravel()]] = u
    if free:
        zn[program.prog.FindDecisionVariableIndex(program.h[0])] = h
    numpy_cost = sum(program.prog.EvalBinding(b, zn)[0] for b in program.prog.GetAllCosts())
    assert numpy_cost == pytest.approx(effort_integral(t, u[:, None]), rel=1e-12)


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


def _sleep_deaf_to_sigterm(marker):
    import signal
    import time as time_module

    signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGTERM])
    marker.write_text("SIGTERM blocked")
    time_module.sleep(60)


def test_stopping_the_pool_kills_a_worker_that_ignores_sigterm(tmp_path):
    import multiprocessing
    import time as time_module
    from concurrent.futures import ProcessPoolExecutor

    from drake_acrobot.strategy import POOL_STOP_GRACE_S, stop_pool

    marker = tmp_path / "started"
    pool = ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("fork"))
    pool.submit(_sleep_deaf_to_sigterm, marker)
    deadline = time_module.monotonic() + 10
    while not marker.exists() and time_module.monotonic() < deadline:
        time_module.sleep(0.01)
    assert marker.exists()
    pids = [w.pid for w in pool._processes.values()]
    begin = time_module.monotonic()
    stop_pool(pool)
    assert time_module.monotonic() - begin < POOL_STOP_GRACE_S + 5

    def running(pid):  # from /proc: is_alive() can race the pool's own thread reaping it
        try:
            with open(f"/proc/{pid}/stat") as stat:
                return stat.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
        except OSError:
            return False

    deadline = time_module.monotonic() + 2
    while any(running(p) for p in pids) and time_module.monotonic() < deadline:
        time_module.sleep(0.05)
    assert not any(running(p) for p in pids)


def test_usable_workers():
    assert usable_workers(Strategy(workers=1)) == 1
    assert usable_workers(Strategy(workers=3)) == 3
    assert usable_workers(Strategy()) >= 1
