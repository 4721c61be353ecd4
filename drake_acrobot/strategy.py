"""How the swing-up is solved: paths of declared stages from many starts, on any executor.

The swing-up has many local optima (2-link, 4 s: accurate optima at 54.0, 66.9, 71.0, 75.5,
163, 180, 200, 242 N^2 m^2 s), and Drake's solvers work from quasi-Newton Hessians, so from a
single guess they often end infeasible or in an optimum several times too expensive. The
strategy, every step of it data (:mod:`drake_acrobot.stages`):

1. *search*: every :class:`Start` (the straight line and smooth perturbations of it, some
   turning the elbow a revolution out and back, and energy-pumping rollouts,
   :mod:`drake_acrobot.pumping`) runs the path
   ``Seed(11 knots, IPOPT) -> Refine(21) -> ... -> Refine(the problem's knots)`` once per
   effort-limit continuation (:meth:`Strategy.continuations_for`: for 2 links from no limit,
   from 2x and from 3x the limits, each down to the chain's own, the pumping rollouts from no
   limit only; for more from no limit), each solve on
   :mod:`drake_acrobot.transcription` warm-started from the last. Paths are independent
   tasks for an executor: a process pool by default, any ``concurrent.futures.Executor`` the
   caller passes (a Dask client's runs them on a cluster). The first round runs in two
   halves (``Strategy.triage``): every path up to the grid before the problem's, then only
   the cheapest few of each continuation go on, more while none completes. If none
   completes, rounds of more starts run (``Strategy.retry_rounds``, until one completes a
   path), with a longer seed
   budget, every start also solved at the chain's own effort limits from the seed on (the
   step from an unlimited optimum down to a tight limit is what fails most).
   Optionally (``Strategy.direct_starts``, off by default) the first round also solves
   perturbed straight lines at once on the problem's grid at the limits, as an expert's
   multi-start does; they are ranked and retimed apart, so they add optima without taking
   the other starts' places.
2. *local search*: the cheapest distinct optima are retimed (:class:`Warp`: the same swings,
   earlier or later) and re-solved on the problem's grid, for a few rounds while that finds
   cheaper ones: optima of this problem differ largely in the timing of the same motion, and
   a retimed optimum often falls into a cheaper basin that no start reaches (with more than
   two links by lineage: each round retimes one optimum from each of several starts, and each
   goes on while it gets cheaper, since a start's first optimum says little about where its
   retimings lead). Optionally
   (``Strategy.hops``, off by default) basin hopping follows: the cheapest optimum is shaken
   (:class:`Hop`) and re-solved, a batch at a time, and whenever a hop lands cheaper it
   becomes the one shaken (and is retimed once). With a time budget (``Strategy.budget_s``,
   off by default), rounds of new starts and hops go on until it is spent.
3. *polish*: the cheapest few optima have their knots moved until each segment obeys the
   dynamics (:class:`Mesh`), which also makes their costs comparable (a uniform grid
   under-resolves the fast elbow flips and so under-reports some optima's cost); the cheapest
   polished one is solved once more by ``DirectCollocation`` on the plant (:class:`Final`),
   falling back to the next if that fails.

Which optimum a plan ends in depends on the starts and the stages alone: not on the executor,
the number of workers, or the order in which tasks finish (ties go to the earlier start).
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from .accuracy import equidistribute, knot_integration_errors, objective
from .errors import ProblemError
from .params import DEFAULT_MESH_TOLERANCE, DEFAULT_REJECT_MISS
from .pumping import pumping_family, pumping_guess
from .solvers import solve_program
from .stages import (
    RESTART_GAIN,
    Final,
    Hop,
    Mesh,
    Refine,
    Seed,
    StageReport,
    Start,
    Warp,
    add_sine_modes,
)
from .transcription import (
    COLLOCATIONS,
    HermiteSimpson,
    collocation_plant,
    hermite_trajectories,
    input_scale,
)

__all__ = ["DEFAULT_STRATEGY", "PLAIN", "QUICK", "ByLinks", "Strategy", "equidistribute",
           "knot_schedule", "run_path", "seed_guesses", "usable_workers", "worker_pool"]

REFINERS = ("snopt", "ipopt", "nlopt")
MAX_WORKERS = 64
RETRY_SEED_FACTOR = 2.5
"""The retry round's seed cap, in multiples of the first round's."""
RANK_RATIO = 2.0
"""Optima of a round costing up to this times its cheapest, on the uniform grid, are ranked
by the mesh (measured, 2-link, 4 s: the optimum that is cheapest once its knots obey the
dynamics cost up to 1.73 times the cheapest on the uniform grid)."""
MESH_WARM_START = False
MESH_SOLVER = "ipopt"
CONTINUATION_ITERATIONS = 50
"""Cap on a continuation step's refinement: from an optimum of the nearby problem it converges
in a few iterations or not at all (measured, 2-link: paths whose unlimited optimum needs far
more than the limit ran into any cap, 0.5 s each at 100)."""
LOCAL_GAIN = 0.01
"""Local search goes on to another round only if the last one made the cheapest optimum this
much cheaper (relative)."""
HOP_GAIN = 1e-3
"""A hop counts as landing cheaper if it makes the cheapest optimum this much cheaper
(relative)."""
SAME_OPTIMUM = 1e-6
"""Relative cost difference below which two paths count as one optimum."""

DIRECT_MAX_ITERATIONS = 200
"""IPOPT's cap for a direct start (:attr:`Strategy.direct_starts`). Measured (docs/benchmarks.md,
stop 36): the direct solves of random acrobot 9 that converge take 90-167 iterations (with a
cap of 300 the same three of 24 converge, with 80 none); those that do not use the whole cap."""
DIRECT_STREAM = 1
"""The direct starts' draws: ``numpy.random.default_rng((Strategy.seed, DIRECT_STREAM))``, a
stream apart from the other starts' so that adding direct starts changes none of theirs."""

MULTI_CONTINUATIONS = ((None, 1.0), (2.0, 1.0), (3.0, 1.0))
"""The default effort-limit continuations of a 2-link chain (:meth:`Strategy.continuations_for`)."""

DEFAULT_WARPS = ((-0.6, 1), (-0.3, 1), (0.3, 1), (0.6, 1), (-0.3, 2), (0.3, 2))
"""The retimings of :class:`Warp` tried from each optimum in local search (amount, waves)."""


@dataclass(frozen=True)
class ByLinks:
    """A setting that depends on the chain's length: ``two`` for a chain of two links,
    ``more`` for a longer one (e.g. ``Strategy(continuations=ByLinks(two=..., more=...))``)."""

    two: Any
    more: Any

    def of(self, problem) -> Any:
        """The value for ``problem``'s chain."""
        return self.two if problem.params.n_links <= 2 else self.more


def _for_chain(value, problem) -> Any:
    """``value``, or a :class:`ByLinks`'s for ``problem``'s chain."""
    return value.of(problem) if isinstance(value, ByLinks) else value


def _is_number(x) -> bool:
    """Whether ``x`` is an int or a float, not a bool (which Python counts as an int)."""
    return isinstance(x, int | float) and not isinstance(x, bool)


def _is_onset(a) -> bool:
    """Whether ``a`` is a fraction of the duration a late start may begin at, [0, 1)."""
    return _is_number(a) and 0 <= a < 1


def _is_revolutions(w) -> bool:
    """Whether ``w`` is a finite nonzero number of revolutions."""
    return _is_number(w) and math.isfinite(w) and w != 0


def _members(value) -> tuple:
    """The values a setting holds: a :class:`ByLinks`'s two, else the value itself."""
    return (value.two, value.more) if isinstance(value, ByLinks) else (value,)


def _valid_continuation(scales) -> bool:
    """Effort scales (None: unlimited, else a number >= 1) ending with 1.0."""
    return bool(scales) and scales[-1] == 1.0 and all(
        c is None or (_is_number(c) and c >= 1)
        for c in scales)


