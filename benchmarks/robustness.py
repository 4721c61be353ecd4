"""Robustness scores: controllers on the double_pendulum project's protocol, swept on Dask.

For each chain and controller, in one run: ``drake_acrobot.pipeline.run_robustness`` (every
case a Dask task, an embedded cluster of ``--workers`` processes, or ``--scheduler``), then one
table row: the six criteria's scores, the overall score (their mean) and the sweep's wall
time. With ``--speedup``, the first chain and controller again on 1 worker, and the ratio of
the wall times (the scores must agree: every case is deterministic).

    python benchmarks/robustness.py --chains dfki_acrobot default --controllers tvlqr energy
    python benchmarks/robustness.py --chains dfki_acrobot --controllers energy --speedup
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from drake_acrobot import default_params
from drake_acrobot.chains import reference_chain
from drake_acrobot.controllers import CONTROLLERS
from drake_acrobot.pipeline import run_robustness
from drake_acrobot.robustness import CRITERIA, Protocol, describe_solves

SHORT = {"model": "model", "measurement_noise": "meas", "u_noise": "u_noise",
         "u_responsiveness": "u_resp", "delay": "delay", "perturbation": "pert"}


def chain(name: str):
    """A reference chain by name, or ``default`` (the package's 2-link acrobot)."""
    return default_params(2) if name == "default" else reference_chain(name)


def score_row(name: str, controller: str, protocol: Protocol, workers: int | None,
              scheduler: str | None, out: Path) -> tuple[dict, float]:
    begin = time.perf_counter()
    run = run_robustness(chain(name), controller, out, protocol=protocol, workers=workers,
                         scheduler=scheduler, force=True, bar=False)
    return run.scores, time.perf_counter() - begin


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chains", nargs="+", default=["dfki_acrobot", "default"])
    parser.add_argument("--controllers", nargs="+", default=["tvlqr", "energy"],
                        choices=CONTROLLERS)
    parser.add_argument("--values", type=int, default=21)
    parser.add_argument("--repetitions", type=int, default=10)
    parser.add_argument("--perturbations", type=int, default=50)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--scheduler", default=None)
    parser.add_argument("--speedup", action="store_true")
    args = parser.parse_args(argv)
    protocol = Protocol(values=args.values, repetitions=args.repetitions,
                        perturbations=args.perturbations)
    head = " ".join(f"{SHORT[c]:>7}" for c in CRITERIA)
    print(f"{'chain':<14} {'controller':<15} {head} {'overall':>7} {'wall s':>7}")
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.chains:
            for controller in args.controllers:
                try:
                    s, wall = score_row(name, controller, protocol, args.workers,
                                        args.scheduler, Path(tmp) / f"{name}-{controller}")
                except Exception as exc:  # a controller that does not apply: say so, go on
                    print(f"{name:<14} {controller:<15} not scored: {exc}")
                    continue
                row = " ".join(f"{s['criteria'][c]['score']:7.3f}" for c in CRITERIA)
                print(f"{name:<14} {controller:<15} {row} {s['overall']:7.3f} {wall:7.1f}",
                      flush=True)
                if "solves" in s:  # a re-planning controller: its solves against its period
                    print(f"#   {describe_solves(s['solves'])}", flush=True)
        if args.speedup:
            name, controller = args.chains[0], args.controllers[0]
            many, t_many = score_row(name, controller, protocol, args.workers, None,
                                     Path(tmp) / "many")
            one, t_one = score_row(name, controller, protocol, 1, None, Path(tmp) / "one")
            print(f"# speed-up, {name} {controller}: 1 worker {t_one:.1f} s, "
                  f"{args.workers or 'default'} workers {t_many:.1f} s, ratio "
                  f"{t_one / t_many:.2f}; same scores: {one == many}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
