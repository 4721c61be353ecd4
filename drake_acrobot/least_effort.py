"""How far a chain's effort limits are from a swing-up: the least scale of them found.

Where no start of the swing-up search reaches the problem's grid, the problem may have no
swing-up of its duration within its effort limits. A failed search alone cannot tell a
user what to change. This module solves a related problem that is easy to solve from any
start: a swing-up of the same duration on the same knots, every limited input within
``s`` times its limit (``s`` a decision variable), trading the effort against ``s``
(the peak's weight raised twice, each solve warm-started from the last, so that the peak is
pushed down in steps). The least
``s`` found over a few starts is the factor on the limits at which a swing-up is known to
exist: above 1 it says how much stronger the actuators (or how much looser the limits) must
be, at most 1 that the limits allow a swing-up the search missed.

It is an upper bound on the least factor (each start finds a local optimum), on uniform
knots (the problem's, or with an ``accuracy`` asked finer ones until the least found obeys the
model to it), and not a proof that no swing-up exists within the limits. Measured
(``benchmarks/least_effort.py``, docs/benchmarks.md, stops 40 and 41), against CasADi's
exact-Hessian solves of the pure least-peak problem from 24 random starts: on the random
acrobots no search plans (1, 15, 16 of the quality table) 1.466, 1.237 and 1.868 times their
limits on 49 knots in 13-15 s (CasADi's best 1.465, 1.227 and 1.749), and refined to 193 knots
1.469, 1.150 and 1.769 (random 15: CasADi's best on 193, 1.129). On random acrobot 5 (49 knots
1.58, missing the model by 8.5 rad; CasADi's 1.11) the least found on 193 knots is 0.93, and
refined on 385 it misses by 0.0095: a swing-up within its limits that 49 knots cannot hold.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field

import numpy as np

from .accuracy import knot_integration_errors
from .dynamics import chain_terms
from .errors import ProblemError
from .solvers import solve_program
from .stages import StageReport, Start
from .transcription import HermiteSimpson, hermite_trajectories

PEAK_WEIGHTS = (0.1, 1.0, 10.0)
"""The peak's weight in each start's solves, per N*m of peak and in units of ``tau_g T``
(``tau_g``: the gravity torque about the first joint of the chain held straight out
horizontally, N*m; T the duration, s), so that the trade does not depend on the limits' size:
the first solve from the start's guess, each next warm-started from the last. Measured
(docs/benchmarks.md, stop 40): the peak alone as the objective is degenerate (every input
below the peak is free) and Drake's quasi-Newton IPOPT ran into its cap from half the starts;
with the effort beside it every solve converged; in these units the note's chain's least
found is 4.833 N*m at limits of 4.8 and of 10 N*m alike."""


@dataclass(frozen=True)
class LeastEffort:
    """The least factor on the effort limits found: ``scale`` (the plan's largest |u_i| over
    its limit L_i, over knots and limited inputs), ``peaks`` (the plan's largest |u_i|, N*m,
    per input), the start that found it, its knots (``samples``: t (K,), x (K, nx), u (K,
    nu)), its worst segment error when each is integrated alone (rad, rad/s), and every
    solver call's report (``stage`` "least-effort")."""

    scale: float
    peaks: tuple[float, ...]
    start: str
    samples: tuple = field(default=(), repr=False)
    worst_segment_error: float = float("nan")
    reports: tuple[StageReport, ...] = field(default=(), repr=False)

    def to_dict(self) -> dict:
        """Plain-JSON form (without the knots and reports)."""
        return {"scale": self.scale, "peaks_Nm": list(self.peaks), "start": self.start,
                "knots": len(self.samples[0]) if len(self.samples) else None,
                "worst_segment_error": self.worst_segment_error}

    def describe(self, problem) -> str:
        """One sentence for a failed plan's status: what was found, a bound and not a proof
        (each start ends in a local optimum)."""
        limits = problem.params.effort_limits
        peaks = ", ".join(f"|u{i + 1}| <= {p:.3g} N*m" for i, p in enumerate(self.peaks)
                          if np.isfinite(limits[i]))
        side = "above" if self.scale > 1 else "within"
        knots = len(self.samples[0]) if len(self.samples) else problem.knots
        return (f"the least effort limits at which a swing-up of {_span(problem)} on "
                f"{knots} uniform knots was found are {self.scale:.3g} times the "
                f"chain's, {side} them ({peaks}; {self.start}, worst segment error "
                f"{self.worst_segment_error:.2g}; a bound from local solves, not a proof)")


