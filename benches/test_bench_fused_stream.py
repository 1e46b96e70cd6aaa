"""The fused stream against today's stream (issue 18: at most 1.1x), per emitted window.

The same recording, the same chunking, through two streams of the same naive Bayes:

- ``baseline``: today's stream, ``StreamingClassifier(model)`` with the model alone
  (its own probabilities per window, the class of the window);
- ``hexfeat``: the fused stream, ``StreamingClassifier(model_with_novelty, fusion=0.05,
  unknown=True)`` (BorealTC: the shipped file, with its calibration map and novelty
  score): the window's probabilities, its novelty score and the unknown rule,
  and the Bayes filter over the terrain (``docs/math.md`` §6), all in the core's
  post-processing stage (``hexfeat_core::streaming::fusion``);
- ``offline`` (the reference, context): the same windows offline, the model's
  ``FeatureSet`` / ``recording_features`` of the whole recording, ``proba_and_novelty``
  and the NumPy :func:`hexfeat.evaluation.fusion.bayes_filter`; the fused stream's
  labels, probabilities and novelty scores are checked equal to it before timing.

Two recordings: the ten runs of ``tests/data/borealtc-mini`` (IMU at ~100 Hz, wheel
odometry at ~6.5 Hz, 1.7-s windows; the shipped model, :data:`SHIPPED_MODEL`, 190
features), each run a new stream pushed in 0.1-s ticks of every sensor
(``push_many``); and a 60-s servo walk (20 Hz, six servos, Best's 660 features, hop
0.9 s; a ``GaussianNB`` on synthetic terrain logs) pushed 7 samples at a time.
The ratio column is today's stream / the fused stream: at most 1.1x is a ratio
>= 1 / 1.1.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bench_meta import tag
from sklearn.naive_bayes import GaussianNB
from test_bench_channel_stream import _ticks

import hexfeat
from hexfeat import synthetic
from hexfeat.evaluation.borealtc import borealtc_windows, export_shipped_model, read_borealtc
from hexfeat.evaluation.fusion import bayes_filter
from hexfeat.features.channels import cut_windows

MINI = Path(__file__).resolve().parent.parent / "tests" / "data" / "borealtc-mini"
SWITCH = 0.05
TICK_S = 0.1
SERVO_CHUNK = 7
HOP_S = 0.9
BOREAL = (
    "fused stream (Bayes filter + novelty + unknown) against today's stream: "
    "BorealTC-mini, 10 runs in 0.1-s ticks, per window"
)
SERVO = (
    "fused stream (Bayes filter + novelty + unknown) against today's stream: "
    "60-s servo walk in 7-sample chunks, per window"
)
TARGET = "≤ 1.1× today's stream"


def _labels(model, P: np.ndarray, nov: np.ndarray) -> list:
    """The offline labels of the fused windows: the filtered class, unknown above the
    threshold."""
    fused = bayes_filter(P, np.zeros(len(P)), np.arange(len(P)), SWITCH, 1.0)
    unknown = nov > model.novelty_threshold
    return np.where(
        unknown, hexfeat.streaming.servo.UNKNOWN, model.classes_[fused.argmax(1)]
    ).tolist()


@pytest.fixture(scope="module")
def boreal():
    runs = read_borealtc(MINI)
    ws = borealtc_windows(runs)
    plain = export_shipped_model(ws, calibrated=False)  # the model alone
    fused = export_shipped_model(ws)  # the shipped file: its calibration and novelty score
    recs = [r.recording for r in runs]
    ticks = [_ticks(rec, TICK_S) for rec in recs]
    sensors = [{s.name: list(s.channels) for s in rec.sensors} for rec in recs]
    return plain, fused, recs, ticks, sensors


def _boreal_stream(model, b, **kw) -> list:
    _, _, _, ticks, sensors = b
    out: list = []
    for tk, sens in zip(ticks, sensors, strict=True):
        stream = hexfeat.StreamingClassifier(model, sens, **kw)
        for chunks in tk:
            out += stream.push_many(chunks)
        out += stream.finish()
    return out


def _boreal_offline(b) -> tuple[list, np.ndarray, np.ndarray]:
    _, fused, recs, _, _ = b
    labels, probas, novs = [], [], []
    for rec in recs:
        X = fused.features(cut_windows(rec, 1.7, 1.7, 100.0))
        P, nov = fused.proba_and_novelty(X)
        labels += _labels(fused, P, nov)
        probas.append(bayes_filter(P, np.zeros(len(P)), np.arange(len(P)), SWITCH, 1.0))
        novs.append(nov)
    return labels, np.vstack(probas), np.concatenate(novs)


@pytest.fixture(scope="module")
def servo():
    logs, labels = synthetic.terrain_like_logs(n_per_class=2, seconds=25.0, seed=3)
    X, y, groups = hexfeat.windows_dataset(logs, labels)
    plain = hexfeat.GaussianNaiveBayes.from_sklearn(
        GaussianNB().fit(X, y), feature_set=hexfeat.FeatureConfig()
    )
    fused = hexfeat.with_novelty(plain, X, y, groups)
    walk = synthetic.servo_log(60.0, seed=11, lag_s=0.04, load_ticks=6.0, noise_ticks=1.5)
    return plain, fused, walk


def _servo_stream(model, walk, **kw) -> list:
    t, goal, actual = walk
    stream = hexfeat.StreamingClassifier(model, hop=HOP_S, **kw)
    out: list = []
    for i in range(0, len(t), SERVO_CHUNK):
        j = i + SERVO_CHUNK
        out += stream.push(t[i:j], goal[i:j], actual[i:j])
    return out + stream.finish()


def _servo_offline(fused, walk) -> tuple[list, np.ndarray, np.ndarray]:
    t, goal, actual = walk
    X, _ = hexfeat.recording_features(t, goal, actual, fused.config, HOP_S, on_phase_error="skip")
    P, nov = fused.proba_and_novelty(X)
    fp = bayes_filter(P, np.zeros(len(P)), np.arange(len(P)), SWITCH, 1.0)
    return _labels(fused, P, nov), fp, nov


def _check(results: list, offline: tuple[list, np.ndarray, np.ndarray]) -> int:
    got = [r for r in results if not r.skipped]
    labels, proba, nov = offline
    assert [r.label for r in got] == labels
    assert np.array_equal(np.array([r.proba for r in got]), proba)
    assert np.array_equal(np.array([r.novelty for r in got]), nov)
    return len(got)


CASES = {
    "boreal": (BOREAL, "StreamingClassifier.push_many"),
    "servo": (SERVO, "StreamingClassifier.push"),
}


def _run(kind, b, s, fused: bool) -> list:
    if kind == "boreal":
        plain, model, *_ = b
        if fused:
            return _boreal_stream(model, b, fusion=SWITCH, unknown=True)
        return _boreal_stream(plain, b)
    plain, model, walk = s
    if fused:
        return _servo_stream(model, walk, fusion=SWITCH, unknown=True)
    return _servo_stream(plain, walk)


@pytest.mark.parametrize("kind", list(CASES))
@pytest.mark.benchmark(group="fused stream", min_rounds=5, warmup=True)
def test_fused_stream(benchmark, boreal, servo, kind):
    case, call = CASES[kind]
    offline = _boreal_offline(boreal) if kind == "boreal" else _servo_offline(*servo[1:])
    n = _check(_run(kind, boreal, servo, True), offline)
    tag(
        benchmark,
        case,
        "hexfeat",
        items=n,
        unit="window",
        label=f"{call}, fusion={SWITCH}, unknown=True (model with novelty)",
        target=TARGET,
    )
    benchmark.extra_info["target_min_ratio"] = 1 / 1.1
    out = benchmark(lambda: _run(kind, boreal, servo, True))
    assert len([r for r in out if not r.skipped]) == n


@pytest.mark.parametrize("kind", list(CASES))
@pytest.mark.benchmark(group="fused stream", min_rounds=5, warmup=True)
def test_todays_stream(benchmark, boreal, servo, kind):
    case, call = CASES[kind]
    res = _run(kind, boreal, servo, False)
    n = len([r for r in res if not r.skipped])
    assert all(r.novelty is None and not r.unknown for r in res)
    tag(benchmark, case, "baseline", items=n, unit="window", label=f"{call} (the model alone)")
    out = benchmark(lambda: _run(kind, boreal, servo, False))
    assert len(out) == len(res)


@pytest.mark.parametrize("kind", list(CASES))
@pytest.mark.benchmark(group="fused stream", min_rounds=5, warmup=True)
def test_fused_offline(benchmark, boreal, servo, kind):
    case, _ = CASES[kind]
    if kind == "boreal":
        f = lambda: _boreal_offline(boreal)  # noqa: E731
    else:
        f = lambda: _servo_offline(*servo[1:])  # noqa: E731
    n = len(f()[0])
    label = "offline: features of the whole recording + proba_and_novelty + NumPy bayes_filter"
    tag(benchmark, case, "offline", items=n, unit="window", label=label)
    out = benchmark(f)
    assert len(out[0]) == n
