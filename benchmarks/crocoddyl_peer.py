"""The swing-up in Crocoddyl: Box-FDDP on RK4 steps (benchmark peer only, the ``bench`` extra).

What a Crocoddyl user would write for the package's problem: the chain as a Pinocchio model
(built from :class:`~drake_acrobot.params.AcrobotParams`, not from a URDF: Pinocchio's URDF
parser refuses joint limits without a velocity), forward dynamics with every joint's torque a
control and the passive joints' controls boxed to [0, 0], RK4 steps of ``dt``, the effort
``sum |u|^2 dt`` as the running cost and the upright as a heavy terminal penalty (Box-FDDP
has no terminal equality constraint). The model is checked against the package's before any
timing (:func:`model_residual`, refused above 1e-9): ``crocoddyl`` 3.2.1 with ``pin`` 4.1.0
was measured to drop gravity; with ``pin==4.0.0 libpinocchio==4.0.0`` the worst difference
is 1.4e-14 (2 links), 5.7e-14 (3 links), 2.3e-13 rad/s^2 (the DFKI acrobot).

    pip install "crocoddyl==3.2.1" "pin==4.0.0" "libpinocchio==4.0.0"
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import crocoddyl
import numpy as np
import pinocchio as pin

from drake_acrobot.dynamics import ChainDynamics

TERMINAL_WEIGHT = 1e6
"""Weight of the terminal penalty 0.5 w |x_T - x_up|^2 (with the effort about 50 N^2 m^2 s,
it leaves a terminal error near 1e-4)."""


def pinocchio_model(params) -> pin.Model:
    """The chain as a Pinocchio model: revolute joints about +-y (``params.axes``), link ``i``
    hanging along -z from joint ``i``, its mass at ``com[i]`` with inertia ``inertias[i]``
    about y; joint damping is not modelled (the peer is only timed on undamped chains)."""
    if any(b != 0.0 for b in params.damping):
        raise ValueError("the Crocoddyl peer has no joint damping; use an undamped chain")
    model = pin.Model()
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.gravity, 0.0, 0.0, 0.0]))
    parent, offset = 0, np.zeros(3)
    for i in range(params.n_links):
        axis = np.array([0.0, float(params.axes[i]), 0.0])
        joint = model.addJoint(parent, pin.JointModelRevoluteUnaligned(axis),
                               pin.SE3(np.eye(3), offset), f"joint{i + 1}")
        inertia = pin.Inertia(params.masses[i], np.array([0.0, 0.0, -params.com[i]]),
                              np.diag([0.0, params.inertias[i], 0.0]))
        model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
        parent, offset = joint, np.array([0.0, 0.0, -params.lengths[i]])
    return model


def model_residual(params, samples: int = 200, seed: int = 0) -> float:
    """Worst absolute difference between Pinocchio's forward dynamics (ABA) and the package's
    ``ChainDynamics`` over random states and torques (rad/s^2)."""
    model = pinocchio_model(params)
    data = model.createData()
    chain = ChainDynamics(params)
    rng = np.random.default_rng(seed)
    n, B = params.n_links, chain.B
    worst = 0.0
    for _ in range(samples):
        q, v = rng.uniform(-np.pi, np.pi, n), rng.uniform(-3, 3, n)
        u = rng.uniform(-5, 5, params.n_inputs)
        a = pin.aba(model, data, q, v, B @ u)
        ours = chain.dynamics(np.r_[q, v], u)[n:]
        worst = max(worst, float(np.max(np.abs(a - ours))))
    return worst


@dataclass
class CrocoddylSolve:
    """One Box-FDDP solve: whether it converged, the terminal error (max abs, rad and rad/s),
    the states (n_steps + 1, 2n) and controls of the actuated joints (n_steps, n_u), the
    time to build and to solve (s) and the iterations."""

    converged: bool
    terminal_error: float
    X: np.ndarray
    U: np.ndarray
    build_s: float
    solve_s: float
    iterations: int


def solve_swingup_crocoddyl(problem, guess_x: np.ndarray, *, dt: float = 0.02,
                            max_iterations: int = 500) -> CrocoddylSolve:
    """Box-FDDP from the state guess ``guess_x`` ((2n, K) on K uniform knots over the
    problem's fixed duration; resampled onto the RK4 steps), zero controls."""
    begin = time.perf_counter()
    params = problem.params
    n, T = params.n_links, problem.duration
    steps = int(round(T / dt))
    model = pinocchio_model(params)
    state = crocoddyl.StateMultibody(model)
    actuation = crocoddyl.ActuationModelFull(state)
    limits = np.zeros(n)
    for j, bound in zip(params.actuated_joints, params.effort_limits, strict=True):
        limits[j - 1] = bound
    effort = crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelControl(state, n))
    running = crocoddyl.CostModelSum(state, n)
    running.addCost("effort", effort, 2.0)  # 0.5 |u|^2 activation, so |u|^2, times dt
    terminal = crocoddyl.CostModelSum(state, n)
    goal = crocoddyl.ResidualModelState(state, np.asarray(problem.x_goal, float), n)
    terminal.addCost("upright", crocoddyl.CostModelResidual(state, goal), TERMINAL_WEIGHT)

    def step(costs):
        dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, costs)
        iam = crocoddyl.IntegratedActionModelRK(dam, crocoddyl.RKType.four, dt)
        iam.u_lb, iam.u_ub = -limits, limits
        return iam

    shooting = crocoddyl.ShootingProblem(np.asarray(problem.x_start, float),
                                         [step(running)] * steps, step(terminal))
    solver = crocoddyl.SolverBoxFDDP(shooting)
    knots = np.linspace(0.0, T, guess_x.shape[1])
    times = np.linspace(0.0, T, steps + 1)
    xs = [np.array([np.interp(t, knots, row) for row in guess_x]) for t in times]
    xs[0] = np.asarray(problem.x_start, float)
    us = [np.zeros(n) for _ in range(steps)]
    build = time.perf_counter() - begin
    begin = time.perf_counter()
    converged = solver.solve(xs, us, max_iterations, False)
    solve = time.perf_counter() - begin
    X, U_full = np.array(solver.xs), np.array(solver.us)
    error = X[-1] - np.asarray(problem.x_goal, float)
    U = U_full[:, [j - 1 for j in params.actuated_joints]]
    return CrocoddylSolve(bool(converged), float(np.max(np.abs(error))), X, U, build, solve,
                          int(solver.iter))
