"""The stream's post-processing stage (probabilities, the unknown rule, the Bayes
filter) equals the offline path bit for bit on the same windows, in any chunking.

References: the model's offline ``predict_proba`` / ``novelty_score`` on
``recording_features`` / ``FeatureSet.transform`` of the whole recording, and
``hexfeat.evaluation.fusion.bayes_filter`` (Python floats and ``math.pow``) on them;
the novelty score also against a NumPy formula of the Gaussian log likelihood.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

import hexfeat
from hexfeat import synthetic
from hexfeat.errors import ConfigError, ModelError
from hexfeat.evaluation.borealtc import borealtc_windows, read_borealtc
from hexfeat.evaluation.fusion import bayes_filter
from hexfeat.features.channels import cut_windows
from hexfeat.models.exported import paper_svm

BOREAL = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


@pytest.fixture(scope="module")
def servo():
    logs, labels = synthetic.terrain_like_logs(n_per_class=2, seconds=25.0, seed=3)
    X, y, groups = hexfeat.windows_dataset(logs, labels)
    est = make_pipeline(StandardScaler(), LogisticRegression(C=0.1, max_iter=2000)).fit(X, y)
    lr = hexfeat.LogisticClassifier.from_sklearn(est, feature_set=hexfeat.FeatureConfig())
    lr = hexfeat.with_novelty(lr, X, y, groups)
    walk = synthetic.servo_log(40.0, seed=11, lag_s=0.04, load_ticks=6.0, noise_ticks=1.5)
    return lr, walk


def replay(stream, t, goal, actual, sizes):
    out, i, k = [], 0, 0
    while i < len(goal):
        n = sizes[k % len(sizes)]
        k += 1
        out += stream.push(t[i : i + n], goal[i : i + n], actual[i : i + n])
        i += n
    return out + stream.finish()


@settings(
    max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    sizes=st.lists(st.integers(1, 90), min_size=1, max_size=6),
    switch=st.sampled_from([0.0, 0.05, 0.3, 1.0]),
    temperature=st.sampled_from([1.0, 0.5, 2.0, 3.7]),
)
def test_servo_stream_fuses_as_offline(servo, sizes, switch, temperature):
    model, (t, goal, actual) = servo
    hop = 0.9
    stream = hexfeat.StreamingClassifier(model, hop=hop, fusion=(switch, temperature))
    got = [r for r in replay(stream, t, goal, actual, sizes) if not r.skipped]
    X, _ = hexfeat.recording_features(t, goal, actual, model.config, hop, on_phase_error="skip")
    assert len(got) == len(X) > 5
    assert all(r.features is None for r in got)  # the stage's features are not handed out
    P = model.predict_proba(X)
    fused = bayes_filter(P, np.zeros(len(X)), np.arange(len(X)), switch, temperature)
    assert np.array_equal(bits(np.array([r.proba for r in got])), bits(fused))
    nov = model.novelty_score(X)
    assert np.array_equal(bits([r.novelty for r in got]), bits(nov))
    thr = model.novelty_threshold
    assert [r.unknown for r in got] == (nov > thr).tolist()
    want = np.where(nov > thr, hexfeat.streaming.servo.UNKNOWN, model.classes_[fused.argmax(1)])
    assert [r.label for r in got] == want.tolist()
    # reset starts the filter again from the uniform prior
    stream.reset()
    again = [r for r in replay(stream, t, goal, actual, [500]) if not r.skipped]
    assert np.array_equal(bits(np.array([r.proba for r in again])), bits(fused))


def test_servo_stream_without_fusion_reports_proba_and_unknown(servo):
    model, (t, goal, actual) = servo
    stream = hexfeat.StreamingClassifier(model, hop=0.9, keep_features=True)
    got = [r for r in replay(stream, t, goal, actual, [37]) if not r.skipped]
    X = np.array([r.features for r in got])
    assert np.array_equal(bits(np.array([r.proba for r in got])), bits(model.predict_proba(X)))
    assert [r.window_label for r in got] == model.predict(X).tolist()
    off = hexfeat.StreamingClassifier(model, hop=0.9, unknown=False)
    assert not any(r.unknown or r.novelty is not None for r in replay(off, t, goal, actual, [50]))


def test_novelty_score_against_numpy(servo):
    model, (t, goal, actual) = servo
    X, _ = hexfeat.recording_features(t, goal, actual, model.config, 0.9, on_phase_error="skip")
    import json

    nov = json.loads(model.to_json())["model"]["novelty"]
    Z = (X - np.array(nov["mean"])) / np.array(nov["scale"])
    th, var, prior = (np.array(nov[k]) for k in ("theta", "var", "class_prior"))
    jll = np.log(prior)[None, :] - 0.5 * np.sum(np.log(2 * np.pi * var), axis=1)[None, :]
    jll = jll - 0.5 * (((Z[:, None, :] - th[None]) ** 2) / var[None]).sum(axis=2)
    np.testing.assert_allclose(model.novelty_score(X), -jll.max(axis=1), rtol=1e-12)


def test_stream_refusals(servo):
    model, _ = servo
    with pytest.raises(ConfigError, match="fusion"):
        hexfeat.StreamingClassifier(model, smoothing=3, fusion=0.1)
    with pytest.raises(ConfigError, match="switch_prob"):
        hexfeat.StreamingClassifier(model, fusion=1.5)
    with pytest.raises(ConfigError, match="fusion"):
        hexfeat.StreamingClassifier(model, fusion="often")
    plain = hexfeat.train(*synthetic.terrain_like_logs(n_per_class=1, seconds=25.0, seed=3))
    with pytest.raises(ModelError, match="fusion"):
        hexfeat.StreamingClassifier(plain, fusion=0.1)
    with pytest.raises(ModelError, match="unknown"):
        hexfeat.StreamingClassifier(plain, unknown=True)


@pytest.fixture(scope="module")
def boreal():
    runs = read_borealtc(BOREAL)
    w = borealtc_windows(runs)
    fs = hexfeat.FeatureSet.from_dict(w.feature_set)
    meta = {"window_s": repr(w.window_s), "hop_s": repr(w.hop_s)}
    svm = hexfeat.calibrate(
        paper_svm(), w.X, w.y, w.groups, feature_names=w.names, feature_set=fs, metadata=meta
    )
    svm = hexfeat.with_novelty(svm, w.X, w.y, w.groups)
    return runs, svm, w


@settings(
    max_examples=4, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(seed=st.integers(0, 2**16), most=st.sampled_from([1, 7, 60, 400]))
def test_multichannel_stream_fuses_as_offline(boreal, seed, most):
    runs, model, w = boreal
    rec = runs[0].recording
    sensors = {s.name: list(s.channels) for s in rec.sensors}
    stream = hexfeat.StreamingClassifier(model, sensors=sensors, fusion=(0.05, 1.5))
    rng = np.random.default_rng(seed)
    res = []
    msgs = []  # each sensor in chunks of 1..most, interleaved by time
    for s in rec.sensors:
        i = 0
        while i < s.t.size:
            k = int(rng.integers(1, most + 1))
            msgs.append(
                (float(s.t[min(i + k, s.t.size) - 1]), s.name, s.t[i : i + k], s.data[i : i + k])
            )
            i += k
    msgs.sort(key=lambda m: m[0])
    for _, name, t, d in msgs:
        res += stream.push(name, t, d)
    res += stream.finish()
    seg = cut_windows(rec, w.window_s, w.hop_s, model.feature_set.rate_hz)
    X = model.features(seg)
    got = [r for r in res if not r.skipped]
    assert len(got) == len(X)
    P = model.predict_proba(X)
    fused = bayes_filter(P, np.zeros(len(X)), np.arange(len(X)), 0.05, 1.5)
    assert np.array_equal(bits(np.array([r.proba for r in got])), bits(fused))
    assert np.array_equal(bits([r.novelty for r in got]), bits(model.novelty_score(X)))


def test_classify_command_reports_unknown_and_fuses(boreal, tmp_path, capsys):
    """A run whose IMU reads 50x the training scale is unknown in `hexfeat classify`,
    window by window as the model's offline novelty score says; --fuse fuses."""
    import pandas as pd

    from hexfeat import cli

    _, model, _ = boreal
    path = tmp_path / "bor.json"
    model.save(path)
    imu = pd.read_csv(BOREAL / "SNOW" / "imu_04.csv")
    cols = [c for c in imu.columns if c.lower() not in ("time", "t", "timestamp", "ros_time")]
    imu[cols[-3:]] = imu[cols[-3:]] * 50.0
    imu.to_csv(tmp_path / "imu_04.csv", index=False)
    logs = [f"imu={tmp_path / 'imu_04.csv'}", "pro=" + str(BOREAL / "SNOW" / "pro_04.csv")]
    out = tmp_path / "r.json"
    assert cli.main(["classify", str(path), *logs, "--out", str(out), "--quiet"]) == 0
    assert "unknown terrain" in capsys.readouterr().out
    got = json.loads(out.read_text())["windows"]
    assert all(r["unknown"] and r["label"] == "unknown" for r in got if not r["skipped"])
    assert (
        cli.main(
            [
                "classify",
                str(path),
                *logs,
                "--out",
                str(out),
                "--quiet",
                "--no-unknown",
                "--fuse",
                "0.1",
            ]
        )
        == 0
    )
    got = json.loads(out.read_text())["windows"]
    assert not any(r["unknown"] for r in got)
    assert all(abs(sum(r["proba"]) - 1.0) < 1e-12 for r in got if not r["skipped"])


