"""The NumPy transcription equals Drake's DirectCollocation on the plant, derivatives included."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff

from drake_acrobot import AcrobotParams, default_params
from drake_acrobot.dircol import build as _build
from drake_acrobot.dynamics import ChainDynamics
from drake_acrobot.errors import ProblemError
from drake_acrobot.plant import load_acrobot
from drake_acrobot.strategy import Strategy
from drake_acrobot.swingup import SwingUpProblem
from drake_acrobot.transcription import (
    INPUT_COLUMN_RATIO,
    SEGMENTS_PER_CONSTRAINT,
    HermiteSimpson,
    acrobot_plant,
    hermite_trajectories,
    input_scale,
)


def _random_params(n, rng, **kwargs):
    """A random chain with its own centres of mass, inertias, damping and axes."""
    masses, lengths = rng.uniform(0.3, 3.0, n), rng.uniform(0.3, 2.0, n)
    return AcrobotParams(masses=tuple(masses), lengths=tuple(lengths),
                         com=tuple(lengths * rng.uniform(-0.2, 1.1, n)),
                         inertias=tuple(masses * lengths**2 * rng.uniform(0, 0.3, n)),
                         damping=tuple(rng.uniform(0, 0.4, n)),
                         axes=tuple(int(a) for a in rng.choice([-1, 1], n)), **kwargs)


def _problem(params, knots=7, free=False):
    if free:
        return SwingUpProblem(params, knots=knots, duration=None, min_duration=2.0,
                              max_duration=6.0)
    return SwingUpProblem(params, knots=knots)


@pytest.mark.parametrize("n, uniform", [(2, True), (3, True), (2, False), (3, False), (5, True)])
def test_defects_equal_direct_collocation_on_the_plant(n, uniform):
    # At random points the NumPy defects are DirectCollocation's collocation constraints,
    # on a uniform grid and on a non-uniform fixed one. Inputs stay within the limit: the
    # plant clamps actuation to the URDF's effort limit.
    rng = np.random.default_rng(20 + n)
    actuated = tuple(range(2, n + 1)) if n < 5 else (1, 3, 5)  # an acrobot, or any joints
    problem = _problem(_random_params(n, rng, torque_limit=10.0, actuated_joints=actuated),
                       knots=7)
    times = None if uniform else np.concatenate([[0], np.cumsum(rng.uniform(0.2, 1.0, 6))])
    plant = load_acrobot(params=problem.params).plant
    dircol, prog = _build(problem, 7, plant, plant.CreateDefaultContext(),
                          plant.get_actuation_input_port().get_index(), times=times)
    ours = HermiteSimpson(problem, 7, times=times)
    X, U = rng.normal(0, 2, (7, 2 * n)), rng.uniform(-10, 10, (7, len(actuated)))
    z = np.zeros(prog.num_vars())
    for k in range(7):
        for var, value in [*zip(dircol.state(k), X[k], strict=True),
                           *zip(dircol.input(k), U[k], strict=True)]:
            z[prog.FindDecisionVariableIndex(var)] = value
    steps = np.full(6, problem.duration / 6) if uniform else np.diff(times)
    for k in range(6):
        z[prog.FindDecisionVariableIndex(dircol.time_step(k)[0])] = steps[k]
    drake = np.concatenate([prog.EvalBinding(b, z) for b in prog.generic_constraints()])
    mine = ours.defects(np.concatenate([X.ravel(), U.ravel()]))
    assert np.max(np.abs(drake - mine)) < 1e-10 * np.max(np.abs(drake))
    # ... and the two effort costs agree (trapezoid over the steps)
    zu = np.zeros(ours.prog.num_vars())  # the program's own variable order
    zu[[ours.prog.FindDecisionVariableIndex(v) for v in ours.X.ravel()]] = X.ravel()
    zu[[ours.prog.FindDecisionVariableIndex(v) for v in ours.U.ravel()]] = U.ravel()
    cost = lambda p, x: sum(p.EvalBinding(b, x)[0] for b in p.GetAllCosts())  # noqa: E731
    assert cost(ours.prog, zu) == pytest.approx(cost(prog, z), rel=1e-12)
    assert np.allclose(ours.sample_times(), np.concatenate([[0], np.cumsum(steps)]))


@pytest.mark.parametrize(("free", "knots"), [(False, 6), (True, 6), (False, 45), (True, 45)])
def test_defect_jacobian_and_autodiff_path_match_finite_differences(free, knots):
    # 45 knots: three collocation constraints of up to SEGMENTS_PER_CONSTRAINT segments.
    rng = np.random.default_rng(3)
    program = HermiteSimpson(_problem(default_params(3), knots=knots, free=free), knots)
    full = [v.get_id() for v in np.concatenate([program.X.ravel(), program.U.ravel(),
                                                [] if program.h is None else program.h])]
    z = rng.normal(size=len(full))
    if free:
        z[-1] = 0.5  # h, s
    d, J = program.defects(z, jacobian=True)
    numeric = np.empty_like(J)
    for i in range(len(z)):
        e = np.zeros_like(z)
        e[i] = 1e-6
        numeric[:, i] = (program.defects(z + e) - program.defects(z - e)) / 2e-6
    assert np.max(np.abs(J - numeric)) < 1e-6 * np.max(np.abs(J))
    # The program's collocation constraints, in segment order, make up d and J; Drake's
    # solvers call them with autodiff, and a non-identity seed is chained.
    bindings = [b for b in program.prog.GetAllConstraints()
                if b.evaluator().get_description().startswith("collocation")]
    assert len(bindings) == -(-(knots - 1) // SEGMENTS_PER_CONSTRAINT)
    values, gradient, chained, row = [], [], [], 0
    for b in bindings:
        columns = [full.index(v.get_id()) for v in b.variables()]
        zb = z[columns]
        values.append(b.evaluator().Eval(zb))
        rows = np.zeros((b.evaluator().num_outputs(), len(z)))
        rows[:, columns] = ExtractGradient(b.evaluator().Eval(InitializeAutoDiff(zb)))
        gradient.append(rows)
        seed = rng.normal(size=(len(zb), 3))
        expected = J[row:row + len(values[-1])][:, columns] @ seed
        row += len(values[-1])
        chained.append(np.allclose(
            ExtractGradient(b.evaluator().Eval(InitializeAutoDiff(zb, seed))), expected))
    assert np.allclose(np.concatenate(values), d)
    assert np.allclose(np.vstack(gradient), J)
    assert all(chained)


def test_effort_cost_is_the_exact_integral_for_fixed_and_free_duration():
    # u linear between knots: integral u^2 = sum h/3 (a^2 + a b + b^2), checked against a fine
    # quadrature of the interpolated input.
    rng = np.random.default_rng(4)
    U = rng.normal(0, 5, (9, 1))
    for free, h in ((False, 4.0 / 8), (True, 0.37)):
        program = HermiteSimpson(_problem(default_params(2), knots=9, free=free), 9)
        prog = program.prog
        z = np.zeros(prog.num_vars())
        z[[prog.FindDecisionVariableIndex(v) for v in program.U.ravel()]] = U.ravel()
        if free:
            z[prog.FindDecisionVariableIndex(program.h[0])] = h
        cost = sum(prog.EvalBinding(b, z)[0] for b in prog.GetAllCosts())
        fine = np.linspace(0.0, 8 * h, 80001)
        u = np.interp(fine, h * np.arange(9), U[:, 0])
        assert cost == pytest.approx(np.trapezoid(u**2, fine), rel=1e-8)


def test_reconstruction_interpolates_the_knots_with_the_dynamics_as_slopes():
    p = default_params(2)
    rng = np.random.default_rng(6)
    t = np.linspace(0, 2, 5)
    x, u = rng.normal(size=(5, 4)), rng.normal(size=(5, 1))
    x_traj, u_traj = hermite_trajectories(p, t, x, u)
    for k in range(5):
        assert np.allclose(x_traj.value(t[k]).ravel(), x[k])
        assert np.allclose(x_traj.EvalDerivative(t[k], 1).ravel(),
                           ChainDynamics(p).dynamics(x[k], u[k]))
    assert u_traj.value(0.25)[0, 0] == pytest.approx(0.5 * (u[0, 0] + u[1, 0]))


class _Solution:
    """A solver's result as :meth:`HermiteSimpson.samples` reads one: ``z`` at every variable."""

    def __init__(self, prog, z):
        self.prog, self.z = prog, z

    def GetSolution(self, variables):  # noqa: N802 (Drake's name)
        return np.vectorize(lambda v: self.z[self.prog.FindDecisionVariableIndex(v)],
                            otypes=[float])(variables)


