"""Drake's ``DirectCollocation`` transcription, vectorized in NumPy, for the strategy's guesses.

The swing-up strategy (:mod:`drake_acrobot.swingup`) solves many small problems before
its final one: multi-start seeds on a coarse grid and refinements on finer ones. On the
``MultibodyPlant``, ``DirectCollocation`` differentiates one collocation constraint at a
time through the plant's autodiff (measured: 0.4 ms per constraint for 2 links, 0.6 ms for
3). This module states the identical transcription as a few vector constraints, each over a
block of segments (``SEGMENTS_PER_CONSTRAINT``), evaluated in a handful of NumPy calls, with
analytic derivatives:

* knots ``t_k = k h``, states ``x_k``, inputs ``u_k`` (first-order hold between knots);
* per segment, with ``f_k = f(x_k, u_k)``, the collocation point
  ``x_c = (x_k + x_k+1)/2 + h (f_k - f_k+1)/8``, ``xdot_c = 3 (x_k+1 - x_k)/(2h) - (f_k + f_k+1)/4``
  and the defect ``xdot_c - f(x_c, (u_k + u_k+1)/2) = 0`` (the cubic Hermite interpolant's
  derivative matches the dynamics at the segment midpoint), as Drake's
  ``DirectCollocationConstraint`` does;
* the effort cost ``integral u^T u dt``, exactly, for the first-order-hold input (a quadratic
  in the knots' inputs, :func:`foh_gram`; Drake's ``AddRunningCost`` would use the trapezoid
  rule, which overstates it where the torque changes fast between knots: by 5 % on the 2-link
  plan's fast elbow flip).

A free duration uses one time step ``h`` for every segment (Drake's
``AddEqualTimeIntervalsConstraints``). The dynamics are the chain's own model
(:class:`~drake_acrobot.dynamics.ChainDynamics`, with analytic derivatives); the tests check
it against the plant to rounding error. The strategy's final solve is always Drake's
``DirectCollocation`` on the plant.

Where the chain is one that Drake's C++ ``AcrobotPlant`` models exactly (two links, the elbow
actuated; checked against :class:`~drake_acrobot.dynamics.ChainDynamics` at fixed states) and
the program is unscaled, ``collocation="auto"`` states the same defects as Drake's own
``DirectCollocationConstraint`` on that plant, one per segment, evaluated in C++ with no Python
in the solver's loop (:data:`COLLOCATIONS`, opt-in; measured, docs/benchmarks.md, stop 46).
"""

from __future__ import annotations

from functools import cached_property, lru_cache

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.examples import AcrobotPlant
from pydrake.planning import AddDirectCollocationConstraint, DirectCollocationConstraint
from pydrake.solvers import MathematicalProgram
from pydrake.trajectories import PiecewisePolynomial

from .dynamics import ChainDynamics
from .errors import ProblemError
from .params import AcrobotParams

SEGMENTS_PER_CONSTRAINT = 20
"""Segments per collocation constraint. Drake's solvers hand a Python constraint its variables
as autodiff scalars carrying dense gradients, so one constraint over every segment moves
(variables x (variables + rows)) numbers each evaluation; blocks of 20 segments move a fraction
of that, at a few more NumPy calls. Measured, the same iterates from the same start: 3-link
81-knot refinement by IPOPT 0.33-0.43 s -> 0.26 s, by SNOPT 0.83-0.91 -> 0.66 s (blocks of 5 or
10: slower); 2-link 41 knots unchanged (0.09 / 0.12 s)."""


COLLOCATIONS = ("auto", "numpy")
"""How :class:`HermiteSimpson` states its defects. ``"auto"``: Drake's
``DirectCollocationConstraint`` on its C++ ``AcrobotPlant`` where that is the chain's own model
(:func:`acrobot_plant`) and the program is unscaled, else the NumPy blocks; ``"numpy"``: the
NumPy blocks always (the default). The two are the same defects to rounding error (the tests
hold them to 1e-9); in C++ an IPOPT iteration's Jacobian costs about 0.4 of the NumPy blocks',
the whole iteration 0.75-0.8. Opt-in, because which local optimum a search ends in turns on
that rounding, and over the random acrobots' seeds the C++ defects ended in the best known
less often (measured, docs/benchmarks.md, stop 46)."""

