"""How the swing-up is solved: multi-start paths in NumPy, on every core, then the plant.

The swing-up has many local optima, and Drake's solvers work from quasi-Newton Hessians,
so from a straight-line guess they often end infeasible, wander, or land in optima whose
costs differ several-fold. The strategy:

1. *paths*: ``seed_starts`` deterministic initial guesses (the straight line plus smooth
   perturbations, :func:`seed_guesses`). Each start is solved on a coarse grid
   (``seed_knots``, 11 by default) by IPOPT, which gets feasible from poor guesses more
   often than SNOPT here; then, resampled, on ``2 * seed_knots - 1`` knots and so on up
   to the requested knots, by the refiner (:meth:`Strategy.refiner_for`: SNOPT for 2 links,
   IPOPT for 3). All of these run on :mod:`drake_acrobot.transcription`, Drake's
   ``DirectCollocation`` transcription in NumPy. The starts advance together, one grid at a
   time, spread over the machine's cores (forked worker processes; a seed that succeeded is
   refined before the next seed starts, and a worker with no stage needed yet runs the
   likeliest next one early); after a refinement, starts costing over
   ``PRUNE_RATIO`` times the cheapest wait, and go on only if the others all fail.
2. *mesh* (``mesh_tolerance``, on by default): the cheapest start that reached the
   requested grid has its knots moved (same number) and is re-solved, by IPOPT, until
   every segment integrated on its own lands within the tolerance of the next knot; on a
   uniform grid the minimum-effort plans under-resolve the fast elbow flip. This runs in a
   worker as soon as that start is complete (``run_paths``' ``polish``).
3. *final*: that start is solved once more by the chosen solver, now by
   ``DirectCollocation`` on the URDF plant, from its (already optimal) knots; if that
   fails, the next cheapest start goes through 2 and 3. If no start got there,
   ``retry_starts`` further starts are tried first, with a longer seed budget (and the
   first round's starts whose seed was cut short by the cap, again).

No start is dropped on its seed's cost, because the coarse grid's cost predicts the
fine grid's poorly (measured: the cheapest 11-knot seed is rarely the cheapest at 41
knots, and many coarse solutions do not survive refinement); from the first refinement
on, the costs predict well enough to hold back the clearly dear starts. The guess never
depends on the chosen solver, so all solvers end in the same local optimum; and the
answer never depends on the number of workers, only on the starts.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import queue
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from .errors import ProblemError
from .params import DEFAULT_MESH_TOLERANCE
from .solvers import solve_program
from .transcription import HermiteSimpson, hermite_trajectories


@dataclass(frozen=True)
class StageReport:
    """One solver call: stage ("seed", "refine", "mesh", "final" or "plain"), start index, grid,
    solver, model ("numpy": :mod:`drake_acrobot.transcription`; "plant":
    ``DirectCollocation`` on the URDF plant), outcome, cost, wall time (s), IPOPT
    iterations (None for other solvers) and function evaluations."""

    stage: str
    start: int | None
    knots: int
    solver: str
    model: str
    success: bool
    status: str
    cost: float
    solve_time_s: float
    iterations: int | None
    evaluations: int

    @classmethod
    def of(cls, stage: str, start: int | None, knots: int, solver: str, model: str, out,
           wall_s: float, *, finite: bool = True, note: str = "") -> StageReport:
        """The report of one ``solve_program`` outcome: a non-finite solution is a failure
        and says so; ``note`` is appended to the solver's status."""
        status = out.status if finite else f"{out.status} (non-finite solution)"
        return cls(stage, start, knots, solver, model, out.success and finite, status + note,
                   float(out.result.get_optimal_cost()), wall_s, out.iterations,
                   out.evaluations)

    def describe(self) -> str:
        start = "" if self.start is None else f"start {self.start + 1}, "
        return (f"{self.stage}: {start}{self.knots} knots, {self.solver} on the {self.model}: "
                f"{self.status}, cost {self.cost:.4g}, {self.solve_time_s:.2f} s")


