"""Multi-channel recordings from several sensors at different rates, and their cutting.

A :class:`MultiChannelRecording` holds one or more :class:`Sensor` blocks, each with its
own strictly increasing timestamps (seconds) and named channels (e.g. joint encoders at
50 Hz, an IMU at 100 Hz, pressure at 20 Hz), plus optional labels over time (a gait or
phase label that holds from its time to the next one's). A channel's full name is
``SENSOR.CHANNEL`` (``imu.wx``); feature names are ``SENSOR.CHANNEL.FEATURE``.

Cutting resamples every channel onto **one common grid** ``t0 + k / rate_hz`` with the
core's PCHIP (:func:`hexfeat.pchip`, as ``scipy.interpolate.PchipInterpolator``), at one
rate chosen by the user (default: the fastest sensor's median rate). There is no
extrapolation: the grid covers only ``[t0, t1]``, ``t0`` the latest first timestamp and
``t1`` the earliest last timestamp over the sensors, and a period or window that is not
inside it is dropped and counted in :attr:`Segments.n_dropped`. Three cuttings:

- :func:`cut_periods`: Hoffmann et al.'s 1-s periods inside epochs of one label, the
  first period(s) after every label change discarded (docs/math.md §3);
- :func:`cut_windows`: fixed windows with a hop (BorealTC's 1.7-s windows) by the window
  rule (each window interpolated at its own grid ``t_m + k / rate``,
  docs/architecture.md), the rule of every feature set offline and in the stream;
- :func:`cut_gait_cycles`: one segment per gait cycle, the cycles starting at the minima
  of a reference channel found by the core's :func:`hexfeat.gait_phase` (Best's minima
  rule, docs/math.md §1 "Gait phase").

The result is :class:`Segments`: the grid signal and ``(starts, lengths)`` in grid
samples, ready for :class:`hexfeat.features.featureset.FeatureSet`. The caller's arrays are never
modified.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64, positive_number
from hexfeat.errors import (
    ColumnError,
    ConfigError,
    InputError,
    NonFiniteError,
    RecordingFormatError,
    RowError,
    ShapeError,
    TimestampError,
    WindowError,
)
from hexfeat.features.servo import FeatureConfig, gait_phase, pchip

__all__ = [
    "MultiChannelRecording",
    "Segments",
    "Sensor",
    "cut_gait_cycles",
    "cut_periods",
    "cut_windows",
    "cycle_starts",
    "read_sensor_csv",
    "servo_recording",
]

Array = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_\-]*$")


def _name(arg: str, value: Any) -> str:
    if not isinstance(value, str) or not _NAME.match(value):
        raise InputError(
            f"{arg}: expected a name of letters, digits, '_' or '-' (no '.'), got {value!r}"
        )
    return value


def _check_times(arg: str, t: Array) -> None:
    if t.size < 2:
        raise TimestampError(f"{arg}: at least two samples are needed, got {t.size}")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise NonFiniteError(f"{arg}[{int(bad[0])}]: timestamp is {t[bad[0]]}")
    step = np.flatnonzero(np.diff(t) <= 0)
    if step.size:
        i = int(step[0]) + 1
        raise TimestampError(
            f"{arg}[{i}]: timestamps must be strictly increasing, got {t[i - 1]!r} then {t[i]!r}"
        )


@dataclass(frozen=True)
class Sensor:
    """One sensor: ``t`` ``(n,)`` seconds, strictly increasing; ``data`` ``(n, C)``
    finite (a 1-D ``data`` is one channel); ``channels`` one unique name per column."""

    name: str
    t: Array
    data: Array
    channels: tuple[str, ...]

    def __init__(self, name: str, t: Any, data: Any, channels: Sequence[str]) -> None:
        _name("name", name)
        tt = as_f64(f"{name}.t", t, 1).copy()
        d = as_f64(f"{name}.data", data, (1, 2)).copy()
        if d.ndim == 1:
            d = d.reshape(-1, 1)
        if isinstance(channels, str):
            raise ShapeError(f"{name}.channels: expected a sequence of names, got a string")
        chans = tuple(_name(f"{name}.channels[{i}]", c) for i, c in enumerate(channels))
        if len(set(chans)) != len(chans):
            dup = next(c for c in chans if chans.count(c) > 1)
            raise InputError(f"{name}.channels: duplicate channel name {dup!r}")
        if d.shape != (tt.size, len(chans)):
            raise ShapeError(
                f"{name}.data: expected shape ({tt.size}, {len(chans)}) (samples, channels), "
                f"got {d.shape}"
            )
        _check_times(f"{name}.t", tt)
        bad = np.argwhere(~np.isfinite(d))
        if bad.size:
            r, c = (int(v) for v in bad[0])
            raise NonFiniteError(f"{name}.{chans[c]}[{r}]: value is {d[r, c]}")
        tt.flags.writeable = False
        d.flags.writeable = False
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "t", tt)
        object.__setattr__(self, "data", d)
        object.__setattr__(self, "channels", chans)

    @property
    def median_rate_hz(self) -> float:
        """``1 / median(diff(t))``."""
        return 1.0 / float(np.median(np.diff(self.t)))


@dataclass
class Segments:
    """Segments of a recording on its common grid.

    ``t`` ``(N,)`` grid times (s), ``x`` ``(N, C)`` every channel resampled on it,
    ``channels`` the ``C`` full names, ``rate_hz`` the grid rate; segment ``i`` is
    ``x[starts[i] : starts[i] + lengths[i]]`` with ``labels[i]`` (or ``None``);
    ``n_dropped`` segments fell outside the grid (or were too short) and were left out.
    """

    t: Array
    x: Array
    channels: list[str]
    rate_hz: float
    starts: IntArray
    lengths: IntArray
    labels: list[Any] | None = None
    n_dropped: int = 0
    meta: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.starts.size)

    @property
    def start_times(self) -> Array:
        """Start time (s) of each segment."""
        return np.asarray(self.t[self.starts], dtype=np.float64)


class MultiChannelRecording:
    """Named channels of several sensors at their own rates, plus optional labels.

    ``sensors``: one or more :class:`Sensor` with unique names. ``label_times`` (strictly
    increasing, s) and ``label_values`` (one per time): label ``label_values[i]`` holds
    on ``[label_times[i], label_times[i+1])``, the last one to the end of the recording.
    ``meta``: free metadata (terrain, run, ...).
    """

    def __init__(
        self,
        sensors: Sequence[Sensor],
        label_times: Any = None,
        label_values: Sequence[Any] | None = None,
        meta: dict[str, Any] | None = None,
    ) -> None:
        ss = list(sensors)
        if not ss:
            raise InputError("sensors: expected one or more sensors, got none")
        for i, s in enumerate(ss):
            if not isinstance(s, Sensor):
                raise InputError(f"sensors[{i}]: expected a hexfeat.Sensor, got {s!r}")
        names = [s.name for s in ss]
        if len(set(names)) != len(names):
            dup = next(n for n in names if names.count(n) > 1)
            raise InputError(f"sensors: duplicate sensor name {dup!r}")
        self.sensors: tuple[Sensor, ...] = tuple(ss)
        self.meta: dict[str, Any] = dict(meta or {})
        self.label_times: Array | None = None
        self.label_values: list[Any] | None = None
        if (label_times is None) != (label_values is None):
            raise InputError("label_times and label_values: give both or neither")
        if label_times is not None and label_values is not None:
            lt = as_f64("label_times", label_times, 1).copy()
            if lt.size == 0:
                raise ShapeError("label_times: expected one or more label times, got none")
            bad = np.flatnonzero(~np.isfinite(lt))
            if bad.size:
                raise NonFiniteError(f"label_times[{int(bad[0])}]: is {lt[bad[0]]}")
            step = np.flatnonzero(np.diff(lt) <= 0)
            if step.size:
                raise TimestampError(
                    f"label_times[{int(step[0]) + 1}]: label times must be strictly increasing"
                )
            values = list(label_values)
            if len(values) != lt.size:
                raise ShapeError(
                    f"label_values: expected one label per label time ({lt.size}), "
                    f"got {len(values)}"
                )
            self.label_times = lt
            self.label_values = values

    @property
    def channels(self) -> list[str]:
        """Every channel's full name ``SENSOR.CHANNEL``, sensor after sensor."""
        return [f"{s.name}.{c}" for s in self.sensors for c in s.channels]

    @property
    def span(self) -> tuple[float, float]:
        """``(t0, t1)``: the time span every sensor covers; :class:`WindowError` if none."""
        t0 = max(float(s.t[0]) for s in self.sensors)
        t1 = min(float(s.t[-1]) for s in self.sensors)
        if t1 <= t0:
            raise WindowError(f"sensors: no time is covered by every sensor ({t0} > {t1})")
        return t0, t1

    def default_rate_hz(self) -> float:
        """The fastest sensor's median rate."""
        return max(s.median_rate_hz for s in self.sensors)

    def resample(self, rate_hz: float | None = None) -> tuple[Array, Array]:
        """Every channel on the common grid ``t0 + k / rate_hz``, ``t0 + k / rate_hz <= t1``.

        Returns ``(t, x)``, ``t`` ``(N,)`` and ``x`` ``(N, C)`` (channels in the order
        of :attr:`channels`), interpolated with :func:`hexfeat.pchip`.
        """
        rate = self.default_rate_hz() if rate_hz is None else positive_number("rate_hz", rate_hz)
        self.span  # noqa: B018  (the same WindowError as before for no common span)
        t, x = _native.resample_sensors(
            [s.t for s in self.sensors], [s.data for s in self.sensors], rate
        )
        return t, x

    def labels_at(self, times: Any) -> list[Any]:
        """The label in force at each of ``times`` (``None`` before the first label time)."""
        if self.label_times is None or self.label_values is None:
            raise InputError("labels: this recording has no labels over time")
        tq = as_f64("times", times, 1)
        idx = np.searchsorted(self.label_times, tq, side="right") - 1
        return [self.label_values[i] if i >= 0 else None for i in idx.tolist()]


