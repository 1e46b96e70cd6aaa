"""Composable feature sets: which extractors over which channels of a recording.

::

    fs = FeatureSet(
        [
            PeriodStats(channels=["imu.*"]),
            PhaseBins(channels=["leg.knee_*"], reference="leg.hip_FL", n_bins=16),
            Spectrum(channels=["imu.a*"], n_bins=25),
        ],
        rate_hz=100,
    )
    X, names = fs.transform(segments)  # segments from hexfeat.features.channels.cut_*

Channels are chosen by shell-style patterns (:func:`fnmatch.fnmatchcase`) over the full
channel names ``SENSOR.CHANNEL``; each pattern must match at least one channel, and a
channel matched by several patterns is taken once. The feature vector is the extractors'
blocks one after another; names are ``CHANNEL.FEATURE`` (``imu.wx.kurtosis``).

Extractors (each computed by the core; the classes hold the parameters, checks and
names): :class:`PeriodStats`, Hoffmann et al.'s 19 period features per channel
(docs/math.md §3); :class:`PhaseBins`, Best et al.'s phase-bin statistics over any
channel, the phase from the core's gait phase of a reference channel (§1);
:class:`Spectrum`, Best et al.'s frequency block over any channel (§1);
:class:`ServoError`, Best et al.'s 660 servo-error features; and the blocks of
:mod:`hexfeat.features.invariant` (§5).

A set of these kinds only (exactly these classes, not subclasses) is computed by the
core in one call per recording (``hexfeat_core::feature_set_segments``: every window's
``FeatureSetSpec::window_into``, the windows in parallel, the GIL released), bit for
bit the extractors' own ``transform``; any error there falls back to the extractors,
which raise it with its context (the segment, the channel). An extractor of another
kind (a subclass, or one registered with :func:`register_extractor`) runs its own
``transform``; :meth:`FeatureSet.native_spec` hands the core its features of one window.

A feature set is a plain dict with :meth:`FeatureSet.to_dict` / :meth:`FeatureSet.from_dict`
(JSON-safe), so an exported model can carry it and refuse the features of another set
with :meth:`FeatureSet.check_names`.
"""

from __future__ import annotations

import fnmatch
import json
import math
from collections.abc import Callable, Sequence
from itertools import repeat
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64, positive_number
from hexfeat.errors import (
    ConfigError,
    EmptyPhaseBinError,
    HexfeatError,
    InputError,
    ModelError,
    ModelFormatError,
    ShapeError,
)
from hexfeat.features.channels import MultiChannelRecording, Segments
from hexfeat.features.period import PERIOD_FEATURES, period_features_batch
from hexfeat.features.servo import FeatureConfig, gait_phase

__all__ = [
    "FORMAT",
    "Extractor",
    "FeatureSet",
    "PeriodStats",
    "PhaseBins",
    "ServoError",
    "Spectrum",
    "feature_set_json",
    "phase_bin_features",
    "register_extractor",
    "spectrum_features",
]

Array = npt.NDArray[np.float64]

#: The ``format`` value of :meth:`FeatureSet.to_dict`.
FORMAT = "hexfeat.features.featureset"
_VERSION = 1

PHASE_STATS: tuple[str, ...] = ("min", "max", "mean", "median", "std")
#: Spectral-shape name suffixes; ``spectral_`` keeps them apart from the period
#: features' ``skewness`` and ``kurtosis`` of the same channel.
SHAPE: tuple[str, ...] = (
    "spectral_centroid",
    "spectral_spread",
    "spectral_skewness",
    "spectral_kurtosis",
)


def _patterns(channels: Any) -> tuple[str, ...]:
    if isinstance(channels, str):
        raise ShapeError(
            f"channels: expected a list of channel patterns, got the string {channels!r}"
        )
    try:
        pats = tuple(channels)
    except TypeError:
        raise ShapeError(
            f"channels: expected a list of channel patterns, got {channels!r}"
        ) from None
    if not pats:
        raise ShapeError("channels: expected one or more channel patterns, got none")
    for i, p in enumerate(pats):
        if not isinstance(p, str) or not p:
            raise ShapeError(f"channels[{i}]: expected a non-empty str, got {p!r}")
    return pats


