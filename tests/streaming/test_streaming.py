"""The streaming classifier equals the offline path bit for bit; bad input has defined
outcomes; smoothing and the memory bound.

References: `hexfeat.recording_features` + the model's `decision_function`/`predict`
on the whole recording (the offline path is independent of the stream's buffering),
and majority votes / one-vs-one votes computed by hand in this file.
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import hexfeat
from hexfeat import synthetic
from hexfeat.errors import ConfigError, ModelError, NonFiniteError, ShapeError, TimestampError


@pytest.fixture(scope="module")
def model():
    logs, labels = synthetic.terrain_like_logs(n_per_class=1, seconds=25.0, seed=3)
    return hexfeat.train(logs, labels)


@pytest.fixture(scope="module")
def walk():
    return synthetic.servo_log(40.0, seed=11, lag_s=0.04, load_ticks=6.0, noise_ticks=1.5)


def per_servo(t, n_servos=6):
    # each servo read a little later than the previous one on the bus
    return t[:, None] + 0.0013 * np.arange(n_servos)[None, :]


def replay(stream, t, goal, actual, sizes):
    out, i, k = [], 0, 0
    while i < len(goal):
        n = sizes[k % len(sizes)]
        k += 1
        out += stream.push(t[i : i + n], goal[i : i + n], actual[i : i + n])
        i += n
    return out + stream.finish()


def assert_equals_offline(model, results, t, goal, actual, hop):
    X, starts = hexfeat.recording_features(
        t, goal, actual, model.config, hop, on_phase_error="skip"
    )
    got = [r for r in results if not r.skipped]
    assert len(starts) > 5
    assert len(got) == len(starts)
    assert [r.t_start for r in got] == starts.tolist()  # exact floats
    F = np.array([r.features for r in got])
    assert np.array_equal(F.view(np.uint64), X.view(np.uint64))
    D = np.array([r.decision for r in got])
    one_by_one = np.vstack([model.decision_function(X[i : i + 1]) for i in range(len(X))])
    assert np.array_equal(D.view(np.uint64), one_by_one.view(np.uint64))
    np.testing.assert_allclose(D, model.decision_function(X), rtol=1e-12, atol=1e-12)
    assert [r.label for r in got] == model.predict(X).tolist()
    assert all(r.t_end == r.t_start + model.config.window_s for r in got)


@given(
    sizes=st.lists(st.integers(1, 70), min_size=1, max_size=8),
    shared=st.booleans(),
    hop=st.sampled_from([0.9, 0.45, 1.7, 3.3]),
)
def test_random_chunks_equal_the_offline_path_bit_for_bit(model, walk, sizes, shared, hop):
    t, goal, actual = walk
    tt = t if shared else per_servo(t)
    stream = hexfeat.StreamingClassifier(model, hop=hop, keep_features=True)
    results = replay(stream, tt, goal, actual, sizes)
    assert_equals_offline(model, results, tt, goal, actual, hop)
    # results come in window order, each window once
    idx = [r.index for r in results]
    assert idx == sorted(set(idx))


def test_epoch_timestamps_and_one_sample_pushes(model, walk):
    t, goal, actual = walk
    t = t + 1.7e9
    stream = hexfeat.StreamingClassifier(model, keep_features=True)
    results = []
    for i in range(len(t)):
        results += stream.push(t[i : i + 1], goal[i : i + 1], actual[i : i + 1])
    results += stream.finish()
    assert_equals_offline(model, results, t, goal, actual, model.config.gait_period)


def test_finish_adds_the_windows_at_the_recording_end(model, walk):
    t, goal, actual = walk
    stream = hexfeat.StreamingClassifier(model)
    online = stream.push(t, goal, actual)
    _, starts = hexfeat.recording_features(t, goal, actual, model.config, on_phase_error="skip")
    tail = stream.finish()
    # Online, a window waits for two samples after its last grid point.
    assert [r.t_start for r in online + tail] == starts.tolist()
    assert all(r.t_start + 2.69 < t[-2] for r in online)
    with pytest.raises(ConfigError, match="reset"):
        stream.push(t[:2], goal[:2], actual[:2])
    stream.reset()
    assert stream.buffered_rows == 0
    assert [r.t_start for r in stream.push(t, goal, actual)] == [r.t_start for r in online]


def test_memory_stays_bounded_over_a_long_stream(model):
    t, goal, actual = synthetic.servo_log(900.0, seed=5)
    stream = hexfeat.StreamingClassifier(model, hop=0.3)
    caps, n_results = [], 0
    window_rows = int(np.ceil(stream.window_s * 20 * 1.1))
    for i in range(0, len(t), 37):
        n_results += len(stream.push(t[i : i + 37], goal[i : i + 37], actual[i : i + 37]))
        caps.append(stream.capacity_rows)
        assert stream.buffered_rows <= window_rows + 4 + 37
    assert n_results > 2900
    assert len(set(caps[5:])) == 1
    assert caps[-1] <= 2 * (window_rows + 4 + 37)


def test_duplicates_are_dropped_and_late_samples_refused(model, walk):
    t, goal, actual = walk
    ref = hexfeat.StreamingClassifier(model).push(t, goal, actual)
    stream = hexfeat.StreamingClassifier(model)
    got = stream.push(t[:100], goal[:100], actual[:100])
    got += stream.push(t[99:], goal[99:], actual[99:])  # row 99 again
    assert stream.duplicates == 1
    assert [(r.t_start, r.label) for r in got] == [(r.t_start, r.label) for r in ref]

    stream = hexfeat.StreamingClassifier(model)
    stream.push(t[:100], goal[:100], actual[:100])
    before = stream.buffered_rows
    changed = actual[99:101].copy()
    changed[0, 2] += 1.0
    with pytest.raises(TimestampError, match="nothing of this chunk was ingested"):
        stream.push(t[99:101], goal[99:101], changed)
    with pytest.raises(TimestampError, match=r"t\[1\]"):
        stream.push(t[[100, 50]], goal[:2], actual[:2])
    with pytest.raises(NonFiniteError, match=r"t"):
        stream.push(np.array([np.nan]), goal[:1], actual[:1])
    assert stream.buffered_rows == before
    # the stream goes on where it was
    assert stream.push(t[100:], goal[100:], actual[100:])


def test_shapes_are_checked(model, walk):
    t, goal, actual = walk
    stream = hexfeat.StreamingClassifier(model)
    with pytest.raises(ShapeError, match="goal"):
        stream.push(t[:5], goal[:5, :4], actual[:5, :4])
    with pytest.raises(ShapeError, match="actual"):
        stream.push(t[:5], goal[:5], actual[:4])
    with pytest.raises(ShapeError, match="t"):
        stream.push(t[:4], goal[:5], actual[:5])
    stream.push(t[:5], goal[:5], actual[:5])
    with pytest.raises(ShapeError, match="earlier chunks"):
        stream.push(per_servo(t[5:9]), goal[5:9], actual[5:9])
    assert stream.push(t[:0], goal[:0], actual[:0]) == []


def test_models_without_a_config_or_not_models_are_refused(model):
    from hexfeat import _native

    n = model._native
    no_cfg = hexfeat.LinearOvoSvm(
        _native.LinearOvoSvm(n.classes, n.coef, n.intercept, n.scaler_mean, n.scaler_scale)
    )
    with pytest.raises(ModelError, match="feature config"):
        hexfeat.StreamingClassifier(no_cfg)
    with pytest.raises(ModelError, match="model"):
        hexfeat.StreamingClassifier("terrain.json")
    with pytest.raises(ConfigError, match="hop"):
        hexfeat.StreamingClassifier(model, hop=0.0)
    with pytest.raises(ConfigError, match="smoothing"):
        hexfeat.StreamingClassifier(model, smoothing=("median", 3))
    with pytest.raises(ConfigError, match="smoothing"):
        hexfeat.StreamingClassifier(model, smoothing=0)


def test_non_finite_readings_skip_only_the_windows_that_use_them(model, walk):
    t, goal, actual = walk
    actual = actual.copy()
    k = 300  # t ~ 15 s
    actual[k, 4] = np.nan
    stream = hexfeat.StreamingClassifier(model)
    results = replay(stream, t, goal, actual, [23])
    bad = [r for r in results if r.skipped]
    assert bad and all(r.reason == "non_finite" for r in bad)
    assert all("servo 4" in r.message for r in bad)
    # exactly the windows whose knots (one sample either side of the grid) reach row k
    for r in results:
        uses = t[k - 2] < r.t_start + 2.69 and r.t_start < t[k + 1]
        assert r.skipped == uses, r


def test_a_gap_gives_one_skipped_result_for_the_windows_across_it(model, walk):
    t, goal, actual = walk
    keep = (t < 12.0) | (t > 17.0)  # 5 s without samples, longer than a window
    t, goal, actual = t[keep], goal[keep], actual[keep]
    stream = hexfeat.StreamingClassifier(model)
    results = replay(stream, t, goal, actual, [40])
    gaps = [r for r in results if r.reason == "gap"]
    assert len(gaps) == 1
    g = gaps[0]
    after = t[t > 17.0]
    hop, t0 = stream.hop, t[0]
    m = np.arange(200)
    starts = t0 + m * hop
    spans = (starts < after[1]) & (starts + 2.69 >= t[t < 12.0][-1] - 0.1)
    assert g.n_windows == int(spans.sum())
    assert g.t_start == starts[spans][0]
    assert "no samples between" in g.message
    # every window start appears once: classified, or inside the gap's result
    covered = sorted(
        [r.index for r in results if r.reason != "gap"]
        + list(range(g.index, g.index + g.n_windows))
    )
    assert covered == list(range(covered[-1] + 1))
    # windows clear of the gap are the offline ones
    X, s = hexfeat.recording_features(t, goal, actual, model.config, on_phase_error="skip")
    clear = {r.t_start: r.label for r in results if not r.skipped}
    for i, st_ in enumerate(s):
        if st_ in clear:
            assert clear[st_] == model.predict(X[i : i + 1])[0]


def test_a_stalled_servo_and_a_robot_standing_still(model, walk):
    t, goal, actual = walk
    actual = actual.copy()
    actual[200:320, 3] = actual[200, 3]  # servo 3 frozen for 6 s
    stream = hexfeat.StreamingClassifier(model)
    results = replay(stream, t, goal, actual, [50])
    stalled = [r for r in results if r.reason == "stalled"]
    assert stalled and all("servo 3" in r.message for r in stalled)
    for r in stalled:
        assert t[200] <= r.t_start and r.t_start + 2.69 <= t[320]

    # standing still: the goal holds, the servos jitter around it
    still = np.repeat(goal[:1], len(t), axis=0)
    jitter = np.random.default_rng(0).integers(-1, 2, still.shape)
    results = hexfeat.StreamingClassifier(model).push(t, still, still + jitter)
    assert results and all(r.reason == "phase" for r in results)


def majority_by_hand(labels, k):
    out = []
    for i in range(len(labels)):
        last = labels[max(0, i - k + 1) : i + 1]
        counts = Counter(last)
        best = max(counts.values())
        out.append(next(c for c in reversed(last) if counts[c] == best))
    return out


def ovo_vote(classes, pairs, d):
    if len(classes) == 2:
        return classes[int(d[0] >= 0)]
    votes = np.zeros(len(classes), int)
    for (i, j), v in zip(pairs, d, strict=True):
        votes[i if v > 0 else j] += 1
    return classes[int(np.argmax(votes))]


@pytest.mark.parametrize("k", [1, 3, 5])
def test_smoothing_against_hand_computed_votes(model, k):
    logs, _ = synthetic.terrain_like_logs(n_per_class=1, seconds=12.0, seed=21)
    t = np.concatenate([lg[0] + 12.5 * i for i, lg in enumerate(logs)])
    goal = np.concatenate([lg[1] for lg in logs])
    actual = np.concatenate([lg[2] for lg in logs])
    plain = hexfeat.StreamingClassifier(model, hop=0.45).push(t, goal, actual)
    own = [r.window_label for r in plain if not r.skipped]
    assert len(set(own)) > 1
    smooth = hexfeat.StreamingClassifier(model, hop=0.45, smoothing=k).push(t, goal, actual)
    got = [r.label for r in smooth if not r.skipped]
    assert [r.window_label for r in smooth if not r.skipped] == own
    assert got == majority_by_hand(own, k)

    summed = hexfeat.StreamingClassifier(model, hop=0.45, smoothing=("sum", k))
    got = [r.label for r in summed.push(t, goal, actual) if not r.skipped]
    D = [r.decision for r in plain if not r.skipped]
    expect = []
    for i in range(len(D)):
        acc = np.zeros_like(D[0])
        for d in D[max(0, i - k + 1) : i + 1]:
            acc = acc + d
        expect.append(ovo_vote(list(model.classes_), model.pairs, acc))
    assert got == expect


def test_nothing_the_user_passed_is_modified(model, walk):
    t, goal, actual = walk
    copies = [a.copy() for a in walk]
    hexfeat.StreamingClassifier(model).push(t, goal, actual)
    for a, b in zip(walk, copies, strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("kind", ["rbf", "naive_bayes"])
def test_kernel_and_naive_bayes_models_stream_as_they_predict_offline(walk, kind):
    """Any exported model streams: an RBF SVM and Gaussian naive Bayes trained with
    scikit-learn on window features give online what scikit-learn gives offline."""
    from sklearn.naive_bayes import GaussianNB
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    logs, labels = synthetic.terrain_like_logs(n_per_class=1, seconds=25.0, seed=3)
    config = hexfeat.FeatureConfig()
    rows, ys = [], []
    for (t, goal, actual), label in zip(logs, labels, strict=True):
        X, _ = hexfeat.recording_features(t, goal, actual, config, on_phase_error="skip")
        rows.append(X)
        ys += [label] * len(X)
    X_train, y_train = np.vstack(rows), np.array(ys)
    if kind == "rbf":
        est = make_pipeline(StandardScaler(), SVC(kernel="rbf", gamma="auto")).fit(X_train, y_train)
        exported = hexfeat.KernelOvoSvm.from_sklearn(est, feature_set=config)
    else:
        est = make_pipeline(StandardScaler(), GaussianNB()).fit(X_train, y_train)
        exported = hexfeat.GaussianNaiveBayes.from_sklearn(est, feature_set=config)
    t, goal, actual = walk
    results = replay(hexfeat.StreamingClassifier(exported), t, goal, actual, [7, 13, 1, 40])
    X, starts = hexfeat.recording_features(t, goal, actual, config, on_phase_error="skip")
    got = [r for r in results if not r.skipped]
    assert [r.t_start for r in got] == starts.tolist()
    assert [r.label for r in got] == est.predict(X).tolist()
    scores = est.predict_proba(X) if kind == "naive_bayes" else None
    if scores is not None:
        np.testing.assert_allclose([r.decision for r in got], scores, rtol=1e-9, atol=1e-12)


def test_a_mujoco_simulated_walk_streams_as_it_is_classified_offline(model):
    """The equality on the simulator's recordings (MuJoCo physics, AX-12 emulation,
    jittered per-servo bus reads), in bus-sized chunks of a few reads."""
    pytest.importorskip("mujoco")
    from hexfeat.sim.simulate import simulate_location
    from hexfeat.sim.terrain import draw_location

    rec = simulate_location(draw_location("grass", 0, seed=5), 12.0, seed=21)
    assert rec.t.ndim == 2  # per-servo timestamps, as the bus reads them
    stream = hexfeat.StreamingClassifier(model, keep_features=True)
    results = replay(stream, rec.t, rec.goal, rec.actual, [1, 3, 6])
    assert_equals_offline(model, results, rec.t, rec.goal, rec.actual, model.config.gait_period)