def grid_origin(t0: float) -> tuple[float, float]:
    """``(t_ref, frac)``: the whole seconds of the grid's first time ``t0`` (towards
    zero) and the rest, ``t0 = t_ref + frac`` exactly. The grid is computed as ``frac +
    k / rate`` on the timestamps' offsets ``t - t_ref``, which are exact for Unix times:
    ``t0 + k / rate`` rounded to the ~2e-7 s resolution of a time near 1.7e9 s is never
    interpolated at (the servo path's ``window_origin``). For ``|t0| < 1`` this is the
    grid ``t0 + k / rate`` on the timestamps themselves, bit for bit."""
    t_ref = float(math.trunc(t0))
    return t_ref, t0 - t_ref


def on_grid(t: Array, data: Array, grid: Array, t_ref: float = 0.0) -> list[Array]:
    """Every column of ``data`` (samples at ``t``) interpolated at ``t_ref + grid``
    with :func:`hexfeat.pchip` on the offsets ``t - t_ref`` (:func:`grid_origin`): the
    resampling rule of :meth:`MultiChannelRecording.resample`, shared with the
    streaming classifier (a knot's slope depends only on its neighbours, so the samples
    around a window give the values of the whole recording, bit for bit)."""
    x = t - t_ref
    return [pchip(x, data[:, j], grid) for j in range(data.shape[1])]