def _program_point(program, X, U, h=None):
    """The program's variable vector holding X, U (and h) where the program keeps them."""
    prog = program.prog
    z = np.zeros(prog.num_vars())
    z[[prog.FindDecisionVariableIndex(v) for v in program.X.ravel()]] = X.ravel()
    z[[prog.FindDecisionVariableIndex(v) for v in program.U.ravel()]] = U.ravel()
    if h is not None:
        z[prog.FindDecisionVariableIndex(program.h[0])] = h
    return z


@pytest.mark.parametrize("free", [False, True])
def test_a_scaled_program_is_the_same_program_in_other_units(free):
    """Variables x / s_x, u / s_u: the same defects, cost, bounds, guess and samples, and the
    Jacobian chained by the scale."""
    rng = np.random.default_rng(8)
    params = _random_params(3, rng, torque_limit=(4.0, None, 6.0), actuated_joints=(1, 2, 3))
    problem = replace(_problem(params, knots=25, free=free), angle_bound=3.0, speed_bound=20.0)
    scale = rng.uniform(0.1, 5.0, params.n_states + params.n_inputs)
    plain, scaled = HermiteSimpson(problem, 25), HermiteSimpson(problem, 25, scale=scale)
    sx, su = scale[:params.n_states], scale[params.n_states:]
    X, U = rng.normal(size=(25, params.n_states)), rng.normal(size=(25, params.n_inputs))
    h = 0.2 if free else None
    z, zs = (np.concatenate([X.ravel(), U.ravel(), [h] if free else []]),
             np.concatenate([(X / sx).ravel(), (U / su).ravel(), [h] if free else []]))
    (d, J), (ds, Js) = plain.defects(z, jacobian=True), scaled.defects(zs, jacobian=True)
    assert np.allclose(ds, d, rtol=1e-12, atol=1e-12)
    chain = np.concatenate([np.tile(sx, 25), np.tile(su, 25), [1.0] if free else []])
    assert np.allclose(Js, J * chain, rtol=1e-12, atol=1e-12)

    def cost(program, X, U):
        point = _program_point(program, X, U, h)
        return sum(program.prog.EvalBinding(b, point)[0] for b in program.prog.GetAllCosts())

    assert cost(scaled, X / sx, U / su) == pytest.approx(cost(plain, X, U), rel=1e-12)
    unit = {v.get_id(): s for row in scaled.X for v, s in zip(row, sx, strict=True)}
    unit |= {v.get_id(): s for row in scaled.U for v, s in zip(row, su, strict=True)}
    unit |= {v.get_id(): 1.0 for v in ([] if scaled.h is None else scaled.h)}
    for ours, theirs in zip(scaled.prog.bounding_box_constraints(),
                            plain.prog.bounding_box_constraints(), strict=True):
        units = np.array([unit[v.get_id()] for v in ours.variables()])
        for got, want in ((ours.evaluator().lower_bound(), theirs.evaluator().lower_bound()),
                          (ours.evaluator().upper_bound(), theirs.evaluator().upper_bound())):
            assert np.allclose(got * units, want)  # the same box in physical units
    t = np.linspace(0.0, 4.0, 25)
    for program in (plain, scaled):
        program.set_initial_trajectory(*hermite_trajectories(params, t, X, U))
    guess = scaled.prog.GetInitialGuess(scaled.X) * sx
    assert np.allclose(guess, plain.prog.GetInitialGuess(plain.X))
    _, x, u = scaled.samples(_Solution(scaled.prog, _program_point(scaled, X / sx, U / su, h)))
    assert np.allclose(x, X) and np.allclose(u, U)


