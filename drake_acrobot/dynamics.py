"""The planar chain's equations of motion: the one hand-written model the package plans with.

Manipulator form, in the note's sign convention::

    M(q) vdot + C(q, v) v = tau_g(q) - b * v + B u

The chain's structure is written in absolute link angles ``theta = T q`` (rad), with
``T[a, i] = sigma_i`` for ``i <= a`` and ``sigma_i = -axes_i`` (+1 for a joint about -y): link
``a``'s lever to body ``k`` is ``r_ak = l_a`` for ``a < k`` and ``com_a`` for ``a = k``, so with
``L_ab = sum_k m_k r_ak r_bk + delta_ab I_a`` and ``h_a = m_a com_a + l_a * (mass beyond a)``:

* ``M_theta = L * cos(theta_a - theta_b)``, ``M = T^T M_theta T`` (kg*m^2);
* velocity terms ``c_a = sum_b L_ab sin(theta_a - theta_b) omega_b^2`` (``C v = T^T c``);
* gravity ``-g h_a sin(theta_a)`` (``tau_g = T^T`` of it), potential ``U = -g sum_a h_a cos
  theta_a`` (zero with every mass at the shoulder's height).

``M_theta thetaddot = g_theta - c + T^-T (B u - b v)`` with ``vdot = T^-1 thetaddot``: one small
inverse per point serves ``f`` and all its derivatives, which are analytic. The tests hold all
of it to Drake's ``MultibodyPlant`` to 1e-10 for random chains (masses, centres of mass,
inertias, damping, axes, actuators), and to the note's hand-derived equations
(:mod:`drake_acrobot.equations`) for its point-mass acrobots.

Units: q rad, v rad/s, M kg*m^2, torques N*m, energies J.
"""

from __future__ import annotations

import numpy as np

from .errors import ParameterError
from .params import AcrobotParams


def actuation_matrix(params: AcrobotParams) -> np.ndarray:
    """B, shape (n, n_u): column k is the unit vector of the k-th actuated joint."""
    b = np.zeros((params.n_links, params.n_inputs))
    for k, joint in enumerate(params.actuated_joints):
        b[joint - 1, k] = 1.0
    return b


def chain_terms(masses, lengths, com, inertias) -> tuple[np.ndarray, np.ndarray]:
    """(L, h) of a chain: ``L_ab = sum_k m_k r_ak r_bk + delta_ab I_a`` (kg*m^2) with
    ``r_ak = l_a`` for ``a < k`` and ``com_a`` for ``a = k``, and the first moments about each
    joint ``h_a = m_a com_a + l_a * (mass beyond a)`` (kg*m). Arrays in, arrays out: no
    validation (the robustness protocol varies parameters past what a URDF may say)."""
    m, lengths, com = (np.asarray(a, dtype=float) for a in (masses, lengths, com))
    n = len(m)
    beyond = np.r_[np.cumsum(m[::-1])[::-1][1:], 0.0]  # mass of the links after each
    h = m * com + lengths * beyond
    lever = np.where(np.arange(n)[:, None] < np.arange(n)[None, :], lengths[:, None], 0.0)
    lever[np.diag_indices(n)] = com  # r_ak: (link a, body k)
    return (lever * m) @ lever.T + np.diag(np.asarray(inertias, dtype=float)), h


