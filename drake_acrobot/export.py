"""Write a run's files into an output folder, whole or not at all."""

from __future__ import annotations

from pathlib import Path

from . import render
from .results import atomic_output_dir, state_header, write_csv, write_json


def export_passive(result, out: str | Path) -> Path:
    """``trajectory.csv``, ``passive.png`` (angles and energy), ``frames.png``, ``result.json``."""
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
    return Path(out)
