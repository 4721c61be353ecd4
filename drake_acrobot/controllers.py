"""Controllers for the robustness protocol, by name, tabulated so that any worker can run them.

Every controller is designed once on the *nominal* chain and then only sees measured states:
``reset()`` before a run, ``controller(t, x) -> u`` (N*m at the actuated joints, saturated at
their limits) every control step. Each is a small picklable object of NumPy arrays (Drake's
trajectories sampled on the protocol's time grid), so a sweep ships it to its workers once.

* ``tvlqr``: the package's swing-up plan, tracked by TVLQR (Drake's
  ``FiniteHorizonLinearQuadraticRegulator`` on the plant), then balanced by LQR at the upright
  (:mod:`drake_acrobot.control`): the closed loop of ``swingup --track``.
* ``energy``: no plan: Spong's swing-up (energy shaping, the elbow held straight by partial
  feedback linearization on the nominal model) until the state enters the LQR's region at the
  upright, then LQR; back to swinging if it leaves. The speeds it uses are backward
  differences of the measured angles. For 2-link acrobots with an actuated elbow; it also
  swings up again after a perturbation throws the chain down, which tracking cannot.
* ``mpc``: re-plans from the measured state at ``MPC_RATE_HZ``: the remaining swing-up solved
  again (the NumPy Hermite-Simpson transcription, warm-started from the last plan, at the
  package's default knot density for the time left), tracked by the TVLQR gains of the
  original plan in between; a re-plan whose knots miss the nominal dynamics by more than
  ``MPC_ACCEPT`` is not used; each solve's time is recorded against its control period
  (``solve_times``).
* ``adaptive``: ``tvlqr`` for the first ``ADAPTIVE_FRACTION`` of the swing, recording the
  measured angles and the commanded torques; then the chain is identified from them by
  least squares (:mod:`drake_acrobot.identification`) and, if the nominal chain does not
  explain them, the rest of the swing is planned again on the identified chain and tracked
  by TVLQR and LQR designed on it (one re-plan, seconds long: not real-time).
* ``adaptive-energy``: ``energy``, identifying the chain the same way on its first
  ``ADAPTIVE_FRACTION`` of the chain's pendulum time and then going on with the identified
  chain's feedback linearization, energy and LQR (milliseconds: no re-plan).

The adaptive controllers, too, are designed on the nominal chain alone: what they learn of the
true one comes from the run's own measurements.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from .dynamics import actuation_matrix
from .errors import ProblemError
from .params import AcrobotParams, upright_state

CONTROLLERS = ("tvlqr", "energy", "mpc", "adaptive", "adaptive-energy")
PLANNED = ("tvlqr", "mpc", "adaptive")  # the controllers that track a swing-up plan
ADAPTIVE_FRACTION = 0.25
"""The ``adaptive`` controller identifies the chain on this fraction of the plan's swing."""
ADAPTIVE_GAIN = 0.4
"""... and uses the identified chain only if its torque residual on that data is below this
times the nominal chain's (else the data do not say the nominal model is wrong, or say it is
wrong in a way the chain cannot represent). Measured on the protocol's cases: parameter
errors and latency leave 0.0003-0.02 of the nominal residual, the rotor inertia (which the
chain cannot represent) 0.28-0.31, a slow motor (k 0.1-0.4) 0.52-0.64, torque noise about 1;
at 0.7 ``adaptive-energy`` took the slow motor for a latency and lost 4 of its 21 levels."""
ADAPTIVE_LATENCY = 0.05
"""s: ``adaptive-energy`` also estimates the measurement's latency, up to this (for the DFKI
acrobot's pendulum time; scaled), and predicts the state across it."""
ADAPTIVE_DENSITY = 3
"""... and re-plans the rest of the swing on this many times the package's default knot
density (measured, default 2-link, from 1 s: at 1 x and 2 x the re-plan's worst segment
missed the identified dynamics by 0.52 and 0.03-0.16 rad; at 3 x by 0.006-0.044)."""
MPC_RATE_HZ = 20.0  # re-plans a second (of the chain's pendulum time scaled)
MPC_ACCEPT = 0.05
"""rad, rad/s: a re-plan is tracked only if each of its segments, integrated on its own on the
nominal model, lands this close to the next knot (5 x the mesh tolerance, the only value
measured: on nominal runs the re-plans' worst segments were 0.1-0.5 mid-swing, mostly below
0.01 near the end). Without it, and on 21 knots, the default 2-link acrobot fell even on its
nominal model (docs/benchmarks.md)."""
# Energy shaping, for the DFKI acrobot, scaled to a chain by its pendulum time and torque
# limit (docs/benchmarks.md has the measurements behind them).
ENERGY_GAINS = {"k_e": 5.0, "k_p": 50.0, "k_d": 5.0}  # N*m/(J rad/s), 1/s^2, 1/s
ENERGY_LQR_R = 10.0  # LQR weights diag(10, 10, 1, 1) on (q, v), this on u
ENERGY_ENTER, ENERGY_LEAVE = 0.003, 0.02  # LQR region: x'Sx below this x the hanging state's
DFKI_SWING = 7.647069865990195  # J: the DFKI acrobot's energy, upright over hanging
ENERGY_KICK = 0.2  # rad: the elbow's first reference when at rest (no energy to shape yet)


