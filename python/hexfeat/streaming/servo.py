"""The servo form of the stream (rows ``(t, goal, actual)``, the engine's servo face
``hexfeat_core::streaming::StreamingClassifier``) and what both forms share: the
result type, the smoothing and fusion arguments, the model check.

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

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat.errors import ConfigError, ModelError
from hexfeat.models.per_gait import gait_code

__all__ = ["UNKNOWN", "StreamResult", "servo_engine"]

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


def servo_engine(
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
) -> tuple[Any, npt.NDArray[Any]]:
    """The native stream of servo rows over ``model`` and the model's classes (the
    arguments of :class:`hexfeat.StreamingClassifier` without ``sensors``)."""
    native_model = _native_model(model)
    if native_model.config is None and native_model.feature_set is not None:
        raise ModelError(
            "model: it carries a FeatureSet (multi-channel features), not the servo "
            "window features; stream it with its sensors: "
            "hexfeat.StreamingClassifier(model, sensors=...) "
            "(hexfeat.MultiChannelStreamingClassifier is the same class)"
        )
    mode, k = _smoothing(smoothing)
    engine = _native.ChannelStream.servo(
        native_model,
        hop,
        max_gap,
        mode,
        k,
        bool(keep_features),
        max_rows,
        None if unknown is None else bool(unknown),
        _fusion(fusion, smoothing),
        gait_code(gait),  # a number; the gait rule itself is the core's (per_gait.rs)
    )
    return engine, np.asarray(native_model.classes)
