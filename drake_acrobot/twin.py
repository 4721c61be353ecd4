"""A symbolic twin of the plant: the hand-derived equations as a Drake ``SymbolicVectorSystem``.

Same state ``x = [q, v]``, same input ``u`` and, as ``verify`` shows to ~1e-14, the same
``xdot`` as the ``MultibodyPlant`` loaded from the URDF, but about six times cheaper for
``DirectCollocation`` to differentiate (measured: 0.09 ms against 0.53 ms per collocation
constraint, 2 links). The swing-up strategy solves its seed and refinement stages on the twin
and its final stage on the plant.
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression, MakeVectorVariable
from pydrake.systems.primitives import SymbolicVectorSystem

from . import equations as eq
from .params import AcrobotParams


def _det(M):
    if M.shape == (2, 2):
        return M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    return (M[0, 0] * (M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1])
            - M[0, 1] * (M[1, 0] * M[2, 2] - M[1, 2] * M[2, 0])
            + M[0, 2] * (M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0]))


def solve_cramer(M: np.ndarray, r: np.ndarray) -> np.ndarray:
    """M^-1 r for a 2x2 or 3x3 M of symbolic expressions (Cramer's rule)."""
    det = _det(M)
    out = []
    for i in range(M.shape[0]):
        Mi = M.copy()
        Mi[:, i] = r
        out.append(_det(Mi) / det)
    return np.array(out, dtype=object)


def symbolic_dynamics(params: AcrobotParams):
    """(x, u, xdot): symbolic variables and ``f(x, u)`` from :mod:`equations`."""
    n = params.n_links
    x = MakeVectorVariable(2 * n, "x")
    u = MakeVectorVariable(params.n_inputs, "u")
    q = np.array([Expression(xi) for xi in x[:n]], dtype=object)
    v = np.array([Expression(xi) for xi in x[n:]], dtype=object)
    with np.errstate(all="ignore"):  # numpy's float checks misfire on object arrays
        tau = eq.gravity_torque(params, q) - eq.bias_term(params, q, v)
        tau = tau + eq.actuation_matrix(params) @ np.array([Expression(ui) for ui in u])
        vdot = solve_cramer(eq.mass_matrix(params, q), tau)
    return x, u, np.concatenate([v, vdot])


def make_twin(params: AcrobotParams) -> SymbolicVectorSystem:
    """The SymbolicVectorSystem with state x, input u (one port) and dynamics f(x, u)."""
    x, u, xdot = symbolic_dynamics(params)
    return SymbolicVectorSystem(state=x, input=u, dynamics=xdot)
