"""Fleet scale (issue 12): ``hexfeat.fleet.dask.extract`` of 1-minute logs to Parquet on a
``distributed.LocalCluster``.

- 200 logs on 2 worker processes against 1 (target: 2 workers >= 1.8x one), and on 2
  worker threads of one process (the CSV reader is Python and holds the GIL; only the
  feature extraction in Rust releases it);
- time per window for 100, 1 000 and 3 000 logs on 2 worker processes (target: flat
  within 20 %);
- overhead per log: 200 logs of 4 s (2 windows each) against the per-window time.

The logs are written once per session with :mod:`hexfeat.synthetic` and the recording
writer: 200 distinct 1-minute logs (64 windows each); the 1 000 and 3 000 sets add
hard links to them under other names (distinct log ids, files, Parquet outputs; the
page cache holds them all, so reading is CPU-bound as on a worker with a local disk).
Partitions of ``LOGS_PER_PARTITION`` logs (one Parquet file each).
Each case starts its own cluster outside the timed part and runs once untimed first
on 8 logs (the workers import hexfeat). Speed is never asserted here.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from bench_meta import tag

pytest.importorskip("distributed")
from distributed import Client, LocalCluster

import hexfeat.fleet.dask as hd
from hexfeat.io.recording import Recording, write_recording
from hexfeat.synthetic import servo_log

N_DISTINCT = 200
LOG_S = 60.0
WINDOWS_PER_LOG = 64  # 1-minute log, 2.7-s windows every 0.9 s
SCALING = [100, 1_000, 3_000]
#: Logs per task and Parquet file: a file's 666-column footer costs about as much to
#: write as the features of a one-minute log, so one file per log measures Parquet.
LOGS_PER_PARTITION = 10
#: Median time per window of each run, for the flatness target of the scaling cases.
_MEDIANS: dict[str, float] = {}


@pytest.fixture(scope="session")
def fleet(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    d = tmp_path_factory.mktemp("fleet-bench")
    base = []
    for i in range(N_DISTINCT):
        t, g, a = servo_log(LOG_S, seed=i, noise_ticks=0.5 + (i % 5))
        rec = Recording(t, g, a, ("grass", "rocks", "mulch")[i % 3], f"site-{i}", {})
        base.append(str(write_recording(rec, d / "base" / f"robot{i:04d}.csv")))
    sets = {N_DISTINCT: base}
    for n in SCALING:
        paths = []
        for k in range(n):
            p = d / f"set{n}" / f"robot{k:05d}.csv"
            p.parent.mkdir(exist_ok=True)
            os.link(base[k % N_DISTINCT], p)
            paths.append(str(p))
        sets[n] = paths
    short = []
    for i in range(N_DISTINCT):
        t, g, a = servo_log(4.0, seed=i)
        rec = Recording(t, g, a, "grass", f"short-{i}", {})
        short.append(str(write_recording(rec, d / "short" / f"robot{i:04d}.csv")))
    return {"sets": sets, "short": short, "out": d / "out"}


def _cluster(n_workers: int, processes: bool) -> Iterator[Client]:
    with (
        LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=processes,
            dashboard_address=":0",
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


@pytest.fixture(scope="module")
def one_worker() -> Iterator[Client]:
    yield from _cluster(1, processes=True)


@pytest.fixture(scope="module")
def two_workers() -> Iterator[Client]:
    yield from _cluster(2, processes=True)


@pytest.fixture(scope="module")
def two_threads() -> Iterator[Client]:
    yield from _cluster(2, processes=False)


def _run(benchmark: Any, client: Client, logs: list[str], out: Path, rounds: int) -> None:
    def go() -> hd.ExtractSummary:
        return hd.extract(logs, out, client=client, logs_per_partition=LOGS_PER_PARTITION)

    # warm-up: every worker imports hexfeat and dask.dataframe (a few logs each)
    hd.extract(logs[:8], out.parent / f"{out.name}-warm-up", client=client)
    summary = benchmark.pedantic(go, rounds=rounds, iterations=1)
    assert not summary.skipped
    benchmark.extra_info["windows"] = summary.n_windows
    benchmark.extra_info["bytes"] = summary.bytes
    benchmark.extra_info["bytes_per_row"] = summary.bytes / summary.n_windows


@pytest.mark.benchmark(group="dask: 200 one-minute logs")
def test_extract_200_logs_1_worker(benchmark: Any, fleet: dict[str, Any], one_worker: Client):
    logs = fleet["sets"][N_DISTINCT]
    tag(
        benchmark,
        "dask: 200 logs to Parquet, 2 worker processes vs 1",
        "baseline",
        items=len(logs) * WINDOWS_PER_LOG,
        unit="window",
        label="hexfeat.fleet.dask.extract on a LocalCluster of 1 worker process",
    )
    _run(benchmark, one_worker, logs, fleet["out"] / "w1", rounds=2)
    _MEDIANS["1 worker"] = benchmark.stats.stats.median


@pytest.mark.benchmark(group="dask: 200 one-minute logs")
def test_extract_200_logs_2_workers(benchmark: Any, fleet: dict[str, Any], two_workers: Client):
    logs = fleet["sets"][N_DISTINCT]
    n = len(logs) * WINDOWS_PER_LOG
    one = _MEDIANS.get("1 worker")
    tag(
        benchmark,
        "dask: 200 logs to Parquet, 2 worker processes vs 1",
        "hexfeat",
        items=n,
        unit="window",
        target=">= 1.8x one worker",
        target_min_rate=None if one is None else 1.8 * n / one,
        label="hexfeat.fleet.dask.extract on a LocalCluster of 2 worker processes",
    )
    _run(benchmark, two_workers, logs, fleet["out"] / "w2", rounds=2)


@pytest.mark.benchmark(group="dask: 200 one-minute logs")
def test_extract_200_logs_2_threads(benchmark: Any, fleet: dict[str, Any], two_threads: Client):
    logs = fleet["sets"][N_DISTINCT]
    tag(
        benchmark,
        "dask: 200 logs to Parquet, 2 worker threads (one process) vs 1 worker process",
        "hexfeat",
        items=len(logs) * WINDOWS_PER_LOG,
        unit="window",
        target="context (GIL-bound CSV reading)",
        label="hexfeat.fleet.dask.extract on a LocalCluster of 2 worker threads",
    )
    _run(benchmark, two_threads, logs, fleet["out"] / "t2", rounds=2)


@pytest.mark.parametrize("n_logs", SCALING)
@pytest.mark.benchmark(group="dask: time per window over N logs")
def test_extract_scaling(
    benchmark: Any, fleet: dict[str, Any], two_workers: Client, n_logs: int
) -> None:
    logs = fleet["sets"][n_logs]
    tag(
        benchmark,
        f"dask: {n_logs} logs to Parquet on 2 worker processes",
        "hexfeat",
        items=n_logs * WINDOWS_PER_LOG,
        unit="window",
        target="time per window flat within 20 % over 100 / 1 000 / 3 000 logs",
        label="hexfeat.fleet.dask.extract on a LocalCluster of 2 worker processes",
    )
    _run(benchmark, two_workers, logs, fleet["out"] / f"s{n_logs}", rounds=1)


@pytest.mark.benchmark(group="dask: overhead per log")
def test_extract_short_logs(benchmark: Any, fleet: dict[str, Any], two_workers: Client):
    logs = fleet["short"]
    tag(
        benchmark,
        "dask: 200 logs of 4 s (2 windows each) on 2 worker processes",
        "hexfeat",
        items=len(logs),
        unit="log",
        target="overhead per log (compare with the per-window time)",
        label="hexfeat.fleet.dask.extract on a LocalCluster of 2 worker processes",
    )
    _run(benchmark, two_workers, logs, fleet["out"] / "short", rounds=2)
