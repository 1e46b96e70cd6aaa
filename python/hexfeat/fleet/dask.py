"""Fleet scale: window features and predictions of many logs on a Dask cluster, to Parquet.

Needs the ``dask`` extra (``pip install "hexfeat[dask]"``: ``dask[dataframe]``,
``distributed``, ``pyarrow``, ``fsspec``); ``import hexfeat`` never imports it. ::

    from distributed import Client, LocalCluster
    import hexfeat.fleet.dask as hd

    with Client(LocalCluster(n_workers=2, threads_per_worker=1)) as client:
        summary = hd.extract(["s3://fleet/2026-12-13/*.csv"...], "out/", client=client)
        X, y, groups = hd.training_set(paths)          # into TerrainClassifier().fit
        frame = hd.windows_frame(paths, model="terrain.json")  # lazy dask DataFrame

Logs
----
Each log is a path or an ``fsspec`` URL (``file://``, ``s3://``, ``http://``, ...). A
``*.csv`` log is a hexfeat recording (:func:`hexfeat.io.recording.read_recording`); any
other log is a ROS bag or MCAP file read with :func:`hexfeat.io.rosbag.read_log` and the
keyword arguments ``rosbag_options`` (``joints``, ``goal_topic``, ...). ``reader``, a
function ``(local_path) -> Recording``, reads a format of your own instead. A remote
log is copied to a temporary local file on the worker first (the readers take paths).

Rows
----
One row per window: ``log`` (the log as given, its id), ``window`` (index in the
log), ``start_s`` and ``end_s`` (window start and end, seconds on the log's clock; the
window covers ``config.n_grid`` grid points from ``start_s``, ``end_s = start_s +
config.window_s``), ``terrain`` and ``location`` (the log's labels: its metadata, or
``labels``), then either the features (one float64 column per name of
``config.feature_names()``) or, with a ``model``, ``prediction`` and the decision
values ``decision_0 ... decision_{k-1}`` (column ``p`` of ``model.decision_function``;
for :class:`~hexfeat.LinearOvoSvm` the pair ``model.pairs[p]``; a model without
``decision_function``, e.g. naive Bayes, gives ``proba_0 ... proba_{c-1}``, its
``predict_proba`` in the order of ``classes_``), plus the features
too with ``with_features=True``. Windows are those of :func:`hexfeat.recording_features`
(same config, ``hop`` and ``on_phase_error``): the rows of a log equal its
``recording_features`` row for row.

Any feature set
---------------
``config`` may be a :class:`~hexfeat.FeatureSet` instead of a servo ``FeatureConfig``,
and ``model`` any exported model that carries one (a BorealTC model, a quadruped's):
then each log is a :class:`~hexfeat.MultiChannelRecording` — read by ``reader`` (a
function ``(local_path) -> MultiChannelRecording``), or a bag/MCAP file read with
:func:`hexfeat.io.rosbag.read_sensors` and ``rosbag_options={"sensors": ...}`` — cut by
:func:`hexfeat.cut_windows` into windows of ``window_s`` every ``hop`` seconds (default:
the model's metadata ``window_s``/``hop_s``), and its rows are those of
``FeatureSet.transform`` (and the model) row for row. ``terrain`` and ``location`` come
from the recording's ``meta`` (or ``labels``).

Partitions and files
--------------------
One partition per log (or per ``logs_per_partition`` logs). :func:`extract` writes each
partition to one Parquet file whose name is made from the ids of its logs
(``<stem>-<sha1 of the ids>.parquet``), directly in ``out`` (``partition_by="log"``) or
in ``out/label=<terrain>/`` (``partition_by="label"``, one file per label of the
partition). A file is written to a temporary name and renamed, so a task that is run
again (a worker lost mid-run, Dask retrying it elsewhere, or a re-run of the whole job)
replaces its file instead of adding rows twice, and a worker killed mid-write leaves no
half file under a final name. :func:`read_windows` reads a folder back with pandas.

Faults
------
A log that cannot be read (missing, corrupt, wrong format), or that has no full window,
is skipped and reported with its reason in :attr:`ExtractSummary.skipped`; it does not
fail the job. An unexpected exception (a bug) does fail it.

The model
---------
``model`` is an exported model (:class:`~hexfeat.LinearOvoSvm` or any object with
``predict``, ``decision_function`` or ``predict_proba``, and ``config`` or ``feature_set``)
or the path of a model file (read
with :func:`hexfeat.load_model`, any model kind). It
travels to the workers once: with a distributed client it is scattered with
``broadcast=True`` (one copy per worker), otherwise it is one node of the task graph
that every partition depends on. A model with ``to_json``/``from_json`` travels as its
JSON text and is rebuilt once per worker process; :data:`MODEL_REBUILDS` counts the
rebuilds of a process (``client.run(lambda: hexfeat.fleet.dask.MODEL_REBUILDS)``), which is
how the tests check that it is not sent again with every task.

A per-gait model (:class:`~hexfeat.PerGaitModel`) needs ``gait``, the gait code every
log was walked in: each window is classified by that gait's model, as
``model.predict(model.with_gait(X, gait))`` (``gait`` with any other model, or without
one, is a :class:`~hexfeat.ConfigError`; a code the model does not have a
:class:`~hexfeat.ModelError`, as the streams).
"""

