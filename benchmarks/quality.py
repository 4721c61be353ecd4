"""Quality: the package's default plans against a deep reference search of our own.

For each problem, in one run:

* the default plan (``plan_swingup`` with the default strategy): its effort, the exact
  integral of u^T u over its knots' first-order-hold input (what ``trajectory.csv`` gives),
  its worst segment error, its wall time and its search's IPOPT iterations (``its``,
  ``SwingUpResult.work``: the work, which the machine's load does not blur);
* the deep reference: ``plan_swingup`` with ``DEEP`` (48 starts, every promising optimum
  ranked, up to four rounds of local search from four optima, 80 basin hops from the
  cheapest, up to six polished);
* both plans' *accurate* costs: each one re-solved on a fine uniform grid (8 times the
  segments, 16 where 8 miss, warm-started, IPOPT), whose every segment integrated on its own
  lands within 1e-3 of the next knot (the column ``acc err``; an accurate optimum of the same
  basin).

The reference cost is the cheapest accurate cost of the two and, where
``benchmarks/reference/<problem>.csv`` (:func:`reference_path`; ``random_9.csv`` for random
acrobot 9, its ``# row:`` line naming the whole row, so that another ``--seed``'s acrobot 9
is not scored against it) holds the knots of a cheaper optimum found once by a longer search
(e.g. the 3-link's, by basin hopping; ``store_reference.py`` writes them), that one re-solved
the same way (the column ``known``; for a free duration of 2-6 s, also the best known of
the same chain at a fixed 6 s in the same run, since a plan of it is a plan of the free
problem): the best known. The ratio is the default plan's accurate cost over it, and
"within" says whether it is within 1 % and the plan's own knots meet their tolerance (every
segment within ``Strategy.mesh_tolerance``, 0.01, of the next knot: the issue asks both of a
plan; "NO (knots)" where the ratio is within but the knots miss, since the accurate re-solve
may then have moved to an optimum the plan itself is not). With ``--no-deep`` a row with no
stored knots would be scored against its own plan: it says "no reference" and is not
counted.

Problems: the note's 2-link acrobot at 4 s and 6 s and with a free duration of 2-6 s, the
same three for the 3-link (``--links 3``), longer point-mass chains at 4 s (``--links N``),
the note's chain at 4 s with tighter effort limits (``--torque-limits 5 6 7``: rows
``2-link 4 s |u|<=5`` ..., which the issue found the package could not plan at all),
``--random`` other 2-link acrobots (seeded masses 0.5-2 kg, lengths 0.5-1.5 m, torque limits
6-15 N*m, their default duration and knots), and
``--chains``: the other chains of ``benchmarks/chains.py`` at the package's defaults (Drake's
own acrobot with its URDF read back and an 8 N*m elbow, the DFKI acrobot, the 4- and 5-link
point-mass chains).

    python benchmarks/quality.py --random 20 --only random   # about 100 minutes on 2 cores
    python benchmarks/quality.py --random 20 --only random --rows 9 12   # two of them
    python benchmarks/quality.py --only default --links 3
    python benchmarks/quality.py --only limits --torque-limits 5 6 7
    python benchmarks/quality.py --only default --links 3 --no-deep   # stored references only
    python benchmarks/quality.py --only chains --chains drake_acrobot dfki_acrobot chain_4link
    python benchmarks/quality.py --random 20 --no-deep --strategy 'Strategy(direct_starts=24)'
"""

from __future__ import annotations

import argparse
import math
import re
import statistics
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from drake_acrobot import AcrobotParams, default_params
from drake_acrobot import strategy as strategies
from drake_acrobot.accuracy import effort_integral, knot_integration_errors
from drake_acrobot.chains import reference_chain
from drake_acrobot.solvers import solve_program
from drake_acrobot.strategy import DEFAULT_STRATEGY, Strategy
from drake_acrobot.swingup import SwingUpProblem, plan_swingup
from drake_acrobot.transcription import HermiteSimpson, hermite_trajectories

DEEP = Strategy(seed_starts=48, rank_candidates=12, local_rounds=4, local_optima=4,
                hops=80, polish_candidates=6)
