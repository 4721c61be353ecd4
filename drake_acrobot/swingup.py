"""Minimum-effort swing-up by Drake's ``DirectCollocation`` on the URDF plant.

Problem: from hanging at rest (``x = 0``) to upright at rest (``q1 = pi``, the
other angles 0, ``v = 0``), minimizing ``integral u^T u dt`` (N^2 m^2 s) plus an
optional ``duration_weight * T``, with ``|u_i| <= torque_limit`` (N*m) on every
actuated joint and optional bounds on angles (rad) and speeds (rad/s).

Why a strategy: the problem has many local optima, and Drake's solvers work
from quasi-Newton Hessians, so from a straight-line guess they often end
infeasible, or wander, or land in optima whose costs differ several-fold.
The package solves in stages:

1. *seed*: multi-start on a coarse grid (``seed_knots``, 11 by default) from
   ``seed_starts`` deterministic guesses: the straight line plus smooth
   perturbations (sums of ``sin(k pi t / T)``, k = 1..3, with seeded random
   weights). Seeds are solved by IPOPT when available (measured here: it
   finds the cheapest basins from poor guesses), else by the chosen solver.
   The cheapest feasible seed goes on.
2. *refine*: the seed's trajectories, resampled, start a solve at
   ``2 * seed_knots - 1`` knots, and so on up to ``knots``; these are solved
   by SNOPT when available (the fastest from a warm start here).
3. *final*: the chosen solver solves the requested problem on the URDF plant
   from the refined trajectories. If any stage fails, the next-best seed is tried.

For 2 links, stages 1 and 2 run on the plant's symbolic twin
(:mod:`drake_acrobot.twin`: the hand-derived equations, verified equal to the
plant, as a ``SymbolicVectorSystem``), which ``DirectCollocation``
differentiates about five times faster; for 3 links its expressions grow past
the plant's cost, so they run on the plant (``Strategy.guess_model``). The
answer is always the final stage's, solved on the plant.

Because every solver's final solve starts from the same refined guess, the
solvers land in the same local optimum; the guess itself never depends on the
chosen solver.

Every solve's status is kept; a failed plan is reported as failed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.planning import DirectCollocation
from pydrake.trajectories import PiecewisePolynomial

from . import equations as eq
from .errors import ProblemError
from .params import AcrobotParams, hanging_state, upright_state
from .plant import load_acrobot
from .simulate import integrate_rk4
from .solvers import available_solvers, resolve_solver, solve_program
from .twin import make_twin

DEFAULT_DURATION = 4.0  # s
DEFAULT_KNOTS = 41


@dataclass(frozen=True)
class SwingUpProblem:
    """What to plan. Times in s, angles in rad, speeds in rad/s, torques in N*m.

    Attributes:
        params: the acrobot; ``params.torque_limit`` bounds every input (None: no bound).
        knots: collocation knots (>= 3).
        duration: fixed duration T, or ``None`` for free T in [min_duration, max_duration].
        min_duration, max_duration: bounds on a free T.
        duration_weight: cost per second of T (only meaningful for a free T).
        angle_bound: |q_i| <= angle_bound for i >= 2 (elbows), or None.
        speed_bound: |v_i| <= speed_bound for all i, or None.
    """

    params: AcrobotParams
    knots: int = DEFAULT_KNOTS
    duration: float | None = DEFAULT_DURATION
    min_duration: float | None = None
    max_duration: float | None = None
    duration_weight: float = 0.0
    angle_bound: float | None = None
    speed_bound: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.knots, int) or self.knots < 3:
            raise ProblemError(f"knots must be an integer >= 3, got {self.knots!r}")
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
        if not math.isfinite(self.duration_weight) or self.duration_weight < 0:
            raise ProblemError(f"duration_weight must be >= 0, got {self.duration_weight!r}")
        for name in ("angle_bound", "speed_bound"):
            if getattr(self, name) is not None:
                _positive(name, getattr(self, name))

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


def _positive(name: str, value) -> None:
    if not isinstance(value, int | float) or not math.isfinite(value) or value <= 0:
        raise ProblemError(f"{name} must be finite and > 0, got {value!r}")


@dataclass(frozen=True)
class StageReport:
    """One solver call of the strategy."""

    stage: str
    knots: int
    solver: str
    model: str  # "plant" (the URDF MultibodyPlant) or "twin" (see drake_acrobot.twin)
    success: bool
    status: str
    cost: float
    solve_time_s: float
    iterations: int | None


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
    (:func:`knot_integration_errors`).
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
    stages: tuple[StageReport, ...] = ()

    @property
    def knots(self) -> int:
        return len(self.t)


def _build(problem: SwingUpProblem, knots: int, system, context, input_port_index,
           quadratic_cost: bool = True):
    """DirectCollocation with boundary states, limits and cost; returns (dircol, prog)."""
    p = problem.params
    if problem.duration is not None:
        dt_min = dt_max = problem.duration / (knots - 1)
    else:
        dt_min, dt_max = problem.min_duration / (knots - 1), problem.max_duration / (knots - 1)
    dircol = DirectCollocation(
        system, context, num_time_samples=knots, minimum_time_step=dt_min,
        maximum_time_step=dt_max, input_port_index=input_port_index,
    )
    prog = dircol.prog()
    if problem.duration is None:
        dircol.AddEqualTimeIntervalsConstraints()
        dircol.AddDurationBounds(problem.min_duration, problem.max_duration)
    prog.AddBoundingBoxConstraint(problem.x_start, problem.x_start, dircol.initial_state())
    prog.AddBoundingBoxConstraint(problem.x_goal, problem.x_goal, dircol.final_state())
    n = p.n_links
    for k in range(knots):
        if p.torque_limit is not None:
            lim = np.full(p.n_inputs, p.torque_limit)
            prog.AddBoundingBoxConstraint(-lim, lim, dircol.input(k))
        x = dircol.state(k)
        if problem.angle_bound is not None and n > 1:
            b = np.full(n - 1, problem.angle_bound)
            prog.AddBoundingBoxConstraint(-b, b, x[1:n])
        if problem.speed_bound is not None:
            b = np.full(n, problem.speed_bound)
            prog.AddBoundingBoxConstraint(-b, b, x[n:])
    _add_effort_cost(problem, dircol, prog, knots, quadratic_cost)
    if problem.duration_weight > 0:
        dircol.AddFinalCost(problem.duration_weight * dircol.time()[0])
    return dircol, prog


def _add_effort_cost(problem: SwingUpProblem, dircol, prog, knots: int, quadratic: bool) -> None:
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
    h = problem.duration / (knots - 1)
    nu = problem.params.n_inputs
    for k in range(knots):
        w = h / 2 if k in (0, knots - 1) else h
        prog.AddQuadraticCost(2 * w * np.eye(nu), np.zeros(nu), dircol.input(k), is_convex=True)


def seed_guesses(problem: SwingUpProblem, knots: int, starts: int, seed: int = 0):
    """Deterministic initial state trajectories: the straight line, then smooth perturbations.

    Guess j > 0 adds ``sum_k a_jik sin(k pi s)``, k = 1..3, s = t/T, to each angle
    (weights a ~ N(0, 1), seeded); speeds are the guess's time derivative.
    Returns a list of ``PiecewisePolynomial`` state trajectories.
    """
    n = problem.params.n_links
    T = problem.nominal_duration
    t = np.linspace(0.0, T, knots)
    s = t / T
    rng = np.random.default_rng(seed)
    base = np.outer(problem.x_start, 1 - s) + np.outer(problem.x_goal, s)
    guesses = []
    for j in range(starts):
        q = base[:n].copy()
        qd = np.tile((problem.x_goal[:n] - problem.x_start[:n])[:, None] / T, (1, knots))
        if j > 0:
            for k in (1, 2, 3):
                a = rng.normal(0.0, 1.0, n)
                q += np.outer(a, np.sin(k * np.pi * s))
                qd += np.outer(a, k * np.pi / T * np.cos(k * np.pi * s))
        guesses.append(PiecewisePolynomial.CubicHermite(t, np.vstack([q, qd]),
                                                        _hermite_slopes(q, qd, t)))
    return guesses


def _hermite_slopes(q, qd, t):
    """Slopes for the guess's cubic Hermite: qdot for q, finite-difference qddot for qdot."""
    qdd = np.gradient(qd, t, axis=1)
    return np.vstack([qd, qdd])


