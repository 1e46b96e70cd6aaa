"""What the commands share: optional extras, warnings, tables on stdout."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from pathlib import Path

from hexfeat._paths import check_output_folder
from hexfeat.evaluation.confusion import ConfusionTable

__all__ = [
    "EXTRAS",
    "extra_hint",
    "output_folder",
    "print_table",
    "require",
    "try_figures",
    "warn",
]

#: Optional modules and the extra of hexfeat that installs each.
EXTRAS: dict[str, str] = {
    "mujoco": "sim",
    "matplotlib": "plots",
    "rosbags": "ros",
    "dask": "dask",
    "distributed": "dask",
    "pyarrow": "dask",
    "fsspec": "dask",
}


def extra_hint(exc: ImportError) -> str | None:
    """``"<module> is not installed (pip install "hexfeat[<extra>]")"`` when ``exc`` is
    the import of an optional extra's module failing, else ``None``."""
    root = (exc.name or "").split(".")[0]
    extra = EXTRAS.get(root)
    if extra is None:
        return None
    return f'{root} is not installed (pip install "hexfeat[{extra}]")'


def require(module: str) -> None:
    """Import ``module`` now, so a missing extra fails before any work is done."""
    importlib.import_module(module)


def output_folder(option: str, path: Path) -> Path:
    """``path``, a folder a command will write to, checked before any work: an existing
    file, or a path under a file, or a folder it cannot write to is an
    :class:`~hexfeat.InputError` naming ``option``."""
    check_output_folder(option, path, str(path))
    return path


def warn(command: str, message: str) -> None:
    """One line ``hexfeat <command>: warning: <message>`` on stderr."""
    print(f"hexfeat {command}: warning: {message}", file=sys.stderr)


def try_figures(command: str, draw: Callable[[], list[Path]]) -> list[Path] | None:
    """The figures ``draw()`` wrote, or ``None`` with a one-line warning when matplotlib
    (the ``plots`` extra) is missing."""
    try:
        require("matplotlib")
        return draw()
    except ImportError as exc:
        hint = extra_hint(exc)
        if hint is None:
            raise
        warn(command, f"no PNG figures: {hint}")
        return None


def print_table(table: ConfusionTable) -> None:
    """A confusion table on stdout, then a blank line."""
    print(table.to_text())
    print(flush=True)
