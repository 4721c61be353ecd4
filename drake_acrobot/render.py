"""Plots, frame strips, animations and Meshcat recordings, all off-screen.

Matplotlib runs on its non-interactive Agg backend, so nothing here needs a
display. Drawing convention: the motion plane is x (right) by z (up); with every axis
-y and ``theta_k = q_1 + ... + q_k`` the end of link k is at
``x = sum l_i sin(theta_i)``, ``z = -sum l_i cos(theta_i)``
(:func:`~drake_acrobot.dynamics.joint_positions`).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .dynamics import ChainDynamics, joint_positions  # noqa: E402
from .params import AcrobotParams  # noqa: E402


def _draw_pose(ax, params: AcrobotParams, q, alpha: float = 1.0) -> None:
    pts = joint_positions(params, q)
    ax.plot(pts[:, 0], pts[:, 1], "-", color="tab:blue", lw=2.5, alpha=alpha)
    ax.plot(pts[0, 0], pts[0, 1], "o", color="tab:red", ms=7, alpha=alpha)
    ax.plot(pts[1:-1, 0], pts[1:-1, 1], "o", color="tab:green", ms=7, alpha=alpha)
    ax.plot(pts[-1, 0], pts[-1, 1], "o", color="navy", ms=7, alpha=alpha)


def _setup_axes(ax, params: AcrobotParams) -> None:
    reach = 1.1 * chain_reach(params)
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="0.85", lw=0.8, zorder=0)
    ax.set_xticks([])
    ax.set_yticks([])


def save_frame_strip(
    params: AcrobotParams, t: np.ndarray, x: np.ndarray, path: str | Path, *, frames: int = 6
) -> Path:
    """A row of ``frames`` poses at evenly spaced times, like the note's figures."""
    n = params.n_links
    idx = np.linspace(0, len(t) - 1, frames).round().astype(int)
    fig, axes = plt.subplots(1, frames, figsize=(2.0 * frames, 2.3))
    for ax, k in zip(np.atleast_1d(axes), idx, strict=True):
        _setup_axes(ax, params)
        _draw_pose(ax, params, x[k, :n])
        ax.set_title(f"t = {t[k]:.2f} s", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return Path(path)


def save_passive_plot(result, path: str | Path) -> Path:
    """Joint angles and total-energy error over time for a :class:`SimulationResult`."""
    n = result.params.n_links
    fig, (ax_q, ax_e) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i in range(n):
        ax_q.plot(result.t, result.x[:, i], label=f"q{i + 1}")
    ax_q.set_ylabel("angle (rad)")
    ax_q.legend(loc="upper right")
    ax_q.set_title(f"passive {n}-link acrobot ({result.integrator}, accuracy {result.accuracy:g})")
    ax_e.plot(result.t, result.energy - result.energy[0])
    ax_e.set_ylabel("E(t) - E(0) (J)")
    ax_e.set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return Path(path)


def _time_grid(t_end: float, dt: float) -> np.ndarray:
    return np.linspace(0.0, t_end, int(round(t_end / dt)) + 1)


def sample_trajectory(traj, t: np.ndarray) -> np.ndarray:
    """Values of a Drake trajectory at times ``t``, shape (len(t), rows)."""
    return np.array([traj.value(ti).ravel() for ti in t])


def save_swingup_plots(plan, replays: dict, folder: str | Path) -> list[Path]:
    """angles.png, speeds.png, torques.png, energy.png: the plan against each replay.

    ``replays`` maps a label ("open loop", "closed loop") to a SimulationResult.
    """
    folder = Path(folder)
    p = plan.problem.params
    model = ChainDynamics(p)
    n = p.n_links
    t = _time_grid(plan.duration_s, 0.01)
    xp = sample_trajectory(plan.x_trajectory, t)
    up = sample_trajectory(plan.u_trajectory, t)
    panels = {
        "angles": ([xp[:, i] for i in range(n)], [f"q{i + 1}" for i in range(n)], "angle (rad)",
                   lambda r: [r.x[:, i] for i in range(n)]),
        "speeds": ([xp[:, n + i] for i in range(n)], [f"v{i + 1}" for i in range(n)],
                   "speed (rad/s)", lambda r: [r.x[:, n + i] for i in range(n)]),
        "torques": ([up[:, k] for k in range(p.n_inputs)], [f"u{j}" for j in p.actuated_joints],
                    "torque (N*m)", lambda r: [r.u[:, k] for k in range(p.n_inputs)]),
        "energy": ([np.array([model.total_energy(x) for x in xp])], ["E"],
                   "total energy (J)",
                   lambda r: [r.energy]),
    }
    paths = []
    styles = {"open loop": "--", "closed loop": ":"}
    for name, (planned, labels, ylabel, replay_series) in panels.items():
        fig, ax = plt.subplots(figsize=(8, 4))
        for k, (series, label) in enumerate(zip(planned, labels, strict=True)):
            ax.plot(t, series, color=f"C{k}", lw=2, label=f"{label} plan")
            for rname, result in replays.items():
                ax.plot(result.t, replay_series(result)[k], styles.get(rname, "-."),
                        color=f"C{k}", lw=1.2, label=f"{label} {rname}")
        if name == "torques":
            for k, limit in enumerate(p.torque_limit):
                for sign in (() if limit is None else (-1, 1)):
                    ax.axhline(sign * limit, color=f"C{k}", lw=0.8, ls=":")
        if name == "angles":
            ax.axhline(np.pi, color="0.7", lw=0.8, ls=":")
        ax.axvline(plan.duration_s, color="0.8", lw=0.8)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(ylabel)
        ax.set_title(f"{n}-link swing-up: {name}, plan vs replay")
        ax.legend(loc="best", fontsize=7, ncol=2)
        fig.tight_layout()
        path = folder / f"{name}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths


def save_animation(
    params: AcrobotParams, t: np.ndarray, x: np.ndarray, path: str | Path, *, fps: int = 25,
    title: str = "",
) -> Path:
    """Animate the motion to ``path``: ``.gif`` (Pillow) or ``.mp4`` (needs ffmpeg)."""
    from matplotlib import animation

    path = Path(path)
    frames_t = np.arange(0.0, t[-1] + 1e-9, 1.0 / fps)
    idx = np.searchsorted(t, frames_t).clip(0, len(t) - 1)
    fig, ax = plt.subplots(figsize=(4, 4))
    _setup_axes(ax, params)
    (line,) = ax.plot([], [], "-o", color="tab:blue", lw=2.5, mfc="navy", ms=6)
    label = ax.text(0.02, 0.95, "", transform=ax.transAxes, fontsize=9)
    ax.set_title(title, fontsize=9)

    def draw(k):
        pts = joint_positions(params, x[idx[k], : params.n_links])
        line.set_data(pts[:, 0], pts[:, 1])
        label.set_text(f"t = {frames_t[k]:.2f} s")
        return line, label

    anim = animation.FuncAnimation(fig, draw, frames=len(frames_t), blit=True)
    if path.suffix == ".mp4":
        writer = animation.FFMpegWriter(fps=fps)
    else:
        writer = animation.PillowWriter(fps=fps)
    anim.save(str(path), writer=writer, dpi=72)
    plt.close(fig)
    return path


def ffmpeg_available() -> bool:
    """Whether matplotlib can write MP4 here."""
    from matplotlib import animation

    return animation.FFMpegWriter.isAvailable()


def save_meshcat_html(params: AcrobotParams, t: np.ndarray, x: np.ndarray, path: str | Path
                      ) -> Path:
    """A self-contained Meshcat recording of the motion (``Meshcat.StaticHtml``), framed on the
    chain: the camera looks along +y at the shoulder from far enough to see the whole reach
    (hanging and upright), with Meshcat's ground grid moved to just below the lowest point
    the chain can reach, so that nothing swings through it."""
    import logging

    from pydrake.geometry import Meshcat, MeshcatVisualizer
    from pydrake.math import RigidTransform
    from pydrake.systems.framework import DiagramBuilder

    from .plant import load_acrobot

    builder = DiagramBuilder()
    model = load_acrobot(params=params, builder=builder)
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.WARNING)  # not "Meshcat listening for connections at ..."
    try:
        meshcat = Meshcat()
    finally:
        drake_log.setLevel(level)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, model.scene_graph, meshcat)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = model.plant.GetMyMutableContextFromRoot(context)
    visualizer.StartRecording(set_transforms_while_recording=False)
    for ti, xi in zip(t, x, strict=True):
        context.SetTime(float(ti))
        model.plant.SetPositions(plant_context, xi[: params.n_links])
        diagram.ForcedPublish(context)
    visualizer.StopRecording()
    visualizer.PublishRecording()
    reach = chain_reach(params)
    meshcat.SetCameraPose(np.array([0.0, -CAMERA_DISTANCE * reach, 0.0]), np.zeros(3))
    meshcat.SetTransform("/Grid", RigidTransform([0.0, 0.0, -1.05 * reach]))
    meshcat.SetProperty("/Axes", "visible", False)
    Path(path).write_text(meshcat.StaticHtml())
    return Path(path)


