"""Streaming a multi-channel run through the BorealTC model, against NumPy/SciPy.

The longest run of ``tests/data/borealtc-mini`` (ASPHALT/06: IMU at ~100 Hz, wheel
odometry at ~6.5 Hz, 24 windows of 1.7 s) is pushed 10 rows per sensor message,
interleaved by time, then finished; timed per emitted window (features + prediction):

- ``hexfeat``: :class:`hexfeat.MultiChannelStreamingClassifier` with the shipped model
  (:data:`~hexfeat.evaluation.borealtc.SHIPPED_MODEL`, Gaussian naive Bayes; the RBF SVM
  until 2026-12-18) on the period features, in Rust;
- ``baseline``: the same spec in NumPy/SciPy: each sensor's messages appended to a
  buffer, and once a window's samples are there, ``scipy.interpolate.PchipInterpolator``
  onto the window's grid, the NumPy reference of the 19 period features
  (``ref_period``) and the scikit-learn pipeline's ``predict``;
- ``offline`` (context): the same windows offline, ``cut_windows`` + the model's
  ``FeatureSet`` + the model's scores (``decision_function``, where it has one) and
  ``predict`` on the whole run (the period
  features of all windows in parallel).

The stream runs in the core (``hexfeat_core::streaming::channels``); issue 17's budget is
1.2x the offline cost of the same window (one window every 1.7 s).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bench_meta import tag
from scipy.interpolate import PchipInterpolator
from test_period_features import ref_period

import hexfeat
from hexfeat.evaluation.borealtc import (
    MODELS,
    SHIPPED_MODEL,
    borealtc_windows,
    export_shipped_model,
    read_borealtc,
)
from hexfeat.features.channels import cut_windows

MINI = Path(__file__).resolve().parent.parent / "tests" / "data" / "borealtc-mini"
CASE = "MultiChannelStreamingClassifier: BorealTC run, 10-row messages, per window incl. predict"


@pytest.fixture(scope="module")
def setup():
    runs = read_borealtc(MINI)
    ws = borealtc_windows(runs)
    model = export_shipped_model(ws)
    est = MODELS[SHIPPED_MODEL](ws.X.shape[1]).fit(ws.X, ws.y)
    rec = next(r for r in runs if r.group == "ASPHALT/06").recording
    msgs = []
    for s in rec.sensors:
        for i in range(0, s.t.size, 10):
            msgs.append(
                (float(s.t[min(i + 10, s.t.size) - 1]), s.name, s.t[i : i + 10], s.data[i : i + 10])
            )
    msgs.sort(key=lambda m: m[0])
    n = len(cut_windows(rec, 1.7, 1.7, 100.0))
    return model, est, rec, msgs, n


def _hexfeat(model, rec, msgs) -> list:
    stream = hexfeat.MultiChannelStreamingClassifier(
        model, {s.name: list(s.channels) for s in rec.sensors}
    )
    out = []
    for _, name, t, d in msgs:
        out += stream.push(name, t, d)
    return out + stream.finish()


def _baseline(est, rec, msgs, n_windows: int) -> list:
    """Buffer, wait for two samples after the window, PCHIP (SciPy), reference features."""
    names = [s.name for s in rec.sensors]
    buf_t = {k: [] for k in names}
    buf_x = {k: [] for k in names}
    t0 = max(float(s.t[0]) for s in rec.sensors)
    n, out, m = 170, [], 0

    def window(m: int) -> None:
        grid = t0 + np.arange(m * n, m * n + n) / 100.0
        cols = []
        for k in names:
            t, x = np.concatenate(buf_t[k]), np.concatenate(buf_x[k])
            cols.append(PchipInterpolator(t, x, axis=0)(grid))
        row = ref_period(np.hstack(cols), 100.0)
        out.append(est.predict(row[None, :])[0])

    for _, name, t, d in msgs:
        buf_t[name].append(t)
        buf_x[name].append(d)
        while m < n_windows:
            last = t0 + (m * n + n - 1) / 100.0
            if any(sum(int((tt > last).sum()) for tt in buf_t[k]) < 2 for k in names):
                break
            window(m)
            m += 1
    while m < n_windows:
        window(m)
        m += 1
    return out


@pytest.mark.benchmark(group="channel stream", min_rounds=5, warmup=True)
def test_channel_stream_hexfeat(benchmark, setup):
    model, est, rec, msgs, n = setup
    res = _hexfeat(model, rec, msgs)
    assert [r.label for r in res] == list(_baseline(est, rec, msgs, n))
    tag(benchmark, CASE, "hexfeat", items=n, unit="window", label="MultiChannelStreamingClassifier")
    out = benchmark(lambda: _hexfeat(model, rec, msgs))
    assert len(out) == n


@pytest.mark.benchmark(group="channel stream")
def test_channel_stream_baseline(benchmark, setup):
    _, est, rec, msgs, n = setup
    tag(
        benchmark,
        CASE,
        "baseline",
        items=n,
        unit="window",
        label="SciPy PCHIP + ref_period + scikit-learn",
    )
    out = benchmark.pedantic(lambda: _baseline(est, rec, msgs, n), rounds=3, iterations=1)
    assert len(out) == n


@pytest.mark.benchmark(group="channel stream")
def test_channel_stream_offline(benchmark, setup):
    model, _, rec, _, n = setup

    def offline() -> list:
        seg = cut_windows(rec, 1.7, 1.7, 100.0)
        X = model.features(seg)
        scores = getattr(model, "decision_function", None)
        if scores is not None:
            scores(X)
        return list(model.predict(X))

    assert offline() == [r.label for r in _hexfeat(model, rec, setup[3])]
    tag(
        benchmark,
        CASE,
        "offline",
        items=n,
        unit="window",
        label="cut_windows + FeatureSet.transform + predict",
    )
    out = benchmark(offline)
    assert len(out) == n
