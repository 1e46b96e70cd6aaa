"""A servo log pushed as named sensors ``goal`` and ``actual`` (two pushes per chunk)
beside the servo rows of ``test_bench_streaming.py``: the same engine (``ChannelStream``)
and the same classifier, exported over ``FeatureSet([ServoError()])``. Run both files in
one pytest call and compare:

1. one step per emitted window (the rows completing the next window);
2. amortised per pushed sample (the 10-minute log in chunks of 100 rows, a hop beyond
   the log).

The two forms' results are equal bit for bit
(``tests/streaming/test_servo_error_stream.py``); here only the time.
"""

from __future__ import annotations

import itertools

import pytest
from bench_meta import tag

import hexfeat
from hexfeat.features.featureset import FeatureSet, ServoError

STEP_CASE = "StreamingClassifier.push: one step per emitted window, features + prediction"
SAMPLE_CASE = "StreamingClassifier.push: amortised per pushed sample (10-min log, chunks of 100)"
SERVOS = [f"s{i}" for i in range(6)]
SENSORS = {"goal": SERVOS, "actual": SERVOS}


@pytest.fixture(scope="module")
def unified(svm_setup, config):
    fs = FeatureSet([ServoError()], rate_hz=config.fs)
    names = fs.feature_names([f"{s}.{c}" for s in ("goal", "actual") for c in SERVOS])
    fs.names = names
    return hexfeat.LinearOvoSvm.from_sklearn(
        svm_setup.svc,
        svm_setup.scaler,
        feature_names=names,
        feature_set=fs,
        metadata={"window_s": repr(config.window_s), "hop_s": repr(config.gait_period)},
    )


@pytest.fixture(scope="module")
def unified_steps(recording, unified):
    t, goal, actual = recording
    stream = hexfeat.StreamingClassifier(unified, sensors=SENSORS)
    ends = []
    for i in range(len(t)):
        stream.push("goal", t[i : i + 1], goal[i : i + 1])
        if stream.push("actual", t[i : i + 1], actual[i : i + 1]):
            ends.append(i + 1)
    return ends


@pytest.mark.benchmark(group="1 streaming step", min_time=0.0005, warmup=True)
def test_streaming_step_unified_engine(benchmark, recording, unified, unified_steps):
    t, goal, actual = recording
    ends = unified_steps
    tag(
        benchmark,
        STEP_CASE,
        "unified engine",
        items=1,
        unit="window",
        label="StreamingClassifier(model over ServoError, sensors=goal/actual).push",
    )
    stream = hexfeat.StreamingClassifier(unified, sensors=SENSORS)
    bounds = list(itertools.pairwise(ends))
    state = {"it": iter(bounds)}

    def restart():
        stream.reset()
        stream.push("goal", t[: ends[0]], goal[: ends[0]])
        stream.push("actual", t[: ends[0]], actual[: ends[0]])
        state["it"] = iter(bounds)

    restart()

    def step():
        try:
            lo, hi = next(state["it"])
        except StopIteration:
            restart()
            lo, hi = next(state["it"])
        stream.push("goal", t[lo:hi], goal[lo:hi])
        return stream.push("actual", t[lo:hi], actual[lo:hi])

    out = benchmark(step)
    assert len(out) == 1


@pytest.mark.benchmark(group="2 streaming per sample", min_rounds=20, warmup=True)
def test_streaming_per_sample_unified_engine(benchmark, recording, unified):
    t, goal, actual = recording
    n = len(t)
    stream = hexfeat.StreamingClassifier(unified, sensors=SENSORS, hop_s=1e6)
    tag(
        benchmark,
        SAMPLE_CASE,
        "unified engine",
        items=n,
        unit="sample",
        label="StreamingClassifier(model over ServoError).push, goal and actual per chunk",
    )
    chunks = [(t[i : i + 100], goal[i : i + 100], actual[i : i + 100]) for i in range(0, n, 100)]

    def replay():
        stream.reset()
        k = 0
        for ct, cg, ca in chunks:
            stream.push("goal", ct, cg)
            k += len(stream.push("actual", ct, ca))
        return k

    assert benchmark(replay) == 1
