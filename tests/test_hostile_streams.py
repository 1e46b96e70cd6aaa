"""Hostile input to the detectors, streams and feature sets (issue 20, section 3): each
case of the second campaign gives a clear :class:`hexfeat.HexfeatError` in bounded
time, a refused chunk leaves a stream as it was, and a stream's memory is bounded.

References: the offline path (``recording_features``, ``cut_windows`` +
``FeatureSet``) on the clean recording, and streams fed the same samples without the
refused chunk; the bounds are the documented constants.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from helpers import names_arg
from sklearn.naive_bayes import GaussianNB

import hexfeat
from hexfeat import _native, cli, synthetic
from hexfeat.cli.app import MAX_BENCH_WINDOWS
from hexfeat.errors import (
    ConfigError,
    HexfeatError,
    InputError,
    ModelFormatError,
    ShapeError,
)
from hexfeat.features.channels import MultiChannelRecording, Sensor, cut_windows
from hexfeat.features.featureset import MAX_BINS, FeatureSet, PeriodStats, PhaseBins, Spectrum
from hexfeat.io.recording import Recording, write_recording
from hexfeat.robot.contact import MAX_SERVOS
from hexfeat.streaming.channels import DEFAULT_MAX_ROWS

# -- 1. ContactDetector: counts beyond the bound ---------------------------------------


@pytest.mark.parametrize("n_servos", [10**12, 10**9, 2**64, MAX_SERVOS + 1, 0, -3])
def test_contact_detector_servo_counts_out_of_range_are_config_errors(n_servos):
    with pytest.raises(ConfigError) as exc:
        hexfeat.ContactDetector(5.0, n_servos=n_servos)
    assert names_arg(exc, "n_servos") and str(n_servos) in str(exc.value)
    assert isinstance(exc.value, ValueError)


def test_contact_detector_native_bound_and_huge_persistence():
    # the core bounds the count itself: no allocation of 10**12 values is attempted
    with pytest.raises(ConfigError) as exc:
        _native.ContactDetector(5.0, 1, 0.0, 0, 10**12)
    assert names_arg(exc, "n_servos") and "100000" in str(exc.value)
    # ContactDetector(5.0, 2**64): the second argument is the persistence
    for kw in ({}, {"baseline_samples": 2**64}):
        args = (5.0, 2**64) if not kw else (5.0,)
        with pytest.raises(ConfigError) as exc:
            hexfeat.ContactDetector(*args, **kw)
        name = "persistence" if not kw else "baseline_samples"
        assert names_arg(exc, name) and str(2**64) in str(exc.value)
    # the bound itself is usable
    d = hexfeat.ContactDetector(1.0, n_servos=MAX_SERVOS)
    z = np.zeros(MAX_SERVOS)
    e = z.copy()
    e[-1] = 2.0
    assert d.push(0.0, z, e).contact


# -- 2. hops that would never end ------------------------------------------------------


@pytest.fixture(scope="module")
def servo_model():
    logs, labels = synthetic.terrain_like_logs(n_per_class=1, seconds=25.0, seed=3)
    return hexfeat.train(logs, labels)


@pytest.fixture(scope="module")
def walk():
    return synthetic.servo_log(20.0, seed=4, lag_s=0.04, load_ticks=6.0, noise_ticks=1.5)


def test_servo_stream_refuses_the_hops_recording_features_refuses(servo_model, walk):
    t, goal, actual = walk
    cfg = servo_model.config
    w = cfg.window_s
    # the offline rule (the reference): more than MAX_WINDOWS windows is refused
    with pytest.raises(ConfigError) as offline:
        hexfeat.recording_features(t, goal, actual, cfg, hop=1e-300)
    assert names_arg(offline, "hop")
    for hop in (1e-300, 1e-12, w / _native.MAX_WINDOWS):
        t0 = time.perf_counter()
        with pytest.raises(ConfigError) as exc:
            hexfeat.StreamingClassifier(servo_model, hop=hop)
        assert time.perf_counter() - t0 < 1.0
        assert names_arg(exc, "hop") and str(_native.MAX_WINDOWS) in str(exc.value)
    ok = hexfeat.StreamingClassifier(servo_model, hop=1.01 * w / _native.MAX_WINDOWS)
    assert ok.hop == 1.01 * w / _native.MAX_WINDOWS


def test_multichannel_stream_and_cut_windows_refuse_tiny_hops(mc):
    rec, model = mc["rec"], mc["model"]
    for hop in (1e-300, 1e-9):
        with pytest.raises(ConfigError) as exc:
            hexfeat.MultiChannelStreamingClassifier(model, SENSORS, hop_s=hop)
        assert names_arg(exc, "hop_s")
        with pytest.raises(ConfigError) as exc:
            cut_windows(rec, 1.0, hop, 50.0)
        assert names_arg(exc, "hop_s")
    assert len(cut_windows(rec, 1.0, 0.25, 50.0)) >= 40  # 12 s: about 44 windows


def test_classify_command_with_a_tiny_hop_fails_at_once(servo_model, walk, tmp_path, capsys):
    t, goal, actual = walk
    model_path = tmp_path / "m.json"
    servo_model.save(model_path)
    servos = [f"s{i}" for i in range(goal.shape[1])]
    rec = Recording(
        t=t, goal=goal, actual=actual, terrain="grass", location="g", meta={"servos": servos}
    )
    log = write_recording(rec, tmp_path / "walk.csv")
    t0 = time.perf_counter()
    status = cli.main(["classify", str(model_path), str(log), "--hop", "1e-300"])
    _, err = capsys.readouterr()
    assert status != 0 and time.perf_counter() - t0 < 30
    assert "hop" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_bench_windows_has_an_upper_limit(capsys):
    status = cli.main(["bench", "--windows", "99999999999999999999999"])
    _, err = capsys.readouterr()
    assert status == 2 and "--windows" in err and f"{MAX_BENCH_WINDOWS}" in err


# -- a two-sensor recording and a feature-set model ------------------------------------

SENSORS = {"imu": ["ax", "ay"], "pro": ["v"]}


def mc_recording(seconds: float = 12.0, t0: float = 0.0, seed: int = 0) -> MultiChannelRecording:
    """An IMU at 100 Hz and a second sensor at 50 Hz, offset by 3 ms."""
    rng = np.random.default_rng(seed)
    ta = np.arange(0, round(seconds * 100)) / 100
    tb = 0.003 + np.arange(0, round(seconds * 50) - 1) / 50
    a = np.column_stack(
        [
            np.sin(2 * np.pi * 1.3 * ta) + 0.1 * rng.standard_normal(ta.size),
            np.cos(2 * np.pi * 0.7 * ta) + 0.05 * rng.standard_normal(ta.size),
        ]
    )
    b = np.sin(2 * np.pi * 1.1 * tb)[:, None] + 0.05 * rng.standard_normal((tb.size, 1))
    return MultiChannelRecording(
        [Sensor("imu", t0 + ta, a, ["ax", "ay"]), Sensor("pro", t0 + tb, b, ["v"])]
    )


@pytest.fixture(scope="module")
def mc():
    rec = mc_recording()
    fs = FeatureSet(
        [PeriodStats(channels=["imu.*", "pro.*"]), Spectrum(channels=["imu.ax"], n_bins=4)],
        rate_hz=50.0,
    )
    seg = cut_windows(rec, 1.0, 0.5, 50.0)
    X, names = fs.transform(seg)
    y = np.arange(len(X)) % 2
    model = hexfeat.GaussianNaiveBayes.from_sklearn(
        GaussianNB().fit(X, y),
        feature_names=names,
        feature_set=fs,
        metadata={"window_s": "1.0", "hop_s": "0.5"},
    )
    return {"rec": rec, "model": model, "X": X, "seg": seg}


def chunks(rec: MultiChannelRecording, size: int) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Each sensor's samples in chunks of ``size``, interleaved by the last time."""
    out = []
    for s in rec.sensors:
        for i in range(0, s.t.size, size):
            out.append(
                (
                    float(s.t[min(i + size, s.t.size) - 1]),
                    s.name,
                    s.t[i : i + size],
                    s.data[i : i + size],
                )
            )
    out.sort(key=lambda m: m[0])
    return [(n, t, d) for _, n, t, d in out]


