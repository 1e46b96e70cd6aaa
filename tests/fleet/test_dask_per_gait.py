"""hexfeat.fleet.dask with a per-gait model (hexfeat.PerGaitModel) and ``gait=CODE``: the
BorealTC-mini runs' rows equal ``cut_windows`` + ``FeatureSet.transform`` +
``model.predict(model.with_gait(X, CODE))`` (and scikit-learn's GaitConditionedClassifier);
the gait argument's errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from borealtc_fixtures import borealtc_reader, per_gait_naive_bayes

pytest.importorskip("dask")
pytest.importorskip("pyarrow")
from sklearn.naive_bayes import GaussianNB

import hexfeat
import hexfeat.fleet.dask as hd
from hexfeat.errors import ConfigError, ModelError
from hexfeat.evaluation.borealtc import read_borealtc
from hexfeat.evaluation.study import GaitConditionedClassifier, with_gait
from hexfeat.features.channels import cut_windows

MINI = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"


@pytest.fixture(scope="module")
def per_gait():
    runs = read_borealtc(MINI)
    _, _, clf, model = per_gait_naive_bayes(runs, {r.group: i % 2 for i, r in enumerate(runs)})
    logs = sorted(str(p) for p in MINI.glob("*/imu_*.csv"))[:4]
    return clf, model, logs


def test_rows_of_a_gait_equal_that_gaits_model(per_gait, tmp_path: Path) -> None:
    clf, model, logs = per_gait
    fs = model.feature_set
    window_s, hop_s = float(model.metadata["window_s"]), float(model.metadata["hop_s"])
    preds = {}
    for code in (0, 1):
        out = tmp_path / f"out{code}"
        summary = hd.extract(logs, out, model=model, reader=borealtc_reader, gait=code)
        assert not summary.skipped
        df = hd.read_windows(out)
        preds[code] = []
        for log in logs:
            seg = cut_windows(borealtc_reader(log), window_s, hop_s, fs.rate_hz)
            X, _ = fs.transform(seg)
            rows = df[df["log"] == log].sort_values("window")
            assert len(rows) == len(seg) > 0
            want = model.predict(model.with_gait(X, code))
            got = rows["prediction"].to_numpy(dtype=str)
            np.testing.assert_array_equal(got, want)
            ref = clf.predict(np.column_stack([X, np.full(len(X), float(code))]))
            np.testing.assert_array_equal(got, ref)
            proba = model.predict_proba(model.with_gait(X, code))
            np.testing.assert_array_equal(
                rows[[f"proba_{k}" for k in range(proba.shape[1])]].to_numpy(), proba
            )
            preds[code] += got.tolist()
    assert preds[0] != preds[1]  # the gait given matters


def test_gait_argument_errors(per_gait, tmp_path: Path) -> None:
    _, model, logs = per_gait
    with pytest.raises(ConfigError, match=r"gait: a per-gait model needs.*0, 1"):
        hd.windows_frame(logs, model=model, reader=borealtc_reader)
    with pytest.raises(ModelError, match="gait: 7 is not one of the model's gait codes"):
        hd.windows_frame(logs, model=model, reader=borealtc_reader, gait=7)
    with pytest.raises(ConfigError, match="gait: expected the gait code"):
        hd.windows_frame(logs, model=model, reader=borealtc_reader, gait=float("nan"))
    inner = model.models[0.0]
    with pytest.raises(ConfigError, match="gait: only a per-gait model"):
        hd.windows_frame(logs, model=inner, reader=borealtc_reader, window_s=1.7, gait=0)


def test_cli_extract_gait_classifies_by_that_gaits_model(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``hexfeat extract --model PER_GAIT --gait CODE`` on servo recording CSVs: every
    window's prediction is the gait's model's (``model.predict(model.with_gait(X, CODE))``
    and scikit-learn's); without ``--gait`` a one-line error, exit 1."""
    pytest.importorskip("distributed")
    from hexfeat.cli import main
    from hexfeat.io.recording import Recording, write_recording
    from hexfeat.synthetic import servo_log

    config = hexfeat.FeatureConfig()
    feats, labels = [], []
    for i, terrain in enumerate(["grass", "rocks", "grass", "rocks"]):
        t, g, a = servo_log(12.0, seed=40 + i, load_ticks=2.0 + 5.0 * (terrain == "rocks"))
        feats.append(hexfeat.recording_features(t, g, a)[0])
        labels += [terrain] * len(feats[-1])
        write_recording(Recording(t, g, a, terrain, f"s{i}", {}), tmp_path / f"walk{i}.csv")
    X = np.vstack(feats)
    y = np.asarray(labels)
    # gait 1's model is trained on the labels swapped, so the two gaits really differ
    gaits = [k % 2 for k in range(len(X))]
    Xg, _ = with_gait(X, gaits)
    y_gait = np.where(np.asarray(gaits) == 1, np.where(y == "grass", "rocks", "grass"), y)
    clf = GaitConditionedClassifier(GaussianNB()).fit(Xg, y_gait)
    model_path = tmp_path / "per_gait.json"
    clf.to_rust(config.feature_names(), config).save(model_path)
    model = hexfeat.load_model(model_path)
    logs = [str(tmp_path / f"walk{i}.csv") for i in range(4)]
    got = {}
    for code in (0, 1):
        out = tmp_path / f"out{code}"
        argv = ["extract", *logs, "--out", str(out), "--threads", "--workers", "1"]
        assert main([*argv, "--model", str(model_path), "--gait", str(code)]) == 0
        df = hd.read_windows(out)
        got[code] = []
        for log, Xl in zip(logs, feats, strict=True):
            rows = df[df["log"] == log].sort_values("window")
            pred = rows["prediction"].to_numpy(dtype=str)
            np.testing.assert_array_equal(pred, model.predict(model.with_gait(Xl, code)))
            ref = clf.predict(np.column_stack([Xl, np.full(len(Xl), float(code))]))
            np.testing.assert_array_equal(pred, ref)
            got[code] += pred.tolist()
    assert got[0] != got[1]
    capsys.readouterr()
    argv = ["extract", *logs, "--out", str(tmp_path / "none"), "--threads", "--workers", "1"]
    assert main([*argv, "--model", str(model_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert any("gait" in line for line in err), err
