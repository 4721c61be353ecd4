"""The note's formulas, transcribed as printed (typos included), and their corrections.

Test data, not package code. Each entry maps an id to ``(quantity, printed, corrected)``:
``quantity`` names what the plant computes for it (see ``plant_quantity`` in
``test_errata.py``); ``printed`` is the expression as it stands in
``shared/seed/000_bc096051f01d7830.txt``; ``corrected`` is given only where the
printed one is wrong. Every function takes ``(P, q, v, qdd, u)``: the note's
symbols m_i, l_i, g come from ``P`` (an ``AcrobotParams``), ``u`` is a torque on
every joint and ``qdd`` an acceleration: arbitrary for the ``tau_i`` equations,
the plant's own ``vdot`` for the first-order forms.
"""

from __future__ import annotations

import numpy as np
from numpy import cos, sin


def _sym(P, q, v):
    """The note's shorthands: masses, lengths, g, c_i / s_i of q2, q3, q2+q3, q1, q1+q2, ..."""
    m = P.masses
    l = P.lengths  # noqa: E741 - the note's symbol
    return m, l, P.gravity


# ------------------------------------------------------------------ 2-link (section 4)
def T2(P, q, v, qdd, u):
    (m1, m2), (l1, l2), _ = _sym(P, q, v)
    return (0.5 * (m1 + m2) * l1**2 * v[0] ** 2 + 0.5 * m2 * l2**2 * (v[0] + v[1]) ** 2
            + m2 * l1 * l2 * v[0] * (v[0] + v[1]) * cos(q[1]))


def U2(P, q, v, qdd, u):
    (m1, m2), (l1, l2), g = _sym(P, q, v)
    return -(m1 + m2) * g * l1 * cos(q[0]) - m2 * g * l2 * cos(q[0] + q[1])


