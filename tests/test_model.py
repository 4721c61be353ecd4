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
from drake_acrobot.chains import REFERENCE_CHAINS, reference_chain, shipped_urdf_path
from drake_acrobot.plant import read_chain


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
        (dict(masses=(1.0,) * 11, lengths=(1.0,) * 11), "11 links is not supported"),
        (dict(masses=(1.0,), lengths=(1.0,)), "1 links is not supported"),
        (dict(gravity=-9.81), "gravity"),
        (dict(gravity=math.inf), "gravity"),
        (dict(actuated_joints=(3,)), "joint numbers 1..2"),
        (dict(actuated_joints=(2, 2)), "without repeats"),
        (dict(actuated_joints=(2, 1)), "strictly increasing"),
        (dict(torque_limit=-1.0), "torque_limit"),
        (dict(torque_limit=(1.0, 2.0)), "torque_limit has 2 entries for 1 actuated"),
        (dict(masses="12", lengths=(1.0, 1.0)), "list of numbers"),
        (dict(com=(1.0,)), "com has 1 entries for 2 links"),
        (dict(inertias=(0.1, -0.1)), "inertias[2] must be >= 0"),
        (dict(damping=(0.1, math.inf)), "damping[2] must be finite"),
        (dict(axes=(1, 0)), "axes must be 2 entries of -1"),
        (dict(com=(1.0, 0.0)), "link 2 has no inertia about its joint"),
    ],
)
def test_bad_params_name_the_problem(kwargs, words):
    with pytest.raises(ParameterError, match=None) as info:
        AcrobotParams(**kwargs)
    assert words in str(info.value)
    assert isinstance(info.value, ValueError)


def test_default_params_for_any_supported_link_count():
    for n in range(2, 11):
        assert default_params(n).n_links == n and default_params(n).point_masses
    with pytest.raises(ParameterError, match="11 links"):
        default_params(11)


def test_general_chain_fields_are_normalized():
    p = AcrobotParams(masses=(1, 2, 3), lengths=(1, 1, 1), actuated_joints=(1, 3),
                      torque_limit=(5.0, None))
    assert p.com == (1.0, 1.0, 1.0) and p.inertias == (0.0,) * 3 and p.damping == (0.0,) * 3
    assert p.axes == (-1, -1, -1) and p.torque_limit == (5.0, None) and p.limited
    assert np.array_equal(p.effort_limits, [5.0, np.inf])
    assert AcrobotParams(actuated_joints=()).n_inputs == 0  # a passive chain
    assert not AcrobotParams(com=(0.5, 1.0)).point_masses


@pytest.mark.parametrize("name", REFERENCE_CHAINS)
def test_shipped_urdf_is_generator_output(name):
    chain = reference_chain(name)
    assert shipped_urdf_path(name).read_text() == acrobot_urdf(chain)
    back = read_chain(load_acrobot(urdf_path=shipped_urdf_path(name)))
    for field in ("masses", "lengths", "com", "inertias", "damping"):
        assert np.allclose(getattr(back, field), getattr(chain, field), rtol=1e-12, atol=1e-15)
    assert (back.axes, back.actuated_joints, back.torque_limit) == \
        (chain.axes, chain.actuated_joints, chain.torque_limit)


def test_the_dfki_acrobot_matches_its_projects_plant():
    # The double_pendulum project's plant (inertias about the joints): M11 = I1 + I2 + m2 l1^2
    # + 2 m2 l1 r2 cos q2, M12 = I2 + m2 l1 r2 cos q2, M22 = I2, and its gravity vector.
    from drake_acrobot.chains import DFKI_C1_MODEL_1_0 as d
    from drake_acrobot.chains import dfki_acrobot
    from drake_acrobot.dynamics import ChainDynamics

    (m1, m2), (l1, _), (r1, r2), (I1, I2), g = d["m"], d["l"], d["r"], d["I"], d["g"]
    model = ChainDynamics(dfki_acrobot())
    rng = np.random.default_rng(2)
    for q in rng.uniform(-np.pi, np.pi, (10, 2)):
        c2 = np.cos(q[1])
        M = [[I1 + I2 + m2 * l1**2 + 2 * m2 * l1 * r2 * c2, I2 + m2 * l1 * r2 * c2],
             [I2 + m2 * l1 * r2 * c2, I2]]
        G = [-m1 * g * r1 * np.sin(q[0]) - m2 * g * (l1 * np.sin(q[0]) + r2 * np.sin(q.sum())),
             -m2 * g * r2 * np.sin(q.sum())]
        assert np.allclose(model.mass_matrix(q), M, rtol=1e-13, atol=1e-15)
        assert np.allclose(model.gravity_torque(q), G, rtol=1e-13, atol=1e-15)
    assert dfki_acrobot().actuated_joints == (2,) and dfki_acrobot().torque_limit == (6.0,)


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
GOOD3 = acrobot_urdf(default_params(3))
WELD = ('<joint name="base_weld" type="fixed">\n    <parent link="world"/>\n'
        '    <child link="base"/>\n  </joint>\n')


