"""The ``hexfeat`` command: ``bench``, and ``simulate`` / ``evaluate`` / ``demo``."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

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


def bench_main(args: argparse.Namespace) -> int:
    """Per-window latency of feature extraction and prediction on generated signals."""
    import hexfeat
    from hexfeat.synthetic import servo_log, terrain_like_logs

    cfg = hexfeat.FeatureConfig()
    print(f"hexfeat {hexfeat.__version__} bench: {cfg!r}", file=sys.stderr)
    print("training a model on generated servo signals ...", file=sys.stderr)
    logs, labels = terrain_like_logs(n_per_class=2, seconds=60.0, seed=args.seed)
    model = hexfeat.train(logs, labels, cfg)

    t, goal, actual = servo_log(args.seconds, seed=args.seed + 100)
    starts = np.arange(t[0], t[-1] - cfg.window_s - 0.1, cfg.gait_period)
    # As a robot would: the raw 20 Hz samples around each window, sliced once.
    margin = 0.2
    lo = np.searchsorted(t, starts - margin)
    hi = np.searchsorted(t, starts + cfg.window_s + margin)
    slices = [(t[a:b], goal[a:b], actual[a:b], s) for a, b, s in zip(lo, hi, starts, strict=True)]
    n = args.windows
    feats = [hexfeat.window_features(*slices[i % len(slices)], cfg) for i in range(len(slices))]

    def extract(i: int) -> None:
        tt, gg, aa, s = slices[i % len(slices)]
        hexfeat.window_features(tt, gg, aa, s, cfg)

    def predict(i: int) -> None:
        model.predict(feats[i % len(feats)])

    def both(i: int) -> None:
        tt, gg, aa, s = slices[i % len(slices)]
        model.predict(hexfeat.window_features(tt, gg, aa, s, cfg))

    for fn in (extract, predict, both):  # warm up
        _time_calls(fn, 200)
    results = {
        "features": _stats_us(_time_calls(extract, n)),
        "predict": _stats_us(_time_calls(predict, n)),
        "features+predict": _stats_us(_time_calls(both, n)),
    }
    t0 = time.perf_counter()
    _, st = hexfeat.recording_features(t, goal, actual, cfg)
    dt = time.perf_counter() - t0
    rec = {"windows": len(st), "seconds": dt, "windows_per_s": len(st) / dt}

    if args.json:
        print(json.dumps({"per_window": results, "recording": rec, "budget_ms": BUDGET_MS}))
        return 0
    print(f"\nper-window latency over {n} windows (one core, Python API), budget {BUDGET_MS} ms:")
    print(f"  {'stage':<18}{'median':>12}{'p99':>12}{'max':>12}{'p99 / budget':>15}")
    for name, r in results.items():
        frac = r["p99_us"] / (BUDGET_MS * 1e3)
        print(
            f"  {name:<18}{r['median_us']:>10.1f}us{r['p99_us']:>10.1f}us"
            f"{r['max_us']:>10.1f}us{frac:>14.2%}"
        )
    print(
        f"\nrecording_features: {rec['windows']} windows of a {args.seconds:.0f} s recording "
        f"in {rec['seconds'] * 1e3:.1f} ms = {rec['windows_per_s']:,.0f} windows/s "
        f"on {os.cpu_count()} cores"
    )
    return 0


def _add_bench(sub: Any) -> None:
    p = sub.add_parser(
        "bench",
        help="measure the per-window latency of features and prediction",
        description="Per-window latency (median, p99) of feature extraction and SVM "
        "prediction on generated servo signals, against the paper's 10 ms budget.",
    )
    p.add_argument("--windows", type=int, default=5000, help="timed calls per stage")
    p.add_argument("--seconds", type=float, default=600.0, help="length of the test recording")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.set_defaults(func=bench_main)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hexfeat",
        description="Terrain classification from a legged robot's servo feedback.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    _add_bench(sub)
    try:
        from hexfeat.demo import add_subcommands
    except ImportError as exc:  # the simulator extra is not installed
        missing = str(exc)

        def unavailable(args: argparse.Namespace) -> int:
            print(
                f"hexfeat {args.command}: needs the simulator extra "
                f'(pip install "hexfeat[sim]"): {missing}',
                file=sys.stderr,
            )
            return 2

        for name in ("simulate", "evaluate", "demo"):
            sub.add_parser(name, help="(needs hexfeat[sim])").set_defaults(func=unavailable)
    else:
        add_subcommands(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    result: int = args.func(args)
    return result


if __name__ == "__main__":
    sys.exit(main())
