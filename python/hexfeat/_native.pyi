"""Type stubs of the Rust extension ``hexfeat._native`` (checked by mypy.stubtest)."""

from typing import Any, final

import numpy as np
import numpy.typing as npt

__version__: str
MAX_WINDOWS: int
MAX_BUFFERED_ROWS: int

__all__ = [
    "MAX_BUFFERED_ROWS",
    "MAX_WINDOWS",
    "ChannelStream",
    "ContactDetector",
    "FeatureConfig",
    "FeatureSetSpec",
    "GaussianNaiveBayes",
    "GradientBoostedTrees",
    "Hexapod",
    "KernelOvoSvm",
    "LinearOvoSvm",
    "LogisticRegression",
    "PerGaitModel",
    "__version__",
    "check_gait",
    "feature_set_segments",
    "feature_set_windows",
    "gait_phase",
    "gravity_aligned",
    "grid_points",
    "level_body",
    "level_body_batch",
    "level_body_fast",
    "load_model",
    "model_from_json",
    "model_with_extras",
    "pchip",
    "period_feature_names",
    "period_features",
    "period_features_batch",
    "period_features_fast",
    "phase_bin_block",
    "recording_features",
    "resample_sensors",
    "resolve_channels",
    "rule_windows",
    "spectrum_block",
    "window_error",
    "window_features",
]

_F64 = npt.NDArray[np.float64]

@final
class FeatureConfig:
    def __new__(
        cls,
        n_servos: int | None = None,
        fs: float | None = None,
        gait_period: float | None = None,
        cycles_per_window: int | None = None,
        n_phase_bins: int | None = None,
        n_freq_bins: int | None = None,
        phase_servo: int | None = None,
    ) -> FeatureConfig: ...
    @property
    def n_servos(self) -> int: ...
    @property
    def fs(self) -> float: ...
    @property
    def gait_period(self) -> float: ...
    @property
    def cycles_per_window(self) -> int: ...
    @property
    def n_phase_bins(self) -> int: ...
    @property
    def n_freq_bins(self) -> int: ...
    @property
    def phase_servo(self) -> int: ...
    @property
    def n_features(self) -> int: ...
    @property
    def window_s(self) -> float: ...
    @property
    def n_grid(self) -> int: ...
    @property
    def min_spacing(self) -> int: ...
    def feature_names(self) -> list[str]: ...
    def to_dict(self) -> dict[str, Any]: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    def __eq__(self, value: object, /) -> bool: ...

class _Model:
    """What every native model class has (``model_pymethods!`` in
    ``crates/hexfeat-py/src/models.rs``); a base of the stub only."""

    @property
    def classes(self) -> list[int | str]: ...
    @property
    def n_features(self) -> int: ...
    @property
    def scaler_mean(self) -> _F64 | None: ...
    @property
    def scaler_scale(self) -> _F64 | None: ...
    @property
    def config(self) -> FeatureConfig | None: ...
    @property
    def feature_names(self) -> list[str]: ...
    @property
    def feature_set(self) -> str | None: ...
    @property
    def metadata(self) -> dict[str, str]: ...
    def predict_indices(self, x: _F64) -> npt.NDArray[np.uintp]: ...
    def predict_index(self, x: _F64) -> int: ...
    def predict_one(self, x: object) -> int | None: ...
    def to_json(self) -> str: ...
    @property
    def has_proba(self) -> bool: ...
    @property
    def has_calibration(self) -> bool: ...
    @property
    def novelty_threshold(self) -> float | None: ...
    def calibrated_proba(self, x: _F64) -> _F64: ...
    def novelty_score(self, x: _F64) -> _F64: ...
    def proba_and_novelty(self, x: _F64) -> tuple[_F64, _F64 | None]: ...
    def proba_and_novelty_one(self, x: object) -> tuple[_F64, _F64 | None] | None: ...

@final
class LinearOvoSvm(_Model):
    def __new__(
        cls,
        classes: list[int] | list[str],
        coef: _F64,
        intercept: _F64,
        scaler_mean: _F64 | None = None,
        scaler_scale: _F64 | None = None,
        config: FeatureConfig | None = None,
        feature_names: list[str] | None = None,
        metadata: dict[str, str] | None = None,
        feature_set: str | None = None,
    ) -> LinearOvoSvm: ...
    @property
    def n_pairs(self) -> int: ...
    @property
    def pairs(self) -> list[tuple[int, int]]: ...
    @property
    def coef(self) -> _F64: ...
    @property
    def intercept(self) -> _F64: ...
    def decision_function(self, x: _F64) -> _F64: ...
    @staticmethod
    def from_json(text: str, path: str = "<string>") -> LinearOvoSvm: ...
    @staticmethod
    def load(path: str, max_bytes: int | None = None) -> LinearOvoSvm: ...

