"""A chain's dynamics identified from a measured run: linear least squares on its base parameters.

A planar chain's equations are linear in ``2n`` base parameters (in the absolute-angle form of
:class:`~drake_acrobot.dynamics.ChainDynamics`): the diagonal of ``L`` (``L_aa``, kg*m^2, the
inertia of link ``a`` and all beyond it about joint ``a``) and the first moments ``h_a`` (kg*m);
the off-diagonal ``L_ab = l_a h_b`` (a < b) follow from the known lengths. With the joints'
viscous damping ``b_k`` (N*m*s/rad) and Coulomb friction ``cf_k`` (N*m, smoothed as
``cf atan(100 v)``, as the robustness protocol's plant has it), the joint torques are
``tau = Y(q, v, vdot) theta``: :func:`regressor`. :func:`fit` estimates ``theta`` from measured
states and the torques applied, pulled towards the nominal chain's values (a prior, so that a
short or poorly exciting run stays near the nominal model); :func:`realize` turns the estimate
back into an :class:`~drake_acrobot.params.AcrobotParams` with exactly those base parameters,
which the planner and the regulators can use.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .dynamics import ChainDynamics, actuation_matrix, chain_terms
from .errors import ProblemError
from .params import AcrobotParams

FRICTION_SHARPNESS = 100.0  # 1/(rad/s): Coulomb friction as cf atan(100 v)


def base_parameters(params: AcrobotParams) -> np.ndarray:
    """``[L_11 .. L_nn, h_1 .. h_n, b_1 .. b_n, cf_1 .. cf_n]`` of ``params`` (no friction)."""
    L, h = chain_terms(params.masses, params.lengths, params.com, params.inertias)
    n = params.n_links
    return np.r_[np.diag(L), h, np.asarray(params.damping, dtype=float), np.zeros(n)]


def regressor(params: AcrobotParams, q: np.ndarray, v: np.ndarray,
              vdot: np.ndarray) -> np.ndarray:
    """Y, (B, n, 4n): the joint torques (N*m) at B points are ``Y @ base_parameters``, for any
    chain of ``params``' lengths, gravity and axes; q, v, vdot: (B, n)."""
    n = params.n_links
    d = ChainDynamics(params)
    q, v, vdot = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, v, vdot))
    theta, omega, alpha = q @ d.T.T, v @ d.T.T, vdot @ d.T.T
    lengths = np.asarray(params.lengths, dtype=float)
    B = len(q)
    cols = np.zeros((B, n, 4 * n))  # absolute-angle torques of the L and h columns
    for a in range(n):
        cols[:, a, a] = alpha[:, a]  # L_aa
        cols[:, a, n + a] = params.gravity * np.sin(theta[:, a])  # h_a's gravity
        for c in range(a):  # L_ca = L_ac = l_c h_a, c < a
            diff = theta[:, c] - theta[:, a]
            cols[:, c, n + a] += lengths[c] * (np.cos(diff) * alpha[:, a]
                                               + np.sin(diff) * omega[:, a] ** 2)
            cols[:, a, n + a] += lengths[c] * (np.cos(diff) * alpha[:, c]
                                               - np.sin(diff) * omega[:, c] ** 2)
    Y = np.einsum("ji,bjk->bik", d.T, cols)  # T^T (.): to joint torques
    for k in range(n):
        Y[:, k, 2 * n + k] = v[:, k]
        Y[:, k, 3 * n + k] = np.arctan(FRICTION_SHARPNESS * v[:, k])
    return Y


@dataclass(frozen=True)
class Fit:
    """An identified chain: its base parameters (:func:`base_parameters`' order), the RMS
    torque residual (N*m) of the fit on its data and of the nominal chain on the same data,
    the samples used, the chain realized from them (None if no physical chain has them) and
    the measurement's latency assumed (steps)."""

    theta: np.ndarray
    residual: float
    nominal_residual: float
    samples: int
    params: AcrobotParams | None
    lag: int = 0