from __future__ import annotations

import hashlib
import importlib
import os
import re
import tempfile
import time
import uuid
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import fsspec
import numpy as np
import numpy.typing as npt
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from dask import dataframe as dd
from dask.base import compute as dask_compute
from dask.delayed import delayed

from hexfeat._paths import check_output_folder
from hexfeat.errors import ConfigError, HexfeatError, InputError
from hexfeat.features.channels import MultiChannelRecording, cut_windows, servo_recording
from hexfeat.features.featureset import FeatureSet, ServoError
from hexfeat.features.servo import FeatureConfig, recording_features
from hexfeat.fleet._checks import (
    Features,
    _config,
    _hop,
    _labels_list,
    _log_list,
    _model,
    _n_features,
    _names,
    _positive_int,
    _score_kind,
    _scores,
    _window_s,
)
from hexfeat.io.recording import Recording, read_recording
from hexfeat.models.exported import load_model as _load_model
from hexfeat.models.per_gait import check_gait

__all__ = [
    "MODEL_REBUILDS",
    "ExtractSummary",
    "LogResult",
    "extract",
    "load_model",
    "output_folder",
    "read_windows",
    "training_set",
    "windows_frame",
]

#: How many times this process rebuilt a model from its JSON text (see the module doc).
MODEL_REBUILDS = 0
_MODEL_CACHE: dict[str, Any] = {}

LABEL_COLUMNS = ("log", "window", "start_s", "end_s", "terrain", "location")
_PARTITION_BY = ("log", "label")

Reader = Callable[[str], Any]  # -> Recording, or MultiChannelRecording for a feature set


# ----------------------------------------------------------------------------- inputs
def load_model(path: str | os.PathLike[str]) -> Any:
    """A model from its file (any model kind): :func:`hexfeat.load_model`."""
    return _load_model(path)


def _rebuild(module: str, qualname: str, text: str) -> Any:
    """Unpickling a :class:`_SharedModel`: the model from its JSON, once per process."""
    global MODEL_REBUILDS
    key = hashlib.sha1(f"{module}.{qualname}\0{text}".encode()).hexdigest()
    cached = _MODEL_CACHE.get(key)
    if cached is None:
        cls: Any = importlib.import_module(module)
        for part in qualname.split("."):
            cls = getattr(cls, part)
        cached = _SharedModel(cls.from_json(text))
        _MODEL_CACHE[key] = cached
        MODEL_REBUILDS += 1
    return cached


class _SharedModel:
    """A model as it travels to the workers: its JSON text when it has ``to_json``
    (the native models cannot be pickled), else the model itself."""

    def __init__(self, model: Any) -> None:
        self.model = model
        self._text: str | None = None

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        cls = type(self.model)
        if callable(getattr(self.model, "to_json", None)) and hasattr(cls, "from_json"):
            if self._text is None:
                self._text = str(self.model.to_json())
            return (_rebuild, (cls.__module__, cls.__qualname__, self._text))
        return (_SharedModel, (self.model,))


