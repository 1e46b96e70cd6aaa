"""The streaming classifier (docs/streaming.md): hexfeat against a NumPy/SciPy baseline.

Cases:

1. One streaming step per emitted window: ``StreamingClassifier.push`` of the rows that
   complete the next window (18 rows = 0.9 s at 20 Hz), including the 660 features and
   the prediction. Target: median <= 25 us. Baseline: the same window through
   ``reference.ref_window_features`` (NumPy/SciPy) and ``numpy_baseline.NumpyOvoSvm``.
2. Amortised cost per pushed sample: a 10-minute recording (12 000 samples) pushed in
   chunks of 100 rows into a stream whose hop is longer than the recording, so that only
   the sample path is timed (order checks, the copy into the buffers, readiness test).
   Target: <= 100 ns per sample.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from bench_meta import tag
from numpy_baseline import NumpyOvoSvm
from reference import ref_window_features

import hexfeat

STEP_CASE = "StreamingClassifier.push: one step per emitted window, features + prediction"
SAMPLE_CASE = "StreamingClassifier.push: amortised per pushed sample (10-min log, chunks of 100)"
WARMUP_WINDOWS = 8


@pytest.fixture(scope="module")
def steps(recording, svm_setup):
    """Chunks of rows each completing exactly one window (found by a one-row replay)."""
    t, goal, actual = recording
    stream = hexfeat.StreamingClassifier(svm_setup.model)
    ends, starts = [], []
    for i in range(len(t)):
        done = stream.push(t[i : i + 1], goal[i : i + 1], actual[i : i + 1])
        if done:
            assert len(done) == 1
            ends.append(i + 1)
            starts.append(done[0].t_start)
    return ends, starts


def _stepper(model, recording, ends):
    t, goal, actual = recording
    stream = hexfeat.StreamingClassifier(model)
    bounds = list(itertools.pairwise(ends))
    state = {"it": iter(bounds)}

    def restart():
        stream.reset()
        stream.push(t[: ends[0]], goal[: ends[0]], actual[: ends[0]])
        state["it"] = iter(bounds)

    restart()

    def step():
        try:
            lo, hi = next(state["it"])
        except StopIteration:
            restart()
            lo, hi = next(state["it"])
        return stream.push(t[lo:hi], goal[lo:hi], actual[lo:hi])

    return step


@pytest.mark.benchmark(group="1 streaming step", min_time=0.0005, warmup=True)
def test_streaming_step_hexfeat(benchmark, recording, svm_setup, steps):
    ends, _ = steps
    tag(
        benchmark,
        STEP_CASE,
        "hexfeat",
        items=1,
        unit="window",
        target="median ≤ 25 µs",
        target_max_median_s=25e-6,
        label="hexfeat.StreamingClassifier.push (18 rows -> 1 window)",
    )
    step = _stepper(svm_setup.model, recording, ends)
    out = benchmark(step)
    assert len(out) == 1


@pytest.mark.benchmark(group="1 streaming step", warmup=True)
def test_streaming_step_baseline(benchmark, recording, svm_setup, steps):
    t, goal, actual = recording
    _, starts = steps
    m = svm_setup.model
    ref = NumpyOvoSvm(m.classes_, m.coef_, m.intercept_, m.scaler_mean, m.scaler_scale)
    window_s = m.config.window_s
    slices = []
    for s in starts[:64]:
        lo = max(0, int(np.searchsorted(t, s)) - 2)
        hi = int(np.searchsorted(t, s + window_s)) + 3
        slices.append((t[lo:hi], goal[lo:hi], actual[lo:hi], s))
    tag(
        benchmark,
        STEP_CASE,
        "baseline",
        items=1,
        unit="window",
        target="median ≤ 25 µs",
        label="ref_window_features + NumpyOvoSvm.predict (NumPy/SciPy)",
    )
    it = itertools.cycle(slices)

    def step():
        tt, g, a, s = next(it)
        return ref.predict(ref_window_features(tt, g, a, s)[None, :])

    out = benchmark(step)
    assert len(out) == 1


@pytest.mark.benchmark(group="2 streaming per sample", min_rounds=20, warmup=True)
def test_streaming_per_sample_hexfeat(benchmark, recording, svm_setup):
    t, goal, actual = recording
    n = len(t)
    stream = hexfeat.StreamingClassifier(svm_setup.model, hop=1e6)
    tag(
        benchmark,
        SAMPLE_CASE,
        "hexfeat",
        items=n,
        unit="sample",
        target="≤ 100 ns per sample",
        target_min_rate=1e7,
        label="hexfeat.StreamingClassifier.push (hop beyond the log: the sample path)",
    )
    chunks = [(t[i : i + 100], goal[i : i + 100], actual[i : i + 100]) for i in range(0, n, 100)]

    def replay():
        stream.reset()
        k = 0
        for c in chunks:
            k += len(stream.push(*c))
        return k

    assert benchmark(replay) == 1  # only the first window


@pytest.mark.benchmark(group="2 streaming per sample", min_rounds=5, warmup=True)
def test_streaming_per_sample_baseline(benchmark, recording):
    """The NumPy equivalent of the sample path: append each chunk to a buffer, check the
    order and drop what the next window no longer needs."""
    t, goal, actual = recording
    n = len(t)
    tag(
        benchmark,
        SAMPLE_CASE,
        "baseline",
        items=n,
        unit="sample",
        target="≤ 100 ns per sample",
        label="NumPy concatenate + order check + trim per chunk",
    )
    chunks = [(t[i : i + 100], goal[i : i + 100], actual[i : i + 100]) for i in range(0, n, 100)]

    def replay():
        bt, bg, ba = t[:0], goal[:0], actual[:0]
        for ct, cg, ca in chunks:
            if len(bt) and not (ct[0] > bt[-1] and np.all(np.diff(ct) > 0)):
                raise ValueError("order")
            bt = np.concatenate([bt, ct])[-60:]
            bg = np.concatenate([bg, cg])[-60:]
            ba = np.concatenate([ba, ca])[-60:]
        return len(bt)

    assert benchmark(replay) == 60
