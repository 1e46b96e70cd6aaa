"""The floor table: what each stage of a window and of a prediction must cost on this CPU.

For every stage the work of the default configuration is counted (additions and
multiplications, divisions and square roots, compare/min/max operations, bytes read
from beyond L1) for the best known algorithm, and divided by the rates this CPU reaches
in criterion micro-benchmarks (``floor: ...`` in ``crates/hexfeat-core/benches/core.rs``:
256-bit vectors on L1-resident arrays, enough independent accumulators that throughput
bounds them). The stage itself is timed by the ``stage: ...`` benchmarks of the same run.
The method is described on docs/performance.md ("The floor table").

    python benches/floor.py                 # run the criterion benchmarks, print the table
    python benches/floor.py --from-criterion target/criterion   # format an earlier run
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# The default FeatureConfig (docs/math.md §1): a 2.7-s window on a 100-Hz grid, 6 servos,
# 16 phase bins, 25 amplitude bins; ~20-Hz servo logs give ~55 intervals per window. The
# model: 5 classes, 10 one-vs-one pairs over the 660 features.
N, S, B, K, R = 270, 6, 16, 25, 55
F, C = S * (5 * B + K + 5), 5
P = C * (C - 1) // 2
PER_BIN = N / B  # ~17 values in a bin (15-21 in real windows)
# Best known sorting network for 17 inputs: 71 comparators (Knuth TAOCP 3, 5.3.4; each
# comparator is one min and one max, four bins side by side in a 256-bit vector).
NETWORK_17 = 71

# The criterion benchmarks: the rates, then each stage.
RATE_ADDMUL = "floor: add+mul (8192 mul + 8192 add, registers, AVX2)"
RATE_DIV = "floor: division (1024, L1, AVX2)"
RATE_MINMAX = "floor: compare-exchange (1216 x 4 min/max, registers, AVX2)"
RATE_L2 = "floor: read 64 KiB (L2, AVX2)"
FILTER = "^(stage|floor|window_into cycled|svm predict 1 )"


@dataclass(frozen=True)
class Stage:
    name: str
    algorithm: str
    flops: float  # additions, subtractions, multiplications
    divs: float  # divisions and square roots
    cmps: float  # comparisons, min, max
    l2_bytes: float  # bytes that come from L2 (everything else sits in L1)
    bench: str | None  # the criterion benchmark that times the stage


def stages() -> list[Stage]:
    """The work of every stage for the default configuration (see the module docstring)."""
    log2n = math.log2(N)
    return [
        Stage(
            "grid location",
            f"one merge pass of the {N} grid points with the {R + 1} knots, shared by the "
            "servos (shared timestamps); one subtraction per offset",
            flops=N + 2 * R,
            divs=0,
            cmps=N + R,
            l2_bytes=0,
            bench="stage: locate the grid (shared timestamps)",
        ),
        Stage(
            "PCHIP pieces",
            f"{2 * S} signals x {R} intervals in SciPy's operations (8 divisions per "
            "interval: the divisions by h cannot become products with 1/h without "
            "changing bits); h and the slope weights computed once for the shared times",
            flops=2 * S * R * 7 + 6 * R,
            divs=2 * S * R * 8,
            cmps=2 * S * R * 4,
            l2_bytes=0,
            bench="stage: build the pieces (6 servos x goal, actual)",
        ),
        Stage(
            "evaluation",
            f"fused pass over the intervals: {N} points x {2 * S} signals, SciPy's power "
            "sum (3 products for s, s², s³; 3 multiply-adds without FMA) and the error",
            flops=N * 2 * S * 8 + N * S,
            divs=0,
            cmps=0,
            l2_bytes=0,
            bench="stage: evaluate goal and error (6 servos)",
        ),
        Stage(
            "gait phase",
            f"candidate minima (2 compares a sample) and the linear phase of {N} samples "
            "(one division each; the range test)",
            flops=2 * N,
            divs=N,
            cmps=4 * N,
            l2_bytes=0,
            bench="stage: gait phase",
        ),
        Stage(
            "bin statistics",
            f"{S * B} bins of ~{PER_BIN:.0f}: mean and std (4 flops a value, 3 divisions/"
            f"square roots a bin); min, median, max from the {NETWORK_17}-comparator "
            "sorting network of 17, four bins per vector",
            flops=S * B * 4 * PER_BIN,
            divs=S * B * 3,
            cmps=S * B * 2 * NETWORK_17,
            l2_bytes=0,
            bench="stage: bin statistics (6 servos x 16 bins)",
        ),
        Stage(
            "spectrum",
            f"per servo: Hamming window, a real FFT of {N} = 2·3³·5 (≈ 2.5 N log₂N flops, "
            f"mixed radix), {K} amplitudes (a square root and a division each), energy "
            "and the four shape moments",
            flops=S * (N + 2.5 * N * log2n + 5 * K + 12 * K),
            divs=S * 3 * K,
            cmps=0,
            l2_bytes=0,
            bench="stage: spectrum (6 servos)",
        ),
        Stage(
            "scaling",
            "folded into the weights and intercepts when the model is built: no work per "
            f"vector (unfolded it would be {F} subtractions and {F} divisions)",
            flops=0,
            divs=0,
            cmps=0,
            l2_bytes=0,
            bench=None,
        ),
        Stage(
            "decisions",
            f"{P} dot products of {F} (one multiply and one add per weight, no FMA: the "
            f"bits of the plain sum); {P * F * 8 / 1e3:.1f} kB of weights from L2",
            flops=2 * P * F,
            divs=0,
            cmps=0,
            l2_bytes=P * F * 8,
            bench="stage: decisions (10 pairs x 660)",
        ),
        Stage(
            "votes",
            f"{P} signs and the arg-max of {C} counts",
            flops=0,
            divs=0,
            cmps=P + C,
            l2_bytes=0,
            bench="stage: votes (10 pairs, 5 classes)",
        ),
    ]


WINDOW_STAGES = (
    "grid location",
    "PCHIP pieces",
    "evaluation",
    "gait phase",
    "bin statistics",
    "spectrum",
)


def read_criterion(folder: Path) -> dict[str, float]:
    """Median ns of every benchmark criterion saved under ``folder`` (its ``new`` run)."""
    medians: dict[str, float] = {}
    if not folder.is_dir():
        return medians
    for meta in folder.glob("**/new/benchmark.json"):
        try:
            info = json.loads(meta.read_text())
            est = json.loads((meta.parent / "estimates.json").read_text())
        except (OSError, ValueError):
            continue
        medians[info["full_id"]] = float(est["median"]["point_estimate"])
    return medians


@dataclass(frozen=True)
class Rates:
    ns_flop: float
    ns_div: float
    ns_cmp: float
    l2_bytes_per_ns: float


def rates(medians: dict[str, float]) -> Rates | None:
    try:
        return Rates(
            ns_flop=medians[RATE_ADDMUL] / 16384,
            ns_div=medians[RATE_DIV] / 1024,
            ns_cmp=medians[RATE_MINMAX] / (1216 * 4),
            l2_bytes_per_ns=65536 / medians[RATE_L2],
        )
    except KeyError:
        return None


def floor_ns(stage: Stage, r: Rates) -> float:
    """Compute and memory bounds, the larger of the two; the compute bound adds the
    operation kinds (they share the vector ports), a lower bound all the same since each
    rate is the kind's best throughput."""
    compute = stage.flops * r.ns_flop + stage.divs * r.ns_div + stage.cmps * r.ns_cmp
    return max(compute, stage.l2_bytes / r.l2_bytes_per_ns)


