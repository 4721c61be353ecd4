"""Open loop vs closed loop when the model is wrong: how often does the swing-up end upright?

The plan and the controllers (TVLQR on the plan, then LQR balance) are designed on the nominal
model; each case simulates a *true* plant whose masses and lengths are off by up to each
``--mismatch`` level (uniform, independently per parameter), starting with each angle off by
up to ``--dq`` rad, with Gaussian torque noise of ``--noise`` N*m (held 10 ms). A case
"ends upright" when the wrapped state error stays below ``--tolerance`` over the last second
of the run (plan duration + 5 s). Seeded; prints one table row per family of cases.

    python benchmarks/robustness.py --links 2 --cases 20
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from drake_acrobot import AcrobotParams, default_params
from drake_acrobot.control import design_tracking, simulate_closed_loop, wrap_state_error
from drake_acrobot.params import upright_state
from drake_acrobot.swingup import SwingUpProblem, plan_swingup


def ends_upright(sim, t_end: float, tolerance: float) -> bool:
    n = sim.params.n_links
    x_up = upright_state(sim.params)
    last = sim.t >= t_end - 1.0
    err = [np.max(np.abs(wrap_state_error(x, x_up, n))) for x in sim.x[last]]
    return bool(np.max(err) < tolerance)


def perturbed(nominal: AcrobotParams, rng, mismatch: float) -> AcrobotParams:
    n = nominal.n_links
    scale = lambda: 1 + rng.uniform(-mismatch, mismatch, n)  # noqa: E731
    return AcrobotParams(masses=tuple(np.array(nominal.masses) * scale()),
                         lengths=tuple(np.array(nominal.lengths) * scale()),
                         gravity=nominal.gravity, torque_limit=nominal.torque_limit)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--links", type=int, nargs="+", default=[2])
    parser.add_argument("--knots", type=int, default=41)
    parser.add_argument("--cases", type=int, default=10, help="cases per family")
    parser.add_argument("--mismatch", type=float, nargs="+", default=[0.02, 0.05, 0.10],
                        help="model error levels (fractions); the last is used in 'all three'")
    parser.add_argument("--dq", type=float, default=0.05)
    parser.add_argument("--noise", type=float, default=0.1)
    parser.add_argument("--tolerance", type=float, default=0.05)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    worst = args.mismatch[-1]
    families = [
        ("nominal", 0.0, 0.0, 0.0),
        (f"x0 off <= {args.dq} rad", 0.0, args.dq, 0.0),
        (f"noise {args.noise} N*m", 0.0, 0.0, args.noise),
        *[(f"model off <= {m:.0%}", m, 0.0, 0.0) for m in args.mismatch],
        (f"all three ({worst:.0%})", worst, args.dq, args.noise),
    ]
    print(f"{'links':>5} {'family':<22} {'cases':>5} {'open loop':>10} {'closed loop':>12}")
    for n in args.links:
        nominal = default_params(n)
        plan = plan_swingup(SwingUpProblem(nominal, knots=args.knots))
        if not plan.success:
            print(f"{n:>5} plan failed: {plan.status}")
            continue
        tracker = design_tracking(nominal, plan)
        t_end = plan.duration_s + 5.0

        def open_loop(t, _x, plan=plan):
            return plan.u_trajectory.value(min(t, plan.duration_s)).ravel()

        for name, mismatch, dq, noise in families:
            rng = np.random.default_rng(args.seed)
            ok_open = ok_closed = 0
            cases = 1 if name == "nominal" else args.cases
            for k in range(cases):
                true = perturbed(nominal, rng, mismatch) if mismatch else nominal
                x0 = plan.x[0].copy()
                x0[:n] += rng.uniform(-dq, dq, n)
                # Open loop: the planned torques (held after the plan), with the same noise.
                opened = simulate_closed_loop(true, open_loop, x0=x0, duration=t_end,
                                              torque_noise=noise, seed=args.seed + k,
                                              sample_dt=1e-2)
                closed = simulate_closed_loop(true, tracker, x0=x0, duration=t_end,
                                              torque_noise=noise, seed=args.seed + k,
                                              sample_dt=1e-2)
                ok_open += ends_upright(opened, t_end, args.tolerance)
                ok_closed += ends_upright(closed, t_end, args.tolerance)
            print(f"{n:>5} {name:<22} {cases:>5} {ok_open:>5}/{cases:<4} {ok_closed:>6}/{cases:<5}",
                  flush=True)
    return 0


if __name__ == "__main__":
    start = time.perf_counter()
    main()
    print(f"# total {time.perf_counter() - start:.0f} s")
