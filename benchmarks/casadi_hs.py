"""The swing-up's Hermite-Simpson transcription written in CasADi (benchmark reference only).

This is what an expert might write instead of Drake's ``DirectCollocation``: the same
transcription (cubic Hermite states, first-order-hold inputs, collocation at interval
midpoints, trapezoidal effort cost) as one CasADi ``SX`` graph, solved by IPOPT with an exact
Hessian. Written for speed, as such a user would: the chain's dynamics in closed form (any
planar chain the package accepts: masses, centres of mass, inertias, damping, joint axes,
per-joint effort limits; absolute link angles, as :class:`drake_acrobot.dynamics.ChainDynamics`
states them), each knot's dynamics evaluated once and shared by its two segments
(``Function.map``), the boundary states and torque limits as variable bounds. A second
derivation, CasADi's own automatic differentiation of the Lagrangian
(:func:`lagrangian_dynamics`), checks the closed form at random points, and
:func:`model_residual` checks it against the package's model, before any timing. CasADi is an
optional ``bench`` extra, never a runtime dependency.

Measured (2-link, 41 knots, from the straight line): the Lagrangian-derived dynamics inlined
three times per segment (this module's first version) made IPOPT's exact Hessian cost 3 ms an
iteration: 0.96-1.07 s in all; this version 0.29 s, the same 73 iterations and optimum.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from drake_acrobot.dynamics import ChainDynamics, actuation_matrix, chain_terms
from drake_acrobot.solvers import IPOPT_TOL
from drake_acrobot.strategy import DEFAULT_STRATEGY


def _axes_matrix(params) -> np.ndarray:
    """T with absolute link angles ``theta = T q`` (rad): ``T[a, i] = sigma_i`` for ``i <= a``,
    ``sigma_i = -axes_i`` (+1 for a joint about -y, the note's convention)."""
    sigma = -np.asarray(params.axes, dtype=float)
    return np.tril(np.ones((params.n_links, params.n_links))) * sigma


def closed_form_dynamics(params) -> ca.Function:
    """xdot = f(x, u) of any planar chain: ``M_theta thetaddot = -g h sin(theta) - c(theta,
    omega) + T^-T (B u - b v)`` in absolute angles ``theta = T q``, then ``vdot = T^-1
    thetaddot``; ``M_theta = L cos(theta_a - theta_b)`` with the chain's ``L`` and first
    moments ``h`` (point masses or not, inertias, damping, joint axes)."""
    n, gravity = params.n_links, params.gravity
    L, h = chain_terms(params.masses, params.lengths, params.com, params.inertias)
    T = _axes_matrix(params)
    T_inv = np.linalg.inv(T)
    E = T_inv.T @ actuation_matrix(params)
    D = T_inv.T @ np.diag(params.damping) @ T_inv
    q, v = ca.SX.sym("q", n), ca.SX.sym("v", n)
    u = ca.SX.sym("u", params.n_inputs)
    theta, omega = ca.mtimes(T, q), ca.mtimes(T, v)
    M = ca.SX(n, n)
    rhs = []
    for a in range(n):
        r = (-gravity * h[a] * ca.sin(theta[a]) + ca.mtimes(E[a:a + 1, :], u)
             - ca.mtimes(D[a:a + 1, :], omega))
        for b in range(n):
            M[a, b] = L[a, b] * ca.cos(theta[a] - theta[b])
            if b != a:
                r -= L[a, b] * ca.sin(theta[a] - theta[b]) * omega[b] ** 2
        rhs.append(r)
    vdot = ca.mtimes(T_inv, ca.solve(M, ca.vertcat(*rhs)))
    return ca.Function("f", [ca.vertcat(q, v), u], [ca.vertcat(v, vdot)])


def lagrangian_dynamics(params) -> ca.Function:
    """xdot = f(x, u) from the kinetic and potential energy by CasADi's differentiation: link
    ``a``'s centre of mass ``com_a`` along it from its joint, its inertia ``I_a`` about it, the
    joints' viscous damping ``-b v`` and torques ``B u`` as generalized forces."""
    n, gravity = params.n_links, params.gravity
    masses, lengths, com = params.masses, params.lengths, params.com
    q, v = ca.SX.sym("q", n), ca.SX.sym("v", n)
    u = ca.SX.sym("u", params.n_inputs)
    theta = ca.mtimes(_axes_matrix(params), q)
    joint_x = ca.cumsum(ca.vertcat(0, *[lengths[i] * ca.sin(theta[i]) for i in range(n - 1)]))
    joint_z = ca.cumsum(ca.vertcat(0, *[-lengths[i] * ca.cos(theta[i]) for i in range(n - 1)]))
    x_com = joint_x + ca.vertcat(*[com[i] * ca.sin(theta[i]) for i in range(n)])
    z_com = joint_z + ca.vertcat(*[-com[i] * ca.cos(theta[i]) for i in range(n)])
    xd, zd, thd = ca.jtimes(x_com, q, v), ca.jtimes(z_com, q, v), ca.jtimes(theta, q, v)
    kinetic = 0.5 * sum(masses[i] * (xd[i] ** 2 + zd[i] ** 2) + params.inertias[i] * thd[i] ** 2
                        for i in range(n))
    potential = sum(masses[i] * gravity * z_com[i] for i in range(n))
    M = ca.hessian(kinetic, v)[0]
    bias = ca.jtimes(ca.gradient(kinetic, v), q, v) - ca.gradient(kinetic, q)
    forces = ca.mtimes(actuation_matrix(params), u) - np.asarray(params.damping) * v
    vdot = ca.solve(M, -ca.gradient(potential, q) + forces - bias)
    return ca.Function("f", [ca.vertcat(q, v), u], [ca.vertcat(v, vdot)])


def _worst_difference(f, g, params, points: int, seed: int) -> float:
    """Worst |f(x, u) - g(x, u)| at random states and inputs (g: a CasADi Function or a
    NumPy function of 1-D x, u)."""
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(points):
        x = rng.uniform(-3, 3, 2 * params.n_links)
        u = rng.uniform(-10, 10, params.n_inputs)
        worst = max(worst, float(np.max(np.abs(np.array(f(x, u)).ravel()
                                               - np.array(g(x, u)).ravel()))))
    return worst


def check_dynamics(params, points: int = 20, seed: int = 0) -> float:
    """Worst difference between the closed form and the Lagrangian derivation at random
    states and inputs; raises if they disagree beyond rounding."""
    worst = _worst_difference(closed_form_dynamics(params), lagrangian_dynamics(params),
                              params, points, seed)
    if worst > 1e-9:
        raise AssertionError(f"closed-form and Lagrangian dynamics differ by {worst:g}")
    return worst


def model_residual(params, points: int = 20, seed: int = 0) -> float:
    """Worst difference (rad/s^2) between this module's closed form and the package's own
    model (:class:`drake_acrobot.dynamics.ChainDynamics`, which the tests hold to the plant)
    at random states and inputs: the peer must plan the chain the package plans."""
    return _worst_difference(closed_form_dynamics(params), ChainDynamics(params).dynamics,
                             params, points, seed)


def effort_bounds(torque_limit, nu: int) -> np.ndarray:
    """|u| bound per input, N*m, from a scalar, a sequence (None entries: unlimited) or None
    (unlimited)."""
    if torque_limit is None:
        return np.full(nu, np.inf)
    limits = np.atleast_1d(np.asarray(
        [np.inf if x is None else x for x in np.atleast_1d(np.asarray(torque_limit, object))],
        dtype=float))
    return np.broadcast_to(limits, (nu,)).copy()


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


HESSIANS = {
    "exact": {},
    # IPOPT as the package runs it through Drake, which hands its solvers no Hessian
    # (RobotLocomotion/drake#18292): limited-memory quasi-Newton, a looser overall tolerance
    # with the strategy's constraint tolerance (drake_acrobot.solvers, .strategy).
    "limited-memory": {"hessian_approximation": "limited-memory", "tol": IPOPT_TOL,
                       "constr_viol_tol": DEFAULT_STRATEGY.tolerance},
}
"""IPOPT's options per ``hessian`` of :func:`solve_swingup_casadi`."""


def hermite_simpson_defects(f, X, U, h):
    """The collocation defects (nx, K - 1) of knots ``X`` (nx, K), ``U`` (nu, K) with step
    ``h``: every knot's dynamics once, shared by its two segments (``Function.map``)."""
    K = X.shape[1]
    F = f.map(K)(X, U)
    Xc = (X[:, :-1] + X[:, 1:]) / 2 + h / 8 * (F[:, :-1] - F[:, 1:])
    Xdc = 1.5 / h * (X[:, 1:] - X[:, :-1]) - (F[:, :-1] + F[:, 1:]) / 4
    return Xdc - f.map(K - 1)(Xc, (U[:, :-1] + U[:, 1:]) / 2)


def boundary_bounds(n: int, K: int) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) bounds (2n, K) on the knots' states: hanging at rest first, upright
    (``q1 = pi``, the rest 0, at rest) last, free between."""
    lx, ux = np.full((2 * n, K), -np.inf), np.full((2 * n, K), np.inf)
    lx[:, 0] = ux[:, 0] = 0.0
    lx[0, -1] = ux[0, -1] = np.pi
    lx[1:, -1] = ux[1:, -1] = 0.0
    return lx, ux


def solve_swingup_casadi(params, *, knots=41, duration=4.0, torque_limit=10.0,
                         guess_x=None, guess_u=None, free=None, print_level=0,
                         hessian="exact", ipopt_options=None) -> CasadiSolve:
    """Min-effort swing-up from the straight line (or the guess given): of fixed ``duration``
    (s), or with ``free = (lo, hi)`` of a duration free in [lo, hi] s, one more variable,
    started at ``duration`` (the knot spacing ``T / (K - 1)`` then symbolic). ``hessian``:
    "exact" (CasADi's second derivatives, as an expert writes it) or "limited-memory" (the
    quasi-Newton IPOPT the package runs through Drake, its options: :data:`HESSIANS`);
    ``ipopt_options``: more of IPOPT's options (e.g. an output file), over those."""
    if hessian not in HESSIANS:
        raise ValueError(f"hessian must be one of {', '.join(HESSIANS)}, got {hessian!r}")
    begin = time.perf_counter()
    n, nu, K = params.n_links, params.n_inputs, knots
    f = closed_form_dynamics(params)
    T = ca.SX.sym("T") if free is not None else duration
    h = T / (K - 1)
    X, U = ca.SX.sym("X", 2 * n, K), ca.SX.sym("U", nu, K)
    defects = hermite_simpson_defects(f, X, U, h)
    w = np.full(K, 1.0)
    w[[0, -1]] = 0.5
    cost = h * ca.sum2(ca.sum1(U ** 2) * w[None, :])
    z = ca.vertcat(ca.vec(X), ca.vec(U), *([T] if free is not None else []))
    solver = ca.nlpsol("swingup", "ipopt", {"x": z, "f": cost, "g": ca.vec(defects)},
                       {"print_time": False, "ipopt": {"print_level": print_level,
                                                       "max_iter": 3000, **HESSIANS[hessian],
                                                       **(ipopt_options or {})}})
    x0, xf = np.zeros(2 * n), np.zeros(2 * n)
    xf[0] = np.pi
    lx, ux = boundary_bounds(n, K)
    limit = effort_bounds(torque_limit, nu)[:, None]
    lu, uu = np.tile(-limit, (1, K)), np.tile(limit, (1, K))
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


