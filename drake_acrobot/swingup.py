"""Minimum-effort swing-up by Drake's ``DirectCollocation`` on the URDF plant.

Problem: from hanging at rest (``x = 0``) to upright at rest (``q1 = pi``, the
other angles 0 or, with ``goal_turns``, whole revolutions, ``v = 0``), minimizing
``integral u^T u dt`` (N^2 m^2 s) plus an optional ``duration_weight * T``, with
``|u_i| <= torque_limit`` (N*m) on every actuated joint and optional bounds on angles (rad)
and speeds (rad/s).

:func:`plan_swingup` solves it with the staged strategy of
:mod:`drake_acrobot.strategy` (multi-start paths in NumPy, then a final solve by the
chosen solver on the plant) and measures the answer: boundary error, torque-limit
violation, collocation residuals between knots and independent integration of every
segment. Every solve's status is kept; a failed plan is reported as failed.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from .accuracy import dynamics_residuals, effort_integral, knot_integration_errors
from .dircol import solve_on_plant
from .errors import ProblemError
from .least_effort import LeastEffort, least_effort
from .params import AcrobotParams, hanging_state, upright_state
from .solvers import available_solvers, resolve_solver
from .stages import Refine, StageReport, Start, work_of
from .strategy import (  # noqa: F401 - re-exported for the swing-up's users
    DEFAULT_STRATEGY,
    PLAIN,
    QUICK,
    Candidate,
    SearchResult,
    Strategy,
    _complete,
    distinct,
    initial_guess,
    run_path,
    run_tasks,
    search,
    seed_guesses,
    worker_pool,
)

__all__ = [
    "DEFAULT_STRATEGY", "PLAIN", "QUICK", "StageReport", "Strategy", "SwingUpProblem",
    "SwingUpResult",
    "default_duration", "default_knots", "dynamics_residuals", "effort_integral", "goal_choices",
    "goal_label", "knot_integration_errors", "plan_cheapest_goal", "plan_swingup",
    "seed_guesses",
]

DEFAULT_DURATION = 4.0  # s, for the note's chains (1 m links)
MAX_KNOTS = 401
"""Most knots a swing-up may have (more take minutes per solve and gain nothing measurable)."""
MAX_DURATION = 60.0  # s, the longest swing-up (fixed, or a free one's bounds)
MAX_ANGLE_BOUND = 100.0  # rad
MAX_SPEED_BOUND = 1e4  # rad/s
MAX_GOAL_TURNS = 3
"""Most whole revolutions an elbow's goal angle may take (:attr:`SwingUpProblem.goal_turns`)."""
GOAL_SEARCH_TURNS = (-1, 0, 1)
"""The elbow revolutions :func:`plan_cheapest_goal` tries by default."""


KNOTS_PER_SECOND = {2: 12, 3: 20}  # by link count; 20 for more than 3 links