CAMERA_DISTANCE = 1.6
"""Meshcat's camera distance from the shoulder, in reaches of the chain: its default
perspective camera sees 75 degrees vertically, so the half-height in view is 0.77 times the
distance, 1.23 reaches here: the whole chain, hanging or upright, with a margin."""


def chain_reach(params: AcrobotParams) -> float:
    """The farthest the chain reaches from its shoulder, m (the links' lengths, and any centre
    of mass beyond them, in a straight line), plus the mass spheres' radius."""
    reach = 0.0
    for length, com in zip(params.lengths, params.com, strict=True):
        reach += max(length, abs(com))
    from .urdf import mass_radius

    return reach + mass_radius(params)


LEADERBOARD_V2 = {"History SAC": 0.751, "AR-EAPO": 0.727, "EvolSAC": 0.687, "TVLQR (DFKI)": 0.607,
                  "iLQR MPC": 0.343}
"""The DFKI robustness leaderboard's overall scores (acrobot, v2), for reference lines."""


def save_robustness_plots(results, summary: dict, folder: str | Path, *, title: str = "",
                          leaderboard: dict | None = None) -> list[Path]:
    """``scores.png`` (a bar per criterion and the overall score, the leaderboard's overall
    scores as lines where given) and ``criteria.png`` (success against the swept value, a panel
    per criterion; the model criterion as a grid of parameters by value)."""
    folder = Path(folder)
    criteria = list(summary["criteria"])
    fig, ax = plt.subplots(figsize=(8, 4))
    names = criteria + ["overall"]
    values = [summary["criteria"][c]["score"] for c in criteria] + [summary["overall"]]
    ax.bar(range(len(names)), values, color=["C0"] * len(criteria) + ["C3"])
    for k, v in enumerate(values):
        ax.text(k, v + 0.01, f"{v:.3f}", ha="center", fontsize=8)
    for k, (label, score) in enumerate((leaderboard or {}).items()):
        ax.axhline(score, color=f"C{k + 4}", lw=0.8, ls="--", label=f"{label} {score:.3f}")
    ax.set_xticks(range(len(names)), [n.replace("_", "\n") for n in names], fontsize=8)
    ax.set_ylim(0, 1.08)
    ax.set_ylabel("score (success fraction)")
    ax.set_title(title or "robustness scores", fontsize=9)
    if leaderboard:
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    scores_png = folder / "scores.png"
    fig.savefig(scores_png, dpi=100)
    plt.close(fig)

    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    for ax, criterion in zip(axes.ravel(), list(criteria) + [None] * 6, strict=False):
        if criterion is None:
            ax.axis("off")
            continue
        rows = [r for r in results if r["criterion"] == criterion]
        if criterion == "model":
            params = list(dict.fromkeys(r["name"] for r in rows))
            width = max(r["index"] for r in rows) + 1
            grid = np.full((len(params), width), np.nan)
            for r in rows:
                grid[params.index(r["name"]), r["index"]] = r["success"]
            ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
            ax.set_yticks(range(len(params)), params, fontsize=7)
            ax.set_xlabel("value index (low to high)")
        else:
            levels = {}
            for r in rows:
                levels.setdefault(r["value"], []).append(r["success"])
            xs = sorted(levels)
            ax.plot(xs, [np.mean(levels[x]) for x in xs], "o-", ms=3)
            ax.set_ylim(-0.05, 1.05)
            ax.set_xlabel({"measurement_noise": "speed noise sigma (rad/s)",
                           "u_noise": "torque noise sigma (N*m)",
                           "u_responsiveness": "torque response k",
                           "delay": "delay (s)", "perturbation": "profile"}.get(criterion,
                                                                                  criterion))
            ax.set_ylabel("success fraction")
        score = summary["criteria"][criterion]["score"]
        ax.set_title(f"{criterion}: {score:.3f}", fontsize=9)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    criteria_png = folder / "criteria.png"
    fig.savefig(criteria_png, dpi=100)
    plt.close(fig)
    return [scores_png, criteria_png]
