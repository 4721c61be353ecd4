"""Physical parameters of a point-mass acrobot.

Conventions (used throughout the package):

* ``n`` links; link ``i`` has length ``lengths[i-1]`` (m) and carries a point
  mass ``masses[i-1]`` (kg) at its tip. The links themselves are massless.
* Joint ``i`` (1-based) is the revolute joint at the root of link ``i``; joint 1
  is the shoulder, fixed to the world. ``q1`` is measured from the downward
  vertical, ``q2..qn`` relative to the previous link, all positive in the same
  sense. ``q = 0`` is hanging straight down.
* ``actuated_joints`` lists 1-based joint numbers; the default is every joint but
  the first (the acrobot). Inputs ``u`` are the torques (N*m) at those joints,
  in that order.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import ParameterError

SUPPORTED_LINK_COUNTS = (2, 3)
DEFAULT_GRAVITY = 9.81  # m/s^2
DEFAULT_TORQUE_LIMIT = 10.0  # N*m, the swing-up default
DEFAULT_MESH_TOLERANCE = 1e-2
"""rad, rad/s: the swing-up's default bound on every segment's independent-integration error
(``Strategy.mesh_tolerance``)."""


def _finite_positive(name: str, values: Sequence[float]) -> tuple[float, ...]:
    out = []
    for i, value in enumerate(values, start=1):
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"{name}[{i}] must be a number, got {value!r}") from None
        if not math.isfinite(x) or x <= 0.0:
            raise ParameterError(f"{name}[{i}] must be finite and > 0, got {value!r}")
        out.append(x)
    return tuple(out)


@dataclass(frozen=True)
class AcrobotParams:
    """A point-mass acrobot: masses (kg), lengths (m), gravity (m/s^2), actuation.

    Attributes:
        masses: point mass at the tip of each link, kg, root to tip.
        lengths: length of each link, m, root to tip.
        gravity: magnitude of gravitational acceleration, m/s^2 (acts along -z).
        actuated_joints: 1-based numbers of the joints that have a motor.
            ``None`` (the default) means every joint but the first.
        torque_limit: symmetric bound |u_i| <= torque_limit, N*m, on every
            actuated joint, or ``None`` for no limit.
    """

    masses: tuple[float, ...] = (1.0, 1.0)
    lengths: tuple[float, ...] = (1.0, 1.0)
    gravity: float = DEFAULT_GRAVITY
    actuated_joints: tuple[int, ...] | None = field(default=None)
    torque_limit: float | None = None

    def __post_init__(self) -> None:
        masses = _finite_positive("masses", _as_sequence("masses", self.masses))
        lengths = _finite_positive("lengths", _as_sequence("lengths", self.lengths))
        if len(masses) != len(lengths):
            raise ParameterError(
                f"masses has {len(masses)} entries but lengths has {len(lengths)}; "
                "give one mass and one length per link"
            )
        n = check_link_count(len(masses))
        g = _as_float("gravity", self.gravity)
        if not math.isfinite(g) or g < 0.0:
            raise ParameterError(f"gravity must be finite and >= 0, got {self.gravity!r}")
        actuated = self._check_actuated(n)
        limit = self.torque_limit
        if limit is not None:
            limit = _as_float("torque_limit", limit)
            if not math.isfinite(limit) or limit <= 0.0:
                raise ParameterError(
                    f"torque_limit must be finite and > 0 (or None for no limit), "
                    f"got {self.torque_limit!r}"
                )
        object.__setattr__(self, "masses", masses)
        object.__setattr__(self, "lengths", lengths)
        object.__setattr__(self, "gravity", g)
        object.__setattr__(self, "actuated_joints", actuated)
        object.__setattr__(self, "torque_limit", limit)

    def _check_actuated(self, n: int) -> tuple[int, ...]:
        if self.actuated_joints is None:
            return tuple(range(2, n + 1))
        joints = tuple(_as_sequence("actuated_joints", self.actuated_joints))
        for j in joints:
            if not isinstance(j, int) or isinstance(j, bool) or not 1 <= j <= n:
                raise ParameterError(
                    f"actuated_joints entries must be joint numbers 1..{n}, got {j!r}"
                )
        if len(set(joints)) != len(joints) or list(joints) != sorted(joints):
            raise ParameterError(
                f"actuated_joints must be strictly increasing without repeats, got {joints}"
            )
        if not joints:
            raise ParameterError("actuated_joints must name at least one joint")
        return joints

    @property
    def n_links(self) -> int:
        """Number of links (and of joints, and of generalized positions)."""
        return len(self.masses)

    @property
    def n_inputs(self) -> int:
        """Number of actuated joints (length of ``u``)."""
        return len(self.actuated_joints)

    @property
    def n_states(self) -> int:
        """Length of the state ``x = [q, v]``."""
        return 2 * self.n_links

    @property
    def energy_scale(self) -> float:
        """g * sum_k m_k * (l_1 + ... + l_k), J: the depth of the potential well.

        Equal to -U at the hanging equilibrium; used to make energy errors relative.
        """
        depth = 0.0
        reach = 0.0
        for m, length in zip(self.masses, self.lengths, strict=True):
            reach += length
            depth += m * reach
        return self.gravity * depth

    def to_dict(self) -> dict:
        """Plain-JSON form (SI units)."""
        return {
            "n_links": self.n_links,
            "masses_kg": list(self.masses),
            "lengths_m": list(self.lengths),
            "gravity_m_s2": self.gravity,
            "actuated_joints": list(self.actuated_joints),
            "torque_limit_Nm": self.torque_limit,
        }


def _as_sequence(name: str, values) -> Sequence:
    if isinstance(values, str | bytes) or not hasattr(values, "__len__"):
        raise ParameterError(f"{name} must be a list of numbers, got {values!r}")
    return values


def _as_float(name: str, value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None


def check_link_count(n_links: int) -> int:
    """Return ``n_links`` if it is a supported link count, else raise ParameterError."""
    if n_links not in SUPPORTED_LINK_COUNTS:
        raise ParameterError(
            f"an acrobot with {n_links} links is not supported; link count must be one of "
            f"{', '.join(map(str, SUPPORTED_LINK_COUNTS))}"
        )
    return n_links


def default_params(n_links: int = 2, *, torque_limit: float | None = DEFAULT_TORQUE_LIMIT
                   ) -> AcrobotParams:
    """The note's acrobot: every mass 1 kg, every length 1 m, g = 9.81 m/s^2.

    Joints 2..n are actuated, each with |u| <= ``torque_limit`` (10 N*m by default;
    ``None`` for unlimited).
    """
    check_link_count(n_links)
    return AcrobotParams(
        masses=(1.0,) * n_links, lengths=(1.0,) * n_links, torque_limit=torque_limit
    )



def hanging_state(params: AcrobotParams) -> np.ndarray:
    """x = 0: hanging straight down at rest."""
    return np.zeros(params.n_states)


def upright_state(params: AcrobotParams) -> np.ndarray:
    """q1 = pi, the other angles 0, v = 0: upright at rest (the swing-up's goal)."""
    x = hanging_state(params)
    x[0] = np.pi
    return x
