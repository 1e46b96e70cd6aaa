//! The feature set a model file carries: `FeatureSet.to_dict()` of
//! `python/hexfeat/features/featureset.py`, read in Rust, its channel patterns resolved
//! against a recording's channels, giving the core's [`FeatureSetSpec`] and the feature
//! names, so a Rust program computes a feature-set model's features with no Python.
//!
//! ```json
//! {"format": "hexfeat.features.featureset", "version": 1, "rate_hz": 100.0,
//!  "extractors": [{"kind": "PeriodStats", "channels": ["imu.*", "pro.*"]}],
//!  "names": ["imu.wx.min", ...]}
//! ```
//!
//! The kinds of the core ([`ExtractorDesc`]): `PeriodStats`, `PhaseBins`, `Spectrum`,
//! `ServoError`, and `GravityAligned` (each of its 3 or 6 patterns must match one
//! channel of its own), `Demeaned` and `SpeedNormalised` (`speed` defaults to
//! `["pro.velL", "pro.velR"]`, `floor_mps` to 0.05) and `VibrationPerSpeed` (six
//! patterns, one channel each, with `SpeedNormalised`'s `speed` and `floor_mps`) of
//! `hexfeat.features.invariant`,
//! with the parameters and defaults of their Python classes. Any other kind (an
//! extractor a user registered in Python) is read, and [`FeatureSetDesc::spec`] and
//! [`FeatureSetDesc::feature_names`] refuse it with an error naming it. Channels are
//! resolved by [`crate::features::channel_pattern`], as Python resolves them.

use std::sync::Arc;

use serde::Deserialize;
use serde_json::Value;

use crate::error::{Error, Result};
use crate::features::channel_pattern::resolve;
use crate::features::config::FeatureConfig;
use crate::features::featureset::{Block, FeatureSetSpec, MAX_BINS};
use crate::features::gravity::GRAVITY_CHANNEL_NAMES;
use crate::features::invariant::{feature_name, DEMEANED_FEATURES, SPEED_SCALED_FEATURES};
use crate::features::layout::Layout;
use crate::features::period::PERIOD_FEATURE_NAMES;
use crate::features::phase_stats::PHASE_STAT_NAMES;
use crate::features::vibration::{VIBRATION_CHANNELS, VIBRATION_FEATURES};
use crate::features::window::WindowExtractor;

/// The `format` of `FeatureSet.to_dict()`.
pub const FEATURE_SET_FORMAT: &str = "hexfeat.features.featureset";
/// The version this reader knows.
pub const FEATURE_SET_VERSION: u64 = 1;

/// Spectral-shape name suffixes of the `Spectrum` block (Python's `SHAPE`).
const SHAPE_NAMES: [&str; 4] = [
    "spectral_centroid",
    "spectral_spread",
    "spectral_skewness",
    "spectral_kurtosis",
];