def pchip(x: _F64, y: _F64, xq: _F64) -> _F64: ...
def gait_phase(g: _F64, config: FeatureConfig) -> _F64: ...
def window_features(
    t: _F64, goal: _F64, actual: _F64, t_start: float, config: FeatureConfig
) -> _F64: ...
def recording_features(
    t: _F64,
    goal: _F64,
    actual: _F64,
    config: FeatureConfig,
    hop: float,
    skip_phase_errors: bool = False,
) -> tuple[_F64, _F64]: ...
def window_error(
    t: _F64, goal: _F64, actual: _F64, t_start: float, config: FeatureConfig
) -> tuple[_F64, _F64]: ...
def level_body(feet: _F64, height_m: float) -> tuple[_F64, _F64, _F64, _F64]: ...
def level_body_fast(feet: object, height_m: float) -> tuple[_F64, _F64, _F64, _F64] | None: ...
def period_features(x: _F64, fs: float) -> _F64: ...
def period_features_fast(x: object, fs: object) -> _F64 | None: ...
def period_features_batch(
    x: _F64, fs: float, starts: npt.NDArray[np.int64], lengths: npt.NDArray[np.int64]
) -> _F64: ...
def period_feature_names(channel_names: list[str]) -> list[str]: ...

# --- leg kinematics, batch leveling, ground contact (kinematics.rs, contact.rs) ---

@final
class Hexapod:
    def __new__(
        cls,
        names: list[str],
        mount_xyz: _F64,
        mount_yaw: _F64,
        lengths: _F64,
        limits: _F64,
    ) -> Hexapod: ...
    @staticmethod
    def phantomx() -> Hexapod: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def mount_xyz(self) -> _F64: ...
    @property
    def mount_yaw(self) -> _F64: ...
    @property
    def lengths(self) -> _F64: ...
    @property
    def limits(self) -> _F64: ...
    def fk(self, angles: _F64) -> _F64: ...
    def ik(self, targets: _F64) -> _F64: ...
    def leg_fk(self, leg: int, angles: _F64) -> _F64: ...
    def leg_ik(self, leg: int, targets: _F64) -> _F64: ...

def level_body_batch(feet: _F64, height_m: float) -> tuple[_F64, _F64, _F64, _F64]: ...

# state is "searching", "contact" or "no_ground"
_Outcome = tuple[str, float | None, float | None]

@final
class ContactDetector:
    def __new__(
        cls,
        threshold: float,
        persistence: int,
        persistence_s: float,
        baseline_samples: int,
        n_servos: int,
    ) -> ContactDetector: ...
    @property
    def threshold(self) -> float: ...
    @property
    def persistence(self) -> int: ...
    @property
    def persistence_s(self) -> float: ...
    @property
    def baseline_samples(self) -> int: ...
    @property
    def n_servos(self) -> int: ...
    @property
    def baseline(self) -> _F64: ...
    @property
    def outcome(self) -> _Outcome: ...
    def push(self, t: float, goal: _F64, actual: _F64) -> _Outcome: ...
    def end_descent(self, t: float) -> _Outcome: ...
    def reset(self) -> None: ...

# (index, n_windows, t_start, t_end, class, smoothed, scores, reason, message, features)
# (proba, novelty, unknown, fused class) of the post-processing stage
_Post = tuple[_F64 | None, float | None, bool, int | None]
_StreamResult = tuple[
    int,
    int,
    float,
    float,
    int | None,
    int | None,
    _F64 | None,
    str | None,
    str | None,
    _F64 | None,
    _Post | None,
]

# --- feature sets over resolved channels (channel_stream.rs), the one stream (streaming.rs) ---

# ("PeriodStats", channels) | ("PhaseBins", channels, reference, n_bins, gait_period_s)
# | ("Spectrum", channels, n_bins) | ("GravityAligned", channels) | ("Demeaned", channels)
# | ("SpeedNormalised", channels, speed, floor_mps)
# | ("VibrationPerSpeed", channels, speed, floor_mps)
# | ("ServoError", goal, actual, config)
# | ("External", f, width)
_Block = tuple[Any, ...]

@final
class FeatureSetSpec:
    def __new__(cls, blocks: list[_Block], n_channels: int, rate_hz: float) -> FeatureSetSpec: ...
    @property
    def n_features(self) -> int: ...
    @property
    def n_channels(self) -> int: ...
    @property
    def rate_hz(self) -> float: ...
    def window(self, x: _F64) -> _F64: ...

