"""``hexfeat evaluate``: k-fold and leave-one-location-out validation of a dataset folder."""

from __future__ import annotations

import argparse
from pathlib import Path

from hexfeat.cli._common import print_table, try_figures
from hexfeat.evaluation.confusion import save_tables
from hexfeat.evaluation.cross_validation import check_labels, evaluations, merged_suffix
from hexfeat.features.windows import extract_windows
from hexfeat.io.recording import read_dataset

__all__ = ["run"]


def run(args: argparse.Namespace) -> int:
    """``hexfeat evaluate DATASET [--merge rocks+mulch] [--out DIR] [--folds 10] [-C 1]``.

    Each table is printed and its JSON written as soon as it is computed; the PNG
    figures come last and are skipped with a warning when matplotlib is missing.
    """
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
    return 0
