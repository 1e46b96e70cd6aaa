"""The one streaming classifier: samples in as they arrive, one result per window out,
equal to the offline path window for window, over the one Rust engine
(``hexfeat_core::streaming::channels::ChannelStream``).

Two forms of one class, by the arguments:

- ``StreamingClassifier(model, hop=None, smoothing=None, ...)`` for a model with a servo
  feature config: ``push(t, goal, actual)`` rows (:mod:`hexfeat.streaming.servo`);
- ``StreamingClassifier(model, sensors={...}, window_s=None, hop_s=None, ...)`` for a
  model carrying a :class:`~hexfeat.FeatureSet`: ``push(sensor, t, data)``, or
  ``push_many({sensor: (t, data), ...})`` for several sensors in one call
  (:mod:`hexfeat.streaming.channels`).

``MultiChannelStreamingClassifier`` is the same class (an alias).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from numbers import Real
from typing import Any, overload

import numpy as np
import numpy.typing as npt

from hexfeat._arrays import F64, as_f64
from hexfeat.errors import InputError, ShapeError
from hexfeat.streaming.channels import DEFAULT_MAX_ROWS, sensor_engine
from hexfeat.streaming.servo import StreamResult, _result, servo_engine

__all__ = ["MultiChannelStreamingClassifier", "StreamingClassifier"]

#: How the engine's push_many asks for converted arrays (its TypeError's message).
_CONVERT = "chunks: float64 arrays expected"


class StreamingClassifier:
    """Classify samples as they arrive, window by window, with any exported model.

    **Servo rows** (a model with a feature config, no ``sensors``): ``model`` gives the
    windows and features. ``hop`` (seconds between window starts) defaults to the
    config's gait period, like :func:`hexfeat.recording_features`. ``max_gap`` (seconds,
    default one window): a window spanning a longer interval between two samples is
    skipped with reason ``"gap"``. ``max_rows`` (default and most ``2**24``) caps the
    rows buffered while windows wait: a chunk that would take the buffer past it is
    refused whole (:class:`~hexfeat.ShapeError`, nothing ingested). ``hop`` must start
    fewer than ``hexfeat._native.MAX_WINDOWS`` (5e7) windows per window length.

    **Named sensors** (``sensors=``, a model carrying a :class:`~hexfeat.FeatureSet`,
    ``feature_set=`` at export): ``sensors`` maps the sensor names to their channel
    names, in the order of the recording the model was trained on (the order of
    :attr:`hexfeat.MultiChannelRecording.channels`). ``window_s`` and ``hop_s`` (seconds)
    are the windows of :func:`hexfeat.cut_windows`; they default to the model's metadata
    ``window_s`` and ``hop_s``, ``hop_s`` to ``window_s``; the grid rate is the feature
    set's ``rate_hz``. A window over two samples of a sensor more than ``max_gap`` apart
    is skipped with reason ``"gap"`` (the one gap rule of both forms,
    :mod:`hexfeat.streaming.channels`); ``max_rows`` (default :data:`DEFAULT_MAX_ROWS`, at
    most ``2**24``) caps the samples each sensor holds while windows wait.

    Both: ``smoothing``: ``None``, ``k`` (majority of the last ``k`` classified windows;
    a tie goes to the tied class chosen most recently) or ``("sum", k)`` (the class of
    the summed scores). ``keep_features`` returns each window's feature vector with its
    result. ``fusion``: ``None``, a switch probability ``s`` or ``(s, temperature)``:
    the windows' probabilities fused by the Bayes filter (``docs/math.md`` §6, bit for
    bit :func:`hexfeat.evaluation.fusion.bayes_filter` on the same windows); needs a
    model with probabilities and replaces ``smoothing``. ``unknown`` (default: whenever
    the model carries a novelty score, :func:`hexfeat.with_novelty`): report windows
    whose novelty score is above the threshold as :data:`~hexfeat.streaming.servo.UNKNOWN`.
    ``gait``: the gait code the robot walks, for a per-gait model
    (:class:`~hexfeat.PerGaitModel`; required for one, a :class:`~hexfeat.ConfigError`
    with any other model): every window is classified by that gait's model, as
    ``model.predict(model.with_gait(X, gait))`` offline; a code the model does not
    have is a :class:`~hexfeat.ModelError` (unless it has a pooled model).
    """

    __slots__ = ("_channels", "_channels_of", "_classes", "_native", "_rate")

    @overload
    def __init__(
        self,
        model: Any,
        hop: float | None = None,
        smoothing: Any = None,
        *,
        max_gap: float | None = None,
        keep_features: bool = False,
        max_rows: int | None = None,
        unknown: bool | None = None,
        fusion: Any = None,
        gait: float | None = None,
    ) -> None: ...

    @overload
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
        gait: float | None = None,
    ) -> None: ...

    def __init__(self, model: Any, *args: Any, **kwargs: Any) -> None:
        # the second positional argument is ``hop`` (a number or None) or ``sensors``
        if "sensors" in kwargs or (args and not isinstance(args[0], (Real, type(None)))):
            form = sensor_engine(model, *args, **kwargs)
            self._native = form.engine
            self._classes = form.classes
            self._channels_of: dict[str, list[str]] | None = form.channels_of
            self._channels = form.channels
            self._rate = form.rate_hz
        else:
            self._native, self._classes = servo_engine(model, *args, **kwargs)
            self._channels_of = None
            self._channels = []
            self._rate = float(self._native.rate_hz)

    # -- state -------------------------------------------------------------------------

    @property
    def classes_(self) -> npt.NDArray[Any]:
        return self._classes.copy()

    @property
    def sensors(self) -> dict[str, list[str]] | None:
        """The sensors and their channels (``None`` for servo rows)."""
        return None if self._channels_of is None else dict(self._channels_of)

    @property
    def channels(self) -> list[str]:
        """The full channel names ``SENSOR.CHANNEL``, in the recording's order (empty for
        servo rows)."""
        return list(self._channels)

    @property
    def hop(self) -> float:
        return float(self._native.hop)

    @property
    def window_s(self) -> float:
        """Window length in seconds."""
        return float(self._native.window_s)

    @property
    def rate_hz(self) -> float:
        """The grid rate, Hz."""
        return self._rate

    @property
    def max_gap(self) -> float:
        return float(self._native.max_gap)

    @property
    def max_rows(self) -> int:
        """The row cap: most samples buffered (per sensor) while windows wait."""
        return int(self._native.max_rows)

    @property
    def buffered_rows(self) -> Any:
        """Samples held now: an int for servo rows (at most one window's worth plus
        four), a dict per sensor for named sensors."""
        return self._per_sensor(self._native.buffered_rows)

    @property
    def capacity_rows(self) -> Any:
        """Samples the buffers hold without growing (an int, or a dict per sensor)."""
        return self._per_sensor(self._native.capacity_rows)

    @property
    def duplicates(self) -> int:
        """Exact duplicate rows dropped since the last reset."""
        return int(self._native.duplicates)

    @property
    def next_window_start(self) -> float | None:
        """Start time of the next window (``None`` before every sensor has a sample)."""
        start: float | None = self._native.next_window_start
        return start

    def _per_sensor(self, rows: list[int]) -> int | dict[str, int]:
        if self._channels_of is None:
            return max(rows)
        return dict(zip(self._channels_of, rows, strict=True))

    # -- input -------------------------------------------------------------------------

    def push(self, *args: Any) -> list[StreamResult]:
        """Servo rows: ``push(t, goal, actual)``, ``t`` ``(n,)`` or ``(n, S)``,
        ``goal``/``actual`` ``(n, S)``. Named sensors: ``push(sensor, t, data)``, ``t``
        ``(n,)`` seconds, ``data`` ``(n, C)`` (``(n,)`` for a one-channel sensor), the
        channels in the order given at construction.

        Returns the results the chunk completed, in window order. A chunk with a late,
        out-of-order or repeated-time sample (other than an exact duplicate, which is
        dropped), a non-finite timestamp (for named sensors, any non-finite value), a
        wrong shape or more samples than ``max_rows`` allows raises and changes nothing.
        """
        if len(args) != 3:
            form = "(t, goal, actual)" if self._channels_of is None else "(sensor, t, data)"
            raise TypeError(f"push{form} takes 3 arguments, got {len(args)}")
        if self._channels_of is None:
            t, goal, actual = args
            raw = self._native.push_rows(
                as_f64("t", t, (1, 2)), as_f64("goal", goal, 2), as_f64("actual", actual, 2)
            )
        else:
            sensor, t, data = args
            if not isinstance(sensor, str):
                raise InputError(
                    f"sensor: unknown sensor {sensor!r} (sensors: {list(self._channels_of)})"
                )
            # as_f64's checks inline for float64 C-contiguous arrays, the common case
            if not (
                type(t) is np.ndarray and t.dtype is F64 and t.ndim == 1 and t.flags.c_contiguous
            ):
                t = as_f64("t", t, 1)
            if not (
                type(data) is np.ndarray
                and data.dtype is F64
                and 0 < data.ndim < 3
                and data.flags.c_contiguous
            ):
                data = as_f64("data", data, (1, 2))
            raw = self._native.push(sensor, t, data)
        if not raw:  # most calls complete no window
            return []
        classes = self._classes
        return [_result(classes, r) for r in raw]

    def push_many(self, chunks: Mapping[str, tuple[Any, Any]]) -> list[StreamResult]:
        """Named sensors: several sensors' samples in one call, ``{sensor: (t, data)}``
        (``t`` ``(n,)`` seconds, ``data`` ``(n, C)`` or ``(n,)`` for a one-channel
        sensor), crossing into the engine once: the results are those of pushing the
        chunks one by one (in any order). One transaction: a refused chunk (an error
        naming ``chunks['SENSOR']``) changes nothing of any of them. The arrays are
        read, never modified.
        """
        if self._channels_of is None:
            raise InputError(
                "chunks: a servo stream takes rows, push(t, goal, actual); push_many is "
                "for streams of named sensors"
            )
        if type(chunks) is dict:
            try:  # float64 C-contiguous arrays in (t, data) pairs: straight to the engine
                raw = self._native.push_many(chunks)
            except TypeError as exc:  # anything else: converted and checked here
                if not str(exc).startswith(_CONVERT):
                    raise  # an external block's own TypeError
                raw = self._native.push_many(self._checked(chunks))
        elif isinstance(chunks, Mapping):
            raw = self._native.push_many(self._checked(chunks))
        else:
            raise InputError(
                "chunks: expected a mapping of sensor name to (t, data), e.g. "
                f"{{'imu': (t, data)}}, got {type(chunks).__name__}"
            )
        if not raw:  # most calls complete no window
            return []
        classes = self._classes
        return [_result(classes, r) for r in raw]

    def _checked(self, chunks: Mapping[str, Any]) -> dict[str, tuple[Any, Any]]:
        """``chunks`` of :meth:`push_many` checked, each ``(t, data)`` as float64
        C-contiguous arrays (the caller's arrays are not modified), the errors naming
        ``chunks['SENSOR']``."""
        known = self._channels_of or {}
        out = {}
        for sensor, chunk in chunks.items():
            if not isinstance(sensor, str) or sensor not in known:
                raise InputError(f"chunks: unknown sensor {sensor!r} (sensors: {list(known)})")
            if not isinstance(chunk, (tuple, list)) or len(chunk) != 2:
                got = type(chunk).__name__
                if isinstance(chunk, (tuple, list)):
                    got += f" of {len(chunk)}"
                raise ShapeError(f"chunks[{sensor!r}]: expected a pair (t, data), got a {got}")
            t, data = chunk
            out[sensor] = (
                as_f64(f"chunks[{sensor!r}].t", t, 1),
                as_f64(f"chunks[{sensor!r}].data", data, (1, 2)),
            )
        return out

    def finish(self) -> list[StreamResult]:
        """The windows still waiting, computed as the offline path does at the end of
        a recording; pushing again needs :meth:`reset`."""
        classes = self._classes
        return [_result(classes, r) for r in self._native.finish()]

    def reset(self) -> None:
        """Forget every sample and result (keeps the buffers' capacity)."""
        self._native.reset()

    def __repr__(self) -> str:
        if self._channels_of is None:
            return (
                f"StreamingClassifier(hop={self.hop}, window_s={self.window_s}, "
                f"buffered_rows={self.buffered_rows})"
            )
        return (
            f"StreamingClassifier(sensors={list(self._channels_of)}, "
            f"window_s={self.window_s}, hop={self.hop}, rate_hz={self._rate})"
        )


#: The same class: ``MultiChannelStreamingClassifier(model, sensors, ...)`` is
#: ``StreamingClassifier(model, sensors, ...)``.
MultiChannelStreamingClassifier = StreamingClassifier
