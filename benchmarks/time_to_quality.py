"""Time to quality: the package's default plan against an expert's multi-start in CasADi.

For each problem (the note's chain by ``--links``, ``--problem`` and ``--torque-limit``, or
any row of ``quality.py`` by ``--row``, e.g. ``--row random 9``) and a target cost (the best
accurate optimum known: ``--target``, else the row's stored knots in
``benchmarks/reference/``), in one run:

* the package: ``plan_swingup`` with the default strategy (``--quick``: ``QUICK``, fewer
  starts and no local search, as the CLI's ``--quick``), ``--repeats`` times; a plan counts
  if its accurate cost (re-solved on the fine grid, :func:`quality.accurate_cost`, every
  segment there within ``quality.ACCURATE``) is within 1 % of the target; its time to
  quality is the median wall time of the plans that count ("never" if none does); a row
  with no target known (none given, none stored) is timed and its plans counted, nothing
  scored (is there a plan at all, for either side?);
* CasADi: the same Hermite-Simpson transcription with an exact Hessian
  (:mod:`casadi_hs`, IPOPT), from ``--starts`` random initial guesses (the straight line plus
  smooth perturbations, N(0, 1) rad on 3 sine modes per angle, seeded; with ``--free LO HI``
  the duration is one more variable, each start's drawn uniformly in [LO, HI]), each solve timed
  (CasADi's build included); a solve hits if its accurate cost is within 1 % of the target.
  Every plan is scored so, however dear on its own grid (its knots there are not accurate: a
  plan's grid effort was 0.60-1.28 times its accurate cost, docs/benchmarks.md, stop 52); the
  scoring is not timed, and each start's line says how long it took (at 3 links about a minute).
  Its expected time to quality is the total solve time over the hits ("never" without one),
  printed with its 95 % interval (the hit rate's exact binomial interval: with few hits
  the estimate is loose, so run more ``--starts``);
* CasADi with the package's Hessian (``--peers casadi-lbfgs``): the same, but IPOPT on its
  limited-memory quasi-Newton approximation with the package's tolerances, as Drake runs the
  package's IPOPT (Drake hands its solvers no Hessian): the expert's multi-start without the
  one thing the package cannot have;
* Crocoddyl (``--peers crocoddyl``, :mod:`crocoddyl_peer`): Box-FDDP on RK4 steps of 20 ms
  from the same random guesses, zero controls; a solve counts as a plan if it converged with
  its terminal state within the mesh tolerance (1e-2) of the upright, and hits as CasADi's
  does (its accurate cost, re-solved from its states and controls at the problem's knots);
* the ratio, package over each peer (<= 1: the package is there sooner).

Needs the ``bench`` extra (``pip install -e '.[bench]'``; Crocoddyl: the pins in
:mod:`crocoddyl_peer`).

    python benchmarks/time_to_quality.py --problem 4 --target 53.99 --starts 24
    python benchmarks/time_to_quality.py --problem 4 --target 53.99 --peers crocoddyl
    python benchmarks/time_to_quality.py --row random 3 --peers casadi casadi-lbfgs
    python benchmarks/time_to_quality.py --free 2 6 --target 26.96
    python benchmarks/time_to_quality.py --problem 4 --target 53.99 --quick
    python benchmarks/time_to_quality.py --problem 4 --torque-limit 5 --target 77.095
    python benchmarks/time_to_quality.py --row random 9 --repeats 1
    python benchmarks/time_to_quality.py --row random 1 --repeats 1
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from quality import (  # noqa: E402
    ACCURATE,
    accurate_cost,
    best_known,
    problem_named,
    strategy_from,
)

from drake_acrobot import default_params  # noqa: E402
from drake_acrobot.params import DEFAULT_MESH_TOLERANCE  # noqa: E402
from drake_acrobot.strategy import DEFAULT_STRATEGY, QUICK  # noqa: E402
from drake_acrobot.swingup import SwingUpProblem, plan_swingup  # noqa: E402
from drake_acrobot.transcription import hermite_trajectories  # noqa: E402


class _Plan:
    """The knots of a CasADi solve, as :func:`quality.accurate_cost` takes a plan."""

    def __init__(self, X, U, duration):
        self.t = np.linspace(0.0, duration, X.shape[1])
        self.x, self.u = X.T, U.T
        self.duration_s, self.knots = duration, X.shape[1]


def free_bounds(problem):
    """(lo, hi) s of a free-duration problem, None for a fixed one."""
    return None if problem.duration is not None else (problem.min_duration,
                                                      problem.max_duration)


def random_guess(problem, rng) -> tuple[np.ndarray, float]:
    """(states, duration): the straight line plus N(0, 1) rad on 3 sine modes per angle,
    speeds its derivative, over the problem's duration (free: one drawn uniformly from its
    bounds)."""
    n, K, T = problem.params.n_links, problem.knots, problem.duration
    if T is None:
        T = float(rng.uniform(problem.min_duration, problem.max_duration))
    t = np.linspace(0.0, T, K)
    s = t / T
    q = np.outer(problem.x_goal[:n], s)
    qd = np.tile(problem.x_goal[:n, None] / T, (1, K))
    for k in (1, 2, 3):
        a = rng.normal(0.0, 1.0, n)
        q += np.outer(a, np.sin(k * np.pi * s))
        qd += np.outer(a, k * np.pi / T * np.cos(k * np.pi * s))
    return np.vstack([q, qd]), T


def casadi_start(problem, guess, hessian="exact"):
    """One CasADi solve: (seconds, the knots as a plan or None if it failed, a note)."""
    from casadi_hs import solve_swingup_casadi

    guess_x, T = guess
    solve = solve_swingup_casadi(problem.params, knots=problem.knots, duration=T,
                                 torque_limit=problem.params.torque_limit, guess_x=guess_x,
                                 free=free_bounds(problem), hessian=hessian)
    plan = _Plan(solve.X, solve.U, solve.duration) if solve.success else None
    note = "ok" if solve.success else "failed"
    return solve.build_s + solve.solve_s, plan, f"{note}, T = {solve.duration:.2f} s"


def crocoddyl_start(problem, guess):
    """One Box-FDDP solve: (seconds, its states and controls at the problem's knots as a plan,
    or None if it did not converge near the upright, a note)."""
    from crocoddyl_peer import solve_swingup_crocoddyl

    solve = solve_swingup_crocoddyl(problem, guess[0])
    note = (f"{'converged' if solve.converged else 'not converged'} in {solve.iterations} "
            f"iterations, terminal error {solve.terminal_error:.1e}")
    plan = None
    if solve.converged and solve.terminal_error <= DEFAULT_MESH_TOLERANCE:
        steps = len(solve.U)
        at = np.round(np.linspace(0, steps, problem.knots)).astype(int)
        U = np.vstack([solve.U, solve.U[-1:]])[at]  # the last step's input held to the end
        plan = _Plan(solve.X[at].T, U.T, problem.duration)
    return solve.build_s + solve.solve_s, plan, note


def casadi_lbfgs_start(problem, guess):
    """One CasADi solve with IPOPT's limited-memory Hessian, as the package's IPOPT runs."""
    return casadi_start(problem, guess, hessian="limited-memory")


PEERS = {"casadi": casadi_start, "casadi-lbfgs": casadi_lbfgs_start,
         "crocoddyl": crocoddyl_start}


def scored_cost(problem, plan) -> tuple[float, float]:
    """(accurate cost, worst segment error) of ``plan`` re-solved on the fine grid
    (:func:`quality.accurate_cost`); the cost nan where that misses ``quality.ACCURATE``, as
    the quality table scores no such plan."""
    cost, err = accurate_cost(problem, plan)
    return (cost if err <= ACCURATE else math.nan), err


PEER_MODEL_TOLERANCE = 1e-9
"""A peer is timed only if its dynamics agree with the package's to this (rad/s^2)."""


