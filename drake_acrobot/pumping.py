"""Energy-pumping rollouts as initial guesses of the swing-up.

A rollout simulates the chain from hanging (the first link nudged at ``NUDGE`` rad/s, since the
law is zero at rest) under Spong's collocated pumping law: every actuated joint ``j`` tracks
``alpha_j atan(gain v_1)`` by PD, within its effort limit, so that the elbows swing in step
with the first link and feed it energy. The guess is the rollout blended into the upright
(smoothstep in the angles) over the last ``1 - blend`` of the duration, its torques faded out
alike. Longer swing-ups pump for several swings of the chain, which the smooth perturbations of
the straight line (:func:`drake_acrobot.strategy.initial_guess`) rarely resemble.
"""

from __future__ import annotations

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from .dynamics import ChainDynamics
from .simulate import integrate_rk4
from .stages import Pumping

NUDGE = 0.3
"""rad/s of the first link at t = 0."""
STEPS = 800
"""RK4 steps of a rollout."""
UNLIMITED = 10.0
"""N*m: the torque a rollout may use at a joint without an effort limit."""


def pumping_rollout(params, pumping: Pumping, duration: float):
    """(t (S,), x (S, 2n), u (S, n_u)) of the pumping law from hanging over ``duration`` s."""
    dyn = ChainDynamics(params)
    n = params.n_links
    limits = params.torque_limit or (None,) * params.n_inputs
    u_max = np.array([UNLIMITED if lim is None else lim for lim in limits])
    joints = [int(np.flatnonzero(dyn.B[:, k])[0]) for k in range(params.n_inputs)]
    speeds = [n + j for j in joints]
    kp = 4.0 * u_max.max()
    kd = kp / 4.0
    alpha = np.asarray(pumping.alpha, dtype=float)

    def law(x):
        target = alpha * np.arctan(pumping.gain * x[n])
        return np.clip(kp * (target - x[joints]) - kd * x[speeds], -u_max, u_max)

    t = np.linspace(0.0, duration, STEPS + 1)
    x0 = np.zeros(2 * n)
    x0[n] = NUDGE
    x = integrate_rk4(lambda _, xi: dyn.dynamics(xi, law(xi)), x0, t)
    return t, x, np.array([law(xi) for xi in x])


def pumping_guess(problem, pumping: Pumping, duration: float, knots: int,
                  winding: int = 0, joint: int = 1):
    """(x trajectory, u trajectory) of the rollout on ``knots`` knots over ``duration`` s,
    blended into the goal after ``pumping.blend`` of it, plus ``winding`` revolutions of
    ``joint`` (0-based) out and back (``2 pi winding sin(pi t/T)``)."""
    n = problem.params.n_links
    tr, xr, ur = pumping_rollout(problem.params, pumping, duration)
    t = np.linspace(0.0, duration, knots)
    q = np.array([np.interp(t, tr, xr[:, i]) for i in range(n)]).T
    u = np.array([np.interp(t, tr, ur[:, k]) for k in range(ur.shape[1])]).T
    s = np.clip((t / duration - pumping.blend) / (1.0 - pumping.blend), 0.0, 1.0)
    w = (s * s * (3.0 - 2.0 * s))[:, None]
    q = (1.0 - w) * q + w * problem.x_goal[:n]
    if winding and n > 1:
        q[:, joint] += 2 * np.pi * winding * np.sin(np.pi * t / duration)
    v = np.gradient(q, t, axis=0)
    qdd = np.gradient(v, t, axis=0)
    x_traj = PiecewisePolynomial.CubicHermite(t, np.hstack([q, v]).T, np.hstack([v, qdd]).T)
    return x_traj, PiecewisePolynomial.FirstOrderHold(t, ((1.0 - w) * u).T)


def pumping_family(n_inputs: int, blends=(0.5, 0.75)) -> list[Pumping]:
    """The pumping laws a strategy starts from: unit gains with every elbow in step with the
    first link's swing or against it, and alternating along the chain (at most four sign
    patterns whatever the chain's length), each blended into the upright from every ``blends``
    fraction of the duration."""
    patterns = {tuple(s * np.ones(n_inputs)) for s in (1.0, -1.0)}
    patterns |= {tuple(s * (-1.0) ** np.arange(n_inputs)) for s in (1.0, -1.0)}
    return [Pumping(tuple(float(a) for a in alpha), 1.0, blend)
            for alpha in sorted(patterns, reverse=True) for blend in blends]
