"""``hexfeat classify``: a ROS 1 bag, an MCAP file and a recording CSV written here are
classified end to end; the labels equal the offline path (`recording_features` +
`predict` on the log as `read_log`/`read_recording` read it); errors exit 1 or 2 with
one clear line."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import hexfeat
from hexfeat import cli, synthetic
from hexfeat.io.recording import Recording, read_recording, write_recording

SERVOS = ["lf_coxa", "lf_femur", "lf_tibia", "rf_coxa", "rf_femur", "rf_tibia"]
NS = 1_000_000_000
T0_NS = 1_700_000_000 * NS


@pytest.fixture(scope="module")
def model_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    logs, labels = synthetic.terrain_like_logs(n_per_class=1, seconds=25.0, seed=3)
    path = tmp_path_factory.mktemp("model") / "terrain.json"
    hexfeat.train(logs, labels).save(path)
    return path


@pytest.fixture(scope="module")
def walk():
    return synthetic.servo_log(20.0, seed=4, lag_s=0.04, load_ticks=6.0, noise_ticks=1.5)


def offline_labels(model_path: Path, t, goal, actual) -> list[str]:
    model = hexfeat.LinearOvoSvm.load(model_path)
    X, _ = hexfeat.recording_features(t, goal, actual, model.config, on_phase_error="skip")
    return [str(v) for v in model.predict(X)]


def write_walk_csv(tmp_path: Path, t, goal, actual) -> Path:
    rec = Recording(
        t=t,
        goal=goal,
        actual=actual,
        terrain="grass",
        location="g1",
        meta={"robot": "test", "servos": SERVOS, "units": {"t": "s"}},
    )
    return write_recording(rec, tmp_path / "walk.csv")


def run(capsys, argv):
    status = cli.main(argv)
    out, err = capsys.readouterr()
    return status, out, err


def write_bag(tmp: Path, fmt: str, walk) -> Path:
    pytest.importorskip("rosbags")
    from test_rosbag import LogWriter

    t, goal, actual = walk
    w = LogWriter(tmp, fmt)
    stamps = T0_NS + np.round(t * NS).astype(np.int64)
    for i, ns in enumerate(stamps):
        ns = int(ns)
        # the goal is commanded a little before the servo reports its position
        w.joint_state("/goal", ns - 2_000_000, ns - 5_000_000, SERVOS, goal[i])
        w.joint_state("/joint_states", ns + 1_000_000, ns, SERVOS, actual[i])
    return w.close()


@pytest.mark.parametrize("fmt", ["ros1", "mcap"])
def test_a_bag_and_an_mcap_file_end_to_end(tmp_path, capsys, model_path, walk, fmt):
    log = write_bag(tmp_path, fmt, walk)
    out_json = tmp_path / "res.json"
    argv = ["classify", str(model_path), str(log), "--joints", ",".join(SERVOS)]
    argv += ["--goal-topic", "/goal", "--chunk", "3", "--out", str(out_json)]
    status, out, err = run(capsys, argv)
    assert status == 0, err
    assert "latency per window: median" in out and "p99" in out and "CPU time" in out
    from hexfeat.io.rosbag import read_log

    rec = read_log(log, joints=SERVOS, goal_topic="/goal")
    want = offline_labels(model_path, rec.t, rec.goal, rec.actual)
    doc = json.loads(out_json.read_text())
    got = [w["label"] for w in doc["windows"] if not w["skipped"]]
    assert got == want and len(got) > 10
    assert doc["summary"]["windows_classified"] == len(want)
    assert doc["summary"]["latency_us_median"] > 0


def test_a_recording_csv_with_a_plot_and_csv_results(tmp_path, capsys, model_path, walk):
    t, goal, actual = walk
    path = write_walk_csv(tmp_path, t, goal, actual)
    back = read_recording(path)
    out_csv = tmp_path / "res.csv"
    png = tmp_path / "timeline.png"
    argv = ["classify", str(model_path), str(path), "--out", str(out_csv), "--quiet"]
    pytest.importorskip("matplotlib")
    status, out, _err = run(capsys, [*argv, "--plot", str(png)])
    assert status == 0, out
    assert png.stat().st_size > 1000
    with out_csv.open() as fh:
        rows = list(csv.DictReader(fh))
    got = [r["label"] for r in rows if r["skipped"] == "False"]
    assert got == offline_labels(model_path, back.t, back.goal, back.actual)
    assert "decision_0" in rows[0]
    # smoothing and realtime are accepted (a short log: realtime takes its duration)
    status, _out, err = run(capsys, ["classify", str(model_path), str(path), "--smooth", "3"])
    assert status == 0, err


def test_realtime_paces_the_pushes(tmp_path, capsys, model_path):
    t, goal, actual = synthetic.servo_log(3.5, seed=2)
    rec = Recording(t=t, goal=goal, actual=actual, terrain="x", location="x", meta={})
    path = write_recording(rec, tmp_path / "short.csv")
    argv = ["classify", str(model_path), str(path), "--realtime", "--out", str(tmp_path / "r.json")]
    status, _out, err = run(capsys, argv)
    assert status == 0, err
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["summary"]["wall_s"] >= t[-1] - t[0] - 0.05  # not a timing bound on hexfeat


def test_errors_are_one_line_with_status_1_or_2(tmp_path, capsys, model_path, walk):
    status, _, err = run(capsys, ["classify", str(model_path)])
    assert status == 2 and "classify" in err
    status, _, err = run(capsys, ["classify", str(model_path), "x.csv", "--chunk", "0"])
    assert status == 2 and "--chunk" in err
    status, _, err = run(capsys, ["classify", str(tmp_path / "none.json"), "x.csv"])
    assert status == 1 and err.startswith("hexfeat classify: ") and "none.json" in err
    status, _, err = run(capsys, ["classify", str(model_path), str(tmp_path / "none.csv")])
    assert status == 1 and "none.csv" in err
    bag = tmp_path / "walk.bag"
    bag.write_bytes(b"#ROSBAG V2.0\n")
    status, _, err = run(capsys, ["classify", str(model_path), str(bag)])
    assert status == 1 and "--joints" in err and "--goal-topic" in err
    if pytest.importorskip("rosbags"):
        argv = ["classify", str(model_path), str(bag), "--joints", "a,b,c,d,e,f"]
        status, _, err = run(capsys, [*argv, "--goal-topic", "/goal"])
        assert status == 1 and "walk.bag" in err
    status, _, err = run(
        capsys, ["classify", str(model_path), str(bag), "--out", str(tmp_path / "r.txt")]
    )
    assert status == 1 and "--out" in err
    assert all(len(e.strip().splitlines()) == 1 for e in [err])


def test_any_exported_servo_model_classifies(tmp_path, capsys, walk):
    """`hexfeat classify` loads any model file: an RBF SVM and a naive Bayes trained on
    the servo features, each equal to scikit-learn's labels offline."""
    from sklearn.naive_bayes import GaussianNB
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    config = hexfeat.FeatureConfig()
    logs, labels = synthetic.terrain_like_logs(n_per_class=1, seconds=25.0, seed=5)
    rows, ys = [], []
    for (t, g, a), y in zip(logs, labels, strict=True):
        X, _ = hexfeat.recording_features(t, g, a, config, on_phase_error="skip")
        rows.append(X)
        ys += [y] * len(X)
    X_train, y_train = np.vstack(rows), np.array(ys)
    t, goal, actual = walk
    path = write_walk_csv(tmp_path, t, goal, actual)
    back = read_recording(path)
    X, _ = hexfeat.recording_features(back.t, back.goal, back.actual, config, on_phase_error="skip")
    for name, est, cls in (
        ("rbf", make_pipeline(StandardScaler(), SVC(gamma="auto")), hexfeat.KernelOvoSvm),
        ("nb", make_pipeline(StandardScaler(), GaussianNB()), hexfeat.GaussianNaiveBayes),
    ):
        est.fit(X_train, y_train)
        mpath = tmp_path / f"{name}.json"
        cls.from_sklearn(est, feature_set=config).save(mpath)
        out = tmp_path / f"{name}.json.out.json"
        status, _out, err = run(
            capsys, ["classify", str(mpath), str(path), "--quiet", "--out", str(out)]
        )
        assert status == 0, err
        got = [w["label"] for w in json.loads(out.read_text())["windows"] if not w["skipped"]]
        assert got == est.predict(X).tolist()


