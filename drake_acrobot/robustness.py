"""The double_pendulum project's robustness protocol, for any chain, on the package's plant.

The DFKI double_pendulum project scores acrobot controllers in simulation (its
``leaderboard/acrobot/robustness_v2``): from hanging at rest, 10 s at 2 ms steps of RK4, a
controller succeeds if the final state, angles wrapped, is within (0.35 rad, 1 rad/s) of
upright at rest in every coordinate. Six criteria, each a success fraction:

* ``model``: the simulated plant differs from the nominal one the controller was designed on,
  one parameter at a time, 21 values each: per link ``m{k}r{k}`` (its first moment, the mass
  kept), ``I{k}`` (its inertia about the joint), ``m{k}`` for k >= 2 (the mass, its first moment
  and inertia about the joint kept: the project's plant keeps them), all 0.75 to 1.25 times
  nominal; viscous damping ``b{k}`` -0.1 to 0.1 N*m*s/rad and Coulomb friction ``cf{k}`` -0.2 to
  0.2 N*m (smoothed, ``cf arctan(100 v)``, as the project's plant does) added; ``Ir``, the motors'
  rotor inertia, 0 to 1e-4 kg*m^2 behind a gear ratio of 6 (every joint has a motor whose rotor
  the previous link carries, turning at ``omega_{k-1} - 6 v_k``, as in the project's plant);
* ``measurement_noise``: Gaussian noise on the measured speeds, sigma 0 to 0.5 rad/s;
* ``u_noise``: Gaussian noise on the applied torques, sigma 0 to 1.1 N*m;
  (each a level of 21 run 10 times with seeded noise; a level counts if over half succeed)
* ``u_responsiveness``: the motor applies ``u_prev + k (u - u_prev)``, k 0.1 to 2.0;
* ``delay``: the controller sees the state of 0 to 0.04 s earlier;
* ``perturbation``: 50 seeded profiles of 3 Gaussian torque pulses per joint, 0.5 to 5 N*m,
  sigma 0.05 to 0.1 s, at least 1 s apart.

The overall score is the mean of the six. For the DFKI acrobot (``chains.dfki_acrobot``) this
is the project's protocol exactly. For another chain the ranges are scaled to it
(:class:`Scales`): torques by its largest effort limit over the DFKI acrobot's 6 N*m, times by
its pendulum time over the DFKI acrobot's (``default_duration``), speeds inversely, rotor
inertia by its last link's inertia about its joint over the DFKI acrobot's.

The plant is the package's own (:class:`TruePlant`: the chain's equations, which the tests hold
to Drake's ``MultibodyPlant`` to 1e-10, plus the protocol's damping, friction and rotor
inertia, which Drake's continuous plant cannot represent: negative damping, Coulomb friction, a
rotor carried by the previous link), integrated by RK4 at the protocol's step as the project
does. Every case is a pure function of the chain, the controller and the case
(:func:`run_case`), so that any executor, a Dask cluster's included, may run it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from .dynamics import actuation_matrix, chain_terms
from .errors import ProblemError
from .params import AcrobotParams, upright_state

CRITERIA = ("model", "measurement_noise", "u_noise", "u_responsiveness", "delay",
            "perturbation")
GEAR_RATIO = 6.0  # the DFKI acrobot's motors
DFKI_TORQUE = 6.0  # N*m, its elbow's limit
DFKI_DURATION = 2.0  # s, the package's default swing-up duration for it (its pendulum time)
DFKI_DISTAL_INERTIA = 0.05086984812807257  # kg*m^2, its elbow link about the elbow


@dataclass(frozen=True)
class Scales:
    """How the protocol's ranges scale to a chain (all 1 for the DFKI acrobot): torques (N*m),
    times (s), speeds (rad/s, the inverse of time) and rotor inertia (kg*m^2)."""

    torque: float = 1.0
    time: float = 1.0
    inertia: float = 1.0

    @property
    def speed(self) -> float:
        return 1.0 / self.time

    @classmethod
    def of(cls, params: AcrobotParams) -> Scales:
        from .swingup import default_duration

        limits = [x for x in params.torque_limit if x is not None]
        if not limits:
            raise ProblemError("the robustness protocol needs effort limits on the actuated "
                               "joints (its torques scale with them)")
        distal = params.inertias[-1] + params.masses[-1] * params.com[-1] ** 2
        return cls(torque=max(limits) / DFKI_TORQUE,
                   time=default_duration(params) / DFKI_DURATION,
                   inertia=distal / DFKI_DISTAL_INERTIA)


@dataclass(frozen=True)
class Protocol:
    """The protocol's settings (the DFKI project's, before scaling; see the module
    docstring). ``values``: points per swept range; ``repetitions``: runs per noise level;
    ``perturbations``: perturbation profiles; ``seed``: of every random draw."""

    dt: float = 0.002
    t_final: float = 10.0
    angle_tolerance: float = 0.35
    speed_tolerance: float = 1.0
    values: int = 21
    repetitions: int = 10
    perturbations: int = 50
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("values", "repetitions", "perturbations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ProblemError(f"Protocol.{name} must be an integer >= 1, got {value!r}")


@dataclass(frozen=True)
class Case:
    """One simulation of the protocol: its criterion, the swept quantity (``name``: a model
    parameter, or the criterion's own), the value (in that quantity's unit, already scaled),
    its index among the values, its repetition, and the seed of its noise or perturbation."""

    criterion: str
    name: str
    value: float
    index: int
    repetition: int = 0
    seed: int = 0

    @property
    def key(self) -> str:
        """A unique, stable name (what a sweep keeps results under)."""
        return f"{self.criterion}/{self.name}/{self.index}/{self.repetition}"


def model_parameters(params: AcrobotParams) -> list[str]:
    """The protocol's model parameters for ``params`` (for 2 links: the DFKI project's ten)."""
    names = ["Ir"]
    for k in range(1, params.n_links + 1):
        names += [f"m{k}r{k}", f"I{k}"] + ([f"m{k}"] if k >= 2 else []) + [f"b{k}", f"cf{k}"]
    return names


def protocol_cases(params: AcrobotParams, protocol: Protocol = Protocol(),
                   criteria: Sequence[str] | None = None) -> list[Case]:
    """Every case of ``criteria`` (default: all six) for ``params``, in a fixed order."""
    criteria = CRITERIA if criteria is None else tuple(criteria)
    unknown = [c for c in criteria if c not in CRITERIA]
    if unknown:
        raise ProblemError(f"unknown criterion {unknown[0]!r}; choose from {', '.join(CRITERIA)}")
    scales = Scales.of(params)
    N, rng = protocol.values, np.random.default_rng(protocol.seed)
    cases = []
    if "model" in criteria:
        for name in model_parameters(params):
            for i, value in enumerate(_model_values(name, N, scales)):
                cases.append(Case("model", name, float(value), i))
    sweeps = {"measurement_noise": np.linspace(0.0, 0.5, N) * scales.speed,
              "u_noise": np.linspace(0.0, 1.1, N) * scales.torque,
              "u_responsiveness": np.linspace(0.1, 2.0, N),
              "delay": np.linspace(0.0, 0.04, N) * scales.time}
    for criterion in ("measurement_noise", "u_noise"):
        seeds = rng.integers(0, 2**31, (N, protocol.repetitions))
        if criterion in criteria:
            for i, value in enumerate(sweeps[criterion]):
                cases += [Case(criterion, "sigma", float(value), i, r, int(seeds[i, r]))
                          for r in range(protocol.repetitions)]
    for criterion, name in (("u_responsiveness", "k"), ("delay", "delay")):
        if criterion in criteria:
            cases += [Case(criterion, name, float(v), i) for i, v in enumerate(sweeps[criterion])]
    seeds = rng.integers(0, 2**31, protocol.perturbations)
    if "perturbation" in criteria:
        cases += [Case("perturbation", "profile", float(i), i, 0, int(seeds[i]))
                  for i in range(protocol.perturbations)]
    return cases


def _model_values(name: str, N: int, scales: Scales) -> np.ndarray:
    """The swept values of a model parameter: a factor (0.75-1.25) for masses, first moments
    and inertias; the added damping, friction or rotor inertia otherwise."""
    if name == "Ir":
        return np.linspace(0.0, 1e-4, N) * scales.inertia
    if name.startswith("cf"):
        return np.linspace(-0.2, 0.2, N) * scales.torque
    if name.startswith("b"):
        return np.linspace(-0.1, 0.1, N) * scales.torque * scales.time
    return np.linspace(0.75, 1.25, N)


@dataclass(frozen=True)
class TruePlant:
    """The simulated plant of a case: a chain in the project's terms (inertias about the
    joints), with damping of any sign, Coulomb friction and rotor inertia. SI units."""

    masses: tuple[float, ...]
    lengths: tuple[float, ...]
    com: tuple[float, ...]
    joint_inertias: tuple[float, ...]
    damping: tuple[float, ...]
    coulomb: tuple[float, ...]
    rotor_inertia: float
    gravity: float
    axes: tuple[int, ...]
    actuated_joints: tuple[int, ...]
    limits: tuple[float, ...]

    @classmethod
    def nominal(cls, params: AcrobotParams) -> TruePlant:
        """The chain itself (no friction, no rotor inertia)."""
        joint = tuple(i + m * r * r for i, m, r in zip(params.inertias, params.masses,
                                                       params.com, strict=True))
        return cls(params.masses, params.lengths, params.com, joint, params.damping,
                   (0.0,) * params.n_links, 0.0, params.gravity, params.axes,
                   params.actuated_joints, tuple(params.effort_limits))

    def varied(self, name: str, value: float) -> TruePlant:
        """This plant with the model parameter ``name`` changed (see :func:`_model_values`):
        factors scale, damping, friction and rotor inertia add to the chain's own."""
        if name == "Ir":
            return replace(self, rotor_inertia=self.rotor_inertia + value)
        match = re.fullmatch(r"(m|I|b|cf)(\d+)(r\d+)?", name)
        if match is None:
            raise ProblemError(f"unknown model parameter {name!r}")
        kind, link = match.group(1) + ("r" if match.group(3) else ""), int(match.group(2)) - 1

        def at(values, new):
            return tuple(new if k == link else v for k, v in enumerate(values))

        if kind == "cf":
            return replace(self, coulomb=at(self.coulomb, self.coulomb[link] + value))
        if kind == "b":
            return replace(self, damping=at(self.damping, self.damping[link] + value))
        if kind == "I":
            return replace(self, joint_inertias=at(self.joint_inertias,
                                                   self.joint_inertias[link] * value))
        if kind == "mr":  # the first moment scaled, the mass kept
            return replace(self, com=at(self.com, self.com[link] * value))
        return replace(self, masses=at(self.masses, self.masses[link] * value))

    def dynamics(self) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
        """xdot = f(x, tau), tau the torque at every joint (N*m, applied and perturbing)."""
        n = len(self.masses)
        m, com = np.asarray(self.masses), np.asarray(self.com)
        about_com = np.asarray(self.joint_inertias) - m * com**2  # may be < 0 at the extremes
        L, h = chain_terms(self.masses, self.lengths, self.com, about_com)
        g = -self.gravity * h
        T = np.tril(np.ones((n, n))) * -np.asarray(self.axes, dtype=float)
        rotor = np.zeros((n, n))
        for j in range(n):  # rotor j turns at omega_{j-1} - GEAR_RATIO v_j
            a = np.zeros(n)
            a[:j] = T[j - 1, :j] if j else 0.0
            a[j] -= GEAR_RATIO
            rotor += self.rotor_inertia * np.outer(a, a)
        b, cf = np.asarray(self.damping), np.asarray(self.coulomb)
        if n == 2:
            return _two_link(L, g, T, rotor, b, cf)

        def f(x, tau):
            q, v = x[:n], x[n:]
            theta, omega = T @ q, T @ v
            diff = theta[:, None] - theta[None, :]
            M = T.T @ (L * np.cos(diff)) @ T + rotor
            rhs = T.T @ (g * np.sin(theta) - (L * np.sin(diff)) @ omega**2)
            rhs = rhs - b * v - cf * np.arctan(100.0 * v) + tau
            return np.concatenate([v, np.linalg.solve(M, rhs)])

        return f


