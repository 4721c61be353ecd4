"""Planar chains in Drake: URDF into a continuous-time ``MultibodyPlant``, and back.

:func:`load_acrobot` loads a chain (generated from parameters, or a user's URDF) into a
finalized plant and checks that it is a planar serial chain of revolute joints welded to the
world. :func:`read_chain` reads a user's plant back as :class:`AcrobotParams`, exactly or
not at all: every feature the parameters cannot represent is refused with one sentence that
names the element, and the chain read back is then rebuilt and compared with the file's own
plant at random states (mass matrix, bias, gravity and damping, state derivatives), so that
the package never plans or simulates a model other than the one the user gave.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import BodyIndex, RevoluteJoint
from pydrake.systems.framework import DiagramBuilder

from .errors import AcrobotError, UrdfError
from .params import DEFAULT_GRAVITY, MAX_LINKS, MIN_LINKS, AcrobotParams
from .urdf import acrobot_urdf

SUPPORTED = ("drake_acrobot models planar serial chains of revolute joints about the world "
             "y axis, welded to the world, hanging straight down at q = 0")


@dataclass(frozen=True)
class AcrobotModel:
    """A finalized plant and what the package needs to know about it.

    Attributes:
        plant: continuous-time ``MultibodyPlant`` (``time_step = 0``), finalized.
        scene_graph: its ``SceneGraph`` when built with geometry, else ``None``.
        n_links: number of revolute joints (= ``plant.num_positions()``).
        actuated_joints: 1-based joint numbers in actuator order.
    """

    plant: MultibodyPlant
    scene_graph: object | None
    n_links: int
    actuated_joints: tuple[int, ...]


def _urdf_source(params: AcrobotParams | None, urdf_path, urdf_text) -> str:
    given = [x is not None for x in (params, urdf_path, urdf_text)]
    if sum(given) != 1:
        raise UrdfError("give exactly one of params, urdf_path or urdf_text")
    if params is not None:
        return acrobot_urdf(params)
    if urdf_path is not None:
        return read_urdf_text(urdf_path)
    return str(urdf_text)


def read_urdf_text(path: str | Path) -> str:
    """The text of the URDF file ``path``; UrdfError (one sentence) if it cannot be read."""
    path = Path(path)
    if not path.is_file():
        raise UrdfError(f"URDF file not found: {path}")
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise UrdfError(f"{path} is not a text (UTF-8) file, so not a URDF") from None
    except OSError as err:
        raise UrdfError(f"cannot read the URDF {path}: {err.strerror or err}") from None


class _Warnings(logging.Handler):
    """Collects what Drake's parser warns about (e.g. attributes it ignores)."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


def _parse(plant: MultibodyPlant, text: str) -> None:
    if not text.strip():
        raise UrdfError("the URDF is empty")
    drake_log = logging.getLogger("drake")
    warnings = _Warnings()
    drake_log.addHandler(warnings)
    try:
        Parser(plant).AddModelsFromString(text, "urdf")
    except RuntimeError as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise UrdfError(f"malformed URDF: {first}") from None
    finally:
        drake_log.removeHandler(warnings)
    for message in warnings.messages:
        if "friction" in message:
            raise UrdfError("a joint has Coulomb friction (<dynamics friction=...>), which Drake's "
                            "MultibodyPlant ignores; drake_acrobot refuses it rather than plan "
                            "without it (remove the attribute to model the joint frictionless)")