#: Most bins of a block (the core's bound on phase and frequency bins): far beyond any
#: gait or spectrum, it keeps a mistyped count from sizing the feature vector.
MAX_BINS = 100_000


def _int_at_least(arg: str, value: Any, lo: int, hi: int = MAX_BINS) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ConfigError(f"{arg}: expected an integer >= {lo}, got {value!r}")
    if not lo <= int(value) <= hi:
        raise ConfigError(f"{arg}: expected an integer from {lo} to {hi}, got {value!r}")
    return int(value)


def core_segments(seg: Segments, block: tuple[Any, ...]) -> Array:
    """The core's ``block`` (``hexfeat_core::Block`` over ``seg``'s channel indices) over
    every segment in one call (the segments in parallel, the GIL released); a window the
    core refuses is raised again naming the segment and its start."""
    spec = _native.FeatureSetSpec([block], len(seg.channels), seg.rate_hz)
    x = np.ascontiguousarray(seg.x, dtype=np.float64)
    starts = np.ascontiguousarray(seg.starts, dtype=np.int64)
    lengths = np.ascontiguousarray(seg.lengths, dtype=np.int64)
    if not len(starts):
        return np.empty((0, spec.n_features))
    try:
        out: Array = _native.feature_set_segments(spec, x, starts, lengths)
        return out
    except HexfeatError:
        pass
    # the window that fails, named (the batch's error does not say which)
    for i, (s, n) in enumerate(zip(starts.tolist(), lengths.tolist(), strict=True)):
        try:
            spec.window(np.ascontiguousarray(x[s : s + n]))
        except HexfeatError as exc:
            raise type(exc)(f"segment {i} (start {seg.t[s]:.3f} s): {exc}") from None
    raise AssertionError("unreachable: the batch failed on no window")  # pragma: no cover


def resolve(patterns: Sequence[str], channels: Sequence[str]) -> list[str]:
    """The channels matched by ``patterns``: pattern after pattern, each pattern's
    matches in the recording's order, each channel once. A pattern matching nothing is an
    :class:`~hexfeat.InputError`."""
    out: list[str] = []
    for p in patterns:
        hits = [c for c in channels if fnmatch.fnmatchcase(c, p)]
        if not hits:
            raise InputError(f"channels: pattern {p!r} matches no channel of {list(channels)}")
        out.extend(c for c in hits if c not in out)
    return out


class Extractor:
    """Base of the extractors: ``channels`` patterns, a block of features per segment."""

    kind: ClassVar[str] = ""

    def __init__(self, channels: Sequence[str]) -> None:
        self.channels = _patterns(channels)

    def params(self) -> dict[str, Any]:
        """The JSON-safe parameters besides ``kind`` and ``channels``."""
        return {}

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "channels": list(self.channels), **self.params()}

    def names(self, chans: list[str]) -> list[str]:
        """The feature names of this block for the resolved channels ``chans``."""
        raise NotImplementedError

    def transform(self, seg: Segments, chans: list[str]) -> Array:
        """``(len(seg), n_features)`` for the resolved channels ``chans``."""
        raise NotImplementedError

    def native_block(self, idx: list[int], channels: Sequence[str]) -> tuple[Any, ...] | None:
        """This block for the core (``hexfeat_core::Block``) over the channel indices
        ``idx`` of a recording with ``channels``; ``None`` for an extractor the core does
        not have (:meth:`FeatureSet.native_spec` then hands the core this extractor's
        :meth:`transform` of one window)."""
        return None

    def core_transform(self, seg: Segments, chans: list[str]) -> Array:
        """:meth:`transform` through the core: :func:`core_segments` of this
        extractor's :meth:`native_block`."""
        channels = list(seg.channels)
        block = self.native_block([channels.index(c) for c in chans], channels)
        if block is None:
            raise InputError(f"{type(self).__name__}: has no block in the core")
        return core_segments(seg, block)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Extractor) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash(repr(self.to_dict()))

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.to_dict().items() if k != "kind")
        return f"{type(self).__name__}({args})"


