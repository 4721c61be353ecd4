"""The swing-up's Hermite-Simpson transcription written in CasADi (benchmark reference only).

This is what an expert might write instead of Drake's ``DirectCollocation``: the same
transcription (cubic Hermite states, first-order-hold inputs, collocation at interval
midpoints, trapezoidal effort cost) as one CasADi ``SX`` graph, solved by IPOPT with an exact
Hessian. Written for speed, as such a user would: the point-mass dynamics in closed form
(absolute link angles, as :class:`drake_acrobot.dynamics.ChainDynamics` states them),
each knot's dynamics evaluated once and shared by its two segments (``Function.map``), the
boundary states and torque limits as variable bounds. A second derivation, CasADi's own
automatic differentiation of the Lagrangian (:func:`lagrangian_dynamics`), checks the closed
form at random points before any timing. CasADi is an optional ``bench`` extra, never a
runtime dependency.

Measured (2-link, 41 knots, from the straight line): the Lagrangian-derived dynamics inlined
three times per segment (this module's first version) made IPOPT's exact Hessian cost 3 ms an
iteration: 0.96-1.07 s in all; this version 0.29 s, the same 73 iterations and optimum.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from drake_acrobot.equations import actuation_matrix


def closed_form_dynamics(params) -> ca.Function:
    """xdot = f(x, u): ``M_theta thetaddot = -g l mu sin(theta) - c(theta, omega) + S^-T B u``
    in absolute angles ``theta = cumsum(q)``, then ``vdot = S^-1 thetaddot``."""
    n, gravity = params.n_links, params.gravity
    m, lengths = np.asarray(params.masses, float), np.asarray(params.lengths, float)
    q, v = ca.SX.sym("q", n), ca.SX.sym("v", n)
    u = ca.SX.sym("u", params.n_inputs)
    outer = np.cumsum(m[::-1])[::-1]  # mass at and beyond each link
    L = np.outer(lengths, lengths) * outer[np.maximum.outer(np.arange(n), np.arange(n))]
    S = np.tril(np.ones((n, n)))
    E = np.linalg.solve(S.T, actuation_matrix(params))
    theta, omega = ca.cumsum(q), ca.cumsum(v)
    M = ca.SX(n, n)
    rhs = []
    for a in range(n):
        r = -gravity * lengths[a] * outer[a] * ca.sin(theta[a]) + ca.mtimes(E[a:a + 1, :], u)
        for b in range(n):
            M[a, b] = L[a, b] * ca.cos(theta[a] - theta[b])
            if b != a:
                r -= L[a, b] * ca.sin(theta[a] - theta[b]) * omega[b] ** 2
        rhs.append(r)
    vdot = ca.mtimes(np.linalg.inv(S), ca.solve(M, ca.vertcat(*rhs)))
    return ca.Function("f", [ca.vertcat(q, v), u], [ca.vertcat(v, vdot)])


def lagrangian_dynamics(params) -> ca.Function:
    """xdot = f(x, u) from the kinetic and potential energy by CasADi's differentiation."""
    n, masses, lengths, gravity = params.n_links, params.masses, params.lengths, params.gravity
    q, v = ca.SX.sym("q", n), ca.SX.sym("v", n)
    u = ca.SX.sym("u", params.n_inputs)
    theta = ca.cumsum(q)
    x_tip = ca.cumsum(ca.vertcat(*[lengths[i] * ca.sin(theta[i]) for i in range(n)]))
    z_tip = ca.cumsum(ca.vertcat(*[-lengths[i] * ca.cos(theta[i]) for i in range(n)]))
    xd, zd = ca.jtimes(x_tip, q, v), ca.jtimes(z_tip, q, v)
    T = 0.5 * sum(masses[i] * (xd[i] ** 2 + zd[i] ** 2) for i in range(n))
    U = sum(masses[i] * gravity * z_tip[i] for i in range(n))
    M = ca.hessian(T, v)[0]
    bias = ca.jtimes(ca.gradient(T, v), q, v) - ca.gradient(T, q)
    B = actuation_matrix(params)
    vdot = ca.solve(M, -ca.gradient(U, q) + ca.mtimes(B, u) - bias)
    return ca.Function("f", [ca.vertcat(q, v), u], [ca.vertcat(v, vdot)])