@pytest.mark.parametrize("scale", [np.zeros(8), -np.ones(8), np.ones(7), np.full(8, np.nan)])
def test_a_scale_that_is_not_one_positive_number_per_state_and_input_is_refused(scale):
    with pytest.raises(ProblemError, match="scale must hold 8 positive numbers"):
        HermiteSimpson(_problem(default_params(3)), 7, scale=scale)


def test_inputs_that_outweigh_the_states_in_the_jacobian_are_scaled_down_to_the_ratio():
    """A light, short chain (the DFKI acrobot's links) moves far more per N*m than the note's:
    its inputs' Jacobian columns outweigh the states' and are scaled to INPUT_COLUMN_RATIO
    times them; the note's chain is left as it is."""
    light = AcrobotParams(masses=(0.52, 0.63), lengths=(0.2, 0.3), com=(0.2, 0.26),
                          inertias=(0.011, 0.01), torque_limit=6.0)
    assert input_scale(default_params(2), 49, 4.0) == 1.0
    factor = input_scale(light, 49, 2.0)
    assert 0.0 < factor < 1.0
    program = HermiteSimpson(_problem(light, knots=49), 49, scale=np.r_[np.ones(4), factor])
    _, J = program.defects(np.zeros(49 * 5), jacobian=True)
    norms = np.linalg.norm(J, axis=0)
    ratio = np.median(norms[49 * 4:]) / np.median(norms[:49 * 4])
    assert ratio == pytest.approx(INPUT_COLUMN_RATIO, rel=1e-9)


