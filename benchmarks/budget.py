"""Time budget: the default plan against the same search given a time budget.

For one problem, in one run: ``plan_swingup`` with the default strategy (budget 0) and with
``Strategy(budget_s=S)`` for every ``--budgets`` S: rounds of new starts and hops from the
cheapest after the default search, until S seconds have passed. Each plan's accurate cost
(re-solved on a grid 8 times finer, every segment within 1e-3: ``quality.accurate_cost``),
its wall time, the rounds it ran and the start that found it. The ratio is against the
cheapest of: ``--best`` (a best-known accurate cost from docs/benchmarks.md), the stored
best-known knots (``benchmarks/reference/``, re-solved alike) and the runs' own accurate
costs.

    python benchmarks/budget.py --problem 3-link --budgets 240
    python benchmarks/budget.py --problem random 9 --budgets 60 --best 183.452
    python benchmarks/budget.py --problem chain chain_4link --budgets 480 --best 68.696

Which plan a budget ends in depends on how many rounds fit in it: on the machine and its
load (these figures are one run each on the shared 2-core machine).
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

from quality import ACCURATE, accurate_cost, cheapest_known, problem_named

from drake_acrobot.strategy import DEFAULT_STRATEGY
from drake_acrobot.swingup import plan_swingup


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problem", nargs="+", default=["3-link"],
                        help="2-link|3-link [4|6|free] | random K | chain NAME")
    parser.add_argument("--budgets", type=float, nargs="+", default=[240.0],
                        help="time budgets, s (the default plan, budget 0, runs first)")
    parser.add_argument("--best", type=float, help="a best-known accurate cost to compare with")
    parser.add_argument("--seed", type=int, default=7, help="quality.py's random acrobots")
    args = parser.parse_args(argv)
    try:
        name, problem = problem_named(args.problem, args.seed)
    except ValueError as error:
        parser.error(str(error))
    print(f"# {name}: {problem.knots} knots, T = {problem.duration} s")
    print(f"{'budget s':>8} | {'effort':>8} {'acc':>8} {'acc err':>7} {'wall s':>6} "
          f"{'rounds':>6} | found by")
    rows = []
    for budget in [0.0, *args.budgets]:
        strategy = replace(DEFAULT_STRATEGY, budget_s=budget or None)
        lines: list[str] = []
        begin = time.perf_counter()
        plan = plan_swingup(problem, strategy=strategy, progress=lines.append)
        wall = time.perf_counter() - begin
        rounds = sum(line.startswith("time budget: round") for line in lines)
        acc, err = accurate_cost(problem, plan) if plan.success else (math.nan, math.nan)
        found = next((o["found_by"] for o in plan.optima if o["chosen"]), plan.status[:60])
        rows.append((budget, acc if err <= ACCURATE else math.nan))
        print(f"{budget:>8g} | {plan.effort:>8.3f} {acc:>8.3f} {err:>7.1e} {wall:>6.1f} "
              f"{rounds:>6} | {found}", flush=True)
    best = cheapest_known(problem, name, args.best, [c for _, c in rows])
    if math.isfinite(best):
        print(f"# best known {best:.3f}: " + ", ".join(
            f"budget {b:g} s ratio {c / best:.3f}" for b, c in rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
