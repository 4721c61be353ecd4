"""The ``drake-acrobot`` command-line tool.

Exit codes: 0 success; 1 a check failed (``verify`` found a term off, or
``swingup --track`` did not end upright); 2 bad input (one line on stderr naming
the problem, before any work); 3 a solve failed (``result.json`` says so);
130 interrupted (Ctrl-C), 143 terminated (SIGTERM): no output written either way.
Progress goes to stderr, results to stdout and the output folder.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
from collections.abc import Sequence

import numpy as np

from .chains import REFERENCE_CHAINS
from .errors import AcrobotError
from .params import (
    DEFAULT_MESH_TOLERANCE,
    DEFAULT_REJECT_MISS,
    DEFAULT_TORQUE_LIMIT,
    MAX_LINKS,
    MIN_LINKS,
    AcrobotParams,
)

EXIT_CHECK_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_SOLVE_FAILED = 3


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad arguments on one line."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def progress(message: str) -> None:
    """One progress line on stderr."""
    print(f"[drake-acrobot] {message}", file=sys.stderr, flush=True)


def _links(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--links must be an integer from {MIN_LINKS} to "
                                         f"{MAX_LINKS}, got {text!r}") from None
    if not MIN_LINKS <= n <= MAX_LINKS:
        raise argparse.ArgumentTypeError(f"--links must be from {MIN_LINKS} to {MAX_LINKS}, "
                                         f"got {n}")
    return n


def _number_or_none(option: str, nones: tuple[str, ...] = ("none",)):
    """An argparse type for ``option``: a float, or None for any of ``nones``."""
    def parse(text: str) -> float | None:
        if text.lower() in nones:
            return None
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} must be a number or 'none', "
                                             f"got {text!r}") from None
    return parse


def add_model_arguments(p: argparse.ArgumentParser, *, torque_default: float | None) -> None:
    """--links, --urdf, --masses, --lengths, --com, --inertias, --damping, --gravity,
    --actuated, --torque-limit."""
    p.add_argument("--links", type=_links,
                   help=f"number of links, {MIN_LINKS} to {MAX_LINKS} (default 2)")
    p.add_argument("--urdf", help="read the chain from this URDF instead: every link's mass, "
                                  "centre of mass and inertia, the joints' axes and damping, "
                                  "the actuators and their effort limits (or refuse it)")
    p.add_argument("--chain", choices=REFERENCE_CHAINS,
                   help="one of the reference chains shipped under urdf/ (read from its file)")
    p.add_argument("--masses", type=float, nargs="+", help="link masses, kg (default all 1)")
    p.add_argument("--lengths", type=float, nargs="+",
                   help="link lengths, joint to joint, m (default all 1)")
    p.add_argument("--com", type=float, nargs="+",
                   help="centre of mass of each link, m along it from its joint (default: "
                        "the lengths, point masses at the tips)")
    p.add_argument("--inertias", type=float, nargs="+",
                   help="each link's inertia about its centre of mass, kg*m^2 (default all 0)")
    p.add_argument("--damping", type=float, nargs="+",
                   help="viscous damping at each joint, N*m*s/rad (default all 0)")
    p.add_argument("--gravity", type=float, default=9.81, help="m/s^2 (default 9.81)")
    p.add_argument("--actuated", type=int, nargs="+",
                   help="actuated joint numbers (default: all but the first; with --urdf, the "
                        "file's actuators)")
    p.add_argument("--torque-limit", nargs="+",
                   type=_number_or_none("--torque-limit", ("none", "inf", "unlimited")),
                   help="|u| bound, N*m: one for every actuated joint or one each, or 'none' "
                        f"(default {torque_default}; with --urdf, the file's effort limits)")
    p.set_defaults(torque_default=torque_default)


_PER_LINK = ("masses", "lengths", "com", "inertias", "damping")


def _torque_limit(values: list | None):
    """--torque-limit's values as AcrobotParams.torque_limit takes them."""
    if values is None:
        return None
    return values[0] if len(values) == 1 else tuple(values)


