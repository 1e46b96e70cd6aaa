"""Online classification: push servo samples as they arrive, get a result every hop.

The results equal, bit for bit, what :func:`hexfeat.recording_features` and the model's
``decision_function``/``predict`` give offline on the same windows (the rule and the
outcomes are in ``docs/streaming.md``)::

    stream = hexfeat.StreamingClassifier(model)        # model.config gives the windows
    for t, goal, actual in chunks:                      # any chunk size
        for r in stream.push(t, goal, actual):
            print(r.t_start, r.t_end, r.label if not r.skipped else r.reason)
    stream.finish()                                     # the windows at the recording's end
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64
from hexfeat.errors import ConfigError, ModelError

__all__ = ["UNKNOWN", "StreamResult", "StreamingClassifier"]

#: The label of a window whose novelty score is above the model's threshold.
UNKNOWN = "unknown"

Array = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class StreamResult:
    """One window's result (or, for a gap, ``n_windows`` consecutive skipped windows).

    ``label`` is the class after smoothing (the window's own class without smoothing),
    ``window_label`` the window's own class, ``decision`` the model's scores of the
    window (decision values for an SVM), ``t_start``/``t_end`` the window's span in
    seconds. A skipped window has ``skipped=True``, ``label=None``, and ``reason``
    (``"phase"``, ``"gap"``, ``"non_finite"``, ``"stalled"``, ``"overflow"``) with a
    ``message``. ``features`` is the feature vector when the stream keeps features.

    ``proba`` is the window's class probabilities when the model has them (its own or
    its file's calibration map; after the Bayes filter when the stream fuses, and then
    ``label`` is the fused posterior's class). ``novelty`` is the window's novelty
    score when the model carries one; ``unknown`` is true when it is above the model's
    threshold, and ``label`` is then :data:`UNKNOWN` (``window_label`` keeps the
    model's own guess).
    """

    index: int
    n_windows: int
    t_start: float
    t_end: float
    label: Any
    window_label: Any
    decision: Array | None
    reason: str | None
    message: str | None
    features: Array | None = None
    proba: Array | None = None
    novelty: float | None = None
    unknown: bool = False

    @property
    def skipped(self) -> bool:
        return self.reason is not None


def _native_model(model: Any) -> Any:
    """The native model object of a hexfeat model (the one place that knows the model
    classes: a new model class with a ``_native`` model file object is taken as is)."""
    native = getattr(model, "_native", None)
    if native is not None and hasattr(native, "to_json"):
        return native
    raise ModelError(
        f"model: expected an exported hexfeat model (hexfeat.LinearOvoSvm, KernelOvoSvm, "
        f"GaussianNaiveBayes or hexfeat.load_model(path)), got {type(model).__name__}"
    )


def _smoothing(smoothing: Any) -> tuple[str | None, int | None]:
    if smoothing is None:
        return None, None
    if isinstance(smoothing, (int, np.integer)) and not isinstance(smoothing, bool):
        return "majority", int(smoothing)
    if (
        isinstance(smoothing, tuple)
        and len(smoothing) == 2
        and smoothing[0] in ("majority", "sum")
        and isinstance(smoothing[1], (int, np.integer))
        and not isinstance(smoothing[1], bool)
    ):
        return str(smoothing[0]), int(smoothing[1])
    raise ConfigError(
        "smoothing: expected None, a window count k (majority vote of the last k "
        f"windows), or ('majority', k) / ('sum', k), got {smoothing!r}"
    )


def _result(classes: npt.NDArray[Any], r: tuple[Any, ...]) -> StreamResult:
    """A native result tuple ``(index, n_windows, t_start, t_end, class, smoothed,
    scores, reason, message, features, post)`` as a :class:`StreamResult`, ``post``
    None or ``(proba, novelty, unknown, fused class)``."""
    index, n_windows, t_start, t_end, cls, smoothed, scores, reason, message, feats, post = r
    proba, novelty, unknown = None, None, False
    if post is not None:
        proba, novelty, unknown, fused = post
        if fused is not None:
            smoothed = fused
    # The frozen dataclass's __init__ sets each field through object.__setattr__
    # (about 3 µs for ten fields, a tenth of a streaming step); filling the
    # instance's __dict__ at once gives the same object.
    result: StreamResult = object.__new__(StreamResult)
    result.__dict__.update(
        index=index,
        n_windows=n_windows,
        t_start=t_start,
        t_end=t_end,
        label=UNKNOWN if unknown else (None if smoothed is None else classes[smoothed]),
        window_label=None if cls is None else classes[cls],
        decision=scores,
        reason=reason,
        message=message,
        features=feats,
        proba=proba,
        novelty=novelty,
        unknown=unknown,
    )
    return result


def _fusion(fusion: Any, smoothing: Any) -> tuple[float, float] | None:
    """``fusion`` as ``(switch_prob, temperature)``: None, a switch probability, or a
    pair (checked in the core)."""
    if fusion is None:
        return None
    if smoothing is not None:
        raise ConfigError(
            "fusion: the Bayes filter replaces smoothing; pass smoothing=None with fusion"
        )
    if isinstance(fusion, (int, float, np.floating)) and not isinstance(fusion, bool):
        return float(fusion), 1.0
    if (
        isinstance(fusion, tuple)
        and len(fusion) == 2
        and all(
            isinstance(v, (int, float, np.floating)) and not isinstance(v, bool) for v in fusion
        )
    ):
        return float(fusion[0]), float(fusion[1])
    raise ConfigError(
        "fusion: expected None, a switch probability s in [0, 1] or (s, temperature), "
        f"got {fusion!r}"
    )


class StreamingClassifier:
    """Classify samples as they arrive, window by window, with any exported model.

    ``StreamingClassifier(model, sensors={...}, ...)`` streams a feature-set model: the
    instance is then a :class:`~hexfeat.MultiChannelStreamingClassifier` (that
    subclass's constructor and ``push(sensor, t, data)``; the old name stays as the
    explicit form). Without ``sensors`` it streams servo samples:

    ``model`` is an exported hexfeat model with a feature config (its windows and
    features). ``hop`` (seconds between window starts) defaults to the config's gait
    period, like :func:`hexfeat.recording_features`. ``smoothing``: ``None``, ``k``
    (majority of the last ``k`` classified windows; a tie goes to the tied class chosen
    most recently) or ``("sum", k)`` (the class of the summed scores). ``max_gap``
    (seconds, default one window): a window spanning a longer interval between two
    samples is skipped with reason ``"gap"``. ``keep_features`` returns each window's
    feature vector with its result.

    ``fusion``: ``None``, a switch probability ``s`` or ``(s, temperature)``: the
    windows' probabilities fused by the Bayes filter (``docs/math.md`` §6, bit for bit
    :func:`hexfeat.evaluation.fusion.bayes_filter` on the same windows); needs a model
    with probabilities (its own or a calibration map, :func:`hexfeat.calibrate`), and
    replaces ``smoothing``. ``unknown`` (default: whenever the model carries a novelty
    score, :func:`hexfeat.with_novelty`): report windows whose novelty score is above
    the threshold as :data:`UNKNOWN`.

    ``hop`` must start fewer than ``hexfeat._native.MAX_WINDOWS`` (5e7) windows per
    window length, the offline rule of :func:`hexfeat.recording_features` over one
    window (a smaller hop is a :class:`~hexfeat.ConfigError` here, not a stream that
    never returns). ``max_rows`` (default and most ``2**24``) caps the samples
    buffered while windows wait: a chunk that would take the buffer past it is refused
    whole (:class:`~hexfeat.ShapeError`, nothing ingested).
    """

    __slots__ = ("_classes", "_native")

    #: The subclass that streams feature-set models (``feature_sets=True`` in its class
    #: statement: :class:`hexfeat.MultiChannelStreamingClassifier`, which builds on
    #: this module).
    _feature_sets: ClassVar[type[StreamingClassifier] | None] = None

    def __init_subclass__(cls, *, feature_sets: bool = False, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if feature_sets:
            StreamingClassifier._feature_sets = cls

    def __new__(cls, model: Any, *args: Any, **kwargs: Any) -> StreamingClassifier:
        multi = StreamingClassifier._feature_sets
        with_sensors = "sensors" in kwargs or bool(args and isinstance(args[0], Mapping))
        if cls is StreamingClassifier and multi is not None and with_sensors:
            return super().__new__(multi)
        return super().__new__(cls)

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
    ) -> None:
        native_model = _native_model(model)
        if native_model.config is None and native_model.feature_set is not None:
            raise ModelError(
                "model: it carries a FeatureSet (multi-channel features), not the servo "
                "window features; stream it with its sensors: "
                "hexfeat.StreamingClassifier(model, sensors=...) "
                "(a hexfeat.MultiChannelStreamingClassifier)"
            )
        mode, k = _smoothing(smoothing)
        self._native = _native.ChannelStream.servo(
            native_model,
            hop,
            max_gap,
            mode,
            k,
            bool(keep_features),
            max_rows,
            None if unknown is None else bool(unknown),
            _fusion(fusion, smoothing),
        )
        self._classes = np.asarray(native_model.classes)

    @property
    def classes_(self) -> npt.NDArray[Any]:
        return self._classes.copy()

    @property
    def hop(self) -> float:
        return self._native.hop

    @property
    def window_s(self) -> float:
        """Window length in seconds."""
        return self._native.window_s

    @property
    def max_gap(self) -> float:
        return self._native.max_gap

    @property
    def max_rows(self) -> int:
        """The row cap: most samples buffered while windows wait."""
        return self._native.max_rows

    @property
    def buffered_rows(self) -> int:
        """Samples held now (at most one window's worth plus four)."""
        return max(self._native.buffered_rows)

    @property
    def capacity_rows(self) -> int:
        """Samples the ring buffer holds without growing."""
        return max(self._native.capacity_rows)

    @property
    def duplicates(self) -> int:
        """Exact duplicate rows dropped since the last reset."""
        return self._native.duplicates

    @property
    def next_window_start(self) -> float | None:
        return self._native.next_window_start

    def push(self, t: Any, goal: Any, actual: Any) -> list[StreamResult]:
        """Push ``n`` samples: ``t`` ``(n,)`` or ``(n, S)``, ``goal``/``actual`` ``(n, S)``.

        Returns the results the chunk completed, in window order. A chunk with a
        late, out-of-order or repeated-time sample (other than an exact duplicate
        row, which is dropped) or a non-finite timestamp raises and changes nothing.
        """
        raw = self._native.push_rows(
            as_f64("t", t, (1, 2)), as_f64("goal", goal, 2), as_f64("actual", actual, 2)
        )
        return [self._result(r) for r in raw]

    def finish(self) -> list[StreamResult]:
        """The windows still waiting, computed as the offline path does at the end of
        a recording; pushing again needs :meth:`reset`."""
        return [self._result(r) for r in self._native.finish()]

    def reset(self) -> None:
        """Forget every sample and result (keeps the buffer's capacity)."""
        self._native.reset()

    def _result(self, r: tuple[Any, ...]) -> StreamResult:
        return _result(self._classes, r)

    def __repr__(self) -> str:
        return (
            f"StreamingClassifier(hop={self.hop}, window_s={self.window_s}, "
            f"buffered_rows={self.buffered_rows})"
        )
