"""The one gap rule of the stream engine, by hand, for both push forms (servo rows and
sensors pushed one by one), in random chunk sizes.

The case: samples every 0.04 s from t = 0 (so ``t0 = 0``), none between 9.88 s and
11.88 s; windows of 2.7 s (N = 54 grid points at 20 Hz, the last 2.65 s after the start)
every 0.45 s, ``max_gap = 1``. With the gap's samples ``x_k = 9.88``, ``x_{k+1} = 11.88``
and ``x_{k-1} = 9.84``, ``x_{k+2} = 11.92``, window ``m`` (start ``0.45 m``) depends on
the knots ``lo - 1 ..= hi + 2`` (``lo``, ``hi`` the intervals of its first and last grid
points), so it holds the gap when ``lo <= k + 1`` (its start is before ``x_{k+2}``: ``m
<= 26``) and ``hi >= k - 1`` (its last grid point is at or after ``x_{k-1}``: ``0.45 m +
2.65 >= 9.84``, ``m >= 16``): windows 16 to 26.

Window 16's last grid point, 9.85 s, lies in ``[x_{k-1}, x_k)``: it waits for the samples
up to ``x_{k+1}`` (two after its last grid point; and the first at or after its end,
9.9 s), not for ``x_{k+2}``, so its result stands for it alone. Window 17's last grid
point, 10.3 s, lies in the gap: it waits for ``x_{k+2}``, and its result stands for the
windows 17 to 26, all that start before ``x_{k+2}``. Every other window is computed.
"""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.naive_bayes import GaussianNB

import hexfeat
from hexfeat.features.channels import MultiChannelRecording, Sensor
from hexfeat.features.featureset import FeatureSet, PeriodStats
from hexfeat.synthetic import servo_log

HOP = 0.45
#: (index, n_windows) of the gap results, derived above
WANT = [(16, 1), (17, 10)]


def _log() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t, g, a = servo_log(20.0, rate_hz=25.0, jitter_s=0.0, seed=3)
    keep = ~((t > 9.885) & (t < 11.875))
    t, g, a = t[keep], g[keep], a[keep]
    k = int(np.searchsorted(t, 9.88, side="right")) - 1
    np.testing.assert_allclose(t[k - 1 : k + 3], [9.84, 9.88, 11.88, 11.92], atol=1e-12)
    return t, g, a


def _chunks(n: int, seed: int) -> list[tuple[int, int]]:
    rng = np.random.default_rng(seed)
    out, i = [], 0
    while i < n:
        j = min(n, i + int(rng.integers(1, 40)))
        out.append((i, j))
        i = j
    return out


def _gaps(res) -> list[tuple[int, int]]:
    return [(r.index, r.n_windows) for r in res if r.reason == "gap"]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_servo_rows_by_hand(seed):
    t, g, a = _log()
    cfg = hexfeat.FeatureConfig(fs=20.0)
    X, _ = hexfeat.recording_features(t, g, a, cfg, hop=HOP, on_phase_error="skip")
    nb = GaussianNB().fit(X, np.arange(len(X)) % 2)
    model = hexfeat.GaussianNaiveBayes.from_sklearn(
        nb, feature_names=cfg.feature_names(), feature_set=cfg
    )
    stream = hexfeat.StreamingClassifier(model, hop=HOP, max_gap=1.0)
    res = []
    for i, j in _chunks(t.size, seed):
        res += stream.push(t[i:j], g[i:j], a[i:j])
    res += stream.finish()
    assert _gaps(res) == WANT
    gap = [r for r in res if r.reason == "gap"]
    assert all("servo 0" in r.message for r in gap)
    assert [r.t_start for r in gap] == pytest.approx([16 * HOP, 17 * HOP], abs=1e-12)
    assert gap[1].t_end == pytest.approx(26 * HOP + 2.7, abs=1e-12)
    # every window is accounted for, once
    assert sum(r.n_windows for r in res) == int((t[-1] - 2.7) // HOP) + 1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sensors_one_by_one_by_hand(seed):
    """The gap sensor at 25 Hz beside a 10-Hz sensor without a gap, pushed in random
    chunks interleaved by time; the other windows are ``transform_recording``'s."""
    t, g, _ = _log()
    ts = np.arange(0.0, 20.0, 0.1)
    slow = np.column_stack([np.sin(1.3 * ts), np.cos(0.7 * ts)])
    rec = MultiChannelRecording(
        [
            Sensor("goal", t, g[:, :2], ["s0", "s1"]),
            Sensor("slow", ts, slow, ["y", "z"]),
        ]
    )
    fs = FeatureSet([PeriodStats(["goal.*", "slow.y"])], rate_hz=20.0)
    X, starts = fs.transform_recording(rec, 2.7, HOP)
    nb = GaussianNB().fit(X, np.arange(len(X)) % 2)
    assert fs.names is not None
    model = hexfeat.GaussianNaiveBayes.from_sklearn(
        nb,
        feature_names=fs.names,
        feature_set=fs,
        metadata={"window_s": "2.7", "hop_s": repr(HOP)},
    )
    stream = hexfeat.StreamingClassifier(
        model, sensors={"goal": ["s0", "s1"], "slow": ["y", "z"]}, max_gap=1.0, keep_features=True
    )
    msgs = []
    for s in rec.sensors:
        for i, j in _chunks(s.t.size, seed + 10 * len(s.name)):
            msgs.append((float(s.t[j - 1]), s.name, s.t[i:j], s.data[i:j]))
    msgs.sort(key=lambda m: m[0])
    res = []
    for _, name, tt, d in msgs:
        res += stream.push(name, tt, d)
    res += stream.finish()
    assert _gaps(res) == WANT
    assert all("sensor 'goal'" in r.message for r in res if r.reason == "gap")
    assert sum(r.n_windows for r in res) == len(starts)
    for r in res:
        if not r.skipped:
            np.testing.assert_array_equal(r.features, X[r.index])
            assert r.t_start == starts[r.index]