class PeriodStats(Extractor):
    """Hoffmann et al.'s 19 period features of each channel (docs/math.md §3), in Rust."""

    kind = "PeriodStats"

    def names(self, chans: list[str]) -> list[str]:
        return [f"{c}.{f}" for c in chans for f in PERIOD_FEATURES]

    def transform(self, seg: Segments, chans: list[str]) -> Array:
        if chans == seg.channels:
            x = seg.x  # every channel in order: no copy (period_features_batch checks it)
        else:
            idx = [seg.channels.index(c) for c in chans]
            x = np.ascontiguousarray(seg.x[:, idx])
        return period_features_batch(x, seg.rate_hz, seg.starts, seg.lengths)

    def native_block(self, idx: list[int], channels: Sequence[str]) -> tuple[Any, ...]:
        return ("PeriodStats", idx)


class PhaseBins(Extractor):
    """Best et al.'s phase-bin statistics (min, max, mean, median, std with ``n - 1``) of
    each channel in ``n_bins`` gait-phase bins; the phase of each segment from the
    minima of ``reference`` (:func:`hexfeat.gait_phase` with ``gait_period_s``), in
    Rust."""

    kind = "PhaseBins"

    def __init__(
        self,
        channels: Sequence[str],
        reference: str,
        n_bins: int = 16,
        gait_period_s: float = 0.9,
    ) -> None:
        super().__init__(channels)
        if not isinstance(reference, str) or not reference:
            raise ShapeError(f"reference: expected a channel name, got {reference!r}")
        self.reference = reference
        self.n_bins = _int_at_least("n_bins", n_bins, 1)
        self.gait_period_s = positive_number("gait_period_s", gait_period_s)

    def params(self) -> dict[str, Any]:
        return {
            "reference": self.reference,
            "n_bins": self.n_bins,
            "gait_period_s": self.gait_period_s,
        }

    def names(self, chans: list[str]) -> list[str]:
        return [
            f"{c}.phase{b:02d}.{s}" for c in chans for b in range(self.n_bins) for s in PHASE_STATS
        ]

    def transform(self, seg: Segments, chans: list[str]) -> Array:
        if self.reference not in seg.channels:
            raise InputError(
                f"reference: unknown channel {self.reference!r} (channels: {seg.channels})"
            )
        idx = [seg.channels.index(c) for c in chans]
        r = seg.channels.index(self.reference)
        cfg = FeatureConfig(fs=seg.rate_hz, gait_period=self.gait_period_s)
        out = np.empty((len(seg), len(chans) * self.n_bins * 5))
        for i, (s, n) in enumerate(zip(seg.starts.tolist(), seg.lengths.tolist(), strict=True)):
            phi = gait_phase(seg.x[s : s + n, r], cfg)
            try:
                out[i] = phase_bin_features(seg.x[s : s + n, idx], phi, self.n_bins)
            except EmptyPhaseBinError as exc:
                raise EmptyPhaseBinError(f"segment {i} (start {seg.t[s]:.3f} s): {exc}") from None
        return out

    def native_block(self, idx: list[int], channels: Sequence[str]) -> tuple[Any, ...]:
        if self.reference not in channels:
            raise InputError(
                f"reference: unknown channel {self.reference!r} (channels: {list(channels)})"
            )
        ref = list(channels).index(self.reference)
        return ("PhaseBins", idx, ref, self.n_bins, self.gait_period_s)


class Spectrum(Extractor):
    """Best et al.'s frequency block of each channel (docs/math.md §1): ``n_bins``
    amplitudes of the Hamming-windowed DFT, spectral centroid, spread, skewness and
    kurtosis, energy; laid out amplitudes (channel, bin), shape (channel, 4), energy
    (channel), as the spec's vector, in Rust."""

    kind = "Spectrum"

    def __init__(self, channels: Sequence[str], n_bins: int = 25) -> None:
        super().__init__(channels)
        self.n_bins = _int_at_least("n_bins", n_bins, 1)

    def params(self) -> dict[str, Any]:
        return {"n_bins": self.n_bins}

    def names(self, chans: list[str]) -> list[str]:
        amps = [f"{c}.amp{k:02d}" for c in chans for k in range(self.n_bins)]
        shape = [f"{c}.{s}" for c in chans for s in SHAPE]
        return amps + shape + [f"{c}.energy" for c in chans]

    def transform(self, seg: Segments, chans: list[str]) -> Array:
        idx = [seg.channels.index(c) for c in chans]
        out = np.empty((len(seg), len(chans) * (self.n_bins + 5)))
        for i, (s, n) in enumerate(zip(seg.starts.tolist(), seg.lengths.tolist(), strict=True)):
            out[i] = spectrum_features(seg.x[s : s + n, idx], seg.rate_hz, self.n_bins)
        return out

    def native_block(self, idx: list[int], channels: Sequence[str]) -> tuple[Any, ...]:
        return ("Spectrum", idx, self.n_bins)