def _two_link(L, g, T, rotor, b, cf):
    """The same f for two links in plain floats (a tenth of the time of the NumPy form, which
    the tests hold it to)."""
    L11, L12, L22 = float(L[0, 0]), float(L[0, 1]), float(L[1, 1])
    g1, g2 = float(g[0]), float(g[1])
    s1, s2 = float(T[0, 0]), float(T[1, 1])  # theta1 = s1 q1, theta2 = s1 q1 + s2 q2
    R11, R12, R22 = float(rotor[0, 0]), float(rotor[0, 1]), float(rotor[1, 1])
    b1, b2, c1, c2 = (float(a) for a in (b[0], b[1], cf[0], cf[1]))
    atan, cos, sin = math.atan, math.cos, math.sin

    def f(x, tau):
        q1, q2, v1, v2 = float(x[0]), float(x[1]), float(x[2]), float(x[3])
        th1, th2 = s1 * q1, s1 * q1 + s2 * q2
        w1, w2 = s1 * v1, s1 * v1 + s2 * v2
        c, s = cos(th1 - th2), sin(th1 - th2)
        # absolute-angle terms, then T^T (.) T with T = [[s1, 0], [s1, s2]]
        m11, m12, m22 = L11, L12 * c, L22
        r1 = g1 * sin(th1) - L12 * s * w2 * w2
        r2 = g2 * sin(th2) + L12 * s * w1 * w1
        M11 = (m11 + 2 * m12 + m22) + R11  # s1^2 = s2^2 = 1
        M12 = s1 * s2 * (m12 + m22) + R12
        M22 = m22 + R22
        f1 = s1 * (r1 + r2) - b1 * v1 - c1 * atan(100.0 * v1) + float(tau[0])
        f2 = s2 * r2 - b2 * v2 - c2 * atan(100.0 * v2) + float(tau[1])
        det = M11 * M22 - M12 * M12
        return np.array([v1, v2, (M22 * f1 - M12 * f2) / det, (M11 * f2 - M12 * f1) / det])

    return f


