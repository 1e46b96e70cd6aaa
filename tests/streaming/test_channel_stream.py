"""MultiChannelStreamingClassifier: equal to cut_windows + FeatureSet + the model, bit for
bit, on the real BorealTC-mini runs and on simulated quadruped runs with sensors at
different rates; its outcomes for bad input, gaps, smoothing and memory."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sklearn.naive_bayes import GaussianNB
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

import hexfeat
from hexfeat.evaluation.borealtc import borealtc_windows, export_shipped_model, read_borealtc
from hexfeat.features.channels import MultiChannelRecording, Sensor, cut_windows
from hexfeat.features.featureset import FeatureSet, PeriodStats, PhaseBins, Spectrum
from hexfeat.models.extras import model_scores
from hexfeat.sim import puppy as P

BOREAL = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"


def messages(rec: MultiChannelRecording, rng: np.random.Generator, most: int) -> list:
    """Each sensor's samples in chunks of 1..most, interleaved by time as a bus delivers."""
    out = []
    for s in rec.sensors:
        i = 0
        while i < s.t.size:
            k = int(rng.integers(1, most + 1))
            out.append(
                (float(s.t[min(i + k, s.t.size) - 1]), s.name, s.t[i : i + k], s.data[i : i + k])
            )
            i += k
    out.sort(key=lambda m: m[0])
    return out


def stream_all(stream, msgs) -> list:
    res = []
    for _, name, t, d in msgs:
        res += stream.push(name, t, d)
    return res + stream.finish()


def sensors_of(rec: MultiChannelRecording) -> dict[str, list[str]]:
    return {s.name: list(s.channels) for s in rec.sensors}


def assert_equal_offline(model, res, seg) -> None:
    X = model.features(seg)
    assert [r.index for r in res] == list(range(len(seg)))
    assert not any(r.skipped for r in res)
    np.testing.assert_array_equal([r.t_start for r in res], seg.start_times)
    np.testing.assert_array_equal(np.array([r.features for r in res]), X)
    assert [r.window_label for r in res] == list(model.predict(X))
    for i, r in enumerate(res):
        one = X[i : i + 1]
        # the stream's scores: the decisions, or the model's own probabilities (before
        # any calibration map the file carries)
        ref = (
            model.decision_function(one)
            if hasattr(model, "decision_function")
            else model_scores(model, one)
        )
        np.testing.assert_array_equal(r.decision, ref[0])


# -- real recordings: BorealTC-mini -----------------------------------------------------


@pytest.fixture(scope="module")
def boreal():
    runs = read_borealtc(BOREAL)
    return runs, export_shipped_model(borealtc_windows(runs))


def test_borealtc_runs_stream_as_offline(boreal, tmp_path):
    runs, model = boreal
    model.save(tmp_path / "m.json")
    loaded = hexfeat.load_model(tmp_path / "m.json")  # window_s, hop_s from its metadata
    rng = np.random.default_rng(7)
    for run in runs:
        rec = run.recording
        stream = hexfeat.MultiChannelStreamingClassifier(
            loaded, sensors_of(rec), keep_features=True
        )
        assert stream.window_s == 1.7 and stream.hop == 1.7 and stream.rate_hz == 100.0
        res = stream_all(stream, messages(rec, rng, 40))
        assert_equal_offline(loaded, res, cut_windows(rec, 1.7, 1.7, 100.0))
        # memory: about one window of each sensor, not the run
        assert stream.buffered_rows["imu"] <= 200


def test_borealtc_overlapping_windows_one_sample_at_a_time(boreal):
    runs, model = boreal
    rec = runs[0].recording
    stream = hexfeat.MultiChannelStreamingClassifier(
        model, sensors_of(rec), 1.7, 0.45, keep_features=True
    )
    res = stream_all(stream, messages(rec, np.random.default_rng(1), 1))
    assert_equal_offline(model, res, cut_windows(rec, 1.7, 0.45, 100.0))


# -- simulated: three sensors at different rates, three extractors ---------------------


def sim_recording(ground: str, run: int) -> MultiChannelRecording:
    """A simulated quadruped run with its IMU at 50 Hz, knee encoders at 25 Hz (every
    other sample) and pressure at ~16.7 Hz (every third)."""
    r = P.simulate_puppy_run(ground, run, seed=11, seconds=8.0)
    return MultiChannelRecording(
        [
            Sensor(
                "imu",
                r.t,
                np.hstack([r.data["acc"], r.data["gyro"]]),
                ["ax", "ay", "az", "wx", "wy", "wz"],
            ),
            Sensor("knee", r.t[::2], r.data["knee"][::2], list(P.LEGS)),
            Sensor("pressure", r.t[::3], r.data["pressure"][::3], list(P.LEGS)),
        ]
    )


