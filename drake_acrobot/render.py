"""Plots, frame strips, animations and Meshcat recordings, all off-screen.

Matplotlib runs on its non-interactive Agg backend, so nothing here needs a
display. Drawing convention: the motion plane is x (right) by z (up); with
``theta_k = q_1 + ... + q_k`` the tip of link k is at
``x = sum l_i sin(theta_i)``, ``z = -sum l_i cos(theta_i)``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .params import AcrobotParams  # noqa: E402


def joint_positions(params: AcrobotParams, q) -> np.ndarray:
    """(n+1, 2) array of [x, z] (m): the shoulder, then each link's tip."""
    theta = np.cumsum(np.asarray(q, dtype=float))
    steps = np.column_stack([np.sin(theta), -np.cos(theta)]) * np.asarray(params.lengths)[:, None]
    return np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])


def _draw_pose(ax, params: AcrobotParams, q, alpha: float = 1.0) -> None:
    pts = joint_positions(params, q)
    ax.plot(pts[:, 0], pts[:, 1], "-", color="tab:blue", lw=2.5, alpha=alpha)
    ax.plot(pts[0, 0], pts[0, 1], "o", color="tab:red", ms=7, alpha=alpha)
    ax.plot(pts[1:-1, 0], pts[1:-1, 1], "o", color="tab:green", ms=7, alpha=alpha)
    ax.plot(pts[-1, 0], pts[-1, 1], "o", color="navy", ms=7, alpha=alpha)


def _setup_axes(ax, params: AcrobotParams) -> None:
    reach = 1.1 * sum(params.lengths)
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