def _chain_joints(plant: MultibodyPlant) -> list[RevoluteJoint]:
    """The revolute joints root to tip; UrdfError unless a serial chain welded to the world."""
    joints = [plant.get_joint(i) for i in plant.GetJointIndices()]
    world = plant.world_body()
    composite = {b.index(): frozenset(x.index() for x in plant.GetBodiesWeldedTo(b))
                 for b in (plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies()))}
    welded_to_world = composite[world.index()] | {world.index()}
    floating = [j for j in joints if "floating" in j.type_name()]  # what Drake adds on its own
    moving = [j for j in joints if j.num_velocities() > 0 and j not in floating]
    for joint in floating:
        body = joint.child_body()
        hangs = any(j.parent_body().index() in composite[body.index()] for j in moving)
        if hangs:
            raise UrdfError(f"the chain's base link {body.name()} is not welded to the world; "
                            f"add a fixed joint from world to {body.name()}")
        raise UrdfError(f"link {body.name()} has no joint, so Drake lets it float free; "
                        "attach it with a fixed joint or remove it")
    other = [j for j in moving if not isinstance(j, RevoluteJoint)]
    if other:
        names = ", ".join(f"{j.name()} ({j.type_name()})" for j in other)
        raise UrdfError(f"joint {names} is not revolute; {SUPPORTED}")
    if not moving:
        raise UrdfError(f"the URDF has no revolute joints; {SUPPORTED}")
    chain, carrier = [], welded_to_world
    remaining = list(moving)
    while remaining:
        children = [j for j in remaining if j.parent_body().index() in carrier]
        if not children:
            names = ", ".join(j.name() for j in remaining)
            raise UrdfError(f"joint {names} does not hang from the chain; {SUPPORTED}")
        if len(children) > 1:
            names = " and ".join(j.name() for j in children)
            raise UrdfError(f"joints {names} hang from the same link (a branch); {SUPPORTED}")
        joint = children[0]
        chain.append(joint)
        remaining.remove(joint)
        carrier = composite[joint.child_body().index()]
    if [j.position_start() for j in chain] != list(range(len(chain))):
        raise UrdfError("the joints' positions are not ordered root to tip")
    return chain


def _gravity(params: AcrobotParams | None, gravity: float | None) -> float:
    if params is not None:
        if gravity is not None and gravity != params.gravity:
            raise UrdfError("gravity given twice, in params and as an argument, and they differ")
        return params.gravity
    if gravity is None:
        return DEFAULT_GRAVITY
    return AcrobotParams(gravity=gravity).gravity  # validates


def load_acrobot(
    *,
    params: AcrobotParams | None = None,
    urdf_path: str | Path | None = None,
    urdf_text: str | None = None,
    builder: DiagramBuilder | None = None,
    gravity: float | None = None,
) -> AcrobotModel:
    """Load a chain into a finalized continuous-time ``MultibodyPlant``.

    Give exactly one source: ``params`` (the URDF is generated), ``urdf_path`` or
    ``urdf_text``. With ``builder`` the plant is added to it together with a
    ``SceneGraph`` (for drawing); without, a bare plant is made (fastest for
    dynamics and optimization). Gravity (m/s^2, along world -z) is
    ``params.gravity``, else ``gravity``, else 9.81: a URDF does not carry it.

    Raises:
        UrdfError: the URDF is missing, malformed, or not a planar serial chain of revolute
            joints welded to the world.
    """
    text = _urdf_source(params, urdf_path, urdf_text)
    if builder is None:
        plant, scene_graph = MultibodyPlant(time_step=0.0), None
    else:
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    _parse(plant, text)
    g = _gravity(params, gravity)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -g])
    plant.Finalize()
    joints = _chain_joints(plant)
    number = {j.index(): k + 1 for k, j in enumerate(joints)}
    actuated = tuple(number[plant.get_joint_actuator(i).joint().index()]
                     for i in plant.GetJointActuatorIndices())
    return AcrobotModel(plant, scene_graph, len(joints), actuated)


_STRAIGHT = 1e-9  # m per m of reach: how far off the vertical a joint or mass may sit


