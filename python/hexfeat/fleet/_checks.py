"""Argument checks of :mod:`hexfeat.fleet.dask`: the logs, labels, hop, the model (and
its gait), the features it needs and the window length, each refused by name."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from hexfeat.errors import ConfigError, HexfeatError, InputError, ModelError
from hexfeat.features.featureset import FeatureSet, ServoError
from hexfeat.features.servo import FeatureConfig
from hexfeat.models.exported import load_model

Features = FeatureConfig | FeatureSet


def _log_list(logs: Any) -> list[str]:
    if isinstance(logs, (str, bytes, os.PathLike)) or not hasattr(logs, "__iter__"):
        raise InputError(f"logs: expected a sequence of paths or URLs, got {logs!r}")
    out: list[str] = []
    for i, p in enumerate(logs):
        if isinstance(p, os.PathLike):
            p = os.fspath(p)
        if not isinstance(p, str) or not p:
            raise InputError(f"logs[{i}]: expected a non-empty path or URL string, got {p!r}")
        out.append(p)
    if not out:
        raise InputError("logs: no log given")
    dup = next((p for p in dict.fromkeys(out) if out.count(p) > 1), None)
    if dup is not None:
        raise InputError(f"logs: {dup!r} is given twice (a log is one partition of rows)")
    return out


def _labels_list(labels: Sequence[str] | None, n: int) -> list[str | None]:
    if labels is None:
        return [None] * n
    if isinstance(labels, (str, bytes)) or not hasattr(labels, "__len__"):
        raise InputError(f"labels: expected one terrain label per log, got {labels!r}")
    if len(labels) != n:
        raise InputError(f"labels: {len(labels)} labels for {n} logs")
    out: list[str | None] = []
    for i, v in enumerate(labels):
        if not isinstance(v, str) or not v:
            raise InputError(f"labels[{i}]: expected a non-empty string, got {v!r}")
        out.append(v)
    return out


def _positive_int(arg: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InputError(f"{arg}: expected an integer >= 1, got {value!r}")
    return int(value)


def _hop(hop: Any) -> float | None:
    if hop is None:
        return None
    if isinstance(hop, bool) or not isinstance(hop, (int, float, np.floating, np.integer)):
        raise ConfigError(f"hop: expected a positive number of seconds, got {hop!r}")
    h = float(hop)
    if not math.isfinite(h) or h <= 0:
        raise ConfigError(f"hop: expected a positive finite number of seconds, got {hop!r}")
    return h


def _model(model: Any) -> Any:
    if model is None:
        return None
    if isinstance(model, (str, os.PathLike)):
        model = load_model(model)
    missing = None
    if not callable(getattr(model, "predict", None)):
        missing = "predict"
    elif _score_kind(model) is None:
        missing = "decision_function or predict_proba"
    if missing is not None:
        raise ModelError(
            f"model: expected an exported hexfeat model (with predict, decision_function or "
            f"predict_proba, and config) or its file, got {type(model).__name__} without {missing}"
        )
    if not isinstance(getattr(model, "config", None), FeatureConfig) and not isinstance(
        getattr(model, "feature_set", None), FeatureSet
    ):
        raise ModelError(
            "model: carries neither a FeatureConfig nor a FeatureSet: hexfeat.fleet.dask "
            "cannot make its features"
        )
    return model


def _score_kind(model: Any) -> str | None:
    """The model's scores in the rows: ``"decision"`` (``decision_function``) where it
    has one, else ``"proba"`` (``predict_proba``), else None."""
    if callable(getattr(model, "decision_function", None)):
        return "decision"
    if callable(getattr(model, "predict_proba", None)):
        return "proba"
    return None


def _scores(model: Any, X: Any) -> Any:
    if _score_kind(model) == "decision":
        return model.decision_function(X)
    return model.predict_proba(X)


def _config(config: Any, model: Any) -> Features:
    if config is not None and not isinstance(config, (FeatureConfig, FeatureSet)):
        raise ConfigError(
            f"config: expected a hexfeat.FeatureConfig or FeatureSet, got {type(config).__name__}"
        )
    if model is None:
        return config if config is not None else FeatureConfig()
    own: Features = model.config if model.config is not None else model.feature_set
    if config is not None:
        try:
            model.check_feature_set(config)
        except HexfeatError as exc:
            raise ModelError(f"config: {exc}") from None
    return own


def _n_features(cfg: Features) -> int:
    if isinstance(cfg, FeatureConfig):
        return cfg.n_features
    if cfg.names is None:
        raise ConfigError(
            "config: a FeatureSet without feature names (transform one recording first, "
            "or give the model's feature set)"
        )
    return len(cfg.names)


def _names(cfg: Features) -> list[str]:
    return cfg.feature_names() if isinstance(cfg, FeatureConfig) else list(cfg.names or [])


def _window_s(window_s: Any, cfg: Features, model: Any) -> float | None:
    """The window length of a feature-set job: ``window_s``, else the model's metadata."""
    if isinstance(cfg, FeatureConfig):
        if window_s is not None:
            raise ConfigError("window_s: servo windows are fixed by the FeatureConfig")
        return None
    if window_s is None and model is not None:
        window_s = model.metadata.get("window_s")
    servo = [e for e in cfg.extractors if isinstance(e, ServoError)]
    if window_s is None and servo:
        window_s = servo[0].window_s
    if window_s is None:
        raise ConfigError("window_s: a FeatureSet job needs the window length in seconds")
    try:
        w = float(window_s)
    except (TypeError, ValueError):
        raise ConfigError(f"window_s: expected seconds, got {window_s!r}") from None
    if not (math.isfinite(w) and w > 0):
        raise ConfigError(f"window_s: expected a positive finite duration, got {window_s!r}")
    return w


# ------------------------------------------------------------------------ the model