def _client(client: Any) -> Any:
    if client is not None:
        return client
    try:
        from distributed import get_client

        return get_client()
    except (ImportError, ValueError):
        return None


def _share(model: Any, client: Any) -> Any:
    """The model wrapped once for all tasks: a broadcast future, or one graph node."""
    if model is None:
        return None
    shared = _SharedModel(model)
    if client is not None:
        return client.scatter(shared, broadcast=True, hash=False)
    return delayed(shared, pure=True)


# --------------------------------------------------------------------- one partition
@dataclass
class LogResult:
    """What one log gave: its rows, or why it was skipped."""

    log: str
    frame: pd.DataFrame
    skipped: str | None = None

    @property
    def n_windows(self) -> int:
        return len(self.frame)


@dataclass(frozen=True)
class _Job:
    config: Features
    hop: float | None
    on_phase_error: str
    reader: Reader | None
    rosbag_options: Mapping[str, Any] | None
    with_features: bool
    predict: bool
    classes: tuple[Any, ...] = ()
    n_decisions: int = 0
    score_kind: str = "decision"
    window_s: float | None = None  # a feature-set job's windows (None: the servo config's)
    gait: float | None = None  # a per-gait model's gait code (the column it inserts)

    @property
    def span_s(self) -> float:
        """A window's length in seconds."""
        if isinstance(self.config, FeatureConfig):
            return self.config.window_s
        assert self.window_s is not None
        return self.window_s


def output_folder(out: Any) -> str:
    """``out`` as the folder path or URL :func:`extract` writes to, checked before any
    work: an existing file, or a path under a file, is an :class:`InputError` (else
    every task would fail on it, after the logs were read)."""
    if not isinstance(out, (str, os.PathLike)) or not os.fspath(out):
        raise InputError(f"out: expected a folder path or URL, got {out!r}")
    out_s = os.fspath(out)
    if not isinstance(out_s, str):
        raise InputError(f"out: expected a str or os.PathLike[str] path, got {out!r}")
    if not _is_local(out_s):
        try:
            fs, root = fsspec.core.url_to_fs(out_s)
        except (ImportError, ValueError) as exc:  # an unknown protocol, its package missing
            raise InputError(f"out: cannot write to {out_s!r}: {exc}") from exc
        if fs.isfile(root):
            raise InputError(f"out: {out_s!r} is a file, not a folder for the Parquet files")
        return out_s
    check_output_folder("out", Path(_local_path(out_s)), out_s, " for the Parquet files")
    return out_s


def _is_local(log: str) -> bool:
    return "://" not in log or log.startswith("file://")


def _local_path(log: str) -> str:
    return log[len("file://") :] if log.startswith("file://") else log


def _read(log: str, job: _Job) -> Any:
    def read_local(path: str) -> Any:
        if job.reader is not None:
            return job.reader(path)
        servo_csv = log.lower().endswith(".csv") and _has_servo_block(job.config)
        if isinstance(job.config, FeatureSet) and not servo_csv:
            sensors = (job.rosbag_options or {}).get("sensors")
            if sensors is None or log.lower().endswith(".csv"):
                raise InputError(
                    "a feature-set job reads a log with reader= (a function path -> "
                    "MultiChannelRecording) or a bag/MCAP file with "
                    "rosbag_options={'sensors': ...}"
                )
            from hexfeat.io.rosbag import read_sensors

            return read_sensors(path, sensors)
        if log.lower().endswith(".csv"):
            return read_recording(path)
        if job.rosbag_options is None:
            raise InputError(
                "not a *.csv recording, and no rosbag_options (joints, goal_topic) to read "
                "it as a ROS bag or MCAP file"
            )
        from hexfeat.io.rosbag import read_log

        opts = dict(job.rosbag_options)
        opts.setdefault("location", Path(log.rstrip("/")).stem)
        return read_log(path, **opts)

    if _is_local(log):
        path = _local_path(log)
        if not os.path.exists(path):
            raise InputError(f"{path}: no such file or folder")
        return read_local(path)
    suffix = "".join(Path(log.split("?")[0]).suffixes[-1:])
    with tempfile.TemporaryDirectory(prefix="hexfeat-log-") as tmp:
        local = os.path.join(tmp, "log" + suffix)
        with fsspec.open(log, "rb") as src, open(local, "wb") as dst:
            while chunk := src.read(1 << 22):
                dst.write(chunk)
        try:
            return read_local(local)
        except HexfeatError as exc:  # name the URL, not the temporary copy
            raise type(exc)(str(exc).replace(local, log)) from None