def params_from_args(args) -> AcrobotParams:
    """Build (and so validate) the parameters named on the command line."""
    if getattr(args, "chain", None):
        if getattr(args, "urdf", None):
            raise AcrobotError("give --chain or --urdf, not both")
        from .chains import shipped_urdf_path

        args.urdf = str(shipped_urdf_path(args.chain))
    if getattr(args, "urdf", None):
        return params_from_urdf_args(args)
    n = args.links = args.links or 2
    given = {name: getattr(args, name) for name in _PER_LINK if getattr(args, name) is not None}
    for name, values in given.items():
        if len(values) != n:
            raise AcrobotError(f"--{name} needs {n} values for --links {n}, got {len(values)}")
    limit = (args.torque_default if args.torque_limit is None
             else _torque_limit(args.torque_limit))
    return AcrobotParams(masses=tuple(given.get("masses", [1.0] * n)),
                         lengths=tuple(given.get("lengths", [1.0] * n)),
                         com=_tuple(given.get("com")), inertias=_tuple(given.get("inertias")),
                         damping=_tuple(given.get("damping")), gravity=args.gravity,
                         torque_limit=limit,
                         actuated_joints=tuple(args.actuated) if args.actuated else None)


def _tuple(values):
    return None if values is None else tuple(values)


def params_from_urdf_args(args) -> AcrobotParams:
    """The chain read from ``--urdf`` (exactly, or refused), with the command line's explicit
    --actuated and --torque-limit overriding the file (and saying so)."""
    from dataclasses import replace

    from .plant import load_acrobot, read_chain

    given = [f"--{name}" for name in _PER_LINK if getattr(args, name, None) is not None]
    if given:
        raise AcrobotError(f"--urdf gives the chain; drop {', '.join(given)}")
    params = read_chain(load_acrobot(urdf_path=args.urdf, gravity=args.gravity))
    if args.links is not None and args.links != params.n_links:
        raise AcrobotError(f"--links {args.links} but {args.urdf} has {params.n_links} links")
    args.links = params.n_links
    actuated, limit = getattr(args, "actuated", None), getattr(args, "torque_limit", None)
    default = getattr(args, "torque_default", None)
    if actuated:
        actuated = tuple(actuated)
        if actuated != params.actuated_joints:
            progress(f"--actuated {' '.join(map(str, actuated))} overrides {args.urdf}'s "
                     f"actuated joints ({' '.join(map(str, params.actuated_joints)) or 'none'})")
            params = replace(params, actuated_joints=actuated, torque_limit=None)
    if limit is not None:
        params = replace(params, torque_limit=_torque_limit(limit))
        progress(f"--torque-limit {' '.join(map(str, limit))} overrides {args.urdf}'s effort "
                 "limits")
    elif default is not None and None in params.torque_limit:
        joints = [j for j, x in zip(params.actuated_joints, params.torque_limit, strict=True)
                  if x is None]
        limits = tuple(default if x is None else x for x in params.torque_limit)
        params = replace(params, torque_limit=limits)
        progress(f"{args.urdf} gives joint(s) {', '.join(map(str, joints))} no effort limit; "
                 f"using the default {default:g} N*m (--torque-limit to change)")
    return params


def cmd_verify(args) -> int:
    from .plant import read_urdf_text
    from .verify import format_report, verify_equations

    if args.urdf:
        if args.links is not None:
            raise AcrobotError("--urdf gives the chain; drop --links")
        params = params_from_urdf_args(args)
        report = verify_equations(params=params, urdf_text=read_urdf_text(args.urdf),
                                  samples=args.samples, seed=args.seed, progress=progress)
    else:
        report = verify_equations(n_links=args.links or 2, samples=args.samples, seed=args.seed,
                                  progress=progress)
    print(json.dumps(report.to_dict(), indent=2) if args.json else format_report(report))
    return 0 if report.passed else EXIT_CHECK_FAILED


def _json(data) -> str:
    """JSON for stdout: NaN and infinities as null (JSON has neither)."""
    from .results import _jsonable

    return json.dumps(_jsonable(data))