def feed(stream, msgs) -> list:
    res = []
    for name, t, d in msgs:
        res += stream.push(name, t, d)
    return res


def summary(results) -> list[tuple]:
    """Results as comparable tuples (features and decisions by their bits)."""
    out = []
    for r in results:
        f = None if r.features is None else r.features.tobytes()
        d = None if r.decision is None else r.decision.tobytes()
        out.append((r.index, r.n_windows, r.t_start, r.t_end, r.label, r.reason, f, d))
    return out


# -- 3. a wedged stream ----------------------------------------------------------------


def test_a_huge_reading_skips_only_the_windows_that_use_it(mc):
    rec, model, X = mc["rec"], mc["model"], mc["X"]
    imu, pro = rec.sensors
    bad = 520  # t = 5.2 s
    data = imu.data.copy()
    data[bad, 0] = 1e308
    hostile = MultiChannelRecording([Sensor("imu", imu.t, data, imu.channels), pro])
    stream = hexfeat.MultiChannelStreamingClassifier(model, SENSORS, keep_features=True)
    res = feed(stream, chunks(hostile, 7)) + stream.finish()
    assert [r.index for r in res] == list(range(len(X)))
    skipped = [r for r in res if r.skipped]
    assert 1 <= len(skipped) <= 3
    for r in skipped:
        assert r.reason == "overflow" and "imu" in r.message
        # a window depends on the samples from one before its span to two after it
        assert r.t_start - 0.03 <= imu.t[bad] <= r.t_start + 1.0 + 0.03
    kept = [r for r in res if not r.skipped]
    assert any(r.t_start > imu.t[bad] for r in kept)
    for r in kept:  # equal, bit for bit, to the offline windows of the clean recording
        np.testing.assert_array_equal(r.features, X[r.index])


