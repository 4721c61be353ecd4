"""Simulation in a Drake ``Simulator``: passive runs and open-loop replays.

The plant is continuous-time and is integrated by an error-controlled
integrator (``runge_kutta5`` by default, relative accuracy ``1e-10``). The
state is logged at a fixed period by a ``VectorLogSink``, so logged samples are
integrator step ends, not interpolations.

Also here: :func:`integrate_rk4`, a fixed-step RK4 that knows nothing of Drake,
to integrate the hand-derived ``f(x, u)`` independently.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import GetIntegrationSchemes, ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from .dynamics import ChainDynamics
from .errors import ProblemError
from .params import AcrobotParams
from .plant import load_acrobot

DEFAULT_INTEGRATOR = "runge_kutta5"
DEFAULT_ACCURACY = 1e-10
MAX_DURATION = 1000.0  # s, of one simulation
MAX_SAMPLES = 1_000_000  # logged samples of one simulation
ACCURACY_RANGE = (1e-14, 1e-2)  # the integrator's relative target accuracy
MAX_ANGLE = 1000.0  # rad, |q| of an initial state
MAX_SPEED = 1000.0  # rad/s, |v| of an initial state


@dataclass(frozen=True)
class SimulationResult:
    """A logged simulation.

    Attributes:
        t: sample times, s, shape (N,).
        x: states ``[q, v]`` (rad, rad/s) at ``t``, shape (N, 2n).
        u: torques at the actuated joints (N*m) at ``t``, shape (N, n_u).
        energy: total energy T + U (J) at ``t``, from the chain's model.
        dissipated: energy the joints' damping has taken out since ``t[0]`` (J), integrated by
            the simulator with the state (zeros for an undamped chain).
        integrator: integration scheme's name; accuracy: its target accuracy.
        wall_time_s: wall-clock time of the simulation.
    """

    params: AcrobotParams
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    energy: np.ndarray
    dissipated: np.ndarray
    integrator: str
    accuracy: float
    wall_time_s: float

    @property
    def energy_drift(self) -> float:
        """max_t |E(t) + W(t) - E(0)| / energy_scale (``params.energy_scale``, the depth of the
        potential well), with W the energy dissipated by damping: for a passive run, how well
        the simulation keeps the energy balance."""
        balance = self.energy + self.dissipated - self.energy[0]
        return float(np.max(np.abs(balance)) / self.params.energy_scale)


class DissipatedEnergy(LeafSystem):
    """Integrates the power the joints' damping dissipates, sum b_i v_i^2 (W), as a continuous
    state, so that the simulator's error control covers it too. Input: the plant's state."""

    def __init__(self, params: AcrobotParams):
        super().__init__()
        self._n, self._b = params.n_links, np.asarray(params.damping, dtype=float)
        self._state = self.DeclareVectorInputPort("x", params.n_states)
        self.DeclareContinuousState(1)
        self.DeclareVectorOutputPort("W", 1, self._output)

    def DoCalcTimeDerivatives(self, context, derivatives) -> None:
        v = self._state.Eval(context)[self._n:]
        derivatives.get_mutable_vector().SetAtIndex(0, float(self._b @ (v * v)))

    def _output(self, context, output: BasicVector) -> None:
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector())


def check_state(params: AcrobotParams, x0, name: str = "x0") -> np.ndarray:
    """``x0`` as a float array of length 2n; raises ProblemError otherwise (also for angles
    beyond +-``MAX_ANGLE`` rad or speeds beyond +-``MAX_SPEED`` rad/s)."""
    n = params.n_links
    try:
        x0 = np.asarray(x0, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ProblemError(f"{name} must be numbers, got {x0!r}") from None
    if x0.shape == (n,):
        x0 = np.concatenate([x0, np.zeros(n)])
    if x0.shape != (2 * n,) or not np.all(np.isfinite(x0)):
        raise ProblemError(
            f"{name} must be {n} finite angles (rad) or {2 * n} finite values [q, v], "
            f"got {np.asarray(x0).tolist()}"
        )
    if np.max(np.abs(x0[:n])) > MAX_ANGLE or np.max(np.abs(x0[n:])) > MAX_SPEED:
        raise ProblemError(f"{name} is outside the supported range: |q| <= {MAX_ANGLE:g} rad, "
                           f"|v| <= {MAX_SPEED:g} rad/s, got {x0.tolist()}")
    return x0


def check_integration(duration: float, accuracy: float, integrator: str, sample_dt: float) -> None:
    """Raise ProblemError for a duration outside (0, ``MAX_DURATION``] s, an accuracy outside
    ``ACCURACY_RANGE``, a logging period that gives fewer than 10 or more than ``MAX_SAMPLES``
    samples, or an unknown integration scheme."""
    for name, value in (("duration", duration), ("accuracy", accuracy), ("sample_dt", sample_dt)):
        if not isinstance(value, int | float) or not np.isfinite(value) or value <= 0:
            raise ProblemError(f"{name} must be finite and > 0, got {value!r}")
    if duration > MAX_DURATION:
        raise ProblemError(f"duration must be at most {MAX_DURATION:g} s, got {duration!r}")
    low, high = ACCURACY_RANGE
    if not low <= accuracy <= high:
        raise ProblemError(f"accuracy must be from {low:g} to {high:g} (relative), "
                           f"got {accuracy!r}")
    if sample_dt > duration / 10:
        raise ProblemError(f"sample_dt {sample_dt:g} s leaves fewer than 10 samples of a "
                           f"{duration:g} s run; use at most {duration / 10:g} s")
    if duration / sample_dt > MAX_SAMPLES:
        raise ProblemError(f"sample_dt {sample_dt:g} s gives {duration / sample_dt:.3g} samples "
                           f"of a {duration:g} s run; at most {MAX_SAMPLES:g} are kept: use at "
                           f"least {duration / MAX_SAMPLES:.3g} s")
    if integrator not in GetIntegrationSchemes():
        raise ProblemError(
            f"unknown integrator {integrator!r}; choose one of {', '.join(GetIntegrationSchemes())}"
        )


def run_simulation(
    builder: DiagramBuilder,
    plant,
    *,
    params: AcrobotParams,
    x0: np.ndarray,
    duration: float,
    u_port=None,
    accuracy: float = DEFAULT_ACCURACY,
    integrator: str = DEFAULT_INTEGRATOR,
    sample_dt: float = 0.01,
    progress: Callable[[str], None] | None = None,
) -> SimulationResult:
    """Build the diagram, simulate from ``x0`` for ``duration`` s and log state and input.

    ``u_port`` is the output port wired to the plant's actuation input (logged as
    ``u``); with ``None`` the actuation input is fixed at zero (a passive run).
    ``progress`` (optional) hears how far the simulation is, every ``PROGRESS_S`` s of wall
    time.
    """
    check_integration(duration, accuracy, integrator, sample_dt)
    x_log = LogVectorOutput(plant.get_state_output_port(), builder, sample_dt)
    u_log = LogVectorOutput(u_port, builder, sample_dt) if u_port is not None else None
    w_log = None
    if any(params.damping):
        meter = builder.AddSystem(DissipatedEnergy(params))
        builder.Connect(plant.get_state_output_port(), meter.get_input_port(0))
        w_log = LogVectorOutput(meter.get_output_port(0), builder, sample_dt)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositionsAndVelocities(plant_context, x0)
    if u_port is None and params.n_inputs:
        plant.get_actuation_input_port().FixValue(plant_context, np.zeros(params.n_inputs))
    ResetIntegratorFromFlags(simulator, integrator, max_step_size=0.1)
    simulator.get_mutable_integrator().set_target_accuracy(accuracy)
    start = time.perf_counter()
    if progress is not None:
        simulator.set_monitor(_progress_monitor(progress, duration, start))
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - start
    log = x_log.FindLog(context)
    t, x = log.sample_times(), log.data().T
    if u_log is None:
        u = np.zeros((len(t), params.n_inputs))
    else:
        u = u_log.FindLog(context).data().T
    model = ChainDynamics(params)
    energy = np.array([model.total_energy(xi) for xi in x])
    dissipated = np.zeros(len(t)) if w_log is None else w_log.FindLog(context).data()[0]
    return SimulationResult(params, t, x, u, energy, dissipated, integrator, accuracy, wall)


PROGRESS_S = 2.0


def _progress_monitor(say: Callable[[str], None], duration: float, start: float):
    """A ``Simulator`` monitor that says how far the simulation is, at most every
    ``PROGRESS_S`` s of wall time."""
    from pydrake.systems.framework import EventStatus

    last = [start]

    def monitor(context):
        now = time.perf_counter()
        if now - last[0] >= PROGRESS_S:
            last[0] = now
            t = context.get_time()
            say(f"simulated {t:.3g} of {duration:g} s ({100 * t / duration:.0f} %), "
                f"{now - start:.0f} s")
        return EventStatus.Succeeded()

    return monitor


def simulate_passive(
    params: AcrobotParams,
    *,
    x0,
    duration: float = 10.0,
    accuracy: float = DEFAULT_ACCURACY,
    integrator: str = DEFAULT_INTEGRATOR,
    sample_dt: float = 0.01,
    progress: Callable[[str], None] | None = None,
) -> SimulationResult:
    """Simulate the unactuated chain (u = 0) from ``x0`` for ``duration`` s.

    ``x0`` is ``[q, v]`` or just ``q`` (then v = 0); the note's runs start at
    ``q = [pi/3, 0]`` and ``[pi/3, 0, 0]``.
    """
    x0 = check_state(params, x0)
    check_integration(duration, accuracy, integrator, sample_dt)
    builder = DiagramBuilder()
    plant = load_acrobot(params=params, builder=builder).plant
    return run_simulation(
        builder, plant, params=params, x0=x0, duration=duration,
        accuracy=accuracy, integrator=integrator, sample_dt=sample_dt, progress=progress,
    )


def replay_open_loop(
    params: AcrobotParams,
    *,
    u_trajectory: PiecewisePolynomial,
    x0,
    duration: float | None = None,
    accuracy: float = DEFAULT_ACCURACY,
    integrator: str = DEFAULT_INTEGRATOR,
    sample_dt: float = 1e-3,
) -> SimulationResult:
    """Feed the planned torques ``u_trajectory`` (N*m vs s) open-loop to the plant.

    A ``TrajectorySource`` drives the actuation port; past the trajectory's end
    it holds the last value. ``duration`` defaults to the trajectory's end time.
    """
    x0 = check_state(params, x0)
    duration = u_trajectory.end_time() if duration is None else duration
    builder = DiagramBuilder()
    plant = load_acrobot(params=params, builder=builder).plant
    source = builder.AddSystem(TrajectorySource(u_trajectory, 0, True))
    builder.Connect(source.get_output_port(0), plant.get_actuation_input_port())
    return run_simulation(
        builder, plant, params=params, x0=x0, duration=duration, u_port=source.get_output_port(0),
        accuracy=accuracy, integrator=integrator, sample_dt=sample_dt,
    )


def integrate_rk4(
    f: Callable[[float, np.ndarray], np.ndarray], x0, t: np.ndarray
) -> np.ndarray:
    """Classical fixed-step RK4 of ``xdot = f(t, x)`` over the grid ``t``; returns
    (N, *x0.shape). ``x0`` may be a batch (B, n) of states that ``f`` takes at once."""
    x = np.empty((len(t),) + np.shape(x0))
    x[0] = x0
    for k in range(len(t) - 1):
        h, tk, xk = t[k + 1] - t[k], t[k], x[k]
        k1 = f(tk, xk)
        k2 = f(tk + h / 2, xk + h / 2 * k1)
        k3 = f(tk + h / 2, xk + h / 2 * k2)
        k4 = f(tk + h, xk + h * k3)
        x[k + 1] = xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


@dataclass(frozen=True)
class ReplayReport:
    """How far a replay strays from the plan.

    Attributes:
        final_error: max |x_replay(T) - x_goal| at the plan's end T (rad, rad/s).
        final_angle_error: the same over the angles only (rad).
        drift_time_s: first time the replayed angles leave the planned ones by more
            than ``threshold`` rad (max over joints), or None if they never do.
        max_angle_deviation: max over the plan's span of |q_replay - q_plan| (rad).
        threshold: the drift threshold used (rad).
    """

    final_error: float
    final_angle_error: float
    drift_time_s: float | None
    max_angle_deviation: float
    threshold: float

    def to_dict(self) -> dict:
        return {
            "final_error": self.final_error,
            "final_angle_error_rad": self.final_angle_error,
            "drift_time_s": self.drift_time_s,
            "max_angle_deviation_rad": self.max_angle_deviation,
            "drift_threshold_rad": self.threshold,
        }


def compare_to_plan(sim: SimulationResult, x_plan, x_goal, t_end: float,
                    threshold: float = 0.1) -> ReplayReport:
    """Compare a replay with the planned state trajectory ``x_plan`` (a Drake trajectory)."""
    n = sim.params.n_links
    within = sim.t <= t_end + 1e-9
    t = sim.t[within]
    planned = np.array([x_plan.value(ti).ravel()[:n] for ti in t])
    deviation = np.max(np.abs(sim.x[within, :n] - planned), axis=1)
    over = np.nonzero(deviation > threshold)[0]
    k_end = int(np.argmin(np.abs(sim.t - t_end)))
    err = np.abs(sim.x[k_end] - np.asarray(x_goal))
    return ReplayReport(
        final_error=float(np.max(err)),
        final_angle_error=float(np.max(err[:n])),
        drift_time_s=float(t[over[0]]) if len(over) else None,
        max_angle_deviation=float(np.max(deviation)),
        threshold=threshold,
    )
