"""Progress bars on stderr for long work, with no dependency."""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator
from typing import TypeVar

T = TypeVar("T")


class Progress:
    """A one-line progress bar on stderr: ``label [#####.....]  45 %  12 s``."""

    def __init__(self, label: str, total: float, width: int = 30) -> None:
        self.label, self.total, self.width = label, max(float(total), 1e-9), width
        self.t0 = time.perf_counter()
        self._last = -1.0
        self.tty = sys.stderr.isatty()

    def update(self, done: float) -> None:
        frac = min(1.0, max(0.0, done / self.total))
        if not self.tty and frac < 1.0 and frac - self._last < 0.1:
            return
        if self.tty and frac < 1.0 and frac - self._last < 0.005:
            return
        self._last = frac
        n = round(frac * self.width)
        bar = "#" * n + "." * (self.width - n)
        msg = f"{self.label} [{bar}] {100 * frac:3.0f} %  {time.perf_counter() - self.t0:5.1f} s"
        end = "\r" if self.tty and frac < 1.0 else "\n"
        print(msg, end=end, file=sys.stderr, flush=True)


def progress(
    items: Iterable[T], total: int | None = None, desc: str = "", enabled: bool | None = None
) -> Iterator[T]:
    """Yield ``items`` while drawing a :class:`Progress` bar of ``desc`` on stderr.

    ``enabled=None`` draws only when stderr is a terminal, so library calls keep logs
    and CI output clean.
    """
    if enabled is None:
        enabled = sys.stderr.isatty()
    if total is None and hasattr(items, "__len__"):
        total = len(items)  # type: ignore[arg-type]
    if not enabled:
        yield from items
        return
    bar = Progress(desc, total or 1)
    bar.update(0)
    for done, item in enumerate(items, start=1):
        yield item
        bar.update(done)