ACROBOT_CHECK_TOLERANCE = 1e-9
"""Largest difference (relative to the derivatives' size) between ``AcrobotPlant`` and
:class:`~drake_acrobot.dynamics.ChainDynamics` at which :func:`acrobot_plant` takes them for
the same model."""


@lru_cache(maxsize=64)
def _acrobot_matches(params: AcrobotParams) -> bool:
    """Whether Drake's ``AcrobotPlant`` with ``params``' masses, lengths, centres of mass,
    inertias, damping and gravity has the chain's state derivatives at fixed states and
    torques (so also its sign conventions and axes)."""
    if params.n_links != 2 or params.actuated_joints != (2,):
        return False
    plant, context = _acrobot_with(params)
    model = ChainDynamics(params)
    rng = np.random.default_rng(0)
    x, u = rng.uniform(-4.0, 4.0, (6, 4)), rng.uniform(-5.0, 5.0, (6, 1))
    port = plant.get_input_port(0)
    for xi, ui, fi in zip(x, u, model.dynamics(x, u), strict=True):
        context.SetContinuousState(xi)
        port.FixValue(context, ui)
        theirs = plant.EvalTimeDerivatives(context).CopyToVector()
        if not np.all(np.abs(theirs - fi) <= ACROBOT_CHECK_TOLERANCE * (1.0 + np.abs(fi))):
            return False
    return True


def _acrobot_with(params: AcrobotParams):
    plant = AcrobotPlant()
    context = plant.CreateDefaultContext()
    p = plant.get_mutable_parameters(context)
    (m1, m2), (c1, c2), (i1, i2), (b1, b2) = (params.masses, params.com, params.inertias,
                                              params.damping)
    for setter, value in ((p.set_m1, m1), (p.set_m2, m2), (p.set_l1, params.lengths[0]),
                          (p.set_lc1, c1), (p.set_lc2, c2), (p.set_Ic1, i1), (p.set_Ic2, i2),
                          (p.set_b1, b1), (p.set_b2, b2), (p.set_gravity, params.gravity)):
        setter(value)
    return plant, context


def acrobot_plant(params: AcrobotParams):
    """(Drake's ``AcrobotPlant``, a context holding the chain's parameters) where that plant is
    the chain's own model (two links, the elbow actuated, the same state derivatives as
    :class:`~drake_acrobot.dynamics.ChainDynamics` to ``ACROBOT_CHECK_TOLERANCE``), else None."""
    return _acrobot_with(params) if _acrobot_matches(params) else None


def collocation_plant(params: AcrobotParams, collocation: str, scaled: bool):
    """(``AcrobotPlant``, context) on which a transcription with ``collocation`` states its
    defects in C++ (``"auto"``, the program unscaled, the plant the chain's own model:
    :func:`acrobot_plant`), else None (the NumPy blocks)."""
    return acrobot_plant(params) if collocation == "auto" and not scaled else None


INPUT_COLUMN_RATIO = 1.0
"""The inputs' columns of the collocation Jacobian may be at most this many times as large as
the states' (median norms at the hanging state, :func:`input_scale`); beyond it the inputs
are scaled down to it. Measured (docs/benchmarks.md, stop 37): the DFKI acrobot's torque
columns are 2.1 times its states', and its plans took about twice the IPOPT iterations per solve
of the other chains (41.7 against 20-30); scaled to 1.0, 28 per solve, the same plan. Every
other chain of the quality table is at 0.10-0.54 (unscaled: its plans do not change)."""


@lru_cache(maxsize=64)
def input_scale(params: AcrobotParams, knots: int, duration: float) -> float:
    """The factor that brings the inputs' columns of the collocation Jacobian (the defects of
    ``knots`` uniform knots over ``duration`` s, at the hanging state and zero input) to at
    most ``INPUT_COLUMN_RATIO`` times the states' (median column norms); 1.0 where they are
    within it already. IPOPT's limited-memory Hessian converges slowly where one kind of
    variable dominates the Jacobian."""
    from .swingup import SwingUpProblem  # the swing-up's module imports this one

    program = HermiteSimpson(SwingUpProblem(params, knots=knots, duration=duration), knots)
    nx, nu = params.n_states, params.n_inputs
    _, J = program.defects(np.zeros(knots * (nx + nu)), jacobian=True)
    norms = np.linalg.norm(J, axis=0)
    ratio = np.median(norms[knots * nx:]) / np.median(norms[: knots * nx])
    return float(min(1.0, INPUT_COLUMN_RATIO / ratio))


