"""Progress bars (tqdm on stderr): yield everything, draw only when asked or on a terminal."""

from __future__ import annotations

import re

import pytest

from hexfeat._progress import Progress, progress, stage, stage_lines


def test_progress_yields_all_items_and_draws(capsys: pytest.CaptureFixture[str]) -> None:
    assert list(progress(range(5), desc="work", enabled=True)) == [0, 1, 2, 3, 4]
    err = capsys.readouterr().err
    assert "work" in err and "100%" in err and "5/5" in err


def test_progress_silent_when_disabled(capsys: pytest.CaptureFixture[str]) -> None:
    assert list(progress(iter("abc"), enabled=False)) == ["a", "b", "c"]
    assert capsys.readouterr().err == ""


def test_progress_silent_by_default_off_a_terminal(capsys: pytest.CaptureFixture[str]) -> None:
    # Under capsys stderr is not a terminal: no bar unless asked.
    assert list(progress(range(3), desc="quiet")) == [0, 1, 2]
    bar = Progress("quiet too", 2.0)
    bar.update(2.0)
    assert capsys.readouterr().err == ""


def test_progress_bar_clips_and_finishes(capsys: pytest.CaptureFixture[str]) -> None:
    bar = Progress("x", 2, enabled=True)
    bar.update(0.5)
    bar.update(5)  # beyond the total: clipped to 100 %, and the bar is closed
    bar.update(1)  # going back is ignored
    err = capsys.readouterr().err
    assert "x" in err and "100%" in err and err.endswith("\n")


def test_stage_lines_one_line_per_stage_off_a_terminal(capsys: pytest.CaptureFixture[str]) -> None:
    with stage_lines():
        assert list(progress(range(3), desc="stage one")) == [0, 1, 2]
        bar = Progress("stage two", 1.0)
        bar.update(1.0)
        stage("stage three")
        assert list(progress(range(2), desc="not drawn when refused", enabled=False)) == [0, 1]
    lines = capsys.readouterr().err.splitlines()
    assert all(re.match(r"^\[ *\d+ s\] ", line) for line in lines), lines
    assert [line.split("] ", 1)[1] for line in lines] == ["stage one", "stage two", "stage three"]
    # Outside the block, library calls are silent again.
    assert list(progress(range(2), desc="quiet")) == [0, 1]
    stage("quiet")
    assert capsys.readouterr().err == ""
