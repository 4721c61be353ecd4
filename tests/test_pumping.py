"""Energy-pumping rollouts as initial guesses, and the pumping starts of a strategy."""

from __future__ import annotations

import numpy as np
import pytest

import drake_acrobot.strategy as strategy_module
from drake_acrobot import default_params
from drake_acrobot.dynamics import ChainDynamics
from drake_acrobot.pumping import NUDGE, pumping_family, pumping_guess, pumping_rollout
from drake_acrobot.stages import Pumping, Seed, Start
from drake_acrobot.strategy import Strategy
from drake_acrobot.swingup import SwingUpProblem


def test_the_family_has_at_most_four_sign_patterns_per_blend():
    assert [p.alpha for p in pumping_family(1)] == [(1.0,)] * 2 + [(-1.0,)] * 2
    three = pumping_family(2)
    assert {p.alpha for p in three} == {(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)}
    assert len(pumping_family(4)) == 8 and {p.blend for p in three} == {0.5, 0.75}
    assert (1.0, -1.0, 1.0, -1.0) in {p.alpha for p in pumping_family(4)}


def test_a_rollout_obeys_the_chain_and_its_limits():
    params = default_params(3, torque_limit=4.0)
    t, x, u = pumping_rollout(params, Pumping((1.0, -1.0)), 4.0)
    assert x[0, 3] == NUDGE and np.allclose(x[0, [0, 1, 2, 4, 5]], 0.0)
    assert np.all(np.abs(u) <= 4.0 + 1e-12) and np.max(np.abs(u)) > 1.0  # it pumps
    # the states follow the dynamics under the recorded torques (RK4 on a fine grid)
    dyn = ChainDynamics(params)
    slope = np.gradient(x, t, axis=0)[100:700]
    assert np.allclose(slope, dyn.dynamics(x[100:700], u[100:700]), atol=0.05 * np.abs(slope).max())


def test_a_guess_joins_hanging_to_upright_within_the_limits():
    problem = SwingUpProblem(default_params(3), duration=6.0)
    x_traj, u_traj = pumping_guess(problem, Pumping((1.0, 1.0), 1.0, 0.75), 6.0, 16,
                                   winding=1, joint=2)
    assert np.allclose(x_traj.value(0.0).ravel()[:3], 0.0)
    assert np.allclose(x_traj.value(6.0).ravel()[:3], [np.pi, 0.0, 0.0])
    plain = pumping_guess(problem, Pumping((1.0, 1.0), 1.0, 0.75), 6.0, 16)[0]
    knot = 2.8  # the last elbow turned out and back: 2 pi sin(pi t/T) at a knot
    assert np.isclose(x_traj.value(knot).ravel()[2] - plain.value(knot).ravel()[2],
                      2 * np.pi * np.sin(np.pi * knot / 6.0))
    u = np.array([u_traj.value(t).ravel() for t in np.linspace(0, 6, 31)])
    assert np.all(np.abs(u) <= 10.0) and np.allclose(u[-1], 0.0)  # faded out at the goal


def test_pumping_starts_come_after_the_perturbed_ones_and_seed_from_the_rollout(monkeypatch):
    problem = SwingUpProblem(default_params(3), duration=6.0)
    strategy = Strategy(pumping_starts=True)
    assert strategy.starts_for(problem) == 15 + 16
    assert Strategy().starts_for(problem) == 31  # on by default for more than two links
    assert Strategy(pumping_starts=False).starts_for(problem) == 15
    starts = strategy.starts(problem, 0, 31)
    assert all(s.pump is None for s in starts[:15])
    pumped = starts[15:]
    assert [s.winding for s in pumped] == [0, 1] * 8 and {s.joint for s in pumped} == {2}
    assert pumped[1].label == "start 17, pumping +1 +1, upright from 0.5 T, joint 3 +1 turn"
    assert strategy.starts(problem, 31, 1)[0].pump is None  # the retry's starts are perturbed
    free = SwingUpProblem(default_params(3), duration=None, min_duration=2.0, max_duration=6.0)
    assert {s.duration for s in strategy.starts(free, 15, 16)} == {6.0}

    seen = {}

    def solve(problem, knots, guess, *args, **kwargs):
        seen["guess"] = guess
        raise RuntimeError("stop here")

    monkeypatch.setattr(strategy_module, "_solve", solve)
    with pytest.raises(RuntimeError, match="stop here"):
        strategy_module._seed(problem, pumped[0], Seed(11), strategy, "x")
    x_traj, u_traj = seen["guess"]
    expected = pumping_guess(problem, pumped[0].pump, 6.0, 11)
    assert np.allclose(x_traj.value(2.5), expected[0].value(2.5))
    assert u_traj is not None and np.allclose(u_traj.value(2.5), expected[1].value(2.5))
    assert isinstance(pumped[0], Start)
