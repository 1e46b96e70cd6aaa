//! Several sensors at their own rates onto one common grid (`_native.resample_sensors`,
//! `MultiChannelRecording.resample`), and the span every sensor covers, which the
//! window rule ([`crate::features::window_rule`]) starts from.
//!
//! - The **span** every sensor covers is `[t0, t1]`: `t0` the latest first timestamp,
//!   `t1` the earliest last one. There is no extrapolation.
//! - The **grid** is `t0 + k / rate` for `k = 0 ..` while `<= t1` ([`grid_size`]).
//! - Every channel is interpolated onto it by PCHIP ([`crate::features::pchip`]); a sensor's
//!   timestamps are located on the grid once and shared by its channels.
//!
//! The grid is interpolated on offsets: with `(t_ref, frac)` of
//! [`crate::features::window::window_origin`] (`t_ref` the whole seconds of `t0`), every sensor's
//! times are taken as `t - t_ref` (exact for Unix times) and the grid as `frac + k /
//! rate`, so `t0 + k / rate` rounded to the ~2e-7 s resolution of a time near 1.7e9 s
//! is never interpolated at (for `|t0| < 1` this is the grid `t0 + k / rate` on the
//! times themselves). The numbers are those of the Python path operation by operation
//! (`hexfeat.features.channels.on_grid`: the same offsets, PCHIP pieces and
//! evaluation), so the two agree bit for bit.

use rayon::prelude::*;

use crate::error::{check_finite, Error, Result};
use crate::features::pchip::{check_increasing, Hermite, Located};
use crate::features::window::window_origin;

/// Most grid values (samples × channels) one resampling may produce (16 GB of `f64`).
pub const MAX_GRID_VALUES: usize = 2_000_000_000;

/// One sensor's samples: strictly increasing times `t` (n,) and row-major `data`
/// (n × `n_channels`).
#[derive(Debug, Clone, Copy)]
pub struct SensorSamples<'a> {
    pub t: &'a [f64],
    pub data: &'a [f64],
    pub n_channels: usize,
}

/// Every channel on the common grid: times `t` (N,) and row-major values `x`
/// (N × `n_channels`, the sensors' channels in order).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub t: Vec<f64>,
    pub x: Vec<f64>,
    pub n_channels: usize,
}

fn check_sensor(i: usize, s: &SensorSamples<'_>) -> Result<()> {
    let arg = format!("sensors[{i}].t");
    if s.t.len() < 2 {
        return Err(Error::TooFewSamples {
            arg,
            needed: 2,
            got: s.t.len(),
        });
    }
    check_increasing(&arg, s.t, None)?;
    if s.n_channels == 0 || s.data.len() != s.t.len() * s.n_channels {
        return Err(Error::shape(
            &format!("sensors[{i}].data"),
            format!("({}, C) with C >= 1 channels", s.t.len()),
            format!("{} values for {} channels", s.data.len(), s.n_channels),
        ));
    }
    check_finite(&format!("sensors[{i}].data"), s.data)
}