def _empty_frame(job: _Job) -> pd.DataFrame:
    return _frame(job, "", None, np.empty((0, _n_features(job.config))), np.empty(0), "", "")


def _frame(
    job: _Job,
    log: str,
    model: Any,
    X: npt.NDArray[np.float64],
    starts: npt.NDArray[np.float64],
    terrain: str,
    location: str,
) -> pd.DataFrame:
    n = len(starts)
    cols: dict[str, Any] = {
        "log": pd.array([log] * n, dtype="string"),
        "window": np.arange(n, dtype=np.int64),
        "start_s": np.asarray(starts, dtype=np.float64),
        "end_s": np.asarray(starts, dtype=np.float64) + job.span_s,
        "terrain": pd.array([terrain] * n, dtype="string"),
        "location": pd.array([location] * n, dtype="string"),
    }
    if job.predict:
        classes = np.asarray(job.classes)
        if n and model is not None:
            Xm = X if job.gait is None else model.with_gait(X, job.gait)
            pred = np.asarray(model.predict(Xm))
            dec = np.asarray(_scores(model, Xm), dtype=np.float64).reshape(n, -1)
        else:
            pred = classes[:0]
            dec = np.empty((0, job.n_decisions))
        cols["prediction"] = (
            pd.array(pred.tolist(), dtype="string") if classes.dtype.kind == "U" else pred
        )
        for k in range(job.n_decisions):
            cols[f"{job.score_kind}_{k}"] = dec[:, k]
    if job.with_features:
        feats = pd.DataFrame(np.asarray(X, dtype=np.float64), columns=_names(job.config))
        return pd.concat([pd.DataFrame(cols), feats], axis=1)
    return pd.DataFrame(cols)


def _features(rec: Any, job: _Job) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """``(X, starts)`` of one log: the servo windows, or a feature set's."""
    if isinstance(job.config, FeatureConfig):
        if not isinstance(rec, Recording):
            raise InputError(f"reader: gave a {type(rec).__name__}, a servo job needs a Recording")
        return recording_features(
            rec.t, rec.goal, rec.actual, job.config, job.hop, on_phase_error=job.on_phase_error
        )
    if isinstance(rec, Recording):
        # a servo log as a recording of goal/actual channels (for a ServoError set)
        rec = servo_recording(rec.t, rec.goal, rec.actual, meta=_servo_meta(rec))
    if not isinstance(rec, MultiChannelRecording):
        raise InputError(
            f"reader: gave a {type(rec).__name__}, a feature-set job needs a MultiChannelRecording"
        )
    assert job.window_s is not None
    if any(isinstance(e, ServoError) for e in job.config.extractors):
        # the servo-error block is defined on the window rule's grids
        return job.config.transform_recording(
            rec, job.window_s, job.hop, on_phase_error=job.on_phase_error
        )
    seg = cut_windows(rec, job.window_s, job.hop, job.config.rate_hz)
    if len(seg) == 0:
        return np.empty((0, _n_features(job.config))), np.empty(0)
    X, _ = job.config.transform(seg)  # checks the names against the set's
    return X, seg.start_times


def _has_servo_block(cfg: Features) -> bool:
    """A feature set with a servo-error block (its job reads servo recording CSVs)."""
    return isinstance(cfg, FeatureSet) and any(isinstance(e, ServoError) for e in cfg.extractors)