def _constraint_rows(program, z):
    """Every collocation constraint of ``program`` at ``z`` (its X, U and h, the program's own
    order as in :meth:`HermiteSimpson.defects`), stacked in segment order: values and the
    Jacobian d/d(X, U, h) through the solvers' autodiff path."""
    prog = program.prog
    own = np.concatenate([program.X.ravel(), program.U.ravel(),
                          [] if program.h is None else program.h])
    full = np.zeros(prog.num_vars())
    full[prog.FindDecisionVariableIndices(own)] = z
    if program.h is None:  # the C++ constraints take fixed steps as held variables
        held = [v for v in prog.decision_variables() if v.get_name().startswith("h")]
        full[prog.FindDecisionVariableIndices(held)] = program.steps[:len(held), 0]
    column = {prog.FindDecisionVariableIndex(v): j for j, v in enumerate(own)}
    values, rows = [], []
    for b in prog.generic_constraints():
        indices = prog.FindDecisionVariableIndices(b.variables())
        y = b.evaluator().Eval(InitializeAutoDiff(full[indices]))
        gradient = ExtractGradient(y)
        block = np.zeros((len(y), len(own)))
        for g, i in zip(gradient.T, indices, strict=True):
            if i in column:
                block[:, column[i]] += g
        values.append([v.value() for v in y])
        rows.append(block)
    return np.concatenate(values), np.vstack(rows)


@pytest.mark.parametrize("case", ["uniform", "non-uniform", "free"])
def test_acrobot_plant_collocation_is_the_numpy_transcription(case):
    """Where Drake's C++ AcrobotPlant is the chain's model (the note's chain, a chain with its
    own centres of mass, inertias and damping, both axes about +y), ``collocation="auto"``
    states the defects by its DirectCollocationConstraint: the same values and Jacobian as the
    NumPy blocks at random points, on uniform, non-uniform and free-duration grids."""
    rng = np.random.default_rng(30)
    knots = 45  # three NumPy blocks against 44 C++ constraints
    chains = [default_params(2), replace(_random_params(2, rng), axes=(1, 1)),
              replace(_random_params(2, rng), axes=(-1, -1))]
    for params in chains:
        times = (np.concatenate([[0], np.cumsum(rng.uniform(0.05, 0.2, knots - 1))])
                 if case == "non-uniform" else None)
        problem = _problem(params, knots=knots, free=case == "free")
        fast = HermiteSimpson(problem, knots, times=times, collocation="auto")
        numpy = HermiteSimpson(problem, knots, times=times)  # the default: the NumPy blocks
        assert (fast.collocation, numpy.collocation) == ("acrobot", "numpy")
        z = np.concatenate([rng.normal(0, 2, knots * 4), rng.uniform(-10, 10, knots),
                            [0.1] if case == "free" else []])
        d, J = numpy.defects(z, jacobian=True)
        for program in (fast, numpy):
            values, jacobian = _constraint_rows(program, z)
            assert np.max(np.abs(values - d)) <= 1e-9 * np.max(np.abs(d))
            assert np.max(np.abs(jacobian - J)) <= 1e-9 * np.max(np.abs(J))
        t = np.linspace(0.0, 4.0, knots)
        X, U = rng.normal(size=(knots, 4)), rng.normal(size=(knots, 1))
        for program in (fast, numpy):  # the same guess, the held steps at the grid's
            program.set_initial_trajectory(*hermite_trajectories(params, t, X, U))
        assert np.allclose(fast.prog.GetInitialGuess(fast.X), numpy.prog.GetInitialGuess(numpy.X))
        cost = lambda p: sum(p.EvalBinding(b, p.initial_guess())[0]  # noqa: E731
                             for b in p.GetAllCosts())
        assert cost(fast.prog) == pytest.approx(cost(numpy.prog), rel=1e-12)


@pytest.mark.parametrize("params, scale", [
    (AcrobotParams(actuated_joints=(1,)), None),  # a pendubot: the shoulder driven
    (AcrobotParams(axes=(1, -1)), None),  # one axis flipped: another model
    (AcrobotParams(actuated_joints=(1, 2)), None),  # two inputs
    (default_params(3), None),
    (default_params(2), np.r_[np.ones(4), 0.5]),  # a scaled program
])
def test_the_numpy_blocks_serve_every_chain_acrobot_plant_is_not(params, scale):
    assert acrobot_plant(params) is None or scale is not None
    program = HermiteSimpson(_problem(params), 7, scale=scale, collocation="auto")
    assert program.collocation == "numpy"
    assert all(b.evaluator().get_description().startswith("collocation")
               for b in program.prog.generic_constraints())


def test_an_unknown_collocation_is_refused():
    with pytest.raises(ProblemError, match="collocation must be one of auto, numpy"):
        HermiteSimpson(_problem(default_params(2)), 7, collocation="cpp")
    with pytest.raises(ProblemError, match="Strategy.collocation must be one of auto, numpy"):
        Strategy(collocation="cpp")