def _wrap(e: np.ndarray, n: int) -> np.ndarray:
    e = e.copy()
    e[..., :n] = (e[..., :n] + np.pi) % (2 * np.pi) - np.pi
    return e


@dataclass
class Tracking:
    """TVLQR about a plan sampled every ``dt`` s up to ``t_end``, then LQR about the upright;
    saturated. ``u = u0_k - K_k wrap(x - x0_k) - k0_k`` (k = round(t / dt)), then
    ``u = -K_lqr wrap(x - x_up)``. (A low-pass filter on the speeds was tried and dropped:
    docs/benchmarks.md.)"""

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

    def reset(self) -> None:
        """Nothing to forget: the law is a function of (t, x) alone."""

    def reference(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The plan's (x, u) samples nearest to ``times`` (s; clipped to the plan)."""
        k = np.clip(np.round(np.asarray(times) / self.dt).astype(int), 0, len(self.x0) - 1)
        return self.x0[k], self.u0[k]

    def __call__(self, t: float, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if t <= self.t_end:
            k = min(int(round(t / self.dt)), len(self.x0) - 1)
            u = self.u0[k] - self.K[k] @ _wrap(x - self.x0[k], self.n) - self.k0[k]
        else:
            u = -self.K_lqr @ _wrap(x - self.x_up, self.n)
        return np.clip(u, -self.limits, self.limits)


def tracking_for(params: AcrobotParams, plan, dt: float) -> Tracking:
    """The TVLQR + LQR closed loop of ``plan`` (:func:`drake_acrobot.control.design_tracking`),
    sampled every ``dt`` s from the plan's start (its time 0 the plan's first knot)."""
    from .control import design_tracking

    tracker = design_tracking(params, plan)
    r = tracker.result
    t0 = plan.x_trajectory.start_time()
    t_end = tracker.t_end - t0
    times = t0 + np.arange(0.0, t_end + dt / 2, dt)
    return Tracking(
        n=params.n_links, dt=dt, t_end=t_end,
        x0=np.array([r.x0.value(t).ravel() for t in times]),
        u0=np.array([r.u0.value(t).ravel() for t in times]),
        K=np.array([r.K.value(t) for t in times]),
        k0=np.array([r.k0.value(t).ravel() for t in times]),
        K_lqr=tracker.balance.K, x_up=upright_state(params),
        limits=np.asarray(params.effort_limits))


def solve_remaining(params: AcrobotParams, x: np.ndarray, remaining: float, knots: int,
                    guess_x: np.ndarray, guess_u: np.ndarray, *, max_iterations: int,
                    check: bool = True):
    """The swing-up from ``x`` to the upright in ``remaining`` s on ``knots`` uniform knots by
    SNOPT, warm-started from ``guess_x``, ``guess_u`` at those knots (the first state replaced
    by ``x``). Returns (the solver's outcome, the knots (t, x, u) or None if it failed, their
    worst segment error on ``params``' dynamics (None unchecked or failed), the seconds from
    the solve's start to the end of its check)."""
    from .accuracy import knot_integration_errors
    from .solvers import solve_program
    from .swingup import SwingUpProblem
    from .transcription import HermiteSimpson, hermite_trajectories

    program = HermiteSimpson(SwingUpProblem(params, knots=knots, duration=remaining), knots)
    program.start.evaluator().set_bounds(x, x)  # from where it is now
    ts = np.linspace(0.0, remaining, knots)
    guess_x = np.array(guess_x, dtype=float)
    guess_x[0] = x
    program.set_initial_trajectory(*hermite_trajectories(params, ts, guess_x, guess_u))
    begin = time.perf_counter()
    out = solve_program(program.prog, "snopt", max_iterations=max_iterations, tolerance=1e-6,
                        warm_start=True)
    samples, worst = None, None
    if out.success:
        samples = program.samples(out.result)
        if check:
            worst = float(np.max(knot_integration_errors(params, *samples)))
    return out, samples, worst, time.perf_counter() - begin


@dataclass
class Replanning:
    """Model-predictive: every ``period`` s re-solve the swing-up from the measured state to the
    upright over the plan's remaining time (at least ``horizon_floor`` s), warm-started from the
    last plan, and track the new plan with the original plan's TVLQR gains; after the plan's
    end, LQR. ``knots``: of every re-plan (None: :func:`~drake_acrobot.swingup.default_knots`
    for the time left). A re-plan whose knots miss the nominal dynamics by more than
    ``accept`` (rad, rad/s; None: no check) is not used. ``solve_times`` records every
    re-plan's wall time (s), against ``period``; ``solve_failures`` counts the re-plans that
    failed and ``solve_rejections`` those rejected (the last plan is tracked on)."""

    params: AcrobotParams
    tracking: Tracking
    period: float
    knots: int | None = None
    horizon_floor: float = 0.3
    accept: float | None = MPC_ACCEPT
    solve_times: list = field(default_factory=list)
    solve_failures: int = 0
    solve_rejections: int = 0
    _plan: tuple | None = field(default=None, repr=False)
    _next: float = 0.0

    def reset(self) -> None:
        self._plan, self._next = None, 0.0
        self.solve_times, self.solve_failures, self.solve_rejections = [], 0, 0
        self.tracking.reset()

    def solve_record(self) -> dict:
        """Since the last reset: the re-plans, their median and worst wall time (s; NaN with
        none), how many took longer than ``period`` (not real-time there), how many failed and
        how many were rejected as inaccurate."""
        times = np.asarray(self.solve_times, dtype=float)
        some = len(times) > 0
        return {"control_period_s": self.period, "solves": len(times),
                "solve_median_s": float(np.median(times)) if some else float("nan"),
                "solve_max_s": float(np.max(times)) if some else float("nan"),
                "solves_over_period": int(np.sum(times > self.period)),
                "solves_failed": self.solve_failures, "solves_rejected": self.solve_rejections}

    def _replan(self, t: float, x: np.ndarray) -> None:
        from .swingup import default_knots

        remaining = max(self.tracking.t_end - t, self.horizon_floor)
        knots = self.knots or default_knots(self.params, remaining)
        ts = np.linspace(0.0, remaining, knots)
        if self._plan is None:  # the original plan's remainder as the first guess
            guess = self.tracking.reference(t + ts)
        else:
            t0, xs, us = self._plan
            times = np.clip(t + ts, t0[0], t0[-1])
            guess = (np.array([np.interp(times, t0, xs[:, i]) for i in range(xs.shape[1])]).T,
                     np.array([np.interp(times, t0, us[:, i]) for i in range(us.shape[1])]).T)
        out, samples, worst, seconds = solve_remaining(
            self.params, x, remaining, knots, *guess, max_iterations=50,
            check=self.accept is not None)
        self.solve_times.append(seconds)  # the check is part of it
        if not out.success:
            self.solve_failures += 1
        elif worst is not None and not worst <= self.accept:  # NaN too
            self.solve_rejections += 1
        else:
            tk, xk, uk = samples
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


@dataclass
class EnergyShaping:
    """Spong's swing-up and LQR at the upright, for a 2-link acrobot driven at the elbow.

    Swinging: ``u = (y + a2 h1) / a3 + h2 - k_e (E - E_up) v2``, with ``y = -k_p q2 - k_d v2``
    (the elbow's acceleration; wrapped ``q2``), ``[a1 a2; a2 a3] = M^-1`` and
    ``h = C v - tau_g + b v`` of the nominal model, ``E`` its energy and ``E_up`` the upright's
    (J). Balancing: ``u = -K wrap(x - x_up)`` while ``x'Sx`` is below ``enter`` (then below
    ``leave``). Speeds: backward differences of the measured angles between calls, where
    ``difference`` (the measured speeds on the first call). Saturated at ``limits``."""

    dynamics: object
    K: np.ndarray
    S: np.ndarray
    x_up: np.ndarray
    limits: np.ndarray
    k_e: float
    k_p: float
    k_d: float
    enter: float
    leave: float
    E_up: float
    difference: bool = True
    _balancing: bool = False
    _last: tuple | None = field(default=None, repr=False)

    def reset(self) -> None:
        self._balancing, self._last = False, None

    def _estimate(self, t: float, x: np.ndarray) -> np.ndarray:
        """x with its speeds replaced by the backward difference of the last two measured
        angles (on the first call, the measured speeds); a second-order one scored lower on
        the protocol (docs/benchmarks.md)."""
        if not self.difference:
            return x
        last, self._last = self._last, (t, x[:2].copy())
        if last is not None and t > last[0]:
            x = np.r_[x[:2], (x[:2] - last[1]) / (t - last[0])]
        return x

    def __call__(self, t: float, x) -> np.ndarray:
        return self.law(self._estimate(t, np.asarray(x, dtype=float)))

    def law(self, x: np.ndarray) -> np.ndarray:
        """The torque at the estimated state ``x`` (switching between swinging and balancing)."""
        e = _wrap(x - self.x_up, 2)
        cost = float(e @ self.S @ e)
        self._balancing = cost < (self.leave if self._balancing else self.enter)
        if self._balancing:
            return np.clip(-self.K @ e, -self.limits, self.limits)
        d, q, v = self.dynamics, x[:2], x[2:]
        h = d.bias_term(q, v) - d.gravity_torque(q) - d.damping_torque(v)
        M_inv = np.linalg.inv(d.mass_matrix(q))
        E = d.total_energy(x)
        q2 = (q[1] + np.pi) % (2 * np.pi) - np.pi
        reference = ENERGY_KICK if np.max(np.abs(v)) < 1e-9 and E < self.E_up else 0.0
        y = -self.k_p * (q2 - reference) - self.k_d * v[1]
        u = (y + M_inv[0, 1] * h[0]) / M_inv[1, 1] + h[1] - self.k_e * (E - self.E_up) * v[1]
        return np.clip(np.array([u]), -self.limits, self.limits)


def identify(params: AcrobotParams, seen: list, x: np.ndarray, dt: float,
             gain: float = ADAPTIVE_GAIN, max_lag: int = 0
             ) -> tuple[AcrobotParams | None, dict]:
    """The chain identified from ``seen`` (``(t, x, u)`` of every control step so far) and the
    state ``x`` now: (its params, or None where the nominal chain should stay; a record of the
    fit and why). The identified chain is used only if the nominal one misses the data by
    more than 1 % of the largest effort limit (RMS) and the fit's residual is below ``gain``
    times the nominal's. ``max_lag``: also estimate the measurement's latency, up to this
    many steps (``record["lag"]``; :func:`~drake_acrobot.identification.fit_latency`)."""
    from .identification import fit_latency

    n = params.n_links
    qs = np.array([s[1][:n] for s in seen] + [x[:n]])
    us = np.array([s[2] for s in seen])
    est = fit_latency(params, qs, us, dt, max_lag)
    record = {"residual": est.residual, "nominal_residual": est.nominal_residual,
              "lag": est.lag}
    if est.nominal_residual <= 0.01 * max(params.effort_limits):
        record["why"] = "the nominal chain explains the data"
    elif est.params is None:
        record["why"] = "no physical chain has the fitted parameters"
    elif not est.residual < gain * est.nominal_residual:
        record["why"] = "the fit is not clearly better than the nominal chain"
    else:
        record["params"] = est.params.to_dict()
        return est.params, record
    return None, record


@dataclass
class Adaptive:
    """Identify, re-plan, track: the nominal plan's tracking for its first ``t_id`` s while
    recording what is measured and commanded; then the chain is identified from that
    (:func:`identify`) and, where the data say the nominal chain is wrong, the rest of the
    swing-up is planned again on the identified chain from the measured state (warm-started
    from the nominal plan's remainder, at ``density`` times the default knot density) and
    tracked by TVLQR, then LQR, both designed on the identified chain. Otherwise, or if that
    plan fails or misses the identified dynamics by more than ``accept``, the nominal tracking
    goes on. ``record`` says what happened: the fit, and the wall time of identifying and
    re-planning (s), which the simulation waits for (not real-time: seconds, mid-swing)."""

    params: AcrobotParams
    tracking: Tracking
    t_id: float
    gain: float = ADAPTIVE_GAIN
    accept: float = MPC_ACCEPT
    density: int = ADAPTIVE_DENSITY
    record: dict = field(default_factory=dict)
    _seen: list = field(default_factory=list, repr=False)
    _active: Tracking | None = field(default=None, repr=False)
    _t0: float | None = None

    def reset(self) -> None:
        self.record, self._seen, self._active, self._t0 = {}, [], None, None

    def solve_record(self) -> dict:
        """The identification's outcome: used or not, why, the fit's residuals and the wall time
        of identifying and re-planning (s)."""
        return {"adaptive": dict(self.record)}

    def _identify(self, t: float, x: np.ndarray) -> None:
        begin = time.perf_counter()
        params, record = identify(self.params, self._seen, x, self.tracking.dt, self.gain)
        self.record.update(record, t_id=t)
        if params is not None:
            self._active = self._replan(params, t, x)
        self.record["used"] = self._active is not None
        self.record["seconds"] = time.perf_counter() - begin
        self._t0 = t

    def _replan(self, params: AcrobotParams, t: float, x: np.ndarray) -> Tracking | None:
        from types import SimpleNamespace

        from .swingup import default_knots
        from .transcription import hermite_trajectories

        remaining = max(self.tracking.t_end - t, 0.3)
        knots = self.density * (default_knots(params, remaining) - 1) + 1
        guess = self.tracking.reference(t + np.linspace(0.0, remaining, knots))
        out, samples, worst, _ = solve_remaining(params, x, remaining, knots, *guess,
                                                 max_iterations=500)
        if not out.success:
            self.record["why"] = f"re-plan failed: {out.status}"
            return None
        self.record["replan_worst_segment"] = worst
        if not worst <= self.accept:
            self.record["why"] = "re-plan misses the identified dynamics"
            return None
        x_traj, u_traj = hermite_trajectories(params, *samples)
        return tracking_for(params, SimpleNamespace(x_trajectory=x_traj, u_trajectory=u_traj),
                            self.tracking.dt)

    def __call__(self, t: float, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if self._t0 is None and t >= self.t_id - 1e-12 and self._seen:
            self._identify(t, x)
        if self._t0 is None:
            u = self.tracking(t, x)
            self._seen.append((t, x.copy(), u.copy()))
            return u
        if self._active is None:
            return self.tracking(t, x)
        return self._active(t - self._t0, x)


@dataclass
class AdaptiveEnergy:
    """``energy`` that identifies the chain on its first ``t_id`` s of swinging (as
    :class:`Adaptive` does, :func:`identify`) and, where the data say the nominal chain is
    wrong, goes on with the partial feedback linearization, the upright's energy and the LQR
    of the identified chain (the nominal gains kept). ``record`` says what happened."""

    energy: EnergyShaping
    params: AcrobotParams
    t_id: float
    dt: float
    gain: float = ADAPTIVE_GAIN
    max_lag: int = 0
    record: dict = field(default_factory=dict)
    _seen: list = field(default_factory=list, repr=False)
    _done: bool = False
    _now: EnergyShaping | None = field(default=None, repr=False)
    _lag: int = 0
    _f: object = field(default=None, repr=False)
    _sent: list = field(default_factory=list, repr=False)

    def reset(self) -> None:
        """Back to the nominal chain's law (``energy`` itself is never changed)."""
        self._now = replace(self.energy)
        self._now.reset()
        self.record, self._seen, self._done = {}, [], False
        self._lag, self._f, self._sent = 0, None, []

    def _predict(self, x: np.ndarray) -> np.ndarray:
        """``x``, measured ``_lag`` steps late, carried to now through the identified chain
        under the torques sent since (RK4 at the control step)."""
        from .robustness import rk4_step

        B = actuation_matrix(self.params)
        for u in self._sent[-self._lag:]:
            x = rk4_step(self._f, x, B @ u, self.dt)
        return x

    def solve_record(self) -> dict:
        return {"adaptive": dict(self.record)}

    def _identify(self, t: float, x: np.ndarray) -> None:
        from .robustness import TruePlant

        begin = time.perf_counter()
        params, record = identify(self.params, self._seen, x, self.dt, self.gain,
                                  max_lag=self.max_lag)
        self.record.update(record, t_id=t, used=params is not None)
        if params is not None:
            new = energy_shaping_for(params)
            self._now = replace(self._now, dynamics=new.dynamics, K=new.K, S=new.S,
                                E_up=new.E_up, enter=new.enter, leave=new.leave)
            self._lag = record["lag"]
            self._f = TruePlant.nominal(params).dynamics()
        self.record["seconds"] = time.perf_counter() - begin
        self._done = True

    def __call__(self, t: float, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if self._now is None:
            self.reset()
        if not self._done and t >= self.t_id - 1e-12 and self._seen:
            self._identify(t, x)
        x = self._now._estimate(t, x)
        if self._lag:
            x = self._predict(x)
        u = self._now.law(x)
        if not self._done:
            self._seen.append((t, x.copy(), u.copy()))
        self._sent = (self._sent + [u])[-max(self.max_lag, 1):]
        return u


def energy_shaping_for(params: AcrobotParams) -> EnergyShaping:
    """The ``energy`` controller of ``params``: gains :data:`ENERGY_GAINS` scaled by the
    chain's pendulum time ``s`` (:func:`~drake_acrobot.swingup.default_duration` over the
    DFKI acrobot's 2 s) and torque limit ``c`` (over its 6 N*m): ``k_p / s^2``, ``k_d / s``,
    ``k_e c s / e`` (``e``: the energy from hanging to upright over the DFKI acrobot's); LQR
    with Q = diag(10, 10, s^2, s^2), R = :data:`ENERGY_LQR_R` / c^2.

    Raises:
        ProblemError: the chain is not a 2-link acrobot driven at the elbow.
    """
    from .control import design_balance
    from .dynamics import ChainDynamics
    from .robustness import Scales

    check_controller("energy", params)
    scales = Scales.of(params)
    s, c = scales.time, scales.torque
    dynamics = ChainDynamics(params)
    x_up = upright_state(params)
    swing = dynamics.total_energy(x_up) - dynamics.total_energy(np.zeros(4))
    balance = design_balance(params, Q=np.diag([10.0, 10.0, s**2, s**2]),
                             R=ENERGY_LQR_R / c**2 * np.eye(1))
    hanging = np.array([np.pi, 0.0, 0.0, 0.0])
    e_hang = float(hanging @ balance.S @ hanging)
    g = ENERGY_GAINS
    return EnergyShaping(
        dynamics=dynamics, K=balance.K, S=balance.S, x_up=x_up,
        limits=np.asarray(params.effort_limits), k_e=g["k_e"] * c * s / (swing / DFKI_SWING),
        k_p=g["k_p"] / s**2, k_d=g["k_d"] / s, enter=ENERGY_ENTER * e_hang,
        leave=ENERGY_LEAVE * e_hang, E_up=dynamics.total_energy(x_up))


def check_controller(name: str, params: AcrobotParams) -> None:
    """Raise :class:`ProblemError` (naming the problem) unless ``name`` is a controller that
    applies to ``params``: before any work is done."""
    if name not in CONTROLLERS:
        raise ProblemError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")
    elbow_driven = params.n_links == 2 and tuple(params.actuated_joints) == (2,)
    if name in ("energy", "adaptive-energy") and not elbow_driven:
        raise ProblemError(f"the {name} controller is for 2-link acrobots driven at the elbow "
                           f"(this chain: {params.n_links} links, actuated joints "
                           f"{list(params.actuated_joints)})")


def make_controller(name: str, params: AcrobotParams, *, dt: float, plan=None,
                    progress=None):
    """The controller ``name`` (see :data:`CONTROLLERS`) designed on ``params`` (its plan:
    ``plan`` or the package's default swing-up, planned now)."""
    check_controller(name, params)
    if name == "energy":
        return energy_shaping_for(params)
    if name == "adaptive-energy":
        from .swingup import default_duration

        scale = default_duration(params)
        t_id = round(ADAPTIVE_FRACTION * scale / dt) * dt
        max_lag = round(ADAPTIVE_LATENCY * scale / 2.0 / dt)  # 2 s: the DFKI acrobot's
        return AdaptiveEnergy(energy_shaping_for(params), params, t_id=t_id, dt=dt,
                              max_lag=max_lag)
    if plan is None:
        from .swingup import SwingUpProblem, plan_swingup

        if progress is not None:
            progress(f"planning the nominal swing-up for the {name} controller")
        plan = plan_swingup(SwingUpProblem(params))
        if not plan.success:
            raise ProblemError(f"no nominal swing-up to track: {plan.status}")
    from .swingup import default_duration

    scale = default_duration(params)
    tracking = tracking_for(params, plan, dt)
    if name == "mpc":
        period = max(dt, round(1.0 / MPC_RATE_HZ * scale / 2.0 / dt) * dt)
        return Replanning(params, tracking, period)
    if name == "adaptive":
        return Adaptive(params, tracking, t_id=round(ADAPTIVE_FRACTION * tracking.t_end / dt) * dt)
    return tracking


__all__ = ["CONTROLLERS", "PLANNED", "Adaptive", "AdaptiveEnergy", "EnergyShaping", "Replanning",
           "Tracking", "check_controller", "energy_shaping_for", "identify", "make_controller",
           "solve_remaining", "tracking_for"]
