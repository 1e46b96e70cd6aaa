"""Output paths checked before any work (shared by the commands and the fleet)."""

from __future__ import annotations

import os
from pathlib import Path

from hexfeat.errors import InputError

__all__ = ["check_output_folder"]


def check_output_folder(arg: str, path: Path, shown: str, purpose: str = "") -> None:
    """Refuse ``path`` as a folder to write to: an existing file, a path under a file, or
    a folder it cannot write under is an :class:`~hexfeat.InputError` naming ``arg``
    (``shown``: the path as the user gave it; ``purpose``: what the folder is for)."""
    for q in (path, *path.parents):
        if not q.exists():
            continue
        if not q.is_dir():
            what = "is a file" if q == path else f"is under {str(q)!r}, a file"
            raise InputError(f"{arg}: {shown!r} {what}, not a folder{purpose}")
        if not os.access(q, os.W_OK | os.X_OK):
            raise InputError(f"{arg}: cannot write under {str(q)!r} (permission denied)")
        break
