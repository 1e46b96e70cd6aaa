"""``hexfeat classify MODEL LOG...``: stream a log through the classifier as a robot would.

For a servo-feature model LOG is one hexfeat recording CSV (:mod:`hexfeat.io.recording`)
or a ROS 1 bag, ROS 2 bag (folder or ``.db3``) or MCAP file
(:func:`hexfeat.io.rosbag.read_log`: ``--joints`` and ``--goal-topic`` are then required),
pushed ``--chunk`` rows at a time into a :class:`hexfeat.StreamingClassifier`.

For a model carrying a :class:`hexfeat.FeatureSet` (e.g. the BorealTC model of
``hexfeat evaluate-borealtc --export``) each LOG is one sensor, ``NAME=FILE.csv`` (a
sensor CSV ``time,ch1,...``, :func:`hexfeat.features.channels.read_sensor_csv`), in the order
of the recording the model was trained on, or LOG is one bag/MCAP file with
``--sensors`` mapping each sensor to its topic (:func:`hexfeat.io.rosbag.read_sensors`);
every sensor's rows are pushed ``--chunk`` at a time, interleaved by time, into a
:class:`hexfeat.MultiChannelStreamingClassifier`. A feature set with a
:class:`~hexfeat.features.featureset.ServoError` block also takes one servo recording CSV
as LOG (its ``goal`` and ``actual`` channels, :func:`hexfeat.servo_recording`).

A per-gait model (:class:`hexfeat.PerGaitModel`) classifies a recording walked in one
gait, given as ``--gait CODE`` (the code of the model's gait column): every window goes
to that gait's model, as ``model.predict(model.with_gait(X, CODE))`` offline.

Pushes go as fast as possible or, with ``--realtime``, at the recorded speed; each
window's latency is the wall time of the push that completed it.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from hexfeat.errors import InputError
from hexfeat.features.channels import Sensor, read_sensor_csv, servo_recording
from hexfeat.features.featureset import ServoError
from hexfeat.io.recording import Recording, read_recording
from hexfeat.models.exported import load_model
from hexfeat.models.per_gait import check_gait
from hexfeat.streaming.servo import UNKNOWN, StreamResult
from hexfeat.streaming.stream import MultiChannelStreamingClassifier, StreamingClassifier

__all__ = ["label_colors", "read_any_log", "run", "timeline_spans"]


def read_any_log(path: Path, args: argparse.Namespace) -> Recording:
    """A recording CSV by its ``.csv`` suffix, else a bag or MCAP file."""
    if path.suffix.lower() == ".csv":
        return read_recording(path)
    if not args.joints or not args.goal_topic:
        raise InputError(
            f"{path}: not a .csv recording, so read as a ROS bag or MCAP file, which needs "
            "--joints (joint names in servo order, comma separated) and --goal-topic"
        )
    from hexfeat.io.rosbag import read_log

    goal_joints = args.goal_joints.split(",") if args.goal_joints else None
    return read_log(
        path,
        joints=[j.strip() for j in args.joints.split(",")],
        goal_topic=args.goal_topic,
        actual_topic=args.actual_topic,
        goal_joints=goal_joints,
        stamp=args.stamp,
    )


Push = tuple[float, Callable[[], list[StreamResult]]]


def _servo_pushes(stream: StreamingClassifier, rec: Recording, chunk: int) -> list[Push]:
    t, goal, actual = rec.t, rec.goal, rec.actual
    t_col = t if t.ndim == 1 else t.max(axis=1)
    out: list[Push] = []
    for i in range(0, len(goal), chunk):
        j = min(i + chunk, len(goal))
        out.append((float(t_col[j - 1]), partial(stream.push, t[i:j], goal[i:j], actual[i:j])))
    return out


def _sensor_pushes(
    stream: MultiChannelStreamingClassifier, sensors: list[Sensor], chunk: int
) -> list[Push]:
    """Every sensor's rows ``chunk`` at a time, in the order of their last timestamps."""
    out: list[Push] = []
    for s in sensors:
        for i in range(0, s.t.size, chunk):
            j = min(i + chunk, s.t.size)
            out.append((float(s.t[j - 1]), partial(stream.push, s.name, s.t[i:j], s.data[i:j])))
    out.sort(key=lambda p: p[0])
    return out


