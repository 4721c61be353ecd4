"""Closing the loop: linearization, controllability, LQR balance and TVLQR tracking.

Conventions: the state error is ``x - x_ref`` with angles wrapped: ``q1`` to
within pi of the reference, later (relative) angles to (-pi, pi], so that
``q1 = -pi`` is as upright as ``q1 = pi``. Each torque saturates at its joint's
effort limit (``params.torque_limit``, N*m) where it has one.

Defaults (documented, settable): LQR ``Q = diag(10, .., 10, 1, .., 1)`` on
``[q, v]`` and ``R = I``; TVLQR the same ``Q``, ``R`` and ``Qf`` equal to the
LQR's cost-to-go ``S`` at the upright, so that tracking hands over to balance
with matching cost.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.controllers import (
    FiniteHorizonLinearQuadraticRegulator,
    FiniteHorizonLinearQuadraticRegulatorOptions,
    LinearQuadraticRegulator,
)
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.primitives import ControllabilityMatrix, Linearize, LinearSystem

from .dynamics import ChainDynamics
from .errors import ProblemError
from .params import AcrobotParams, hanging_state, upright_state
from .plant import load_acrobot


def wrap_state_error(x, x_ref, n_links: int) -> np.ndarray:
    """``x - x_ref`` with every angle difference wrapped to (-pi, pi]."""
    e = np.asarray(x, dtype=float) - np.asarray(x_ref, dtype=float)
    e[:n_links] = (e[:n_links] + np.pi) % (2 * np.pi) - np.pi
    return e


def linearize_plant(params: AcrobotParams, x_eq) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the plant at the equilibrium ``x_eq`` with u = 0 (Drake's ``Linearize``)."""
    plant = load_acrobot(params=params).plant
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, np.asarray(x_eq, dtype=float))
    plant.get_actuation_input_port().FixValue(context, np.zeros(params.n_inputs))
    lin = Linearize(plant, context, input_port_index=plant.get_actuation_input_port().get_index(),
                    output_port_index=plant.get_state_output_port().get_index())
    return lin.A(), lin.B()


def linearize_equations(params: AcrobotParams, x_eq) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the chain's own model at ``x_eq``, u = 0 (its analytic derivatives)."""
    x_eq = np.asarray(x_eq, dtype=float)[None, :]
    _, A, B = ChainDynamics(params).dynamics_and_jacobians(x_eq, np.zeros((1, params.n_inputs)))
    return A[0], B[0]