@dataclass(frozen=True)
class Strategy:
    """How to solve. See the module docstring."""

    seed_knots: int = 11
    seed_starts: int = 6
    seed: int = 0
    seed_max_iterations: int | None = None  # None: 60 for 2 links, 100 for 3 (see below)
    seed_tolerance: float = 1e-6
    refine_max_iterations: int = 100
    max_iterations: int = 1000
    tolerance: float = 1e-8
    use_seed: bool = True
    quadratic_cost: bool = True  # fixed duration: the effort cost as plain quadratics
    guess_model: str = "auto"  # "twin", "plant", or "auto": the twin for 2 links only

    def seed_iterations_for(self, n_links: int) -> int:
        """IPOPT's cap per seed. Measured on the default problems: feasible 2-link seeds
        converge in at most 55 iterations, 3-link ones in up to 87; the cap ends the others."""
        if self.seed_max_iterations is not None:
            return self.seed_max_iterations
        return 60 if n_links == 2 else 100

    def model_for(self, n_links: int) -> str:
        """Where seeds and refinements run. The twin's symbolic 3-link dynamics are larger
        than the plant's autodiff (measured per collocation constraint: 2 links 0.07 ms on
        the twin against 0.39 ms on the plant; 3 links 0.86 ms against 0.60 ms)."""
        if self.guess_model == "auto":
            return "twin" if n_links == 2 else "plant"
        if self.guess_model not in ("twin", "plant"):
            raise ProblemError(f"guess_model must be auto, twin or plant, got {self.guess_model!r}")
        return self.guess_model


