"""The swing-up's stages, declared as data, and the one result type every stage returns.

A plan is a continuation: each stage solves the swing-up once more, warm-started from the
previous stage's knots, as OptimTraj runs its array of ``options``. :mod:`drake_acrobot.strategy`
runs lists of these; a user may declare their own (``Strategy(path=...)``).

* :class:`Seed` solves from a start's initial guess (:class:`Start`) on a coarse grid;
* :class:`Refine` resamples the knots onto a finer grid (or retimes them, :class:`Warp`) and
  re-solves;
* :class:`Mesh` moves the knots (same count) until each segment obeys the dynamics;
* :class:`Final` solves once more, by Drake's ``DirectCollocation`` on the plant.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .params import DEFAULT_MESH_TOLERANCE


@dataclass(frozen=True)
class Seed:
    """Solve from the start's initial guess on ``knots`` knots by ``solver``, capped at
    ``max_iterations`` (None: the strategy's rule for the problem), to ``tolerance``, with the
    chain's effort limits times ``effort_scale`` (None: no limit; a continuation in the
    limit starts from the easier problem); ``free_duration`` (lo, hi): a fixed duration T
    left free in [lo T, hi T] (a continuation in the duration); ``hold_duration``: a free
    duration held at the start's (the reverse continuation: T is freed by a later stage)."""

    knots: int = 11
    solver: str = "ipopt"
    max_iterations: int | None = None
    tolerance: float = 1e-6
    effort_scale: float | None = 1.0
    free_duration: tuple[float, float] | None = None
    hold_duration: bool = False


@dataclass(frozen=True)
class Refine:
    """Resample the previous stage's knots onto ``knots`` knots (None: the problem's) and solve
    by ``solver`` (None: the strategy's refiner for the problem), capped at ``max_iterations``
    (None: scaled with the grid), with the effort limits times ``effort_scale`` (None: none)
    and, with ``free_duration`` (lo, hi), a fixed duration T left free in [lo T, hi T];
    ``hold_duration``: a free duration held at the previous knots' own."""

    knots: int | None = None
    solver: str | None = None
    max_iterations: int | None = None
    tolerance: float = 1e-8
    effort_scale: float | None = 1.0
    free_duration: tuple[float, float] | None = None
    hold_duration: bool = False


@dataclass(frozen=True)
class Mesh:
    """Move the knots (same count) until every segment, integrated on its own, lands within
    ``tolerance`` (rad, rad/s) of the next knot, in at most ``rounds`` moves, each re-solved by
    ``solver`` (a failed move is retried half as far); the best mesh is kept. ``restart``:
    where the moves end over the tolerance and one of them passed through knots at least
    ``RESTART_GAIN`` cheaper than those kept (a cheaper optimum a moved grid found), move the
    knots once more from those, up to half as many moves more (at least one)."""

    tolerance: float = DEFAULT_MESH_TOLERANCE
    rounds: int = 8
    solver: str = "ipopt"
    restart: bool = False


RESTART_GAIN = 0.01
"""How much cheaper (a fraction of the kept knots' objective) a mesh move's knots must be for
``Mesh.restart`` to move on from them: the quality margin the plans aim at."""


@dataclass(frozen=True)
class Final:
    """Solve once more by ``DirectCollocation`` on the plant, by ``solver`` (None: the one the
    plan was asked for), from the previous knots (an optimum already)."""

    solver: str | None = None
    max_iterations: int = 1000
    tolerance: float = 1e-8


@dataclass(frozen=True)
class Pumping:
    """An energy-pumping law as an initial guess (:mod:`drake_acrobot.pumping`): every
    actuated joint tracks ``alpha_j atan(gain v_1)`` (rad; ``gain`` in s/rad), the rollout
    blended into the upright after ``blend`` of the duration."""

    alpha: tuple[float, ...]
    gain: float = 1.0
    blend: float = 0.5

    @property
    def label(self) -> str:
        return (f"pumping {' '.join(f'{a:+g}' for a in self.alpha)}, "
                f"upright from {self.blend:g} T")