FINE = 8  # the fine grid's segments per segment of the problem's
ACCURATE = 1e-3  # rad, rad/s: a fine-grid plan whose every segment lands within this
STEPPED_ITERATIONS = 5000  # IPOPT's cap per grid of the stepped re-solve (accurate_knots)


def accurate_cost(problem, plan) -> tuple[float, float]:
    """(effort, worst segment error) of ``plan`` re-solved on the fine grid, its duration
    fixed at the plan's."""
    return accurate(problem, plan.t, plan.x, plan.u)


REFERENCE = Path(__file__).parent / "reference"


def reference_path(name: str) -> Path:
    """The stored best-known knots of row ``name``: ``benchmarks/reference/<stem>.csv``, the
    stem the row's name with ``_`` for spaces and signs (``2-link_4_s_u_5`` for
    ``2-link 4 s |u|<=5``), a random acrobot's its name up to its
    parameters (``random_9``; its header's ``# row:`` line names the whole row)."""
    stem = name.split(" m=")[0] if name.startswith("random ") else name
    return REFERENCE / (re.sub(r"[^\w.-]+", "_", stem) + ".csv")


def stored_row(path: Path) -> str | None:
    """The row a stored reference names in its ``# row: NAME`` header line (None if none)."""
    with path.open() as lines:
        for line in lines:
            if not line.startswith("#"):
                return None
            if line.startswith("# row: "):
                return line[len("# row: "):].strip()
    return None


def stored_knots(problem, name: str) -> tuple | None:
    """(t, x, u) of the stored best-known knots of ``name``, their times scaled to the
    problem's duration exactly; None if none are stored or they are of another row (e.g. a
    random acrobot of another ``--seed``)."""
    path = reference_path(name)
    if not path.exists():
        return None
    row = stored_row(path)
    if row is not None and row != name:
        return None
    data = np.loadtxt(path, delimiter=",")
    n = problem.params.n_links
    t = data[:, 0] * (problem.duration / data[-1, 0])
    return t, data[:, 1:2 * n + 1], data[:, 2 * n + 1:]


def stored_cost(problem, name: str) -> float:
    """The accurate cost of the stored best-known knots of ``name`` (nan if none are stored,
    they are of another row, or they do not re-solve accurately)."""
    return known_cost(problem, stored_knots(problem, name))


def known_cost(problem, knots: tuple | None) -> float:
    """The accurate cost of the knots (t, x, u) (nan if None or they do not re-solve
    accurately): what :func:`stored_cost` scores, for a caller that holds the knots."""
    if knots is None:
        return float("nan")
    cost, worst = accurate(problem, *knots)
    return cost if worst <= ACCURATE else float("nan")


def accurate(problem, t, x, u) -> tuple[float, float]:
    """(effort, worst segment error) of the knots (t, x, u) re-solved on a fine grid of
    ``FINE`` segments per segment, the duration fixed at ``t[-1]``; where that misses
    ``ACCURATE``, on one twice as fine (a fast elbow turn may need it)."""
    return accurate_knots(problem, t, x, u)[:2]


def accurate_knots(problem, t, x, u) -> tuple[float, float, tuple | None]:
    """:func:`accurate`, and the fine grid's knots (t, x, u) it measured (None if its
    re-solve failed). Where both miss, the fine grid is reached in steps instead, twice the
    segments at a time, each warm-started from the last (measured: random acrobot 12's
    shoulder-round optimum of 129.90 on 97 knots, whose direct re-solves on 769 and 1537
    knots fail, re-solves through 193 and 385 to 126.747, every segment within 1.3e-4)."""
    best = _resolved(problem, t, x, u, FINE)
    if best[1] > ACCURATE:
        best = min(best, _resolved(problem, t, x, u, 2 * FINE), key=lambda r: r[1])
    if best[1] > ACCURATE:
        best = min(best, _stepped(problem, t, x, u, FINE), key=lambda r: r[1])
    return best


def _stepped(problem, t, x, u, fine: int) -> tuple[float, float, tuple | None]:
    """The re-solve of :func:`_resolved` on ``fine`` times the segments, through every
    doubling of them on the way (``fine`` a power of two), each capped at
    ``STEPPED_ITERATIONS``."""
    factor = 2
    while factor <= fine:
        out = _resolved(problem, t, x, u, 2, max_iterations=STEPPED_ITERATIONS)
        if out[2] is None:
            return out
        t, x, u = out[2]
        factor *= 2
    return out