def _servo_meta(rec: Recording) -> dict[str, Any]:
    return {**rec.meta, "terrain": rec.terrain, "location": rec.location}


def _labels_of(rec: Any) -> tuple[str, str]:
    if isinstance(rec, Recording):
        return rec.terrain, rec.location
    meta = rec.meta
    return str(meta.get("terrain", "")), str(meta.get("location", meta.get("run", "")))


def _one_log(log: str, label: str | None, job: _Job, model: Any) -> LogResult:
    try:
        rec = _read(log, job)
        X, starts = _features(rec, job)
    except (HexfeatError, OSError, ImportError, ValueError) as exc:
        reason = f"{type(exc).__name__}: {exc}"
        return LogResult(log, _empty_frame(job), reason)
    if len(starts) == 0:
        have = rec.duration_s if isinstance(rec, Recording) else float(np.subtract(*rec.span[::-1]))
        reason = (
            f"no full window: {have:.3g} s of samples, a window needs {job.span_s:g} s of walking"
        )
        return LogResult(log, _empty_frame(job), reason)
    terrain, location = _labels_of(rec)
    terrain = label if label is not None else terrain
    return LogResult(log, _frame(job, log, model, X, starts, terrain, location))


def _partition(
    logs: Sequence[str], labels: Sequence[str | None], job: _Job, shared: Any
) -> list[LogResult]:
    model = shared.model if isinstance(shared, _SharedModel) else None
    return [_one_log(log, lab, job, model) for log, lab in zip(logs, labels, strict=True)]


def _concat(results: list[LogResult], job: _Job) -> pd.DataFrame:
    frames = [r.frame for r in results if r.n_windows]
    if not frames:
        return _empty_frame(job)
    return pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]


# ------------------------------------------------------------------------- the graph
@dataclass
class _Plan:
    groups: list[list[str]]
    labels: list[list[str | None]]
    job: _Job
    shared: Any
    client: Any

    def tasks(self) -> list[Any]:
        part = delayed(_partition, pure=True)
        return [
            part(g, lab, self.job, self.shared)
            for g, lab in zip(self.groups, self.labels, strict=True)
        ]


