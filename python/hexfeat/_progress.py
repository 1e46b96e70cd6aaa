"""Progress bars on stderr for long work, drawn by tqdm.

One policy for the whole package: a bar is drawn when asked (``enabled=True``) or, by
default, only when stderr is a terminal, so library calls keep logs and CI output clean.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar, cast

from tqdm.auto import tqdm  # type: ignore[import-untyped]

T = TypeVar("T")

__all__ = ["Progress", "progress"]


def _enabled(enabled: bool | None) -> bool:
    return sys.stderr.isatty() if enabled is None else bool(enabled)


def progress(
    items: Iterable[T], total: int | None = None, desc: str = "", enabled: bool | None = None
) -> Iterator[T]:
    """``items`` wrapped in a tqdm bar of ``desc`` on stderr (see the module docstring)."""
    bar = tqdm(items, total=total, desc=desc, disable=not _enabled(enabled), file=sys.stderr)
    return cast(Iterator[T], iter(bar))


class Progress:
    """A bar for work measured by a number rather than items: ``update(done)`` sets how
    much of ``total`` is done (a float is fine, e.g. a fraction of 1.0)."""

    def __init__(self, label: str, total: float, enabled: bool | None = None) -> None:
        self._bar = tqdm(
            total=float(total),
            desc=label,
            disable=not _enabled(enabled),
            file=sys.stderr,
            bar_format="{l_bar}{bar}| {elapsed}<{remaining}",
        )
        self._done = 0.0

    def update(self, done: float) -> None:
        """Move the bar to ``done`` (clipped to ``[0, total]``); closes it when full."""
        total = float(self._bar.total or 0.0)
        done = min(max(float(done), 0.0), total)
        if done > self._done:
            self._bar.update(done - self._done)
            self._done = done
        if done >= total:
            self._bar.close()

    def close(self) -> None:
        """Close the bar (also when the work stopped early)."""
        self._bar.close()
