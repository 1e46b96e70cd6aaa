"""Period features (docs/math.md §3): hexfeat against the NumPy/SciPy reference of
tests/features/test_period_features.py, and the closest features of kymora, tsfresh and tsfel
when they are installed (each computing its equivalents of the 19 on the same series).

Cases:

1. ``period_features``: one channel-period of 50 samples (1 s at 50 Hz) through the
   Python API. Target: median <= 2 us.
2. ``period_features_batch``, one channel: 2 000 periods of 50 samples in one call; the
   per-period average is the core's cost. Target: <= 2 us per channel-period.
3. ``period_features_batch``, a walk: 18 joints x 600 periods (10 min at 50 Hz).
   Target: >= 50x the NumPy/SciPy baseline (ratio in the report).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from bench_meta import tag
from test_period_features import ref_channel, ref_period

import hexfeat

FS = 50.0
N = 50  # one 1-s period at 50 Hz
N_CYCLED = 32
N_ONE_CHANNEL = 2_000
N_JOINTS, N_PERIODS = 18, 600

ONE_CASE = "period_features: one channel-period, 50 samples -> 19 features"
CORE_CASE = "period_features_batch: 2 000 channel-periods of 50 samples"
WALK_CASE = "period_features_batch: 18 joints x 600 periods of 50 samples"

# kymora's features closest to the 19 (no integral, envelope or three peaks there)
KYMORA_FEATURES = [
    "min",
    "max",
    "mean",
    "kurtosis",
    "skewness",
    "median",
    "std",
    "mean_abs_change",
    "mean_second_derivative_central",
    "dominant_frequency",
]


# tsfresh's closest calculators (feature_calculators, one call per feature and series)
TSFRESH_FEATURES = [
    ("minimum", ()),
    ("maximum", ()),
    ("mean", ()),
    ("kurtosis", ()),
    ("skewness", ()),
    ("median", ()),
    ("standard_deviation", ()),
    ("mean_abs_change", ()),
    ("mean_second_derivative_central", ()),
    ("abs_energy", ()),
]

# tsfel's closest features (tsfel.feature_extraction.features; "fs" where it takes one):
# the integral (auc) and spectral peak (max_frequency) are there, unlike in kymora
TSFEL_FEATURES = [
    ("calc_min", False),
    ("calc_max", False),
    ("calc_mean", False),
    ("kurtosis", False),
    ("skewness", False),
    ("calc_median", False),
    ("calc_std", False),
    ("mean_abs_diff", False),
    ("auc", True),
    ("max_frequency", True),
    ("fundamental_frequency", True),
]


def _tsfresh_one():
    fc = pytest.importorskip("tsfresh.feature_extraction.feature_calculators")
    fns = [(getattr(fc, name), args) for name, args in TSFRESH_FEATURES]
    return lambda x: np.array([float(f(x, *a)) for f, a in fns])


def _tsfel_one():
    tf = pytest.importorskip("tsfel.feature_extraction.features")
    fns = [(getattr(tf, name), with_fs) for name, with_fs in TSFEL_FEATURES]
    return lambda x: np.array([float(f(x, FS) if w else f(x)) for f, w in fns])


def _walk(n_samples: int, channels: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.arange(n_samples) / FS
    phase = rng.uniform(0, 2 * np.pi, channels)
    return np.ascontiguousarray(
        512.0
        + 100.0 * np.sin(2 * np.pi * t[:, None] + phase)
        + 20.0 * np.sin(6 * np.pi * t[:, None] + 2 * phase)
        + rng.normal(scale=3.0, size=(n_samples, channels))
    )


@pytest.fixture(scope="module")
def periods() -> list[np.ndarray]:
    x = _walk(N * N_CYCLED, 1, seed=1)[:, 0]
    return [np.ascontiguousarray(x[i * N : (i + 1) * N]) for i in range(N_CYCLED)]


@pytest.fixture(scope="module")
def one_channel() -> tuple[np.ndarray, np.ndarray]:
    x = _walk(N * N_ONE_CHANNEL, 1, seed=2)
    return x, np.arange(N_ONE_CHANNEL) * N


@pytest.fixture(scope="module")
def walk() -> tuple[np.ndarray, np.ndarray]:
    x = _walk(N * N_PERIODS, N_JOINTS, seed=3)
    return x, np.arange(N_PERIODS) * N


def _cycled(fn, items):
    it = itertools.cycle(items)
    return lambda: fn(next(it), FS)


def _kymora():
    return pytest.importorskip("kymora")


# --- case 1: one channel-period ---------------------------------------------------------


def tag_one(benchmark, impl: str, label: str) -> None:
    tag(
        benchmark,
        ONE_CASE,
        impl,
        items=1,
        unit="channel-period",
        target="median ≤ 2 µs",
        target_max_median_s=2e-6,
        label=label,
    )


@pytest.mark.benchmark(group="period 1 one channel-period", min_time=0.0002, warmup=True)
def test_period_one_hexfeat(benchmark, periods):
    for x in periods[:4]:
        np.testing.assert_allclose(hexfeat.period_features(x, FS), ref_channel(x, FS), rtol=1e-9)
    tag_one(benchmark, "hexfeat", "hexfeat.period_features")
    out = benchmark(_cycled(hexfeat.period_features, periods))
    assert out.shape == (19,)


@pytest.mark.benchmark(group="period 1 one channel-period", warmup=True)
def test_period_one_baseline(benchmark, periods):
    tag_one(benchmark, "baseline", "ref_channel (NumPy/SciPy)")
    out = benchmark(_cycled(ref_channel, periods))
    assert out.shape == (19,)


@pytest.mark.benchmark(group="period 1 one channel-period", warmup=True)
def test_period_one_kymora(benchmark, periods):
    kymora = _kymora()
    tag_one(benchmark, "kymora", f"kymora.extract_features, {len(KYMORA_FEATURES)} features")
    rows = [x.reshape(1, -1) for x in periods]
    it = itertools.cycle(rows)
    out = benchmark(lambda: kymora.extract_features(next(it), features=KYMORA_FEATURES))
    assert out.shape == (1, len(KYMORA_FEATURES))


@pytest.mark.benchmark(group="period 1 one channel-period", warmup=True)
def test_period_one_tsfresh(benchmark, periods):
    one = _tsfresh_one()
    tag_one(benchmark, "tsfresh", f"tsfresh feature_calculators, {len(TSFRESH_FEATURES)} features")
    out = benchmark(_cycled(lambda x, fs: one(x), periods))
    assert out.shape == (len(TSFRESH_FEATURES),)


@pytest.mark.benchmark(group="period 1 one channel-period", warmup=True)
def test_period_one_tsfel(benchmark, periods):
    one = _tsfel_one()
    tag_one(benchmark, "tsfel", f"tsfel features, {len(TSFEL_FEATURES)} features")
    out = benchmark(_cycled(lambda x, fs: one(x), periods))
    assert out.shape == (len(TSFEL_FEATURES),)


# --- case 2: the core's per-period cost -------------------------------------------------


def tag_core(benchmark, impl: str, label: str) -> None:
    tag(
        benchmark,
        CORE_CASE,
        impl,
        items=N_ONE_CHANNEL,
        unit="channel-period",
        target="≤ 2 µs per channel-period (≥ 500 000/s)",
        target_min_rate=500_000.0,
        label=label,
    )


@pytest.mark.benchmark(group="period 2 batch, one channel", min_rounds=20, warmup=True)
def test_period_core_hexfeat(benchmark, one_channel):
    x, starts = one_channel
    tag_core(benchmark, "hexfeat", "hexfeat.period_features_batch")
    out = benchmark(hexfeat.period_features_batch, x, FS, starts, N)
    assert out.shape == (N_ONE_CHANNEL, 19)
    np.testing.assert_allclose(out[7], ref_channel(x[7 * N : 8 * N, 0], FS), rtol=1e-9)


@pytest.mark.benchmark(group="period 2 batch, one channel")
def test_period_core_baseline(benchmark, one_channel):
    x, starts = one_channel
    tag_core(benchmark, "baseline", "ref_channel per period (NumPy/SciPy)")
    out = benchmark.pedantic(
        lambda: np.stack([ref_channel(x[s : s + N, 0], FS) for s in starts]),
        rounds=3,
        iterations=1,
    )
    assert out.shape == (N_ONE_CHANNEL, 19)


@pytest.mark.benchmark(group="period 2 batch, one channel", min_rounds=20, warmup=True)
def test_period_core_kymora(benchmark, one_channel):
    kymora = _kymora()
    x, _ = one_channel
    rows = np.ascontiguousarray(x[:, 0].reshape(N_ONE_CHANNEL, N))
    tag_core(benchmark, "kymora", f"kymora.extract_features, {len(KYMORA_FEATURES)} features")
    out = benchmark(kymora.extract_features, rows, features=KYMORA_FEATURES)
    assert out.shape == (N_ONE_CHANNEL, len(KYMORA_FEATURES))


@pytest.mark.benchmark(group="period 2 batch, one channel")
@pytest.mark.parametrize("lib", ["tsfresh", "tsfel"])
def test_period_core_peers(benchmark, one_channel, lib):
    one = _tsfresh_one() if lib == "tsfresh" else _tsfel_one()
    n = len(TSFRESH_FEATURES) if lib == "tsfresh" else len(TSFEL_FEATURES)
    x, starts = one_channel
    tag_core(benchmark, lib, f"{lib}, {n} features per period")
    out = benchmark.pedantic(
        lambda: np.stack([one(x[s : s + N, 0]) for s in starts]), rounds=1, iterations=1
    )
    assert out.shape == (N_ONE_CHANNEL, n)


# --- case 3: a 10-minute walk of 18 joints ----------------------------------------------


def tag_walk(benchmark, impl: str, label: str) -> None:
    tag(
        benchmark,
        WALK_CASE,
        impl,
        items=N_JOINTS * N_PERIODS,
        unit="channel-period",
        target="≥ 50× the NumPy/SciPy baseline",
        label=label,
    )


@pytest.mark.benchmark(group="period 3 batch, 18 joints", min_rounds=10, warmup=True)
def test_period_walk_hexfeat(benchmark, walk):
    x, starts = walk
    tag_walk(benchmark, "hexfeat", "hexfeat.period_features_batch")
    out = benchmark(hexfeat.period_features_batch, x, FS, starts, N)
    assert out.shape == (N_PERIODS, N_JOINTS * 19)
    np.testing.assert_allclose(out[3], ref_period(x[3 * N : 4 * N], FS), rtol=1e-9)


@pytest.mark.benchmark(group="period 3 batch, 18 joints")
def test_period_walk_baseline(benchmark, walk):
    x, starts = walk
    tag_walk(benchmark, "baseline", "ref_period per period (NumPy/SciPy)")
    out = benchmark.pedantic(
        lambda: np.stack([ref_period(x[s : s + N], FS) for s in starts]),
        rounds=1,
        iterations=1,
    )
    assert out.shape == (N_PERIODS, N_JOINTS * 19)


@pytest.mark.benchmark(group="period 3 batch, 18 joints", min_rounds=10, warmup=True)
def test_period_walk_kymora(benchmark, walk):
    kymora = _kymora()
    x, _ = walk
    # one series per (period, joint), as kymora takes them
    rows = np.ascontiguousarray(x.reshape(N_PERIODS, N, N_JOINTS).transpose(0, 2, 1)).reshape(-1, N)
    tag_walk(benchmark, "kymora", f"kymora.extract_features, {len(KYMORA_FEATURES)} features")
    out = benchmark(kymora.extract_features, rows, features=KYMORA_FEATURES)
    assert out.shape == (N_PERIODS * N_JOINTS, len(KYMORA_FEATURES))


@pytest.mark.benchmark(group="period 3 batch, 18 joints")
@pytest.mark.parametrize("lib", ["tsfresh", "tsfel"])
def test_period_walk_peers(benchmark, walk, lib):
    one = _tsfresh_one() if lib == "tsfresh" else _tsfel_one()
    n = len(TSFRESH_FEATURES) if lib == "tsfresh" else len(TSFEL_FEATURES)
    x, starts = walk
    tag_walk(benchmark, lib, f"{lib}, {n} features per channel-period")
    out = benchmark.pedantic(
        lambda: np.stack([one(x[s : s + N, j]) for s in starts for j in range(N_JOINTS)]),
        rounds=1,
        iterations=1,
    )
    assert out.shape == (N_PERIODS * N_JOINTS, n)
