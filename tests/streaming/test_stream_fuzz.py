"""A hostile-input campaign against both streams (run again with many more cases by the
fuzz step of ``.ci/run``): chunks of any size with late, repeated or non-finite times,
NaN, infinite and huge values, wrong shapes and unknown sensors. Whatever arrives:

- a chunk is taken or refused with a :class:`hexfeat.HexfeatError` (never another
  exception, never a hang), and
- a refused chunk changes nothing: a stream fed the same messages gives the results of
  a fresh stream fed only the chunks the first one took.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from sklearn.naive_bayes import GaussianNB

import hexfeat
from hexfeat.features.channels import MultiChannelRecording, Sensor, cut_windows
from hexfeat.features.featureset import FeatureSet, PeriodStats
from hexfeat.synthetic import terrain_like_logs

_VALUES = st.sampled_from([0.0, 1.0, -3.5, 1e308, -1e308, float("nan"), float("inf"), 5e-324])
_STEPS = st.sampled_from([0.05, 0.05, 0.05, 0.02, 0.0, -0.01, float("nan"), 1e6])


def _key(r: Any) -> tuple[Any, ...]:
    return (r.t_start, r.t_end, r.skipped, r.reason, None if r.skipped else str(r.label))


@pytest.fixture(scope="module")
def servo_model() -> hexfeat.LinearOvoSvm:
    logs, labels = terrain_like_logs(n_per_class=1, seconds=20.0, seed=4)
    return hexfeat.train(logs, labels, show_progress=False)


@st.composite
def servo_chunks(draw: Any) -> list[tuple[Any, Any, Any]]:
    out = []
    t = 0.0
    for _ in range(draw(st.integers(1, 12))):
        n = draw(st.integers(0, 60))
        steps = np.full(n, 0.05)
        for i in draw(st.lists(st.integers(0, max(n - 1, 0)), max_size=2)):
            if n:
                steps[i] = draw(_STEPS)
        tt = t + np.cumsum(steps)
        k = np.arange(n)
        goal = 500 + 100 * np.sin(2 * np.pi * (t + 0.05 * k)[:, None] / 0.9 + np.arange(6))
        actual = goal + np.cos(k)[:, None]
        if n and draw(st.booleans()):
            actual[draw(st.integers(0, n - 1)), draw(st.integers(0, 5))] = draw(_VALUES)
        cols = draw(st.sampled_from([6, 6, 6, 5]))
        out.append((tt, goal[:, :cols], actual[:, :cols]))
        if n and np.isfinite(tt[-1]):
            t = float(tt[-1])
    return out


@settings(deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(chunks=servo_chunks())
def test_the_servo_stream_takes_or_refuses_whole_chunks(
    servo_model: hexfeat.LinearOvoSvm, chunks: list[tuple[Any, Any, Any]]
) -> None:
    a = hexfeat.StreamingClassifier(servo_model)
    taken, got = [], []
    for t, g, x in chunks:
        try:
            got += a.push(t, g, x)
        except hexfeat.HexfeatError:
            continue
        taken.append((t, g, x))
    got += a.finish()
    b = hexfeat.StreamingClassifier(servo_model)
    want = []
    for t, g, x in taken:
        want += b.push(t, g, x)
    want += b.finish()
    event(f"windows {'some' if want else 'none'}, refused {len(chunks) - len(taken) > 0}")
    assert [_key(r) for r in got] == [_key(r) for r in want]


@pytest.fixture(scope="module")
def channel_model() -> hexfeat.GaussianNaiveBayes:
    rng = np.random.default_rng(0)
    recs = []
    for k in range(4):
        ti = np.arange(0, 12, 0.02) + 0.003 * k
        tp = np.arange(0, 12, 0.1) + 0.01 * k
        recs.append(
            MultiChannelRecording(
                [
                    Sensor("imu", ti, rng.normal(k, 1, (ti.size, 3)), ["ax", "ay", "az"]),
                    Sensor("pro", tp, rng.normal(-k, 1, (tp.size, 2)), ["v", "i"]),
                ]
            )
        )
    fs = FeatureSet([PeriodStats(channels=["imu.*", "pro.*"])], rate_hz=50.0)
    segs = [cut_windows(r, 1.0, 0.5, 50.0) for r in recs]
    X, names = fs.transform(segs)
    y = np.concatenate([[k % 2] * len(s) for k, s in enumerate(segs)])
    return hexfeat.GaussianNaiveBayes.from_sklearn(
        GaussianNB().fit(X, y),
        feature_names=names,
        feature_set=fs,
        metadata={"window_s": "1.0", "hop_s": "0.5"},
    )


@st.composite
def channel_messages(draw: Any) -> list[tuple[Any, Any, Any]]:
    out = []
    clock = {"imu": 0.0, "pro": 0.0}
    width = {"imu": 3, "pro": 2}
    dt = {"imu": 0.02, "pro": 0.1}
    for _ in range(draw(st.integers(1, 20))):
        name = draw(st.sampled_from(["imu", "imu", "pro", "pro", "gps"]))
        real = name if name in clock else "imu"
        n = draw(st.integers(0, 40))
        steps = np.full(n, dt[real])
        for i in draw(st.lists(st.integers(0, max(n - 1, 0)), max_size=2)):
            if n:
                steps[i] = draw(_STEPS)
        t = clock[real] + np.cumsum(steps)
        data = np.sin(t[:, None] * np.arange(1, width[real] + 1))
        if n and draw(st.booleans()):
            data[draw(st.integers(0, n - 1)), 0] = draw(_VALUES)
        if draw(st.integers(0, 9)) == 0:
            data = data[:, :1]
        out.append((name, t, data))
        if n and np.isfinite(t[-1]) and name in clock:
            clock[name] = max(clock[name], float(t[-1]))
    return out


@settings(deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(msgs=channel_messages())
def test_the_multi_channel_stream_takes_or_refuses_whole_chunks(
    channel_model: hexfeat.GaussianNaiveBayes, msgs: list[tuple[Any, Any, Any]]
) -> None:
    sensors = {"imu": ["ax", "ay", "az"], "pro": ["v", "i"]}
    a = hexfeat.MultiChannelStreamingClassifier(channel_model, sensors)
    taken, got = [], []
    for name, t, d in msgs:
        try:
            got += a.push(name, t, d)
        except hexfeat.HexfeatError:
            continue
        taken.append((name, t, d))
    got += a.finish()
    b = hexfeat.MultiChannelStreamingClassifier(channel_model, sensors)
    want = []
    for name, t, d in taken:
        want += b.push(name, t, d)
    want += b.finish()
    event(f"windows {'some' if want else 'none'}, refused {len(msgs) - len(taken) > 0}")
    assert [_key(r) for r in got] == [_key(r) for r in want]
