"""How often the default strategy plans the swing-up for acrobots other than the default one.

Seeded random masses (``--masses A B``, kg) and lengths (``--lengths A B``, m), drawn
uniformly per link; the default problem otherwise (hanging to upright in the chain's default
duration and knots, |u| <= ``--torque-limit`` N*m, the default mesh tolerance unless
``--mesh-tolerance``). Prints one row per parameter set (success, cost, solve time, paths run:
starts and restarts, worst segment error of the knots integrated independently, whether it
meets the tolerance) and the counts. Whether the failures are infeasible problems or strategy
misses is not known from this alone: rerun a failing row with a larger limit.
``--no-retry-at-limits``: the retry round (no start completed) without its paths solved at
the effort limits from the seed on (``Strategy.retry_at_limits``), for comparison.

    python benchmarks/parameters.py --links 2 --cases 6
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from drake_acrobot import AcrobotParams
from drake_acrobot.params import DEFAULT_MESH_TOLERANCE
from drake_acrobot.swingup import Strategy, SwingUpProblem, plan_swingup


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--links", type=int, default=2)
    parser.add_argument("--cases", type=int, default=6)
    parser.add_argument("--masses", type=float, nargs=2, default=[0.5, 2.0])
    parser.add_argument("--lengths", type=float, nargs=2, default=[0.5, 1.5])
    parser.add_argument("--torque-limit", type=float, default=10.0)
    parser.add_argument("--solver", default="snopt")
    parser.add_argument("--seed", type=int, default=42)
    parser.add_argument("--mesh-tolerance", type=lambda v: None if v == "none" else float(v),
                        default=DEFAULT_MESH_TOLERANCE, help="rad, rad/s, or 'none'")
    parser.add_argument("--no-retry-at-limits", action="store_true")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    print(f"{'masses kg':>14} {'lengths m':>14} | {'ok':>5} {'cost':>8} {'s':>6} {'paths':>6} "
          f"{'worst':>8} {'meets':>5}")
    solved = accurate = 0
    strategy = Strategy(mesh_tolerance=args.mesh_tolerance,
                        retry_at_limits=not args.no_retry_at_limits)
    for _ in range(args.cases):
        p = AcrobotParams(masses=rng.uniform(*args.masses, args.links).round(2).tolist(),
                          lengths=rng.uniform(*args.lengths, args.links).round(2).tolist(),
                          torque_limit=args.torque_limit)
        plan = plan_swingup(SwingUpProblem(p), solver=args.solver, strategy=strategy)
        starts = len({s.start for s in plan.stages if s.start is not None})
        solved += plan.success
        accurate += bool(plan.success and plan.knots_meet_tolerance)
        print(f"{str(p.masses):>14} {str(p.lengths):>14} | {str(plan.success):>5} "
              f"{plan.cost:>8.2f} {plan.solve_time_s:>6.2f} {starts:>6} "
              f"{plan.knot_integration_error:>8.2g} "
              f"{str(plan.knots_meet_tolerance) if plan.success else '-':>5}",
              flush=True)
    print(f"# solved {solved}/{args.cases}; knots within {args.mesh_tolerance} rad: "
          f"{accurate}/{args.cases}")
    return 0


if __name__ == "__main__":
    start = time.perf_counter()
    code = main()
    print(f"# total {time.perf_counter() - start:.0f} s")
    raise SystemExit(code)