def peer_model_residual(name: str, params) -> float:
    """Worst difference between a peer's dynamics and the package's at random points."""
    if name == "crocoddyl":
        from crocoddyl_peer import model_residual
    else:
        from casadi_hs import model_residual
    return model_residual(params)


def check_peer_model(name: str, params) -> None:
    """Refuse (SystemExit, one line) to time a peer whose model is not the package's: its
    plans would be of another chain."""
    residual = peer_model_residual(name, params)
    print(f"{name}: the peer's dynamics against the package's: worst {residual:.1e}")
    if not residual <= PEER_MODEL_TOLERANCE:
        hint = ("install the pins of benchmarks/crocoddyl_peer.py" if name == "crocoddyl"
                else "its closed form does not model this chain")
        raise SystemExit(f"{name}: the peer's model disagrees with the package's by "
                         f"{residual:.1e} rad/s^2; {hint}")


def peer_time(name, problem, within, starts, seed):
    """Run a peer from ``starts`` random guesses; return (total s, hits, cheapest accurate
    cost, nan if no start planned, how many starts planned)."""
    check_peer_model(name, problem.params)
    rng = np.random.default_rng(seed)
    total, hits, best, plans = 0.0, 0, float("nan"), 0
    for j in range(starts):
        seconds, plan, note = PEERS[name](problem, random_guess(problem, rng))
        total += seconds
        cost, scoring = float("nan"), ""
        if plan is not None:
            hermite_trajectories(problem.params, plan.t, plan.x, plan.u)  # finite knots
            began = time.perf_counter()
            cost, _ = scored_cost(problem, plan)
            scoring = f" (scored in {time.perf_counter() - began:.1f} s, not timed)"
            plans += 1
            hits += cost <= within
            if cost < best or math.isnan(best):  # a failed re-solve (nan) replaces no cost
                best = cost
        print(f"{name} start {j + 1}: {seconds:5.2f} s, {note}, accurate {cost:.3f}{scoring}",
              flush=True)
    return total, hits, best, plans