def check_dynamics(params, points: int = 20, seed: int = 0) -> float:
    """Worst difference between the closed form and the Lagrangian derivation at random
    states and inputs; raises if they disagree beyond rounding."""
    f, g = closed_form_dynamics(params), lagrangian_dynamics(params)
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(points):
        x = rng.uniform(-3, 3, 2 * params.n_links)
        u = rng.uniform(-10, 10, params.n_inputs)
        worst = max(worst, float(np.max(np.abs(np.array(f(x, u)) - np.array(g(x, u))))))
    if worst > 1e-9:
        raise AssertionError(f"closed-form and Lagrangian dynamics differ by {worst:g}")
    return worst


@dataclass(frozen=True)
class CasadiSolve:
    """One CasADi solve: success, cost (N^2 m^2 s), IPOPT iterations, the time CasADi took
    to build the problem and IPOPT's solve time (s), the knots X (nx, K), U (nu, K) and the
    duration (s)."""

    success: bool
    cost: float
    iterations: int
    build_s: float
    solve_s: float
    X: np.ndarray
    U: np.ndarray
    duration: float


def solve_swingup_casadi(params, *, knots=41, duration=4.0, torque_limit=10.0,
                         guess_x=None, guess_u=None, free=None, print_level=0) -> CasadiSolve:
    """Min-effort swing-up from the straight line (or the guess given): of fixed ``duration``
    (s), or with ``free = (lo, hi)`` of a duration free in [lo, hi] s, one more variable,
    started at ``duration`` (the knot spacing ``T / (K - 1)`` then symbolic)."""
    begin = time.perf_counter()
    n, nu, K = params.n_links, params.n_inputs, knots
    f = closed_form_dynamics(params)
    T = ca.SX.sym("T") if free is not None else duration
    h = T / (K - 1)
    X, U = ca.SX.sym("X", 2 * n, K), ca.SX.sym("U", nu, K)
    F = f.map(K)(X, U)  # every knot's dynamics, once
    Xc = (X[:, :-1] + X[:, 1:]) / 2 + h / 8 * (F[:, :-1] - F[:, 1:])
    Xdc = 1.5 / h * (X[:, 1:] - X[:, :-1]) - (F[:, :-1] + F[:, 1:]) / 4
    defects = Xdc - f.map(K - 1)(Xc, (U[:, :-1] + U[:, 1:]) / 2)
    w = np.full(K, 1.0)
    w[[0, -1]] = 0.5
    cost = h * ca.sum2(ca.sum1(U ** 2) * w[None, :])
    z = ca.vertcat(ca.vec(X), ca.vec(U), *([T] if free is not None else []))
    solver = ca.nlpsol("swingup", "ipopt", {"x": z, "f": cost, "g": ca.vec(defects)},
                       {"print_time": False, "ipopt": {"print_level": print_level,
                                                       "max_iter": 3000}})
    x0, xf = np.zeros(2 * n), np.zeros(2 * n)
    xf[0] = np.pi
    inf = np.inf
    lx, ux = np.full((2 * n, K), -inf), np.full((2 * n, K), inf)
    lx[:, 0] = ux[:, 0] = x0
    lx[:, -1] = ux[:, -1] = xf
    limit = inf if torque_limit is None else torque_limit
    lu, uu = np.full((nu, K), -limit), np.full((nu, K), limit)
    s = np.linspace(0.0, 1.0, K)
    gx = guess_x if guess_x is not None else np.outer(x0, 1 - s) + np.outer(xf, s)
    gu = guess_u if guess_u is not None else np.zeros((nu, K))
    def flat(a, b, t):  # CasADi's vec() order: column-major, X then U (then T)
        return np.concatenate([a.ravel(order="F"), b.ravel(order="F"),
                               [t] if free is not None else []])

    lo, hi = free if free is not None else (duration, duration)
    built = time.perf_counter()
    sol = solver(x0=flat(gx, gu, duration), lbx=flat(lx, lu, lo), ubx=flat(ux, uu, hi),
                 lbg=0, ubg=0)
    solve_s = time.perf_counter() - built
    stats = solver.stats()
    z = np.array(sol["x"]).ravel()
    return CasadiSolve(bool(stats["success"]), float(sol["f"]), int(stats["iter_count"]),
                       built - begin, solve_s, z[: 2 * n * K].reshape(2 * n, K, order="F"),
                       z[2 * n * K:(2 * n + nu) * K].reshape(nu, K, order="F"),
                       float(z[-1]) if free is not None else float(duration))
