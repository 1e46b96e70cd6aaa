"""Feature blocks meant to transfer between runs: gravity-aligned IMU channels, window
de-meaned signals, vibration per unit of speed (docs/math.md §5).

Every block here is computed from the samples of one window only (no statistic of the
whole run), so a model carrying them streams with the same features as offline
(:class:`hexfeat.StreamingClassifier` with ``sensors=``). The blocks are computed by the
core (``hexfeat_core::Block::GravityAligned``, ``Demeaned``, ``SpeedNormalised``,
``VibrationPerSpeed``); the
classes here describe them (their parameters, checks and names) and hand them to the
core, so Python, a Rust program reading the model file and the stream compute the same
features.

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
- :class:`VibrationPerSpeed`: the vibration of the gravity-aligned ``a·ĝ``,
  ``|a − (a·ĝ)ĝ|`` and ``|ω − (ω·ĝ)ĝ|`` per unit of speed, in logs: standard
  deviation, mean absolute difference, spectral centroid and four band energies each
  minus ``ln(v̄ + floor_mps)``, and the bands' shares of the power.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64, positive_number
from hexfeat.errors import InputError, NonFiniteError, ShapeError
from hexfeat.features.channels import Segments
from hexfeat.features.featureset import Extractor, register_core_extractor, resolve
from hexfeat.features.period import PERIOD_FEATURES

__all__ = [
    "DEMEANED_FEATURES",
    "GRAVITY_CHANNELS",
    "SPEED_SCALED_FEATURES",
    "VIBRATION_BANDS_HZ",
    "VIBRATION_CHANNELS",
    "VIBRATION_FEATURES",
    "Demeaned",
    "GravityAligned",
    "SpeedNormalised",
    "VibrationPerSpeed",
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

#: The gravity-aligned channels :class:`VibrationPerSpeed` describes.
VIBRATION_CHANNELS: tuple[str, ...] = ("a_vert", "a_horiz", "w_horiz")
#: Its frequency bands ``[lo, hi)`` in Hz.
VIBRATION_BANDS_HZ: tuple[tuple[float, float], ...] = (
    (1.0, 5.0),
    (5.0, 15.0),
    (15.0, 30.0),
    (30.0, 50.0),
)
#: Its features per channel, in order.
VIBRATION_FEATURES: tuple[str, ...] = (
    "log_std",
    "log_diff1_mean",
    "log_centroid",
    *(f"log_{kind}_{lo:g}_{hi:g}hz" for lo, hi in VIBRATION_BANDS_HZ for kind in ("band", "share")),
)


def gravity_aligned(accel: Any, gyro: Any = None) -> Array:
    """The gravity-aligned channels of one window: ``accel`` ``(N, 3)`` (m/s²), ``gyro``
    ``(N, 3)`` (rad/s) or ``None``. Returns ``(N, 6)`` (``(N, 3)`` without ``gyro``),
    columns :data:`GRAVITY_CHANNELS`: ``|a|``, ``a·ĝ``, ``|a − (a·ĝ)ĝ|``, ``|ω|``,
    ``ω·ĝ``, ``|ω − (ω·ĝ)ĝ|`` with ``ĝ = mean(a) / |mean(a)|``, computed by the core
    (``hexfeat_core::features::gravity``). Raises :class:`~hexfeat.InputError` when the
    mean acceleration is zero (no gravity direction),
    :class:`~hexfeat.NonFiniteError` for a non-finite sample and
    :class:`~hexfeat.ShapeError` for other shapes."""
    a = as_f64("accel", accel, 2)
    if a.shape[1] != 3 or a.shape[0] < 1:
        raise ShapeError(f"accel: expected shape (N, 3) with N >= 1, got {a.shape}")
    # the core checks the samples too, but names the columns of its window, not these
    if not np.isfinite(a).all():
        raise NonFiniteError("accel: holds a non-finite value")
    x = a
    if gyro is not None:
        w = as_f64("gyro", gyro, 2)
        if w.shape != a.shape:
            raise ShapeError(f"gyro: expected shape {a.shape} (as accel), got {w.shape}")
        if not np.isfinite(w).all():
            raise NonFiniteError("gyro: holds a non-finite value")
        x = np.column_stack([a, w])
    out: Array = _native.gravity_aligned(np.ascontiguousarray(x), list(range(x.shape[1])))
    return out


def _one_each(patterns: Sequence[str], chans: list[str]) -> list[str]:
    """``chans``, when each pattern matches exactly one channel of its own, in order."""
    hits = [[c for c in chans if fnmatch.fnmatchcase(c, p)] for p in patterns]
    if len(chans) != len(patterns) or any(h != [c] for h, c in zip(hits, chans, strict=False)):
        raise InputError(
            f"channels: each of the patterns {list(patterns)} must match one "
            f"channel of its own, they match {chans}"
        )
    return chans


class GravityAligned(Extractor):
    """The six gravity-aligned IMU channels of :func:`gravity_aligned` per window, each
    described by the 19 period features, computed by the core. ``channels``: the
    accelerometer's three channels (x, y, z) then, optionally, the gyroscope's three,
    each pattern naming exactly one channel. Names ``SENSOR.a_norm.std`` ...,
    ``SENSOR`` the sensor of the first accelerometer channel."""

    kind = "GravityAligned"

    def __init__(self, channels: Sequence[str]) -> None:
        super().__init__(channels)
        if len(self.channels) not in (3, 6):
            raise ShapeError(
                "channels: expected the accelerometer's 3 channels, optionally followed "
                f"by the gyroscope's 3, got {len(self.channels)}"
            )

    def _check(self, chans: list[str]) -> list[str]:
        return _one_each(self.channels, chans)

    def names(self, chans: list[str]) -> list[str]:
        sensor = self._check(chans)[0].split(".", 1)[0]
        derived = [f"{sensor}.{c}" for c in GRAVITY_CHANNELS[: len(chans)]]
        return [f"{c}.{f}" for c in derived for f in PERIOD_FEATURES]

    def transform(self, seg: Segments, chans: list[str]) -> Array:
        return self.core_transform(seg, self._check(chans))

    def native_block(self, idx: list[int], channels: Sequence[str]) -> tuple[Any, ...]:
        chans = list(channels)
        self._check([chans[i] for i in idx])
        return ("GravityAligned", idx)


class Demeaned(Extractor):
    """The period features of each channel minus its window mean
    (:data:`DEMEANED_FEATURES`: the 19 without ``mean`` and ``integral``), computed by
    the core. Names ``CHANNEL.demeaned.FEATURE``."""

    kind = "Demeaned"

    def names(self, chans: list[str]) -> list[str]:
        return [f"{c}.demeaned.{f}" for c in chans for f in DEMEANED_FEATURES]

    def transform(self, seg: Segments, chans: list[str]) -> Array:
        return self.core_transform(seg, chans)

    def native_block(self, idx: list[int], channels: Sequence[str]) -> tuple[Any, ...]:
        return ("Demeaned", idx)


class SpeedNormalised(Extractor):
    """The scale features (:data:`SPEED_SCALED_FEATURES`) of each channel's period
    features divided by ``v̄ + floor_mps``, ``v̄`` the window's mean of ``|v|`` over
    every sample of the ``speed`` channels (m/s), computed by the core. Names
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
        return self.core_transform(seg, chans)

    def native_block(self, idx: list[int], channels: Sequence[str]) -> tuple[Any, ...]:
        chans = list(channels)
        try:
            speed = resolve(self.speed, chans)
        except InputError as exc:
            raise InputError(f"speed: {str(exc).removeprefix('channels: ')}") from None
        sp = [chans.index(c) for c in speed]
        return ("SpeedNormalised", idx, sp, self.floor_mps)