def _stream(
    pushes: list[Push], finish: Callable[[], list[StreamResult]], realtime: bool
) -> tuple[list[tuple[StreamResult, float]], float, float]:
    """Results with the latency (s) of the push that completed them; wall and CPU s."""
    out: list[tuple[StreamResult, float]] = []
    cpu0, wall0 = time.process_time(), time.perf_counter()
    t_first = pushes[0][0] if pushes else 0.0
    for t_due, push in pushes:
        if realtime:
            pause = wall0 + (t_due - t_first) - time.perf_counter()
            if pause > 0:
                time.sleep(pause)
        start = time.perf_counter()
        results = push()
        took = time.perf_counter() - start
        out += [(r, took) for r in results]
    start = time.perf_counter()
    tail = finish()
    took = time.perf_counter() - start
    out += [(r, took) for r in tail]
    return out, time.perf_counter() - wall0, time.process_time() - cpu0


def _sensor_spec(text: str) -> Any:
    """``--sensors``: a JSON file, or JSON text."""
    p = Path(text)
    try:
        raw = p.read_text(encoding="utf-8") if p.is_file() else text
        return json.loads(raw)
    except (OSError, ValueError) as exc:
        raise InputError(
            f"--sensors: expected a JSON file or JSON text, got {text!r}: {exc}"
        ) from None


def _read_sensors(logs: list[str], args: argparse.Namespace, servo: bool) -> list[Sensor]:
    if servo and len(logs) == 1 and logs[0].lower().endswith(".csv"):
        # a servo recording CSV for a feature set with a ServoError block: its goal and
        # actual channels (per-servo timestamps: one sensor per servo)
        log = read_recording(Path(logs[0]))
        return list(servo_recording(log.t, log.goal, log.actual).sensors)
    if len(logs) == 1 and "=" not in logs[0]:
        if args.sensors is None:
            raise InputError(
                f"LOG: the model carries a feature set, so a bag/MCAP LOG needs --sensors "
                f'(each sensor\'s topic, e.g. \'{{"imu": "/imu/data"}}\'), or give one '
                f"NAME=FILE.csv per sensor; got {logs[0]!r}"
            )
        from hexfeat.io.rosbag import read_sensors

        rec = read_sensors(Path(logs[0]), _sensor_spec(args.sensors), stamp=args.stamp)
        return list(rec.sensors)
    sensors: list[Sensor] = []
    for arg in logs:
        name, eq, path = arg.partition("=")
        if not eq or not name or not path:
            raise InputError(
                f"LOG: the model carries a feature set, so each LOG is one sensor as "
                f"NAME=FILE.csv (e.g. imu=imu_02.csv) or one bag/MCAP file with --sensors, "
                f"got {arg!r}"
            )
        sensors.append(read_sensor_csv(Path(path), name))
    return sensors


def _plain(v: Any) -> Any:
    """A NumPy scalar label as a Python value (the unknown label is already one)."""
    return v.item() if hasattr(v, "item") else v


def _row(r: StreamResult, latency_s: float) -> dict[str, Any]:
    return {
        "index": r.index,
        "n_windows": r.n_windows,
        "t_start": r.t_start,
        "t_end": r.t_end,
        "label": None if r.label is None else _plain(r.label),
        "window_label": None if r.window_label is None else _plain(r.window_label),
        "unknown": r.unknown,
        "novelty": r.novelty,
        "skipped": r.skipped,
        "reason": r.reason,
        "message": r.message,
        "latency_us": 1e6 * latency_s,
        "decision": None if r.decision is None else r.decision.tolist(),
        "proba": None if r.proba is None else r.proba.tolist(),
    }


def _write_out(path: Path, rows: list[dict[str, Any]], summary: dict[str, Any]) -> None:
    if path.suffix.lower() == ".json":
        path.write_text(json.dumps({"summary": summary, "windows": rows}, indent=1) + "\n")
        return
    if path.suffix.lower() != ".csv":
        raise InputError(f"--out: expected a .csv or .json file name, got {str(path)!r}")
    n_scores = max((len(r["decision"]) for r in rows if r["decision"]), default=0)
    fields = [k for k in rows[0] if k not in ("decision", "proba")] if rows else []
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(fields + [f"decision_{k}" for k in range(n_scores)])
        for r in rows:
            d = r["decision"] or [""] * n_scores
            w.writerow([r[k] if r[k] is not None else "" for k in fields] + list(d))