def cmd_simulate(args) -> int:
    from .export import export_passive
    from .results import OutputFolder
    from .simulate import DEFAULT_INTEGRATOR, check_integration, check_state, simulate_passive

    for option, value in (("--torque-limit", args.torque_limit), ("--actuated", args.actuated)):
        if value is not None:
            raise AcrobotError(f"simulate runs the chain passive (u = 0): {option} has nothing "
                               "to act on; drop it")
    params = params_from_args(args)
    n = params.n_links
    q0 = args.q0 if args.q0 is not None else [np.pi / 3] + [0.0] * (n - 1)
    v0 = args.v0 if args.v0 is not None else [0.0] * n
    if len(q0) != n or len(v0) != n:
        raise AcrobotError(f"--q0 and --v0 need {n} values each for {n} links")
    x0 = check_state(params, np.concatenate([q0, v0]), "--q0, --v0")
    check_integration(args.duration, args.accuracy, DEFAULT_INTEGRATOR, args.sample_dt)
    folder = OutputFolder(args.out, force=args.force)
    try:
        progress(f"simulating the passive {n}-link chain for {args.duration:g} s")
        result = simulate_passive(params, x0=x0, duration=args.duration, accuracy=args.accuracy,
                                  sample_dt=args.sample_dt, progress=progress)
        out = export_passive(result, folder)
    except BaseException:
        folder.discard()
        raise
    progress(f"energy drift {result.energy_drift:.2e} (relative); wrote {out}")
    print(_json({"out": str(out), "energy_drift": result.energy_drift,
                 "wall_time_s": result.wall_time_s}))
    return 0


def problem_from_args(args, params):
    from .swingup import SwingUpProblem

    free = args.min_duration is not None or args.max_duration is not None
    if free and args.duration is not None:
        raise AcrobotError("give either --duration or --min-duration/--max-duration, not both")
    turns, _ = _goal_turns(getattr(args, "goal_turns", None))
    return SwingUpProblem(
        params=params, knots=args.knots, duration=args.duration,
        min_duration=args.min_duration, max_duration=args.max_duration,
        duration_weight=args.duration_weight, angle_bound=args.angle_bound,
        speed_bound=args.speed_bound, goal_turns=turns,
    )


def _goal_turns(values: list[str] | None) -> tuple[tuple[int, ...], tuple[int, ...] | None]:
    """--goal-turns as (the problem's goal turns, the turns to search or None): ``any``
    searches every elbow's -1, 0 and +1 revolutions; integers fix the goal, one per elbow."""
    from .swingup import GOAL_SEARCH_TURNS

    if not values:
        return (), None
    if [v.lower() for v in values] == ["any"]:
        return (), GOAL_SEARCH_TURNS
    try:
        return tuple(int(v) for v in values), None
    except ValueError:
        raise AcrobotError(f"--goal-turns takes whole revolutions, one per elbow, or 'any', "
                           f"got {' '.join(values)}") from None


MAX_EXTRA_TIME = 600.0  # s, of closed loop after the plan
DEFAULT_EXTRA_TIME = 5.0
DEFAULT_UPRIGHT_TOLERANCE = 1e-2


def _tracking_options(args) -> tuple[float, float]:
    """(--extra-time, --upright-tolerance), checked; they need --track."""
    given = [o for o, v in (("--extra-time", args.extra_time),
                            ("--upright-tolerance", args.upright_tolerance)) if v is not None]
    if given and not args.track:
        raise AcrobotError(f"{' and '.join(given)} set the closed-loop replay; add --track")
    extra = DEFAULT_EXTRA_TIME if args.extra_time is None else args.extra_time
    tolerance = (DEFAULT_UPRIGHT_TOLERANCE if args.upright_tolerance is None
                 else args.upright_tolerance)
    if not 0 <= extra <= MAX_EXTRA_TIME:
        raise AcrobotError(f"--extra-time must be from 0 to {MAX_EXTRA_TIME:g} s, got {extra:g}")
    if not 0 < tolerance <= np.pi:
        raise AcrobotError(f"--upright-tolerance must be > 0 and at most pi, got {tolerance:g}")
    return extra, tolerance


