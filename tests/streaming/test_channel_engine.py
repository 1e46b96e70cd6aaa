"""The multi-channel stream in the core: hypothesis replays of the simulated quadruped's
three sensors in random chunk sizes (each message its own size, sensors interleaved by
time, overlapping windows), bit for bit the offline path; and the outcomes of hostile
input (a silent sensor, a huge value, a refused chunk) on the same recordings."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sklearn.naive_bayes import GaussianNB
from test_channel_stream import assert_equal_offline, sensors_of, sim_recording

import hexfeat
from hexfeat.features.channels import MultiChannelRecording, Sensor, cut_windows
from hexfeat.features.featureset import FeatureSet, PeriodStats, PhaseBins, Spectrum


@pytest.fixture(scope="module")
def quad():
    rec = sim_recording("rubber", 1)
    fs = FeatureSet(
        [
            PeriodStats(channels=["imu.a*", "pressure.*"]),
            PhaseBins(channels=["knee.*"], reference="knee.FL", n_bins=4, gait_period_s=1.0),
            Spectrum(channels=["imu.w*"], n_bins=8),
        ],
        rate_hz=50.0,
    )
    seg = cut_windows(rec, 1.0, 0.25, 50.0)
    X, names = fs.transform(seg)
    y = np.arange(len(seg)) % 3
    model = hexfeat.GaussianNaiveBayes.from_sklearn(
        GaussianNB().fit(X, y),
        feature_names=names,
        feature_set=fs,
        metadata={"window_s": "1.0", "hop_s": "0.25"},
    )
    return rec, model, seg


def replay(stream, rec: MultiChannelRecording, sizes: list[int]) -> list:
    """Each sensor's samples in chunks of the sizes drawn (cycled), interleaved by the
    time of each chunk's last sample."""
    msgs = []
    j = 0
    for s in rec.sensors:
        i = 0
        while i < s.t.size:
            k = sizes[j % len(sizes)]
            j += 1
            msgs.append(
                (float(s.t[min(i + k, s.t.size) - 1]), s.name, s.t[i : i + k], s.data[i : i + k])
            )
            i += k
    msgs.sort(key=lambda m: m[0])
    res = []
    for _, name, t, d in msgs:
        res += stream.push(name, t, d)
    return res + stream.finish()


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(sizes=st.lists(st.integers(1, 120), min_size=1, max_size=30))
def test_quadruped_replays_in_random_chunk_sizes(quad, sizes):
    rec, model, seg = quad
    stream = hexfeat.MultiChannelStreamingClassifier(model, sensors_of(rec), keep_features=True)
    res = replay(stream, rec, sizes)
    assert_equal_offline(model, res, seg)
    # memory: about one window of the 50-Hz IMU, whatever the chunking
    assert stream.buffered_rows["imu"] <= 50 + 2 * max(sizes)


def test_a_silent_sensor_bounds_the_others(quad):
    rec, model, _ = quad
    stream = hexfeat.MultiChannelStreamingClassifier(model, sensors_of(rec), max_rows=100)
    imu = rec.sensors[0]
    assert stream.push("imu", imu.t[:90], imu.data[:90]) == []
    with pytest.raises(
        hexfeat.ShapeError, match=r"max_rows = 100 .*no sample yet from \['knee', 'pressure'\]"
    ):
        stream.push("imu", imu.t[90:120], imu.data[90:120])
    assert stream.buffered_rows["imu"] == 90 and stream.max_rows == 100
    with pytest.raises(hexfeat.ConfigError, match="max_rows"):
        hexfeat.MultiChannelStreamingClassifier(model, sensors_of(rec), max_rows=2)


def test_a_huge_value_skips_its_windows_and_the_stream_goes_on(quad):
    rec, model, seg = quad
    imu = rec.sensors[0]
    data = imu.data.copy()
    data[100, 0], data[101, 0] = 1e308, -1e308
    hostile = MultiChannelRecording([Sensor("imu", imu.t, data, imu.channels), *rec.sensors[1:]])
    stream = hexfeat.MultiChannelStreamingClassifier(model, sensors_of(rec), keep_features=True)
    res = replay(stream, hostile, [7])
    skipped = [r for r in res if r.skipped]
    assert skipped and {r.reason for r in skipped} == {"overflow"}
    assert sum(r.n_windows for r in res) == len(seg)
    X = model.features(seg)
    after = [r for r in res if not r.skipped and r.t_start > 3.0]
    assert after
    for r in after:
        np.testing.assert_array_equal(r.features, X[r.index])


def test_a_refused_chunk_changes_nothing(quad):
    rec, model, seg = quad
    stream = hexfeat.MultiChannelStreamingClassifier(model, sensors_of(rec), keep_features=True)
    imu = rec.sensors[0]
    bad = imu.data[:20].copy()
    bad[15, 2] = np.inf
    with pytest.raises(hexfeat.NonFiniteError, match=r"data\[15, 2\]: imu.az is inf"):
        stream.push("imu", imu.t[:20], bad)
    with pytest.raises(hexfeat.InputError, match="unknown sensor"):
        stream.push(["imu"], imu.t[:20], imu.data[:20])  # type: ignore[arg-type]
    with pytest.raises(hexfeat.ShapeError, match="t: expected a 1-D"):
        stream.push("imu", imu.t[:20, None], imu.data[:20])
    assert stream.buffered_rows["imu"] == 0 and stream.next_window_start is None
    # after the refusals, the whole run streams as offline
    assert_equal_offline(model, replay(stream, rec, [13]), seg)


def test_one_class_streams_any_model(quad):
    """hexfeat.StreamingClassifier takes a feature-set model with its sensors (the
    instance is a MultiChannelStreamingClassifier) and gives the same results."""
    rec, model, seg = quad
    one = hexfeat.StreamingClassifier(model, sensors=sensors_of(rec), keep_features=True)
    assert isinstance(one, hexfeat.MultiChannelStreamingClassifier)
    assert isinstance(one, hexfeat.StreamingClassifier)
    assert one.window_s == 1.0 and one.hop == 0.25
    assert_equal_offline(model, replay(one, rec, [9, 2, 31]), seg)
    positional = hexfeat.StreamingClassifier(model, sensors_of(rec), 1.0, 0.5)
    assert type(positional) is hexfeat.MultiChannelStreamingClassifier and positional.hop == 0.5
    assert set(one.capacity_rows) == {"imu", "knee", "pressure"}
    # without its sensors, a feature-set model is refused with the form it needs
    with pytest.raises(hexfeat.ModelError, match=r"StreamingClassifier\(model, sensors=\.\.\.\)"):
        hexfeat.StreamingClassifier(model)