def _resolved(problem, t, x, u, fine: int, max_iterations: int = 1000
              ) -> tuple[float, float, tuple | None]:
    fixed = replace(problem, duration=float(t[-1]), min_duration=None, max_duration=None,
                    duration_weight=0.0)
    knots = fine * (len(t) - 1) + 1
    program = HermiteSimpson(fixed, knots)
    program.set_initial_trajectory(*hermite_trajectories(problem.params, t, x, u))
    out = solve_program(program.prog, "ipopt", max_iterations=max_iterations, tolerance=1e-9,
                        warm_start=True)
    t, x, u = program.samples(out.result)
    if not out.success:
        return float("nan"), float("inf"), None
    return (effort_integral(t, u),
            float(np.max(knot_integration_errors(problem.params, t, x, u))), (t, x, u))


def best_known(problem, name: str, bests: dict) -> float:
    """The stored best-known cost of row ``name``; for a free duration 2-6 s, also the best
    known of the same chain at a fixed 6 s (stored, or ``bests`` of this run), since a plan
    of it is a plan of the free problem (nan if none)."""
    if problem.duration is not None:
        return stored_cost(problem, name)
    fixed_name = name.replace("free 2-6 s", "6 s")
    if fixed_name in bests:  # that row's best known, its stored knots already re-solved
        return bests[fixed_name]
    fixed = replace(problem, duration=problem.max_duration, min_duration=None,
                    max_duration=None)
    return stored_cost(fixed, fixed_name)


def cheapest_known(problem, name: str, given: float | None, costs) -> float:
    """The cheapest of row ``name``'s :func:`best_known`, ``given`` (a cost known from
    elsewhere, or None / nan) and ``costs`` (a run's own accurate costs, nan where none);
    nan if there is none."""
    known = [c for c in (best_known(problem, name, {}), given, *costs)
             if c is not None and math.isfinite(c)]
    return min(known) if known else float("nan")


def strategy_from(expr: str) -> Strategy:
    """The ``Strategy`` a benchmark's command-line expression evaluates to, over the names of
    ``drake_acrobot.strategy`` and ``replace``; ValueError if it is none."""
    made = eval(expr, {"replace": replace, **vars(strategies)})  # a benchmark's own input
    if not isinstance(made, Strategy):
        raise ValueError(f"{expr!r} is not a Strategy")
    return made


def strategy_and_rows(parser, args, default: list[str]) -> tuple[Strategy, list]:
    """The Strategy of ``args.strategy`` (None: the default) and the (name, problem) rows of
    ``args.problem`` (repeated word lists; none: the row ``default`` names), the random
    acrobots of ``args.random_seed``; an unknown one ends in the parser's error (exit 2)."""
    try:
        strategy = DEFAULT_STRATEGY if args.strategy is None else strategy_from(args.strategy)
        rows = [problem_named(words, args.random_seed) for words in args.problem or [default]]
    except ValueError as error:
        parser.error(str(error))
    return strategy, rows


def chain_problem(name: str) -> SwingUpProblem:
    """The swing-up of a named chain at the package's defaults; ``drake_acrobot``:
    :func:`chains.drake_acrobot_params`."""
    if name == "drake_acrobot":
        from chains import drake_acrobot_params  # benchmarks/chains.py, beside this script

        return SwingUpProblem(drake_acrobot_params())
    return SwingUpProblem(reference_chain(name))


def verdict(ratio: float, knots_ok: bool) -> str:
    """"yes" for a plan within 1 % whose knots meet their tolerance, "NO (knots)" for one
    within 1 % whose knots miss it, else "NO"."""
    if not ratio <= 1.01:
        return "NO"
    return "yes" if knots_ok else "NO (knots)"