def start_sample(start_s: float, t0: float, rate_hz: float) -> int:
    """The grid sample of a segment starting at ``start_s``: a start within 1e-6 of a
    sample is that sample (float rounding of ``k / rate``)."""
    return math.ceil((start_s - t0) * rate_hz - 1e-6)


def grid_count(t0: float, t1: float, rate_hz: float) -> int:
    """``floor((t1 - t0) rate + 1e-9) + 1``: the grid samples :func:`cut_windows` counts
    on ``[t0, t1]`` (one more than :func:`grid_size` when rounding puts the last past ``t1``)."""
    return math.floor((t1 - t0) * rate_hz + 1e-9) + 1


def grid_size(t0: float, t1: float, rate_hz: float) -> int:
    """Samples of the grid ``t0 + k / rate`` that are ``<= t1`` (on the offsets of
    :func:`grid_origin`, as the grid is interpolated)."""
    n = grid_count(t0, t1, rate_hz)
    t_ref, frac = grid_origin(t0)
    span = t1 - t_ref
    while n > 0 and frac + (n - 1) / rate_hz > span:
        n -= 1
    return n


def _segments(
    rec: MultiChannelRecording,
    rate_hz: float | None,
    starts_s: Sequence[float],
    lengths_n: Sequence[int],
    labels: list[Any] | None,
    extra_dropped: int = 0,
    starts_k: Sequence[int] | None = None,
) -> Segments:
    """``starts_k``: the segments' first grid samples when the caller knows them (a
    start time near 1.7e9 s does not give its sample back to within 1e-6 of one)."""
    rate = rec.default_rate_hz() if rate_hz is None else positive_number("rate_hz", rate_hz)
    t, x = rec.resample(rate)
    keep_s: list[int] = []
    keep_n: list[int] = []
    keep_l: list[Any] = []
    dropped = extra_dropped
    for i, (s, n) in enumerate(zip(starts_s, lengths_n, strict=True)):
        k = start_sample(s, float(t[0]), rate) if starts_k is None else int(starts_k[i])
        if k < 0 or k + n > t.size:
            dropped += 1
            continue
        keep_s.append(k)
        keep_n.append(n)
        if labels is not None:
            keep_l.append(labels[i])
    return Segments(
        t=t,
        x=x,
        channels=rec.channels,
        rate_hz=rate,
        starts=np.asarray(keep_s, dtype=np.int64),
        lengths=np.asarray(keep_n, dtype=np.int64),
        labels=keep_l if labels is not None else None,
        n_dropped=dropped,
        meta=dict(rec.meta),
    )


