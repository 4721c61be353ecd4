"""What one IPOPT iteration costs: the package's transcription through Drake against CasADi's.

The same Hermite-Simpson problem (a row of ``quality.py``) from the same random guesses
(:func:`time_to_quality.random_guess`: the straight line plus N(0, 1) rad on 3 sine modes
per angle, zero inputs), solved directly on the row's knots at its effort limits, start by
start, by (d) the package's NumPy transcription (:class:`~drake_acrobot.transcription.
HermiteSimpson` with ``collocation="numpy"``) through Drake's IPOPT with the package's
options; (a) where the row's chain is Drake's ``AcrobotPlant``, the same transcription with
its defects in C++ (``collocation="auto"``, opt-in: ``Strategy.collocation``); and (c) the CasADi
transcription (:mod:`casadi_hs`) through CasADi's IPOPT with the same limited-memory Hessian
and tolerances (``hessian="limited-memory"``). Each start's line says whether it solved
(IPOPT's success) and in how many iterations; IPOPT's own timing statistics split each solve
into its own work (factorizations, back-solves, the quasi-Newton update) and the time in the
problem's function evaluations, both printed per iteration, with the medians over the starts
and their ratios to (c) (measured side by side: the machine's load is common to all).

    python benchmarks/iteration_cost.py [--row 2-link 4] [--starts 8] [--max-iterations 300]
"""

from __future__ import annotations

import argparse
import re
import statistics
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from quality import problem_named  # noqa: E402
from time_to_quality import random_guess  # noqa: E402

from drake_acrobot.solvers import _ITERATION_PATTERNS, SOLVERS, _options  # noqa: E402
from drake_acrobot.strategy import DEFAULT_STRATEGY  # noqa: E402
from drake_acrobot.transcription import HermiteSimpson, acrobot_plant  # noqa: E402

TOLERANCE = DEFAULT_STRATEGY.tolerance
"""The constraint tolerance of both sides (the package's refinements')."""

_PATTERNS = {  # key: (what it is, its line in IPOPT's output)
    "iterations": ("iteration count", _ITERATION_PATTERNS["ipopt"].pattern),  # the package's
    "ipopt_s": ("time of its own",
                r"Total (?:CPU )?seconds in IPOPT \(w/o function evaluations\)\s+=\s+([\d.]+)"),
    "evaluations_s": ("time in function evaluations",
                      r"Total (?:CPU )?seconds in NLP function evaluations\s+=\s+([\d.]+)"),
}


def parse_ipopt_log(text: str) -> dict[str, float]:
    """Iterations and IPOPT's own and the function evaluations' seconds from an IPOPT output
    (``print_timing_statistics``); ValueError if one is missing."""
    found = {}
    for key, (what, pattern) in _PATTERNS.items():
        match = re.search(pattern, text)
        if match is None:
            raise ValueError(f"IPOPT's output has no {what} (print_timing_statistics)")
        found[key] = float(match.group(1))
    return found


def per_iteration(stats: dict[str, float]) -> tuple[float, float]:
    """(IPOPT's own, function evaluations') milliseconds per iteration of one solve."""
    n = max(stats["iterations"], 1.0)
    return 1e3 * stats["ipopt_s"] / n, 1e3 * stats["evaluations_s"] / n


def drake_solve(problem, guess_x, duration, max_iterations, log: Path,
                collocation: str = "numpy") -> dict:
    """The package's transcription (its defects as ``collocation`` says) from ``guess_x``
    through Drake's IPOPT (the package's options, plus IPOPT's timing statistics):
    :func:`parse_ipopt_log`'s figures and ``success``."""
    from pydrake.trajectories import PiecewisePolynomial

    program = HermiteSimpson(problem, problem.knots, collocation=collocation)
    t = np.linspace(0.0, duration, problem.knots)
    program.set_initial_trajectory(PiecewisePolynomial.FirstOrderHold(t, guess_x), None)
    solver = SOLVERS["ipopt"]()
    options = _options("ipopt", log, max_iterations, TOLERANCE, False)
    options.SetOption(solver.solver_id(), "print_timing_statistics", "yes")
    result = solver.Solve(program.prog, None, options)
    return {**parse_ipopt_log(log.read_text()), "success": bool(result.is_success())}


def casadi_solve(problem, guess_x, duration, max_iterations, log: Path) -> dict:
    """The CasADi transcription from ``guess_x``, IPOPT with the package's limited-memory
    Hessian and tolerances: :func:`parse_ipopt_log`'s figures and ``success``."""
    from casadi_hs import solve_swingup_casadi

    solve = solve_swingup_casadi(
        problem.params, knots=problem.knots, duration=duration,
        torque_limit=problem.params.torque_limit, guess_x=guess_x, hessian="limited-memory",
        ipopt_options={"output_file": str(log), "file_print_level": 3,
                       "print_timing_statistics": "yes", "max_iter": max_iterations})
    return {**parse_ipopt_log(log.read_text()), "success": solve.success}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--row", nargs="+", default=["2-link", "4"], metavar="WORD",
                        help="a row of quality.py (default: 2-link 4)")
    parser.add_argument("--starts", type=int, default=8)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--max-iterations", type=int, default=300)
    args = parser.parse_args(argv)
    if args.starts < 1 or args.max_iterations < 1:
        parser.error("--starts and --max-iterations must be at least 1")
    try:
        name, problem = problem_named(args.row, 7)
    except ValueError as error:
        parser.error(f"--row: {error}")
    if problem.duration is None:
        parser.error("--row: a fixed-duration row (the guesses need a duration)")
    rng = np.random.default_rng(args.seed)
    sides = {"drake": drake_solve}  # (d), [(a),] (c)
    if acrobot_plant(problem.params) is not None:
        sides["acrobot"] = lambda *a: drake_solve(*a, collocation="auto")
    sides["casadi"] = casadi_solve
    rows = {side: [] for side in sides}
    print(f"# {name}, {problem.knots} knots, {args.starts} random starts (seed {args.seed})")
    print("start | " + " | ".join(f"{side}: solved, iterations, IPOPT ms/it, evaluations ms/it"
                                  for side in sides))
    with tempfile.TemporaryDirectory(prefix="iteration_cost_") as tmp:
        for j in range(args.starts):
            guess_x, duration = random_guess(problem, rng)
            cells = []
            for side, solve in sides.items():
                stats = solve(problem, guess_x, duration, args.max_iterations,
                              Path(tmp) / f"{side}.log")
                own, evaluations = per_iteration(stats)
                rows[side].append((own, evaluations, stats["success"]))
                cells.append(f"{'ok  ' if stats['success'] else 'fail'} {stats['iterations']:5.0f} "
                             f"{own:6.2f} {evaluations:6.2f}")
            print(f"{j + 1:5d} | " + " | ".join(cells), flush=True)
    medians = {side: [statistics.median(r[k] for r in rows[side]) for k in (0, 1)]
               for side in rows}
    for side, (own, evaluations) in medians.items():
        solved = sum(r[2] for r in rows[side])
        print(f"# {side}: solved {solved}/{args.starts}; median IPOPT {own:.2f} ms/it, "
              f"evaluations {evaluations:.2f} ms/it, together {own + evaluations:.2f} ms/it")
    c = medians["casadi"]
    for side in (s for s in sides if s != "casadi"):
        d = medians[side]
        print(f"# ratio {side}/casadi: IPOPT {d[0] / c[0]:.2f}, evaluations {d[1] / c[1]:.2f}, "
              f"together {sum(d) / sum(c):.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
