"""Shared data for the hexfeat speed benchmarks (pytest-benchmark).

These benchmarks are not part of the test suite (``pytest tests``); run them with

    pytest benches --benchmark-only

or ``python benches/report.py`` for the Markdown table (see ``bench_meta.py`` for what
each benchmark records).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
# tests/reference.py: the independent NumPy/SciPy implementation of docs/math.md §1
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(1, str(ROOT / "tests" / "features"))  # test_period_features: references

import hexfeat  # noqa: E402
from hexfeat.synthetic import servo_log, terrain_like_logs  # noqa: E402

# The raw 20 Hz samples handed to window_features: the window plus this margin each side.
MARGIN_S = 0.2
# A 10-minute recording at 20 Hz.
RECORDING_SAMPLES = 12_000
# Windows cycled through by the one-window benchmarks.
N_WINDOWS_CYCLED = 32
# Rows of the batch-prediction benchmark.
N_PREDICT = 10_000


@pytest.fixture(scope="session")
def config() -> hexfeat.FeatureConfig:
    return hexfeat.FeatureConfig()


@pytest.fixture(scope="session")
def recording() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, goal, actual) of a 10-minute walk: 12 000 samples of 6 servos at 20 Hz."""
    t, goal, actual = servo_log(600.0, seed=1)
    n = RECORDING_SAMPLES
    return t[:n].copy(), goal[:n].copy(), actual[:n].copy()


@pytest.fixture(scope="session")
def window_slices(
    recording: tuple[np.ndarray, np.ndarray, np.ndarray], config: hexfeat.FeatureConfig
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, float]]:
    """(t, goal, actual, t_start) of consecutive windows, each with only the raw samples
    around it (~62 rows), contiguous copies as a robot's ring buffer would hand over."""
    t, goal, actual = recording
    first = float(t[0]) + 100 * config.gait_period
    out = []
    for m in range(N_WINDOWS_CYCLED):
        start = first + m * config.gait_period
        lo = int(np.searchsorted(t, start - MARGIN_S))
        hi = int(np.searchsorted(t, start + config.window_s + MARGIN_S))
        out.append(
            (
                np.ascontiguousarray(t[lo:hi]),
                np.ascontiguousarray(goal[lo:hi]),
                np.ascontiguousarray(actual[lo:hi]),
                start,
            )
        )
    return out


@dataclass(frozen=True)
class SvmSetup:
    svc: Any
    scaler: Any
    model: hexfeat.LinearOvoSvm
    X: np.ndarray  # (N_PREDICT, 660) raw (unscaled) window features
    x1: np.ndarray  # (660,) one raw feature vector


@pytest.fixture(scope="session")
def svm_setup(config: hexfeat.FeatureConfig) -> SvmSetup:
    """A 5-class linear SVC + StandardScaler trained on generated terrain windows, exported
    to hexfeat, and 10 000 unseen window feature vectors to predict."""
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    logs, labels = terrain_like_logs(n_per_class=2, seconds=60.0, seed=0)
    X_train, y_train, _ = hexfeat.windows_dataset(logs, labels, config=config, show_progress=False)
    scaler = StandardScaler().fit(X_train)
    svc = SVC(kernel="linear", C=1.0, decision_function_shape="ovo").fit(
        scaler.transform(X_train), y_train
    )
    model = hexfeat.LinearOvoSvm.from_sklearn(svc, scaler, config)

    logs, labels = terrain_like_logs(n_per_class=4, seconds=600.0, seed=100)
    X_test, _, _ = hexfeat.windows_dataset(logs, labels, config=config, show_progress=False)
    rng = np.random.default_rng(0)
    X = np.ascontiguousarray(X_test[rng.permutation(len(X_test))[:N_PREDICT]])
    assert X.shape == (N_PREDICT, config.n_features)
    return SvmSetup(svc=svc, scaler=scaler, model=model, X=X, x1=X[0].copy())