def default_knots(params: AcrobotParams, duration: float = DEFAULT_DURATION) -> int:
    """Knots for a swing-up of ``duration`` s (a free one's longest): ``KNOTS_PER_SECOND`` of
    the note's time scale (12 for 2 links, 20 for more), plus one (49 and 81 knots for 4 s of
    1 m links, 73 for the 2-link at 6 s; a chain of shorter links, with its shorter default
    duration, gets as many). Measured with the default mesh tolerance (docs/benchmarks.md):
    on 41 knots the cheapest 2-link optima at 4 s and 6 s do not all come within 0.01 (their
    elbow turns a revolution fast); on 41 knots none of six 3-link plans does, on 81 all do."""
    per = KNOTS_PER_SECOND.get(params.n_links, 20)
    scaled = duration / default_duration(params) * DEFAULT_DURATION
    return min(MAX_KNOTS, max(11, round(per * scaled) + 1))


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
        knots: collocation knots (3 to 401); None: :func:`default_knots` (49 for 2 links, 81
            for more, at 4 s of 1 m links; in proportion to the duration).
        duration: fixed duration T; None: free T in [min_duration, max_duration] if both are
            given, else :func:`default_duration` (4 s for the note's chains).
        min_duration, max_duration: bounds on a free T.
        duration_weight: cost per second of T (only meaningful for a free T).
        angle_bound: |q_i| <= angle_bound for i >= 2 (elbows), or None.
        speed_bound: |v_i| <= speed_bound for all i, or None.
        goal_turns: the goal's elbow angles in whole revolutions, one per elbow (joints 2..n):
            ``q_i = 2 pi goal_turns[i - 2]`` at the goal, every one the same upright pose for
            continuous joints; empty (the default) means all 0, the note's goal (and is
            stored as one 0 per elbow). An elbow that
            ends a revolution round can be much cheaper (:func:`plan_cheapest_goal`).
    """

    params: AcrobotParams
    knots: int | None = None
    duration: float | None = None
    min_duration: float | None = None
    max_duration: float | None = None
    duration_weight: float = 0.0
    angle_bound: float | None = None
    speed_bound: float | None = None
    goal_turns: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if self.params.n_inputs == 0:
            raise ProblemError("the chain has no actuated joint, so nothing can swing it up; "
                               "give it one (actuated_joints, or --actuated)")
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
        if self.knots is None:
            longest = self.duration if self.duration is not None else self.max_duration
            object.__setattr__(self, "knots", default_knots(self.params, longest))
        if isinstance(self.knots, bool) or not isinstance(self.knots, int) or not \
                3 <= self.knots <= MAX_KNOTS:
            raise ProblemError(f"knots must be an integer from 3 to {MAX_KNOTS}, "
                               f"got {self.knots!r}")
        if not isinstance(self.duration_weight, int | float) or \
                not math.isfinite(self.duration_weight) or self.duration_weight < 0:
            raise ProblemError(f"duration_weight must be >= 0, got {self.duration_weight!r}")
        if self.duration_weight and self.duration is not None:
            raise ProblemError("duration_weight prices a free duration; with a fixed duration it "
                               "would only add a constant to the cost")
        for name, most in (("angle_bound", MAX_ANGLE_BOUND), ("speed_bound", MAX_SPEED_BOUND)):
            if getattr(self, name) is not None:
                _positive(name, getattr(self, name), most)
        _check_goal_turns(self.goal_turns, self.params.n_links, self.angle_bound)
        object.__setattr__(self, "goal_turns", tuple(int(k) for k in self.goal_turns)
                           or (0,) * (self.params.n_links - 1))  # always one per elbow

    @property
    def x_start(self) -> np.ndarray:
        """Hanging at rest: x = 0."""
        return hanging_state(self.params)

    @property
    def x_goal(self) -> np.ndarray:
        """Upright at rest: q1 = pi, the elbows at ``2 pi goal_turns`` (0 by default),
        v = 0."""
        x = upright_state(self.params)
        x[1:self.params.n_links] += 2 * np.pi * np.asarray(self.goal_turns, dtype=float)
        return x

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
            "goal_turns": list(self.goal_turns),
            "x_start": self.x_start.tolist(),
            "x_goal": self.x_goal.tolist(),
        }


def _check_goal_turns(turns, n_links: int, angle_bound: float | None) -> None:
    """``goal_turns``: empty, or one whole number of revolutions per elbow, each within
    ``MAX_GOAL_TURNS`` and, with an angle bound, within it."""
    if not isinstance(turns, tuple | list):
        raise ProblemError(f"goal_turns must be a tuple of whole revolutions, one per elbow, "
                           f"got {turns!r}")
    if not turns:
        return
    if len(turns) != n_links - 1:
        raise ProblemError(f"goal_turns needs {n_links - 1} value(s), one per elbow of the "
                           f"{n_links}-link chain, got {len(turns)}")
    for i, k in enumerate(turns, start=2):
        if not _whole(k) or abs(k) > MAX_GOAL_TURNS:
            raise ProblemError(f"goal_turns: q{i}'s must be a whole number of revolutions from "
                               f"{-MAX_GOAL_TURNS} to {MAX_GOAL_TURNS}, got {k!r}")
        if angle_bound is not None and 2 * np.pi * abs(k) > angle_bound:
            raise ProblemError(f"goal_turns: q{i}'s goal {2 * np.pi * k:.4g} rad lies outside "
                               f"angle_bound {angle_bound:g} rad")


def _whole(k) -> bool:
    """Whether ``k`` is a whole number of revolutions (an integer, not a bool)."""
    return isinstance(k, int | np.integer) and not isinstance(k, bool)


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
    ``optima`` lists the distinct optima the search found, cheapest first (cost and exact
    effort after the mesh, worst segment error, cost on the uniform grid before it, the start
    or retiming that found it; ``chosen`` marks the plan's), so that a user sees the
    landscape; ``notes`` say what the plan's figures alone do not (e.g.
    a free duration that ended on one of its bounds, or how many rounds a time budget ran);
    ``strategy`` is the strategy as run (:meth:`Strategy.describe`); ``work`` what the search
    cost (:func:`~drake_acrobot.stages.work_of` of ``stages``; for a goal search, every goal's
    added up, as its ``solve_time_s`` is the whole search's). ``least_effort``: where no start
    completed on a chain with effort limits (or the plan comes from the swing-up found there:
    ``Strategy.least_effort_beyond``), the least factor on them found for a swing-up
    (:class:`~drake_acrobot.least_effort.LeastEffort`; None otherwise), which ``status`` or
    ``notes`` state.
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
    optima: tuple[dict, ...] = ()
    notes: tuple[str, ...] = ()
    strategy: str = ""
    work: dict = field(default_factory=dict)
    least_effort: LeastEffort | None = None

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
        """The exact integral of u^T u over the first-order-hold input, N^2 m^2 s (``cost``, the
        objective, adds ``duration_weight * T`` for a free duration; a plain
        ``DirectCollocation``'s is the trapezoid rule of it)."""
        return effort_integral(self.t, self.u)




def plan_swingup(
    problem: SwingUpProblem,
    *,
    solver: str = "auto",
    strategy: Strategy = DEFAULT_STRATEGY,
    progress: Callable[[str], None] | None = None,
    executor: Executor | None = None,
) -> SwingUpResult:
    """Plan the swing-up. Never raises on a failed solve: the result says so.

    ``progress`` (optional) receives one line per solver call, and a heartbeat every 2 s
    inside a long solve on the plant. ``executor`` (optional) runs the strategy's independent
    tasks (any ``concurrent.futures.Executor``, e.g. a Dask client's ``get_executor()``); by
    default a process pool of ``strategy.workers`` processes.

    Raises:
        SolverUnavailableError: ``solver`` is unknown or not available.
    """
    name = resolve_solver(solver)
    start = time.perf_counter()
    least = None  # the least effort limits found, where no start completes
    if not strategy.use_seed:
        guess = initial_guess(problem, Start(0), problem.knots)
        solution = solve_on_plant(problem, name, guess, None, stage="plain", warm_start=False,
                                  max_iterations=strategy.max_iterations,
                                  tolerance=strategy.tolerance,
                                  quadratic_cost=strategy.quadratic_cost, progress=progress)
        if progress is not None:
            progress(solution.report.describe())
        answer = replace(_answer(solution.report), trajectories=solution.trajectories)
        stages, optima, seed_solver = (solution.report,), (), name
        tolerance, notes = None, ()
        described = "one solve by DirectCollocation on the plant from the straight line"
    else:
        have = available_solvers()
        seed_solver = "ipopt" if "ipopt" in have else name
        refiner = strategy.refiner_for(problem, have, name)
        if seed_solver != "ipopt":
            strategy = replace(strategy, path=tuple(
                replace(s, solver=seed_solver) if i == 0 else s
                for i, s in enumerate(strategy.search_path(problem))))
        described = strategy.describe(problem)
        if progress is not None:
            progress(f"strategy: {described}")
        given = problem
        with worker_pool(strategy, executor) as pool:
            problem, answer, stages, optima, notes, passed, missed, rounds = _searched(
                problem, strategy, name, refiner, pool, progress)
        if not answer.success and (missed or not optima):
            # knots that missed the model even meshed: a swing-up may need finer ones
            looked = _finer(problem) if missed else problem
            problem, answer, stages, optima, notes, least = _least_effort_route(
                problem, looked, strategy, seed_solver, name, refiner, answer, stages, optima,
                notes, executor, progress)
        elif answer.success and _passed_no_trajectory(strategy, passed):
            problem, answer, stages, optima, notes, least = _cheaper_of_least_effort(
                given, problem, strategy, seed_solver, name, refiner, answer, stages, optima,
                notes, passed, executor, progress)
        tolerance = strategy.mesh_tolerance
        notes += () if strategy.budget_s is None else (
            f"the time budget of {strategy.budget_s:g} s ran {rounds} round(s) of "
            f"new starts and hops: on another machine or under another load, another number "
            f"of rounds may fit and the plan may differ",)
    wall = time.perf_counter() - start
    return replace(_result(problem, name, seed_solver, answer, wall, stages, tolerance, optima,
                           notes=notes, strategy=described), least_effort=least)


def _searched(problem, strategy, name, refiner, pool, progress):
    """The search and its polish (:func:`_polish`), the plan judged by
    ``Strategy.reject_miss`` (:func:`_rejected`), once per :meth:`Strategy.hold_variants`;
    of two, the cheaper plan (:func:`_cheaper_hold`). Returns (the problem planned, answer,
    every report, the optima, notes, the worst miss passed (see :func:`_polish`), whether
    the plan was rejected, the time budget's rounds)."""
    outcomes = []
    for variant in strategy.hold_variants(problem):
        found = search(problem, variant, refiner, pool, progress)
        planned, answer, *rest, passed = _polish(problem, variant, name, refiner, found,
                                                 progress)
        answer, missed = _rejected(planned, variant, answer)
        outcomes.append((planned, answer, *rest, passed, missed, found.budget_rounds))
    return outcomes[0] if len(outcomes) == 1 else _cheaper_hold(strategy, *outcomes)


def _cheaper_hold(strategy, free, held):
    """``Strategy.hold_longest`` "both": of the plan whose longest starts went free
    throughout and the one whose held their duration until their last stage, the cheaper
    successful one, one whose knots meet the mesh tolerance before one whose miss it (the
    first where neither succeeded); both searches' reports and optima (the held one's
    ``found_by`` says so), the other's optima not chosen."""
    def rank(outcome) -> tuple:
        planned, answer = outcome[:2]
        meets = strategy.mesh_tolerance is None or _obeys(planned, answer, strategy)
        return (not meets, answer.cost)

    wins = [o for o in (free, held) if o[1].success]
    kept = min(wins, key=rank) if wins else free
    optima = sorted((dict(o, chosen=o.get("chosen", False) and outcome is kept,
                          found_by=o["found_by"] + (", longest T held" if outcome is held
                                                    else ""))
                     for outcome in (free, held) for o in outcome[3]),
                    key=lambda o: o["cost"])
    planned = [f"{o[1].cost:.6g}" if o[1].success else "nothing" for o in (free, held)]
    note = (f"the search ran twice (Strategy.hold_longest 'both'): with the duration free "
            f"throughout it planned {planned[0]}, with the longest starts held at "
            f"{kept[0].max_duration:g} s until their last stage {planned[1]}; the "
            f"{'free' if kept is free else 'held'} search's plan is kept")
    return (kept[0], kept[1], free[2] + held[2], tuple(optima), (*kept[4], note), *kept[5:7],
            free[7] + held[7])


def _least_effort_route(problem, looked, strategy, seed_solver, name, refiner, answer,
                        stages, optima, notes, executor, progress):
    """A failed plan's way on: the least effort limits looked for on ``looked``'s grid and,
    where within the limits, the swing-up found there re-solved and polished
    (:func:`_from_least_effort`), checked against the model again. Returns (the problem
    planned, answer, every report, optima, notes, the LeastEffort found or None)."""
    with worker_pool(strategy, executor) as pool:
        answer, stages, least = _least_effort(looked, strategy, seed_solver, answer, stages,
                                               pool, progress)
    if least is not None and least.scale <= 1.0:
        problem, answer, stages, optima, notes = _from_least_effort(
            problem, looked, strategy, name, refiner, least, answer, stages, progress)
        answer, _ = _rejected(problem, strategy, answer)
    return problem, answer, stages, optima, notes, least


def _passed_no_trajectory(strategy, passed: float | None) -> bool:
    """Whether ``Strategy.least_effort_beyond`` applies: the plan came from beyond cheaper
    optima whose closest still missed the model by ``passed`` (rad, rad/s), over
    ``Strategy.reject_miss``: without ``polish_beyond`` the plan would have been rejected
    and gone to the least effort limits."""
    bound, limit = strategy.reject_miss, strategy.mesh_tolerance
    return (strategy.least_effort_beyond and passed is not None and bound is not None
            and limit is not None and passed > bound)


def _cheaper_of_least_effort(given, problem, strategy, seed_solver, name, refiner, answer,
                             stages, optima, notes, passed, executor, progress):
    """``Strategy.least_effort_beyond``: the least effort route (on four times ``given``'s
    segments, as after a rejection) beside the plan from beyond; the cheaper successful
    plan whose knots obey the model is kept, both routes' optima and solver calls are
    reported. Returns what :func:`_least_effort_route` does (``least`` None where the plan
    from beyond is kept)."""
    failed = replace(answer, success=False, status=(
        f"the optima ranked cheaper than the plan ({answer.cost:.6g}) miss the model by "
        f"{passed:.3g} (rad, rad/s) at best"))
    other, found, reports, more, said, least = _least_effort_route(
        given, _finer(given), strategy, seed_solver, name, refiner, failed, stages, (), (),
        executor, progress)
    cleared = tuple(dict(o, chosen=False) for o in optima)
    if found.success and found.cost < answer.cost and _obeys(other, found, strategy):
        note = (f"the plan from beyond ({answer.cost:.6g}, Strategy.polish_beyond) passed "
                f"cheaper optima missing the model by {passed:.3g}; the least effort route "
                f"planned {found.cost:.6g}, kept (Strategy.least_effort_beyond)")
        return other, found, reports, cleared + tuple(more), (*said, note), least
    outcome = f"planned {found.cost:.6g}" if found.success else "planned nothing"
    note = (f"the plan passed cheaper optima missing the model by {passed:.3g} "
            f"(Strategy.polish_beyond); the least effort route {outcome}, so the plan from "
            f"beyond is kept (Strategy.least_effort_beyond)")
    return problem, answer, reports, tuple(optima) + tuple(
        dict(o, chosen=False) for o in more), (*notes, note), None


def _obeys(problem, answer: _Answer, strategy) -> bool:
    """Whether every segment of an answer's knots, integrated on its own, lands within
    ``Strategy.mesh_tolerance`` of the next knot."""
    return bool(np.max(_segment_errors(problem, answer)) <= strategy.mesh_tolerance)


def _rejected(problem, strategy, answer: _Answer) -> tuple[_Answer, bool]:
    """``Strategy.reject_miss``: a planned answer whose worst segment, integrated on its own,
    misses its next knot by more than that (where a mesh tolerance was asked) as a failure
    whose status says by how much (the notes say which grids were tried). Returns (the
    answer, whether it was rejected); the answer keeps the errors measured."""
    bound, tolerance = strategy.reject_miss, strategy.mesh_tolerance
    if not answer.success or bound is None or tolerance is None:
        return answer, False
    errors = _segment_errors(problem, answer)
    answer = replace(answer, segment_errors=errors)
    worst = float(np.max(errors))
    if not worst > bound:
        return answer, False
    status = (f"no swing-up whose knots obey the model was found: segment "
              f"{int(np.argmax(errors)) + 1} of the best plan's {len(errors)}, integrated on "
              f"its own, misses its next knot by {worst:.3g} (rad, rad/s; Strategy.reject_miss "
              f"{bound:g}, mesh tolerance {tolerance:g}), so its knots are no trajectory of "
              f"the model (the problem may be infeasible: more knots, a longer duration or "
              f"larger effort limits may help)")
    return replace(answer, success=False, status=status), True


def _finer(problem: SwingUpProblem) -> SwingUpProblem:
    """``problem`` on four times the segments (at most ``MAX_KNOTS`` knots): where the best
    plan's knots missed the model on its own and twice its segments (``Strategy.densify``),
    the least effort limits are looked for there (measured, docs/benchmarks.md, stop 41:
    random acrobot 5, whose 49 knots miss by 6.3 rad, has a swing-up within its limits on
    193, found from them: 0.93 times its limits, then planned at 77.89)."""
    return replace(problem, knots=max(problem.knots, min(4 * problem.knots - 3, MAX_KNOTS)))


def _least_effort(problem, strategy, solver, answer, stages, pool, progress):
    """A failed search's answer with the least effort limits found (from the rounds of
    ``Strategy.least_effort_rounds`` until one finds them within the limits; the tasks on
    ``pool``) in its status: (answer, stages with its solver calls, LeastEffort (its
    reports every round's) or None)."""
    if not problem.params.limited:
        return answer, stages, None
    found, reports, tried = None, [], 0
    for starts in strategy.least_effort_rounds(problem):
        if found is not None and found.scale <= 1.0:
            break
        tried += len(starts)
        least = least_effort(problem, starts=starts, seed=strategy.seed, solver=solver,
                             tolerance=strategy.seed_tolerance,
                             accuracy=strategy.mesh_tolerance, max_knots=MAX_KNOTS,
                             collocation=strategy.collocation, executor=pool,
                             progress=progress)
        if least is not None:
            reports.extend(least.reports)
            found = least if found is None or least.scale < found.scale else found
    if not tried:
        return answer, stages, None
    if found is None:
        said = (f"; no swing-up was found with any effort limits either (least-effort "
                f"solves from {tried} starts)")
        return replace(answer, status=answer.status + said), stages, None
    if len(reports) > len(found.reports):  # another round's solves too
        found = replace(found, reports=tuple(reports))
    return (replace(answer, status=f"{answer.status}; {found.describe(problem)}"),
            (*stages, *reports), found)


def _from_least_effort(problem, looked, strategy, name, refiner, least, failed, stages,
                       progress):
    """Where a swing-up within the effort limits was found by :func:`_least_effort` on the
    grid of ``looked`` (``problem``'s, or :func:`_finer`): it, re-solved for least effort at
    the limits on that grid and ranked, is the one optimum :func:`_polish` gets. Returns what
    ``_polish`` does (``problem`` and the ``failed`` answer where the re-solve fails)."""
    origin = Candidate(f"least effort limits x{least.scale:.3g}, {least.start}", 0, ())
    reports = list(stages)
    result = _run(looked, origin, (Refine(looked.knots), *strategy.rank_path()), strategy,
                  refiner, name, reports, progress, least.samples)
    if not _complete(result, looked.knots):
        status = (f"{failed.status}; re-solving that swing-up for least effort at the limits "
                  f"failed: {result[-1].describe()}")
        return problem, replace(failed, status=status), tuple(reports), (), ()
    found = SearchResult(tuple(reports), (replace(origin, reports=result),))
    problem, answer, reports, optima, notes, _ = _polish(looked, strategy, name, refiner,
                                                         found, progress)
    said = (f"the search found no plan; the plan is re-solved on {problem.knots} knots from "
            f"a swing-up found within {least.scale:.3g} times the effort limits "
            f"(Strategy.least_effort_starts)")
    return problem, answer, reports, optima, (said, *notes)


def goal_choices(problem: SwingUpProblem,
                 turns: Sequence[int] = GOAL_SEARCH_TURNS) -> list[SwingUpProblem]:
    """``problem`` once per goal whose elbows each take one of ``turns`` whole revolutions
    (every combination, the fewest revolutions first), those the angle bound allows. Only
    ``q1 = pi``: the chains are mirror-symmetric (``q -> -q``, ``u -> -u``), so ``q1 = -pi``
    with every elbow's turns negated is the mirror image of a plan here, at the same cost."""
    turns = tuple(turns)
    if not turns or not all(_whole(k) for k in turns):
        raise ProblemError(f"goal turns must be whole revolutions, got {turns!r}")
    elbows = problem.params.n_links - 1
    combos = sorted(set(itertools.product(sorted(set(turns)), repeat=elbows)),
                    key=lambda c: (sum(abs(k) for k in c), [abs(k) for k in c], c))
    bound = problem.angle_bound
    allowed = [c for c in combos
               if bound is None or all(2 * np.pi * abs(k) <= bound for k in c)]
    if not allowed:
        raise ProblemError(f"no goal with elbow turns {turns} lies within angle_bound "
                           f"{bound:g} rad")
    return [replace(problem, goal_turns=c) for c in allowed]


def goal_label(problem: SwingUpProblem) -> str:
    """The goal's elbow angles, e.g. ``q2 = -2 pi``, ``q2 = 0, q3 = 2 pi``."""
    turns = problem.goal_turns
    words = {0: "0", 1: "2 pi", -1: "-2 pi"}
    return ", ".join(f"q{i} = {words.get(k, f'{2 * k} pi')}" for i, k in enumerate(turns, 2))


def plan_cheapest_goal(
    problem: SwingUpProblem,
    *,
    turns: Sequence[int] = GOAL_SEARCH_TURNS,
    solver: str = "auto",
    strategy: Strategy = DEFAULT_STRATEGY,
    progress: Callable[[str], None] | None = None,
    executor: Executor | None = None,
) -> SwingUpResult:
    """Plan the swing-up to every goal of :func:`goal_choices` (each the same upright pose
    for continuous joints) and return the cheapest plan: the cheapest whose knots meet their
    tolerance, else the cheapest that succeeded, else the first goal's failure. Its
    ``problem`` is the goal it takes, ``solve_time_s`` the whole search's, and a note lists
    every goal's cost. Measured (docs/benchmarks.md, stop 35): 2 links, 4 s, the elbow
    ending a revolution round costs 48.43 where the note's goal costs 53.99."""
    begin = time.perf_counter()
    goals = goal_choices(problem, turns)
    plans = []
    for k, goal in enumerate(goals, start=1):
        if progress is not None:
            progress(f"goal {k} of {len(goals)}: {goal_label(goal)}")
        plans.append(plan_swingup(goal, solver=solver, strategy=strategy, progress=progress,
                                  executor=executor))
    order = sorted(range(len(plans)), key=lambda i: (
        not plans[i].success, plans[i].knots_meet_tolerance is False,
        plans[i].cost if math.isfinite(plans[i].cost) else math.inf, i))
    best = plans[order[0]]
    costs = "; ".join(_goal_outcome(p) + (" (chosen)" if p is best else "") for p in plans)
    note = f"goal search over {len(plans)} goal(s) of elbow turns {tuple(turns)}: {costs}"
    work = {key: sum(p.work[key] for p in plans) for key in best.work}
    return replace(best, solve_time_s=time.perf_counter() - begin, notes=(*best.notes, note),
                   work=work)


def _goal_outcome(plan: SwingUpResult) -> str:
    """One goal's entry in :func:`plan_cheapest_goal`'s note: its goal and cost."""
    if not plan.success:
        return f"{goal_label(plan.problem)}: no plan"
    miss = " (knots miss their tolerance)" if plan.knots_meet_tolerance is False else ""
    return f"{goal_label(plan.problem)}: {plan.cost:.4g}{miss}"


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
    segment_errors: np.ndarray | None = None  # once measured: :func:`_segment_errors`


def _segment_errors(problem, answer: _Answer) -> np.ndarray:
    """Each segment of the answer's knots integrated on its own: how far it lands from the
    next knot (rad, rad/s); measured once per answer (:func:`_rejected` keeps it)."""
    if answer.segment_errors is not None:
        return answer.segment_errors
    return knot_integration_errors(problem.params, answer.t, answer.x, answer.u)


def _answer(report: StageReport, status: str | None = None,
            success: bool | None = None) -> _Answer:
    """The answer a stage's knots give; :func:`_result` interpolates them (cubic Hermite with
    the model's slopes, first-order-hold inputs: the reconstruction ``DirectCollocation``
    uses)."""
    t, x, u = report.samples
    finite = all(np.all(np.isfinite(a)) for a in (t, x, u))
    return _Answer(t, x, u, None, report.success if success is None else success,
                   report.status if status is None else status,
                   report.cost if finite else float("nan"), report.iterations,
                   report.evaluations)


def _polish(problem, strategy, name, refiner, found, progress):
    """Step 3 of the strategy: the cheapest optima (by their cost after the ranking mesh) get
    the full mesh, up to ``Strategy.polish_candidates`` of them until one's knots meet the
    tolerance; where none's do, the same on twice the segments and, with
    ``Strategy.polish_beyond``, the next optima (:func:`_beyond`). The cheapest that meets it
    (else the one that came closest) is solved once more on the plant, the next if that
    fails. If no start completed, the furthest start is reported as failed.
    Returns (the problem planned, answer, every report, the optima found, notes, and where
    the plan comes from beyond the first polished optima, the worst segment error of the
    closest of those, else None)."""
    reports = list(found.reports)
    optima = distinct(found.candidates)
    summary = [_optimum(problem, c) for c in optima]
    mesh, final = strategy.polish_path()[:-1], strategy.polish_path()[-1:]

    def polish(k, c) -> tuple:
        return _polished(problem, strategy, name, refiner, mesh, k, c, reports, progress)

    polished = []  # (misses the tolerance, cost or worst error, order, candidate, reports)
    for k, c in enumerate(optima[: strategy.polish_candidates] if mesh else ()):
        polished.append(polish(k, c))
        if not polished[-1][0]:
            break
    notes, passed = (), None
    if polished and all(miss for miss, *_ in polished):
        problem, polished, notes, passed = _beyond(problem, strategy, name, refiner, optima,
                                                   summary, polished, polish, reports,
                                                   progress)
    rest = [(True, math.inf, k, c, ()) for k, c in enumerate(optima)
            if k not in {entry[2] for entry in polished}]
    for _, _, k, c, meshed in sorted(polished) + rest:
        samples = meshed[-1].samples if meshed else c.samples
        result = _run(problem, c, final, strategy, refiner, name, reports, progress, samples)
        if result[-1].success:
            summary[k]["chosen"] = True
            return problem, _answer(result[-1]), tuple(reports), tuple(summary), notes, passed
    if optima:
        return problem, _answer(result[-1]), tuple(reports), tuple(summary), notes, passed
    return problem, _failed(problem, reports), tuple(reports), tuple(summary), (), None


def _polished(problem, strategy, name, refiner, mesh, k, c, reports, progress) -> tuple:
    """Optimum ``k`` through the full mesh: its entry (misses the tolerance, cost or worst
    error, k, c, reports)."""
    result = _run(problem, c, mesh, strategy, refiner, name, reports, progress)
    meets = _meets_tolerance(result[-1])
    return (not meets, result[-1].cost if meets else _worst(problem, result[-1]), k, c, result)


def _beyond(problem, strategy, name, refiner, optima, summary, polished, polish, reports,
            progress):
    """Where none of the polished optima's knots meet the tolerance: they are densified
    (:func:`_densified`); with ``Strategy.polish_beyond``, while the cheapest plan met costs
    more than ``DENSE_TRUST`` times its cost after the ranking mesh (or none met), the next
    optima ranked cheaper than it whose ranking knots miss by at most
    ``Strategy.reject_miss`` are polished too (up to ``polish_candidates`` more), and
    densified where they miss. The plan is the cheapest that meets it on either grid; where
    none does, the closest of the first polished, as without them (so that
    ``Strategy.reject_miss`` judges the same knots). Returns (the problem planned, its
    polished entries, notes, and where the plan is an optimum beyond the first polished,
    the worst segment error of the closest of those, else None)."""
    every = strategy.polish_beyond
    first = {entry[2]: entry[1] for entry in polished}  # each one's worst segment error
    tried, dense = _densified(problem, strategy, name, refiner, polished, reports, progress,
                              every=every)
    met = []  # the polished beyond that meet the tolerance on the problem's knots
    if every:
        bound = math.inf if strategy.reject_miss is None else strategy.reject_miss
        done = {entry[2] for entry in polished}
        more = [k for k, _ in enumerate(optima)
                if k not in done and summary[k]["worst_segment_error"] <= bound]
        for k in more[: strategy.polish_candidates]:
            best = min(met + ([dense[1]] if dense else []), default=None)
            if best is not None and (_trusted(best) or optima[k].cost >= best[1]):
                break
            entry = polish(k, optima[k])
            if not entry[0]:  # a miss is no fallback: the plan, if none meets, as before
                polished.append(entry)
                met.append(entry)
                continue
            _, more_dense = _densified(problem, strategy, name, refiner, [entry], reports,
                                       progress, every=True)
            if more_dense is not None and (dense is None or more_dense[1] < dense[1]):
                dense = more_dense
    passed = min(first.values())
    if dense is not None and (not met or dense[1][1] < min(met)[1]):
        return dense[0], [dense[1]], (
            f"no optimum's knots came within the tolerance on the problem's {problem.knots} "
            f"knots{' at a lesser cost' if met else ''}; the plan is on {dense[0].knots}, "
            f"twice the segments (Strategy.densify)",), (
            None if dense[1][2] in first else passed)
    if met:
        return problem, polished, (
            f"the {strategy.polish_candidates} cheapest optima's knots missed the tolerance; "
            f"the plan is the cheapest of the next that meets it (Strategy.polish_beyond)",
        ), passed
    if tried:
        return problem, polished, (
            f"no optimum's knots came within the tolerance on the problem's {problem.knots} "
            f"knots, nor on {tried} (Strategy.densify): the plan is on {problem.knots} and "
            f"misses it",), None
    return problem, polished, (), None


def _trusted(entry) -> bool:
    """Whether a polished entry's cost is within ``DENSE_TRUST`` of its optimum's cost after
    the ranking mesh (what the ranking said of it held)."""
    return entry[1] <= DENSE_TRUST * entry[3].cost


def _run(problem, candidate, stages, strategy, refiner, name, reports, progress,
         samples=None):
    """``run_path`` of ``stages`` from a candidate's knots (or ``samples``), its reports added
    to ``reports`` and told to ``progress``."""
    begin = (candidate.samples if samples is None else samples, None, candidate.label)
    result = run_path(problem, begin, stages, strategy, refiner, name)
    reports.extend(result)
    if progress is not None:
        for report in result:
            progress(report.describe())
    return result


DENSE_TRUST = 1.5
"""A plan whose knots meet the tolerance only on twice the segments, at most this many times
its optimum's cost after the ranking mesh, kept what the ranking said of it: optima ranked
dearer are not densified too (``Strategy.polish_beyond``). Measured (docs/benchmarks.md, stop
55): random acrobot 17 with seed 3, whose optima ranked at 113.3 and 132.0 mesh to 476.7 and
405.6 on 97 knots (4.2 and 3.1 times), the one ranked at 202.6 to 204.8."""


def _densified(problem, strategy, name, refiner, polished, reports, progress,
               every: bool = False):
    """``Strategy.densify``: the polished optima, cheapest first, resampled onto twice the
    segments and meshed, until one's knots meet the tolerance; with ``every``, on while the
    cheapest that met it is not :func:`_trusted` and the next is ranked cheaper than it.
    Returns (the knots tried, or None where densify is off or they would exceed
    ``MAX_KNOTS``; (the problem on those knots, the cheapest entry that met it), or None where
    no optimum's knots meet it there either)."""
    knots = 2 * problem.knots - 1
    path = strategy.densify_path(knots)
    if not path or knots > MAX_KNOTS or not polished:
        return None, None
    dense, met = replace(problem, knots=knots), []
    for _, _, k, c, _ in sorted(polished, key=lambda entry: entry[2]):  # cheapest first
        if met and (not every or _trusted(min(met)) or c.cost >= min(met)[1]):
            break
        result = _run(dense, c, path, strategy, refiner, name, reports, progress)
        if result[-1].stage == "mesh" and _meets_tolerance(result[-1]):
            met.append((False, result[-1].cost, k, c, result))
    return knots, (dense, min(met)) if met else None


def _meets_tolerance(mesh: StageReport) -> bool:
    """Whether a mesh stage kept knots within its tolerance."""
    return mesh.within_tolerance is True


def _worst(problem, report: StageReport) -> float:
    """The worst segment error of a report's knots."""
    return float(np.max(knot_integration_errors(problem.params, *report.samples)))


def _optimum(problem, candidate) -> dict:
    """One entry of ``SwingUpResult.optima``: the optimum's cost, exact effort and worst
    segment error after the mesh, what found it, its cost on the uniform grid before."""
    t, x, u = candidate.samples
    return {"cost": candidate.cost, "effort": effort_integral(t, u),
            "worst_segment_error": float(np.max(knot_integration_errors(problem.params, t, x, u))),
            "uniform_cost": next(r.cost for r in reversed(candidate.reports)
                                 if r.stage in ("seed", "refine")),
            "found_by": candidate.label, "duration_s": float(t[-1]), "chosen": False}


def _failed(problem, reports) -> _Answer:
    """No start reached the requested grid: the furthest one, reported as failed."""
    tried = [r for r in reports if r.samples is not None]
    best = max(tried, key=lambda r: (r.knots, -r.cost if math.isfinite(r.cost) else -math.inf))
    starts = len({r.start for r in reports if r.stage == "seed"})
    status = (f"no start reached {problem.knots} knots (the problem may be infeasible: a "
              f"larger torque limit or duration helps); furthest of {starts} starts: "
              f"{best.start}, {best.stage} at {best.knots} knots by {best.solver}: "
              f"{best.status}")
    return _answer(best, status=status, success=False)


def _result(problem, name, seed_solver, answer: _Answer, wall, stages, knot_tolerance,
            optima=(), *, notes=(), strategy: str = "") -> SwingUpResult:
    """The result of ``answer``, measured; ``notes``: the planner's own, after those the
    figures call for."""
    p = problem.params
    t, x, u = answer.t, answer.x, answer.u
    boundary = max(np.max(np.abs(x[0] - problem.x_start)), np.max(np.abs(x[-1] - problem.x_goal)))
    violation = float(max(0.0, np.max(np.abs(u) - p.effort_limits))) if p.limited else 0.0
    trajectories = answer.trajectories
    if trajectories is None and all(np.all(np.isfinite(a)) for a in (t, x, u)):
        from .transcription import hermite_trajectories

        trajectories = hermite_trajectories(p, t, x, u)
    if trajectories is not None:
        x_traj, u_traj = trajectories
        mid = dynamics_residuals(p, x_traj, u_traj, t, (0.5,))
        every = dynamics_residuals(p, x_traj, u_traj, t, (0.25, 0.5, 0.75))
        segments = _segment_errors(problem, answer)
    else:  # e.g. NLopt ending on NaN: keep the raw samples
        x_traj = u_traj = PiecewisePolynomial()
        mid = every = segments = np.array([np.inf])
    duration = float(t[-1] - t[0])
    extra, notes = notes, []
    if answer.success and problem.duration is None:
        for bound, word in ((problem.max_duration, "upper"), (problem.min_duration, "lower")):
            if abs(duration - bound) <= 1e-6 * bound:
                notes.append(f"the free duration ended on its {word} bound, {bound:g} s"
                             + (": minimum effort wants more time" if word == "upper" else ""))
    return SwingUpResult(
        problem=problem, solver=name, seed_solver=seed_solver, success=answer.success,
        status=answer.status, cost=answer.cost, duration_s=duration,
        solve_time_s=wall, iterations=answer.iterations, evaluations=answer.evaluations,
        t=t, x=x, u=u, x_trajectory=x_traj, u_trajectory=u_traj,
        boundary_error=float(boundary), torque_violation=violation,
        dynamics_error_midpoint=float(np.max(mid)), dynamics_error_max=float(np.max(every)),
        knot_integration_error=float(np.max(segments)),
        knot_integration_error_median=float(np.median(segments)),
        knot_tolerance=knot_tolerance, stages=tuple(stages), optima=tuple(optima),
        notes=(*notes, *extra), strategy=strategy, work=work_of(stages),
    )