@dataclass(frozen=True)
class Start:
    """An initial guess (rad, rad/s against s): the straight line from hanging to upright
    (``index`` 0, or any ``index`` where ``perturbed`` is False) or its smooth perturbation
    number ``index``, plus ``winding`` extra revolutions of joint ``joint`` (0-based; 1: the
    first elbow) in sine mode ``mode``: ``2 pi winding sin(mode pi t/T)`` (1: out and back; 2:
    S-shaped, one way and then the other); ``counter``: joint ``joint + 1`` turns back as much,
    so that the links beyond it keep their line (a shoulder turn: the first link alone goes
    round); ``onset``: the winding spans only ``[onset T, T]``, ``2 pi winding sin(mode pi (s -
    onset) / (1 - onset))`` from ``s = onset`` on (a revolution after a swing); over
    ``duration`` s (None: the problem's nominal duration); ``retry``: one of the retry round (a
    longer seed budget); ``free``: its path leaves a fixed duration free at first
    (``Strategy.duration_continuation``); ``at_limits``: its path solves at the chain's own
    effort limits from the seed on (no continuation in the limit); ``continuation``: the effort
    limits' scales its path goes through (None: the strategy's first,
    ``Strategy.continuations_for``); ``pump``: the guess is that energy-pumping rollout instead
    of the straight line and its perturbation (its winding added alike); ``direct``: one of
    ``Strategy.direct_starts``, its perturbation drawn from a stream of its own and solved at
    once on the problem's grid at the limits (labelled ``direct k``)."""

    index: int
    winding: float = 0
    duration: float | None = None
    retry: bool = False
    free: bool = False
    joint: int = 1
    at_limits: bool = False
    continuation: tuple[float | None, ...] | None = None
    pump: Pumping | None = None
    mode: int = 1
    perturbed: bool = True
    direct: bool = False
    counter: bool = False
    onset: float = 0.0

    @property
    def label(self) -> str:
        if self.direct:
            return f"direct {self.index}"
        where = {0: "shoulder", 1: "elbow"}.get(self.joint, f"joint {self.joint + 1}")
        shape = "" if self.mode == 1 else " S" if self.mode == 2 else f" mode-{self.mode}"
        turns = "" if not self.winding else f", {where} {self.winding:+g}{shape} turn"
        if self.winding and self.counter:
            turns += ", the elbow against it" if self.joint == 0 else \
                f", joint {self.joint + 2} against it"
        if self.winding and self.onset:
            turns += f", from {self.onset:g} T"
        turns += "" if self.perturbed or self.index == 0 else ", unperturbed"
        span = "" if self.duration is None else f", {self.duration:.3g} s"
        free = ", free T" if self.free else ""
        limits = ", at the limits" if self.at_limits else ""
        if self.continuation is not None and not self.at_limits:
            limits = ", limits " + " -> ".join("none" if c is None else f"x{c:g}"
                                              for c in self.continuation)
        pump = "" if self.pump is None else f", {self.pump.label}"
        return (f"start {self.index + 1}{pump}{turns}{span}{free}{limits}"
                f"{' (retry)' if self.retry else ''}")


