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
use any more are dropped, so memory stays at about one window per sensor.

**Limits.** A sensor's samples are kept in a buffer that grows by doubling, so a push
costs its own samples, not the buffer's. While a sensor is silent no window completes
and the others' samples pile up: each sensor holds at most ``max_rows`` samples
(default :data:`DEFAULT_MAX_ROWS`), and a chunk that would take its sensor past that is
refused whole (:class:`~hexfeat.ShapeError` naming the silent sensors; nothing of it is
kept). A refused chunk, of any kind, leaves the stream as it was. Finite readings whose
resampled values or features overflow double precision (``1e308``) skip the windows
that use them with reason ``"overflow"``, as the servo stream does; later windows are
computed as usual.

This path runs in Python over the feature set's extractors (the period features in
Rust): a 1.7-s BorealTC window of 10 channels takes about a millisecond.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64, positive_number
from hexfeat.errors import (
    ConfigError,
    FeatureMismatchError,
    GaitPhaseError,
    InputError,
    ModelError,
    NonFiniteError,
    ShapeError,
    TimestampError,
)
from hexfeat.features.channels import (
    Segments,
    _name,
    grid_count,
    grid_origin,
    grid_size,
    on_grid,
    window_offset,
)
from hexfeat.features.featureset import FeatureSet
from hexfeat.streaming.servo import StreamResult, _smoothing

__all__ = ["MultiChannelStreamingClassifier"]

Array = npt.NDArray[np.float64]

#: Samples one sensor may hold while windows wait (a silent sensor keeps them waiting):
#: 2**22, 70 minutes of a 1 kHz sensor; ``max_rows`` may be up to 2**24.
DEFAULT_MAX_ROWS = 1 << 22


def _metadata_seconds(model: Any, key: str) -> float | None:
    text = model.metadata.get(key)
    if text is None:
        return None
    try:
        return positive_number(f"model metadata {key!r}", float(text))
    except ValueError:
        raise ModelError(f"model metadata {key!r}: expected seconds, got {text!r}") from None


_BufferState = tuple[Array, Array, int, int, "float | None"]


class _SensorBuffer:
    """One sensor's samples still needed: times ``t`` ``(n,)`` and ``x`` ``(n, C)``,
    the live rows ``lo:hi`` of arrays that grow by doubling (a push copies its own
    samples only; dropping old samples moves ``lo``)."""

    __slots__ = ("_t", "_x", "first", "hi", "lo", "name")

    def __init__(self, name: str, n_channels: int) -> None:
        self.name = name
        self._t: Array = np.empty(0)
        self._x: Array = np.empty((0, n_channels))
        self.lo = 0
        self.hi = 0
        self.first: float | None = None

    @property
    def t(self) -> Array:
        return self._t[self.lo : self.hi]

    @property
    def x(self) -> Array:
        return self._x[self.lo : self.hi]

    @property
    def size(self) -> int:
        return self.hi - self.lo

    def append(self, tt: Array, x: Array) -> None:
        n = tt.size
        if self.hi + n > self._t.size:
            # New arrays, never a move inside the old ones: a saved state (see
            # `state`) keeps seeing its rows.
            live = self.size
            cap = max(16, 2 * (live + n))
            t_new = np.empty(cap)
            x_new = np.empty((cap, self._x.shape[1]))
            t_new[:live] = self.t
            x_new[:live] = self.x
            self._t, self._x, self.lo, self.hi = t_new, x_new, 0, live
        self._t[self.hi : self.hi + n] = tt
        self._x[self.hi : self.hi + n] = x
        self.hi += n
        if self.first is None:
            self.first = float(tt[0])

    def state(self) -> _BufferState:
        """What :meth:`restore` needs to undo later appends and drops (appends write
        past ``hi`` only, and growing allocates new arrays)."""
        return (self._t, self._x, self.lo, self.hi, self.first)

    def restore(self, state: _BufferState) -> None:
        self._t, self._x, self.lo, self.hi, self.first = state

    def upto(self, t_ref: float, q: float) -> int:
        """Samples with ``t - t_ref <= q``: the interval rule of the interpolant of the
        offsets ``t - t_ref`` at grid point ``q`` (:func:`hexfeat.channels.on_grid`),
        found on ``t`` and settled on the offsets without computing them all."""
        t = self.t
        i = int(np.searchsorted(t, t_ref + q, side="right"))
        while i > 0 and t[i - 1] - t_ref > q:
            i -= 1
        while i < t.size and t[i] - t_ref <= q:
            i += 1
        return i

    def after(self, t_ref: float, q: float) -> int:
        """Samples later than grid point ``q`` (offset to ``t_ref``)."""
        return self.size - self.upto(t_ref, q)

    def drop_before(self, t_ref: float, q: float) -> None:
        """Forget the samples no window from grid point ``q`` (offset to ``t_ref``) on
        depends on (keep one sample before the interval holding ``q``)."""
        j = self.upto(t_ref, q) - 2
        if j > 0:
            self.lo += j