@dataclass(frozen=True)
class Strategy:
    """How to solve (see the module docstring).

    Attributes:
        seed_knots: the coarse grid of the first stage of every start.
        seed_starts: number of starts (initial guesses).
        seed: random seed of the perturbed guesses.
        seed_max_iterations: IPOPT's cap per seed; None: see :meth:`seed_iterations_for`.
        seed_tolerance: constraint tolerance of the seeds.
        refine_max_iterations: cap per refinement (SNOPT major or IPOPT iterations) up to 41 knots;
            finer grids get proportionally more (:meth:`refine_iterations_for`).
        max_iterations: cap of the final solve.
        tolerance: constraint tolerance of refinements and the final solve.
        use_seed: False: no strategy, one solve from the straight line (see ``PLAIN``).
        quadratic_cost: fixed duration: the plant's effort cost as plain quadratics.
        workers: processes for the starts; None: one per available core (at most
            ``seed_starts``); 1: all in this process. Results do not depend on it.
        mesh_tolerance: rad and rad/s (default ``DEFAULT_MESH_TOLERANCE``): after the
            uniform grid, move the knots (same number) until every segment, integrated
            independently from its first knot, lands within this of the next knot
            (:func:`equidistribute`; each move re-solved by IPOPT where available). None:
            the uniform grid only (faster, but where the elbow whips round a segment or two
            may miss by a tenth of a radian or more).
        mesh_rounds: cap on those re-solves.
        refiner: the solver of the refinements ("snopt", "ipopt" or "nlopt"); None: see
            :meth:`refiner_for`.
        retry_starts: if no start reaches the requested grid, this many further starts
            are tried before the plan is reported failed (0: none); they, and the first
            round's starts whose seed IPOPT's cap ended, get ``RETRY_SEED_FACTOR`` times
            the seed cap (bounded angles or speeds, for one, make seeds slower).
    """

    seed_knots: int = 11
    seed_starts: int = 6
    seed: int = 0
    seed_max_iterations: int | None = None
    seed_tolerance: float = 1e-6
    refine_max_iterations: int = 100
    max_iterations: int = 1000
    tolerance: float = 1e-8
    use_seed: bool = True
    quadratic_cost: bool = True
    workers: int | None = None
    mesh_tolerance: float | None = DEFAULT_MESH_TOLERANCE
    mesh_rounds: int = 8
    refiner: str | None = None
    retry_starts: int = 12

    def __post_init__(self) -> None:
        for name in ("seed_knots", "seed_starts", "refine_max_iterations", "max_iterations"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < (3 if name == "seed_knots" else 1):
                raise ProblemError(f"Strategy.{name} must be a positive integer"
                                   f"{' >= 3' if name == 'seed_knots' else ''}, got {value!r}")
        if self.mesh_tolerance is not None and not (isinstance(self.mesh_tolerance, int | float)
                                                    and math.isfinite(self.mesh_tolerance)
                                                    and self.mesh_tolerance > 0):
            raise ProblemError(f"Strategy.mesh_tolerance must be None or finite and > 0, "
                               f"got {self.mesh_tolerance!r}")
        if self.refiner is not None and self.refiner not in REFINERS:
            raise ProblemError(f"Strategy.refiner must be None or one of {', '.join(REFINERS)}, "
                               f"got {self.refiner!r}")
        if not isinstance(self.retry_starts, int) or self.retry_starts < 0:
            raise ProblemError(f"Strategy.retry_starts must be an integer >= 0, "
                               f"got {self.retry_starts!r}")
        if not isinstance(self.mesh_rounds, int) or self.mesh_rounds < 1:
            raise ProblemError(f"Strategy.mesh_rounds must be an integer >= 1, "
                               f"got {self.mesh_rounds!r}")
        if self.workers is not None and (not isinstance(self.workers, int)
                                         or not 1 <= self.workers <= MAX_WORKERS):
            raise ProblemError(f"Strategy.workers must be None or an integer from 1 to "
                               f"{MAX_WORKERS}, got {self.workers!r}")

    def seed_iterations_for(self, problem) -> int:
        """IPOPT's cap per seed of ``problem``. Measured on the default problems (24 starts):
        2-link seeds that go on to reach 41 knots converge in at most 36 iterations (slower
        ones, up to 146, rarely survive refinement; 40 rather than 60 saves a quarter of the
        work at 21, 41 and 81 knots with the same paths completing), 3-link ones in up to
        87. Angle or speed bounds slow seeds down (2-link, |q2| <= 2.5, 49-56): 60 then."""
        if self.seed_max_iterations is not None:
            return self.seed_max_iterations
        if problem.params.n_links > 2:
            return 100
        bounded = problem.angle_bound is not None or problem.speed_bound is not None
        return 60 if bounded else 40

    def refiner_for(self, problem, available: Sequence[str], fallback: str) -> str:
        """The refinements' solver: ``refiner`` if set, else SNOPT for 2 links and IPOPT for
        more (``fallback``, the final solve's solver, where that one is not ``available``).

        Measured with every start carried to the requested grid (6 starts, default and five
        random acrobots, masses 0.5-1 kg, lengths 0.5-1 m): on 3 links (81 knots) IPOPT's
        refinements took less time for 6 of 6 acrobots (in all 5.9 s against SNOPT's 10.6 s
        for the default one) and ended cheaper for 5 of 6 (default: 89.3 against 147.2), with
        more starts getting through; on 2 links (41 knots) SNOPT's paths end in the cheaper
        optimum for the default acrobot (76.5 against IPOPT's 208.3), IPOPT's for 2 of 5 others.
        """
        wanted = self.refiner or ("snopt" if problem.params.n_links <= 2 else "ipopt")
        return wanted if wanted in available else fallback

    def for_retry(self, problem) -> Strategy:
        """This strategy with the retry round's longer seed budget."""
        return replace(self, seed_max_iterations=math.ceil(
            RETRY_SEED_FACTOR * self.seed_iterations_for(problem)))

    def refine_iterations_for(self, knots: int) -> int:
        """The refinement cap on a grid of ``knots``: ``refine_max_iterations`` up to 41
        knots, scaled with the number of segments beyond (measured: the default 2-link
        problem needs about 180 evaluations to converge at 81 knots, 30-160 at 21-41)."""
        return max(self.refine_max_iterations, round(self.refine_max_iterations * (knots - 1) / 40))


REFINERS = ("snopt", "ipopt", "nlopt")
MAX_WORKERS = 64

PRUNE_RATIO = 1.5
"""Paths costing more than this times the cheapest after a refinement wait (see
:func:`run_paths`). Measured (2-link, 24 starts): from 21 to 41 knots a path's cost changed
by a factor 0.82-1.18, so one 1.5 times dearer at 21 knots has not overtaken."""

RETRY_SEED_FACTOR = 2.5
"""The retry round's seed cap, in multiples of the first round's."""

DEFAULT_STRATEGY = Strategy()
"""The package's strategy with its default settings."""

PLAIN = Strategy(use_seed=False, quadratic_cost=False, mesh_tolerance=None)
"""No strategy: stock ``DirectCollocation`` (its own ``AddRunningCost``), one solve at the
requested knots from the straight-line guess."""


def seed_guesses(problem, knots: int, starts: int, seed: int = 0) -> list[PiecewisePolynomial]:
    """Deterministic initial state trajectories: the straight line, then smooth perturbations.

    Guess j > 0 adds ``sum_k a_jik sin(k pi s)``, k = 1..3, s = t/T, to each angle
    (weights a ~ N(0, 1), seeded); speeds are the guess's time derivative.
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
        qdd = np.gradient(qd, t, axis=1)
        guesses.append(PiecewisePolynomial.CubicHermite(t, np.vstack([q, qd]),
                                                        np.vstack([qd, qdd])))
    return guesses


def knot_schedule(seed_knots: int, knots: int) -> list[int]:
    """seed, 2*seed-1, ... while below knots, then knots (knots alone if <= seed)."""
    if knots <= seed_knots:
        return [knots]
    stages, k = [], seed_knots
    while k < knots:
        stages.append(k)
        k = 2 * k - 1
    return stages + [knots]


def equidistribute(t: np.ndarray, errors: np.ndarray, floor: float = 0.05) -> np.ndarray:
    """New knot times (same count and ends) that share the segment errors out evenly.

    Hermite-Simpson's error over a segment of length h grows like ``C h^5``; with ``C``
    estimated per segment from ``errors`` (:func:`~drake_acrobot.swingup.knot_integration_errors`),
    the knot density ``C^(1/5)`` (floored at ``floor`` times its peak, so no stretch
    empties) is integrated and inverted at equal steps.
    """
    h = np.diff(t)
    density = np.maximum(np.asarray(errors, dtype=float), 1e-300) ** 0.2 / h
    density = np.maximum(density, floor * density.max())
    mass = np.concatenate([[0.0], np.cumsum(density * h)])
    new = np.interp(np.linspace(0.0, mass[-1], len(t)), mass, t)
    new[0], new[-1] = t[0], t[-1]
    return new


@dataclass(frozen=True)
class Path:
    """One start carried as far as it got: its stages and the last stage's knots
    ``(t (K,), x (K, nx), u (K, nu))``; ``complete`` if it reached the requested grid;
    ``polished``: what :func:`run_paths`' ``polish`` made of those knots, where it ran."""

    start: int
    stages: tuple[StageReport, ...]
    samples: tuple[np.ndarray, np.ndarray, np.ndarray] | None
    complete: bool
    polished: tuple | None = None

    @property
    def cost(self) -> float:
        return self.stages[-1].cost if self.complete else math.inf


def run_stage(problem, strategy: Strategy, start: int, knots: int, samples, seeder: str,
              refiner: str) -> tuple[StageReport, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """One stage of start ``start`` on ``knots`` knots: its seed (``samples`` None: from
    :func:`seed_guesses`, by ``seeder``) or a refinement from the previous stage's knots
    ``samples`` (by ``refiner``). Returns the stage's report and knots."""
    seeding = samples is None
    program = HermiteSimpson(problem, knots)
    if seeding:
        x_guess = seed_guesses(problem, knots, start + 1, strategy.seed)[start]
        program.set_initial_trajectory(x_guess, None)
    else:
        program.set_initial_trajectory(*hermite_trajectories(problem.params, *samples))
    solver = seeder if seeding else refiner
    begin = time.perf_counter()
    out = solve_program(
        program.prog, solver,
        max_iterations=(strategy.seed_iterations_for(problem) if seeding
                        else strategy.refine_iterations_for(knots)),
        tolerance=strategy.seed_tolerance if seeding else strategy.tolerance,
    )
    report = StageReport.of(
        "seed" if seeding else "refine", start, knots, solver, "numpy", out,
        time.perf_counter() - begin, finite=bool(np.all(np.isfinite(out.result.GetSolution()))))
    return report, program.samples(out.result)


def _run_stage_job(args):
    return run_stage(*args)


_OUTBOX = None  # in a worker process: the queue its polish progress lines go to


def _set_outbox(outbox) -> None:
    """A worker's initializer: its progress queue, and the default SIGTERM (so that stopping
    the pool stops it, whatever handler the parent had) and no SIGINT (Ctrl-C reaches the
    parent, which stops the pool)."""
    global _OUTBOX
    _OUTBOX = outbox
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_polish_job(polish, key, samples):
    say = None if _OUTBOX is None else (lambda line: _OUTBOX.put((key, line)))
    return polish(samples, say)


def usable_workers(strategy: Strategy) -> int:
    """Worker processes to use: 1 where forking is not safe (not Linux, other threads
    running, or inside a daemonic worker), else ``strategy.workers`` or one per core."""
    if (not sys.platform.startswith("linux") or threading.active_count() > 1
            or multiprocessing.current_process().daemon):
        return 1
    wanted = strategy.workers or len(os.sched_getaffinity(0))
    return max(1, min(wanted, strategy.seed_starts))


POOL_STOP_GRACE_S = 2.0
"""How long :func:`stop_pool` lets ``Pool.terminate`` work before it kills stragglers, s."""


def stop_pool(pool) -> None:
    """Stop ``pool`` now, its running stages included (they are not needed any more).

    ``Pool.terminate`` sends SIGTERM to the workers and then waits for each. Seen once (3-link
    default, a timing script; not in about 60 plans since, whose workers' signal masks, logged
    after every stage, were always empty): a worker whose mask had SIGTERM blocked, cause
    unknown, ran on, finished its stage, then waited for the task queue that ``terminate``
    holds, and both hung for good. So ``terminate`` runs in a helper thread, and whatever
    worker is still alive after ``POOL_STOP_GRACE_S`` gets SIGKILL, which cannot be blocked.
    Should ``terminate`` still not return, it is left behind (a daemon thread, which also keeps
    later plans of this process in one process: :func:`usable_workers`) rather than hang the
    caller."""
    workers = list(getattr(pool, "_pool", ()))  # its processes (no public accessor before 3.14)
    stopper = threading.Thread(target=pool.terminate, name="drake_acrobot pool stop",
                               daemon=True)
    stopper.start()
    stopper.join(POOL_STOP_GRACE_S)
    if stopper.is_alive():
        for process in workers:
            if process.is_alive():
                process.kill()
        stopper.join(POOL_STOP_GRACE_S)


def cheapest_first(paths) -> list[Path]:
    """The complete paths, cheapest first (ties: lower start): the order in which they are
    polished and solved on the plant."""
    return sorted((p for p in paths if p.complete), key=lambda p: (p.cost, p.start))


def run_paths(problem, strategy: Strategy, seeder: str, refiner: str,
              say: Callable[[str], None] | None = None,
              starts: Sequence[int] | None = None,
              polish: Callable | None = None) -> list[Path]:
    """Every start's path (``starts``: default the first ``seed_starts``), in start order.

    The starts advance together, grid by grid (:func:`knot_schedule`), each grid's stages
    in parallel where :func:`usable_workers` allows. After each refinement short of the
    requested grid, paths costing more than ``PRUNE_RATIO`` times the cheapest are held
    back; they go on only if none of the others reaches the requested grid. The answer
    depends on the starts alone, never on the number of workers.

    ``polish(samples, say)`` (picklable; e.g. the mesh refinement), if given, is applied to
    the cheapest complete path's knots, its result kept in that path's ``polished``; with
    workers it may start as soon as that path is complete, while others still run.
    """
    starts = list(range(strategy.seed_starts) if starts is None else starts)
    schedule = knot_schedule(strategy.seed_knots, problem.knots)
    if len(schedule) == 1:
        schedule = schedule + schedule  # seed, then polish on the same grid
    workers = min(usable_workers(strategy), len(starts))
    pool = outbox = None
    if workers > 1:
        context = multiprocessing.get_context("fork")
        outbox = context.SimpleQueue()
        pool = context.Pool(workers, initializer=_set_outbox, initargs=(outbox,))
    run = _Run(problem, strategy, seeder, refiner, schedule, pool, workers, say,
               {j: Path(j, (), None, False) for j in starts}, polish=polish, outbox=outbox)
    try:
        run.advance(0, starts)
        complete = cheapest_first(run.paths.values())
        if polish is not None and complete:
            j = complete[0].start
            (value,) = run._results([(j, len(schedule))])
            run.paths[j] = replace(run.paths[j], polished=value)
    finally:
        if pool is not None:
            stop_pool(pool)
    return [run.paths[j] for j in starts]


@dataclass
class _Run:
    """The state of one :func:`run_paths` call: every start's path so far, and the stages run.

    Stages are keyed by (start, level in ``schedule``). With a pool, stages certain to be
    needed go first (:meth:`_sure`), then the ones asked for, and a worker that has none of
    those runs a stage the paths will probably need next (:meth:`_ahead`) instead of idling:
    the cheapest successful stage at the finest grid reached has its successor run early.
    That changes no result, only when it is ready, since a stage depends on nothing but its
    start and the stage before it; a stage run early and then not needed is dropped, and so is
    its failure (an exception it raised surfaces only if the stage turns out to be needed).
    """

    problem: object
    strategy: Strategy
    seeder: str
    refiner: str
    schedule: list[int]
    pool: object  # a multiprocessing pool, or None: in this process
    workers: int
    say: Callable[[str], None] | None
    paths: dict[int, Path]
    polish: Callable | None = None  # applied to complete paths as level len(schedule)
    outbox: object = None  # the workers' polish progress lines: (key, line)
    done: dict = field(default_factory=dict)  # (start, level) -> (report, samples)
    failed: dict = field(default_factory=dict)  # (start, level) -> the exception it raised
    running: dict = field(default_factory=dict)  # (start, level) -> AsyncResult
    finished: queue.Queue = field(default_factory=queue.Queue)
    lines: dict = field(default_factory=dict)  # polish progress lines not yet shown, by key

    def stage(self, level: int, group: list[int]) -> list[int]:
        """Run ``group``'s stages on ``schedule[level]``; return the starts that succeeded."""
        done = self._results([(j, level) for j in group])
        last = level == len(self.schedule) - 1
        for j, (report, samples) in zip(group, done, strict=True):
            if self.say is not None:
                self.say(report.describe())
            self.paths[j] = Path(j, self.paths[j].stages + (report,), samples,
                                 report.success and last)
        return [j for j in group if self.paths[j].stages[-1].success]

    def _job(self, key):
        """(function, argument) of stage ``key``: a seed or refinement, or the polish."""
        j, level = key
        previous = self.done[(j, level - 1)][1] if level else None
        if level == len(self.schedule):
            return _run_polish_job, (self.polish, key, previous)
        return _run_stage_job, ((self.problem, self.strategy, j, self.schedule[level],
                                 previous, self.seeder, self.refiner),)

    def _results(self, keys: list) -> list:
        """The stages ``keys`` (each one's predecessor done), run where not done yet."""
        if self.pool is None:  # in this process, in order; the polish speaks for itself
            for key in keys:
                if key not in self.done:
                    function, args = self._job(key)
                    self.done[key] = (self.polish(args[2], self.say)
                                      if function is _run_polish_job else function(*args))
        while any(key not in self.done for key in keys):
            for key in keys:  # a stage run early and then not needed is dropped, errors too
                if key in self.failed:
                    raise self.failed[key]
            needed = [k for k in self._sure(keys) + keys if not self._started(k)]
            while len(self.running) < self.workers:
                key = needed.pop(0) if needed else self._ahead()
                if key is None:
                    break
                self._submit(key)
            self._show(keys)
            try:
                key, value, error = self.finished.get(timeout=0.1)
            except queue.Empty:
                continue
            del self.running[key]
            if error is not None:
                self.failed[key] = error
            else:
                self.done[key] = value
        self._show(keys)
        return [self.done[key] for key in keys]

    def _started(self, key) -> bool:
        """Whether stage ``key`` is done, running or has failed."""
        return key in self.done or key in self.running or key in self.failed

    def _sure(self, keys) -> list:
        """Stages certain to be needed after ``keys``, to run before the rest of ``keys``:
        while seeds run, the first refinement of every seed that succeeded (no seed is held
        back), so that a start's path goes on at once instead of after every seed."""
        if not all(level == 0 for _, level in keys):
            return []
        return [(j, 1) for j, _ in keys if (j, 0) in self.done and self.done[(j, 0)][0].success]

    def _show(self, keys) -> None:
        """Pass on the workers' polish lines: now for ``keys``, later for the others."""
        while self.outbox is not None and not self.outbox.empty():
            key, line = self.outbox.get()
            self.lines.setdefault(key, []).append(line)
        for key in keys:
            for line in self.lines.pop(key, []):
                if self.say is not None:
                    self.say(line)

    def _submit(self, key) -> None:
        put = self.finished.put
        function, args = self._job(key)
        self.running[key] = self.pool.apply_async(
            function, args, callback=lambda v: put((key, v, None)),
            error_callback=lambda e: put((key, None, e)))

    def _ahead(self):
        """The stage to run early: the successor of the cheapest successful stage on the
        finest grid reached (a complete path's successor: its polish) whose successor has not
        been started; None if none."""
        last = len(self.schedule) - 1 + (self.polish is not None)
        ready = [(-level, report.cost, j) for (j, level), (report, _) in self._stages()
                 if report.success and level < last and not self._started((j, level + 1))]
        if not ready:
            return None
        level, _, j = min(ready)
        return (j, 1 - level)

    def _stages(self):
        """The seeds' and refinements' (key, (report, samples)) done so far."""
        return [(k, v) for k, v in self.done.items() if k[1] < len(self.schedule)]

    def advance(self, level: int, group: list[int]) -> bool:
        """Carry ``group`` from ``schedule[level]`` on; True if any reached the last grid."""
        last = len(self.schedule) - 1
        for i in range(level, last + 1):
            group = self.stage(i, group)
            if not group or i == last:
                return bool(group)
            if i == 0:
                continue  # the seeds' costs predict too little to hold any back
            best = min(self.paths[j].stages[-1].cost for j in group)
            held = [j for j in group if self.paths[j].stages[-1].cost > PRUNE_RATIO * best]
            if held:
                if self.say is not None:
                    self.say(f"holding back start(s) {', '.join(str(j + 1) for j in held)}: "
                             f"over {PRUNE_RATIO:g} x the cheapest at {self.schedule[i]} knots")
                kept = [j for j in group if j not in held]
                return self.advance(i + 1, kept) or self.advance(i + 1, held)
        return False
