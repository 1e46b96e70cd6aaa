"""Feature blocks meant to transfer between runs: gravity-aligned IMU channels, window
de-meaned signals, vibration per unit of speed (docs/math.md §5).

Every block here is computed from the samples of one window only (no statistic of the
whole run), so a model carrying them streams with the same features as offline
(:class:`hexfeat.MultiChannelStreamingClassifier`): the core's engine hands each
window to their :meth:`transform` (an external block of
:meth:`hexfeat.FeatureSet.native_spec`). The core has a ``GravityAligned`` block of its
own (``hexfeat_core::Block::GravityAligned``, what a Rust program reading the model file
runs), equal to this one to a few ulps, not bit for bit (NumPy's dot products are BLAS
calls), so Python keeps this :meth:`transform` and its figures.

- :class:`GravityAligned`: from an accelerometer ``a`` (3 channels) and optionally a
  gyroscope ``ω`` (3 channels), the window's gravity direction ``ĝ = ā / |ā|`` and the
  six rotation-invariant channels ``|a|``, ``a·ĝ``, ``|a − (a·ĝ)ĝ|``, ``|ω|``, ``ω·ĝ``,
  ``|ω − (ω·ĝ)ĝ|``, each described by the 19 period features. A constant rotation of
  the sensor frame (a tilted mount) leaves them unchanged.
- :class:`Demeaned`: the period features of ``x − mean(x)`` over the window, without the
  two that are then zero (``mean``, ``integral``): an offset (a current sensor's bias,
  a servo's calibration) cancels.
- :class:`SpeedNormalised`: the scale features of the period features (``std``,
  differences, spectral-peak amplitudes) divided by ``v̄ + floor_mps``, ``v̄`` the mean
  absolute speed of the window over the speed channels (e.g. the wheel velocities).
"""

from __future__ import annotations

import fnmatch
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._arrays import as_f64, positive_number
from hexfeat.errors import InputError, ShapeError
from hexfeat.features.channels import Segments
from hexfeat.features.featureset import Extractor, register_extractor, resolve
from hexfeat.features.period import PERIOD_FEATURES, period_features_batch

__all__ = [
    "DEMEANED_FEATURES",
    "GRAVITY_CHANNELS",
    "SPEED_SCALED_FEATURES",
    "Demeaned",
    "GravityAligned",
    "SpeedNormalised",
    "gravity_aligned",
]

Array = npt.NDArray[np.float64]

#: Derived channel names of :class:`GravityAligned` (the gyroscope's three only with one).
GRAVITY_CHANNELS: tuple[str, ...] = ("a_norm", "a_vert", "a_horiz", "w_norm", "w_vert", "w_horiz")
#: The period features :class:`Demeaned` keeps (``mean`` and ``integral`` are ~0).
DEMEANED_FEATURES: tuple[str, ...] = tuple(
    f for f in PERIOD_FEATURES if f not in ("mean", "integral")
)
#: The period features that scale with the signal's amplitude and not its offset.
SPEED_SCALED_FEATURES: tuple[str, ...] = (
    "std",
    "diff1_max",
    "diff2_max",
    "diff1_mean",
    "diff2_mean",
    "peak1_amp",
    "peak2_amp",
    "peak3_amp",
)


def gravity_aligned(accel: Any, gyro: Any = None) -> Array:
    """The gravity-aligned channels of one window: ``accel`` ``(N, 3)`` (m/s²), ``gyro``
    ``(N, 3)`` (rad/s) or ``None``. Returns ``(N, 6)`` (``(N, 3)`` without ``gyro``),
    columns :data:`GRAVITY_CHANNELS`: ``|a|``, ``a·ĝ``, ``|a − (a·ĝ)ĝ|``, ``|ω|``,
    ``ω·ĝ``, ``|ω − (ω·ĝ)ĝ|`` with ``ĝ = mean(a) / |mean(a)|``. Raises
    :class:`~hexfeat.InputError` when the mean acceleration is zero (no gravity
    direction) and :class:`~hexfeat.ShapeError` for other shapes."""
    a = as_f64("accel", accel, 2)
    if a.shape[1] != 3 or a.shape[0] < 1:
        raise ShapeError(f"accel: expected shape (N, 3) with N >= 1, got {a.shape}")
    if not np.isfinite(a).all():
        raise InputError("accel: holds a non-finite value")
    m = a.mean(axis=0)
    norm = float(np.linalg.norm(m))
    if not norm > 0.0:
        raise InputError("accel: the mean acceleration is zero, no gravity direction")
    gh = m / norm
    cols = _aligned(a, gh)
    if gyro is not None:
        w = as_f64("gyro", gyro, 2)
        if w.shape != a.shape:
            raise ShapeError(f"gyro: expected shape {a.shape} (as accel), got {w.shape}")
        if not np.isfinite(w).all():
            raise InputError("gyro: holds a non-finite value")
        cols = cols + _aligned(w, gh)
    return np.column_stack(cols)


def _aligned(v: Array, gh: Array) -> list[Array]:
    """``|v|``, ``v·ĝ``, ``|v − (v·ĝ)ĝ|`` of the rows of ``v``."""
    vert = v @ gh
    horiz = np.linalg.norm(v - np.outer(vert, gh), axis=1)
    return [np.linalg.norm(v, axis=1), vert, horiz]


def _batch(parts: list[Array], lengths: list[int], rate_hz: float, width: int) -> Array:
    """The 19 period features of each part ``(n_i, width)``: ``(len(parts), 19 width)``."""
    if not parts:
        return np.empty((0, width * len(PERIOD_FEATURES)))
    x = np.ascontiguousarray(np.vstack(parts))
    starts = np.concatenate([[0], np.cumsum(lengths[:-1])]).astype(np.int64)
    return period_features_batch(x, rate_hz, starts, np.asarray(lengths, dtype=np.int64))


