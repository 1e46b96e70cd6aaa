"""Figures like the paper's: goal vs actual (Fig. 3), error against gait phase (Fig. 4),
the course timeline (Fig. 6), and confusion matrices. All use matplotlib's Agg backend
and write PNG files; each function returns the path it wrote. Needs only matplotlib
(``pip install "hexfeat[plots]"``): the gait phase and the servo error on the window
grid come from the core (:func:`hexfeat.window_error`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import numpy.typing as npt
from matplotlib.patches import Patch

from hexfeat.errors import GaitPhaseError
from hexfeat.evaluation.confusion import table_path
from hexfeat.features.servo import FeatureConfig, gait_phase, window_error

if TYPE_CHECKING:
    from hexfeat.evaluation.calibration import Reliability
    from hexfeat.evaluation.confusion import ConfusionTable
    from hexfeat.io.recording import Recording

__all__ = [
    "TERRAIN_COLORS",
    "gait_phase_deg",
    "plot_confusion",
    "plot_confusions",
    "plot_gait_phase",
    "plot_goal_actual",
    "plot_reliability",
    "plot_timeline",
]

TERRAIN_COLORS: dict[str, str] = {
    "concrete": "#7f7f7f",
    "grass": "#2ca02c",
    "mulch": "#8c564b",
    "rocks": "#1f77b4",
    "free": "#d62728",
    "rocks+mulch": "#9467bd",
}


def _color(label: str, i: int = 0) -> str:
    return TERRAIN_COLORS.get(label, f"C{i % 10}")


def _servo_times(rec: Recording, s: int) -> npt.NDArray[np.float64]:
    return rec.t if rec.t.ndim == 1 else rec.t[:, s]


def gait_phase_deg(
    goal_ref: npt.ArrayLike, fs: float = 100.0, period_s: float = 0.9
) -> npt.NDArray[np.float64]:
    """Gait phase (degrees, NaN where unused) of a reference goal sampled at ``fs``.

    :func:`hexfeat.gait_phase` with ``FeatureConfig(fs=fs, gait_period=period_s)``, kept
    for existing callers; all NaN when ``goal_ref`` has no minimum.
    """
    g = np.asarray(goal_ref, dtype=np.float64)
    try:
        return gait_phase(g, FeatureConfig(fs=fs, gait_period=period_s))
    except GaitPhaseError:
        return np.full(g.shape, np.nan)


def _phase_and_error(
    rec: Recording, servo: int, seconds: float, cfg: FeatureConfig
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], float]:
    """Gait phase and error of ``servo`` over back-to-back windows of the first
    ``seconds`` (as the features see them), and the seconds covered."""
    t = rec.t if rec.t.ndim == 2 else rec.t[:, None]
    lo, hi = float(t[0].max()), float(t[-1].min())
    phases, errors = [], []
    for start in np.arange(lo, min(hi, lo + seconds) - cfg.window_s, cfg.window_s):
        try:
            _, e, phi = window_error(rec.t, rec.goal, rec.actual, float(start), cfg)
        except GaitPhaseError:  # the robot stood still in this window
            continue
        phases.append(phi)
        errors.append(e[:, servo])
    if not phases:
        return np.empty(0), np.empty(0), 0.0
    phi_all, err_all = np.concatenate(phases), np.concatenate(errors)
    ok = np.isfinite(phi_all)
    return phi_all[ok], err_all[ok], len(phases) * cfg.window_s


def plot_goal_actual(
    rec: Recording, path: str | Path, seconds: float = 3.0, start_s: float | None = None
) -> Path:
    """Fig. 3-like: goal and actual position of each recorded servo over ``seconds``."""
    names = rec.servos
    t0 = float(_servo_times(rec, 0)[0]) if start_s is None else start_s
    cols = 2 if rec.n_servos > 1 else 1
    rows = (rec.n_servos + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(10, 2.2 * rows), sharex=True, squeeze=False)
    for s in range(rec.n_servos):
        ax = axes[s % rows][s // rows]
        t = _servo_times(rec, s)
        sel = (t >= t0) & (t <= t0 + seconds)
        # Both registers are read at the same 20 Hz sample times: draw them alike, as
        # samples joined by lines (a step plot would make the goal look delayed).
        ax.plot(
            t[sel] - t0, rec.goal[sel, s], "s-", color="k", ms=2.0, lw=1.0, label="goal position"
        )
        ax.plot(t[sel] - t0, rec.actual[sel, s], "o-", color="C3", ms=2.5, lw=0.9, label="actual")
        ax.set_title(names[s], fontsize=9)
        ax.set_ylabel("position (AX-12 ticks)", fontsize=8)
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.3)
    for c in range(cols):
        axes[rows - 1][c].set_xlabel("time (s)", fontsize=8)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="upper right", ncol=2)
    fig.suptitle(
        f"Goal and actual servo positions read at 20 Hz, {rec.terrain} ({rec.location})",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    return _save(fig, path)


def plot_gait_phase(
    recordings: Sequence[Recording],
    path: str | Path,
    servo: int = 1,
    seconds: float = 20.0,
    config: FeatureConfig | None = None,
) -> Path:
    """Fig. 4-like: servo error against gait phase, one panel per recording (terrain),
    with the ``config.n_phase_bins`` bin edges drawn. Phase and error are those of the
    feature windows (:func:`hexfeat.window_error`) over the first ``seconds``."""
    cfg = config if config is not None else FeatureConfig()
    n_bins = cfg.n_phase_bins
    edges = np.linspace(0.0, 360.0, n_bins + 1)
    n = len(recordings)
    fig, axes = plt.subplots(1, n, figsize=(4.0 * n, 3.4), sharey=True, squeeze=False)
    for i, rec in enumerate(recordings):
        ax = axes[0][i]
        phi, err, covered = _phase_and_error(rec, servo, seconds, cfg)
        ax.plot(
            phi,
            err,
            ".",
            ms=1.5,
            color=_color(rec.terrain, i),
            alpha=0.5,
            label=f"{rec.terrain}, {covered:.0f} s",
        )
        for e in edges:
            ax.axvline(e, color="0.6", lw=0.6, ls="--")
        b = np.minimum((phi * n_bins / 360.0).astype(int), n_bins - 1)
        means = np.array([err[b == k].mean() if np.any(b == k) else np.nan for k in range(n_bins)])
        ax.stairs(means, edges, baseline=None, color="k", lw=1.3, label="bin mean")
        ax.set_xlim(0, 360)
        ax.set_xticks(np.arange(0, 361, 90))
        ax.set_title(f"{rec.terrain} ({rec.location})", fontsize=9)
        ax.set_xlabel("gait phase (degrees)", fontsize=8)
        ax.tick_params(labelsize=8)
        ax.legend(fontsize=7, loc="lower left", markerscale=5)
    axes[0][0].set_ylabel(f"error actual − goal, {recordings[0].servos[servo]} (ticks)", fontsize=8)
    fig.suptitle(
        f"Servo error against gait phase (phase from "
        f"{recordings[0].servos[cfg.phase_servo]}'s goal), {n_bins} phase bins (dashed edges)",
        fontsize=10,
    )
    fig.tight_layout()
    return _save(fig, path)


def plot_timeline(
    window_time_s: npt.ArrayLike,
    predicted: Sequence[str],
    patches: Sequence[dict[str, Any]],
    path: str | Path,
    classes: Sequence[str] | None = None,
    note: str = "",
    window_s: float | None = None,
) -> Path:
    """Fig. 6-like: predicted class of each window (at its centre time) along the course,
    above the true patches (``t_start_s``/``t_end_s``/``terrain`` dicts); ``note`` is
    added to the title, ``window_s`` (default ``FeatureConfig().window_s``) to the
    caption."""
    win_s = window_s if window_s is not None else FeatureConfig().window_s
    tw = np.asarray(window_time_s, dtype=np.float64)
    pred = [str(p) for p in predicted]
    names = (
        list(classes)
        if classes is not None
        else sorted(set(pred) | {str(p["terrain"]) for p in patches})
    )
    level = {c: i for i, c in enumerate(names)}
    fig, (ax, axt) = plt.subplots(
        2, 1, figsize=(10, 4.2), sharex=True, gridspec_kw={"height_ratios": [3, 1]}
    )
    for c in names:
        sel = np.array([p == c for p in pred], dtype=bool)
        if sel.any():
            ax.scatter(
                tw[sel], [level[c]] * int(sel.sum()), color=_color(c, level[c]), s=18, label=c
            )
    ax.set_yticks(range(len(names)))
    ax.set_yticklabels(names, fontsize=8)
    ax.set_ylabel("predicted", fontsize=8)
    ax.set_ylim(-0.6, len(names) - 0.4)
    for p in patches:
        if p.get("t_start_s") is None:
            continue
        t0, t1 = float(p["t_start_s"]), float(p["t_end_s"])
        terr = str(p["terrain"])
        axt.axvspan(t0, t1, color=_color(terr, level.get(terr, 0)), alpha=0.85)
        axt.text((t0 + t1) / 2, 0.5, terr, ha="center", va="center", fontsize=8, color="w")
        for a in (ax, axt):
            a.axvline(t0, color="k", lw=0.5, ls=":")
    axt.set_yticks([])
    axt.set_ylabel("actual", fontsize=8)
    axt.set_xlabel("time along the course (s)", fontsize=8)
    handles = [Patch(color=_color(c, level[c]), label=c) for c in names]
    ax.legend(
        handles=handles, fontsize=7, loc="lower left", bbox_to_anchor=(0, 1.0), ncol=len(names)
    )
    ax.grid(axis="y", alpha=0.3)
    fig.suptitle(
        f"Terrain predicted along the course (one dot per {win_s:g} s window, at its centre) "
        "against the patch under the front feet" + (f"\n{note}" if note else ""),
        fontsize=10,
    )
    fig.tight_layout()
    return _save(fig, path)


def plot_confusion(table: ConfusionTable, path: str | Path) -> Path:
    """A confusion matrix as the paper lays it out: columns actual, rows predicted,
    precision in the right margin and recall in the bottom one."""
    names = table.classes
    n = len(names)
    m = table.matrix.astype(np.float64)
    col = m.sum(axis=0, keepdims=True)
    share = np.divide(m, col, out=np.zeros_like(m), where=col > 0)
    fig, ax = plt.subplots(figsize=(1.3 * n + 2.6, 1.0 * n + 2.0))
    ax.imshow(share, cmap="Blues", vmin=0.0, vmax=1.0)
    for i in range(n):
        for j in range(n):
            ax.text(
                j,
                i,
                str(int(m[i, j])),
                ha="center",
                va="center",
                fontsize=9,
                color="w" if share[i, j] > 0.6 else "k",
            )
        ax.text(n - 0.2, i, f"{100 * table.precision[i]:.1f} %", ha="left", va="center", fontsize=9)
    for j in range(n):
        ax.text(j, n - 0.3, f"{100 * table.recall[j]:.1f} %", ha="center", va="top", fontsize=9)
    ax.text(
        n - 0.2, n - 0.3, f"accuracy\n{100 * table.accuracy:.1f} %", ha="left", va="top", fontsize=9
    )
    ax.text(n - 0.2, -0.55, "precision", ha="left", va="bottom", fontsize=9, style="italic")
    ax.text(-0.55, n - 0.3, "recall", ha="right", va="top", fontsize=9, style="italic")
    ax.set_xticks(range(n))
    ax.set_xticklabels(names, fontsize=9, rotation=20)
    ax.set_yticks(range(n))
    ax.set_yticklabels(names, fontsize=9)
    ax.set_xlabel("actual (bottom margin: recall)", fontsize=9)
    ax.set_ylabel("predicted (right margin: precision)", fontsize=9)
    ax.xaxis.set_label_position("top")
    ax.xaxis.tick_top()
    ax.set_xlim(-0.5, n + 0.9)
    ax.set_ylim(n + 0.3, -0.5)
    for side in ("left", "top", "right", "bottom"):
        ax.spines[side].set_visible(False)
    ax.tick_params(length=0)
    ax.set_facecolor("none")
    ax.set_title(table.title, fontsize=9, pad=28)
    fig.tight_layout()
    return _save(fig, path)


def plot_confusions(
    tables: dict[str, ConfusionTable], out_dir: str | Path, suffix: str = ""
) -> list[Path]:
    """Each table as ``confusion_<name><suffix>.png`` in ``out_dir`` (beside the JSON of
    :func:`hexfeat.evaluation.confusion.save_tables`); returns the paths."""
    return [
        plot_confusion(t, table_path(out_dir, name, suffix, "png")) for name, t in tables.items()
    ]


def plot_reliability(curves: dict[str, Reliability], path: str | Path, title: str = "") -> Path:
    """A reliability diagram: per confidence bin, the accuracy against the mean
    confidence of each curve (the diagonal is calibrated), its ECE in the legend."""
    fig, ax = plt.subplots(figsize=(4.6, 4.4))
    ax.plot([0, 1], [0, 1], color="0.6", lw=1, ls="--", label="calibrated")
    for name, r in curves.items():
        used = r.count > 0
        ax.plot(r.confidence[used], r.accuracy[used], marker="o", label=f"{name} (ECE {r.ece:.3f})")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_xlabel("confidence (largest probability)", fontsize=9)
    ax.set_ylabel("accuracy", fontsize=9)
    ax.legend(fontsize=8, loc="upper left")
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def _save(fig: Any, path: str | Path) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p
