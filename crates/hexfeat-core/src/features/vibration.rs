//! The `VibrationPerSpeed` block (docs/math.md §5): the vibration of the gravity-aligned
//! IMU channels `a_vert`, `a_horiz` and `w_horiz` of the window
//! ([`crate::features::gravity`]) per unit of wheel speed, in logs: for each channel `s`
//! (minus its window mean `d`) and `ℓ = ln(v̄ + floor)`, `v̄` the window's mean `|v|`
//! over the speed channels,
//!
//! - `ln(std(d) + 1e-6) − ℓ` and `ln(mean |d_{k+1} − d_k| + 1e-6) − ℓ`;
//! - the spectral centroid `f_c = Σ f_j P_j / (Σ P_j + 1e-8)` of the Hann-windowed
//!   power `P_j = |DFT(w·d)_j|²` (`j ≥ 1`, `f_j = j fs / N`), as `ln(f_c + 1e-3) − ℓ`;
//! - for each band `[lo, hi)` of [`VIBRATION_BANDS_HZ`] its energy `e = Σ_{lo ≤ f_j < hi}
//!   P_j`, as `ln(e + 1e-8) − ℓ` and its share `ln((e + 1e-8) / (Σ P_j + 1e-8))`.

use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

use crate::error::{Error, Result};

/// The gravity-aligned channels the block describes (columns 1, 2 and 5 of
/// [`crate::features::gravity::GRAVITY_CHANNEL_NAMES`]).
pub const VIBRATION_CHANNELS: [(usize, &str); 3] = [(1, "a_vert"), (2, "a_horiz"), (5, "w_horiz")];
/// The frequency bands (Hz), `[lo, hi)`.
pub const VIBRATION_BANDS_HZ: [(f64, f64); 4] =
    [(1.0, 5.0), (5.0, 15.0), (15.0, 30.0), (30.0, 50.0)];
/// The block's features per channel, in order.
pub const VIBRATION_FEATURES: [&str; 11] = [
    "log_std",
    "log_diff1_mean",
    "log_centroid",
    "log_band_1_5hz",
    "log_share_1_5hz",
    "log_band_5_15hz",
    "log_share_5_15hz",
    "log_band_15_30hz",
    "log_share_15_30hz",
    "log_band_30_50hz",
    "log_share_30_50hz",
];

thread_local! {
    static PLANNER: std::cell::RefCell<RealFftPlanner<f64>> =
        std::cell::RefCell::new(RealFftPlanner::new());
}

const EPS_AMP: f64 = 1e-6;
const EPS_FREQ: f64 = 1e-3;
const EPS_POWER: f64 = 1e-8;

