"""Drake's ``DirectCollocation`` on the chain's ``MultibodyPlant``: the swing-up's final solve.

:func:`build` states the swing-up problem (boundary states, effort limits, angle and speed
bounds, the effort cost) on a ``DirectCollocation``; :func:`solve_on_plant` solves it from a
guess and returns the knots, Drake's reconstructions and the solver's report.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from pydrake.planning import DirectCollocation
from pydrake.trajectories import PiecewisePolynomial

from .plant import load_acrobot
from .solvers import solve_program
from .stages import StageReport
from .transcription import foh_gram


def build(problem, knots: int, system, context, input_port_index,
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


def _add_effort_cost(problem, dircol, prog, knots: int, quadratic: bool,
                     steps: np.ndarray | None = None) -> None:
    """The effort cost: ``integral u^T u dt`` exactly for the first-order-hold input (as the
    NumPy transcription states it): with fixed steps a plain quadratic in the inputs, with a
    free duration each segment's ``h (a^2 + a b + b^2) / 3`` symbolically. ``quadratic=False``
    (the stock formulation, plain ``DirectCollocation``): Drake's ``AddRunningCost``, the
    trapezoid rule."""
    if not quadratic:
        u = dircol.input()
        dircol.AddRunningCost(sum(ui * ui for ui in u))
        return
    nu = problem.params.n_inputs
    if problem.duration is None and steps is None:
        for k in range(knots - 1):
            a, b, h = dircol.input(k), dircol.input(k + 1), dircol.time_step(k)[0]
            prog.AddCost(h / 3 * sum(a[i] * a[i] + a[i] * b[i] + b[i] * b[i] for i in range(nu)))
        return
    if steps is None:
        steps = np.full(knots - 1, problem.duration / (knots - 1))
    Q = 2 * np.kron(foh_gram(steps), np.eye(nu))
    variables = np.concatenate([dircol.input(k) for k in range(knots)])
    prog.AddQuadraticCost(Q, np.zeros(knots * nu), variables, is_convex=True)


class _Dircol:
    """``DirectCollocation`` on the plant, its program, and what it must keep alive."""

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


@dataclass(frozen=True)
class PlantSolution:
    """The knots of a solve on the plant, Drake's reconstructions (None where the knots are not
    finite) and the solve's report (whose ``samples`` are the knots)."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    trajectories: tuple | None
    report: StageReport


def solve_on_plant(problem, solver: str, x_guess, u_guess, *, stage: str = "final",
                   knots: int | None = None, times=None, max_iterations: int = 1000,
                   tolerance: float = 1e-8, warm_start: bool = True, quadratic_cost: bool = True,
                   origin: str | None = None,
                   progress: Callable[[str], None] | None = None) -> PlantSolution:
    """One ``DirectCollocation`` solve on the plant from the guess ``x_guess``, ``u_guess``
    (trajectories; ``u_guess`` may be None), on ``knots`` uniform knots (default the
    problem's) or the fixed knot times ``times``. ``progress`` hears a heartbeat every 2 s."""
    knots = problem.knots if knots is None else knots
    plant = load_acrobot(params=problem.params).plant
    context = plant.CreateDefaultContext()
    program = _Dircol(*build(problem, knots, plant, context,
                             plant.get_actuation_input_port().get_index(), quadratic_cost,
                             times), keep_alive=(plant, context), times=times)
    program.set_initial_trajectory(x_guess, u_guess)
    heartbeat = None
    if progress is not None:
        def heartbeat(evaluations, elapsed):
            progress(f"{stage}: {knots} knots, {solver} on the plant: running, "
                     f"{evaluations} evaluations, {elapsed:.0f} s")
    begin = time.perf_counter()
    out = solve_program(program.prog, solver, max_iterations=max_iterations,
                        tolerance=tolerance, warm_start=warm_start, heartbeat=heartbeat)
    t, x, u = program.samples(out.result)
    finite = bool(np.all(np.isfinite(t)) and np.all(np.isfinite(x)) and np.all(np.isfinite(u)))
    if not finite:
        out = replace(out, success=False, status=f"{out.status} (non-finite solution)")
    report = StageReport.of(stage, origin, knots, solver, "plant", out,
                            time.perf_counter() - begin, samples=(t, x, u))
    return PlantSolution(t, x, u, program.reconstruct(out.result) if finite else None, report)