def controllability_matrix(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """[B, AB, ..., A^(n-1) B] (Drake's ``ControllabilityMatrix`` of the pair)."""
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    n, m = B.shape
    return ControllabilityMatrix(LinearSystem(A, B, np.zeros((0, n)), np.zeros((0, m))))


@dataclass(frozen=True)
class EquilibriumAnalysis:
    """Linear analysis at one equilibrium.

    ``eigenvalues`` of A (1/s); ``unstable`` those with positive real part;
    ``rank`` of the controllability matrix (tolerance: numpy's default on its
    singular values); ``singular_values`` of it, largest first, and
    ``min_over_max`` the smallest over the largest; ``linearization_mismatch``
    the max |A_plant - A_model|, |B_plant - B_model| (the plant's ``Linearize`` against the
    chain's own analytic derivatives).
    """

    name: str
    x_eq: np.ndarray
    A: np.ndarray
    B: np.ndarray
    eigenvalues: np.ndarray
    unstable: np.ndarray
    rank: int
    state_dimension: int
    singular_values: np.ndarray
    linearization_mismatch: float

    @property
    def controllable(self) -> bool:
        return self.rank == self.state_dimension

    @property
    def min_over_max(self) -> float:
        if not len(self.singular_values) or self.singular_values[0] == 0:
            return 0.0
        return float(self.singular_values[-1] / self.singular_values[0])

    def to_dict(self) -> dict:
        return {
            "equilibrium": self.name,
            "x": self.x_eq.tolist(),
            "eigenvalues": [[float(z.real), float(z.imag)] for z in self.eigenvalues],
            "unstable_eigenvalues": [[float(z.real), float(z.imag)] for z in self.unstable],
            "controllability_rank": self.rank,
            "state_dimension": self.state_dimension,
            "controllable": self.controllable,
            "singular_values": self.singular_values.tolist(),
            "singular_value_ratio_min_over_max": self.min_over_max,
            "linearization_mismatch_plant_vs_model": self.linearization_mismatch,
        }


def analyze_equilibrium(params: AcrobotParams, name: str = "upright") -> EquilibriumAnalysis:
    """Eigenvalues and controllability at ``upright`` or ``hanging``."""
    states = {"upright": upright_state, "hanging": hanging_state}
    if name not in states:
        raise ProblemError(f"unknown equilibrium {name!r}; choose upright or hanging")
    x_eq = states[name](params)
    A, B = linearize_plant(params, x_eq)
    A_hand, B_hand = linearize_equations(params, x_eq)
    eigenvalues = np.linalg.eigvals(A)
    eigenvalues = eigenvalues[np.argsort(-eigenvalues.real)]
    ctrb = controllability_matrix(A, B)
    sv = np.linalg.svd(ctrb, compute_uv=False)
    return EquilibriumAnalysis(
        name=name, x_eq=x_eq, A=A, B=B, eigenvalues=eigenvalues,
        unstable=eigenvalues[eigenvalues.real > 1e-9], rank=int(np.linalg.matrix_rank(ctrb)),
        state_dimension=params.n_states, singular_values=sv,
        linearization_mismatch=float(max(np.max(np.abs(A - A_hand)), np.max(np.abs(B - B_hand)))),
    )


def default_Q(params: AcrobotParams) -> np.ndarray:
    """diag(10 per angle, 1 per speed)."""
    n = params.n_links
    return np.diag([10.0] * n + [1.0] * n)


def default_R(params: AcrobotParams) -> np.ndarray:
    """Identity, one per actuated joint."""
    return np.eye(params.n_inputs)


@dataclass(frozen=True)
class BalanceController:
    """u = sat(-K wrap(x - x_up)): LQR about the upright.  K (N*m per state unit), S."""

    params: AcrobotParams
    K: np.ndarray
    S: np.ndarray
    x_up: np.ndarray

    def __call__(self, x) -> np.ndarray:
        u = -self.K @ wrap_state_error(x, self.x_up, self.params.n_links)
        return saturate(u, self.params.effort_limits)


def saturate(u: np.ndarray, limit) -> np.ndarray:
    """``u`` clipped to +-``limit`` (N*m: one number, one per input, inf or None: none)."""
    if limit is None:
        return u
    limit = np.asarray(limit, dtype=float)
    return np.clip(u, -limit, limit)


def design_balance(params: AcrobotParams, Q=None, R=None) -> BalanceController:
    """LQR about the upright with ``Q``, ``R`` (defaults: :func:`default_Q`, :func:`default_R`)."""
    Q, R = _weights(params, Q, R)
    x_up = upright_state(params)
    A, B = linearize_plant(params, x_up)
    K, S = LinearQuadraticRegulator(A, B, Q, R)
    return BalanceController(params, K, S, x_up)


def _weights(params: AcrobotParams, Q, R) -> tuple[np.ndarray, np.ndarray]:
    """``Q``, ``R`` as float arrays (the defaults where None), checked."""
    Q = default_Q(params) if Q is None else np.asarray(Q, dtype=float)
    R = default_R(params) if R is None else np.asarray(R, dtype=float)
    nx, nu = params.n_states, params.n_inputs
    if Q.shape != (nx, nx) or np.any(np.linalg.eigvalsh((Q + Q.T) / 2) < -1e-12):
        raise ProblemError(f"Q must be a symmetric positive semidefinite {nx}x{nx} matrix")
    if R.shape != (nu, nu) or np.any(np.linalg.eigvalsh((R + R.T) / 2) <= 0):
        raise ProblemError(f"R must be a symmetric positive definite {nu}x{nu} matrix")
    return Q, R


@dataclass(frozen=True)
class TrackingController:
    """TVLQR about a plan for t <= T, then the balance LQR; saturated.

    For t <= T: ``u = u0(t) - K(t) wrap(x - x0(t)) - k0(t)``.
    """

    params: AcrobotParams
    result: object  # FiniteHorizonLinearQuadraticRegulatorResult
    t_end: float
    balance: BalanceController

    def __call__(self, t: float, x) -> np.ndarray:
        if t > self.t_end:
            return self.balance(x)
        r = self.result
        e = wrap_state_error(x, r.x0.value(t).ravel(), self.params.n_links)
        u = r.u0.value(t).ravel() - r.K.value(t) @ e - r.k0.value(t).ravel()
        return saturate(u, self.params.effort_limits)


def design_tracking(params: AcrobotParams, plan, balance: BalanceController | None = None,
                    Q=None, R=None) -> TrackingController:
    """TVLQR (``FiniteHorizonLinearQuadraticRegulator``) about ``plan``'s x and u."""
    balance = balance or design_balance(params)
    Q, R = _weights(params, Q, R)
    plant = load_acrobot(params=params).plant
    context = plant.CreateDefaultContext()
    options = FiniteHorizonLinearQuadraticRegulatorOptions()
    options.x0 = plan.x_trajectory
    options.u0 = plan.u_trajectory
    options.Qf = balance.S
    options.input_port_index = plant.get_actuation_input_port().get_index()
    t0, tf = plan.x_trajectory.start_time(), plan.x_trajectory.end_time()
    result = FiniteHorizonLinearQuadraticRegulator(plant, context, t0, tf, Q, R, options)
    return TrackingController(params, result, tf, balance)


class ControllerSystem(LeafSystem):
    """Wraps a controller ``f(t, x) -> u`` as a Drake system: input x, output u."""

    def __init__(self, params: AcrobotParams, law):
        super().__init__()
        self._law = law
        self.DeclareVectorInputPort("x", params.n_states)
        self.DeclareVectorOutputPort("u", params.n_inputs, self._output)

    def _output(self, context, output: BasicVector) -> None:
        x = self.get_input_port(0).Eval(context)
        output.SetFromVector(self._law(context.get_time(), x))


@dataclass(frozen=True)
class ClosedLoopReport:
    """How a closed-loop run ended.

    ``final_error``: max |wrap(x(t_end) - x_up)| (rad, rad/s); ``settle_time_s``: first
    time after which the error stays below ``tolerance`` to the end (None if never);
    ``peak_torque``: max |u| (N*m); ``saturated``: whether |u| reached the limit;
    ``saturated_fraction``: share of logged samples at the limit.
    """

    final_error: float
    settle_time_s: float | None
    tolerance: float
    peak_torque: float
    saturated: bool
    saturated_fraction: float

    @property
    def upright(self) -> bool:
        return self.settle_time_s is not None

    def to_dict(self) -> dict:
        return {
            "final_error": self.final_error,
            "settle_time_s": self.settle_time_s,
            "tolerance": self.tolerance,
            "peak_torque_Nm": self.peak_torque,
            "saturated": self.saturated,
            "saturated_fraction": self.saturated_fraction,
        }


def upright_report(sim, limit=None, tolerance: float = 1e-2) -> ClosedLoopReport:
    """Score a simulation against the upright (any 2 pi copy of it). ``limit``: the effort
    limits (N*m: one number, one per input, or None; default the simulated chain's own)."""
    limit = sim.params.effort_limits if limit is None else np.asarray(limit, dtype=float)
    n = sim.params.n_links
    x_up = upright_state(sim.params)
    err = np.array([np.max(np.abs(wrap_state_error(x, x_up, n))) for x in sim.x])
    outside = np.nonzero(err >= tolerance)[0]
    if len(outside) == 0:
        settle = float(sim.t[0])
    elif outside[-1] == len(err) - 1:
        settle = None
    else:
        settle = float(sim.t[outside[-1] + 1])
    peak = float(np.max(np.abs(sim.u))) if sim.u.size else 0.0
    at_limit = np.zeros(len(sim.t), dtype=bool)
    if sim.u.size:
        at_limit = np.any(np.abs(sim.u) >= limit * (1 - 1e-9), axis=1)
    return ClosedLoopReport(float(err[-1]), settle, tolerance, peak, bool(at_limit.any()),
                            float(at_limit.mean()))


def simulate_closed_loop(
    params: AcrobotParams,
    law,
    *,
    x0,
    duration: float,
    torque_noise: float = 0.0,
    noise_period: float = 0.01,
    seed: int = 0,
    accuracy: float = 1e-8,
    sample_dt: float = 1e-3,
):
    """Simulate the plant of ``params`` under ``law(t, x) -> u`` (N*m) for ``duration`` s.

    ``params`` is the *true* plant, which may differ from the one the law was
    designed on. ``torque_noise`` adds zero-mean Gaussian torque (std, N*m),
    held for ``noise_period`` s, after the controller's saturation.
    """
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Adder, TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from .simulate import check_state, run_simulation

    x0 = check_state(params, x0)
    builder = DiagramBuilder()
    plant = load_acrobot(params=params, builder=builder).plant
    controller = builder.AddSystem(ControllerSystem(params, law))
    builder.Connect(plant.get_state_output_port(), controller.get_input_port(0))
    u_port = controller.get_output_port(0)
    if torque_noise > 0:
        rng = np.random.default_rng(seed)
        t = np.arange(0.0, duration + noise_period, noise_period)
        noise = rng.normal(0.0, torque_noise, (params.n_inputs, len(t)))
        source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(t, noise)))
        adder = builder.AddSystem(Adder(2, params.n_inputs))
        builder.Connect(u_port, adder.get_input_port(0))
        builder.Connect(source.get_output_port(0), adder.get_input_port(1))
        u_port = adder.get_output_port(0)
    builder.Connect(u_port, plant.get_actuation_input_port())
    return run_simulation(builder, plant, params=params, x0=x0, duration=duration, u_port=u_port,
                          accuracy=accuracy, sample_dt=sample_dt)
