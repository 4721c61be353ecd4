"""The least effort limits a failed plan states, against an expert's least-peak multi-start.

For each row of ``quality.py`` named (``--row``, repeatable): the package's
:func:`~drake_acrobot.least_effort.least_effort` (the strategy's starts, the effort traded
against the peak at rising weights, Drake's IPOPT) and CasADi's exact-Hessian solves of the
pure least-peak problem (:func:`casadi_hs.solve_least_peak_casadi`) from ``--starts`` random
guesses (:func:`time_to_quality.random_guess`), side by side in one run: the least factor on
the row's effort limits each found, its peak (N*m), how many of CasADi's starts came within
1 % of CasADi's least, and the time and IPOPT iterations. A factor above 1 says no
swing-up of the row's duration within its limits was found by either. ``--accuracy TOL``: the
package's figure as a failed plan states it (the least found re-solved on finer knots until
its segments obey the model to TOL, rad and rad/s), its knots and worst segment error
printed, and CasADi solved on those knots.

    python benchmarks/least_effort.py --row random 1 --row random 15 [--starts 24]
    python benchmarks/least_effort.py --row random 5 --accuracy 0.01
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from quality import problem_named  # noqa: E402
from time_to_quality import random_guess  # noqa: E402

from drake_acrobot.least_effort import least_effort  # noqa: E402


def casadi_least(problem, starts: int, seed: int, knots: int):
    """CasADi's least-peak solves on ``knots`` from ``starts`` random guesses: (least factor or nan,
    starts within 1 % of it, solved starts, seconds, iterations)."""
    from casadi_hs import solve_least_peak_casadi

    rng = np.random.default_rng(seed)
    found, seconds, iterations = [], 0.0, 0
    for _ in range(starts):
        guess_x, T = random_guess(replace(problem, knots=knots), rng)
        ok, s, its, wall = solve_least_peak_casadi(problem.params, knots=knots,
                                                   duration=T, guess_x=guess_x)
        seconds, iterations = seconds + wall, iterations + its
        if ok:
            found.append(s)
    least = min(found, default=float("nan"))
    hits = sum(s <= 1.01 * least for s in found)
    return least, hits, len(found), seconds, iterations


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--row", nargs="+", action="append", metavar="WORD", required=True)
    parser.add_argument("--starts", type=int, default=24, help="CasADi's random starts")
    parser.add_argument("--package-starts", type=int, default=6)
    parser.add_argument("--seed", type=int, default=7, help="the random acrobots' seed")
    parser.add_argument("--accuracy", type=float, help="rad, rad/s: as a failed plan's")
    args = parser.parse_args(argv)
    print(f"{'row':<44} {'limit':>6} | {'package x':>9} {'peak':>7} {'knots':>5} {'worst':>7} "
          f"{'s':>6} {'its':>6} | "
          f"{'casadi x':>9} {'peak':>7} {'hits':>5} {'solved':>6} {'s':>6} {'its':>6} | ratio")
    for words in args.row:
        name, problem = problem_named(words, args.seed)
        if problem.duration is None:
            print(f"{name:<44} a free duration: not measured (the peers' guesses fix it)")
            continue
        limit = problem.params.effort_limits[0]
        begin = time.perf_counter()
        ours = least_effort(problem, starts=args.package_starts, accuracy=args.accuracy)
        wall = time.perf_counter() - begin
        its = 0 if ours is None else sum(r.iterations or 0 for r in ours.reports)
        scale = float("nan") if ours is None else ours.scale
        knots = problem.knots if ours is None else len(ours.samples[0])
        worst = float("nan") if ours is None else ours.worst_segment_error
        theirs, hits, solved, seconds, iterations = casadi_least(problem, args.starts, seed=1,
                                                                 knots=knots)
        print(f"{name[:44]:<44} {limit:>6.2f} | {scale:>9.4f} {scale * limit:>7.3f} {knots:>5} "
              f"{worst:>7.2g} {wall:>6.1f} "
              f"{its:>6} | {theirs:>9.4f} {theirs * limit:>7.3f} {hits:>5} {solved:>6} "
              f"{seconds:>6.1f} {iterations:>6} | {scale / theirs:.4f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
