"""Seed spread: how much a strategy's plan depends on the draw of its perturbed starts.

Every perturbed start's guess is a random draw (``Strategy.seed``); the plan the search ends
in can depend on which draws it gets, so one seed's plan says little about a strategy. For
one problem, in one run, each strategy variant (``--variant`` NAME=EXPR, EXPR a ``Strategy``
expression; ``default`` first unless ``--no-default``) plans with every ``--seeds`` seed.
Per plan: its accurate cost (re-solved on a grid 8 times finer, every segment within 1e-3:
``quality.accurate_cost``), wall time, its search's IPOPT iterations (``its``: the work, which
the machine's load does not blur) and the start that found it; per variant: the median,
best and worst accurate cost, their ratios to the best known (the cheapest of the stored
reference, ``benchmarks/reference/``, ``--best`` and the runs' own), how many seeds land
within 1 % of it, and the median wall time.

    python benchmarks/seed_spread.py --problem 3-link 4 --seeds 0 1 2 3
    python benchmarks/seed_spread.py --problem chain chain_4link --seeds 0 1 2 3 \\
        --variant rank16="Strategy(rank_candidates=16)"
    python benchmarks/seed_spread.py --problem random 9 --best 183.452

Seed 0 is the package's default; the others are the same strategy drawing other
perturbations (the pumping starts, the straight line and the windings do not depend on it).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from dataclasses import replace

from quality import ACCURATE, accurate_cost, cheapest_known, problem_named, strategy_from

from drake_acrobot.strategy import DEFAULT_STRATEGY, Strategy
from drake_acrobot.swingup import plan_swingup


def variant(text: str) -> tuple[str, Strategy]:
    """``NAME=EXPR`` -> (NAME, the strategy EXPR evaluates to, over drake_acrobot.strategy)."""
    name, sep, expr = text.partition("=")
    if not sep:
        raise SystemExit(f"seed_spread.py: error: --variant wants NAME=EXPR, got {text!r}")
    try:
        return name, strategy_from(expr)
    except ValueError as error:
        raise SystemExit(f"seed_spread.py: error: {error}") from None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problem", nargs="+", default=["3-link", "4"],
                        help="2-link|3-link [4|6|free] | random K | chain NAME")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    parser.add_argument("--variant", action="append", default=[],
                        help="NAME=EXPR, a Strategy expression (repeatable)")
    parser.add_argument("--no-default", action="store_true",
                        help="only the variants (the default's costs are known)")
    parser.add_argument("--random-seed", type=int, default=7, help="quality.py's acrobots")
    parser.add_argument("--best", type=float, default=math.nan,
                        help="the best accurate cost known from elsewhere (e.g. a random "
                        "acrobot's deep reference in docs/benchmarks.md), N^2 m^2 s")
    args = parser.parse_args(argv)
    try:
        name, problem = problem_named(args.problem, args.random_seed)
    except ValueError as error:
        parser.error(str(error))
    variants = [*([] if args.no_default else [("default", DEFAULT_STRATEGY)]),
                *(variant(v) for v in args.variant)]
    print(f"# {name}: {problem.knots} knots; seeds {args.seeds}")
    print(f"{'variant':<12} {'seed':>4} | {'effort':>8} {'acc':>8} {'acc err':>7} "
          f"{'wall s':>6} {'its':>6} | found by")
    runs: dict[str, list[tuple[float, float]]] = {}
    for label, base in variants:
        for seed in args.seeds:
            begin = time.perf_counter()
            plan = plan_swingup(problem, strategy=replace(base, seed=seed))
            wall = time.perf_counter() - begin
            acc, err = accurate_cost(problem, plan) if plan.success else (math.nan, math.nan)
            found = next((o["found_by"] for o in plan.optima if o["chosen"]), plan.status[:60])
            runs.setdefault(label, []).append((acc if err <= ACCURATE else math.nan, wall))
            print(f"{label:<12} {seed:>4} | {plan.effort:>8.3f} {acc:>8.3f} {err:>7.1e} "
                  f"{wall:>6.1f} {plan.work['ipopt_iterations']:>6} | {found}", flush=True)
    best = cheapest_known(problem, name, args.best, [c for rows in runs.values() for c, _ in rows])
    if not math.isfinite(best):
        print("# no accurate plan: nothing to compare")
        return 0
    print(f"# best known {best:.3f}")
    for label, rows in runs.items():
        finite = [c for c, _ in rows if math.isfinite(c)]
        wall = statistics.median(w for _, w in rows)
        if not finite:
            print(f"# {label}: no accurate plan; median wall {wall:.1f} s")
            continue
        within = sum(c <= 1.01 * best for c in finite)
        print(f"# {label}: median {statistics.median(finite):.3f} "
              f"(ratio {statistics.median(finite) / best:.3f}), best {min(finite):.3f} "
              f"({min(finite) / best:.3f}), worst {max(finite):.3f} ({max(finite) / best:.3f}); "
              f"within 1 %: {within}/{len(rows)}; median wall {wall:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
