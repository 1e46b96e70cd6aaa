"""load_model reads any model file; models carry their feature set and refuse another's.

End to end: a FeatureSet over named channels of a MultiChannelRecording, SVC-RBF and
GaussianNB trained with scikit-learn, exported, saved, loaded and predicting equal to
scikit-learn; corrupt and edited files are errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sklearn.naive_bayes import GaussianNB
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

import hexfeat
from hexfeat import (
    FeatureMismatchError,
    FeatureSet,
    GaussianNaiveBayes,
    KernelOvoSvm,
    LinearOvoSvm,
    MultiChannelRecording,
    PeriodStats,
    Sensor,
    Spectrum,
    cut_windows,
    load_model,
)
from hexfeat.models.exported import model_from_json, paper_naive_bayes, paper_svm

RATE = 100.0


def recording(terrain: int, seconds: float = 12.0, seed: int = 0) -> MultiChannelRecording:
    """An IMU at 100 Hz and a joint encoder at 50 Hz whose texture depends on the terrain."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(seconds * RATE)) / RATE
    f = 3.0 + 2.0 * terrain
    imu = np.column_stack(
        [
            np.sin(2 * np.pi * f * t) * (1 + terrain) + rng.normal(size=t.size),
            rng.normal(scale=1.0 + 0.5 * terrain, size=t.size),
        ]
    )
    t_enc = np.arange(round(seconds * 50)) / 50.0
    enc = np.cos(2 * np.pi * 1.1 * t_enc) + 0.2 * terrain + 0.1 * rng.normal(size=t_enc.size)
    return MultiChannelRecording(
        [Sensor("imu", t, imu, ["ax", "wz"]), Sensor("leg", t_enc, enc, ["knee"])]
    )


def feature_set() -> FeatureSet:
    return FeatureSet(
        [PeriodStats(channels=["imu.*", "leg.knee"]), Spectrum(channels=["imu.ax"], n_bins=8)],
        rate_hz=RATE,
    )


@pytest.fixture(scope="module")
def data():
    segs, ys = [], []
    for terrain, name in enumerate(["gravel", "grass", "sand"]):
        for run in range(2):
            segs.append(cut_windows(recording(terrain, seed=10 * terrain + run), 1.0, 0.5, RATE))
            ys += [name] * len(segs[-1])
    fs = feature_set()
    X, names = fs.transform(segs)
    return fs, segs, X, np.asarray(ys), names


@pytest.mark.parametrize("kind", ["svm", "nb"])
def test_a_feature_set_trains_exports_loads_and_predicts(tmp_path, data, kind):
    fs, segs, X, y, names = data
    est = paper_svm() if kind == "svm" else paper_naive_bayes()
    est.fit(X, y)
    cls = KernelOvoSvm if kind == "svm" else GaussianNaiveBayes
    model = cls.from_sklearn(est, feature_set=fs)
    assert model.feature_names == names
    path = tmp_path / "terrain.json"
    model.save(path)
    back = load_model(path)
    assert type(back) is cls and back == model
    doc = json.loads(path.read_text())
    assert doc["model"]["feature_set"] == json.loads(json.dumps(fs.to_dict()))
    if kind == "svm":  # the NB's variances hold numbers Python writes otherwise (1e-05)
        assert doc["checksum"] == _fnv(doc["model"])  # as docs/model-format.md computes it
    assert back.feature_set == fs
    np.testing.assert_array_equal(back.predict(X), est.predict(X))
    # features recomputed by the model's own feature set, per recording
    for seg in segs[:3]:
        np.testing.assert_array_equal(back.predict_features(seg), est.predict(fs.transform(seg)[0]))
    if kind == "nb":
        np.testing.assert_allclose(back.predict_proba(X), est.predict_proba(X), rtol=1e-9)
    back.check_feature_set(feature_set())


