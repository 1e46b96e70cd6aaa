"""``hexfeat evaluate-borealtc``: 5-fold and leave-one-run-out accuracy on a BorealTC
folder; with ``--nested`` the nested grouped selection, fusion and calibration, with
``--unknown`` the leave-one-terrain-out novelty test, with ``--train/--test`` one folder
against another."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from hexfeat.cli._common import print_table, try_figures
from hexfeat.errors import InputError
from hexfeat.evaluation.borealtc import (
    FEATURE_SETS,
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
from hexfeat.evaluation.calibration import reliability
from hexfeat.evaluation.file_calibration import shipped_calibration_report
from hexfeat.evaluation.honest import (
    DEFAULT_FAMILIES,
    fused_reliability,
    nested_report,
    train_test_report,
    unknown_report,
)
from hexfeat.models.extras import with_novelty

__all__ = ["run"]


def _families(args: argparse.Namespace) -> list[str]:
    if args.models is None:
        return list(DEFAULT_FAMILIES)
    return [m.strip() for m in str(args.models).split(",") if m.strip()]


def _pct(d: dict[str, Any]) -> str:
    return f"{100 * d['accuracy']:6.1f} % (F1 {100 * d['macro_f1']:5.1f} %)"


def _usage_error(message: str) -> int:
    """A usage error as argparse reports one: one line on stderr, exit status 2."""
    print(f"hexfeat evaluate-borealtc: error: {message}", file=sys.stderr)
    return 2


def _train_test(args: argparse.Namespace) -> int:
    if args.train is None or args.test is None or args.dataset is not None:
        return _usage_error("--train and --test: give both, and no DATASET beside them")
    fs = FEATURE_SETS[args.features]
    train = borealtc_windows(read_borealtc(args.train), fs())
    test = borealtc_windows(read_borealtc(args.test), fs())
    report = train_test_report(train, test, _families(args))
    summary = {
        "train": str(args.train),
        "test": str(args.test),
        "features": args.features,
        "train_windows": len(train.y),
        "test_windows": len(test.y),
        "models": report,
    }
    if args.json:
        print(json.dumps(summary, indent=1))
        return 0
    print(
        f"trained on {args.train} ({len(train.y)} windows), tested on {args.test} "
        f"({len(test.y)} windows), features {args.features!r}"
    )
    for f, e in report.items():
        line = f"{f:<11} {_pct(e['test'])}"
        if "test_fused" in e:
            line += f"   fused {_pct(e['test_fused'])}   ECE {e['ece']['raw']:.3f}"
        print(line)
    return 0


def run(args: argparse.Namespace) -> int:
    """``hexfeat evaluate-borealtc DIR [--json] [--export MODEL.json] [--features F]
    [--nested] [--unknown] [--reliability PNG]`` or ``--train DIR --test DIR``: reads
    every run, cuts 1.7-s windows, computes the features, prints each model's accuracies
    and macro-F1, the shipped model's confusion tables, the feature time per window and
    the shipped model's Rust prediction time per window (or all of it as one JSON
    object); ``--export`` saves the shipped model."""
    if args.train is not None or args.test is not None:
        return _train_test(args)
    if args.dataset is None:
        return _usage_error("DATASET: give a folder in the BorealTC layout (or --train and --test)")
    runs = read_borealtc(args.dataset)
    ws = borealtc_windows(runs, FEATURE_SETS[args.features]())
    results = evaluate_borealtc(ws)
    # the shipped file's probabilities on runs it never saw: raw and calibrated
    shipped_cal = shipped_calibration_report(ws)
    # The shipped model fitted on every window and run in Rust: its prediction time.
    shipped = export_shipped_model(ws)
    predict_us = predict_us_per_window(shipped, ws.X)
    if args.export is not None:
        # the file also carries the novelty score, its threshold from the training runs
        with_novelty(shipped, ws.X, ws.y, ws.groups).save(args.export)
    nested: dict[str, Any] | None = None
    if args.nested or args.reliability is not None:
        nested, raw = nested_report(ws, _families(args))
        if args.reliability is not None:
            with_proba = [f for f, r in raw.items() if r.proba_fused is not None]
            if not with_proba:
                raise InputError("--reliability: none of --models gives probabilities")
            curves = {}
            for f in with_proba:
                r = raw[f]
                assert r.proba is not None
                curves[f"{f}, raw"] = reliability(r.proba, ws.y, r.classes)
                curves[f"{f}, fused"] = fused_reliability(r, ws.y)

            def draw() -> list[Path]:
                from hexfeat.evaluation.plots import plot_reliability

                title = "nested leave-one-run-out"
                return [plot_reliability(curves, args.reliability, title=title)]

            try_figures("evaluate-borealtc", draw)
    unknown = unknown_report(ws) if args.unknown else None
    summary: dict[str, Any] = {
        "runs": len(runs),
        "windows": len(ws.y),
        "windows_dropped": ws.n_dropped,
        "window_s": WINDOW_S,
        "hop_s": HOP_S,
        "rate_hz": RATE_HZ,
        "features": args.features,
        "n_features": len(ws.names),
        "feature_us_per_window": ws.feature_us_per_window,
        "cut_us_per_window": 1e6 * ws.cut_s / max(1, len(ws.y)),
        "predict_us_per_window": predict_us,
        "exported": args.export,
        "shipped_model": SHIPPED_MODEL,
        "shipped_calibration_by_run": shipped_cal,
        "published_5fold_full_dataset": PUBLISHED,
        "models": {
            m: {
                "kfold_accuracy": t["kfold"].accuracy,
                "by_run_accuracy": t["by_run"].accuracy,
                "kfold_macro_f1": t["kfold"].macro_f1,
                "by_run_macro_f1": t["by_run"].macro_f1,
                "kfold": t["kfold"].to_json(),
                "by_run": t["by_run"].to_json(),
            }
            for m, t in results.items()
        },
    }
    if nested is not None:
        summary["nested_by_run"] = nested
    if unknown is not None:
        summary["unknown_terrain"] = unknown
    if args.json:
        print(json.dumps(summary, indent=1))
        return 0
    print(
        f"{len(runs)} runs, {len(ws.y)} windows of {WINDOW_S} s (hop {HOP_S} s, "
        f"{ws.n_dropped} dropped), {len(ws.names)} features ({args.features}) at {RATE_HZ:g} Hz"
    )
    print(f"{'model':<12}{'by run':>9}{'F1':>8}{'5-fold':>9}{'F1':>8}")
    for m, t in results.items():
        mark = "  (shipped)" if m == SHIPPED_MODEL else ""
        k, g = t["kfold"], t["by_run"]
        print(
            f"{m:<12}{100 * g.accuracy:8.1f}%{100 * g.macro_f1:7.1f}%"
            f"{100 * k.accuracy:8.1f}%{100 * k.macro_f1:7.1f}%{mark}"
        )
    pub = ", ".join(f"{k} {100 * v:.1f} %" for k, v in PUBLISHED.items())
    print(f"published, full dataset (68 runs), 5-fold: {pub}")
    if shipped_cal is not None:
        raw, cal = shipped_cal["raw"], shipped_cal["calibrated"]
        print(
            f"shipped model's probabilities by run (nested: the file's "
            f"{shipped_cal['method']} calibration fitted on the training runs): ECE raw "
            f"{raw['ece']:.3f}, calibrated {cal['ece']:.3f}; log-loss {raw['log_loss']:.2f} "
            f"-> {cal['log_loss']:.2f}"
        )
    print()
    if nested is not None:
        print("nested leave-one-run-out (every setting chosen by grouped CV on the training runs):")
        for f, e in nested.items():
            line = f"{f:<11} {_pct(e['by_run'])}"
            if "by_run_fused" in e:
                ece = e["ece"]
                line += (
                    f"   Bayes filter {_pct(e['by_run_fused'])}   ECE raw {ece['raw']:.3f}, "
                    f"temperature {ece['temperature']:.3f}, fused {ece['fused']:.3f}"
                )
            print(line + ("" if e["rust_predictor"] else "   (no Rust predictor)"))
        print()
    if unknown is not None:
        au = ", ".join(f"{t} {v:.2f}" for t, v in unknown["auroc"].items())
        print(
            f"unknown terrain, leave-one-terrain-out ({unknown['method']} score): AUROC "
            f"{unknown['mean_auroc']:.2f} ({au}); known windows lost "
            f"{100 * unknown['mean_known_lost']:.1f} %"
        )
        print()
    for table in results[SHIPPED_MODEL].values():
        print_table(table)
    print(
        f"feature time {ws.feature_us_per_window:.0f} µs per window; the shipped model "
        f"in Rust ({type(shipped).__name__}) predicts in {predict_us:.0f} µs per window"
    )
    if args.export is not None:
        print(
            f"shipped model saved to {args.export} (stream a run with: hexfeat classify "
            f"{args.export} imu=imu_XX.csv pro=pro_XX.csv)"
        )
    return 0
