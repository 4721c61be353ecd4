"""The chain's own model against Drake's plant, the note's equations and physics."""

from __future__ import annotations

import numpy as np
import pytest

from drake_acrobot import AcrobotParams, ParameterError, default_params
from drake_acrobot import equations as eq
from drake_acrobot.dynamics import ChainDynamics, joint_positions
from drake_acrobot.plant import load_acrobot
from drake_acrobot.verify import _Plant, compare_model, random_params, verify_equations


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_model_equals_the_plant_for_random_chains(n):
    # Random masses, centres of mass (beyond the joint too), inertias, damping, axes and
    # actuated joints: every term, derivatives included, to 1e-10 of the plant.
    rng = np.random.default_rng(100 + n)
    for _ in range(4):
        p = random_params(rng, n, point_masses=False)
        assert any(p.damping) and any(p.inertias)
        plant = _Plant(p)
        for _ in range(5):
            x = np.r_[rng.uniform(-np.pi, np.pi, n), rng.uniform(-5, 5, n)]
            u = rng.uniform(-10, 10, p.n_inputs)
            errors = compare_model(p, plant, x, u)
            assert max(errors.values()) < 1e-10, errors


@pytest.mark.parametrize("n", [2, 3])
def test_model_equals_the_notes_equations(n):
    rng = np.random.default_rng(n)
    for actuated in (None, (1,) if n == 2 else (1, 3)):
        p = AcrobotParams(masses=tuple(rng.uniform(0.3, 3, n)),
                          lengths=tuple(rng.uniform(0.3, 2, n)), actuated_joints=actuated)
        model = ChainDynamics(p)
        x, u = rng.normal(0, 2, (30, 2 * n)), rng.normal(0, 5, (30, p.n_inputs))
        want = np.array([eq.dynamics(p, xi, ui) for xi, ui in zip(x, u, strict=True)])
        assert np.max(np.abs(model.dynamics(x, u) - want)) < 1e-10 * np.max(np.abs(want))
        q, v = x[0, :n], x[0, n:]
        assert np.allclose(model.mass_matrix(q), eq.mass_matrix(p, q), rtol=1e-12, atol=0)
        assert np.allclose(model.bias_term(q, v), eq.bias_term(p, q, v), rtol=1e-12, atol=1e-12)
        assert model.total_energy(x[0]) == pytest.approx(eq.total_energy(p, x[0]), rel=1e-12)


@pytest.mark.parametrize("n", [2, 4])
def test_analytic_jacobians_equal_the_complex_step(n):
    rng = np.random.default_rng(10 + n)
    p = random_params(rng, n, point_masses=False)
    model = ChainDynamics(p)
    x, u = rng.normal(0, 2, (20, 2 * n)), rng.normal(0, 5, (20, p.n_inputs))
    f, A, B = model.dynamics_and_jacobians(x, u)
    assert np.allclose(f, model.dynamics(x, u), rtol=0, atol=1e-12)
    step = 1e-30
    for j in range(2 * n + p.n_inputs):
        dz = np.zeros(2 * n + p.n_inputs, dtype=complex)
        dz[j] = 1j * step
        column = model.dynamics(x + dz[: 2 * n], u + dz[2 * n:]).imag / step
        want = A[:, :, j] if j < 2 * n else B[:, :, j - 2 * n]
        assert np.max(np.abs(column - want)) < 1e-9 * max(1.0, np.max(np.abs(want)))


def test_power_balance():
    # dE/dt = v^T B u - b v^2: the actuators' power minus what the damping dissipates.
    rng = np.random.default_rng(8)
    p = random_params(rng, 4, point_masses=False)
    model = ChainDynamics(p)
    for _ in range(5):
        x, u = rng.normal(0, 1.5, 8), rng.normal(0, 3, p.n_inputs)
        xdot = model.dynamics(x, u)
        h = 1e-6
        rate = (model.total_energy(x + h * xdot) - model.total_energy(x - h * xdot)) / (2 * h)
        power = x[4:] @ model.B @ u - model.dissipation(x[4:])
        assert rate == pytest.approx(power, rel=1e-6, abs=1e-8)


def test_axes_mirror_the_drawing_but_not_the_dynamics():
    # Every joint about +y instead of -y: the same equations of q, the chain drawn mirrored.
    minus = default_params(3)
    plus = AcrobotParams(masses=minus.masses, lengths=minus.lengths, axes=(1, 1, 1),
                         torque_limit=10.0)
    x = np.array([0.4, -0.3, 1.1, 0.5, 0.2, -0.7])
    assert np.allclose(ChainDynamics(plus).dynamics(x, [1.0, 2.0]),
                       ChainDynamics(minus).dynamics(x, [1.0, 2.0]))
    a, b = joint_positions(minus, x[:3]), joint_positions(plus, x[:3])
    assert np.allclose(a[:, 0], -b[:, 0]) and np.allclose(a[:, 1], b[:, 1])
    # Mixed axes are a different chain: joint 2 about +y turns link 2 the other way.
    mixed = AcrobotParams(masses=minus.masses, lengths=minus.lengths, axes=(-1, 1, -1))
    assert not np.allclose(ChainDynamics(mixed).dynamics(x), ChainDynamics(minus).dynamics(x))
    plant = load_acrobot(params=mixed).plant
    context = plant.CreateDefaultContext()
    context.SetContinuousState(x)
    plant.get_actuation_input_port().FixValue(context, [0.0, 0.0])
    assert np.allclose(plant.EvalTimeDerivatives(context).CopyToVector(),
                       ChainDynamics(mixed).dynamics(x), rtol=1e-10, atol=1e-10)


def test_joint_positions_follow_the_drawing_convention():
    p = AcrobotParams(masses=(1, 1), lengths=(0.5, 2.0))
    assert np.allclose(joint_positions(p, [0, 0]), [[0, 0], [0, -0.5], [0, -2.5]])
    assert np.allclose(joint_positions(p, [np.pi / 2, 0])[-1], [2.5, 0])  # +q1 toward +x


def test_bad_states_name_the_problem():
    model = ChainDynamics(default_params(2))
    with pytest.raises(ParameterError, match="x must have 4 entries"):
        model.dynamics(np.zeros(3))
    with pytest.raises(ParameterError, match="u must have 1 entries"):
        model.dynamics(np.zeros(4), [1.0, 2.0])
    with pytest.raises(ParameterError, match="q must have 2 entries"):
        model.mass_matrix([0.0])


def test_verify_covers_general_chains_and_the_note():
    report = verify_equations(n_links=5, samples=40, seed=3)
    assert report.passed and report.note is None and max(report.worst.values()) < 1e-10
    report = verify_equations(n_links=3, samples=40, seed=3)
    assert report.passed and report.note is not None