def problems(links: int, random: int, seed: int, chains=(), limits=()):
    """(name, problem) of every row; ``limits``: the note's chain at 4 s once more with each of
    these effort limits (N*m), the tight ones the issue found unplanned."""
    rows = []
    if links in (2, 3):  # the note's acrobots: the issue's three problems each
        p = default_params(links)
        rows += [(f"{links}-link 4 s", SwingUpProblem(p)),
                 (f"{links}-link 6 s", SwingUpProblem(p, duration=6.0)),
                 (f"{links}-link free 2-6 s", SwingUpProblem(p, duration=None, min_duration=2.0,
                                                             max_duration=6.0))]
    else:
        rows.append((f"{links}-link 4 s", SwingUpProblem(default_params(links))))
    rows += [with_limit(*rows[0], limit) for limit in limits]
    rng = np.random.default_rng(seed)
    for k in range(random):
        p = AcrobotParams(masses=tuple(rng.uniform(0.5, 2.0, 2).round(2)),
                          lengths=tuple(rng.uniform(0.5, 1.5, 2).round(2)),
                          torque_limit=round(float(rng.uniform(6.0, 15.0)), 1))
        rows.append((f"random {k + 1} m={p.masses} l={p.lengths} |u|<={p.torque_limit[0]:g}",
                     SwingUpProblem(p)))
    rows += [(f"chain {name}", chain_problem(name)) for name in chains]
    return rows


def with_limit(name: str, problem, limit: float):
    """Row ``name`` with every effort limit ``limit`` N*m instead: (``name |u|<=limit``, it)."""
    return (f"{name} |u|<={limit:g}",
            replace(problem, params=replace(problem.params, torque_limit=limit)))


def with_free_duration(name: str, problem):
    """Row ``name`` with its duration free in 2-6 s, as the note's free row: (``name free 2-6
    s``, it)."""
    return (f"{name} free 2-6 s",
            replace(problem, duration=None, min_duration=2.0, max_duration=6.0))


DURATIONS = {"4": 0, "6": 1, "free": 2}
"""The note's acrobots' rows of :func:`problems` by duration."""