def _span(problem) -> str:
    if problem.duration is not None:
        return f"{problem.duration:g} s"
    return f"{problem.min_duration:g}-{problem.max_duration:g} s"


def least_effort_program(problem, knots: int, weight: float, collocation: str = "numpy"):
    """The least-effort-limits program: (the transcription, ``s``). The problem's
    transcription without its effort bounds, plus ``-s L_i <= u_i <= s L_i`` at every knot
    for every limited input and the cost ``weight tau_g T L s`` beside the effort (``tau_g``:
    :func:`gravity_torque`; T: the fixed duration, or the longest of a free one; L the RMS of
    the limits, so that ``s L`` is a peak in N*m). ``collocation``: as
    :class:`~drake_acrobot.transcription.HermiteSimpson`'s."""
    params = problem.params
    if not params.limited:
        raise ProblemError("the least effort limits need a chain with effort limits")
    from .strategy import with_effort_scale  # the strategy's module imports the planner's

    program = HermiteSimpson(with_effort_scale(problem, None), knots, collocation=collocation)
    prog = program.prog
    s = prog.NewContinuousVariables(1, "s")
    prog.AddBoundingBoxConstraint(0.0, np.inf, s)
    limits = params.effort_limits
    eye = np.eye(knots)
    for i in np.flatnonzero(np.isfinite(limits)):
        column = np.full((knots, 1), -limits[i])
        A = np.block([[eye, column], [-eye, column]])
        prog.AddLinearConstraint(A, np.full(2 * knots, -np.inf), np.zeros(2 * knots),
                                 np.concatenate([program.U[:, i], s]))
    duration = problem.duration if problem.duration is not None else problem.max_duration
    unit = float(np.sqrt(np.mean(limits[np.isfinite(limits)] ** 2)))  # N*m: s * unit, a peak
    prog.AddLinearCost([weight * gravity_torque(params) * duration * unit], 0.0, s)
    return program, s


def gravity_torque(params) -> float:
    """The gravity torque about the first joint of the chain held straight out horizontally,
    N*m (``g sum h_a``, the first moments of :func:`~drake_acrobot.dynamics.chain_terms`)."""
    _, h = chain_terms(params.masses, params.lengths, params.com, params.inertias)
    return float(params.gravity * np.sum(h))


def _scale(params, u: np.ndarray) -> tuple[float, tuple[float, ...]]:
    limits = params.effort_limits
    peaks = np.max(np.abs(u), axis=0)
    limited = np.isfinite(limits)
    return float(np.max(peaks[limited] / limits[limited])), tuple(float(p) for p in peaks)


ACCURACY_DOUBLINGS = 2
"""With an ``accuracy`` asked, how many times the least found may be re-solved on twice the
segments until its knots obey the model to it: on the problem's uniform knots the least found
misses by 0.36-0.58 rad on the random acrobots 1, 15 and 16 and by 8.5 on random 5 (stop 41),
a figure of a grid too coarse for the swing-up rather than of the chain."""


