"""Swing-up solve time and success: the package's strategy vs plain DirectCollocation vs CasADi.

For each link count, knot count and solver, in one run and interleaved repeat by repeat
(so that the shared machine's noise hits every method alike):

  (a) ``plan_swingup`` with the package's default strategy (its starts on every core, then
      the knots moved until every segment integrates to within 0.01 of the next knot);
  (u) the same on the uniform grid only (``Strategy(mesh_tolerance=None)``), as (b) and (c);
  (a1) (u) in one process (``Strategy(workers=1)``: what one core gives);
  (b) plain ``DirectCollocation`` from a straight-line guess (``Strategy.PLAIN``), iteration-capped;
  (c) where ``casadi`` is installed (``pip install -e '.[bench]'``), the same Hermite-Simpson
      transcription in CasADi, solved by IPOPT with an exact Hessian from the straight line
      (:mod:`casadi_hs`): its wall time including CasADi's build of the problem, and (ci)
      IPOPT's solve alone.

Prints median wall time, successes and median cost per cell, (a)'s median worst segment error
(rad, rad/s), and the ratios (b)/(a), (a)/(c), (a)/(ci), (b)/(u), (u)/(c), (a)/(u) and
(a1)/(u) of median times.
Problem: hanging to upright, fixed 4 s, |u| <= 10 N*m, unit masses and lengths.

    python benchmarks/swingup.py                       # the full matrix (long: tens of minutes)
    python benchmarks/swingup.py --links 2 --knots 41 --solvers snopt ipopt --repeats 3
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from drake_acrobot import default_params  # noqa: E402
from drake_acrobot.params import DEFAULT_MESH_TOLERANCE  # noqa: E402
from drake_acrobot.swingup import PLAIN, Strategy, SwingUpProblem, plan_swingup  # noqa: E402

try:
    from casadi_hs import check_dynamics, solve_swingup_casadi  # noqa: E402
except ImportError:  # casadi is an optional bench extra
    solve_swingup_casadi = None


def run_a(problem, solver, workers=None, mesh_tolerance=DEFAULT_MESH_TOLERANCE):
    plan = plan_swingup(problem, solver=solver,
                        strategy=Strategy(workers=workers, mesh_tolerance=mesh_tolerance))
    return plan.success, plan.cost, plan.solve_time_s, plan.knot_integration_error


def run_b(problem, solver, max_iterations):
    from dataclasses import replace

    plan = plan_swingup(problem, solver=solver, strategy=replace(PLAIN,
                                                                 max_iterations=max_iterations))
    return plan.success, plan.cost, plan.solve_time_s


def run_c(problem):
    c = solve_swingup_casadi(problem.params, knots=problem.knots, duration=problem.duration,
                             torque_limit=problem.params.torque_limit)
    return c.success, c.cost, c.build_s + c.solve_s, c.solve_s


def summarize(samples):
    times = [s[2] for s in samples]
    ok = [s for s in samples if s[0]]
    cost = statistics.median(s[1] for s in ok) if ok else float("nan")
    return statistics.median(times), len(ok), len(samples), cost


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--links", type=int, nargs="+", default=[2, 3])
    parser.add_argument("--knots", type=int, nargs="+", default=[21, 41, 81])
    parser.add_argument("--solvers", nargs="+", default=["snopt", "ipopt", "nlopt"])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--plain-max-iterations", type=int, default=500,
                        help="iteration cap for (b), so a wandering solve ends")
    parser.add_argument("--skip-plain", action="store_true")
    parser.add_argument("--skip-serial", action="store_true", help="skip (a1)")
    args = parser.parse_args(argv)
    have_c = solve_swingup_casadi is not None
    if have_c:
        for n in args.links:
            check_dynamics(default_params(n))  # the closed form against the Lagrangian
    print(f"# swing-up benchmark: repeats={args.repeats}, casadi {'yes' if have_c else 'no'}",
          flush=True)
    header = (f"{'links':>5} {'knots':>5} {'solver':>6} | {'(a) s':>7} {'ok':>5} {'cost':>8} "
              f"{'worst':>7} | {'(u) s':>7} {'ok':>5} {'cost':>8} | {'(a1) s':>7} {'ok':>5} | "
              f"{'(b) s':>7} {'ok':>5} {'cost':>8} | {'(c) s':>7} {'(ci) s':>7} {'ok':>5} "
              f"{'cost':>8} | "
              f"{'b/a':>6} {'a/c':>6} {'a/ci':>6} {'b/u':>6} {'u/c':>6} {'a/u':>5} {'a1/u':>5}")
    print(header)
    nan = (float("nan"), 0, 0, float("nan"))
    for n in args.links:
        for knots in args.knots:
            problem = SwingUpProblem(default_params(n), knots=knots, duration=4.0)
            c_samples = []
            for solver in args.solvers:
                a, u, a1, b = [], [], [], []
                for _ in range(args.repeats):
                    a.append(run_a(problem, solver))
                    u.append(run_a(problem, solver, mesh_tolerance=None))
                    if not args.skip_serial:
                        a1.append(run_a(problem, solver, workers=1, mesh_tolerance=None))
                    if not args.skip_plain:
                        b.append(run_b(problem, solver, args.plain_max_iterations))
                    if have_c and len(c_samples) < args.repeats:
                        c_samples.append(run_c(problem))
                ta, oka, na, ca = summarize(a)
                worst = statistics.median(s[3] for s in a)
                tu, oku, nu, cu = summarize(u)
                t1, ok1, n1, _ = summarize(a1) if a1 else nan
                tb, okb, nb, cb = summarize(b) if b else nan
                tc, okc, nc, cc = summarize(c_samples) if c_samples else nan
                tci = (statistics.median(s[3] for s in c_samples) if c_samples
                       else float("nan"))
                print(f"{n:>5} {knots:>5} {solver:>6} | {ta:>7.2f} {oka:>2}/{na:<2} {ca:>8.2f} "
                      f"{worst:>7.1e} | {tu:>7.2f} {oku:>2}/{nu:<2} {cu:>8.2f} | "
                      f"{t1:>7.2f} {ok1:>2}/{n1:<2} | "
                      f"{tb:>7.2f} {okb:>2}/{nb:<2} {cb:>8.2f} | {tc:>7.2f} {tci:>7.2f} "
                      f"{okc:>2}/{nc:<2} {cc:>8.2f} | {tb / ta:>6.2f} {ta / tc:>6.2f} "
                      f"{ta / tci:>6.2f} {tb / tu:>6.2f} "
                      f"{tu / tc:>6.2f} {ta / tu:>5.2f} {t1 / tu:>5.2f}", flush=True)
    return 0


if __name__ == "__main__":
    start = time.perf_counter()
    code = main()
    print(f"# total {time.perf_counter() - start:.0f} s")
    sys.exit(code)