@pytest.mark.parametrize(
    "text, words",
    [
        ("", "empty"),
        ("<robot name='x'><link name='a'>", "malformed URDF"),
        ("not xml at all", "malformed URDF"),
        (GOOD.replace('type="continuous"', 'type="prismatic"', 1),
         "joint joint1 (prismatic) is not revolute"),
        (GOOD.replace(WELD, ''), "base link base is not welded to the world"),
        (GOOD.replace('<parent link="link1"/>', '<parent link="link9"/>'), "malformed URDF"),
        (GOOD.replace('</robot>', '<link name="loose"/></robot>'), "link loose has no joint"),
        (GOOD3.replace('<parent link="link2"/>', '<parent link="link1"/>'),
         "hang from the same link (a branch)"),
    ],
)
def test_bad_urdf_is_rejected_with_a_reason(text, words):
    with pytest.raises(UrdfError) as info:
        load_acrobot(urdf_text=text)
    assert words in str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "edit, words",
    [
        (lambda t: t.replace('<axis xyz="0 -1 0"/>', '<axis xyz="1 0 0"/>', 1),
         "joint joint1 turns about (1, 0, 0)"),
        (lambda t: t.replace('<axis xyz="0 -1 0"/>', '<axis xyz="0 0 1"/>'),
         "turns about (0, 0, 1)"),
        (lambda t: t.replace('<origin xyz="0 0 -1.0" rpy="0 0 0"/>\n    <axis',
                             '<origin xyz="0.1 0 -1.0" rpy="0 0 0"/>\n    <axis'),
         "joint joint2 is not straight below joint joint1"),
        (lambda t: t.replace('<origin xyz="0 0 -1.0" rpy="0 0 0"/>\n      <mass',
                             '<origin xyz="0.2 0 -1.0" rpy="0 0 0"/>\n      <mass', 1),
         "centre of mass of link link1 is 0.2 m beside"),
        (lambda t: t.replace('<axis xyz="0 -1 0"/>', '<axis xyz="0 -1 0"/>\n    <dynamics '
                             'damping="0.1" friction="0.3"/>', 1), "Coulomb friction"),
        (lambda t: t.replace('type="continuous"', 'type="revolute"', 1).replace(
            '<axis xyz="0 -1 0"/>', '<axis xyz="0 -1 0"/>\n    <limit lower="-1" upper="1" '
            'effort="5" velocity="10"/>', 1), "joint joint1 has position limits"),
        (lambda t: t.replace('<limit effort="10.0"/>', '<limit effort="10.0" velocity="3"/>'),
         "joint joint2 has a speed limit"),
        (lambda t: t.replace('<actuator name="u2"/>', '<actuator name="u2"><drake:rotor_inertia '
                             'value="0.01"/></actuator>').replace(
            '<robot name', '<robot xmlns:drake="http://drake.mit.edu" name'), "rotor inertia"),
        (lambda t: t.replace('<mass value="1.0"/>', '<mass value="0"/>', 1),
         "link link1 has no mass"),
    ],
)
def test_chains_drake_acrobot_cannot_model_are_refused_in_one_line(edit, words):
    text = edit(GOOD)
    assert text != GOOD
    with pytest.raises(UrdfError) as info:
        read_chain(load_acrobot(urdf_text=text))
    assert words in str(info.value), str(info.value)
    assert "\n" not in str(info.value)


def test_a_chain_of_eleven_links_is_refused():
    text = acrobot_urdf(default_params(10))
    eleven = text.replace("</robot>", '<link name="link11"><inertial><mass value="1"/><inertia '
                          'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/><origin xyz="0 0 -1"/>'
                          '</inertial></link><joint name="joint11" type="continuous"><parent '
                          'link="link10"/><child link="link11"/><origin xyz="0 0 -1"/><axis '
                          'xyz="0 -1 0"/></joint></robot>')
    with pytest.raises(UrdfError, match="11 revolute joints; drake_acrobot models chains of 2"):
        read_chain(load_acrobot(urdf_text=eleven))


