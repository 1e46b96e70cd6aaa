"""``hexfeat classify --gait CODE`` with a per-gait model (hexfeat.PerGaitModel): the
windows' labels equal the offline ``model.predict(model.with_gait(X, CODE))`` and
scikit-learn's GaitConditionedClassifier (BorealTC-mini sensor CSVs, a servo recording
CSV); a per-gait model without ``--gait``, ``--gait`` with another model and an unknown
code are one-line errors with status 1."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from borealtc_fixtures import per_gait_naive_bayes, three_gaits
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

import hexfeat
from hexfeat import cli, synthetic
from hexfeat.evaluation.borealtc import read_borealtc
from hexfeat.evaluation.study import GaitConditionedClassifier, with_gait
from hexfeat.features.channels import cut_windows
from hexfeat.io.recording import Recording, read_recording, write_recording

BOREAL = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"


@pytest.fixture(scope="module")
def boreal(tmp_path_factory: pytest.TempPathFactory):
    """Naive Bayes per gait on the BorealTC-mini windows, gaits 0/1 alternating over the
    runs, SNOW/08 alone gait 2 (a constant)."""
    runs = read_borealtc(BOREAL)
    w, fs, clf, model = per_gait_naive_bayes(runs, three_gaits(runs))
    path = tmp_path_factory.mktemp("pg") / "per_gait.json"
    model.save(path)
    return runs, w, fs, clf, model, path


def run(capsys, argv):
    status = cli.main(argv)
    out, err = capsys.readouterr()
    return status, out, err


def sensor_logs(run) -> list[str]:
    return [f"{s}=" + str(BOREAL / run.terrain / f"{s}_{run.run}.csv") for s in ("imu", "pro")]


def test_sensor_csvs_with_gait_equal_the_offline_per_gait_model(boreal, tmp_path, capsys):
    runs, w, fs, clf, model, path = boreal
    differ = 0
    for run_ in runs[:4]:
        seg = cut_windows(run_.recording, w.window_s, w.hop_s, fs.rate_hz)
        X, _ = fs.transform(seg)
        got = {}
        for code in (0, 1, 2):
            out = tmp_path / f"r{code}.json"
            argv = ["classify", "--gait", str(code), str(path), *sensor_logs(run_)]
            status, _, err = run(capsys, [*argv, "--chunk", "11", "--out", str(out), "--quiet"])
            assert status == 0, err
            res = json.loads(out.read_text())
            labels = [r["window_label"] for r in res["windows"]]
            assert labels == [str(v) for v in model.predict(model.with_gait(X, code))]
            ref = clf.predict(np.column_stack([X, np.full(len(X), float(code))]))
            assert labels == [str(v) for v in ref]
            assert res["summary"]["gait"] == float(code)
            got[code] = labels
        assert set(got[2]) == {"SNOW"}  # the constant gait
        differ += got[0] != got[1]
    assert differ > 0  # the gait given matters on some run


def test_gait_errors_are_one_line(boreal, tmp_path, capsys):
    runs, _, _, _, model, path = boreal
    logs = sensor_logs(runs[0])
    status, _, err = run(capsys, ["classify", str(path), *logs])
    assert status == 1 and "--gait: a per-gait model" in err and "0, 1, 2" in err
    assert len(err.strip().splitlines()) == 1
    status, _, err = run(capsys, ["classify", "--gait", "9", str(path), *logs])
    assert status == 1 and "--gait: 9 is not one of the model's gait codes" in err
    assert len(err.strip().splitlines()) == 1
    other = tmp_path / "nb.json"
    model.models[0.0].save(other)
    status, _, err = run(capsys, ["classify", "--gait", "1", str(other), *logs, "--hop", "1.7"])
    assert status == 1 and "--gait: only a per-gait model takes a gait code" in err
    for bad in ("walk", "nan"):
        status, _, err = run(capsys, ["classify", "--gait", bad, str(path), *logs])
        assert status == 2 and "--gait" in err


def test_servo_csv_with_gait_equals_that_gaits_model(tmp_path, capsys):
    logs, labels = synthetic.terrain_like_logs(n_per_class=1, seconds=25.0, seed=3)
    feats = [hexfeat.recording_features(t, g, a)[0] for t, g, a in logs]
    X = np.vstack(feats)
    y = np.concatenate([[lab] * len(f) for f, lab in zip(feats, labels, strict=True)])
    gait = np.arange(len(X)) % 2
    classes = sorted(set(y))
    renamed = dict(zip(classes, classes[1:] + classes[:1], strict=True))
    y = np.where(gait == 1, [renamed[c] for c in y], y)  # the gaits' models differ
    config = hexfeat.FeatureConfig()
    Xg, _ = with_gait(X, gait.tolist())
    clf = GaitConditionedClassifier(make_pipeline(StandardScaler(), SVC(kernel="linear")))
    model = clf.fit(Xg, y).to_rust(config.feature_names(), config)
    path = tmp_path / "servo_pg.json"
    model.save(path)
    t, goal, actual = synthetic.servo_log(20.0, seed=4, lag_s=0.04, load_ticks=6.0)
    rec = Recording(t=t, goal=goal, actual=actual, terrain="grass", location="g1", meta={})
    csv_path = write_recording(rec, tmp_path / "walk.csv")
    back = read_recording(csv_path)
    Xw, _ = hexfeat.recording_features(back.t, back.goal, back.actual, on_phase_error="skip")
    got = {}
    for code in (0, 1):
        out = tmp_path / f"s{code}.json"
        argv = ["classify", "--gait", str(code), str(path), str(csv_path), "--chunk", "13"]
        status, _, err = run(capsys, [*argv, "--out", str(out), "--quiet"])
        assert status == 0, err
        rows = json.loads(out.read_text())["windows"]
        got[code] = [r["window_label"] for r in rows if not r["skipped"]]
        assert got[code] == [str(v) for v in model.predict(model.with_gait(Xw, code))]
    assert got[0] != got[1]
