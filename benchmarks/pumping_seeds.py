"""Energy-pumping rollout seeds: do they reach cheaper optima than the default's starts?

Each seed is a rollout of the chain under a pumping law (every actuated joint i tracks
``alpha_i atan(c v_1)`` by PD, within its torque limit; Spong's collocated pumping, from
hanging with a 0.3 rad/s nudge of the first link), blended into the upright over the last
``1 - f`` of the duration (smoothstep in q), optionally plus one elbow's revolution out and
back (``2 pi w sin(pi t/T)``, as a start's winding). Its knots then go through the default
strategy's own path of a start (the seed on 11 knots at the path's first effort-limit scale,
IPOPT with the seed's cap and tolerance, then the refinements and continuations) and the
ranking mesh, so that its cost compares with the optima the default search ranks. The default
plan of the same problem runs first, in the same run (its ranked optima's cheapest and its
plan's effort).

    python benchmarks/pumping_seeds.py --links 3                 # 48 seeds, about 3 minutes
    python benchmarks/pumping_seeds.py --links 3 --windings      # 240 seeds, about 12 minutes
    python benchmarks/pumping_seeds.py --links 3 --windings --duration 6
"""

from __future__ import annotations

import argparse
import itertools
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from drake_acrobot import default_params
from drake_acrobot.pumping import pumping_guess
from drake_acrobot.stages import Pumping, Refine
from drake_acrobot.strategy import DEFAULT_STRATEGY, run_path
from drake_acrobot.swingup import SwingUpProblem, plan_swingup


def seed_samples(problem, alpha, c: float, f: float, winding: tuple[int, int], knots: int):
    """The rollout of :func:`drake_acrobot.pumping.pumping_guess` on ``knots`` knots, blended
    into the goal after ``f T``, plus ``winding`` (joint, revolutions): (t, x, u) as a stage's
    samples."""
    joint, turns = winding
    T = problem.nominal_duration
    x_traj, u_traj = pumping_guess(problem, Pumping(tuple(alpha), c, f), T, knots, turns,
                                   joint)
    t = np.linspace(0.0, T, knots)
    return (t, np.array([x_traj.value(ti).ravel() for ti in t]),
            np.array([u_traj.value(ti).ravel() for ti in t]))


def run_seed(problem, alpha, c, f, winding):
    """The default path and ranking mesh from one pumping seed: (uniform cost, ranked cost or
    None, status)."""
    strategy = DEFAULT_STRATEGY
    path = strategy.search_path(problem)
    first = path[0]
    seed = Refine(first.knots, "ipopt", strategy.seed_iterations_for(problem), first.tolerance,
                  first.effort_scale, first.free_duration)
    samples = seed_samples(problem, alpha, c, f, winding, first.knots)
    reports = run_path(problem, (samples, None, "pumping"),
                       (seed, *path[1:], *strategy.rank_path()), strategy, "ipopt")
    uniform = [r for r in reports if r.stage == "refine"]
    done = reports[-1].success and reports[-1].knots == problem.knots
    return (uniform[-1].cost if uniform and uniform[-1].success else None,
            reports[-1].cost if done else None, reports[-1].status)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--links", type=int, default=3)
    parser.add_argument("--windings", action="store_true",
                        help="also every elbow +-1 revolution out and back")
    parser.add_argument("--duration", type=float, default=None,
                        help="fixed duration, s (default: the chain's default)")
    args = parser.parse_args()
    problem = SwingUpProblem(default_params(args.links), duration=args.duration)
    begin = time.perf_counter()
    plan = plan_swingup(problem)
    ranked = min(o["cost"] for o in plan.optima) if plan.optima else float("nan")
    print(f"default: effort {plan.effort:.3f}, cheapest ranked optimum {ranked:.3f}, "
          f"{time.perf_counter() - begin:.1f} s", flush=True)
    n_u = problem.params.n_inputs
    alphas = [tuple(m * s for s in signs) for m in (0.5, 1.0, 1.5)
              for signs in itertools.product((1, -1), repeat=n_u)]
    windings = [(0, 0)]
    if args.windings:
        windings += [(j, w) for j in range(1, args.links) for w in (1, -1)]
    jobs = [(a, c, f, w) for a in alphas for f in (0.5, 0.75) for c in (1.0, 5.0)
            for w in windings]
    begin = time.perf_counter()
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(run_seed, *zip(*[(problem, *j) for j in jobs], strict=True)))
    rows = sorted(zip(jobs, results, strict=True),
                  key=lambda r: (r[1][1] is None, r[1][1] or 0.0))
    print("alpha          c    f  winding | uniform   ranked  status")
    for (a, c, f, w), (uni, cost, status) in rows:
        print(f"{str(a):14s} {c:3g} {f:4g}  {str(w):7s} | "
              f"{uni if uni is None else f'{uni:8.3f}'} "
              f"{cost if cost is None else f'{cost:8.3f}'}  {status}")
    done = [r for r in rows if r[1][1] is not None]
    best = done[0][1][1] if done else float("nan")
    print(f"# {len(done)}/{len(jobs)} seeds complete in {time.perf_counter() - begin:.1f} s; "
          f"cheapest ranked {best:.3f} against the default search's {ranked:.3f}")


if __name__ == "__main__":
    main()