class _Block:
    """Knots ``first .. first + knots - 1`` of the grid and their segments: where x_k, u_k (and
    h) sit in the block's variable vector (X rows, then U rows, then h), its defect rows, and
    the gradient sparsity pattern."""

    def __init__(self, first: int, knots: int, nx: int, nu: int, free: bool):
        self.first, self.knots, self.free = first, knots, free
        ix = np.arange(knots * nx).reshape(knots, nx)
        iu = knots * nx + np.arange(knots * nu).reshape(knots, nu)
        self.ih = knots * (nx + nu)
        self.nz = self.ih + int(free)
        self.rows = np.arange((knots - 1) * nx).reshape(knots - 1, nx)
        # Flat positions in the dense Jacobian of the blocks d/d(x_k, u_k), d/d(x_k+1, u_k+1).
        near = np.concatenate([ix[:-1], iu[:-1]], axis=1)  # (K-1, nx+nu)
        far = np.concatenate([ix[1:], iu[1:]], axis=1)
        self.flat = np.concatenate([(self.rows[:, :, None] * self.nz + c[:, None, :]).ravel()
                                    for c in (near, far)])
        cols = np.concatenate([ix[:-1], ix[1:], iu[:-1], iu[1:]], axis=1)  # (K-1, 2nx+2nu)
        if free:
            cols = np.concatenate([cols, np.full((knots - 1, 1), self.ih)], axis=1)
        self._cols = cols

    @cached_property
    def pattern(self) -> list[tuple[int, int]]:
        """(row, column) of every gradient entry that can be nonzero."""
        return [(int(r), int(c)) for k in range(self.knots - 1)
                for r in self.rows[k] for c in self._cols[k]]

    @cached_property
    def eye(self) -> np.ndarray:
        """The identity seed Drake's solvers pass (checked, so that any other is chained)."""
        return np.eye(self.nz)