class ChainDynamics:
    """``f(x, u)``, its derivatives and the manipulator terms of a chain, for batches of points.

    Batched methods take ``x`` (B, 2n) and ``u`` (B, n_u); the single-point ones
    (:meth:`mass_matrix` and the rest) take 1-D ``q``, ``v``.
    """

    def __init__(self, params: AcrobotParams):
        self.params = params
        n = self.n = params.n_links
        self.nu = params.n_inputs
        self.L, self.h = chain_terms(params.masses, params.lengths, params.com, params.inertias)
        self.g = -params.gravity * self.h
        sigma = -np.asarray(params.axes, dtype=float)
        self.T = np.tril(np.ones((n, n))) * sigma  # theta = T q
        self.T_inv = np.linalg.inv(self.T)
        self.B = actuation_matrix(params)
        self.E = self.T_inv.T @ self.B  # torques in absolute coordinates
        self.D = self.T_inv.T @ np.diag(params.damping) @ self.T_inv  # damping, omega -> theta
        # (theta, omega, u) -> (q, v, u) columns of the derivatives of thetaddot.
        self._to_x = np.zeros((2 * n + self.nu,) * 2)
        self._to_x[:n, :n] = self._to_x[n:2 * n, n:2 * n] = self.T
        self._to_x[2 * n:, 2 * n:] = np.eye(self.nu)

    # ------------------------------------------------------------------ batched
    def _terms(self, x, u):
        n = self.n
        theta, omega = x[:, :n] @ self.T.T, x[:, n:] @ self.T.T
        diff = theta[:, :, None] - theta[:, None, :]
        Lc, Ls = self.L * np.cos(diff), self.L * np.sin(diff)
        rhs = (self.g * np.sin(theta) - (Ls @ (omega**2)[..., None])[..., 0]
               + u @ self.E.T - omega @ self.D.T)
        return theta, omega, Lc, Ls, rhs

    def dynamics(self, x: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        """xdot at x (B, 2n), u (B, n_u) (None: no torque); 1-D x, u give a 1-D xdot."""
        x, u, single = self._batch(x, u)
        _, _, Lc, _, rhs = self._terms(x, u)
        accel = np.linalg.solve(Lc, rhs[..., None])[..., 0]
        xdot = np.concatenate([x[:, self.n:], accel @ self.T_inv.T], 1)
        return xdot[0] if single else xdot

    def dynamics_and_jacobians(self, x: np.ndarray, u: np.ndarray):
        """(f (B, nx), df/dx (B, nx, nx), df/du (B, nx, nu))."""
        n, nb = self.n, len(x)
        theta, omega, Lc, Ls, rhs = self._terms(x, u)
        M_inv = np.linalg.inv(Lc)
        accel = (M_inv @ rhs[..., None])[..., 0]
        w2 = omega**2
        # d(rhs - M_theta accel)/d(theta, omega) and d rhs/du, stacked: (B, n, 2n + nu).
        J = np.empty((nb, n, 2 * n + self.nu))
        J[:, :, :n] = Lc * w2[:, None, :] - Ls * accel[:, None, :]
        J.reshape(nb, -1)[:, : n * (2 * n + self.nu): 2 * n + self.nu + 1] += (
            self.g * np.cos(theta) - (Lc @ w2[..., None])[..., 0] + (Ls @ accel[..., None])[..., 0])
        J[:, :, n:2 * n] = -2 * Ls * omega[:, None, :] - self.D
        J[:, :, 2 * n:] = self.E
        dvdot = self.T_inv @ (M_inv @ J) @ self._to_x  # d vdot / d(q, v, u)
        A = np.zeros((nb, 2 * n, 2 * n))
        A[:, :n, n:] = np.eye(n)
        A[:, n:] = dvdot[:, :, : 2 * n]
        Bu = np.zeros((nb, 2 * n, self.nu))
        Bu[:, n:] = dvdot[:, :, 2 * n:]
        return np.concatenate([x[:, n:], accel @ self.T_inv.T], 1), A, Bu

    def _batch(self, x, u):
        x = np.asarray(x)
        x = x.astype(np.result_type(x, float), copy=False)  # keeps complex steps complex
        single = x.ndim == 1
        x = np.atleast_2d(x)
        if x.shape[1] != 2 * self.n:
            raise ParameterError(f"x must have {2 * self.n} entries, got shape {x.shape[1:]}")
        if u is None:
            u = np.zeros((len(x), self.nu))
        u = np.asarray(u)
        u = u.astype(np.result_type(u, float), copy=False).reshape(len(x), -1)
        if u.shape[1] != self.nu:
            raise ParameterError(f"u must have {self.nu} entries, got shape {u.shape[1:]}")
        return x, u, single

    # ------------------------------------------------------------------ one point
    def _theta(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise ParameterError(f"q must have {self.n} entries, got shape {q.shape}")
        return self.T @ q

    def mass_matrix(self, q) -> np.ndarray:
        """M(q), kg*m^2, symmetric positive definite, (n, n) (Drake's ``CalcMassMatrix``)."""
        theta = self._theta(q)
        return self.T.T @ (self.L * np.cos(theta[:, None] - theta[None, :])) @ self.T

    def bias_term(self, q, v) -> np.ndarray:
        """C(q, v) v, N*m: the velocity-product terms (Drake's ``CalcBiasTerm``)."""
        theta, omega = self._theta(q), self.T @ np.asarray(v, dtype=float)
        return self.T.T @ ((self.L * np.sin(theta[:, None] - theta[None, :])) @ omega**2)

    def gravity_torque(self, q) -> np.ndarray:
        """tau_g(q) = -dU/dq, N*m (Drake's ``CalcGravityGeneralizedForces``)."""
        return self.T.T @ (self.g * np.sin(self._theta(q)))

    def damping_torque(self, v) -> np.ndarray:
        """-b * v, N*m: the joints' viscous friction."""
        return -np.asarray(self.params.damping) * np.asarray(v, dtype=float)

    def kinetic_energy(self, q, v) -> float:
        """T(q, v), J."""
        v = np.asarray(v, dtype=float)
        return float(0.5 * v @ self.mass_matrix(q) @ v)

    def potential_energy(self, q) -> float:
        """U(q), J, zero with every centre of mass at the shoulder's height."""
        return float(np.sum(self.g * np.cos(self._theta(q))))

    def total_energy(self, x) -> float:
        """T + U, J, of the state ``x = [q, v]``."""
        x = np.asarray(x, dtype=float)
        return self.kinetic_energy(x[:self.n], x[self.n:]) + self.potential_energy(x[:self.n])

    def dissipation(self, v) -> float:
        """b * v^2 summed over the joints, W: the power the damping takes out."""
        v = np.asarray(v, dtype=float)
        return float(np.sum(np.asarray(self.params.damping) * v * v))


def joint_positions(params: AcrobotParams, q) -> np.ndarray:
    """(n+1, 2) array of [x, z] (m) in the motion plane: the shoulder, then each link's end
    (the next joint; for the last link, its tip)."""
    theta = ChainDynamics(params).T @ np.asarray(q, dtype=float)
    steps = np.column_stack([np.sin(theta), -np.cos(theta)]) * np.asarray(params.lengths)[:, None]
    return np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])
