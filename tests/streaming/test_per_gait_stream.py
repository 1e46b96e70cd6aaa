"""StreamingClassifier(..., gait=CODE) with a per-gait model (hexfeat.PerGaitModel): every
window goes to that gait's model, as the stream of that gait's own inner model and as the
offline ``model.predict(model.with_gait(X, CODE))`` (BorealTC-mini, and servo rows); the
gait argument's errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from borealtc_fixtures import per_gait_naive_bayes, three_gaits
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

import hexfeat
from hexfeat import synthetic
from hexfeat.errors import ConfigError, HexfeatError, ModelError
from hexfeat.evaluation.borealtc import read_borealtc
from hexfeat.evaluation.study import GaitConditionedClassifier, with_gait
from hexfeat.features.channels import cut_windows
from hexfeat.models.per_gait import check_gait

BOREAL = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"


def sensors_of(rec) -> dict[str, list[str]]:
    return {s.name: list(s.channels) for s in rec.sensors}


def stream_run(stream, rec, chunk: int = 37) -> list:
    """Every sensor's samples in chunks, interleaved by time."""
    msgs = []
    for s in rec.sensors:
        for i in range(0, s.t.size, chunk):
            msgs.append((float(s.t[min(i + chunk, s.t.size) - 1]), s.name, i))
    msgs.sort(key=lambda m: m[0])
    by_name = {s.name: s for s in rec.sensors}
    res = []
    for _, name, i in msgs:
        s = by_name[name]
        res += stream.push(name, s.t[i : i + chunk], s.data[i : i + chunk])
    return res + stream.finish()


@pytest.fixture(scope="module")
def boreal():
    """A GaitConditionedClassifier (naive Bayes) on the BorealTC-mini windows, a gait code
    per run (as examples/classify-csv/ci_check.py): gaits 0 and 1 of both terrains' runs,
    gait 2 of SNOW/08 alone (answered by a constant)."""
    runs = read_borealtc(BOREAL)
    gait_of = three_gaits(runs)
    w, fs, clf, model = per_gait_naive_bayes(runs, gait_of)
    assert model.constant == {2.0: "SNOW"}
    return runs, w, fs, gait_of, clf, model


def test_sensor_stream_of_a_gait_is_that_gaits_model_and_offline(boreal, tmp_path):
    runs, w, fs, _, clf, model = boreal
    model.save(tmp_path / "pg.json")
    loaded = hexfeat.load_model(tmp_path / "pg.json")
    n_checked, differ = 0, 0
    for run in runs:
        rec = run.recording
        seg = cut_windows(rec, w.window_s, w.hop_s, fs.rate_hz)
        X, _ = fs.transform(seg)
        by_code = {}
        for code in (0, 1, 2):  # every gait on every run: the stream does not know the truth
            stream = hexfeat.StreamingClassifier(loaded, sensors_of(rec), gait=code)
            res = stream_run(stream, rec)
            assert [r.index for r in res] == list(range(len(seg)))
            assert not any(r.skipped for r in res)
            np.testing.assert_array_equal([r.t_start for r in res], seg.start_times)
            labels = by_code[code] = [r.window_label for r in res]
            # offline: the gait column inserted, the per-gait model; and scikit-learn's
            want = model.predict(model.with_gait(X, code))
            assert labels == list(want)
            ref = clf.predict(np.column_stack([X, np.full(len(X), float(code))]))
            assert labels == list(ref)
            inner = loaded.models[float(code)]
            if inner is None:  # the constant gait
                assert set(labels) == {"SNOW"}
                continue
            # (the inner model's metadata has no window_s: the per-gait file's has)
            own = hexfeat.StreamingClassifier(inner, sensors_of(rec), w.window_s, w.hop_s)
            own = stream_run(own, rec)
            assert labels == [r.window_label for r in own]
            np.testing.assert_array_equal([r.t_start for r in res], [r.t_start for r in own])
            # naive Bayes gives probabilities: the per-gait scores are the inner
            # model's in its classes' columns of the union of classes, 0 elsewhere
            got = np.array([r.decision for r in res])
            cols = [list(loaded.classes_).index(c) for c in inner.classes_]
            np.testing.assert_allclose(
                got[:, cols], np.array([r.decision for r in own]), rtol=1e-12, atol=1e-300
            )
            assert not np.delete(got, cols, axis=1).any()
            n_checked += len(res)
        differ += by_code[0] != by_code[1]
    assert n_checked > 20
    assert differ > 0  # the gait given matters: the two gaits' models disagree on some run