FS = {"window_s": 1.0, "hop_s": 0.5}


@pytest.fixture(scope="module")
def sim():
    recs = {(g, k): sim_recording(g, k) for g in ("foil", "rubber") for k in range(2)}
    fs = FeatureSet(
        [
            PeriodStats(channels=["imu.a*", "pressure.*"]),
            PhaseBins(channels=["knee.*"], reference="knee.FL", n_bins=4, gait_period_s=1.0),
            Spectrum(channels=["imu.w*"], n_bins=8),
        ],
        rate_hz=50.0,
    )
    segs = [cut_windows(r, FS["window_s"], FS["hop_s"], 50.0) for r in recs.values()]
    X, names = fs.transform(segs)
    y = np.concatenate([[g] * len(s) for (g, _), s in zip(recs, segs, strict=True)])
    meta = {"window_s": "1.0", "hop_s": "0.5"}
    nb = hexfeat.GaussianNaiveBayes.from_sklearn(
        GaussianNB().fit(X, y), feature_names=names, feature_set=fs, metadata=meta
    )
    scaler = StandardScaler().fit(X)
    lin = hexfeat.LinearOvoSvm.from_sklearn(
        SVC(kernel="linear").fit(scaler.transform(X), y),
        scaler,
        feature_names=names,
        feature_set=fs,
        metadata=meta,
    )
    return recs, nb, lin, X, y, names, fs


