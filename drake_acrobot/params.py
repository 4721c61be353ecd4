"""Physical parameters of a planar chain of revolute joints: acrobots, pendubots, n-link chains.

Conventions (used throughout the package):

* ``n`` links, root to tip. Link ``i`` hangs from joint ``i``; ``lengths[i-1]`` (m) is the
  distance from joint ``i`` to joint ``i+1`` (for the last link: to its tip, used for drawing
  only). Its mass ``masses[i-1]`` (kg) sits ``com[i-1]`` (m) along the link from joint ``i``
  (negative: beyond the joint, above it when hanging), with rotational inertia
  ``inertias[i-1]`` (kg*m^2) about the centre of mass, about the joint axis. The default
  (``com`` and ``inertias`` None) is the note's: a point mass at each link's tip.
* Joint ``i`` (1-based) is the revolute joint at the root of link ``i``; joint 1 is the
  shoulder, fixed to the world. Every joint turns about the world y axis; ``axes[i-1]`` is
  its direction, -1 (about -y, the default) or +1 (about +y). ``q1`` is measured from the
  downward vertical, ``q2..qn`` relative to the previous link. With every axis -y, positive
  angles swing toward +x; ``q = 0`` hangs straight down.
* ``damping[i-1]`` (N*m*s/rad): viscous friction at joint ``i``, torque ``-b_i v_i``.
* ``actuated_joints`` lists 1-based joint numbers; the default is every joint but the first
  (the acrobot); an empty list is a passive chain (it simulates, but cannot be planned for).
  Inputs ``u`` are the torques (N*m) at those joints, in that order, each with its own effort
  limit (``torque_limit``: one number for all, one per actuated joint, or None).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import ParameterError

MIN_LINKS, MAX_LINKS = 2, 10
SUPPORTED_LINK_COUNTS = tuple(range(MIN_LINKS, MAX_LINKS + 1))
DEFAULT_GRAVITY = 9.81  # m/s^2
DEFAULT_TORQUE_LIMIT = 10.0  # N*m, the swing-up default
DEFAULT_MESH_TOLERANCE = 1e-2
"""rad, rad/s: the swing-up's default bound on every segment's independent-integration error
(``Strategy.mesh_tolerance``)."""

DEFAULT_REJECT_MISS = 1.0
"""rad, rad/s: a swing-up whose knots, each segment integrated on its own, still miss the next
knot by more than this after the mesh is no trajectory of the model and is reported failed
(``Strategy.reject_miss``): a radian is beyond what a controller linearized about the plan
can take up (sin departs from its tangent by 16 % there)."""

BOUNDS = {
    "masses": (1e-6, 1e6),  # kg
    "lengths": (1e-4, 1e4),  # m
    "com": (-1e4, 1e4),  # m
    "inertias": (0.0, 1e8),  # kg*m^2
    "damping": (0.0, 1e6),  # N*m*s/rad
    "gravity": (0.0, 1e3),  # m/s^2
    "torque_limit": (1e-9, 1e6),  # N*m
}
"""The physically meaningful range of every parameter (inclusive; SI units). Outside it the
equations are numerically meaningless (a 1e-300 kg link makes the mass matrix singular in
floating point), so :class:`AcrobotParams` refuses it, naming the bound."""


def _in_range(name: str, values: tuple[float, ...]) -> tuple[float, ...]:
    low, high = BOUNDS[name]
    for i, x in enumerate(values, start=1):
        if not low <= x <= high:
            raise ParameterError(f"{name}[{i}] = {x!r} is outside the supported range "
                                 f"[{low:g}, {high:g}]")
    return values


def _numbers(name: str, values, count: int | None = None) -> tuple[float, ...]:
    """``values`` as a tuple of finite floats (``count`` of them, if given)."""
    if isinstance(values, str | bytes) or not hasattr(values, "__len__"):
        raise ParameterError(f"{name} must be a list of numbers, got {values!r}")
    out = []
    for i, value in enumerate(values, start=1):
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"{name}[{i}] must be a number, got {value!r}") from None
        if not math.isfinite(x):
            raise ParameterError(f"{name}[{i}] must be finite, got {value!r}")
        out.append(x)
    if count is not None and len(out) != count:
        raise ParameterError(f"{name} has {len(out)} entries for {count} links; give one per link")
    return tuple(out)


def _positive(name: str, values: tuple[float, ...], *, zero: bool = False) -> tuple[float, ...]:
    for i, x in enumerate(values, start=1):
        if x < 0 or (x == 0 and not zero):
            raise ParameterError(f"{name}[{i}] must be {'>= 0' if zero else '> 0'}, got {x!r}")
    return values


@dataclass(frozen=True)
class AcrobotParams:
    """A planar chain: masses (kg), lengths (m), centres of mass (m), inertias (kg*m^2),
    joint damping (N*m*s/rad), axes, gravity (m/s^2), actuation and effort limits (N*m).

    See the module docstring for the conventions. ``com``, ``inertias``, ``damping`` and
    ``axes`` default (None) to the note's point-mass chain: ``com = lengths``, no inertia, no
    damping, every axis -y. ``torque_limit`` is one bound for every actuated joint, a
    sequence with one per actuated joint (None entries: unlimited), or None (no limit).
    After construction every optional field holds its full per-link (or per-input) tuple.
    """

    masses: tuple[float, ...] = (1.0, 1.0)
    lengths: tuple[float, ...] = (1.0, 1.0)
    gravity: float = DEFAULT_GRAVITY
    actuated_joints: tuple[int, ...] | None = field(default=None)
    torque_limit: float | Sequence[float | None] | None = None
    com: tuple[float, ...] | None = None
    inertias: tuple[float, ...] | None = None
    damping: tuple[float, ...] | None = None
    axes: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        masses = _in_range("masses", _positive("masses", _numbers("masses", self.masses)))
        n = check_link_count(len(masses))
        lengths = _in_range("lengths", _positive("lengths", _numbers("lengths", self.lengths)))
        if len(lengths) != n:
            raise ParameterError(
                f"masses has {n} entries but lengths has {len(lengths)}; "
                "give one mass and one length per link"
            )
        com = lengths if self.com is None else _in_range("com", _numbers("com", self.com, n))
        inertias = (0.0,) * n if self.inertias is None else _in_range("inertias", _positive(
            "inertias", _numbers("inertias", self.inertias, n), zero=True))
        damping = (0.0,) * n if self.damping is None else _in_range("damping", _positive(
            "damping", _numbers("damping", self.damping, n), zero=True))
        axes = (-1,) * n if self.axes is None else self._check_axes(n)
        g = _as_float("gravity", self.gravity)
        if not math.isfinite(g) or g < 0.0:
            raise ParameterError(f"gravity must be finite and >= 0, got {self.gravity!r}")
        if g > BOUNDS["gravity"][1]:
            raise ParameterError(f"gravity = {g!r} is outside the supported range "
                                 f"[0, {BOUNDS['gravity'][1]:g}] m/s^2")
        actuated = self._check_actuated(n)
        limits = self._check_limits(len(actuated))
        if masses[-1] * com[-1] ** 2 + inertias[-1] <= 0.0:
            raise ParameterError(
                f"link {n} has no inertia about its joint (its mass sits on the joint and its "
                "inertia is 0): joint {n}'s acceleration is undefined; give it a com or inertia"
            )
        for name, value in (("masses", masses), ("lengths", lengths), ("com", com),
                            ("inertias", inertias), ("damping", damping), ("axes", axes),
                            ("gravity", g), ("actuated_joints", actuated),
                            ("torque_limit", limits)):
            object.__setattr__(self, name, value)

    def _check_axes(self, n: int) -> tuple[int, ...]:
        axes = tuple(self.axes)
        if len(axes) != n or any(a not in (-1, 1) for a in axes):
            raise ParameterError(f"axes must be {n} entries of -1 (about -y) or +1 (about +y), "
                                 f"got {self.axes!r}")
        return tuple(int(a) for a in axes)

    def _check_actuated(self, n: int) -> tuple[int, ...]:
        if self.actuated_joints is None:
            return tuple(range(2, n + 1))
        if isinstance(self.actuated_joints, str | bytes) or not hasattr(self.actuated_joints,
                                                                          "__len__"):
            raise ParameterError(f"actuated_joints must be a list of joint numbers, "
                                 f"got {self.actuated_joints!r}")
        joints = tuple(self.actuated_joints)
        for j in joints:
            if not isinstance(j, int | np.integer) or isinstance(j, bool) or not 1 <= j <= n:
                raise ParameterError(
                    f"actuated_joints entries must be joint numbers 1..{n}, got {j!r}"
                )
        if len(set(joints)) != len(joints) or list(joints) != sorted(joints):
            raise ParameterError(
                f"actuated_joints must be strictly increasing without repeats, got {joints}"
            )
        return tuple(int(j) for j in joints)

    def _check_limits(self, n_inputs: int) -> tuple[float | None, ...]:
        limit = self.torque_limit
        if limit is None or isinstance(limit, int | float | np.floating | np.integer):
            limits = (limit,) * n_inputs
        elif isinstance(limit, str | bytes) or not hasattr(limit, "__len__"):
            raise ParameterError(f"torque_limit must be a number, a list or None, got {limit!r}")
        else:
            limits = tuple(limit)
            if len(limits) != n_inputs:
                raise ParameterError(f"torque_limit has {len(limits)} entries for {n_inputs} "
                                     "actuated joints; give one per actuated joint")
        out = []
        for value in limits:
            if value is None:
                out.append(None)
                continue
            x = _as_float("torque_limit", value)
            if not math.isfinite(x) or x <= 0.0:
                raise ParameterError(
                    f"torque_limit must be finite and > 0 (or None for no limit), got {value!r}"
                )
            if x > BOUNDS["torque_limit"][1]:
                raise ParameterError(f"torque_limit = {x!r} is outside the supported range "
                                     f"(0, {BOUNDS['torque_limit'][1]:g}] N*m (None: no limit)")
            out.append(x)
        return tuple(out)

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
    def effort_limits(self) -> np.ndarray:
        """|u_k| bound per actuated joint, N*m; ``inf`` where unlimited."""
        return np.array([np.inf if x is None else x for x in self.torque_limit])

    @property
    def limited(self) -> bool:
        """Whether any actuated joint has an effort limit."""
        return any(x is not None for x in self.torque_limit)

    @property
    def point_masses(self) -> bool:
        """Whether this is the note's model: point masses at the tips, no inertia, no damping,
        every axis -y (so the hand-derived equations of :mod:`drake_acrobot.equations` apply,
        for 2 and 3 links)."""
        return (self.com == self.lengths and not any(self.inertias)
                and not any(self.damping) and all(a == -1 for a in self.axes))

    @property
    def energy_scale(self) -> float:
        """g * sum_k m_k * |depth of mass k, hanging|, J: the depth of the potential well,
        used to make energy errors relative. So that it is never 0, g below 1 m/s^2 counts as
        1 m/s^2 and the depths as at least 1 mm."""
        depth, reach = 0.0, 0.0
        for m, length, r in zip(self.masses, self.lengths, self.com, strict=True):
            depth += m * abs(reach + r)
            reach += length
        return max(self.gravity, 1.0) * max(depth, 1e-3 * sum(self.masses))

    def to_dict(self) -> dict:
        """Plain-JSON form (SI units)."""
        return {
            "n_links": self.n_links,
            "masses_kg": list(self.masses),
            "lengths_m": list(self.lengths),
            "com_m": list(self.com),
            "inertias_kg_m2": list(self.inertias),
            "damping_N_m_s_per_rad": list(self.damping),
            "axes_y": list(self.axes),
            "gravity_m_s2": self.gravity,
            "actuated_joints": list(self.actuated_joints),
            "torque_limit_Nm": list(self.torque_limit),
        }


def _as_float(name: str, value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None


def check_link_count(n_links: int) -> int:
    """Return ``n_links`` if it is a supported link count, else raise ParameterError."""
    if n_links not in SUPPORTED_LINK_COUNTS:
        raise ParameterError(
            f"a chain of {n_links} links is not supported; the link count must be "
            f"{MIN_LINKS} to {MAX_LINKS}"
        )
    return n_links


def default_params(n_links: int = 2, *, torque_limit: float | None = DEFAULT_TORQUE_LIMIT
                   ) -> AcrobotParams:
    """The note's acrobot, for any link count: every mass 1 kg at the tip of a 1 m link,
    g = 9.81 m/s^2.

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
