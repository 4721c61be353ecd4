"""Passive simulation in a Drake Simulator."""

from __future__ import annotations

import numpy as np
import pytest

from drake_acrobot import ProblemError, default_params
from drake_acrobot import equations as eq
from drake_acrobot.simulate import integrate_rk4, simulate_passive


@pytest.fixture(scope="module", params=[2, 3])
def passive(request):
    n = request.param
    p = default_params(n)
    x0 = np.r_[np.pi / 3, np.zeros(2 * n - 1)]  # the note's initial states
    return p, simulate_passive(p, x0=x0, duration=10.0)


def test_energy_is_conserved(passive):
    _, result = passive
    assert result.t[-1] == pytest.approx(10.0)
    assert result.energy_drift < 1e-6


def test_it_actually_swings(passive):
    # Guards against a simulator that never moved: q1 must cross zero.
    _, result = passive
    assert result.x[:, 0].min() < -0.5


def test_independent_rk4_of_hand_derived_f_tracks_the_plant(passive):
    params, result = passive
    dt = 1e-3
    t = np.arange(0.0, 10.0 + dt / 2, dt)
    x_rk4 = integrate_rk4(lambda _t, x: eq.dynamics(params, x), result.x[0], t)
    idx = np.rint(result.t / dt).astype(int)
    assert np.max(np.abs(x_rk4[idx] - result.x)) < 1e-5


def test_integrate_rk4_is_fourth_order():
    # xdot = -x: RK4's global error shrinks ~16x when h halves.
    errors = []
    for h in (0.1, 0.05):
        t = np.arange(0.0, 1.0 + h / 2, h)
        x = integrate_rk4(lambda _t, x: -x, np.array([1.0]), t)
        errors.append(abs(x[-1, 0] - np.exp(-1.0)))
    assert 14 < errors[0] / errors[1] < 18


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(x0=[0.1, 0.2, 0.3], duration=1.0), "x0 must be"),
        (dict(x0=[0.1, 0.0], duration=0.0), "duration"),
        (dict(x0=[0.1, 0.0], duration=1.0, accuracy=-1.0), "accuracy"),
        (dict(x0=[0.1, 0.0], duration=1.0, integrator="euler-ish"), "unknown integrator"),
    ],
)
def test_bad_settings(kwargs, words):
    with pytest.raises(ProblemError, match=words):
        simulate_passive(default_params(2), **kwargs)