def test_a_top_label_map_with_novelty_streams_as_offline(boreal):
    """The map takes each window's novelty score: the stream keeps the features for it
    even when neither the user nor the unknown rule asks for them."""
    from sklearn.naive_bayes import GaussianNB

    runs, _, w = boreal
    fs = hexfeat.FeatureSet.from_dict(w.feature_set)
    meta = {"window_s": repr(w.window_s), "hop_s": repr(w.hop_s)}
    model = hexfeat.calibrate(
        GaussianNB(),
        w.X,
        w.y,
        w.groups,
        method="top_label_novelty",
        n_splits=10,
        feature_names=w.names,
        feature_set=fs,
        metadata=meta,
    )
    rec = runs[3].recording
    sensors = {s.name: list(s.channels) for s in rec.sensors}
    stream = hexfeat.StreamingClassifier(model, sensors=sensors)
    res = []
    for s in rec.sensors:
        res += stream.push(s.name, s.t, s.data)
    res += stream.finish()
    X = model.features(cut_windows(rec, w.window_s, w.hop_s, model.feature_set.rate_hz))
    got = [r for r in res if not r.skipped]
    assert len(got) == len(X)
    assert np.array_equal(bits(np.array([r.proba for r in got])), bits(model.predict_proba(X)))
    assert all(r.features is None for r in got)