def fmt_ns(ns: float) -> str:
    return f"{ns / 1e3:.3g} µs" if ns >= 1e3 else f"{ns:.3g} ns"


def table(medians: dict[str, float]) -> str:
    r = rates(medians)
    if r is None:
        return (
            "The floor table needs the criterion rate benchmarks (`floor: ...`, AVX2); "
            "none were found."
        )
    lines = [
        f"Rates of this CPU (criterion, 256-bit vectors, L1): {1 / r.ns_flop:.3g} "
        f"adds/multiplies per ns, {1 / r.ns_div:.3g} divisions per ns, {1 / r.ns_cmp:.3g} "
        f"min/max per ns; L2 reads {r.l2_bytes_per_ns:.3g} bytes per ns.",
        "",
        "| stage | work (flops / div+sqrt / cmp / L2 bytes) | the floor assumes | floor "
        "| measured (criterion median) | measured / floor |",
        "|---|---|---|---|---|---|",
    ]
    window_floor = 0.0
    predict_floor = 0.0
    for st in stages():
        fl = floor_ns(st, r)
        if st.name in WINDOW_STAGES:
            window_floor += fl
        else:
            predict_floor += fl
        work = f"{st.flops:,.0f} / {st.divs:,.0f} / {st.cmps:,.0f} / {st.l2_bytes:,.0f}"
        measured = medians.get(st.bench) if st.bench is not None else None
        if measured is None:
            cell, ratio = ("—" if st.bench is None else "not run"), ""
        else:
            cell = fmt_ns(measured)
            ratio = f"{measured / fl:.3g}×" if fl > 0 else ""
        lines.append(f"| {st.name} | {work} | {st.algorithm} | {fmt_ns(fl)} | {cell} | {ratio} |")
    for name, fl, bench in (
        (
            "whole window (660 features)",
            window_floor,
            "window_into cycled over 32 windows (660 features)",
        ),
        ("whole prediction (1 vector)", predict_floor, "svm predict 1 x 660 (5 classes)"),
    ):
        measured = medians.get(bench)
        cell = fmt_ns(measured) if measured is not None else "not run"
        ratio = f"{measured / fl:.3g}×" if measured is not None else ""
        lines.append(
            f"| **{name}** | | sum of the stages above | {fmt_ns(fl)} | {cell} | {ratio} |"
        )
    return "\n".join(lines)


def target_dir() -> Path:
    return Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))


def run_criterion(measurement_s: float = 3.0) -> int:
    """Run the stage and rate benchmarks (criterion saves them under target/criterion)."""
    cargo = shutil.which("cargo")
    if cargo is None:
        print("cargo not found: the floor table is not measured", file=sys.stderr)
        return 1
    cmd = [
        cargo,
        "bench",
        "--locked",
        "-p",
        "hexfeat-core",
        "--bench",
        "core",
        "--",
        "--warm-up-time",
        "1",
        "--measurement-time",
        str(measurement_s),
        FILTER,
    ]
    print("$", " ".join(cmd), file=sys.stderr)
    return subprocess.call(cmd, cwd=ROOT, stdout=sys.stderr)


def section(medians: dict[str, float]) -> str:
    """The results page's section."""
    return "\n".join(
        [
            "## The floor table",
            "",
            "Each stage's arithmetic floor on this CPU beside its criterion time in the same "
            "run (`cargo bench --bench core -- 'stage|floor'`, formatted by "
            "`benches/floor.py`; the method: [performance.md](performance.md#the-floor-table)).",
            "",
            table(medians),
        ]
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--from-criterion", type=Path, help="format criterion's saved results")
    args = p.parse_args(argv)
    folder = args.from_criterion
    if folder is None:
        rc = run_criterion()
        if rc != 0:
            return rc
        folder = target_dir() / "criterion"
    print(section(read_criterion(folder)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
