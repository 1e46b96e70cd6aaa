"""Progress bars on stderr for long work, drawn by tqdm.

One policy for the whole package: a bar is drawn when asked (``enabled=True``) or, by
default, only when stderr is a terminal, so library calls keep logs and CI output clean.
A command that runs for minutes (``hexfeat demo``) opts in to :func:`stage_lines`: then,
off a terminal, each bar that would have been drawn prints one line instead when it
starts, ``[  12 s] <label>`` (seconds since the command started), so a log shows
where the work is.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from typing import TypeVar, cast

from tqdm.auto import tqdm  # type: ignore[import-untyped]

T = TypeVar("T")

__all__ = ["Progress", "progress", "stage", "stage_lines"]

#: When :func:`stage_lines` is on: the ``time.perf_counter()`` it started at.
_stage_t0: list[float] = []


def _enabled(enabled: bool | None) -> bool:
    return sys.stderr.isatty() if enabled is None else bool(enabled)


@contextmanager
def stage_lines() -> Iterator[None]:
    """Within this block, bars left to the default (``enabled=None``) print one line per
    stage on stderr when stderr is not a terminal (see the module docstring)."""
    _stage_t0.append(time.perf_counter())
    try:
        yield
    finally:
        _stage_t0.pop()


def stage(label: str) -> None:
    """One line ``[  12 s] <label>`` on stderr, within :func:`stage_lines` and off a
    terminal only (on a terminal the bars show the stages)."""
    if _stage_t0 and not sys.stderr.isatty():
        print(f"[{time.perf_counter() - _stage_t0[0]:5.0f} s] {label}", file=sys.stderr, flush=True)


def _start(label: str, enabled: bool | None) -> bool:
    """Whether to draw the bar of ``label``; prints its stage line if it is not drawn."""
    if enabled is None:
        stage(label)
    return _enabled(enabled)


def progress(
    items: Iterable[T], total: int | None = None, desc: str = "", enabled: bool | None = None
) -> Iterator[T]:
    """``items`` wrapped in a tqdm bar of ``desc`` on stderr (see the module docstring)."""
    bar = tqdm(items, total=total, desc=desc, disable=not _start(desc, enabled), file=sys.stderr)
    return cast(Iterator[T], iter(bar))


class Progress:
    """A bar for work measured by a number rather than items: ``update(done)`` sets how
    much of ``total`` is done (a float is fine, e.g. a fraction of 1.0)."""

    def __init__(self, label: str, total: float, enabled: bool | None = None) -> None:
        self._bar = tqdm(
            total=float(total),
            desc=label,
            disable=not _start(label, enabled),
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
