"""Reading a 10-minute recording CSV (12 000 rows, 6 servos, one shared time column:
13 columns), against NumPy's own CSV reader on the same file.

- ``hexfeat``: :func:`hexfeat.read_recording` (metadata, header and every cell checked;
  the whole-file fast path);
- ``baseline``: ``numpy.loadtxt(path, delimiter=",", comments="#", skiprows=1)`` (the
  numbers only, no checks of the format).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bench_meta import tag

from hexfeat.io.recording import Recording, read_recording, write_recording

CASE = "read_recording: 10-min recording CSV, 12 000 rows x 13 columns"


@pytest.fixture(scope="module")
def path(tmp_path_factory, recording) -> Path:
    t, goal, actual = recording
    p = tmp_path_factory.mktemp("rec") / "walk.csv"
    write_recording(Recording(t=t, goal=goal, actual=actual, terrain="grass", location="a"), p)
    return p


def _numpy(p: Path) -> np.ndarray:
    lines = p.read_text().splitlines()
    header = next(k for k, ln in enumerate(lines) if not ln.startswith("#"))
    return np.loadtxt(p, delimiter=",", comments="#", skiprows=header + 1)


@pytest.mark.benchmark(group="read_recording", min_rounds=5, warmup=True)
def test_read_recording_hexfeat(benchmark, path):
    rec = read_recording(path)
    ref = _numpy(path)
    np.testing.assert_array_equal(rec.t, ref[:, 0])
    np.testing.assert_array_equal(rec.goal, ref[:, 1::2])
    np.testing.assert_array_equal(rec.actual, ref[:, 2::2])
    tag(benchmark, CASE, "hexfeat", items=rec.n_samples, unit="row", label="hexfeat.read_recording")
    out = benchmark(read_recording, path)
    assert isinstance(out, Recording)


@pytest.mark.benchmark(group="read_recording", min_rounds=5)
def test_read_recording_baseline(benchmark, path):
    n = read_recording(path).n_samples
    tag(benchmark, CASE, "baseline", items=n, unit="row", label="numpy.loadtxt (no checks)")
    out = benchmark(_numpy, path)
    assert out.shape[0] == n
