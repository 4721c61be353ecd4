"""Time to quality: the package's default plan against an expert's multi-start in CasADi.

For each problem and a target cost (the best accurate optimum known, ``--target`` or the
table in ``docs/benchmarks.md``), in one run:

* the package: ``plan_swingup`` with the default strategy, ``--repeats`` times; a plan counts
  if its accurate cost (re-solved on the fine grid, :func:`quality.accurate_cost`) is within
  1 % of the target; its time to quality is the median wall time of the plans that count
  ("never" if none does);
* CasADi: the same Hermite-Simpson transcription with an exact Hessian
  (:mod:`casadi_hs`, IPOPT), from ``--starts`` random initial guesses (the straight line plus
  smooth perturbations, N(0, 1) rad on 3 sine modes per angle, seeded), each solve timed
  (CasADi's build included); a solve hits if its accurate cost is within 1 % of the target.
  Its expected time to quality is the total solve time over the hits ("never" without one);
* the ratio, package over CasADi (<= 1: the package is there sooner).

Needs the ``bench`` extra (``pip install -e '.[bench]'``).

    python benchmarks/time_to_quality.py --problem 4 --target 53.99 --starts 24
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from casadi_hs import solve_swingup_casadi  # noqa: E402
from quality import accurate_cost  # noqa: E402

from drake_acrobot import default_params  # noqa: E402
from drake_acrobot.swingup import SwingUpProblem, plan_swingup  # noqa: E402
from drake_acrobot.transcription import hermite_trajectories  # noqa: E402


class _Plan:
    """The knots of a CasADi solve, as :func:`quality.accurate_cost` takes a plan."""

    def __init__(self, problem, X, U):
        self.t = np.linspace(0.0, problem.duration, X.shape[1])
        self.x, self.u = X.T, U.T
        self.duration_s, self.knots = problem.duration, X.shape[1]


def random_guess(problem, rng) -> np.ndarray:
    """The straight line plus N(0, 1) rad on 3 sine modes per angle; speeds its derivative."""
    n, K, T = problem.params.n_links, problem.knots, problem.duration
    t = np.linspace(0.0, T, K)
    s = t / T
    q = np.outer(problem.x_goal[:n], s)
    qd = np.tile(problem.x_goal[:n, None] / T, (1, K))
    for k in (1, 2, 3):
        a = rng.normal(0.0, 1.0, n)
        q += np.outer(a, np.sin(k * np.pi * s))
        qd += np.outer(a, k * np.pi / T * np.cos(k * np.pi * s))
    return np.vstack([q, qd])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--links", type=int, default=2)
    parser.add_argument("--problem", type=float, default=4.0, help="the fixed duration, s")
    parser.add_argument("--target", type=float, required=True,
                        help="the best accurate optimum known, N^2 m^2 s")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--starts", type=int, default=24)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    problem = SwingUpProblem(default_params(args.links), duration=args.problem)
    within = 1.01 * args.target
    ours = []
    for _ in range(args.repeats):
        begin = time.perf_counter()
        plan = plan_swingup(problem)
        wall = time.perf_counter() - begin
        cost, err = accurate_cost(problem, plan)
        ours.append((wall, cost))
        print(f"package: {wall:6.2f} s, accurate {cost:.3f} (err {err:.1e})", flush=True)
    hits_ours = [w for w, c in ours if c <= within]
    t_ours = statistics.median(hits_ours) if hits_ours else float("inf")
    rng = np.random.default_rng(args.seed)
    total, hits, costs = 0.0, 0, []
    for j in range(args.starts):
        guess = random_guess(problem, rng)
        solve = solve_swingup_casadi(problem.params, knots=problem.knots,
                                     duration=problem.duration,
                                     torque_limit=problem.params.torque_limit[0],
                                     guess_x=guess)
        total += solve.build_s + solve.solve_s
        cost = float("nan")
        if solve.success:
            plan = _Plan(problem, solve.X, solve.U)
            hermite_trajectories(problem.params, plan.t, plan.x, plan.u)  # finite knots
            cost, _ = accurate_cost(problem, plan)
            hits += cost <= within
        costs.append(cost)
        print(f"casadi start {j + 1}: {solve.build_s + solve.solve_s:5.2f} s, "
              f"{'ok' if solve.success else 'failed'}, accurate {cost:.3f}", flush=True)
    t_casadi = total / hits if hits else float("inf")
    ratio = t_ours / t_casadi if np.isfinite(t_casadi) else 0.0
    print(f"# {args.links}-link {args.problem:g} s, target {args.target:g} (within 1 %: "
          f"<= {within:.3f}): package {t_ours:.2f} s ({len(hits_ours)}/{len(ours)} plans "
          f"within); CasADi {hits}/{args.starts} starts within, {total:.2f} s in all, expected "
          f"{'never' if not hits else f'{t_casadi:.2f} s'}; ratio package/CasADi "
          f"{'0 (CasADi never)' if not hits else f'{ratio:.2f}'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