def problem_named(words: list[str], seed: int):
    """(name, problem) of one row named on a command line: ``2-link|3-link [4|6|free]
    [|u|<=L]`` (4 s if no duration; the effort limit L N*m instead of the chain's),
    ``random K [free]`` (the random acrobot K of ``seed``; ``free``: its duration free in
    2-6 s, :func:`with_free_duration`), ``chain NAME``; a row's own name (its
    words, "s" included) names it too; ValueError if there is none."""
    kind, rest = words[0], [w for w in words[1:] if w not in ("s", "2-6")]
    limit = rest.pop()[len("|u|<="):] if rest and rest[-1].startswith("|u|<=") else None
    duration = rest[0] if rest else "4"
    if kind in ("2-link", "3-link") and duration in DURATIONS and len(rest) <= 1:
        row = problems(int(kind[0]), 0, seed)[DURATIONS[duration]]
        if limit is None:
            return row
        try:
            return with_limit(*row, float(limit))
        except ValueError as error:
            raise ValueError(f"unknown problem {' '.join(words)!r}: {error}") from None
    if (kind == "random" and rest and rest[0].isdigit() and int(rest[0]) >= 1 and limit is None
            and rest[1:] in ([], ["free"])):
        name, problem = problems(2, int(rest[0]), seed)[3 + int(rest[0]) - 1]
        return with_free_duration(name, problem) if rest[1:] else (name, problem)
    if kind == "chain" and rest and limit is None:
        return f"chain {rest[0]}", chain_problem(rest[0])
    raise ValueError(f"unknown problem {' '.join(words)!r}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--links", type=int, default=2)
    parser.add_argument("--random", type=int, default=0)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--chains", nargs="+", default=(),
                        choices=["drake_acrobot", "dfki_acrobot", "chain_4link", "chain_5link"])
    parser.add_argument("--torque-limits", type=float, nargs="+", default=(), metavar="L",
                        help="rows of the note's chain at 4 s with these effort limits, N*m")
    parser.add_argument("--only", choices=["default", "limits", "random", "chains"],
                        help="only these rows")
    parser.add_argument("--no-deep", action="store_true",
                        help="no deep search: the best known is the stored reference's "
                             "(benchmarks/reference/) and the default's own")
    parser.add_argument("--strategy", type=strategy_from, default=DEFAULT_STRATEGY,
                        metavar="EXPR",
                        help="the strategy scored as the default, a Strategy expression "
                             "(e.g. 'Strategy(direct_starts=24)'; default: the package's)")
    parser.add_argument("--rows", type=int, nargs="+",
                        help="of the random acrobots, only these (1-based)")
    args = parser.parse_args(argv)
    rows = problems(args.links, args.random, args.seed, args.chains,
                    args.torque_limits)
    if args.rows:
        picked = {f"random {k} " for k in args.rows}
        rows = [r for r in rows if not r[0].startswith("random")
                or r[0].startswith(tuple(picked))]
    if args.only is not None:
        kinds = {"default": lambda n: not n.startswith(("random", "chain ")) and "|" not in n,
                 "limits": lambda n: not n.startswith(("random", "chain ")) and "|" in n,
                 "random": lambda n: n.startswith("random"),
                 "chains": lambda n: n.startswith("chain ")}
        rows = [r for r in rows if kinds[args.only](r[0])]
    print(f"{'problem':<44} {'knots':>5} | {'T s':>5} {'effort':>8} {'worst':>7} {'wall s':>6} "
          f"{'its':>6} | "
          f"{'acc':>8} {'acc err':>7} | {'ref':>8} {'ref T':>5} {'acc err':>7} {'wall s':>6} | "
          f"{'known':>8} | {'ratio':>6} within")
    ratios, bests, unscored = [], {}, 0
    for name, problem in rows:
        begin = time.perf_counter()
        plan = plan_swingup(problem, strategy=args.strategy)
        wall = time.perf_counter() - begin
        begin = time.perf_counter()
        deep = None if args.no_deep else plan_swingup(problem, strategy=DEEP)
        deep_wall = time.perf_counter() - begin
        its = plan.work["ipopt_iterations"]
        if not (plan.success and (deep is None or deep.success)):
            least = ("" if plan.least_effort is None else
                     f", least effort limits x{plan.least_effort.scale:.3f}")
            print(f"{name:<44} {problem.knots:>5} | default {plan.status[:40]} ({wall:.1f} s, "
                  f"{its} its{least}) "
                  f"/ deep {'not run' if deep is None else deep.status[:40]}", flush=True)
            continue
        ours, ours_err = accurate_cost(problem, plan)
        ref, ref_err = (math.nan, math.nan) if deep is None else accurate_cost(problem, deep)
        ref_T = math.nan if deep is None else deep.duration_s
        known = best_known(problem, name, bests)
        accurate_refs = [c for c, err in ((ours, ours_err), (ref, ref_err)) if err <= ACCURATE]
        best = min((c for c in (*accurate_refs, known) if np.isfinite(c)), default=float("nan"))
        bests[name] = best
        # a row with neither stored knots nor an accurate deep plan has only the plan itself
        # to be scored against: it is left unscored, not counted within
        scored = np.isfinite(known) or (deep is not None and ref_err <= ACCURATE)
        ratio = ours / best if ours_err <= ACCURATE and scored else float("nan")
        knots_ok = plan.knots_meet_tolerance is not False
        if np.isfinite(ratio):  # else neither plan re-solves accurately: no reference
            ratios.append((ratio, knots_ok))
        unscored += not scored
        print(f"{name:<44} {plan.knots:>5} | {plan.duration_s:>5.2f} {plan.effort:>8.3f} "
              f"{plan.knot_integration_error:>7.1e} {wall:>6.1f} {its:>6} "
              f"| {ours:>8.3f} {ours_err:>7.1e} "
              f"| {ref:>8.3f} {ref_T:>5.2f} {ref_err:>7.1e} {deep_wall:>6.1f} | "
              f"{known:>8.3f} | {ratio:>6.3f} "
              f"{verdict(ratio, knots_ok) if scored else 'no reference'}", flush=True)
    if ratios:
        within = sum(verdict(r, ok) == "yes" for r, ok in ratios)
        values = [r for r, _ in ratios]
        print(f"# within 1 % of the best known, knots within their tolerance: {within}/"
              f"{len(ratios)} with an accurate reference (knots missing it: "
              f"{sum(not ok for _, ok in ratios)}); median ratio "
              f"{statistics.median(values):.4f}; worst {max(values):.4f}"
              + (f"; {unscored} unscored (no stored knots, no deep search)" if unscored else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
