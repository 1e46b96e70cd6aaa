"""From recordings to feature windows: the one road used by training, evaluation and the demo.

:func:`extract_windows` cuts every recording into windows with
:func:`hexfeat.recording_features` and returns a :class:`WindowSet`: one row per window,
the recording's label and group (location) on each of its rows, the index of the source
recording and the window's start time. :func:`windows_dataset` is the same as a plain
``(X, y, groups)`` tuple for scikit-learn.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._progress import progress
from hexfeat.errors import HexfeatError, InputError, WindowError
from hexfeat.features.servo import FeatureConfig, recording_features

__all__ = ["WindowSet", "extract_windows", "windows_dataset"]


@dataclass
class WindowSet:
    """Feature windows of a dataset.

    ``X`` (m, F) features, ``y`` (m,) labels, ``groups`` (m,) groups (locations),
    ``recording`` (m,) index of the source recording, ``start_s`` (m,) window start in
    seconds.
    """

    X: npt.NDArray[np.float64]
    y: npt.NDArray[Any]
    groups: npt.NDArray[Any]
    recording: npt.NDArray[np.int64]
    start_s: npt.NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.X.shape[0])


def _parts(rec: Any, i: int) -> tuple[Any, Any, Any]:
    if isinstance(rec, tuple) and len(rec) == 3:
        return rec
    if all(hasattr(rec, a) for a in ("t", "goal", "actual")):
        return rec.t, rec.goal, rec.actual
    raise InputError(
        f"recordings[{i}]: expected a (t, goal, actual) tuple or an object with "
        f".t, .goal and .actual, got {type(rec).__name__}"
    )


def _label(rec: Any, i: int, labels: Sequence[Any] | None) -> Any:
    if labels is not None:
        return labels[i]
    if hasattr(rec, "terrain"):
        return rec.terrain
    raise InputError(f"labels: not given, and recordings[{i}] has no .terrain")


def _check_per_recording(arg: str, values: Sequence[Any] | None, n: int) -> None:
    if values is None:
        return
    if isinstance(values, (str, bytes, FeatureConfig)) or not hasattr(values, "__len__"):
        raise InputError(f"{arg}: expected a sequence with one value per recording, got {values!r}")
    if len(values) != n:
        raise InputError(f"{arg}: {len(values)} {arg} for {n} recordings")


def _where(rec: Any, i: int) -> str:
    names = [str(getattr(rec, a)) for a in ("terrain", "location") if hasattr(rec, a)]
    return f"recordings[{i}]" + (f" ({'/'.join(names)})" if names else "")


def extract_windows(
    recordings: Iterable[Any],
    labels: Sequence[Any] | None = None,
    groups: Sequence[Any] | None = None,
    config: FeatureConfig | None = None,
    hop: float | None = None,
    *,
    on_phase_error: str = "raise",
    show_progress: bool | None = None,
) -> WindowSet:
    """Window features of many recordings as a :class:`WindowSet`.

    ``recordings`` holds ``(t, goal, actual)`` tuples or objects with ``.t``, ``.goal``,
    ``.actual`` (and optionally ``.terrain`` and ``.location``, used when ``labels`` or
    ``groups`` are not given). ``groups`` defaults to the location, else the recording's
    index. Windows start every ``hop`` seconds (default: the gait period of ``config``).
    An error of feature extraction is re-raised with the recording's index (and terrain
    and location) in the message. ``show_progress=None`` draws a progress bar only on a
    terminal.
    """
    recs = list(recordings)
    _check_per_recording("labels", labels, len(recs))
    _check_per_recording("groups", groups, len(recs))
    if not recs:
        raise InputError("recordings: no recording given")
    cfg = config if config is not None else FeatureConfig()
    xs: list[npt.NDArray[np.float64]] = []
    ys: list[Any] = []
    gs: list[Any] = []
    idx: list[int] = []
    starts: list[npt.NDArray[np.float64]] = []
    bar = progress(recs, desc=f"features of {len(recs)} recordings", enabled=show_progress)
    for i, rec in enumerate(bar):
        t, goal, actual = _parts(rec, i)
        label = _label(rec, i, labels)
        group = groups[i] if groups is not None else getattr(rec, "location", i)
        try:
            X, st = recording_features(t, goal, actual, cfg, hop, on_phase_error=on_phase_error)
        except HexfeatError as exc:
            raise type(exc)(f"{_where(rec, i)}: {exc}") from exc
        X = np.asarray(X, dtype=np.float64)
        xs.append(X)
        ys += [label] * len(X)
        gs += [group] * len(X)
        idx += [i] * len(X)
        starts.append(np.asarray(st, dtype=np.float64).ravel())
    if sum(len(x) for x in xs) == 0:
        raise WindowError(
            f"recordings: no feature window in {len(recs)} recordings "
            f"(each needs more than {cfg.window_s:g} s of walking)"
        )
    return WindowSet(
        X=np.concatenate(xs, axis=0),
        y=np.asarray(ys),
        groups=np.asarray(gs),
        recording=np.asarray(idx, dtype=np.int64),
        start_s=np.concatenate(starts),
    )


def windows_dataset(
    recordings: Iterable[Any],
    labels: Sequence[Any] | None = None,
    groups: Sequence[Any] | None = None,
    config: FeatureConfig | None = None,
    hop: float | None = None,
    *,
    on_phase_error: str = "raise",
    show_progress: bool | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[Any], npt.NDArray[Any]]:
    """Window features of many recordings: ``(X, y, groups)``, one row per window.

    The arguments are those of :func:`extract_windows`, which this returns as a tuple.
    """
    ws = extract_windows(
        recordings,
        labels,
        groups,
        config,
        hop,
        on_phase_error=on_phase_error,
        show_progress=show_progress,
    )
    return ws.X, ws.y, ws.groups
