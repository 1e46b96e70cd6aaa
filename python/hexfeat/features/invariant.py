"""Feature blocks meant to transfer between runs: gravity-aligned IMU channels, window
de-meaned signals, vibration per unit of speed (docs/math.md §5).

Every block here is computed from the samples of one window only (no statistic of the
whole run), so a model carrying them streams with the same features as offline
(:class:`hexfeat.StreamingClassifier` with ``sensors=``). The blocks are computed by the
core (``hexfeat_core::Block::GravityAligned``, ``Demeaned``, ``SpeedNormalised``); the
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


for _kind in (GravityAligned, Demeaned, SpeedNormalised):
    register_core_extractor(_kind)