def solve_least_peak_casadi(params, *, knots, duration, guess_x, print_level=0,
                            max_iterations=1500) -> tuple[bool, float, int, float]:
    """The pure least-peak problem (reference for :mod:`drake_acrobot.least_effort`): a
    swing-up of ``duration`` s on ``knots`` knots, every limited input within ``s`` times its
    limit, ``s`` the objective, from ``guess_x`` (zero inputs), exact Hessian. Returns
    (success, s, IPOPT iterations, build + solve s)."""
    begin = time.perf_counter()
    n, nu, K = params.n_links, params.n_inputs, knots
    f = closed_form_dynamics(params)
    h = duration / (K - 1)
    X, U, s = ca.SX.sym("X", 2 * n, K), ca.SX.sym("U", nu, K), ca.SX.sym("s")
    defects = ca.vec(hermite_simpson_defects(f, X, U, h))
    limits = effort_bounds(params.torque_limit, nu)
    limited = [i for i in range(nu) if np.isfinite(limits[i])]
    peaks = [ca.vec(U[i, :]) / limits[i] for i in limited]
    g = ca.vertcat(defects, *[p - s for p in peaks], *[p + s for p in peaks])
    z = ca.vertcat(ca.vec(X), ca.vec(U), s)
    solver = ca.nlpsol("least_peak", "ipopt", {"x": z, "f": s, "g": g},
                       {"print_time": False, "ipopt": {"print_level": print_level,
                                                       "max_iter": max_iterations}})
    lx, ux = boundary_bounds(n, K)
    side = len(limited) * K
    lbg = np.concatenate([np.zeros(defects.numel()), np.full(side, -np.inf), np.zeros(side)])
    ubg = np.concatenate([np.zeros(defects.numel()), np.zeros(side), np.full(side, np.inf)])
    free = np.full(nu * K, np.inf)
    sol = solver(x0=np.concatenate([guess_x.ravel(order="F"), np.zeros(nu * K), [1.0]]),
                 lbx=np.concatenate([lx.ravel(order="F"), -free, [0.0]]),
                 ubx=np.concatenate([ux.ravel(order="F"), free, [np.inf]]), lbg=lbg, ubg=ubg)
    stats = solver.stats()
    return (bool(stats["success"]), float(sol["f"]), int(stats["iter_count"]),
            time.perf_counter() - begin)