def test_refused_chunks_leave_the_stream_as_it_was(mc, monkeypatch):
    rec, model = mc["rec"], mc["model"]
    msgs = chunks(rec, 9)
    head, tail = msgs[:40], msgs[40:]
    fresh = hexfeat.MultiChannelStreamingClassifier(model, SENSORS, keep_features=True)
    want = summary(feed(fresh, head) + feed(fresh, tail) + fresh.finish())
    stream = hexfeat.MultiChannelStreamingClassifier(model, SENSORS, keep_features=True)
    got = feed(stream, head)
    before = (stream.buffered_rows, stream.next_window_start, stream.duplicates)
    last = max(float(t[-1]) for name, t, _ in head if name == "imu")
    later = last + 0.01 + np.arange(3) / 100
    refused = [
        ("imu", later, np.array([[0.0, 1.0], [np.nan, 0.0], [0.0, 0.0]])),  # non-finite
        ("imu", np.array([last + 0.01, last]), np.zeros((2, 2))),  # out of order
        ("imu", later, np.zeros((3, 3))),  # shape
        (["imu"], later, np.zeros((3, 2))),  # not a sensor name
    ]
    for name, t, d in refused:
        with pytest.raises(HexfeatError):
            stream.push(name, t, d)
        assert (stream.buffered_rows, stream.next_window_start, stream.duplicates) == before
    # a failure while the chunk's windows are computed undoes the chunk too: the
    # windows are computed in the core, which tests it with a model failing after some
    # windows of a chunk (hexfeat-core streaming::channels::tests,
    # a_failure_after_some_windows_of_a_chunk_undoes_the_whole_chunk)
    got += feed(stream, tail) + stream.finish()
    assert summary(got) == want
    # the recording's arrays are untouched
    np.testing.assert_array_equal(rec.sensors[0].data, mc_recording().sensors[0].data)


# A failure after some windows of a chunk (with and without smoothing) undoes the whole
# chunk: the windows are computed in the core, which tests it with a failing model
# (hexfeat-core, streaming::channels::tests,
# a_failure_after_some_windows_of_a_chunk_undoes_the_whole_chunk).


def test_a_chunk_past_the_row_cap_is_refused_whole(mc):
    rec, model = mc["rec"], mc["model"]
    imu, pro = rec.sensors
    cap = 300
    stream = hexfeat.MultiChannelStreamingClassifier(
        model, SENSORS, max_rows=cap, keep_features=True
    )
    fresh = hexfeat.MultiChannelStreamingClassifier(
        model, SENSORS, max_rows=cap, keep_features=True
    )
    assert stream.max_rows == cap
    for s in (stream, fresh):
        s.push("pro", pro.t[:3], pro.data[:3])  # then pro falls silent
        assert s.push("imu", imu.t[:250], imu.data[:250]) == []
    with pytest.raises(ShapeError) as exc:
        stream.push("imu", imu.t[250:320], imu.data[250:320])  # 250 + 70 > 300
    msg = str(exc.value)
    assert "max_rows = 300" in msg and "'pro'" in msg and "nothing of this chunk" in msg
    assert stream.buffered_rows == {"imu": 250, "pro": 3}
    # after pro speaks again, the stream goes on as one that never saw the chunk
    rest = chunks(
        MultiChannelRecording(
            [
                Sensor("imu", imu.t[250:], imu.data[250:], imu.channels),
                Sensor("pro", pro.t[3:], pro.data[3:], pro.channels),
            ]
        ),
        20,
    )
    got = summary(feed(stream, rest) + stream.finish())
    want = summary(feed(fresh, rest) + fresh.finish())
    assert len(got) > 10 and got == want
    for bad in (0, 3, 2**24 + 1, 1.5, True, "10"):
        with pytest.raises(ConfigError) as exc:
            hexfeat.MultiChannelStreamingClassifier(model, SENSORS, max_rows=bad)
        assert names_arg(exc, "max_rows")


