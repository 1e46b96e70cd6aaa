"""Period features of Hoffmann et al. 2014 (docs/math.md §3), computed in Rust.

One gait period of one channel, ``x[0..n-1]`` sampled uniformly at ``fs`` Hz
(``n >= 6``; 50 Hz and one 1-s gait cycle in the paper), gives 19 features, in this
order and with these name suffixes:

================  ============================================================
``min``           minimum
``max``           maximum
``mean``          mean
``kurtosis``      ``m4 / m2**2`` (central moments with ``1/n``; not excess)
``skewness``      ``m3 / m2**1.5``; kurtosis and skewness are 0 when ``m2 = 0``
``median``        median (mean of the two middle values for even ``n``)
``std``           standard deviation with ``n - 1``
``diff1_max``     ``max |Δx|`` (``numpy.diff(x)``)
``diff2_max``     ``max |Δ²x|`` (``numpy.diff(x, 2)``)
``diff1_mean``    ``mean |Δx|``
``diff2_mean``    ``mean |Δ²x|``
``integral``      trapezoidal integral with spacing ``1/fs`` (unit of x times s)
``envelope_mean`` mean of the Hilbert envelope ``|x + i·H(x)|`` (FFT of length
                  ``n``, as ``scipy.signal.hilbert``)
``peak1_freq``    frequency ``k·fs/n`` (Hz) of the largest amplitude of the
                  one-sided spectrum of ``x - mean(x)`` over bins ``k = 1..n//2``,
                  ``a[k] = 2|X[k]|/n`` (``|X[k]|/n`` at ``k = n/2`` for even ``n``)
``peak1_amp``     that amplitude (unit of x)
``peak2_freq``,   the second largest
``peak2_amp``
``peak3_freq``,   the third largest
``peak3_amp``
================  ============================================================

Channels follow one another, 19 features each; the name of feature ``j`` of channel
``c`` is ``f"{channel_names[c]}.{PERIOD_FEATURES[j]}"`` (e.g. ``knee_FL.diff2_mean``),
see :func:`period_feature_names`.

Edge cases, decided here:

* A channel whose samples are all equal has ``m2 = 0`` exactly (kurtosis and
  skewness 0, std 0), an all-zero spectrum and so peaks at ``k = 1, 2, 3`` with
  amplitude 0. Any other channel follows the formulas literally, however small its
  spread: a channel that varies only in its last digits (``m2`` tiny but not 0) gets
  kurtosis and skewness computed from those digits.
* Spectral amplitudes within ``1e-10`` times the period's largest amplitude count as
  equal (FFT implementations round a true tie differently); of equal amplitudes the
  lower bin comes first.
* ``n < 6``: :class:`~hexfeat.TimestampError` (too few samples); NaN or infinity in a
  sample used: :class:`~hexfeat.NonFiniteError` naming the channel and the sample; a
  feature too large for float64 (e.g. ``max |Δx|`` of ``±1.7e308``):
  :class:`~hexfeat.NonFiniteError` naming the feature; ``fs`` not a positive finite
  number: :class:`~hexfeat.ConfigError`.

The caller's arrays are never modified.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import F64, as_f64
from hexfeat.errors import ConfigError, InputError, ShapeError, TimestampError

__all__ = [
    "PERIOD_FEATURES",
    "period_feature_names",
    "period_features",
    "period_features_batch",
]

Array = npt.NDArray[np.float64]

PERIOD_FEATURES: tuple[str, ...] = tuple(
    name.split(".", 1)[1] for name in _native.period_feature_names(["x"])
)
"""The 19 feature-name suffixes, in layout order."""

MIN_PERIOD_SAMPLES = 6


def _fs(fs: Any) -> float:
    if type(fs) is float:  # the common case, without the slower ABC check
        return fs
    if isinstance(fs, (bool, np.bool_)) or not isinstance(fs, numbers.Real):
        raise ConfigError(f"fs: expected a sampling rate in Hz (a real number), got {fs!r}")
    return float(fs)


def _signal(x: Any) -> Array:
    """``x`` as a C-contiguous float64 ``(n, C)`` array (a 1-D ``x`` is one channel)."""
    if type(x) is np.ndarray and x.ndim == 2 and x.dtype is F64 and x.flags.c_contiguous:
        arr = x
    else:
        arr = as_f64("x", x, (1, 2))
    if arr.ndim == 1:
        arr = arr.reshape(-1, 1)
    if arr.shape[1] == 0:
        raise ShapeError(f"x: expected at least one channel, got shape {arr.shape}")
    return arr


def _check_names(names: Sequence[str] | None, n_channels: int) -> None:
    if names is None:
        return
    checked = _channel_names(names)
    if len(checked) != n_channels:
        raise ShapeError(
            f"names: expected one name per channel of x ({n_channels}), got {len(checked)}"
        )


def _channel_names(channel_names: Any) -> list[str]:
    if isinstance(channel_names, (str, bytes)):
        raise ShapeError(
            f"channel_names: expected a sequence of channel names, got the string "
            f"{channel_names!r} (wrap it in a list)"
        )
    try:
        names = list(channel_names)
    except TypeError:
        raise ShapeError(
            f"channel_names: expected a sequence of str, got {type(channel_names).__name__}"
        ) from None
    seen: set[str] = set()
    for i, name in enumerate(names):
        if not isinstance(name, str):
            raise ShapeError(f"channel_names[{i}]: expected a str, got {name!r}")
        if name in seen:
            raise InputError(f"channel_names[{i}]: duplicate channel name {name!r}")
        seen.add(name)
    return names


def _indices(arg: str, value: Any) -> npt.NDArray[np.int64]:
    """A 1-D array of non-negative integers (bools and floats refused)."""
    arr = np.asarray(value)
    if arr.size == 0 and arr.dtype.kind in "fiu":
        arr = arr.astype(np.int64)  # [] reads as float64
    if arr.dtype.kind not in "iu":
        raise ShapeError(f"{arg}: expected integers (sample indices), got dtype {arr.dtype}")
    if arr.ndim > 1:
        raise ShapeError(f"{arg}: expected a 1-D array of integers, got shape {arr.shape}")
    arr = arr.reshape(-1)
    if arr.dtype.kind == "u" and arr.size and int(arr.max()) > np.iinfo(np.int64).max:
        raise ShapeError(f"{arg}: value {int(arr.max())} is too large")
    bad = np.flatnonzero(arr < 0)
    if bad.size:
        i = int(bad[0])
        raise ShapeError(f"{arg}[{i}]: must not be negative, got {int(arr[i])}")
    return np.ascontiguousarray(arr, dtype=np.int64)


def period_feature_names(channel_names: Sequence[str]) -> list[str]:
    """The ``19 * len(channel_names)`` feature names ``CHANNEL.FEATURE``, channel after
    channel (e.g. ``knee_FL.diff2_mean``); suffixes as in :data:`PERIOD_FEATURES`.

    Raises :class:`~hexfeat.ShapeError` when ``channel_names`` is a bare string or holds
    a non-string and :class:`~hexfeat.InputError` for a duplicate name.
    """
    return _native.period_feature_names(_channel_names(channel_names))


def period_features(x: Any, fs: float, names: Sequence[str] | None = None) -> Array:
    """The 19 period features of every channel of one gait period.

    ``x``: one period, ``(n_samples, n_channels)`` or ``(n_samples,)`` for one channel,
    ``n_samples >= 6``, sampled at ``fs`` Hz. ``names``: optional channel names, only
    checked to be one per channel (the feature names are ``period_feature_names(names)``).
    Returns ``(n_channels * 19,)``, channel after channel, in the order of
    :data:`PERIOD_FEATURES`.
    """
    if type(x) is np.ndarray and names is None:
        # the common call, already in the core's layout (C-contiguous float64, 1-D: one
        # channel; fs a float): read in place, the core checks the rest (rate, length,
        # channels, finiteness) as for any other input; None for anything else
        out: Array | None = _native.period_features_fast(x, fs)
        if out is not None:
            return out
    arr = _signal(x)
    _check_names(names, arr.shape[1])
    rate = _fs(fs)
    return _native.period_features(arr, rate)


def period_features_batch(
    x: Any,
    fs: float,
    starts: Any,
    length: Any,
    names: Sequence[str] | None = None,
) -> Array:
    """The period features of many periods of one long signal, in parallel.

    ``x``: ``(n_total, n_channels)`` (or ``(n_total,)``) sampled at ``fs`` Hz. Period ``i``
    is ``x[starts[i] : starts[i] + length]``, where ``length`` is one number of samples
    for all periods or a sequence of one per start (periods may overlap, leave gaps,
    come in any order). Every period must lie inside ``x`` and have at least 6 samples;
    only the samples of some period need to be finite. ``names``: optional channel
    names, checked to be one per channel.

    Returns ``(len(starts), n_channels * 19)``: row ``i`` equals
    ``period_features(x[starts[i] : starts[i] + length[i]], fs)``.
    """
    arr = _signal(x)
    _check_names(names, arr.shape[1])
    rate = _fs(fs)
    s = _indices("starts", starts)
    if np.ndim(length) == 0:
        n = _indices("length", length)
        if int(n[0]) < MIN_PERIOD_SAMPLES:
            raise TimestampError(
                f"length: at least {MIN_PERIOD_SAMPLES} samples are needed, got {int(n[0])}"
            )
        lengths = np.full(s.shape, n[0], dtype=np.int64)
    else:
        lengths = _indices("length", length)
        if lengths.shape != s.shape:
            raise ShapeError(
                f"length: expected one number or one length per start ({s.size}), "
                f"got {lengths.size}"
            )
    return _native.period_features_batch(arr, rate, s, lengths)