DEFAULT_STRATEGY = Strategy()
"""The package's staged strategy with its default settings."""

PLAIN = Strategy(use_seed=False, quadratic_cost=False)
"""No strategy: stock ``DirectCollocation`` (its own ``AddRunningCost``), one solve at the
requested knots from the straight-line guess."""


def _knot_schedule(seed_knots: int, knots: int) -> list[int]:
    """seed, 2*seed-1, ... while below knots, then knots."""
    stages, k = [], seed_knots
    while k < knots:
        stages.append(k)
        k = 2 * k - 1
    return stages + [knots]


class _Planner:
    """Holds the plant for one planning call (no state survives the call)."""

    def __init__(self, problem: SwingUpProblem, strategy: Strategy,
                 progress: Callable[[str], None] | None):
        self.problem = problem
        self.quadratic_cost = strategy.quadratic_cost
        plant = load_acrobot(params=problem.params).plant
        twin = make_twin(problem.params)
        self.systems = {
            "plant": (plant, plant.CreateDefaultContext(),
                      plant.get_actuation_input_port().get_index()),
            "twin": (twin, twin.CreateDefaultContext(), twin.get_input_port(0).get_index()),
        }
        self.progress = progress
        self.stages: list[StageReport] = []

    def say(self, message: str) -> None:
        if self.progress is not None:
            self.progress(message)

    def solve(self, knots, solver, x_guess, u_guess, stage, max_iterations, tolerance,
              model: str = "plant"):
        dircol, prog = _build(self.problem, knots, *self.systems[model], self.quadratic_cost)
        dircol.SetInitialTrajectory(u_guess if u_guess is not None else PiecewisePolynomial(),
                                    x_guess)
        start = time.perf_counter()
        if self.progress is not None:  # a Python call per evaluation: only when someone listens
            self._add_heartbeat(prog, f"{stage}: {knots} knots, {solver}", start)
        out = solve_program(prog, solver, max_iterations=max_iterations, tolerance=tolerance)
        wall = time.perf_counter() - start
        if out.success and not np.all(np.isfinite(out.result.GetSolution())):
            out = replace(out, success=False, status=f"{out.status} (non-finite solution)")
        cost = float(out.result.get_optimal_cost())
        report = StageReport(stage, knots, solver, model, out.success, out.status, cost, wall,
                             out.iterations)
        self.stages.append(report)
        self.say(f"{stage}: {knots} knots, {solver} on the {model}: {out.status}, "
                 f"cost {cost:.4g}, {wall:.2f} s")
        return dircol, out, report

    def _add_heartbeat(self, prog, label: str, start: float, every_s: float = 2.0) -> None:
        """Report a long solve's progress: evaluations so far, every ``every_s`` seconds."""
        state = {"calls": 0, "last": start}

        def beat(_z):
            state["calls"] += 1
            now = time.perf_counter()
            if now - state["last"] >= every_s:
                state["last"] = now
                self.say(f"{label}: running, {state['calls']} evaluations, {now - start:.0f} s")

        prog.AddVisualizationCallback(beat, prog.decision_variables())