@settings(
    max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(seed=st.integers(0, 2**32 - 1), most=st.sampled_from([1, 3, 17, 200]))
def test_simulated_runs_stream_as_offline_in_random_chunks(sim, seed, most):
    recs, nb, lin = sim[:3]
    rec = recs[("rubber", 1)]
    seg = cut_windows(rec, 1.0, 0.5, 50.0)
    for model in (nb, lin):
        stream = hexfeat.MultiChannelStreamingClassifier(model, sensors_of(rec), keep_features=True)
        res = stream_all(stream, messages(rec, np.random.default_rng(seed), most))
        assert_equal_offline(model, res, seg)


def test_results_come_as_soon_as_the_samples_allow(sim):
    recs, nb, _ = sim[:3]
    rec = recs[("foil", 0)]
    stream = hexfeat.MultiChannelStreamingClassifier(nb, sensors_of(rec))
    seen = []
    for t_last, name, t, d in messages(rec, np.random.default_rng(3), 5):
        for r in stream.push(name, t, d):
            seen.append((r.t_start, t_last))
    # a window is emitted before the recording ends and never before it has ended
    assert seen and all(t_last >= ts + 1.0 - 0.02 for ts, t_last in seen)
    assert max(t for _, t in seen) < rec.span[1]


# -- outcomes ---------------------------------------------------------------------------


def test_gap_skips_the_windows_over_it(sim):
    recs, nb, _ = sim[:3]
    rec = recs[("foil", 1)]
    imu = rec.sensors[0]
    cut = (imu.t > 3.0) & (imu.t < 4.6)  # 1.6 s without IMU samples
    gapped = MultiChannelRecording(
        [Sensor("imu", imu.t[~cut], imu.data[~cut], imu.channels), *rec.sensors[1:]]
    )
    stream = hexfeat.MultiChannelStreamingClassifier(
        nb, sensors_of(rec), max_gap=0.5, keep_features=True
    )
    res = stream_all(stream, messages(gapped, np.random.default_rng(0), 7))
    seg = cut_windows(gapped, 1.0, 0.5, 50.0)
    X = nb.features(seg)
    gaps = [r for r in res if r.skipped]
    assert all(r.reason == "gap" and "imu" in r.message for r in gaps)
    starts = seg.start_times
    # the windows whose knots lo - 1 ..= hi + 2 of the IMU hold the hole (the gap
    # rule, docs/architecture.md): lo, hi the intervals of the first and last grid point
    t = gapped.sensors[0].t
    k = int(np.searchsorted(t, 3.0, side="right")) - 1  # t[k] <= 3.0, t[k + 1] >= 4.6
    interval = lambda q: int(np.searchsorted(t, q, side="right")) - 1  # noqa: E731
    over = [
        i
        for i in range(len(seg))
        if interval(starts[i]) - 1 <= k and k + 1 <= interval(starts[i] + 49 / 50) + 2
    ]
    skipped = [i for r in gaps for i in range(r.index, r.index + r.n_windows)]
    assert skipped == over
    # the window ending one sample before the hole waits for the samples up to t[k + 1]
    # only: its own result; the next ones wait for t[k + 2]: one result for all the
    # windows starting before it
    assert [r.n_windows for r in gaps] == [1, len(over) - 1]
    assert starts[over[-1]] < t[k + 2] <= starts[over[-1] + 1]
    for r in res:
        if not r.skipped:
            np.testing.assert_array_equal(r.features, X[r.index])


def test_smoothing_majority_and_sum_by_hand(sim):
    recs, _, lin = sim[:3]
    rec = recs[("rubber", 0)]
    msgs = messages(rec, np.random.default_rng(5), 9)
    plain = stream_all(hexfeat.MultiChannelStreamingClassifier(lin, sensors_of(rec)), msgs)
    own = [r.window_label for r in plain]
    maj = stream_all(
        hexfeat.MultiChannelStreamingClassifier(lin, sensors_of(rec), smoothing=3), msgs
    )
    for i, r in enumerate(maj):
        last = own[max(0, i - 2) : i + 1]
        best = max(last.count(c) for c in last)
        assert r.label == next(c for c in reversed(last) if last.count(c) == best)
    one = stream_all(
        hexfeat.MultiChannelStreamingClassifier(lin, sensors_of(rec), smoothing=("sum", 1)), msgs
    )
    assert [r.label for r in one] == own
    summed = stream_all(
        hexfeat.MultiChannelStreamingClassifier(lin, sensors_of(rec), smoothing=("sum", 4)), msgs
    )
    classes = list(lin.classes_)
    for i, r in enumerate(summed):
        d = np.sum([q.decision for q in plain[max(0, i - 3) : i + 1]], axis=0)
        # two classes: scikit-learn's sign rule on the summed decision value
        assert r.label == classes[int(d[0] >= 0.0)]


def test_bad_input_raises_and_keeps_nothing(sim):
    recs, nb, _ = sim[:3]
    rec = recs[("foil", 0)]
    stream = hexfeat.MultiChannelStreamingClassifier(nb, sensors_of(rec))
    imu = rec.sensors[0]
    t = imu.t[:10].copy()
    d = imu.data[:10].copy()
    t_before, d_before = t.copy(), d.copy()
    assert stream.push("imu", t, d) == []
    np.testing.assert_array_equal(t, t_before)
    np.testing.assert_array_equal(d, d_before)
    with pytest.raises(hexfeat.InputError, match="unknown sensor 'lidar'"):
        stream.push("lidar", t, d)
    with pytest.raises(hexfeat.ShapeError, match=r"data: expected shape \(2, 6\)"):
        stream.push("imu", imu.t[10:12], imu.data[10:12, :4])
    bad = imu.data[10:12].copy()
    bad[1, 3] = np.nan
    with pytest.raises(hexfeat.NonFiniteError, match=r"data\[1, 3\]: imu.wx is nan"):
        stream.push("imu", imu.t[10:12], bad)
    with pytest.raises(hexfeat.NonFiniteError, match=r"t\[0\]"):
        stream.push("imu", [np.inf], imu.data[10:11])
    with pytest.raises(hexfeat.TimestampError, match="time order"):
        stream.push("imu", imu.t[5:7], imu.data[5:7])
    with pytest.raises(hexfeat.TimestampError, match=r"t\[1\]: .* time order"):
        stream.push("imu", imu.t[[11, 10]], imu.data[[11, 10]])
    other = imu.data[9:10] + 1.0
    with pytest.raises(hexfeat.TimestampError, match="time order"):
        stream.push("imu", imu.t[9:10], other)
    assert stream.buffered_rows["imu"] == 10
    # an exact duplicate of the last row is dropped and counted
    assert stream.push("imu", imu.t[9:11], imu.data[9:11]) == []
    assert stream.duplicates == 1 and stream.buffered_rows["imu"] == 11
    stream.finish()
    with pytest.raises(hexfeat.InputError, match="reset"):
        stream.push("imu", imu.t[11:12], imu.data[11:12])
    stream.reset()
    assert stream.buffered_rows == {"imu": 0, "knee": 0, "pressure": 0}


def test_constructor_errors(sim):
    recs, nb, _ = sim[:3]
    sensors = sensors_of(recs[("foil", 0)])
    with pytest.raises(hexfeat.FeatureMismatchError, match="sensors: these channels"):
        hexfeat.MultiChannelStreamingClassifier(nb, {**sensors, "imu": ["ax", "ay", "az"]})
    with pytest.raises(hexfeat.InputError, match="sensors: expected a mapping"):
        hexfeat.MultiChannelStreamingClassifier(nb, [("imu", ["ax"])])
    with pytest.raises(hexfeat.ConfigError, match="hop_s"):
        hexfeat.MultiChannelStreamingClassifier(nb, sensors, 1.0, -1.0)
    with pytest.raises(hexfeat.ConfigError, match="smoothing"):
        hexfeat.MultiChannelStreamingClassifier(nb, sensors, smoothing=("mean", 3))
    X, y, names, fs = sim[3:]
    no_meta = hexfeat.GaussianNaiveBayes.from_sklearn(
        GaussianNB().fit(X, y), feature_names=names, feature_set=fs
    )
    with pytest.raises(hexfeat.ConfigError, match="window_s: the model's metadata has no"):
        hexfeat.MultiChannelStreamingClassifier(no_meta, sensors)
    # with the window given, the same model streams
    assert hexfeat.MultiChannelStreamingClassifier(no_meta, sensors, 1.0, 0.5).hop == 0.5
    rng = np.random.default_rng(0)
    servo = hexfeat.LinearOvoSvm.from_sklearn(
        SVC(kernel="linear").fit(rng.normal(size=(8, 660)), [0, 1] * 4),
        config=hexfeat.FeatureConfig(),
    )
    with pytest.raises(hexfeat.ModelError, match="carrying a FeatureSet"):
        hexfeat.MultiChannelStreamingClassifier(servo, sensors)
    with pytest.raises(hexfeat.ModelError, match="carrying a FeatureSet"):
        hexfeat.MultiChannelStreamingClassifier(object(), sensors)
    # and the servo stream points a feature-set model to this one
    with pytest.raises(hexfeat.ModelError, match="MultiChannelStreamingClassifier"):
        hexfeat.StreamingClassifier(no_meta)


# -- hexfeat classify with a feature-set model -----------------------------------------


def test_classify_command_streams_sensor_csvs(boreal, tmp_path, capsys):
    from hexfeat import cli

    runs, model = boreal
    path = tmp_path / "bor.json"
    model.save(path)
    run = next(r for r in runs if r.group == "SNOW/04")
    logs = [f"{s}=" + str(BOREAL / "SNOW" / f"{s}_04.csv") for s in ("imu", "pro")]
    out = tmp_path / "r.json"
    assert cli.main(["classify", str(path), *logs, "--chunk", "7", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "windows classified" in text
    got = json.loads(out.read_text())
    seg = cut_windows(run.recording, 1.7, 1.7, 100.0)
    assert [w["window_label"] for w in got["windows"]] == list(model.predict_features(seg))
    assert got["summary"]["windows_classified"] == len(seg)
    # a servo-style LOG for a feature-set model is refused with the form it needs
    assert cli.main(["classify", str(path), logs[0].split("=", 1)[1]]) != 0
    assert "NAME=FILE.csv" in capsys.readouterr().err


def test_sensors_starting_and_ending_at_other_times(sim):
    """The grid starts at the latest first sample and ends at the earliest last one, as
    offline; samples before t0 are kept only until every sensor has started."""
    recs, nb, lin = sim[:3]
    rec = recs[("rubber", 0)]
    imu, knee, pres = rec.sensors
    late = pres.t > 1.3
    early = knee.t < 6.9
    shifted = MultiChannelRecording(
        [
            imu,
            Sensor("knee", knee.t[early], knee.data[early], knee.channels),
            Sensor("pressure", pres.t[late], pres.data[late], pres.channels),
        ]
    )
    seg = cut_windows(shifted, 1.0, 0.5, 50.0)
    assert seg.start_times[0] > 1.3
    for model in (nb, lin):
        stream = hexfeat.MultiChannelStreamingClassifier(model, sensors_of(rec), keep_features=True)
        res = stream_all(stream, messages(shifted, np.random.default_rng(9), 11))
        assert_equal_offline(model, res, seg)
        stream.reset()
        again = stream_all(stream, messages(shifted, np.random.default_rng(10), 3))
        assert_equal_offline(model, again, seg)
