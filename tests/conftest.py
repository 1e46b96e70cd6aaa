"""Shared pytest/hypothesis configuration for the hexfeat test suite."""

import os
import sys
from pathlib import Path

from hypothesis import HealthCheck, settings

# Tests share a few helpers across folders (``from test_rosbag import LogWriter``): every
# folder of the suite is importable, as the one flat folder was.
_HERE = Path(__file__).resolve().parent
for _sub in sorted(_HERE.iterdir()):
    if _sub.is_dir() and _sub.name != "data" and not _sub.name.startswith((".", "_")):
        if str(_sub) not in sys.path:
            sys.path.append(str(_sub))

settings.register_profile(
    "default",
    deadline=None,
    max_examples=60,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "thorough",
    deadline=None,
    max_examples=1000,
    suppress_health_check=[HealthCheck.too_slow],
)
# CI: every property test bounded (the tests set no max_examples of their own).
settings.register_profile(
    "ci",
    deadline=None,
    max_examples=25,
    suppress_health_check=[HealthCheck.too_slow],
)
# Fuzzing in CI: the hostile-input property tests again with many more cases
# (`.ci/run` runs them under this profile for a bounded time).
settings.register_profile(
    "fuzz",
    deadline=None,
    max_examples=400,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

# Slow tests (MuJoCo simulations, Dask clusters) carry the ``slow`` marker, by folder:
# ``pytest -m "not slow"`` is the quick loop; ``.ci/run`` runs everything.
_SLOW = ("sim", "fleet")
_SLOW_FILES = ("test_demo.py", "test_study.py", "test_puppy.py", "test_rough.py")


def pytest_collection_modifyitems(config, items):  # type: ignore[no-untyped-def]
    import pytest

    for item in items:
        parts = item.path.parts
        if any(p in _SLOW for p in parts[-2:-1]) or item.path.name in _SLOW_FILES:
            item.add_marker(pytest.mark.slow)
