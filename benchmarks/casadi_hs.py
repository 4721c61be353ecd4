"""The swing-up's Hermite-Simpson transcription written in CasADi (benchmark reference only).

This is what an expert might write instead of Drake's ``DirectCollocation``: the same
transcription (cubic Hermite states, first-order-hold inputs, collocation at interval
midpoints, trapezoidal effort cost), with the point-mass dynamics derived by CasADi's own
automatic differentiation of the Lagrangian, solved by IPOPT with an exact Hessian.
CasADi is an optional ``bench`` extra, never a runtime dependency.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np


def casadi_dynamics(masses, lengths, gravity, actuated):
    """xdot = f(x, u) as a CasADi Function, from T and U by automatic differentiation."""
    n = len(masses)
    q, v = ca.SX.sym("q", n), ca.SX.sym("v", n)
    u = ca.SX.sym("u", len(actuated))
    theta = ca.cumsum(q)
    x_tip = ca.cumsum(ca.vertcat(*[lengths[i] * ca.sin(theta[i]) for i in range(n)]))
    z_tip = ca.cumsum(ca.vertcat(*[-lengths[i] * ca.cos(theta[i]) for i in range(n)]))
    xd, zd = ca.jtimes(x_tip, q, v), ca.jtimes(z_tip, q, v)
    T = 0.5 * sum(masses[i] * (xd[i] ** 2 + zd[i] ** 2) for i in range(n))
    U = sum(masses[i] * gravity * z_tip[i] for i in range(n))
    M = ca.hessian(T, v)[0]
    dTdv = ca.gradient(T, v)
    bias = ca.jtimes(dTdv, q, v) - ca.gradient(T, q)
    B = np.zeros((n, len(actuated)))
    for k, j in enumerate(actuated):
        B[j - 1, k] = 1.0
    vdot = ca.solve(M, -ca.gradient(U, q) + ca.mtimes(B, u) - bias)
    return ca.Function("f", [ca.vertcat(q, v), u], [ca.vertcat(v, vdot)])


def solve_swingup_casadi(params, *, knots=41, duration=4.0, torque_limit=10.0,
                         guess_x=None, guess_u=None, print_level=0):
    """Min-effort swing-up, fixed duration; returns (success, cost, wall time s, X, U)."""
    n, nu = params.n_links, params.n_inputs
    f = casadi_dynamics(params.masses, params.lengths, params.gravity, params.actuated_joints)
    h = duration / (knots - 1)
    opti = ca.Opti()
    X, U = opti.variable(2 * n, knots), opti.variable(nu, knots)
    x0, xf = np.zeros(2 * n), np.zeros(2 * n)
    xf[0] = np.pi
    opti.subject_to(X[:, 0] == x0)
    opti.subject_to(X[:, -1] == xf)
    if torque_limit is not None:
        opti.subject_to(opti.bounded(-torque_limit, ca.vec(U), torque_limit))
    cost = 0
    for k in range(knots - 1):
        fk, fk1 = f(X[:, k], U[:, k]), f(X[:, k + 1], U[:, k + 1])
        xc = (X[:, k] + X[:, k + 1]) / 2 + h / 8 * (fk - fk1)
        xdc = -3 / (2 * h) * (X[:, k] - X[:, k + 1]) - (fk + fk1) / 4
        opti.subject_to(xdc == f(xc, (U[:, k] + U[:, k + 1]) / 2))
        cost += h / 2 * (ca.sumsqr(U[:, k]) + ca.sumsqr(U[:, k + 1]))
    opti.minimize(cost)
    s = np.linspace(0.0, 1.0, knots)
    opti.set_initial(X, guess_x if guess_x is not None else np.outer(x0, 1 - s) + np.outer(xf, s))
    opti.set_initial(U, guess_u if guess_u is not None else np.zeros((nu, knots)))
    opti.solver("ipopt", {"print_time": False, "expand": True},
                {"print_level": print_level, "max_iter": 3000})
    start = time.perf_counter()
    try:
        sol = opti.solve()
        ok = True
    except RuntimeError:
        sol, ok = opti.debug, False
    wall = time.perf_counter() - start
    return ok, float(sol.value(cost)), wall, np.array(sol.value(X)), np.atleast_2d(sol.value(U))