def _binomial_tail(k: int, n: int, p: float, upper: bool) -> float:
    """P(X >= k) (``upper``) or P(X <= k) for X ~ Binomial(n, p), summed in logs."""
    terms = range(k, n + 1) if upper else range(0, k + 1)
    if p <= 0.0 or p >= 1.0:
        edge = 0 if p <= 0.0 else n
        return float(edge in terms)
    return sum(math.exp(math.lgamma(n + 1) - math.lgamma(j + 1) - math.lgamma(n - j + 1)
                        + j * math.log(p) + (n - j) * math.log1p(-p)) for j in terms)


def hit_rate_interval(hits: int, starts: int, confidence: float = 0.95) -> tuple[float, float]:
    """Clopper-Pearson (exact binomial) interval of a peer's chance per start of a hit, from
    ``hits`` of ``starts`` (each bound by bisection on the binomial tail)."""
    if not 0 <= hits <= starts or starts < 1:
        raise ValueError(f"hits must be within 0..starts and starts >= 1, got {hits}/{starts}")
    alpha = (1.0 - confidence) / 2

    def solve(upper: bool) -> float:
        lo, hi = 0.0, 1.0
        for _ in range(100):  # the tail is monotonic in p
            mid = 0.5 * (lo + hi)
            tail = _binomial_tail(hits, starts, mid, upper)
            # P(X >= k) grows with p; P(X <= k) shrinks with it.
            if (tail < alpha) == upper:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    low = 0.0 if hits == 0 else solve(upper=True)
    high = 1.0 if hits == starts else solve(upper=False)
    return low, high


def expected_interval(total: float, hits: int, starts: int,
                      confidence: float = 0.95) -> tuple[float, float]:
    """(low, high) s of a peer's expected time to a hit, ``total / hits``: the mean time per
    start over the hit rate's :func:`hit_rate_interval` (high inf where it may be 0). With one
    hit in 24 starts it spans 0.2 to 40 times the estimate: a ratio on one hit says little."""
    low, high = hit_rate_interval(hits, starts, confidence)
    mean = total / starts
    return mean / high, (math.inf if low == 0.0 else mean / low)


def ratio(ours: float, peer: float) -> str:
    """The ratio of two times to quality, saying which side never got there (nan: that side
    was not run, ``--repeats 0`` or ``--starts 0``)."""
    if math.isnan(ours) or math.isnan(peer):
        return "- (not run)"
    if math.isinf(ours) and math.isinf(peer):
        return "none (neither reaches it)"
    if math.isinf(peer):
        return "0 (never)"
    if math.isinf(ours):
        return "inf (the package never)"
    return f"{ours / peer:.2f}"


def interval(total: float, hits: int, starts: int) -> str:
    """The 95 % interval of the peer's expected time, as the summary prints it."""
    if starts < 1:
        return ""
    low, high = expected_interval(total, hits, starts)
    return f" (95 %: {low:.2f}-{'inf' if math.isinf(high) else f'{high:.2f}'} s)"


def interval_ratio(ours: float, total: float, hits: int, starts: int) -> str:
    """The package's time over the ends of that interval (the ratio's own 95 % range)."""
    if starts < 1 or not math.isfinite(ours):
        return ""
    low, high = expected_interval(total, hits, starts)
    if not low > 0.0:  # the peer took no time at all: no ratio
        return ""
    return f" (95 %: {ours / high:.2f}-{ours / low:.2f})"


def note_chain(args, parser) -> tuple[str, SwingUpProblem]:
    """(row name, problem) of the note's chain that ``--links``, ``--problem``, ``--free`` and
    ``--torque-limit`` name."""
    params = default_params(args.links)
    if args.torque_limit is not None:
        try:
            params = replace(params, torque_limit=args.torque_limit)
        except ValueError as error:
            parser.error(f"--torque-limit: {error}")
    if args.free:
        problem = SwingUpProblem(params, duration=None, min_duration=args.free[0],
                                 max_duration=args.free[1])
    else:
        problem = SwingUpProblem(params, duration=args.problem)
    label = f"free {args.free[0]:g}-{args.free[1]:g} s" if args.free else f"{args.problem:g} s"
    if args.torque_limit is not None:
        label += f" |u|<={args.torque_limit:g}"
    return f"{args.links}-link {label}", problem


