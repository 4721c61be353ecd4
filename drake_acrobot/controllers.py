"""Controllers for the robustness protocol, by name, tabulated so that any worker can run them.

Every controller is designed once on the *nominal* chain and then only sees measured states:
``reset()`` before a run, ``controller(t, x) -> u`` (N*m at the actuated joints, saturated at
their limits) every control step. Each is a small picklable object of NumPy arrays (Drake's
trajectories sampled on the protocol's time grid), so a sweep ships it to its workers once.

* ``tvlqr``: the package's swing-up plan, tracked by TVLQR (Drake's
  ``FiniteHorizonLinearQuadraticRegulator`` on the plant), then balanced by LQR at the upright
  (:mod:`drake_acrobot.control`): the closed loop of ``swingup --track``.
* ``tvlqr-filtered``: the same, seeing the speeds through a first-order low-pass filter (time
  constant ``FILTER_TAU`` of the chain's pendulum time), against measurement noise.
* ``mpc``: re-plans from the measured state at ``MPC_RATE_HZ``: the remaining swing-up solved
  again (the NumPy Hermite-Simpson transcription, warm-started from the last plan, on
  ``MPC_KNOTS`` knots), tracked by the TVLQR gains of the original plan in between; each
  solve's time is recorded against its control period (``solve_times``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .errors import ProblemError
from .params import AcrobotParams, upright_state

CONTROLLERS = ("tvlqr", "tvlqr-filtered", "mpc")
FILTER_TAU = 0.01  # of the pendulum time (default_duration): 20 ms for the DFKI acrobot
MPC_RATE_HZ = 20.0  # re-plans a second (of the chain's pendulum time scaled)
MPC_KNOTS = 21


def _wrap(e: np.ndarray, n: int) -> np.ndarray:
    e = e.copy()
    e[..., :n] = (e[..., :n] + np.pi) % (2 * np.pi) - np.pi
    return e


@dataclass
class Tracking:
    """TVLQR about a plan sampled every ``dt`` s up to ``t_end``, then LQR about the upright;
    saturated. ``u = u0_k - K_k wrap(x - x0_k) - k0_k`` (k = round(t / dt)), then
    ``u = -K_lqr wrap(x - x_up)``. ``smoothing`` > 0: the speeds are first low-pass filtered
    with that time constant (s)."""

    n: int
    dt: float
    t_end: float
    x0: np.ndarray
    u0: np.ndarray
    K: np.ndarray
    k0: np.ndarray
    K_lqr: np.ndarray
    x_up: np.ndarray
    limits: np.ndarray
    smoothing: float = 0.0
    _speeds: np.ndarray | None = field(default=None, repr=False)

    def reset(self) -> None:
        self._speeds = None

    def _filtered(self, x: np.ndarray) -> np.ndarray:
        if self.smoothing <= 0:
            return x
        v = x[self.n:]
        if self._speeds is None:
            self._speeds = v.copy()
        else:
            a = self.dt / (self.smoothing + self.dt)
            self._speeds = self._speeds + a * (v - self._speeds)
        return np.r_[x[:self.n], self._speeds]

    def __call__(self, t: float, x) -> np.ndarray:
        x = self._filtered(np.asarray(x, dtype=float))
        if t <= self.t_end:
            k = min(int(round(t / self.dt)), len(self.x0) - 1)
            u = self.u0[k] - self.K[k] @ _wrap(x - self.x0[k], self.n) - self.k0[k]
        else:
            u = -self.K_lqr @ _wrap(x - self.x_up, self.n)
        return np.clip(u, -self.limits, self.limits)


def tracking_for(params: AcrobotParams, plan, dt: float, smoothing: float = 0.0) -> Tracking:
    """The TVLQR + LQR closed loop of ``plan`` (:func:`drake_acrobot.control.design_tracking`),
    sampled every ``dt`` s."""
    from .control import design_tracking

    tracker = design_tracking(params, plan)
    r = tracker.result
    t_end = tracker.t_end
    times = np.arange(0.0, t_end + dt / 2, dt)
    return Tracking(
        n=params.n_links, dt=dt, t_end=t_end,
        x0=np.array([r.x0.value(t).ravel() for t in times]),
        u0=np.array([r.u0.value(t).ravel() for t in times]),
        K=np.array([r.K.value(t) for t in times]),
        k0=np.array([r.k0.value(t).ravel() for t in times]),
        K_lqr=tracker.balance.K, x_up=upright_state(params),
        limits=np.asarray(params.effort_limits), smoothing=smoothing)


@dataclass
class Replanning:
    """Model-predictive: every ``period`` s re-solve the swing-up from the measured state to the
    upright over the plan's remaining time (at least ``horizon_floor`` s), warm-started from the
    last plan, and track the new plan with the original plan's TVLQR gains; after the plan's
    end, LQR. ``solve_times`` records every re-plan's wall time (s), against ``period``."""

    params: AcrobotParams
    tracking: Tracking
    period: float
    knots: int = MPC_KNOTS
    horizon_floor: float = 0.3
    solve_times: list = field(default_factory=list)
    _plan: tuple | None = field(default=None, repr=False)
    _next: float = 0.0

    def reset(self) -> None:
        self._plan, self._next = None, 0.0
        self.tracking.reset()

    def _replan(self, t: float, x: np.ndarray) -> None:
        from .solvers import solve_program
        from .swingup import SwingUpProblem
        from .transcription import HermiteSimpson, hermite_trajectories

        remaining = max(self.tracking.t_end - t, self.horizon_floor)
        problem = SwingUpProblem(self.params, knots=self.knots, duration=remaining)
        program = HermiteSimpson(problem, self.knots)
        program.prog.AddBoundingBoxConstraint(x, x, program.X[0])  # from where it is now
        ts = np.linspace(0.0, remaining, self.knots)
        if self._plan is None:  # the original plan's remainder as the first guess
            k = np.clip(np.round((t + ts) / self.tracking.dt).astype(int), 0,
                        len(self.tracking.x0) - 1)
            guess = (ts, self.tracking.x0[k], self.tracking.u0[k])
        else:
            t0, xs, us = self._plan
            times = np.clip(t + ts, t0[0], t0[-1])
            guess = (ts, np.array([np.interp(times, t0, xs[:, i]) for i in range(xs.shape[1])]).T,
                     np.array([np.interp(times, t0, us[:, i]) for i in range(us.shape[1])]).T)
        guess[1][0] = x
        program.set_initial_trajectory(*hermite_trajectories(self.params, *guess))
        begin = time.perf_counter()
        out = solve_program(program.prog, "snopt", max_iterations=50, tolerance=1e-6,
                            warm_start=True)
        self.solve_times.append(time.perf_counter() - begin)
        if out.success:
            tk, xk, uk = program.samples(out.result)
            self._plan = (t + tk, xk, uk)

    def __call__(self, t: float, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        tr = self.tracking
        if t > tr.t_end:
            return tr(t, x)
        if t >= self._next - 1e-12:
            self._replan(t, x)
            self._next = t + self.period
        if self._plan is None:
            return tr(t, x)
        t0, xs, us = self._plan
        x_ref = np.array([np.interp(t, t0, xs[:, i]) for i in range(xs.shape[1])])
        u_ref = np.array([np.interp(t, t0, us[:, i]) for i in range(us.shape[1])])
        k = min(int(round(t / tr.dt)), len(tr.K) - 1)
        u = u_ref - tr.K[k] @ _wrap(x - x_ref, tr.n)
        return np.clip(u, -tr.limits, tr.limits)


def make_controller(name: str, params: AcrobotParams, *, dt: float, plan=None,
                    progress=None):
    """The controller ``name`` (see :data:`CONTROLLERS`) designed on ``params`` (its plan:
    ``plan`` or the package's default swing-up, planned now)."""
    if name not in CONTROLLERS:
        raise ProblemError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")
    if plan is None:
        from .swingup import SwingUpProblem, plan_swingup

        if progress is not None:
            progress(f"planning the nominal swing-up for the {name} controller")
        plan = plan_swingup(SwingUpProblem(params))
        if not plan.success:
            raise ProblemError(f"no nominal swing-up to track: {plan.status}")
    from .swingup import default_duration

    scale = default_duration(params)
    smoothing = FILTER_TAU * scale if name == "tvlqr-filtered" else 0.0
    tracking = tracking_for(params, plan, dt, smoothing)
    if name == "mpc":
        period = max(dt, round(1.0 / MPC_RATE_HZ * scale / 2.0 / dt) * dt)
        return Replanning(params, tracking, period)
    return tracking


def control_period_s(controller) -> float | None:
    """How often a controller solves (s), where it does."""
    return getattr(controller, "period", None)


def solve_time_summary(times) -> dict:
    """Median and worst solve times (s) of a re-planning controller's record."""
    if not times:
        return {}
    return {"median_s": float(np.median(times)), "max_s": float(np.max(times)),
            "count": len(times)}


__all__ = ["CONTROLLERS", "Replanning", "Tracking", "control_period_s", "make_controller",
           "solve_time_summary", "tracking_for"]
