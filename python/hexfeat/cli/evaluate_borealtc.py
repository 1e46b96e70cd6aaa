"""``hexfeat evaluate-borealtc``: 5-fold and leave-one-run-out accuracy on a BorealTC folder."""

from __future__ import annotations

import argparse
import json
from typing import Any

from hexfeat.cli._common import print_table
from hexfeat.evaluation.borealtc import (
    HOP_S,
    PUBLISHED,
    RATE_HZ,
    SHIPPED_MODEL,
    WINDOW_S,
    borealtc_windows,
    evaluate_borealtc,
    export_shipped_model,
    predict_us_per_window,
    read_borealtc,
)

__all__ = ["run"]


def run(args: argparse.Namespace) -> int:
    """``hexfeat evaluate-borealtc DIR [--json] [--export MODEL.json]``: reads every
    run, cuts 1.7-s windows, computes the features, prints each model's accuracies, the
    shipped model's confusion tables, the feature time per window and the shipped
    model's Rust prediction time per window (or all of it as one JSON object);
    ``--export`` saves the shipped model."""
    runs = read_borealtc(args.dataset)
    ws = borealtc_windows(runs)
    results = evaluate_borealtc(ws)
    # The shipped model fitted on every window and run in Rust: its prediction time.
    shipped = export_shipped_model(ws)
    predict_us = predict_us_per_window(shipped, ws.X)
    if args.export is not None:
        shipped.save(args.export)
    summary: dict[str, Any] = {
        "runs": len(runs),
        "windows": len(ws.y),
        "windows_dropped": ws.n_dropped,
        "window_s": WINDOW_S,
        "hop_s": HOP_S,
        "rate_hz": RATE_HZ,
        "n_features": len(ws.names),
        "feature_us_per_window": ws.feature_us_per_window,
        "cut_us_per_window": 1e6 * ws.cut_s / max(1, len(ws.y)),
        "predict_us_per_window": predict_us,
        "exported": args.export,
        "shipped_model": SHIPPED_MODEL,
        "published_5fold_full_dataset": PUBLISHED,
        "models": {
            m: {
                "kfold_accuracy": t["kfold"].accuracy,
                "by_run_accuracy": t["by_run"].accuracy,
                "kfold": t["kfold"].to_json(),
                "by_run": t["by_run"].to_json(),
            }
            for m, t in results.items()
        },
    }
    if args.json:
        print(json.dumps(summary, indent=1))
        return 0
    print(
        f"{len(runs)} runs, {len(ws.y)} windows of {WINDOW_S} s (hop {HOP_S} s, "
        f"{ws.n_dropped} dropped), {len(ws.names)} features at {RATE_HZ:g} Hz"
    )
    print(f"{'model':<12}{'5-fold':>9}{'by run':>9}")
    for m, t in results.items():
        mark = "  (shipped)" if m == SHIPPED_MODEL else ""
        print(f"{m:<12}{100 * t['kfold'].accuracy:8.1f}%{100 * t['by_run'].accuracy:8.1f}%{mark}")
    pub = ", ".join(f"{k} {100 * v:.1f} %" for k, v in PUBLISHED.items())
    print(f"published, full dataset (68 runs), 5-fold: {pub}")
    print()
    for table in results[SHIPPED_MODEL].values():
        print_table(table)
    print(
        f"feature time {ws.feature_us_per_window:.0f} µs per window; the shipped model "
        f"in Rust (KernelOvoSvm) predicts in {predict_us:.0f} µs per window"
    )
    if args.export is not None:
        print(
            f"shipped model saved to {args.export} (stream a run with: hexfeat classify "
            f"{args.export} imu=imu_XX.csv pro=pro_XX.csv)"
        )
    return 0
