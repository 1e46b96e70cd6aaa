"""A servo log through the multi-channel engine: a model over a ServoError feature set
streams as sensors ``goal`` and ``actual`` by the window rule, in random chunk sizes,
bit for bit the offline path (``FeatureSet.transform_recording``) and the servo stream
(``hexfeat.StreamingClassifier`` over the same classifier with the servo config)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sklearn.naive_bayes import GaussianNB

import hexfeat
from hexfeat.features.channels import servo_recording
from hexfeat.features.featureset import FeatureSet, ServoError
from hexfeat.synthetic import servo_log

HOP = 0.45


@pytest.fixture(scope="module")
def models():
    t, g, a = servo_log(30.0, rate_hz=20.0, seed=7)
    t = t + 0.3
    cfg = hexfeat.FeatureConfig(fs=20.0)
    fs = FeatureSet([ServoError()], rate_hz=20.0)
    rec = servo_recording(t, g, a)
    X, starts = fs.transform_recording(rec, hop_s=HOP)
    y = np.arange(len(X)) % 3
    nb = GaussianNB().fit(X, y)
    meta = {"window_s": repr(cfg.window_s), "hop_s": repr(HOP)}
    assert fs.names is not None
    unified = hexfeat.GaussianNaiveBayes.from_sklearn(
        nb, feature_names=fs.names, feature_set=fs, metadata=meta
    )
    servo = hexfeat.GaussianNaiveBayes.from_sklearn(
        nb, feature_names=cfg.feature_names(), feature_set=cfg
    )
    return (t, g, a), rec, unified, servo, X, starts


def _replay_sensors(stream, t, g, a, sizes):
    """goal and actual as two sensors, each in chunks of the sizes drawn (cycled),
    interleaved by the time of each chunk's last sample."""
    msgs = []
    for name, d in (("goal", g), ("actual", a)):
        i = j = 0
        while i < t.size:
            k = sizes[(j + (name == "actual")) % len(sizes)]
            j += 1
            msgs.append((float(t[min(i + k, t.size) - 1]), name, t[i : i + k], d[i : i + k]))
            i += k
    msgs.sort(key=lambda m: (m[0], m[1]))
    res = []
    for _, name, tt, d in msgs:
        res += stream.push(name, tt, d)
    return res + stream.finish()