class GravityAligned(Extractor):
    """The six gravity-aligned IMU channels of :func:`gravity_aligned` per window, each
    described by the 19 period features. ``channels``: the accelerometer's three
    channels (x, y, z) then, optionally, the gyroscope's three, each pattern naming
    exactly one channel. Names ``SENSOR.a_norm.std`` ..., ``SENSOR`` the sensor of
    the first accelerometer channel."""

    kind = "GravityAligned"

    def __init__(self, channels: Sequence[str]) -> None:
        super().__init__(channels)
        if len(self.channels) not in (3, 6):
            raise ShapeError(
                "channels: expected the accelerometer's 3 channels, optionally followed "
                f"by the gyroscope's 3, got {len(self.channels)}"
            )

    def _check(self, chans: list[str]) -> list[str]:
        hits = [[c for c in chans if fnmatch.fnmatchcase(c, p)] for p in self.channels]
        if len(chans) != len(self.channels) or any(
            h != [c] for h, c in zip(hits, chans, strict=False)
        ):
            raise InputError(
                f"channels: each of the patterns {list(self.channels)} must match one "
                f"channel of its own, they match {chans}"
            )
        return chans

    def names(self, chans: list[str]) -> list[str]:
        sensor = self._check(chans)[0].split(".", 1)[0]
        derived = [f"{sensor}.{c}" for c in GRAVITY_CHANNELS[: len(chans)]]
        return [f"{c}.{f}" for c in derived for f in PERIOD_FEATURES]

    def transform(self, seg: Segments, chans: list[str]) -> Array:
        idx = [seg.channels.index(c) for c in self._check(chans)]
        parts: list[Array] = []
        for i, (s, n) in enumerate(zip(seg.starts.tolist(), seg.lengths.tolist(), strict=True)):
            x = seg.x[s : s + n]
            gyro = x[:, idx[3:]] if len(idx) == 6 else None
            try:
                parts.append(gravity_aligned(x[:, idx[:3]], gyro))
            except InputError as exc:
                raise type(exc)(f"segment {i} (start {seg.t[s]:.3f} s): {exc}") from None
        return _batch(parts, seg.lengths.tolist(), seg.rate_hz, len(idx))


class Demeaned(Extractor):
    """The period features of each channel minus its window mean
    (:data:`DEMEANED_FEATURES`: the 19 without ``mean`` and ``integral``). Names
    ``CHANNEL.demeaned.FEATURE``."""

    kind = "Demeaned"

    def names(self, chans: list[str]) -> list[str]:
        return [f"{c}.demeaned.{f}" for c in chans for f in DEMEANED_FEATURES]

    def transform(self, seg: Segments, chans: list[str]) -> Array:
        idx = [seg.channels.index(c) for c in chans]
        parts = []
        for s, n in zip(seg.starts.tolist(), seg.lengths.tolist(), strict=True):
            x = seg.x[s : s + n, idx]
            parts.append(x - x.mean(axis=0))
        full = _batch(parts, seg.lengths.tolist(), seg.rate_hz, len(idx))
        keep = [PERIOD_FEATURES.index(f) for f in DEMEANED_FEATURES]
        cols = [c * len(PERIOD_FEATURES) + j for c in range(len(idx)) for j in keep]
        return np.ascontiguousarray(full[:, cols])


class SpeedNormalised(Extractor):
    """The scale features (:data:`SPEED_SCALED_FEATURES`) of each channel's period
    features divided by ``v̄ + floor_mps``, ``v̄`` the window's mean of
    ``mean_j |speed_j|`` over the ``speed`` channels (m/s). Names
    ``CHANNEL.per_speed.FEATURE``."""

    kind = "SpeedNormalised"

    def __init__(
        self,
        channels: Sequence[str],
        speed: Sequence[str] = ("pro.velL", "pro.velR"),
        floor_mps: float = 0.05,
    ) -> None:
        super().__init__(channels)
        if isinstance(speed, str):
            raise ShapeError(f"speed: expected a list of channel patterns, got {speed!r}")
        self.speed = tuple(str(s) for s in speed)
        if not self.speed:
            raise ShapeError("speed: expected one or more speed channels, got none")
        self.floor_mps = positive_number("floor_mps", floor_mps)

    def params(self) -> dict[str, Any]:
        return {"speed": list(self.speed), "floor_mps": self.floor_mps}

    def names(self, chans: list[str]) -> list[str]:
        return [f"{c}.per_speed.{f}" for c in chans for f in SPEED_SCALED_FEATURES]

    def transform(self, seg: Segments, chans: list[str]) -> Array:
        idx = [seg.channels.index(c) for c in chans]
        sp = [seg.channels.index(c) for c in resolve(self.speed, seg.channels)]
        x = np.ascontiguousarray(seg.x[:, idx])
        full = period_features_batch(x, seg.rate_hz, seg.starts, seg.lengths)
        keep = [PERIOD_FEATURES.index(f) for f in SPEED_SCALED_FEATURES]
        cols = [c * len(PERIOD_FEATURES) + j for c in range(len(idx)) for j in keep]
        v = np.array(
            [
                float(np.abs(seg.x[s : s + n, sp]).mean())
                for s, n in zip(seg.starts.tolist(), seg.lengths.tolist(), strict=True)
            ]
        )
        return np.ascontiguousarray(full[:, cols] / (v + self.floor_mps)[:, None])


for _kind in (GravityAligned, Demeaned, SpeedNormalised):
    register_extractor(_kind)
