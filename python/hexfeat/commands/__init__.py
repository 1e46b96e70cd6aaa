"""The commands of ``hexfeat``, one module each: ``bench``, ``simulate``, ``evaluate``,
``demo``. Each has ``run(args) -> exit status``; the parser is :mod:`hexfeat.cli`."""
