"""Swing-ups of the chains other than the note's acrobot: Drake's own acrobot, the DFKI acrobot,
the 4- and 5-link point-mass chains.

Each row is one ``plan_swingup`` with the default strategy (mesh tolerance 0.01 rad, rad/s):
success, cost (integral of u^T u, N^2 m^2 s), duration, wall time, worst segment error of the
knots integrated on their own (rad, rad/s), and the largest torque (N*m). Drake's acrobot is
read from the drake wheel's ``examples/acrobot/Acrobot.urdf`` and solved at Drake's own test
setting (``run_swing_up_traj_optimization``: 21 knots, equal steps of 0.05-0.2 s, so a free
duration of 1-4 s, |u| <= 8 N*m) and at the package's defaults for it (41 knots, 4.98 s).

    python benchmarks/chains.py [--repeats 3] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import statistics
from dataclasses import replace

import numpy as np

from drake_acrobot.chains import drake_acrobot_urdf_path, reference_chain
from drake_acrobot.plant import load_acrobot, read_chain
from drake_acrobot.swingup import SwingUpProblem, plan_swingup


def drake_acrobot_params():
    """Drake's examples/acrobot/Acrobot.urdf read back, with the 8 N*m elbow of Drake's own
    example."""
    return replace(read_chain(load_acrobot(urdf_path=drake_acrobot_urdf_path())),
                   torque_limit=8.0)


def cases():
    """(name, problem, solver) of every row."""
    drake = drake_acrobot_params()
    rows = []
    for solver in ("snopt", "ipopt"):
        rows.append((f"drake acrobot, Drake's setting ({solver})",
                     SwingUpProblem(drake, knots=21, duration=None, min_duration=1.0,
                                    max_duration=4.0), solver))
    for solver in ("snopt", "ipopt"):
        rows.append((f"drake acrobot, defaults ({solver})", SwingUpProblem(drake), solver))
    rows.append(("dfki acrobot, 6 N*m", SwingUpProblem(reference_chain("dfki_acrobot")),
                 "snopt"))
    rows.append(("4-link chain", SwingUpProblem(reference_chain("chain_4link")), "snopt"))
    rows.append(("5-link chain", SwingUpProblem(reference_chain("chain_5link")), "snopt"))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--only", nargs="+", help="rows whose name contains one of these")
    args = parser.parse_args(argv)
    rows = [c for c in cases() if not args.only or any(o in c[0] for o in args.only)]
    print(f"{'chain':<40} {'knots':>5} | {'ok':>4} {'cost':>9} {'T s':>6} {'wall s':>7} "
          f"{'worst':>8} {'max|u|':>7}")
    for name, problem, solver in rows:
        plans = [plan_swingup(problem, solver=solver) for _ in range(args.repeats)]
        plan = plans[-1]
        wall = statistics.median(p.solve_time_s for p in plans)
        ok = sum(p.success for p in plans)
        print(f"{name:<40} {problem.knots:>5} | {ok:>2}/{len(plans)} {plan.cost:>9.3f} "
              f"{plan.duration_s:>6.2f} {wall:>7.2f} {plan.knot_integration_error:>8.2g} "
              f"{float(np.max(np.abs(plan.u))):>7.3f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