/// One extractor of a feature set, its channels as patterns.
#[derive(Debug, Clone, PartialEq)]
pub enum ExtractorDesc {
    PeriodStats {
        channels: Vec<String>,
    },
    PhaseBins {
        channels: Vec<String>,
        reference: String,
        n_bins: usize,
        gait_period_s: f64,
    },
    Spectrum {
        channels: Vec<String>,
        n_bins: usize,
    },
    /// The accelerometer's 3 channel patterns then, optionally, the gyroscope's 3.
    GravityAligned {
        channels: Vec<String>,
    },
    ServoError {
        goal: Vec<String>,
        actual: Vec<String>,
        gait_period: f64,
        cycles_per_window: usize,
        n_phase_bins: usize,
        n_freq_bins: usize,
        phase_servo: usize,
    },
    /// `Demeaned` (of `hexfeat.features.invariant`).
    Demeaned {
        channels: Vec<String>,
    },
    /// `SpeedNormalised` (of `hexfeat.features.invariant`): the scaled channels, the
    /// speed channels' patterns and the floor in m/s.
    SpeedNormalised {
        channels: Vec<String>,
        speed: Vec<String>,
        floor_mps: f64,
    },
    /// `VibrationPerSpeed` (of `hexfeat.features.invariant`): the accelerometer's 3 then
    /// the gyroscope's 3 channel patterns, the speed channels' patterns, the floor (m/s).
    VibrationPerSpeed {
        channels: Vec<String>,
        speed: Vec<String>,
        floor_mps: f64,
    },
    /// A kind the core does not compute (a Python extractor), with its whole entry.
    Other {
        kind: String,
        entry: Value,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PeriodStatsArgs {
    channels: Vec<String>,
}

fn default_n_bins_phase() -> usize {
    16
}
fn default_gait_period() -> f64 {
    0.9
}
fn default_n_bins_spectrum() -> usize {
    25
}
fn default_goal() -> Vec<String> {
    vec!["goal.*".into()]
}
fn default_actual() -> Vec<String> {
    vec!["actual.*".into()]
}
fn default_cycles() -> usize {
    3
}
fn default_speed() -> Vec<String> {
    vec!["pro.velL".into(), "pro.velR".into()]
}
fn default_floor_mps() -> f64 {
    0.05
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpeedNormalisedArgs {
    channels: Vec<String>,
    #[serde(default = "default_speed")]
    speed: Vec<String>,
    #[serde(default = "default_floor_mps")]
    floor_mps: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PhaseBinsArgs {
    channels: Vec<String>,
    reference: String,
    #[serde(default = "default_n_bins_phase")]
    n_bins: usize,
    #[serde(default = "default_gait_period")]
    gait_period_s: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpectrumArgs {
    channels: Vec<String>,
    #[serde(default = "default_n_bins_spectrum")]
    n_bins: usize,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ServoErrorArgs {
    #[serde(default = "default_goal")]
    goal: Vec<String>,
    #[serde(default = "default_actual")]
    actual: Vec<String>,
    #[serde(default = "default_gait_period")]
    gait_period: f64,
    #[serde(default = "default_cycles")]
    cycles_per_window: usize,
    #[serde(default = "default_n_bins_phase")]
    n_phase_bins: usize,
    #[serde(default = "default_n_bins_spectrum")]
    n_freq_bins: usize,
    #[serde(default)]
    phase_servo: usize,
}

/// A feature set as a model file describes it.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureSetDesc {
    /// The grid rate in Hz (`None`: the set was made for any rate; the core cannot
    /// compute it).
    pub rate_hz: Option<f64>,
    pub extractors: Vec<ExtractorDesc>,
    /// The feature names the set gave when it was fitted, if recorded.
    pub names: Option<Vec<String>>,
}

fn bad(at: &str, reason: impl Into<String>) -> Error {
    Error::model(&format!("feature_set{at}"), reason)
}

fn patterns(at: &str, p: &[String]) -> Result<()> {
    if p.is_empty() {
        return Err(bad(at, "expected one or more channel patterns, got none"));
    }
    if let Some(i) = p.iter().position(String::is_empty) {
        return Err(bad(&format!("{at}[{i}]"), "expected a non-empty pattern"));
    }
    Ok(())
}

fn bins(at: &str, n: usize, lo: usize) -> Result<()> {
    if !(lo..=MAX_BINS).contains(&n) {
        return Err(bad(
            at,
            format!("expected an integer from {lo} to {MAX_BINS}, got {n}"),
        ));
    }
    Ok(())
}

fn positive(at: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v > 0.0) {
        return Err(bad(
            at,
            format!("expected a positive finite number, got {v}"),
        ));
    }
    Ok(())
}

impl ExtractorDesc {
    /// The entry `extractors[i]` of a feature set.
    fn from_entry(i: usize, entry: &Value) -> Result<Self> {
        let at = format!(".extractors[{i}]");
        let Some(obj) = entry.as_object() else {
            return Err(bad(&at, "expected an object with a \"kind\""));
        };
        let Some(kind) = obj.get("kind").and_then(Value::as_str) else {
            return Err(bad(&at, "expected a string \"kind\""));
        };
        let mut args = obj.clone();
        args.remove("kind");
        let args = Value::Object(args);
        fn parse<T: for<'de> Deserialize<'de>>(at: &str, kind: &str, v: Value) -> Result<T> {
            serde_json::from_value(v).map_err(|e| bad(at, format!("{kind}: {e}")))
        }
        let d = match kind {
            "PeriodStats" => {
                let a: PeriodStatsArgs = parse(&at, kind, args)?;
                patterns(&format!("{at}.channels"), &a.channels)?;
                ExtractorDesc::PeriodStats {
                    channels: a.channels,
                }
            }
            "GravityAligned" => {
                let a: PeriodStatsArgs = parse(&at, kind, args)?;
                patterns(&format!("{at}.channels"), &a.channels)?;
                if a.channels.len() != 3 && a.channels.len() != 6 {
                    return Err(bad(
                        &format!("{at}.channels"),
                        format!(
                            "expected the accelerometer's 3 channels, optionally followed by the gyroscope's 3, got {}",
                            a.channels.len()
                        ),
                    ));
                }
                ExtractorDesc::GravityAligned {
                    channels: a.channels,
                }
            }
            "Demeaned" => {
                let a: PeriodStatsArgs = parse(&at, kind, args)?;
                patterns(&format!("{at}.channels"), &a.channels)?;
                ExtractorDesc::Demeaned {
                    channels: a.channels,
                }
            }
            "SpeedNormalised" => {
                let a: SpeedNormalisedArgs = parse(&at, kind, args)?;
                patterns(&format!("{at}.channels"), &a.channels)?;
                patterns(&format!("{at}.speed"), &a.speed)?;
                positive(&format!("{at}.floor_mps"), a.floor_mps)?;
                ExtractorDesc::SpeedNormalised {
                    channels: a.channels,
                    speed: a.speed,
                    floor_mps: a.floor_mps,
                }
            }
            "VibrationPerSpeed" => {
                let a: SpeedNormalisedArgs = parse(&at, kind, args)?;
                if a.channels.len() != 6 {
                    return Err(bad(
                        &format!("{at}.channels"),
                        format!(
                            "expected the accelerometer's 3 patterns then the gyroscope's 3, got {}",
                            a.channels.len()
                        ),
                    ));
                }
                patterns(&format!("{at}.channels"), &a.channels)?;
                patterns(&format!("{at}.speed"), &a.speed)?;
                positive(&format!("{at}.floor_mps"), a.floor_mps)?;
                ExtractorDesc::VibrationPerSpeed {
                    channels: a.channels,
                    speed: a.speed,
                    floor_mps: a.floor_mps,
                }
            }
            "PhaseBins" => {
                let a: PhaseBinsArgs = parse(&at, kind, args)?;
                patterns(&format!("{at}.channels"), &a.channels)?;
                if a.reference.is_empty() {
                    return Err(bad(&format!("{at}.reference"), "expected a channel name"));
                }
                bins(&format!("{at}.n_bins"), a.n_bins, 1)?;
                positive(&format!("{at}.gait_period_s"), a.gait_period_s)?;
                ExtractorDesc::PhaseBins {
                    channels: a.channels,
                    reference: a.reference,
                    n_bins: a.n_bins,
                    gait_period_s: a.gait_period_s,
                }
            }
            "Spectrum" => {
                let a: SpectrumArgs = parse(&at, kind, args)?;
                patterns(&format!("{at}.channels"), &a.channels)?;
                bins(&format!("{at}.n_bins"), a.n_bins, 1)?;
                ExtractorDesc::Spectrum {
                    channels: a.channels,
                    n_bins: a.n_bins,
                }
            }
            "ServoError" => {
                let a: ServoErrorArgs = parse(&at, kind, args)?;
                patterns(&format!("{at}.goal"), &a.goal)?;
                patterns(&format!("{at}.actual"), &a.actual)?;
                positive(&format!("{at}.gait_period"), a.gait_period)?;
                bins(&format!("{at}.cycles_per_window"), a.cycles_per_window, 1)?;
                bins(&format!("{at}.n_phase_bins"), a.n_phase_bins, 1)?;
                bins(&format!("{at}.n_freq_bins"), a.n_freq_bins, 1)?;
                ExtractorDesc::ServoError {
                    goal: a.goal,
                    actual: a.actual,
                    gait_period: a.gait_period,
                    cycles_per_window: a.cycles_per_window,
                    n_phase_bins: a.n_phase_bins,
                    n_freq_bins: a.n_freq_bins,
                    phase_servo: a.phase_servo,
                }
            }
            other => ExtractorDesc::Other {
                kind: other.to_owned(),
                entry: entry.clone(),
            },
        };
        Ok(d)
    }

    /// The kind name (`PeriodStats`, ...).
    pub fn kind(&self) -> &str {
        match self {
            ExtractorDesc::PeriodStats { .. } => "PeriodStats",
            ExtractorDesc::PhaseBins { .. } => "PhaseBins",
            ExtractorDesc::Spectrum { .. } => "Spectrum",
            ExtractorDesc::ServoError { .. } => "ServoError",
            ExtractorDesc::GravityAligned { .. } => "GravityAligned",
            ExtractorDesc::Demeaned { .. } => "Demeaned",
            ExtractorDesc::SpeedNormalised { .. } => "SpeedNormalised",
            ExtractorDesc::VibrationPerSpeed { .. } => "VibrationPerSpeed",
            ExtractorDesc::Other { kind, .. } => kind,
        }
    }
}

/// A resolved extractor: its channel indices (a servo-error block: goal, then actual;
/// a speed-normalised block: the channels, then the speed channels).
#[derive(Debug, Clone, PartialEq)]
struct Resolved {
    channels: Vec<usize>,
    actual: Vec<usize>,
}

impl FeatureSetDesc {
    /// Read `FeatureSet.to_dict()` (the `feature_set` of a model file). Errors name the
    /// field: another format or version, a malformed extractor, an unknown parameter.
    pub fn from_value(v: &Value) -> Result<Self> {
        let Some(obj) = v.as_object() else {
            return Err(bad("", "expected a JSON object (FeatureSet.to_dict())"));
        };
        if obj.get("format").and_then(Value::as_str) != Some(FEATURE_SET_FORMAT) {
            return Err(bad(
                ".format",
                format!(
                    "expected {FEATURE_SET_FORMAT:?}, got {}",
                    obj.get("format").unwrap_or(&Value::Null)
                ),
            ));
        }
        if obj.get("version").and_then(Value::as_u64) != Some(FEATURE_SET_VERSION) {
            return Err(bad(
                ".version",
                format!(
                    "unsupported version {} (this reader knows {FEATURE_SET_VERSION})",
                    obj.get("version").unwrap_or(&Value::Null)
                ),
            ));
        }
        let rate_hz = match obj.get("rate_hz") {
            None | Some(Value::Null) => None,
            Some(r) => {
                let rate = r
                    .as_f64()
                    .ok_or_else(|| bad(".rate_hz", format!("expected a number, got {r}")))?;
                positive(".rate_hz", rate)?;
                Some(rate)
            }
        };
        let Some(list) = obj.get("extractors").and_then(Value::as_array) else {
            return Err(bad(".extractors", "must be a list"));
        };
        if list.is_empty() {
            return Err(bad(
                ".extractors",
                "expected one or more extractors, got none",
            ));
        }
        let extractors = list
            .iter()
            .enumerate()
            .map(|(i, e)| ExtractorDesc::from_entry(i, e))
            .collect::<Result<Vec<_>>>()?;
        let names = match obj.get("names") {
            None | Some(Value::Null) => None,
            Some(n) => Some(
                serde_json::from_value::<Vec<String>>(n.clone())
                    .map_err(|_| bad(".names", "must be a list of str or null"))?,
            ),
        };
        Ok(FeatureSetDesc {
            rate_hz,
            extractors,
            names,
        })
    }

    /// The window length a `ServoError` block needs (`cycles_per_window * gait_period`),
    /// if the set has one.
    pub fn servo_window_s(&self) -> Option<f64> {
        self.extractors.iter().find_map(|e| match e {
            ExtractorDesc::ServoError {
                gait_period,
                cycles_per_window,
                ..
            } => Some(*cycles_per_window as f64 * gait_period),
            _ => None,
        })
    }

    fn core_only(&self) -> Result<()> {
        if let Some((i, e)) = self
            .extractors
            .iter()
            .enumerate()
            .find(|(_, e)| matches!(e, ExtractorDesc::Other { .. }))
        {
            return Err(bad(
                &format!(".extractors[{i}]"),
                format!(
                    "unknown kind {:?} (an extractor registered in Python, not one of hexfeat's); the core computes PeriodStats, PhaseBins, Spectrum, ServoError, GravityAligned, Demeaned, SpeedNormalised and VibrationPerSpeed",
                    e.kind()
                ),
            ));
        }
        Ok(())
    }

    fn resolve_all<C: AsRef<str>>(&self, channels: &[C]) -> Result<Vec<Resolved>> {
        self.core_only()?;
        self.extractors
            .iter()
            .enumerate()
            .map(|(i, e)| {
                let at = |what: &str| format!(".extractors[{i}].{what}");
                let map = |what: &str, p: &[String]| {
                    resolve(p, channels).map_err(|err| match err {
                        Error::Model { reason, .. } => bad(&at(what), reason),
                        other => other,
                    })
                };
                Ok(match e {
                    ExtractorDesc::PeriodStats { channels: p }
                    | ExtractorDesc::Demeaned { channels: p }
                    | ExtractorDesc::PhaseBins { channels: p, .. }
                    | ExtractorDesc::Spectrum { channels: p, .. } => Resolved {
                        channels: map("channels", p)?,
                        actual: Vec::new(),
                    },
                    ExtractorDesc::SpeedNormalised {
                        channels: p, speed, ..
                    } => Resolved {
                        channels: map("channels", p)?,
                        actual: map("speed", speed)?,
                    },
                    ExtractorDesc::GravityAligned { channels: p } => Resolved {
                        channels: one_each(&at("channels"), p, channels, map("channels", p)?)?,
                        actual: Vec::new(),
                    },
                    ExtractorDesc::VibrationPerSpeed {
                        channels: p, speed, ..
                    } => Resolved {
                        channels: one_each(&at("channels"), p, channels, map("channels", p)?)?,
                        actual: map("speed", speed)?,
                    },
                    ExtractorDesc::ServoError { goal, actual, .. } => {
                        let g = map("goal", goal)?;
                        let a = map("actual", actual)?;
                        if g.len() != a.len() || g.iter().any(|c| a.contains(c)) {
                            return Err(bad(
                                &at("goal"),
                                format!(
                                    "expected as many actual as goal channels and none in both, got {} goal and {} actual",
                                    g.len(),
                                    a.len()
                                ),
                            ));
                        }
                        Resolved {
                            channels: g,
                            actual: a,
                        }
                    }
                    ExtractorDesc::Other { .. } => unreachable!("refused by core_only"),
                })
            })
            .collect()
    }

    fn servo_config(e: &ExtractorDesc, n_servos: usize, fs: f64) -> Option<FeatureConfig> {
        match e {
            ExtractorDesc::ServoError {
                gait_period,
                cycles_per_window,
                n_phase_bins,
                n_freq_bins,
                phase_servo,
                ..
            } => Some(FeatureConfig {
                n_servos,
                fs,
                gait_period: *gait_period,
                cycles_per_window: *cycles_per_window,
                n_phase_bins: *n_phase_bins,
                n_freq_bins: *n_freq_bins,
                phase_servo: *phase_servo,
            }),
            _ => None,
        }
    }

    /// The names the set gives for a recording with `channels` (full names
    /// `SENSOR.CHANNEL`, in order): `FeatureSet.feature_names`. A feature named twice
    /// is an error.
    pub fn feature_names<C: AsRef<str>>(&self, channels: &[C]) -> Result<Vec<String>> {
        let resolved = self.resolve_all(channels)?;
        let name = |j: usize| channels[j].as_ref();
        let mut out = Vec::new();
        for (e, r) in self.extractors.iter().zip(&resolved) {
            match e {
                ExtractorDesc::PeriodStats { .. } => {
                    for &c in &r.channels {
                        out.extend(
                            PERIOD_FEATURE_NAMES
                                .iter()
                                .map(|f| format!("{}.{f}", name(c))),
                        );
                    }
                }
                ExtractorDesc::PhaseBins { n_bins, .. } => {
                    for &c in &r.channels {
                        for b in 0..*n_bins {
                            out.extend(
                                PHASE_STAT_NAMES
                                    .iter()
                                    .map(|s| format!("{}.phase{b:02}.{s}", name(c))),
                            );
                        }
                    }
                }
                ExtractorDesc::Spectrum { n_bins, .. } => {
                    for &c in &r.channels {
                        out.extend((0..*n_bins).map(|k| format!("{}.amp{k:02}", name(c))));
                    }
                    for &c in &r.channels {
                        out.extend(SHAPE_NAMES.iter().map(|s| format!("{}.{s}", name(c))));
                    }
                    out.extend(r.channels.iter().map(|&c| format!("{}.energy", name(c))));
                }
                ExtractorDesc::Demeaned { .. } => {
                    for &c in &r.channels {
                        out.extend(
                            DEMEANED_FEATURES
                                .iter()
                                .map(|&j| format!("{}.demeaned.{}", name(c), feature_name(j))),
                        );
                    }
                }
                ExtractorDesc::SpeedNormalised { .. } => {
                    for &c in &r.channels {
                        out.extend(
                            SPEED_SCALED_FEATURES
                                .iter()
                                .map(|&j| format!("{}.per_speed.{}", name(c), feature_name(j))),
                        );
                    }
                }
                ExtractorDesc::VibrationPerSpeed { .. } => {
                    let first = name(r.channels[0]);
                    let sensor = first.split_once('.').map_or(first, |(s, _)| s);
                    for (_, g) in VIBRATION_CHANNELS {
                        out.extend(
                            VIBRATION_FEATURES
                                .iter()
                                .map(|f| format!("{sensor}.{g}.vibration.{f}")),
                        );
                    }
                }
                ExtractorDesc::GravityAligned { .. } => {
                    let first = name(r.channels[0]);
                    let sensor = first.split_once('.').map_or(first, |(s, _)| s);
                    for g in &GRAVITY_CHANNEL_NAMES[..r.channels.len()] {
                        out.extend(
                            PERIOD_FEATURE_NAMES
                                .iter()
                                .map(|f| format!("{sensor}.{g}.{f}")),
                        );
                    }
                }
                ExtractorDesc::ServoError { .. } => {
                    // the layout's names depend only on the counts, as in Python
                    let config = Self::servo_config(e, r.channels.len(), 100.0)
                        .expect("a servo-error extractor");
                    config.validate()?;
                    out.extend(
                        Layout::new(&config)
                            .names()
                            .into_iter()
                            .map(|n| format!("servo_error.{n}")),
                    );
                }
                ExtractorDesc::Other { .. } => unreachable!("refused by core_only"),
            }
        }
        let mut seen = std::collections::HashSet::new();
        if let Some(dup) = out.iter().find(|n| !seen.insert(n.as_str())) {
            return Err(bad(
                ".extractors",
                format!("feature {dup:?} is computed twice (two extractors of one kind over one channel?)"),
            ));
        }
        Ok(out)
    }

    /// The core's spec of this set over a recording with `channels` (full names, in
    /// order) at the set's rate: `FeatureSet.native_spec`. Errors: a set without a rate,
    /// a kind the core does not compute, a pattern or reference matching no channel.
    pub fn spec<C: AsRef<str>>(&self, channels: &[C]) -> Result<FeatureSetSpec> {
        let Some(rate) = self.rate_hz else {
            return Err(bad(
                ".rate_hz",
                "the feature set has no rate, so the core cannot know the grid",
            ));
        };
        let resolved = self.resolve_all(channels)?;
        let mut blocks = Vec::with_capacity(resolved.len());
        for (i, (e, r)) in self.extractors.iter().zip(resolved).enumerate() {
            blocks.push(match e {
                ExtractorDesc::PeriodStats { .. } => Block::PeriodStats {
                    channels: r.channels,
                },
                ExtractorDesc::PhaseBins {
                    reference,
                    n_bins,
                    gait_period_s,
                    ..
                } => {
                    let Some(reference) = channels.iter().position(|c| c.as_ref() == reference)
                    else {
                        let names: Vec<&str> = channels.iter().map(AsRef::as_ref).collect();
                        return Err(bad(
                            &format!(".extractors[{i}].reference"),
                            format!("unknown channel {reference:?} (channels: {names:?})"),
                        ));
                    };
                    Block::PhaseBins {
                        channels: r.channels,
                        reference,
                        n_bins: *n_bins,
                        gait_period_s: *gait_period_s,
                    }
                }
                ExtractorDesc::Spectrum { n_bins, .. } => Block::Spectrum {
                    channels: r.channels,
                    n_bins: *n_bins,
                },
                ExtractorDesc::GravityAligned { .. } => Block::GravityAligned {
                    channels: r.channels,
                },
                ExtractorDesc::Demeaned { .. } => Block::Demeaned {
                    channels: r.channels,
                },
                ExtractorDesc::SpeedNormalised { floor_mps, .. } => Block::SpeedNormalised {
                    channels: r.channels,
                    speed: r.actual,
                    floor_mps: *floor_mps,
                },
                ExtractorDesc::VibrationPerSpeed { floor_mps, .. } => Block::VibrationPerSpeed {
                    channels: r.channels,
                    speed: r.actual,
                    floor_mps: *floor_mps,
                },
                ExtractorDesc::ServoError { .. } => {
                    let config = Self::servo_config(e, r.channels.len(), rate)
                        .expect("a servo-error extractor");
                    Block::ServoError {
                        goal: r.channels,
                        actual: r.actual,
                        extractor: Arc::new(WindowExtractor::new(config)?),
                    }
                }
                ExtractorDesc::Other { .. } => unreachable!("refused by core_only"),
            });
        }
        FeatureSetSpec::new(blocks, channels.len(), rate)
    }
}

/// A `GravityAligned` block's channels: each pattern of `p` matches exactly one of
/// `channels`, its own (`resolved`, the patterns' matches in order), as Python's
/// `GravityAligned._check`.
fn one_each<C: AsRef<str>>(
    at: &str,
    p: &[String],
    channels: &[C],
    resolved: Vec<usize>,
) -> Result<Vec<usize>> {
    let own = resolved.len() == p.len()
        && p.iter().zip(&resolved).all(|(pat, &c)| {
            let pat = crate::features::channel_pattern::ChannelPattern::new(pat);
            let hits: Vec<usize> = (0..channels.len())
                .filter(|&j| pat.matches(channels[j].as_ref()))
                .collect();
            hits == [c]
        });
    if !own {
        let names: Vec<&str> = resolved.iter().map(|&j| channels[j].as_ref()).collect();
        return Err(bad(
            at,
            format!("each of the patterns {p:?} must match one channel of its own, they match {names:?}"),
        ));
    }
    Ok(resolved)
}

#[cfg(test)]
mod tests;