def target_of(name: str, problem, given: float | None) -> float:
    """The target cost: ``given``, else the accurate cost of the row's stored knots (for a
    free duration, also of the same chain's at its longest; nan if none are stored: nothing
    to score against)."""
    return given if given is not None else best_known(problem, name, {})


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--links", type=int, default=2)
    parser.add_argument("--problem", type=float, default=4.0, help="the fixed duration, s")
    parser.add_argument("--free", type=float, nargs=2, metavar=("LO", "HI"),
                        help="a free duration in [LO, HI] s instead (CasADi only)")
    parser.add_argument("--torque-limit", type=float, metavar="L",
                        help="every effort limit L N*m instead of the chain's (10)")
    parser.add_argument("--row", nargs="+", metavar="WORD",
                        help="a row of quality.py instead (its random acrobots of its seed 7), "
                             "e.g. --row random 9, --row 3-link 6")
    parser.add_argument("--target", type=float,
                        help="the best accurate optimum known, N^2 m^2 s (default: the "
                             "row's stored reference, if any)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--starts", type=int, default=24)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--peers", nargs="+", choices=sorted(PEERS), default=["casadi"])
    parser.add_argument("--quick", action="store_true",
                        help="the package's QUICK strategy instead of the default")
    parser.add_argument("--strategy", type=strategy_from, metavar="EXPR",
                        help="this strategy instead of the default, a Strategy expression "
                             "(e.g. 'Strategy(direct_starts=24)')")
    args = parser.parse_args(argv)
    if args.quick and args.strategy is not None:
        parser.error("--quick or --strategy, not both")
    strategy = args.strategy or (QUICK if args.quick else DEFAULT_STRATEGY)
    if args.row:
        try:
            name, problem = problem_named(args.row, 7)
        except ValueError as error:
            parser.error(f"--row: {error}")
    else:
        name, problem = note_chain(args, parser)
    if free_bounds(problem) and "crocoddyl" in args.peers:
        parser.error("a free duration: Crocoddyl's horizon is a fixed number of steps; use "
                     "--peers casadi")
    target = target_of(name, problem, args.target)
    within = 1.01 * target  # nan: no cost is within
    ours = []
    for _ in range(args.repeats):
        begin = time.perf_counter()
        plan = plan_swingup(problem, strategy=strategy)
        wall = time.perf_counter() - begin
        cost, err = scored_cost(problem, plan) if plan.success else (math.nan, math.inf)
        ours.append((wall, cost, plan.success))
        work = plan.work
        print(f"package: {wall:6.2f} s, {'planned' if plan.success else 'no plan'}, T = "
              f"{plan.duration_s:.2f} s, accurate {cost:.3f} (err {err:.1e}); "
              f"{work['ipopt_iterations']} IPOPT iterations in {work['solver_calls']} solver "
              f"calls, {work['solver_time_s']:.1f} s of them", flush=True)
    hits_ours = [w for w, c, _ in ours if c <= within]
    t_ours = statistics.median(hits_ours) if hits_ours else (float("inf") if ours else math.nan)
    package = ("package (quick)" if args.quick else "package" if args.strategy is None
               else "package (--strategy)")
    accurate = [c for _, c, _ in ours if np.isfinite(c)]
    cheapest = f"{min(accurate):.3f}" if accurate else "none"
    walls = ", ".join(f"{w:.1f}" for w, _, _ in ours)
    if math.isnan(target):
        summary = [f"# {name}, no target known: {package} planned {sum(ok for *_, ok in ours)}/"
                   f"{len(ours)} ({len(accurate)} re-solve accurately; cheapest {cheapest}) in "
                   f"{walls} s"]
    else:
        summary = [f"# {name}, target {target:g} (within 1 %: <= {within:.3f}): {package} "
                   f"{t_ours:.2f} s ({len(hits_ours)}/{len(ours)} plans within; cheapest "
                   f"{cheapest})"]
    for peer in args.peers:
        total, hits, best, plans = peer_time(peer, problem, within, args.starts, args.seed)
        t_peer = total / hits if hits else (float("inf") if args.starts else math.nan)
        scored = ("nothing to score" if math.isnan(target) else
                  f"{hits}/{args.starts} starts within, expected "
                  f"{'never' if not hits else f'{t_peer:.2f} s'}"
                  f"{interval(total, hits, args.starts)}; ratio package/{peer} "
                  f"{ratio(t_ours, t_peer)}{interval_ratio(t_ours, total, hits, args.starts)}")
        summary.append(f"# {peer}: planned from {plans}/{args.starts} starts (cheapest "
                       f"{best:.3f}), {total:.2f} s in all; {scored}")
    print("\n".join(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