def M2(P, q, v, qdd, u):
    (m1, m2), (l1, l2), _ = _sym(P, q, v)
    c2 = cos(q[1])
    return np.array([
        [(m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * c2, m2 * l2**2 + m2 * l1 * l2 * c2],
        [m2 * l2**2 + m2 * l1 * l2 * c2, m2 * l2**2],
    ])


def C2(P, q, v):
    (m1, m2), (l1, l2), _ = _sym(P, q, v)
    s2 = sin(q[1])
    return np.array([[0.0, -m2 * l1 * l2 * (2 * v[0] + v[1]) * s2],
                     [m2 * l1 * l2 * v[0] * s2, 0.0]])


def Cv2(P, q, v, qdd, u):
    return C2(P, q, v) @ v


def taug2(P, q, v, qdd, u):
    (m1, m2), (l1, l2), g = _sym(P, q, v)
    s1, s12 = sin(q[0]), sin(q[0] + q[1])
    return -g * np.array([(m1 + m2) * l1 * s1 + m2 * l2 * s12, m2 * l2 * s12])


def _mass2(P, q, v):
    """The note's 4x4 Mass(q) = [[I, 0], [C, M]]."""
    return np.block([[np.eye(2), np.zeros((2, 2))], [C2(P, q, v), M2(P, q, v, None, None)]])


def ss_rhs2_printed(P, q, v, qdd, u):
    """Right side of the 2-link first-order form, as printed."""
    (m1, m2), (l1, l2), g = _sym(P, q, v)
    s1, s12 = sin(q[0]), sin(q[0] + q[1])
    return np.array([v[0], v[1], -g * (m1 + m2) * l1 * s1 + m2 * l2 * s12, m2 * l2 * s12])


def ss_rhs2_corrected(P, q, v, qdd, u):
    return np.concatenate([v, taug2(P, q, v, qdd, u)])


def ss_lhs2(P, q, v, qdd, u):
    """Left side Mass(q) [qdot; qddot] (printed correctly in the 2-link section)."""
    return _mass2(P, q, v) @ np.concatenate([v, qdd])


# ------------------------------------------------------------------ 3-link (section 5)
def _t3(q):
    s2, s3, s23 = sin(q[1]), sin(q[2]), sin(q[1] + q[2])
    c2, c3, c23 = cos(q[1]), cos(q[2]), cos(q[1] + q[2])
    s1, s12, s123 = sin(q[0]), sin(q[0] + q[1]), sin(q[0] + q[1] + q[2])
    return s2, s3, s23, c2, c3, c23, s1, s12, s123


def T3(P, q, v, qdd, u):
    (m1, m2, m3), (l1, l2, l3), _ = _sym(P, q, v)
    s2, s3, s23, c2, c3, c23, *_ = _t3(q)
    v1, v2, v3 = v
    return (0.5 * (m1 + m2 + m3) * l1**2 * v1**2 + 0.5 * (m2 + m3) * l2**2 * (v1 + v2) ** 2
            + 0.5 * m3 * l3**2 * (v1 + v2 + v3) ** 2 + (m2 + m3) * l1 * l2 * v1 * (v1 + v2) * c2
            + m3 * l1 * l3 * v1 * (v1 + v2 + v3) * c23
            + m3 * l2 * l3 * (v1 + v2) * (v1 + v2 + v3) * c3)


def U3(P, q, v, qdd, u):
    (m1, m2, m3), (l1, l2, l3), g = _sym(P, q, v)
    return (-(m1 + m2 + m3) * l1 * g * cos(q[0]) - (m2 + m3) * l2 * g * cos(q[0] + q[1])
            - m3 * l3 * g * cos(q[0] + q[1] + q[2]))


def tau1_printed(P, q, v, qdd, u, s3_coef=(2, 1, 1)):
    (m1, m2, m3), (l1, l2, l3), g = _sym(P, q, v)
    s2, s3, s23, c2, c3, c23, s1, s12, s123 = _t3(q)
    v1, v2, v3 = v
    a1, a2, a3 = qdd
    k1, k2, k3 = s3_coef
    return ((m1 + m2 + m3) * l1**2 * a1 + (m2 + m3) * l2**2 * (a1 + a2)
            + m3 * l3**2 * (a1 + a2 + a3) + (m2 + m3) * l1 * l2 * (2 * a1 + a2) * c2
            - (m2 + m3) * l1 * l2 * (2 * v1 + v2) * v2 * s2
            + m3 * l1 * l3 * (2 * a1 + a2 + a3) * c23
            - m3 * l1 * l3 * (2 * v1 + v2 + v3) * (v2 + v3) * s23
            + m3 * l2 * l3 * (2 * a1 + 2 * a2 + a3) * c3
            - m3 * l2 * l3 * (k1 * v1 + k2 * v2 + k3 * v3) * v3 * s3
            + (m1 + m2 + m3) * l1 * g * s1 + (m2 + m3) * l2 * g * s12 + m3 * l3 * g * s123)


def tau1_corrected(P, q, v, qdd, u):
    return tau1_printed(P, q, v, qdd, u, s3_coef=(2, 2, 1))


def tau2_printed(P, q, v, qdd, u, corrected=False):
    (m1, m2, m3), (l1, l2, l3), g = _sym(P, q, v)
    s2, s3, s23, c2, c3, c23, s1, s12, s123 = _t3(q)
    v1, v2, v3 = v
    a1, a2, a3 = qdd
    if corrected:
        last = m3 * l1 * l3 * v1 * (v1 + v2 + v3) * s23
    else:
        last = m3 * l1 * l3 * (v1 + v2) * (v1 + v2 + v3) * s2
    return ((m2 + m3) * l2**2 * (a1 + a2) + m3 * l3**2 * (a1 + a2 + a3)
            + (m2 + m3) * l1 * l2 * a1 * c2 - (m2 + m3) * l1 * l2 * v1 * v2 * s2
            + m3 * l1 * l3 * a1 * c23 - m3 * l1 * l3 * v1 * (v2 + v3) * s23
            + m3 * l2 * l3 * (2 * a1 + 2 * a2 + a3) * c3
            - m3 * l2 * l3 * (2 * v1 + 2 * v2 + v3) * v3 * s3
            + (m2 + m3) * l1 * l2 * v1 * (v1 + v2) * s2 + last
            + (m2 + m3) * l2 * g * s12 + m3 * l3 * g * s123)


def tau2_corrected(P, q, v, qdd, u):
    return tau2_printed(P, q, v, qdd, u, corrected=True)


def tau3(P, q, v, qdd, u):
    (m1, m2, m3), (l1, l2, l3), g = _sym(P, q, v)
    s2, s3, s23, c2, c3, c23, s1, s12, s123 = _t3(q)
    v1, v2, v3 = v
    a1, a2, a3 = qdd
    return (m3 * l3**2 * (a1 + a2 + a3) + m3 * l1 * l3 * a1 * c23
            - m3 * l1 * l3 * v1 * (v2 + v3) * s23 + m3 * l2 * l3 * (a1 + a2) * c3
            - m3 * l2 * l3 * (v1 + v2) * v3 * s3 + m3 * l1 * l3 * v1 * (v1 + v2 + v3) * s23
            + m3 * l2 * l3 * (v1 + v2) * (v1 + v2 + v3) * s3 + m3 * l3 * g * s123)


def M3(P, q, v, qdd, u, m12_mass_index=1):
    """Printed M: M12's c23 term carries m2 (index 1); the corrected one m3 (index 2)."""
    (m1, m2, m3), (l1, l2, l3), _ = _sym(P, q, v)
    s2, s3, s23, c2, c3, c23, *_ = _t3(q)
    mk = P.masses[m12_mass_index]
    M = np.empty((3, 3))
    M[0, 0] = ((m1 + m2 + m3) * l1**2 + (m2 + m3) * l2**2 + m3 * l3**2
               + 2 * (m2 + m3) * l1 * l2 * c2 + 2 * m3 * l1 * l3 * c23 + 2 * m3 * l2 * l3 * c3)
    M[0, 1] = ((m2 + m3) * l2**2 + m3 * l3**2 + (m2 + m3) * l1 * l2 * c2
               + mk * l1 * l3 * c23 + 2 * m3 * l2 * l3 * c3)
    M[0, 2] = m3 * l3**2 + m3 * l1 * l3 * c23 + m3 * l2 * l3 * c3
    M[1, 0] = ((m2 + m3) * l2**2 + m3 * l3**2 + (m2 + m3) * l1 * l2 * c2
               + m3 * l1 * l3 * c23 + 2 * m3 * l2 * l3 * c3)
    M[1, 1] = (m2 + m3) * l2**2 + m3 * l3**2 + 2 * m3 * l2 * l3 * c3
    M[1, 2] = m3 * l3**2 + m3 * l2 * l3 * c3
    M[2, 0] = m3 * l3**2 + m3 * l1 * l3 * c23 + m3 * l2 * l3 * c3
    M[2, 1] = m3 * l3**2 + m3 * l2 * l3 * c3
    M[2, 2] = m3 * l3**2
    return M


def M3_corrected(P, q, v, qdd, u):
    return M3(P, q, v, qdd, u, m12_mass_index=2)


def C3(P, q, v, fix_c13=False, fix_row2=False):
    """Printed C; ``fix_c13`` and ``fix_row2`` apply the errata's corrections."""
    (m1, m2, m3), (l1, l2, l3), _ = _sym(P, q, v)
    s2, s3, s23, *_ = _t3(q)
    v1, v2, v3 = v
    C = np.zeros((3, 3))
    C[0, 1] = -(m2 + m3) * l1 * l2 * (2 * v1 + v2) * s2 - m3 * l1 * l3 * (2 * v1 + v2 + v3) * s23
    k2 = 2 if fix_c13 else 1
    C[0, 2] = (-m3 * l1 * l3 * (2 * v1 + v2 + v3) * s23
               - m3 * l2 * l3 * (2 * v1 + k2 * v2 + v3) * s3)
    last = s23 if fix_row2 else s3
    C[1, 0] = (-(m2 + m3) * l1 * l2 * v2 * s2 - m3 * l1 * l3 * (v2 + v3) * s23
               + (m2 + m3) * l1 * l2 * (v1 + v2) * s2 + m3 * l1 * l3 * (v1 + v2 + v3) * last)
    C[1, 1] = 0.0 if fix_row2 else m3 * l1 * l3 * (v1 + v2 + v3) * s3
    C[1, 2] = -m3 * l2 * l3 * (2 * v1 + 2 * v2 + v3) * s3
    C[2, 0] = (-m3 * l1 * l3 * (v2 + v3) * s23 + m3 * l1 * l3 * (v1 + v2 + v3) * s23
               + m3 * l2 * l3 * (v1 + v2 + v3) * s3)
    C[2, 1] = m3 * l2 * l3 * (v1 + v2 + v3) * s3
    C[2, 2] = -m3 * l2 * l3 * (v1 + v2) * s3
    return C


def taug3(P, q, v, qdd, u):
    (m1, m2, m3), (l1, l2, l3), g = _sym(P, q, v)
    *_, s1, s12, s123 = _t3(q)
    return -g * np.array([(m1 + m2 + m3) * l1 * s1 + (m2 + m3) * l2 * s12 + m3 * l3 * s123,
                          (m2 + m3) * l2 * s12 + m3 * l3 * s123, m3 * l3 * s123])


def _mass3(P, q, v):
    """The note's 6x6 Mass(q) = [[I, 0], [C, M]], with C and M corrected."""
    return np.block([[np.eye(3), np.zeros((3, 3))],
                     [C3(P, q, v, True, True), M3_corrected(P, q, v, None, None)]])


def ss_lhs3_printed(P, q, v, qdd, u):
    """Mass(q) times the printed left-side vector [q1 q2 q3 qdot1 qdot2 qdot3]."""
    return _mass3(P, q, v) @ np.concatenate([q, v])


def ss_lhs3_corrected(P, q, v, qdd, u):
    return _mass3(P, q, v) @ np.concatenate([v, qdd])


def ss_rhs3_printed(P, q, v, qdd, u):
    tg = taug3(P, q, v, qdd, u)
    return np.concatenate([v, [tg[0] + u[0], tg[0] + u[1], tg[2] + u[2]]])


def ss_rhs3_corrected(P, q, v, qdd, u):
    return np.concatenate([v, taug3(P, q, v, qdd, u) + u])


def _row(C, i):
    return lambda P, q, v, qdd, u: (C(P, q, v) @ v)[i]


def _entry(f, i, j):
    return lambda P, q, v, qdd, u: f(P, q, v, qdd, u)[i, j]


def _component(f, i):
    return lambda P, q, v, qdd, u: f(P, q, v, qdd, u)[i]


# id -> (quantity the plant computes, printed, corrected or None)
ENTRIES: dict[str, tuple[str, object, object]] = {
    "2link.T": ("kinetic", T2, None),
    "2link.U": ("potential", U2, None),
    "2link.M": ("mass_matrix", M2, None),
    "2link.Cv": ("bias", Cv2, None),
    "2link.tau_g": ("gravity", taug2, None),
    "2link.first_order.rhs": ("first_order", ss_rhs2_printed, ss_rhs2_corrected),
    "2link.first_order.lhs": ("first_order", ss_lhs2, None),
    "3link.T": ("kinetic", T3, None),
    "3link.U": ("potential", U3, None),
    "3link.tau1": ("inverse_dynamics_1", tau1_printed, tau1_corrected),
    "3link.tau2": ("inverse_dynamics_2", tau2_printed, tau2_corrected),
    "3link.tau3": ("inverse_dynamics_3", tau3, None),
    "3link.Cv1": ("bias_1", _row(C3, 0), _row(lambda P, q, v: C3(P, q, v, fix_c13=True), 0)),
    "3link.Cv2": ("bias_2", _row(C3, 1), _row(lambda P, q, v: C3(P, q, v, fix_row2=True), 1)),
    "3link.Cv3": ("bias_3", _row(C3, 2), None),
    "3link.tau_g": ("gravity", taug3, None),
    "3link.first_order.lhs": ("first_order", ss_lhs3_printed, ss_lhs3_corrected),
    "3link.first_order.rhs": ("first_order", ss_rhs3_printed, ss_rhs3_corrected),
}
for _i in range(3):
    for _j in range(3):
        _id = f"3link.M{_i + 1}{_j + 1}"
        _fix = _entry(M3_corrected, _i, _j) if (_i, _j) == (0, 1) else None
        ENTRIES[_id] = (f"mass_matrix_{_i + 1}{_j + 1}", _entry(M3, _i, _j), _fix)