@final
class ChannelStream:
    def __new__(
        cls,
        model: _AnyModel,
        spec: FeatureSetSpec,
        sensors: list[tuple[str, list[str]]],
        window_s: float,
        hop: float,
        max_gap: float | None = None,
        smoothing: str | None = None,
        smoothing_k: int | None = None,
        keep_features: bool = False,
        max_rows: int | None = None,
        unknown: bool | None = None,
        fusion: tuple[float, float] | None = None,
        gait: float | None = None,
    ) -> ChannelStream: ...
    @staticmethod
    def servo(
        model: _AnyModel,
        hop: float | None = None,
        max_gap: float | None = None,
        smoothing: str | None = None,
        smoothing_k: int | None = None,
        keep_features: bool = False,
        max_rows: int | None = None,
        unknown: bool | None = None,
        fusion: tuple[float, float] | None = None,
        gait: float | None = None,
    ) -> ChannelStream: ...
    def push(self, sensor: str, t: _F64, data: _F64) -> list[_StreamResult]: ...
    def push_many(self, chunks: dict[str, tuple[_F64, _F64]]) -> list[_StreamResult]: ...
    def push_rows(self, t: _F64, goal: _F64, actual: _F64) -> list[_StreamResult]: ...
    def finish(self) -> list[_StreamResult]: ...
    def reset(self) -> None: ...
    @property
    def fuses(self) -> bool: ...
    @property
    def window_s(self) -> float: ...
    @property
    def hop(self) -> float: ...
    @property
    def max_gap(self) -> float: ...
    @property
    def rate_hz(self) -> float: ...
    @property
    def max_rows(self) -> int: ...
    @property
    def duplicates(self) -> int: ...
    @property
    def buffered_rows(self) -> list[int]: ...
    @property
    def capacity_rows(self) -> list[int]: ...
    @property
    def next_window_start(self) -> float | None: ...

# --- kernel SVM, Gaussian naive Bayes, any model file (models.rs) ---

@final
class KernelOvoSvm(_Model):
    def __new__(
        cls,
        classes: list[int] | list[str],
        kernel: str,
        support_vectors: _F64,
        n_support: list[int],
        dual_coef: _F64,
        intercept: _F64,
        gamma: float = 0.0,
        coef0: float = 0.0,
        degree: int = 3,
        scaler_mean: _F64 | None = None,
        scaler_scale: _F64 | None = None,
        config: FeatureConfig | None = None,
        feature_names: list[str] | None = None,
        feature_set: str | None = None,
        metadata: dict[str, str] | None = None,
    ) -> KernelOvoSvm: ...
    @property
    def n_pairs(self) -> int: ...
    @property
    def pairs(self) -> list[tuple[int, int]]: ...
    @property
    def kernel(self) -> str: ...
    @property
    def gamma(self) -> float: ...
    @property
    def coef0(self) -> float: ...
    @property
    def degree(self) -> int: ...
    @property
    def support_vectors(self) -> _F64: ...
    @property
    def n_support(self) -> list[int]: ...
    @property
    def dual_coef(self) -> _F64: ...
    @property
    def intercept(self) -> _F64: ...
    def decision_function(self, x: _F64) -> _F64: ...
    @staticmethod
    def from_json(text: str, path: str = "<string>") -> KernelOvoSvm: ...
    @staticmethod
    def load(path: str, max_bytes: int | None = None) -> KernelOvoSvm: ...

@final
class GaussianNaiveBayes(_Model):
    def __new__(
        cls,
        classes: list[int] | list[str],
        theta: _F64,
        var: _F64,
        class_prior: _F64,
        scaler_mean: _F64 | None = None,
        scaler_scale: _F64 | None = None,
        config: FeatureConfig | None = None,
        feature_names: list[str] | None = None,
        feature_set: str | None = None,
        metadata: dict[str, str] | None = None,
    ) -> GaussianNaiveBayes: ...
    @property
    def theta(self) -> _F64: ...
    @property
    def var(self) -> _F64: ...
    @property
    def class_prior(self) -> _F64: ...
    def predict_proba(self, x: _F64) -> _F64: ...
    def predict_log_proba(self, x: _F64) -> _F64: ...
    def joint_log_likelihood(self, x: _F64) -> _F64: ...
    @staticmethod
    def from_json(text: str, path: str = "<string>") -> GaussianNaiveBayes: ...
    @staticmethod
    def load(path: str, max_bytes: int | None = None) -> GaussianNaiveBayes: ...