def cmd_swingup(args) -> int:
    from dataclasses import replace

    from .export import swingup_summary
    from .pipeline import run_swingup
    from .results import OutputFolder
    from .solvers import resolve_solver
    from .strategy import QUICK, Strategy

    params = params_from_args(args)
    problem = problem_from_args(args, params)
    solver = resolve_solver(args.solver)
    base = QUICK if args.quick else Strategy()
    if args.starts is not None and args.starts < 1:
        raise AcrobotError(f"--starts must be an integer >= 1, got {args.starts}")
    if args.direct_starts < 0:
        raise AcrobotError(f"--direct-starts must be an integer >= 0, got {args.direct_starts}")
    if args.budget is not None and not (math.isfinite(args.budget) and args.budget > 0):
        raise AcrobotError(f"--budget must be a number of seconds > 0, got {args.budget:g}")
    strategy = replace(base, mesh_tolerance=args.mesh_tolerance, reject_miss=args.reject_miss,
                       workers=args.workers,
                       hops=args.hops, seed_starts=args.starts or base.seed_starts,
                       budget_s=args.budget, direct_starts=args.direct_starts)
    extra_time, upright_tolerance = _tracking_options(args)
    folder = OutputFolder(args.out, force=args.force)
    progress(f"planning the {params.n_links}-link swing-up: {problem.knots} knots, "
             f"solver {solver}")
    _, goal_search = _goal_turns(args.goal_turns)
    run = run_swingup(problem, solver=solver, strategy=strategy, out=folder, track=args.track,
                      extra_time=extra_time, upright_tolerance=upright_tolerance,
                      animation=not args.no_animation, progress=progress,
                      goal_search=goal_search)
    plan = run.plan
    if not plan.success:
        where = ("" if run.out == folder.path else
                 f" (not into {args.out}, which keeps its earlier files)")
        print(f"drake-acrobot: swing-up failed: {plan.solver} ended with {plan.status} "
              f"(cost {plan.cost:.4g}); wrote {run.out / 'result.json'}{where}", file=sys.stderr)
        return EXIT_SOLVE_FAILED
    summary = swingup_summary(plan, run.reports)
    keys = ["success", "solver", "status", "cost", "effort", "duration_s", "knots",
            "solve_time_s", "boundary_error", "dynamics_error_max", "knot_integration_error",
            "replay_final_error", "replay_drift_time_s"]
    if args.track:
        keys += ["closed_loop_final_error", "closed_loop_settle_time_s"]
    print(_json({"out": str(run.out), **{k: summary[k] for k in keys},
                 "goal_turns": list(plan.problem.goal_turns)}))
    for note in plan.notes:
        print(f"drake-acrobot: note: {note}", file=sys.stderr)
    if plan.knots_meet_tolerance is False:
        print(f"drake-acrobot: warning: a segment misses its next knot by "
              f"{plan.knot_integration_error:.3g} (> --mesh-tolerance {plan.knot_tolerance:g}) "
              f"when integrated on its own; more --knots or --starts may help", file=sys.stderr)
    if run.landed is False:
        print("drake-acrobot: the closed loop did not end upright", file=sys.stderr)
        return EXIT_CHECK_FAILED
    return 0


def cmd_analyze(args) -> int:
    from .control import analyze_equilibrium

    params = params_from_args(args)
    results = [analyze_equilibrium(params, name) for name in ("upright", "hanging")]
    if args.json:
        print(json.dumps({"params": params.to_dict(),
                          "equilibria": [r.to_dict() for r in results]}, indent=2))
    else:
        for r in results:
            eig = ", ".join(f"{z.real:+.4f}{z.imag:+.4f}j" for z in r.eigenvalues)
            print(f"{r.name}: eigenvalues (1/s) {eig}")
            print(f"  unstable: {len(r.unstable)}; controllability rank {r.rank} of "
                  f"{r.state_dimension} ({'controllable' if r.controllable else 'NOT'}); "
                  f"singular values min/max {r.min_over_max:.3e}; "
                  f"plant vs model A,B mismatch {r.linearization_mismatch:.1e}")
    return 0


def _add_out_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True,
                   help="output folder: new, empty, or an earlier drake-acrobot output (replaced "
                        "whole); a folder holding anything else needs --force")
    p.add_argument("--force", action="store_true",
                   help="write into a folder that holds other files: the run's files replace "
                        "those of the same names, every other file stays")