class ServoError(Extractor):
    """Best et al.'s servo-error features (docs/math.md §1, 660 for six servos) over the
    ``goal`` and ``actual`` channels, one pair per servo in order: ``e = actual - goal``
    on the window's grid, the gait phase from the goal of servo ``phase_servo``, the
    phase-bin statistics and the windowed spectrum of each servo's error, laid out as
    ``window_features``. The config is ``FeatureConfig(n_servos, fs=rate, gait_period,
    cycles_per_window, n_phase_bins, n_freq_bins, phase_servo)``: the windows must be
    ``cycles_per_window * gait_period`` long at the set's rate. On windows cut by the
    window rule (:func:`~hexfeat.features.channels.cut_windows` with ``grid="window"``,
    or :meth:`FeatureSet.transform_recording`) of
    :func:`~hexfeat.features.channels.servo_recording` it equals
    :func:`hexfeat.recording_features` bit for bit. Names ``servo_error.s0.phase00.min``
    (the servo path's names after ``servo_error.``). In Rust."""

    kind = "ServoError"

    def __init__(
        self,
        goal: Sequence[str] = ("goal.*",),
        actual: Sequence[str] = ("actual.*",),
        gait_period: float = 0.9,
        cycles_per_window: int = 3,
        n_phase_bins: int = 16,
        n_freq_bins: int = 25,
        phase_servo: int = 0,
    ) -> None:
        self.goal = _patterns(goal)
        self.actual = _patterns(actual)
        super().__init__((*self.goal, *self.actual))
        self.gait_period = positive_number("gait_period", gait_period)
        self.cycles_per_window = _int_at_least("cycles_per_window", cycles_per_window, 1)
        self.n_phase_bins = _int_at_least("n_phase_bins", n_phase_bins, 1)
        self.n_freq_bins = _int_at_least("n_freq_bins", n_freq_bins, 1)
        self.phase_servo = _int_at_least("phase_servo", phase_servo, 0)

    @property
    def window_s(self) -> float:
        """The window length the block needs, ``cycles_per_window * gait_period``."""
        return self.cycles_per_window * self.gait_period

    def params(self) -> dict[str, Any]:
        return {
            "goal": list(self.goal),
            "actual": list(self.actual),
            "gait_period": self.gait_period,
            "cycles_per_window": self.cycles_per_window,
            "n_phase_bins": self.n_phase_bins,
            "n_freq_bins": self.n_freq_bins,
            "phase_servo": self.phase_servo,
        }

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, **self.params()}

    def servos(self, chans: Sequence[str]) -> tuple[list[str], list[str]]:
        """The goal and actual channels among ``chans``, one pair per servo."""
        g = resolve(self.goal, chans)
        a = resolve(self.actual, chans)
        if len(g) != len(a) or set(g) & set(a):
            raise InputError(
                f"goal, actual: expected as many actual as goal channels and none in both, "
                f"got goal {g} and actual {a}"
            )
        return g, a

    def config(self, n_servos: int, rate_hz: float) -> FeatureConfig:
        """The servo path's config of this block for ``n_servos`` at ``rate_hz``."""
        return FeatureConfig(
            n_servos=n_servos,
            fs=rate_hz,
            gait_period=self.gait_period,
            cycles_per_window=self.cycles_per_window,
            n_phase_bins=self.n_phase_bins,
            n_freq_bins=self.n_freq_bins,
            phase_servo=self.phase_servo,
        )

    def names(self, chans: list[str]) -> list[str]:
        g, _ = self.servos(chans)
        # the layout's names depend only on the counts; fs does not change them
        return [f"servo_error.{n}" for n in self.config(len(g), 100.0).feature_names()]

    def transform(self, seg: Segments, chans: list[str]) -> Array:
        return core_segments(seg, self.block_at(seg.channels, seg.rate_hz))

    def block_at(self, channels: Sequence[str], rate_hz: float) -> tuple[Any, ...]:
        """This block for the core over a recording with ``channels`` on a grid at
        ``rate_hz`` (the config's ``fs``): ``native_block`` with the rate, which
        :meth:`FeatureSet.native_spec` passes."""
        chans = list(channels)
        g, a = self.servos(chans)
        cfg = self.config(len(g), rate_hz)
        return ("ServoError", [chans.index(c) for c in g], [chans.index(c) for c in a], cfg)