@dataclass(frozen=True)
class Strategy:
    """How to solve (see the module docstring); every default is measured in
    ``docs/benchmarks.md``.

    Attributes:
        seed_knots: the coarse grid of every start's :class:`Seed`.
        seed_starts: the first elbow's starts in the first round (None:
            :meth:`first_elbow_starts`), and with more than two links ``elbow_windings``
            starts more (:meth:`starts_for`); start ``j`` perturbs the
            straight line by perturbation ``j`` (0: none) and turns the first elbow
            ``windings[j % len(windings)]`` revolutions out and back.
        windings: see ``seed_starts``.
        s_windings: after the first elbow's starts, one more per entry ``a``: the straight
            line, unperturbed, plus ``2 pi a sin(2 pi t/T)`` on the first elbow (``a``
            revolutions one way, then back through hanging the other way), with the duration
            continuation of every other pair alike; None: :meth:`s_windings_for`.
        line_windings: after every other start of the first round, one more per entry ``a``:
            the straight line, unperturbed, plus ``a`` revolutions of the first elbow out and
            back (``2 pi a sin(pi t/T)``), with the duration continuation (a free duration's
            at its longest); None: :meth:`line_windings_for`.
        shoulder_starts: after those, this many starts turning the shoulder a revolution
            further out and back (:meth:`shoulder_start`), the first elbow against it so that the
            links beyond the first keep their line (``Start.counter``: the first link alone
            goes round); the first unperturbed, the others perturbed, the first and every
            other one after it with the duration continuation (a free duration's at the middle
            of its interval, the others at its longest); a :class:`ByLinks`: per chain length;
            None: :meth:`shoulder_starts_for`.
        late_shoulders: after the shoulder starts, one more per entry ``a`` (a fraction of
            the duration, 0 <= a < 1): the shoulder a revolution further out and back over
            ``[a T, T]`` only (``Start.onset``: the swing before it is left to the solver),
            the elbow against it, unperturbed, with the duration continuation (a free
            duration: at the middle of its interval); a :class:`ByLinks`: per chain length;
            None: :meth:`late_shoulders_for`.
        late_elbows: after the late shoulder starts, one more per entry ``(a, w)``: the last
            elbow ``w`` revolutions out and back over ``[a T, T]`` only, unperturbed,
            without the duration continuation (a free duration: at its longest); a
            :class:`ByLinks`: per chain length; None: :meth:`late_elbows_for`.
        elbow_windings: with more than two links, every further elbow gets one start per
            entry (revolutions out and back), with and without the duration continuation
            (measured, 3 links, 4 s: every cheapest optimum found turns the last elbow; the
            first elbow's windings alone ended at 104.1).
        pumping_starts: the first round also starts from energy-pumping rollouts
            (:func:`drake_acrobot.pumping.pumping_family`), each without and with the last
            elbow a revolution out and back (:meth:`starts`); None: :meth:`pumps`.
        pumping_continuations: the pumping starts run only the first this many effort-limit
            continuations (a :class:`ByLinks`: per chain length); None:
            :meth:`pumping_continuations_for`.
        direct_starts: the first round also solves this many perturbed straight lines
            (three sine modes per angle, drawn from a stream of their own) at once on the
            problem's grid at the chain's limits, as an expert's multi-start does (one Seed
            stage, IPOPT capped at ``DIRECT_MAX_ITERATIONS``); they get ranking places and
            a local search of their own (as many as the other starts'), so that they add
            optima without taking the others' places. 0 (the default): none. Measured
            (docs/benchmarks.md, stop 36): 24 reach random acrobot 9's best known (1.067
            without), at about twice the wall time.
        seed: random seed of the perturbations.
        seed_max_iterations: IPOPT's cap per seed; None: :meth:`seed_iterations_for`.
        seed_tolerance: constraint tolerance of the seeds.
        refine_max_iterations: cap per refinement up to 41 knots; finer grids get
            proportionally more (:meth:`refine_iterations_for`).
        max_iterations: cap of the final solve on the plant.
        tolerance: constraint tolerance of refinements, mesh moves and the final solve.
        refiner: the refinements' solver; None: :meth:`refiner_for`.
        path: the search stages of every start, declared (e.g. ``(Seed(11), Refine(21),
            Refine(41))``); None: ``Seed(seed_knots)`` then a :class:`Refine` per grid of
            :func:`knot_schedule` up to the problem's knots.
        retry_starts, retry_rounds, retry_at_limits: if no start completes, up to
            ``retry_rounds`` retry rounds until one completes a path, each with
            ``RETRY_SEED_FACTOR`` times the seed cap and ``retry_starts`` further starts (on the
            first continuation), the first also with the first round's paths whose seed the
            cap ended (measured, docs/benchmarks.md, random acrobot 9 with seed 3: none of the
            first round's 18 paths nor of one retry's 26 completes, 30 further starts reach its
            best known 183.45); with
            ``retry_at_limits``, where paths begin at other than the effort limits (a
            continuation, no declared ``path``), also all the starts (in the first retry
            round the first round's and its own, in later ones their own) solved at the chain's
            own limits from the seed on. Measured
            (docs/benchmarks.md, random acrobot 20: its unlimited optima need up to 7 times its
            7.1 N*m, and every first-round step from them to the limit ran out of iterations;
            seeded at the limit, 4 of 20 starts complete).
        triage: the first round's paths in two halves: every path's stages on grids coarser
            than the problem's, then only the ``triage`` cheapest of each effort-limit
            continuation (by their cost there; ties: the earlier) go on to the problem's grid,
            and the next ``triage`` of each while none of those completes (so a round plans
            whenever it would without triage); 0: every path goes on; None:
            :meth:`triage_for`. Declared paths (``path``) and the direct starts are not split.
        local_rounds, local_optima, warps: local search: up to ``local_rounds`` rounds, each
            retiming the ``local_optima`` (None: :meth:`local_optima_for`) cheapest optima not
            retimed yet by every ``warps``
            entry (amount, waves); a round that finds nothing ``LOCAL_GAIN`` cheaper ends it
            (0: no local search; a :class:`ByLinks`: per chain length); with
            ``local_lineages`` (None: :meth:`follows_lineages`), a round's origins descend from
            different starts (:func:`local_origins`), the ranking mesh's places go round
            them, and each lineage goes on to another round only while the last made it
            ``LOCAL_GAIN`` cheaper (so that a start whose first optimum is dear but whose
            retimings descend fast is followed, however cheap another start's are).
        hops, hop_sigmas, hop_batch: basin hopping after local search: up to ``hops`` shakes
            (:class:`Hop`) of the cheapest optimum, ``hop_batch`` at a time (run side by
            side), hop ``i`` of amplitude ``hop_sigmas[(i // hop_batch) % len(hop_sigmas)]``
            rad; 0: none (the default: measured, 3 links, from an optimum of 104: 80 hops
            took 135-173 s and ended at 54.0, 68.6 and 68.9; from one of 56.4, 36 hops found
            nothing cheaper; docs/benchmarks.md).
        budget_s, budget_starts: a time budget (s, from the start of the search; None: none,
            the default): after local search and any hops, while less than ``budget_s`` has
            passed, rounds of ``budget_starts`` new starts (:meth:`budget_starts_at`, each from
            every effort-limit continuation, ranked alike; a new cheapest is retimed) and
            ``hop_batch`` hops from the cheapest optimum. The round under way and the polish
            still run after the budget is spent, and which optimum the plan ends in depends
            on how many rounds fit in it: on the machine and its load.
        continuations: for a chain with effort limits, every start's path runs once per
            entry (None: :meth:`continuations_for`): the effort limits' scales that path goes
            through (None: no limit), the grids solved at the first, then the problem's grid
            at each of the rest; each ends with 1.0, the chain's own limits. Several, because
            which basin a path falls into depends on the limit it is first solved at, and most
            paths fail at one of them (measured, 2-link, 4 s: 3 of 10 starts complete from no
            limit, 8 of 10 from 3x; random acrobot 8: 102.8 from no limit, 32.6 from 2x;
            docs/benchmarks.md). A :class:`ByLinks` gives 2-link chains and longer ones
            their own.
        duration_continuation: (lo, hi): for a fixed duration T, every other pair of starts
            solves its first-scale stages with the duration free in [lo T, hi T], then the
            rest at T (measured, 2-link, 6 s: the free-duration search ends at 6 s on an
            optimum of 26.9 that no fixed-6 s start reached, 35.3 at best); None: none.
        hold_longest: for a free duration, the starts at its longest hold it through every
            stage of their path but the last, which frees it (the reverse continuation: a plan
            of the longest fixed duration is one of the free problem, and minimum effort
            usually wants the longest): True, False, or "both": the whole search and polish
            twice, without and with, the cheaper plan kept (a time budget shared between the
            two); None: "both" for 2 links, True for more. Measured (docs/benchmarks.md, stop
            58): at 2 links, on the note's free 2-6 s at seeds 0-3 and 11 random acrobots
            free in 2-6 s, each way alone misses 1 % of the better of the two on 3-4 of those
            15 plans, never on the same ones.
        mesh_tolerance, rank_mesh_rounds, mesh_rounds: the :class:`Mesh` stages (rad and
            rad/s): every path ends with ``rank_mesh_rounds`` moves of its knots, enough for
            optima to compare by what their knots are worth (a uniform grid under-resolves
            the fast elbow flips, and some optima's uniform costs are 1.6 times their true
            ones); the chosen optimum then gets up to ``mesh_rounds`` before the final solve.
            None: uniform knots only (faster, but a segment or two may miss by a tenth of a
            radian or more, and optima compare by costs their knots do not earn).
        rank_candidates: at most this many optima of a round, those within ``RANK_RATIO``
            of its cheapest on the uniform grid, go through the ranking mesh; None:
            :meth:`rank_candidates_for`.
        polish_candidates: how many of the cheapest optima may get the full mesh, in turn,
            until one's knots meet the tolerance (a coarse grid lets some optima look cheap by
            what it does not resolve).
        densify: where none of those optima's knots meet the tolerance, the same optima,
            cheapest first, resampled onto twice the segments (``2K - 1`` knots, at most
            ``MAX_KNOTS``), meshed again, until one's do; the plan then has those knots and a
            note says so (measured: random acrobots 13 and 20 of docs/benchmarks.md, whose
            best-known optima wind the elbow in an S, miss by 0.08 and 0.07 on 49 knots and
            land within 0.01 on 97). False: the plan keeps the problem's knots, missing.
        polish_beyond: where none of the ``polish_candidates`` optima's knots meet the
            tolerance, densified, while the cheapest plan met costs more than
            ``swingup.DENSE_TRUST`` times its optimum's cost after the ranking mesh (the
            ranking misjudged it; or none met), the next polished optimum ranked cheaper than
            it is densified too, and then the next optima whose ranking-mesh knots miss the
            model by at most ``reject_miss`` are polished (up to ``polish_candidates`` more),
            densified where they miss; the plan is the cheapest that meets it on either grid.
            False: the first of the polished optima whose densified knots meet it, however
            dear. Measured (docs/benchmarks.md, stop 55): random acrobot 17 with seed 3,
            whose three cheapest optima miss by 3.9-61 rad on 49 knots, planned 477.5 (2.37
            times its best known) from the second densified, where its fifth missed by 0.095.
        least_effort_beyond: where the plan comes from ``polish_beyond``, past cheaper
            optima whose knots miss the model by more than ``reject_miss`` even after the
            mesh (the plan the old rule rejected, going to the least effort limits), the
            least effort route is run too and the cheaper of the two plans is kept.
            Measured (docs/benchmarks.md, stop 57): random acrobot 19 with seed 1, whose
            four cheapest optima miss by 6-10 rad, planned 233.2 from the fifth; the least
            effort route plans 118.6, its best known. False: the plan beyond, however dear.
        mesh_restart: the full mesh (polish and densify) restarts once from a move's knots
            ``RESTART_GAIN`` cheaper than those it kept, where its moves end over the
            tolerance (:attr:`Mesh.restart`: re-solves on moved grids sometimes slide into a
            cheaper optimum whose error the next move has not yet brought down).
        workers: processes; None: one per available core; 1: all in this process.
        use_seed: False: no strategy, one solve from the straight line (``PLAIN``).
        quadratic_cost: fixed duration: the plant's effort cost as plain quadratics.
        collocation: how the transcription states its defects, in every solve of the search
            and of the least effort limits (:data:`~drake_acrobot.transcription.
            COLLOCATIONS`): ``"numpy"``, the NumPy blocks; ``"auto"``, Drake's C++
            ``DirectCollocationConstraint`` on its ``AcrobotPlant`` where that plant is the
            chain's own model and the inputs are unscaled, else the NumPy blocks. Measured
            (docs/benchmarks.md, stop 46): ``"auto"`` plans the 2-link rows in about 0.8 of
            the wall time, but ends in the best-known optimum less often (over seeds 0-3 of
            the 17 random acrobots with a best known, 45 of 68 plans within 1 % against 52),
            so it is opt-in.
        scale_inputs: the NumPy transcription's inputs scaled where their columns of the
            collocation Jacobian outweigh the states' (:func:`~drake_acrobot.transcription.
            input_scale`; measured, docs/benchmarks.md, stop 37: the DFKI acrobot's plan in
            about half the time, the same optimum; no other chain of the quality table is
            scaled). False: never.
        least_effort_starts: where no start completes (or the best plan is rejected:
            ``reject_miss``) and the chain has effort limits, the failed plan says the least
            factor on them at which a swing-up of its duration was found, from this many
            straight-line starts (the line and its perturbations, with the line's wider S
            turns, ``least_effort_s_windings``; then, see ``least_effort_families``, the
            first round's other shapes:
            :func:`~drake_acrobot.least_effort.least_effort`, refined until its knots
            obey the model to ``mesh_tolerance``; measured, docs/benchmarks.md, stop 40:
            13-15 s on the random acrobots no search plans, 1.466, 1.237 and 1.868 times their
            limits against 1.465, 1.227 and 1.749 from CasADi's 24 least-peak starts); where
            that is within the limits, the plan goes on from that swing-up. 0: not computed.
        least_effort_families: where those straight-line starts find no swing-up within
            the limits, the first round's own starts too (:meth:`least_effort_rounds`: its
            windings, S turns, shoulder and late starts, at a fixed duration; not the
            pumping rollouts); every start a task on the plan's workers. Measured
            (docs/benchmarks.md, stop 53): random acrobot 5 plans at each of seeds 0-3
            (without: at 0 and 2; at 1 and 3 its straight-line starts found no swing-up
            within its limits and it failed), from the elbow turned once at 1 and 3.
        least_effort_s_windings: the straight-line round of the least effort limits also
            solves from the straight line, unperturbed, plus ``2 pi a sin(2 pi t/T)`` on the
            first elbow for every entry ``a`` (revolutions one way, then back the other: a
            wider S than the search's ``s_windings``, since a chain that cannot swing up
            within its limits gains its energy more cheaply by spinning the elbow further;
            :meth:`least_effort_rounds`); None: :meth:`least_effort_s_windings_for`.
        reject_miss: where a mesh tolerance is asked, a plan whose worst segment still misses
            its next knot by more than this (rad, rad/s; ``DEFAULT_REJECT_MISS``) after the
            mesh (and densify) is rejected: its knots are no trajectory of the model, only of
            a grid too coarse to see the difference. The least effort limits are then looked
            for on four times the segments, and the plan goes on there where they are within
            the limits; else it fails, its status saying by how much the knots missed
            (measured, docs/benchmarks.md, stop 41: random acrobot 5's "plan" of 39.84 missed
            by 6.3 rad on 49 knots; on 193 it plans at 77.89). Misses between the tolerance
            and this are planned and noted. None: never rejected.
    """

    seed_knots: int = 11
    seed_starts: int | None = None
    windings: tuple[int, ...] = (0, 1)
    elbow_windings: tuple[int, ...] = (1, -1)
    s_windings: tuple[float, ...] | None = None
    line_windings: tuple[float, ...] | ByLinks | None = None
    shoulder_starts: int | ByLinks | None = None
    late_shoulders: tuple[float, ...] | ByLinks | None = None
    late_elbows: tuple[tuple[float, float], ...] | ByLinks | None = None
    pumping_starts: bool | None = None
    pumping_continuations: int | ByLinks | None = None
    direct_starts: int = 0
    seed: int = 0
    seed_max_iterations: int | None = None
    seed_tolerance: float = 1e-6
    refine_max_iterations: int = 100
    max_iterations: int = 1000
    tolerance: float = 1e-8
    refiner: str | None = None
    continuations: tuple[tuple[float | None, ...], ...] | ByLinks | None = None
    duration_continuation: tuple[float, float] | None = (0.5, 1.0)
    hold_longest: bool | str | ByLinks | None = None
    path: tuple | None = None
    retry_starts: int = 10
    retry_rounds: int = 3
    retry_at_limits: bool = True
    triage: int | ByLinks | None = None
    local_rounds: int | ByLinks = 2
    local_optima: int | None = None
    local_lineages: bool | None = None
    warps: tuple[tuple[float, int], ...] = DEFAULT_WARPS
    hops: int = 0
    hop_sigmas: tuple[float, ...] = (0.3, 0.6)
    hop_batch: int = 2
    budget_s: float | None = None
    budget_starts: int = 2
    mesh_tolerance: float | None = DEFAULT_MESH_TOLERANCE
    mesh_rounds: int = 8
    rank_mesh_rounds: int = 2
    rank_candidates: int | None = None
    polish_candidates: int = 3
    densify: bool = True
    polish_beyond: bool = True
    least_effort_beyond: bool = True
    mesh_restart: bool = True
    workers: int | None = None
    use_seed: bool = True
    quadratic_cost: bool = True
    collocation: str = "numpy"
    scale_inputs: bool = True
    least_effort_starts: int = 6
    least_effort_families: bool = True
    least_effort_s_windings: tuple[float, ...] | ByLinks | None = None
    reject_miss: float | None = DEFAULT_REJECT_MISS

    def __post_init__(self) -> None:
        counts = {"seed_knots": 3, "seed_starts": 1, "refine_max_iterations": 1, "hop_batch": 1,
                  "max_iterations": 1, "mesh_rounds": 1, "rank_mesh_rounds": 1,
                  "rank_candidates": 1, "polish_candidates": 1, "budget_starts": 1,
                  "retry_rounds": 1}
        for name, least in counts.items():
            value = getattr(self, name)
            if name in ("seed_starts", "rank_candidates") and value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise ProblemError(f"Strategy.{name} must be an integer >= {least}, "
                                   f"got {value!r}")
        for name in ("retry_starts", "local_rounds", "local_optima", "hops", "direct_starts",
                     "least_effort_starts"):
            value = getattr(self, name)
            if name == "local_optima" and value is None:
                continue
            given = _members(value) if name == "local_rounds" else (value,)
            if any(isinstance(v, bool) or not isinstance(v, int) or v < 0 for v in given):
                raise ProblemError(f"Strategy.{name} must be an integer >= 0, got {value!r}")
        for name in ("triage", "shoulder_starts"):
            value = getattr(self, name)
            if any(v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 0)
                   for v in _members(value)):
                raise ProblemError(f"Strategy.{name} must be None or an integer >= 0 (a "
                                   f"ByLinks: each), got {value!r}")
        if any(v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1)
               for v in _members(self.pumping_continuations)):
            raise ProblemError(f"Strategy.pumping_continuations must be None or an integer "
                               f">= 1 (a ByLinks: each), got {self.pumping_continuations!r}")
        if self.mesh_tolerance is not None and not (
                isinstance(self.mesh_tolerance, int | float)
                and math.isfinite(self.mesh_tolerance) and self.mesh_tolerance > 0):
            raise ProblemError(f"Strategy.mesh_tolerance must be None or finite and > 0, "
                               f"got {self.mesh_tolerance!r}")
        if self.reject_miss is not None and not (
                _is_number(self.reject_miss) and math.isfinite(self.reject_miss)
                and self.reject_miss > 0):
            raise ProblemError(f"Strategy.reject_miss must be None or finite and > 0 (rad, "
                               f"rad/s), got {self.reject_miss!r}")
        if self.budget_s is not None and not (
                _is_number(self.budget_s) and math.isfinite(self.budget_s)
                and self.budget_s > 0):
            raise ProblemError(f"Strategy.budget_s must be None or finite and > 0 (s), "
                               f"got {self.budget_s!r}")
        if not self.hop_sigmas or not all(
                _is_number(v) and math.isfinite(v) and v > 0 for v in self.hop_sigmas):
            raise ProblemError(f"Strategy.hop_sigmas must be finite amplitudes > 0 (rad), "
                               f"got {self.hop_sigmas!r}")
        for name in ("densify", "polish_beyond", "least_effort_beyond", "mesh_restart",
                     "least_effort_families"):
            if not isinstance(getattr(self, name), bool):
                raise ProblemError(f"Strategy.{name} must be True or False, "
                                   f"got {getattr(self, name)!r}")
        if self.collocation not in COLLOCATIONS:
            raise ProblemError(f"Strategy.collocation must be one of {', '.join(COLLOCATIONS)}, "
                               f"got {self.collocation!r}")
        if self.refiner is not None and self.refiner not in REFINERS:
            raise ProblemError(f"Strategy.refiner must be None or one of {', '.join(REFINERS)}, "
                               f"got {self.refiner!r}")
        if self.workers is not None and (isinstance(self.workers, bool)
                                         or not isinstance(self.workers, int)
                                         or not 1 <= self.workers <= MAX_WORKERS):
            raise ProblemError(f"Strategy.workers must be None or an integer from 1 to "
                               f"{MAX_WORKERS}, got {self.workers!r}")
        for name in ("windings", "elbow_windings"):
            value = getattr(self, name)
            if not all(isinstance(w, int) and not isinstance(w, bool) for w in value) or (
                    name == "windings" and not value):
                raise ProblemError(f"Strategy.{name} must be integers, got {value!r}")
        for given in _members(self.late_shoulders):
            if given is not None and not (isinstance(given, tuple) and all(
                    _is_onset(a) for a in given)):
                raise ProblemError(f"Strategy.late_shoulders must be None or a tuple of "
                                   f"onsets in [0, 1) (fractions of T; a ByLinks: each), "
                                   f"got {self.late_shoulders!r}")
        for given in _members(self.late_elbows):
            if given is not None and not (isinstance(given, tuple) and all(
                    isinstance(e, tuple) and len(e) == 2 and _is_onset(e[0])
                    and _is_revolutions(e[1]) for e in given)):
                raise ProblemError(f"Strategy.late_elbows must be None or a tuple of (onset in "
                                   f"[0, 1), nonzero revolutions) pairs (a ByLinks: each), "
                                   f"got {self.late_elbows!r}")
        if self.s_windings is not None and not all(_is_revolutions(a) for a in self.s_windings):
            raise ProblemError(f"Strategy.s_windings must be None or finite nonzero "
                               f"revolutions, got {self.s_windings!r}")
        for name in ("line_windings", "least_effort_s_windings"):
            if not all(given is None or (isinstance(given, tuple)
                                         and all(_is_revolutions(a) for a in given))
                       for given in _members(getattr(self, name))):
                raise ProblemError(f"Strategy.{name} must be None or a tuple of finite nonzero "
                                   f"revolutions (a ByLinks: each), got {getattr(self, name)!r}")
        for given in _members(self.continuations):
            _check_continuations(given)
        for name in ("pumping_starts", "local_lineages"):
            if getattr(self, name) is not None and not isinstance(getattr(self, name), bool):
                raise ProblemError(f"Strategy.{name} must be None, True or False, "
                                   f"got {getattr(self, name)!r}")
        if not isinstance(self.retry_at_limits, bool):
            raise ProblemError(f"Strategy.retry_at_limits must be True or False, "
                               f"got {self.retry_at_limits!r}")
        if not all(h is None or h is True or h is False or h == "both"
                   for h in _members(self.hold_longest)):
            raise ProblemError(f"Strategy.hold_longest must be None, True, False or 'both' "
                               f"(a ByLinks: each), got {self.hold_longest!r}")
        if self.path is not None and (not self.path or not isinstance(self.path[0], Seed) or not
                                      all(isinstance(s, Refine | Mesh) for s in self.path[1:])):
            raise ProblemError("Strategy.path must be a Seed followed by Refine and Mesh stages")

    # ------------------------------------------------------------------ rules
    def first_elbow_starts(self, problem) -> int:
        """``seed_starts``, or by default 6 for 2 links and 10 for more. Measured
        (docs/benchmarks.md): 2 links, 6 starts x 3 continuations keep every plan that 10 x 3
        find on the default problems and random acrobots 8 and 18, in 0.6 times the time;
        3 links, 6 end at 60.72, 10 at 56.45."""
        return _by_links(self.seed_starts, problem, 6, 10)

    def s_windings_for(self, problem) -> tuple[float, ...]:
        """``s_windings``, or by default (1.5, -1.5) for 2 links and none for more. Measured
        (docs/benchmarks.md, stop 31): random acrobot 20's best known winds the elbow in an S
        (its sine mode-2 weight -10.1), which no out-and-back winding perturbed at random
        reaches."""
        return _by_links(self.s_windings, problem, (1.5, -1.5), ())

    def line_windings_for(self, problem) -> tuple[float, ...]:
        """``line_windings``, or by default (1,) for 2 links and none for more. Measured
        (docs/benchmarks.md, stop 55): the note's 2-link chain at 6 s reached its best known
        (26.962) only from a perturbed start's draw (seeds 1 and 3: 33.06 and 35.51); that
        start unperturbed reaches it alone, at 4 s and free 2-6 s too."""
        return _by_links(self.line_windings, problem, (1.0,), ())

    def shoulder_starts_for(self, problem) -> int:
        """``shoulder_starts``, or by default 3 for 2 links and none for more. Measured
        (docs/benchmarks.md, stop 47): random acrobots 12 and 14, whose second links are long
        and heavy, have optima that turn the first link a revolution round (126.75 and 45.16,
        0.78 and 0.48 of the cheapest the default found before); with these starts the default
        finds both at seed 0 (random 14 at seeds 1-3 too), every other row of the quality table
        as before, in 1.17 times the wall time per row. With 3 to 5 links (stop 48) they found
        nothing cheaper, and the 3-link 4 s and the 4-link chain ended dearer."""
        return _by_links(self.shoulder_starts, problem, 3, 0)

    def late_shoulders_for(self, problem) -> tuple[float, ...]:
        """``late_shoulders``, or by default (0.2, 0.35) for 2 links and none for more.
        Measured (docs/benchmarks.md, stop 50): random acrobot 12's cheapest optima swing
        first and turn the first link round in the last two thirds of the motion; with these
        starts the default plans it at 111.72 (126.75 before, from the shoulder starts, whose
        revolution spans the whole duration), every other row of the quality table as
        before, in 1.11 times the IPOPT iterations."""
        return _by_links(self.late_shoulders, problem, (0.2, 0.35), ())

    def late_elbows_for(self, problem) -> tuple[tuple[float, float], ...]:
        """``late_elbows``, or by default ((0.5, 1),) for 2 links, ((0.5, 1.5),) for 3, none
        for more. Measured (docs/benchmarks.md, stop 51): random acrobot 9's cheapest optimum
        known (183.45) swings the elbow from -2.8 rad at 0.3 T over to +2.6 rad at 0.6 T,
        which none of the other starts reached (195.70); the elbow's revolution over the last
        half of the duration, from twice the limits, lands in it. The 3-link 4 s optimum of
        54.01 (basin hopping) turned the last elbow up to 8.6 rad at 0.6 T and back; 1.5
        revolutions over the last half plan it at 53.86, a new best known (56.45 before).
        With 4 links the same start left the chain dearer (105.76 against 81.44), so longer
        chains have none."""
        three = ((0.5, 1.5),) if problem.params.n_links == 3 else ()
        return _by_links(self.late_elbows, problem, ((0.5, 1),), three)

    def least_effort_s_windings_for(self, problem) -> tuple[float, ...]:
        """``least_effort_s_windings``, or by default (2, -2) for 2 links and none for more.
        Measured (docs/benchmarks.md, stop 54): random acrobot 5's cheapest swing-up known
        (77.895) spins the elbow 2.3 revolutions one way and 1.5 back; from the line plus an
        S of -2 revolutions the least-effort solves reach 0.931 of its limits and, re-solved
        at them, that optimum, where the search's S turns of 1.5 end at 1.28 and 4.7."""
        return _by_links(self.least_effort_s_windings, problem, (2.0, -2.0), ())

    def least_effort_rounds(self, problem) -> list[list[Start]]:
        """The least-effort solves' starts, in rounds: the ``least_effort_starts``
        straight-line ones (the line and its perturbations) and the line with each
        :meth:`least_effort_s_windings_for` S turn, then, with ``least_effort_families``,
        the first round's others whose guess differs (:meth:`starts` without the pumping
        rollouts and the :attr:`line_windings`, each at a fixed duration: ``free`` dropped, so
        the label says what is solved), for where the first round found no swing-up within
        the limits; no rounds without ``least_effort_starts``."""
        line = [Start(j) for j in range(self.least_effort_starts)]
        if not line:
            return []
        line += [Start(0, a, mode=2, perturbed=False)
                 for a in self.least_effort_s_windings_for(problem)]
        others, seen = [], {_guess_of(start) for start in line}
        for start in self.starts(problem, 0, self._perturbed_starts(problem)):
            start = replace(start, free=False)
            if _guess_of(start) not in seen:
                seen.add(_guess_of(start))
                others.append(start)
        return [line, others] if self.least_effort_families and others else [line]

    def pumps(self, problem) -> bool:
        """``pumping_starts``, by default True. Measured (docs/benchmarks.md): 3 links, 6 s,
        the pumping starts' optima descend to 39.9 where the default's other starts end at
        65.9 (stop 27); 2 links, random acrobot 11 at seed 3 reaches its best known (35.291,
        was 1.073: no perturbed line of that draw swings as its optimum does) by a pumping
        start, from no limit only (:meth:`pumping_continuations_for`; stop 60)."""
        return True if self.pumping_starts is None else self.pumping_starts

    def pumping_continuations_for(self, problem) -> int:
        """How many of :meth:`continuations_for` the pumping starts run (the first ones):
        ``pumping_continuations``, or by default the first only at 2 links (a rollout keeps
        within the effort limits by construction; measured, stop 60: from every one they
        cost random acrobots 2-13 1.28 times the IPOPT iterations, from the first the random
        table 1.03-1.07 times, its plans the same or cheaper), every one with more links."""
        every = len(self.continuations_for(problem))
        return min(every, _by_links(self.pumping_continuations, problem, 1, every))

    def retry_first(self, problem, round_: int) -> int:
        """The number of retry round ``round_``'s first new start (0-based; ``round_`` =
        the rounds run: the first start after them): after the first round's starts and
        the earlier rounds'."""
        return self.starts_for(problem) + round_ * self.retry_starts

    def follows_lineages(self, problem) -> bool:
        """``local_lineages``, or by default True (with the pumping starts: 3 links, 4 s, their
        optima crowd out the start whose retimings descend to the default's 56.45 otherwise;
        2 links, random 20: a start whose first optimum is 1.6 times the cheapest retimes to
        its best known, crowded out at seeds 1-2 otherwise; docs/benchmarks.md, stop 59)."""
        return _by_links(self.local_lineages, problem, True, True)

    def rank_candidates_for(self, problem) -> int:
        """``rank_candidates``, or by default 4 for 2 links and 8 for more (measured, 4 links,
        4 s: with the pumping starts, 4 places went to other optima and the default's 81.39
        came from a start 5th by its uniform cost; with 8, 81.39 again)."""
        return _by_links(self.rank_candidates, problem, 4, 8)

    def local_optima_for(self, problem) -> int:
        """``local_optima``, or by default 3 (more links: the pumping starts' two lineages and
        the one a perturbed start descends from; 2 links: since stop 59, with
        :meth:`follows_lineages`)."""
        return _by_links(self.local_optima, problem, 3, 3)

    def triage_for(self, problem) -> int:
        """``triage``, or by default 4 for 2 links and 8 for more (the places of the ranking
        mesh, :meth:`rank_candidates_for`'s defaults); 0: none. Measured (docs/benchmarks.md,
        stop 45): the start of every default plan's optimum ranks at most 2nd (2 and 3 links)
        and 5th (5 links) in its continuation on the grid before the problem's; with triage every
        plan of the quality table is the same, in 0.65-0.81 of the wall time with 3 links
        and about the same with 2."""
        return _by_links(self.triage, problem, 4, 8)

    def split_path(self, problem, start: Start) -> tuple[tuple, tuple]:
        """``start``'s search path (:meth:`search_path`) as its stages on grids coarser than
        the problem's and the rest, where :meth:`triage_for` splits it; else the whole path
        and nothing."""
        path = self.search_path(problem, start)
        if not self.triage_for(problem) or self.path is not None or start.direct:
            return path, ()
        cut = 0
        while cut < len(path) and (path[cut].knots or problem.knots) < problem.knots:
            cut += 1
        return (path[:cut], path[cut:]) if cut else (path, ())

    def local_rounds_for(self, problem) -> int:
        """``local_rounds``, or a :class:`ByLinks`'s for the chain."""
        return _for_chain(self.local_rounds, problem)

    def continuations_for(self, problem) -> tuple[tuple[float | None, ...], ...]:
        """``continuations``, or by default: for 2 links, from no limit, from 2x and from 3x
        the limits (``MULTI_CONTINUATIONS``); for more, from no limit only. Measured
        (docs/benchmarks.md): 3 links, the three end at the same 56.45 in 1.8 times the time."""
        return _by_links(self.continuations, problem, MULTI_CONTINUATIONS,
                         MULTI_CONTINUATIONS[:1])

    def starts_for(self, problem) -> int:
        """The first round's starts: :meth:`first_elbow_starts`, plus one per
        :meth:`s_windings_for` entry, plus :meth:`shoulder_starts_for`, plus one per
        :meth:`late_shoulders_for` and :meth:`late_elbows_for` entry, plus two per
        ``elbow_windings`` entry for every elbow beyond the first, plus with
        ``pumping_starts`` two per pumping law, plus one per :meth:`line_windings_for` entry
        (:meth:`starts`)."""
        return (self._perturbed_starts(problem) + len(self.pumping_laws(problem))
                + len(self.line_windings_for(problem)))

    def _perturbed_starts(self, problem) -> int:
        further = max(0, problem.params.n_links - 2)
        return (self._first_elbow_all(problem) + self.shoulder_starts_for(problem)
                + len(self.late_shoulders_for(problem)) + len(self.late_elbows_for(problem))
                + 2 * len(self.elbow_windings) * further)

    def _first_elbow_all(self, problem) -> int:
        """The first elbow's starts with its S-shaped ones."""
        return self.first_elbow_starts(problem) + len(self.s_windings_for(problem))

    def pumping_laws(self, problem) -> list:
        """The first round's pumping starts' laws (:meth:`pumping_family`); empty without
        ``pumping_starts``."""
        return self.pumping_family(problem) if self.pumps(problem) else []

    def pumping_family(self, problem) -> list:
        """Every pumping start's law, each twice (without and with the last elbow's
        winding)."""
        return [law for law in pumping_family(problem.params.n_inputs) for _ in range(2)]

    def pumping_starts_at(self, problem, first: int) -> list[Start]:
        """The pumping starts numbered from ``first``, one per :meth:`pumping_family` law,
        every other one winding the last elbow a revolution; a free duration's at its
        longest."""
        duration = None if problem.duration is not None else problem.max_duration
        return [Start(first + k, k % 2, duration, joint=problem.params.n_links - 1, pump=law)
                for k, law in enumerate(self.pumping_family(problem))]

    def seed_iterations_for(self, problem) -> int:
        """IPOPT's cap per seed of ``problem`` (see docs/benchmarks.md for the measurements):
        150 for 2 links, 200 for more."""
        return _by_links(self.seed_max_iterations, problem, 150, 200)

    def refiner_for(self, problem, available: Sequence[str], fallback: str) -> str:
        """The refinements' solver: ``refiner`` if set, else IPOPT (``fallback``, the final
        solve's solver, where IPOPT is not ``available``). Measured (2 links, 4 s, 48 starts):
        IPOPT's refinements complete 15 paths where SNOPT's complete 9, in the same time."""
        wanted = self.refiner or "ipopt"
        return wanted if wanted in available else fallback

    def refine_iterations_for(self, knots: int) -> int:
        """The refinement cap on a grid of ``knots``: ``refine_max_iterations`` up to 41
        knots, scaled with the number of segments beyond."""
        return max(self.refine_max_iterations,
                   round(self.refine_max_iterations * (knots - 1) / 40))

    def search_path(self, problem, start: Start | None = None) -> tuple:
        """The declared stages of every start: ``path``, or the default chain: a Seed and a
        Refine per grid of :func:`knot_schedule`, at the first effort-limit scale of the
        start's continuation (the strategy's first unless the start has its own; the limits
        themselves for a start ``at_limits``), then a Refine on the problem's grid at each
        further scale (skipped for a chain without limits; the ranking mesh is
        :meth:`rank_path`). A direct start's: one Seed on the problem's grid at the chain's
        limits (:attr:`direct_starts`)."""
        if start is not None and start.direct:
            return (Seed(problem.knots, "ipopt", DIRECT_MAX_ITERATIONS, self.tolerance, 1.0),)
        if self.path is not None:
            return self.path
        schedule = knot_schedule(self.seed_knots, problem.knots)
        at_limits = start is not None and start.at_limits
        continuation = (start.continuation if start is not None and start.continuation
                        else self.continuations_for(problem)[0])
        scales = list(continuation) if problem.params.limited and not at_limits else [1.0]
        first = scales[0]
        free = self.duration_continuation if start is not None and start.free else None
        stages = [Seed(schedule[0], "ipopt", None, self.seed_tolerance, first, free),
                  *(Refine(k, None, None, self.tolerance, first, free) for k in schedule[1:])]
        if free is not None and len(scales) == 1:  # no limit to continue in: back to T here
            stages.append(Refine(problem.knots, None, None, self.tolerance, 1.0))
        stages += [Refine(problem.knots, None, CONTINUATION_ITERATIONS, self.tolerance, scale)
                   for scale in scales[1:]]
        if len(stages) == 1:
            stages.append(Refine(problem.knots, None, None, self.tolerance, 1.0))
        if self.holds_duration(problem, start):
            if len(scales) == 1:  # no limit step to free T at: a last Refine does
                stages.append(Refine(problem.knots, None, None, self.tolerance, 1.0))
            stages = [replace(s, hold_duration=True) for s in stages[:-1]] + stages[-1:]
        return tuple(stages)

    def hold_rule(self, problem) -> bool | str:
        """``hold_longest`` for the chain: by default "both" for 2 links, True for more."""
        return _by_links(self.hold_longest, problem, "both", True)

    def hold_variants(self, problem) -> tuple[Strategy, ...]:
        """The strategies whose searches plan ``problem``: where :meth:`hold_rule` is "both",
        the problem's duration free and no ``path`` declared, this one without and with the
        longest held (each with half of any time budget); else this one alone."""
        if (self.hold_rule(problem) != "both" or problem.duration is not None
                or self.path is not None):
            return (self,)
        budget = None if self.budget_s is None else 0.5 * self.budget_s
        return tuple(replace(self, hold_longest=held, budget_s=budget) for held in (False, True))

    def holds_duration(self, problem, start: Start | None) -> bool:
        """Whether ``start``'s path holds a free duration at the start's until its last
        stage: :meth:`hold_rule` True, a free duration, and the start at its longest
        ("both" is resolved by :meth:`hold_variants`)."""
        return (self.hold_rule(problem) is True and problem.duration is None
                and start is not None
                and start.duration == problem.max_duration)

    def continues_in_limits(self, problem) -> bool:
        """Whether the paths go through the effort-limit continuations: a chain with effort
        limits and no declared ``path``."""
        return problem.params.limited and self.path is None

    def retries_at_limits(self, problem) -> bool:
        """Whether the retry rounds also solve their starts at the chain's own limits from the
        seed on: ``retry_at_limits``, and the paths go through the continuations and begin at
        other than the chain's own limits (else a start ``at_limits`` would run the same
        path)."""
        return self.retry_at_limits and self.continues_in_limits(problem) and any(
            c[0] != 1.0 for c in self.continuations_for(problem))

    def with_continuations(self, problem, starts: Sequence[Start]) -> list[Start]:
        """Every start once per ``continuations`` entry (the first's as they are, the others'
        with their own; a pumping start only up to :meth:`pumping_continuations_for`), where
        those paths differ: a chain with effort limits and no declared ``path``; else the
        starts themselves."""
        if not self.continues_in_limits(problem):
            return list(starts)
        pumped = self.pumping_continuations_for(problem)
        return [s if k == 0 else replace(s, continuation=c)
                for k, c in enumerate(self.continuations_for(problem)) for s in starts
                if s.pump is None or k < pumped]

    def skipped_pumping_paths(self, problem, starts: Sequence[Start]) -> list[Start]:
        """The pumping starts among ``starts`` in the continuations :meth:`with_continuations`
        left out (:meth:`pumping_continuations_for`): the first retry round runs them."""
        if not self.continues_in_limits(problem):
            return []
        pumped = self.pumping_continuations_for(problem)
        return [replace(s, continuation=c)
                for k, c in enumerate(self.continuations_for(problem)) if k >= pumped
                for s in starts if s.pump is not None]

    def rank_path(self) -> tuple:
        """What a promising optimum goes through before optima are compared: the ranking mesh
        (``rank_mesh_rounds`` moves); ``()`` where ``mesh_tolerance`` is None."""
        return self.mesh_path(self.rank_mesh_rounds)

    def mesh_path(self, rounds: int, restart: bool = False) -> tuple:
        """``(Mesh of up to rounds moves,)``, or ``()`` where ``mesh_tolerance`` is None;
        ``restart`` (and ``mesh_restart``): :attr:`Mesh.restart`."""
        if self.mesh_tolerance is None:
            return ()
        return (Mesh(self.mesh_tolerance, rounds, MESH_SOLVER, restart and self.mesh_restart),)

    def densify_path(self, knots: int) -> tuple:
        """What an optimum whose knots miss the tolerance goes through on ``knots`` knots
        (:attr:`densify`): a Refine onto them at the chain's own limits, its duration held,
        then the full mesh; ``()`` where ``densify`` is off or ``mesh_tolerance`` None."""
        if not self.densify or self.mesh_tolerance is None:
            return ()
        return (Refine(knots, None, None, self.tolerance, 1.0, hold_duration=True),
                *self.mesh_path(self.mesh_rounds, restart=True))

    def polish_path(self) -> tuple:
        """The chosen optimum's stages: the full mesh, then ``DirectCollocation`` on the
        plant."""
        return self.mesh_path(self.mesh_rounds, restart=True) + (
            Final(None, self.max_iterations, self.tolerance),)

    def starts(self, problem, first: int, count: int) -> list[Start]:
        """Starts ``first .. first + count - 1``: ``seed_starts`` winding the first elbow,
        then its ``s_windings`` (unperturbed), then the ``shoulder_starts``
        (:meth:`shoulder_start`), then the ``late_shoulders``, then the ``late_elbows``
        (:meth:`late_elbow_start`), then, with more links, each
        further elbow's ``elbow_windings`` starts (fixed, then with the duration
        continuation), then the pumping starts, then the ``line_windings`` (unperturbed,
        :meth:`line_start`), then the first elbow's again (the retry rounds).
        Every other pair of the first elbow's starts has the duration continuation; for a
        free duration, durations spread over its interval instead (the longest first:
        minimum effort usually wants it)."""
        out = []
        first_elbow = self._first_elbow_all(problem)
        s_windings = self.s_windings_for(problem)
        s_range = range(first_elbow - len(s_windings), first_elbow)
        shoulders = range(first_elbow, first_elbow + self.shoulder_starts_for(problem))
        onsets = self.late_shoulders_for(problem)
        late = range(shoulders.stop, shoulders.stop + len(onsets))
        elbow_pairs = self.late_elbows_for(problem)  # (onset, revolutions)
        late_elbows = range(late.stop, late.stop + len(elbow_pairs))
        further_elbows = range(late_elbows.stop, self._perturbed_starts(problem))
        per_elbow = 2 * len(self.elbow_windings)
        pumping_range = range(self._perturbed_starts(problem),
                              self._perturbed_starts(problem) + len(self.pumping_laws(problem)))
        pumping = self.pumping_starts_at(problem, pumping_range.start) if pumping_range else []
        line_windings = self.line_windings_for(problem)
        lines = range(pumping_range.stop, pumping_range.stop + len(line_windings))
        for j in range(first, first + count):
            if j in lines:
                out.append(self.line_start(problem, j, line_windings[j - lines.start]))
                continue
            if j in pumping_range:
                out.append(pumping[j - pumping_range.start])
                continue
            if j in shoulders:
                out.append(self.shoulder_start(problem, j, j - shoulders.start))
                continue
            if j in late:  # the first shoulder start's, its revolution late
                out.append(self.shoulder_start(problem, j, 0, onset=onsets[j - late.start]))
                continue
            if j in late_elbows:
                out.append(self.late_elbow_start(problem, j, *elbow_pairs[j - late_elbows.start]))
                continue
            if j in further_elbows:
                k = j - further_elbows.start
                joint, rest = 2 + k // per_elbow, k % per_elbow
                winding = self.elbow_windings[rest % len(self.elbow_windings)]
                pair = rest // len(self.elbow_windings)
            else:
                joint, winding = 1, self.windings[j % len(self.windings)]
                if j in s_range:
                    winding = s_windings[j - s_range.start]
                pair = (j // len(self.windings)) % 2
            duration, free = self._timing(problem, pair)
            shaped = {"mode": 2, "perturbed": False} if j in s_range else {}
            out.append(Start(j, winding, duration, free=free, joint=joint, **shaped))
        return out

    def line_start(self, problem, index: int, revolutions: float) -> Start:
        """The :attr:`line_windings` start ``revolutions``, numbered ``index``: the straight
        line, unperturbed, plus the first elbow ``revolutions`` out and back, with the duration
        continuation (a free duration: at its longest)."""
        duration, free = self._timing(problem, pair=0 if problem.duration is None else 1)
        return Start(index, revolutions, duration, free=free, perturbed=False)

    def shoulder_start(self, problem, index: int, k: int, onset: float = 0.0) -> Start:
        """Shoulder start ``k`` (0-based) of the :attr:`shoulder_starts`, numbered ``index``:
        the shoulder a revolution further out and back (``q1 = pi s + 2 pi sin(pi s)``, s =
        t/T, up to ``pi / 2 + 2 pi`` at mid-time), the first elbow against it; unperturbed if
        ``k`` is 0; with the duration continuation (a free duration: at the middle of its
        interval) if ``k`` is even, else fixed (at its longest). With ``onset`` (a
        :attr:`late_shoulders` entry) the revolution spans ``[onset T, T]`` only."""
        duration, free = self._timing(problem, pair=(k + 1) % 2)
        return Start(index, 1, duration, free=free, joint=0, counter=True, perturbed=k > 0,
                     onset=onset)

    def late_elbow_start(self, problem, index: int, onset: float,
                         revolutions: float) -> Start:
        """The :attr:`late_elbows` start ``(onset, revolutions)``, numbered ``index``: the
        straight line, unperturbed, plus the last elbow ``revolutions`` out and back over
        ``[onset T, T]`` (``2 pi revolutions sin(pi (s - onset) / (1 - onset))``), at a fixed
        duration (a free duration's longest)."""
        duration, free = self._timing(problem, pair=0)
        return Start(index, revolutions, duration, free=free, joint=problem.params.n_links - 1,
                     perturbed=False, onset=onset)

    def _timing(self, problem, pair: int) -> tuple[float | None, bool]:
        """(duration, free) of a start of ``pair`` 0 or 1: a free duration's at its longest
        (0) or the middle of its interval (1); a fixed one's with the duration continuation
        for pair 1."""
        if problem.duration is None:
            return (problem.max_duration if pair == 0
                    else 0.5 * (problem.min_duration + problem.max_duration)), False
        return None, self.duration_continuation is not None and pair == 1

    def direct(self) -> list[Start]:
        """The :attr:`direct_starts`: ``direct 1 .. direct_starts``, at the limits."""
        return [Start(k, at_limits=True, direct=True) for k in range(1, self.direct_starts + 1)]

    def budget_starts_at(self, problem, first: int, count: int) -> list[Start]:
        """The time budget's starts ``first .. first + count - 1``: as :meth:`starts` (the
        same perturbations, durations and duration continuations), but with more than two
        links turning every elbow in turn, the first by ``windings``, the others by
        ``elbow_windings`` (measured, 3 links: every cheap optimum turns the last elbow)."""
        out = self.starts(problem, first, count)
        elbows = problem.params.n_links - 1
        if elbows <= 1:
            return out
        for k, s in enumerate(out):
            if s.counter or s.onset:  # shoulder and late starts keep their own turns
                continue
            joint = 1 + s.index % elbows
            windings = self.windings if joint == 1 else self.elbow_windings or (0,)
            out[k] = replace(s, joint=joint,
                             winding=windings[(s.index // elbows) % len(windings)])
        return out

    def describe(self, problem) -> str:
        """The strategy as the data it is, for the log."""
        paths = len(self.with_continuations(problem, [Start(0)]))
        limits = f" x {paths} effort-limit continuations" if paths > 1 else ""
        laws = self.pumping_laws(problem)
        pumped = len(self.with_continuations(problem, [Start(0, pump=laws[0])])) if laws else 0
        if laws and pumped < paths:
            limits += f" (the {len(laws)} pumping starts x {pumped})"
        return (f"{self.starts_for(problem)} starts{limits} x "
                f"[{_stage_names(self.search_path(problem))}]{self._describe_triage(problem)}; "
                f"{self._describe_direct(problem)}the "
                f"promising (up to {self.rank_candidates_for(problem)}, within "
                f"{RANK_RATIO:g} x the cheapest) x [{_stage_names(self.rank_path())}]; "
                f"local search {self.local_rounds_for(problem)} "
                f"round(s) x {self.local_optima_for(problem)} optima"
                f"{' (one per start)' if self.follows_lineages(problem) else ''} x "
                f"{len(self.warps)} retimings x "
                f"[{_stage_names(self.local_path(problem))}], ranked alike; "
                f"{f'{self.hops} hops from the cheapest, ranked alike; ' if self.hops else ''}"
                f"{self._describe_budget()}"
                f"the cheapest -> "
                f"[{_stage_names(self.polish_path())}]"
                f"{self._describe_scale(problem)}{self._describe_collocation(problem)}"
                f"{self._describe_hold(problem)}")

    def _describe_hold(self, problem) -> str:
        if len(self.hold_variants(problem)) > 1:
            return ("; all of it twice, the longest starts' duration free and held until "
                    "their last stage, the cheaper plan kept")
        return ("; the longest starts' duration held until their last stage"
                if problem.duration is None and self.hold_rule(problem) is True else "")

    def _describe_collocation(self, problem) -> str:
        if self.uses_acrobot_plant(problem):
            return "; the defects in C++ (DirectCollocationConstraint on Drake's AcrobotPlant)"
        return ""

    def uses_acrobot_plant(self, problem) -> bool:
        """Whether the transcription's defects are Drake's C++ ``DirectCollocationConstraint``
        on its ``AcrobotPlant`` (``collocation`` "auto", the plant the chain's own model and
        the inputs unscaled)."""
        return collocation_plant(problem.params, self.collocation,
                                 scaled=self.input_scale_for(problem) != 1.0) is not None

    def _describe_triage(self, problem) -> str:
        head, tail = self.split_path(problem, Start(0))
        if not tail:
            return ""
        return (f", the {self.triage_for(problem)} cheapest of each continuation after "
                f"{_stage_name(head[-1])} going on")

    def _describe_direct(self, problem) -> str:
        if not self.direct_starts:
            return ""
        path = self.search_path(problem, Start(1, direct=True))
        return f"{self.direct_starts} direct starts x [{_stage_names(path)}]; "

    def _describe_scale(self, problem) -> str:
        factor = self.input_scale_for(problem)
        if factor == 1.0:
            return ""
        return (f"; the inputs scaled by {factor:.3g} on the NumPy transcription (their "
                f"collocation-Jacobian columns outweigh the states')")

    def input_scale_for(self, problem) -> float:
        """The factor the NumPy transcription's inputs are scaled by for ``problem``
        (:func:`~drake_acrobot.transcription.input_scale`; 1.0 without ``scale_inputs``)."""
        if not self.scale_inputs:
            return 1.0
        return input_scale(problem.params, problem.knots, problem.nominal_duration)

    def _describe_budget(self) -> str:
        if self.budget_s is None:
            return ""
        return (f"while under {self.budget_s:g} s, rounds of {self.budget_starts} new starts "
                f"and {self.hop_batch} hop(s) from the cheapest, ranked alike; ")

    def local_path(self, problem) -> tuple:
        """The stages of a retimed optimum: a Refine on the problem's grid."""
        return (Refine(problem.knots, None, None, self.tolerance, 1.0),)


def _guess_of(start: Start) -> tuple:
    """What :func:`initial_guess` builds a start's guess from (its perturbation's draw only
    where it is perturbed)."""
    draw = start.index if start.perturbed and start.index > 0 else 0
    turn = ((start.winding, start.joint, start.mode, start.onset, start.counter)
            if start.winding else ())
    return draw, start.duration, turn


def _by_links(value, problem, two, more):
    """``value`` where the strategy sets it (a :class:`ByLinks`: its value for the chain),
    else the default rule: ``two`` for a chain of two links, ``more`` for a longer one."""
    value = _for_chain(value, problem)
    return ByLinks(two, more).of(problem) if value is None else value


def _check_continuations(given) -> None:
    """Refuse :attr:`Strategy.continuations` (one chain length's) that are not None or
    distinct tuples of effort scales each ending with 1.0."""
    if given is None:
        return
    if not isinstance(given, tuple) or not given or not all(
            isinstance(path, tuple) and _valid_continuation(path) for path in given):
        raise ProblemError("Strategy.continuations must be tuples of effort scales "
                           "(None: unlimited, else >= 1) each ending with 1.0, "
                           f"got {given!r}")
    if len(set(given)) != len(given):
        raise ProblemError(f"Strategy.continuations must differ from one another, "
                           f"got {given!r}")


def _stage_names(stages) -> str:
    """A path's stages for the log, e.g. ``Seed(11) -> Refine(21)``."""
    return " -> ".join(_stage_name(s) for s in stages) or "nothing"


def _stage_name(stage) -> str:
    if isinstance(stage, Seed | Refine):
        scale = stage.effort_scale
        limit = ", no limit" if scale is None else "" if scale == 1.0 else f", limit x{scale:g}"
        free = "" if stage.free_duration is None else \
            f", T free in {stage.free_duration[0]:g}-{stage.free_duration[1]:g} T"
        free += ", T held" if stage.hold_duration else ""
        return f"{type(stage).__name__}({stage.knots or 'all'}{limit}{free})"
    if isinstance(stage, Mesh):
        restart = ", restart" if stage.restart else ""
        return f"Mesh({stage.tolerance:g}, {stage.rounds} moves{restart})"
    return "Final(plant)"


DEFAULT_STRATEGY = Strategy()
"""The package's strategy with its default settings."""

QUICK_CONTINUATIONS = ByLinks(two=((None, 1.0), (3.0, 1.0)), more=((None, 1.0),))
"""The quick strategy's effort-limit continuations: for 2 links from no limit and from 3x the
limits, for more from no limit. Measured (docs/benchmarks.md, stop 43): at 2 links from no
limit alone the 6 s plan ends 7.4 % above its best known, from 3x alone two random acrobots
lose their best plans (one its only one); both plan the 4 s and 6 s within 1 % in 1.1-1.8
times the iterations. At 4 links both cost 1.9 times the iterations for 1.7 % less effort."""

QUICK = Strategy(seed_starts=6, s_windings=(), line_windings=(), shoulder_starts=0,
                 late_shoulders=(), late_elbows=(), continuations=QUICK_CONTINUATIONS,
                 local_rounds=ByLinks(two=2, more=0), rank_candidates=2, polish_candidates=1,
                 local_optima=2, local_lineages=False, pumping_starts=False, retry_rounds=1,
                 hold_longest=ByLinks(two=False, more=True))
"""Fewer starts, fewer effort-limit continuations (``QUICK_CONTINUATIONS``), local search at 2
links only, one retry round: a good plan sooner (or sooner told there is none), not always the
best one (``--quick``). Measured (docs/benchmarks.md, stop 43): at 2 links its two rounds of
local search take the note's three rows and 12 of 16 random acrobots within 1 % of their best
known (without them 2 of 3 and 6 of 16), in half to two thirds of the default's iterations;
with 3 and 4 links its plans cost 1.6-2.1 times the default's (stop 44). No line winding: at
seeds 0-3 it takes the 6 s row to its best known at two seeds and the free 2-6 s from it at
one, in 8 % more iterations, the random acrobots as they were (stop 56). A free duration is
searched once, at 2 links not held (the default searches it both ways): held, its free 2-6 s
ends at 1.113 at seed 0, free throughout at its best known at seeds 0-3 (stop 58). Its local
search retimes the 2 cheapest optima, not one per start (the default's rule at 2 links before
stop 59, with which it was measured)."""

PLAIN = Strategy(use_seed=False, quadratic_cost=False, mesh_tolerance=None)
"""No strategy: stock ``DirectCollocation`` (its own ``AddRunningCost``), one solve at the
requested knots from the straight-line guess."""


# ---------------------------------------------------------------------------- guesses
def knot_schedule(seed_knots: int, knots: int) -> list[int]:
    """seed, 2*seed-1, ... while below knots, then knots (knots alone if <= seed)."""
    if knots <= seed_knots:
        return [knots]
    stages, k = [], seed_knots
    while k < knots:
        stages.append(k)
        k = 2 * k - 1
    return stages + [knots]


def initial_guess(problem, start: Start, knots: int,
                  seed: int | tuple[int, ...] = 0) -> PiecewisePolynomial:
    """The state trajectory of ``start`` (cubic Hermite through ``knots`` samples).

    The straight line from hanging to upright; for ``start.index`` j > 0, plus
    ``sum_k a_jik sin(k pi s)``, k = 1..3, s = t/T, on each angle (weights ``a ~ N(0, 1)``,
    drawn in start order from ``seed``, so start j's guess never depends on how many starts
    run; none where ``start.perturbed`` is False); plus ``2 pi winding sin(mode pi s)`` on
    joint ``start.joint`` (``start.mode``; from ``s = start.onset`` on, its argument
    ``mode pi (s - onset) / (1 - onset)``), and minus it on the next joint where
    ``start.counter``. Speeds are the time derivative.
    """
    n = problem.params.n_links
    T = start.duration or problem.nominal_duration
    t = np.linspace(0.0, T, knots)
    s = t / T
    q = np.outer(problem.x_start[:n], 1 - s) + np.outer(problem.x_goal[:n], s)
    qd = np.tile((problem.x_goal[:n] - problem.x_start[:n])[:, None] / T, (1, knots))
    if start.index > 0 and start.perturbed:
        rng = np.random.default_rng(seed)
        weights = rng.normal(0.0, 1.0, (start.index, 3, n))[-1]  # start j's own draw
        add_sine_modes(q.T, qd.T, t, weights)  # (K, n) views of the (n, K) arrays
    if start.winding and n > 1:
        w = start.mode * np.pi / (1 - start.onset)
        after = s >= start.onset  # the winding's span, [onset T, T]
        phase = np.where(after, s - start.onset, 0.0)
        turn = 2 * np.pi * start.winding * np.sin(w * phase)  # 0 up to the onset
        rate = np.where(after, 2 * np.pi * start.winding * w / T * np.cos(w * phase), 0.0)
        q[start.joint] += turn
        qd[start.joint] += rate
        if start.counter and start.joint + 1 < n:  # the next joint against it
            q[start.joint + 1] -= turn
            qd[start.joint + 1] -= rate
    qdd = np.gradient(qd, t, axis=1)
    return PiecewisePolynomial.CubicHermite(t, np.vstack([q, qd]), np.vstack([qd, qdd]))


def seed_guesses(problem, knots: int, starts: int, seed: int = 0) -> list[PiecewisePolynomial]:
    """The guesses of starts ``0 .. starts - 1`` without elbow turns (the straight line first)."""
    return [initial_guess(problem, Start(j), knots, seed) for j in range(starts)]


def hopped_guess(params, samples, hop: Hop, seed: int):
    """``samples`` (t, x, u) shaken by ``hop``: (x trajectory, u trajectory) on their knots."""
    t, x, u = samples
    return hermite_trajectories(params, t, hop.apply(t, x, params.n_links, seed), u)


def warped_guess(params, samples, warp: Warp):
    """``samples`` (t, x, u) retimed by ``warp``: (x trajectory, u trajectory) on their knots."""
    t, x, u = samples
    x_traj, u_traj = hermite_trajectories(params, t, x, u)
    tau, rate = warp.apply(t)
    n = params.n_links
    xs = np.array([x_traj.value(ti).ravel() for ti in tau])
    xs[:, n:] *= rate[:, None]
    us = np.array([u_traj.value(ti).ravel() for ti in tau])
    return hermite_trajectories(params, t, xs, us)


# ---------------------------------------------------------------------------- one path
def run_path(problem, begin, stages: Sequence, strategy: Strategy, refiner: str,
             solver: str | None = None) -> tuple[StageReport, ...]:
    """Run ``stages`` in order, each from the knots the one before ended on, and stop at the
    first that fails. ``begin`` is a :class:`Start` (for a :class:`Seed`), or a
    ``(samples, Warp or None, label)`` triple to go on from (``label``: whose knots they
    are; a :class:`Hop` in place of the Warp shakes them instead). Returns every solver
    call's report; the knots are the last one's ``samples``. A pure
    function of its arguments, so that any executor may run it."""
    reports: list[StageReport] = []
    if isinstance(begin, Start):
        samples, warp, label = None, None, begin.label
    else:
        samples, warp, label = begin
        label = warp.label if warp is not None else label
    for stage in stages:
        if isinstance(stage, Seed):
            new = [_seed(problem, begin, stage, strategy, label)]
        elif isinstance(stage, Refine):
            new = [_refine(problem, samples, warp, stage, strategy, refiner, label)]
            warp = None
        elif isinstance(stage, Mesh):
            new = _mesh(problem, samples, stage, strategy, label)
        elif isinstance(stage, Final):
            new = [_final(problem, samples, stage, strategy, solver, label)]
        else:
            raise ProblemError(f"unknown stage {stage!r}")
        reports.extend(new)
        if not new[-1].success:
            break
        samples = new[-1].samples
    return tuple(reports)


def _solve(problem, knots, guess, solver, max_iterations, tolerance, stage, label,
           times=None, warm_start=False, input_factor=1.0, collocation="numpy"):
    """One solve of the package's transcription, its inputs scaled by ``input_factor``
    (:meth:`Strategy.input_scale_for`), its defects stated as ``collocation`` says
    (:class:`~drake_acrobot.transcription.HermiteSimpson`)."""
    scale = None
    if input_factor != 1.0:
        scale = np.r_[np.ones(problem.params.n_states),
                      np.full(problem.params.n_inputs, input_factor)]
    program = HermiteSimpson(problem, knots, times=times, scale=scale, collocation=collocation)
    program.set_initial_trajectory(*guess)
    begin = time.perf_counter()
    out = solve_program(program.prog, solver, max_iterations=max_iterations, tolerance=tolerance,
                        warm_start=warm_start)
    samples = program.samples(out.result)
    return StageReport.of(stage, label, knots, solver, program.collocation, out,
                          time.perf_counter() - begin, samples=samples)


def with_effort_scale(problem, scale: float | None):
    """``problem`` with its chain's effort limits times ``scale`` (None: unlimited)."""
    params = problem.params
    if scale == 1.0 or not params.limited:
        return problem
    limits = None if scale is None else tuple(None if x is None else x * scale
                                              for x in params.torque_limit)
    return replace(problem, params=replace(params, torque_limit=limits))


def with_free_duration(problem, free: tuple[float, float] | None):
    """``problem`` with a fixed duration T left free in [lo T, hi T] (``free``: (lo, hi))."""
    if free is None or problem.duration is None:
        return problem
    lo, hi = free
    return replace(problem, duration=None, min_duration=lo * problem.duration,
                   max_duration=hi * problem.duration)


def with_duration(problem, duration: float):
    """``problem`` with a free duration held at ``duration`` s (a fixed one as it is); its
    ``duration_weight`` goes, a constant there (:func:`priced_as` puts it back)."""
    if problem.duration is not None:
        return problem
    return replace(problem, duration=duration, min_duration=None, max_duration=None,
                   duration_weight=0.0)


def priced_as(problem, held, report: StageReport) -> StageReport:
    """A report of a stage solved on ``held`` (``problem`` or, its free duration held,
    :func:`with_duration`'s), its cost where held the objective ``problem`` gives its knots
    (with the duration's weight), so that it compares with the others."""
    if held is problem or not problem.duration_weight or not report.success:
        return report
    return replace(report, cost=objective(problem, report.samples[0], report.samples[2]))


def _seed(problem, start: Start, stage: Seed, strategy: Strategy, label):
    if not isinstance(start, Start):
        raise ProblemError("a Seed stage needs a Start to solve from")
    if start.pump is not None:
        guess = pumping_guess(problem, start.pump, start.duration or problem.nominal_duration,
                              stage.knots, start.winding, start.joint)
    else:
        seed = (strategy.seed, DIRECT_STREAM) if start.direct else strategy.seed
        guess = (initial_guess(problem, start, stage.knots, seed), None)
    cap = stage.max_iterations or strategy.seed_iterations_for(problem)
    problem = with_free_duration(with_effort_scale(problem, stage.effort_scale),
                                 stage.free_duration)
    held = (with_duration(problem, start.duration or problem.nominal_duration)
            if stage.hold_duration else problem)
    return priced_as(problem, held, _solve(held, stage.knots, guess, stage.solver, cap,
                                           stage.tolerance, "seed", label,
                                           input_factor=strategy.input_scale_for(held),
                                           collocation=strategy.collocation))


def _refine(problem, samples, warp, stage: Refine, strategy: Strategy, refiner, label):
    problem = with_free_duration(with_effort_scale(problem, stage.effort_scale),
                                 stage.free_duration)
    held = with_duration(problem, float(samples[0][-1])) if stage.hold_duration else problem
    knots = stage.knots or problem.knots
    if isinstance(warp, Hop):
        guess = hopped_guess(problem.params, samples, warp, strategy.seed)
    elif warp is not None:
        guess = warped_guess(problem.params, samples, warp)
    else:
        guess = hermite_trajectories(problem.params, *samples)
    cap = stage.max_iterations or strategy.refine_iterations_for(knots)
    return priced_as(problem, held, _solve(held, knots, guess, stage.solver or refiner, cap,
                                           stage.tolerance, "refine", label,
                                           input_factor=strategy.input_scale_for(held),
                                           collocation=strategy.collocation))


def _mesh(problem, samples, stage: Mesh, strategy: Strategy, label):
    """Move the knots until every segment integrates to within ``stage.tolerance`` of the
    next knot, or ``stage.rounds`` moves are spent; a move whose re-solve fails is retried
    half as far, and if that fails too the rounds end. The mesh with the smallest worst
    segment error is kept; a free duration is held at its optimum while the knots move. With
    ``stage.restart``, rounds that end over the tolerance, having passed through knots
    ``RESTART_GAIN`` cheaper than those kept, run once more from those (half as many).

    Returns the moves' reports and, last, the stage's own: its status says what was kept, its
    cost is the kept knots' objective, its ``samples`` are the kept knots (those it
    started from if no move did better, on their uniform grid)."""
    fixed = with_duration(problem, float(samples[0][-1]))
    reports, best = _mesh_rounds(fixed, samples, stage, strategy, label)
    restarted = ""
    if stage.restart and best[0] > stage.tolerance:
        kept_cost = objective(problem, best[1][0], best[1][2])
        moves = [(objective(problem, r.samples[0], r.samples[2]), r) for r in reports
                 if r.success and r.samples is not None]
        cheapest = min(moves, key=lambda m: m[0], default=(math.inf, None))
        if cheapest[0] < (1.0 - RESTART_GAIN) * kept_cost:
            half = replace(stage, rounds=max(1, stage.rounds // 2))
            more, again = _mesh_rounds(fixed, cheapest[1].samples, half, strategy, label)
            reports += more
            restarted = (f", {len(more)} of them from a move's knots of cost {cheapest[0]:.4g} "
                         f"(Mesh.restart)")
            best = min(best, again, key=lambda b: b[0])
    worst, kept = best
    summary = StageReport(
        "mesh", label, len(kept[0]), stage.solver, reports[-1].model if reports else "numpy", True,
        f"kept the knots of worst segment error {worst:.3g} after {len(reports)} move(s)"
        f"{restarted}"
        f"{'' if worst <= stage.tolerance else f' (over the tolerance {stage.tolerance:g})'}",
        objective(problem, kept[0], kept[2]), sum(r.solve_time_s for r in reports), None,
        sum(r.evaluations for r in reports), kept, within_tolerance=worst <= stage.tolerance)
    return reports + [summary]


def _mesh_rounds(fixed, samples, stage: Mesh, strategy: Strategy, label):
    """Up to ``stage.rounds`` moves from ``samples`` on ``fixed`` (the duration held); returns
    (the moves' reports, (the smallest worst segment error met, those knots))."""
    current = samples
    errors = knot_integration_errors(fixed.params, *current)
    best = (float(np.max(errors)), current)
    reports = []
    for _ in range(stage.rounds):
        if np.max(errors) <= stage.tolerance:
            break
        t = current[0]
        moved = equidistribute(t, errors)
        report, candidate, candidate_errors = _mesh_move(fixed, strategy, stage, current, moved,
                                                         label)
        reports.append(report)
        if not report.success:  # once more, half as far
            report, candidate, candidate_errors = _mesh_move(
                fixed, strategy, stage, current, 0.5 * (t + moved), label)
            reports.append(report)
            if not report.success:
                break
        current, errors = candidate, candidate_errors
        if np.max(errors) < best[0]:
            best = (float(np.max(errors)), current)
    return reports, best


def _mesh_move(problem, strategy, stage: Mesh, samples, times, label):
    """One re-solve on the knot times ``times`` from the knots ``samples``; returns (report,
    knots, segment errors)."""
    times = np.asarray(times, dtype=float)
    report = _solve(problem, len(times), hermite_trajectories(problem.params, *samples),
                    stage.solver, strategy.refine_iterations_for(len(times)), strategy.tolerance,
                    "mesh", label, times=times, warm_start=MESH_WARM_START,
                    input_factor=strategy.input_scale_for(problem),
                    collocation=strategy.collocation)
    finite = report.success and all(np.all(np.isfinite(a)) for a in report.samples)
    errors = (knot_integration_errors(problem.params, *report.samples) if finite
              else np.array([math.inf]))
    report = replace(report, status=f"{report.status}, worst segment error {np.max(errors):.3g}")
    return report, report.samples, errors


def _final(problem, samples, stage: Final, strategy: Strategy, solver, label):
    """The final solve on the plant from ``samples``: on their own knot times where the mesh
    moved them (a free duration is then held, as the mesh held it), else on a uniform grid."""
    from .dircol import solve_on_plant

    t = np.asarray(samples[0], dtype=float)
    steps = np.diff(t)
    times = None if np.allclose(steps, steps[0], rtol=1e-9, atol=0) else t
    held = problem if times is None else with_duration(problem, float(times[-1]))
    x_traj, u_traj = hermite_trajectories(problem.params, *samples)
    solution = solve_on_plant(held, stage.solver or solver, x_traj, u_traj, stage="final",
                              times=times, max_iterations=stage.max_iterations,
                              tolerance=stage.tolerance, warm_start=True,
                              quadratic_cost=strategy.quadratic_cost, origin=label)
    return priced_as(problem, held, solution.report)


# ---------------------------------------------------------------------------- many paths
def _task(problem, begin, stages, strategy, refiner, solver):
    return run_path(problem, begin, stages, strategy, refiner, solver)


class InProcess(Executor):
    """An executor that runs every task at once, in this process (``workers=1``)."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as err:  # noqa: BLE001 - handed to the caller through the future
            future.set_exception(err)
        return future


def usable_workers(strategy: Strategy) -> int:
    """Worker processes to use: 1 where none can be started (inside a daemonic worker), else
    ``strategy.workers`` or one per available core."""
    if multiprocessing.current_process().daemon:
        return 1
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        cores = os.cpu_count() or 1
    return max(1, strategy.workers or cores)


def _worker_init() -> None:
    """A worker's initializer: the default SIGTERM (so that stopping the pool stops it,
    whatever handler the parent had) and no SIGINT (Ctrl-C reaches the parent, which stops
    the pool)."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _context():
    """'fork' where it is safe (Linux, no other thread: a forked child gets only the calling
    thread, and a lock another thread held stays locked in it), else 'forkserver' (its
    server forks from a clean process) or, off Linux, 'spawn'."""
    if not sys.platform.startswith("linux"):
        return multiprocessing.get_context("spawn")
    if threading.active_count() == 1:
        return multiprocessing.get_context("fork")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["drake_acrobot.strategy"])
    return context


POOL_STOP_GRACE_S = 2.0
"""How long a stopped pool's workers get after SIGTERM before SIGKILL, s."""


@contextlib.contextmanager
def worker_pool(strategy: Strategy, executor: Executor | None = None) -> Iterator[Executor]:
    """The executor a plan's tasks run on: ``executor`` if given (left running), else one
    process per usable worker (in this process for one), stopped at the end: at once, its
    workers killed, if the block ends by an error or an interrupt."""
    if executor is not None:
        yield executor
        return
    workers = usable_workers(strategy)
    if workers <= 1:
        yield InProcess()
        return
    pool = ProcessPoolExecutor(workers, mp_context=_context(), initializer=_worker_init)
    try:
        yield pool
    except BaseException:
        stop_pool(pool)
        raise
    pool.shutdown(wait=True)


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Stop ``pool`` now, its running tasks included: SIGTERM to every worker, SIGKILL to any
    still alive after ``POOL_STOP_GRACE_S``."""
    processes = list(getattr(pool, "_processes", {}).values())  # no public accessor
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    deadline = time.monotonic() + POOL_STOP_GRACE_S
    for process in processes:
        process.join(max(0.0, deadline - time.monotonic()))
        if process.is_alive():
            process.kill()
            process.join(1.0)


@dataclass(frozen=True)
class Candidate:
    """A complete path: its label, the order it completed in (ties), its reports; its cost
    and knots are its last stage's (after the mesh, where there is one)."""

    label: str
    order: int
    reports: tuple[StageReport, ...]

    @property
    def cost(self) -> float:
        return self.reports[-1].cost

    @property
    def samples(self):
        return self.reports[-1].samples

    @property
    def uniform_samples(self):
        """The knots of its last solve on a uniform grid (what a retiming starts from)."""
        return next(r for r in reversed(self.reports) if r.stage in ("seed", "refine")).samples


def run_tasks(pool: Executor, jobs: list, say, task=_task) -> list[tuple[StageReport, ...]]:
    """Submit ``jobs`` (argument tuples of ``task``, by default :func:`run_path`; each task
    returns its reports), report each as it finishes, and return their results in job
    order."""
    futures = {pool.submit(task, *job): k for k, job in enumerate(jobs)}
    results: list = [None] * len(jobs)
    for future in as_completed(futures):
        reports = future.result()
        results[futures[future]] = reports
        if say is not None:
            for report in reports:
                say(report.describe())
    return results


def distinct(candidates: Sequence[Candidate]) -> list[Candidate]:
    """The candidates cheapest first (ties: the earlier one), one per optimum (costs within
    ``SAME_OPTIMUM`` of each other count as one)."""
    out: list[Candidate] = []
    for c in sorted(candidates, key=lambda c: (c.cost, c.order)):
        if not out or abs(c.cost - out[-1].cost) > SAME_OPTIMUM * max(1.0, abs(c.cost)):
            out.append(c)
    return out


@dataclass(frozen=True)
class SearchResult:
    """Every path run (``reports``, in run order), the complete ones (``candidates``) and how
    many rounds the time budget ran (``budget_rounds``)."""

    reports: tuple[StageReport, ...]
    candidates: tuple[Candidate, ...]
    budget_rounds: int = 0


def search(problem, strategy: Strategy, refiner: str, pool: Executor,
           say: Callable[[str], None] | None = None) -> SearchResult:
    """Steps 1 and 2 of the module docstring: the starts' paths (and the retry), the ranking
    mesh of the promising ones, then local search (ranked alike); returns every report and
    every ranked optimum (its cost: after the ranking mesh, so that optima compare by what
    their knots are worth)."""
    begin = _now()
    reports: list[StageReport] = []
    ranked: list[Candidate] = []

    def run(jobs, labels) -> list[Candidate]:
        """Run path jobs; return the complete ones, then rank the promising among them."""
        return take(labels, run_tasks(pool, jobs, say))

    def take(labels, results) -> list[Candidate]:
        """Keep paths' reports; return the complete ones, then rank the promising among them."""
        complete = []
        for label, result in zip(labels, results, strict=True):
            reports.extend(result)
            if _complete(result, problem.knots):
                complete.append(Candidate(label, len(ranked) + len(complete), result))
        most, lineages = strategy.rank_candidates_for(problem), strategy.follows_lineages(problem)
        promising = [c for direct in (False, True)  # the direct starts' places are their own
                     for c in _promising([c for c in complete if is_direct(c.label) == direct],
                                         most, lineages)]
        rank = strategy.rank_path()
        if rank:
            results = run_tasks(pool, [(problem, (c.samples, None, c.label), rank, strategy,
                                        refiner, None) for c in promising], say)
            for c, result in zip(promising, results, strict=True):
                reports.extend(result)
                ranked.append(replace(c, reports=c.reports + result))
        else:
            ranked.extend(promising)
        return complete

    starts = strategy.starts(problem, 0, strategy.starts_for(problem))
    paths = strategy.with_continuations(problem, starts)
    first_round = paths + strategy.direct()
    # a pumping start that ran fewer continuations than the others spares neither the
    # triage's next paths nor the retry: where only such paths complete, the search is as
    # thin as one without them
    skipped = strategy.skipped_pumping_paths(problem, starts)
    partial = {s.label for s in paths if s.pump is not None} if skipped else set()
    complete = take([s.label for s in first_round],
                    _triaged(problem, strategy, refiner, pool, first_round, say, partial))
    complete = [c for c in complete if c.label not in partial]
    retries = 0
    while not complete and strategy.retry_starts > 0 and retries < strategy.retry_rounds:
        first = retries == 0  # it also re-runs the first round's capped seeds and starts
        capped = [s for s in paths if _seed_capped(reports, s.label)] if first else []
        complete = _retry(problem, strategy, refiner, run, retries, starts if first else [],
                          capped, say)
        retries += 1
    retimed: set[str] = set()
    local = strategy.local_path(problem)

    def retime(origins) -> None:
        retimed.update(c.label for c in origins)
        warps = [(c, Warp(c.label, amount, waves)) for c in origins
                 for amount, waves in strategy.warps]
        run([(problem, (c.uniform_samples, w, None), local, strategy, refiner, None)
             for c, w in warps], [w.label for _, w in warps])

    lineages = strategy.follows_lineages(problem)

    def local_search(direct: bool) -> None:
        """Local search among the other starts' optima, or the direct starts' (apart, so that
        direct starts add optima without taking the others' places)."""
        def own() -> list[Candidate]:
            return distinct([c for c in ranked if is_direct(c.label) == direct])

        improving: set[str] | None = None  # with lineages: those the last round made cheaper
        for round_ in range(strategy.local_rounds_for(problem)):
            mine = own()
            if not mine:
                break
            best_before = mine[0].cost
            candidates = [c for c in mine
                          if improving is None or lineage(c.label) in improving]
            origins = local_origins(candidates, retimed, strategy.local_optima_for(problem),
                                    lineages)
            if not origins:
                break
            if say is not None:
                say(f"local search, round {round_ + 1}: {len(origins) * len(strategy.warps)} "
                    f"retimings of {', '.join(f'{c.label} ({c.cost:.4g})' for c in origins)}")
            before = lineage_bests(ranked) if lineages else {}
            retime(origins)
            if lineages:  # each lineage descends while it gets cheaper
                after = lineage_bests(ranked)
                improving = {name for name in (lineage(c.label) for c in origins)
                             if after[name] < before[name] * (1 - LOCAL_GAIN)}
                if not improving:
                    break
            elif own()[0].cost >= best_before * (1 - LOCAL_GAIN):
                break  # nothing much cheaper: the search has settled

    local_search(direct=False)
    if strategy.direct_starts:
        local_search(direct=True)

    def hop(first: int, last: int, of: str) -> None:
        """Hops ``first .. last - 1`` from the cheapest optimum; a cheaper landing is retimed."""
        base = distinct(ranked)[0]
        batch = [Hop(base.label, i, strategy.hop_sigmas[(i // strategy.hop_batch)
                                                        % len(strategy.hop_sigmas)])
                 for i in range(first, last)]
        if say is not None:
            say(f"basin hopping: hops {first + 1}-{last} {of} from {base.label} "
                f"({base.cost:.4g})")
        run([(problem, (base.uniform_samples, h, None), local, strategy, refiner, None)
             for h in batch], [h.label for h in batch])
        best = distinct(ranked)[0]
        if best.cost < base.cost * (1 - HOP_GAIN) and strategy.warps:
            retime([best])  # a new basin: its retimings, once

    for first in range(0, strategy.hops if ranked else 0, strategy.hop_batch):
        hop(first, min(first + strategy.hop_batch, strategy.hops), f"of {strategy.hops}")
    rounds = (0 if strategy.budget_s is None else
              _budget_rounds(problem, strategy, refiner, begin, run, retime, hop, ranked, say,
                             max(1, retries)))
    return SearchResult(tuple(reports), tuple(ranked), rounds)


def _triaged(problem, strategy: Strategy, refiner: str, pool: Executor,
             starts: Sequence[Start], say, partial=frozenset()) -> list[tuple[StageReport, ...]]:
    """Every start's path (:meth:`Strategy.split_path`): the first halves, then the second
    halves of the :meth:`Strategy.triage_for` cheapest first halves of each effort-limit
    continuation, and of the next as many while none completes (none labelled in
    ``partial``). Returns each start's reports, in order (a path not carried on ends with
    its first half)."""
    halves = [strategy.split_path(problem, s) for s in starts]
    results = run_tasks(pool, [(problem, s, head, strategy, refiner, None)
                               for s, (head, _) in zip(starts, halves, strict=True)], say)
    keep = strategy.triage_for(problem)
    waiting: dict = {}  # continuation -> the starts whose first halves may go on, cheapest first
    for k, (s, (head, tail)) in enumerate(zip(starts, halves, strict=True)):
        if tail and len(results[k]) == len(head) and results[k][-1].success:
            waiting.setdefault(s.continuation, []).append(k)
    for queue in waiting.values():
        queue.sort(key=lambda k: (results[k][-1].cost, k))
    while waiting:
        batch = sorted(k for queue in waiting.values() for k in queue[:keep])
        waiting = {c: queue[keep:] for c, queue in waiting.items() if queue[keep:]}
        if say is not None:
            say(f"triage: {len(batch)} paths go on to {problem.knots} knots"
                f"{f', {sum(map(len, waiting.values()))} wait' if waiting else ''}")
        tails = run_tasks(pool, [(problem, (results[k][-1].samples, None, starts[k].label),
                                  halves[k][1], strategy, refiner, None) for k in batch], say)
        for k, tail in zip(batch, tails, strict=True):
            results[k] = results[k] + tail
        if any(_complete(results[k], problem.knots) and starts[k].label not in partial
               for k in batch):
            break
    return results


def _now() -> float:
    """The clock of the time budget, s (a function, so that tests can script it)."""
    return time.monotonic()


def _retry(problem, strategy: Strategy, refiner: str, run, round_: int, earlier, capped,
           say) -> list:
    """Retry round ``round_`` (0-based): ``retry_starts`` new starts (those after the first
    round's and the earlier retries'; in the first, also the pumping starts of ``earlier`` in
    the continuations the first round left out: :meth:`Strategy.skipped_pumping_paths`),
    ``capped`` (paths whose seed hit its cap) again, and with
    :meth:`Strategy.retries_at_limits` the new starts and ``earlier`` ones at the chain's own
    limits, every seed with ``RETRY_SEED_FACTOR`` times the cap; returns the complete paths."""
    retry = replace(strategy, seed_max_iterations=math.ceil(
        RETRY_SEED_FACTOR * strategy.seed_iterations_for(problem)))
    first = strategy.retry_first(problem, round_)
    new = retry.starts(problem, first, strategy.retry_starts)
    at_limits = strategy.retries_at_limits(problem)
    pumps = strategy.skipped_pumping_paths(problem, earlier) if round_ == 0 else []
    more = [replace(s, retry=True) for s in [*capped, *new, *pumps]]
    if at_limits:
        more += [replace(s, retry=True, at_limits=True) for s in [*earlier, *new]]
    if say is not None:
        say(f"no start reached {problem.knots} knots; retry round {round_ + 1} of "
            f"{strategy.retry_rounds}: {len(more)} more paths ({len(capped)} capped seeds "
            f"again, starts {first + 1}-{first + len(new)}"
            f"{f', {len(pumps)} pumping paths' if pumps else ''}"
            f"{', and those at the effort limits' if at_limits else ''}) "
            f"with seeds capped at {retry.seed_iterations_for(problem)} iterations")
    return run([(problem, s, retry.search_path(problem, s), retry, refiner, None)
                for s in more], [s.label for s in more])


def _budget_rounds(problem, strategy: Strategy, refiner: str, begin: float, run, retime, hop,
                   ranked, say, retries: int) -> int:
    """Rounds of ``budget_starts`` new starts (:meth:`Strategy.budget_starts_at`, every
    effort-limit continuation of each) and ``hop_batch`` hops from the cheapest optimum, while
    less than ``budget_s`` has passed since ``begin``; a round's new cheapest is retimed.
    ``ranked``: the search's ranked optima, which ``run`` extends; ``retries``: the retry
    rounds whose starts come first. Returns the rounds run."""
    first = strategy.retry_first(problem, retries)
    hops = strategy.hops
    round_ = 0
    while (elapsed := _now() - begin) < strategy.budget_s:
        round_ += 1
        new = strategy.budget_starts_at(problem, first, strategy.budget_starts)
        paths = strategy.with_continuations(problem, new)
        before = distinct(ranked)[0].cost if ranked else math.inf
        if say is not None:
            say(f"time budget: round {round_} at {elapsed:.0f} of {strategy.budget_s:g} s: "
                f"starts {first + 1}-{first + len(new)} ({len(paths)} paths)")
        run([(problem, s, strategy.search_path(problem, s), strategy, refiner, None)
              for s in paths], [s.label for s in paths])
        first += len(new)
        if not ranked:
            continue
        if distinct(ranked)[0].cost < before * (1 - HOP_GAIN) and strategy.warps:
            retime([distinct(ranked)[0]])
        hop(hops, hops + strategy.hop_batch, "(time budget)")
        hops += strategy.hop_batch
    return round_


def is_direct(label: str) -> bool:
    """Whether an optimum descends from one of :attr:`Strategy.direct_starts`."""
    return lineage(label).startswith("direct ")


def lineage(label: str) -> str:
    """The start an optimum descends from: its label before any retiming or hop."""
    return label.split(" warped ")[0].split(" hop ")[0]


def lineage_bests(optima: Sequence[Candidate]) -> dict[str, float]:
    """The cheapest cost of every :func:`lineage` among ``optima``."""
    out: dict[str, float] = {}
    for c in optima:
        name = lineage(c.label)
        out[name] = min(out.get(name, math.inf), c.cost)
    return out


def local_origins(optima: Sequence[Candidate], retimed: set[str], most: int,
                  lineages: bool) -> list[Candidate]:
    """A local search round's origins: the ``most`` cheapest of ``optima`` (cheapest first)
    not retimed yet; with ``lineages``, at most one per :func:`lineage` (its cheapest not
    retimed yet), so that one start's descendants do not crowd out the other starts'."""
    out: list[Candidate] = []
    seen: set[str] = set()
    for c in optima:
        if len(out) >= most:
            break
        if c.label in retimed or (lineages and lineage(c.label) in seen):
            continue
        out.append(c)
        seen.add(lineage(c.label))
    return out


def _promising(complete: list[Candidate], most: int, lineages: bool = False) -> list[Candidate]:
    """The distinct complete paths within ``RANK_RATIO`` of the cheapest, at most ``most``;
    with ``lineages``, taken in turns from each :func:`lineage` (every lineage's cheapest
    first, then every one's second, ...), so that one start's retimings do not fill every
    place."""
    if not complete:
        return []
    kept = distinct(complete)
    kept = [c for c in kept if c.cost <= RANK_RATIO * kept[0].cost]
    if lineages:
        turn: dict[str, int] = {}
        place = {}
        for c in kept:
            name = lineage(c.label)
            place[c.label] = turn.get(name, 0)
            turn[name] = place[c.label] + 1
        kept = sorted(kept, key=lambda c: place[c.label])  # stable: cheapest first per turn
    return kept[:most]


def _complete(result, knots) -> bool:
    """Whether a path ran to its end on the problem's grid (it stops at its first failure;
    a mesh stage's own report always succeeds, keeping the best knots it found)."""
    return result[-1].success and result[-1].knots == knots


def _seed_capped(reports, label) -> bool:
    return any(r.start == label and r.stage == "seed" and r.status.startswith("kIterationLimit")
               for r in reports)
