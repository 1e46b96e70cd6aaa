"""Features: Best's servo-error window features, Hoffmann's period features, multi-channel
recordings and the one window rule, and composable feature sets.

- :mod:`~hexfeat.features.servo`: ``FeatureConfig``, ``pchip``, ``gait_phase``,
  ``window_features``, ``recording_features``, ``window_error`` (docs/math.md §1);
- :mod:`~hexfeat.features.period`: the 19 period features per channel (§3);
- :mod:`~hexfeat.features.channels`: ``Sensor``, ``MultiChannelRecording``, resampling
  onto one grid and the cuttings (periods, windows, gait cycles);
- :mod:`~hexfeat.features.featureset`: ``FeatureSet`` of ``PeriodStats``,
  ``PhaseBins``, ``Spectrum`` blocks;
- :mod:`~hexfeat.features.invariant`: blocks meant to transfer between runs
  (``GravityAligned``, ``Demeaned``, ``SpeedNormalised``, ``VibrationPerSpeed``,
  docs/math.md §5);
- :mod:`~hexfeat.features.windows`: servo recordings to window rows ``(X, y, groups)``.
"""

from hexfeat.features.channels import (
    MultiChannelRecording,
    Segments,
    Sensor,
    cut_gait_cycles,
    cut_periods,
    cut_windows,
    read_sensor_csv,
    servo_recording,
)
from hexfeat.features.featureset import (
    FeatureSet,
    PeriodStats,
    PhaseBins,
    ServoError,
    Spectrum,
)
from hexfeat.features.invariant import (
    Demeaned,
    GravityAligned,
    SpeedNormalised,
    VibrationPerSpeed,
    gravity_aligned,
)
from hexfeat.features.period import period_feature_names, period_features, period_features_batch
from hexfeat.features.servo import (
    FeatureConfig,
    gait_phase,
    pchip,
    recording_features,
    window_error,
    window_features,
)
from hexfeat.features.windows import WindowSet, extract_windows, windows_dataset

__all__ = [
    "Demeaned",
    "FeatureConfig",
    "FeatureSet",
    "GravityAligned",
    "MultiChannelRecording",
    "PeriodStats",
    "PhaseBins",
    "Segments",
    "Sensor",
    "ServoError",
    "Spectrum",
    "SpeedNormalised",
    "VibrationPerSpeed",
    "WindowSet",
    "cut_gait_cycles",
    "cut_periods",
    "cut_windows",
    "extract_windows",
    "gait_phase",
    "gravity_aligned",
    "pchip",
    "period_feature_names",
    "period_features",
    "period_features_batch",
    "read_sensor_csv",
    "recording_features",
    "servo_recording",
    "window_error",
    "window_features",
    "windows_dataset",
]