def cut_windows(
    rec: MultiChannelRecording,
    window_s: float,
    hop_s: float | None = None,
    rate_hz: float | None = None,
    grid: str = "window",
) -> Segments:
    """Fixed windows of ``N = round(window_s * rate)`` grid samples (halves away from
    zero, :func:`hexfeat._native.grid_points`) every ``hop_s`` (default ``window_s``:
    non-overlapping), by the window rule (docs/architecture.md, Best's servo rule):
    window ``m`` starts at ``t_m = t0 + m * hop_s``, exists while ``t_m + window_s <=
    t1``, and every channel is interpolated at its own grid ``t_m + k / rate`` (slopes
    once per recording); the segments are the windows stacked (``x`` holds ``window_s /
    hop_s`` times the grid when windows overlap). On it the
    :class:`~hexfeat.features.featureset.ServoError` block is ``recording_features``
    bit for bit, it is :meth:`~hexfeat.features.featureset.FeatureSet.transform_recording`'s
    rule, and the stream's (:class:`hexfeat.StreamingClassifier`). ``grid`` is
    ``"window"``, the one rule (the common grid of earlier versions, ``"common"``, is
    gone: :func:`cut_periods` and :func:`cut_gait_cycles` still cut one common grid).
    Windows carry the label in force at their start when the recording has labels.
    """
    w = positive_number("window_s", window_s)
    hop = w if hop_s is None else positive_number("hop_s", hop_s)
    rate = rec.default_rate_hz() if rate_hz is None else positive_number("rate_hz", rate_hz)
    if grid != "window":
        raise ConfigError(
            f"grid: expected 'window' (the one window rule, docs/architecture.md), got {grid!r}"
        )
    return _rule_windows(rec, w, hop, rate)


def _rule_windows(rec: MultiChannelRecording, w: float, hop: float, rate: float) -> Segments:
    """:func:`cut_windows` with ``grid="window"``."""
    rec.span  # noqa: B018  (the WindowError of no common span)
    try:
        x, starts, t = _native.rule_windows(
            [s.t for s in rec.sensors], [s.data for s in rec.sensors], w, hop, rate
        )
    except WindowError:
        # shorter than one window: no segment
        x, starts, t = np.empty((0, len(rec.channels))), np.empty(0), np.empty(0)
    except ConfigError as exc:
        text = str(exc)
        if text.startswith("hop:"):  # the core's rule names the servo path's argument
            raise ConfigError(f"hop_s:{text[4:]}") from None
        raise
    m = starts.size
    n = x.shape[0] // m if m else 0  # the rule's N = round(W fs), halves away from zero
    labels = rec.labels_at(starts) if rec.label_times is not None else None
    return Segments(
        t=t,
        x=x,
        channels=rec.channels,
        rate_hz=rate,
        starts=np.arange(m, dtype=np.int64) * n,
        lengths=np.full(m, n, dtype=np.int64),
        labels=labels,
        meta=dict(rec.meta),
    )


