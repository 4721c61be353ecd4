"""Goal search: a row of the quality table planned to every goal whose elbows end -1, 0 or +1
revolutions round (``plan_cheapest_goal``), each the same upright pose for continuous joints.

For each row and goal: the plan's duration and effort, its accurate cost (re-solved on the
fine grid as ``quality.py`` does, to the same goal), the fine grid's worst segment error,
whether the plan's own knots meet their tolerance, and the wall time; then the cheapest
goal's accurate cost over the best known of the note's goal (``q2..qn = 0``: the stored
reference of ``benchmarks/reference/``, else this run's own plan to it). A ratio below 1 is
what the search gains by the goal alone.

    python benchmarks/goal_search.py --row 2-link 4 --row 2-link 6 --row 3-link 4
    python benchmarks/goal_search.py --row random 9 --turns -1 0 1
    python benchmarks/goal_search.py --row 2-link 4 --turns -1 --strategy DEEP
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from quality import (  # noqa: E402
    ACCURATE,
    DEEP,
    accurate_cost,
    best_known,
    problem_named,
    strategy_from,
)

from drake_acrobot.swingup import (  # noqa: E402
    DEFAULT_STRATEGY,
    GOAL_SEARCH_TURNS,
    goal_choices,
    goal_label,
    plan_swingup,
)

HEADER = (f"{'row':<44} {'goal':<22} | {'T s':>5} {'effort':>8} {'accurate':>9} "
          f"{'acc err':>8} {'knots ok':>8} {'wall s':>7}")


def plan_row(problem, turns, strategy=DEFAULT_STRATEGY) -> list[tuple]:
    """Every goal's (problem, plan, accurate cost, its worst segment error, wall s)."""
    rows = []
    for goal in goal_choices(problem, turns):
        begin = time.perf_counter()
        plan = plan_swingup(goal, strategy=strategy)
        wall = time.perf_counter() - begin
        cost, err = accurate_cost(plan.problem, plan) if plan.success else (math.nan, math.nan)
        rows.append((goal, plan, cost, err, wall))
    return rows


def scored(rows, known: float) -> tuple[str, float]:
    """(the cheapest accurate goal's label, its cost over ``known``); nan where none is
    accurate or nothing is known."""
    accurate = [(cost, goal) for goal, _, cost, err, _ in rows
                if math.isfinite(cost) and err <= ACCURATE]
    if not accurate or not math.isfinite(known):
        return "-", math.nan
    cost, goal = min(accurate, key=lambda entry: entry[0])
    return goal_label(goal), cost / known


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--row", nargs="+", action="append", metavar="WORD", required=True,
                        help="a row of quality.py (its random acrobots of seed 7), e.g. "
                             "--row 2-link 4, --row random 9; repeat for more rows")
    parser.add_argument("--turns", nargs="+", type=int, default=list(GOAL_SEARCH_TURNS),
                        help="each elbow's revolutions to try (default -1 0 1)")
    parser.add_argument("--strategy", default="DEFAULT_STRATEGY",
                        help="the Strategy to plan every goal with, a Python expression over "
                             "drake_acrobot.strategy's names (e.g. QUICK, Strategy(hops=20)) "
                             "or DEEP, quality.py's reference search (default: the default)")
    args = parser.parse_args(argv)
    try:
        strategy = DEEP if args.strategy == "DEEP" else strategy_from(args.strategy)
    except Exception as error:  # a benchmark's own input: say what it was
        parser.error(f"--strategy: {error}")
    try:
        named = [problem_named(words, 7) for words in args.row]
    except ValueError as error:
        parser.error(f"--row: {error}")
    print(HEADER, flush=True)
    for name, problem in named:
        rows = plan_row(problem, args.turns, strategy)
        for goal, plan, cost, err, wall in rows:
            effort, T = (plan.effort, plan.duration_s) if plan.success else (math.nan, math.nan)
            print(f"{name:<44} {goal_label(goal):<22} | {T:5.2f} {effort:8.3f} {cost:9.3f} "
                  f"{err:8.1e} {str(plan.knots_meet_tolerance):>8} {wall:7.1f}", flush=True)
        home = [cost for goal, _, cost, err, _ in rows
                if not any(goal.goal_turns) and err <= ACCURATE]
        known = min([best_known(problem, name, {}), *home],
                    key=lambda c: c if math.isfinite(c) else math.inf)
        label, ratio = scored(rows, known)
        print(f"# {name}: cheapest goal {label}, {ratio:.3f} x the note's goal's best known "
              f"({known:.3f}); all goals {sum(r[4] for r in rows):.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