_KINDS: dict[str, type[Extractor]] = {
    k.kind: k for k in (PeriodStats, PhaseBins, Spectrum, ServoError)
}
#: The extractors the core computes in one batch call (exactly these classes, not
#: subclasses; :mod:`hexfeat.features.invariant` adds its three).
_CORE_KINDS: set[type[Extractor]] = {PeriodStats, PhaseBins, Spectrum, ServoError}


def register_extractor(kind: type[Extractor]) -> None:
    """Make ``kind`` known to :meth:`FeatureSet.from_dict` by its ``kind`` name (the
    blocks of :mod:`hexfeat.features.invariant` register themselves on import)."""
    if not (isinstance(kind, type) and issubclass(kind, Extractor)) or not kind.kind:
        raise InputError(f"kind: expected an Extractor subclass with a kind name, got {kind!r}")
    _KINDS[kind.kind] = kind


def register_core_extractor(kind: type[Extractor]) -> None:
    """:func:`register_extractor`, and mark ``kind`` (exactly this class) as one the
    core computes by its :meth:`Extractor.native_block`, so :meth:`FeatureSet.transform`
    runs a set of such extractors in one core call (hexfeat's own blocks)."""
    register_extractor(kind)
    _CORE_KINDS.add(kind)


def _block_input(x: Any) -> Array:
    """``x`` as a C-contiguous float64 ``(N, C)`` array (a 1-D ``x`` is one channel)."""
    xa = as_f64("x", x, (1, 2))
    if xa.ndim == 1:
        xa = xa.reshape(-1, 1)
    return np.ascontiguousarray(xa)


def phase_bin_features(x: Any, phase_deg: Any, n_bins: int) -> Array:
    """Phase-bin statistics of the columns of ``x`` ``(N, C)`` with the phase
    ``phase_deg`` ``(N,)`` in degrees (NaN or outside ``[0, 360)``: unused); bin
    ``min(floor(phi * n_bins / 360), n_bins - 1)``. Returns ``(C * n_bins * 5,)`` laid out
    channel, bin, (min, max, mean, median, std with ``n - 1``, 0 for one sample).
    Computed in Rust (``hexfeat_core::phase_bin_block``). Raises
    :class:`~hexfeat.EmptyPhaseBinError` for a bin with no sample and
    :class:`~hexfeat.NonFiniteError` for a non-finite ``x``."""
    n = _int_at_least("n_bins", n_bins, 1)
    return _native.phase_bin_block(_block_input(x), as_f64("phase_deg", phase_deg, 1), n)


def spectrum_features(x: Any, fs: float, n_bins: int) -> Array:
    """Frequency block of the columns of ``x`` ``(N, C)`` sampled at ``fs`` Hz
    (docs/math.md §1): ``(C * (n_bins + 5),)``, amplitudes, shape, energy. Computed in
    Rust (``hexfeat_core::spectrum_block``). Raises :class:`~hexfeat.ConfigError` when
    ``n_bins > N // 2 + 1``."""
    xa = _block_input(x)
    k = _int_at_least("n_bins", n_bins, 1)
    n = xa.shape[0]
    if k > n // 2 + 1:
        raise ConfigError(
            f"n_bins: {k} frequency bins need at least {2 * (k - 1)} samples, got {n}"
        )
    return _native.spectrum_block(xa, positive_number("fs", fs), k)