def least_effort(problem, *, starts: int | Sequence[Start] = 6, seed: int = 0,
                 solver: str = "ipopt", max_iterations: int = 500, tolerance: float = 1e-6,
                 accuracy: float | None = None, max_knots: int = 401,
                 collocation: str = "numpy", executor: Executor | None = None,
                 progress=None) -> LeastEffort | None:
    """The least factor on ``problem``'s effort limits at which a swing-up of its duration
    on its knots was found, from ``starts`` (a number: the straight line and its
    perturbations of ``seed``; or the search's own :class:`~drake_acrobot.stages.Start` s,
    their guesses :func:`~drake_acrobot.strategy.initial_guess`), each solved with the
    weights of :data:`PEAK_WEIGHTS` in turn (:func:`least_effort_path`, one task per start
    on ``executor``, None: each at once here); None if no solve converged. The least
    over the starts in their order (ties: the earlier), so it does not depend on which task
    ends first. ``accuracy`` (rad, rad/s; None: none): where the least found has a segment
    that, integrated on its own, misses its next knot by more, it is re-solved (the last
    weight) on twice the segments, up to :data:`ACCURACY_DOUBLINGS` times and ``max_knots``
    knots, and the factor is that of the finest knots solved (their number in
    ``LeastEffort.samples``). ``collocation``: how the defects are stated
    (``Strategy.collocation``). ``progress`` (optional) receives one line per solver call."""
    from .strategy import InProcess, run_tasks  # the strategy's module imports the planner's

    params = problem.params
    tried = [Start(j) for j in range(starts)] if isinstance(starts, int) else list(starts)
    jobs = [(problem, start, seed, solver, max_iterations, tolerance, collocation)
            for start in tried]
    paths = run_tasks(executor or InProcess(), jobs, progress, task=least_effort_path)
    reports = [report for path in paths for report in path]
    best = None
    for path in paths:
        for report in path:
            if not report.success:
                continue
            scale, peaks = _scale(params, report.samples[2])
            if best is None or scale < best[0]:
                best = (scale, peaks, report.start, report.samples)
    if best is None:
        return None
    scale, peaks, label, samples = best
    worst = float(np.max(knot_integration_errors(params, *samples)))
    for _ in range(ACCURACY_DOUBLINGS if accuracy is not None else 0):
        if worst <= accuracy:
            break
        finer = 2 * len(samples[0]) - 1
        if finer > max_knots:
            break
        report = _solve(problem, finer, PEAK_WEIGHTS[-1],
                        hermite_trajectories(params, *samples), label, solver,
                        max_iterations, tolerance, warm_start=True, collocation=collocation)
        reports.append(report)
        if progress is not None:
            progress(report.describe())
        if not report.success:
            break  # the coarser knots stand, with their miss
        samples = report.samples
        scale, peaks = _scale(params, samples[2])
        worst = float(np.max(knot_integration_errors(params, *samples)))
    return LeastEffort(scale, peaks, label, samples, worst, tuple(reports))


def least_effort_path(problem, start: Start, seed: int, solver: str, max_iterations: int,
                      tolerance: float, collocation: str) -> tuple[StageReport, ...]:
    """One start's least-effort solves on the problem's knots: from its guess, then each
    weight of :data:`PEAK_WEIGHTS` warm-started from the last, up to the first that fails."""
    from .strategy import initial_guess  # the strategy's module imports the planner's

    knots, params = problem.knots, problem.params
    guess = (initial_guess(problem, start, knots, seed), None)
    path: list[StageReport] = []
    for k, weight in enumerate(PEAK_WEIGHTS):
        report = _solve(problem, knots, weight, guess, start.label, solver, max_iterations,
                        tolerance, warm_start=k > 0, collocation=collocation)
        path.append(report)
        if not report.success:
            break
        guess = hermite_trajectories(params, *report.samples)
    return tuple(path)


def _solve(problem, knots, weight, guess, label, solver, max_iterations, tolerance,
           warm_start, collocation) -> StageReport:
    """One least-effort solve on ``knots`` from ``guess`` (trajectories, or knots and None)."""
    program, s = least_effort_program(problem, knots, weight, collocation)
    program.set_initial_trajectory(*guess)
    # s starts at 1 in every solve (IPOPT's slacks take up a guess over it); from the last
    # solve's peak instead, measured: no better overall (docs/benchmarks.md).
    program.prog.SetInitialGuess(s, [1.0])
    begin = time.perf_counter()
    out = solve_program(program.prog, solver, max_iterations=max_iterations,
                        tolerance=tolerance, warm_start=warm_start)
    return StageReport.of("least-effort", label, knots, solver, program.collocation, out,
                          time.perf_counter() - begin, samples=program.samples(out.result))
