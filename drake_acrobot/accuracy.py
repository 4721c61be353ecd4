"""How well a plan's knots obey the dynamics, and where to put knots so that they do.

Independent of Drake and of the solvers: every figure is computed from the knots with the
chain's own model (:class:`~drake_acrobot.dynamics.ChainDynamics`, which the tests hold to
the plant to 1e-10) and the transcription's interpolants.
"""

from __future__ import annotations

import numpy as np

from .dynamics import ChainDynamics
from .params import AcrobotParams
from .simulate import integrate_rk4


def knot_integration_errors(params: AcrobotParams, t, x, u, substeps: int = 20) -> np.ndarray:
    """Per segment: max |RK4(x_k -> t_k+1) - x_k+1| with first-order-hold torques (rad, rad/s).

    Integrates f from each knot to the next with ``substeps`` classical RK4 steps, every
    segment on its own and all at once: how well the saved knots obey the dynamics.
    """
    f = ChainDynamics(params).dynamics
    t, x, u = np.asarray(t, dtype=float), np.asarray(x, dtype=float), np.asarray(u, dtype=float)
    h = np.diff(t)[:, None]  # (K-1, 1), s
    u0, du = u[:-1], u[1:] - u[:-1]
    # Every segment at once, in its own time s in [0, 1]: dx/ds = h f(x, u0 + s du).
    xs = integrate_rk4(lambda s, xi: h * f(xi, u0 + s * du), x[:-1],
                       np.linspace(0.0, 1.0, substeps + 1))
    return np.max(np.abs(xs[-1] - x[1:]), axis=1)


def dynamics_residuals(params: AcrobotParams, x_traj, u_traj, t_knots, fractions) -> np.ndarray:
    """max_i |xdot_interp - f(x_interp, u)| at ``t_k + fraction * h_k`` for each segment."""
    f = ChainDynamics(params).dynamics
    worst = []
    for t0, t1 in zip(t_knots[:-1], t_knots[1:], strict=True):
        for fraction in fractions:
            t = t0 + fraction * (t1 - t0)
            x = x_traj.value(t).ravel()
            xdot = x_traj.EvalDerivative(t, 1).ravel()
            worst.append(np.max(np.abs(xdot - f(x, u_traj.value(t).ravel()))))
    return np.array(worst)


def effort_integral(t, u) -> float:
    """integral u^T u dt, exactly, for u linear between the knots ``t`` (N^2 m^2 s)."""
    t, u = np.asarray(t, dtype=float), np.asarray(u, dtype=float)
    h = np.diff(t)
    a, b = u[:-1], u[1:]
    return float(np.sum(h / 3 * np.sum(a * a + a * b + b * b, axis=1)))


def objective(problem, t, u) -> float:
    """The swing-up's objective at the knots ``t``, ``u``: the effort (the exact integral of
    u^T u over the first-order-hold input, N^2 m^2 s), plus ``duration_weight * T`` for a free
    duration."""
    t = np.asarray(t, dtype=float)
    weight = problem.duration_weight * float(t[-1] - t[0]) if problem.duration is None else 0.0
    return effort_integral(t, u) + weight


def equidistribute(t: np.ndarray, errors: np.ndarray, floor: float = 0.05) -> np.ndarray:
    """New knot times (same count and ends) that share the segment errors out evenly.

    Hermite-Simpson's error over a segment of length h grows like ``C h^5``; with ``C``
    estimated per segment from ``errors`` (:func:`knot_integration_errors`), the knot density
    ``C^(1/5)`` (floored at ``floor`` times its peak, so no stretch empties) is integrated and
    inverted at equal steps.
    """
    h = np.diff(t)
    density = np.maximum(np.asarray(errors, dtype=float), 1e-300) ** 0.2 / h
    density = np.maximum(density, floor * density.max())
    mass = np.concatenate([[0.0], np.cumsum(density * h)])
    new = np.interp(np.linspace(0.0, mass[-1], len(t)), mass, t)
    new[0], new[-1] = t[0], t[-1]
    return new