def test_a_model_refuses_another_feature_set(data):
    fs, segs, X, y, _ = data
    model = KernelOvoSvm.from_sklearn(paper_svm().fit(X, y), feature_set=fs)
    other_rate = FeatureSet(fs.extractors, rate_hz=50.0)
    with pytest.raises(FeatureMismatchError, match=r"rate 50\.0 Hz, the model expects 100\.0"):
        model.check_feature_set(other_rate)
    other_bins = FeatureSet(
        [PeriodStats(channels=["imu.*", "leg.knee"]), Spectrum(channels=["imu.ax"], n_bins=9)],
        rate_hz=RATE,
    )
    with pytest.raises(FeatureMismatchError, match="extractor 1"):
        model.check_feature_set(other_bins)
    fewer = FeatureSet([PeriodStats(channels=["imu.*", "leg.knee"])], rate_hz=RATE)
    with pytest.raises(FeatureMismatchError, match="1 extractors, the model expects 2"):
        model.check_feature_set(fewer)
    with pytest.raises(FeatureMismatchError, match="not trained on hexfeat servo"):
        model.check_feature_set(hexfeat.FeatureConfig())
    names = list(model.feature_names)
    names[3], names[4] = names[4], names[3]
    with pytest.raises(FeatureMismatchError, match="feature 3 is"):
        model.check_feature_names(names)
    # a recording whose channels resolve to other features is refused before predicting
    rec = MultiChannelRecording(
        [
            Sensor("imu", np.arange(300) / RATE, np.ones((300, 3)), ["ax", "wz", "wy"]),
            Sensor("leg", np.arange(150) / 50.0, np.zeros(150), ["knee"]),
        ]
    )
    with pytest.raises(FeatureMismatchError, match=r"feature 38 is 'imu\.wy\.min'"):
        model.predict_features(cut_windows(rec, 1.0, 1.0, RATE))
    # a model without a feature set says so
    bare = GaussianNaiveBayes.from_sklearn(GaussianNB().fit(X, y))
    assert bare.feature_set is None
    with pytest.raises(FeatureMismatchError, match="carries no feature set"):
        bare.predict_features(segs[0])
    assert issubclass(FeatureMismatchError, hexfeat.ModelError)


def test_the_linear_model_carries_a_feature_set_too(tmp_path, data):
    fs, _, X, y, names = data
    est = make_pipeline(StandardScaler(), SVC(kernel="linear")).fit(X, y)
    model = LinearOvoSvm.from_sklearn(est[-1], est[0], feature_set=fs)
    assert model.feature_names == names and model.config is None
    model.save(tmp_path / "lin.json")
    back = load_model(tmp_path / "lin.json")
    assert type(back) is LinearOvoSvm and back == model and back.feature_set == fs
    np.testing.assert_array_equal(back.predict(X), est.predict(X))
    with pytest.raises(FeatureMismatchError):
        back.check_feature_set(FeatureSet(fs.extractors, rate_hz=20.0))


def test_load_model_reads_old_linear_files_unchanged(tmp_path):
    native = hexfeat._native.LinearOvoSvm(
        ["a", "b"], np.array([[1.0, -2.0]]), np.array([0.5]), feature_names=["x0", "x1"]
    )
    text = native.to_json()
    assert "feature_set" not in json.loads(text)["model"]  # v1 files as before
    (tmp_path / "old.json").write_text(text)
    m = load_model(tmp_path / "old.json")
    assert isinstance(m, LinearOvoSvm) and m.to_json() == text
    assert isinstance(model_from_json(text), LinearOvoSvm)


def _write(path, doc):
    path.write_text(json.dumps(doc, indent=1))


def _fnv(model: dict) -> str:
    h = 0xCBF29CE484222325
    for b in json.dumps(model, separators=(",", ":")).encode():
        h = ((h ^ b) * 0x100000001B3) % 2**64
    return f"fnv1a64:{h:016x}"


