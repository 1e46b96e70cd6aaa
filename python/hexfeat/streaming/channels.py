"""Online classification of multi-channel recordings with a feature-set model.

:class:`MultiChannelStreamingClassifier` is the streaming form of
:func:`hexfeat.cut_windows` + :class:`hexfeat.FeatureSet` + the model: push each
sensor's samples as they arrive (any chunk size, sensors interleaved in any order), get
a result for every window, equal bit for bit to what the offline path gives on the whole
recording (``docs/streaming.md``, "Multi-channel feature sets")::

    model = hexfeat.load_model("borealtc.json")   # carries its FeatureSet
    stream = hexfeat.MultiChannelStreamingClassifier(
        model, sensors={"imu": ["wx", "wy", "wz", "ax", "ay", "az"],
                        "pro": ["curL", "curR", "velL", "velR"]})
    for sensor, t, data in messages:
        for r in stream.push(sensor, t, data):
            print(r.t_start, r.label if not r.skipped else r.reason)
    stream.finish()

**The equality rule** is the one window rule (docs/architecture.md), the rule of
:func:`hexfeat.cut_windows` and :meth:`hexfeat.FeatureSet.transform_recording`:
``t0`` is the latest first timestamp over the sensors, window ``m`` starts at ``t0 + m
hop_s`` and is its own grid ``t_m + k / rate`` of ``round(window_s rate)`` samples
(halves away from zero), every channel PCHIP-interpolated on its sensor's samples. A
PCHIP value depends on the samples from one before its interval to two after it, so a
window is computed once every sensor has two samples after the window's last grid point
(and one at or after its end; the first windows once every sensor has sent its first
sample: ``t0`` is known then). :meth:`~hexfeat.StreamingClassifier.finish` computes the
windows that exist over the samples pushed, where the offline path uses PCHIP's end
slopes. Samples no window can use any more are dropped, so memory stays at about one
window per sensor. A servo log streams through this class as sensors ``goal`` and
``actual`` (a :class:`~hexfeat.features.featureset.ServoError` block).
:meth:`~hexfeat.StreamingClassifier.push_many` pushes several sensors' samples in one
call.

**The gap rule** (one rule for sensors and servo rows): a window is skipped with reason
``"gap"`` when two consecutive samples of a sensor it depends on (from one before its
first grid point's interval to two after its last) are more than ``max_gap`` apart. One
result stands for the windows from it that start before the second sample after the gap
when that sample is one the window had to wait for (above), else for the window alone;
the results do not depend on the chunking.

The stream runs in the core (``hexfeat_core::streaming::channels``): the sensors'
buffers, the window rule, PCHIP onto the window's grid, the feature set's blocks over
resolved channel indices (:meth:`hexfeat.FeatureSet.native_spec`) and the model; this
class checks the model and the sensors against the feature set and turns the results
into :class:`~hexfeat.StreamResult`.

**Limits.** While a sensor is silent no window completes and the others' samples wait:
each sensor holds at most ``max_rows`` samples (default :data:`DEFAULT_MAX_ROWS`), and a
chunk that would take its sensor past that is refused whole
(:class:`~hexfeat.ShapeError` naming the sensors the windows wait for). Finite readings
whose resampled values, features or scores overflow double precision skip their window
with reason ``"overflow"``; later windows are computed as usual.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import positive_number
from hexfeat.errors import (
    ConfigError,
    FeatureMismatchError,
    InputError,
    ModelError,
    ShapeError,
)
from hexfeat.features.channels import _name
from hexfeat.features.featureset import FeatureSet
from hexfeat.models.per_gait import gait_code
from hexfeat.streaming.servo import _fusion, _native_model, _smoothing

__all__ = ["DEFAULT_MAX_ROWS", "SensorForm", "sensor_engine"]

Array = npt.NDArray[np.float64]

#: Samples one sensor may hold while windows wait (a silent sensor keeps them waiting):
#: 2**22, 70 minutes of a 1 kHz sensor.
DEFAULT_MAX_ROWS = 1 << 22


def _metadata_seconds(model: Any, key: str) -> float | None:
    text = model.metadata.get(key)
    if text is None:
        return None
    try:
        return positive_number(f"model metadata {key!r}", float(text))
    except ValueError:
        raise ModelError(f"model metadata {key!r}: expected seconds, got {text!r}") from None


@dataclass(frozen=True)
class SensorForm:
    """The native stream of named sensors and what the Python class keeps of it."""

    engine: Any
    classes: npt.NDArray[Any]
    channels_of: dict[str, list[str]]
    channels: list[str]
    rate_hz: float


def sensor_engine(
    model: Any,
    sensors: Mapping[str, Sequence[str]],
    window_s: float | None = None,
    hop_s: float | None = None,
    smoothing: Any = None,
    *,
    max_gap: float | None = None,
    keep_features: bool = False,
    max_rows: int = DEFAULT_MAX_ROWS,
    unknown: bool | None = None,
    fusion: Any = None,
    gait: float | None = None,
) -> SensorForm:
    """The sensor form of :class:`hexfeat.StreamingClassifier` (its arguments with
    ``sensors``): the native stream and what the class keeps of it."""
    fs = getattr(model, "feature_set", None)
    if not isinstance(fs, FeatureSet):
        raise ModelError(
            "model: expected an exported hexfeat model carrying a FeatureSet "
            "(export with feature_set=...); servo-feature models stream without "
            f"sensors, got {type(model).__name__}"
        )
    if fs.rate_hz is None:
        raise ConfigError(
            "model: its feature set has no rate_hz, so the stream cannot know the grid"
        )
    rate = float(fs.rate_hz)
    if not isinstance(sensors, Mapping) or not sensors:
        raise InputError(
            "sensors: expected a mapping of sensor name to channel names, e.g. "
            f"{{'imu': ['wx', 'wy']}}, got {sensors!r}"
        )
    channels_of: dict[str, list[str]] = {}
    channels: list[str] = []
    for s, chans in sensors.items():
        _name("sensors", s)
        if isinstance(chans, str) or not isinstance(chans, Sequence) or not chans:
            raise ShapeError(f"sensors[{s!r}]: expected a list of channel names, got {chans!r}")
        names = [_name(f"sensors[{s!r}][{i}]", c) for i, c in enumerate(chans)]
        if len(set(names)) != len(names):
            raise InputError(f"sensors[{s!r}]: duplicate channel name")
        channels_of[s] = names
        channels.extend(f"{s}.{c}" for c in names)
    try:
        names = fs.feature_names(channels)
        model.check_feature_names(names)
    except (FeatureMismatchError, InputError) as exc:
        raise FeatureMismatchError(
            f"sensors: these channels give other features than the model's: {exc}"
        ) from None
    fs.names = names
    w = window_s if window_s is not None else _metadata_seconds(model, "window_s")
    if w is None:
        raise ConfigError(
            "window_s: the model's metadata has no 'window_s'; pass the window length "
            "the model was trained on"
        )
    window = positive_number("window_s", w)
    hop = hop_s if hop_s is not None else _metadata_seconds(model, "hop_s")
    hop = window if hop is None else positive_number("hop_s", hop)
    if window / hop >= _native.MAX_WINDOWS:
        least = window / _native.MAX_WINDOWS
        raise ConfigError(
            f"hop_s: {hop!r} s gives more than {_native.MAX_WINDOWS} windows per "
            f"window of {window} s (at least {least:g} s)"
        )
    if (
        isinstance(max_rows, (bool, np.bool_))
        or not isinstance(max_rows, (int, np.integer))
        or not 4 <= max_rows <= _native.MAX_BUFFERED_ROWS
    ):
        raise ConfigError(
            f"max_rows: expected an integer from 4 to {_native.MAX_BUFFERED_ROWS} "
            f"(samples per sensor), got {max_rows!r}"
        )
    if not _native.grid_points(window, rate) >= 2:
        raise ConfigError(f"window_s: {window} s is fewer than 2 samples")
    gap = window if max_gap is None else positive_number("max_gap", max_gap)
    mode, k = _smoothing(smoothing)
    if k is not None and k < 1:
        raise ConfigError(f"smoothing: must smooth over at least 1 window, got {k}")
    engine = _native.ChannelStream(
        _native_model(model),
        fs.native_spec(channels),
        [(name, list(chans)) for name, chans in channels_of.items()],
        window,
        hop,
        gap,
        mode,
        k,
        bool(keep_features),
        int(max_rows),
        None if unknown is None else bool(unknown),
        _fusion(fusion, smoothing),
        gait_code(gait),  # a number; the gait rule itself is the core's (per_gait.rs)
    )
    return SensorForm(engine, np.asarray(model.classes_), channels_of, channels, rate)