# -- 4. memory while a sensor is silent ------------------------------------------------


def test_a_silent_sensor_bounds_the_others_buffer_and_pushes_do_not_copy_it(mc):
    model = mc["model"]
    stream = hexfeat.MultiChannelStreamingClassifier(model, SENSORS, max_rows=50_000)
    assert hexfeat.MultiChannelStreamingClassifier(model, SENSORS).max_rows == DEFAULT_MAX_ROWS
    stream.push("pro", np.array([0.0, 0.02]), np.zeros((2, 1)))
    stream.push("imu", np.arange(40_000) / 1000, np.zeros((40_000, 2)))
    capacity, reallocations = stream.capacity_rows["imu"], 0
    for i in range(2000):
        stream.push("imu", np.array([40.0 + i / 1000]), np.zeros((1, 2)))
        if stream.capacity_rows["imu"] != capacity:
            capacity, reallocations = stream.capacity_rows["imu"], reallocations + 1
    # pushes append in place: the buffer is reallocated only when it doubles
    assert reallocations <= 1
    assert stream.buffered_rows["imu"] == 42_000
    with pytest.raises(ShapeError) as exc:
        stream.push("imu", 43.0 + np.arange(9000) / 1000, np.zeros((9000, 2)))
    assert "'pro'" in str(exc.value)
    assert stream.buffered_rows["imu"] == 42_000


# -- 5. Unix-epoch timestamps ---------------------------------------------------------

#: A Unix time whose offsets on a 2**-20 s lattice are exact (1.7e9 < 2**31).
EPOCH = 1.7e9 + 0.123046875


def lattice(t: np.ndarray) -> np.ndarray:
    """``t`` on a 2**-20 s lattice: ``EPOCH + t`` is exact, so ``(EPOCH + t) - EPOCH``
    gives back ``t`` and the two recordings hold the same float times shifted."""
    return np.round(np.asarray(t) * 2**20) / 2**20


def rel_diff(a: np.ndarray, b: np.ndarray) -> float:
    """The issue's measure: max |a - b| / max(|b|, 1)."""
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1.0)))


@pytest.mark.parametrize("per_servo", [False, True])
def test_epoch_servo_features_equal_those_of_the_times_shifted_to_zero(servo_model, per_servo):
    t, goal, actual = synthetic.servo_log(30.0, seed=11, lag_s=0.04, load_ticks=6.0)
    if per_servo:
        t = t[:, None] + 0.0013 * np.arange(goal.shape[1])[None, :]
    t = lattice(t - t.min())
    assert t.min() == 0.0 and np.array_equal((EPOCH + t) - EPOCH, t)
    cfg = servo_model.config
    X0, s0 = hexfeat.recording_features(t, goal, actual, cfg, on_phase_error="skip")
    X1, s1 = hexfeat.recording_features(EPOCH + t, goal, actual, cfg, on_phase_error="skip")
    assert X0.shape == X1.shape and len(s0) >= 20
    np.testing.assert_allclose(s1 - EPOCH, s0, atol=2.4e-7)  # Unix time's resolution
    # before: up to 4e-5 (the window start t_first + m hop rounded near 1.7e9 s)
    assert rel_diff(X1, X0) <= 1e-9
    # shifted by whole seconds the features are the same bits
    X2, _ = hexfeat.recording_features(
        t + 1_700_000_000.0, goal, actual, cfg, on_phase_error="skip"
    )
    assert np.array_equal(X2, X0)
    # the stream computes the offline windows at the epoch, bit for bit
    stream = hexfeat.StreamingClassifier(servo_model, keep_features=True)
    res = stream.push(EPOCH + t, goal, actual) + stream.finish()
    F = np.array([r.features for r in res if not r.skipped])
    assert np.array_equal(F, X1)