def plan_swingup(
    problem: SwingUpProblem,
    *,
    solver: str = "auto",
    strategy: Strategy = DEFAULT_STRATEGY,
    progress: Callable[[str], None] | None = None,
) -> SwingUpResult:
    """Plan the swing-up. Never raises on a failed solve: the result says so.

    Raises:
        SolverUnavailableError: ``solver`` is unknown or not available.
    """
    name = resolve_solver(solver)
    planner = _Planner(problem, strategy, progress)
    start = time.perf_counter()
    if not strategy.use_seed:
        x_line = seed_guesses(problem, problem.knots, 1)[0]
        dircol, out, _ = planner.solve(problem.knots, name, x_line, None, "plain",
                                       strategy.max_iterations, strategy.tolerance)
        seed_solver = name
    else:
        have = available_solvers()
        seed_solver = "ipopt" if "ipopt" in have else name
        refiner = "snopt" if "snopt" in have else name
        dircol, out = _seeded(planner, name, seed_solver, refiner, strategy)
    wall = time.perf_counter() - start
    return _result(problem, name, seed_solver, dircol, out, wall, tuple(planner.stages))


def _seeded(planner: _Planner, name: str, seeder: str, refiner: str, strategy: Strategy):
    """Multi-start at the seed grid, refine (with ``refiner``), final solve with ``name``."""
    problem = planner.problem
    guess_model = strategy.model_for(problem.params.n_links)
    seed_knots = min(strategy.seed_knots, problem.knots)
    seeds = []
    guesses = seed_guesses(problem, seed_knots, strategy.seed_starts, strategy.seed)
    for j, x_guess in enumerate(guesses):
        dircol, out, report = planner.solve(
            seed_knots, seeder, x_guess, None, f"seed {j + 1}/{len(guesses)}",
            strategy.seed_iterations_for(problem.params.n_links), strategy.seed_tolerance,
            model=guess_model,
        )
        if out.success:
            seeds.append((report.cost, j, dircol.ReconstructStateTrajectory(out.result),
                          dircol.ReconstructInputTrajectory(out.result)))
    seeds.sort(key=lambda s: (s[0], s[1]))
    last = (dircol, out)
    refine = _knot_schedule(seed_knots, problem.knots)[1:]
    if guess_model == "plant":
        refine = refine[:-1]  # the final stage solves that grid on the plant anyway
    elif not refine:
        # Polish the coarse seed on the twin at the final grid first: from a seed converged
        # only to the seed tolerance, SNOPT on the plant can stall (INFO 41).
        refine = [problem.knots]
    schedule = [(k, refiner, "refine", guess_model, strategy.refine_max_iterations)
                for k in refine]
    schedule.append((problem.knots, name, "final", "plant", strategy.max_iterations))
    for _cost, _j, x_traj, u_traj in seeds:
        for knots, solver, stage, model, iterations in schedule:
            dircol, out, _ = planner.solve(knots, solver, x_traj, u_traj, stage, iterations,
                                           strategy.tolerance, model=model)
            last = (dircol, out)
            if not out.success:
                break
            x_traj = dircol.ReconstructStateTrajectory(out.result)
            u_traj = dircol.ReconstructInputTrajectory(out.result)
        else:
            return dircol, out
    return last


