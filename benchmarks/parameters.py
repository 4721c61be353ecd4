"""How often the default strategy plans the swing-up for acrobots other than the default one.

Seeded random masses (``--masses A B``, kg) and lengths (``--lengths A B``, m), drawn
uniformly per link; the default problem otherwise (hanging to upright in 4 s, 41 knots,
|u| <= ``--torque-limit`` N*m). Prints one row per parameter set (success, cost, solve time,
starts tried) and the success count. Whether the failures are infeasible problems or
strategy misses is not known from this alone: rerun a failing row with a larger limit.

    python benchmarks/parameters.py --links 2 --cases 6
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from drake_acrobot import AcrobotParams
from drake_acrobot.swingup import SwingUpProblem, plan_swingup


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--links", type=int, default=2)
    parser.add_argument("--cases", type=int, default=6)
    parser.add_argument("--masses", type=float, nargs=2, default=[0.5, 2.0])
    parser.add_argument("--lengths", type=float, nargs=2, default=[0.5, 1.5])
    parser.add_argument("--torque-limit", type=float, default=10.0)
    parser.add_argument("--solver", default="snopt")
    parser.add_argument("--seed", type=int, default=42)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    print(f"{'masses kg':>14} {'lengths m':>14} | {'ok':>5} {'cost':>8} {'s':>6} {'starts':>6}")
    solved = 0
    for _ in range(args.cases):
        p = AcrobotParams(masses=rng.uniform(*args.masses, args.links).round(2).tolist(),
                          lengths=rng.uniform(*args.lengths, args.links).round(2).tolist(),
                          torque_limit=args.torque_limit)
        plan = plan_swingup(SwingUpProblem(p), solver=args.solver)
        starts = len({s.start for s in plan.stages if s.start is not None})
        solved += plan.success
        print(f"{str(p.masses):>14} {str(p.lengths):>14} | {str(plan.success):>5} "
              f"{plan.cost:>8.2f} {plan.solve_time_s:>6.2f} {starts:>6}", flush=True)
    print(f"# solved {solved}/{args.cases}")
    return 0


if __name__ == "__main__":
    start = time.perf_counter()
    code = main()
    print(f"# total {time.perf_counter() - start:.0f} s")
    raise SystemExit(code)
