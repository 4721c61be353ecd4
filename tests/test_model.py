"""Parameters, URDF generation and loading."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drake_acrobot import (
    AcrobotParams,
    ParameterError,
    UrdfError,
    acrobot_urdf,
    default_params,
    load_acrobot,
)
from drake_acrobot.urdf import shipped_urdf_path


@pytest.mark.parametrize("n", [2, 3])
def test_defaults(n):
    p = default_params(n)
    assert p.masses == (1.0,) * n and p.lengths == (1.0,) * n and p.gravity == 9.81
    assert p.actuated_joints == tuple(range(2, n + 1))
    assert p.n_states == 2 * n and p.n_inputs == n - 1


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(masses=(1.0, -1.0), lengths=(1.0, 1.0)), "masses[2]"),
        (dict(masses=(1.0, 1.0), lengths=(0.0, 1.0)), "lengths[1]"),
        (dict(masses=(1.0, math.nan), lengths=(1.0, 1.0)), "masses[2]"),
        (dict(masses=(1.0,) * 2, lengths=(1.0,) * 3), "masses has 2 entries"),
        (dict(masses=(1.0,) * 5, lengths=(1.0,) * 5), "5 links is not supported"),
        (dict(masses=(1.0,), lengths=(1.0,)), "1 links is not supported"),
        (dict(gravity=-9.81), "gravity"),
        (dict(gravity=math.inf), "gravity"),
        (dict(actuated_joints=(3,)), "joint numbers 1..2"),
        (dict(actuated_joints=(2, 2)), "without repeats"),
        (dict(actuated_joints=()), "at least one"),
        (dict(torque_limit=-1.0), "torque_limit"),
        (dict(masses="12", lengths=(1.0, 1.0)), "list of numbers"),
    ],
)
def test_bad_params_name_the_problem(kwargs, words):
    with pytest.raises(ParameterError, match=None) as info:
        AcrobotParams(**kwargs)
    assert words in str(info.value)
    assert isinstance(info.value, ValueError)


def test_default_params_rejects_link_count():
    with pytest.raises(ParameterError, match="4 links"):
        default_params(4)


@pytest.mark.parametrize("n", [2, 3])
def test_shipped_urdf_is_generator_output(n):
    assert shipped_urdf_path(n).read_text() == acrobot_urdf(default_params(n))


@pytest.mark.parametrize("n", [2, 3])
def test_loads_as_planar_chain(n):
    model = load_acrobot(urdf_path=shipped_urdf_path(n))
    plant = model.plant
    assert plant.is_finalized() and plant.time_step() == 0.0
    assert model.n_links == n == plant.num_positions() == plant.num_velocities()
    assert model.actuated_joints == tuple(range(2, n + 1))
    # Total mass and zero-configuration kinematics: masses hang straight down.
    context = plant.CreateDefaultContext()
    tip = plant.GetBodyByName(f"link{n}")
    X = plant.EvalBodyPoseInWorld(context, tip)
    assert np.allclose(X.translation(), [0, 0, -(n - 1)])
    # Positive q1 swings the chain toward +x (the documented drawing convention).
    plant.SetPositions(context, [np.pi / 2] + [0.0] * (n - 1))
    com = plant.CalcCenterOfMassPositionInWorld(context)
    assert com[0] > 0 and abs(com[2]) < 1e-12


def test_effort_limit_and_actuators_follow_params():
    p = AcrobotParams(masses=(1, 2, 3), lengths=(0.5, 1, 1.5), actuated_joints=(3,),
                      torque_limit=4.0)
    model = load_acrobot(params=p)
    assert model.actuated_joints == (3,)
    actuator = model.plant.get_joint_actuator(model.plant.GetJointActuatorIndices()[0])
    assert actuator.effort_limit() == 4.0
    assert 'effort="4.0"' in acrobot_urdf(p)


GOOD = acrobot_urdf(default_params(2))


@pytest.mark.parametrize(
    "text, words",
    [
        ("", "empty"),
        ("<robot name='x'><link name='a'>", "malformed URDF"),
        ("not xml at all", "malformed URDF"),
        (GOOD.replace('type="continuous"', 'type="prismatic"', 1), "only revolute joints"),
        (GOOD.replace('<joint name="base_weld" type="fixed">\n    <parent link="world"/>\n'
                      '    <child link="base"/>\n  </joint>\n', ''), "floating base"),
        (GOOD.replace('<parent link="link1"/>', '<parent link="link9"/>'), "malformed URDF"),
        (GOOD.replace('<axis xyz="0 -1 0"/>', '<axis xyz="1 0 0"/>', 1), "not planar"),
    ],
)
def test_bad_urdf_is_rejected_with_a_reason(text, words):
    with pytest.raises(UrdfError) as info:
        load_acrobot(urdf_text=text)
    assert words in str(info.value)
    assert "\n" not in str(info.value)


def test_missing_urdf_file(tmp_path):
    with pytest.raises(UrdfError, match="not found"):
        load_acrobot(urdf_path=tmp_path / "nope.urdf")


def test_one_source_only():
    with pytest.raises(UrdfError, match="exactly one"):
        load_acrobot(params=default_params(2), urdf_text=GOOD)


def test_params_read_back_from_a_urdf():
    from drake_acrobot.plant import params_from_model

    p = AcrobotParams(masses=(1.2, 0.8, 2.0), lengths=(0.5, 1.5, 0.7), torque_limit=7.0)
    back = params_from_model(load_acrobot(urdf_text=acrobot_urdf(p)))
    assert np.allclose(back.masses, p.masses) and np.allclose(back.lengths, p.lengths)
    assert back.actuated_joints == (2, 3) and back.torque_limit == 7.0


def test_params_from_a_urdf_that_is_not_point_mass():
    from drake_acrobot.plant import params_from_model

    moved = GOOD.replace('<origin xyz="0 0 -1.0" rpy="0 0 0"/>\n      <mass', '<origin xyz="0 0 '
                         '-0.5" rpy="0 0 0"/>\n      <mass', 1)
    with pytest.raises(UrdfError, match="not at the next joint"):
        params_from_model(load_acrobot(urdf_text=moved))


def test_write_urdf_round_trips(tmp_path):
    from drake_acrobot.urdf import write_urdf

    p = AcrobotParams(masses=(2.0, 1.0), lengths=(0.5, 0.25))
    path = write_urdf(p, tmp_path / "a.urdf")
    assert path.read_text() == acrobot_urdf(p)
    assert load_acrobot(urdf_path=path).n_links == 2
