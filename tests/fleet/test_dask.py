"""hexfeat.fleet.dask on a LocalCluster of two workers started here: Parquet equal to
``recording_features`` row for row, skipped logs with their reasons, a killed worker,
re-runs that overwrite, predictions with a model sent once per worker."""

from __future__ import annotations

import concurrent.futures
import json
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

import fsspec
import pandas as pd
from distributed import Client, LocalCluster

import hexfeat
import hexfeat.fleet.dask as hd
from hexfeat.io.recording import Recording, read_recording, write_recording
from hexfeat.synthetic import servo_log

TERRAINS = ("grass", "rocks", "mulch")
NAMES = hexfeat.FeatureConfig().feature_names()
TIMEOUT_S = 180.0  # every cluster run of a test ends in this time or fails


def _bounded(fn: Callable[[], Any]) -> Any:
    """``fn()`` in a thread, failing the test instead of hanging CI past ``TIMEOUT_S``."""
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        return pool.submit(fn).result(timeout=TIMEOUT_S)


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """Six good 12-s logs, a corrupt one, one too short for a window, one missing."""
    d = tmp_path_factory.mktemp("fleet")
    good = []
    for i in range(6):
        t, g, a = servo_log(12.0, seed=i, noise_ticks=1.0 + i)
        rec = Recording(t, g, a, TERRAINS[i % 3], f"site-{i}", {"robot": f"r{i % 2}"})
        good.append(str(write_recording(rec, d / f"robot{i}.csv")))
    corrupt = d / "corrupt.csv"
    text = Path(good[0]).read_text(encoding="utf-8").splitlines()
    text[40] = text[40][: len(text[40]) // 2]  # a truncated row, as a copy cut short
    corrupt.write_text("\n".join(text) + "\n", encoding="utf-8")
    t, g, a = servo_log(2.0, seed=9)
    short = write_recording(Recording(t, g, a, "grass", "short", {}), d / "short.csv")
    return {
        "good": good,
        "corrupt": str(corrupt),
        "short": str(short),
        "missing": str(d / "missing.csv"),
        "all": [*good[:3], str(corrupt), *good[3:], str(short), str(d / "missing.csv")],
    }


@pytest.fixture(scope="module")
def client() -> Iterator[Client]:
    """Two in-process workers of one thread each (fast to start)."""
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0"
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c


@pytest.fixture(scope="module")
def proc_client() -> Iterator[Client]:
    """Two worker processes of one thread each, under nannies that restart them."""
    with (
        LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            memory_limit="1GiB",
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c


def _reference(path: str, **kw: Any) -> tuple[np.ndarray, np.ndarray, Recording]:
    rec = read_recording(path)
    X, starts = hexfeat.recording_features(rec.t, rec.goal, rec.actual, on_phase_error="skip", **kw)
    return X, starts, rec


def _check_rows(df: pd.DataFrame, good: list[str]) -> None:
    assert sorted(set(df["log"])) == sorted(good)
    assert not df.duplicated(["log", "start_s"]).any()
    for path in good:
        X, starts, rec = _reference(path)
        rows = df[df["log"] == path].sort_values("window")
        assert len(rows) == len(starts) > 0
        np.testing.assert_array_equal(rows[NAMES].to_numpy(), X)
        np.testing.assert_array_equal(rows["start_s"].to_numpy(), starts)
        np.testing.assert_array_equal(rows["end_s"].to_numpy(), starts + 2.7)
        np.testing.assert_array_equal(rows["window"].to_numpy(), np.arange(len(starts)))
        assert set(rows["terrain"]) == {rec.terrain}
        assert set(rows["location"]) == {rec.location}


def test_parquet_equals_recording_features_and_skips_bad_logs(
    client: Client, logs: dict[str, Any], tmp_path: Path
) -> None:
    asked = list(logs["all"])
    summary = _bounded(lambda: hd.extract(asked, tmp_path / "out", client=client))
    assert asked == logs["all"]  # the caller's list is not modified
    df = pd.read_parquet(tmp_path / "out")  # pandas' own reader, not hexfeat's
    _check_rows(df, logs["good"])
    assert summary.n_logs == 9
    assert summary.n_windows == len(df)
    assert len(summary.files) == 6
    reasons = dict(summary.skipped)
    assert sorted(reasons) == sorted([logs["corrupt"], logs["short"], logs["missing"]])
    assert "RowError" in reasons[logs["corrupt"]] and "truncated" in reasons[logs["corrupt"]]
    assert "shorter than one window" in reasons[logs["short"]]
    assert "no such file" in reasons[logs["missing"]]
    assert summary.dashboard is not None and summary.dashboard.startswith("http")
    assert "skipped 3 logs" in summary.to_text()


def test_rerun_overwrites_and_never_appends(
    client: Client, logs: dict[str, Any], tmp_path: Path
) -> None:
    out = tmp_path / "out"
    first = _bounded(lambda: hd.extract(logs["good"], out, client=client))
    again = _bounded(lambda: hd.extract(logs["good"], out, client=client))
    assert first.files == again.files
    assert sorted(p.name for p in out.iterdir()) == sorted(Path(f).name for f in first.files)
    df = pd.read_parquet(out)
    assert len(df) == first.n_windows
    _check_rows(df, logs["good"])
    # a log that is now unreadable loses its old file instead of keeping stale rows
    bad = tmp_path / "robot-bad.csv"
    bad.write_text(Path(logs["good"][0]).read_text(encoding="utf-8"), encoding="utf-8")
    _bounded(lambda: hd.extract([str(bad)], out, client=client))
    assert len(pd.read_parquet(out)) == first.n_windows + len(_reference(str(bad))[1])
    bad.write_text("# hexfeat-recording: 1\n", encoding="utf-8")
    third = _bounded(lambda: hd.extract([str(bad)], out, client=client))
    assert third.files == [] and len(third.skipped) == 1
    assert len(pd.read_parquet(out)) == first.n_windows


def test_partition_by_label_and_groups_of_logs(
    client: Client, logs: dict[str, Any], tmp_path: Path
) -> None:
    out = tmp_path / "out"
    summary = _bounded(
        lambda: hd.extract(
            logs["all"], out, client=client, partition_by="label", logs_per_partition=4
        )
    )
    dirs = sorted(p.name for p in out.iterdir())
    assert dirs == sorted(f"label={t}" for t in TERRAINS)
    df = pd.read_parquet(out)  # the folder names give pandas a 'label' column
    assert (df["label"].astype(str) == df["terrain"].astype(str)).all()
    _check_rows(df, logs["good"])
    assert len(summary.skipped) == 3
    read = hd.read_windows(out)
    assert len(read) == len(df) and list(read.columns[:6]) == list(hd.LABEL_COLUMNS)


def test_lazy_frame_and_training_set_match_windows_dataset(
    client: Client, logs: dict[str, Any]
) -> None:
    frame = hd.windows_frame(logs["all"], client=client)
    assert frame.npartitions == len(logs["all"])
    assert list(frame.columns) == [*hd.LABEL_COLUMNS, *NAMES]
    X, y, groups = _bounded(lambda: hd.training_set(logs["all"], client=client))
    recs = [read_recording(p) for p in logs["good"]]
    Xr, yr, gr = hexfeat.windows_dataset(recs, on_phase_error="skip")
    np.testing.assert_array_equal(X, Xr)
    np.testing.assert_array_equal(y, yr)
    np.testing.assert_array_equal(groups, gr)


def test_fsspec_urls_and_the_local_scheduler(logs: dict[str, Any], tmp_path: Path) -> None:
    """``memory://`` logs (an fsspec file system of this process), computed without a
    cluster by Dask's local scheduler; a remote reason names the URL."""
    urls = []
    for i, path in enumerate(logs["good"][:2]):
        url = f"memory://fleet-test/day1/robot{i}.csv"
        with fsspec.open(url, "wb") as f:
            f.write(Path(path).read_bytes())
        urls.append(url)
    broken = "memory://fleet-test/day1/broken.csv"
    with fsspec.open(broken, "wb") as f:
        f.write(b"# hexfeat-recording: 2\n")
    summary = hd.extract([*urls, broken], tmp_path / "out")
    df = pd.read_parquet(tmp_path / "out")
    assert sorted(set(df["log"])) == urls
    for url, path in zip(urls, logs["good"][:2], strict=True):
        X, _, _ = _reference(path)
        np.testing.assert_array_equal(df[df["log"] == url][NAMES].to_numpy(), X)
    ((log, reason),) = summary.skipped
    assert log == broken and broken in reason and "version 2" in reason


def _model(logs: dict[str, Any]) -> hexfeat.LinearOvoSvm:
    recs = [read_recording(p) for p in logs["good"]]
    X, y, _ = hexfeat.windows_dataset(recs, on_phase_error="skip")
    return hexfeat.TerrainClassifier().fit(X, y).export()


def test_predictions_with_a_model_sent_once_per_worker(
    proc_client: Client, logs: dict[str, Any], tmp_path: Path
) -> None:
    model = _model(logs)
    path = tmp_path / "terrain.json"
    model.save(path)
    before = proc_client.run(lambda: hd.MODEL_REBUILDS)
    summary = _bounded(
        lambda: hd.extract(logs["all"], tmp_path / "out", model=path, client=proc_client)
    )
    # 9 partitions on 2 workers: each worker rebuilt the model from its JSON at most
    # once (the scattered copy), not once per task
    after = proc_client.run(lambda: hd.MODEL_REBUILDS)
    rebuilt = {w: after[w] - before.get(w, 0) for w in after}
    assert all(n <= 1 for n in rebuilt.values()), rebuilt
    assert len(summary.skipped) == 3
    df = pd.read_parquet(tmp_path / "out")
    assert set(df.columns) == {*hd.LABEL_COLUMNS, "prediction"} | {
        f"decision_{k}" for k in range(model.n_pairs)
    }
    for p in logs["good"]:
        X, starts, _ = _reference(p)
        rows = df[df["log"] == p].sort_values("window")
        np.testing.assert_array_equal(rows["start_s"].to_numpy(), starts)
        np.testing.assert_array_equal(rows["prediction"].to_numpy(dtype=str), model.predict(X))
        dec = rows[[f"decision_{k}" for k in range(model.n_pairs)]].to_numpy()
        np.testing.assert_array_equal(dec, model.decision_function(X))


def test_model_with_features_on_the_lazy_frame(client: Client, logs: dict[str, Any]) -> None:
    model = _model(logs)
    frame = hd.windows_frame(logs["good"][:2], model=model, with_features=True, client=client)
    df = _bounded(lambda: client.compute(frame).result())
    X = df[NAMES].to_numpy()
    np.testing.assert_array_equal(df["prediction"].to_numpy(dtype=str), model.predict(X))


def _kill_once(marker: str, victim: str) -> Callable[[str], Recording]:
    def read(path: str) -> Recording:
        if path == victim and not os.path.exists(marker):
            Path(marker).write_text("killed", encoding="utf-8")
            os._exit(1)  # the worker process dies mid-task, as a lost machine would
        return read_recording(path)

    return read


def test_killed_worker_loses_and_duplicates_no_row(
    proc_client: Client, logs: dict[str, Any], tmp_path: Path
) -> None:
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        marker = tmp_path / "killed"
        reader = _kill_once(str(marker), logs["good"][3])
        summary = _bounded(
            lambda: hd.extract(logs["all"], tmp_path / "out", reader=reader, client=proc_client)
        )
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    assert marker.exists()  # a worker did die mid-run
    assert len(summary.skipped) == 3
    df = pd.read_parquet(tmp_path / "out")
    _check_rows(df, logs["good"])
    assert len(df) == summary.n_windows


def test_bad_arguments_raise_clear_errors(logs: dict[str, Any], tmp_path: Path) -> None:
    good = logs["good"][:1]
    with pytest.raises(hexfeat.InputError, match="logs: expected a sequence"):
        hd.extract(logs["good"][0], tmp_path)
    with pytest.raises(hexfeat.InputError, match="logs: no log given"):
        hd.extract([], tmp_path)
    with pytest.raises(hexfeat.InputError, match=r"logs\[1\]"):
        hd.extract([good[0], 3], tmp_path)
    with pytest.raises(hexfeat.InputError, match="given twice"):
        hd.extract([good[0], good[0]], tmp_path)
    with pytest.raises(hexfeat.ConfigError, match="partition_by"):
        hd.extract(good, tmp_path, partition_by="day")
    with pytest.raises(hexfeat.InputError, match="logs_per_partition"):
        hd.extract(good, tmp_path, logs_per_partition=0)
    with pytest.raises(hexfeat.ConfigError, match="hop"):
        hd.extract(good, tmp_path, hop=-1.0)
    with pytest.raises(hexfeat.ConfigError, match="on_phase_error"):
        hd.extract(good, tmp_path, on_phase_error="ignore")
    with pytest.raises(hexfeat.InputError, match="labels: 2 labels for 1 logs"):
        hd.extract(good, tmp_path, labels=["a", "b"])
    with pytest.raises(hexfeat.ModelError, match="model: expected an exported"):
        hd.extract(good, tmp_path, model=object())
    with pytest.raises(hexfeat.ConfigError, match="config: expected"):
        hd.extract(good, tmp_path, config={"fs": 100})
    model = _model(logs)
    with pytest.raises(hexfeat.ModelError, match="trained with"):
        hd.extract(good, tmp_path, model=model, config=hexfeat.FeatureConfig(fs=50.0))
    with pytest.raises(FileNotFoundError):
        hd.extract(good, tmp_path, model=tmp_path / "no-model.json")
    assert not any(tmp_path.iterdir())  # nothing was written by a refused call


def test_labels_override_and_bag_without_options(logs: dict[str, Any], tmp_path: Path) -> None:
    bag = tmp_path / "walk.bag"
    bag.write_bytes(b"#ROSBAG V2.0\n")
    summary = hd.extract([logs["good"][0], str(bag)], tmp_path / "out", labels=["x", "y"])
    df = pd.read_parquet(tmp_path / "out")
    assert set(df["terrain"]) == {"x"}
    ((log, reason),) = summary.skipped
    assert log == str(bag) and "rosbag_options" in reason


def test_import_hexfeat_does_not_import_dask() -> None:
    code = "import sys, hexfeat; sys.exit('dask' in sys.modules or 'distributed' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_cli_extract(
    logs: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hexfeat.cli import main

    folder = Path(logs["good"][0]).parent
    out = tmp_path / "out"
    argv = ["extract", str(folder), "--out", str(out), "--threads", "--workers", "2", "--json"]
    assert _bounded(lambda: main(argv)) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert "dashboard http" in captured.err
    assert summary["logs"] == 8  # the folder's *.csv: six good, the corrupt and the short one
    assert sorted(s["log"] for s in summary["skipped"]) == sorted([logs["corrupt"], logs["short"]])
    _check_rows(pd.read_parquet(out), logs["good"])
    assert main(["extract", logs["short"], "--out", str(tmp_path / "o2"), "--threads"]) == 1
    assert "no window in any log" in capsys.readouterr().err
    assert main(["extract", logs["good"][0], "--out", str(out), "--partition-by", "day"]) == 2
    assert main(["extract", str(tmp_path / "empty*.csv"), "--out", str(out)]) == 1
    assert "matches no file" in capsys.readouterr().err
    assert main(["extract", logs["good"][0], "--out", str(out), "--joints", "a,b"]) == 1
    assert "--goal-topic" in capsys.readouterr().err


def test_cli_extract_on_a_scheduler_address(
    proc_client: Client, logs: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    address = proc_client.scheduler.address
    assert address.startswith("tcp://")
    out = tmp_path / "out"
    argv = ["extract", *logs["good"][:2], "--out", str(out), "--scheduler", address]
    assert _bounded(lambda: main_cli(argv)) == 0
    assert "2 logs on 2 workers" in capsys.readouterr().err
    _check_rows(pd.read_parquet(out), logs["good"][:2])


def main_cli(argv: list[str]) -> int:
    from hexfeat.cli import main

    return main(argv)
