"""How the core scales with size (issue 7): one window over growing grids, and the gait
phase of growing zigzag signals. Both were quadratic (0.01 / 0.64 / 5.6 s for 10 k /
100 k / 300 k grid points; 0.38 / 1.56 / 5.97 s for 0.4 / 0.8 / 1.6 M samples); with
O(n log n) stages the time per point stays roughly flat across sizes.

Speed is never asserted: compare ``time / size`` across the parameters by eye or in
``--benchmark-json``.
"""

from __future__ import annotations

import numpy as np
import pytest
from bench_meta import tag

import hexfeat
from hexfeat.synthetic import servo_log

GRID_SIZES = [10_000, 100_000, 300_000, 1_000_000]
ZIGZAG_SIZES = [400_000, 800_000, 1_600_000]


@pytest.mark.parametrize("n_grid", GRID_SIZES)
@pytest.mark.benchmark(group="scaling: one window over N grid points")
def test_window_features_scaling(benchmark, n_grid):
    # N = round(2.7 s * fs) grid points in 16 phase bins: bins of N / 16 samples.
    cfg = hexfeat.FeatureConfig(n_servos=2, fs=n_grid / 2.7)
    assert cfg.n_grid == n_grid
    t, goal, actual = servo_log(6.0, n_servos=2, seed=1)
    tag(
        benchmark,
        f"scaling: one window, N = {n_grid} grid points",
        "hexfeat",
        items=n_grid,
        unit="grid point",
        target="O(N log N)",
        label="hexfeat.window_features",
    )
    x = benchmark.pedantic(
        hexfeat.window_features, args=(t, goal, actual, 1.0, cfg), rounds=3, iterations=1
    )
    assert np.isfinite(x).all()


@pytest.mark.parametrize("n", ZIGZAG_SIZES)
@pytest.mark.benchmark(group="scaling: gait phase of a zigzag")
def test_gait_phase_zigzag_scaling(benchmark, n):
    # Every other sample is a candidate minimum: the worst case of the spacing rule.
    g = np.tile([1.0, 0.0], n // 2)
    cfg = hexfeat.FeatureConfig()
    tag(
        benchmark,
        f"scaling: gait phase of a zigzag, {n} samples",
        "hexfeat",
        items=n,
        unit="sample",
        target="O(n log n)",
        label="hexfeat.gait_phase",
    )
    phi = benchmark.pedantic(hexfeat.gait_phase, args=(g, cfg), rounds=3, iterations=1)
    assert phi.shape == (n,)
