"""A dependency-free progress bar on stderr for long loops."""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator
from typing import TypeVar

T = TypeVar("T")


def progress(
    items: Iterable[T], total: int | None = None, desc: str = "", enabled: bool | None = None
) -> Iterator[T]:
    """Yield ``items``, drawing ``desc [#####.....] k/n  elapsed`` on stderr.

    ``enabled=None`` draws only when stderr is a terminal, so logs and CI stay clean.
    """
    if enabled is None:
        enabled = sys.stderr.isatty()
    if total is None and hasattr(items, "__len__"):
        total = len(items)  # type: ignore[arg-type]
    if not enabled:
        yield from items
        return
    start = time.perf_counter()
    width = 30
    done = 0

    def draw() -> None:
        elapsed = time.perf_counter() - start
        if total:
            filled = int(width * done / total)
            bar = "#" * filled + "." * (width - filled)
            sys.stderr.write(f"\r{desc} [{bar}] {done}/{total}  {elapsed:5.1f} s")
        else:
            sys.stderr.write(f"\r{desc} {done}  {elapsed:5.1f} s")
        sys.stderr.flush()

    draw()
    for item in items:
        yield item
        done += 1
        draw()
    sys.stderr.write("\n")
    sys.stderr.flush()