@dataclass
class Measured:
    """The protocol's measurement and motor model within one case (state between steps)."""

    delay_steps: int = 0
    speed_noise: float = 0.0
    torque_noise: float = 0.0
    responsiveness: float = 1.0
    perturbation: np.ndarray | None = None  # (steps, n) torques
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))


def perturbation_profile(n_joints: int, steps: int, dt: float, t_final: float, seed: int,
                         scales: Scales) -> np.ndarray:
    """3 Gaussian torque pulses per joint at least 1 s apart (scaled), amplitudes 0.5-5 N*m
    of either sign, sigma 0.05-0.1 s (scaled): (steps, n_joints) N*m."""
    rng = np.random.default_rng(seed)
    per, gap = 3, 1.0 * scales.time
    count = n_joints * per
    room = (t_final - (count + 1) * gap) / count
    mu = np.cumsum(gap + rng.random(count) * room)
    rng.shuffle(mu)
    mu = mu.reshape(n_joints, per)
    sigma = (0.05 + rng.random((n_joints, per)) * 0.05) * scales.time
    amplitude = rng.uniform(-4.5, 4.5, (n_joints, per))
    amplitude = (amplitude + 0.5 * np.sign(amplitude)) * scales.torque
    t = np.arange(steps) * dt
    pulses = amplitude[..., None] * np.exp(-(t - mu[..., None]) ** 2 / (2 * sigma[..., None] ** 2))
    return pulses.sum(axis=1).T