def dynamics_residuals(params: AcrobotParams, x_traj, u_traj, t_knots, fractions) -> np.ndarray:
    """max_i |xdot_interp - f(x_interp, u)| at ``t_k + fraction * h_k`` for each segment."""
    worst = []
    for t0, t1 in zip(t_knots[:-1], t_knots[1:], strict=True):
        for f in fractions:
            t = t0 + f * (t1 - t0)
            x = x_traj.value(t).ravel()
            xdot = x_traj.EvalDerivative(t, 1).ravel()
            worst.append(np.max(np.abs(xdot - eq.dynamics(params, x, u_traj.value(t).ravel()))))
    return np.array(worst)


def knot_integration_errors(params: AcrobotParams, t, x, u, substeps: int = 20) -> np.ndarray:
    """Per segment: max |RK4(x_k -> t_k+1) - x_k+1| with first-order-hold torques.

    Integrates the hand-derived f from each knot to the next with ``substeps``
    RK4 steps, independent of Drake: how well the saved knots obey the dynamics.
    """
    errors = np.empty(len(t) - 1)
    for k in range(len(t) - 1):
        t0, t1 = t[k], t[k + 1]

        def f(tau, xi, k=k, t0=t0, t1=t1):
            s = (tau - t0) / (t1 - t0)
            return eq.dynamics(params, xi, (1 - s) * u[k] + s * u[k + 1])

        xs = integrate_rk4(f, x[k], np.linspace(t0, t1, substeps + 1))
        errors[k] = np.max(np.abs(xs[-1] - x[k + 1]))
    return errors


def _result(problem, name, seed_solver, dircol, out, wall, stages) -> SwingUpResult:
    res = out.result
    p = problem.params
    t = dircol.GetSampleTimes(res)
    x = dircol.GetStateSamples(res).T
    u = dircol.GetInputSamples(res).T
    finite = bool(np.all(np.isfinite(t)) and np.all(np.isfinite(x)) and np.all(np.isfinite(u)))
    if finite:
        x_traj = dircol.ReconstructStateTrajectory(res)
        u_traj = dircol.ReconstructInputTrajectory(res)
    else:  # e.g. NLopt ending on NaN: the plant refuses to evaluate it; keep the raw samples
        x_traj = u_traj = PiecewisePolynomial()
    boundary = max(np.max(np.abs(x[0] - problem.x_start)), np.max(np.abs(x[-1] - problem.x_goal)))
    violation = 0.0
    if p.torque_limit is not None:
        violation = float(max(0.0, np.max(np.abs(u)) - p.torque_limit))
    if finite:
        mid = dynamics_residuals(p, x_traj, u_traj, t, (0.5,))
        every = dynamics_residuals(p, x_traj, u_traj, t, (0.25, 0.5, 0.75))
        segments = knot_integration_errors(p, t, x, u)
    else:
        mid = every = segments = np.array([np.inf])
    success = out.success and finite
    return SwingUpResult(
        problem=problem, solver=name, seed_solver=seed_solver, success=success,
        status=out.status if finite else f"{out.status} (non-finite solution)",
        cost=float(res.get_optimal_cost()) if finite else float("nan"),
        duration_s=float(t[-1] - t[0]),
        solve_time_s=wall, iterations=out.iterations, t=t, x=x, u=u, x_trajectory=x_traj,
        u_trajectory=u_traj, boundary_error=float(boundary), torque_violation=violation,
        dynamics_error_midpoint=float(np.max(mid)), dynamics_error_max=float(np.max(every)),
        knot_integration_error=float(np.max(segments)),
        knot_integration_error_median=float(np.median(segments)), stages=stages,
    )
