"""The BorealTC dataset (LaRocque et al., IROS 2024): reader and evaluation.

A folder in the BorealTC layout holds one sub-folder per terrain, each with runs
``imu_XX.csv`` (``time,wx,wy,wz,ax,ay,az``, about 100 Hz) and ``pro_XX.csv``
(``time,curL,curR,velL,velR``, about 6.5 Hz); the terrain is the folder name, the run
the file number. Each run becomes a :class:`hexfeat.features.channels.MultiChannelRecording` with
the sensors ``imu`` and ``pro`` (channels ``imu.wx`` ... ``pro.velR``).

The protocol here:

- every run is resampled onto one 100-Hz grid (the IMU's rate; the 6.5-Hz wheel
  signals by PCHIP, no extrapolation) and cut into **1.7-s windows** (the published
  window length) with a **hop of 1.7 s**: non-overlapping, so that windows in different
  folds share no sample (with overlapping windows a 5-fold split puts half of a test
  window's samples in the training set);
- features: Hoffmann et al.'s 19 period features (docs/math.md §3) of each of the 10
  channels, 190 per window, computed in Rust (:class:`hexfeat.features.featureset.PeriodStats`);
  they include the four moments of the published SVM baseline (mean, std, skewness,
  kurtosis) and add order statistics, derivative, envelope and spectral-peak features;
- models (the paper's settings and a linear one), each on z-scored features except the
  naive Bayes: ``GaussianNB()``, ``SVC(kernel="rbf", C=1, gamma=1/n_features)``,
  ``SVC(kernel="linear", C=1)``. The one shipped (:data:`SHIPPED_MODEL`) is the
  Gaussian naive Bayes on the ``transfer`` features (:data:`SHIPPED_FEATURES`), chosen
  by the grouped figures on borealtc-dev only (leave-one-run-out 66.2 % against 48.9 %
  for the RBF SVM on ``period``, the model shipped before, with 5-fold level at 79.3 %;
  docs/any-sensor.md); it also gives probabilities in Rust;
- evaluation: **stratified 5-fold over windows** (shuffled, seed 0; the published
  protocol, which lets windows of one run fall in training and test alike) and
  **leave-one-run-out** (groups ``TERRAIN/XX``), which asks whether a terrain is
  recognised on a run never seen.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator

from hexfeat.errors import DatasetError, InputError
from hexfeat.evaluation.confusion import ConfusionTable, confusion_table
from hexfeat.evaluation.folds import cross_validate_predictions
from hexfeat.features.channels import MultiChannelRecording, Segments, cut_windows, read_sensor_csv
from hexfeat.features.featureset import FeatureSet, PeriodStats
from hexfeat.features.invariant import GravityAligned, VibrationPerSpeed
from hexfeat.models.exported import AnyExported, linear_svm, paper_naive_bayes, paper_svm
from hexfeat.models.exported import export_sklearn as _export_sklearn
from hexfeat.models.extras import calibrate

__all__ = [
    "FEATURE_SETS",
    "HOP_S",
    "IMU_CHANNELS",
    "MODELS",
    "PUBLISHED",
    "RATE_HZ",
    "SHIPPED_CALIBRATION",
    "SHIPPED_FEATURES",
    "SHIPPED_MODEL",
    "WINDOW_S",
    "BorealRun",
    "BorealWindows",
    "borealtc_windows",
    "default_feature_set",
    "evaluate_borealtc",
    "export_shipped_model",
    "predict_us_per_window",
    "read_borealtc",
    "transfer_feature_set",
    "transfer_vibration_feature_set",
]

Array = npt.NDArray[np.float64]

#: The published window length (s), the hop used here (non-overlapping) and the grid rate.
WINDOW_S = 1.7
HOP_S = 1.7
RATE_HZ = 100.0

#: Published accuracies on the full dataset (68 runs), 5-fold CV over 1.7-s windows.
PUBLISHED: dict[str, float] = {"SVM (four moments)": 0.780, "CNN": 0.940, "Mamba": 0.935}


def _gnb(n_features: int) -> BaseEstimator:
    est: BaseEstimator = paper_naive_bayes()
    return est


def _rbf(n_features: int) -> BaseEstimator:
    est: BaseEstimator = paper_svm()  # gamma="auto" is exactly 1 / n_features
    return est


def _linear(n_features: int) -> BaseEstimator:
    est: BaseEstimator = linear_svm()
    return est


#: The models evaluated, by name: a factory of a fresh estimator for ``n_features``.
MODELS: dict[str, Callable[[int], BaseEstimator]] = {
    "gnb": _gnb,
    "svm_rbf": _rbf,
    "svm_linear": _linear,
}

#: The model shipped (chosen by leave-one-run-out on borealtc-dev, module docstring).
SHIPPED_MODEL = "gnb"
#: The feature set of the shipped model (a key of :data:`FEATURE_SETS`).
SHIPPED_FEATURES = "transfer"
#: The calibration the shipped model file carries (``hexfeat.calibrate``'s ``method``;
#: by nested leave-one-run-out on borealtc-dev, docs/any-sensor.md).
SHIPPED_CALIBRATION = "top_label_novelty"

_RUN = re.compile(r"^(imu|pro)_(\d+)\.csv$")


@dataclass
class BorealRun:
    """One run: its terrain (folder name), run number (``"04"``) and recording."""

    terrain: str
    run: str
    recording: MultiChannelRecording

    @property
    def group(self) -> str:
        """``TERRAIN/XX``: the group of grouped cross-validation."""
        return f"{self.terrain}/{self.run}"


def read_borealtc(folder: str | Path) -> list[BorealRun]:
    """Every run of a folder in the BorealTC layout, terrain after terrain (sorted), run
    after run. Raises :class:`~hexfeat.DatasetError` for a missing folder, a folder with
    no run, or an ``imu_XX.csv`` without its ``pro_XX.csv`` (or the reverse); a malformed
    file is a :class:`~hexfeat.RecordingFormatError` naming the file."""
    root = Path(folder)
    if not root.is_dir():
        raise DatasetError(f"{root}: not a folder")
    runs: list[BorealRun] = []
    for tdir in sorted(p for p in root.iterdir() if p.is_dir()):
        found: dict[str, dict[str, Path]] = {}
        for f in sorted(tdir.iterdir()):
            m = _RUN.match(f.name)
            if m and f.is_file():
                found.setdefault(m.group(2), {})[m.group(1)] = f
        for run, files in sorted(found.items()):
            for need in ("imu", "pro"):
                if need not in files:
                    have = next(iter(files.values()))
                    raise DatasetError(f"{have}: run {run} has no {need}_{run}.csv beside it")
            rec = MultiChannelRecording(
                [read_sensor_csv(files["imu"], "imu"), read_sensor_csv(files["pro"], "pro")],
                meta={"terrain": tdir.name, "run": run},
            )
            runs.append(BorealRun(tdir.name, run, rec))
    if not runs:
        raise DatasetError(f"{root}: no run (expected TERRAIN/imu_XX.csv and TERRAIN/pro_XX.csv)")
    return runs


def default_feature_set() -> FeatureSet:
    """Hoffmann's 19 period features of every IMU and wheel channel at 100 Hz."""
    return FeatureSet([PeriodStats(channels=["imu.*", "pro.*"])], rate_hz=RATE_HZ)