class FeatureSet:
    """Extractors over channels of segments sampled at ``rate_hz`` (``None``: any rate).

    :meth:`transform` gives ``(X, names)``; the names are fixed by the first transform
    (or given to the constructor, e.g. from :meth:`from_dict`) and later transforms must
    give the same, so one set never mixes two layouts.
    """

    def __init__(
        self,
        extractors: Sequence[Extractor],
        rate_hz: float | None = None,
        names: Sequence[str] | None = None,
    ) -> None:
        exs = list(extractors)
        if not exs:
            raise InputError("extractors: expected one or more extractors, got none")
        for i, e in enumerate(exs):
            if not isinstance(e, Extractor):
                raise InputError(f"extractors[{i}]: expected a hexfeat extractor, got {e!r}")
        self.extractors = exs
        self.rate_hz = None if rate_hz is None else positive_number("rate_hz", rate_hz)
        self.names: list[str] | None = None if names is None else [str(n) for n in names]
        # names and each extractor's channels per recording layout, made once: a dataset
        # of many recordings has one or a few layouts
        self._layouts: dict[tuple[Any, ...], tuple[list[str], list[list[str]]]] = {}
        # the core's spec per layout and rate (None: a block the core does not have)
        self._specs: dict[tuple[Any, ...], Any] = {}

    def _layout(self, channels: Sequence[str]) -> tuple[list[str], list[list[str]]]:
        key = (tuple(channels), *(id(e) for e in self.extractors))
        hit = self._layouts.get(key)
        if hit is None:
            chans = list(channels)
            hit = (self._names(chans), [resolve(e.channels, chans) for e in self.extractors])
            self._layouts[key] = hit
        return hit

    def __getstate__(self) -> dict[str, Any]:
        # the core's specs are native objects (not picklable): made again on first use
        state = dict(self.__dict__)
        state["_specs"] = {}
        return state

    def _core_spec(self, seg: Segments, resolved: list[list[str]]) -> Any:
        """The core's spec of this set over ``seg``'s channels at its rate, or ``None``
        when an extractor is not one of the core's own (a subclass or another kind)."""
        key = (tuple(seg.channels), seg.rate_hz, *(id(e) for e in self.extractors))
        if key in self._specs:
            return self._specs[key]
        spec = None
        if all(type(e) in _CORE_KINDS for e in self.extractors):
            chans = list(seg.channels)
            try:
                blocks = [
                    e.block_at(chans, seg.rate_hz)
                    if isinstance(e, ServoError)
                    else e.native_block([chans.index(c) for c in ch], chans)
                    for e, ch in zip(self.extractors, resolved, strict=True)
                ]
                if all(b is not None for b in blocks):
                    spec = _native.FeatureSetSpec(
                        [b for b in blocks if b is not None], len(chans), seg.rate_hz
                    )
            except (HexfeatError, ValueError):
                spec = None  # the extractors' own path raises the error with its context
        self._specs[key] = spec
        return spec

    def _core_windows(self, seg: Segments, resolved: list[list[str]]) -> Array | None:
        """``seg``'s features through the core in one call (the windows in parallel, the
        GIL released), bit for bit the extractors' own; ``None`` when the core cannot
        take the set or the segments, or a window fails (the extractors' path then
        raises the error, naming the segment)."""
        x, starts, lengths = seg.x, seg.starts, seg.lengths
        if not (
            type(x) is np.ndarray
            and x.ndim == 2
            and x.dtype == np.float64
            and x.flags.c_contiguous
            and type(starts) is np.ndarray
            and type(lengths) is np.ndarray
            and starts.dtype == np.int64
            and lengths.dtype == np.int64
            and starts.ndim == 1
            and starts.shape == lengths.shape
        ):
            return None
        spec = self._core_spec(seg, resolved)
        if spec is None:
            return None
        try:
            out: Array = _native.feature_set_segments(
                spec, x, np.ascontiguousarray(starts), np.ascontiguousarray(lengths)
            )
        except HexfeatError:
            return None
        return out

    def feature_names(self, channels: Sequence[str]) -> list[str]:
        """The names the set gives for a recording with ``channels``."""
        return list(self._layout(channels)[0])

    def _names(self, chans: list[str]) -> list[str]:
        """:meth:`feature_names`, computed (``_layout`` keeps them per layout)."""
        names = [n for e in self.extractors for n in e.names(resolve(e.channels, chans))]
        if len(set(names)) == len(names):  # no name twice: the set is built in C
            return names
        seen: set[str] = set()
        for n in names:
            if n in seen:
                raise InputError(
                    f"extractors: feature {n!r} is computed twice (two extractors of one "
                    "kind over one channel?)"
                )
            seen.add(n)
        raise AssertionError("unreachable: a name is twice")  # pragma: no cover

    def transform(self, segments: Segments | Sequence[Segments]) -> tuple[Array, list[str]]:
        """``(X, names)``: ``X`` ``(n_segments, n_features)``, segments of several
        recordings stacked in order."""
        segs = [segments] if isinstance(segments, Segments) else list(segments)
        if not segs:
            raise InputError("segments: expected one or more Segments, got none")
        blocks = []
        for k, seg in enumerate(segs):
            if not isinstance(seg, Segments):
                raise InputError(f"segments[{k}]: expected hexfeat.Segments, got {seg!r}")
            if self.rate_hz is not None and not math.isclose(
                seg.rate_hz, self.rate_hz, rel_tol=1e-9
            ):
                raise InputError(
                    f"segments[{k}]: sampled at {seg.rate_hz} Hz, the feature set expects "
                    f"{self.rate_hz} Hz (cut with rate_hz={self.rate_hz})"
                )
            names, resolved = self._layout(seg.channels)
            if self.names is None:
                self.names = list(names)
            elif names != self.names:  # equal lists compare in C; this names the difference
                self.check_names(names)
            core = self._core_windows(seg, resolved) if len(seg) else None
            if core is not None:
                blocks.append(core)
                continue
            parts = [e.transform(seg, ch) for e, ch in zip(self.extractors, resolved, strict=True)]
            if not len(seg):
                blocks.append(np.empty((0, len(names))))
            else:
                blocks.append(parts[0] if len(parts) == 1 else np.hstack(parts))
        assert self.names is not None
        return np.vstack(blocks), list(self.names)

    def transform_recording(
        self,
        recording: MultiChannelRecording,
        window_s: float | None = None,
        hop_s: float | None = None,
        *,
        on_phase_error: str = "raise",
    ) -> tuple[Array, Array]:
        """``(X, starts)``: the features of every window of ``recording`` by the window
        rule (docs/architecture.md; :func:`~hexfeat.features.channels.cut_windows` with
        ``grid="window"``), computed in the core in parallel without stacking the
        windows (an external block runs window by window on this thread): bit for bit
        :meth:`transform` of those segments. ``window_s`` defaults to a
        :class:`ServoError` block's window, ``hop_s`` to ``window_s``;
        ``on_phase_error="skip"`` leaves out windows whose gait phase cannot be found,
        as :func:`hexfeat.recording_features`. Needs ``rate_hz``."""
        if not isinstance(recording, MultiChannelRecording):
            raise InputError(
                f"recording: expected a hexfeat.MultiChannelRecording, got {recording!r}"
            )
        if on_phase_error not in ("raise", "skip"):
            raise ConfigError(f"on_phase_error: expected 'raise' or 'skip', got {on_phase_error!r}")
        if window_s is None:
            servo = [e for e in self.extractors if isinstance(e, ServoError)]
            if not servo:
                raise ConfigError("window_s: needed for a feature set without a ServoError block")
            window_s = servo[0].window_s
        w = positive_number("window_s", window_s)
        hop = w if hop_s is None else positive_number("hop_s", hop_s)
        spec = self.native_spec(recording.channels)
        names, _ = self._layout(recording.channels)
        if self.names is None:
            self.names = list(names)
        else:
            self.check_names(names)
        recording.span  # noqa: B018  (the WindowError of no common span)
        return _native.feature_set_windows(
            spec,
            [s.t for s in recording.sensors],
            [s.data for s in recording.sensors],
            w,
            hop,
            on_phase_error == "skip",
        )

    def native_spec(self, channels: Sequence[str]) -> Any:
        """This set over a recording with ``channels`` (full names, in order) for the
        core: a ``hexfeat._native.FeatureSetSpec`` of the blocks over resolved channel
        indices, whose ``window(x)`` gives the features of one window ``x`` ``(n, C)``
        on the grid, bit for bit those of :meth:`transform`. Needs ``rate_hz``."""
        if self.rate_hz is None:
            raise ConfigError(
                "rate_hz: the feature set has no rate, so the core cannot know the grid"
            )
        chans = list(channels)
        _, resolved = self._layout(chans)
        rate = self.rate_hz
        blocks: list[tuple[Any, ...]] = []
        for e, ch in zip(self.extractors, resolved, strict=True):
            if isinstance(e, ServoError):
                blocks.append(e.block_at(chans, rate))
                continue
            block = e.native_block([chans.index(c) for c in ch], chans)
            if block is None:
                block = ("External", _one_window(e, ch, chans, rate), len(e.names(ch)))
            blocks.append(block)
        return _native.FeatureSetSpec(blocks, len(chans), rate)

    def check_names(self, names: Sequence[str]) -> None:
        """Raise :class:`~hexfeat.ModelError` naming the first difference between
        ``names`` and this set's names (count, or position and both names)."""
        if self.names is None:
            raise ModelError("feature set: has no feature names yet (transform a recording first)")
        got = list(names)
        for i, (a, b) in enumerate(zip(self.names, got, strict=False)):
            if a != b:
                raise ModelError(f"feature names: feature {i} is {b!r}, this feature set has {a!r}")
        if len(got) != len(self.names):
            raise ModelError(
                f"feature names: got {len(got)} features, this feature set has {len(self.names)}"
            )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-safe dict: format, version, rate, extractors and (once known) names."""
        return {
            "format": FORMAT,
            "version": _VERSION,
            "rate_hz": self.rate_hz,
            "extractors": [e.to_dict() for e in self.extractors],
            "names": None if self.names is None else list(self.names),
        }

    @classmethod
    def from_dict(cls, d: Any) -> FeatureSet:
        """Inverse of :meth:`to_dict`; a malformed dict is a :class:`~hexfeat.ModelFormatError`."""
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            raise ModelFormatError(f"feature set: expected a dict with format {FORMAT!r}")
        if d.get("version") != _VERSION:
            raise ModelFormatError(f"feature set: unsupported version {d.get('version')!r}")
        exs = d.get("extractors")
        if not isinstance(exs, list):
            raise ModelFormatError("feature set: 'extractors' must be a list")
        built: list[Extractor] = []
        for i, e in enumerate(exs):
            if not isinstance(e, dict):
                raise ModelFormatError(
                    f"feature set: extractors[{i}]: expected a dict with a 'kind', got {e!r}"
                )
            kind = e.get("kind")
            # a list or dict kind is unhashable: test the type before the lookup
            if not isinstance(kind, str) or kind not in _KINDS:
                raise ModelFormatError(
                    f"feature set: extractors[{i}]: unknown kind {kind!r} (known: {sorted(_KINDS)})"
                )
            kw = {k: v for k, v in e.items() if k != "kind"}
            try:
                built.append(_KINDS[kind](**kw))
            except (TypeError, InputError) as exc:
                raise ModelFormatError(f"feature set: extractors[{i}]: {exc}") from None
        names = d.get("names")
        if names is not None and not (
            isinstance(names, list) and all(map(isinstance, names, repeat(str)))
        ):
            raise ModelFormatError("feature set: 'names' must be a list of str or null")
        try:
            return cls(built, rate_hz=d.get("rate_hz"), names=names)
        except InputError as exc:
            raise ModelFormatError(f"feature set: {exc}") from None

    def __eq__(self, other: object) -> bool:
        return isinstance(other, FeatureSet) and self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"FeatureSet({self.extractors!r}, rate_hz={self.rate_hz!r})"


def _one_window(
    e: Extractor, chans: list[str], channels: list[str], rate: float
) -> Callable[[Array], Array]:
    """``e``'s features of one window ``x`` ``(n, C)`` over ``channels`` (its
    :meth:`Extractor.transform` of a one-window :class:`Segments`), for the core."""

    def features(x: Array) -> Array:
        n = x.shape[0]
        seg = Segments(
            t=np.arange(n) / rate,
            x=x,
            channels=channels,
            rate_hz=rate,
            starts=np.zeros(1, dtype=np.int64),
            lengths=np.full(1, n, dtype=np.int64),
        )
        return np.ascontiguousarray(e.transform(seg, chans)[0], dtype=np.float64)

    return features


def feature_set_json(feature_set: FeatureSet | None) -> str | None:
    """The JSON text a model file keeps of ``feature_set`` (None without one)."""
    if feature_set is None:
        return None
    if not isinstance(feature_set, FeatureSet):
        raise ModelError(
            f"feature_set: expected a hexfeat.FeatureSet or FeatureConfig, got {feature_set!r}"
        )
    return json.dumps(feature_set.to_dict(), allow_nan=False)
