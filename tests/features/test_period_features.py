"""Period features (Hoffmann et al. 2014; docs/math.md §3) against NumPy/SciPy.

The reference below is written from the spec with NumPy and SciPy only; hexfeat must
agree with it to 1e-9 relative, with an absolute floor scaled to the data for values
that are zero by cancellation.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import scipy.integrate
import scipy.signal
import scipy.stats

import hexfeat
from hexfeat.features import period as period_mod

RTOL = 1e-9
# amplitudes this close (relative to the period's largest) are a tie: lower bin first
TIE_RTOL = 1e-10


def ref_channel(x: np.ndarray, fs: float) -> np.ndarray:
    """The 19 features of one channel-period, straight from the spec."""
    x = np.asarray(x, dtype=np.float64)
    n = x.size
    constant = np.ptp(x) == 0  # m2 = 0 exactly iff all samples are equal
    if constant:
        kurt = skew = 0.0
    else:
        kurt = float(scipy.stats.kurtosis(x, fisher=False, bias=True))
        skew = float(scipy.stats.skew(x, bias=True))
    d1 = np.diff(x)
    d2 = np.diff(x, 2)
    envelope = np.abs(scipy.signal.hilbert(x))
    centred = np.zeros(n) if constant else x - x.mean()
    spec = np.abs(np.fft.rfft(centred))
    amp = 2.0 * spec[1 : n // 2 + 1] / n
    if n % 2 == 0:
        amp[-1] /= 2.0
    tol = TIE_RTOL * amp.max()
    left = amp.copy()
    peaks: list[float] = []
    for _ in range(3):
        top = np.nanmax(left)
        i = int(np.flatnonzero(left >= top - tol)[0])
        peaks += [(i + 1) * fs / n, amp[i]]
        left[i] = np.nan
    return np.array(
        [
            x.min(),
            x.max(),
            x.mean(),
            kurt,
            skew,
            np.median(x),
            np.std(x, ddof=1),
            np.abs(d1).max(),
            np.abs(d2).max(),
            np.abs(d1).mean(),
            np.abs(d2).mean(),
            scipy.integrate.trapezoid(x, dx=1.0 / fs),
            envelope.mean(),
            *peaks,
        ]
    )


def ref_period(x: np.ndarray, fs: float) -> np.ndarray:
    x2 = x.reshape(len(x), -1)
    return np.concatenate([ref_channel(x2[:, c], fs) for c in range(x2.shape[1])])


def assert_features_close(got: np.ndarray, x: np.ndarray, fs: float) -> None:
    want = ref_period(x, fs)
    assert got.shape == want.shape
    x2 = x.reshape(len(x), -1)
    n = len(x2)
    for c in range(x2.shape[1]):
        scale = max(np.abs(x2[:, c]).max(), np.finfo(float).tiny)
        atol = np.full(19, RTOL * scale)
        atol[[3, 4]] = RTOL  # kurtosis, skewness: dimensionless
        atol[11] = RTOL * scale * n / fs  # integral
        atol[[13, 15, 17]] = RTOL * fs  # frequencies
        g, w = got[19 * c : 19 * (c + 1)], want[19 * c : 19 * (c + 1)]
        bad = ~(np.abs(g - w) <= atol + RTOL * np.abs(w))
        assert not bad.any(), {
            hexfeat.PERIOD_FEATURES[j]: (g[j], w[j]) for j in np.flatnonzero(bad)
        }


LENGTHS = [6, 7, 8, 9, 16, 49, 50, 51, 64, 97, 128, 250, 1000]


@pytest.mark.parametrize("n", LENGTHS)
def test_random_one_channel(n: int) -> None:
    rng = np.random.default_rng(n)
    for fs in (50.0, 100.0, 7.5):
        x = rng.normal(size=n)
        assert_features_close(hexfeat.period_features(x, fs), x, fs)


@pytest.mark.parametrize("n", [6, 7, 50, 51])
@pytest.mark.parametrize("channels", [1, 2, 6])
def test_random_multichannel_servo_ticks(n: int, channels: int) -> None:
    rng = np.random.default_rng(100 * n + channels)
    t = np.arange(n) / 50.0
    x = (
        512.0
        + 100.0 * np.sin(2 * np.pi * t[:, None] + rng.uniform(0, 6, channels))
        + rng.normal(scale=3.0, size=(n, channels))
    )
    got = hexfeat.period_features(x, 50.0)
    assert got.shape == (19 * channels,)
    assert_features_close(got, x, 50.0)


@pytest.mark.parametrize("n", [6, 7, 8, 12, 50, 51])
def test_quantized_with_spectral_ties(n: int) -> None:
    rng = np.random.default_rng(7 * n)
    cases = [
        rng.integers(-1, 2, size=n).astype(float),
        rng.integers(0, 1024, size=n).astype(float),
        np.eye(n)[2] * 5.0,  # impulse: every amplitude equal
        np.where(np.arange(n) % 2 == 0, 1.0, -1.0),  # Nyquist only (halved for even n)
        np.where(np.arange(n) % 3 == 0, 3.0, 0.0),
        np.tile([0.0, 1.0, 0.0, -1.0], n)[:n],
    ]
    for x in cases:
        assert_features_close(hexfeat.period_features(x, 50.0), x, 50.0)


def test_impulse_ties_go_to_the_lower_bins() -> None:
    x = np.zeros(8)
    x[0] = 8.0
    f = hexfeat.period_features(x, 8.0)
    # X[k] = 8 for k = 1..4 of x - 1: a = 2 for k = 1, 2, 3 (1 at the Nyquist bin 4)
    np.testing.assert_allclose(f[13:], [1.0, 2.0, 2.0, 2.0, 3.0, 2.0], rtol=1e-12)


@pytest.mark.parametrize("value", [0.0, 3.0, 0.1, -512.25, 1e-300, 1e300])
@pytest.mark.parametrize("n", [6, 7, 50])
def test_constant_channel(value: float, n: int) -> None:
    x = np.full(n, value)
    f = hexfeat.period_features(x, 50.0)
    want = np.zeros(19)
    want[[0, 1, 2, 5]] = value
    want[11] = value * (n - 1) / 50.0
    want[12] = abs(value)
    want[[13, 15, 17]] = np.array([1, 2, 3]) * 50.0 / n
    np.testing.assert_allclose(f, want, rtol=1e-14, atol=0)
    assert f[2] == value  # the mean of a constant is the constant, exactly
    if abs(value) < 1e200:  # NumPy's std overflows on 1e300
        assert_features_close(f, x, 50.0)


def test_near_constant_follows_the_formulas() -> None:
    # spread 2^-40 around 1: far below the rounding of a naive mean's centred samples
    k = np.array([0, 1, 0, 3, 1, 0, 2], dtype=float)
    x = 1.0 + k * 2.0**-40
    f = hexfeat.period_features(x, 50.0)
    xs = [Fraction(v) for v in x]
    mean = sum(xs) / len(xs)
    m2, m3, m4 = (sum((v - mean) ** p for v in xs) / len(xs) for p in (2, 3, 4))
    assert f[3] == pytest.approx(float(m4 / m2**2), rel=1e-12)
    assert f[4] == pytest.approx(float(m3) / float(m2) ** 1.5, rel=1e-12)
    assert f[6] == pytest.approx(float(m2 * len(xs) / (len(xs) - 1)) ** 0.5, rel=1e-12)


@pytest.mark.parametrize("scale", [1e-300, 1e-150, 1e150, 1e300])
def test_huge_and_tiny_values_scale(scale: float) -> None:
    rng = np.random.default_rng(3)
    x = rng.normal(size=(40, 2))
    got = hexfeat.period_features(x * scale, 50.0)
    unit = hexfeat.period_features(x, 50.0)
    linear = np.ones(38, dtype=bool)
    for c in (0, 19):
        linear[c + np.array([3, 4, 13, 15, 17])] = False
    np.testing.assert_allclose(got[linear], unit[linear] * scale, rtol=1e-12)
    np.testing.assert_allclose(got[~linear], unit[~linear], rtol=1e-12)


def test_layout_and_one_dimensional_input() -> None:
    rng = np.random.default_rng(5)
    x = rng.normal(size=(30, 3))
    f = hexfeat.period_features(x, 50.0)
    for c in range(3):
        np.testing.assert_array_equal(
            f[19 * c : 19 * (c + 1)], hexfeat.period_features(x[:, c], 50)
        )
    np.testing.assert_array_equal(hexfeat.period_features(x[:, 0].tolist(), 50.0), f[:19])


# --- batch ----------------------------------------------------------------------------


def test_batch_equals_one_period_rows() -> None:
    rng = np.random.default_rng(11)
    x = 512 + 50 * rng.normal(size=(1000, 4))
    starts = np.array([0, 50, 100, 7, 950, 3])
    got = hexfeat.period_features_batch(x, 50.0, starts, 50)
    assert got.shape == (6, 76)
    for row, s in zip(got, starts, strict=True):
        np.testing.assert_array_equal(row, hexfeat.period_features(x[s : s + 50], 50.0))
    lengths = [50, 6, 7, 51, 50, 997]
    got = hexfeat.period_features_batch(x, 50.0, starts, lengths)
    for row, s, n in zip(got, starts, lengths, strict=True):
        np.testing.assert_array_equal(row, hexfeat.period_features(x[s : s + n], 50.0))
        assert_features_close(row, x[s : s + n], 50.0)


def test_batch_many_periods_and_empty() -> None:
    rng = np.random.default_rng(12)
    x = rng.integers(0, 1024, size=(5000, 2)).astype(float)
    starts = np.arange(0, 5000 - 50, 25)
    got = hexfeat.period_features_batch(x, 50.0, starts, 50)
    for i in (0, 17, len(starts) - 1):
        assert_features_close(got[i], x[starts[i] : starts[i] + 50], 50.0)
    assert hexfeat.period_features_batch(x, 50.0, [], 50).shape == (0, 38)


def test_batch_nan_outside_the_periods_is_fine() -> None:
    x = np.arange(40.0).reshape(20, 2) ** 1.5
    x[10, 1] = np.nan
    got = hexfeat.period_features_batch(x, 50.0, [0, 11], 8)
    assert np.isfinite(got).all()
    with pytest.raises(hexfeat.NonFiniteError, match=r"x\[:, 1\]: .* at index 10"):
        hexfeat.period_features_batch(x, 50.0, [0, 5], 8)


# --- names ----------------------------------------------------------------------------


def test_feature_names() -> None:
    assert len(hexfeat.PERIOD_FEATURES) == 19
    assert hexfeat.PERIOD_FEATURES[10] == "diff2_mean"
    # the documented order of docs/math.md §3, written out by hand
    assert hexfeat.PERIOD_FEATURES == (
        "min", "max", "mean", "kurtosis", "skewness", "median", "std",
        "diff1_max", "diff2_max", "diff1_mean", "diff2_mean", "integral", "envelope_mean",
        "peak1_freq", "peak1_amp", "peak2_freq", "peak2_amp", "peak3_freq", "peak3_amp",
    )  # fmt: skip
    names = hexfeat.period_feature_names(["knee_FL", "coxa_RR"])
    assert names == [f"{c}.{f}" for c in ("knee_FL", "coxa_RR") for f in hexfeat.PERIOD_FEATURES]
    assert names[10] == "knee_FL.diff2_mean"
    assert hexfeat.period_feature_names(("a",)) == [f"a.{f}" for f in hexfeat.PERIOD_FEATURES]
    assert hexfeat.period_feature_names([]) == []


@pytest.mark.parametrize(
    ("arg", "exc", "match"),
    [
        ("knee", hexfeat.ShapeError, "channel_names: expected a sequence"),
        (["a", 3], hexfeat.ShapeError, r"channel_names\[1\]: expected a str"),
        (["a", "a"], hexfeat.InputError, r"channel_names\[1\]: duplicate"),
        (5, hexfeat.ShapeError, "channel_names"),
    ],
)
def test_feature_names_errors(arg: object, exc: type[Exception], match: str) -> None:
    with pytest.raises(exc, match=match):
        hexfeat.period_feature_names(arg)  # type: ignore[arg-type]


# --- errors ---------------------------------------------------------------------------


def test_errors_one_period() -> None:
    x = np.ones((10, 3))
    with pytest.raises(hexfeat.TimestampError, match="x: at least 6 samples are needed, got 5"):
        hexfeat.period_features(x[:5], 50.0)
    bad = x.copy()
    bad[4, 2] = np.inf
    with pytest.raises(hexfeat.NonFiniteError, match=r"x\[:, 2\]: non-finite value inf at index 4"):
        hexfeat.period_features(bad, 50.0)
    for fs in (0.0, -50.0, np.nan, np.inf):
        with pytest.raises(hexfeat.ConfigError, match="fs"):
            hexfeat.period_features(x, fs)
    for fs in ("50", True, None, 50j):
        with pytest.raises(hexfeat.ConfigError, match="fs"):
            hexfeat.period_features(x, fs)  # type: ignore[arg-type]
    with pytest.raises(hexfeat.ShapeError, match="x: expected a 1-D or 2-D"):
        hexfeat.period_features(np.ones((8, 2, 2)), 50.0)
    with pytest.raises(hexfeat.ShapeError, match="at least one channel"):
        hexfeat.period_features(np.ones((8, 0)), 50.0)
    with pytest.raises(hexfeat.ShapeError, match="x: expected real numbers"):
        hexfeat.period_features(np.ones(8, dtype=complex), 50.0)
    with pytest.raises(hexfeat.ShapeError, match="names: expected one name per channel"):
        hexfeat.period_features(x, 50.0, names=["a", "b"])
    with pytest.raises(hexfeat.NonFiniteError, match="diff1_max overflows"):
        hexfeat.period_features(np.array([1.7e308, -1.7e308, 0, 0, 0, 0]), 50.0)
    with pytest.raises(hexfeat.NonFiniteError, match="integral overflows"):
        hexfeat.period_features(np.full(6, 1e300), 1e-300)
    # every error is a ValueError too
    with pytest.raises(ValueError):
        hexfeat.period_features(x[:2], 50.0)


def test_errors_batch() -> None:
    x = np.ones((100, 2))
    with pytest.raises(hexfeat.ShapeError, match=r"starts\[1\]: .* <= 100.* got 60 \+ 50"):
        hexfeat.period_features_batch(x, 50.0, [0, 60], 50)
    with pytest.raises(hexfeat.ShapeError, match=r"starts\[0\]: must not be negative"):
        hexfeat.period_features_batch(x, 50.0, [-1], 50)
    with pytest.raises(hexfeat.ShapeError, match="starts: expected integers"):
        hexfeat.period_features_batch(x, 50.0, [0.0, 10.0], 50)
    with pytest.raises(hexfeat.ShapeError, match="length: expected integers"):
        hexfeat.period_features_batch(x, 50.0, [0], 50.0)
    with pytest.raises(hexfeat.TimestampError, match="length: at least 6 samples"):
        hexfeat.period_features_batch(x, 50.0, [0], 5)
    with pytest.raises(hexfeat.TimestampError, match=r"length\[1\]: at least 6 samples"):
        hexfeat.period_features_batch(x, 50.0, [0, 1], [6, 5])
    with pytest.raises(hexfeat.ShapeError, match="length: expected one number or one length"):
        hexfeat.period_features_batch(x, 50.0, [0, 1], [6, 7, 8])
    with pytest.raises(hexfeat.ShapeError, match=r"length\[0\]: must not be negative"):
        hexfeat.period_features_batch(x, 50.0, [0], [-6])
    with pytest.raises(hexfeat.ConfigError, match="fs"):
        hexfeat.period_features_batch(x, 0.0, [0], 10)
    with pytest.raises(hexfeat.ShapeError, match="names"):
        hexfeat.period_features_batch(x, 50.0, [0], 10, names=["a"])
    # the output cap: refused before anything is allocated
    wide = np.zeros((6, 200))
    with pytest.raises(hexfeat.ShapeError, match="starts: expected at most"):
        hexfeat.period_features_batch(wide, 50.0, np.zeros(40_000, dtype=np.int64), 6)
    with pytest.raises(hexfeat.NonFiniteError, match=r"x\[:, 0\], period 1: feature diff1_max"):
        big = np.array([1.0] * 6 + [1.7e308, -1.7e308, 0, 0, 0, 0])
        hexfeat.period_features_batch(big, 50.0, [0, 6], 6)


# --- the caller's data ----------------------------------------------------------------


def test_inputs_unmodified_and_any_layout() -> None:
    rng = np.random.default_rng(21)
    base = rng.normal(size=(200, 6))
    x = base.copy()
    starts = np.array([0, 40, 99])
    lengths = np.array([50, 60, 101])
    s0, l0 = starts.copy(), lengths.copy()
    one = hexfeat.period_features(x[:50], 50.0)
    batch = hexfeat.period_features_batch(x, 50.0, starts, lengths)
    np.testing.assert_array_equal(x, base)
    np.testing.assert_array_equal(starts, s0)
    np.testing.assert_array_equal(lengths, l0)
    np.testing.assert_array_equal(batch[0], one)
    # read-only, Fortran-ordered, strided, float32 and integer input
    ro = base.copy()
    ro.flags.writeable = False
    np.testing.assert_array_equal(hexfeat.period_features(ro[:50], 50.0), one)
    np.testing.assert_array_equal(hexfeat.period_features(np.asfortranarray(base[:50]), 50.0), one)
    strided = np.repeat(base, 2, axis=1)[:50, ::2]
    np.testing.assert_array_equal(hexfeat.period_features(strided, 50.0), one)
    f32 = base[:50].astype(np.float32)
    np.testing.assert_array_equal(
        hexfeat.period_features(f32, 50.0), hexfeat.period_features(f32.astype(float), 50.0)
    )
    ints = rng.integers(0, 1000, size=(50, 2))
    i0 = ints.copy()
    assert_features_close(hexfeat.period_features(ints, 50), ints.astype(float), 50.0)
    np.testing.assert_array_equal(ints, i0)
    assert hexfeat.period_features_batch(x, 50.0, np.uint8([3]), np.int32([9])).shape == (1, 114)


def test_module_exports() -> None:
    assert period_mod.__all__ == [
        "PERIOD_FEATURES",
        "period_feature_names",
        "period_features",
        "period_features_batch",
    ]
    for name in period_mod.__all__:
        assert getattr(hexfeat, name) is getattr(period_mod, name)