def cmd_robustness(args) -> int:
    from .pipeline import run_robustness
    from .robustness import Protocol, describe_solves

    params = params_from_args(args)
    protocol = Protocol(values=args.values, repetitions=args.repetitions,
                        perturbations=args.perturbations, seed=args.seed)
    if args.workers is not None and not 0 <= args.workers <= 256:
        raise AcrobotError(f"--workers must be from 0 to 256, got {args.workers}")
    from .strategy import QUICK

    run = run_robustness(params, args.controller, args.out, protocol=protocol,
                         criteria=args.criteria, scheduler=args.scheduler,
                         workers=args.workers, force=args.force, progress=progress,
                         strategy=QUICK if args.quick else None)
    s = run.scores
    progress("scores: " + ", ".join(f"{c} {v['score']:.3f}" for c, v in s["criteria"].items())
             + f"; overall {s['overall']:.3f}")
    timing = {}
    if "solves" in s:
        progress(describe_solves(s["solves"]))
        timing = {"solves": s["solves"]}
    print(_json({"out": str(run.out), "resumed": run.resumed, "overall": s["overall"],
                 **{c: v["score"] for c, v in s["criteria"].items()}, **timing}))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="drake-acrobot", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("verify", help="cross-check the equations of motion against the plant")
    p.add_argument("--links", type=_links,
                   help=f"random chains of this many links, {MIN_LINKS} to {MAX_LINKS} "
                        "(default 2)")
    p.add_argument("--urdf", help="check the chain read from this URDF against its own plant")
    p.add_argument("--gravity", type=float, default=9.81, help="m/s^2, with --urdf")
    p.add_argument("--samples", type=int, default=300,
                   help="random states, 1 to 20000 (default 300)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=cmd_verify)

    p = sub.add_parser("simulate", help="passive simulation in a Drake Simulator")
    add_model_arguments(p, torque_default=None)
    p.add_argument("--q0", type=float, nargs="+", help="initial angles, rad (default pi/3, 0..)")
    p.add_argument("--v0", type=float, nargs="+", help="initial speeds, rad/s (default 0)")
    p.add_argument("--duration", type=float, default=10.0, help="s (default 10)")
    p.add_argument("--accuracy", type=float, default=1e-10, help="integrator target accuracy")
    p.add_argument("--sample-dt", type=float, default=0.01, help="logging period, s")
    _add_out_arguments(p)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("analyze", help="eigenvalues and controllability at the equilibria")
    add_model_arguments(p, torque_default=None)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_analyze)

    from .solvers import SOLVER_NAMES

    p = sub.add_parser("swingup", help="plan the swing-up by DirectCollocation and replay it")
    add_model_arguments(p, torque_default=DEFAULT_TORQUE_LIMIT)
    _add_out_arguments(p)
    p.add_argument("--solver", default="auto", choices=SOLVER_NAMES, type=str.lower,
                   help="NLP solver (default auto: snopt, else ipopt, else nlopt)")
    p.add_argument("--knots", type=int,
                   help="collocation knots, 3 to 401 (default: 12 per second of the duration "
                   "for 2 links, 20 for more, plus one: 49 and 81 at 4 s)")
    p.add_argument("--duration", type=float,
                   help="fixed duration, s, at most 60 (default 4 s * sqrt(mean link length / "
                        "1 m): 4 s for the note's chains)")
    p.add_argument("--min-duration", type=float, help="free duration: lower bound, s")
    p.add_argument("--max-duration", type=float, help="free duration: upper bound, s")
    p.add_argument("--duration-weight", type=float, default=0.0,
                   help="cost per second of duration (free duration only)")
    p.add_argument("--angle-bound", type=float, help="|q2..qn| bound, rad")
    p.add_argument("--speed-bound", type=float, help="|v| bound, rad/s")
    p.add_argument("--goal-turns", nargs="+", metavar="K",
                   help="the goal's elbow angles in whole revolutions, one per elbow (q2 = 2 pi "
                        "K, ...: the same upright pose for continuous joints; default 0), or "
                        "'any': plan every elbow's -1, 0 and +1 and keep the cheapest (3 plans "
                        "for 2 links, 9 for 3; the chosen goal is in result.json)")
    p.add_argument("--mesh-tolerance", type=_number_or_none("--mesh-tolerance"),
                   default=DEFAULT_MESH_TOLERANCE,
                   help="move the knots until each segment, integrated on its own, lands "
                        "within this of the next knot (rad, rad/s; default "
                        f"{DEFAULT_MESH_TOLERANCE:g}), or 'none': uniform knots (faster; "
                        "a segment or two may miss by 0.1 rad or more)")
    p.add_argument("--reject-miss", type=_number_or_none("--reject-miss"),
                   default=DEFAULT_REJECT_MISS,
                   help="a plan whose knots still miss the model by more than this after the "
                        f"mesh (rad, rad/s; default {DEFAULT_REJECT_MISS:g}) is no swing-up: "
                        "it is planned again on four times the segments where a swing-up within "
                        "the effort limits is found there, else it fails (exit 3); 'none': "
                        "keep it with a warning")
    p.add_argument("--workers", type=int,
                   help="processes for the multi-start (default: one per core)")
    p.add_argument("--quick", action="store_true",
                   help="fewer starts, local search at 2 links only: a good plan sooner, not "
                        "always the best one (2-link at 4 s: about 5 s instead of 10-15 s; with 3 "
                        "or 4 links its plans cost 1.6-2.1 times the default's)")
    p.add_argument("--starts", type=int,
                   help="a deeper search: this many starts on the first elbow (the straight line "
                        "and its perturbations, every other one turning the elbow a revolution), "
                        "each from every effort-limit continuation (default 6 for 2 links, 10 "
                        "for more)")
    p.add_argument("--hops", type=int, default=0,
                   help="a deeper search: after local search, shake the cheapest optimum "
                        "this many times and re-solve, following any cheaper landing "
                        "(basin hopping; 3 links: about 2 s per hop on 2 cores; default 0)")
    p.add_argument("--direct-starts", type=int, default=0, metavar="N",
                   help="a wider search: N more starts, perturbed straight lines solved at once "
                        "on the problem's grid at the effort limits, as an expert's multi-start "
                        "does (2 links: N = 24 about doubles the time; default 0)")
    p.add_argument("--budget", type=float, metavar="SECONDS",
                   help="a deeper search for about this long: after the search, rounds of new "
                        "starts and hops until SECONDS have passed since it began (the round "
                        "under way and the polish still finish; the plan then depends on how "
                        "many rounds fit: on the machine and its load; default: none)")
    p.add_argument("--no-animation", action="store_true",
                   help="skip animation.gif/.mp4 and meshcat.html")
    p.add_argument("--track", action="store_true",
                   help="also replay in closed loop: TVLQR on the plan, then LQR balance")
    p.add_argument("--extra-time", type=float,
                   help=f"with --track: closed-loop run past the plan's end, s, at most "
                        f"{MAX_EXTRA_TIME:g} (default {DEFAULT_EXTRA_TIME:g})")
    p.add_argument("--upright-tolerance", type=float,
                   help="with --track: |wrapped state error| counted as upright (default "
                        f"{DEFAULT_UPRIGHT_TOLERANCE:g})")
    p.set_defaults(func=cmd_swingup)

    from .controllers import CONTROLLERS
    from .robustness import CRITERIA

    p = sub.add_parser("robustness", help="score a controller on the double_pendulum project's "
                                          "robustness protocol (a Dask sweep)")
    add_model_arguments(p, torque_default=DEFAULT_TORQUE_LIMIT)
    p.add_argument("--controller", default="tvlqr", choices=CONTROLLERS,
                   help="the controller to score (default tvlqr)")
    p.add_argument("--criteria", nargs="+", choices=CRITERIA,
                   help="criteria to run (default all six)")
    p.add_argument("--values", type=int, default=21,
                   help="points per swept range (default 21, the protocol's)")
    p.add_argument("--repetitions", type=int, default=10,
                   help="runs per noise level (default 10)")
    p.add_argument("--perturbations", type=int, default=50,
                   help="perturbation profiles (default 50)")
    p.add_argument("--seed", type=int, default=0, help="of every random draw (default 0)")
    p.add_argument("--scheduler", help="address of an existing Dask scheduler "
                                       "(default: an embedded cluster, a process per core)")
    p.add_argument("--workers", type=int,
                   help="embedded cluster's processes (default one per core; 0: no Dask)")
    p.add_argument("--out", required=True,
                   help="output folder; each case is kept in it as it finishes, and the same "
                        "command on it resumes an interrupted sweep")
    p.add_argument("--force", action="store_true",
                   help="write into a folder that holds other files (they are kept)")
    p.add_argument("--quick", action="store_true",
                   help="plan the controller's nominal swing-up with the quick strategy")
    p.set_defaults(func=cmd_robustness)
    return parser


class Terminated(BaseException):
    """SIGTERM, raised where the program is, so that it stops as Ctrl-C does: temporary
    folders removed, worker processes stopped."""


def _terminate(_signum, _frame):
    raise Terminated()


EXIT_INTERRUPTED = 130  # 128 + SIGINT
EXIT_TERMINATED = 143  # 128 + SIGTERM


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return args.func(args)
    except AcrobotError as err:
        print(f"drake-acrobot: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("drake-acrobot: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Terminated:
        print("drake-acrobot: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    finally:
        signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
