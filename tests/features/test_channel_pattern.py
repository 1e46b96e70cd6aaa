"""The core's channel patterns (``hexfeat_core::channel_pattern``, what a Rust program
resolves a model file's feature set with) select exactly the channels Python's
``resolve`` (``fnmatch.fnmatchcase``) selects."""

from __future__ import annotations

import fnmatch
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hexfeat import _native
from hexfeat.errors import HexfeatError, InputError
from hexfeat.evaluation.borealtc import read_borealtc
from hexfeat.features.featureset import resolve

MINI = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"

# names and patterns over a small alphabet with every character fnmatch treats apart
NAME = st.text(alphabet="ab.-_]!x", max_size=6)
PATTERN = st.text(alphabet="ab.-*?[]!x", max_size=7)


@given(st.lists(PATTERN, min_size=1, max_size=3), st.lists(NAME, min_size=1, max_size=6))
def test_core_resolution_is_pythons(patterns: list[str], channels: list[str]) -> None:
    try:
        want = resolve(patterns, channels)
    except InputError:
        with pytest.raises(HexfeatError, match="matches no channel"):
            _native.resolve_channels(patterns, channels)
        return
    got = _native.resolve_channels(patterns, channels)
    assert [channels[i] for i in got] == want


@given(PATTERN, NAME)
def test_one_pattern_matches_as_fnmatchcase(pattern: str, name: str) -> None:
    try:
        got = _native.resolve_channels([pattern], [name]) == [0]
    except HexfeatError:
        got = False
    assert got == fnmatch.fnmatchcase(name, pattern)


def test_borealtc_patterns_resolve_as_python_on_a_real_recording() -> None:
    chans = read_borealtc(MINI)[0].recording.channels
    for patterns in (
        ["imu.*", "pro.*"],
        ["imu.a*", "imu.w?"],
        ["*.v*", "imu.[aw]z"],
        ["pro.[!v]*"],
    ):
        try:
            want = resolve(patterns, chans)
        except InputError:
            with pytest.raises(HexfeatError):
                _native.resolve_channels(patterns, chans)
            continue
        assert [chans[i] for i in _native.resolve_channels(patterns, chans)] == want