def measurement_for(case: Case, protocol: Protocol, n_joints: int, scales: Scales) -> Measured:
    steps = math.ceil(protocol.t_final / protocol.dt - 1e-9)
    rng = np.random.default_rng(case.seed)
    if case.criterion == "measurement_noise":
        return Measured(speed_noise=case.value, rng=rng)
    if case.criterion == "u_noise":
        return Measured(torque_noise=case.value, rng=rng)
    if case.criterion == "u_responsiveness":
        return Measured(responsiveness=case.value)
    if case.criterion == "delay":
        return Measured(delay_steps=int(case.value / protocol.dt + 1e-9))
    if case.criterion == "perturbation":
        return Measured(perturbation=perturbation_profile(
            n_joints, steps, protocol.dt, protocol.t_final, case.seed, scales))
    return Measured()


def run_case(params: AcrobotParams, controller, case: Case, protocol: Protocol = Protocol(),
             *, trace: bool = False) -> dict:
    """Simulate ``case`` with ``controller`` (``controller.reset()``, then
    ``controller(t, x_measured) -> u`` for the actuated joints); return its outcome: the
    case's fields, ``success``, the final wrapped state error (rad, rad/s), the largest
    applied torque (N*m) and the controller's slowest call (s). With ``trace``, also the
    states (``x``, (steps + 1, 2n)), what the controller saw (``measured``) and the torques
    applied (``applied``), (steps, n_u)."""
    import time

    scales = Scales.of(params)
    plant = TruePlant.nominal(params)
    if case.criterion == "model":
        plant = plant.varied(case.name, case.value)
    f = plant.dynamics()
    n = params.n_links
    B = actuation_matrix(params)
    limits = np.asarray(plant.limits)
    sense = measurement_for(case, protocol, n, scales)
    dt = protocol.dt
    steps = math.ceil(protocol.t_final / dt - 1e-9)
    x = np.zeros(2 * n)
    history = [x.copy()]
    u_last = np.zeros(params.n_inputs)
    controller.reset()
    peak, slowest = 0.0, 0.0
    seen, applied = [], []
    for k in range(steps):
        t = k * dt
        measured = history[max(0, len(history) - 1 - sense.delay_steps)].copy()
        if sense.speed_noise:
            measured[n:] += sense.rng.normal(0.0, sense.speed_noise, n)
        begin = time.perf_counter()
        u = np.asarray(controller(t, measured), dtype=float)
        slowest = max(slowest, time.perf_counter() - begin)
        u = u_last + sense.responsiveness * (u - u_last)
        if sense.torque_noise:
            u = u + sense.rng.normal(0.0, sense.torque_noise, len(u))
        u = np.clip(u, -limits, limits)
        u_last = u
        if trace:
            seen.append(measured)
            applied.append(u)
        tau = B @ u
        if sense.perturbation is not None:
            tau = tau + sense.perturbation[k]
        peak = max(peak, float(np.max(np.abs(u))) if len(u) else 0.0)
        x = rk4_step(f, x, tau, dt)
        history.append(x.copy())
        if not np.all(np.isfinite(x)) or np.max(np.abs(x[n:])) > 1e4:
            break  # diverged: a failure, whatever comes after
    error = _wrapped_error(x, n)
    tolerance = np.r_[np.full(n, protocol.angle_tolerance),
                      np.full(n, protocol.speed_tolerance * scales.speed)]
    success = bool(np.all(np.isfinite(error)) and np.all(np.abs(error) < tolerance))
    out = {"key": case.key, "criterion": case.criterion, "name": case.name,
           "value": case.value, "index": case.index, "repetition": case.repetition,
           "seed": case.seed, "success": success, "final_error": [float(e) for e in error],
           "peak_torque_Nm": peak, "slowest_control_s": slowest}
    if hasattr(controller, "solve_record"):  # a re-planning controller: its solves, timed
        out.update(controller.solve_record())
    if trace:
        out.update(x=np.array(history), measured=np.array(seen), applied=np.array(applied))
    return out


