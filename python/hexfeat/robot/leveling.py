"""Body leveling from the feet (Mrva 2015; docs/math.md §4).

A blind hexapod levels its body by fitting a least-squares plane through its feet and
rotating and shifting the body frame so that the plane becomes horizontal, ``height_m``
below the body.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64

__all__ = ["BodyLevel", "level_body"]

Array = npt.NDArray[np.float64]
_make = tuple.__new__


class BodyLevel(NamedTuple):
    """The result of :func:`level_body` (body frame: x forward, y left, z up; metres)."""

    rotation: Array
    """``R`` (3, 3): columns are the unit plane axes; orthonormal, det +1."""
    translation: Array
    """``t`` (3,)."""
    feet: Array
    """Leveled feet ``R^T p_i - t`` (n, 3): mean x and y are 0, feet on the plane at -h."""
    plane: Array
    """``(a, b, c)`` of the least-squares plane ``z = a x + b y + c``."""


def level_body(feet: Any, height_m: float = 0.1) -> BodyLevel:
    """Level the body over ``feet`` (``(n, 3)`` foot positions, ``n >= 3``, xy not collinear).

    Raises :class:`~hexfeat.ShapeError` for fewer than three or malformed feet, or a
    ``height_m`` that is not a real number; :class:`~hexfeat.InputError` for collinear
    feet; :class:`~hexfeat.NonFiniteError` for NaN/inf (located as ``feet[i, j]``).
    """
    # A C-contiguous float64 (n, 3) array is read in place with the same checks (None
    # for anything else, converted here first); the result is made a BodyLevel by
    # tuple.__new__ (what NamedTuple._make does, without its Python frame).
    if type(feet) is np.ndarray:
        r = _native.level_body_fast(feet, height_m)
        if r is not None:
            fast: BodyLevel = _make(BodyLevel, r)
            return fast
    level: BodyLevel = _make(BodyLevel, _native.level_body(as_f64("feet", feet, 2), height_m))
    return level