@settings(
    max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(sizes=st.lists(st.integers(1, 90), min_size=1, max_size=12))
def test_a_servo_log_streams_through_the_multichannel_engine(models, sizes):
    (t, g, a), rec, unified, servo, X, starts = models
    names = list(rec.sensors[0].channels)
    stream = hexfeat.StreamingClassifier(
        unified, sensors={"goal": names, "actual": names}, keep_features=True
    )
    res = _replay_sensors(stream, t, g, a, sizes)
    assert [r.index for r in res] == list(range(len(X)))
    assert not any(r.skipped for r in res)
    np.testing.assert_array_equal([r.t_start for r in res], starts)
    np.testing.assert_array_equal(np.array([r.features for r in res]), X)
    # the servo stream over the same classifier: the same windows, features, scores
    old = hexfeat.StreamingClassifier(servo, hop=HOP, keep_features=True)
    ref = []
    for i in range(0, t.size, 37):
        ref += old.push(t[i : i + 37], g[i : i + 37], a[i : i + 37])
    ref += old.finish()
    assert len(ref) == len(res)
    for r, o in zip(res, ref, strict=True):
        assert r.t_start == o.t_start and r.t_end == o.t_end
        np.testing.assert_array_equal(r.features, o.features)
        np.testing.assert_array_equal(r.decision, o.decision)
        assert r.window_label == o.window_label


@pytest.mark.parametrize("layout", ["shared", "per_servo"])
def test_epoch_times_and_per_servo_timestamps(layout):
    t, g, a = servo_log(20.0, rate_hz=20.0, seed=8)
    if layout == "shared":
        tt = t + 1.7e9 + 0.25
        rec = servo_recording(tt, g, a)
        block = ServoError()
    else:
        tt = np.column_stack([t + 0.0017 * i for i in range(6)])
        rec = servo_recording(tt, g, a)
        block = ServoError(goal=["*.goal"], actual=["*.actual"])
    cfg = hexfeat.FeatureConfig(fs=20.0)
    fs = FeatureSet([block], rate_hz=20.0)
    X, starts = fs.transform_recording(rec, hop_s=HOP)
    Xs, ss = hexfeat.recording_features(tt, g, a, cfg, hop=HOP)
    assert np.array_equal(X, Xs) and np.array_equal(starts, ss)
    assert fs.names is not None
    model = hexfeat.GaussianNaiveBayes.from_sklearn(
        GaussianNB().fit(X, np.arange(len(X)) % 2),
        feature_names=fs.names,
        feature_set=fs,
        metadata={"window_s": repr(cfg.window_s), "hop_s": repr(HOP)},
    )
    stream = hexfeat.StreamingClassifier(
        model, sensors={s.name: list(s.channels) for s in rec.sensors}, keep_features=True
    )
    res = []
    for i in range(0, len(t), 23):
        for s in rec.sensors:
            res += stream.push(s.name, s.t[i : i + 23], s.data[i : i + 23])
    res += stream.finish()
    np.testing.assert_array_equal([r.t_start for r in res], starts)
    np.testing.assert_array_equal(np.array([r.features for r in res]), X)


def test_skips_agree_with_the_servo_stream():
    """A log that stands still for 8 s and loses 3 s of samples: the servo face and the
    sensors ``goal``/``actual`` pushed one by one give the same results (windows, gap
    groups, skip reasons, labels); a frozen servo's windows are ``stalled`` on both (the
    rule lives in the one engine)."""
    t, g, a = servo_log(40.0, rate_hz=20.0, seed=4)
    g, a = g.copy(), a.copy()
    still = (t > 10.0) & (t < 18.0)
    g[still] = g[still][0]
    a[still] = a[still][0]
    keep = ~((t > 25.0) & (t < 28.0))
    t, g, a = t[keep], g[keep], a[keep]
    cfg = hexfeat.FeatureConfig(fs=20.0)
    fs = FeatureSet([ServoError()], rate_hz=20.0)
    rec = servo_recording(t, g, a)
    X, _ = fs.transform_recording(rec, hop_s=HOP, on_phase_error="skip")
    nb = GaussianNB().fit(X, np.arange(len(X)) % 2)
    assert fs.names is not None
    meta = {"window_s": repr(cfg.window_s), "hop_s": repr(HOP)}
    uni = hexfeat.GaussianNaiveBayes.from_sklearn(
        nb, feature_names=fs.names, feature_set=fs, metadata=meta
    )
    srv = hexfeat.GaussianNaiveBayes.from_sklearn(
        nb, feature_names=cfg.feature_names(), feature_set=cfg
    )
    names = list(rec.sensors[0].channels)
    s1 = hexfeat.StreamingClassifier(uni, sensors={"goal": names, "actual": names})
    s2 = hexfeat.StreamingClassifier(srv, hop=HOP)
    r1, r2 = [], []
    for i in range(0, t.size, 13):
        r1 += s1.push("goal", t[i : i + 13], g[i : i + 13])
        r1 += s1.push("actual", t[i : i + 13], a[i : i + 13])
        r2 += s2.push(t[i : i + 13], g[i : i + 13], a[i : i + 13])
    r1 += s1.finish()
    r2 += s2.finish()

    def key(r):
        label = None if r.window_label is None else r.window_label.item()
        return (r.index, r.n_windows, r.skipped, r.t_start, r.t_end, label)

    assert [key(r) for r in r1] == [key(r) for r in r2]
    assert [r.reason for r in r1] == [r.reason for r in r2]
    assert {"gap", "stalled"} <= {r.reason for r in r1}