def test_corrupt_edited_and_wrong_files_are_errors(tmp_path, data):
    _, _, X, y, _ = data
    svm = KernelOvoSvm.from_sklearn(
        make_pipeline(StandardScaler(), SVC(gamma=0.5)).fit(X[:, :3], y)
    )
    nb = GaussianNaiveBayes.from_sklearn(GaussianNB().fit(X[:, :3], y))
    for model in (svm, nb):
        text = model.to_json()
        path = tmp_path / "m.json"
        path.write_text(text[: len(text) // 2])
        with pytest.raises(hexfeat.ModelFormatError, match="truncated"):
            load_model(path)
        doc = json.loads(text)
        first = "support_vectors" if model is svm else "theta"
        doc["model"][first][0][0] += 1.0
        _write(path, doc)
        with pytest.raises(hexfeat.ModelFormatError, match="checksum mismatch"):
            load_model(path)
        doc = json.loads(text)
        doc["version"] = 2
        _write(path, doc)
        with pytest.raises(hexfeat.ModelFormatError, match="version 2"):
            load_model(path)
        # the checksum is the documented FNV-1a of the compact model
        assert json.loads(text)["checksum"] == _fnv(json.loads(text)["model"])
    doc = json.loads(svm.to_json())
    doc["model"]["dual_coef"][0] = doc["model"]["dual_coef"][0][:-1]
    doc["checksum"] = _fnv(doc["model"])
    _write(tmp_path / "short.json", doc)
    with pytest.raises(hexfeat.ModelFormatError, match="dual_coef: row 0 has"):
        load_model(tmp_path / "short.json")
    doc = json.loads(nb.to_json())
    doc["model"]["var"][1][2] = -1.0
    doc["checksum"] = _fnv(doc["model"])
    _write(tmp_path / "neg.json", doc)
    with pytest.raises(hexfeat.ModelFormatError, match="var: variances must be positive"):
        load_model(tmp_path / "neg.json")
    doc["format"] = "hexfeat-random-forest"
    _write(tmp_path / "rf.json", doc)
    with pytest.raises(hexfeat.ModelFormatError, match="hexfeat-random-forest"):
        load_model(tmp_path / "rf.json")
    # a class's own load refuses another format, naming load_model
    svm.save(tmp_path / "k.json")
    with pytest.raises(hexfeat.ModelFormatError, match="load_model"):
        GaussianNaiveBayes.load(tmp_path / "k.json")
    with pytest.raises(hexfeat.ModelFormatError, match="load_model"):
        LinearOvoSvm.load(tmp_path / "k.json")
    with pytest.raises(FileNotFoundError):
        load_model(tmp_path / "missing.json")
    with pytest.raises(hexfeat.ModelFormatError, match="bytes"):
        load_model(tmp_path / "k.json", max_bytes=10)


def test_the_shipped_borealtc_model_exports_and_predicts_in_rust(tmp_path):
    from pathlib import Path

    from hexfeat.evaluation import borealtc

    runs = borealtc.read_borealtc(Path(__file__).resolve().parents[1] / "data" / "borealtc-mini")
    w = borealtc.borealtc_windows(runs[:4])
    model = borealtc.export_shipped_model(w)
    est = borealtc.MODELS[borealtc.SHIPPED_MODEL](w.X.shape[1]).fit(w.X, w.y)
    np.testing.assert_array_equal(model.predict(w.X), est.predict(w.X))
    model.save(tmp_path / "boreal.json")
    back = load_model(tmp_path / "boreal.json")
    assert back == model and back.feature_set == borealtc.default_feature_set().__class__.from_dict(
        w.feature_set
    )
    seg = cut_windows(runs[0].recording, borealtc.WINDOW_S, borealtc.HOP_S, borealtc.RATE_HZ)
    np.testing.assert_array_equal(back.predict_features(seg), est.predict(w.X[: len(seg)]))
    assert borealtc.predict_us_per_window(back, w.X[:20], repeats=1) > 0.0
