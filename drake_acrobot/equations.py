"""The note's hand-derived equations of motion, corrected.

Manipulator form, in the note's sign convention::

    M(q) qddot + C(q, v) v = tau_g(q) + B u

with ``v = qdot``. Derived by Lagrange from the note's T and U (point masses
``m_i`` at the link tips, massless links, ``q = 0`` hanging, ``q_i`` relative).
Shorthands as in the note: ``c2 = cos(q2)``, ``s23 = sin(q2 + q3)``, and so on.

Units: q rad, v rad/s, M kg*m^2, C v and tau_g N*m, energies J, u N*m.
(:mod:`drake_acrobot.dynamics` has the general chain's model, which the package plans with;
the tests keep the two equal where the note's equations apply.)

``C`` is the note's factorization (the one its printed C follows), not the
Christoffel one; only ``C v`` is unique, and that is what Drake's
``CalcBiasTerm`` returns. The printed forms in the note contain typos; the
expressions here are the corrected ones (see ``docs/errata.md``).
"""

from __future__ import annotations

import numpy as np

from .dynamics import actuation_matrix
from .errors import ParameterError
from .params import AcrobotParams

__all__ = ["actuation_matrix", "bias_term", "coriolis_matrix", "dynamics", "gravity_torque",
           "kinetic_energy", "mass_matrix", "potential_energy", "total_energy"]


def _as_array(values) -> np.ndarray:
    return np.asarray(values, dtype=float)


def _split(params: AcrobotParams, q, v=None):
    n = params.n_links
    if n not in _TERMS or not params.point_masses:
        raise ParameterError("the note's equations describe its point-mass acrobots of 2 and 3 "
                             "links only; use drake_acrobot.dynamics.ChainDynamics for this chain")
    q = _as_array(q)
    if q.shape != (n,):
        raise ParameterError(f"q must have {n} entries for a {n}-link acrobot, got shape {q.shape}")
    if v is None:
        return q
    v = _as_array(v)
    if v.shape != (n,):
        raise ParameterError(f"v must have {n} entries for a {n}-link acrobot, got shape {v.shape}")
    return q, v