def servo_recording(
    t: Any,
    goal: Any,
    actual: Any,
    servos: Sequence[str] | None = None,
    meta: dict[str, Any] | None = None,
) -> MultiChannelRecording:
    """A servo log as a recording of named channels. Shared timestamps ``t`` ``(n,)``:
    sensors ``goal`` and ``actual``, one channel per servo (``goal.s0``, ``actual.s0``,
    ...); per-servo timestamps ``t`` ``(n, S)``: one sensor per servo with channels
    ``goal`` and ``actual`` (``s0.goal``, ``s0.actual``). ``servos``: the servo names
    (default ``s0``, ``s1``, ...). :class:`~hexfeat.features.featureset.ServoError`'s
    default patterns (``goal.*``, ``actual.*``) match the first layout; pass
    ``goal=["*.goal"], actual=["*.actual"]`` for the second."""
    g = as_f64("goal", goal, 2)
    a = as_f64("actual", actual, 2)
    if g.shape != a.shape:
        raise ShapeError(f"actual: expected the shape of goal {g.shape}, got {a.shape}")
    tt = as_f64("t", t, (1, 2))
    if tt.shape not in ((g.shape[0],), g.shape):
        raise ShapeError(f"t: expected ({g.shape[0]},) or {g.shape}, got {tt.shape}")
    names = [f"s{i}" for i in range(g.shape[1])] if servos is None else list(servos)
    if len(names) != g.shape[1]:
        raise ShapeError(f"servos: expected {g.shape[1]} names, got {len(names)}")
    if tt.ndim == 1:
        sensors = [Sensor("goal", tt, g, names), Sensor("actual", tt, a, names)]
    else:
        sensors = [
            Sensor(s, tt[:, i], np.column_stack([g[:, i], a[:, i]]), ("goal", "actual"))
            for i, s in enumerate(names)
        ]
    return MultiChannelRecording(sensors, meta=meta)


def cut_periods(
    rec: MultiChannelRecording,
    period_s: float = 1.0,
    discard: int = 1,
    rate_hz: float | None = None,
) -> Segments:
    """Hoffmann et al.'s periods (docs/math.md §3) inside the epochs of the labels.

    The recording's labels over time define **epochs**: an epoch starts at the first
    label time and at every label time whose label differs from the one before (a
    repeated label does not start an epoch) and ends where the next epoch starts (the
    last at the end of the grid). Each epoch is cut into whole periods of
    ``period_s`` starting at the epoch's start; the first ``discard`` periods of every
    epoch (default 1: the period right after a gait change, and after the start of the
    recording) are discarded, the rest are kept with the epoch's label. With
    Hoffmann's 2-s epochs this keeps exactly the second period of each. A period not
    covered by every sensor is dropped and counted in ``n_dropped`` (discarded periods
    are not counted).
    """
    if rec.label_times is None or rec.label_values is None:
        raise InputError("labels: cut_periods needs a recording with labels over time")
    p = positive_number("period_s", period_s)
    if isinstance(discard, bool) or not isinstance(discard, (int, np.integer)) or discard < 0:
        raise ConfigError(f"discard: expected an integer >= 0, got {discard!r}")
    rate = rec.default_rate_hz() if rate_hz is None else positive_number("rate_hz", rate_hz)
    n = round(p * rate)
    if n < 2:
        raise ConfigError(f"period_s: {p} s is fewer than 2 samples at {rate} Hz")
    lt, lv = rec.label_times, rec.label_values
    epoch_t = [float(lt[0])]
    epoch_l = [lv[0]]
    for ti, li in zip(lt[1:].tolist(), lv[1:], strict=True):
        if li != epoch_l[-1]:
            epoch_t.append(float(ti))
            epoch_l.append(li)
    t_end = max(float(s.t[-1]) for s in rec.sensors)  # the end of the longest sensor
    ends = [*epoch_t[1:], t_end]
    starts: list[float] = []
    starts_k: list[int] = []
    labels: list[Any] = []
    t0 = rec.span[0]
    for e0, e1, lab in zip(epoch_t, ends, epoch_l, strict=True):
        j = int(discard)
        # a period [e0 + j p, e0 + (j+1) p) must end by the epoch's end
        while e0 + (j + 1) * p <= e1 + 1e-9:
            starts.append(e0 + j * p)
            # the sample from the offset to t0 (exact for Unix times), not from the
            # rounded start time
            starts_k.append(math.ceil(((e0 - t0) + j * p) * rate - 1e-6))
            labels.append(lab)
            j += 1
    return _segments(rec, rate, starts, [n] * len(starts), labels, starts_k=starts_k)


