"""``hexfeat simulate``: a simulated dataset folder (needs the ``sim`` extra)."""

from __future__ import annotations

import argparse

from hexfeat.cli._common import require

__all__ = ["run"]


def run(args: argparse.Namespace) -> int:
    """``hexfeat simulate --locations N --seconds S --out DIR [--seed] [--runs] [--workers]``."""
    require("mujoco")
    from hexfeat.sim.dataset import simulate_dataset

    paths = simulate_dataset(
        args.locations, args.seconds, args.out, seed=args.seed, runs=args.runs, workers=args.workers
    )
    print(f"wrote {len(paths)} recordings to {args.out}")
    return 0
