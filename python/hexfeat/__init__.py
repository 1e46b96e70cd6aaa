"""hexfeat: terrain classification from the sensors inside a legged robot's servos.

The servo-error window features of Best et al. 2013 (660 per window with the
defaults), computed in Rust, and a linear one-vs-one SVM trained with scikit-learn and
run in Rust::

    import hexfeat
    X, starts = hexfeat.recording_features(t, goal, actual)
    model = hexfeat.TerrainClassifier().fit(X, y).export("terrain.json")
    model.predict(X)
"""

from hexfeat._native import __version__
from hexfeat.errors import (
    ConfigError,
    EmptyPhaseBinError,
    FeatureMismatchError,
    GaitPhaseError,
    HexfeatError,
    InputError,
    ModelError,
    ModelFormatError,
    NonFiniteError,
    ShapeError,
    TimestampError,
    WindowError,
)
from hexfeat.evaluation.borealtc import read_borealtc
from hexfeat.evaluation.study import GaitConditionedClassifier, GaitModels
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
from hexfeat.features.invariant import Demeaned, GravityAligned, SpeedNormalised, VibrationPerSpeed
from hexfeat.features.period import (
    PERIOD_FEATURES,
    period_feature_names,
    period_features,
    period_features_batch,
)
from hexfeat.features.servo import (
    FeatureConfig,
    gait_phase,
    pchip,
    recording_features,
    window_error,
    window_features,
)
from hexfeat.features.windows import windows_dataset
from hexfeat.io.recording import Recording, read_recording, write_recording
from hexfeat.models.estimators import TerrainClassifier, train
from hexfeat.models.exported import (
    GaussianNaiveBayes,
    GradientBoostedTrees,
    KernelOvoSvm,
    LogisticClassifier,
    load_model,
)
from hexfeat.models.extras import calibrate, with_novelty
from hexfeat.models.linear import LinearOvoSvm
from hexfeat.models.per_gait import PerGaitModel
from hexfeat.robot.contact import ContactDetector, ContactOutcome
from hexfeat.robot.kinematics import (
    BodyLevelBatch,
    Hexapod,
    LegGeometry,
    leg_fk,
    leg_ik,
    level_body_batch,
)
from hexfeat.robot.leveling import BodyLevel, level_body
from hexfeat.streaming.servo import StreamResult
from hexfeat.streaming.stream import MultiChannelStreamingClassifier, StreamingClassifier

__all__ = [
    "PERIOD_FEATURES",
    "BodyLevel",
    "BodyLevelBatch",
    "ConfigError",
    "ContactDetector",
    "ContactOutcome",
    "Demeaned",
    "EmptyPhaseBinError",
    "FeatureConfig",
    "FeatureMismatchError",
    "FeatureSet",
    "GaitConditionedClassifier",
    "GaitModels",
    "GaitPhaseError",
    "GaussianNaiveBayes",
    "GradientBoostedTrees",
    "GravityAligned",
    "Hexapod",
    "HexfeatError",
    "InputError",
    "KernelOvoSvm",
    "LegGeometry",
    "LinearOvoSvm",
    "LogisticClassifier",
    "ModelError",
    "ModelFormatError",
    "MultiChannelRecording",
    "MultiChannelStreamingClassifier",
    "NonFiniteError",
    "PerGaitModel",
    "PeriodStats",
    "PhaseBins",
    "Recording",
    "Segments",
    "Sensor",
    "ServoError",
    "ShapeError",
    "Spectrum",
    "SpeedNormalised",
    "StreamResult",
    "StreamingClassifier",
    "TerrainClassifier",
    "TimestampError",
    "VibrationPerSpeed",
    "WindowError",
    "__version__",
    "calibrate",
    "cut_gait_cycles",
    "cut_periods",
    "cut_windows",
    "gait_phase",
    "leg_fk",
    "leg_ik",
    "level_body",
    "level_body_batch",
    "load_model",
    "pchip",
    "period_feature_names",
    "period_features",
    "period_features_batch",
    "read_borealtc",
    "read_recording",
    "read_sensor_csv",
    "recording_features",
    "servo_recording",
    "train",
    "window_error",
    "window_features",
    "windows_dataset",
    "with_novelty",
    "write_recording",
]