@final
class LogisticRegression(_Model):
    def __new__(
        cls,
        classes: list[int] | list[str],
        coef: _F64,
        intercept: _F64,
        scaler_mean: _F64 | None = None,
        scaler_scale: _F64 | None = None,
        config: FeatureConfig | None = None,
        feature_names: list[str] | None = None,
        feature_set: str | None = None,
        metadata: dict[str, str] | None = None,
    ) -> LogisticRegression: ...
    @property
    def coef(self) -> _F64: ...
    @property
    def intercept(self) -> _F64: ...
    def decision_function(self, x: _F64) -> _F64: ...
    def predict_proba(self, x: _F64) -> _F64: ...
    @staticmethod
    def from_json(text: str, path: str = "<string>") -> LogisticRegression: ...
    @staticmethod
    def load(path: str, max_bytes: int | None = None) -> LogisticRegression: ...

@final
class GradientBoostedTrees(_Model):
    def __new__(
        cls,
        classes: list[int] | list[str],
        n_features: int,
        baseline: _F64,
        n_nodes: list[int],
        feature: npt.NDArray[np.uint32],
        threshold: _F64,
        missing_left: npt.NDArray[np.uint8],
        left: npt.NDArray[np.uint32],
        right: npt.NDArray[np.uint32],
        value: _F64,
        is_leaf: npt.NDArray[np.uint8],
        scaler_mean: _F64 | None = None,
        scaler_scale: _F64 | None = None,
        config: FeatureConfig | None = None,
        feature_names: list[str] | None = None,
        feature_set: str | None = None,
        metadata: dict[str, str] | None = None,
    ) -> GradientBoostedTrees: ...
    @property
    def baseline(self) -> _F64: ...
    @property
    def n_iter(self) -> int: ...
    @property
    def n_trees_per_iteration(self) -> int: ...
    @property
    def n_nodes(self) -> list[int]: ...
    def decision_function(self, x: _F64) -> _F64: ...
    def predict_proba(self, x: _F64) -> _F64: ...
    @staticmethod
    def from_json(text: str, path: str = "<string>") -> GradientBoostedTrees: ...
    @staticmethod
    def load(path: str, max_bytes: int | None = None) -> GradientBoostedTrees: ...

_AnyModel = (
    LinearOvoSvm | KernelOvoSvm | GaussianNaiveBayes | LogisticRegression | GradientBoostedTrees
)
_Label = int | str
_Route = tuple[_AnyModel | None, _Label | None]

@final
class PerGaitModel(_Model):
    def __new__(
        cls,
        gait_column: int,
        gaits: list[tuple[float, _AnyModel | None, _Label | None]],
        pooled: _Route | None = None,
        feature_names: list[str] | None = None,
        metadata: dict[str, str] | None = None,
    ) -> PerGaitModel: ...
    @property
    def gait_column(self) -> int: ...
    @property
    def gaits(self) -> list[tuple[float, _AnyModel | None, _Label | None]]: ...
    @property
    def pooled(self) -> _Route | None: ...
    @staticmethod
    def from_json(text: str, path: str = "<string>") -> PerGaitModel: ...
    @staticmethod
    def load(path: str, max_bytes: int | None = None) -> PerGaitModel: ...

_AnyFile = _AnyModel | PerGaitModel

def load_model(path: str, max_bytes: int | None = None) -> _AnyFile: ...
def model_from_json(text: str, path: str = "<string>") -> _AnyFile: ...
def model_with_extras(
    text: str, calibration: str | None = None, novelty: str | None = None
) -> _AnyFile: ...
def phase_bin_block(x: _F64, phase_deg: _F64, n_bins: int) -> _F64: ...
def spectrum_block(x: _F64, fs: float, n_bins: int) -> _F64: ...
def gravity_aligned(x: _F64, channels: list[int]) -> _F64: ...
def resample_sensors(times: list[_F64], data: list[_F64], rate_hz: float) -> tuple[_F64, _F64]: ...
def grid_points(window_s: float, rate_hz: float) -> float: ...
def check_gait(model: object, gait: float | None) -> float | None: ...
def rule_windows(
    times: list[_F64], data: list[_F64], window_s: float, hop_s: float, rate_hz: float
) -> tuple[_F64, _F64, _F64]: ...
def resolve_channels(patterns: list[str], channels: list[str]) -> list[int]: ...
def feature_set_windows(
    spec: FeatureSetSpec,
    times: list[_F64],
    data: list[_F64],
    window_s: float,
    hop_s: float,
    skip_phase_errors: bool = False,
) -> tuple[_F64, _F64]: ...
def feature_set_segments(
    spec: FeatureSetSpec, x: _F64, starts: npt.NDArray[np.int64], lengths: npt.NDArray[np.int64]
) -> _F64: ...