def test_drakes_own_acrobot_is_read_exactly():
    # Inertias about the centres of mass, damping 0.1, axes +y, joints offset along y, no
    # effort limit, a base with collision geometry: all of it read, none of it dropped.
    from drake_acrobot.chains import drake_acrobot_urdf_path

    p = read_chain(load_acrobot(urdf_path=drake_acrobot_urdf_path()))
    assert p.masses == (1.0, 1.0) and p.com == (0.5, 1.0) and p.lengths[0] == 1.0
    assert np.allclose(p.inertias, (0.083, 0.33), rtol=1e-12)
    assert p.damping == (0.1, 0.1) and p.axes == (1, 1)
    assert p.actuated_joints == (2,) and p.torque_limit == (None,)


def test_valid_variations_are_accepted():
    # Transmissions in reverse order, offsets along the axis, extra bodies welded to a link.
    p = AcrobotParams(masses=(1, 1, 1), lengths=(1, 1, 1), actuated_joints=(2, 3))
    text = acrobot_urdf(p)
    t2 = text[text.index('  <transmission type="SimpleTransmission" name="transmission2">'):
              text.index('  <transmission type="SimpleTransmission" name="transmission3">')]
    reversed_ = text.replace(t2, "").replace("</robot>", t2 + "</robot>")
    assert read_chain(load_acrobot(urdf_text=reversed_)).actuated_joints == (2, 3)
    shifted = text.replace('<origin xyz="0 0 -1.0" rpy="0 0 0"/>\n    <axis',
                           '<origin xyz="0 0.2 -1.0" rpy="0 0 0"/>\n    <axis')
    assert read_chain(load_acrobot(urdf_text=shifted)) == read_chain(load_acrobot(urdf_text=text))
    welded = text.replace("</robot>", '<link name="weight"><inertial><origin xyz="0 0 -0.5"/>'
                          '<mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" '
                          'izz="0.1"/></inertial></link><joint name="w" type="fixed"><parent '
                          'link="link1"/><child link="weight"/></joint></robot>')
    heavy = read_chain(load_acrobot(urdf_text=welded))
    assert heavy.masses[0] == pytest.approx(3.0)  # 1 kg at 1 m and 2 kg at 0.5 m
    assert heavy.com[0] == pytest.approx(2.0 / 3.0)
    assert heavy.inertias[0] == pytest.approx(0.1 + 1 * (1 / 3) ** 2 + 2 * (1 / 6) ** 2)


def test_a_urdf_without_transmissions_is_a_passive_chain():
    passive = GOOD[:GOOD.index("  <transmission")] + "</robot>\n"
    p = read_chain(load_acrobot(urdf_text=passive))
    assert p.actuated_joints == () and p.n_inputs == 0


def test_missing_urdf_file(tmp_path):
    with pytest.raises(UrdfError, match="not found"):
        load_acrobot(urdf_path=tmp_path / "nope.urdf")
    with pytest.raises(UrdfError, match="not a text"):
        load_acrobot(urdf_path="/bin/ls")


def test_one_source_only():
    with pytest.raises(UrdfError, match="exactly one"):
        load_acrobot(params=default_params(2), urdf_text=GOOD)


def test_chains_read_back_from_their_urdf_exactly():
    from drake_acrobot.verify import random_params

    rng = np.random.default_rng(4)
    for n in (2, 3, 6):
        p = random_params(rng, n, point_masses=False)
        back = read_chain(load_acrobot(urdf_text=acrobot_urdf(p), gravity=p.gravity))
        assert back.gravity == p.gravity
        for name in ("masses", "lengths", "com", "inertias", "damping"):
            assert np.allclose(getattr(back, name)[:-1] if name == "lengths" else
                               getattr(back, name), (getattr(p, name)[:-1] if name == "lengths"
                                                     else getattr(p, name)), rtol=1e-12), name
        assert back.axes == p.axes and back.actuated_joints == p.actuated_joints


def test_write_urdf_round_trips(tmp_path):
    from drake_acrobot.urdf import write_urdf

    p = AcrobotParams(masses=(2.0, 1.0), lengths=(0.5, 0.25))
    path = write_urdf(p, tmp_path / "a.urdf")
    assert path.read_text() == acrobot_urdf(p)
    assert load_acrobot(urdf_path=path).n_links == 2