/// The block of one window: `aligned` the six gravity-aligned channels (row-major, `n ×
/// 6`, [`crate::features::gravity::gravity_aligned_into`] with a gyroscope), `fs` the
/// rate (Hz), `log_speed = ln(v̄ + floor)`, into `dst` (`3 × 11` values).
pub fn vibration_per_speed_into(
    aligned: &[f64],
    fs: f64,
    log_speed: f64,
    dst: &mut [f64],
) -> Result<()> {
    let width = VIBRATION_CHANNELS.len() * VIBRATION_FEATURES.len();
    if aligned.len() < 12 || !aligned.len().is_multiple_of(6) || dst.len() != width {
        return Err(Error::shape(
            "aligned",
            format!("a row-major (n, 6) window with n >= 2 and {width} outputs"),
            format!("{} values, {} outputs", aligned.len(), dst.len()),
        ));
    }
    let n = aligned.len() / 6;
    // The planner keeps its plans: a window of a length seen before is not planned again.
    let fft = PLANNER.with(|p| p.borrow_mut().plan_fft_forward(n));
    let mut buf = fft.make_input_vec();
    let mut spec: Vec<Complex<f64>> = fft.make_output_vec();
    let hann: Vec<f64> = (0..n)
        .map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / (n - 1) as f64).cos())
        .collect();
    let mut d = vec![0.0; n];
    for (ci, &(col, _)) in VIBRATION_CHANNELS.iter().enumerate() {
        for (k, row) in aligned.chunks_exact(6).enumerate() {
            d[k] = row[col];
        }
        let mean = d.iter().sum::<f64>() / n as f64;
        d.iter_mut().for_each(|v| *v -= mean);
        let std = (d.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        let diff = d.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>() / (n - 1) as f64;
        for ((b, v), w) in buf.iter_mut().zip(&d).zip(&hann) {
            *b = v * w;
        }
        fft.process(&mut buf, &mut spec)
            .map_err(|e| Error::config("aligned", n, e.to_string()))?;
        let freq = |j: usize| j as f64 * fs / n as f64;
        let power: Vec<f64> = spec.iter().map(|c| c.norm_sqr()).collect();
        let total: f64 = power.iter().skip(1).sum();
        let moment: f64 = power
            .iter()
            .enumerate()
            .skip(1)
            .map(|(j, p)| freq(j) * p)
            .sum();
        let out = &mut dst[ci * VIBRATION_FEATURES.len()..(ci + 1) * VIBRATION_FEATURES.len()];
        out[0] = (std + EPS_AMP).ln() - log_speed;
        out[1] = (diff + EPS_AMP).ln() - log_speed;
        out[2] = (moment / (total + EPS_POWER) + EPS_FREQ).ln() - log_speed;
        for (bi, &(lo, hi)) in VIBRATION_BANDS_HZ.iter().enumerate() {
            let e: f64 = power
                .iter()
                .enumerate()
                .skip(1)
                .filter(|&(j, _)| freq(j) >= lo && freq(j) < hi)
                .map(|(_, p)| p)
                .sum();
            out[3 + 2 * bi] = (e + EPS_POWER).ln() - log_speed;
            out[4 + 2 * bi] = ((e + EPS_POWER) / (total + EPS_POWER)).ln();
        }
    }
    if let Some(i) = dst.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFinite {
            arg: format!("VibrationPerSpeed feature {i}"),
            index: i,
            value: dst[i],
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tone_lands_in_its_band_and_scales_with_speed() {
        let (n, fs) = (170, 100.0);
        // a_vert a 20-Hz tone (bin 34 of 170 at 100 Hz), the other channels zero
        let mut x = vec![0.0; n * 6];
        for k in 0..n {
            x[k * 6 + 1] = (2.0 * std::f64::consts::PI * 34.0 * k as f64 / n as f64).sin();
        }
        let mut slow = vec![0.0; 33];
        let mut fast = vec![0.0; 33];
        vibration_per_speed_into(&x, fs, 0.1f64.ln(), &mut slow).unwrap();
        vibration_per_speed_into(&x, fs, 0.4f64.ln(), &mut fast).unwrap();
        // std of a unit sine: 1/sqrt(2)
        assert!((slow[0] - ((0.5f64.sqrt() + 1e-6).ln() - 0.1f64.ln())).abs() < 1e-9);
        // centroid near 20 Hz (the Hann window leaks into the neighbouring bins)
        let centroid = (slow[2] + 0.1f64.ln()).exp() - 1e-3;
        assert!((centroid - 20.0).abs() < 0.5, "{centroid}");
        // the 15-30 Hz band holds nearly all the power: share ln(~1) ~ 0
        assert!(slow[8].abs() < 1e-3 && slow[8] <= 0.0);
        assert!(slow[4] < -5.0 && slow[6] < -5.0 && slow[10] < -5.0);
        // per unit speed: every speed-scaled feature falls by ln 4, the shares do not
        for j in [0, 1, 2, 3, 5, 7, 9] {
            assert!((slow[j] - fast[j] - 4f64.ln()).abs() < 1e-12);
        }
        for j in [4, 6, 8, 10] {
            assert_eq!(slow[j], fast[j]);
        }
    }

    #[test]
    fn wrong_shapes_are_errors() {
        let mut out = vec![0.0; 33];
        assert!(vibration_per_speed_into(&[0.0; 6], 100.0, 0.0, &mut out).is_err());
        assert!(vibration_per_speed_into(&[0.0; 13], 100.0, 0.0, &mut out).is_err());
        assert!(vibration_per_speed_into(&[0.0; 60], 100.0, 0.0, &mut out[..3]).is_err());
    }
}
