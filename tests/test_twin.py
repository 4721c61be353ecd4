"""The symbolic twin equals the plant."""

import numpy as np
import pytest

from drake_acrobot import load_acrobot
from drake_acrobot.twin import make_twin
from drake_acrobot.verify import random_params


@pytest.mark.parametrize("n", [2, 3])
def test_twin_time_derivatives_match_the_plant(n):
    rng = np.random.default_rng(11)
    params = random_params(rng, n)
    twin = make_twin(params)
    plant = load_acrobot(params=params).plant
    tc, pc = twin.CreateDefaultContext(), plant.CreateDefaultContext()
    for _ in range(20):
        x = np.concatenate([rng.uniform(-np.pi, np.pi, n), rng.uniform(-5, 5, n)])
        u = rng.uniform(-10, 10, params.n_inputs)
        tc.SetContinuousState(x)
        twin.get_input_port(0).FixValue(tc, u)
        plant.SetPositionsAndVelocities(pc, x)
        plant.get_actuation_input_port().FixValue(pc, u)
        ref = plant.EvalTimeDerivatives(pc).CopyToVector()
        got = twin.EvalTimeDerivatives(tc).CopyToVector()
        assert np.max(np.abs(got - ref)) <= 1e-10 * np.max(np.abs(ref))
