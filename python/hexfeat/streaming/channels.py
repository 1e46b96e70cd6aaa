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

**The equality rule.** The offline grid is ``t0 + k / rate``, ``t0`` the latest first
timestamp over the sensors, every channel resampled by PCHIP; window ``m`` is grid
samples ``round(m hop rate) ..`` of ``round(window_s rate)`` samples. A PCHIP value
depends on the samples from one before its interval to two after it, so a window is
computed once every sensor has two samples after the window's last grid point (and the
first windows once every sensor has sent its first sample: ``t0`` is known then).
:meth:`~MultiChannelStreamingClassifier.finish` computes the windows up to the
recording's end, where the offline path uses PCHIP's end slopes. Samples no window can
use any more are dropped, so memory stays at about one window per sensor. A feature set
with a :class:`~hexfeat.features.featureset.ServoError` block is cut by the window rule
(window ``m`` at ``t0 + m hop`` on its own grid, docs/architecture.md), as
:meth:`hexfeat.FeatureSet.transform_recording`: a servo log streams through this class as
sensors ``goal`` and ``actual``.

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
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64, positive_number
from hexfeat.errors import (
    ConfigError,
    FeatureMismatchError,
    InputError,
    ModelError,
    ShapeError,
)
from hexfeat.features.channels import _name
from hexfeat.features.featureset import FeatureSet
from hexfeat.streaming.servo import (
    StreamingClassifier,
    StreamResult,
    _fusion,
    _native_model,
    _result,
    _smoothing,
)

__all__ = ["DEFAULT_MAX_ROWS", "MultiChannelStreamingClassifier"]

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


