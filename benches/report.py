"""Run the hexfeat benchmarks and print a Markdown table of the results.

    python benches/report.py                    # run the suite, print the table
    python benches/report.py --json out.json    # ... and keep pytest-benchmark's JSON
    python benches/report.py --from-json out.json   # only format an earlier run
    python benches/report.py --wait-load 1.5    # first wait until the machine is quiet
    python benches/report.py --page docs/results.md  # write the generated results page
    python benches/report.py --no-floor         # without the criterion floor table

The suite is ``pytest benches --benchmark-only --benchmark-json=FILE``. For every case the
table gives the medians of hexfeat and of its NumPy/SciPy baseline, the ratio
baseline/hexfeat, the target and whether hexfeat meets it; scikit-learn's own prediction
is listed for context under the SVM cases. The machine is described below the table.
After the suite, the criterion stage and rate benchmarks run (``benches/floor.py``) and
the floor table follows: each stage's arithmetic floor on this CPU beside its time.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shlex
import subprocess
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path
from typing import Any

import floor  # benches/floor.py, beside this script
import targets  # benches/targets.py

ROOT = Path(__file__).resolve().parent.parent


def run_suite(json_path: Path, extra: list[str]) -> int:
    cmd = [
        sys.executable,
        "-m",
        "pytest",
        "benches",
        "--benchmark-only",
        f"--benchmark-json={json_path}",
        "-q",
        *extra,
    ]
    print("$", " ".join(cmd), file=sys.stderr)
    return subprocess.call(cmd, cwd=ROOT, stdout=sys.stderr)


def wait_for_load(max_load: float, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while os.getloadavg()[0] > max_load and time.monotonic() < deadline:
        print(f"load average {os.getloadavg()[0]:.2f} > {max_load}: waiting ...", file=sys.stderr)
        time.sleep(15)


class CpuMeter:
    """How busy the machine was during the run apart from the benchmarks themselves:
    CPU time of all processes (from /proc/stat) minus that of our pytest child."""

    def __init__(self) -> None:
        self.start = self._snapshot()

    @staticmethod
    def _snapshot() -> tuple[float, float, float, float] | None:
        try:
            fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
        except OSError:
            return None
        ticks = [int(x) for x in fields]
        hz = os.sysconf("SC_CLK_TCK")
        # user nice system idle iowait irq softirq steal (guest is counted in user)
        busy = (ticks[0] + ticks[1] + ticks[2] + ticks[5] + ticks[6]) / hz
        steal = ticks[7] / hz if len(ticks) > 7 else 0.0
        own = resource.getrusage(resource.RUSAGE_CHILDREN)
        return time.monotonic(), busy, steal, own.ru_utime + own.ru_stime

    def summary(self) -> str:
        end = self._snapshot()
        if self.start is None or end is None:
            return "unknown"
        wall = end[0] - self.start[0]
        cores = os.cpu_count() or 1
        busy = end[1] - self.start[1]
        steal = end[2] - self.start[2]
        own = end[3] - self.start[3]
        other = max(0.0, busy - own)
        return (
            f"the benchmarks used {own / wall:.2f} cores on average over {wall:.0f} s, "
            f"other processes {other / wall:.2f} cores, hypervisor steal "
            f"{steal / (wall * cores):.1%}"
        )


# --- formatting ---------------------------------------------------------------------------


def fmt_time(seconds: float) -> str:
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6)):
        if seconds >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds / 1e-9:.3g} ns"


def fmt_rate(per_s: float, unit: str) -> str:
    if per_s >= 1e6:
        return f"{per_s / 1e6:.3g} M {unit}s/s"
    return f"{per_s:,.0f} {unit}s/s"


def fmt_cell(bench: dict[str, Any]) -> str:
    median = bench["stats"]["median"]
    info = bench["extra_info"]
    if info.get("items", 1) > 1 or "target_min_rate" in info:
        return f"{fmt_time(median)} ({fmt_rate(info['items'] / median, info['unit'])})"
    return fmt_time(median)


def met(hexfeat: dict[str, Any], ratio: float) -> str:
    info = hexfeat["extra_info"]
    median = hexfeat["stats"]["median"]
    ok = True
    if "target_min_ratio" in info:
        ok = ok and ratio >= info["target_min_ratio"]
    if "target_max_median_s" in info:
        ok = ok and median <= info["target_max_median_s"]
    if "target_min_rate" in info:
        ok = ok and info["items"] / median >= info["target_min_rate"]
    return "yes" if ok else "**no**"


def table(benchmarks: list[dict[str, Any]]) -> str:
    cases: dict[str, dict[str, dict[str, Any]]] = {}
    order: dict[str, str] = {}
    for b in benchmarks:
        info = b["extra_info"]
        cases.setdefault(info["case"], {})[info["impl"]] = b
        order.setdefault(info["case"], b["group"] or "")
    lines = [
        "| case | hexfeat median | baseline median | ratio (baseline/hexfeat) | target | met? |",
        "|---|---|---|---|---|---|",
    ]
    notes: list[str] = []
    for case in sorted(cases, key=lambda c: order[c]):
        impls = cases[case]
        hx = impls.get("hexfeat")
        base = impls.get("baseline")
        if hx is None or base is None:
            notes.append(f"incomplete case {case!r}: {sorted(impls)}")
            continue
        ratio = base["stats"]["median"] / hx["stats"]["median"]
        lines.append(
            f"| {case} | {fmt_cell(hx)} | {fmt_cell(base)} | {ratio:.3g}× "
            f"| {hx['extra_info']['target']} | {met(hx, ratio)} |"
        )
        # every other implementation of the case (scikit-learn, peer libraries): context
        for name in sorted(k for k in impls if k not in ("hexfeat", "baseline")):
            other = impls[name]
            ratio = other["stats"]["median"] / hx["stats"]["median"]
            shown = "scikit-learn" if name == "sklearn" else name
            lines.append(
                f"| ↳ same, against {shown} (context) | {fmt_cell(hx)} | {fmt_cell(other)} "
                f"| {ratio:.3g}× | | |"
            )
    timed = list(dict.fromkeys(b["extra_info"]["label"] for b in benchmarks))
    out = "\n".join(lines)
    out += "\n\nTimed calls: " + "; ".join(f"`{label}`" for label in timed) + "."
    if notes:
        out += "\n\n" + "\n".join(notes)
    return out


# --- machine ------------------------------------------------------------------------------


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "not installed"


def machine(load: tuple[tuple[float, ...], tuple[float, ...], str] | None) -> str:
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count() or 0
    try:
        import hexfeat

        hexfeat_version = hexfeat.__version__
    except ImportError:
        hexfeat_version = "not importable"
    if load is None:
        load_line = "- load average: not recorded (formatted from an earlier JSON)"
    else:
        before, after = ("/".join(f"{x:.2f}" for x in la) for la in load[:2])
        load_line = (
            f"- load average (1/5/15 min) before the run {before}, after {after}; "
            f"during the run {load[2]}"
        )
    return "\n".join(
        [
            f"- machine: {platform.platform()}, CPU {cpu_model()}, "
            f"{os.cpu_count()} cores ({usable} usable)",
            f"- Python {platform.python_version()}, hexfeat {hexfeat_version}, "
            f"numpy {version('numpy')}, scipy {version('scipy')}, "
            f"scikit-learn {version('scikit-learn')}, "
            f"pytest-benchmark {version('pytest-benchmark')}",
            load_line,
            f"- date {time.strftime('%Y-%m-%d %H:%M %Z')}",
        ]
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", type=Path, help="keep pytest-benchmark's JSON here")
    p.add_argument("--from-json", type=Path, help="format this JSON instead of running")
    p.add_argument(
        "--wait-load",
        type=float,
        metavar="LOAD",
        help="before running, wait (up to 10 min) until the 1-min load average is <= LOAD",
    )
    p.add_argument(
        "--page",
        type=Path,
        metavar="MD",
        help="also write the results page (docs/results.md): this run alone, dated, with "
        "the machine and versions in its header",
    )
    p.add_argument(
        "--no-floor",
        action="store_true",
        help="skip the criterion stage benchmarks and the floor table",
    )
    p.add_argument("pytest_args", nargs="*", help="extra arguments for pytest (after --)")
    args = p.parse_args(argv)

    load = None
    if args.from_json is not None:
        data = json.loads(args.from_json.read_text())
    else:
        if args.wait_load is not None:
            wait_for_load(args.wait_load, 600.0)
        load_before = os.getloadavg()
        meter = CpuMeter()
        with tempfile.TemporaryDirectory() as tmp:
            path = args.json if args.json is not None else Path(tmp) / "bench.json"
            rc = run_suite(path.resolve(), args.pytest_args)
            load = (load_before, os.getloadavg(), meter.summary())
            if rc != 0:
                print(f"benchmark run failed (pytest exit code {rc})", file=sys.stderr)
                return rc
            data = json.loads(path.read_text())
    floor_section = ""
    medians: dict[str, float] = {}
    if not args.no_floor:
        # Run in the same session as the suite (same machine, same load); formatting an
        # earlier JSON uses the criterion results already saved.
        if args.from_json is None and floor.run_criterion() != 0:
            print("criterion stage benchmarks failed", file=sys.stderr)
        medians = floor.read_criterion(floor.target_dir() / "criterion")
        floor_section = floor.section(medians)
    sys.stderr.flush()
    body = table(data["benchmarks"])
    body += "\n\n" + targets.section(data["benchmarks"], medians)
    if floor_section:
        body += "\n\n" + floor_section
    about = machine(load)
    print(body)
    print()
    print(about)
    if args.page is not None:
        args.page.write_text(page(body, about, args.pytest_args), encoding="utf-8")
        print(f"wrote {args.page}", file=sys.stderr)
    return 0


def page(body: str, about: str, pytest_args: list[str]) -> str:
    """The results page: one run's table under a header naming the run, nothing else
    (no earlier figures: a page of one run can be compared only with itself)."""
    cmd = "python benches/report.py --page docs/results.md"
    if pytest_args:
        cmd += " -- " + shlex.join(pytest_args)
    return "\n".join(
        [
            "# Results: one benchmark run",
            "",
            f"Generated by `{cmd}`; do not edit by hand. Every case runs beside a NumPy/SciPy",
            "implementation of the same spec (`tests/reference.py`, `benches/numpy_baseline.py`)",
            "or scikit-learn in the same run, so compare the **ratios**: absolute times move",
            "with the machine and its load. Where the time goes: [performance.md](performance.md).",
            "",
            about,
            "",
            body,
            "",
        ]
    )


if __name__ == "__main__":
    sys.exit(main())
