"""Feature sets: layout and names, serialisation, name checks, and the phase-bin and
spectrum blocks over an arbitrary channel against NumPy written here from docs/math.md §1."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexfeat.errors import (
    ConfigError,
    EmptyPhaseBinError,
    InputError,
    ModelError,
    ModelFormatError,
    NonFiniteError,
    ShapeError,
)
from hexfeat.features.channels import MultiChannelRecording, Segments, Sensor, cut_windows
from hexfeat.features.featureset import (
    FeatureSet,
    PeriodStats,
    PhaseBins,
    Spectrum,
    phase_bin_features,
    spectrum_features,
)
from hexfeat.features.period import PERIOD_FEATURES

RATE = 100.0


def _recording(seconds: float = 5.4, seed: int = 0) -> MultiChannelRecording:
    rng = np.random.default_rng(seed)
    t = np.arange(round(seconds * RATE) + 1) / RATE
    hip = -np.cos(2 * np.pi * (t - 0.3) / 0.9)  # minima at 0.3 + 0.9 j s
    knee = rng.normal(size=t.size)
    imu = rng.normal(size=(t.size, 2))
    return MultiChannelRecording(
        [
            Sensor("leg", t, np.column_stack([hip, knee]), ["hip_FL", "knee_FL"]),
            Sensor("imu", t, imu, ["wx", "ay"]),
        ]
    )


def _ref_phase(n: int, minima: list[int], t_nominal: float) -> np.ndarray:
    """Phase of docs/math.md §1 step 3, with the minima given."""
    phi = np.full(n, np.nan)
    d = np.diff(minima)
    big_t = float(np.median(d)) if len(minima) > 1 else t_nominal
    for j in range(len(minima) - 1):
        k = np.arange(minima[j], minima[j + 1])
        phi[k] = 360.0 * (k - minima[j]) / d[j]
    k = np.arange(0, minima[0])
    phi[k] = 360.0 * (k - (minima[0] - big_t)) / big_t
    k = np.arange(minima[-1], n)
    phi[k] = 360.0 * (k - minima[-1]) / big_t
    phi[(phi < 0) | (phi >= 360)] = np.nan
    return phi


def _ref_phase_bins(x: np.ndarray, phi: np.ndarray, n_bins: int) -> np.ndarray:
    out = []
    used = ~np.isnan(phi)
    b = np.minimum(np.floor(phi[used] * n_bins / 360).astype(int), n_bins - 1)
    v = x[used]
    for j in range(n_bins):
        s = np.sort(v[b == j])
        m = s.size
        med = s[m // 2] if m % 2 else 0.5 * (s[m // 2 - 1] + s[m // 2])
        mean = s.sum() / m
        std = np.sqrt(((s - mean) ** 2).sum() / (m - 1)) if m > 1 else 0.0
        out += [s[0], s[-1], mean, med, std]
    return np.array(out)


def _ref_spectrum(x: np.ndarray, fs: float, k_bins: int) -> tuple[np.ndarray, list[float]]:
    n = x.size
    idx = np.arange(n)
    w = 0.54 - 0.46 * np.cos(2 * np.pi * idx / (n - 1))
    k = np.arange(k_bins)
    dft = np.exp(-2j * np.pi * np.outer(k, idx) / n) @ (w * x)  # the DFT by its definition
    a = np.abs(dft) / w.sum()
    a[1:] *= 2
    f = k * fs / n
    p = a / a.sum()
    mu = (f * p).sum()
    sd = np.sqrt(((f - mu) ** 2 * p).sum())
    shape = [mu, sd, ((f - mu) ** 3 * p).sum() / sd**3, ((f - mu) ** 4 * p).sum() / sd**4]
    return a, [*shape, float((a**2).sum())]


def test_layout_and_names_channel_dot_feature() -> None:
    seg = cut_windows(_recording(), 2.7)
    fs = FeatureSet(
        [
            PeriodStats(channels=["imu.*"]),
            PhaseBins(channels=["leg.knee_*"], reference="leg.hip_FL", n_bins=16),
            Spectrum(channels=["imu.ay", "leg.knee_FL"], n_bins=25),
        ],
        rate_hz=RATE,
    )
    X, names = fs.transform(seg)
    n_expected = 2 * 19 + 16 * 5 + 2 * (25 + 5)
    assert X.shape == (len(seg), n_expected) == (2, 178)
    assert names[:19] == [f"imu.wx.{f}" for f in PERIOD_FEATURES]
    assert names[19] == "imu.ay.min"
    assert names[38:43] == [
        f"leg.knee_FL.phase00.{s}" for s in ("min", "max", "mean", "median", "std")
    ]
    assert names[38 + 80] == "imu.ay.amp00"
    assert names[38 + 80 + 25] == "leg.knee_FL.amp00"
    assert names[-10:] == [
        "imu.ay.spectral_centroid", "imu.ay.spectral_spread",
        "imu.ay.spectral_skewness", "imu.ay.spectral_kurtosis",
        "leg.knee_FL.spectral_centroid", "leg.knee_FL.spectral_spread",
        "leg.knee_FL.spectral_skewness", "leg.knee_FL.spectral_kurtosis",
        "imu.ay.energy", "leg.knee_FL.energy",
    ]  # fmt: skip
    assert len(set(names)) == len(names)
    # period stats: the simple ones by NumPy
    w = seg.x[seg.starts[1] : seg.starts[1] + seg.lengths[1], seg.channels.index("imu.ay")]
    np.testing.assert_allclose(X[1, 19:22], [w.min(), w.max(), w.mean()], rtol=1e-12)
    np.testing.assert_allclose(X[1, 19 + 6], w.std(ddof=1), rtol=1e-12)


def test_phase_bins_over_an_arbitrary_channel_match_numpy() -> None:
    rec = _recording()
    seg = cut_windows(rec, 2.7)
    fs = FeatureSet([PhaseBins(["leg.knee_FL"], reference="leg.hip_FL", n_bins=16)])
    X, _ = fs.transform(seg)
    ki = seg.channels.index("leg.knee_FL")
    for i, s in enumerate(seg.starts.tolist()):
        n = int(seg.lengths[i])
        # minima of -cos(2π (t - 0.3)/0.9) at 0.3 + 0.9 j s, window-relative samples
        cyc = ((np.arange(s, s + n) / RATE - 0.3) / 0.9) % 1.0
        at_min = np.isclose(cyc, 0.0) | np.isclose(cyc, 1.0)
        minima = [int(m) for m in np.flatnonzero(at_min)]
        minima = [m for m in minima if 1 <= m <= n - 2]
        phi = _ref_phase(n, minima, 0.9 * RATE)
        want = _ref_phase_bins(seg.x[s : s + n, ki], phi, 16)
        np.testing.assert_allclose(X[i], want, rtol=1e-12, atol=1e-12)


def test_spectrum_over_an_arbitrary_channel_matches_numpy() -> None:
    seg = cut_windows(_recording(seed=4), 1.7)
    fs = FeatureSet([Spectrum(["imu.wx"], n_bins=25)], rate_hz=RATE)
    X, names = fs.transform(seg)
    assert names[:2] == ["imu.wx.amp00", "imu.wx.amp01"] and names[-1] == "imu.wx.energy"
    ci = seg.channels.index("imu.wx")
    for i, s in enumerate(seg.starts.tolist()):
        x = seg.x[s : s + int(seg.lengths[i]), ci]
        a, rest = _ref_spectrum(x, RATE, 25)
        np.testing.assert_allclose(X[i, :25], a, rtol=1e-10, atol=1e-13)
        np.testing.assert_allclose(X[i, 25:], rest, rtol=1e-10)
    with pytest.raises(ConfigError, match="n_bins"):
        FeatureSet([Spectrum(["imu.wx"], n_bins=100)]).transform(seg)


def test_to_dict_from_dict_round_trip_through_json() -> None:
    fs = FeatureSet(
        [
            PeriodStats(["imu.*"]),
            PhaseBins(["leg.*"], "leg.hip_FL", n_bins=8),
            Spectrum(["imu.wx"], 10),
        ],
        rate_hz=RATE,
    )
    X, names = fs.transform(cut_windows(_recording(), 2.7))
    d = json.loads(json.dumps(fs.to_dict()))
    assert d["names"] == names and d["rate_hz"] == RATE
    assert [e["kind"] for e in d["extractors"]] == ["PeriodStats", "PhaseBins", "Spectrum"]
    back = FeatureSet.from_dict(d)
    assert back == fs
    X2, names2 = back.transform(cut_windows(_recording(), 2.7))
    assert names2 == names
    np.testing.assert_array_equal(X2, X)
    with pytest.raises(ModelFormatError, match="unknown kind"):
        FeatureSet.from_dict({**d, "extractors": [{"kind": "Wavelets", "channels": ["x"]}]})
    with pytest.raises(ModelFormatError, match="format"):
        FeatureSet.from_dict({"extractors": []})


def test_check_names_refuses_another_feature_set() -> None:
    seg = cut_windows(_recording(), 2.7)
    a = FeatureSet([PeriodStats(["imu.*"])])
    b = FeatureSet([PeriodStats(["imu.ay", "imu.wx"])])
    _, na = a.transform(seg)
    _, nb = b.transform(seg)
    a.check_names(na)
    with pytest.raises(
        ModelError, match=r"feature 0 is 'imu\.ay\.min', this feature set has 'imu\.wx\.min'"
    ):
        a.check_names(nb)
    with pytest.raises(ModelError, match="got 19 features, this feature set has 38"):
        a.check_names(na[:19])
    # the same set on a recording whose channels give other names is refused
    other = MultiChannelRecording(
        [Sensor("imu", np.arange(300) / RATE, np.zeros((300, 1)), ["wx"])]
    )
    with pytest.raises(ModelError):
        a.transform(cut_windows(other, 1.0))


def test_bad_arguments_are_clear_errors() -> None:
    seg = cut_windows(_recording(), 2.7)
    with pytest.raises(InputError, match=r"pattern 'gps\.\*' matches no channel"):
        FeatureSet([PeriodStats(["gps.*"])]).transform(seg)
    with pytest.raises(InputError, match=r"expects 50\.0 Hz"):
        FeatureSet([PeriodStats(["imu.*"])], rate_hz=50).transform(seg)
    with pytest.raises(InputError, match="channels"):
        PeriodStats("imu.*")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="n_bins"):
        Spectrum(["imu.wx"], n_bins=0)
    with pytest.raises(InputError, match=r"'imu\.wx\.min' is computed twice"):
        FeatureSet([PeriodStats(["imu.*"]), PeriodStats(["imu.wx"])]).transform(seg)
    assert isinstance(seg, Segments)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(40, 300),
    c=st.integers(1, 4),
    n_bins=st.integers(1, 8),
)
def test_phase_bin_features_of_random_channels_match_the_reference(seed, n, c, n_bins) -> None:
    """Random channels and phases (some NaN, negative or >= 360: unused) against the
    NumPy reference, and the inputs left as they were."""
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, c)) * 10.0 ** rng.integers(-3, 4)
    phi = rng.uniform(-20.0, 380.0, n)
    phi[rng.random(n) < 0.1] = np.nan
    phi[: n_bins * 2] = (np.arange(n_bins * 2) % n_bins + 0.5) * 360.0 / n_bins  # no bin empty
    x0, phi0 = x.copy(), phi.copy()
    got = phase_bin_features(x, phi, n_bins)
    ref_phi = np.where((phi >= 0) & (phi < 360), phi, np.nan)
    want = np.concatenate([_ref_phase_bins(x[:, j], ref_phi, n_bins) for j in range(c)])
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(x).max())
    np.testing.assert_array_equal(x, x0)
    np.testing.assert_array_equal(phi, phi0)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(8, 400), c=st.integers(1, 3))
def test_spectrum_features_of_random_channels_match_the_reference(seed, n, c) -> None:
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, c)) + rng.normal(size=c)
    k = int(rng.integers(1, n // 2 + 2))
    fs = float(rng.uniform(1.0, 500.0))
    got = spectrum_features(x, fs, k)
    with np.errstate(invalid="ignore", divide="ignore"):  # one bin: no spread
        refs = [_ref_spectrum(x[:, j], fs, k) for j in range(c)]
    amps = np.concatenate([a for a, _ in refs])
    rest = np.array([r for _, r in refs])
    np.testing.assert_allclose(got[: c * k], amps, rtol=1e-9, atol=1e-12)
    if k > 1:  # one bin has no spread: the reference divides by zero there
        np.testing.assert_allclose(
            got[c * k : c * k + 4 * c], rest[:, :4].reshape(-1), rtol=1e-8, atol=1e-9
        )
    np.testing.assert_allclose(got[c * k + 4 * c :], rest[:, 4], rtol=1e-9)


def test_block_functions_refuse_bad_input() -> None:
    x = np.ones((10, 2))
    phi = np.linspace(0, 359, 10)
    with pytest.raises(EmptyPhaseBinError, match="phase bin 2 of 3 received no sample"):
        phase_bin_features(x, np.where(phi < 240, phi, np.nan), 3)
    bad = x.copy()
    bad[3, 1] = np.nan
    with pytest.raises(NonFiniteError, match="x: non-finite value NaN at index 7"):
        phase_bin_features(bad, phi, 2)
    with pytest.raises(ShapeError, match="phase_deg"):
        phase_bin_features(x, phi[:5], 2)
    with pytest.raises(ConfigError, match="n_bins"):
        phase_bin_features(x, phi, 0)
    with pytest.raises(ConfigError, match="n_bins: 7 frequency bins need at least 12 samples"):
        spectrum_features(x, 100.0, 7)
    with pytest.raises(InputError, match="fs"):
        spectrum_features(x, -1.0, 2)
    with pytest.raises(NonFiniteError):
        spectrum_features(bad, 100.0, 2)
    # one channel as a 1-D array
    np.testing.assert_array_equal(
        spectrum_features(x[:, 0], 100.0, 3), spectrum_features(x[:, :1], 100.0, 3)
    )