class MultiChannelStreamingClassifier:
    """Classify the windows of a multi-channel recording as its samples arrive.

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
    has no minimum is skipped with reason ``"phase"`` (offline, the feature set raises),
    one whose resampled values or features overflow with reason ``"overflow"``.
    ``keep_features`` returns each window's feature vector with its result.

    ``hop_s`` must start fewer than ``hexfeat._native.MAX_WINDOWS`` (5e7) windows per
    window length (the offline hop rule of :func:`hexfeat.recording_features` over one
    window; a smaller hop is a :class:`~hexfeat.ConfigError`). ``max_rows`` (default
    :data:`DEFAULT_MAX_ROWS`, at most ``2**24``) caps the samples each sensor holds
    while windows wait (module docs, "Limits").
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
        self._model = model
        self._fs = fs
        self._rate = float(fs.rate_hz)
        if not isinstance(sensors, Mapping) or not sensors:
            raise InputError(
                "sensors: expected a mapping of sensor name to channel names, e.g. "
                f"{{'imu': ['wx', 'wy']}}, got {sensors!r}"
            )
        self._sensors: dict[str, int] = {}
        self._channels_of: dict[str, list[str]] = {}
        channels: list[str] = []
        for s, chans in sensors.items():
            _name("sensors", s)
            if isinstance(chans, str) or not isinstance(chans, Sequence) or not chans:
                raise ShapeError(f"sensors[{s!r}]: expected a list of channel names, got {chans!r}")
            names = [_name(f"sensors[{s!r}][{i}]", c) for i, c in enumerate(chans)]
            if len(set(names)) != len(names):
                raise InputError(f"sensors[{s!r}]: duplicate channel name")
            self._sensors[s] = len(names)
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
        self._max_rows = int(max_rows)
        self._n = round(self._window_s * self._rate)
        if self._n < 2:
            raise ConfigError(f"window_s: {self._window_s} s is fewer than 2 samples")
        self._max_gap = self._window_s if max_gap is None else positive_number("max_gap", max_gap)
        self._mode, self._k = _smoothing(smoothing)
        if self._k is not None and self._k < 1:
            raise ConfigError(f"smoothing: must smooth over at least 1 window, got {self._k}")
        self._keep = bool(keep_features)
        self._classes = np.asarray(model.classes_)
        self.reset()

    # -- state -------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget every sample and result."""
        self._buf = {s: _SensorBuffer(s, c) for s, c in self._sensors.items()}
        self._t0: float | None = None
        self._m = 0
        self._finished = False
        self._history: deque[tuple[int, Array]] = deque()
        # what the current push added to and dropped from the history (for _restore)
        self._added = 0
        self._dropped: list[tuple[int, Array]] = []
        self._duplicates = 0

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
    def duplicates(self) -> int:
        """Exact duplicate rows dropped since the last reset."""
        return self._duplicates

    @property
    def max_rows(self) -> int:
        """Most samples one sensor holds while windows wait."""
        return self._max_rows

    @property
    def buffered_rows(self) -> dict[str, int]:
        """Samples held now, per sensor."""
        return {s: b.size for s, b in self._buf.items()}

    @property
    def next_window_start(self) -> float | None:
        """Start time of the next window (``None`` until every sensor has sent a sample)."""
        if self._t0 is None:
            return None
        return self._t0 + self._start(self._m) / self._rate

    # -- input -------------------------------------------------------------------------

    def push(self, sensor: str, t: Any, data: Any) -> list[StreamResult]:
        """Push ``n`` samples of one sensor: ``t`` ``(n,)`` seconds, ``data`` ``(n, C)``
        (``(n,)`` for a one-channel sensor), channels in the order given at construction.

        Returns the results the samples completed, in window order. A chunk with a
        non-finite value, a wrong shape, a sample not later than the sensor's last
        one (other than an exact duplicate of it, which is dropped), or more samples than
        its sensor may hold (``max_rows``) raises and changes nothing.
        """
        if self._finished:
            raise InputError("push: the stream is finished; call reset() to start again")
        # a name first: a list is unhashable, `in` would raise a TypeError
        if not isinstance(sensor, str) or sensor not in self._buf:
            raise InputError(f"sensor: unknown sensor {sensor!r} (sensors: {list(self._buf)})")
        buf = self._buf[sensor]
        c = self._sensors[sensor]
        tt = as_f64("t", t, 1)
        x = as_f64("data", data, (1, 2))
        if x.ndim == 1:
            x = x.reshape(-1, 1) if c == 1 else x.reshape(1, -1)
        if x.shape != (tt.size, c):
            raise ShapeError(
                f"data: expected shape ({tt.size}, {c}) for sensor {sensor!r} "
                f"({tt.size} times, {c} channels), got {np.shape(data)}"
            )
        if not np.isfinite(tt).all():
            i = int(np.flatnonzero(~np.isfinite(tt))[0])
            raise NonFiniteError(f"t[{i}]: timestamp is {tt[i]}")
        if not np.isfinite(x).all():
            r, j = (int(v) for v in np.argwhere(~np.isfinite(x))[0])
            name = self._channels_of[sensor][j]
            raise NonFiniteError(f"data[{r}, {j}]: {sensor}.{name} is {x[r, j]}")
        if tt.size == 0:
            return []
        steps_ok = tt.size == 1 or bool((tt[1:] > tt[:-1]).all())
        n_dup = 0
        if not (steps_ok and (buf.size == 0 or tt[0] > buf.t[-1])):
            # not the common case (every sample later than the one before)
            keep = self._check_order(sensor, buf, tt, x)
            n_dup = int(tt.size - keep.sum())
            tt, x = tt[keep], x[keep]
        if buf.size + tt.size > self._max_rows:
            raise ShapeError(self._full_message(sensor, buf, tt.size))
        saved = self._state()
        try:
            self._duplicates += n_dup
            if tt.size == 0:
                return []
            buf.append(tt, x)
            out = self._advance(at_end=False)
            if self._t0 is not None:
                t_ref, frac = grid_origin(self._t0)
                buf.drop_before(t_ref, frac + self._start(self._m) / self._rate)
        except BaseException:
            self._restore(saved)
            raise
        return out

    def _full_message(self, sensor: str, buf: _SensorBuffer, n: int) -> str:
        """Why a chunk of ``n`` samples of ``sensor`` does not fit: the sensors the
        windows wait for."""
        if self._t0 is None:
            waiting = [b.name for b in self._buf.values() if b.first is None]
            why = f"no sample yet from {waiting}"
        else:
            k2 = self._start(self._m)
            t_ref, frac = grid_origin(self._t0)
            last = frac + (k2 + self._n - 1) / self._rate
            waiting = [b.name for b in self._buf.values() if b.after(t_ref, last) < 2]
            why = f"the window at t = {self._t0 + k2 / self._rate} s waits for {waiting}"
        return (
            f"data: sensor {sensor!r} holds {buf.size} samples and this chunk adds {n}, more "
            f"than max_rows = {self._max_rows} per sensor ({why}); nothing of this chunk "
            "was kept (push the silent sensors, or reset())"
        )

    def _state(self) -> tuple[Any, ...]:
        """Everything a push or finish changes, for :meth:`_restore` (the smoothing
        history through a journal of the push's changes, not a copy)."""
        bufs = {s: b.state() for s, b in self._buf.items()}
        self._added, self._dropped = 0, []
        return (bufs, self._t0, self._m, self._duplicates)

    def _restore(self, saved: tuple[Any, ...]) -> None:
        bufs, self._t0, self._m, self._duplicates = saved
        for s, b in self._buf.items():
            b.restore(bufs[s])
        for _ in range(self._added):
            self._history.pop()
        self._history.extendleft(reversed(self._dropped))
        self._added, self._dropped = 0, []

    def _check_order(
        self, sensor: str, buf: _SensorBuffer, tt: Array, x: Array
    ) -> npt.NDArray[np.bool_]:
        """The rows to keep: raises for a sample not later than the one before it
        (unless it is an exact duplicate of it, which is dropped; the caller counts it)."""
        c = x.shape[1]
        if buf.size:
            prev_t = np.concatenate([buf.t[-1:], tt[:-1]])
            prev_x = np.concatenate([buf.x[-1:], x[:-1]])
        else:
            prev_t = np.concatenate([[-np.inf], tt[:-1]])
            prev_x = np.concatenate([np.full((1, c), np.nan), x[:-1]])
        same = tt == prev_t
        dup = same & np.all(x == prev_x, axis=1)
        late = np.flatnonzero((tt < prev_t) | (same & ~dup))
        if late.size:
            i = int(late[0])
            raise TimestampError(
                f"t[{i}]: samples of sensor {sensor!r} must come in time order, got "
                f"{tt[i]!r} after {prev_t[i]!r}"
            )
        keep: npt.NDArray[np.bool_] = ~dup
        return keep

    def finish(self) -> list[StreamResult]:
        """The windows still waiting, computed as the offline path does at the end of
        the recording; pushing again needs :meth:`reset`."""
        if self._finished:
            return []
        saved = self._state()
        try:
            out = self._advance(at_end=True)
        except BaseException:
            self._restore(saved)
            raise
        self._finished = True
        return out

    # -- windows -----------------------------------------------------------------------

    def _start(self, m: int) -> int:
        """Grid sample of window ``m``'s first point (as cut_windows gives it)."""
        return window_offset(m, self._hop, self._rate)

    def _advance(self, at_end: bool) -> list[StreamResult]:
        bufs = list(self._buf.values())
        if any(b.first is None for b in bufs):
            return []
        if self._t0 is None:
            self._t0 = max(float(b.first) for b in bufs if b.first is not None)
        t0, rate, n = self._t0, self._rate, self._n
        t_ref, frac = grid_origin(t0)
        limit = None
        if at_end:
            t1 = min(float(b.t[-1]) for b in bufs)
            limit = (grid_count(t0, t1, rate), grid_size(t0, t1, rate)) if t1 > t0 else (0, 0)
        out: list[StreamResult] = []
        while True:
            k = window_offset(self._m, self._hop, rate)
            k2 = self._start(self._m)
            last = frac + (k2 + n - 1) / rate  # on the offsets of grid_origin
            if limit is not None:
                if k + n > limit[0]:
                    break
                if k2 < 0 or k2 + n > limit[1]:
                    self._m += 1  # offline: dropped (outside the grid)
                    continue
            elif any(b.after(t_ref, last) < 2 for b in bufs):
                break
            r = self._window(self._m, k2, limit)
            out.append(r)
            self._m += r.n_windows
            nxt = frac + self._start(self._m) / rate
            for b in bufs:
                b.drop_before(t_ref, nxt)
        return out

    def _window(self, m: int, k2: int, limit: tuple[int, int] | None) -> StreamResult:
        t0, rate, n = self._t0, self._rate, self._n
        assert t0 is not None
        k = np.arange(k2, k2 + n)
        t_ref, frac = grid_origin(t0)
        rel = frac + k / rate  # interpolated on the offsets of grid_origin, as offline
        grid = t0 + k / rate
        first, last = float(grid[0]), float(grid[-1])
        gap_end, message = -np.inf, ""
        for b in self._buf.values():
            lo = max(int(np.searchsorted(b.t, first, side="right")) - 1, 0)
            hi = min(int(np.searchsorted(b.t, last, side="right")) + 1, b.t.size)
            gaps = np.diff(b.t[lo:hi])
            wide = np.flatnonzero(gaps > self._max_gap)
            if wide.size and float(b.t[lo + wide[-1] + 1]) > gap_end:
                gap_end = float(b.t[lo + wide[-1] + 1])
                message = (
                    f"sensor {b.name!r}: {float(gaps[wide[-1]]):.3f} s between two samples "
                    f"(max_gap {self._max_gap} s)"
                )
        if message:
            # every window with a grid point before the gap's end holds the gap
            stop = m + 1
            while t0 + self._start(stop) / rate < gap_end and (
                limit is None or window_offset(stop, self._hop, rate) + n <= limit[0]
            ):
                stop += 1
            return self._skipped(m, stop - m, first, message)
        try:
            cols: list[Array] = []
            for b in self._buf.values():
                try:
                    cols += on_grid(b.t, b.x, rel, t_ref)
                except NonFiniteError as exc:
                    raise NonFiniteError(f"sensor {b.name!r}: {exc}") from None
            seg = Segments(
                t=grid,
                x=np.ascontiguousarray(np.column_stack(cols)),
                channels=self._channels,
                rate_hz=rate,
                starts=np.zeros(1, dtype=np.int64),
                lengths=np.full(1, n, dtype=np.int64),
            )
            X, _ = self._fs.transform(seg)
            scores = self._scores(X)[0]
            if not np.isfinite(scores).all():
                raise NonFiniteError(f"model: the window's scores are not finite ({scores})")
        except GaitPhaseError as exc:
            return self._skipped(m, 1, first, str(exc), reason="phase")
        except NonFiniteError as exc:
            # finite readings (1e308) whose interpolant, features or scores overflow:
            # this window is skipped, later ones are computed (the servo stream's rule)
            return self._skipped(m, 1, first, str(exc), reason="overflow")
        cls = self._window_class(X, scores)
        return StreamResult(
            index=m,
            n_windows=1,
            t_start=first,
            t_end=first + self._window_s,
            label=self._classes[self._smooth(cls, scores)],
            window_label=self._classes[cls],
            decision=scores,
            reason=None,
            message=None,
            features=X[0] if self._keep else None,
        )

    def _skipped(
        self, m: int, count: int, t_start: float, message: str, reason: str = "gap"
    ) -> StreamResult:
        """Windows ``m .. m + count`` skipped (one result for a gap's windows)."""
        assert self._t0 is not None
        t_last = self._t0 + self._start(m + count - 1) / self._rate
        return StreamResult(
            index=m,
            n_windows=count,
            t_start=t_start,
            t_end=t_last + self._window_s,
            label=None,
            window_label=None,
            decision=None,
            reason=reason,
            message=message,
        )

    # -- model -------------------------------------------------------------------------

    def _scores(self, X: Array) -> Array:
        """The model's scores: decision values of an SVM, probabilities of naive Bayes
        (as the servo stream)."""
        if hasattr(self._model, "decision_function"):
            return np.asarray(self._model.decision_function(X), dtype=np.float64).reshape(1, -1)
        return np.asarray(self._model.predict_proba(X), dtype=np.float64).reshape(1, -1)

    def _window_class(self, X: Array, scores: Array) -> int:
        """The window's own class: for an SVM the vote on its decision values, which is
        what ``predict`` computes from the same decisions (no second pass over the
        support vectors); for naive Bayes ``predict`` itself (the first maximum of the
        joint log likelihood, which the probabilities may tie)."""
        if hasattr(self._model, "decision_function"):
            return self._choose(scores)
        return int(np.flatnonzero(self._classes == self._model.predict(X)[0])[0])

    def _choose(self, scores: Array) -> int:
        """The class of summed scores: the one-vs-one vote (ties to the lowest index;
        two classes: class 1 when the decision is >= 0) or the first largest probability."""
        if not hasattr(self._model, "decision_function"):
            return int(np.argmax(scores))
        n = self._classes.size
        if n == 2:
            return int(scores[0] >= 0.0)
        votes = np.zeros(n, dtype=np.int64)
        for (i, j), d in zip(self._model.pairs, scores.tolist(), strict=True):
            votes[i if d > 0.0 else j] += 1
        return int(np.argmax(votes))

    def _smooth(self, cls: int, scores: Array) -> int:
        if self._k is None:
            return cls
        self._history.append((cls, scores))
        self._added += 1
        while len(self._history) > self._k:
            self._dropped.append(self._history.popleft())
        if self._mode == "sum":
            return self._choose(np.sum([s for _, s in self._history], axis=0))
        counts: dict[int, int] = {}
        for c, _ in self._history:
            counts[c] = counts.get(c, 0) + 1
        best = max(counts.values())
        return next(c for c, _ in reversed(self._history) if counts[c] == best)

    def __repr__(self) -> str:
        return (
            f"MultiChannelStreamingClassifier(sensors={list(self._sensors)}, "
            f"window_s={self._window_s}, hop={self._hop}, rate_hz={self._rate})"
        )
