"""The exception hierarchy of hexfeat.

Every error hexfeat raises on purpose is a :class:`HexfeatError`. Errors caused by
bad input are also :class:`ValueError`, so ``except ValueError`` keeps working for
callers that do not know hexfeat. The Rust core maps each of its error variants onto
one of these classes; messages name the argument and the value that was wrong.
"""

from __future__ import annotations

__all__ = [
    "ColumnError",
    "ConfigError",
    "DatasetError",
    "EmptyPhaseBinError",
    "FeatureMismatchError",
    "GaitPhaseError",
    "HexfeatError",
    "InputError",
    "MetadataError",
    "ModelError",
    "ModelFormatError",
    "NonFiniteError",
    "RecordingFormatError",
    "RowError",
    "ShapeError",
    "TimestampError",
    "WindowError",
]


class HexfeatError(Exception):
    """Base class of every error raised by hexfeat."""


class InputError(HexfeatError, ValueError):
    """An argument is not acceptable input (base of all bad-input errors)."""


class NonFiniteError(InputError):
    """An array holds NaN or infinity."""


class ShapeError(InputError):
    """An array has the wrong number of dimensions, the wrong length or a bad dtype."""


class TimestampError(InputError):
    """Timestamps are not strictly increasing, or there are fewer than two samples."""


class ConfigError(InputError):
    """A :class:`~hexfeat.FeatureConfig` value is out of range (incl. too few frequency bins)."""


class WindowError(InputError):
    """A window's grid is not covered by the data, or a recording holds no window."""


class GaitPhaseError(InputError):
    """No gait cycle (no minimum of the reference servo's goal) in a window."""


class EmptyPhaseBinError(GaitPhaseError):
    """A phase bin received no sample in a window."""


class ModelError(HexfeatError, ValueError):
    """A model does not fit its input (feature count, feature layout, labels)."""


class ModelFormatError(ModelError):
    """A model file is unreadable: wrong format or version, truncated, or edited."""


class RecordingFormatError(InputError):
    """A recording file is not in the hexfeat recording format (the message names the
    file and line), or a recording holds something the format cannot represent."""


class MetadataError(RecordingFormatError):
    """A metadata line is missing, repeated or malformed, or a metadata value is not
    the JSON the format allows (nesting depth, integer size, finite numbers)."""


class ColumnError(RecordingFormatError):
    """The column header does not match the servos named in the metadata, or a servo
    name cannot be written as a column name."""


class RowError(RecordingFormatError):
    """A data row is truncated, too long, or holds a non-numeric or non-finite value."""


class DatasetError(InputError):
    """A dataset folder does not exist or holds no recording."""


class FeatureMismatchError(ModelError):
    """Features were made by another feature set than the model's: other extractors,
    channels, rate or names (the message names the first difference)."""
