"""The swing-up job end to end: plan, replay open loop, optionally close the loop, export."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from .export import export_swingup
from .results import OutputFolder
from .simulate import compare_to_plan, replay_open_loop
from .swingup import DEFAULT_STRATEGY, Strategy, SwingUpProblem, SwingUpResult, plan_swingup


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
) -> SwingUpRun:
    """Plan; if it succeeds, replay it open loop and, with ``track``, in closed loop
    (TVLQR on the plan, then LQR) for ``extra_time`` s past its end; write ``out`` (a path,
    checked before planning, or an :class:`~drake_acrobot.results.OutputFolder`).

    A failed plan writes only ``result.json`` (``success: false``), where it destroys nothing
    (``OutputFolder.for_failure``: ``out`` if it was new or empty, else ``<out>.failed``), and
    is returned as is; ``SwingUpRun.out`` says where.
    """
    folder = OutputFolder(out) if out is not None and not isinstance(out, OutputFolder) else out
    try:
        return _run(problem, solver, strategy, folder, track, extra_time, upright_tolerance,
                    animation, progress or (lambda _m: None))
    except BaseException:
        if folder is not None:
            folder.discard()
        raise


def _run(problem, solver, strategy, folder, track, extra_time, upright_tolerance, animation,
         say) -> SwingUpRun:
    plan = plan_swingup(problem, solver=solver, strategy=strategy,
                        progress=lambda m: say(f"  {m}"))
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