# ---------------------------------------------------------------- 2 links
def _mass_matrix_2(p: AcrobotParams, q: np.ndarray) -> np.ndarray:
    m1, m2 = p.masses
    l1, l2 = p.lengths
    c2 = np.cos(q[1])
    m11 = (m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * c2
    m12 = m2 * l2**2 + m2 * l1 * l2 * c2
    m22 = m2 * l2**2
    return np.array([[m11, m12], [m12, m22]])


def _coriolis_2(p: AcrobotParams, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    _, m2 = p.masses
    l1, l2 = p.lengths
    h = m2 * l1 * l2 * np.sin(q[1])
    return np.array([[0.0, -h * (2 * v[0] + v[1])], [h * v[0], 0.0]])


def _gravity_2(p: AcrobotParams, q: np.ndarray) -> np.ndarray:
    m1, m2 = p.masses
    l1, l2 = p.lengths
    s1, s12 = np.sin(q[0]), np.sin(q[0] + q[1])
    return -p.gravity * np.array([(m1 + m2) * l1 * s1 + m2 * l2 * s12, m2 * l2 * s12])


def _kinetic_2(p: AcrobotParams, q: np.ndarray, v: np.ndarray) -> float:
    m1, m2 = p.masses
    l1, l2 = p.lengths
    v1, v2 = v
    return float(
        0.5 * (m1 + m2) * l1**2 * v1**2
        + 0.5 * m2 * l2**2 * (v1 + v2) ** 2
        + m2 * l1 * l2 * v1 * (v1 + v2) * np.cos(q[1])
    )


def _potential_2(p: AcrobotParams, q: np.ndarray) -> float:
    m1, m2 = p.masses
    l1, l2 = p.lengths
    g = p.gravity
    return float(-(m1 + m2) * g * l1 * np.cos(q[0]) - m2 * g * l2 * np.cos(q[0] + q[1]))


# ---------------------------------------------------------------- 3 links
def _mass_matrix_3(p: AcrobotParams, q: np.ndarray) -> np.ndarray:
    m1, m2, m3 = p.masses
    l1, l2, l3 = p.lengths
    c2, c3, c23 = np.cos(q[1]), np.cos(q[2]), np.cos(q[1] + q[2])
    m23 = m2 + m3
    m11 = ((m1 + m23) * l1**2 + m23 * l2**2 + m3 * l3**2 + 2 * m23 * l1 * l2 * c2
           + 2 * m3 * l1 * l3 * c23 + 2 * m3 * l2 * l3 * c3)
    m12 = (m23 * l2**2 + m3 * l3**2 + m23 * l1 * l2 * c2 + m3 * l1 * l3 * c23
           + 2 * m3 * l2 * l3 * c3)
    m13 = m3 * l3**2 + m3 * l1 * l3 * c23 + m3 * l2 * l3 * c3
    m22 = m23 * l2**2 + m3 * l3**2 + 2 * m3 * l2 * l3 * c3
    m23_ = m3 * l3**2 + m3 * l2 * l3 * c3
    m33 = m3 * l3**2
    return np.array([[m11, m12, m13], [m12, m22, m23_], [m13, m23_, m33]])


def _coriolis_3(p: AcrobotParams, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    _, m2, m3 = p.masses
    l1, l2, l3 = p.lengths
    s2, s3, s23 = np.sin(q[1]), np.sin(q[2]), np.sin(q[1] + q[2])
    v1, v2, v3 = v
    a = (m2 + m3) * l1 * l2  # coefficient of the s2 terms
    b = m3 * l1 * l3  # coefficient of the s23 terms
    c = m3 * l2 * l3  # coefficient of the s3 terms
    return np.array([
        [0.0,
         -a * (2 * v1 + v2) * s2 - b * (2 * v1 + v2 + v3) * s23,
         -b * (2 * v1 + v2 + v3) * s23 - c * (2 * v1 + 2 * v2 + v3) * s3],
        [-a * v2 * s2 - b * (v2 + v3) * s23 + a * (v1 + v2) * s2 + b * (v1 + v2 + v3) * s23,
         0.0,
         -c * (2 * v1 + 2 * v2 + v3) * s3],
        [-b * (v2 + v3) * s23 + b * (v1 + v2 + v3) * s23 + c * (v1 + v2 + v3) * s3,
         c * (v1 + v2 + v3) * s3,
         -c * (v1 + v2) * s3],
    ])


def _gravity_3(p: AcrobotParams, q: np.ndarray) -> np.ndarray:
    m1, m2, m3 = p.masses
    l1, l2, l3 = p.lengths
    s1, s12, s123 = np.sin(q[0]), np.sin(q[0] + q[1]), np.sin(q[0] + q[1] + q[2])
    return -p.gravity * np.array([
        (m1 + m2 + m3) * l1 * s1 + (m2 + m3) * l2 * s12 + m3 * l3 * s123,
        (m2 + m3) * l2 * s12 + m3 * l3 * s123,
        m3 * l3 * s123,
    ])


def _kinetic_3(p: AcrobotParams, q: np.ndarray, v: np.ndarray) -> float:
    m1, m2, m3 = p.masses
    l1, l2, l3 = p.lengths
    v1, v2, v3 = v
    w2, w3 = v1 + v2, v1 + v2 + v3  # absolute angular rates of links 2 and 3
    return float(
        0.5 * (m1 + m2 + m3) * l1**2 * v1**2
        + 0.5 * (m2 + m3) * l2**2 * w2**2
        + 0.5 * m3 * l3**2 * w3**2
        + (m2 + m3) * l1 * l2 * v1 * w2 * np.cos(q[1])
        + m3 * l1 * l3 * v1 * w3 * np.cos(q[1] + q[2])
        + m3 * l2 * l3 * w2 * w3 * np.cos(q[2])
    )


def _potential_3(p: AcrobotParams, q: np.ndarray) -> float:
    m1, m2, m3 = p.masses
    l1, l2, l3 = p.lengths
    g = p.gravity
    return float(
        -(m1 + m2 + m3) * l1 * g * np.cos(q[0])
        - (m2 + m3) * l2 * g * np.cos(q[0] + q[1])
        - m3 * l3 * g * np.cos(q[0] + q[1] + q[2])
    )


_TERMS = {
    2: (_mass_matrix_2, _coriolis_2, _gravity_2, _kinetic_2, _potential_2),
    3: (_mass_matrix_3, _coriolis_3, _gravity_3, _kinetic_3, _potential_3),
}


# ---------------------------------------------------------------- public API
def mass_matrix(params: AcrobotParams, q) -> np.ndarray:
    """M(q), kg*m^2, symmetric positive definite, shape (n, n)."""
    return _TERMS[params.n_links][0](params, _split(params, q))


def coriolis_matrix(params: AcrobotParams, q, v) -> np.ndarray:
    """C(q, v) in the note's factorization, kg*m^2/s, shape (n, n)."""
    q, v = _split(params, q, v)
    return _TERMS[params.n_links][1](params, q, v)


def bias_term(params: AcrobotParams, q, v) -> np.ndarray:
    """C(q, v) v, N*m: the velocity-product terms (Drake's ``CalcBiasTerm``)."""
    q, v = _split(params, q, v)
    return coriolis_matrix(params, q, v) @ v


def gravity_torque(params: AcrobotParams, q) -> np.ndarray:
    """tau_g(q) = -dU/dq, N*m (Drake's ``CalcGravityGeneralizedForces``)."""
    return _TERMS[params.n_links][2](params, _split(params, q))


def kinetic_energy(params: AcrobotParams, q, v) -> float:
    """T(q, v), J."""
    q, v = _split(params, q, v)
    return _TERMS[params.n_links][3](params, q, v)


def potential_energy(params: AcrobotParams, q) -> float:
    """U(q), J, zero with every mass at the shoulder's height (so U < 0 hanging)."""
    return _TERMS[params.n_links][4](params, _split(params, q))


def total_energy(params: AcrobotParams, x) -> float:
    """T + U, J, of the state ``x = [q, v]``."""
    n = params.n_links
    x = np.asarray(x, dtype=float)
    return kinetic_energy(params, x[:n], x[n:]) + potential_energy(params, x[:n])


def dynamics(params: AcrobotParams, x, u=None) -> np.ndarray:
    """xdot = f(x, u) = [v, M^-1 (tau_g + B u - C v)].

    Args:
        x: state ``[q, v]``, shape (2n,).
        u: torques at the actuated joints, N*m, shape (n_u,); ``None`` for zero.
    """
    n = params.n_links
    x = np.asarray(x, dtype=float)
    if x.shape != (2 * n,):
        raise ParameterError(f"x must have {2 * n} entries, got shape {x.shape}")
    q, v = x[:n], x[n:]
    tau = gravity_torque(params, q) - bias_term(params, q, v)
    if u is not None:
        u = np.asarray(u, dtype=float).reshape(-1)
        if u.shape != (params.n_inputs,):
            raise ParameterError(f"u must have {params.n_inputs} entries, got shape {u.shape}")
        tau = tau + actuation_matrix(params) @ u
    return np.concatenate([v, np.linalg.solve(mass_matrix(params, q), tau)])
