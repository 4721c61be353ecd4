"""Minimum-effort swing-up by Drake's ``DirectCollocation`` on the URDF plant.

Problem: from hanging at rest (``x = 0``) to upright at rest (``q1 = pi``, the
other angles 0, ``v = 0``), minimizing ``integral u^T u dt`` (N^2 m^2 s) plus an
optional ``duration_weight * T``, with ``|u_i| <= torque_limit`` (N*m) on every
actuated joint and optional bounds on angles (rad) and speeds (rad/s).

:func:`plan_swingup` solves it with the staged strategy of
:mod:`drake_acrobot.strategy` (multi-start paths in NumPy, then a final solve by the
chosen solver on the plant) and measures the answer: boundary error, torque-limit
violation, collocation residuals between knots and independent integration of every
segment. Every solve's status is kept; a failed plan is reported as failed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np
from pydrake.planning import DirectCollocation
from pydrake.trajectories import PiecewisePolynomial

from .dynamics import ChainDynamics
from .errors import ProblemError
from .params import AcrobotParams, hanging_state, upright_state
from .plant import load_acrobot
from .simulate import integrate_rk4
from .solvers import available_solvers, resolve_solver, solve_program
from .strategy import (
    DEFAULT_STRATEGY,
    PLAIN,
    StageReport,
    Strategy,
    cheapest_first,
    equidistribute,
    run_paths,
    seed_guesses,
)
from .transcription import HermiteSimpson, hermite_trajectories

__all__ = [
    "DEFAULT_STRATEGY", "PLAIN", "StageReport", "Strategy", "SwingUpProblem", "SwingUpResult",
    "default_duration", "default_knots", "dynamics_residuals", "knot_integration_errors",
    "plan_swingup", "seed_guesses",
]

DEFAULT_DURATION = 4.0  # s, for the note's chains (1 m links)
MAX_KNOTS = 401
"""Most knots a swing-up may have (more take minutes per solve and gain nothing measurable)."""
MAX_DURATION = 60.0  # s, the longest swing-up (fixed, or a free one's bounds)
MAX_ANGLE_BOUND = 100.0  # rad
MAX_SPEED_BOUND = 1e4  # rad/s


def default_knots(params: AcrobotParams) -> int:
    """41 knots for 2 links, 81 for more. Measured on the default acrobots and five random
    ones (masses 0.5-1 kg, lengths 0.5-1 m), with the default mesh tolerance: on 41 knots every
    segment comes within 0.01 for 4 of 6 2-link plans but none of the 6 3-link plans (the
    3-link flips two elbows fast; worst 0.017-1); on 81 knots for 6 of 6 3-link plans."""
    return 41 if params.n_links <= 2 else 81


def default_duration(params: AcrobotParams) -> float:
    """The fixed duration a swing-up gets by default, s: 4 s for the note's chains of 1 m
    links, scaled with the pendulum time sqrt(l/g) of the chain's mean link length
    (4 s * sqrt(mean length / 1 m)): 2 s for links of 0.25 m."""
    mean = sum(params.lengths) / params.n_links
    return round(DEFAULT_DURATION * math.sqrt(mean / 1.0), 2)


@dataclass(frozen=True)
class SwingUpProblem:
    """What to plan. Times in s, angles in rad, speeds in rad/s, torques in N*m.

    Attributes:
        params: the chain; ``params.torque_limit`` bounds each input (None: no bound).
        knots: collocation knots (>= 3); None: :func:`default_knots` (41 for 2 links, 81 for
            more).
        duration: fixed duration T; None: free T in [min_duration, max_duration] if both are
            given, else :func:`default_duration` (4 s for the note's chains).
        min_duration, max_duration: bounds on a free T.
        duration_weight: cost per second of T (only meaningful for a free T).
        angle_bound: |q_i| <= angle_bound for i >= 2 (elbows), or None.
        speed_bound: |v_i| <= speed_bound for all i, or None.
    """

    params: AcrobotParams
    knots: int | None = None
    duration: float | None = None
    min_duration: float | None = None
    max_duration: float | None = None
    duration_weight: float = 0.0
    angle_bound: float | None = None
    speed_bound: float | None = None

    def __post_init__(self) -> None:
        if self.params.n_inputs == 0:
            raise ProblemError("the chain has no actuated joint, so nothing can swing it up; "
                               "give it one (actuated_joints, or --actuated)")
        if self.knots is None:
            object.__setattr__(self, "knots", default_knots(self.params))
        if isinstance(self.knots, bool) or not isinstance(self.knots, int) or not \
                3 <= self.knots <= MAX_KNOTS:
            raise ProblemError(f"knots must be an integer from 3 to {MAX_KNOTS}, "
                               f"got {self.knots!r}")
        if self.duration is None and self.min_duration is None and self.max_duration is None:
            object.__setattr__(self, "duration", default_duration(self.params))
        if self.duration is not None:
            if self.min_duration is not None or self.max_duration is not None:
                raise ProblemError("give either a fixed duration or min/max duration, not both")
            _positive("duration", self.duration)
        else:
            if self.min_duration is None or self.max_duration is None:
                raise ProblemError("a free duration needs both min_duration and max_duration")
            _positive("min_duration", self.min_duration)
            _positive("max_duration", self.max_duration)
            if self.min_duration > self.max_duration:
                raise ProblemError(
                    f"min_duration {self.min_duration} s exceeds max_duration "
                    f"{self.max_duration} s"
                )
        if not isinstance(self.duration_weight, int | float) or \
                not math.isfinite(self.duration_weight) or self.duration_weight < 0:
            raise ProblemError(f"duration_weight must be >= 0, got {self.duration_weight!r}")
        if self.duration_weight and self.duration is not None:
            raise ProblemError("duration_weight prices a free duration; with a fixed duration it "
                               "would only add a constant to the cost")
        for name, most in (("angle_bound", MAX_ANGLE_BOUND), ("speed_bound", MAX_SPEED_BOUND)):
            if getattr(self, name) is not None:
                _positive(name, getattr(self, name), most)

    @property
    def x_start(self) -> np.ndarray:
        """Hanging at rest: x = 0."""
        return hanging_state(self.params)

    @property
    def x_goal(self) -> np.ndarray:
        """Upright at rest: q1 = pi, other angles 0, v = 0."""
        return upright_state(self.params)

    @property
    def nominal_duration(self) -> float:
        """T for guesses: the fixed T, or the middle of a free T's bounds."""
        if self.duration is not None:
            return self.duration
        return 0.5 * (self.min_duration + self.max_duration)

    def to_dict(self) -> dict:
        return {
            "knots": self.knots,
            "duration_s": self.duration,
            "min_duration_s": self.min_duration,
            "max_duration_s": self.max_duration,
            "duration_weight": self.duration_weight,
            "angle_bound_rad": self.angle_bound,
            "speed_bound_rad_s": self.speed_bound,
            "x_start": self.x_start.tolist(),
            "x_goal": self.x_goal.tolist(),
        }


def _positive(name: str, value, most: float = None) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or \
            not math.isfinite(value) or value <= 0:
        raise ProblemError(f"{name} must be finite and > 0, got {value!r}")
    most = MAX_DURATION if most is None else most
    if value > most:
        raise ProblemError(f"{name} must be at most {most:g}, got {value!r}")


@dataclass(frozen=True)
class SwingUpResult:
    """A plan and how good it is.

    ``t`` (s), ``x`` (N, 2n) and ``u`` (N, n_u) are the knots; ``x_trajectory``
    (cubic Hermite) and ``u_trajectory`` (first-order hold) are Drake's
    reconstructions. ``boundary_error`` is the worst |x - target| at the two
    ends (rad, rad/s); ``torque_violation`` the worst excess of |u| over the
    limit (N*m, 0 if within); ``dynamics_error_midpoint`` / ``dynamics_error_max``
    the worst ``|xdot_interp(t) - f(x_interp(t), u(t))|`` at the segment
    midpoints (the collocation points) / at 1/4, 1/2, 3/4 of every segment,
    with ``f`` the hand-derived dynamics (rad/s, rad/s^2). ``knot_integration_error``
    (and its median over segments) is the worst mismatch, rad or rad/s, when each
    segment is integrated independently from its first knot to the next
    (:func:`knot_integration_errors`); ``knot_tolerance`` the bound the mesh refinement
    aimed for (``Strategy.mesh_tolerance``; None: uniform knots, no bound), and
    :attr:`knots_meet_tolerance` whether it was met. ``iterations`` (IPOPT only, else None) and
    ``evaluations`` (points the solver evaluated, any solver) are the final stage's.
    """

    problem: SwingUpProblem
    solver: str
    seed_solver: str
    success: bool
    status: str
    cost: float
    duration_s: float
    solve_time_s: float
    iterations: int | None
    evaluations: int
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    x_trajectory: PiecewisePolynomial = field(repr=False)
    u_trajectory: PiecewisePolynomial = field(repr=False)
    boundary_error: float
    torque_violation: float
    dynamics_error_midpoint: float
    dynamics_error_max: float
    knot_integration_error: float
    knot_integration_error_median: float
    knot_tolerance: float | None = None
    stages: tuple[StageReport, ...] = ()

    @property
    def knots(self) -> int:
        return len(self.t)

    @property
    def knots_meet_tolerance(self) -> bool | None:
        """Whether every segment integrates to within ``knot_tolerance`` of the next knot
        (None: no tolerance was asked for, or the plan failed and its knots were never
        refined)."""
        if self.knot_tolerance is None or not self.success:
            return None
        return bool(self.knot_integration_error <= self.knot_tolerance)

    @property
    def effort(self) -> float:
        """The exact integral of u^T u over the first-order-hold input, N^2 m^2 s (``cost`` is
        the transcription's trapezoid rule of it, plus ``duration_weight * T``)."""
        return effort_integral(self.t, self.u)


def effort_integral(t: np.ndarray, u: np.ndarray) -> float:
    """integral u^T u dt, exactly, for u linear between the knots ``t`` (N^2 m^2 s)."""
    t, u = np.asarray(t, dtype=float), np.asarray(u, dtype=float)
    h = np.diff(t)
    a, b = u[:-1], u[1:]
    return float(np.sum(h / 3 * np.sum(a * a + a * b + b * b, axis=1)))


def _build(problem: SwingUpProblem, knots: int, system, context, input_port_index,
           quadratic_cost: bool = True, times: np.ndarray | None = None):
    """DirectCollocation with boundary states, limits and cost; returns (dircol, prog).

    ``times`` (optional, fixed duration): the knot times of a non-uniform fixed grid, s.
    """
    p = problem.params
    steps = None if times is None else np.diff(times)
    if steps is not None:
        dt_min, dt_max = float(np.min(steps)), float(np.max(steps))
    elif problem.duration is not None:
        dt_min = dt_max = problem.duration / (knots - 1)
    else:
        dt_min, dt_max = problem.min_duration / (knots - 1), problem.max_duration / (knots - 1)
    dircol = DirectCollocation(
        system, context, num_time_samples=knots, minimum_time_step=dt_min,
        maximum_time_step=dt_max, input_port_index=input_port_index,
    )
    prog = dircol.prog()
    if steps is not None:
        for k, h in enumerate(steps):
            prog.AddBoundingBoxConstraint(h, h, dircol.time_step(k))
    elif problem.duration is None:
        dircol.AddEqualTimeIntervalsConstraints()
        dircol.AddDurationBounds(problem.min_duration, problem.max_duration)
    prog.AddBoundingBoxConstraint(problem.x_start, problem.x_start, dircol.initial_state())
    prog.AddBoundingBoxConstraint(problem.x_goal, problem.x_goal, dircol.final_state())
    n = p.n_links
    for k in range(knots):
        if p.limited:
            prog.AddBoundingBoxConstraint(-p.effort_limits, p.effort_limits, dircol.input(k))
        x = dircol.state(k)
        if problem.angle_bound is not None and n > 1:
            b = np.full(n - 1, problem.angle_bound)
            prog.AddBoundingBoxConstraint(-b, b, x[1:n])
        if problem.speed_bound is not None:
            b = np.full(n, problem.speed_bound)
            prog.AddBoundingBoxConstraint(-b, b, x[n:])
    _add_effort_cost(problem, dircol, prog, knots, quadratic_cost, steps)
    if problem.duration_weight > 0:
        dircol.AddFinalCost(problem.duration_weight * dircol.time()[0])
    return dircol, prog


def _add_effort_cost(problem: SwingUpProblem, dircol, prog, knots: int, quadratic: bool,
                     steps: np.ndarray | None = None) -> None:
    """integral u^T u dt by the trapezoid rule, as ``DirectCollocation.AddRunningCost`` does.

    With a fixed duration the time steps are constants, so the cost is a plain quadratic in
    the inputs (exact gradients, no symbolic evaluation); a free duration keeps Drake's
    symbolic running cost, which multiplies by the time-step variables (as does
    ``quadratic=False``, the stock formulation).
    """
    if problem.duration is None or not quadratic:
        u = dircol.input()
        dircol.AddRunningCost(sum(ui * ui for ui in u))
        return
    if steps is None:
        steps = np.full(knots - 1, problem.duration / (knots - 1))
    weights = np.zeros(knots)  # trapezoid: half of each adjacent step
    weights[:-1] += steps / 2
    weights[1:] += steps / 2
    nu = problem.params.n_inputs
    for k in range(knots):
        prog.AddQuadraticCost(2 * weights[k] * np.eye(nu), np.zeros(nu), dircol.input(k),
                              is_convex=True)


class _Dircol:
    """``DirectCollocation`` on the plant, with the interface of :class:`HermiteSimpson`
    (``set_initial_trajectory``, ``samples``), and Drake's own ``reconstruct``."""

    def __init__(self, dircol, prog, keep_alive=(), times=None):
        self.dircol, self.prog, self.times = dircol, prog, times
        self._keep_alive = keep_alive  # DirectCollocation holds plain pointers to these

    def set_initial_trajectory(self, x_traj, u_traj) -> None:
        d = self.dircol
        d.SetInitialTrajectory(u_traj if u_traj is not None else PiecewisePolynomial(), x_traj)
        if self.times is not None:  # Drake samples the guess on a uniform grid: resample
            for k, tk in enumerate(self.times):
                self.prog.SetInitialGuess(d.state(k), x_traj.value(tk).ravel())
                if u_traj is not None:
                    self.prog.SetInitialGuess(d.input(k), u_traj.value(tk).ravel())
            for k, h in enumerate(np.diff(self.times)):
                self.prog.SetInitialGuess(d.time_step(k), [h])

    def samples(self, result):
        d = self.dircol
        return d.GetSampleTimes(result), d.GetStateSamples(result).T, d.GetInputSamples(result).T

    def reconstruct(self, result):
        return (self.dircol.ReconstructStateTrajectory(result),
                self.dircol.ReconstructInputTrajectory(result))


def _solve_on_plant(problem, strategy, name, knots, x_guess, u_guess, stage, max_iterations,
                    progress, warm_start, times=None):
    """One DirectCollocation solve on the plant; returns (program, outcome, report)."""
    plant = load_acrobot(params=problem.params).plant
    context = plant.CreateDefaultContext()
    program = _Dircol(*_build(problem, knots, plant, context,
                              plant.get_actuation_input_port().get_index(),
                              strategy.quadratic_cost, times), keep_alive=(plant, context),
                      times=times)
    program.set_initial_trajectory(x_guess, u_guess)
    heartbeat = None
    if progress is not None:
        def heartbeat(evaluations, elapsed):
            progress(f"{stage}: {knots} knots, {name} on the plant: running, "
                     f"{evaluations} evaluations, {elapsed:.0f} s")
    begin = time.perf_counter()
    out = solve_program(program.prog, name, max_iterations=max_iterations,
                        tolerance=strategy.tolerance, warm_start=warm_start, heartbeat=heartbeat)
    if out.success and not np.all(np.isfinite(out.result.GetSolution())):
        out = replace(out, success=False, status=f"{out.status} (non-finite solution)")
    report = StageReport.of(stage, None, knots, name, "plant", out, time.perf_counter() - begin)
    if progress is not None:
        progress(report.describe())
    return program, out, report


@dataclass(frozen=True)
class _Answer:
    """What :func:`_result` measures: knots, trajectories (None if unusable), outcome."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    trajectories: tuple | None
    success: bool
    status: str
    cost: float
    iterations: int | None
    evaluations: int


def _plant_answer(program, out) -> _Answer:
    t, x, u = program.samples(out.result)
    finite = bool(np.all(np.isfinite(t)) and np.all(np.isfinite(x)) and np.all(np.isfinite(u)))
    return _Answer(t, x, u, program.reconstruct(out.result) if finite else None,
                   out.success and finite,
                   out.status if finite else f"{out.status} (non-finite solution)",
                   float(out.result.get_optimal_cost()) if finite else float("nan"),
                   out.iterations, out.evaluations)


def plan_swingup(
    problem: SwingUpProblem,
    *,
    solver: str = "auto",
    strategy: Strategy = DEFAULT_STRATEGY,
    progress: Callable[[str], None] | None = None,
) -> SwingUpResult:
    """Plan the swing-up. Never raises on a failed solve: the result says so.

    ``progress`` (optional) receives one line per solver call, and a heartbeat every 2 s
    inside a long solve on the plant.

    Raises:
        SolverUnavailableError: ``solver`` is unknown or not available.
    """
    name = resolve_solver(solver)
    start = time.perf_counter()
    if not strategy.use_seed:
        x_line = seed_guesses(problem, problem.knots, 1)[0]
        program, out, report = _solve_on_plant(problem, strategy, name, problem.knots, x_line,
                                               None, "plain", strategy.max_iterations, progress,
                                               warm_start=False)
        answer, stages, seed_solver = _plant_answer(program, out), (report,), name
    else:
        have = available_solvers()
        seed_solver = "ipopt" if "ipopt" in have else name
        refiner = strategy.refiner_for(problem, have, name)
        answer, stages = _staged(problem, strategy, name, seed_solver, refiner, progress)
    wall = time.perf_counter() - start
    tolerance = strategy.mesh_tolerance if strategy.use_seed else None
    return _result(problem, name, seed_solver, answer, wall, stages, tolerance)


def _staged(problem, strategy, name, seeder, refiner, progress):
    """Every start's path, then the final solve on the plant from the cheapest complete one."""
    polish = (None if strategy.mesh_tolerance is None
              else partial(_refine_mesh, problem, strategy, seeder))
    paths = run_paths(problem, strategy, seeder, refiner, progress, polish=polish)
    stages = [report for path in paths for report in path.stages]
    if not any(p.complete for p in paths) and strategy.retry_starts > 0:
        retry = strategy.for_retry(problem)
        capped = [p.start for p in paths if p.stages[0].status == "kIterationLimit"]
        first = strategy.seed_starts
        starts = capped + list(range(first, first + strategy.retry_starts))
        if progress is not None:
            progress(f"no start reached {problem.knots} knots; trying {len(starts)} more starts "
                     f"({len(capped)} again) with seeds capped at {retry.seed_max_iterations} "
                     f"iterations")
        again = run_paths(problem, retry, seeder, refiner, progress, starts=starts,
                          polish=polish)
        stages += [report for path in again for report in path.stages]
        paths = [p for p in paths if p.start not in capped] + again
    complete = cheapest_first(paths)
    for path in complete:
        samples, times = path.samples, None
        if polish is not None:
            polished = path.polished if path.polished is not None else polish(samples, progress)
            samples, times, reports = polished
            stages.extend(reports)
        x_traj, u_traj = hermite_trajectories(problem.params, *samples)
        program, out, report = _solve_on_plant(problem, strategy, name, problem.knots, x_traj,
                                               u_traj, "final", strategy.max_iterations,
                                               progress, warm_start=True, times=times)
        stages.append(report)
        if out.success:
            break
    if complete:
        return _plant_answer(program, out), tuple(stages)
    # No start reached the requested grid: report the one that got furthest, as failed.
    best = max(paths, key=lambda p: (p.stages[-1].knots, len(p.stages), -p.stages[-1].cost))
    last = best.stages[-1]
    t, x, u = best.samples
    status = (f"no start reached {problem.knots} knots (the problem may be infeasible: a "
              f"larger torque limit or duration helps); furthest of {len(paths)} starts: start "
              f"{best.start + 1}, {last.stage} at {last.knots} knots by {last.solver}: "
              f"{last.status}")
    finite = bool(np.all(np.isfinite(x)) and np.all(np.isfinite(u)))
    trajectories = hermite_trajectories(problem.params, t, x, u) if finite else None
    return _Answer(t, x, u, trajectories, False, status, last.cost, last.iterations,
                   last.evaluations), tuple(stages)


def _refine_mesh(problem, strategy, solver, samples, progress):
    """Move the knots until every segment integrates to within ``mesh_tolerance`` of the next
    knot, or ``mesh_rounds`` moves (each re-solved by ``solver`` on
    :mod:`drake_acrobot.transcription`) are spent. A move whose re-solve fails is retried
    half as far; if that fails too, the rounds end. The mesh with the smallest worst segment
    error is kept. A free duration is held at the uniform grid's optimum while the knots
    move.

    Returns ((t, x, u), times or None: the uniform grid, stage reports)."""
    p, tol = problem.params, strategy.mesh_tolerance
    current = samples
    errors = knot_integration_errors(p, *current)
    best = (float(np.max(errors)), current)
    fixed = problem
    if problem.duration is None:
        fixed = replace(problem, duration=float(current[0][-1]), min_duration=None,
                        max_duration=None)
        if progress is not None:
            progress(f"mesh: duration held at {fixed.duration:.4g} s (the uniform grid's "
                     f"optimum) while the knots move")
    reports = []
    for _ in range(strategy.mesh_rounds):
        if np.max(errors) <= tol:
            break
        t = current[0]
        moved = equidistribute(t, errors)
        report, candidate, candidate_errors = _mesh_solve(fixed, strategy, solver, current,
                                                          moved, progress)
        reports.append(report)
        if not report.success:  # once more, half as far
            report, candidate, candidate_errors = _mesh_solve(
                fixed, strategy, solver, current, 0.5 * (t + moved), progress)
            reports.append(report)
            if not report.success:
                break
        current, errors = candidate, candidate_errors
        if np.max(errors) < best[0]:
            best = (float(np.max(errors)), current)
    kept = best[1]
    return kept, (None if kept is samples else kept[0]), reports


def _mesh_solve(problem, strategy, solver, samples, times, progress):
    """One re-solve on the knot times ``times`` (from 0 to the problem's fixed duration)
    from the knots ``samples``; returns (report, knots, segment errors)."""
    p = problem.params
    times = np.asarray(times, dtype=float)
    program = HermiteSimpson(problem, len(times), times=times)
    program.set_initial_trajectory(*hermite_trajectories(p, *samples))
    begin = time.perf_counter()
    out = solve_program(program.prog, solver,
                        max_iterations=strategy.refine_iterations_for(len(times)),
                        tolerance=strategy.tolerance, warm_start=True)
    candidate = program.samples(out.result)
    finite = all(np.all(np.isfinite(a)) for a in candidate)
    errors = knot_integration_errors(p, *candidate) if finite else np.array([math.inf])
    report = StageReport.of("mesh", None, len(times), solver, "numpy", out,
                            time.perf_counter() - begin, finite=finite,
                            note=f", worst segment error {np.max(errors):.3g}")
    if progress is not None:
        progress(report.describe())
    return report, candidate, errors


def dynamics_residuals(params: AcrobotParams, x_traj, u_traj, t_knots, fractions) -> np.ndarray:
    """max_i |xdot_interp - f(x_interp, u)| at ``t_k + fraction * h_k`` for each segment."""
    f = ChainDynamics(params).dynamics
    worst = []
    for t0, t1 in zip(t_knots[:-1], t_knots[1:], strict=True):
        for fraction in fractions:
            t = t0 + fraction * (t1 - t0)
            x = x_traj.value(t).ravel()
            xdot = x_traj.EvalDerivative(t, 1).ravel()
            worst.append(np.max(np.abs(xdot - f(x, u_traj.value(t).ravel()))))
    return np.array(worst)


def knot_integration_errors(params: AcrobotParams, t, x, u, substeps: int = 20) -> np.ndarray:
    """Per segment: max |RK4(x_k -> t_k+1) - x_k+1| with first-order-hold torques.

    Integrates f from each knot to the next with ``substeps`` classical RK4 steps, every
    segment on its own and all at once, independent of Drake and of the solvers: how well
    the saved knots obey the dynamics. f is :class:`~drake_acrobot.dynamics.ChainDynamics`
    (the tests hold it to the plant to 1e-10).
    """
    f = ChainDynamics(params).dynamics
    t, x, u = np.asarray(t, dtype=float), np.asarray(x, dtype=float), np.asarray(u, dtype=float)
    h = np.diff(t)[:, None]  # (K-1, 1), s
    u0, du = u[:-1], u[1:] - u[:-1]
    # Every segment at once, in its own time s in [0, 1]: dx/ds = h f(x, u0 + s du).
    xs = integrate_rk4(lambda s, xi: h * f(xi, u0 + s * du), x[:-1],
                       np.linspace(0.0, 1.0, substeps + 1))
    return np.max(np.abs(xs[-1] - x[1:]), axis=1)


def _result(problem, name, seed_solver, answer: _Answer, wall, stages,
            knot_tolerance) -> SwingUpResult:
    p = problem.params
    t, x, u = answer.t, answer.x, answer.u
    boundary = max(np.max(np.abs(x[0] - problem.x_start)), np.max(np.abs(x[-1] - problem.x_goal)))
    violation = float(max(0.0, np.max(np.abs(u) - p.effort_limits))) if p.limited else 0.0
    if answer.trajectories is not None:
        x_traj, u_traj = answer.trajectories
        mid = dynamics_residuals(p, x_traj, u_traj, t, (0.5,))
        every = dynamics_residuals(p, x_traj, u_traj, t, (0.25, 0.5, 0.75))
        segments = knot_integration_errors(p, t, x, u)
    else:  # e.g. NLopt ending on NaN: the plant refuses to evaluate it; keep the raw samples
        x_traj = u_traj = PiecewisePolynomial()
        mid = every = segments = np.array([np.inf])
    return SwingUpResult(
        problem=problem, solver=name, seed_solver=seed_solver, success=answer.success,
        status=answer.status, cost=answer.cost, duration_s=float(t[-1] - t[0]),
        solve_time_s=wall, iterations=answer.iterations, evaluations=answer.evaluations,
        t=t, x=x, u=u, x_trajectory=x_traj, u_trajectory=u_traj,
        boundary_error=float(boundary), torque_violation=violation,
        dynamics_error_midpoint=float(np.max(mid)), dynamics_error_max=float(np.max(every)),
        knot_integration_error=float(np.max(segments)),
        knot_integration_error_median=float(np.median(segments)),
        knot_tolerance=knot_tolerance, stages=stages,
    )