#: Colours of the plot's labels: matplotlib's tab10 without its grey (grey is for
#: skipped windows only); the terrains keep their colours of hexfeat.evaluation.plots.
_PALETTE: tuple[str, ...] = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd")
_PALETTE += ("#8c564b", "#e377c2", "#bcbd22", "#17becf")
_SKIPPED = "0.8"


def label_colors(classes: list[Any]) -> dict[str, str]:
    """One colour per class label, none of them grey; a terrain keeps its colour of
    :data:`hexfeat.evaluation.plots.TERRAIN_COLORS` (unless grey); other labels take the first free
    palette colour (cycling past nine labels)."""
    from hexfeat.evaluation.plots import TERRAIN_COLORS

    names = [str(c) for c in classes]
    out: dict[str, str] = {}
    for n in names:
        c = TERRAIN_COLORS.get(n)
        if c is not None and c in _PALETTE and c not in out.values():
            out[n] = c
    free = [c for c in _PALETTE if c not in out.values()]
    k = 0
    for n in names:
        if n not in out:
            out[n] = free[k] if k < len(free) else _PALETTE[k % len(_PALETTE)]
            k += 1
    return out


def timeline_spans(rows: list[dict[str, Any]]) -> list[tuple[dict[str, Any], float, float]]:
    """``(row, x0, x1)`` of each result: its start to the next one's start (the last to
    its end), so windows that overlap in time are not drawn over each other."""
    order = sorted(rows, key=lambda r: float(r["t_start"]))
    spans = []
    for k, r in enumerate(order):
        x0 = float(r["t_start"])
        x1 = float(r["t_end"])
        if k + 1 < len(order):
            x1 = min(x1, float(order[k + 1]["t_start"]))
        spans.append((r, x0, max(x0, x1)))
    return spans


def _short(log: str) -> str:
    """A log argument without its folders (``imu=/a/b/imu_02.csv`` -> ``imu=imu_02.csv``)."""
    name, eq, file = log.partition("=")
    if not eq or not name or "/" in name:
        name, eq, file = "", "", log
    return f"{name}{eq}{Path(file).name}"


