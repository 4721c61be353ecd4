"""The swing-up job end to end: plan, replay open loop, optionally close the loop, export."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .export import export_swingup
from .results import OutputFolder
from .simulate import compare_to_plan, replay_open_loop
from .swingup import (
    DEFAULT_STRATEGY,
    Strategy,
    SwingUpProblem,
    SwingUpResult,
    plan_cheapest_goal,
    plan_swingup,
)


@dataclass(frozen=True)
class SwingUpRun:
    """A plan, its replays (``"open loop"``, ``"closed loop"``) and their reports."""

    plan: SwingUpResult
    replays: dict = field(default_factory=dict)
    reports: dict = field(default_factory=dict)
    out: Path | None = None

    @property
    def landed(self) -> bool | None:
        """Whether the closed loop ended upright (None without one)."""
        report = self.reports.get("closed loop")
        return None if report is None else report.upright


def run_swingup(
    problem: SwingUpProblem,
    *,
    solver: str = "auto",
    strategy: Strategy = DEFAULT_STRATEGY,
    out: str | Path | OutputFolder | None = None,
    track: bool = False,
    extra_time: float = 5.0,
    upright_tolerance: float = 1e-2,
    animation: bool = True,
    progress: Callable[[str], None] | None = None,
    goal_search: Sequence[int] | None = None,
) -> SwingUpRun:
    """Plan; if it succeeds, replay it open loop and, with ``track``, in closed loop
    (TVLQR on the plan, then LQR) for ``extra_time`` s past its end; write ``out`` (a path,
    checked before planning, or an :class:`~drake_acrobot.results.OutputFolder`).

    A failed plan writes only ``result.json`` (``success: false``), where it destroys nothing
    (``OutputFolder.for_failure``: ``out`` if it was new or empty, else ``<out>.failed``), and
    is returned as is; ``SwingUpRun.out`` says where. ``goal_search`` (elbow revolutions,
    e.g. ``(-1, 0, 1)``): plan every goal they make and keep the cheapest
    (:func:`~drake_acrobot.swingup.plan_cheapest_goal`); None: the problem's own goal.
    """
    folder = OutputFolder(out) if out is not None and not isinstance(out, OutputFolder) else out
    try:
        return _run(problem, solver, strategy, folder, track, extra_time, upright_tolerance,
                    animation, progress or (lambda _m: None), goal_search)
    except BaseException:
        if folder is not None:
            folder.discard()
        raise


def _run(problem, solver, strategy, folder, track, extra_time, upright_tolerance, animation,
         say, goal_search=None) -> SwingUpRun:
    if goal_search is None:
        plan = plan_swingup(problem, solver=solver, strategy=strategy,
                            progress=lambda m: say(f"  {m}"))
    else:
        plan = plan_cheapest_goal(problem, turns=goal_search, solver=solver, strategy=strategy,
                                  progress=lambda m: say(f"  {m}"))
    problem = plan.problem  # the goal it takes (and its knots, if densified)
    if not plan.success:
        if folder is None:
            return SwingUpRun(plan)
        failed = folder.for_failure()
        return SwingUpRun(plan, out=export_swingup(plan, failed))
    say(f"plan found: cost {plan.cost:.4g}, {plan.solve_time_s:.2f} s; replaying open loop")
    params = problem.params
    replay = replay_open_loop(params, u_trajectory=plan.u_trajectory, x0=plan.x[0],
                              duration=plan.duration_s)
    replays = {"open loop": replay}
    reports = {"open loop": compare_to_plan(replay, plan.x_trajectory, problem.x_goal,
                                            plan.duration_s)}
    if track:
        from .control import design_tracking, simulate_closed_loop, upright_report

        say("designing TVLQR tracking and LQR balance on the nominal model")
        tracker = design_tracking(params, plan)
        say(f"closed-loop replay for {plan.duration_s + extra_time:g} s")
        closed = simulate_closed_loop(params, tracker, x0=plan.x[0],
                                      duration=plan.duration_s + extra_time)
        replays["closed loop"] = closed
        report = upright_report(closed, tolerance=upright_tolerance)
        reports["closed loop"] = report
        say(f"closed loop: final error {report.final_error:.2e}, upright from "
            f"{report.settle_time_s} s, peak torque {report.peak_torque:.2f} N*m")
    written = None
    if folder is not None:
        written = export_swingup(plan, folder, replays=replays, replay_reports=reports,
                                 animation=animation, progress=say)
    return SwingUpRun(plan, replays, reports, written)


@dataclass(frozen=True)
class RobustnessRun:
    """A finished robustness sweep: every case's outcome, the scores, where they were written,
    and whether the sweep picked up an interrupted one."""

    results: list
    scores: dict
    out: Path
    resumed: bool
    controller_info: dict = field(default_factory=dict)


def run_robustness(params, controller: str, out, *, protocol=None, criteria=None,
                   scheduler: str | None = None, workers: int | None = None,
                   force: bool = False, progress: Callable[[str], None] | None = None,
                   bar: bool = True, strategy: Strategy | None = None) -> RobustnessRun:
    """The robustness protocol (:mod:`drake_acrobot.robustness`) for ``controller`` on
    ``params``, every case a Dask task (:func:`drake_acrobot.sweep.run_sweep`), kept in
    ``out/cases.jsonl`` as it finishes; then ``scores.json``, ``cases.csv``, ``scores.png``
    and ``criteria.png``. Run again on the same ``out``, an interrupted sweep resumes (the
    controller is designed only if a case is left to run). ``strategy``: how the controller's
    nominal swing-up is planned (default: the package's default strategy)."""
    from .chains import is_dfki_acrobot
    from .controllers import PLANNED, check_controller, make_controller
    from .render import LEADERBOARD_V2, save_robustness_plots
    from .results import SweepFolder, write_csv_rows, write_json
    from .robustness import CRITERIA, Protocol, case_task, protocol_cases, scores
    from .sweep import run_sweep

    say = progress or (lambda _m: None)
    check_controller(controller, params)
    protocol = protocol or Protocol()
    criteria = tuple(CRITERIA if criteria is None else criteria)
    cases = protocol_cases(params, protocol, criteria)  # checks the criteria first
    identity = {"params": params.to_dict(), "controller": controller,
                "protocol": vars(protocol),
                "strategy": "default" if strategy is None else repr(strategy)}
    folder = SweepFolder(out, identity, force=force)
    from .sweep import read_store

    left = len({c.key for c in cases} - set(read_store(folder.store)))
    if folder.resumed:
        say(f"resuming the sweep in {folder.path}: {len(cases) - left} of {len(cases)} cases "
            "kept already")
    law = None
    if left:
        plan = None
        if strategy is not None and controller in PLANNED:
            from .swingup import SwingUpProblem, plan_swingup

            say(f"planning the nominal swing-up for the {controller} controller")
            plan = plan_swingup(SwingUpProblem(params), strategy=strategy)
        law = make_controller(controller, params, dt=protocol.dt, plan=plan, progress=say)
    say(f"{len(cases)} cases of {', '.join(criteria)}, each {protocol.t_final:g} s at "
        f"{protocol.dt * 1e3:g} ms steps")
    results = run_sweep(cases, case_task, store=folder.store, scheduler=scheduler,
                        workers=workers, progress=bar, shared=(params, law, protocol))
    summary = scores(results, criteria)
    leaderboard = LEADERBOARD_V2 if is_dfki_acrobot(params) else None
    with folder.finish() as tmp:
        write_json(tmp / "scores.json", {**summary, "controller": controller,
                                         "params": params.to_dict(), "protocol": vars(protocol),
                                         "cases": results})
        write_csv_rows(tmp / "cases.csv", results)
        save_robustness_plots(results, summary, tmp, leaderboard=leaderboard,
                              title=f"{controller} on the {params.n_links}-link chain")
    return RobustnessRun(results, summary, folder.path, folder.resumed)

