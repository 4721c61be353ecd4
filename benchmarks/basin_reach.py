"""Basin reach: from which grid a path started at a stored best-known optimum comes back to it.

For each ``--problem`` with stored best-known knots (``benchmarks/reference/``), the knots are
resampled onto each grid of ``--grids`` (default: the strategy's knot schedule, seed grid
first, up to the problem's knots) and run through what a search path runs from there: a
Refine on that grid and on every finer grid of the schedule, at the chain's own effort limits,
then the ranking mesh. Where the path ends (its accurate cost, re-solved on the fine grid as
``quality.py`` does) says whether the grid holds the optimum's basin: from a grid on which even
the optimum's own knots land elsewhere, a start's path reaches it only by what comes later (a
finer grid's solve, the local search's retimings on the problem's grid), however close it
starts.

    python benchmarks/basin_reach.py --problem 3-link 4 --problem chain chain_4link
    python benchmarks/basin_reach.py --problem random 9 --grids 11 21
    python benchmarks/basin_reach.py --problem random 12 --grids 49 --save D   # then, if cheaper:
    python benchmarks/store_reference.py --problem random 12 --knots D/random_12_from_49.csv \
        --found-by "basin_reach.py from the stored knots on 49" --replace

``--save D`` writes every path's last knots as ``D/<reference>_from_<grid>.csv`` (the columns
of a plan's ``trajectory.csv``); ``D`` must be new or empty.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
from quality import (
    ACCURATE,
    accurate,
    known_cost,
    reference_path,
    stored_knots,
    strategy_and_rows,
)

from drake_acrobot.results import state_header, write_csv
from drake_acrobot.solvers import available_solvers, resolve_solver
from drake_acrobot.stages import Refine
from drake_acrobot.strategy import Strategy, knot_schedule, run_path

HOLDS = 0.01
"""A path holds the basin if its accurate cost is within this (relative) of the best known;
one more than this cheaper found a cheaper optimum ("cheaper": worth storing)."""


def resampled(t: np.ndarray, x: np.ndarray, u: np.ndarray, knots: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, x, u) on ``knots`` uniform knots over the same duration, each column linearly
    interpolated (what a coarse grid can hold of the optimum)."""
    grid = np.linspace(t[0], t[-1], knots)

    def column(a: np.ndarray) -> np.ndarray:
        return np.column_stack([np.interp(grid, t, a[:, j]) for j in range(a.shape[1])])

    return grid, column(x), column(u)


def reach_stages(strategy: Strategy, problem, grid: int) -> tuple:
    """The stages from ``grid`` on: a Refine on it and on every finer grid of the strategy's
    knot schedule to the problem's knots, at the chain's own limits, then the ranking mesh."""
    finer = [k for k in knot_schedule(strategy.seed_knots, problem.knots) if k > grid]
    return (*(Refine(k, None, None, strategy.tolerance, 1.0) for k in [grid, *finer]),
            *strategy.rank_path())


def default_grids(strategy: Strategy, problem) -> list[int]:
    """The strategy's knot schedule: the seed grid, each finer one, the problem's."""
    return knot_schedule(strategy.seed_knots, problem.knots)


def verdict(success: bool, cost: float, worst: float, best: float) -> str:
    """What a path from the stored knots says of the grid it started on: "fails" (a solve
    failed), "unscored" (no accurate best known to compare), "leaves" (dearer than it by more
    than ``HOLDS``, or its knots not accurate), "cheaper" (cheaper by more than ``HOLDS``: a
    new best known), else "holds"."""
    if not success:
        return "fails"
    if not math.isfinite(best):
        return "unscored"
    if worst > ACCURATE or not cost <= best * (1 + HOLDS):
        return "leaves"
    return "cheaper" if cost < best * (1 - HOLDS) else "holds"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problem", nargs="+", action="append",
                        help="2-link|3-link [4|6] | random K | chain NAME (repeatable)")
    parser.add_argument("--grids", nargs="+", type=int, default=None,
                        help="knots of the grids to start from (default: the knot schedule)")
    parser.add_argument("--strategy", default=None, help="a Strategy expression")
    parser.add_argument("--random-seed", type=int, default=7, help="quality.py's acrobots")
    parser.add_argument("--save", type=Path, default=None,
                        help="write each path's last knots here (a new or empty folder)")
    args = parser.parse_args(argv)
    strategy, rows = strategy_and_rows(parser, args, ["3-link", "4"])
    if args.grids is not None and min(args.grids) < 3:
        parser.error("--grids: every grid needs at least 3 knots")
    if args.save is not None:
        if args.save.exists() and (not args.save.is_dir() or any(args.save.iterdir())):
            parser.error(f"--save {args.save}: not a new or empty folder (nothing is overwritten)")
        args.save.mkdir(parents=True, exist_ok=True)
    print(f"{'problem':44} {'grid':>4} | {'ranked':>9} {'accurate':>9} {'acc err':>8} "
          f"{'ratio':>6} {'wall s':>6} | basin")
    for name, problem in rows:
        knots = stored_knots(problem, name) if problem.duration is not None else None
        if knots is None:
            print(f"{name:44} no stored best known (a fixed-duration row of benchmarks/reference/)")
            continue
        best = known_cost(problem, knots)
        refiner = strategy.refiner_for(problem, available_solvers(), resolve_solver("auto"))
        for grid in args.grids or default_grids(strategy, problem):
            if grid > problem.knots:
                print(f"{name:44} {grid:4d} | finer than the problem's {problem.knots} knots")
                continue
            begin = time.perf_counter()
            reports = run_path(problem, (resampled(*knots, grid), None, "stored"),
                               reach_stages(strategy, problem, grid), strategy, refiner)
            cost, worst = (accurate(problem, *reports[-1].samples) if reports[-1].success
                           else (math.nan, math.inf))
            wall = time.perf_counter() - begin
            ratio = cost / best if math.isfinite(best) else math.nan
            where = verdict(reports[-1].success, cost, worst, best)
            print(f"{name:44} {grid:4d} | {reports[-1].cost:9.3f} {cost:9.3f} {worst:8.1e} "
                  f"{ratio:6.3f} {wall:6.1f} | {where}", flush=True)
            if args.save is not None and reports[-1].success:
                t, x, u = reports[-1].samples
                p = problem.params
                write_csv(args.save / f"{reference_path(name).stem}_from_{grid}.csv",
                          state_header(p.n_links, p.actuated_joints), [t, x, u])
        print(f"# {name}: best known {best:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
