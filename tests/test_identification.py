"""Identifying a chain from a measured run, and the controllers that adapt to what they find."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from drake_acrobot import default_params
from drake_acrobot.chains import dfki_acrobot
from drake_acrobot.dynamics import ChainDynamics, chain_terms
from drake_acrobot.errors import ProblemError
from drake_acrobot.identification import base_parameters, fit, realize, regressor
from drake_acrobot.robustness import TruePlant, rk4_step
from drake_acrobot.verify import random_params


@pytest.mark.parametrize("n", [2, 3, 4])
def test_the_regressor_times_the_base_parameters_is_the_inverse_dynamics(n):
    rng = np.random.default_rng(n)
    for _ in range(3):
        p = random_params(rng, n, point_masses=False)
        d = ChainDynamics(p)
        q, v, vdot = rng.normal(0, 2, (3, 6, n))
        tau = regressor(p, q, v, vdot) @ base_parameters(p)
        for k in range(6):
            want = (d.mass_matrix(q[k]) @ vdot[k] + d.bias_term(q[k], v[k])
                    - d.gravity_torque(q[k]) - d.damping_torque(v[k]))
            np.testing.assert_allclose(tau[k], want, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("n", [2, 3])
def test_a_realized_chain_has_exactly_the_base_parameters(n):
    rng = np.random.default_rng(10 + n)
    for _ in range(5):
        p = random_params(rng, n, point_masses=False)
        theta = base_parameters(p) * np.r_[rng.uniform(0.8, 1.2, 2 * n), np.ones(2 * n)]
        got = realize(p, theta)
        if got is None:  # a first moment or inertia pushed to <= 0: checked below
            continue
        np.testing.assert_allclose(base_parameters(got)[:3 * n], theta[:3 * n], rtol=1e-12)
        assert got.lengths == p.lengths and all(i >= 0 for i in got.inertias)
    bad = base_parameters(dfki_acrobot())
    bad[3] = -0.1  # the elbow link's first moment negative: no chain has it
    assert realize(dfki_acrobot(), bad) is None


def simulate(plant: TruePlant, seconds: float = 0.6, dt: float = 0.002):
    """(angles (K + 1, 2), torques (K, 1)) of ``plant`` under a chirp at the elbow, RK4."""
    f = plant.dynamics()
    x, qs, us = np.zeros(4), [np.zeros(2)], []
    for k in range(round(seconds / dt)):
        t = k * dt
        u = 3.0 * np.sin(2 * np.pi * (1.0 + 2.0 * t) * t)
        x = rk4_step(f, x, np.array([0.0, u]), dt)
        qs.append(x[:2].copy())
        us.append([u])
    return np.array(qs), np.array(us)


def true_base(plant: TruePlant) -> np.ndarray:
    m, com = np.asarray(plant.masses), np.asarray(plant.com)
    L, h = chain_terms(plant.masses, plant.lengths, plant.com,
                       np.asarray(plant.joint_inertias) - m * com**2)
    return np.r_[np.diag(L), h, plant.damping, plant.coulomb]


@pytest.mark.parametrize("name, value", [("m2r2", 1.15), ("I1", 0.8), ("m2", 1.2), ("b2", 0.05),
                                         ("cf1", 0.1)])
def test_a_run_of_another_chain_identifies_that_chain(name, value):
    params = dfki_acrobot()
    plant = TruePlant.nominal(params).varied(name, value)
    q, u = simulate(plant)
    est = fit(params, q, u, 0.002)
    want = true_base(plant)
    np.testing.assert_allclose(est.theta[:4], want[:4], rtol=0.01)  # L_11, L_22, h_1, h_2
    np.testing.assert_allclose(est.theta[4:], want[4:], atol=0.01)  # friction, N*m(*s/rad)
    assert est.residual < 0.1 * est.nominal_residual
    nominal = fit(params, *simulate(TruePlant.nominal(params)), 0.002)
    assert nominal.nominal_residual < 0.01 * 6.0  # the nominal chain explains its own run


def test_fit_refuses_data_of_the_wrong_shape():
    params = dfki_acrobot()
    with pytest.raises(ProblemError, match="K \\+ 1 angle samples"):
        fit(params, np.zeros((5, 2)), np.zeros((5, 1)), 0.002)
    with pytest.raises(ProblemError, match="2 joints"):
        fit(params, np.zeros((6, 3)), np.zeros((5, 1)), 0.002)


def test_identify_keeps_the_nominal_chain_unless_the_data_say_otherwise():
    from drake_acrobot.controllers import identify

    params = dfki_acrobot()
    for plant, used in ((TruePlant.nominal(params), False),
                        (TruePlant.nominal(params).varied("m2r2", 1.15), True)):
        q, u = simulate(plant)
        seen = [(k * 0.002, np.r_[q[k], 0.0, 0.0], u[k]) for k in range(len(u))]
        got, record = identify(params, seen, np.r_[q[-1], 0.0, 0.0], 0.002)
        assert (got is not None) == used, record
        assert ("params" in record) == used and ("why" in record) != used


def small_tracking(params):
    from drake_acrobot.controllers import Tracking

    steps = 501
    return Tracking(n=2, dt=0.002, t_end=1.0, x0=np.zeros((steps, 4)),
                    u0=np.full((steps, 1), 1.0), K=np.zeros((steps, 1, 4)),
                    k0=np.zeros((steps, 1)), K_lqr=np.zeros((1, 4)),
                    x_up=np.array([np.pi, 0, 0, 0]), limits=np.array([6.0]))


def test_the_adaptive_controller_switches_to_its_replan_once_identified(monkeypatch):
    import drake_acrobot.controllers as controllers

    params = dfki_acrobot()
    other = replace(params, masses=(0.5, 0.7))
    calls = []

    def replan(self, p, t, x):
        calls.append((p, t, x.copy()))
        return replace(small_tracking(p), u0=np.full((501, 1), -2.0))

    monkeypatch.setattr(controllers, "identify", lambda *a, **k: (other, {"params": {}}))
    monkeypatch.setattr(controllers.Adaptive, "_replan", replan)
    law = controllers.Adaptive(params, small_tracking(params), t_id=0.1)
    for run in range(2):  # a second run starts again from the nominal plan
        law.reset()
        outputs = [float(law(k * 0.002, np.full(4, k))[0]) for k in range(100)]
        assert outputs[:50] == [1.0] * 50 and outputs[50:] == [-2.0] * 50
        assert len(calls) == run + 1 and calls[-1][0] is other and calls[-1][1] == 0.1
        np.testing.assert_array_equal(calls[-1][2], np.full(4, 50.0))
        assert law.solve_record()["adaptive"]["used"] is True


def test_the_adaptive_energy_controller_starts_every_run_on_the_nominal_chain():
    from drake_acrobot.controllers import energy_shaping_for, make_controller
    from drake_acrobot.robustness import Case, Protocol, run_case

    params = dfki_acrobot()
    law = make_controller("adaptive-energy", params, dt=0.002)
    nominal = energy_shaping_for(params)
    assert law.t_id == pytest.approx(0.5)
    out = run_case(params, law, Case("model", "m2r2", 1.2, 0), Protocol(t_final=0.6))
    assert out["adaptive"]["used"] is True
    assert law._now.E_up != pytest.approx(nominal.E_up)  # now on the identified chain
    np.testing.assert_allclose(law.energy.K, nominal.K, rtol=0, atol=0)  # the nominal kept
    law.reset()
    np.testing.assert_allclose(law._now.K, nominal.K, rtol=0, atol=0)
    assert law._now.E_up == nominal.E_up
    out = run_case(params, law, Case("model", "Ir", 0.0, 0), Protocol(t_final=0.6))
    assert out["adaptive"]["used"] is False and "explains" in out["adaptive"]["why"]


def test_the_adaptive_controllers_are_2_link_elbow_or_planned():
    from drake_acrobot.controllers import check_controller

    with pytest.raises(ProblemError, match="adaptive-energy controller is for 2-link"):
        check_controller("adaptive-energy", default_params(3))
    check_controller("adaptive", default_params(3))  # re-plans any chain


def test_the_latency_of_a_late_measurement_is_found():
    from drake_acrobot.identification import fit_latency

    params = dfki_acrobot()
    plant = TruePlant.nominal(params).varied("I2", 0.9)
    q, u = simulate(plant)
    for late in (0, 3, 11):
        seen = q[np.maximum(np.arange(len(q)) - late, 0)]  # what a sensor `late` steps late says
        est = fit_latency(params, seen, u, 0.002, max_lag=15)
        assert est.lag == late
        np.testing.assert_allclose(est.theta[:4], true_base(plant)[:4], rtol=0.01)


def test_the_adaptive_energy_controller_carries_a_late_state_to_now():
    from drake_acrobot.controllers import make_controller

    params = dfki_acrobot()
    law = make_controller("adaptive-energy", params, dt=0.002)
    assert law.max_lag == 25  # 0.05 s at 2 ms
    f = TruePlant.nominal(params).dynamics()
    law.reset()
    law._lag, law._f = 4, f
    law._sent = [np.array([u]) for u in (3.0, -1.0, 2.0, 0.5, 6.0, -6.0)]
    x0 = np.array([0.3, -0.2, 1.0, 2.0])
    x, h = x0.copy(), 0.002
    for u in (2.0, 0.5, 6.0, -6.0):  # the last 4 sent, oldest first (RK4 written out: an
        # independent reference for the prediction, which calls rk4_step)
        tau = np.array([0.0, u])
        k1 = f(x, tau)
        k2 = f(x + h / 2 * k1, tau)
        k3 = f(x + h / 2 * k2, tau)
        k4 = f(x + h * k3, tau)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(law._predict(x0), x, rtol=0, atol=1e-12)


def test_the_adaptive_energy_controller_finds_the_protocols_delay():
    from drake_acrobot.controllers import make_controller
    from drake_acrobot.robustness import Case, Protocol, run_case

    params = dfki_acrobot()
    law = make_controller("adaptive-energy", params, dt=0.002)
    out = run_case(params, law, Case("delay", "delay", 0.014, 7), Protocol(t_final=0.6))
    assert out["adaptive"]["used"] is True and out["adaptive"]["lag"] == 7
    assert out["adaptive"]["residual"] < 0.01 * out["adaptive"]["nominal_residual"]
