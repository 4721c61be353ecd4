"""Store a row's best-known knots in ``benchmarks/reference/``, so that every later run of
``quality.py`` (also ``--no-deep``), ``seed_spread.py`` and ``budget.py`` re-solves them and
scores the package against them, instead of against a number in the docs.

The plan of ``plan_swingup`` with the strategy given (the default with ``--strategy-seed``
drawing other perturbations, or any ``--strategy`` expression), or the knots of a plan's
``trajectory.csv`` (``--knots``: what ``drake-acrobot swingup --out`` writes, or a run of
another commit), is re-solved on the fine grid of ``quality.accurate`` (8 times the
segments, 16 where 8 miss); only if every segment there lands within 1e-3 of the next knot
are every 8th (or 16th) of its knots written, with a header naming the row, the cost, the
accuracy and what found it, on the plan's own knots (more than the row's where its search
planned on finer ones, as random 5's on 193). An existing file is kept unless ``--replace``
is given and the new optimum is cheaper.

    python benchmarks/store_reference.py --problem random 20 --strategy-seed 3
    python benchmarks/store_reference.py --problem random 9 --strategy-seed 3
    python benchmarks/store_reference.py --problem chain chain_4link --knots D/trajectory.csv \
        --found-by "the deep search of commit dca658e"
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from quality import (
    ACCURATE,
    accurate_knots,
    problem_named,
    reference_path,
    stored_cost,
    strategy_from,
)

from drake_acrobot.results import state_header
from drake_acrobot.strategy import DEFAULT_STRATEGY
from drake_acrobot.swingup import plan_swingup


def header(name: str, problem, cost: float, worst: float, knots: int, step: int, found: str,
           how: str) -> list[str]:
    """The reference file's comment lines (``# row:`` is what ``quality.stored_row`` reads)."""
    p = problem.params
    limits = " / ".join("none" if x is None else f"{x:g}" for x in p.torque_limit or (None,))
    return [f"row: {name}",
            f"{p.n_links}-link chain, masses {p.masses} kg, lengths {p.lengths} m, "
            f"|u| <= {limits} N*m, {problem.duration:g} s: knots of the best accurate "
            f"optimum known",
            f"(effort {cost:.3f} on {knots} knots, every segment within {worst:.2g}), every "
            f"{step}th knot; found by {how}"
            f"{f' ({found})' if found else ''}.",
            "Written by benchmarks/store_reference.py. Units: s, rad, rad/s, N*m.",
            ",".join(state_header(p.n_links, p.actuated_joints))]


def plan_knots(args, problem, parser, name: str):
    """(t, x, u, what found them, how) of the plan of the strategy the arguments name."""
    try:
        base = DEFAULT_STRATEGY if args.strategy is None else strategy_from(args.strategy)
    except ValueError as error:
        parser.error(str(error))
    begin = time.perf_counter()
    plan = plan_swingup(problem, strategy=replace(base, seed=args.strategy_seed))
    print(f"# {name}: plan {plan.effort:.3f} in {time.perf_counter() - begin:.1f} s")
    if not plan.success:
        print(f"# no plan ({plan.status[:80]}); nothing stored", file=sys.stderr)
        raise SystemExit(1)
    found = next((o["found_by"] for o in plan.optima if o["chosen"]), "?")
    how = ("the default strategy" if args.strategy is None else args.strategy) + (
        f" with seed {args.strategy_seed}")
    return plan.t, plan.x, plan.u, found, how


def read_knots(path: Path, problem, parser) -> tuple:
    """(t, x, u) of a plan's ``trajectory.csv``: its duration the problem's."""
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError) as error:
        parser.error(f"--knots {path}: {error}")
    p = problem.params
    nx, nu = 2 * p.n_links, len(p.actuated_joints)
    if data.shape[0] < problem.knots or data.shape[1] != 1 + nx + nu:
        parser.error(f"--knots {path}: {data.shape[0]} knots of {data.shape[1]} columns, not "
                     f"{problem.knots} or more of t, {nx} states and {nu} inputs (the row's)")
    if abs(data[-1, 0] - problem.duration) > 1e-6 * problem.duration:
        parser.error(f"--knots {path}: ends at {data[-1, 0]:g} s, not at {problem.duration:g} s")
    return data[:, 0], data[:, 1:1 + nx], data[:, 1 + nx:]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problem", nargs="+", required=True,
                        help="2-link|3-link [4|6] | random K | chain NAME (a fixed duration)")
    parser.add_argument("--random-seed", type=int, default=7, help="quality.py's acrobots")
    parser.add_argument("--strategy-seed", type=int, default=0,
                        help="Strategy.seed: the default strategy drawing other perturbations")
    parser.add_argument("--strategy", help="a Strategy expression instead of the default")
    parser.add_argument("--knots", type=Path,
                        help="a plan's trajectory.csv (t, states, inputs) instead of planning")
    parser.add_argument("--found-by", default="a plan's knots",
                        help="with --knots: what found them, for the file's header")
    parser.add_argument("--replace", action="store_true",
                        help="replace a stored reference if the new optimum is cheaper")
    args = parser.parse_args(argv)
    try:
        name, problem = problem_named(args.problem, args.random_seed)
    except ValueError as error:
        parser.error(str(error))
    if problem.duration is None:
        parser.error("a free duration's best known is its chain's at the longest fixed "
                     "duration (quality.best_known): store that row instead")
    path = reference_path(name)
    if path.exists() and not args.replace:
        parser.error(f"{path} exists (--replace replaces it if the new optimum is cheaper)")
    if args.knots is not None:
        t, x, u, found, how = *read_knots(args.knots, problem, parser), "", args.found_by
    else:
        t, x, u, found, how = plan_knots(args, problem, parser, name)
    cost, worst, fine = accurate_knots(problem, t, x, u)
    print(f"# {name}: accurate {cost:.3f}, worst segment {worst:.2g} on the fine grid")
    if fine is None or not worst <= ACCURATE:
        print(f"# the fine re-solve misses {ACCURATE:g}: nothing stored", file=sys.stderr)
        return 1
    old = stored_cost(problem, name) if path.exists() else math.nan
    if not cost < old and math.isfinite(old):
        print(f"# {path} holds {old:.3f}, no dearer than {cost:.3f}: kept", file=sys.stderr)
        return 1
    knots = len(t)  # the plan's own: more than the problem's where its search needed them
    t, x, u = fine
    step = (len(t) - 1) // (knots - 1)
    rows = np.column_stack([t, x, u])[::step]
    if step * (knots - 1) != len(t) - 1 or len(rows) != knots:
        raise AssertionError("the fine grid is not a refinement of the plan's")
    np.savetxt(path, rows, delimiter=",", fmt="%.10g", comments="# ",
               header="\n".join(header(name, problem, cost, worst, len(t), step, found, how)))
    check = stored_cost(problem, name)
    print(f"# wrote {path} ({len(rows)} knots); it re-solves to {check:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