def fit(params: AcrobotParams, q: np.ndarray, u: np.ndarray, dt: float, *, lag: int = 0,
        first: int = 1, prior: float = 0.05) -> Fit:
    """Identify the chain from its angles ``q`` (K + 1, n) measured every ``dt`` s and the
    torques ``u`` (K, n_u) commanded in between. Speeds and accelerations are the angles'
    central differences (measured speeds are not used: they are the noisier signal), the
    torque at each interior sample the mean of the two around it, ``lag`` steps earlier (a
    measurement ``lag`` steps late; torques before the first are 0). Samples from ``first``
    on. ``prior``: how strongly (relative to a torque residual of 1 % of the largest effort
    limit) each parameter is held to its nominal value, on the scale of that value (damping on
    0.1 N*m*s/rad, friction on 0.2 N*m, both per 6 N*m of limit)."""
    n = params.n_links
    q, u = np.asarray(q, dtype=float), np.asarray(u, dtype=float)
    if q.ndim != 2 or q.shape[1] != n or len(q) != len(u) + 1 or len(u) < first + 2:
        raise ProblemError(f"fit needs K + 1 angle samples of {n} joints and K >= {first + 2} "
                           f"torques, got shapes {q.shape} and {u.shape}")
    k = np.arange(max(first, 1), len(q) - 1)
    v = (q[k + 1] - q[k - 1]) / (2 * dt)
    vdot = (q[k + 1] - 2 * q[k] + q[k - 1]) / dt**2
    padded = np.vstack([np.zeros((lag + 1, u.shape[1])), u])  # padded[j + lag + 1] = u[j]
    mean_u = (padded[k] + padded[k + 1]) / 2  # u[k - 1 - lag], u[k - lag]
    Y = regressor(params, q[k], v, vdot).reshape(-1, 4 * n)
    tau = (mean_u @ actuation_matrix(params).T).ravel()
    nominal = base_parameters(params)
    limit = max(params.effort_limits)
    scale = np.r_[np.abs(nominal[:2 * n]), np.full(n, 0.1 * limit / 6), np.full(n, 0.2 * limit / 6)]
    scale = np.where(scale > 0, scale, 1e-3)
    w = prior * np.sqrt(len(tau)) * (0.01 * limit) / scale
    theta = np.linalg.lstsq(np.vstack([Y, np.diag(w)]), np.r_[tau, w * nominal], rcond=None)[0]
    rms = float(np.sqrt(np.mean((Y @ theta - tau) ** 2)))
    rms_nominal = float(np.sqrt(np.mean((Y @ nominal - tau) ** 2)))
    return Fit(theta, rms, rms_nominal, len(k), realize(params, theta), lag)


def fit_latency(params: AcrobotParams, q: np.ndarray, u: np.ndarray, dt: float,
                max_lag: int) -> Fit:
    """:func:`fit` at every lag from 0 to ``max_lag`` steps, on the same samples: the one
    with the smallest residual (its ``lag``: the measurement's latency, in steps), its
    ``nominal_residual`` the nominal chain's at lag 0 (what a controller assuming no latency
    sees)."""
    fits = [fit(params, q, u, dt, lag=lag, first=max_lag + 1) for lag in range(max_lag + 1)]
    best = min(fits, key=lambda f: f.residual)
    return replace(best, nominal_residual=fits[0].nominal_residual)


def realize(params: AcrobotParams, theta: np.ndarray) -> AcrobotParams | None:
    """A chain with ``params``' lengths and the base parameters ``theta``: from the tip in,
    each link keeps its nominal centre of mass where it can (moved towards the joint if the
    inertia about it would otherwise be negative), its mass and inertia taking the rest;
    damping clipped at 0 (friction has no place in the chain: the regulators absorb it).
    None if no chain has these base parameters (a first moment or inertia <= 0)."""
    n = params.n_links
    diag, h, b = theta[:n], theta[n:2 * n], theta[2 * n:3 * n]
    lengths = np.asarray(params.lengths, dtype=float)
    masses, com, inertias = np.zeros(n), np.zeros(n), np.zeros(n)
    beyond = 0.0
    for a in range(n - 1, -1, -1):
        H = h[a] - lengths[a] * beyond  # m_a c_a
        J = diag[a] - lengths[a] ** 2 * beyond  # m_a c_a^2 + I_a
        if not (H > 0 and J > 0):
            return None
        c = min(params.com[a], J / H) if params.com[a] > 0 else min(lengths[a], J / H)
        masses[a], com[a] = H / c, c
        inertias[a] = max(J - H * c, 0.0)
        beyond += masses[a]
    try:
        return replace(params, masses=tuple(masses), com=tuple(com), inertias=tuple(inertias),
                       damping=tuple(np.maximum(b, 0.0)))
    except ProblemError:
        return None


__all__ = ["Fit", "base_parameters", "fit", "fit_latency", "realize", "regressor"]
