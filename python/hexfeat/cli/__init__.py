"""The ``hexfeat`` command line: :func:`main` is the entry point.

The parser and the one error handler are in :mod:`hexfeat.cli.app`; each command lives
in its own module here (``bench``, ``simulate``, ``evaluate``, ``evaluate_borealtc``,
``demo``, ``extract``, ``classify``, ``study``, ``rough_terrain``) as
``run(args) -> exit status``.
"""

from hexfeat.cli.app import main

__all__ = ["main"]