#: BorealTC's accelerometer then gyroscope channels (for :class:`GravityAligned`).
IMU_CHANNELS: tuple[str, ...] = ("imu.ax", "imu.ay", "imu.az", "imu.wx", "imu.wy", "imu.wz")


def transfer_feature_set() -> FeatureSet:
    """The period features of every channel and the gravity-aligned IMU block
    (:class:`~hexfeat.features.invariant.GravityAligned`, 6 channels x 19 features)."""
    return FeatureSet(
        [PeriodStats(channels=["imu.*", "pro.*"]), GravityAligned(IMU_CHANNELS)], rate_hz=RATE_HZ
    )


def transfer_vibration_feature_set() -> FeatureSet:
    """:func:`transfer_feature_set` and the vibration of the gravity-aligned IMU
    channels per unit of wheel speed
    (:class:`~hexfeat.features.invariant.VibrationPerSpeed`, 33 features; speed the
    mean ``|velL|``, ``|velR|``)."""
    return FeatureSet(
        [
            PeriodStats(channels=["imu.*", "pro.*"]),
            GravityAligned(IMU_CHANNELS),
            VibrationPerSpeed(IMU_CHANNELS),
        ],
        rate_hz=RATE_HZ,
    )


#: The feature sets of ``hexfeat evaluate-borealtc --features``, by name.
FEATURE_SETS: dict[str, Callable[[], FeatureSet]] = {
    "period": default_feature_set,
    "transfer": transfer_feature_set,
    "transfer_vibration": transfer_vibration_feature_set,
}


@dataclass
class BorealWindows:
    """Features of the windows of a set of runs: ``X`` ``(n, f)``, terrain ``y``, run
    ``groups``, feature ``names``; ``n_dropped`` windows not covered by both sensors;
    ``cut_s`` seconds spent resampling and cutting, ``feature_s`` computing features."""

    X: Array
    y: npt.NDArray[np.str_]
    groups: npt.NDArray[np.str_]
    names: list[str]
    n_dropped: int = 0
    cut_s: float = 0.0
    feature_s: float = 0.0
    feature_set: dict[str, Any] = field(default_factory=dict)
    window_s: float = WINDOW_S
    hop_s: float = HOP_S

    @property
    def feature_us_per_window(self) -> float:
        """Feature time per window, µs."""
        return 1e6 * self.feature_s / max(1, len(self.y))


