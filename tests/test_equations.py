"""Hand-derived equations against the plant (the verify module) and their own properties."""

from __future__ import annotations

import numpy as np
import pytest

from drake_acrobot import AcrobotParams, ParameterError, default_params
from drake_acrobot import equations as eq
from drake_acrobot.verify import TERMS, verify_equations


@pytest.mark.parametrize("n", [2, 3])
def test_every_term_matches_the_plant(n):
    report = verify_equations(n_links=n, samples=300, seed=1)
    assert set(report.worst) == set(TERMS)
    for term, err in report.worst.items():
        assert err < 1e-10, f"{term}: {err:.2e}"
    assert report.passed


def test_verify_detects_a_wrong_term(monkeypatch):
    # Break one hand-derived term, or the chain model's, and the cross-check must say so.
    from drake_acrobot.dynamics import ChainDynamics

    real = eq.gravity_torque
    monkeypatch.setattr(eq, "gravity_torque", lambda p, q: 1.001 * real(p, q))
    report = verify_equations(n_links=2, samples=20)
    assert not report.passed and report.note["gravity"] > 1e-4
    assert report.worst["gravity"] < 1e-10  # the chain's own model is still right
    monkeypatch.setattr(eq, "gravity_torque", real)
    damping = ChainDynamics.damping_torque
    monkeypatch.setattr(ChainDynamics, "damping_torque", lambda self, v: 0.5 * damping(self, v))
    report = verify_equations(n_links=4, samples=40)
    assert not report.passed and report.worst["damping"] > 0.1


@pytest.mark.parametrize("n", [2, 3])
def test_mass_matrix_is_symmetric_positive_definite(n):
    rng = np.random.default_rng(3)
    p = AcrobotParams(masses=tuple(rng.uniform(0.5, 2, n)), lengths=tuple(rng.uniform(0.5, 2, n)))
    for _ in range(50):
        M = eq.mass_matrix(p, rng.uniform(-np.pi, np.pi, n))
        assert np.allclose(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)


@pytest.mark.parametrize("n", [2, 3])
def test_energy_rate_equals_input_power(n):
    # dE/dt = v^T B u: a physics identity that checks C, M, tau_g together.
    rng = np.random.default_rng(4)
    p = default_params(n)
    x, u = rng.uniform(-2, 2, 2 * n), rng.uniform(-5, 5, n - 1)
    xdot = eq.dynamics(p, x, u)
    h = 1e-6
    rate = (eq.total_energy(p, x + h * xdot) - eq.total_energy(p, x - h * xdot)) / (2 * h)
    assert rate == pytest.approx(x[n:] @ eq.actuation_matrix(p) @ u, rel=1e-6, abs=1e-8)


def test_shape_errors():
    p = default_params(2)
    with pytest.raises(ParameterError, match="q must have 2"):
        eq.mass_matrix(p, [0.0, 0.0, 0.0])
    with pytest.raises(ParameterError, match="u must have 1"):
        eq.dynamics(p, np.zeros(4), [1.0, 2.0])
