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
1.2x the offline cost of the same window (one window every 1.7 s). The ``push_many``
cases push the run in ticks of ``TICK_S`` seconds, every sensor's new rows of a tick in
one call (:meth:`hexfeat.StreamingClassifier.push_many`, one crossing into Rust a
tick), against the offline path in the same run (its ``baseline``): 0.1 s is the
10-row IMU message of the case above (a 10-Hz loop), 0.5 s a 2-Hz loop, 1.7 s about
one call per window.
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
TICKS_S = (0.1, 0.5, 1.7)


def _case_many(tick_s: float) -> str:
    return (
        f"StreamingClassifier.push_many: BorealTC run, {tick_s:g}-s ticks of every sensor, "
        "per window incl. predict, against offline"
    )


@pytest.fixture(scope="module")
def setup():
    runs = read_borealtc(MINI)
    ws = borealtc_windows(runs)
    # the model's prediction alone, as offline's: the shipped file's calibration and
    # novelty score are the fused stream's bench (test_bench_fused_stream.py)
    model = export_shipped_model(ws, calibrated=False)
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


def _ticks(rec, tick_s: float) -> list[dict]:
    """Every sensor's rows of each tick ``[t0 + j tick, t0 + (j + 1) tick)``, one dict a
    tick (the sensors with rows in it)."""
    t0 = min(float(s.t[0]) for s in rec.sensors)
    n = int((max(float(s.t[-1]) for s in rec.sensors) - t0) // tick_s) + 1
    edges = t0 + tick_s * np.arange(n + 1)
    out: list[dict] = [{} for _ in range(n)]
    for s in rec.sensors:
        cut = np.searchsorted(s.t, edges, side="left")
        cut[-1] = s.t.size
        for j in range(n):
            if cut[j + 1] > cut[j]:
                out[j][s.name] = (s.t[cut[j] : cut[j + 1]], s.data[cut[j] : cut[j + 1]])
    return [d for d in out if d]


def _hexfeat_many(model, rec, ticks) -> list:
    stream = hexfeat.StreamingClassifier(model, {s.name: list(s.channels) for s in rec.sensors})
    out = []
    for chunks in ticks:
        out += stream.push_many(chunks)
    return out + stream.finish()


def _offline(model, rec) -> list:
    seg = cut_windows(rec, 1.7, 1.7, 100.0)
    X = model.features(seg)
    scores = getattr(model, "decision_function", None)
    if scores is not None:
        scores(X)
    return list(model.predict(X))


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
        return _offline(model, rec)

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


@pytest.mark.parametrize("tick_s", TICKS_S)
@pytest.mark.benchmark(group="channel stream push_many", min_rounds=5, warmup=True)
def test_channel_stream_push_many(benchmark, setup, tick_s):
    model, _, rec, msgs, n = setup
    ticks = _ticks(rec, tick_s)
    res = _hexfeat_many(model, rec, ticks)
    one = _hexfeat(model, rec, msgs)
    assert [r.t_start for r in res] == [r.t_start for r in one]
    assert [r.label for r in res] == [r.label for r in one] == _offline(model, rec)
    tag(
        benchmark,
        _case_many(tick_s),
        "hexfeat",
        items=n,
        unit="window",
        label=f"StreamingClassifier.push_many ({len(ticks)} calls)",
        target="<= 1.2x offline",
    )
    # the ratio column is offline / stream: at most 1.2x offline is a ratio >= 1 / 1.2
    benchmark.extra_info["target_min_ratio"] = 1 / 1.2
    out = benchmark(lambda: _hexfeat_many(model, rec, ticks))
    assert len(out) == n


@pytest.mark.parametrize("tick_s", TICKS_S)
@pytest.mark.benchmark(group="channel stream push_many", min_rounds=5, warmup=True)
def test_channel_stream_push_many_offline(benchmark, setup, tick_s):
    model, _, rec, _, n = setup
    tag(
        benchmark,
        _case_many(tick_s),
        "baseline",
        items=n,
        unit="window",
        label="offline: cut_windows + FeatureSet.transform + predict",
    )
    out = benchmark(lambda: _offline(model, rec))
    assert len(out) == n
