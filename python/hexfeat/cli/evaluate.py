"""``hexfeat evaluate``: k-fold and leave-one-location-out validation of a dataset folder."""

from __future__ import annotations

import argparse
from pathlib import Path

from hexfeat.cli._common import print_table, try_figures
from hexfeat.errors import InputError
from hexfeat.evaluation.confusion import save_tables
from hexfeat.evaluation.cross_validation import check_labels, evaluations, merged_suffix
from hexfeat.features.windows import extract_windows
from hexfeat.io.recording import read_dataset
from hexfeat.models.estimators import TerrainClassifier

__all__ = ["run"]


def run(args: argparse.Namespace) -> int:
    """``hexfeat evaluate DATASET [--merge rocks+mulch] [--out DIR] [--folds 10] [-C 1]
    [--export MODEL]``.

    Each table is printed and its JSON written as soon as it is computed; the PNG
    figures come last and are skipped with a warning when matplotlib is missing.
    ``--export`` then fits the same classifier on every window (with the merged labels)
    and saves it for ``hexfeat classify`` (:func:`hexfeat.load_model`).
    """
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
    for name, table in evaluations(ws, merges=merges, k=args.folds, C=args.C):
        print_table(table)
        save_tables({name: table}, out, suffix)
        tables[name] = table

    def draw() -> list[Path]:
        from hexfeat.evaluation.plots import plot_confusions

        return plot_confusions(tables, out, suffix)

    kinds = "JSON and PNG" if try_figures("evaluate", draw) is not None else "JSON"
    print(f"confusion matrices ({kinds}) in {out}")
    if export is not None:
        y = check_labels(ws.y, merges)
        TerrainClassifier(C=args.C).fit(ws.X, y).export(export)
        print(f"model fitted on all {len(y)} windows saved to {export}")
        print(f"  (stream a recording with: hexfeat classify {export} RECORDING.csv)")
    return 0