class VibrationPerSpeed(SpeedNormalised):
    """The vibration of the gravity-aligned channels :data:`VIBRATION_CHANNELS` per
    unit of speed (docs/math.md §5), computed by the core: for each, with ``d`` the
    channel minus its window mean and ``ℓ = ln(v̄ + floor_mps)`` (``v̄`` as
    :class:`SpeedNormalised`'s), ``ln(std d + 1e-6) − ℓ``, ``ln(mean |Δd| + 1e-6) −
    ℓ``, ``ln(f_c + 1e-3) − ℓ`` (``f_c`` the centroid of the Hann-windowed power
    spectrum) and, for each band of :data:`VIBRATION_BANDS_HZ`, ``ln(e + 1e-8) − ℓ``
    and ``ln((e + 1e-8) / (E + 1e-8))`` (``e`` its power, ``E`` all but the DC bin's).
    ``channels``: the accelerometer's three then the gyroscope's three, each pattern
    naming exactly one channel. Names ``SENSOR.a_vert.vibration.log_std`` ...
    (:data:`VIBRATION_FEATURES`), ``SENSOR`` the first channel's sensor; 33 in all."""

    kind = "VibrationPerSpeed"

    def __init__(
        self,
        channels: Sequence[str],
        speed: Sequence[str] = ("pro.velL", "pro.velR"),
        floor_mps: float = 0.05,
    ) -> None:
        super().__init__(channels, speed=speed, floor_mps=floor_mps)
        if len(self.channels) != 6:
            raise ShapeError(
                "channels: expected the accelerometer's 3 channels then the gyroscope's 3, "
                f"got {len(self.channels)}"
            )

    def names(self, chans: list[str]) -> list[str]:
        sensor = _one_each(self.channels, chans)[0].split(".", 1)[0]
        return [
            f"{sensor}.{c}.vibration.{f}" for c in VIBRATION_CHANNELS for f in VIBRATION_FEATURES
        ]

    def transform(self, seg: Segments, chans: list[str]) -> Array:
        _one_each(self.channels, chans)
        return self.core_transform(seg, chans)

    def native_block(self, idx: list[int], channels: Sequence[str]) -> tuple[Any, ...]:
        _one_each(self.channels, [list(channels)[i] for i in idx])
        block = super().native_block(idx, channels)
        return ("VibrationPerSpeed", *block[1:])


for _kind in (GravityAligned, Demeaned, SpeedNormalised, VibrationPerSpeed):
    register_core_extractor(_kind)