def _plot(path: Path, rows: list[dict[str, Any]], classes: list[Any], title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if any(r.get("unknown") for r in rows):
        classes = [*classes, UNKNOWN]
    fig, ax = plt.subplots(figsize=(10, 0.5 * len(classes) + 2.0))
    ys = {str(c): k for k, c in enumerate(classes)}
    colors = label_colors(classes)
    for r, x0, x1 in timeline_spans(rows):
        if r["skipped"]:
            ax.axvspan(x0, x1, color=_SKIPPED, lw=0)
        else:
            label = str(r["label"])
            ax.barh(ys[label], x1 - x0, left=x0, height=0.6, color=colors[label], lw=0)
    ax.set_yticks(range(len(classes)), [str(c) for c in classes])
    ax.set_ylim(-0.6, len(classes) - 0.4)
    ax.set_xlabel("time (s): each window from its start to the next one's; grey: skipped")
    ax.set_title(title, fontsize=10, wrap=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run(args: argparse.Namespace) -> int:
    """Classify LOG with MODEL; print the timeline and the latency figures."""
    model = load_model(args.model)
    if args.out is not None and Path(args.out).suffix.lower() not in (".csv", ".json"):
        raise InputError(f"--out: expected a .csv or .json file name, got {args.out!r}")
    if args.plot is not None:
        from hexfeat.cli._common import require

        require("matplotlib")
    smoothing: Any = None
    if args.smooth:
        smoothing = (args.smooth_by, args.smooth)
    logs = list(args.log)
    fuse = getattr(args, "fuse", None)
    if fuse is not None:
        smoothing = None
    extra: dict[str, Any] = {"fusion": fuse}
    if getattr(args, "no_unknown", False):
        extra["unknown"] = False
    # the gait rule (a per-gait model needs --gait, any other refuses it), named --gait
    extra["gait"] = check_gait(model, getattr(args, "gait", None), "--gait")
    return _classify(args, model, logs, smoothing, extra)


def _classify(
    args: argparse.Namespace,
    model: Any,
    logs: list[str],
    smoothing: Any,
    extra: dict[str, Any],
) -> int:
    stream: StreamingClassifier | MultiChannelStreamingClassifier
    if model.feature_set is not None:
        servo = any(isinstance(e, ServoError) for e in model.feature_set.extractors)
        sensors = _read_sensors(logs, args, servo)
        stream = MultiChannelStreamingClassifier(
            model,
            {s.name: list(s.channels) for s in sensors},
            hop_s=args.hop,
            smoothing=smoothing,
            **extra,
        )
        pushes = _sensor_pushes(stream, sensors, args.chunk)
        samples = sum(int(s.t.size) for s in sensors)
        capacity: Any = stream.buffered_rows
    else:
        if len(logs) != 1:
            raise InputError(
                f"LOG: a servo-feature model classifies one log, got {len(logs)}: {logs}"
            )
        rec = read_any_log(Path(logs[0]), args)
        stream = StreamingClassifier(model, hop=args.hop, smoothing=smoothing, **extra)
        pushes = _servo_pushes(stream, rec, args.chunk)
        samples = int(rec.goal.shape[0])
        capacity = stream.capacity_rows
    results, wall, cpu = _stream(pushes, stream.finish, args.realtime)
    rows = [_row(r, lat) for r, lat in results]
    lat_us = np.array([r["latency_us"] for r in rows if not r["skipped"]])
    skipped: dict[str, int] = {}
    for r in rows:
        if r["skipped"]:
            skipped[r["reason"]] = skipped.get(r["reason"], 0) + r["n_windows"]
    summary: dict[str, Any] = {
        "log": " ".join(logs),
        "samples": samples,
        "chunk": args.chunk,
        "realtime": bool(args.realtime),
        "hop_s": stream.hop,
        "window_s": stream.window_s,
        "windows_classified": len(lat_us),
        "windows_skipped": skipped,
        "windows_unknown": sum(1 for r in rows if r["unknown"]),
        "latency_us_median": float(np.median(lat_us)) if len(lat_us) else None,
        "latency_us_p99": float(np.percentile(lat_us, 99)) if len(lat_us) else None,
        "latency_us_max": float(lat_us.max()) if len(lat_us) else None,
        "cpu_s": cpu,
        "wall_s": wall,
        "buffer_capacity_rows": capacity,
        "duplicates_dropped": stream.duplicates,
    }
    if extra.get("gait") is not None:
        summary["gait"] = extra["gait"]
    if not args.quiet:
        print(f"{'t_start':>9} {'t_end':>9}  {'label':<12} {'window':<12} latency")
        for r in rows:
            if r["skipped"]:
                what = f"skipped x{r['n_windows']} ({r['reason']}): {r['message']}"
                print(f"{r['t_start']:9.2f} {r['t_end']:9.2f}  {what}")
            else:
                print(
                    f"{r['t_start']:9.2f} {r['t_end']:9.2f}  {r['label']!s:<12} "
                    f"{r['window_label']!s:<12} {r['latency_us']:8.1f} us"
                )
        print()
    if len(lat_us):
        print(
            f"{len(lat_us)} windows classified from {samples} samples in chunks of "
            f"{args.chunk}; latency per window: median {summary['latency_us_median']:.1f} us, "
            f"p99 {summary['latency_us_p99']:.1f} us, max {summary['latency_us_max']:.1f} us"
        )
    else:
        print(f"no window classified from {samples} samples")
    if summary["windows_unknown"]:
        print(
            f"unknown terrain (novelty score above the model's threshold): "
            f"{summary['windows_unknown']} windows"
        )
    if skipped:
        print("skipped windows: " + ", ".join(f"{k} {v}" for k, v in sorted(skipped.items())))
    print(f"CPU time {cpu:.3f} s, wall time {wall:.3f} s{' (realtime)' if args.realtime else ''}")
    if args.out is not None:
        _write_out(Path(args.out), rows, summary)
        print(f"results: {args.out}")
    if args.plot is not None:
        _plot(
            Path(args.plot),
            rows,
            list(stream.classes_.tolist()),
            "hexfeat classify " + " ".join(_short(x) for x in logs),
        )
        print(f"timeline plot: {args.plot}")
    return 0