class HermiteSimpson:
    """The transcription as a ``MathematicalProgram`` (see the module docstring).

    Decision variables: ``X`` (knots, nx), ``U`` (knots, nu) and, for a free duration, the
    common time step ``h`` (s). Boundary states, torque limits and the optional angle and
    speed bounds are bounding boxes, as in the swing-up's ``DirectCollocation``; ``start``
    and ``goal`` are the boundary states' bindings, which a caller may move (a re-plan from a
    measured state sets ``start.evaluator().set_bounds(x, x)``).

    ``scale`` (optional, (nx + nu,), positive): the decision variables are the states and
    inputs divided by it (``X = x / scale[:nx]``, ``U = u / scale[nx:]``; bounds and bindings
    alike), the same program in other units; guesses and :meth:`samples` stay in physical
    units. Drake's IPOPT takes no variable scaling of its own.

    ``collocation`` (:data:`COLLOCATIONS`): how the defects are stated; ``self.collocation``
    says which was used, ``"acrobot"`` (Drake's C++ ``DirectCollocationConstraint`` per
    segment, with fixed time steps as variables held by bounding boxes) or ``"numpy"``.
    """

    def __init__(self, problem, knots: int, times: np.ndarray | None = None,
                 scale: np.ndarray | None = None, collocation: str = "numpy"):
        if collocation not in COLLOCATIONS:
            raise ProblemError(f"collocation must be one of {', '.join(COLLOCATIONS)}, "
                               f"got {collocation!r}")
        p = problem.params
        self.params, self.knots = p, knots
        self.model = ChainDynamics(p)
        self.nx, self.nu = p.n_states, p.n_inputs
        scale = np.ones(self.nx + self.nu) if scale is None else np.asarray(scale, dtype=float)
        if scale.shape != (self.nx + self.nu,) or not np.all(np.isfinite(scale) & (scale > 0)):
            raise ProblemError(f"scale must hold {self.nx + self.nu} positive numbers, one per "
                               f"state and input, got {scale!r}")
        self.sx, self.su = scale[:self.nx], scale[self.nx:]
        self.prog = prog = MathematicalProgram()
        self.X = prog.NewContinuousVariables(knots, self.nx, "x")
        self.U = prog.NewContinuousVariables(knots, self.nu, "u")
        self.h = None
        if times is not None:  # a fixed, possibly non-uniform grid
            times = np.asarray(times, dtype=float)
            if times.shape != (knots,) or times[0] != 0 or np.any(np.diff(times) <= 0):
                raise ProblemError("times must increase strictly from 0, one per knot")
            self.steps = np.diff(times)[:, None]  # (K-1, 1), s
        elif problem.duration is not None:
            self.steps = np.full((knots - 1, 1), problem.duration / (knots - 1))
        else:
            self.steps = None
            self.h = prog.NewContinuousVariables(1, "h")
            prog.AddBoundingBoxConstraint(problem.min_duration / (knots - 1),
                                          problem.max_duration / (knots - 1), self.h)
        free = self.h is not None
        self._full = self._scaled(_Block(0, knots, self.nx, self.nu, free))
        self._blocks = [self._scaled(_Block(a, min(SEGMENTS_PER_CONSTRAINT, knots - 1 - a) + 1,
                                            self.nx, self.nu, free))
                        for a in range(0, knots - 1, SEGMENTS_PER_CONSTRAINT)]
        self._add_bounds(problem)
        self._steps_var = None
        plant = collocation_plant(p, collocation, scaled=self._full.scale is not None)
        if plant is None:
            self.collocation = "numpy"
            self._add_defects()
        else:
            self.collocation = "acrobot"
            self._add_acrobot_defects(*plant)
        self._add_cost(problem)

    # ------------------------------------------------------------------ building
    def _scaled(self, block: _Block) -> _Block:
        """``block`` with the scale of each of its variables (``scale``: X rows, U rows, h;
        None where every scale is 1, so that an unscaled program does no scaling work)."""
        unscaled = np.all(self.sx == 1.0) and np.all(self.su == 1.0)
        block.scale = None if unscaled else np.concatenate(
            [np.tile(self.sx, block.knots), np.tile(self.su, block.knots),
             [1.0] if block.free else []])
        return block

    def _add_bounds(self, problem) -> None:
        prog, p, n = self.prog, self.params, self.params.n_links
        sx, su = self.sx, self.su
        self.start = prog.AddBoundingBoxConstraint(problem.x_start / sx, problem.x_start / sx,
                                                   self.X[0])
        self.goal = prog.AddBoundingBoxConstraint(problem.x_goal / sx, problem.x_goal / sx,
                                                  self.X[-1])
        if p.limited:
            limits = np.tile(p.effort_limits / su, self.knots)
            prog.AddBoundingBoxConstraint(-limits, limits, self.U.ravel())
        if problem.angle_bound is not None and n > 1:
            bound = np.tile(problem.angle_bound / sx[1:n], self.knots)
            prog.AddBoundingBoxConstraint(-bound, bound, self.X[:, 1:n].ravel())
        if problem.speed_bound is not None:
            bound = np.tile(problem.speed_bound / sx[n:], self.knots)
            prog.AddBoundingBoxConstraint(-bound, bound, self.X[:, n:].ravel())

    def _add_defects(self) -> None:
        for block in self._blocks:
            a, b = block.first, block.first + block.knots
            variables = np.concatenate([self.X[a:b].ravel(), self.U[a:b].ravel(),
                                        [] if self.h is None else self.h])
            m = (block.knots - 1) * self.nx
            constraint = self.prog.AddConstraint(
                lambda z, block=block: self._evaluate(block, z), np.zeros(m), np.zeros(m),
                variables, f"collocation {a}-{b - 1}").evaluator()
            constraint.SetGradientSparsityPattern(block.pattern)

    def _add_acrobot_defects(self, plant, context) -> None:
        """One ``DirectCollocationConstraint`` on Drake's ``AcrobotPlant`` per segment (the same
        defects as :meth:`_add_defects`, evaluated in C++)."""
        constraint = DirectCollocationConstraint(plant, context)
        self._acrobot = (plant, context, constraint)  # the bindings share the evaluator
        if self.h is None:
            self._steps_var = self.prog.NewContinuousVariables(self.knots - 1, "h")
            self.prog.AddBoundingBoxConstraint(self.steps[:, 0], self.steps[:, 0],
                                               self._steps_var)
            steps = [self._steps_var[k:k + 1] for k in range(self.knots - 1)]
        else:
            steps = [self.h] * (self.knots - 1)
        X, U = self.X, self.U
        for k in range(self.knots - 1):
            AddDirectCollocationConstraint(constraint, steps[k], X[k], X[k + 1], U[k], U[k + 1],
                                           self.prog)

    def _add_cost(self, problem) -> None:
        K, nu = self.knots, self.nu
        S = np.tile(self.su, K)  # u = S * U
        if self.steps is not None:  # fixed steps: a plain quadratic, exact gradients
            Q = 2 * np.kron(foh_gram(self.steps[:, 0]), np.eye(nu)) * np.outer(S, S)
            self.prog.AddQuadraticCost(Q, np.zeros(K * nu), self.U.ravel(), is_convex=True)
        else:  # per second of h
            self._gram = np.kron(foh_gram(np.ones(K - 1)), np.eye(nu)) * np.outer(S, S)
            self.prog.AddCost(self._free_time_cost, np.concatenate([self.U.ravel(), self.h]))
            if problem.duration_weight > 0:
                self.prog.AddLinearCost([problem.duration_weight * (K - 1)], 0.0, self.h)

    # ------------------------------------------------------------------ evaluation
    def defects(self, z: np.ndarray, jacobian: bool = False):
        """Defects (segment-major, (K-1)*nx) at ``z`` = (X, U[, h]) flattened, the program's
        own (scaled) variables; with ``jacobian`` also d/dz (dense)."""
        return self._block_defects(self._full, z, jacobian)

    def _block_defects(self, block: _Block, z: np.ndarray, jacobian: bool):
        """Defects at the block's (scaled) variables ``z``, and with ``jacobian`` d/dz."""
        if block.scale is not None:
            z = z * block.scale
        k, nx, nu = block.knots, self.nx, self.nu
        X = z[: k * nx].reshape(k, nx)
        U = z[k * nx: k * (nx + nu)].reshape(k, nu)
        h = self.steps[block.first: block.first + k - 1] if self.h is None else z[-1]
        model = self.model
        if jacobian:
            f, A, Bu = model.dynamics_and_jacobians(X, U)
        else:
            f = model.dynamics(X, U)
        x0, x1, f0, f1 = X[:-1], X[1:], f[:-1], f[1:]
        xc = 0.5 * (x0 + x1) + h / 8 * (f0 - f1)
        uc = 0.5 * (U[:-1] + U[1:])
        xdc = 1.5 / h * (x1 - x0) - 0.25 * (f0 + f1)
        if not jacobian:
            return (xdc - model.dynamics(xc, uc)).ravel()
        fc, Ac, Bc = model.dynamics_and_jacobians(xc, uc)
        d = (xdc - fc).ravel()
        J = self._jacobian(block, h, x0, x1, f0, f1, A, Bu, Ac, Bc)
        return d, (J if block.scale is None else J * block.scale)

    def _jacobian(self, block: _Block, h, x0, x1, f0, f1, A, Bu, Ac, Bc) -> np.ndarray:
        nx = self.nx
        hs = h[:, :, None] if isinstance(h, np.ndarray) else h  # per segment: (K-1, 1, 1)
        AB = np.concatenate([A, Bu], axis=2)  # d f_k / d(x_k, u_k), (K, nx, nx+nu)
        AB0, AB1 = AB[:-1], AB[1:]
        common = np.concatenate([0.5 * Ac, 0.5 * Bc], axis=2)  # through x_c and u_c
        near = -0.25 * AB0 - hs / 8 * (Ac @ AB0) - common
        far = -0.25 * AB1 + hs / 8 * (Ac @ AB1) - common
        diagonal = np.arange(nx)
        near[:, diagonal, diagonal] -= 1.5 / h
        far[:, diagonal, diagonal] += 1.5 / h
        J = np.zeros(((block.knots - 1) * nx, block.nz))
        J.ravel()[block.flat] = np.concatenate([near.ravel(), far.ravel()])
        if block.free:  # h is the scalar time step here
            d_h = -1.5 / h**2 * (x1 - x0) - (Ac @ (f0 - f1)[..., None])[..., 0] / 8
            J[block.rows, block.ih] = d_h
        return J

    def _evaluate(self, block: _Block, z):
        if z.dtype != object:
            return self._block_defects(block, z, False)
        value, dz = ExtractValue(z).ravel(), ExtractGradient(z)
        d, J = self._block_defects(block, value, True)
        if not (dz.shape == (block.nz, block.nz) and np.array_equal(dz, block.eye)):
            J = J @ dz
        return InitializeAutoDiff(d, J).ravel()

    def _free_time_cost(self, z):
        G = self._gram
        if z.dtype != object:
            u, h = z[:-1], z[-1]
            return h * (u @ G @ u)
        value, dz = ExtractValue(z).ravel(), ExtractGradient(z)
        u, h = value[:-1], value[-1]
        Gu = G @ u
        e = u @ Gu
        grad = np.concatenate([2 * h * Gu, [e]])
        return InitializeAutoDiff(np.array([h * e]), (grad @ dz)[None, :])[0, 0]

    # ------------------------------------------------------------------ guesses, answers
    def set_initial_trajectory(self, x_traj: PiecewisePolynomial,
                               u_traj: PiecewisePolynomial | None) -> None:
        """Sample the guess at the knots, the grid stretched to the guess's own time span."""
        t0, t1 = x_traj.start_time(), x_traj.end_time()
        if self.steps is not None:
            grid = self.sample_times()
            t = t0 + grid * (t1 - t0) / grid[-1]
        else:
            t = np.linspace(t0, t1, self.knots)
        X = np.column_stack([x_traj.value(ti) for ti in t]).T
        self.prog.SetInitialGuess(self.X, X / self.sx)
        if u_traj is not None and u_traj.get_number_of_segments() > 0:
            U = np.column_stack([u_traj.value(ti) for ti in t]).T
        else:
            U = np.zeros((self.knots, self.nu))
        self.prog.SetInitialGuess(self.U, U / self.su)
        if self.h is not None:
            self.prog.SetInitialGuess(self.h, [(t[-1] - t[0]) / (self.knots - 1)])
        if self._steps_var is not None:
            self.prog.SetInitialGuess(self._steps_var, self.steps[:, 0])

    def sample_times(self, result=None) -> np.ndarray:
        """Knot times, s (a free duration needs the ``result``)."""
        if self.steps is not None:
            return np.concatenate([[0.0], np.cumsum(self.steps[:, 0])])
        return float(result.GetSolution(self.h)[0]) * np.arange(self.knots)

    def samples(self, result):
        """(t (K,), X (K, nx), U (K, nu)) of a solution."""
        K = self.knots
        return (self.sample_times(result),
                np.reshape(result.GetSolution(self.X), (K, self.nx)) * self.sx,
                np.reshape(result.GetSolution(self.U), (K, self.nu)) * self.su)


def foh_gram(steps: np.ndarray) -> np.ndarray:
    """G (K, K) with ``integral u(t)^2 dt = u^T G u`` for u linear between K knots ``steps``
    (s) apart: ``h/3`` on the diagonal from each adjacent segment, ``h/6`` beside it."""
    steps = np.asarray(steps, dtype=float)
    K = len(steps) + 1
    G = np.zeros((K, K))
    G[np.arange(K - 1), np.arange(K - 1)] += steps / 3
    G[np.arange(1, K), np.arange(1, K)] += steps / 3
    G[np.arange(K - 1), np.arange(1, K)] = G[np.arange(1, K), np.arange(K - 1)] = steps / 6
    return G


def hermite_trajectories(params: AcrobotParams, t: np.ndarray, x: np.ndarray, u: np.ndarray):
    """Knots -> (cubic Hermite x(t) with slopes f(x_k, u_k), first-order-hold u(t)),
    the reconstruction ``DirectCollocation`` uses. ``t`` (K,), ``x`` (K, nx), ``u`` (K, nu)."""
    xdot = ChainDynamics(params).dynamics(x, u)
    return (PiecewisePolynomial.CubicHermite(t, x.T, xdot.T),
            PiecewisePolynomial.FirstOrderHold(t, u.T))