class MultiChannelStreamingClassifier(StreamingClassifier, feature_sets=True):
    """Classify the windows of a multi-channel recording as its samples arrive.

    What :class:`hexfeat.StreamingClassifier` is for a feature-set model:
    ``hexfeat.StreamingClassifier(model, sensors=...)`` builds one of these.

    ``model``: an exported hexfeat model carrying a :class:`~hexfeat.FeatureSet`
    (``feature_set=`` at export). ``sensors``: the sensor names and their channel names,
    in the order of the recording the model was trained on (the order of
    :attr:`hexfeat.MultiChannelRecording.channels`), e.g. ``{"imu": ["wx", ...], "pro":
    [...]}``. ``window_s`` and ``hop_s`` (seconds) are the windows of
    :func:`hexfeat.cut_windows`; they default to the model's metadata ``window_s`` and
    ``hop_s`` (written by :func:`hexfeat.evaluation.borealtc.export_shipped_model`), ``hop_s`` to
    ``window_s``. The grid rate is the feature set's ``rate_hz``.

    ``smoothing``: ``None``, ``k`` (majority of the last ``k`` classified windows, a tie
    to the tied class chosen most recently) or ``("sum", k)`` (the class of the summed
    scores). ``max_gap`` (seconds, default one window): a window over two samples of a
    sensor more than ``max_gap`` apart is skipped with reason ``"gap"`` (the offline path
    interpolates across any gap). A window whose phase bins are empty or whose reference
    has no minimum is skipped with reason ``"phase"`` (offline, the feature set raises).
    ``keep_features`` returns each window's feature vector with its result.
    ``unknown`` and ``fusion`` as :class:`~hexfeat.StreamingClassifier` (the unknown
    rule and the Bayes filter, after the engine, on the same windows as offline).
    ``max_rows`` (default :data:`DEFAULT_MAX_ROWS`, at most ``2**24``) caps the samples
    each sensor holds while windows wait (module docs, "Limits"). ``hop_s`` must start
    fewer than ``hexfeat._native.MAX_WINDOWS`` windows per window length.
    """

    def __init__(
        self,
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
    ) -> None:
        fs = getattr(model, "feature_set", None)
        if not isinstance(fs, FeatureSet):
            raise ModelError(
                "model: expected an exported hexfeat model carrying a FeatureSet "
                "(export with feature_set=...); servo-feature models stream with "
                f"hexfeat.StreamingClassifier, got {type(model).__name__}"
            )
        if fs.rate_hz is None:
            raise ConfigError(
                "model: its feature set has no rate_hz, so the stream cannot know the grid"
            )
        self._rate = float(fs.rate_hz)
        if not isinstance(sensors, Mapping) or not sensors:
            raise InputError(
                "sensors: expected a mapping of sensor name to channel names, e.g. "
                f"{{'imu': ['wx', 'wy']}}, got {sensors!r}"
            )
        self._channels_of: dict[str, list[str]] = {}
        channels: list[str] = []
        for s, chans in sensors.items():
            _name("sensors", s)
            if isinstance(chans, str) or not isinstance(chans, Sequence) or not chans:
                raise ShapeError(f"sensors[{s!r}]: expected a list of channel names, got {chans!r}")
            names = [_name(f"sensors[{s!r}][{i}]", c) for i, c in enumerate(chans)]
            if len(set(names)) != len(names):
                raise InputError(f"sensors[{s!r}]: duplicate channel name")
            self._channels_of[s] = names
            channels.extend(f"{s}.{c}" for c in names)
        self._channels = channels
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
        self._window_s = positive_number("window_s", w)
        hop = hop_s if hop_s is not None else _metadata_seconds(model, "hop_s")
        self._hop = self._window_s if hop is None else positive_number("hop_s", hop)
        if self._window_s / self._hop >= _native.MAX_WINDOWS:
            least = self._window_s / _native.MAX_WINDOWS
            raise ConfigError(
                f"hop_s: {self._hop!r} s gives more than {_native.MAX_WINDOWS} windows per "
                f"window of {self._window_s} s (at least {least:g} s)"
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
        if round(self._window_s * self._rate) < 2:
            raise ConfigError(f"window_s: {self._window_s} s is fewer than 2 samples")
        self._max_gap = self._window_s if max_gap is None else positive_number("max_gap", max_gap)
        mode, k = _smoothing(smoothing)
        if k is not None and k < 1:
            raise ConfigError(f"smoothing: must smooth over at least 1 window, got {k}")
        self._classes = np.asarray(model.classes_)
        self._engine = _native.ChannelStream(
            _native_model(model),
            fs.native_spec(channels),
            [(name, list(chans)) for name, chans in self._channels_of.items()],
            self._window_s,
            self._hop,
            self._max_gap,
            mode,
            k,
            bool(keep_features),
            int(max_rows),
            None if unknown is None else bool(unknown),
            _fusion(fusion, smoothing),
        )

    # -- state -------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget every sample and result."""
        self._engine.reset()

    @property
    def classes_(self) -> npt.NDArray[Any]:
        return self._classes.copy()

    @property
    def channels(self) -> list[str]:
        """The full channel names ``SENSOR.CHANNEL``, in the recording's order."""
        return list(self._channels)

    @property
    def window_s(self) -> float:
        return self._window_s

    @property
    def hop(self) -> float:
        return self._hop

    @property
    def rate_hz(self) -> float:
        return self._rate

    @property
    def max_gap(self) -> float:
        return self._max_gap

    @property
    def max_rows(self) -> int:
        """Most samples one sensor holds while windows wait."""
        return int(self._engine.max_rows)

    @property
    def duplicates(self) -> int:
        """Exact duplicate rows dropped since the last reset."""
        return int(self._engine.duplicates)

    @property
    def buffered_rows(self) -> dict[str, int]:  # type: ignore[override]
        """Samples held now, per sensor."""
        return dict(zip(self._channels_of, self._engine.buffered_rows, strict=True))

    @property
    def capacity_rows(self) -> dict[str, int]:  # type: ignore[override]
        """Samples each sensor's buffer holds without growing."""
        return dict(zip(self._channels_of, self._engine.capacity_rows, strict=True))

    @property
    def next_window_start(self) -> float | None:
        """Start time of the next window (``None`` until every sensor has sent a sample)."""
        start: float | None = self._engine.next_window_start
        return start

    # -- input -------------------------------------------------------------------------

    def push(self, sensor: str, t: Any, data: Any) -> list[StreamResult]:  # type: ignore[override]
        """Push ``n`` samples of one sensor: ``t`` ``(n,)`` seconds, ``data`` ``(n, C)``
        (``(n,)`` for a one-channel sensor), channels in the order given at construction.

        Returns the results the samples completed, in window order. A chunk with a
        non-finite value, a wrong shape, a sample not later than the sensor's last one
        (other than an exact duplicate of it, which is dropped), or more samples than
        its sensor may hold (``max_rows``) raises and changes nothing.
        """
        if not isinstance(sensor, str):
            raise InputError(
                f"sensor: unknown sensor {sensor!r} (sensors: {list(self._channels_of)})"
            )
        raw = self._engine.push(sensor, as_f64("t", t, 1), as_f64("data", data, (1, 2)))
        classes = self._classes
        return [_result(classes, r) for r in raw]

    def finish(self) -> list[StreamResult]:
        """The windows still waiting, computed as the offline path does at the end of
        the recording; pushing again needs :meth:`reset`."""
        classes = self._classes
        return [_result(classes, r) for r in self._engine.finish()]

    def __repr__(self) -> str:
        return (
            f"MultiChannelStreamingClassifier(sensors={list(self._channels_of)}, "
            f"window_s={self._window_s}, hop={self._hop}, rate_hz={self._rate})"
        )