def read_chain(model: AcrobotModel) -> AcrobotParams:
    """The chain of a loaded plant as parameters, exactly, or UrdfError naming what is not.

    Read at q = 0: each link's mass, centre of mass and inertia about it (everything welded
    to the link included), the joints' positions and axes, damping, actuators and their
    effort limits. Refused: axes other than the world's +-y, joints or centres of mass off
    the vertical through the shoulder at q = 0 (offsets along y, the axis, are fine), rotor
    inertia, joint position or speed limits, a link count outside 2..10. Finally the chain
    is rebuilt from the parameters read and compared with ``model``'s plant at random
    states; any difference is refused too.
    """
    plant = model.plant
    joints = _chain_joints(plant)
    n = len(joints)
    if not MIN_LINKS <= n <= MAX_LINKS:
        raise UrdfError(f"the URDF has {n} revolute joints; drake_acrobot models chains of "
                        f"{MIN_LINKS} to {MAX_LINKS} links")
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.zeros(n))
    origins, axes = [], []
    for joint in joints:
        X_WF = joint.frame_on_parent().CalcPoseInWorld(context)
        axis = X_WF.rotation().matrix() @ joint.revolute_axis()
        if np.linalg.norm(np.abs(axis) - [0.0, 1.0, 0.0]) > 1e-9:
            raise UrdfError(f"joint {joint.name()} turns about ({axis[0]:.3g}, {axis[1]:.3g}, "
                            f"{axis[2]:.3g}) in the world; {SUPPORTED}")
        origins.append(X_WF.translation())
        axes.append(int(np.sign(axis[1])))
        _refuse_limits(joint)
    masses, com, inertias = _links(plant, context, joints, origins)
    lengths = [origins[k][2] - origins[k + 1][2] for k in range(n - 1)]
    reach = max(sum(abs(x) for x in lengths) + max(abs(c) for c in com), 1e-9)
    for k in range(1, n):
        offset = origins[k][0] - origins[0][0]
        if abs(offset) > _STRAIGHT * reach or lengths[k - 1] <= 0:
            raise UrdfError(f"joint {joints[k].name()} is not straight below joint "
                            f"{joints[k - 1].name()} at q = 0 (offset x {offset:.3g} m, "
                            f"z {-lengths[k - 1]:.3g} m); {SUPPORTED}")
    lengths.append(_last_length(plant, context, joints[-1], origins[-1], com[-1], inertias[-1],
                                lengths))
    actuated, limits = _actuators(plant, joints)
    g = -float(plant.gravity_field().gravity_vector()[2])
    try:
        params = AcrobotParams(masses=tuple(masses), lengths=tuple(lengths), com=tuple(com),
                               inertias=tuple(inertias),
                               damping=tuple(j.default_damping() for j in joints),
                               axes=tuple(axes), gravity=g, actuated_joints=actuated,
                               torque_limit=limits)
    except AcrobotError as err:
        raise UrdfError(f"the chain in the URDF is not valid: {err}") from None
    _check_same_dynamics(model, params)
    return params


def _refuse_limits(joint: RevoluteJoint) -> None:
    if np.isfinite(joint.position_lower_limits()).any() or \
            np.isfinite(joint.position_upper_limits()).any():
        raise UrdfError(f"joint {joint.name()} has position limits, which Drake's continuous "
                        "plant does not enforce; drake_acrobot refuses them rather than plan "
                        "past them (make it a continuous joint, and bound the plan with "
                        "--angle-bound)")
    if np.isfinite(joint.velocity_upper_limits()).any() or \
            np.isfinite(joint.velocity_lower_limits()).any():
        raise UrdfError(f"joint {joint.name()} has a speed limit, which Drake's continuous plant "
                        "does not enforce; drake_acrobot refuses it rather than plan past it "
                        "(remove velocity=..., and bound the plan with --speed-bound)")


