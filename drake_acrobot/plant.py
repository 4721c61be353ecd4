"""Load a point-mass acrobot URDF into a continuous-time ``MultibodyPlant``.

The loader checks that what it loaded is a planar acrobot (a serial chain of
revolute joints about parallel axes, welded to the world, no floating body) and
raises :class:`~drake_acrobot.errors.UrdfError` with one sentence otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import RevoluteJoint
from pydrake.systems.framework import DiagramBuilder

from .errors import UrdfError
from .params import DEFAULT_GRAVITY, AcrobotParams
from .urdf import acrobot_urdf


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
        path = Path(urdf_path)
        if not path.is_file():
            raise UrdfError(f"URDF file not found: {path}")
        return path.read_text()
    return str(urdf_text)


def _parse(plant: MultibodyPlant, text: str) -> None:
    if not text.strip():
        raise UrdfError("the URDF is empty")
    try:
        Parser(plant).AddModelsFromString(text, "urdf")
    except RuntimeError as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise UrdfError(f"malformed URDF: {first}") from None


def _check_acrobot(plant: MultibodyPlant) -> tuple[int, tuple[int, ...]]:
    """Validate the finalized plant's topology; return (n_links, actuated joints)."""
    if plant.GetFloatingBaseBodies():
        raise UrdfError("the URDF has a floating base; weld the acrobot's base to the world")
    revolute, other = [], []
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_velocities() == 0:
            continue  # welds
        (revolute if isinstance(joint, RevoluteJoint) else other).append(joint)
    if other:
        names = ", ".join(f"{j.name()} ({j.type_name()})" for j in other)
        raise UrdfError(f"an acrobot has only revolute joints, found {names}")
    if not revolute:
        raise UrdfError("the URDF has no revolute joints; an acrobot needs a chain of them")
    revolute.sort(key=lambda j: j.position_start())
    if [j.position_start() for j in revolute] != list(range(len(revolute))):
        raise UrdfError("the joints' positions are not ordered root to tip")
    for k in range(1, len(revolute)):
        if revolute[k].parent_body().index() != revolute[k - 1].child_body().index():
            raise UrdfError(
                f"joint {revolute[k].name()} does not hang from the link of "
                f"{revolute[k - 1].name()}; an acrobot is a serial chain"
            )
    axis0 = revolute[0].revolute_axis()
    for joint in revolute[1:]:
        if np.linalg.norm(np.cross(axis0, joint.revolute_axis())) > 1e-9:
            raise UrdfError(f"joint {joint.name()} turns about a different axis; not planar")
    if revolute[0].parent_body().index() != plant.world_body().index() and not _welded(
        plant, revolute[0].parent_body()
    ):
        raise UrdfError("the first joint's parent is not welded to the world")
    joint_number = {j.index(): k + 1 for k, j in enumerate(revolute)}
    actuated = []
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        actuated.append(joint_number[actuator.joint().index()])
    return len(revolute), tuple(actuated)


def _welded(plant: MultibodyPlant, body) -> bool:
    world = plant.world_body().index()
    return world in {b.index() for b in plant.GetBodiesWeldedTo(body)}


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
    """Load an acrobot into a finalized continuous-time ``MultibodyPlant``.

    Give exactly one source: ``params`` (the URDF is generated), ``urdf_path`` or
    ``urdf_text``. With ``builder`` the plant is added to it together with a
    ``SceneGraph`` (for drawing); without, a bare plant is made (fastest for
    dynamics and optimization). Gravity (m/s^2, along world -z) is
    ``params.gravity``, else ``gravity``, else 9.81: a URDF does not carry it.

    Raises:
        UrdfError: the URDF is missing, malformed, or not a planar acrobot.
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
    n_links, actuated = _check_acrobot(plant)
    return AcrobotModel(plant, scene_graph, n_links, actuated)


def params_from_model(model: AcrobotModel, *, gravity: float | None = None,
                      tolerance: float = 1e-9) -> AcrobotParams:
    """Read masses, lengths, actuation and effort limit back from a loaded acrobot.

    Each link must be a point mass (zero rotational inertia about its mass) and the next
    joint must sit at that mass: the point-mass acrobot the equations describe.

    Raises:
        UrdfError: a link is not a point mass at the tip of its link.
    """
    plant = model.plant
    joints = sorted((plant.get_joint(i) for i in plant.GetJointIndices()
                     if plant.get_joint(i).num_velocities() == 1),
                    key=lambda j: j.position_start())
    masses, lengths = [], []
    for k, joint in enumerate(joints):
        body = joint.child_body()
        com = np.asarray(body.default_com())
        mass = body.default_mass()
        about_com = body.default_spatial_inertia().Shift(com).CalcRotationalInertia()
        if mass <= 0 or np.max(np.abs(about_com.CopyToFullMatrix3())) > tolerance * max(mass, 1):
            raise UrdfError(f"link {body.name()} is not a point mass (mass {mass} kg, "
                            "nonzero rotational inertia about its mass)")
        masses.append(mass)
        lengths.append(float(np.linalg.norm(com)))
        if k + 1 < len(joints):
            X = joints[k + 1].frame_on_parent().GetFixedPoseInBodyFrame()
            if np.linalg.norm(X.translation() - com) > 1e-9 * max(1.0, lengths[-1]):
                raise UrdfError(f"the mass of {body.name()} is not at the next joint; "
                                "a point-mass acrobot carries each mass at its link's tip")
    limits = {plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()}
    limit = limits.pop() if len(limits) == 1 else None
    return AcrobotParams(masses=tuple(masses), lengths=tuple(lengths),
                         gravity=DEFAULT_GRAVITY if gravity is None else gravity,
                         actuated_joints=model.actuated_joints,
                         torque_limit=limit if limit is not None and np.isfinite(limit) else None)
