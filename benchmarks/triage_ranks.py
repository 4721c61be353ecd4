"""Triage ranks: how early the start a plan descends from looks like the winner.

For each ``--problem`` (as in ``seed_spread.py``), one plan by ``--strategy`` (default: the
package's). Its chosen optimum descends from one start's path (its lineage: the label before
any retiming or hop). For every stage of the first round's paths (the Seed on 11 knots, each
Refine on a finer grid, ...), the script ranks the paths of the lineage's effort-limit
continuation that solved that stage by their cost there, and prints where the lineage's own
path stands, with how many there were. A stage where the lineage always ranks near the top
is one after which the dearer paths could stop (``Strategy.triage``) without losing the plan.

    python benchmarks/triage_ranks.py --problem 2-link 4
    python benchmarks/triage_ranks.py --problem 3-link 4 --problem chain chain_4link

Only the first round's paths are ranked (a retry round's are listed with them where a row
needs one: its winner then says "(retry)").
"""

from __future__ import annotations

import argparse
import time
from collections import OrderedDict

from quality import strategy_and_rows

from drake_acrobot.strategy import lineage
from drake_acrobot.swingup import plan_swingup


def continuation_of(label: str) -> str:
    """The effort-limit continuation a first-round path's label names ("none": from no
    limit, the first)."""
    for name in ("limits x2", "limits x3"):
        if name in label:
            return name
    return "none"


def first_round_paths(reports) -> OrderedDict:
    """Each start path's solver reports in order (no retimings, hops or mesh summaries)."""
    paths: OrderedDict = OrderedDict()
    for r in reports:
        if r.start is None or r.within_tolerance is not None or lineage(r.start) != r.start:
            continue
        paths.setdefault(r.start, []).append(r)
    return paths


def ranks(paths: OrderedDict, origin: str) -> list[tuple[str, int, int]]:
    """(stage and grid, the origin's rank among its continuation's paths that solved that
    stage, how many did) for every stage position of the origin's path."""
    group = continuation_of(origin)
    mine = [(k, v) for k, v in paths.items() if continuation_of(k) == group]
    out = []
    for pos, report in enumerate(paths.get(origin, [])):
        solved = sorted((v[pos].cost, n, k) for n, (k, v) in enumerate(mine)
                        if len(v) > pos and v[pos].success)
        place = next((i + 1 for i, (_, _, k) in enumerate(solved) if k == origin), 0)
        out.append((f"{report.stage} {report.knots}", place, len(solved)))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problem", nargs="+", action="append",
                        help="2-link|3-link [4|6|free] | random K | chain NAME (repeatable)")
    parser.add_argument("--strategy", default=None, help="a Strategy expression")
    parser.add_argument("--random-seed", type=int, default=7, help="quality.py's acrobots")
    args = parser.parse_args(argv)
    strategy, rows = strategy_and_rows(parser, args, ["2-link", "4"])
    for name, problem in rows:
        begin = time.perf_counter()
        plan = plan_swingup(problem, strategy=strategy)
        wall = time.perf_counter() - begin
        chosen = next((o["found_by"] for o in plan.optima if o.get("chosen")), None)
        if chosen is None:
            print(f"{name}: no plan ({plan.status}), {wall:.1f} s")
            continue
        origin = lineage(chosen)
        print(f"{name}: plan {plan.effort:.3f} in {wall:.1f} s, from {chosen}")
        print("  " + " | ".join(f"{stage}: {place}/{of}" for stage, place, of
                                in ranks(first_round_paths(plan.stages), origin)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
