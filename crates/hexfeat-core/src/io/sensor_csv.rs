//! A recording of named channels from CSV files: `hexfeat.features.channels`'
//! `read_sensor_csv` (one sensor per file, a header `time,CH1,CH2,...` then rows of
//! numbers, as BorealTC's `imu_XX.csv` and `pro_XX.csv`), and a servo recording CSV
//! (`hexfeat-recording`, docs/streaming.md) as the sensors `goal` and `actual` of
//! `hexfeat.servo_recording` (one sensor per servo with per-servo times).
//!
//! Errors name the file and line ([`Error::Io`]); no input panics.

use std::path::Path;

use crate::error::{Error, Result};
use crate::features::resample::SensorSamples;

/// One sensor: strictly increasing times `t` (s) and row-major `data` (`t.len() ×
/// channels.len()`).
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    pub name: String,
    pub t: Vec<f64>,
    pub data: Vec<f64>,
    pub channels: Vec<String>,
}

/// Sensors of named channels, as `hexfeat.MultiChannelRecording` holds them.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelRecording {
    pub sensors: Vec<Sensor>,
}

impl ChannelRecording {
    /// Sensors with unique names.
    pub fn new(sensors: Vec<Sensor>) -> Result<Self> {
        if sensors.is_empty() {
            return Err(Error::shape("sensors", "one or more sensors", "none"));
        }
        for (i, s) in sensors.iter().enumerate() {
            if sensors[..i].iter().any(|o| o.name == s.name) {
                return Err(Error::model(
                    "sensors",
                    format!("duplicate sensor name {:?}", s.name),
                ));
            }
        }
        Ok(ChannelRecording { sensors })
    }

    /// Every channel's full name `SENSOR.CHANNEL`, sensor after sensor.
    pub fn channels(&self) -> Vec<String> {
        self.sensors
            .iter()
            .flat_map(|s| s.channels.iter().map(move |c| format!("{}.{c}", s.name)))
            .collect()
    }

    /// The sensors as the core's window rule takes them.
    pub fn samples(&self) -> Vec<SensorSamples<'_>> {
        self.sensors
            .iter()
            .map(|s| SensorSamples {
                t: &s.t,
                data: &s.data,
                n_channels: s.channels.len(),
            })
            .collect()
    }
}

fn io(path: &str, reason: impl Into<String>) -> Error {
    Error::Io {
        path: path.to_owned(),
        reason: reason.into(),
    }
}

fn read_text(path: &Path) -> Result<String> {
    let label = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| io(&label, format!("cannot read: {e}")))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        io(
            &label,
            format!(
                "not a CSV text file (byte {} is not UTF-8)",
                e.utf8_error().valid_up_to()
            ),
        )
    })?;
    Ok(text.strip_prefix('\u{feff}').unwrap_or(&text).to_owned())
}

/// A field without surrounding blanks and one pair of surrounding double quotes.
fn field(s: &str) -> &str {
    let s = s.trim();
    s.strip_prefix('"')
        .and_then(|v| v.strip_suffix('"'))
        .unwrap_or(s)
}

fn number(label: &str, line: usize, v: &str) -> Result<f64> {
    let x: f64 = field(v)
        .parse()
        .map_err(|_| io(label, format!("line {line}: not a number: {v:?}")))?;
    if !x.is_finite() {
        return Err(io(label, format!("line {line}: non-finite value {v:?}")));
    }
    Ok(x)
}

/// Check a sensor: two or more strictly increasing times, unique channel names.
fn checked(label: &str, s: Sensor) -> Result<Sensor> {
    if s.t.len() < 2 {
        return Err(io(
            label,
            format!(
                "sensor {:?}: at least 2 samples are needed, got {}",
                s.name,
                s.t.len()
            ),
        ));
    }
    if let Some(k) = (1..s.t.len()).find(|&k| s.t[k] <= s.t[k - 1]) {
        return Err(io(
            label,
            format!(
                "sensor {:?}: times must be strictly increasing, but row {} (t = {}) follows t = {}",
                s.name,
                k + 1,
                s.t[k],
                s.t[k - 1]
            ),
        ));
    }
    for (i, c) in s.channels.iter().enumerate() {
        if c.is_empty() || s.channels[..i].contains(c) {
            return Err(io(label, format!("empty or duplicate channel name {c:?}")));
        }
    }
    Ok(s)
}