def _digest(logs: Sequence[str]) -> str:
    return hashlib.sha1("\0".join(logs).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class _Options:
    """The arguments :func:`windows_frame`, :func:`training_set` and :func:`extract`
    share besides ``logs``, ``config``, ``model`` and ``client``, as the user gave them
    (checked by :func:`_plan`), in the order of their signatures."""

    hop: Any
    on_phase_error: str
    labels: Sequence[str] | None
    reader: Reader | None
    rosbag_options: Mapping[str, Any] | None
    logs_per_partition: Any
    with_features: bool
    window_s: Any = None
    gait: Any = None


def _plan(logs: Any, config: Any, model: Any, client: Any, options: _Options) -> _Plan:
    o = options
    on_phase_error, reader, rosbag_options = o.on_phase_error, o.reader, o.rosbag_options
    paths = _log_list(logs)
    labs = _labels_list(o.labels, len(paths))
    m = _model(model)
    cfg = _config(config, m)
    if on_phase_error not in ("raise", "skip"):
        raise ConfigError(f"on_phase_error: expected 'raise' or 'skip', got {on_phase_error!r}")
    if reader is not None and not callable(reader):
        raise InputError(f"reader: expected a function (path) -> Recording, got {reader!r}")
    if rosbag_options is not None and not isinstance(rosbag_options, Mapping):
        raise InputError(
            f"rosbag_options: expected a dict of read_log options, got {rosbag_options!r}"
        )
    k = _positive_int("logs_per_partition", o.logs_per_partition)
    window_s = _window_s(o.window_s, cfg, m)
    hop = _hop(o.hop)
    if isinstance(cfg, FeatureSet):
        _n_features(cfg)  # names known: the frame's columns are fixed before any log
        if hop is None and m is not None and "hop_s" in m.metadata:
            hop = _hop(float(m.metadata["hop_s"]))
    classes: tuple[Any, ...] = ()
    n_dec = 0
    kind = "decision"
    gait = check_gait(m, o.gait)  # the gait rule, stated once (hexfeat.models.per_gait)
    if m is not None:
        classes = tuple(np.asarray(m.classes_).tolist())
        kind = _score_kind(m) or kind
        zero = np.zeros((1, int(m.n_features_in_) - (gait is not None)))
        probe = np.asarray(_scores(m, zero if gait is None else m.with_gait(zero, gait)))
        n_dec = int(probe.reshape(1, -1).shape[1])
    job = _Job(
        config=cfg,
        hop=hop,
        on_phase_error=on_phase_error,
        reader=reader,
        rosbag_options=None if rosbag_options is None else dict(rosbag_options),
        with_features=m is None or bool(o.with_features),
        predict=m is not None,
        classes=classes,
        n_decisions=n_dec,
        score_kind=kind,
        window_s=window_s,
        gait=gait,
    )
    cl = _client(client)
    groups = [paths[i : i + k] for i in range(0, len(paths), k)]
    lab_groups = [labs[i : i + k] for i in range(0, len(labs), k)]
    return _Plan(groups, lab_groups, job, _share(m, cl), cl)


def windows_frame(
    logs: Sequence[str | os.PathLike[str]],
    config: Features | None = None,
    *,
    model: Any = None,
    hop: float | None = None,
    window_s: float | None = None,
    on_phase_error: str = "skip",
    labels: Sequence[str] | None = None,
    reader: Reader | None = None,
    rosbag_options: Mapping[str, Any] | None = None,
    logs_per_partition: int = 1,
    with_features: bool = False,
    client: Any = None,
    gait: float | None = None,
) -> dd.DataFrame:
    """A lazy Dask DataFrame of the window rows of ``logs`` (see the module docstring).

    One partition per ``logs_per_partition`` logs, with explicit ``meta``; skipped logs
    give no rows (use :func:`extract` to get their reasons). ``config`` defaults to the
    model's, else ``FeatureConfig()`` (a :class:`~hexfeat.FeatureSet`: windows of
    ``window_s`` every ``hop`` seconds, see the module docstring); ``model`` turns the
    features into predictions and decision values (``with_features=True`` keeps the
    features too; a per-gait model needs ``gait``, see the module docstring).
    ``client``: a ``distributed.Client`` to broadcast the model with (default: the
    current client, if any); the frame is computed by whatever scheduler computes it.
    """
    options = _Options(
        hop,
        on_phase_error,
        labels,
        reader,
        rosbag_options,
        logs_per_partition,
        with_features,
        window_s,
        gait,
    )
    return _lazy_frame(_plan(logs, config, model, client, options))


def _lazy_frame(plan: _Plan) -> dd.DataFrame:
    concat = delayed(_concat, pure=True)
    parts = [concat(t, plan.job) for t in plan.tasks()]
    frame: dd.DataFrame = dd.from_delayed(parts, meta=_empty_frame(plan.job), verify_meta=False)
    return frame


def training_set(
    logs: Sequence[str | os.PathLike[str]],
    config: Features | None = None,
    *,
    hop: float | None = None,
    window_s: float | None = None,
    on_phase_error: str = "skip",
    labels: Sequence[str] | None = None,
    reader: Reader | None = None,
    rosbag_options: Mapping[str, Any] | None = None,
    logs_per_partition: int = 1,
    client: Any = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[Any], npt.NDArray[Any]]:
    """``(X, y, groups)`` of ``logs`` computed on the cluster, for
    :class:`hexfeat.TerrainClassifier` (as :func:`hexfeat.windows_dataset`: ``y`` the
    terrain, ``groups`` the location, rows in log order)."""
    options = _Options(
        hop, on_phase_error, labels, reader, rosbag_options, logs_per_partition, False, window_s
    )
    frame = _lazy_frame(_plan(logs, config, None, client, options))
    cl = _client(client)
    df: pd.DataFrame = cl.compute(frame).result() if cl is not None else frame.compute()  # type: ignore[no-untyped-call]
    names = _names(_config(config, None))
    if len(df) == 0:
        raise InputError(f"logs: no feature window in {len(_log_list(logs))} logs")
    X = np.ascontiguousarray(df[names].to_numpy(dtype=np.float64))
    y = np.asarray(df["terrain"].to_numpy(dtype=object).astype(str))
    groups = np.asarray(df["location"].to_numpy(dtype=object).astype(str))
    return X, y, groups


# ------------------------------------------------------------------------- to Parquet
_SAFE = re.compile(r"[^A-Za-z0-9._-]+")
#: zstd; dictionaries and min/max statistics only for the label columns (on the 660
#: float feature columns they cost more than they save). A file of 666 columns has a
#: footer of about 340 kB whatever its rows, and writing it costs about as much as the
#: features of a one-minute log: partitions of many logs (``logs_per_partition``) make
#: smaller output, faster.
_PARQUET_OPTIONS: dict[str, Any] = {
    "compression": "zstd",
    "use_dictionary": ["log", "terrain", "location", "prediction"],
    "write_statistics": list(LABEL_COLUMNS),
}


def _safe(s: str, limit: int = 60) -> str:
    return _SAFE.sub("_", s).strip("._")[:limit] or "x"


def part_name(logs: Sequence[str]) -> str:
    """The file name of the partition of ``logs``: the first log's stem and a digest."""
    stem = _safe(Path(logs[0].rstrip("/").split("?")[0]).stem)
    return f"{stem}-{_digest(logs)}.parquet"


def _arrow(frame: pd.DataFrame) -> pa.Table:
    """``frame`` as an Arrow table, column by column from NumPy (``Table.from_pandas``
    takes 20 times longer on 666 columns and adds 200 kB of pandas metadata a file)."""
    cols: dict[str, Any] = {}
    for name in frame.columns:
        col = frame[name]
        if col.dtype.kind in "biuf":
            cols[str(name)] = pa.array(col.to_numpy())
        else:
            cols[str(name)] = pa.array(col.astype(object).tolist(), type=pa.string())
    return pa.table(cols)


def _write(
    results: list[LogResult], logs: list[str], job: _Job, out: str, partition_by: str
) -> dict[str, Any]:
    fs, root = fsspec.core.url_to_fs(out)
    frame = _concat(results, job)
    name = part_name(logs)
    if partition_by == "log":
        targets = {f"{root}/{name}": frame}
    else:
        targets = {
            f"{root}/label={_safe(str(label))}/{name}": frame[frame["terrain"] == label]
            for label in sorted(frame["terrain"].unique().tolist())
        }
    files = []
    for path, part in targets.items():
        if len(part) == 0:
            continue
        fs.makedirs(path.rsplit("/", 1)[0], exist_ok=True)
        tmp = f"{path}.tmp-{uuid.uuid4().hex}"
        table = _arrow(part)
        with fs.open(tmp, "wb") as f:
            pq.write_table(table, f, **_PARQUET_OPTIONS)
        fs.mv(tmp, path)  # a rename: a re-run replaces the file, never adds to it
        files.append(path)
    # Rows of these logs from an earlier run under another name (now skipped, or now
    # another label) would be read twice: remove them.
    stale = [f"{root}/{name}", *fs.glob(f"{root}/label=*/{name}")]
    for path in stale:
        if path not in files and fs.exists(path):
            fs.rm(path)
    return {
        "logs": [{"log": r.log, "windows": r.n_windows, "skipped": r.skipped} for r in results],
        "files": files,
        "bytes": int(sum(fs.size(p) for p in files)),
    }


@dataclass
class ExtractSummary:
    """What :func:`extract` did: windows written, files, skipped logs and why, time."""

    n_logs: int
    n_windows: int
    files: list[str]
    skipped: list[tuple[str, str]]
    seconds: float
    bytes: int
    dashboard: str | None = None
    windows_per_log: dict[str, int] = field(default_factory=dict)

    def to_text(self) -> str:
        lines = [
            f"{self.n_windows} windows from {self.n_logs - len(self.skipped)} of {self.n_logs} "
            f"logs in {self.seconds:.2f} s, {len(self.files)} Parquet files "
            f"({self.bytes / 1e6:.2f} MB)"
        ]
        if self.skipped:
            lines.append(f"skipped {len(self.skipped)} logs:")
            lines += [f"  {log}: {reason}" for log, reason in self.skipped]
        return "\n".join(lines)


def extract(
    logs: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    config: Features | None = None,
    *,
    model: Any = None,
    client: Any = None,
    partition_by: str = "log",
    hop: float | None = None,
    window_s: float | None = None,
    on_phase_error: str = "skip",
    labels: Sequence[str] | None = None,
    reader: Reader | None = None,
    rosbag_options: Mapping[str, Any] | None = None,
    logs_per_partition: int = 1,
    with_features: bool = False,
    show_progress: bool | None = False,
    gait: float | None = None,
) -> ExtractSummary:
    """Compute the window rows of ``logs`` and write them to Parquet under ``out``.

    The arguments are those of :func:`windows_frame`, plus ``out`` (a folder or fsspec
    URL), ``partition_by`` (``"log"`` or ``"label"``) and ``show_progress`` (a bar
    over the partitions on stderr; ``None``: only on a terminal). Runs on ``client``
    (default: the current distributed client, else Dask's local scheduler). Returns an
    :class:`ExtractSummary`; skipped logs are listed with their reasons.
    """
    if partition_by not in _PARTITION_BY:
        raise ConfigError(f"partition_by: expected 'log' or 'label', got {partition_by!r}")
    out_s = output_folder(out)
    t0 = time.perf_counter()
    options = _Options(
        hop,
        on_phase_error,
        labels,
        reader,
        rosbag_options,
        logs_per_partition,
        with_features,
        window_s,
        gait,
    )
    plan = _plan(logs, config, model, client, options)
    write = delayed(_write, pure=False)  # a side effect: never taken from a cache
    tasks = [
        write(t, g, plan.job, out_s, partition_by)
        for t, g in zip(plan.tasks(), plan.groups, strict=True)
    ]
    dashboard: str | None = None
    if plan.client is not None:
        from distributed import as_completed

        from hexfeat._progress import progress

        dashboard = getattr(plan.client, "dashboard_link", None)
        futures = plan.client.compute(tasks)
        for _ in progress(
            as_completed(futures),  # type: ignore[no-untyped-call]
            total=len(futures),
            desc=f"{len(plan.groups)} partitions",
            enabled=show_progress,
        ):
            pass
        results: list[dict[str, Any]] = plan.client.gather(futures)
    else:
        results = list(dask_compute(*tasks))  # type: ignore[no-untyped-call]
    per_log = [r for res in results for r in res["logs"]]
    return ExtractSummary(
        n_logs=len(per_log),
        n_windows=int(sum(r["windows"] for r in per_log)),
        files=sorted(f for res in results for f in res["files"]),
        skipped=[(r["log"], r["skipped"]) for r in per_log if r["skipped"] is not None],
        seconds=time.perf_counter() - t0,
        bytes=int(sum(res["bytes"] for res in results)),
        dashboard=dashboard,
        windows_per_log={r["log"]: r["windows"] for r in per_log},
    )


def read_windows(out: str | os.PathLike[str]) -> pd.DataFrame:
    """The rows written by :func:`extract` under ``out``, sorted by log and window."""
    fs, root = fsspec.core.url_to_fs(os.fspath(out))
    files = sorted(p for p in fs.find(root) if p.endswith(".parquet"))
    if not files:
        raise InputError(f"out: no Parquet file under {os.fspath(out)!r}")
    frames = []
    for p in files:
        with fs.open(p, "rb") as f:
            frames.append(pq.read_table(f).to_pandas())
    df = pd.concat(frames, ignore_index=True)
    return df.sort_values(["log", "window"], kind="stable").reset_index(drop=True)