def test_epoch_multichannel_features_equal_those_of_the_times_shifted_to_zero(mc):
    rec = mc["rec"]
    fs = mc["model"].feature_set
    near = MultiChannelRecording(
        [Sensor(s.name, lattice(s.t), s.data, s.channels) for s in rec.sensors]
    )
    far = MultiChannelRecording(
        [Sensor(s.name, EPOCH + lattice(s.t), s.data, s.channels) for s in rec.sensors]
    )
    for s in far.sensors:
        assert np.array_equal(
            s.t - EPOCH, near.sensors[[x.name for x in far.sensors].index(s.name)].t
        )
    seg0, seg1 = (
        cut_windows(near, 1.0, 0.5, 50.0),
        cut_windows(far, 1.0, 0.5, 50.0),
    )
    assert len(seg0) == len(seg1) >= 20
    np.testing.assert_array_equal(seg1.starts, seg0.starts)
    np.testing.assert_allclose(seg1.start_times - EPOCH, seg0.start_times, atol=2.4e-7)
    X0, _ = fs.transform(seg0)
    X1, _ = fs.transform(seg1)
    assert rel_diff(seg1.x, seg0.x) <= 1e-9  # the resampled channels
    assert rel_diff(X1, X0) <= 1e-9
    # the stream gives the offline windows of the epoch recording, bit for bit
    stream = hexfeat.MultiChannelStreamingClassifier(mc["model"], SENSORS, keep_features=True)
    res = feed(stream, chunks(far, 13)) + stream.finish()
    assert [r.index for r in res] == list(range(len(seg1)))
    np.testing.assert_array_equal(np.array([r.features for r in res]), X1)
    np.testing.assert_array_equal([r.t_start for r in res], seg1.start_times)


# -- 6. other raw errors ---------------------------------------------------------------


def test_level_body_batch_height_none():
    feet = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])
    for h in (None, "0.1", True):
        with pytest.raises(ShapeError) as exc:
            hexfeat.level_body_batch(feet, h)
        assert names_arg(exc, "height_m") and repr(h) in str(exc.value)
    one = hexfeat.level_body(feet[0], 0.2)
    np.testing.assert_array_equal(hexfeat.level_body_batch(feet, 0.2).feet[0], one.feet)


def test_recording_of_text_is_a_shape_error():
    for field, kw in (
        ("t", {"t": ["a"], "goal": [[1.0]], "actual": [[1.0]]}),
        ("goal", {"t": [0.0], "goal": [["x"]], "actual": [[1.0]]}),
        ("actual", {"t": [0.0], "goal": [[1.0]], "actual": [[object()]]}),
    ):
        with pytest.raises(ShapeError) as exc:
            Recording(**kw, terrain="grass", location="g")
        assert names_arg(exc, field) and isinstance(exc.value, ValueError)


def test_multichannel_push_with_a_list_as_sensor(mc):
    stream = hexfeat.MultiChannelStreamingClassifier(mc["model"], SENSORS)
    with pytest.raises(InputError) as exc:
        stream.push(["imu"], np.zeros(1), np.zeros((1, 2)))
    assert names_arg(exc, "sensor") and "['imu']" in str(exc.value)


def feature_set_dict() -> dict:
    fs = FeatureSet(
        [
            PeriodStats(channels=["a.*"]),
            PhaseBins(channels=["a.x"], reference="a.x", n_bins=4, gait_period_s=1.0),
        ],
        rate_hz=50.0,
    )
    return fs.to_dict()


@pytest.mark.parametrize("kind", [[], {}, None, 3, "Nope"])
def test_feature_set_from_dict_with_a_bad_kind(kind):
    d = feature_set_dict()
    d["extractors"][1]["kind"] = kind
    with pytest.raises(ModelFormatError) as exc:
        FeatureSet.from_dict(d)
    assert "extractors[1]" in str(exc.value) and repr(kind) in str(exc.value)


@pytest.mark.parametrize("n_bins", [2**64, MAX_BINS + 1, 0])
def test_feature_set_from_dict_with_a_bin_count_out_of_range(n_bins):
    d = feature_set_dict()
    d["extractors"][1]["n_bins"] = n_bins
    with pytest.raises(ModelFormatError) as exc:
        FeatureSet.from_dict(d)
    assert names_arg(exc, "n_bins") and str(n_bins) in str(exc.value)
    d["extractors"][1]["n_bins"] = MAX_BINS
    assert FeatureSet.from_dict(d).extractors[1].n_bins == MAX_BINS


def test_the_bounds_named_in_the_docs_are_the_cores():
    assert _native.MAX_WINDOWS == 50_000_000
    assert _native.MAX_BUFFERED_ROWS == 2**24
    assert Path(hexfeat.__file__).parent.joinpath("_native.pyi").is_file()
