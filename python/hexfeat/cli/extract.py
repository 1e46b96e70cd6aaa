"""``hexfeat extract``: window features (or predictions) of many logs to Parquet on Dask.

``LOGS`` are recording files, folders of them (every ``*.csv`` below), ROS bags or MCAP
files (with ``--joints`` and ``--goal-topic``; for a ``--model`` with a feature set, with
``--sensors`` mapping each sensor to its topic), or fsspec URLs and glob patterns
(``s3://fleet/2026-12-13/*.csv``). The work runs on the scheduler at ``--scheduler``, or
on a ``distributed.LocalCluster`` of ``--workers`` processes started here (``--threads``:
threads of this process instead). Prints the dashboard link, a progress bar on a
terminal, then the summary: windows, files, logs skipped and why, time taken.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from contextlib import ExitStack
from pathlib import Path
from typing import Any

from hexfeat.cli.classify import _sensor_spec
from hexfeat.errors import InputError

__all__ = ["expand_logs", "run"]

_HINT = 'hexfeat extract needs the dask extra: pip install "hexfeat[dask]"'


def expand_logs(items: list[str]) -> list[str]:
    """The logs named by ``items``: a folder gives its ``*.csv`` files (sorted), a glob
    pattern (local or URL) its matches, anything else itself; duplicates once."""
    import fsspec

    out: list[str] = []
    for item in items:
        if "://" not in item and Path(item).is_dir():
            found = sorted(str(p) for p in Path(item).rglob("*.csv"))
            if not found:
                raise InputError(f"LOGS: folder {item!r} holds no *.csv recording")
            out += found
        elif any(c in item for c in "*?["):
            fs, _ = fsspec.core.url_to_fs(item)
            matches = sorted(fs.glob(item))
            if not matches:
                raise InputError(f"LOGS: pattern {item!r} matches no file")
            out += [fs.unstrip_protocol(m) if "://" in item else m for m in matches]
        else:
            out.append(item)
    return list(dict.fromkeys(out))


def _rosbag_options(args: argparse.Namespace) -> dict[str, Any] | None:
    if getattr(args, "sensors", None) is not None:
        if args.joints is not None or args.goal_topic is not None:
            raise InputError(
                "--sensors: reads sensors for a feature-set model; --joints and --goal-topic "
                "read servo logs: give one or the other"
            )
        return {"sensors": _sensor_spec(args.sensors)}
    if args.joints is None and args.goal_topic is None:
        return None
    if args.joints is None or args.goal_topic is None:
        raise InputError("--joints and --goal-topic: give both to read ROS bags or MCAP files")
    joints = [j.strip() for j in args.joints.split(",")]
    if not all(joints):
        raise InputError(f"--joints: expected comma-separated joint names, got {args.joints!r}")
    opts: dict[str, Any] = {"joints": joints, "goal_topic": args.goal_topic}
    if args.actual_topic is not None:
        opts["actual_topic"] = args.actual_topic
    if args.terrain is not None:
        opts["terrain"] = args.terrain
    return opts


def _check_scheduler(address: str) -> None:
    """Refuse an address that is none before a ``Client`` is made of it (a client that
    fails to start leaves a traceback at exit and a few seconds of waiting)."""
    from distributed.comm.addressing import get_address_host_port

    try:
        get_address_host_port(address)
    except ValueError as exc:
        raise InputError(
            f"--scheduler: {exc} (expected the address of a running Dask scheduler, "
            "e.g. tcp://10.0.0.5:8786)"
        ) from exc


def run(args: argparse.Namespace) -> int:
    try:
        from distributed import Client, LocalCluster

        import hexfeat.fleet.dask as hd
    except ImportError:
        print(f"hexfeat extract: {_HINT}", file=sys.stderr)
        return 1
    logs = expand_logs(list(args.logs))
    rosbag = _rosbag_options(args)
    hd.output_folder(args.out)  # refused now, not by every task after the cluster started
    if args.scheduler is not None:
        _check_scheduler(args.scheduler)
    with ExitStack() as stack:
        if args.scheduler is not None:
            client = stack.enter_context(
                Client(args.scheduler, timeout="30s")  # type: ignore[no-untyped-call]
            )
        else:
            workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
            cluster = stack.enter_context(
                LocalCluster(  # type: ignore[no-untyped-call]
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=not args.threads,
                    dashboard_address=":0",
                )
            )
            client = stack.enter_context(Client(cluster))  # type: ignore[no-untyped-call]
        print(
            f"hexfeat extract: {len(logs)} logs on {len(client.scheduler_info()['workers'])} "
            f"workers, dashboard {client.dashboard_link}",
            file=sys.stderr,
            flush=True,
        )
        summary = hd.extract(
            logs,
            args.out,
            model=args.model,
            client=client,
            partition_by=args.partition_by,
            hop=args.hop,
            window_s=getattr(args, "window", None),
            rosbag_options=rosbag,
            logs_per_partition=args.logs_per_partition,
            with_features=args.with_features,
            gait=getattr(args, "gait", None),
            show_progress=None,
        )
    if args.json:
        print(
            json.dumps(
                {
                    "logs": summary.n_logs,
                    "windows": summary.n_windows,
                    "files": len(summary.files),
                    "bytes": summary.bytes,
                    "seconds": round(summary.seconds, 3),
                    "skipped": [{"log": log, "reason": r} for log, r in summary.skipped],
                },
                indent=1,
            )
        )
    else:
        print(summary.to_text())
        print(f"output: {args.out}")
    if summary.n_windows == 0:
        print("hexfeat extract: no window in any log", file=sys.stderr)
        return 1
    return 0