@dataclass(frozen=True)
class Warp:
    """A restart from an optimum's knots, retimed: the knot at time ``t`` takes the state the
    optimum had at ``T tau(t/T)``, ``tau(s) = s + amount sin(waves pi s) / (waves pi)`` (its
    speeds scaled by ``dtau/ds``), so that the same motion happens earlier or later. Local
    search: optima of the swing-up differ largely in the timing of the same swings."""

    origin: str
    amount: float
    waves: int = 1

    @property
    def label(self) -> str:
        return f"{self.origin} warped {self.amount:+g} x {self.waves}"

    def apply(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(tau(t) in s, dtau/dt) at the knot times ``t``."""
        T = t[-1]
        s, w = t / T, self.waves * math.pi
        return T * (s + self.amount * np.sin(w * s) / w), 1 + self.amount * np.cos(w * s)


@dataclass(frozen=True)
class Hop:
    """A restart from an optimum's knots, shaken (basin hopping): every angle plus
    ``sum_k a_k sin(k pi t/T)``, k = 1..3, ``a ~ N(0, sigma^2)`` rad drawn from the strategy's
    seed and ``index`` (the speeds get the time derivative), so that the re-solve may fall
    into a neighbouring basin; the ends stay put."""

    origin: str
    index: int
    sigma: float

    @property
    def label(self) -> str:
        return f"{self.origin} hop {self.index}"

    def apply(self, t: np.ndarray, x: np.ndarray, n: int, seed: int) -> np.ndarray:
        """The states ``x`` (K, 2n) at the knot times ``t``, shaken."""
        a = np.random.default_rng((seed, self.index)).normal(0.0, self.sigma, (3, n))
        out = np.array(x, dtype=float)
        add_sine_modes(out[:, :n], out[:, n:], t, a)
        return out


def add_sine_modes(q: np.ndarray, v: np.ndarray, t: np.ndarray, weights: np.ndarray) -> None:
    """Add ``sum_k weights[k-1] sin(k pi t/T)`` (k = 1, 2, ...; rad) to the angles ``q`` (K, n)
    and its time derivative to the speeds ``v`` (K, n), in place: the smooth perturbation of
    a start's guess and of a :class:`Hop`, zero at both ends."""
    T = t[-1]
    s = t / T
    for k, a in enumerate(weights, start=1):
        q += np.outer(np.sin(k * math.pi * s), a)
        v += np.outer(k * math.pi / T * np.cos(k * math.pi * s), a)


@dataclass(frozen=True)
class StageReport:
    """One solver call: its stage ("seed", "refine", "mesh", "final" or "plain"), the start or
    restart it belongs to (``start``, a label; None for the plan's own stages), its grid,
    solver, model ("numpy": :mod:`drake_acrobot.transcription`; "plant": ``DirectCollocation``
    on the plant), outcome, cost (the transcription's objective), wall time (s), IPOPT
    iterations (None for other solvers), function evaluations, the knots it ended on
    (``samples``: t (K,), x (K, nx), u (K, nu); not compared, not shown), and, for a mesh
    stage's own report, whether its kept knots meet the mesh tolerance (``within_tolerance``;
    None for every other report)."""

    stage: str
    start: str | None
    knots: int
    solver: str
    model: str
    success: bool
    status: str
    cost: float
    solve_time_s: float
    iterations: int | None
    evaluations: int
    samples: tuple | None = field(default=None, repr=False, compare=False)
    within_tolerance: bool | None = None

    @classmethod
    def of(cls, stage: str, start: str | None, knots: int, solver: str, model: str, out,
           wall_s: float, *, samples=None, note: str = "") -> StageReport:
        """The report of one ``solve_program`` outcome; a non-finite solution is a failure and
        says so; ``note`` is appended to the solver's status."""
        finite = samples is None or all(np.all(np.isfinite(a)) for a in samples)
        status = out.status if finite else f"{out.status} (non-finite solution)"
        return cls(stage, start, knots, solver, model, out.success and finite, status + note,
                   out.optimal_cost, wall_s, out.iterations,
                   out.evaluations, samples)

    def describe(self) -> str:
        start = "" if self.start is None else f"{self.start}, "
        return (f"{self.stage}: {start}{self.knots} knots, {self.solver} on the {self.model}: "
                f"{self.status}, cost {self.cost:.4g}, {self.solve_time_s:.2f} s")

    def to_dict(self) -> dict:
        """Plain-JSON form (without the knots)."""
        return {name: getattr(self, name) for name in self.__dataclass_fields__
                if name != "samples"}


def work_of(reports: Sequence[StageReport]) -> dict:
    """What ``reports`` cost: ``solver_calls`` (a mesh stage's own summary, which repeats its
    moves, is not one), ``ipopt_iterations`` (of the calls IPOPT made; SNOPT and NLopt report
    none), ``solver_time_s`` (the calls' wall times added, s: more than the plan's wall time
    where workers ran side by side). Iterations measure the work where a machine's load makes
    wall times noisy."""
    calls = [r for r in reports if r.within_tolerance is None]
    return {"solver_calls": len(calls),
            "ipopt_iterations": sum(r.iterations or 0 for r in calls),
            "solver_time_s": float(sum(r.solve_time_s for r in calls))}