/// `(t0, t1)`: the time span every sensor covers (after checking each sensor).
pub fn span(sensors: &[SensorSamples<'_>]) -> Result<(f64, f64)> {
    if sensors.is_empty() {
        return Err(Error::TooFewSamples {
            arg: "sensors".into(),
            needed: 1,
            got: 0,
        });
    }
    let mut t0 = f64::NEG_INFINITY;
    let mut t1 = f64::INFINITY;
    for (i, s) in sensors.iter().enumerate() {
        check_sensor(i, s)?;
        t0 = t0.max(s.t[0]);
        t1 = t1.min(s.t[s.t.len() - 1]);
    }
    if t1 <= t0 {
        return Err(Error::NoWindow {
            arg: "sensors".into(),
            span: t1 - t0,
            window: 0.0,
        });
    }
    Ok((t0, t1))
}

fn check_rate(rate: f64) -> Result<()> {
    if rate.is_finite() && rate > 0.0 {
        Ok(())
    } else {
        Err(Error::config(
            "rate_hz",
            rate,
            "must be a positive finite rate in Hz",
        ))
    }
}

/// `floor((t1 - t0) * rate + 1e-9) + 1`: the grid samples counted on `[t0, t1]` (one
/// more than [`grid_size`] when rounding puts the last just past `t1`). Refuses a count
/// beyond [`MAX_GRID_VALUES`].
pub fn grid_count(t0: f64, t1: f64, rate: f64) -> Result<usize> {
    check_rate(rate)?;
    let k = ((t1 - t0) * rate + 1e-9).floor();
    if !(k >= 0.0 && k < MAX_GRID_VALUES as f64) {
        return Err(Error::config(
            "rate_hz",
            rate,
            format!(
                "gives {k} grid samples over {} s (at most {MAX_GRID_VALUES})",
                t1 - t0
            ),
        ));
    }
    Ok(k as usize + 1)
}

/// Samples of the grid `t0 + k / rate` that are `<= t1`, on the offsets of
/// [`window_origin`] as the grid is interpolated (`t0 + k / rate <= t1` for `|t0| < 1`).
pub fn grid_size(t0: f64, t1: f64, rate: f64) -> Result<usize> {
    let mut n = grid_count(t0, t1, rate)?;
    let (t_ref, frac) = window_origin(t0);
    let span = t1 - t_ref;
    while n > 0 && frac + (n - 1) as f64 / rate > span {
        n -= 1;
    }
    Ok(n)
}

/// One channel (`column` of a sensor's row-major data, the sensor's times as `times`)
/// at the located grid points.
fn channel_on_grid(s: &SensorSamples<'_>, times: &[f64], column: usize, at: &Located) -> Vec<f64> {
    let y: Vec<f64> = s
        .data
        .iter()
        .skip(column)
        .step_by(s.n_channels)
        .copied()
        .collect();
    let mut h = Hermite::default();
    h.build(times, &y, at.lo, at.hi);
    let mut out = vec![0.0; at.len()];
    h.eval_into(&y, at, &mut out);
    out
}

/// Every channel of `sensors` on the grid `t0 + k / rate` of their common span,
/// channels in parallel (rayon). Errors: no sensor, a sensor with fewer than two
/// samples, unordered or non-finite times, a data shape that does not fit, non-finite
/// data, a bad rate, no common span, or a grid beyond [`MAX_GRID_VALUES`] values; a
/// finite signal whose slopes overflow is a `NonFiniteOutput`.
pub fn resample(sensors: &[SensorSamples<'_>], rate: f64) -> Result<Grid> {
    let (t0, t1) = span(sensors)?;
    let n = grid_size(t0, t1, rate)?;
    let n_channels: usize = sensors.iter().map(|s| s.n_channels).sum();
    if n.saturating_mul(n_channels) > MAX_GRID_VALUES {
        return Err(Error::config(
            "rate_hz",
            rate,
            format!(
                "gives {n} grid samples x {n_channels} channels (at most {MAX_GRID_VALUES} values)"
            ),
        ));
    }
    let t: Vec<f64> = (0..n).map(|k| t0 + k as f64 / rate).collect();
    // The grid and the times as offsets to the whole second of t0 (module docs).
    let (t_ref, frac) = window_origin(t0);
    let rel: Vec<f64> = (0..n).map(|k| frac + k as f64 / rate).collect();
    let shifted: Vec<Vec<f64>> = sensors
        .par_iter()
        .map(|s| s.t.iter().map(|&v| v - t_ref).collect())
        .collect();
    // Locate the grid in each sensor's times once; its channels share it.
    let located: Vec<Located> = shifted
        .par_iter()
        .map(|x| {
            let mut at = Located::default();
            at.locate_sorted(x, &rel);
            at
        })
        .collect();
    let jobs: Vec<(usize, usize)> = sensors
        .iter()
        .enumerate()
        .flat_map(|(i, s)| (0..s.n_channels).map(move |c| (i, c)))
        .collect();
    let columns: Vec<Vec<f64>> = jobs
        .par_iter()
        .map(|&(i, c)| channel_on_grid(&sensors[i], &shifted[i], c, &located[i]))
        .collect();
    let mut x = vec![0.0; n * n_channels];
    for (j, col) in columns.iter().enumerate() {
        for (k, &v) in col.iter().enumerate() {
            x[k * n_channels + j] = v;
        }
    }
    if let Some(p) = x.iter().position(|v| !v.is_finite()) {
        let (k, j) = (p / n_channels, p % n_channels);
        return Err(Error::NonFiniteOutput {
            arg: "sensors".into(),
            what: format!("channel {j} on the grid at t = {}", t[k]),
            value: x[p],
            cause: "the slopes of the data over time overflow double precision".into(),
        });
    }
    Ok(Grid { t, x, n_channels })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::pchip::pchip;

    fn sensor<'a>(t: &'a [f64], data: &'a [f64], c: usize) -> SensorSamples<'a> {
        SensorSamples {
            t,
            data,
            n_channels: c,
        }
    }

    #[test]
    fn each_channel_equals_pchip_on_the_common_grid() {
        let ta: Vec<f64> = (0..50).map(|k| 0.013 + k as f64 * 0.01).collect();
        let da: Vec<f64> = (0..100)
            .map(|k| ((k / 2) as f64 * 0.3).sin() + (k % 2) as f64)
            .collect();
        let tb: Vec<f64> = (0..9).map(|k| k as f64 * 0.07).collect();
        let db: Vec<f64> = (0..9).map(|k| (k * k) as f64).collect();
        let s = [sensor(&ta, &da, 2), sensor(&tb, &db, 1)];
        let g = resample(&s, 100.0).unwrap();
        assert_eq!(g.n_channels, 3);
        // span [0.013, 0.503]: grid 0.013 + k/100 <= 0.503 -> k = 0..=49
        assert_eq!(g.t.len(), 50);
        assert_eq!(g.t[0], 0.013);
        let col = |j: usize| -> Vec<f64> { g.x.iter().skip(j).step_by(3).copied().collect() };
        let a0: Vec<f64> = da.iter().step_by(2).copied().collect();
        let a1: Vec<f64> = da.iter().skip(1).step_by(2).copied().collect();
        assert_eq!(col(0), pchip(&ta, &a0, &g.t).unwrap());
        assert_eq!(col(1), pchip(&ta, &a1, &g.t).unwrap());
        assert_eq!(col(2), pchip(&tb, &db, &g.t).unwrap());
    }

    #[test]
    fn bad_sensors_are_errors_not_panics() {
        let t = [0.0, 1.0, 2.0];
        let d = [1.0, 2.0, 3.0];
        assert!(resample(&[], 10.0).is_err());
        assert!(resample(&[sensor(&t[..1], &d[..1], 1)], 10.0).is_err());
        assert!(resample(&[sensor(&[0.0, 2.0, 1.0], &d, 1)], 10.0).is_err());
        assert!(resample(&[sensor(&t, &d[..2], 1)], 10.0).is_err());
        assert!(resample(&[sensor(&t, &[1.0, f64::NAN, 3.0], 1)], 10.0).is_err());
        assert!(resample(&[sensor(&t, &d, 1)], 0.0).is_err());
        assert!(resample(&[sensor(&t, &d, 1)], 1e300).is_err());
        let late = [5.0, 6.0, 7.0];
        assert!(resample(&[sensor(&t, &d, 1), sensor(&late, &d, 1)], 10.0).is_err());
        assert!(resample(&[sensor(&t, &[1.0, 1e308, -1e308], 1)], 10.0).is_err());
    }

    #[test]
    fn unix_epoch_times_resample_as_the_times_shifted_by_whole_seconds() {
        // times on a 2^-10 s lattice: exact near 1.7e9 s
        let ta: Vec<f64> = (0..300).map(|k| 0.375 + (k * 10) as f64 / 1024.0).collect();
        let da: Vec<f64> = (0..300).map(|k| (k as f64 * 0.21).sin()).collect();
        let tb: Vec<f64> = (0..150).map(|k| 0.5 + (k * 20) as f64 / 1024.0).collect();
        let db: Vec<f64> = (0..150).map(|k| (k as f64 * 0.13).cos()).collect();
        let far = |t: &[f64]| -> Vec<f64> { t.iter().map(|v| v + 1.7e9).collect() };
        let (fa, fb) = (far(&ta), far(&tb));
        let near = resample(&[sensor(&ta, &da, 1), sensor(&tb, &db, 1)], 50.0).unwrap();
        let epoch = resample(&[sensor(&fa, &da, 1), sensor(&fb, &db, 1)], 50.0).unwrap();
        assert!(near.t.len() > 100);
        assert_eq!(near.t.len(), epoch.t.len());
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&near.x), bits(&epoch.x));
        // the near recording (t0 = 0.5) is the grid t0 + k / rate on its times
        let col: Vec<f64> = near.x.iter().step_by(2).copied().collect();
        assert_eq!(bits(&col), bits(&pchip(&ta, &da, &near.t).unwrap()));
    }
}
