"""The stderr progress bar: yields everything, draws only when asked."""

from __future__ import annotations

from hexfeat._progress import Progress, progress


def test_progress_yields_all_items_and_draws(capsys):
    assert list(progress(range(5), desc="work", enabled=True)) == [0, 1, 2, 3, 4]
    err = capsys.readouterr().err
    assert "work [" in err and "100 %" in err


def test_progress_silent_when_disabled(capsys):
    assert list(progress(iter("abc"), enabled=False)) == ["a", "b", "c"]
    assert capsys.readouterr().err == ""


def test_progress_bar_clips_and_finishes(capsys):
    bar = Progress("x", 2)
    bar.update(5)  # beyond the total: clipped to 100 %
    err = capsys.readouterr().err
    assert "[" + "#" * 30 + "]" in err and err.endswith("\n")
