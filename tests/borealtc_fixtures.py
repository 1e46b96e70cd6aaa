"""BorealTC-mini pieces shared by the tests: the fleet's reader of a run's sensor CSVs,
and a per-gait naive Bayes (``GaitConditionedClassifier``) with a gait code per run."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sklearn.naive_bayes import GaussianNB

import hexfeat
from hexfeat.evaluation.borealtc import borealtc_windows, default_feature_set
from hexfeat.evaluation.study import GaitConditionedClassifier, with_gait
from hexfeat.features.channels import MultiChannelRecording, read_sensor_csv

MINI = Path(__file__).resolve().parent / "data" / "borealtc-mini"


def borealtc_reader(imu_path: str) -> MultiChannelRecording:
    """A log is its ``imu_XX.csv``; the ``pro_XX.csv`` beside it is the wheel odometry."""
    p = Path(imu_path)
    pro = p.with_name(p.name.replace("imu_", "pro_"))
    return MultiChannelRecording(
        [read_sensor_csv(p, "imu"), read_sensor_csv(pro, "pro")],
        meta={"terrain": p.parent.name, "location": p.stem.split("_")[1]},
    )


def three_gaits(runs: list[Any]) -> dict[str, int]:
    """Gaits 0 and 1 alternating over the runs (both terrains' runs in each), SNOW/08
    alone gait 2 (a one-class gait, answered by a constant)."""
    return {
        r.group: 0 if i % 2 == 0 else (2 if r.group == "SNOW/08" else 1) for i, r in enumerate(runs)
    }


def per_gait_naive_bayes(runs: list[Any], gait_of: dict[str, int]) -> tuple[Any, ...]:
    """``(w, fs, clf, model)``: the runs' windows, their feature set, the naive Bayes per
    gait fitted on them with ``gait_of[run.group]`` as the gait, and its PerGaitModel."""
    w = borealtc_windows(runs, default_feature_set())
    fs = hexfeat.FeatureSet.from_dict(w.feature_set)
    Xg, _ = with_gait(w.X, [gait_of[g] for g in w.groups])
    clf = GaitConditionedClassifier(GaussianNB()).fit(Xg, w.y)
    meta = {"window_s": repr(w.window_s), "hop_s": repr(w.hop_s)}
    return w, fs, clf, clf.to_rust(w.names, fs, metadata=meta)