def _links(plant, context, joints, origins):
    """(masses, com distances below each joint, inertias about the com about y) of the chain's
    links, each with everything welded to it."""
    masses, com, inertias = [], [], []
    reach = max(abs(origins[-1][2] - origins[0][2]), 1.0)
    for joint, origin in zip(joints, origins, strict=True):
        bodies = [b.index() for b in plant.GetBodiesWeldedTo(joint.child_body())]
        M = plant.CalcSpatialInertia(context, plant.world_frame(), bodies)
        mass = M.get_mass()
        name = joint.child_body().name()
        if not mass > 0:
            raise UrdfError(f"link {name} has no mass; every link of the chain needs one")
        p = M.get_com()
        if abs(p[0] - origin[0]) > _STRAIGHT * reach:
            raise UrdfError(f"the centre of mass of link {name} is {p[0] - origin[0]:.3g} m "
                            f"beside the vertical through joint {joint.name()} at q = 0; "
                            f"{SUPPORTED}")
        about_com = M.Shift(p).CalcRotationalInertia().CopyToFullMatrix3()
        masses.append(mass)
        com.append(float(origin[2] - p[2]))
        inertias.append(max(float(about_com[1, 1]), 0.0))
    return masses, com, inertias


def _last_length(plant, context, joint, origin, com: float, inertia: float,
                 lengths: list[float]) -> float:
    """The drawn length of the last link, which no joint ends: the deepest frame on it below
    its joint (e.g. Drake's acrobot's "hand"; the package writes a "tip" frame), else twice its
    centre of mass's distance for a body with inertia (a rod), that distance for a point mass."""
    body = joint.child_body()
    frames = [plant.get_frame(i) for i in plant.GetFrameIndices(body.model_instance())]
    depths = [origin[2] - f.CalcPoseInWorld(context).translation()[2] for f in frames
              if f.body().index() == body.index()]
    deepest = max(depths, default=0.0)
    if deepest > 0:
        return float(deepest)
    length = abs(com) * (2.0 if inertia > 0 else 1.0)
    return length if length > 0 else (lengths[-1] if lengths else 1.0)


def _actuators(plant, joints):
    number = {j.index(): k + 1 for k, j in enumerate(joints)}
    found = {}
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        if actuator.default_rotor_inertia() != 0.0:
            raise UrdfError(f"actuator {actuator.name()} has a rotor inertia; drake_acrobot does "
                            "not model reflected rotor inertia")
        limit = actuator.effort_limit()
        found[number[actuator.joint().index()]] = limit if math.isfinite(limit) else None
    joints_in_order = tuple(sorted(found))
    return joints_in_order, tuple(found[j] for j in joints_in_order)


_CHECK_STATES = 12
_CHECK_TOLERANCE = 1e-9


def _check_same_dynamics(model: AcrobotModel, params: AcrobotParams) -> None:
    """Compare the file's plant with the one rebuilt from ``params`` at random states."""
    from .dynamics import ChainDynamics

    theirs = model.plant
    ours = load_acrobot(params=params).plant
    rng = np.random.default_rng(0)
    ca, cb = theirs.CreateDefaultContext(), ours.CreateDefaultContext()
    dynamics = ChainDynamics(params)
    n = params.n_links
    for _ in range(_CHECK_STATES):
        x = np.r_[rng.uniform(-np.pi, np.pi, n), rng.uniform(-3.0, 3.0, n)]
        for plant, context in ((theirs, ca), (ours, cb)):
            plant.SetPositionsAndVelocities(context, x)
            if plant.num_actuators():
                plant.get_actuation_input_port().FixValue(context, np.zeros(plant.num_actuators()))
        terms = {
            "mass matrix": (theirs.CalcMassMatrix(ca), ours.CalcMassMatrix(cb)),
            "bias (velocity terms)": (theirs.CalcBiasTerm(ca), ours.CalcBiasTerm(cb)),
            "gravity": (theirs.CalcGravityGeneralizedForces(ca),
                        ours.CalcGravityGeneralizedForces(cb)),
            "state derivatives": (theirs.EvalTimeDerivatives(ca).CopyToVector(),
                                  dynamics.dynamics(x)),
        }
        for term, (a, b) in terms.items():
            scale = max(float(np.max(np.abs(a))), 1e-12)
            error = float(np.max(np.abs(a - b))) / scale
            if error > _CHECK_TOLERANCE:
                raise UrdfError(f"the chain read from the URDF does not reproduce the file's "
                                f"{term} in Drake (relative error {error:.1e}): the file has a "
                                "feature drake_acrobot does not model")