def cut_gait_cycles(
    rec: MultiChannelRecording,
    reference: str,
    gait_period_s: float,
    rate_hz: float | None = None,
    min_samples: int = 6,
) -> Segments:
    """One segment per gait cycle: from one minimum of the ``reference`` channel to the
    next, on the common grid.

    The minima are those of Best's rule (docs/math.md §1 "Gait phase": strict local
    minima, runs of equal values at their middle, kept from the lowest up at least
    ``round(0.5 * gait_period_s * rate)`` samples apart), found by the core's
    :func:`hexfeat.gait_phase` on the whole reference signal on the grid: a minimum is
    a sample where the phase wraps to 0. ``gait_phase`` works on any 1-D grid signal,
    so the reference channel is passed directly (no servo layout involved). Cycles
    shorter than ``min_samples`` are dropped and counted. Raises
    :class:`~hexfeat.GaitPhaseError` when the reference has no minimum.
    """
    chans = rec.channels
    if reference not in chans:
        raise InputError(f"reference: unknown channel {reference!r} (channels: {chans})")
    p = positive_number("gait_period_s", gait_period_s)
    rate = rec.default_rate_hz() if rate_hz is None else positive_number("rate_hz", rate_hz)
    t, x = rec.resample(rate)
    g = x[:, chans.index(reference)]
    minima = cycle_starts(g, FeatureConfig(fs=rate, gait_period=p))
    starts_s = [float(t[m]) for m in minima[:-1]]
    lengths = np.diff(minima).tolist()
    keep = [i for i, n in enumerate(lengths) if n >= min_samples]
    return _segments(
        rec,
        rate,
        [starts_s[i] for i in keep],
        [int(lengths[i]) for i in keep],
        None,
        extra_dropped=len(lengths) - len(keep),
        starts_k=[int(minima[i]) for i in keep],
    )


def cycle_starts(g: Any, config: FeatureConfig) -> IntArray:
    """The kept minima of Best's rule in ``g`` (sample indices, increasing), read off
    :func:`hexfeat.gait_phase`: the samples whose phase is 0 with a larger finite phase
    on the sample before (the extrapolated cycle before the first minimum also reaches
    0, but from a phase below 0, which is NaN)."""
    phi = gait_phase(g, config)
    prev = np.concatenate([[np.nan], phi[:-1]])
    return np.flatnonzero((phi == 0.0) & np.isfinite(prev) & (prev > 0.0)).astype(np.int64)


def read_sensor_csv(path: str | Path, name: str, time_column: str = "time") -> Sensor:
    """A :class:`Sensor` from a CSV file: a header line ``time,ch1,ch2,...`` then rows of
    numbers. Errors (:class:`~hexfeat.ColumnError`, :class:`~hexfeat.RowError`, or the
    :class:`Sensor` checks) name the file and, for a row, its line."""
    p = Path(path)
    try:
        with p.open(newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except UnicodeDecodeError as exc:
        raise RecordingFormatError(
            f"{p}: not a CSV text file (byte {exc.start} is not UTF-8: {exc.reason})"
        ) from exc
    except csv.Error as exc:  # e.g. a field over the csv module's size limit
        raise RowError(f"{p}: not a sensor CSV file: {exc}") from exc
    rows = [r for r in rows if r]
    if not rows:
        raise ColumnError(f"{p}: empty file, expected a header line '{time_column},...'")
    header = [h.strip() for h in rows[0]]
    if header[0] != time_column or len(header) < 2:
        raise ColumnError(
            f"{p}: line 1: expected a header '{time_column},CHANNEL,...', got {','.join(header)!r}"
        )
    width = len(header)
    values = np.empty((len(rows) - 1, width), dtype=np.float64)
    for i, r in enumerate(rows[1:]):
        if len(r) != width:
            raise RowError(f"{p}: line {i + 2}: expected {width} values, got {len(r)}")
        try:
            values[i] = [float(v) for v in r]
        except ValueError:
            raise RowError(f"{p}: line {i + 2}: not a number in {','.join(r)!r}") from None
        if not np.isfinite(values[i]).all():
            raise RowError(f"{p}: line {i + 2}: non-finite value in {','.join(r)!r}")
    try:
        return Sensor(name, values[:, 0], values[:, 1:], header[1:])
    except InputError as exc:
        raise type(exc)(f"{p}: {exc}") from None