def borealtc_windows(
    runs: Sequence[BorealRun],
    feature_set: FeatureSet | None = None,
    window_s: float = WINDOW_S,
    hop_s: float = HOP_S,
    rate_hz: float = RATE_HZ,
) -> BorealWindows:
    """Cut every run into windows and compute the feature set over them."""
    if not runs:
        raise DatasetError("runs: no run given")
    fs = default_feature_set() if feature_set is None else feature_set
    t0 = time.perf_counter()
    segs: list[Segments] = [cut_windows(r.recording, window_s, hop_s, rate_hz) for r in runs]
    t1 = time.perf_counter()
    X, names = fs.transform(segs)
    t2 = time.perf_counter()
    y = np.array([r.terrain for r, s in zip(runs, segs, strict=True) for _ in range(len(s))])
    g = np.array([r.group for r, s in zip(runs, segs, strict=True) for _ in range(len(s))])
    return BorealWindows(
        X=X,
        y=y.astype(np.str_),
        groups=g.astype(np.str_),
        names=names,
        n_dropped=sum(s.n_dropped for s in segs),
        cut_s=t1 - t0,
        feature_s=t2 - t1,
        feature_set=fs.to_dict(),
        window_s=window_s,
        hop_s=hop_s,
    )


def _predict(
    est: BaseEstimator, X: Array, y: npt.NDArray[np.str_], **scheme: Any
) -> npt.NDArray[np.str_]:
    cv = cross_validate_predictions(est, X, y, **scheme)
    return cv.predictions().astype(np.str_)


def evaluate_borealtc(
    windows: BorealWindows,
    models: Sequence[str] | None = None,
    k: int = 5,
    seed: int = 0,
) -> dict[str, dict[str, ConfusionTable]]:
    """``{model: {"kfold": table, "by_run": table}}`` for each model of :data:`MODELS`
    (default all): stratified ``k``-fold over windows (shuffled with ``seed``) and
    leave-one-run-out."""
    names = list(MODELS) if models is None else list(models)
    for m in names:
        if m not in MODELS:
            raise InputError(f"models: unknown model {m!r} (known: {', '.join(MODELS)})")
    y = windows.y
    classes, counts = np.unique(y, return_counts=True)
    if len(classes) < 2:
        raise InputError("labels: the windows hold fewer than two terrains")
    if counts.min() < k:
        raise InputError(
            f"k: stratified {k}-fold needs at least {k} windows per terrain, "
            f"{classes[int(np.argmin(counts))]} has {int(counts.min())}"
        )
    if len(np.unique(windows.groups)) < 2:
        raise InputError("groups: leave-one-run-out needs two or more runs")
    n_feat = windows.X.shape[1]
    out: dict[str, dict[str, ConfusionTable]] = {}
    for m in names:
        est = MODELS[m](n_feat)
        p_k = _predict(est, windows.X, y, scheme="stratified", k=k, seed=seed)
        p_g = _predict(est, windows.X, y, scheme="logo", groups=windows.groups)
        out[m] = {
            "kfold": confusion_table(y, p_k, title=f"{m}: stratified {k}-fold over windows"),
            "by_run": confusion_table(y, p_g, title=f"{m}: leave-one-run-out"),
        }
    return out


def export_shipped_model(windows: BorealWindows, calibrated: bool = True) -> AnyExported:
    """The shipped model (:data:`SHIPPED_MODEL`, Gaussian naive Bayes) fitted on every
    window and exported to Rust with the windows' feature set (for the shipped one, of
    :data:`SHIPPED_FEATURES`), so that it refuses features of another set and can
    compute its own (``predict_features``),
    with the windows in its metadata (``window_s``, ``hop_s``) for
    :class:`hexfeat.MultiChannelStreamingClassifier`. ``calibrated`` (and every terrain
    in two or more runs): the file carries the calibration :data:`SHIPPED_CALIBRATION`
    of its probabilities fitted on leave-one-run-out probabilities and novelty scores of
    the windows, and the novelty score it takes (:func:`hexfeat.calibrate`,
    docs/math.md §2); else its own probabilities."""
    est = MODELS[SHIPPED_MODEL](windows.X.shape[1])
    fs = FeatureSet.from_dict(windows.feature_set) if windows.feature_set else None
    meta = {
        "trained_on": f"BorealTC layout, {len(np.unique(windows.groups))} runs",
        "window_s": repr(windows.window_s),
        "hop_s": repr(windows.hop_s),
    }
    runs_of = {t: len(np.unique(windows.groups[windows.y == t])) for t in np.unique(windows.y)}
    if calibrated and min(runs_of.values()) >= 2:
        n_runs = len(np.unique(windows.groups))
        return calibrate(
            est,
            windows.X,
            windows.y,
            windows.groups,
            method=SHIPPED_CALIBRATION,
            n_splits=n_runs,
            feature_names=windows.names,
            feature_set=fs,
            metadata=meta,
        )
    return _export_sklearn(
        est.fit(windows.X, windows.y), feature_names=windows.names, feature_set=fs, metadata=meta
    )


def predict_us_per_window(model: AnyExported, X: Array, repeats: int = 3) -> float:
    """The Rust prediction time per window (µs): the best of ``repeats`` passes over the
    rows of ``X``, one window per call, as a robot classifies them."""
    rows = [np.ascontiguousarray(r) for r in np.asarray(X, dtype=np.float64)]
    if not rows:
        raise InputError("X: no window to time")
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for r in rows:
            model.predict(r)
        best = min(best, time.perf_counter() - t0)
    return 1e6 * best / len(rows)
