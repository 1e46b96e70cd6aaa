"""Input conversion shared by the public functions: validate once, hand float64 to Rust."""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat.errors import ConfigError, ShapeError

F64 = np.dtype(np.float64)
_NUMERIC_KINDS = frozenset("iuf")


def as_f64(
    arg: str, value: Any, ndim: tuple[int, ...] | int | None = None
) -> npt.NDArray[np.float64]:
    """Return ``value`` as a C-contiguous float64 array, validated.

    Integer and float32 input is converted; the caller's array is never modified
    (a float64 C-contiguous array is passed through as a read-only view by the
    native side, other input is copied). Booleans, complex numbers, strings and
    objects are refused with a :class:`ShapeError` naming ``arg``. The number of
    dimensions is kept (a scalar is a 0-d array) and checked against ``ndim``: no
    argument is silently reshaped.
    """
    if type(value) is np.ndarray and value.dtype is F64 and value.flags.c_contiguous:
        arr = value
    else:
        try:
            arr = np.asarray(value)
        except (TypeError, ValueError) as exc:
            raise ShapeError(f"{arg}: cannot be read as a numeric array ({exc})") from None
        if arr.dtype.kind not in _NUMERIC_KINDS:
            raise ShapeError(
                f"{arg}: expected real numbers (integer or float), got dtype {arr.dtype}"
            )
        # not np.ascontiguousarray: it turns a 0-d array into a 1-element one
        arr = np.asarray(arr, dtype=np.float64, order="C")
    if ndim is not None:
        allowed = (ndim,) if isinstance(ndim, int) else ndim
        if arr.ndim not in allowed:
            want = " or ".join(f"{d}-D" for d in allowed)
            raise ShapeError(f"{arg}: expected a {want} array, got shape {arr.shape}")
    return arr


def positive_number(arg: str, value: Any) -> float:
    """``value`` as a positive finite float (a rate, a duration); bools and non-numbers
    are refused with a :class:`ConfigError` naming ``arg``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{arg}: expected a positive number, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ConfigError(f"{arg}: expected a positive finite number, got {value!r}")
    return v
