"""``hexfeat bench``: per-window latency of features and prediction against the budget."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._native import __version__
from hexfeat.features.servo import FeatureConfig, recording_features, window_features
from hexfeat.models.estimators import train
from hexfeat.synthetic import servo_log, terrain_like_logs

__all__ = ["BUDGET_MS", "run"]

BUDGET_MS = 10.0  # the per-window budget of Best et al. 2013


def _stats_us(samples_ns: list[int]) -> dict[str, float]:
    a = np.asarray(samples_ns, dtype=np.float64) / 1e3
    return {
        "median_us": float(np.median(a)),
        "p99_us": float(np.percentile(a, 99)),
        "max_us": float(a.max()),
        "n": int(a.size),
    }


def _time_calls(fn: Callable[[int], Any], n: int) -> list[int]:
    out = []
    clock = time.perf_counter_ns
    for i in range(n):
        t0 = clock()
        fn(i)
        out.append(clock() - t0)
    return out


Log = tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]


def _per_window(
    args: argparse.Namespace, cfg: FeatureConfig, log: Log
) -> dict[str, dict[str, float]]:
    """Median, p99 and max of ``args.windows`` timed calls of each stage on ``log``."""
    logs, labels = terrain_like_logs(n_per_class=2, seconds=60.0, seed=args.seed)
    model = train(logs, labels, cfg)
    t, goal, actual = log
    starts = np.arange(t[0], t[-1] - cfg.window_s - 0.1, cfg.gait_period)
    # As a robot would: the raw 20 Hz samples around each window, sliced once.
    margin = 0.2
    lo = np.searchsorted(t, starts - margin)
    hi = np.searchsorted(t, starts + cfg.window_s + margin)
    slices = [(t[a:b], goal[a:b], actual[a:b], s) for a, b, s in zip(lo, hi, starts, strict=True)]
    feats = [window_features(*s, cfg) for s in slices]

    def extract(i: int) -> None:
        tt, gg, aa, s = slices[i % len(slices)]
        window_features(tt, gg, aa, s, cfg)

    def predict(i: int) -> None:
        model.predict(feats[i % len(feats)])

    def both(i: int) -> None:
        tt, gg, aa, s = slices[i % len(slices)]
        model.predict(window_features(tt, gg, aa, s, cfg))

    for fn in (extract, predict, both):  # warm up
        _time_calls(fn, 200)
    return {
        "features": _stats_us(_time_calls(extract, args.windows)),
        "predict": _stats_us(_time_calls(predict, args.windows)),
        "features+predict": _stats_us(_time_calls(both, args.windows)),
    }


def _recording(cfg: FeatureConfig, log: Log) -> dict[str, float]:
    """Throughput of :func:`recording_features` on the whole of ``log``."""
    t0 = time.perf_counter()
    _, st = recording_features(*log, cfg)
    dt = time.perf_counter() - t0
    return {"windows": len(st), "seconds": dt, "windows_per_s": len(st) / dt}


def _print_report(
    args: argparse.Namespace, results: dict[str, dict[str, float]], rec: dict[str, float]
) -> None:
    n = args.windows
    print(f"\nper-window latency over {n} windows (one core, Python API), budget {BUDGET_MS} ms:")
    print(f"  {'stage':<18}{'median':>12}{'p99':>12}{'max':>12}{'p99 / budget':>15}")
    for name, r in results.items():
        frac = r["p99_us"] / (BUDGET_MS * 1e3)
        print(
            f"  {name:<18}{r['median_us']:>10.1f}us{r['p99_us']:>10.1f}us"
            f"{r['max_us']:>10.1f}us{frac:>14.2%}"
        )
    print(
        f"\nrecording_features: {rec['windows']:.0f} windows of a {args.seconds:.0f} s recording "
        f"in {rec['seconds'] * 1e3:.1f} ms = {rec['windows_per_s']:,.0f} windows/s "
        f"on {os.cpu_count()} cores"
    )


def run(args: argparse.Namespace) -> int:
    """Per-window latency of feature extraction and prediction on generated signals."""
    cfg = FeatureConfig()
    print(f"hexfeat {__version__} bench: {cfg!r}", file=sys.stderr)
    print("training a model on generated servo signals ...", file=sys.stderr)
    log = servo_log(args.seconds, seed=args.seed + 100)
    results = _per_window(args, cfg, log)
    rec = _recording(cfg, log)
    if args.json:
        print(json.dumps({"per_window": results, "recording": rec, "budget_ms": BUDGET_MS}))
    else:
        _print_report(args, results, rec)
    return 0
