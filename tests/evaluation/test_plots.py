"""The figures draw the core's own window grid and phase; checked against SciPy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from reference import ref_gait_phase
from scipy.interpolate import PchipInterpolator

from hexfeat.evaluation.plots import _phase_and_error, gait_phase_deg, plot_gait_phase
from hexfeat.features.servo import FeatureConfig
from hexfeat.io.recording import Recording
from hexfeat.synthetic import servo_log


def _rec(seconds: float = 12.0, seed: int = 3) -> Recording:
    t, goal, actual = servo_log(seconds, seed=seed)
    return Recording(t, goal, actual, terrain="grass", location="grass-00")


def test_phase_and_error_are_those_of_back_to_back_windows() -> None:
    rec, cfg, servo = _rec(), FeatureConfig(), 1
    phi, err, covered = _phase_and_error(rec, servo, 20.0, cfg)
    want_phi, want_err = [], []
    starts = np.arange(rec.t[0], rec.t[-1] - cfg.window_s, cfg.window_s)
    for s in starts:
        grid = s + np.arange(cfg.n_grid) / cfg.fs
        g = PchipInterpolator(rec.t, rec.goal[:, cfg.phase_servo])(grid)
        e = PchipInterpolator(rec.t, rec.actual[:, servo])(grid) - PchipInterpolator(
            rec.t, rec.goal[:, servo]
        )(grid)
        p = ref_gait_phase(g, cfg.fs, cfg.gait_period)
        ok = np.isfinite(p)
        want_phi.append(p[ok])
        want_err.append(e[ok])
    assert covered == pytest.approx(len(starts) * cfg.window_s)
    np.testing.assert_allclose(phi, np.concatenate(want_phi), atol=1e-9)
    np.testing.assert_allclose(err, np.concatenate(want_err), atol=1e-9)


def test_gait_phase_deg_is_the_core_phase() -> None:
    rec = _rec(6.0)
    g = PchipInterpolator(rec.t, rec.goal[:, 0])(np.arange(rec.t[0], rec.t[-1], 0.01))
    np.testing.assert_allclose(gait_phase_deg(g), ref_gait_phase(g), atol=1e-9)
    assert np.isnan(gait_phase_deg(np.ones(50))).all()  # no minimum: all NaN


def test_plot_gait_phase_writes_a_png(tmp_path: Path) -> None:
    standing = Recording(
        np.arange(200) / 20.0, np.ones((200, 6)), np.ones((200, 6)), terrain="free", location="f"
    )
    p = plot_gait_phase([_rec(), standing], tmp_path / "fig4.png")
    assert p.stat().st_size > 1000
