"""``hexfeat evaluate``: k-fold and leave-one-location-out validation of a dataset folder,
the grouped figures (accuracy, macro-F1, calibration; ``--unknown`` the
leave-one-terrain-out novelty test), or ``--train DIR --test DIR``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from hexfeat.cli._common import print_table, try_figures
from hexfeat.errors import InputError
from hexfeat.evaluation.confusion import save_tables
from hexfeat.evaluation.cross_validation import (
    check_labels,
    cross_validate_scored,
    merge_labels,
    merged_suffix,
)
from hexfeat.evaluation.servo_fusion import fused_summary, nested_fused_lolo
from hexfeat.evaluation.servo_grouped import grouped_summary, train_test_summary
from hexfeat.features.windows import extract_windows
from hexfeat.io.recording import read_dataset
from hexfeat.models.estimators import TerrainClassifier

__all__ = ["run"]


def _usage_error(message: str) -> int:
    """A usage error as argparse reports one: one line on stderr, exit status 2."""
    print(f"hexfeat evaluate: error: {message}", file=sys.stderr)
    return 2


def _grouped_line(g: dict[str, Any]) -> str:
    ece = (
        "ECE n/a (a terrain has one location only)"
        if g["ece"] is None
        else f"ECE {g['ece']:.3f} (temperature calibration cross-fitted by location)"
    )
    return (
        f"grouped (leave-one-location-out): accuracy {100 * g['accuracy']:.1f} %, macro-F1 "
        f"{100 * g['macro_f1']:.1f} %, {ece}"
    )


def _fused_line(f: dict[str, Any]) -> str:
    return (
        f"leave-one-location-out + Bayes filter (nested: switch probability "
        f"{f['switch_prob_median']:g}, filter temperature {f['fusion_temperature_median']:g}, "
        f"temperature of the {f['evidence']} map {f['temperature_median']:.3g}, medians of "
        f"the choices made "
        f"by grouped 5-fold over the training locations): accuracy {100 * f['accuracy']:.1f} %, "
        f"macro-F1 {100 * f['macro_f1']:.1f} %, ECE {f['ece']:.3f} (per window, same "
        f"calibration: accuracy {100 * f['unfused_accuracy']:.1f} %, ECE {f['unfused_ece']:.3f})"
    )


def _train_test(args: argparse.Namespace) -> int:
    if args.train is None or args.test is None or args.dataset is not None:
        return _usage_error("--train and --test: give both, and no DATASET beside them")
    if getattr(args, "fusion", False):
        return _usage_error("--fusion: only with DATASET (leave-one-location-out)")
    merges = list(args.merge or [])
    train = extract_windows(read_dataset(args.train))
    test = extract_windows(read_dataset(args.test))
    ytr = check_labels(train.y, merges)
    yte = merge_labels(test.y, merges)
    table, s = train_test_summary(
        TerrainClassifier(C=args.C), train.X, ytr, train.groups, test.X, yte
    )
    if args.json:
        print(json.dumps({"train": args.train, "test": args.test, **s}, indent=1))
        return 0
    print(
        f"trained on {args.train} ({len(ytr)} windows), tested on {args.test} ({len(yte)} windows)"
    )
    print_table(table)
    print(
        f"accuracy {100 * s['accuracy']:.1f} %, macro-F1 {100 * s['macro_f1']:.1f} %, "
        f"ECE {s['ece']:.3f} (temperature {s['temperature']:.3g} from the training "
        "folder's grouped CV)"
    )
    return 0


def run(args: argparse.Namespace) -> int:
    """``hexfeat evaluate DATASET [--merge rocks+mulch] [--out DIR] [--folds 10] [-C 1]
    [--export MODEL] [--unknown] [--fusion] [--json]`` or ``--train DIR --test DIR``.

    Each table is printed and its JSON written as soon as it is computed, then the
    grouped figures (leave-one-location-out accuracy, macro-F1 and ECE; with
    ``--unknown`` the leave-one-terrain-out AUROC of the novelty score; with ``--fusion``
    nested leave-one-location-out with the Bayes filter,
    :mod:`hexfeat.evaluation.servo_fusion`, its table printed after the grouped lines),
    written to ``grouped.json``; the PNG figures come last and are skipped with a warning when
    matplotlib is missing. ``--export`` then fits the same classifier on every window
    (with the merged labels) and saves it for ``hexfeat classify``.
    """
    if getattr(args, "train", None) is not None or getattr(args, "test", None) is not None:
        return _train_test(args)
    if args.dataset is None:
        return _usage_error("DATASET: give a dataset folder (or --train and --test)")
    export = getattr(args, "export", None)
    if export is not None and (Path(export).is_dir() or not Path(export).parent.is_dir()):
        raise InputError(f"--export {export}: expected a file path in an existing folder")
    recs = read_dataset(args.dataset)
    merges = list(args.merge or [])
    check_labels([r.terrain for r in recs], merges)  # before the long part
    ws = extract_windows(recs)
    out = Path(args.out) if args.out else Path(args.dataset) / "evaluation"
    suffix = merged_suffix(merges)
    tables = {}
    lolo = None
    quiet = bool(getattr(args, "json", False))
    for name in ("kfold", "lolo"):
        _, table, cv = cross_validate_scored(
            ws, name, merges=merges, k=args.folds, C=args.C, scores=name == "lolo"
        )
        if not quiet:
            print_table(table)
        save_tables({name: table}, out, suffix)
        tables[name] = table
        if name == "lolo":
            lolo = cv
    assert lolo is not None
    grouped = grouped_summary(lolo, ws.groups, ws.X, unknown=bool(getattr(args, "unknown", False)))
    if getattr(args, "fusion", False):
        fused = nested_fused_lolo(
            TerrainClassifier(C=args.C),
            ws.X,
            lolo.y,
            ws.groups,
            ws.recording,
            ws.start_s,
            outer=lolo,
            show_progress=None,
        )
        grouped["lolo_fused"] = fused_summary(fused)
        title = tables["lolo"].title + " + Bayes filter (nested)"
        tables["lolo_fused"] = fused.confusion(title=title)
        save_tables({"lolo_fused": tables["lolo_fused"]}, out, suffix)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"grouped{suffix}.json").write_text(json.dumps(grouped, indent=1), encoding="utf-8")
    if quiet:
        print(
            json.dumps({"kfold_accuracy": tables["kfold"].accuracy, "grouped": grouped}, indent=1)
        )
    else:
        print(_grouped_line(grouped))
        u = grouped.get("unknown_terrain")
        if u is not None:
            au = ", ".join(f"{t} {v:.2f}" for t, v in u["auroc"].items())
            print(
                f"unknown terrain, leave-one-terrain-out (loglik score): AUROC "
                f"{u['mean_auroc']:.2f} ({au}); known windows lost "
                f"{100 * u['mean_known_lost']:.1f} %"
            )
        if "lolo_fused" in grouped:
            print_table(tables["lolo_fused"])
            print(_fused_line(grouped["lolo_fused"]))

    def draw() -> list[Path]:
        from hexfeat.evaluation.plots import plot_confusions

        return plot_confusions(tables, out, suffix)

    if not quiet:
        kinds = "JSON and PNG" if try_figures("evaluate", draw) is not None else "JSON"
        print(f"confusion matrices ({kinds}) in {out}")
    if export is not None:
        y = check_labels(ws.y, merges)
        TerrainClassifier(C=args.C).fit(ws.X, y).export(export)
        if not quiet:
            print(f"model fitted on all {len(y)} windows saved to {export}")
            print(f"  (stream a recording with: hexfeat classify {export} RECORDING.csv)")
    return 0