/// A [`Sensor`] named `name` from a sensor CSV: a header `time_column,CH1,...` (at least
/// one channel), then rows of as many numbers; blank lines are skipped.
pub fn read_sensor_csv(path: &Path, name: &str, time_column: &str) -> Result<Sensor> {
    let label = path.display().to_string();
    let text = read_text(path)?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, head)) = lines.next() else {
        return Err(io(
            &label,
            format!("empty file, expected a header line '{time_column},...'"),
        ));
    };
    let header: Vec<&str> = head.split(',').map(field).collect();
    if header[0] != time_column || header.len() < 2 {
        return Err(io(
            &label,
            format!("line 1: expected a header '{time_column},CHANNEL,...', got {head:?}"),
        ));
    }
    let width = header.len();
    let (mut t, mut data) = (Vec::new(), Vec::new());
    for (i, line) in lines {
        let values: Vec<&str> = line.split(',').collect();
        if values.len() != width {
            return Err(io(
                &label,
                format!(
                    "line {}: expected {width} values, got {}",
                    i + 1,
                    values.len()
                ),
            ));
        }
        t.push(number(&label, i + 1, values[0])?);
        for v in &values[1..] {
            data.push(number(&label, i + 1, v)?);
        }
    }
    checked(
        &label,
        Sensor {
            name: name.to_owned(),
            t,
            data,
            channels: header[1..].iter().map(|s| s.to_string()).collect(),
        },
    )
}

