"""What each benchmark records in pytest-benchmark's ``extra_info``, for ``report.py``.

``case`` (the row of the report), ``impl`` (``hexfeat``, ``baseline`` or ``sklearn``),
``label`` (what exactly is timed), ``items`` and ``unit`` (how many windows or vectors
one call handles, for rates) and the case's target, so that the table can be built from
the ``--benchmark-json`` file alone.
"""

from __future__ import annotations

from typing import Any

__all__ = ["tag"]


def tag(
    benchmark: Any,
    case: str,
    impl: str,
    *,
    items: int = 1,
    unit: str = "call",
    target: str = "",
    target_max_median_s: float | None = None,
    target_min_rate: float | None = None,
    label: str = "",
) -> None:
    """Record what a benchmark measures, for ``report.py``."""
    info = benchmark.extra_info
    info["case"] = case
    info["impl"] = impl
    info["label"] = label or impl
    info["items"] = items
    info["unit"] = unit
    info["target"] = target
    if target_max_median_s is not None:
        info["target_max_median_s"] = target_max_median_s
    if target_min_rate is not None:
        info["target_min_rate"] = target_min_rate
