"""The ``hexfeat`` command line: the argument parser and the one error handler.

Each command lives in its own module under :mod:`hexfeat.cli` (``bench``,
``simulate``, ``evaluate``, ``evaluate_borealtc``, ``demo``, ``extract``) as
``run(args) -> exit status``. Errors end in one line ``hexfeat <command>: <problem>``
on stderr: status 2 for a usage error (caught by the parser, before any work), 1 for
a failure during the run (a :class:`~hexfeat.HexfeatError`, an ``OSError``, a missing
optional extra), 130 when interrupted. Anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from hexfeat.cli import (
    bench,
    classify,
    demo,
    evaluate,
    evaluate_borealtc,
    rough_terrain,
    simulate,
)
from hexfeat.cli import extract as extract_cmd
from hexfeat.cli import study as study_cmd
from hexfeat.cli._common import extra_hint
from hexfeat.errors import HexfeatError

__all__ = ["build_parser", "main"]

#: Longest recording ``bench`` and ``simulate`` accept, seconds (an hour of walking).
MAX_SECONDS = 3600.0

#: Most timed calls per stage ``bench --windows`` accepts (minutes of timing at most).
MAX_BENCH_WINDOWS = 1_000_000


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line: ``hexfeat <command>: ...``."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: {message} (see '{self.prog} --help')\n")


def _int_at_least(lo: int, hi: int | None = None) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < lo:
            raise argparse.ArgumentTypeError(f"must be an integer >= {lo}, got {value}")
        if hi is not None and value > hi:
            raise argparse.ArgumentTypeError(f"must be an integer <= {hi}, got {value}")
        return value

    parse.__name__ = f"integer >= {lo}" if hi is None else f"integer in [{lo}, {hi}]"
    return parse


def _float_in(lo: float, hi: float, lo_open: bool = False) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        below = value <= lo if lo_open else value < lo
        if not math.isfinite(value) or below or value > hi:
            left = "(" if lo_open else "["
            hi_s = "inf)" if math.isinf(hi) else f"{hi:g}]"
            raise argparse.ArgumentTypeError(
                f"must be a finite number in {left}{lo:g}, {hi_s}, got {text}"
            )
        return value

    parse.__name__ = "number"
    return parse


def _merge(text: str) -> str:
    parts = [p.strip() for p in text.split("+")]
    if len(parts) < 2 or not all(parts):
        raise argparse.ArgumentTypeError(
            f"expected two or more classes joined by '+' (e.g. rocks+mulch), got {text!r}"
        )
    return "+".join(parts)


_SEED = _int_at_least(0)


def _add_bench(sub: Any) -> None:
    p = sub.add_parser(
        "bench",
        help="measure the per-window latency of features and prediction",
        description="Per-window latency (median, p99) of feature extraction and SVM "
        "prediction on generated servo signals, against the paper's 10 ms budget.",
    )
    p.add_argument(
        "--windows",
        type=_int_at_least(1, MAX_BENCH_WINDOWS),
        default=5000,
        help=f"timed calls per stage (1 to {MAX_BENCH_WINDOWS:,}, default 5000)",
    )
    p.add_argument(
        "--seconds",
        type=_float_in(10.0, MAX_SECONDS),
        default=600.0,
        help=f"length of the test recording (10 to {MAX_SECONDS:g} s, default 600)",
    )
    p.add_argument("--seed", type=_SEED, default=0, help="seed of the signals (>= 0)")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.set_defaults(func=bench.run)


def _add_simulate(sub: Any) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate a dataset of servo recordings (needs hexfeat[sim])",
        description="Simulate every terrain class at N locations and write the recordings "
        'as a dataset folder. Needs the simulator extra: pip install "hexfeat[sim]".',
    )
    p.add_argument(
        "--locations", type=_int_at_least(1), required=True, help="locations per terrain class"
    )
    p.add_argument(
        "--seconds",
        type=_float_in(0.0, MAX_SECONDS, lo_open=True),
        required=True,
        help=f"recorded seconds per run (at most {MAX_SECONDS:g})",
    )
    p.add_argument("--out", required=True, help="dataset folder to write")
    p.add_argument("--seed", type=_SEED, default=0, help="seed of the location draws and runs")
    p.add_argument("--runs", type=_int_at_least(1), default=1, help="runs per location (default 1)")
    p.add_argument(
        "--workers", type=_int_at_least(1), default=None, help="parallel processes (default: CPUs)"
    )
    p.set_defaults(func=simulate.run)


def _add_evaluate(sub: Any) -> None:
    e = sub.add_parser(
        "evaluate",
        help="10-fold and leave-one-location-out validation",
        description="Stratified k-fold and leave-one-location-out validation of a dataset "
        "folder; confusion tables as text, JSON and (with hexfeat[plots]) PNG; the "
        "grouped accuracy, macro-F1 and calibration error; --unknown the "
        "leave-one-terrain-out novelty test; --train/--test one folder against another.",
    )
    e.add_argument("dataset", nargs="?", default=None, help="dataset folder")
    e.add_argument(
        "--merge",
        action="append",
        type=_merge,
        metavar="A+B",
        help="merge classes, e.g. rocks+mulch",
    )
    e.add_argument(
        "--out", default=None, help="folder for JSON and PNG (default DATASET/evaluation)"
    )
    e.add_argument(
        "--folds", type=_int_at_least(2), default=10, help="k of the stratified k-fold (default 10)"
    )
    e.add_argument(
        "-C",
        type=_float_in(0.0, math.inf, lo_open=True),
        default=1.0,
        help="SVM regularisation, > 0 (default 1)",
    )
    e.add_argument(
        "--export",
        default=None,
        metavar="MODEL",
        help="save the classifier fitted on every window (merged labels with --merge) "
        "as a model file for hexfeat classify",
    )
    e.add_argument(
        "--unknown",
        action="store_true",
        help="leave-one-terrain-out AUROC of the novelty score and the known windows lost",
    )
    e.add_argument(
        "--fusion",
        action="store_true",
        help="also leave-one-location-out with the Bayes filter over each recording's "
        "windows, calibration and filter chosen by grouped 5-fold over the training "
        "locations (nested; six times the leave-one-location-out fits)",
    )
    e.add_argument("--json", action="store_true", help="print the figures as JSON")
    e.add_argument("--train", default=None, metavar="DIR", help="train on this folder ...")
    e.add_argument("--test", default=None, metavar="DIR", help="... and test on this one")
    e.set_defaults(func=evaluate.run)


def _add_evaluate_borealtc(sub: Any) -> None:
    b = sub.add_parser(
        "evaluate-borealtc",
        help="5-fold and leave-one-run-out accuracy on a BorealTC folder",
        description="Read a folder in the BorealTC layout (TERRAIN/imu_XX.csv, "
        "TERRAIN/pro_XX.csv), cut 1.7-s windows, compute the features and print "
        "the 5-fold and by-run accuracies and macro-F1, the confusion tables and the "
        "feature time; --nested adds nested leave-one-run-out model selection, temporal "
        "fusion and calibration, --unknown the leave-one-terrain-out novelty test, "
        "--train/--test trains on one folder and tests on another.",
    )
    b.add_argument("dataset", nargs="?", default=None, help="folder in the BorealTC layout")
    b.add_argument("--json", action="store_true", help="print the figures as JSON")
    b.add_argument(
        "--export",
        default=None,
        metavar="MODEL",
        help="save the shipped model, fitted on every window, for hexfeat classify",
    )
    b.add_argument(
        "--features",
        default="transfer",
        choices=["period", "transfer", "transfer_vibration"],
        help="period: the 19 period features of every channel; transfer (default, the "
        "shipped model's): those and the gravity-aligned IMU block; transfer_vibration: "
        "those and the IMU vibration per unit of wheel speed",
    )
    b.add_argument(
        "--nested",
        action="store_true",
        help="nested leave-one-run-out: settings chosen by grouped CV on the training runs, "
        "Bayes-filter fusion, expected calibration error",
    )
    b.add_argument(
        "--models",
        default=None,
        metavar="A,B",
        help="model families of --nested / --train (gnb, svm_rbf, svm_linear, logreg, hgb; "
        "default gnb,svm_rbf,svm_linear)",
    )
    b.add_argument(
        "--unknown",
        action="store_true",
        help="leave-one-terrain-out AUROC of the novelty score and the known windows lost",
    )
    b.add_argument(
        "--reliability",
        default=None,
        metavar="PNG",
        help="with --nested: the reliability diagram of the naive Bayes probabilities "
        "(needs matplotlib)",
    )
    b.add_argument("--train", default=None, metavar="DIR", help="train on this folder ...")
    b.add_argument("--test", default=None, metavar="DIR", help="... and test on this one")
    b.set_defaults(func=evaluate_borealtc.run)


def _add_demo(sub: Any) -> None:
    d = sub.add_parser(
        "demo",
        help="simulate, train, evaluate and walk a course (needs hexfeat[sim])",
        description="Simulate a small dataset (cached), train, evaluate both ways, walk a "
        "course of unseen terrain and print the tables and where the plots are.",
    )
    d.add_argument("--cache", default=None, help=argparse.SUPPRESS)
    d.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="folder for the tables, figures and model (default: beside the cache, "
        "$HEXFEAT_CACHE or ~/.cache/hexfeat)",
    )
    d.set_defaults(func=demo.run)


def _add_rough_terrain(sub: Any) -> None:
    r = sub.add_parser(
        "rough-terrain",
        help="Mrva 2015's slope/stairs/blocks experiment, both gaits (needs hexfeat[sim])",
        description="Sweep the servo-error contact detector, then walk the regular tripod "
        "gait and the adaptive pentapod gait over a 10° and a 20° slope, 4-cm stairs and "
        "3-15 cm blocks from random starts; print the table, write JSON and figures.",
    )
    r.add_argument("--out", default="rough-terrain", help="output folder (default rough-terrain)")
    r.add_argument(
        "--starts", type=_int_at_least(1), default=3, help="random starts per course (default 3)"
    )
    r.add_argument("--seed", type=_SEED, default=0, help="seed of the sweep; S+1 the experiment's")
    r.add_argument("--json", action="store_true", help="print the figures as JSON")
    r.set_defaults(func=rough_terrain.run)


def _add_study(sub: Any) -> None:
    s = sub.add_parser(
        "study",
        help="Hoffmann et al. 2014's quadruped study on a simulated Puppy (needs hexfeat[sim])",
        description="Simulate a Puppy-like quadruped running nine gaits and random commands "
        "on four grounds (cached), compute the 19 period features per channel per 1-s "
        "period and print the accuracy table by gait and modality, forward selection and "
        "PCA; figures as PNG.",
    )
    s.add_argument("--out", default=None, help="folder for the tables and figures")
    s.add_argument(
        "--seed", type=_SEED, default=study_cmd.STUDY_SEED, help="seed of the simulation and CV"
    )
    s.add_argument(
        "--runs", type=_int_at_least(1), default=10, help="runs of 10-fold CV (default 10)"
    )
    s.add_argument(
        "--setup",
        choices=["real", "sim"],
        default="real",
        help="the paper's real Puppy (knee, pressure, acc; walled arena; Table 2; default) "
        "or its simulated Puppy (five modalities, nine gaits; Table 3)",
    )
    s.add_argument(
        "--sim-runs",
        type=_int_at_least(1),
        default=None,
        help="runs per ground (default: the setup's, 500 epochs per ground; the paper's "
        "simulated ~18 000 periods are --setup sim --sim-runs 225)",
    )
    s.add_argument(
        "--svm-selection",
        choices=["off", "pooled", "table"],
        default="off",
        help="forward selection scored by the SVM (precomputed kernels, 2 processes): "
        "'pooled' the pooled and every gait's all-sensor selection, 'table' every "
        "modality column too (one 'pooled' time per column); default off",
    )
    s.add_argument("--json", action="store_true", help="print the results as JSON")
    s.add_argument("--cache", default=None, help=argparse.SUPPRESS)
    s.set_defaults(func=study_cmd.run)


def _add_extract(sub: Any) -> None:
    x = sub.add_parser(
        "extract",
        help="window features or predictions of many logs to Parquet (needs hexfeat[dask])",
        description="Window features (or, with --model, predictions and decision values) "
        "of many logs on a Dask cluster, written to Parquet: one file per log (or per "
        "label). LOGS: recording files, folders of them, ROS bags/MCAP files (with "
        "--joints and --goal-topic; or, for a model with a feature set, --sensors), fsspec "
        "URLs or glob patterns. "
        'Needs pip install "hexfeat[dask]".',
    )
    x.add_argument("logs", nargs="+", metavar="LOGS", help="logs, folders, URLs or patterns")
    x.add_argument("--out", required=True, help="output folder (or fsspec URL) of Parquet files")
    x.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    x.add_argument("--model", default=None, help="exported model file: predictions, not features")
    x.add_argument(
        "--workers",
        type=_int_at_least(1),
        default=None,
        help="workers of the local cluster (default: CPUs; ignored with --scheduler)",
    )
    x.add_argument("--threads", action="store_true", help="local workers as threads, not processes")
    x.add_argument("--partition-by", choices=("log", "label"), default="log")
    x.add_argument(
        "--logs-per-partition", type=_int_at_least(1), default=1, help="logs per task (default 1)"
    )
    x.add_argument(
        "--hop",
        type=_float_in(0.0, math.inf, lo_open=True),
        default=None,
        help="seconds between window starts (default: the gait period)",
    )
    x.add_argument("--with-features", action="store_true", help="with --model: keep features")
    x.add_argument("--joints", default=None, help="bags/MCAP: comma-separated joints, servo order")
    x.add_argument("--goal-topic", default=None, help="bags/MCAP: topic of the goals")
    x.add_argument("--actual-topic", default=None, help="bags/MCAP: topic of the positions")
    x.add_argument("--terrain", default=None, help="bags/MCAP: terrain label of the logs")
    x.add_argument(
        "--sensors",
        default=None,
        help="with a feature-set --model: bags/MCAP are read sensor by sensor, a JSON file or "
        'text mapping each sensor to its topic, e.g. {"imu": "/imu/data"}',
    )
    x.add_argument(
        "--window",
        type=_float_in(0.0, math.inf, lo_open=True),
        default=None,
        help="with a feature-set model: window length in seconds (default: the model's)",
    )
    x.add_argument(
        "--gait",
        type=_float_in(-math.inf, math.inf),
        default=None,
        metavar="CODE",
        help="with a per-gait --model (hexfeat.PerGaitModel): the gait code the logs were "
        "walked in; every window is classified by that gait's model",
    )
    x.add_argument("--json", action="store_true", help="print the summary as JSON")
    x.set_defaults(func=extract_cmd.run)


def _add_classify(sub: Any) -> None:
    c = sub.add_parser(
        "classify",
        help="stream a recording, bag or MCAP file through a model, window by window",
        description="Stream LOG (a hexfeat recording CSV, a ROS 1/2 bag or an MCAP file; "
        "for a model carrying a feature set, one NAME=FILE.csv per sensor or a bag/MCAP "
        "file with --sensors) through the streaming classifier in chunks as a robot would; "
        "print the timeline, the latency per window (median, p99, max) and the CPU time.",
    )
    c.add_argument("model", help="model file (hexfeat.load_model: any exported model)")
    c.add_argument(
        "log",
        nargs="+",
        help="servo model: recording .csv, ROS 1 .bag, ROS 2 bag folder/.db3, or .mcap; "
        "feature-set model: one NAME=FILE.csv per sensor (e.g. imu=imu_02.csv pro=pro_02.csv)",
    )
    c.add_argument(
        "--hop",
        type=_float_in(0.0, MAX_SECONDS, lo_open=True),
        default=None,
        help="seconds between windows (default: the model's gait period)",
    )
    c.add_argument("--chunk", type=_int_at_least(1), default=1, help="samples per push (default 1)")
    c.add_argument("--realtime", action="store_true", help="push at the recorded speed")
    c.add_argument(
        "--smooth", type=_int_at_least(1), default=None, metavar="K", help="smooth over K windows"
    )
    c.add_argument(
        "--smooth-by", choices=["majority", "sum"], default="majority", help="smoothing rule"
    )
    c.add_argument(
        "--fuse",
        type=_float_in(0.0, 1.0),
        default=None,
        metavar="S",
        help="fuse consecutive windows with the Bayes filter, switch probability S (needs a "
        "model with probabilities; replaces --smooth)",
    )
    c.add_argument(
        "--no-unknown",
        action="store_true",
        help="report the model's label even where its novelty score says unknown",
    )
    c.add_argument(
        "--gait",
        type=_float_in(-math.inf, math.inf),
        default=None,
        metavar="CODE",
        help="a per-gait model (hexfeat.PerGaitModel): the gait code the recording was walked "
        "in; every window is classified by that gait's model (required for one, refused for "
        "any other model)",
    )
    c.add_argument("--joints", default=None, help="bag/MCAP: joint names in servo order, a,b,c")
    c.add_argument("--goal-topic", default=None, help="bag/MCAP: the topic of the goals")
    c.add_argument(
        "--actual-topic", default="/joint_states", help="bag/MCAP: present positions topic"
    )
    c.add_argument(
        "--goal-joints", default=None, help="bag/MCAP: joints of a Float64MultiArray goal"
    )
    c.add_argument(
        "--stamp", choices=["header", "log"], default="header", help="bag/MCAP: time source"
    )
    c.add_argument(
        "--sensors",
        default=None,
        metavar="JSON",
        help="feature-set model and a bag/MCAP LOG: a JSON file (or text) mapping each sensor "
        'to its topic, e.g. {"imu": "/imu/data"} (hexfeat.io.rosbag.read_sensors)',
    )
    c.add_argument("--plot", default=None, metavar="PNG", help="save the timeline plot")
    c.add_argument("--out", default=None, metavar="FILE", help="save the results (.csv or .json)")
    c.add_argument("--quiet", action="store_true", help="print only the summary")
    c.set_defaults(func=classify.run)


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``hexfeat``: each subcommand sets ``func`` to its ``run(args)``."""
    parser = _Parser(
        prog="hexfeat",
        description="Terrain classification from a legged robot's servo feedback.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for add in (
        _add_bench,
        _add_simulate,
        _add_evaluate,
        _add_evaluate_borealtc,
        _add_demo,
        _add_classify,
    ):
        add(sub)
    _add_rough_terrain(sub)
    _add_study(sub)
    _add_extract(sub)
    return parser


def _fail(command: str, problem: str) -> None:
    line = "; ".join(s.strip() for s in problem.splitlines() if s.strip())
    print(f"hexfeat {command}: {line}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hexfeat`` with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error (2, already reported)
        return exc.code if isinstance(exc.code, int) else 2
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    command = str(args.command)
    try:
        status: int = args.func(args)
    except KeyboardInterrupt:
        _fail(command, "interrupted")
        return 130
    except ImportError as exc:
        hint = extra_hint(exc)
        if hint is None:
            raise
        _fail(command, hint)
        return 1
    except (HexfeatError, OSError) as exc:
        _fail(command, str(exc) or type(exc).__name__)
        return 1
    return status


if __name__ == "__main__":
    sys.exit(main())