def test_plot_colours_one_per_label_and_no_grey() -> None:
    from hexfeat.cli.classify import label_colors

    classes = ["concrete", "grass", "mulch", "rocks", "free", "ice", "sand"]
    colors = label_colors(classes)
    assert sorted(colors) == sorted(classes)
    assert len(set(colors.values())) == len(classes)  # one colour per label
    assert "#7f7f7f" not in colors.values()  # grey is for skipped windows only
    assert colors["grass"] == "#2ca02c"  # a terrain keeps its colour of hexfeat.evaluation.plots
    assert label_colors([0, 1]) == {"0": "#1f77b4", "1": "#ff7f0e"}


def test_plot_spans_do_not_overlap() -> None:
    from hexfeat.cli.classify import timeline_spans

    rows = [
        {"t_start": 0.0, "t_end": 2.7, "skipped": False, "label": "a"},
        {"t_start": 0.9, "t_end": 3.6, "skipped": True, "label": None},
        {"t_start": 1.8, "t_end": 4.5, "skipped": False, "label": "b"},
    ]
    spans = timeline_spans(rows)
    assert [(x0, x1) for _, x0, x1 in spans] == [(0.0, 0.9), (0.9, 1.8), (1.8, 4.5)]
    assert [r["label"] for r, _, _ in spans] == ["a", None, "b"]


def test_a_servo_error_feature_set_model_classifies_a_servo_csv(tmp_path, capsys, walk):
    """A model over FeatureSet([ServoError(), ...]) classifies a servo recording CSV
    (its goal/actual channels, streamed by the window rule): the labels of
    transform_recording + predict on the log as read_recording reads it."""
    from sklearn.naive_bayes import GaussianNB

    from hexfeat.features.featureset import FeatureSet, PeriodStats, ServoError

    t, goal, actual = walk
    path = write_walk_csv(tmp_path, t, goal, actual)
    back = read_recording(path)
    rec = hexfeat.servo_recording(back.t, back.goal, back.actual)
    fs = FeatureSet([ServoError(), PeriodStats(["actual.s0"])], rate_hz=100.0)
    X, _ = fs.transform_recording(rec, hop_s=0.9, on_phase_error="skip")
    assert fs.names is not None
    model = hexfeat.GaussianNaiveBayes.from_sklearn(
        GaussianNB().fit(X, np.arange(len(X)) % 3),
        feature_names=fs.names,
        feature_set=fs,
        metadata={"window_s": "2.7", "hop_s": "0.9"},
    )
    mpath = tmp_path / "servo_set.json"
    model.save(mpath)
    out = tmp_path / "servo_set.out.json"
    status, _out, err = run(
        capsys, ["classify", str(mpath), str(path), "--quiet", "--out", str(out)]
    )
    assert status == 0, err
    windows = json.loads(out.read_text())["windows"]
    got = [w["label"] for w in windows if not w["skipped"]]
    assert got == [v.item() for v in model.predict(X)]