/// The sensors of a servo recording CSV (`hexfeat-recording`: `# key: value` lines, a
/// header `t,goal_<servo>,actual_<servo>,...` or `t_<servo>,goal_<servo>,actual_<servo>,...`)
/// as `hexfeat.servo_recording` gives them with its default servo names `s0, s1, ...`
/// (in the header's order): shared times, sensors `goal` and `actual` with one channel
/// per servo; per-servo times, one sensor per servo with channels `goal` and `actual`.
pub fn servo_csv_sensors(path: &Path) -> Result<ChannelRecording> {
    let label = path.display().to_string();
    let text = read_text(path)?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((_, head)) = lines.next() else {
        return Err(io(&label, "no column header"));
    };
    let names: Vec<&str> = head.split(',').map(field).collect();
    let find = |n: &str| names.iter().position(|c| *c == n);
    let servos: Vec<&str> = names
        .iter()
        .filter_map(|n| n.strip_prefix("goal_"))
        .collect();
    if servos.is_empty() {
        return Err(io(&label, "header: no goal_<servo> column"));
    }
    let shared = find("t");
    let mut cols = Vec::new(); // (t, goal, actual) column of each servo
    for s in &servos {
        let g = find(&format!("goal_{s}")).unwrap_or_default();
        let a = find(&format!("actual_{s}"))
            .ok_or_else(|| io(&label, format!("header: no actual_{s} column")))?;
        let t = match shared {
            Some(t) => t,
            None => find(&format!("t_{s}"))
                .ok_or_else(|| io(&label, format!("header: no t or t_{s} column")))?,
        };
        cols.push((t, g, a));
    }
    let n_s = servos.len();
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (i, line) in lines {
        let values: Vec<&str> = line.split(',').collect();
        if values.len() != names.len() {
            return Err(io(
                &label,
                format!(
                    "line {}: expected {} values, got {}",
                    i + 1,
                    names.len(),
                    values.len()
                ),
            ));
        }
        rows.push(
            values
                .iter()
                .map(|v| number(&label, i + 1, v))
                .collect::<Result<_>>()?,
        );
    }
    let servo_names: Vec<String> = (0..n_s).map(|s| format!("s{s}")).collect();
    let sensors = if let Some(tc) = shared {
        let t: Vec<f64> = rows.iter().map(|r| r[tc]).collect();
        let pick = |k: usize| -> Vec<f64> {
            rows.iter()
                .flat_map(|r| {
                    cols.iter()
                        .map(move |c| if k == 0 { r[c.1] } else { r[c.2] })
                })
                .collect()
        };
        vec![
            checked(
                &label,
                Sensor {
                    name: "goal".into(),
                    t: t.clone(),
                    data: pick(0),
                    channels: servo_names.clone(),
                },
            )?,
            checked(
                &label,
                Sensor {
                    name: "actual".into(),
                    t,
                    data: pick(1),
                    channels: servo_names,
                },
            )?,
        ]
    } else {
        cols.iter()
            .zip(servo_names)
            .map(|(&(tc, g, a), name)| {
                checked(
                    &label,
                    Sensor {
                        name,
                        t: rows.iter().map(|r| r[tc]).collect(),
                        data: rows.iter().flat_map(|r| [r[g], r[a]]).collect(),
                        channels: vec!["goal".into(), "actual".into()],
                    },
                )
            })
            .collect::<Result<Vec<_>>>()?
    };
    ChannelRecording::new(sensors)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let p = std::env::temp_dir().join(format!("hexfeat-{}-{name}", std::process::id()));
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn a_sensor_csv_reads_and_bad_ones_name_the_line() {
        let p = write("imu.csv", "time,wx,ax\n0.0,1,2\n\n0.01,3,4e-1\n");
        let s = read_sensor_csv(&p, "imu", "time").unwrap();
        assert_eq!(s.t, [0.0, 0.01]);
        assert_eq!(s.data, [1.0, 2.0, 3.0, 0.4]);
        assert_eq!(s.channels, ["wx", "ax"]);
        let rec = ChannelRecording::new(vec![s]).unwrap();
        assert_eq!(rec.channels(), ["imu.wx", "imu.ax"]);
        for (text, want) in [
            ("time,wx\n0,1\n0.1,x\n", "line 3: not a number"),
            ("time,wx\n0,1\n0.1\n", "line 3: expected 2 values"),
            ("t,wx\n0,1\n", "line 1: expected a header"),
            ("time,wx\n0,1\n0,2\n", "strictly increasing"),
            ("time,wx\n0,nan\n1,2\n", "non-finite"),
            ("", "empty file"),
        ] {
            let p = write("bad.csv", text);
            let e = read_sensor_csv(&p, "imu", "time").unwrap_err().to_string();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }

    #[test]
    fn a_servo_csv_is_goal_and_actual_sensors() {
        let p = write(
            "servo.csv",
            "# hexfeat-recording: 1\nt,goal_a,actual_a,goal_b,actual_b\n0,1,2,3,4\n0.1,5,6,7,8\n",
        );
        let rec = servo_csv_sensors(&p).unwrap();
        assert_eq!(
            rec.channels(),
            ["goal.s0", "goal.s1", "actual.s0", "actual.s1"]
        );
        assert_eq!(rec.sensors[0].data, [1.0, 3.0, 5.0, 7.0]);
        assert_eq!(rec.sensors[1].data, [2.0, 4.0, 6.0, 8.0]);
        let p = write(
            "servo2.csv",
            "t_a,goal_a,actual_a,t_b,goal_b,actual_b\n0,1,2,0.01,3,4\n0.1,5,6,0.11,7,8\n",
        );
        let rec = servo_csv_sensors(&p).unwrap();
        assert_eq!(
            rec.channels(),
            ["s0.goal", "s0.actual", "s1.goal", "s1.actual"]
        );
        assert_eq!(rec.sensors[1].t, [0.01, 0.11]);
        assert_eq!(rec.sensors[1].data, [3.0, 4.0, 7.0, 8.0]);
    }
}