def test_servo_stream_of_a_gait_is_that_gaits_model():
    logs, labels = synthetic.terrain_like_logs(n_per_class=1, seconds=25.0, seed=3)
    feats = [hexfeat.recording_features(t, g, a)[0] for t, g, a in logs]
    X = np.vstack(feats)
    y = np.concatenate([[lab] * len(f) for f, lab in zip(feats, labels, strict=True)])
    config = hexfeat.FeatureConfig()
    gait = np.arange(len(X)) % 2
    Xg, _ = with_gait(X, gait.tolist())
    # gait 1 learns the classes under other names, so that the two gaits' models differ
    classes = sorted(set(y))
    renamed = dict(zip(classes, classes[1:] + classes[:1], strict=True))
    y = np.where(gait == 1, [renamed[c] for c in y], y)
    clf = GaitConditionedClassifier(make_pipeline(StandardScaler(), SVC(kernel="linear")))
    model = clf.fit(Xg, y).to_rust(config.feature_names(), config)
    t, goal, actual = synthetic.servo_log(30.0, seed=11, lag_s=0.04, load_ticks=6.0)
    Xw, _ = hexfeat.recording_features(t, goal, actual)
    with pytest.raises(ConfigError, match=r"gait: .*pass gait=CODE"):
        hexfeat.StreamingClassifier(model)  # the servo form: gait required too
    got = {}
    for code in (0, 1):
        stream = hexfeat.StreamingClassifier(model, gait=code)
        res = stream.push(t, goal, actual) + stream.finish()
        own = hexfeat.StreamingClassifier(model.models[float(code)])
        ref = own.push(t, goal, actual) + own.finish()
        assert [r.window_label for r in res] == [r.window_label for r in ref]
        classified = [r.window_label for r in res if not r.skipped]
        assert len(classified) == len(Xw)
        assert classified == list(model.predict(model.with_gait(Xw, code)))
        got[code] = classified
    assert got[0] != got[1]


def test_gait_argument_errors(boreal):
    runs, w, _, _, _, model = boreal
    rec = runs[0].recording
    sensors = sensors_of(rec)
    with pytest.raises(ConfigError, match=r"gait: .*pass gait=CODE.*0, 1, 2"):
        hexfeat.StreamingClassifier(model, sensors)
    with pytest.raises(ModelError, match=r"gait: 9 is not one of the model's gait codes"):
        hexfeat.StreamingClassifier(model, sensors, gait=9)
    for bad in ("walk", float("nan"), True):
        with pytest.raises(ConfigError, match="gait: expected the gait code"):
            hexfeat.StreamingClassifier(model, sensors, gait=bad)
    # the stream's errors are the one gait rule's (hexfeat.models.per_gait.check_gait)
    for bad in (None, 9, float("nan"), "walk"):
        with pytest.raises(HexfeatError) as stream_error:
            hexfeat.StreamingClassifier(model, sensors, gait=bad)
        with pytest.raises(HexfeatError) as rule_error:
            check_gait(model, bad)
        assert str(stream_error.value) == str(rule_error.value)
    inner = model.models[0.0]
    with pytest.raises(ConfigError, match="gait: only a per-gait model takes a gait code"):
        hexfeat.StreamingClassifier(inner, sensors, w.window_s, gait=0)
    # the servo form: the same rules
    servo = hexfeat.train(*synthetic.terrain_like_logs(n_per_class=1, seconds=20.0, seed=1))
    with pytest.raises(ConfigError, match="gait: only a per-gait model"):
        hexfeat.StreamingClassifier(servo, gait=1)
