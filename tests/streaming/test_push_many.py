"""StreamingClassifier.push_many: several sensors' samples in one call, equal to the pushes
one by one and to the offline path (the window rule) bit for bit; every argument
checked, named, and never modified."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hexfeat
from hexfeat.errors import InputError, NonFiniteError, ShapeError, TimestampError
from hexfeat.evaluation.borealtc import borealtc_windows, export_shipped_model, read_borealtc
from hexfeat.features.channels import cut_windows

BOREAL = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"


@pytest.fixture(scope="module")
def boreal():
    runs = read_borealtc(BOREAL)
    return runs, export_shipped_model(borealtc_windows(runs))


def _sensors(rec) -> dict[str, list[str]]:
    return {s.name: list(s.channels) for s in rec.sensors}


def _ticks(rec, rng: np.random.Generator, most_s: float) -> list[dict]:
    """Every sensor's samples cut at random tick edges (0.01 .. most_s apart), one dict a
    tick holding the sensors with samples in it."""
    t0 = min(float(s.t[0]) for s in rec.sensors)
    t1 = max(float(s.t[-1]) for s in rec.sensors)
    edges = [t0]
    while edges[-1] <= t1:
        edges.append(edges[-1] + float(rng.uniform(0.01, most_s)))
    out = []
    for a, b in itertools.pairwise(edges):
        d = {}
        for s in rec.sensors:
            i, j = np.searchsorted(s.t, [a, b], side="left")
            if j > i:
                d[s.name] = (s.t[i:j], s.data[i:j])
        if d:
            out.append(d)
    return out


@settings(
    max_examples=5, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(seed=st.integers(0, 2**32 - 1), most_s=st.sampled_from([0.02, 0.3, 2.5]))
def test_borealtc_runs_in_ticks_stream_as_offline(boreal, seed, most_s):
    runs, model = boreal
    rng = np.random.default_rng(seed)
    for run in runs[:4]:
        rec = run.recording
        stream = hexfeat.StreamingClassifier(model, _sensors(rec), keep_features=True)
        res = []
        for chunks in _ticks(rec, rng, most_s):
            res += stream.push_many(chunks)
        res += stream.finish()
        seg = cut_windows(rec, 1.7, 1.7, 100.0)
        X = model.features(seg)
        Z, starts = model.feature_set.transform_recording(rec, 1.7, 1.7)
        np.testing.assert_array_equal(X, Z)
        assert [r.index for r in res] == list(range(len(seg)))
        np.testing.assert_array_equal([r.t_start for r in res], starts)
        np.testing.assert_array_equal(np.array([r.features for r in res]), X)
        assert [r.window_label for r in res] == list(model.predict(X))


def test_the_same_results_as_the_pushes_one_by_one(boreal):
    runs, model = boreal
    rec = runs[1].recording
    ticks = _ticks(rec, np.random.default_rng(4), 0.5)
    a = hexfeat.StreamingClassifier(model, _sensors(rec), 1.7, 0.45, smoothing=3)
    b = hexfeat.StreamingClassifier(model, _sensors(rec), 1.7, 0.45, smoothing=3)
    ra, rb = [], []
    for chunks in ticks:
        ra += a.push_many(chunks)
        for name, (t, d) in reversed(list(chunks.items())):  # any order
            rb += b.push(name, t, d)
    ra += a.finish()
    rb += b.finish()
    assert len(ra) == len(rb) > 20
    for x, y in zip(ra, rb, strict=True):
        assert (x.index, x.t_start, x.label, x.window_label) == (
            y.index,
            y.t_start,
            y.label,
            y.window_label,
        )
        np.testing.assert_array_equal(x.decision, y.decision)


def test_bad_arguments_are_named_and_change_nothing(boreal):
    runs, model = boreal
    rec = runs[0].recording
    imu, pro = rec.sensors
    stream = hexfeat.StreamingClassifier(model, _sensors(rec))
    t_imu, x_imu = imu.t[:50].copy(), imu.data[:50].copy()
    t_pro, x_pro = pro.t[:5].copy(), pro.data[:5].copy()
    kept = [v.copy() for v in (t_imu, x_imu, t_pro, x_pro)]

    def refused(exc, match, chunks):
        with pytest.raises(exc, match=match):
            stream.push_many(chunks)
        assert stream.buffered_rows == {"imu": 0, "pro": 0}

    refused(InputError, "chunks: expected a mapping", [("imu", t_imu, x_imu)])
    refused(InputError, r"chunks: unknown sensor 'gps'", {"imu": (t_imu, x_imu), "gps": (1, 2)})
    refused(ShapeError, r"chunks\['pro'\]: expected a pair", {"pro": (t_pro,)})
    refused(ShapeError, r"chunks\['pro'\].t: expected a 1-D", {"pro": (x_pro, x_pro)})
    refused(ShapeError, r"chunks\['imu'\].data", {"imu": (t_imu, x_imu[:, :3])})
    refused(ShapeError, r"chunks\['imu'\].data: expected real", {"imu": (t_imu, "abc")})
    bad_t = t_pro.copy()
    bad_t[2] = np.nan
    # the good imu chunk is not kept either: one transaction
    refused(
        NonFiniteError, r"chunks\['pro'\].t\[2\]", {"imu": (t_imu, x_imu), "pro": (bad_t, x_pro)}
    )
    bad_x = x_imu.copy()
    bad_x[7, 4] = np.inf
    refused(NonFiniteError, r"chunks\['imu'\].data\[7, 4\]", {"imu": (t_imu, bad_x)})
    late = t_pro[::-1].copy()
    refused(
        TimestampError, r"chunks\['pro'\].t\[1\]", {"imu": (t_imu, x_imu), "pro": (late, x_pro)}
    )
    # nothing passed was modified, and the stream takes the good chunks afterwards
    for v, k in zip((t_imu, x_imu, t_pro, x_pro), kept, strict=True):
        np.testing.assert_array_equal(v, k)
    assert stream.push_many({"imu": (t_imu, x_imu), "pro": (t_pro, x_pro)}) == []
    assert stream.buffered_rows == {"imu": 50, "pro": 5}
    assert stream.push_many({}) == []
    servo = hexfeat.StreamingClassifier(
        hexfeat.GaussianNaiveBayes.from_sklearn(
            _servo_nb(),
            feature_names=hexfeat.FeatureConfig().feature_names(),
            feature_set=hexfeat.FeatureConfig(),
        )
    )
    with pytest.raises(InputError, match="chunks: a servo stream takes rows"):
        servo.push_many({"goal": (t_imu, x_imu)})


def _servo_nb():
    from sklearn.naive_bayes import GaussianNB

    n = len(hexfeat.FeatureConfig().feature_names())
    rng = np.random.default_rng(0)
    return GaussianNB().fit(rng.normal(size=(8, n)), np.arange(8) % 2)


def test_other_array_forms_are_converted_as_push_converts_them(boreal):
    """Lists, Fortran-ordered and strided arrays go through the checked path (copied, the
    caller's untouched) and give the float64 arrays' results."""
    runs, model = boreal
    rec = runs[2].recording
    ticks = _ticks(rec, np.random.default_rng(9), 1.0)
    a = hexfeat.StreamingClassifier(model, _sensors(rec))
    b = hexfeat.StreamingClassifier(model, _sensors(rec))
    ra, rb = [], []
    for i, chunks in enumerate(ticks):
        ra += a.push_many(chunks)
        other = {}
        for name, (t, d) in chunks.items():
            forms = [
                (t.tolist(), d.tolist()),
                (t, np.asfortranarray(d)),
                (np.repeat(t, 2)[::2], d),
            ]
            other[name] = forms[i % 3]
        rb += b.push_many(other)
    ra += a.finish()
    rb += b.finish()
    assert len(ra) == len(rb) > 0
    assert [(r.index, r.t_start, r.label) for r in ra] == [
        (r.index, r.t_start, r.label) for r in rb
    ]


def test_large_chunks_give_the_results_of_small_ones(boreal):
    """A chunk above the binding's copy limit (4096 values: read in place, not copied)
    gives the results of small chunks (copied): a whole run in one call, and sensor by
    sensor, against 0.05-s ticks and the offline path's features and labels."""
    runs, model = boreal
    rec = runs[0].recording
    assert rec.sensors[0].data.size > 4096
    whole = hexfeat.StreamingClassifier(model, _sensors(rec), keep_features=True)
    by_whole = whole.push_many({s.name: (s.t, s.data) for s in rec.sensors}) + whole.finish()
    one = hexfeat.StreamingClassifier(model, _sensors(rec), keep_features=True)
    by_sensor = [r for s in rec.sensors for r in one.push(s.name, s.t, s.data)] + one.finish()
    small = hexfeat.StreamingClassifier(model, _sensors(rec), keep_features=True)
    by_tick = []
    for chunks in _ticks(rec, np.random.default_rng(3), 0.05):
        by_tick += small.push_many(chunks)
    by_tick += small.finish()
    X = model.features(cut_windows(rec, 1.7, 1.7, 100.0))
    for res in (by_whole, by_sensor, by_tick):
        assert [r.index for r in res] == list(range(len(X)))
        np.testing.assert_array_equal(np.array([r.features for r in res]), X)
        assert [r.window_label for r in res] == list(model.predict(X))
        np.testing.assert_array_equal(
            np.array([r.decision for r in res]), np.array([r.decision for r in by_tick])
        )