def rk4_step(f: Callable[[np.ndarray, np.ndarray], np.ndarray], x: np.ndarray,
             tau: np.ndarray, dt: float) -> np.ndarray:
    """One classical Runge-Kutta step of ``xdot = f(x, tau)``, tau held (the protocol's
    integrator)."""
    k1 = f(x, tau)
    k2 = f(x + dt / 2 * k1, tau)
    k3 = f(x + dt / 2 * k2, tau)
    k4 = f(x + dt * k3, tau)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def case_task(params: AcrobotParams, controller, protocol: Protocol, case: Case) -> dict:
    """:func:`run_case` with the shared arguments first (a sweep's task)."""
    return run_case(params, controller, case, protocol)


def _wrapped_error(x: np.ndarray, n: int) -> np.ndarray:
    goal = np.zeros(2 * n)
    goal[0] = np.pi
    e = np.asarray(x, dtype=float) - goal
    e[:n] = (e[:n] + np.pi) % (2 * np.pi) - np.pi
    return e


def scores(results: Sequence[dict], criteria: Sequence[str] = CRITERIA) -> dict:
    """The protocol's score per criterion from case outcomes: the success fraction (for the
    noise criteria, of noise levels that succeed in over half their runs), and their mean."""
    out = {}
    for criterion in criteria:
        rows = [r for r in results if r["criterion"] == criterion]
        if not rows:
            continue
        if criterion in ("measurement_noise", "u_noise"):
            levels = {}
            for r in rows:
                levels.setdefault(r["index"], []).append(r["success"])
            ok = [np.mean(v) > 0.5 for v in levels.values()]
        else:
            ok = [r["success"] for r in rows]
        out[criterion] = {"score": float(np.mean(ok)), "cases": len(rows),
                          "successes": int(sum(r["success"] for r in rows))}
    overall = float(np.mean([v["score"] for v in out.values()])) if out else float("nan")
    summary = {"criteria": out, "overall": overall}
    timed = [r for r in results if r.get("solves")]
    if timed:  # a re-planning controller: is it real-time at its control period?
        summary["solves"] = {
            "control_period_s": timed[0]["control_period_s"],
            "count": int(sum(r["solves"] for r in timed)),
            "median_of_case_medians_s": float(np.median([r["solve_median_s"] for r in timed])),
            "max_s": float(max(r["solve_max_s"] for r in timed)),
            "over_period": int(sum(r["solves_over_period"] for r in timed)),
            "failed": int(sum(r.get("solves_failed", 0) for r in timed)),
            "rejected": int(sum(r.get("solves_rejected", 0) for r in timed))}
    return summary


def describe_solves(solves: dict) -> str:
    """One line on a sweep's re-plans (``scores(...)["solves"]``) against their period."""
    return (f"re-plans: {solves['count']}, median of the cases' medians "
            f"{solves['median_of_case_medians_s'] * 1e3:.1f} ms, worst {solves['max_s'] * 1e3:.1f} "
            f"ms, against a {solves['control_period_s'] * 1e3:.0f} ms period: "
            f"{solves['over_period']} longer (not real-time), {solves['failed']} failed and "
            f"{solves['rejected']} too inaccurate to use (the last plan tracked on)")


def nominal_upright(params: AcrobotParams) -> np.ndarray:
    """The goal: upright at rest."""
    return upright_state(params)
