"""Cost of one evaluation of every collocation constraint with its gradient, per transcription.

What a solver pays per point: (p) ``DirectCollocation`` on the URDF ``MultibodyPlant``,
one constraint per segment, differentiated by Drake's autodiff; (n) the package's NumPy
transcription (:mod:`drake_acrobot.transcription`): one vector constraint per block of
``SEGMENTS_PER_CONSTRAINT`` segments, analytic derivatives, called from Drake through pydrake
with autodiff in and out. Both are timed
here through ``Evaluator.Eval`` with autodiff inputs seeded by the identity, as Drake's
SNOPT/IPOPT/NLopt interfaces call them, interleaved repeat by repeat; medians and the
ratio p/n are printed. (From Python, the plant's per-segment calls add about 10 us each of
binding overhead that a solver does not pay; that is small against the figures.)

    python benchmarks/evaluation.py [--repeats 200]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from pydrake.autodiffutils import InitializeAutoDiff

from drake_acrobot import default_params
from drake_acrobot.dircol import build as _build
from drake_acrobot.plant import load_acrobot
from drake_acrobot.swingup import SwingUpProblem
from drake_acrobot.transcription import HermiteSimpson


def _plant_bindings(problem, knots):
    plant = load_acrobot(params=problem.params).plant
    context = plant.CreateDefaultContext()
    dircol, prog = _build(problem, knots, plant, context,
                          plant.get_actuation_input_port().get_index())
    bindings = prog.generic_constraints()
    rng = np.random.default_rng(0)
    inputs = [InitializeAutoDiff(rng.uniform(-1, 1, b.variables().size)).ravel()
              for b in bindings]
    return (plant, context, dircol), bindings, inputs


def _numpy_bindings(problem, knots):
    program = HermiteSimpson(problem, knots, collocation="numpy")  # the blocks, at 2 links too
    bindings = [b for b in program.prog.GetAllConstraints()
                if b.evaluator().get_description().startswith("collocation")]
    rng = np.random.default_rng(0)
    inputs = [InitializeAutoDiff(rng.uniform(-1, 1, b.variables().size)).ravel()
              for b in bindings]
    return program, bindings, inputs


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--knots", type=int, nargs="+", default=[11, 41, 81])
    args = parser.parse_args(argv)
    print(f"{'links':>5} {'knots':>5} | {'(p) plant ms':>12} | {'(n) numpy ms':>12} | {'p/n':>5}")
    for n in (2, 3):
        for knots in args.knots:
            problem = SwingUpProblem(default_params(n), knots=knots)
            _keep, bindings, inputs = _plant_bindings(problem, knots)
            _program, blocks, block_inputs = _numpy_bindings(problem, knots)
            tp, tn = [], []
            for _ in range(args.repeats):
                start = time.perf_counter()
                for b, zi in zip(bindings, inputs, strict=True):
                    b.evaluator().Eval(zi)
                tp.append(time.perf_counter() - start)
                start = time.perf_counter()
                for b, zi in zip(blocks, block_inputs, strict=True):
                    b.evaluator().Eval(zi)
                tn.append(time.perf_counter() - start)
            mp, mn = statistics.median(tp) * 1e3, statistics.median(tn) * 1e3
            print(f"{n:>5} {knots:>5} | {mp:>12.2f} | {mn:>12.2f} | {mp / mn:>5.1f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
