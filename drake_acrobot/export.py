"""Write a run's files into an output folder, whole or not at all."""

from __future__ import annotations

from pathlib import Path

from . import render
from .results import OutputFolder, atomic_output_dir, state_header, write_csv, write_json


def _path(out) -> Path:
    return out.path if isinstance(out, OutputFolder) else Path(out)


def export_passive(result, out: str | Path | OutputFolder) -> Path:
    """``trajectory.csv``, ``passive.png`` (angles and energy), ``frames.png``, ``result.json``,
    into ``out`` (see :class:`~drake_acrobot.results.OutputFolder` for what it may replace)."""
    p = result.params
    with atomic_output_dir(out) as tmp:
        write_csv(tmp / "trajectory.csv", state_header(p.n_links), [result.t, result.x])
        render.save_passive_plot(result, tmp / "passive.png")
        render.save_frame_strip(p, result.t, result.x, tmp / "frames.png")
        write_json(tmp / "result.json", {
            "params": p.to_dict(),
            "x0": result.x[0],
            "duration_s": float(result.t[-1]),
            "integrator": result.integrator,
            "accuracy": result.accuracy,
            "energy_drift_relative": result.energy_drift,
            "energy_scale_J": p.energy_scale,
            "wall_time_s": result.wall_time_s,
        })
    return _path(out)


def swingup_summary(plan, replay_reports: dict | None = None) -> dict:
    """The ``result.json`` content for a plan (and its replays, if any)."""
    p = plan.problem.params
    summary = {
        "params": p.to_dict(),
        "problem": plan.problem.to_dict(),
        "solver": plan.solver,
        "seed_solver": plan.seed_solver,
        "status": plan.status,
        "success": plan.success,
        "cost": plan.cost,
        "cost_units": "N^2 m^2 s: the objective, the integral of u^T u dt over the "
                      "first-order-hold input (+ duration_weight * T for a free duration)",
        "effort": plan.effort if plan.success else None,
        "effort_units": "N^2 m^2 s: the exact integral of u^T u dt over the first-order-hold "
                        "input",
        "duration_s": plan.duration_s,
        "knots": plan.knots,
        "solve_time_s": plan.solve_time_s,
        "iterations": plan.iterations,
        "evaluations": plan.evaluations,
        "work": plan.work,
        "boundary_error": plan.boundary_error,
        "torque_limit_violation_Nm": plan.torque_violation,
        "dynamics_error_midpoint": plan.dynamics_error_midpoint,
        "dynamics_error_max": plan.dynamics_error_max,
        "knot_integration_error": plan.knot_integration_error,
        "knot_integration_error_median": plan.knot_integration_error_median,
        "knot_tolerance": plan.knot_tolerance,
        "knots_meet_tolerance": plan.knots_meet_tolerance,
        "notes": list(plan.notes),
        "least_effort": None if plan.least_effort is None else plan.least_effort.to_dict(),
        "strategy": plan.strategy,
        "optima": list(plan.optima),
        "stages": [s.to_dict() for s in plan.stages],
    }
    for label, report in (replay_reports or {}).items():
        key = label.replace(" ", "_")
        summary[f"replay_{key}"] = report.to_dict()
        if label == "open loop":
            summary["replay_final_error"] = report.final_error
            summary["replay_drift_time_s"] = report.drift_time_s
        if label == "closed loop":
            summary["closed_loop_final_error"] = report.final_error
            summary["closed_loop_settle_time_s"] = report.settle_time_s
    return summary


def export_swingup(plan, out: str | Path | OutputFolder, *, replays: dict | None = None,
                   replay_reports: dict | None = None, animation: bool = True,
                   progress=None) -> Path:
    """Write a plan's files into ``out`` (see :class:`~drake_acrobot.results.OutputFolder` for
    what it may replace; left untouched on error).

    A failed plan writes only ``result.json``. A successful one adds
    ``trajectory.csv`` (knots), ``trajectory_dense.csv`` (1 ms), the PNG plots
    ``angles``, ``speeds``, ``torques``, ``energy``, ``frames``, and with
    ``animation``: ``animation.gif`` (+ ``animation.mp4`` where ffmpeg is found)
    and ``meshcat.html``.
    """
    import numpy as np

    say = progress or (lambda _m: None)
    p = plan.problem.params
    header = state_header(p.n_links, p.actuated_joints)
    with atomic_output_dir(out) as tmp:
        write_json(tmp / "result.json", swingup_summary(plan, replay_reports))
        if plan.success:
            write_csv(tmp / "trajectory.csv", header, [plan.t, plan.x, plan.u])
            t = np.linspace(0.0, plan.duration_s, int(round(plan.duration_s / 1e-3)) + 1)
            t = t + plan.t[0]
            xd = render.sample_trajectory(plan.x_trajectory, t)
            ud = render.sample_trajectory(plan.u_trajectory, t)
            write_csv(tmp / "trajectory_dense.csv", header, [t, xd, ud])
            say("plotting")
            render.save_swingup_plots(plan, replays or {}, tmp)
            render.save_frame_strip(p, t, xd, tmp / "frames.png", frames=7)
            if animation:
                say("writing animation.gif")
                render.save_animation(p, t, xd, tmp / "animation.gif",
                                      title=f"{p.n_links}-link swing-up (plan)")
                if render.ffmpeg_available():
                    render.save_animation(p, t, xd, tmp / "animation.mp4")
                say("writing meshcat.html")
                ts = np.arange(0.0, plan.duration_s + 1e-9, 1 / 30)
                render.save_meshcat_html(p, ts, render.sample_trajectory(plan.x_trajectory, ts),
                                         tmp / "meshcat.html")
    return _path(out)
