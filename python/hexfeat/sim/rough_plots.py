"""Figures of the rough-terrain experiment (matplotlib, Agg backend, PNG files).

- :func:`plot_course`: body progress, roll and pitch over time, both gaits, every start;
- :func:`plot_gait_sequence`: the adaptive gait's leg sequence (which leg is in which
  phase when), like the paper's gait diagram.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.artist import Artist
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from hexfeat.robot.mrva import PENTAPOD_ORDER, PHASES, StepRecord
from hexfeat.sim.rough import RoughRun

__all__ = ["plot_course", "plot_gait_sequence"]

_GAIT_COLORS = {"tripod": "tab:red", "regular": "tab:orange", "adaptive": "tab:blue"}
_PHASE_COLORS = {"lift": "tab:orange", "swing": "gold", "descend": "tab:green", "level": "0.6"}
_PAPER_NAMES = {"FL": "LF", "RR": "RR", "ML": "LM", "FR": "RF", "RL": "LR", "MR": "RM"}


def plot_course(runs: list[RoughRun], path: str | Path, goal_x_m: float | None = None) -> Path:
    """Progress (m), roll and pitch (°) over time of every walk in ``runs`` (one course)."""
    path = Path(path)
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    seen: set[str] = set()
    for r in runs:
        t = r.log["t_s"] - r.log["t_s"][0]
        x = r.log["body_xyz_m"][:, 0] - r.log["body_xyz_m"][0, 0]
        c = _GAIT_COLORS[r.gait]
        label = r.gait if r.gait not in seen else None
        seen.add(r.gait)
        axes[0].plot(t, x, color=c, lw=1.0, label=label)
        axes[1].plot(t, np.degrees(r.log["roll"]), color=c, lw=0.8)
        axes[2].plot(t, np.degrees(r.log["pitch"]), color=c, lw=0.8)
    if goal_x_m is not None:
        axes[0].axhline(goal_x_m, color="k", ls="--", lw=0.8, label="across (from x = 0)")
    axes[0].set_ylabel("body progress (m)")
    axes[1].set_ylabel("roll (°)")
    axes[2].set_ylabel("pitch (°, + nose down)")
    axes[2].set_xlabel("time (s)")
    axes[0].legend(loc="upper left", fontsize=8)
    name = runs[0].course if runs else ""
    axes[0].set_title(f"{name}: open-loop tripod, regular and adaptive pentapod gaits")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_gait_sequence(records: list[StepRecord], path: str | Path, steps: int = 12) -> Path:
    """The first ``steps`` leg steps: one row per leg (paper's order, top to bottom),
    bars coloured by phase; the other five legs stand meanwhile."""
    path = Path(path)
    recs = records[:steps]
    fig, ax = plt.subplots(figsize=(9, 3.2))
    rows = {leg: k for k, leg in enumerate(PENTAPOD_ORDER)}
    t0 = recs[0].t_lift_s if recs else 0.0
    for r in recs:
        y = rows[r.leg]
        edges = [r.t_lift_s, r.t_swing_s, r.t_descend_s, r.t_level_s, r.t_end_s]
        for (a, b), phase in zip(itertools.pairwise(edges), PHASES, strict=True):
            ax.barh(y, b - a, left=a - t0, color=_PHASE_COLORS[phase], edgecolor="none", height=0.6)
        if r.outcome == "contact" and r.t_contact_s is not None:
            ax.plot(r.t_contact_s - t0, y, "kv", ms=4)
        else:
            ax.plot(r.t_level_s - t0, y, "rx", ms=5)
    ax.set_yticks(range(len(PENTAPOD_ORDER)))
    ax.set_yticklabels([f"{_PAPER_NAMES[leg]} ({leg})" for leg in PENTAPOD_ORDER])
    ax.invert_yaxis()
    ax.set_xlabel("time (s)")
    handles: list[Artist] = [Patch(color=c) for c in _PHASE_COLORS.values()]
    labels = list(_PHASE_COLORS)
    handles.append(Line2D([], [], color="k", marker="v", ls=""))
    labels.append("contact felt")
    handles.append(Line2D([], [], color="r", marker="x", ls=""))
    labels.append("no ground in reach")
    ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.25), ncol=6, fontsize=8)
    ax.set_title("Adaptive pentapod gait: one leg at a time, LF–RR–LM–RF–LR–RM")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
